//! The command path under bad input (issue "safety under bad input"): a value that would make a
//! torque non-finite is refused where it enters (the scenario, a script segment), and if a
//! non-finite torque is computed anyway it is never sent: a `CommandFault` event and a latched
//! safe hold with finite torques, which a mode that faults on every tick cannot leave.

use pbd_dualarm::{Data, Model};
use pbd_rt_ctrl::config::{Config, Mode, DEFAULT_HOME};
use pbd_rt_ctrl::controller::{Controller, Events, DEFAULT_URDF, WIRE_JOINTS};
use pbd_rt_ctrl::logger::{EventKind, ReferenceSample};
use pbd_rt_ctrl::wire::{mode, PlantCommand, MAX_JOINTS};

mod common;
use common::MiniPlant;

#[test]
fn non_finite_or_out_of_range_settings_are_refused_naming_them() {
    for (text, field) in [
        (
            "[payload]\nleft_com = [nan, 0.0, 0.0]\n",
            "payload.left_com",
        ),
        (
            "[payload]\nright_com = [0.0, 2.0, 0.0]\n",
            "payload.right_com",
        ),
        ("[payload]\nleft_mass = 80.0\n", "payload.left_mass"),
        (
            "[[script]]\nname = \"a\"\nduration = 1.0\nleft_com = [0.0, inf, 0.0]\n",
            "script[0].left_com",
        ),
        (
            "[[script]]\nname = \"a\"\nduration = 1.0\nk_pos = -100.0\n",
            "script[0].k_pos",
        ),
        (
            "[[script]]\nname = \"a\"\nduration = 1.0\nk_rot = nan\n",
            "script[0].k_rot",
        ),
        (
            "[[script]]\nname = \"a\"\nduration = 1.0\npayload_mass = [0.1, -1.0]\n",
            "script[0].payload_mass[1]",
        ),
        ("[teach]\nzeta_joined = 1.5\n", "teach.zeta_joined"),
        ("[teach]\nzeta_joined = nan\n", "teach.zeta_joined"),
        ("[teach]\nrecord_window_s = 6.0\n", "teach.record_window_s"),
        ("[teach]\ncatch_up_across = 1.5\n", "teach.catch_up_across"),
        ("[log]\ncapacity = 0\n", "log.capacity"),
        ("[log]\ncapacity = 4611686018427387904\n", "log.capacity"),
    ] {
        let e = Config::from_toml(text, "t").unwrap_err().to_string();
        assert!(e.contains(field), "{text}: {e}");
    }
}

fn plant(model: &Model, q: &[f64; MAX_JOINTS]) -> MiniPlant {
    let perm: Vec<usize> = WIRE_JOINTS
        .iter()
        .map(|n| model.joint_index(n).unwrap())
        .collect();
    let mut mq = vec![0.0; model.nv()];
    for i in 0..perm.len() {
        mq[perm[i]] = q[i];
    }
    MiniPlant {
        data: Data::new(model),
        perm,
        qd: vec![0.0; model.nv()],
        q: mq,
        model: model.clone(),
    }
}

#[test]
fn a_non_finite_torque_is_never_sent_and_latches_safe_hold() {
    let model = Model::from_urdf_str(DEFAULT_URDF, "left_tcp", "right_tcp")
        .unwrap()
        .with_armature(0.01)
        .unwrap();
    // a configuration that validation would refuse, built directly (as a library user could)
    let mut bad = Config {
        mode: Mode::Hold,
        ..Config::default()
    };
    bad.payload.left_mass = 0.15;
    bad.payload.left_com = [f64::NAN, 0.0, 0.0];
    let mut good = bad.clone();
    good.payload.left_com = [0.04, 0.0, 0.0];
    good.payload.left_mass = 0.0;
    let mut ctrl = Controller::new(&bad).unwrap();
    let mut healthy = Controller::new(&good).unwrap();
    let home: [f64; MAX_JOINTS] =
        std::array::from_fn(|i| DEFAULT_HOME.get(i).copied().unwrap_or(0.0));
    let p = plant(&model, &home);
    let (first, cmd) = run(&mut ctrl, &p, 0, 100);
    let faults: Vec<_> = first
        .iter()
        .filter(|e| e.1 == EventKind::CommandFault)
        .collect();
    // the first tick: the fault (the left payload's torque is NaN), safe hold at once
    assert_eq!(faults.len(), 1, "{first:?}");
    assert_eq!(faults[0].0, 0);
    assert!(first.iter().any(|e| e.1 == EventKind::SafeHold && e.0 == 0));
    // 100 healthy states (past recover_ticks = 20) and still in safe hold: latched
    assert!(ctrl.in_safe_hold());
    assert!(!first.iter().any(|e| e.1 == EventKind::Recovered));
    assert_eq!(cmd.mode, mode::HOLD);
    // the hold compensates gravity (without the faulty payload): the torques of a healthy
    // controller holding the same posture without payload
    let (_, held) = run(&mut ctrl, &p, 100, 1);
    let (_, reference) = run(&mut healthy, &p, 100, 1);
    let gravity = reference.tau.iter().map(|t| t.abs()).fold(0.0, f64::max);
    assert!(gravity > 1.0, "gravity compensation {gravity}");
    for i in 0..MAX_JOINTS {
        assert!(
            (held.tau[i] - reference.tau[i]).abs() < 1e-9,
            "joint {i}: {} vs {}",
            held.tau[i],
            reference.tau[i]
        );
    }
    // an operator sets the mode again: it recovers, faults again on its first tick, and stays
    let mut events = Events::default();
    assert!(ctrl.set_mode(Mode::Hold, &mut events));
    let (again, _) = run(&mut ctrl, &p, 101, 100);
    let count = |k: EventKind| again.iter().filter(|e| e.1 == k).count();
    assert_eq!(
        (count(EventKind::Recovered), count(EventKind::CommandFault)),
        (1, 1),
        "{again:?}"
    );
    assert!(ctrl.in_safe_hold());
}

/// `n` ticks of the plant's (unchanging) state from sequence number `from`: every event
/// (seq, kind, value) and the last command; every command's torques are finite.
fn run(
    ctrl: &mut Controller,
    p: &MiniPlant,
    from: u64,
    n: u64,
) -> (Vec<(u64, EventKind, f64)>, PlantCommand) {
    let mut cmd = PlantCommand::default();
    let (mut reference, mut events) = (ReferenceSample::default(), Events::default());
    let mut got = Vec::new();
    for seq in from..from + n {
        ctrl.tick(&p.state(seq), &mut cmd, &mut reference, &mut events);
        assert!(
            cmd.tau.iter().all(|t| t.is_finite()),
            "seq {seq}: {:?}",
            cmd.tau
        );
        got.extend(events.iter().map(|(kind, v)| (seq, kind, v)));
        events.clear();
    }
    (got, cmd)
}

/// A state of another robot (another joint count, or the same count with other names) is a
/// bad state: event `BadState` with `500 + n`, safe hold on the same tick, no torques beyond
/// the hold; the controller's own robot is accepted.
#[test]
fn a_state_of_another_robot_is_refused() {
    let model = Model::from_urdf_str(DEFAULT_URDF, "left_tcp", "right_tcp")
        .unwrap()
        .with_armature(0.01)
        .unwrap();
    let cfg = Config {
        mode: Mode::Hold,
        ..Config::default()
    };
    let home: [f64; MAX_JOINTS] =
        std::array::from_fn(|i| DEFAULT_HOME.get(i).copied().unwrap_or(0.0));
    let p = plant(&model, &home);
    let fewer = &WIRE_JOINTS[..12];
    let mut reordered = WIRE_JOINTS;
    reordered.swap(1, 8); // left_joint_1 <-> right_joint_1: same count, other order
    for names in [fewer, &reordered[..]] {
        let mut ctrl = Controller::new(&cfg).unwrap();
        let st = p.state(0).for_robot(names);
        let (mut cmd, mut reference, mut events) = (
            PlantCommand::default(),
            ReferenceSample::default(),
            Events::default(),
        );
        assert!(!ctrl.same_robot(&st));
        ctrl.tick(&st, &mut cmd, &mut reference, &mut events);
        let got: Vec<_> = events.iter().collect();
        let want_n = st.n_joints as f64;
        assert!(
            got.contains(&(EventKind::BadState, 500.0 + want_n)),
            "{got:?}"
        );
        assert!(got.iter().any(|e| e.0 == EventKind::SafeHold) && ctrl.in_safe_hold());
        assert_eq!(cmd.mode, mode::HOLD);
    }
    let ctrl = Controller::new(&cfg).unwrap();
    assert!(ctrl.same_robot(&p.state(0)));
    assert_eq!(ctrl.wire_joint_names(), WIRE_JOINTS);
}
