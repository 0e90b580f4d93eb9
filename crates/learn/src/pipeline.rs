//! The learning-from-observation pipeline (paper section II), step by step:
//! joint angles -> wrist poses ([`crate::human`]) -> absolute/relative coordinates (eq. 1-5)
//! -> temporal alignment (multivariate DTW with barycentre averaging) -> nominal mean with
//! per-phase spread -> smoothing -> segmentation -> SS-DMP encoding (eq. 6-16, forward and
//! time-reversed) -> initial configuration ([`crate::config`]).
//!
//! Every step is a pure function of its inputs, so notebooks can run and plot them one by one.

use crate::format::{Demo, HAND_VALUES_PER_SAMPLE};
use crate::human::HandPointWeights;
use crate::LearnError;
use nalgebra::Vector3;
use pbd_dmp::{BimanualDmp, DmpFitter, DmpSettings};
use pbd_dualarm::{arms_from_absolute_relative, CoopPose, Pose};
use pbd_quat::Quat;
use serde::{Deserialize, Serialize};

/// Settings of the pipeline, builder-style with sensible defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnSettings {
    /// Uniform resampling rate of every demo and of the nominal (Hz).
    pub rate: f64,
    /// Half window of the Hampel outlier filter on joint angles (samples).
    pub hampel_half_window: usize,
    /// Hampel threshold in robust standard deviations.
    pub hampel_sigmas: f64,
    /// Smallest deviation the Hampel filter treats as an outlier (rad).
    pub hampel_floor: f64,
    /// Sakoe-Chiba band of the DTW as a fraction of the longer demo.
    pub dtw_band: f64,
    /// DTW barycentre-averaging refinements after the medoid pass.
    pub dba_iterations: usize,
    /// Gaussian smoothing of the nominal (s, standard deviation).
    pub smoothing: f64,
    /// A pause is where the normalised speed is below this fraction.
    pub pause_threshold: f64,
    /// Shortest pause that separates segments (s).
    pub min_pause: f64,
    /// Quantile of each speed channel taken as its noise floor by the segmentation.
    pub noise_floor_quantile: f64,
    /// Shortest segment (s); closer boundaries are merged.
    pub min_segment: f64,
    /// Extra Gaussian smoothing of the speeds used by the segmentation (s).
    pub segmentation_smoothing: f64,
    /// RBFs per dimension of the SS-DMPs (eq. 13-15).
    pub n_basis: usize,
    /// Estimate the hand orientations from the tracker's hand points when a demo has them
    /// (format v2); `false` uses the forearm frame and the fixed hand calibration throughout.
    #[serde(default = "yes")]
    pub use_hand_points: bool,
    /// Noise of a tracked hand point per axis (m), a weight of the hand-frame estimate.
    #[serde(default = "default_hand_point_sigma")]
    pub hand_point_sigma: f64,
    /// Error of the arm model's wrist position per axis (m), a weight of the estimate.
    #[serde(default = "default_wrist_sigma")]
    pub wrist_sigma: f64,
    /// Weight of the prior on the calibrated hand frame (the forearm-based orientation).
    #[serde(default = "default_hand_prior_weight")]
    pub hand_prior_weight: f64,
    /// Smallest deviation the Hampel filter treats as an outlier on the hand points (m).
    #[serde(default = "default_hand_hampel_floor")]
    pub hand_hampel_floor: f64,
    /// Gaussian smoothing of the hand points in the forearm frame before the orientation
    /// estimate (s, standard deviation; 0: none).
    #[serde(default = "default_hand_smoothing")]
    pub hand_smoothing: f64,
}

fn default_hand_smoothing() -> f64 {
    0.15
}

fn yes() -> bool {
    true
}
fn default_hand_point_sigma() -> f64 {
    0.012
}
fn default_wrist_sigma() -> f64 {
    0.03
}
fn default_hand_prior_weight() -> f64 {
    0.05
}
fn default_hand_hampel_floor() -> f64 {
    0.03
}

impl Default for LearnSettings {
    fn default() -> Self {
        LearnSettings {
            rate: 30.0,
            hampel_half_window: 3,
            hampel_sigmas: 4.0,
            hampel_floor: 0.08,
            dtw_band: 0.3,
            dba_iterations: 2,
            smoothing: 0.1,
            pause_threshold: 0.17,
            min_pause: 0.08,
            segmentation_smoothing: 0.15,
            min_segment: 0.8,
            noise_floor_quantile: 0.0,
            n_basis: 80,
            use_hand_points: true,
            hand_point_sigma: default_hand_point_sigma(),
            wrist_sigma: default_wrist_sigma(),
            hand_prior_weight: default_hand_prior_weight(),
            hand_hampel_floor: default_hand_hampel_floor(),
            hand_smoothing: default_hand_smoothing(),
        }
    }
}

impl LearnSettings {
    pub fn with_basis(mut self, n: usize) -> Self {
        self.n_basis = n;
        self
    }
    pub fn with_smoothing(mut self, s: f64) -> Self {
        self.smoothing = s;
        self
    }
    pub fn with_rate(mut self, r: f64) -> Self {
        self.rate = r;
        self
    }
    pub fn with_hand_points(mut self, on: bool) -> Self {
        self.use_hand_points = on;
        self
    }

    /// Whether the orientations of `demos` come from hand points (any demo has them and
    /// `use_hand_points`).
    pub fn uses_hand_points(&self, demos: &[Demo]) -> bool {
        self.use_hand_points && demos.iter().any(|d| d.hands.is_some())
    }

    /// The weights of the hand-point orientation estimate.
    pub fn hand_weights(&self) -> HandPointWeights {
        HandPointWeights {
            point_sigma: self.hand_point_sigma,
            wrist_sigma: self.wrist_sigma,
            prior_weight: self.hand_prior_weight,
        }
    }

    /// Range checks of the sizes, rates and weights a user sets (`rate`, `n_basis`, `dtw_band`,
    /// `smoothing`, `pause_threshold`, the hand-point weights, `hampel_sigmas`); the pipeline's
    /// internal tuning constants keep their defaults' meaning.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |name, value: f64, why| Err(LearnError::BadSetting { name, value, why });
        if !(self.rate.is_finite() && (MIN_RATE..=MAX_RATE).contains(&self.rate)) {
            return bad("rate", self.rate, "must be in [1, 1000] Hz");
        }
        if !(2..=pbd_dmp::MAX_BASIS).contains(&self.n_basis) {
            return bad("n_basis", self.n_basis as f64, "must be in 2..=500");
        }
        if !(self.dtw_band.is_finite() && self.dtw_band > 0.0) {
            return bad("dtw_band", self.dtw_band, "must be finite and > 0");
        }
        if !(self.smoothing.is_finite() && (0.0..=MAX_SMOOTHING_S).contains(&self.smoothing)) {
            return bad("smoothing", self.smoothing, "must be in [0, 10] s");
        }
        if !(self.pause_threshold > 0.0 && self.pause_threshold < 1.0) {
            return bad("pause_threshold", self.pause_threshold, "must be in (0, 1)");
        }
        for (name, v) in [
            ("hand_point_sigma", self.hand_point_sigma),
            ("wrist_sigma", self.wrist_sigma),
            ("hand_prior_weight", self.hand_prior_weight),
            ("hand_hampel_floor", self.hand_hampel_floor),
            ("hand_smoothing", self.hand_smoothing),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and >= 0");
            }
        }
        if self.hand_point_sigma + self.wrist_sigma <= 0.0 {
            return bad(
                "hand_point_sigma",
                self.hand_point_sigma,
                "hand_point_sigma + wrist_sigma must be > 0",
            );
        }
        if !(self.hampel_sigmas.is_finite() && self.hampel_sigmas > 0.0) {
            return bad(
                "hampel_sigmas",
                self.hampel_sigmas,
                "must be finite and > 0",
            );
        }
        Ok(())
    }
}

/// Lowest resampling rate [Hz] (`LearnSettings::rate`): a sample per second at least, so a
/// demonstration of a few seconds keeps its shape.
pub const MIN_RATE: f64 = 1.0;
/// Highest resampling rate [Hz] (`LearnSettings::rate`).
pub const MAX_RATE: f64 = 1000.0;
/// Widest smoothing kernel [s] (`LearnSettings::smoothing`).
pub const MAX_SMOOTHING_S: f64 = 10.0;
/// Most steps of [`rollout`] (`duration / dt`).
pub const MAX_ROLLOUT_STEPS: usize = 2_000_000;

/// One demonstration in task space on a uniform time grid starting at 0.
#[derive(Debug, Clone)]
pub struct Observed {
    pub name: String,
    /// `k / rate` (s).
    pub times: Vec<f64>,
    /// Wrist poses of arm 1 (left) and arm 2 (right), robot base frame.
    pub arms: Vec<[Pose; 2]>,
    /// Absolute and relative coordinates (eq. 1-4), quaternions sign-continuous.
    pub coop: Vec<CoopPose>,
    /// Samples the outlier filter replaced (indices into the demo's samples, per joint).
    pub outliers: usize,
}

/// Hampel filter in place on one channel (non-uniform samples are fine: it works on the
/// sample order). Returns the number of replaced samples.
fn hampel(x: &mut [f64], half: usize, sigmas: f64, floor: f64) -> usize {
    let n = x.len();
    if n < 3 || half == 0 {
        return 0;
    }
    let src = x.to_vec();
    let mut w = Vec::with_capacity(2 * half + 1);
    let mut count = 0;
    for k in 0..n {
        let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
        w.clear();
        w.extend_from_slice(&src[a..b]);
        w.sort_by(f64::total_cmp);
        let med = w[w.len() / 2];
        for v in w.iter_mut() {
            *v = (*v - med).abs();
        }
        w.sort_by(f64::total_cmp);
        let mad = 1.4826 * w[w.len() / 2];
        if (src[k] - med).abs() > (sigmas * mad).max(floor) {
            x[k] = med;
            count += 1;
        }
    }
    count
}

/// Gaussian smoothing (standard deviation `sigma` s) of samples `x` at increasing `times`
/// (non-uniform: dropped frames are fine).
fn gauss_smooth(times: &[f64], x: &[f64], sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 {
        return x.to_vec();
    }
    let n = x.len();
    let (mut a, mut b) = (0, 0);
    (0..n)
        .map(|k| {
            let t = times[k];
            while times[a] < t - 3.0 * sigma {
                a += 1;
            }
            while b < n && times[b] <= t + 3.0 * sigma {
                b += 1;
            }
            let (mut s, mut ws) = (0.0, 0.0);
            for j in a..b {
                let w = (-0.5 * ((times[j] - t) / sigma).powi(2)).exp();
                s += w * x[j];
                ws += w;
            }
            s / ws
        })
        .collect()
}

fn unwrap(x: &mut [f64]) {
    for k in 1..x.len() {
        let d = x[k] - x[k - 1];
        let m = (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        x[k] = x[k - 1] + m;
    }
}

/// Linear interpolation of `y` (row-major, `dim` per sample) at `t` on increasing `times`.
fn interp(times: &[f64], y: &[f64], dim: usize, t: f64, out: &mut [f64]) {
    let n = times.len();
    let k = match times.binary_search_by(|v| v.total_cmp(&t)) {
        Ok(k) => k.min(n - 2),
        Err(0) => 0,
        Err(k) => (k - 1).min(n - 2),
    };
    let u = ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
    for d in 0..dim {
        out[d] = y[k * dim + d] * (1.0 - u) + y[(k + 1) * dim + d] * u;
    }
}

/// Eq. 1-5 on the branch of eq. 5 whose `q_a` is closest to `reference` (continuity; the
/// reference task's relative rotation is 180 deg, where the shortest-path branch flips with
/// noise), or on the shortest-path branch without a reference. `q_r` is stored with the sign
/// of its branch; `pbd_dualarm::arms_from_absolute_relative` inverts either exactly.
pub fn coop_branch(arm1: &Pose, arm2: &Pose, reference: Option<&Quat>) -> CoopPose {
    pbd_dualarm::absolute_relative_branch(arm1, arm2, reference)
}

/// Makes the quaternions of a cooperative sequence sign-continuous.
fn continuous(coop: &mut [CoopPose]) {
    // q_a only: the sign of q_r selects the branch of eq. 5 and must not be flipped
    for k in 1..coop.len() {
        coop[k].q_a = coop[k].q_a.aligned_with(&coop[k - 1].q_a);
    }
}

/// Steps 1-2: validates a demo, removes tracker outliers (Hampel filter per joint angle),
/// resamples it on a uniform grid (dropped frames are interpolated), maps the angles to
/// wrist poses with the demo's human model and the wrist poses to absolute and relative
/// coordinates (eq. 1-5).
///
/// With hand points (format v2, `settings.use_hand_points`), the points are taken relative
/// to the arm model's wrist in its forearm frame (after the joint-angle outlier filter), a
/// Hampel filter per coordinate (floor `hand_hampel_floor`) removes bad samples, they are
/// resampled with the angles and each wrist orientation is estimated from them
/// ([`crate::human::HumanArm::hand_from_points`]); positions stay the arm model's.
pub fn observe_demo(demo: &Demo, settings: &LearnSettings) -> Result<Observed, LearnError> {
    settings.validate()?;
    demo.validate()?;
    let n = demo.times.len();
    let mut cols = vec![vec![0.0; n]; 8];
    for (k, a) in demo.angles.iter().enumerate() {
        for j in 0..8 {
            cols[j][k] = a[j];
        }
    }
    let mut outliers = 0;
    for c in cols.iter_mut() {
        unwrap(c);
        outliers += hampel(
            c,
            settings.hampel_half_window,
            settings.hampel_sigmas,
            settings.hampel_floor,
        );
    }
    let hands = demo.hands.as_ref().filter(|_| settings.use_hand_points);
    let nh = if hands.is_some() {
        HAND_VALUES_PER_SAMPLE
    } else {
        0
    };
    let dim = 8 + nh;
    let mut flat = vec![0.0; n * dim];
    for k in 0..n {
        for j in 0..8 {
            flat[k * dim + j] = cols[j][k];
        }
    }
    if let Some(h) = hands {
        let mut local = vec![vec![0.0; n]; nh];
        let mut a = [0.0; 8];
        for k in 0..n {
            for j in 0..8 {
                a[j] = cols[j][k];
            }
            for i in 0..2 {
                let l = demo.model.arms[i].local_points(&a[4 * i..4 * i + 4], &h[k][6 * i..]);
                for j in 0..6 {
                    local[6 * i + j][k] = l[j];
                }
            }
        }
        for (j, c) in local.iter_mut().enumerate() {
            outliers += hampel(
                c,
                settings.hampel_half_window,
                settings.hampel_sigmas,
                settings.hand_hampel_floor,
            );
            let c = gauss_smooth(&demo.times, c, settings.hand_smoothing);
            for k in 0..n {
                flat[k * dim + 8 + j] = c[k];
            }
        }
    }
    let weights = settings.hand_weights();
    let t0 = demo.times[0];
    let rel: Vec<f64> = demo.times.iter().map(|t| t - t0).collect();
    let dur = rel[n - 1];
    let dt = 1.0 / settings.rate;
    let m = ((dur / dt).floor() as usize + 1).max(2);
    let mut times = Vec::with_capacity(m);
    let mut arms = Vec::with_capacity(m);
    let mut coop = Vec::with_capacity(m);
    let mut a = vec![0.0; dim];
    for k in 0..m {
        let t = if k + 1 == m { dur } else { k as f64 * dt };
        interp(&rel, &flat, dim, t, &mut a);
        let w = if hands.is_some() {
            demo.model
                .wrist_poses_with_points(&a[..8], &a[8..], &weights)
        } else {
            demo.model.wrist_poses(&a)
        };
        let prev = coop.last().map(|c: &CoopPose| c.q_a);
        coop.push(coop_branch(&w[0], &w[1], prev.as_ref()));
        arms.push(w);
        times.push(t);
    }
    continuous(&mut coop);
    Ok(Observed {
        name: demo.name.clone(),
        times,
        arms,
        coop,
        outliers,
    })
}

/// Recomputes a demo's cooperative coordinates from its wrist poses on the branch of eq. 5
/// continuous from `reference` (see [`coop_branch`]), so that all demos share one branch.
pub fn rebranch(o: &mut Observed, reference: &Quat) {
    let mut prev = *reference;
    for (c, a) in o.coop.iter_mut().zip(&o.arms) {
        *c = coop_branch(&a[0], &a[1], Some(&prev));
        prev = c.q_a;
    }
}

/// The DTW feature of a cooperative pose: `p_a`, `p_r` and the absolute rotation relative
/// to `q_ref` (scaled by `rot_scale` m/rad), each divided by `scale`.
fn feature(c: &CoopPose, q_ref: &Quat, rot_scale: f64) -> [f64; 9] {
    let r = pbd_quat::rotation_error(&c.q_a, q_ref) * rot_scale;
    [
        c.p_a.x, c.p_a.y, c.p_a.z, c.p_r.x, c.p_r.y, c.p_r.z, r.x, r.y, r.z,
    ]
}

/// Multivariate DTW between two feature sequences with a Sakoe-Chiba band; returns the
/// cost and the warping path (pairs `(i, j)`, both increasing).
pub fn dtw(a: &[[f64; 9]], b: &[[f64; 9]], w: &[f64; 9], band: f64) -> (f64, Vec<(usize, usize)>) {
    let (n, m) = (a.len(), b.len());
    let r = ((band * n.max(m) as f64).ceil() as usize).max(n.abs_diff(m) + 2);
    let inf = f64::INFINITY;
    let mut d = vec![inf; n * m];
    let dist = |i: usize, j: usize| {
        let mut s = 0.0;
        for k in 0..9 {
            let e = a[i][k] - b[j][k];
            s += w[k] * e * e;
        }
        s.sqrt()
    };
    for i in 0..n {
        let jc = (i as f64 * (m - 1) as f64 / (n - 1).max(1) as f64).round() as usize;
        let (j0, j1) = (jc.saturating_sub(r), (jc + r + 1).min(m));
        for j in j0..j1 {
            let c = dist(i, j);
            let best = if i == 0 && j == 0 {
                0.0
            } else {
                let mut b = inf;
                if i > 0 {
                    b = b.min(d[(i - 1) * m + j]);
                }
                if j > 0 {
                    b = b.min(d[i * m + j - 1]);
                }
                if i > 0 && j > 0 {
                    b = b.min(d[(i - 1) * m + j - 1]);
                }
                b
            };
            d[i * m + j] = c + best;
        }
    }
    let cost = d[n * m - 1];
    let (mut i, mut j) = (n - 1, m - 1);
    let mut path = vec![(i, j)];
    while i > 0 || j > 0 {
        let mut cand = (inf, i, j);
        if i > 0 && j > 0 && d[(i - 1) * m + j - 1] < cand.0 {
            cand = (d[(i - 1) * m + j - 1], i - 1, j - 1);
        }
        if i > 0 && d[(i - 1) * m + j] < cand.0 {
            cand = (d[(i - 1) * m + j], i - 1, j);
        }
        if j > 0 && d[i * m + j - 1] < cand.0 {
            cand = (d[i * m + j - 1], i, j - 1);
        }
        if !cand.0.is_finite() {
            // outside the band: walk the diagonal back
            cand = (inf, i.saturating_sub(1), j.saturating_sub(1));
        }
        i = cand.1;
        j = cand.2;
        path.push((i, j));
    }
    path.reverse();
    (cost, path)
}

/// Per-phase spread of the aligned demos around the nominal (one entry per nominal sample).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Standard deviation of `p_a` per axis (m).
    pub p_a: Vec<[f64; 3]>,
    /// Standard deviation of `p_r` per axis (m).
    pub p_r: Vec<[f64; 3]>,
    /// RMS angle of `q_a` around the mean (rad).
    pub q_a: Vec<f64>,
    /// RMS angle of `q_r` around the mean (rad).
    pub q_r: Vec<f64>,
    /// Standard deviation of the aligned demos' time stamps (s).
    pub time: Vec<f64>,
}

/// All demos aligned to a common reference and their nominal mean.
#[derive(Debug, Clone)]
pub struct Aligned {
    /// Nominal time of each reference sample (the mean of the demos' aligned times), s.
    pub times: Vec<f64>,
    /// Each demo resampled onto the reference samples (`[demo][j]`).
    pub demos: Vec<Vec<CoopPose>>,
    /// Each demo's aligned time at each reference sample (`[demo][j]`, from its start).
    pub demo_times: Vec<Vec<f64>>,
    /// Index of the medoid demo used as the first reference.
    pub medoid: usize,
    /// The DTW cost of each demo against the final reference.
    pub costs: Vec<f64>,
}

/// Weighted mean of quaternions near each other (normalised sign-aligned sum, then one
/// tangent-space refinement).
fn quat_mean(qs: &[(Quat, f64)]) -> Quat {
    let r = qs[0].0;
    let mut s = [0.0; 4];
    for (q, w) in qs {
        let a = q.aligned_with(&r).to_array();
        for k in 0..4 {
            s[k] += w * a[k];
        }
    }
    let m = Quat::normalize(s[0], s[1], s[2], s[3]).unwrap_or(r);
    let mut v = Vector3::zeros();
    let mut ws = 0.0;
    for (q, w) in qs {
        v += *w * (m.conj() * *q).canonical().log();
        ws += w;
    }
    (m * Quat::exp(&(v / ws))).aligned_with(&r)
}

fn coop_mean(cs: &[(CoopPose, f64)]) -> CoopPose {
    let ws: f64 = cs.iter().map(|c| c.1).sum();
    let p_a = cs.iter().map(|(c, w)| c.p_a * *w).sum::<Vector3<f64>>() / ws;
    let p_r = cs.iter().map(|(c, w)| c.p_r * *w).sum::<Vector3<f64>>() / ws;
    let qa: Vec<_> = cs.iter().map(|(c, w)| (c.q_a, *w)).collect();
    let qr: Vec<_> = cs.iter().map(|(c, w)| (c.q_r, *w)).collect();
    CoopPose {
        p_a,
        q_a: quat_mean(&qa),
        p_r,
        q_r: quat_mean(&qr),
    }
}

fn channel_weights(all: &[&[CoopPose]], q_ref: &Quat, rot_scale: f64) -> [f64; 9] {
    // inverse variance per group (p_a, p_r, rotation), equal weight per group
    let mut var = [0.0; 3];
    let mut n = 0.0;
    let mut mean = [0.0; 9];
    for s in all {
        for c in s.iter() {
            let f = feature(c, q_ref, rot_scale);
            for k in 0..9 {
                mean[k] += f[k];
            }
            n += 1.0;
        }
    }
    for m in mean.iter_mut() {
        *m /= n;
    }
    for s in all {
        for c in s.iter() {
            let f = feature(c, q_ref, rot_scale);
            for k in 0..9 {
                var[k / 3] += (f[k] - mean[k]).powi(2) / n;
            }
        }
    }
    let mut w = [0.0; 9];
    for k in 0..9 {
        w[k] = 1.0 / var[k / 3].max(1e-8);
    }
    w
}

/// Step 3: temporal alignment of all demos (multivariate DTW over the absolute and relative
/// coordinates). The first reference is the medoid demo (least total DTW cost to the
/// others); then `dba_iterations` rounds of DTW barycentre averaging re-align every demo to
/// the current nominal.
pub fn align(observed: &[Observed], settings: &LearnSettings) -> Result<Aligned, LearnError> {
    settings.validate()?;
    if observed.len() < 2 {
        return Err(LearnError::TooFewDemos {
            got: observed.len(),
            min: 2,
        });
    }
    let q_ref = observed[0].coop[0].q_a;
    let mut observed = observed.to_vec();
    for o in observed.iter_mut() {
        rebranch(o, &q_ref);
    }
    let rot_scale = 0.1;
    let seqs: Vec<&[CoopPose]> = observed.iter().map(|o| o.coop.as_slice()).collect();
    let w = channel_weights(&seqs, &q_ref, rot_scale);
    let feats: Vec<Vec<[f64; 9]>> = seqs
        .iter()
        .map(|s| s.iter().map(|c| feature(c, &q_ref, rot_scale)).collect())
        .collect();
    let nd = observed.len();
    let mut total = vec![0.0; nd];
    for i in 0..nd {
        for j in i + 1..nd {
            let (c, _) = dtw(&feats[i], &feats[j], &w, settings.dtw_band);
            total[i] += c;
            total[j] += c;
        }
    }
    let medoid = (0..nd)
        .min_by(|a, b| total[*a].total_cmp(&total[*b]))
        .unwrap_or(0);
    let mut ref_feat = feats[medoid].clone();
    let mut result = None;
    for _ in 0..=settings.dba_iterations {
        let m = ref_feat.len();
        let mut demos = Vec::with_capacity(nd);
        let mut demo_times = Vec::with_capacity(nd);
        let mut costs = Vec::with_capacity(nd);
        for (d, o) in observed.iter().enumerate() {
            let (c, path) = dtw(&feats[d], &ref_feat, &w, settings.dtw_band);
            costs.push(c);
            let mut groups: Vec<Vec<usize>> = vec![Vec::new(); m];
            for (i, j) in path {
                groups[j].push(i);
            }
            let mut seq = Vec::with_capacity(m);
            let mut ts = Vec::with_capacity(m);
            for g in &groups {
                let cs: Vec<_> = g.iter().map(|i| (o.coop[*i], 1.0)).collect();
                seq.push(coop_mean(&cs));
                ts.push(g.iter().map(|i| o.times[*i]).sum::<f64>() / g.len() as f64);
            }
            continuous(&mut seq);
            demos.push(seq);
            demo_times.push(ts);
        }
        let mut times: Vec<f64> = (0..m)
            .map(|j| demo_times.iter().map(|t| t[j]).sum::<f64>() / nd as f64)
            .collect();
        for j in 1..m {
            if times[j] <= times[j - 1] {
                times[j] = times[j - 1] + 1e-6;
            }
        }
        let mean: Vec<CoopPose> = (0..m)
            .map(|j| {
                let cs: Vec<_> = demos.iter().map(|s| (s[j], 1.0)).collect();
                coop_mean(&cs)
            })
            .collect();
        ref_feat = mean.iter().map(|c| feature(c, &q_ref, rot_scale)).collect();
        result = Some(Aligned {
            times,
            demos,
            demo_times,
            medoid,
            costs,
        });
    }
    Ok(result.expect("at least one pass"))
}

/// The nominal trajectory: a uniform time grid with the mean pose and the spread.
#[derive(Debug, Clone)]
pub struct Nominal {
    /// Uniform time stamps from 0 (s).
    pub times: Vec<f64>,
    pub coop: Vec<CoopPose>,
    pub spread: Spread,
}

fn coop_lerp(a: &CoopPose, b: &CoopPose, u: f64) -> CoopPose {
    CoopPose {
        p_a: a.p_a * (1.0 - u) + b.p_a * u,
        q_a: a.q_a.slerp(&b.q_a, u),
        p_r: a.p_r * (1.0 - u) + b.p_r * u,
        q_r: a.q_r.slerp(&b.q_r, u),
    }
}

/// `observed` (the same demos as `aligned` was made from, observed another way, e.g. with the
/// hand points' orientations) resampled at the aligned time stamps of `aligned`, each sample
/// on the branch of eq. 5 of the aligned one: the same alignment, other poses.
pub fn realign(aligned: &Aligned, observed: &[Observed]) -> Aligned {
    let demos = aligned
        .demo_times
        .iter()
        .zip(observed)
        .zip(&aligned.demos)
        .map(|((ts, o), old)| {
            ts.iter()
                .zip(old)
                .map(|(t, c)| {
                    let pose = resample_coop(&o.times, &o.coop, *t);
                    let (a1, a2) = arms_from_absolute_relative(&pose);
                    coop_branch(&a1, &a2, Some(&c.q_a))
                })
                .collect()
        })
        .collect();
    Aligned {
        demos,
        ..aligned.clone()
    }
}

fn resample_coop(times: &[f64], c: &[CoopPose], t: f64) -> CoopPose {
    let n = times.len();
    let k = match times.binary_search_by(|v| v.total_cmp(&t)) {
        Ok(k) => k.min(n - 2),
        Err(0) => 0,
        Err(k) => (k - 1).min(n - 2),
    };
    let u = ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
    coop_lerp(&c[k], &c[k + 1], u)
}

fn resample_vec(times: &[f64], y: &[f64], t: f64) -> f64 {
    let mut o = [0.0];
    interp(times, y, 1, t, &mut o);
    o[0]
}

/// Step 4: the nominal mean of the aligned demos on a uniform grid at `settings.rate`, with
/// the per-phase spread kept (it bounds later corrections, the refinement tube).
pub fn nominal(aligned: &Aligned, settings: &LearnSettings) -> Result<Nominal, LearnError> {
    let m = aligned.times.len();
    if m < 2 {
        return Err(LearnError::TooFewSamples {
            demo: "nominal".into(),
            got: m,
            min: 2,
        });
    }
    let nd = aligned.demos.len() as f64;
    let mean: Vec<CoopPose> = (0..m)
        .map(|j| {
            let cs: Vec<_> = aligned.demos.iter().map(|s| (s[j], 1.0)).collect();
            coop_mean(&cs)
        })
        .collect();
    let mut sp_a = Vec::with_capacity(m);
    let mut sp_r = Vec::with_capacity(m);
    let mut sq_a = Vec::with_capacity(m);
    let mut sq_r = Vec::with_capacity(m);
    let mut st = Vec::with_capacity(m);
    for j in 0..m {
        let (mut va, mut vr, mut qa, mut qr, mut vt) = ([0.0; 3], [0.0; 3], 0.0, 0.0, 0.0);
        for (d, s) in aligned.demos.iter().enumerate() {
            let (ea, er) = (s[j].p_a - mean[j].p_a, s[j].p_r - mean[j].p_r);
            for k in 0..3 {
                va[k] += ea[k] * ea[k] / nd;
                vr[k] += er[k] * er[k] / nd;
            }
            qa += (mean[j].q_a.conj() * s[j].q_a).angle().powi(2) / nd;
            qr += (mean[j].q_r.conj() * s[j].q_r).angle().powi(2) / nd;
            vt += (aligned.demo_times[d][j] - aligned.times[j]).powi(2) / nd;
        }
        sp_a.push(va.map(f64::sqrt));
        sp_r.push(vr.map(f64::sqrt));
        sq_a.push(qa.sqrt());
        sq_r.push(qr.sqrt());
        st.push(vt.sqrt());
    }
    let dur = aligned.times[m - 1] - aligned.times[0];
    let dt = 1.0 / settings.rate;
    let n = ((dur / dt).floor() as usize + 1).max(3);
    let t0 = aligned.times[0];
    let grid: Vec<f64> = (0..n)
        .map(|k| if k + 1 == n { dur } else { k as f64 * dt })
        .collect();
    let at: Vec<f64> = aligned.times.iter().map(|t| t - t0).collect();
    let mut coop: Vec<CoopPose> = grid.iter().map(|t| resample_coop(&at, &mean, *t)).collect();
    continuous(&mut coop);
    let col = |v: &[f64], t: f64| resample_vec(&at, v, t);
    let axis = |s: &[[f64; 3]], k: usize| s.iter().map(|v| v[k]).collect::<Vec<f64>>();
    let (a0, a1, a2) = (axis(&sp_a, 0), axis(&sp_a, 1), axis(&sp_a, 2));
    let (r0, r1, r2) = (axis(&sp_r, 0), axis(&sp_r, 1), axis(&sp_r, 2));
    let spread = Spread {
        p_a: grid
            .iter()
            .map(|t| [col(&a0, *t), col(&a1, *t), col(&a2, *t)])
            .collect(),
        p_r: grid
            .iter()
            .map(|t| [col(&r0, *t), col(&r1, *t), col(&r2, *t)])
            .collect(),
        q_a: grid.iter().map(|t| col(&sq_a, *t)).collect(),
        q_r: grid.iter().map(|t| col(&sq_r, *t)).collect(),
        time: grid.iter().map(|t| col(&st, *t)).collect(),
    };
    Ok(Nominal {
        times: grid,
        coop,
        spread,
    })
}

/// Step 5: Gaussian smoothing (standard deviation `sigma` seconds) of positions and, in the
/// tangent space of each sample, of orientations (`q_k exp(sum_j w_j log(conj(q_k) q_j))`,
/// eq. 11-12).
pub fn smooth(nominal: &Nominal, sigma: f64) -> Nominal {
    let n = nominal.times.len();
    if sigma <= 0.0 || n < 3 {
        return nominal.clone();
    }
    let dt = nominal.times[1] - nominal.times[0];
    let half = ((3.0 * sigma / dt).ceil() as usize).max(1);
    let kernel: Vec<f64> = (0..=half)
        .map(|k| (-0.5 * (k as f64 * dt / sigma).powi(2)).exp())
        .collect();
    let mut out = nominal.clone();
    for k in 0..n {
        let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
        let c = &nominal.coop[k];
        let (mut pa, mut pr, mut va, mut vr, mut ws) = (
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            0.0,
        );
        for j in a..b {
            let w = kernel[j.abs_diff(k)];
            let s = &nominal.coop[j];
            pa += s.p_a * w;
            pr += s.p_r * w;
            va += (c.q_a.conj() * s.q_a).canonical().log() * w;
            vr += (c.q_r.conj() * s.q_r).canonical().log() * w;
            ws += w;
        }
        out.coop[k] = CoopPose {
            p_a: pa / ws,
            q_a: c.q_a * Quat::exp(&(va / ws)),
            p_r: pr / ws,
            q_r: c.q_r * Quat::exp(&(vr / ws)),
        };
    }
    continuous(&mut out.coop);
    out
}

/// One segment of the rough task plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub label: String,
    /// Start and end on the nominal time axis (s).
    pub t_start: f64,
    pub t_end: f64,
    /// Start and end phase (eq. 10: `x = exp(-alpha_x t / tau)`; `x_start > x_end`).
    pub x_start: f64,
    pub x_end: f64,
}

/// Speeds of the nominal per sample: `|dp_a/dt|`, `|d|p_r|/dt|` (the rate of the distance
/// between the hands, free of the demonstrated orientation's noise) and `|w_a|` (central
/// differences).
pub fn speeds(nominal: &Nominal) -> Vec<[f64; 3]> {
    let n = nominal.times.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            let h = nominal.times[b] - nominal.times[a];
            let (ca, cb) = (&nominal.coop[a], &nominal.coop[b]);
            [
                (cb.p_a - ca.p_a).norm() / h,
                (cb.p_r.norm() - ca.p_r.norm()).abs() / h,
                pbd_quat::rotation_error(&cb.q_a, &ca.q_a).norm() / h,
            ]
        })
        .collect()
}

/// Step 6: motion segmentation into a rough task plan. On the nominal smoothed further by
/// `segmentation_smoothing`, the normalised speed `s = max_c |v_c| / max_t |v_c|` over the
/// absolute translation, hand distance and absolute rotation drops below `pause_threshold` where the demonstrator pauses; every
/// interior pause of at least `min_pause` is a boundary (its middle). Segments are labelled
/// from what moves: the first is `approach`, the last `release`; in between a segment whose
/// change of the hands' distance exceeds its absolute displacement is a `relative insertion`, an
/// absolute motion mostly downwards with little rotation an `absolute insertion`, any
/// other absolute motion a `transport`; neighbours with the same label are merged.
pub fn segment(nominal: &Nominal, settings: &LearnSettings, alpha_x: f64) -> Vec<Segment> {
    let n = nominal.times.len();
    let heavy = smooth(nominal, settings.segmentation_smoothing);
    let v = speeds(&heavy);
    // per channel: subtract the noise floor (a low percentile: every channel rests for a
    // good part of the task) and normalise by the peak
    let mut floor = [0.0f64; 3];
    let mut max = [1e-9f64; 3];
    for c in 0..3 {
        let mut col: Vec<f64> = v.iter().map(|x| x[c]).collect();
        col.sort_by(f64::total_cmp);
        floor[c] =
            col[((col.len() as f64 * settings.noise_floor_quantile) as usize).min(col.len() - 1)];
        max[c] = (col[col.len() - 1] - floor[c]).max(1e-9);
    }
    let s: Vec<f64> = v
        .iter()
        .map(|x| {
            (0..3)
                .map(|c| ((x[c] - floor[c]) / max[c]).max(0.0))
                .fold(0.0, f64::max)
        })
        .collect();
    let thr = settings.pause_threshold;
    let mut boundaries = Vec::new();
    let mut pauses = Vec::new();
    let mut k = 0;
    while k < n {
        if s[k] < thr {
            let start = k;
            while k < n && s[k] < thr {
                k += 1;
            }
            let end = k - 1;
            let (ta, tb) = (nominal.times[start], nominal.times[end]);
            if start > 0 && end + 1 < n && tb - ta >= settings.min_pause {
                boundaries.push(0.5 * (ta + tb));
                pauses.push(tb - ta);
            }
        } else {
            k += 1;
        }
    }
    let tau = nominal.times[n - 1];
    // segments shorter than `min_segment` are noise: merge their two boundaries
    loop {
        let gaps: Vec<f64> = boundaries.windows(2).map(|w| w[1] - w[0]).collect();
        match gaps
            .iter()
            .enumerate()
            .filter(|(_, g)| **g < settings.min_segment)
            .min_by(|a, b| a.1.total_cmp(b.1))
        {
            Some((i, _)) => {
                // the pause-length weighted middle: a long pause outweighs a noise dip
                let (wa, wb) = (pauses[i], pauses[i + 1]);
                boundaries[i] = (wa * boundaries[i] + wb * boundaries[i + 1]) / (wa + wb);
                pauses[i] = wa + wb;
                boundaries.remove(i + 1);
                pauses.remove(i + 1);
            }
            None => break,
        }
    }
    boundaries.retain(|b| *b >= settings.min_segment && tau - *b >= settings.min_segment);
    let mut edges = vec![0.0];
    edges.extend(boundaries);
    edges.push(tau);
    let at = |t: f64| resample_coop(&nominal.times, &nominal.coop, t);
    let label_of = |edges: &[f64], i: usize| -> &'static str {
        let ns = edges.len() - 1;
        let (a, b) = (at(edges[i]), at(edges[i + 1]));
        let da = b.p_a - a.p_a;
        let dr = (b.p_r.norm() - a.p_r.norm()).abs();
        let rot = (a.q_a.conj() * b.q_a).angle();
        if i == 0 {
            "approach"
        } else if i + 1 == ns && ns > 2 {
            "release"
        } else if dr > da.norm() {
            "relative insertion"
        } else if rot < 15f64.to_radians() && -da.z > 0.7 * da.norm() {
            "absolute insertion"
        } else {
            "transport"
        }
    };
    // a plan never repeats an action back to back: merge equal neighbours
    loop {
        let ns = edges.len() - 1;
        let labels: Vec<&str> = (0..ns).map(|i| label_of(&edges, i)).collect();
        match (1..ns).find(|&i| labels[i] == labels[i - 1]) {
            Some(i) => {
                edges.remove(i);
            }
            None => break,
        }
    }
    let ns = edges.len() - 1;
    (0..ns)
        .map(|i| {
            let (ta, tb) = (edges[i], edges[i + 1]);
            Segment {
                label: label_of(&edges, i).to_string(),
                t_start: ta,
                t_end: tb,
                x_start: (-alpha_x * ta / tau).exp(),
                x_end: (-alpha_x * tb / tau).exp(),
            }
        })
        .collect()
}

/// Step 7: SS-DMP encoding of the absolute and relative trajectories (eq. 6-16), forward and
/// time-reversed (footnote 2), on one phase.
pub fn encode(nominal: &Nominal, settings: &LearnSettings) -> Result<BimanualDmp, LearnError> {
    let ds = DmpSettings::default().with_basis(settings.n_basis);
    encode_path(ds, &nominal.times, &nominal.coop)
}

/// Eq. 6-16 for a cooperative path at `times`: forward and reverse SS-DMPs with `settings`.
pub fn encode_path(
    settings: DmpSettings,
    times: &[f64],
    coop: &[CoopPose],
) -> Result<BimanualDmp, LearnError> {
    encode_path_with(&DmpFitter::new(settings, times)?, coop)
}

/// [`encode_path`] on the time grid `fitter` was built for (its basis and regressions reused).
pub fn encode_path_with(fitter: &DmpFitter, coop: &[CoopPose]) -> Result<BimanualDmp, LearnError> {
    let samples: Vec<_> = coop
        .iter()
        .map(|c| {
            (
                (c.p_a.iter().copied().collect::<Vec<f64>>(), c.q_a),
                (c.p_r.iter().copied().collect::<Vec<f64>>(), c.q_r),
            )
        })
        .collect();
    Ok(fitter.fit(&samples)?)
}

/// The DMP's state as a cooperative pose.
pub fn dmp_pose(state: &pbd_dmp::DmpState<pbd_dmp::BimanualSystem>) -> CoopPose {
    let ((a, qa), (r, qr)) = state.system();
    CoopPose {
        p_a: Vector3::new(a.y[0], a.y[1], a.y[2]),
        q_a: qa.q,
        p_r: Vector3::new(r.y[0], r.y[1], r.y[2]),
        q_r: qr.q,
    }
}

/// Plays the DMP at nominal speed (`nu = 1`) from the start and samples it every `dt`.
pub fn rollout(
    dmp: &BimanualDmp,
    dt: f64,
    duration: f64,
) -> Result<(Vec<f64>, Vec<CoopPose>), LearnError> {
    let steps = duration / dt;
    if !(dt > 0.0 && steps.is_finite() && steps >= 0.0 && steps <= MAX_ROLLOUT_STEPS as f64) {
        return Err(LearnError::BadSetting {
            name: "dt",
            value: dt,
            why: "must be > 0 with duration / dt at most 2e6 steps",
        });
    }
    let steps = steps.ceil() as usize;
    let mut state = dmp.start_state();
    let mut t = vec![0.0];
    let mut c = vec![dmp_pose(&state)];
    for k in 0..steps {
        dmp.step(&mut state, dt, 1.0)?;
        t.push((k + 1) as f64 * dt);
        c.push(dmp_pose(&state));
    }
    Ok((t, c))
}

/// Wrist (TCP) poses of a cooperative pose sequence (the exact inverse of eq. 1-5).
pub fn arms_of(coop: &[CoopPose]) -> Vec<[Pose; 2]> {
    coop.iter()
        .map(|c| {
            let (a, b) = arms_from_absolute_relative(c);
            [a, b]
        })
        .collect()
}
