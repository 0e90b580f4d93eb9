//! URDF text before and after the parser (urdf-rs):
//! - [`dynamics_only`] blanks the elements the dynamics does not need (visual, collision,
//!   material, texture, transmission, gazebo), so a malformed one never stops a robot from
//!   loading (urdf-rs is strict about some of them, e.g. an empty `<texture/>`);
//! - [`locate`] says where a URDF the parser refused went wrong: the parser reports "invalid
//!   float literal" or "elements not properly nested" without a place, so the loader scans the
//!   text again and names the line, column, element and attribute.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// Numeric attributes of the URDF elements and how many numbers each holds.
const NUMERIC: [(&str, &str, usize); 24] = [
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("sphere", "radius", 1),
    ("mesh", "scale", 3),
    ("color", "rgba", 4),
    ("mimic", "multiplier", 1),
    ("mimic", "offset", 1),
];

/// 1-based line and column of byte `pos`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..pos.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = pos.min(text.len())
        - before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1)
        + 1;
    (line, col)
}

/// The first malformed numeric attribute of element `e`, as a message.
fn check_numbers(e: &BytesStart<'_>) -> Option<String> {
    let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
    for a in e.attributes().flatten() {
        let key = String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned();
        let Some(&(_, _, n)) = NUMERIC.iter().find(|(el, at, _)| *el == name && *at == key) else {
            continue;
        };
        let value = String::from_utf8_lossy(&a.value).into_owned();
        let parts: Vec<&str> = value.split_whitespace().collect();
        let numbers = parts.iter().all(|p| p.parse::<f64>().is_ok());
        if parts.len() != n || !numbers {
            let shown: String = value.chars().take(60).collect();
            return Some(format!(
                "<{name}> attribute `{key}` = \"{shown}\": expected {n} number{}",
                if n == 1 { "" } else { "s" }
            ));
        }
    }
    None
}

/// Elements of a URDF the dynamics does not read.
const NOT_DYNAMICS: [&str; 6] = [
    "visual",
    "collision",
    "material",
    "texture",
    "transmission",
    "gazebo",
];

/// `text` with every [`NOT_DYNAMICS`] element blanked out (bytes replaced by spaces, line
/// breaks kept, so lines and columns of what remains do not move), or `text` unchanged when
/// it is not well-formed XML (the parser's error and [`locate`] then describe it).
pub(crate) fn dynamics_only(text: &str) -> std::borrow::Cow<'_, str> {
    let mut reader = Reader::from_str(text);
    let mut cuts: Vec<(usize, usize)> = Vec::new();
    // (depth at which the skipped element opened, its start byte)
    let mut skipping: Option<(usize, usize)> = None;
    let mut depth = 0usize;
    loop {
        let start = reader.buffer_position() as usize;
        let skipped = |e: &BytesStart<'_>| {
            NOT_DYNAMICS.contains(&&*String::from_utf8_lossy(e.local_name().as_ref()))
        };
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                if skipping.is_none() && skipped(&e) {
                    skipping = Some((depth, start));
                }
                depth += 1;
            }
            Ok(Event::Empty(e)) => {
                if skipping.is_none() && skipped(&e) {
                    cuts.push((start, reader.buffer_position() as usize));
                }
            }
            Ok(Event::End(_)) => {
                depth = depth.saturating_sub(1);
                if let Some((d, at)) = skipping {
                    if d == depth {
                        cuts.push((at, reader.buffer_position() as usize));
                        skipping = None;
                    }
                }
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(_) => return std::borrow::Cow::Borrowed(text),
        }
    }
    if cuts.is_empty() || skipping.is_some() {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut bytes = text.as_bytes().to_vec();
    for (a, b) in cuts {
        for c in &mut bytes[a..b] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    }
    // only whole elements were blanked (ASCII spaces over complete UTF-8 sequences)
    std::borrow::Cow::Owned(String::from_utf8(bytes).unwrap_or_else(|_| text.to_owned()))
}

/// Line, column and what is wrong at the first problem the scan finds, or `None` when the
/// text looks well formed to it (the parser's own message is then all there is).
pub(crate) fn locate(text: &str) -> Option<String> {
    let mut reader = Reader::from_str(text);
    // the end-name check is done here, to name where the unclosed element was opened
    reader.config_mut().check_end_names = false;
    let mut open: Vec<(String, usize)> = Vec::new();
    loop {
        let start = reader.buffer_position() as usize;
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                if let Some(m) = check_numbers(&e) {
                    let (l, c) = line_col(text, start);
                    return Some(format!("line {l}, column {c}: {m}"));
                }
                open.push((
                    String::from_utf8_lossy(e.name().as_ref()).into_owned(),
                    start,
                ));
            }
            Ok(Event::Empty(e)) => {
                if let Some(m) = check_numbers(&e) {
                    let (l, c) = line_col(text, start);
                    return Some(format!("line {l}, column {c}: {m}"));
                }
            }
            Ok(Event::End(e)) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                match open.pop() {
                    Some((o, _)) if o == name => {}
                    Some((o, at)) => {
                        let (l, c) = line_col(text, start);
                        let (ol, oc) = line_col(text, at);
                        return Some(format!(
                            "line {l}, column {c}: </{name}> closes <{o}> opened at line {ol}, column {oc}"
                        ));
                    }
                    None => {
                        let (l, c) = line_col(text, start);
                        return Some(format!("line {l}, column {c}: </{name}> closes nothing"));
                    }
                }
            }
            Ok(Event::Eof) => {
                return open.last().map(|(o, at)| {
                    let (l, c) = line_col(text, *at);
                    format!("<{o}> opened at line {l}, column {c} is never closed")
                });
            }
            Ok(_) => {}
            Err(e) => {
                let (l, c) = line_col(text, reader.error_position() as usize);
                return Some(format!("line {l}, column {c}: {e}"));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{dynamics_only, locate};

    #[test]
    fn elements_the_dynamics_does_not_read_are_blanked_in_place() {
        let t = "<robot name=\"r\">\n  <material name=\"m\">\n    <texture />\n  </material>\n  <link name=\"a\">\n    <visual><geometry><mesh/></geometry></visual>\n    <inertial><mass value=\"1\"/></inertial>\n  </link>\n  <gazebo reference=\"a\"><x/></gazebo>\n</robot>\n";
        let d = dynamics_only(t);
        assert_eq!(d.len(), t.len());
        assert_eq!(d.lines().count(), t.lines().count());
        for gone in ["material", "texture", "visual", "mesh", "gazebo"] {
            assert!(!d.contains(gone), "{gone} left in {d}");
        }
        // what the dynamics reads stays, in the same lines and columns
        for kept in [
            "<link name=\"a\">",
            "<inertial><mass value=\"1\"/></inertial>",
            "</robot>",
        ] {
            assert_eq!(d.find(kept), t.find(kept), "{kept}");
        }
        // not well-formed: unchanged (the parser and `locate` report it)
        let broken = &t[..t.len() - 12];
        assert_eq!(dynamics_only(broken), broken);
    }

    const GOOD: &str = "<robot name=\"r\">\n  <link name=\"a\">\n    <inertial><mass value=\"1\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/></inertial>\n  </link>\n</robot>\n";

    #[test]
    fn a_well_formed_description_has_nothing_to_report() {
        assert_eq!(locate(GOOD), None);
    }

    #[test]
    fn bad_numbers_are_located_by_line_column_element_and_attribute() {
        let t = GOOD.replace("mass value=\"1\"", "mass value=\"x1\"");
        let m = locate(&t).unwrap();
        assert!(
            m.starts_with("line 3, column 15: <mass> attribute `value`"),
            "{m}"
        );
        let t = GOOD.replace("xyz=\"0 0 0\"", "xyz=\"1 2 0 0\"");
        let m = locate(&t).unwrap();
        assert!(
            m.starts_with("line 4, column 5: <origin> attribute `xyz`")
                && m.contains("expected 3 numbers"),
            "{m}"
        );
    }

    #[test]
    fn nesting_errors_name_both_tags() {
        let t = GOOD.replacen("  </link>\n", "", 1);
        let m = locate(&t).unwrap();
        assert!(
            m.contains("</robot> closes <link> opened at line 2, column 3"),
            "{m}"
        );
        let m = locate(&GOOD[..60]).unwrap();
        assert!(m.contains("never closed") || m.contains("line"), "{m}");
    }
}
