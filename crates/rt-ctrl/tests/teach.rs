//! Teach mode end to end around the Rust dynamics (no plant process): the skill learned from
//! the embedded demonstrations, an external push along the path moves the phase forward, a
//! push the other way reverses it (a turn: the stretch is blended and re-encoded off the loop
//! and the new DMP takes over without a jump in the reference), and the refined skill written
//! at the end carries the refinement slots. The loop thread allocates nothing on any of these
//! ticks (counting allocator; the worker thread allocates freely).

use nalgebra::Vector3;
use pbd_dualarm::{arms_from_absolute_relative, Data, Model};
use pbd_learn::refine::{phase_index, NominalPath};
use pbd_rt_ctrl::config::Config;
use pbd_rt_ctrl::controller::{Controller, Events, DEFAULT_URDF, WIRE_JOINTS};
use pbd_rt_ctrl::logger::{EventKind, ReferenceSample};
use pbd_rt_ctrl::wire::PlantCommand;

mod common;
use common::{counted, repo, Counting, MiniPlant, DT};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The skill learned from the embedded demonstrations in teach mode around the Rust dynamics.
struct Session {
    dir: std::path::PathBuf,
    skill: pbd_learn::Skill,
    cfg: Config,
    ctrl: Controller,
    plant: MiniPlant,
    /// Both arms' poses at the nominal samples.
    arms: Vec<(pbd_dualarm::Pose, pbd_dualarm::Pose)>,
    alpha: f64,
    seq: u64,
}

/// What a run of [`Session::drive`] saw, tick by tick.
#[derive(Default)]
struct Run {
    refs: Vec<ReferenceSample>,
    allocs: usize,
    turns: Vec<(u64, f64)>,
    handovers: Vec<(u64, f64)>,
}

impl Session {
    /// `teach`: extra lines of the scenario's `[teach]` table.
    fn new(name: &str, teach: &str) -> Session {
        let dir = std::env::temp_dir().join(format!("pbd-teach-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = Model::from_urdf_str(DEFAULT_URDF, "left_tcp", "right_tcp")
            .unwrap()
            .with_armature(0.01)
            .unwrap();
        let demos = pbd_learn::read_demo_dir(&repo("data/demos")).unwrap();
        let learned = pbd_learn::learn(
            &demos,
            &pbd_learn::pipeline::LearnSettings::default(),
            &pbd_learn::config::ConfigSettings::default(),
            &model,
            "bimanual_lwr4",
            &mut |_, _, _| {},
        )
        .unwrap();
        let skill = learned.skill;
        let skill_path = dir.join("skill.json");
        skill.save(&skill_path).unwrap();
        let text = format!(
            "mode = \"teach\"\n[teach]\nskill = {:?}\napproach_s = 0.2\n{teach}\n",
            skill_path.display().to_string()
        );
        let cfg = Config::from_toml(&text, "test").unwrap();
        let ctrl = Controller::new(&cfg).unwrap();
        // the path the controller samples (same function, same grid)
        let path = NominalPath::sample(&skill.dmp, cfg.teach.sample_rate).unwrap();
        let arms = path.poses.iter().map(arms_from_absolute_relative).collect();
        let alpha = skill.dmp.settings().alpha_x;
        let perm: Vec<usize> = WIRE_JOINTS
            .iter()
            .map(|n| model.joint_index(n).unwrap())
            .collect();
        let mut q = vec![0.0; model.nv()];
        for (i, name) in skill.initial_configuration.joint_names.iter().enumerate() {
            q[model.joint_index(name).unwrap()] = skill.initial_configuration.q[i];
        }
        let plant = MiniPlant {
            data: Data::new(&model),
            perm,
            qd: vec![0.0; model.nv()],
            q,
            model,
        };
        Session {
            dir,
            skill,
            cfg,
            ctrl,
            plant,
            arms,
            alpha,
            seq: 0,
        }
    }

    /// Runs `(duration [s], push [N])` phases: each hand pushed along its own motion on the
    /// nominal path over the next 3 cm from the phase's sample (the chord the controller's
    /// tangent uses: the learned path wiggles at its start), negative pushes backwards.
    fn drive(&mut self, phases: &[(f64, f64)]) -> Run {
        let mut cmd = PlantCommand::default();
        let mut reference = ReferenceSample::default();
        let mut events = Events::default();
        let mut run = Run::default();
        let arms = &self.arms;
        for &(duration, push) in phases {
            for _ in 0..(duration / DT) as usize {
                let st = self.plant.state(self.seq);
                let ctrl = &mut self.ctrl;
                let (_, a) = counted(|| ctrl.tick(&st, &mut cmd, &mut reference, &mut events));
                run.allocs += a;
                for (kind, value) in events.iter() {
                    match kind {
                        EventKind::TeachTurn => run.turns.push((self.seq, value)),
                        EventKind::DmpHandover => run.handovers.push((self.seq, value)),
                        _ => {}
                    }
                }
                events.clear();
                let k = phase_index(reference.phase, self.alpha, arms.len());
                let chord = |j: usize| {
                    let (b, a) = (&arms[j], &arms[k]);
                    [b.0.p - a.0.p, b.1.p - a.1.p]
                };
                let norm =
                    |d: &[Vector3<f64>; 2]| (d[0].norm_squared() + d[1].norm_squared()).sqrt();
                let j = (k + 1..arms.len())
                    .find(|&j| norm(&chord(j)) >= self.cfg.teach.tangent_min_step)
                    .unwrap_or(arms.len() - 1);
                let d = chord(j);
                let n = norm(&d).max(1e-9);
                self.plant
                    .step(&cmd, &[d[0] * (push / n), d[1] * (push / n)]);
                run.refs.push(reference);
                self.seq += 1;
            }
        }
        run
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

#[test]
fn push_forward_turn_blend_handover_and_save() {
    let mut session = Session::new("turn", "");
    // approach (0.2 s + 0.5 s settle), push forward 1.5 s, push back 1.5 s
    let Run {
        refs,
        allocs,
        turns,
        handovers,
    } = session.drive(&[(0.8, 0.0), (1.5, 12.0), (1.5, -12.0)]);
    assert_eq!(allocs, 0, "the teach tick allocates on the loop thread");
    let at = |t: f64| refs[(t / DT) as usize];
    // forward while pushed along the path, back while pushed against it
    let x_fwd = at(2.3).phase;
    assert!(at(0.79).phase == 1.0, "no motion before the push");
    assert!(
        x_fwd < 0.97,
        "the push along the path moved the phase: {x_fwd}"
    );
    assert!(at(2.3).nu > 0.2, "nu {}", at(2.3).nu);
    let x_back = at(3.79).phase;
    assert!(
        x_back > x_fwd + 0.005,
        "pushed back: {x_back} after {x_fwd}"
    );
    eprintln!(
        "phase {:.4} at 3.0 s, {:.4} at 3.79 s",
        at(3.0).phase,
        x_back
    );
    assert!(at(3.0).nu < -0.2, "nu {}", at(3.0).nu);
    // exactly one turn, then the re-encoded DMP took over
    assert_eq!(turns.len(), 1, "turns {turns:?}");
    assert_eq!(turns[0].1, 1.0);
    assert_eq!(handovers.len(), 1, "hand-overs {handovers:?}");
    let (h, ms) = handovers[0];
    assert!(ms > 0.0 && ms < 1000.0, "re-encode time {ms} ms");
    // no jump of the reference at the hand-over: the step across it is no larger than the
    // steps around it (position and velocity)
    let step = |i: usize| {
        let a = &refs[i];
        let b = &refs[i + 1];
        (Vector3::from(b.absolute_position) - Vector3::from(a.absolute_position)).norm()
            + (Vector3::from(b.relative_position) - Vector3::from(a.relative_position)).norm()
    };
    let h = h as usize;
    let around = (h - 20..h - 1)
        .chain(h + 1..h + 20)
        .map(step)
        .fold(0.0, f64::max);
    eprintln!(
        "turn at tick {}, hand-over at {h} ({ms:.2} ms): step {:.2e} m, around {around:.2e} m",
        turns[0].0,
        step(h - 1)
    );
    assert!(
        step(h - 1) <= 2.0 * around + 1e-9,
        "reference jumped at the hand-over"
    );
    // the refined skill: refinement slots filled, the re-encoded DMP differs where it was
    // pushed, the cycle is counted
    let refined_path = session.dir.join("refined.json");
    let cycles = session
        .ctrl
        .finish_teach(Some(refined_path.clone()))
        .unwrap()
        .unwrap();
    assert_eq!(cycles, 1);
    let refined = pbd_learn::Skill::load(&refined_path).unwrap();
    assert_eq!(refined.refinement.cycles, 1);
    assert!(refined.refinement.nu.is_some());
    assert!(refined.refinement.force.is_some());
    assert!(refined.refinement.stiffness.is_some());
    assert!(
        refined.dmp != session.skill.dmp,
        "the blended path was re-encoded"
    );
    let nu = refined.refinement.nu.as_ref().unwrap();
    let mid = nu.eval(0.5 * (x_fwd + 1.0)).unwrap()[0];
    eprintln!("nu(x) in the pushed stretch: {mid:.3}");
}

/// The catch-up (docs/teaching.md): with eq. 18 off (`k1 = k2 = 0`) a push along the path
/// moves the robot ahead of its reference and the phase follows it there, allocation-free;
/// without the catch-up the phase stays.
#[test]
fn the_phase_catches_up_with_a_robot_pushed_ahead() {
    let gains = "k1 = 0.0\nk2 = 0.0";
    let mut off = Session::new("no-catch-up", gains);
    let run = off.drive(&[(0.8, 0.0), (1.5, 12.0)]);
    assert_eq!(
        run.refs.last().unwrap().phase,
        1.0,
        "eq. 18 off moves nothing"
    );

    let mut on = Session::new(
        "catch-up",
        &format!("{gains}\ncatch_up_s = 0.3\nrecord_contact = false"),
    );
    let run = on.drive(&[(0.8, 0.0), (1.5, 12.0), (0.5, 0.0)]);
    assert_eq!(run.allocs, 0, "the teach tick allocates on the loop thread");
    let last = run.refs.last().unwrap();
    let k = phase_index(last.phase, on.alpha, on.arms.len());
    // the sample nearest the hands (the actual TCPs)
    let (p1, p2) = (Vector3::from(last.tcp_left), Vector3::from(last.tcp_right));
    let j = (0..on.arms.len())
        .min_by(|&a, &b| {
            let d = |i: usize| (on.arms[i].0.p - p1).norm() + (on.arms[i].1.p - p2).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    eprintln!(
        "phase {:.4}: sample {k}, the hands nearest sample {j}",
        last.phase
    );
    assert!(k >= 20, "the phase followed the robot: sample {k}");
    assert!(k.abs_diff(j) <= 3, "phase at sample {k}, the robot at {j}");
    // `record_contact = false`: the skill (learned from observation, no profiles) gets `nu(x)`
    // and keeps having no forces and no stiffness
    let saved = on.dir.join("speed.json");
    on.ctrl.finish_teach(Some(saved.clone())).unwrap().unwrap();
    let refined = pbd_learn::Skill::load(&saved).unwrap();
    assert!(refined.refinement.nu.is_some());
    assert!(refined.refinement.force.is_none() && refined.refinement.stiffness.is_none());
}

/// `catch_up_across` below 1: a push along the path is eq. 18's alone (here off), so the
/// phase stays, where with the default (the test above) the catch-up takes it to the hands.
#[test]
fn a_push_along_the_path_does_not_open_the_catch_up() {
    let mut session = Session::new(
        "catch-up-across",
        "k1 = 0.0\nk2 = 0.0\ncatch_up_s = 0.3\ncatch_up_across = 0.3",
    );
    let run = session.drive(&[(0.8, 0.0), (1.5, 12.0), (0.5, 0.0)]);
    let last = run.refs.last().unwrap();
    let k = phase_index(last.phase, session.alpha, session.arms.len());
    assert!(
        k <= 2,
        "a push along the path moved the phase to sample {k}"
    );
}

/// `record_nu = false`: a pass that moves the phase (the catch-up, eq. 18 off) saves the forces
/// and the stiffness it met and no `nu(x)` (the skill learned from observation has none).
#[test]
fn a_pass_without_nu_saves_only_the_contact_profiles() {
    let mut session = Session::new(
        "no-nu",
        "k1 = 0.0\nk2 = 0.0\ncatch_up_s = 0.3\nrecord_nu = false",
    );
    session.drive(&[(0.8, 0.0), (1.5, 12.0)]);
    let saved = session.dir.join("contact.json");
    session
        .ctrl
        .finish_teach(Some(saved.clone()))
        .unwrap()
        .unwrap();
    let refined = pbd_learn::Skill::load(&saved).unwrap();
    assert!(refined.refinement.nu.is_none());
    assert!(refined.refinement.force.is_some() && refined.refinement.stiffness.is_some());
}
