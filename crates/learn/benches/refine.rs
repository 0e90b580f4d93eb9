//! The teaching worker's re-encode at a turn (docs/teaching.md, "re-encoding"): blend the
//! recorded stretch into the nominal path (eq. 19-20), update the path tangents of eq. 18
//! where it changed, and fit forward and reverse SS-DMPs (eq. 6-16) with the basis and
//! regressions built once per session; on the embedded demonstrations' LfO skill at the
//! default teach grid (100 samples per nominal second). `reencode_encode` and
//! `reencode_tangents` are the same steps done from scratch, as before.
use criterion::{criterion_group, criterion_main, Criterion};
use pbd_dmp::DmpFitter;
use pbd_learn::config::ConfigSettings;
use pbd_learn::pipeline::LearnSettings;
use pbd_learn::refine::{tangents, NominalPath, PathTangents};
use pbd_learn::{embedded, observe};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let model = embedded::default_model().unwrap();
    let demos = embedded::demos().unwrap();
    let learned = observe::learn(
        &demos,
        &LearnSettings::default(),
        &ConfigSettings::default(),
        &model,
        "bench",
        &mut |_, _, _| {},
    )
    .unwrap();
    let dmp = &learned.skill.dmp;
    let path = NominalPath::sample(dmp, 100.0).unwrap();
    // a stretch over a fifth of the path, 2 mm off the nominal
    let n = path.poses.len();
    let stretch: Vec<_> = (n / 3..n / 3 + n / 5)
        .map(|k| {
            let mut p = path.poses[k];
            p.p_r.x += 0.002;
            (k, p)
        })
        .collect();
    let settings = *dmp.settings();
    println!(
        "teach path: {n} samples, {} basis functions",
        settings.n_basis
    );
    c.bench_function("reencode_encode", |b| {
        b.iter(|| black_box(&path).encode(&settings).unwrap())
    });
    let fitter = DmpFitter::new(settings, &path.times).unwrap();
    c.bench_function("reencode_encode_cached_fit", |b| {
        b.iter(|| black_box(&path).encode_with(&fitter).unwrap())
    });
    c.bench_function("reencode_tangents", |b| {
        b.iter(|| tangents(black_box(&path.poses), [0.03, 0.03]))
    });
    let path_tangents = PathTangents::new(&path.poses, [0.03, 0.03]);
    c.bench_function("reencode_turn", |b| {
        b.iter(|| {
            let (mut p, mut t) = (path.clone(), path_tangents.clone());
            let changed = p.blend_in(black_box(&stretch), 0.8, 20, None);
            t.update(&p.poses, changed);
            (p.encode_with(&fitter).unwrap(), t.dirs.clone())
        })
    });
}

criterion_group!(refine, benches);
criterion_main!(refine);
