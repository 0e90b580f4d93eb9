//! Per-sample wrist errors of the observation against the synthetic ground truth (raw
//! samples, no filtering): `cargo run --release -p pbd-learn --example hand_noise`.

#![allow(clippy::needless_range_loop)]

use nalgebra::Vector3;
use pbd_learn::pipeline::LearnSettings;
use pbd_learn::synth::{generate, SynthSettings};
use pbd_quat::Quat;

fn main() {
    let set = generate(2026, &SynthSettings::default());
    let w = LearnSettings::default().hand_weights();
    let (mut ep, mut ef, mut eh, mut n) = ([0.0; 2], [0.0; 2], [0.0; 2], 0.0);
    for (d, t) in set.demos.iter().zip(&set.truth) {
        let h = d.hands.as_ref().unwrap();
        for k in 0..d.times.len() {
            let a = &d.angles[k];
            for i in 0..2 {
                let arm = &d.model.arms[i];
                let g = &t.tcp[k][7 * i..7 * i + 7];
                let gp = Vector3::new(g[0], g[1], g[2]);
                let gq = Quat::new(g[3], g[4], g[5], g[6]).unwrap();
                let (p, q) = arm.forward(&a[4 * i..4 * i + 4]);
                let fb = d.model.to_base(&p, &q);
                let local = arm.local_points(&a[4 * i..4 * i + 4], &h[k][6 * i..]);
                let (p2, q2) = arm.forward_with_points(&a[4 * i..4 * i + 4], &local, &w);
                let hb = d.model.to_base(&p2, &q2);
                ep[i] += (fb.p - gp).norm_squared();
                ef[i] += (fb.q.conj() * gq).angle().powi(2);
                eh[i] += (hb.q.conj() * gq).angle().powi(2);
            }
            n += 1.0;
        }
    }
    for i in 0..2 {
        println!(
            "arm {i}: wrist position RMS {:.1} mm, forearm orientation RMS {:.1} deg, hand-point orientation RMS {:.1} deg",
            1e3 * (ep[i] / n).sqrt(),
            (ef[i] / n).sqrt().to_degrees(),
            (eh[i] / n).sqrt().to_degrees()
        );
    }
}
