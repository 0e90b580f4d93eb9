//! The demonstration format, the human model and the eq. 5 branch handling.

use nalgebra::Vector3;
use pbd_dualarm::arms_from_absolute_relative;
use pbd_dualarm::{absolute_relative, Pose};
use pbd_learn::format::{parse_demo, write_demo, MIN_DEMO_SAMPLES};
use pbd_learn::human::HumanModel;
use pbd_learn::pipeline::{coop_branch, observe_demo, LearnSettings};
use pbd_learn::synth::{generate, SynthSettings};
use pbd_learn::LearnError;
use pbd_quat::Quat;

fn small_demo() -> pbd_learn::Demo {
    let mut d = generate(
        3,
        &SynthSettings {
            n_demos: 1,
            ..Default::default()
        },
    )
    .demos
    .remove(0);
    d.truncate(20);
    d
}

#[test]
fn write_then_parse_round_trips() {
    let d = small_demo();
    let text = write_demo(&d);
    let back = parse_demo(&text, "x.demo").unwrap();
    assert_eq!(back.times.len(), d.times.len());
    for (a, b) in back.angles.iter().zip(&d.angles) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-6);
        }
    }
    assert!((back.model.arms[0].upper_arm - d.model.arms[0].upper_arm).abs() < 1e-9);
    assert!((back.model.arms[1].hand.dot(&d.model.arms[1].hand).abs() - 1.0).abs() < 1e-9);
    // wrist poses agree (the file carries the whole calibration)
    let (wa, wb) = (
        d.model.wrist_poses(&d.angles[5]),
        back.model.wrist_poses(&back.angles[5]),
    );
    assert!((wa[0].p - wb[0].p).norm() < 1e-5);
}

fn header() -> String {
    "# pbd-demo 1\n# upper_arm: 0.3 0.3\n# forearm: 0.35 0.35\nt left_1 left_2 left_3 left_4 right_1 right_2 right_3 right_4\n".to_string()
}

#[test]
fn malformed_number_names_line_and_column() {
    let text = header() + "0.0 0 0 0 1 0 0 0 1\n0.1 0 0 abc 1 0 0 0 1\n";
    match parse_demo(&text, "f.demo") {
        Err(LearnError::Parse {
            line: 6,
            column: 9,
            message,
            ..
        }) => assert!(message.contains("abc")),
        other => panic!("{other:?}"),
    }
    let text = header() + "0.0 0 0 0 1 0 0 0\n";
    assert!(matches!(
        parse_demo(&text, "f"),
        Err(LearnError::Parse { line: 5, .. })
    ));
}

#[test]
fn nan_is_refused_with_its_position() {
    let text = header() + "0.0 0 0 0 1 0 0 0 1\n0.1 0 0 0 1 NaN 0 0 1\n";
    match parse_demo(&text, "f.demo") {
        Err(LearnError::Parse {
            line: 6,
            column: 13,
            message,
            ..
        }) => assert!(message.contains("finite")),
        other => panic!("{other:?}"),
    }
    let mut d = small_demo();
    d.angles[4][2] = f64::NAN;
    assert!(matches!(
        d.validate(),
        Err(LearnError::NonFinite { index: 4, .. })
    ));
    assert!(matches!(
        observe_demo(&d, &LearnSettings::default()),
        Err(LearnError::NonFinite { .. })
    ));
}

#[test]
fn time_going_backwards_is_refused() {
    let text = header() + "0.0 0 0 0 1 0 0 0 1\n0.2 0 0 0 1 0 0 0 1\n0.1 0 0 0 1 0 0 0 1\n";
    match parse_demo(&text, "f.demo") {
        Err(LearnError::TimeNotIncreasing {
            demo,
            index: 2,
            prev,
            next,
        }) => {
            assert!(demo.ends_with(":7"), "{demo}");
            assert_eq!((prev, next), (0.2, 0.1));
        }
        other => panic!("{other:?}"),
    }
    let mut d = small_demo();
    d.times[7] = d.times[6];
    assert!(matches!(
        d.validate(),
        Err(LearnError::TimeNotIncreasing { index: 7, .. })
    ));
}

#[test]
fn too_few_samples_unknown_version_and_missing_lengths() {
    let text = header() + "0.0 0 0 0 1 0 0 0 1\n";
    assert!(matches!(
        parse_demo(&text, "f"),
        Err(LearnError::TooFewSamples {
            got: 1,
            min: MIN_DEMO_SAMPLES,
            ..
        })
    ));
    let text = header().replace("pbd-demo 1", "pbd-demo 3") + "0.0 0 0 0 1 0 0 0 1\n";
    assert!(matches!(
        parse_demo(&text, "f"),
        Err(LearnError::FormatVersion {
            found: 3,
            supported: 2,
            ..
        })
    ));
    let text = "# pbd-demo 1\n0.0 0 0 0 1 0 0 0 1\n0.1 0 0 0 1 0 0 0 1\n";
    assert!(matches!(
        parse_demo(text, "f"),
        Err(LearnError::Parse { .. })
    ));
    assert!(matches!(
        parse_demo("", "f"),
        Err(LearnError::Parse { line: 1, .. })
    ));
    assert!(matches!(
        parse_demo("hello\n", "f"),
        Err(LearnError::Parse {
            line: 1,
            column: 1,
            ..
        })
    ));
    // two samples are enough for the reader
    let text = header() + "0.0 0 0 0 1 0 0 0 1\n0.1,0,0,0,1,0,0,0,1\n";
    assert_eq!(parse_demo(&text, "f").unwrap().times.len(), 2);
}

#[test]
fn human_inverse_kinematics_reaches_the_wrist_for_any_swivel() {
    let m = HumanModel::default();
    let down = m.down();
    let arm = &m.arms[0];
    let s = Vector3::from(arm.shoulder);
    for (k, phi) in [-1.0, -0.3, 0.0, 0.4, 1.2].iter().enumerate() {
        let target = s + Vector3::new(-0.3 + 0.05 * k as f64, 0.1, -0.35);
        let a = arm.inverse_position(&target, *phi, &down);
        let (p, _) = arm.forward(&a);
        assert!(
            (p - target).norm() < 1e-9,
            "phi {phi}: {}",
            (p - target).norm()
        );
    }
    // the swivel moves the forearm orientation but not the wrist
    let t = s + Vector3::new(-0.3, 0.1, -0.35);
    let (a0, a1) = (
        arm.inverse_position(&t, 0.0, &down),
        arm.inverse_position(&t, 0.5, &down),
    );
    assert!((arm.forearm_frame(&a0).conj() * arm.forearm_frame(&a1)).angle() > 0.1);
}

#[test]
fn eq5_branch_is_continuous_and_exactly_invertible() {
    // facing TCPs: a half turn relative rotation, the singular case of eq. 5
    let q1 = Quat::from_axis_angle(&Vector3::x(), 0.3).unwrap();
    let half_turn = Quat::from_axis_angle(&Vector3::z(), std::f64::consts::PI).unwrap();
    let a1 = Pose::new(Vector3::new(0.5, 0.1, 1.0), q1);
    let mut prev = None;
    for k in -5..=5 {
        let wobble = Quat::from_axis_angle(&Vector3::new(1.0, 1.0, 0.0), 0.01 * k as f64).unwrap();
        let a2 = Pose::new(Vector3::new(0.5, -0.2, 1.0), q1 * half_turn * wobble);
        let c = coop_branch(&a1, &a2, prev.as_ref());
        if let Some(p) = prev {
            assert!((p.conj() * c.q_a).angle() < 0.05, "q_a jumps at {k}");
        }
        prev = Some(c.q_a);
        let (b1, b2) = arms_from_absolute_relative(&c);
        assert!((b1.p - a1.p).norm() < 1e-12 && (b2.p - a2.p).norm() < 1e-12);
        assert!((b1.q.conj() * a1.q).angle() < 1e-9 && (b2.q.conj() * a2.q).angle() < 1e-9);
    }
    // away from the singularity and with w >= 0 it is pbd-dualarm's map
    let a2 = Pose::new(
        Vector3::new(0.4, -0.2, 1.1),
        Quat::from_axis_angle(&Vector3::y(), 0.7).unwrap(),
    );
    let (c, d) = (coop_branch(&a1, &a2, None), absolute_relative(&a1, &a2));
    assert!((c.q_a.conj() * d.q_a).angle() < 1e-12 && (c.p_r - d.p_r).norm() < 1e-12);
}

#[test]
fn durations_sizes_and_rates_have_bounds() {
    // one time stamp far out: a typed error, not an allocation sized by it
    for last in [1e308, 1e7, 1e5] {
        let mut d = small_demo();
        *d.times.last_mut().unwrap() = last;
        let e = d.validate().unwrap_err();
        assert!(
            matches!(&e, LearnError::DemoTooLarge { demo, .. } if *demo == d.name),
            "{last}: {e}"
        );
        assert!(e.to_string().contains("600 s"), "{e}");
    }
    let d = small_demo();
    for (settings, name) in [
        (LearnSettings::default().with_rate(1e5), "rate"),
        (LearnSettings::default().with_rate(1e12), "rate"),
        (LearnSettings::default().with_basis(5000), "n_basis"),
        (LearnSettings::default().with_smoothing(1e308), "smoothing"),
    ] {
        let e = observe_demo(&d, &settings).map(|_| ()).unwrap_err();
        assert!(
            matches!(&e, LearnError::BadSetting { name: n, .. } if *n == name),
            "{name}: {e}"
        );
    }
    let ls = LearnSettings::default();
    let o = observe_demo(&d, &ls).unwrap();
    let aligned = pbd_learn::pipeline::align(&[o.clone(), o], &ls).unwrap();
    let nominal = pbd_learn::pipeline::nominal(&aligned, &ls).unwrap();
    let dmp = pbd_learn::pipeline::encode(&nominal, &ls).unwrap();
    let e = pbd_learn::pipeline::rollout(&dmp, 1e-7, dmp.tau()).unwrap_err();
    assert!(
        matches!(e, LearnError::BadSetting { name: "dt", .. }),
        "{e}"
    );
    assert!(pbd_learn::pipeline::rollout(&dmp, 1e-3, dmp.tau()).is_ok());
}

#[test]
fn demos_outside_human_ranges_are_refused_with_their_name() {
    let d = small_demo();
    let text = write_demo(&d);
    // the issue's reproducer: a forearm of 380 km
    let bad = text.replacen("# forearm: 0.380000000", "# forearm: 380000.000000000", 1);
    assert_ne!(bad, text, "test fixture: the forearm line");
    let e = parse_demo(&bad, "huge.demo").unwrap_err();
    assert!(
        matches!(&e, LearnError::InDemo { demo, .. } if demo == "huge.demo"),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("forearm") && msg.contains("human range"),
        "{msg}"
    );
    assert!(msg.contains("3.8000e5"), "no 300-digit numbers: {msg}");
    // a shoulder 1 km away, a tracker 1 km away, a hand point 1 km from the grasp point
    for (what, mutate) in [
        (
            "shoulder",
            Box::new(|d: &mut pbd_learn::Demo| d.model.arms[1].shoulder[0] = 1e3)
                as Box<dyn Fn(&mut pbd_learn::Demo)>,
        ),
        (
            "tracker",
            Box::new(|d: &mut pbd_learn::Demo| d.model.tracker_position[2] = -1e3),
        ),
        (
            "hand-point",
            Box::new(|d: &mut pbd_learn::Demo| d.model.arms[0].tip[1] = 1e3),
        ),
        (
            "left_tip_x",
            Box::new(|d: &mut pbd_learn::Demo| d.hands.as_mut().unwrap()[3][0] = 1e3),
        ),
    ] {
        let mut d = small_demo();
        mutate(&mut d);
        let e = d.validate().unwrap_err();
        assert!(
            matches!(&e, LearnError::InDemo { demo, .. } if *demo == d.name),
            "{what}: {e}"
        );
        assert!(e.to_string().contains(what), "{what}: {e}");
    }
    // the ranges hold for every generated subject
    for seed in 0..5 {
        for d in generate(seed, &SynthSettings::default()).demos {
            d.validate().unwrap();
        }
    }
}

#[test]
fn messages_name_the_file_and_print_numbers_short() {
    let dir = std::env::temp_dir().join(format!("pbd-msg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // a format version this library does not read: the error names the file
    let f = dir.join("v9.demo");
    std::fs::write(&f, header().replace("pbd-demo 1", "pbd-demo 9")).unwrap();
    let e = pbd_learn::read_demo(&f).unwrap_err().to_string();
    assert!(
        e.contains("v9.demo") && e.contains("format version 9"),
        "{e}"
    );
    // a bad truth file is a truth-file error naming the file, not a "malformed skill file"
    let t = dir.join("truth.json");
    std::fs::write(&t, "{").unwrap();
    let e = pbd_learn::synth::TruthFile::load(&t)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("truth file") && e.contains("truth.json"),
        "{e}"
    );
    assert!(!e.contains("skill"), "{e}");
    // a skill file with another version: the error names the file
    let s = dir.join("old.json");
    std::fs::write(&s, r#"{"format": "pbd-skill", "format_version": 7}"#).unwrap();
    let e = pbd_learn::Skill::load(&s).unwrap_err().to_string();
    assert!(e.contains("old.json") && e.contains("version 7"), "{e}");
    // a rate too low to sample a demonstration is a setting error, not a time-order one
    let e = observe_demo(&small_demo(), &LearnSettings::default().with_rate(0.001))
        .map(|_| ())
        .unwrap_err();
    assert!(
        matches!(e, LearnError::BadSetting { name: "rate", .. }),
        "{e}"
    );
    // huge values print in scientific notation
    let e = observe_demo(
        &small_demo(),
        &LearnSettings::default().with_smoothing(1e300),
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(e.contains("1e300") && e.len() < 200, "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
