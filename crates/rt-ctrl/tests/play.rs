//! Play mode around the Rust dynamics (no plant process): from a posture away from the skill's
//! initial configuration the robot moves there (joint space, bounded speed), then plays the
//! skill with its learned `nu(x)` times the operator's `nu_scale`, the stiffness of eq. 33-34
//! from the learned environment stiffness and the `W_a` schedule, allocation-free. A skill
//! without refinement data plays with `nu = 1`, `K = kappa`, `W_a = I` and a warning; a skill
//! for another robot is refused with the joints named. The played speed keeps the posture path
//! within a share of the joint velocity limits, slows down around the onset of a sustained
//! learned contact, and waits for a robot that lags its reference.

use nalgebra::Vector3;
use pbd_dmp::{DmpSettings, PhaseSignal};
use pbd_dualarm::{Data, Model};
use pbd_learn::Skill;
use pbd_rt_ctrl::config::Config;
use pbd_rt_ctrl::controller::{Controller, ControllerError, Events, DEFAULT_URDF, WIRE_JOINTS};
use pbd_rt_ctrl::logger::{EventKind, ReferenceSample};
use pbd_rt_ctrl::wire::{PlantCommand, MAX_JOINTS};

mod common;
use common::{counted, repo, Counting, MiniPlant, DT};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn model() -> Model {
    Model::from_urdf_str(DEFAULT_URDF, "left_tcp", "right_tcp")
        .unwrap()
        .with_armature(0.01)
        .unwrap()
}

fn lfo_skill(model: &Model) -> Skill {
    let demos = pbd_learn::read_demo_dir(&repo("data/demos")).unwrap();
    pbd_learn::learn(
        &demos,
        &pbd_learn::pipeline::LearnSettings::default(),
        &pbd_learn::config::ConfigSettings::default(),
        model,
        "bimanual_lwr4",
        &mut |_, _, _| {},
    )
    .unwrap()
    .skill
}

fn write(skill: &Skill, name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("pbd-play-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    skill.save(&path).unwrap();
    path.display().to_string()
}

/// What a run of the controller around the mini plant gave.
struct Run {
    refs: Vec<ReferenceSample>,
    /// (tick, kind, value)
    events: Vec<(usize, EventKind, f64)>,
    /// Allocations made on the ticks.
    allocs: usize,
    /// Largest joint speed per tick [rad/s].
    speed: Vec<f64>,
}

/// Runs `ticks` ticks from `q0` (wire order), calling `every` after each tick.
fn run(
    ctrl: &mut Controller,
    model: &Model,
    q0: &[f64; MAX_JOINTS],
    ticks: usize,
    every: impl FnMut(usize, &mut Controller, &mut Events),
) -> Run {
    run_pushed(ctrl, model, q0, ticks, [Vector3::zeros(); 2], every)
}

/// [`run`] with the constant forces `push` [N, world frame] on the two hands.
fn run_pushed(
    ctrl: &mut Controller,
    model: &Model,
    q0: &[f64; MAX_JOINTS],
    ticks: usize,
    push: [Vector3<f64>; 2],
    mut every: impl FnMut(usize, &mut Controller, &mut Events),
) -> Run {
    let perm: Vec<usize> = WIRE_JOINTS
        .iter()
        .map(|n| model.joint_index(n).unwrap())
        .collect();
    let mut q = vec![0.0; model.nv()];
    for i in 0..perm.len() {
        q[perm[i]] = q0[i];
    }
    let mut plant = MiniPlant {
        data: Data::new(model),
        perm,
        qd: vec![0.0; model.nv()],
        q,
        model: model.clone(),
    };
    let (mut cmd, mut reference, mut events) = (
        PlantCommand::default(),
        ReferenceSample::default(),
        Events::default(),
    );
    let (mut refs, mut evs, mut allocs, mut speed) = (Vec::new(), Vec::new(), 0, Vec::new());
    for k in 0..ticks {
        let st = plant.state(k as u64);
        speed.push(st.qdot.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        let (_, a) = counted(|| ctrl.tick(&st, &mut cmd, &mut reference, &mut events));
        allocs += a;
        every(k, ctrl, &mut events);
        evs.extend(events.iter().map(|(kind, v)| (k, kind, v)));
        events.clear();
        refs.push(reference);
        plant.step(&cmd, &push);
    }
    Run {
        refs,
        events: evs,
        allocs,
        speed,
    }
}

fn start_q(skill: &Skill) -> [f64; MAX_JOINTS] {
    let ic = &skill.initial_configuration;
    std::array::from_fn(|i| {
        WIRE_JOINTS.get(i).map_or(0.0, |w| {
            let k = ic.joint_names.iter().position(|n| n == w).unwrap();
            ic.q[k]
        })
    })
}

#[test]
fn moves_to_the_start_then_plays_with_learned_speed_stiffness_and_w_a() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let settings = *skill.dmp.settings();
    // a refinement with constant profiles the outcome can be checked against (eq. 33-34):
    // Sigma_a = (0, 2000, 0) (stiffer than kappa: the floor), Sigma_r = (900, 0, 300)
    skill.refinement.nu = Some(PhaseSignal::constant(&settings, &[1.2]).unwrap());
    skill.refinement.stiffness =
        Some(PhaseSignal::constant(&settings, &[0.0, 2000.0, 0.0, 900.0, 0.0, 300.0]).unwrap());
    skill.refinement.w_a = Some(PhaseSignal::constant(&settings, &[0.5; 6]).unwrap());
    let path = write(&skill, "refined.json");
    // velocity_fraction 0.8: this test's skill stays below the velocity limit there (the
    // default 0.6 caps it; `the_played_speed_keeps_the_posture_path_within_the_velocity_limits`
    // tests the limit)
    let text = format!(
        "mode = \"play\"\n[play]\nskill = {path:?}\nmove_speed = 0.5\nmove_min_s = 0.2\nsettle_s = 0.1\nnu_scale = 0.75\nnu_min = 1.0\nvelocity_fraction = 0.8\n"
    );
    let cfg = Config::from_toml(&text, "test").unwrap();
    let mut ctrl = Controller::new(&cfg).unwrap();
    assert!(ctrl.warnings.is_empty(), "{:?}", ctrl.warnings);
    let goal = start_q(&skill);
    // 0.3 rad away on two joints: a minimum-jerk move of 1.875 * 0.3 / 0.5 = 1.125 s
    let mut q0 = goal;
    q0[2] += 0.3;
    q0[10] -= 0.2;
    let ticks = (1.6 / DT) as usize;
    let Run {
        refs,
        events,
        allocs,
        speed,
    } = run(&mut ctrl, &model, &q0, ticks, |k, ctrl, ev| {
        // the operator slows the playback down at 1.4 s; out-of-range scales are refused
        if k == (1.4 / DT) as usize {
            assert!(!ctrl.set_nu_scale(0.0, ev) && !ctrl.set_nu_scale(f64::NAN, ev));
            assert!(!ctrl.set_nu_scale(4.5, ev));
            assert!(ctrl.set_nu_scale(0.25, ev));
        }
    });
    assert_eq!(allocs, 0, "the play tick allocates on the loop thread");
    let started = events
        .iter()
        .find(|e| e.1 == EventKind::PlayStarted)
        .expect("the skill started");
    let move_s = started.2;
    assert!((move_s - 1.125).abs() < 1e-9, "move time {move_s}");
    // the skill starts on the tick that completes move time + settle
    assert_eq!(started.0 + 1, ((move_s + 0.1) / DT).round() as usize);
    let peak = speed[..started.0].iter().fold(0.0f64, |m, v| m.max(*v));
    assert!(
        peak <= 0.5 * 1.1,
        "peak joint speed {peak} rad/s of the move"
    );
    assert!(peak >= 0.5 * 0.8, "the move used its speed: {peak}");
    let r = refs[started.0 + 200];
    assert!(r.phase < 1.0);
    // nu = nu(x) * nu_scale = 1.2 * 0.75, later 1.2 * 0.25 (below the velocity limit)
    assert!((r.nu - 0.9).abs() < 1e-9, "nu {}", r.nu);
    assert!((refs[ticks - 1].nu - 0.3).abs() < 1e-9);
    assert!(events
        .iter()
        .any(|e| e.1 == EventKind::NuScale && e.2 == 0.25));
    // eq. 33-34: K = max(kappa - Sigma, floor), rotations at k_rot
    let k = r.stiffness;
    for (i, want) in [
        (0, 1000.0),
        (1, 100.0),
        (2, 1000.0),
        (6, 100.0),
        (7, 1000.0),
        (8, 700.0),
    ] {
        assert!(
            (k[i] - want).abs() < 1e-9,
            "K[{i}] = {} (want {want})",
            k[i]
        );
    }
    assert_eq!(k[3], 60.0);
    assert_eq!(k[9], 60.0);
    assert!(r.w_a.iter().all(|w| (w - 0.5).abs() < 1e-12), "{:?}", r.w_a);
    let sigma = [0.0, 2000.0, 0.0, 900.0, 0.0, 300.0];
    assert!(
        r.sigma.iter().zip(sigma).all(|(a, b)| (a - b).abs() < 1e-9),
        "{:?}",
        r.sigma
    );
    // the status
    let st = ctrl.play_status().unwrap();
    assert_eq!(st.stage.name(), "skill");
    assert!((st.move_s - move_s).abs() < 1e-12 && st.skill_start > 0.0);
}

#[test]
fn unrefined_skill_plays_plainly_with_a_warning_and_foreign_skill_is_refused() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let path = write(&skill, "lfo.json");
    // velocity_fraction 0.8: nu = 1 exactly needs the posture path below the velocity limit
    let text = format!(
        "mode = \"play\"\n[play]\nskill = {path:?}\nmove_min_s = 0.2\nsettle_s = 0.0\nvelocity_fraction = 0.8\n[gains]\nk_posture = 6.0\n"
    );
    let cfg = Config::from_toml(&text, "test").unwrap();
    let mut ctrl = Controller::new(&cfg).unwrap();
    assert_eq!(ctrl.warnings.len(), 1, "{:?}", ctrl.warnings);
    assert!(ctrl.warnings[0].contains("nu = 1, K = kappa, W_a = I"));
    let Run { refs, allocs, .. } = run(
        &mut ctrl,
        &model,
        &start_q(&skill),
        (0.6 / DT) as usize,
        |_, _, _| {},
    );
    assert_eq!(allocs, 0);
    let r = refs.last().unwrap();
    assert!(r.phase < 1.0 && r.nu == 1.0 && r.w_a == [1.0; 6]);
    assert_eq!((r.stiffness[0], r.stiffness[8]), (1000.0, 1000.0));

    // another robot: a joint renamed
    let renamed = std::mem::replace(
        &mut skill.initial_configuration.joint_names[3],
        "elbow".into(),
    );
    let path = write(&skill, "foreign.json");
    let cfg =
        Config::from_toml(&format!("mode = \"play\"\n[play]\nskill = {path:?}\n"), "t").unwrap();
    match Controller::new(&cfg) {
        Err(e @ ControllerError::Play { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("another robot") && msg.contains("elbow"),
                "{msg}"
            );
            assert!(
                msg.contains(&renamed),
                "{msg} (names the missing {renamed})"
            );
        }
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("a skill for another robot was accepted"),
    }
    // bad play settings are typed configuration errors naming the field
    for (bad, field) in [
        ("nu_scale = 0.0", "play.nu_scale"),
        ("floor = 2000.0", "play.floor"),
        (
            "force_gain = [0,0,0,0,0,0,0,0,0,0,0,-1]",
            "play.force_gain[11]",
        ),
        ("move_speed = 9.0", "play.move_speed"),
        ("velocity_fraction = 0.0", "play.velocity_fraction"),
        ("k_posture = -1.0", "play.k_posture"),
    ] {
        let e = Config::from_toml(&format!("[play]\n{bad}\n"), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{bad}: {e}");
    }
    assert!(Config::from_toml("mode = \"play\"\n", "t")
        .unwrap_err()
        .to_string()
        .contains("play.skill"));
}

/// A learned `Sigma(x)` of 900 N/m along x of the absolute and/or the relative task
/// (`[absolute, relative]`) between phases 0.93 and 0.97, 0 elsewhere on 0.9..1 (fitted, so
/// smooth steps).
fn sigma_step(settings: &DmpSettings, tasks: [bool; 2]) -> PhaseSignal {
    let phases: Vec<f64> = (0..200).map(|k| 0.9 + 0.1 * k as f64 / 199.0).collect();
    let values: Vec<f64> = phases
        .iter()
        .flat_map(|&x| {
            let s = if (0.93..0.97).contains(&x) {
                900.0
            } else {
                0.0
            };
            let on = tasks.map(|t| if t { s } else { 0.0 });
            [on[0], 0.0, 0.0, on[1], 0.0, 0.0]
        })
        .collect();
    PhaseSignal::fit(settings, &phases, &values, 6).unwrap()
}

#[test]
fn adapted_stiffness_drops_with_eq_34_and_rises_through_its_filter() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let settings = *skill.dmp.settings();
    // Sigma_r,x: 900 N/m between phases 0.97 and 0.93, 0 before and after (fitted, so smooth
    // steps): K_r,x = kappa - Sigma drops, then rises again
    skill.refinement.stiffness = Some(sigma_step(&settings, [false, true]));
    let path = write(&skill, "step.json");
    // at the phase only (no lead): the filter alone shapes K
    let k_rx = |filter: f64| {
        let text = format!(
            "mode = \"play\"\n[play]\nskill = {path:?}\nmove_min_s = 0.2\nsettle_s = 0.0\nstiffness_filter_s = {filter}\nstiffness_lead_s = [0.0, 0.0]\n"
        );
        let mut ctrl = Controller::new(&Config::from_toml(&text, "test").unwrap()).unwrap();
        let q = start_q(&skill);
        let run = run(&mut ctrl, &model, &q, (1.6 / DT) as usize, |_, _, _| {});
        assert_eq!(run.allocs, 0);
        run.refs
            .iter()
            .map(|r| (r.phase, r.stiffness[6]))
            .collect::<Vec<_>>()
    };
    let (raw, filtered) = (k_rx(0.0), k_rx(0.2));
    // the phase is the same (the stiffness does not drive it)
    assert!(raw.iter().zip(&filtered).all(|(r, f)| r.0 == f.0));
    let drop = raw
        .iter()
        .position(|(x, k)| *x < 1.0 && *k < 500.0)
        .expect("eq. 34 lowered K_r,x");
    let rise = drop
        + raw[drop..]
            .iter()
            .position(|(_, k)| *k > 900.0)
            .expect("eq. 34 raised K_r,x again");
    // the drop follows eq. 34 at once, the rise lags by exactly a first-order filter of
    // 0.2 s (the same phases, so the same targets)
    assert_eq!(filtered[drop].1, raw[drop].1);
    let a = DT / 0.2;
    let start = raw.iter().position(|(x, _)| *x < 1.0).unwrap();
    let mut f = raw[start].1;
    let mut lag: f64 = 0.0;
    for k in start + 1..raw.len() {
        f = if raw[k].1 < f {
            raw[k].1
        } else {
            f + a * (raw[k].1 - f)
        };
        assert!(
            (filtered[k].1 - f).abs() < 1e-6,
            "tick {k}: {} vs {f}",
            filtered[k].1
        );
        lag = lag.max(raw[k].1 - filtered[k].1);
    }
    assert!(
        lag > 100.0,
        "the rise after tick {rise} lagged by {lag} N/m"
    );
}

#[test]
fn a_stiffness_lead_lowers_k_that_much_nominal_time_earlier_per_task() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let settings = *skill.dmp.settings();
    // Sigma_a,x and Sigma_r,x: 900 N/m between phases 0.93 and 0.97, 0 before and after
    skill.refinement.stiffness = Some(sigma_step(&settings, [true, true]));
    let path = write(&skill, "lead.json");
    let (tau, alpha) = (skill.dmp.tau(), settings.alpha_x);
    let time = |x: f64| tau / alpha * (1.0 / x).ln();
    // per run: the phase at which K_a,x and K_r,x first drop below 500 N/m
    let drops = |lead: [f64; 2]| {
        let text = format!(
            "mode = \"play\"\n[play]\nskill = {path:?}\nmove_min_s = 0.2\nsettle_s = 0.0\nstiffness_lead_s = {lead:?}\n"
        );
        let mut ctrl = Controller::new(&Config::from_toml(&text, "test").unwrap()).unwrap();
        let run = run(
            &mut ctrl,
            &model,
            &start_q(&skill),
            (1.6 / DT) as usize,
            |_, _, _| {},
        );
        assert_eq!(run.allocs, 0);
        let drop = |axis: usize| {
            run.refs
                .iter()
                .find(|r| r.phase < 1.0 && r.stiffness[axis] < 500.0)
                .map(|r| r.phase)
                .expect("eq. 34 lowered K")
        };
        (drop(0), drop(6))
    };
    let (a0, r0) = drops([0.0, 0.0]);
    let lead = 0.5 * time(r0);
    let (a1, r1) = drops([0.0, lead]);
    // the absolute task reads Sigma at the phase: unchanged
    assert_eq!(a1, a0);
    // the relative one drops `lead` of nominal time earlier, to the resolution of the
    // phases it reads ahead (lead / 8) and a tick
    let earlier = time(r0) - time(r1);
    println!("K_r,x drops {earlier:.4} s of nominal time earlier with a lead of {lead:.4} s");
    assert!(
        earlier <= lead + 1e-3 && earlier >= lead * 7.0 / 8.0 - 1e-3,
        "{earlier} for a lead of {lead}"
    );
    // bounds are typed configuration errors naming the task
    let e = Config::from_toml("[play]\nstiffness_lead_s = [0.0, 3.0]\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("play.stiffness_lead_s[1]"), "{e}");
}

#[test]
fn the_played_speed_keeps_the_posture_path_within_the_velocity_limits() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let settings = *skill.dmp.settings();
    // the operator wants three times the demonstration's speed everywhere
    skill.refinement.nu = Some(PhaseSignal::constant(&settings, &[3.0]).unwrap());
    let path = write(&skill, "fast.json");
    let fraction = 0.5;
    let text = format!(
        "mode = \"play\"\n[play]\nskill = {path:?}\nmove_min_s = 0.2\nsettle_s = 0.0\nvelocity_fraction = {fraction}\n"
    );
    let mut ctrl = Controller::new(&Config::from_toml(&text, "test").unwrap()).unwrap();
    // the oracle: on each stretch of the posture path, nu may be at most
    // fraction * min_j v_j dt / |dq_j| with dt the nominal time between its phases (eq. 10)
    let ic = &skill.initial_configuration;
    let v: Vec<f64> = ic
        .joint_names
        .iter()
        .map(|n| model.joints[model.joint_index(n).unwrap()].velocity)
        .collect();
    let (tau, alpha) = (skill.dmp.tau(), settings.alpha_x);
    let time = |x: f64| tau / alpha * (1.0 / x).ln();
    let bound = |x: f64| {
        let k = ic
            .posture_phases
            .iter()
            .position(|p| *p <= x)
            .unwrap_or(1)
            .max(1);
        let dt = time(ic.posture_phases[k]) - time(ic.posture_phases[k - 1]);
        (0..v.len())
            .map(|j| fraction * v[j] * dt / (ic.posture[k][j] - ic.posture[k - 1][j]).abs())
            .fold(f64::INFINITY, f64::min)
    };
    let q = start_q(&skill);
    let run = run(&mut ctrl, &model, &q, (4.0 / DT) as usize, |_, _, _| {});
    assert_eq!(run.allocs, 0);
    let played: Vec<(f64, f64)> = run
        .refs
        .iter()
        .filter(|r| r.phase < 1.0)
        .map(|r| (r.phase, r.nu))
        .collect();
    assert!(played.len() > 1000);
    let mut limited = 0;
    // a tick's nu is chosen at the phase the tick starts from (the previous sample's)
    for w in played.windows(2) {
        let (x, nu) = (w[0].0, w[1].1);
        assert!(
            nu <= bound(x) + 1e-9,
            "nu {nu} at phase {x} above {}",
            bound(x)
        );
        assert!(nu <= 3.0 + 1e-12);
        limited += usize::from(nu < 3.0 - 1e-9);
    }
    assert!(limited > 100, "the limit never acted ({limited} ticks)");
    // no step in the speed: the limit changes by at most JOINT_SPEED_SLEW per nominal second
    let jump = played
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .fold(0.0f64, f64::max);
    assert!(jump < 0.01, "nu jumped by {jump} in one tick");
}

/// A learned `Sigma_r,x` of 3000 N/m over each of the phase stretches `on` (descending pairs),
/// 0 elsewhere on 0.4..1 (fitted, so smooth steps).
fn sigma_stretches(settings: &DmpSettings, on: &[(f64, f64)]) -> PhaseSignal {
    let phases: Vec<f64> = (0..400).map(|k| 0.4 + 0.6 * k as f64 / 399.0).collect();
    let values: Vec<f64> = phases
        .iter()
        .flat_map(|&x| {
            let s = if on.iter().any(|(hi, lo)| (*lo..*hi).contains(&x)) {
                3000.0
            } else {
                0.0
            };
            [0.0, 0.0, 0.0, s, 0.0, 0.0]
        })
        .collect();
    PhaseSignal::fit(settings, &phases, &values, 6).unwrap()
}

#[test]
fn the_speed_is_capped_around_the_onset_of_a_tasks_first_sustained_learned_contact_only() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let settings = *skill.dmp.settings();
    skill.refinement.nu = Some(PhaseSignal::constant(&settings, &[1.0]).unwrap());
    // a burst of 0.11 s of nominal time at phases 0.95-0.93 (the estimator reading a push: no
    // contact), a sustained contact of 0.7 s from phase 0.85 on, and a second one of 0.9 s
    // from phase 0.66 on (the parts already joined, their stiffness read again: no cap)
    skill.refinement.stiffness = Some(sigma_stretches(
        &settings,
        &[(0.95, 0.93), (0.85, 0.74), (0.66, 0.55)],
    ));
    let path = write(&skill, "contact.json");
    let (tau, alpha) = (skill.dmp.tau(), settings.alpha_x);
    let time = |x: f64| tau / alpha * (1.0 / x).ln();
    let (lead, after, cap) = (0.2, 0.3, 0.5);
    // velocity_fraction 0.8: nu = 1 needs the posture path below the velocity limit
    let played = |contact_s: f64| {
        let text = format!(
            "mode = \"play\"\n[play]\nskill = {path:?}\nmove_min_s = 0.2\nsettle_s = 0.0\nnu_min = 1.0\nvelocity_fraction = 0.8\nstiffness_lead_s = [0.0, {lead}]\ncontact_nu = [4.0, {cap}]\ncontact_s = {contact_s}\n"
        );
        let mut ctrl = Controller::new(&Config::from_toml(&text, "test").unwrap()).unwrap();
        let run = run(
            &mut ctrl,
            &model,
            &start_q(&skill),
            (4.4 / DT) as usize,
            |_, _, _| {},
        );
        assert_eq!(run.allocs, 0);
        run.refs
            .iter()
            .filter(|r| r.phase < 1.0)
            .map(|r| (time(r.phase), r.nu))
            .collect::<Vec<_>>()
    };
    let (capped, free) = (played(after), played(0.0));
    // without the cap, nu = 1 throughout
    assert!(free.iter().all(|(_, nu)| (nu - 1.0).abs() < 1e-9));
    // the onset is found at a posture sample (up to their largest spacing in nominal time)
    // of the fitted step (sharp to 0.1 s); the limit reaches the cap from 1 within
    // (1 - cap) / CONTACT_SPEED_FALL (4 per nominal second) before the window and leaves it
    // within (1 - cap) / CONTACT_SPEED_RISE (2 per nominal second) after it
    let phases = &skill.initial_configuration.posture_phases;
    let gap = phases
        .windows(2)
        .map(|w| time(w[1]) - time(w[0]))
        .fold(0.0f64, f64::max);
    let (margin, fall_s, rise_s) = (gap + 0.1, (1.0 - cap) / 4.0, (1.0 - cap) / 2.0);
    let onset = time(0.85);
    let (from, to) = (onset - lead, onset + after);
    let mut inside = 0;
    for &(t, nu) in &capped {
        if t > from + margin && t < to - margin {
            assert!(
                nu <= cap + 1e-9,
                "nu {nu} at {t:.3} s, inside the window {from:.3}..{to:.3}"
            );
            inside += 1;
        } else if t < from - margin - fall_s || t > to + margin + rise_s {
            assert!(
                (nu - 1.0).abs() < 1e-9,
                "nu {nu} at {t:.3} s, outside the window"
            );
        }
    }
    assert!(
        capped.last().unwrap().0 > time(0.58),
        "the run ends before the second contact's window would end"
    );
    assert!(inside > 300, "{inside} ticks inside the window");
    // it falls towards the cap faster than it rises after it: per nominal second at most
    // CONTACT_SPEED_FALL (4) and CONTACT_SPEED_RISE (2; 5 % for the limit's interpolation
    // being linear in phase, not in time)
    let slopes: Vec<f64> = capped
        .windows(2)
        .filter(|w| w[1].0 > w[0].0)
        .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
        .collect();
    let fall = -slopes.iter().copied().fold(0.0f64, f64::min);
    let rise = slopes.iter().copied().fold(0.0f64, f64::max);
    assert!(fall > 2.5 && fall < 4.0 * 1.05, "fell at {fall} per second");
    assert!(rise > 1.0 && rise < 2.0 * 1.05, "rose at {rise} per second");
    // no step in the speed
    let jump = capped
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .fold(0.0f64, f64::max);
    assert!(jump < 0.01, "nu jumped by {jump} in one tick");
    // bounds are typed configuration errors naming the task
    let e = Config::from_toml("[play]\ncontact_nu = [0.0, 0.8]\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("play.contact_nu[0]"), "{e}");
    let e = Config::from_toml("[play]\ncontact_s = 6.0\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("play.contact_s"), "{e}");
}

#[test]
fn the_phase_waits_for_a_robot_that_lags_its_reference() {
    let model = model();
    let mut skill = lfo_skill(&model);
    let settings = *skill.dmp.settings();
    // nu(x) = 0.5, below the posture path's speed limit everywhere
    skill.refinement.nu = Some(PhaseSignal::constant(&settings, &[0.5]).unwrap());
    let path = write(&skill, "wait.json");
    let (free, stop) = (0.001, 0.05);
    // a push of 15 N on the left hand holds it off its reference
    let push = [Vector3::new(0.0, 0.0, 15.0), Vector3::zeros()];
    let played = |wait: [f64; 2]| {
        let text = format!(
            "mode = \"play\"\n[play]\nskill = {path:?}\nmove_min_s = 0.2\nsettle_s = 0.0\nnu_min = 0.05\nwait_lag_m = {wait:?}\n"
        );
        let mut ctrl = Controller::new(&Config::from_toml(&text, "test").unwrap()).unwrap();
        let run = run_pushed(
            &mut ctrl,
            &model,
            &start_q(&skill),
            (2.0 / DT) as usize,
            push,
            |_, _, _| {},
        );
        assert_eq!(run.allocs, 0);
        run.refs
    };
    let (waited, free_run) = (played([free, stop]), played([1.0, 2.0]));
    // the oracle: each tick's nu is nu(x) times the share of the last tick's lag (the larger
    // hand's position error), 1 below `free`, WAIT_SHARE_MIN (0.1) at `stop` and beyond
    let share = |lag: f64| ((stop - lag) / (stop - free)).clamp(0.1, 1.0);
    let mut slowed = 0;
    for w in waited.windows(2).filter(|w| w[0].phase < 1.0) {
        let want = 0.5 * share(w[0].tracking_error);
        assert!(
            (w[1].nu - want).abs() < 1e-12,
            "nu {} at lag {} (want {want})",
            w[1].nu,
            w[0].tracking_error
        );
        slowed += usize::from(w[1].nu < 0.5 - 1e-3);
    }
    assert!(
        slowed > 1000,
        "the lag slowed the phase on {slowed} ticks only"
    );
    // without the wait the phase runs on at nu(x)
    assert!(free_run
        .iter()
        .filter(|r| r.phase < 1.0)
        .all(|r| (r.nu - 0.5).abs() < 1e-12));
    let (a, b) = (waited.last().unwrap(), free_run.last().unwrap());
    assert!(a.phase > b.phase + 1e-3, "phase {} vs {}", a.phase, b.phase);
    // bounds are typed configuration errors
    let e = Config::from_toml("[play]\nwait_lag_m = [0.05, 0.05]\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("play.wait_lag_m[1]"), "{e}");
    let e = Config::from_toml("[play]\nwait_lag_m = [0.0, 0.05]\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("play.wait_lag_m[0]"), "{e}");
}
