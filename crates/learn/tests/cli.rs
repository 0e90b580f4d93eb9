//! The `pbd-learn` binary on the embedded demo set and on bad input.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pbd-learn"))
}

#[test]
fn observe_embedded_demos_writes_a_skill_and_a_summary() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::env::temp_dir().join(format!("pbd-learn-cli-{}", std::process::id()));
    let out = dir.join("skill.json");
    let o = bin()
        .args([
            "observe",
            root.join("data/demos").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("relative insertion") && stdout.contains("min joint-limit margin"),
        "{stdout}"
    );
    let skill = pbd_learn::Skill::load(&out).unwrap();
    assert_eq!(skill.provenance.demos.len(), 5);
    let e = bin()
        .args([
            "evaluate",
            out.to_str().unwrap(),
            "--truth",
            root.join("data/demos/truth.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(e.status.success());
    assert!(String::from_utf8_lossy(&e.stdout).contains("absolute insertion"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_input_exits_with_a_message() {
    let dir = std::env::temp_dir().join(format!("pbd-learn-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("a.demo");
    std::fs::write(&f, "# pbd-demo 3\n").unwrap();
    let o = bin()
        .args([
            "observe",
            f.to_str().unwrap(),
            "-o",
            dir.join("s.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    // a failure: exit 1, one line naming the file and what is wrong
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("format version 3") && err.contains("a.demo"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // a usage error: exit 2
    let o = bin().arg("frobnicate").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn embedded_demo_set_is_the_seed_2026_set() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/demos");
    let settings = pbd_learn::synth::SynthSettings::default();
    let set = pbd_learn::synth::generate(2026, &settings);
    for d in &set.demos {
        let file = std::fs::read_to_string(root.join(format!("{}.demo", d.name))).unwrap();
        assert!(
            file == pbd_learn::write_demo(d),
            "{} differs from the generator",
            d.name
        );
    }
    let truth = pbd_learn::synth::TruthFile::load(&root.join("truth.json")).unwrap();
    assert_eq!(truth, set.truth_file(&settings));
}
