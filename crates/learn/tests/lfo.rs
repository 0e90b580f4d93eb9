//! Acceptance tests of the learning-from-observation pipeline against synthetic ground truth.

use pbd_learn::config::{optimise, track_from, ConfigSettings, HOME_Q};
use pbd_learn::evaluate::{boundary_error, coop_rmse, evaluate, nominal_boundaries, PathRef};
use pbd_learn::pipeline::{arms_of, LearnSettings};
use pbd_learn::synth::{
    calibrated_model, generate, generate_demo, DemoOptions, Rng, SceneGeometry, SynthSettings,
    Task, TASK_LABELS,
};
use pbd_learn::{learn, Learned, Skill};

fn run(set: &pbd_learn::synth::DemoSet) -> Learned {
    let model = pbd_learn::embedded::default_model().unwrap();
    learn(
        &set.demos,
        &LearnSettings::default(),
        &ConfigSettings::default(),
        &model,
        "test",
        &mut |_, _, _| {},
    )
    .unwrap()
}

/// Averaging ratio: nominal path RMSE over the mean single-demo RMSE (both against the
/// canonical ground-truth path).
fn averaging_ratio(set: &pbd_learn::synth::DemoSet, l: &Learned) -> f64 {
    let (_, canon, _) = set.task.canonical(100.0);
    let path = PathRef::new(&arms_of(&canon));
    let single =
        l.observed.iter().map(|o| path.rmse(&o.arms)).sum::<f64>() / l.observed.len() as f64;
    coop_rmse(&path, &l.smoothed.coop) / single
}

fn seg_error(set: &pbd_learn::synth::DemoSet, l: &Learned) -> f64 {
    let learned: Vec<f64> = l.skill.segments.iter().skip(1).map(|s| s.t_start).collect();
    boundary_error(&nominal_boundaries(&set.truth), &learned)
}

fn labels(l: &Learned) -> Vec<&str> {
    l.skill.segments.iter().map(|s| s.label.as_str()).collect()
}

#[test]
fn five_demos_beat_one_and_segments_match_ground_truth() {
    let mut ratios = Vec::new();
    let mut segs = Vec::new();
    for seed in [1, 2, 3] {
        let set = generate(seed, &SynthSettings::default());
        let l = run(&set);
        ratios.push(averaging_ratio(&set, &l));
        segs.push(seg_error(&set, &l));
        assert_eq!(labels(&l), TASK_LABELS.to_vec(), "seed {seed}");
    }
    let ratio = ratios.iter().sum::<f64>() / 3.0;
    let seg = segs.iter().sum::<f64>() / 3.0;
    assert!(ratio <= 0.6, "averaging ratio {ratio} ({ratios:?})");
    assert!(seg <= 0.15, "segmentation error {seg} s ({segs:?})");
}

#[test]
fn initial_configuration_keeps_margin_and_beats_the_naive_one() {
    let set = generate(4, &SynthSettings::default());
    let l = run(&set);
    let ic = &l.skill.initial_configuration;
    assert!(
        ic.min_limit_margin_deg >= 5.0,
        "margin {}",
        ic.min_limit_margin_deg
    );
    assert!(
        ic.min_manipulability >= ic.manipulability_threshold,
        "manipulability {}",
        ic.min_manipulability
    );
    assert!(
        ic.max_position_error <= 0.005,
        "tracking {}",
        ic.max_position_error
    );
    assert!(
        ic.min_limit_margin_deg > ic.naive.min_limit_margin_deg,
        "{} vs naive {}",
        ic.min_limit_margin_deg,
        ic.naive.min_limit_margin_deg
    );
    assert_eq!(ic.q.len(), 15);
    // the ground-truth task path (what refinement converges to) is where the naive start fails
    let (_, canon, _) = set.task.canonical(10.0);
    let model = pbd_learn::embedded::default_model().unwrap();
    let r = optimise(
        &model,
        &arms_of(&canon),
        &ConfigSettings::default(),
        |_, _| {},
    )
    .unwrap();
    assert!(
        r.chosen.min_limit_margin_deg >= 5.0,
        "gt margin {}",
        r.chosen.min_limit_margin_deg
    );
    assert!(
        r.naive.min_limit_margin_deg < 0.0,
        "naive gt margin {}",
        r.naive.min_limit_margin_deg
    );
    assert!(r.chosen.min_manipulability >= 0.05);
    // the configuration learned from the demos also carries the ground-truth task
    let cs = ConfigSettings::default();
    let gt = arms_of(&canon);
    let from_learned = track_from(&model, &ic.q, &gt, &cs, false).unwrap();
    assert!(
        from_learned.min_limit_margin_deg >= 5.0,
        "{}",
        from_learned.min_limit_margin_deg
    );
    assert!(from_learned.max_position_error <= 0.005);
    let naive = track_from(&model, &HOME_Q, &gt, &cs, true).unwrap();
    assert!(naive.min_limit_margin_deg < 0.0);
}

#[test]
fn robust_to_drops_spikes_and_different_speeds() {
    let task = Task::reference(&SceneGeometry::default());
    let model = calibrated_model(&task);
    // demos of clearly different lengths and speeds
    let s = SynthSettings {
        speed_range: [0.7, 1.4],
        ..Default::default()
    };
    let mut rng = Rng::new(99);
    let mut demos = Vec::new();
    let mut truth = Vec::new();
    let options = [
        DemoOptions {
            drop_burst: 12,
            ..Default::default()
        },
        DemoOptions {
            spike: true,
            ..Default::default()
        },
        DemoOptions::default(),
        DemoOptions {
            spike: true,
            drop_burst: 5,
            hand_glitch: true,
        },
        DemoOptions::default(),
    ];
    for (i, o) in options.iter().enumerate() {
        let (d, t) = generate_demo(&task, &model, &s, &mut rng, &format!("d{i}"), *o);
        demos.push(d);
        truth.push(t);
    }
    let durations: Vec<f64> = demos.iter().map(|d| d.duration()).collect();
    let (lo, hi) = durations
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
    assert!(hi / lo > 1.15, "durations {durations:?}");
    let set = pbd_learn::synth::DemoSet {
        demos,
        truth,
        task,
        seed: 99,
    };
    let l = run(&set);
    assert!(
        l.observed.iter().map(|o| o.outliers).sum::<usize>() >= 2,
        "spikes removed"
    );
    assert_eq!(labels(&l), TASK_LABELS.to_vec());
    assert!(averaging_ratio(&set, &l) <= 0.6);
    assert!(seg_error(&set, &l) <= 0.2);
    // a spike survives nowhere: the nominal stays within 3 cm of the task path
    let (_, canon, _) = set.task.canonical(100.0);
    let path = PathRef::new(&arms_of(&canon));
    assert!(coop_rmse(&path, &l.smoothed.coop) < 0.01);
}

#[test]
fn skill_file_round_trips_and_reports_centimetre_insertion_errors() {
    let set = generate(5, &SynthSettings::default());
    let l = run(&set);
    let text = l.skill.to_json();
    let back = Skill::from_json(&text).unwrap();
    assert!(back.to_json() == text, "JSON round trip changed the skill");
    assert!(back.dmp == l.skill.dmp && back.segments == l.skill.segments);
    assert!(back.refinement.nu.is_none() && back.refinement.cycles == 0);
    assert_eq!(back.gripper.len(), 1);
    assert_eq!(back.gripper[0].t, back.segments[4].t_start);
    // the parts are joined from the relative insertion's end to the release
    assert_eq!(back.segments[1].label, "relative insertion");
    assert_eq!(
        back.joined_phases(),
        Some((back.segments[1].x_end, back.gripper[0].x))
    );
    let mut no_release = back.clone();
    no_release.gripper.clear();
    assert_eq!(
        no_release.joined_phases(),
        Some((back.segments[1].x_end, back.dmp.final_phase()))
    );
    let mut no_insertion = back.clone();
    no_insertion
        .segments
        .retain(|s| s.label != "relative insertion");
    assert_eq!(no_insertion.joined_phases(), None);
    // the absolute insertion's phases, by its label
    assert_eq!(back.segments[3].label, "absolute insertion");
    assert_eq!(
        back.absolute_insertion_phases(),
        Some((back.segments[3].x_start, back.segments[3].x_end))
    );
    assert_eq!(
        no_insertion.absolute_insertion_phases(),
        back.absolute_insertion_phases()
    );
    assert_eq!(back.spread.phase.len(), back.spread.p_a.len());
    assert!(back.dmp.reverse().first.first.goal() != back.dmp.forward().first.first.goal());
    let e = evaluate(&back, &set.truth_file(&SynthSettings::default())).unwrap();
    assert!(e.labels_match);
    let rel = e.insertion.relative_insertion.unwrap();
    let abs = e.insertion.absolute_insertion.unwrap();
    // positions: millimetres to a few centimetres (what refinement fixes), never decimetres
    assert!(
        rel.relative_position < 0.05 && abs.absolute_position < 0.05,
        "{rel:?} {abs:?}"
    );
}

#[test]
fn unknown_skill_version_and_malformed_skill_are_typed_errors() {
    let set = generate(
        6,
        &SynthSettings {
            n_demos: 2,
            ..Default::default()
        },
    );
    let l = run(&set);
    let text = l
        .skill
        .to_json()
        .replacen("\"format_version\": 1", "\"format_version\": 7", 1);
    match Skill::from_json(&text) {
        Err(pbd_learn::LearnError::FormatVersion {
            found: 7,
            supported: 1,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Skill::from_json("{}"),
        Err(pbd_learn::LearnError::Skill(_))
    ));
    assert!(matches!(
        Skill::from_json("not json"),
        Err(pbd_learn::LearnError::Skill(_))
    ));
    // loose content: each refused, the message naming the field
    let good: serde_json::Value = serde_json::from_str(&l.skill.to_json()).unwrap();
    assert!(Skill::from_json(&good.to_string()).is_ok());
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit); 6] = [
        ("surprise", |v| v["surprise"] = 1.into()),
        ("surprise", |v| v["dmp"]["settings"]["surprise"] = 1.into()),
        ("initial_configuration.q", |v| {
            v["initial_configuration"]["q"]
                .as_array_mut()
                .unwrap()
                .pop();
        }),
        ("segments[0]", |v| v["segments"][0]["t_end"] = (-1.0).into()),
        ("spread", |v| {
            v["spread"]["q_a"].as_array_mut().unwrap().pop();
        }),
        ("gripper[0]", |v| {
            v["gripper"][0]["action"] = "squeeze".into()
        }),
    ];
    for (field, edit) in edits {
        let mut v = good.clone();
        edit(&mut v);
        let e = Skill::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}

#[test]
fn tiny_demos_give_a_typed_error_or_a_skill_never_a_panic() {
    let mut set = generate(
        8,
        &SynthSettings {
            n_demos: 2,
            ..Default::default()
        },
    );
    let model = pbd_learn::embedded::default_model().unwrap();
    for keep in [2usize, 3, 5] {
        for d in set.demos.iter_mut() {
            d.truncate(keep);
        }
        let r = learn(
            &set.demos,
            &LearnSettings::default(),
            &ConfigSettings::default(),
            &model,
            "t",
            &mut |_, _, _| {},
        );
        if let Ok(l) = r {
            assert!(!l.skill.segments.is_empty());
        }
    }
}

#[test]
fn fewer_than_two_demos_is_refused() {
    let set = generate(
        7,
        &SynthSettings {
            n_demos: 1,
            ..Default::default()
        },
    );
    let model = pbd_learn::embedded::default_model().unwrap();
    let r = learn(
        &set.demos,
        &LearnSettings::default(),
        &ConfigSettings::default(),
        &model,
        "t",
        &mut |_, _, _| {},
    );
    assert!(matches!(
        r,
        Err(pbd_learn::LearnError::TooFewDemos { got: 1, min: 2 })
    ));
}
