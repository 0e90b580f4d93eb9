//! The demonstration file format (documented in `docs/demo-format.md`): a text file with a
//! version line, `# key: value` metadata (the subject's segment lengths and the tracker
//! calibration) and one line per sample, `t` then the 8 joint angles (rad) and, in version 2
//! when the header names them, the 12 coordinates of the hands' tip and thumb points (m,
//! tracker frame).
//!
//! ```text
//! # pbd-demo 1
//! # subject: synthetic seed=7 demo=0
//! # upper_arm: 0.33 0.33
//! # forearm: 0.38 0.38
//! t left_1 left_2 left_3 left_4 right_1 right_2 right_3 right_4
//! 0.000000 0.1 0.2 0.3 1.2 -0.1 0.2 -0.3 1.1
//! ```

use crate::human::{HumanModel, ANGLES_PER_SAMPLE};

/// Hand-point values per sample: left tip, left thumb, right tip, right thumb (x, y, z each,
/// m, tracker frame).
pub const HAND_VALUES_PER_SAMPLE: usize = 12;
use crate::LearnError;
use pbd_quat::Quat;
use std::fmt::Write as _;
use std::path::Path;

/// The newest version: [`write_demo`] writes it when the demo has hand points (version 1
/// otherwise); [`parse_demo`] reads versions 1 and 2.
pub const DEMO_FORMAT_VERSION: u32 = 2;
/// The version without hand points.
pub const DEMO_FORMAT_VERSION_V1: u32 = 1;
/// The first line's tag.
pub const DEMO_MAGIC: &str = "pbd-demo";
/// Fewest samples a demonstration may have.
pub const MIN_DEMO_SAMPLES: usize = 2;
/// Most samples a demonstration may have (a tracker at 30 Hz records 9 hours).
pub const MAX_DEMO_SAMPLES: usize = 1_000_000;
/// Longest demonstration [s] (the pipeline resamples it on a uniform grid).
pub const MAX_DEMO_DURATION_S: f64 = 600.0;

/// One demonstration: time stamps, 8 joint angles per sample and the demonstrator model.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// A name for messages (file name or generator id).
    pub name: String,
    /// Free text from the `subject` field.
    pub subject: String,
    /// The subject's arm model and the tracker calibration.
    pub model: HumanModel,
    /// Time stamps (s), strictly increasing.
    pub times: Vec<f64>,
    /// Joint angles per sample: left `theta_1..4`, right `theta_1..4` (rad).
    pub angles: Vec<[f64; ANGLES_PER_SAMPLE]>,
    /// Hand points per sample (format v2), one row per sample when present: left tip, left
    /// thumb, right tip, right thumb (x, y, z each; m, tracker frame).
    pub hands: Option<Vec<[f64; HAND_VALUES_PER_SAMPLE]>>,
}

impl Demo {
    /// Checks sample count, finiteness and time order, the human model's ranges
    /// ([`crate::human::SEGMENT_LENGTH_RANGE_M`] and the others there) and that the tracked
    /// hand points lie within [`crate::human::TRACKED_COORDINATE_MAX_M`].
    pub fn validate(&self) -> Result<(), LearnError> {
        self.model.validate().map_err(|e| LearnError::InDemo {
            demo: self.name.clone(),
            error: Box::new(e),
        })?;
        if self.times.len() != self.angles.len() {
            return Err(LearnError::Parse {
                source_name: self.name.clone(),
                line: 0,
                column: 0,
                message: format!(
                    "{} time stamps but {} angle rows",
                    self.times.len(),
                    self.angles.len()
                ),
            });
        }
        if self.times.len() < MIN_DEMO_SAMPLES {
            return Err(LearnError::TooFewSamples {
                demo: self.name.clone(),
                got: self.times.len(),
                min: MIN_DEMO_SAMPLES,
            });
        }
        if self.times.len() > MAX_DEMO_SAMPLES {
            return Err(LearnError::DemoTooLarge {
                demo: self.name.clone(),
                what: format!("{} samples", self.times.len()),
                max: format!("{MAX_DEMO_SAMPLES} samples"),
            });
        }
        if let Some(h) = &self.hands {
            if h.len() != self.times.len() {
                return Err(LearnError::Parse {
                    source_name: self.name.clone(),
                    line: 0,
                    column: 0,
                    message: format!(
                        "{} time stamps but {} hand-point rows",
                        self.times.len(),
                        h.len()
                    ),
                });
            }
            for (k, row) in h.iter().enumerate() {
                if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                    return Err(self.non_finite(k, HAND_COLUMNS[j].into()));
                }
                if let Some(j) = row
                    .iter()
                    .position(|v| v.abs() > crate::human::TRACKED_COORDINATE_MAX_M)
                {
                    return Err(LearnError::InDemo {
                        demo: self.name.clone(),
                        error: Box::new(LearnError::BadHumanModel(format!(
                            "sample {k}: {} = {:.4e} m is beyond {} m",
                            HAND_COLUMNS[j],
                            row[j],
                            crate::human::TRACKED_COORDINATE_MAX_M
                        ))),
                    });
                }
            }
        }
        for (k, (t, a)) in self.times.iter().zip(&self.angles).enumerate() {
            if !t.is_finite() {
                return Err(self.non_finite(k, "t".into()));
            }
            if let Some(j) = a.iter().position(|v| !v.is_finite()) {
                return Err(self.non_finite(k, COLUMNS[j + 1].into()));
            }
            if k > 0 && *t <= self.times[k - 1] {
                return Err(LearnError::TimeNotIncreasing {
                    demo: self.name.clone(),
                    index: k,
                    prev: self.times[k - 1],
                    next: *t,
                });
            }
        }
        let span = self.duration();
        if span > MAX_DEMO_DURATION_S {
            return Err(LearnError::DemoTooLarge {
                demo: self.name.clone(),
                what: format!("a duration of {span:.6e} s"),
                max: format!("{MAX_DEMO_DURATION_S} s"),
            });
        }
        Ok(())
    }

    fn non_finite(&self, index: usize, field: String) -> LearnError {
        LearnError::NonFinite {
            demo: self.name.clone(),
            index,
            field,
        }
    }

    /// Keeps the first `n` samples (joint angles and hand points).
    pub fn truncate(&mut self, n: usize) {
        self.times.truncate(n);
        self.angles.truncate(n);
        if let Some(h) = self.hands.as_mut() {
            h.truncate(n);
        }
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match (self.times.first(), self.times.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
}

/// Column names of a sample line.
pub const COLUMNS: [&str; 9] = [
    "t", "left_1", "left_2", "left_3", "left_4", "right_1", "right_2", "right_3", "right_4",
];

/// Column names of the hand points (version 2, after [`COLUMNS`]).
pub const HAND_COLUMNS: [&str; HAND_VALUES_PER_SAMPLE] = [
    "left_tip_x",
    "left_tip_y",
    "left_tip_z",
    "left_thumb_x",
    "left_thumb_y",
    "left_thumb_z",
    "right_tip_x",
    "right_tip_y",
    "right_tip_z",
    "right_thumb_x",
    "right_thumb_y",
    "right_thumb_z",
];

fn all_columns(hands: bool) -> Vec<&'static str> {
    let mut c = COLUMNS.to_vec();
    if hands {
        c.extend(HAND_COLUMNS);
    }
    c
}

fn quat_text(q: &Quat) -> String {
    let a = q.to_array();
    format!("{:.12} {:.12} {:.12} {:.12}", a[0], a[1], a[2], a[3])
}

/// The demonstration as text: format version 2 with the hand-point metadata and columns when
/// the demo has hand points, version 1 (byte for byte as before) otherwise.
pub fn write_demo(demo: &Demo) -> String {
    let m = &demo.model;
    let [l, r] = &m.arms;
    let mut s = String::new();
    let v3 = |v: &[f64; 3]| format!("{:.9} {:.9} {:.9}", v[0], v[1], v[2]);
    let version = if demo.hands.is_some() {
        DEMO_FORMAT_VERSION
    } else {
        DEMO_FORMAT_VERSION_V1
    };
    let _ = writeln!(s, "# {DEMO_MAGIC} {version}");
    let _ = writeln!(s, "# subject: {}", demo.subject.replace('\n', " "));
    let _ = writeln!(s, "# upper_arm: {:.9} {:.9}", l.upper_arm, r.upper_arm);
    let _ = writeln!(s, "# forearm: {:.9} {:.9}", l.forearm, r.forearm);
    let _ = writeln!(s, "# shoulder_left: {}", v3(&l.shoulder));
    let _ = writeln!(s, "# shoulder_right: {}", v3(&r.shoulder));
    let _ = writeln!(s, "# arm_base_left: {}", quat_text(&l.base));
    let _ = writeln!(s, "# arm_base_right: {}", quat_text(&r.base));
    let _ = writeln!(s, "# hand_left: {}", quat_text(&l.hand));
    let _ = writeln!(s, "# hand_right: {}", quat_text(&r.hand));
    let _ = writeln!(
        s,
        "# tracker_to_base: {} {}",
        v3(&m.tracker_position),
        quat_text(&m.tracker_orientation)
    );
    if demo.hands.is_some() {
        for (side, a) in [("left", l), ("right", r)] {
            let _ = writeln!(s, "# hand_points_{side}: {} {}", v3(&a.tip), v3(&a.thumb));
        }
    }
    let _ = writeln!(s, "{}", all_columns(demo.hands.is_some()).join(" "));
    for (k, (t, a)) in demo.times.iter().zip(&demo.angles).enumerate() {
        let _ = write!(s, "{t:.6}");
        for v in a {
            let _ = write!(s, " {v:.6}");
        }
        if let Some(h) = &demo.hands {
            for v in &h[k] {
                let _ = write!(s, " {v:.5}");
            }
        }
        s.push('\n');
    }
    s
}

struct Cursor<'a> {
    source: &'a str,
    line: usize,
}

impl Cursor<'_> {
    fn err(&self, column: usize, message: impl Into<String>) -> LearnError {
        LearnError::Parse {
            source_name: self.source.to_string(),
            line: self.line,
            column,
            message: message.into(),
        }
    }
}

/// Whitespace- or comma-separated fields of `text` with their 1-based columns.
fn fields(text: &str, offset: usize) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        let sep = c.is_whitespace() || c == ',';
        match (sep, start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                out.push((offset + s + 1, &text[s..i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((offset + s + 1, &text[s..]));
    }
    out
}

fn numbers<const N: usize>(
    cur: &Cursor<'_>,
    text: &str,
    offset: usize,
) -> Result<[f64; N], LearnError> {
    let mut out = [0.0; N];
    numbers_into(cur, text, offset, &mut out)?;
    Ok(out)
}

/// Parses exactly `out.len()` finite numbers.
fn numbers_into(
    cur: &Cursor<'_>,
    text: &str,
    offset: usize,
    out: &mut [f64],
) -> Result<(), LearnError> {
    let f = fields(text, offset);
    let n = out.len();
    if f.len() != n {
        return Err(cur.err(
            offset + 1,
            format!("expected {n} numbers, found {}", f.len()),
        ));
    }
    for (o, (col, s)) in out.iter_mut().zip(f) {
        let v: f64 = s
            .parse()
            .map_err(|_| cur.err(col, format!("`{s}` is not a number")))?;
        if !v.is_finite() {
            return Err(cur.err(col, format!("`{s}` is not a finite number")));
        }
        *o = v;
    }
    Ok(())
}

fn quat_field(cur: &Cursor<'_>, text: &str, offset: usize) -> Result<Quat, LearnError> {
    let a = numbers::<4>(cur, text, offset)?;
    Quat::normalize(a[0], a[1], a[2], a[3]).map_err(|e| cur.err(offset + 1, e.to_string()))
}

/// Parses demonstration text; `source_name` names it in errors (e.g. the file path).
/// Errors carry the 1-based line and column; NaN, time going backwards, too few samples and
/// a sample line with the wrong number of columns are refused, as is any version other than
/// 1 and 2. Version 2 has the hand-point columns when its header names them (or, without a
/// header, when its first sample line has 21 numbers); version 1 never has them.
pub fn parse_demo(text: &str, source_name: &str) -> Result<Demo, LearnError> {
    let mut model = HumanModel::default();
    let mut subject = String::new();
    let mut have_lengths = (false, false);
    let mut times = Vec::new();
    let mut angles = Vec::new();
    let mut hands: Vec<[f64; HAND_VALUES_PER_SAMPLE]> = Vec::new();
    let mut cur = Cursor {
        source: source_name,
        line: 0,
    };
    let mut version = None;
    // whether the sample lines carry hand points (decided by the version, header or first line)
    let mut with_hands: Option<bool> = None;
    for (i, raw) in text.lines().enumerate() {
        cur.line = i + 1;
        let line = raw.trim_end();
        let lead = line.len() - line.trim_start().len();
        let body = line.trim_start();
        if body.is_empty() {
            continue;
        }
        let Some(found) = version else {
            let Some(rest) = body.strip_prefix('#') else {
                return Err(cur.err(
                    lead + 1,
                    format!("expected `# {DEMO_MAGIC} <version>` on the first line"),
                ));
            };
            let f = fields(rest, lead + 1);
            match f.as_slice() {
                [(_, magic), (col, v)] if *magic == DEMO_MAGIC => {
                    let found: u32 = v
                        .parse()
                        .map_err(|_| cur.err(*col, format!("version `{v}` is not an integer")))?;
                    if found != DEMO_FORMAT_VERSION && found != DEMO_FORMAT_VERSION_V1 {
                        return Err(LearnError::FormatVersion {
                            what: "demonstration",
                            found,
                            supported: DEMO_FORMAT_VERSION,
                        });
                    }
                    if found == DEMO_FORMAT_VERSION_V1 {
                        with_hands = Some(false);
                    }
                    version = Some(found);
                    continue;
                }
                _ => {
                    return Err(cur.err(
                        lead + 1,
                        format!("expected `# {DEMO_MAGIC} <version>` on the first line"),
                    ))
                }
            }
        };
        if let Some(rest) = body.strip_prefix('#') {
            let Some(colon) = rest.find(':') else {
                continue; // a plain comment
            };
            let key = rest[..colon].trim();
            let value = &rest[colon + 1..];
            let off = lead + 1 + colon + 1;
            match key {
                "subject" => subject = value.trim().to_string(),
                "upper_arm" => {
                    let v = numbers::<2>(&cur, value, off)?;
                    model.arms[0].upper_arm = v[0];
                    model.arms[1].upper_arm = v[1];
                    have_lengths.0 = true;
                }
                "forearm" => {
                    let v = numbers::<2>(&cur, value, off)?;
                    model.arms[0].forearm = v[0];
                    model.arms[1].forearm = v[1];
                    have_lengths.1 = true;
                }
                "shoulder_left" => model.arms[0].shoulder = numbers::<3>(&cur, value, off)?,
                "shoulder_right" => model.arms[1].shoulder = numbers::<3>(&cur, value, off)?,
                "arm_base_left" => model.arms[0].base = quat_field(&cur, value, off)?,
                "arm_base_right" => model.arms[1].base = quat_field(&cur, value, off)?,
                "hand_left" => model.arms[0].hand = quat_field(&cur, value, off)?,
                "hand_right" => model.arms[1].hand = quat_field(&cur, value, off)?,
                "hand_points_left" | "hand_points_right" => {
                    let v = numbers::<6>(&cur, value, off)?;
                    let arm = &mut model.arms[usize::from(key == "hand_points_right")];
                    arm.tip = [v[0], v[1], v[2]];
                    arm.thumb = [v[3], v[4], v[5]];
                    if let Err(e) = arm.validate_hand_points(key) {
                        return Err(cur.err(off + 1, e.to_string()));
                    }
                }
                "tracker_to_base" => {
                    let v = numbers::<7>(&cur, value, off)?;
                    model.tracker_position = [v[0], v[1], v[2]];
                    model.tracker_orientation = Quat::normalize(v[3], v[4], v[5], v[6])
                        .map_err(|e| cur.err(off + 1, e.to_string()))?;
                }
                _ => {} // unknown metadata is kept out of the model and ignored
            }
            continue;
        }
        if body.starts_with(|c: char| c.is_ascii_alphabetic()) && times.is_empty() {
            // the column header
            let f = fields(body, lead);
            let matches = |hands: bool| {
                let c = all_columns(hands);
                f.len() == c.len() && f.iter().zip(&c).all(|((_, a), b)| a == b)
            };
            let expected = match with_hands {
                Some(false) => vec![false],
                _ => vec![false, true],
            };
            match expected.iter().find(|h| matches(**h)) {
                Some(h) => with_hands = Some(*h),
                None => {
                    let want: Vec<String> =
                        expected.iter().map(|h| all_columns(*h).join(" ")).collect();
                    return Err(cur.err(
                        lead + 1,
                        format!(
                            "expected the header `{}` (format version {found})",
                            want.join("` or `")
                        ),
                    ));
                }
            }
            continue;
        }
        let hands_here = *with_hands.get_or_insert_with(|| {
            fields(body, lead).len() == COLUMNS.len() + HAND_VALUES_PER_SAMPLE
        });
        let mut v = [0.0; 1 + ANGLES_PER_SAMPLE + HAND_VALUES_PER_SAMPLE];
        let width = if hands_here { v.len() } else { COLUMNS.len() };
        numbers_into(&cur, body, lead, &mut v[..width])?;
        if let Some(prev) = times.last() {
            if v[0] <= *prev {
                return Err(LearnError::TimeNotIncreasing {
                    demo: format!("{source_name}:{}", cur.line),
                    index: times.len(),
                    prev: *prev,
                    next: v[0],
                });
            }
        }
        times.push(v[0]);
        let mut a = [0.0; ANGLES_PER_SAMPLE];
        a.copy_from_slice(&v[1..COLUMNS.len()]);
        angles.push(a);
        if hands_here {
            let mut h = [0.0; HAND_VALUES_PER_SAMPLE];
            h.copy_from_slice(&v[COLUMNS.len()..]);
            hands.push(h);
        }
    }
    if version.is_none() {
        return Err(LearnError::Parse {
            source_name: source_name.to_string(),
            line: 1,
            column: 1,
            message: "empty file (expected `# pbd-demo <version>`)".into(),
        });
    }
    if !have_lengths.0 || !have_lengths.1 {
        return Err(LearnError::Parse {
            source_name: source_name.to_string(),
            line: cur.line,
            column: 1,
            message: "missing `# upper_arm:` or `# forearm:` (the subject's segment lengths)"
                .into(),
        });
    }
    let demo = Demo {
        name: source_name.to_string(),
        subject,
        model,
        times,
        angles,
        hands: (with_hands == Some(true)).then_some(hands),
    };
    demo.validate()?;
    Ok(demo)
}

/// Reads a demonstration file.
pub fn read_demo(path: &Path) -> Result<Demo, LearnError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| LearnError::Io {
        path: name.clone(),
        message: e.to_string(),
    })?;
    // every other error names the file already (`Parse` and the demo errors carry `name`)
    parse_demo(&text, &name).map_err(|e| match e {
        LearnError::FormatVersion { .. } => LearnError::InFile {
            path: name,
            error: Box::new(e),
        },
        e => e,
    })
}

/// Reads every `*.demo` file of a directory, in file-name order.
pub fn read_demo_dir(dir: &Path) -> Result<Vec<Demo>, LearnError> {
    let io = |e: std::io::Error| LearnError::Io {
        path: dir.display().to_string(),
        message: e.to_string(),
    };
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "demo"))
        .collect();
    paths.sort();
    paths.iter().map(|p| read_demo(p)).collect()
}

/// Writes a demonstration file.
pub fn save_demo(demo: &Demo, path: &Path) -> Result<(), LearnError> {
    std::fs::write(path, write_demo(demo)).map_err(|e| LearnError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}
