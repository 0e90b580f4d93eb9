//! The refined skill's profiles from phase-indexed recordings (`refine::refined_skill`): the
//! speed from forward strokes only, the environment stiffness only along axes the environment
//! pushes back on, an earlier session's profiles where this one did not go, and the `W_a`
//! schedule from the absolute force onset.

use pbd_learn::config::ConfigSettings;
use pbd_learn::pipeline::LearnSettings;
use pbd_learn::refine::{refined_skill, NominalPath, Profiles, WaSettings};
use pbd_learn::synth::{generate, SynthSettings};

#[test]
fn profiles_keep_forward_speed_gated_stiffness_and_earlier_sessions() {
    let model = pbd_learn::embedded::default_model().unwrap();
    let set = generate(7, &SynthSettings::default());
    let base = pbd_learn::learn(
        &set.demos,
        &LearnSettings::default(),
        &ConfigSettings::default(),
        &model,
        "test",
        &mut |_, _, _| {},
    )
    .unwrap()
    .skill;
    let path = NominalPath::sample(&base.dmp, 50.0).unwrap();
    let n = path.poses.len();
    let t_end = path.times[n - 1];
    let mut p = Profiles {
        nu: vec![None; n],
        force: vec![None; n],
        stiffness: vec![None; n],
    };
    for k in 0..n / 2 {
        let t = path.times[k];
        // forward at 1.5, except a backward stroke in the middle of the recorded half
        p.nu[k] = Some(if (k as f64 - n as f64 / 4.0).abs() < 5.0 {
            -0.8
        } else {
            1.5
        });
        // 5 N along relative x (a contact), 0.5 N along relative y (none); F_a from 60 % on
        let mut f = [0.0; 12];
        f[6] = 5.0;
        f[7] = 0.5;
        if t > 0.3 * t_end {
            f[0] = 8.0;
        }
        p.force[k] = Some(f);
        p.stiffness[k] = Some([0.0, 0.0, 0.0, 800.0, 800.0, 0.0]);
    }
    let s1 = refined_skill(&base, &path, &p, 2, None).unwrap();
    let at = |sig: &Option<pbd_dmp::PhaseSignal>, k: usize| {
        sig.as_ref().unwrap().eval(path.phases[k]).unwrap()
    };
    let (q1, mid) = (n / 8, n / 4);
    // the backward stroke is no speed: nu there is the forward speed around it
    assert!(
        (at(&s1.refinement.nu, mid)[0] - 1.5).abs() < 0.1,
        "{:?}",
        at(&s1.refinement.nu, mid)
    );
    // stiffness along relative x (5 N) kept, along relative y (0.5 N) gated to 0
    let sg = at(&s1.refinement.stiffness, q1);
    assert!((sg[3] - 800.0).abs() < 40.0 && sg[4].abs() < 40.0, "{sg:?}");
    // W_a: the absolute force from 0.3 tau on: up before it, low at the start
    let w = &s1.refinement.w_a;
    let s = WaSettings::default();
    assert!((at(w, 0)[0] - s.low).abs() < 0.02, "{:?}", at(w, 0));
    let k_on = path.times.iter().position(|t| *t > 0.3 * t_end).unwrap();
    let k_full = path
        .times
        .iter()
        .position(|t| *t >= path.times[k_on] - s.lead_s)
        .unwrap();
    assert!((at(w, k_full)[0] - 1.0).abs() < 0.02, "{:?}", at(w, k_full));
    assert_eq!(s1.refinement.cycles, 2);

    // a second session only over the second half: the first half keeps session 1's profiles
    let mut p2 = Profiles {
        nu: vec![None; n],
        force: vec![None; n],
        stiffness: vec![None; n],
    };
    for k in n / 2..n {
        p2.nu[k] = Some(0.5);
        p2.force[k] = Some([0.0; 12]);
        p2.stiffness[k] = Some([0.0; 6]);
    }
    let s2 = refined_skill(&s1, &path, &p2, 1, None).unwrap();
    assert!((at(&s2.refinement.nu, q1)[0] - 1.5).abs() < 0.1);
    assert!((at(&s2.refinement.nu, 3 * n / 4)[0] - 0.5).abs() < 0.1);
    assert!((at(&s2.refinement.stiffness, q1)[3] - 800.0).abs() < 60.0);
    assert_eq!(s2.refinement.cycles, 3);
}
