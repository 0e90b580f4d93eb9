//! Incremental refinement by kinesthetic guidance (paper section III): the blend of a pushed
//! trajectory into the nominal one (eq. 19-20, as corrected in `docs/architecture.md`), the
//! path tangents that turn a push into the speed scale (eq. 18), the speed profile `nu(x)`
//! (eq. 16), the online environment-stiffness estimator (eq. 25 and the weighted least
//! squares after it) and the refined skill. The real-time recording lives in `pbd-ctrl`'s
//! teach mode; everything here is usable offline as well (e.g. on a recording read from an
//! MCAP log).

use crate::pipeline::dmp_pose;
use crate::skill::Skill;
use crate::LearnError;
use nalgebra::Vector3;
use pbd_dmp::{BimanualDmp, DmpFitter, DmpSettings, PhaseSignal};
use pbd_dualarm::{
    absolute_relative_near, arms_from_absolute_relative, with_relative, CoopPose, Pose,
};
use pbd_quat::{rotation_error, Quat};
use std::ops::Range;

/// A recorded `nu` below this is no forward stroke (a stop or a backward stroke: corrections,
/// not a speed to play back).
pub const FORWARD_MIN_NU: f64 = 0.1;

/// An environment-stiffness sample counts only where the measured force along its axis is at
/// least this [N] (the contact threshold of teach mode's estimator).
pub const STIFFNESS_MIN_FORCE: f64 = 2.0;

/// Environment stiffness above this [N/m] is fitted as this (the playback's target stiffness
/// `kappa` is 1000 N/m by default: anything stiffer gives the stiffness floor of eq. 34).
pub const STIFFNESS_FIT_MAX: f64 = 5000.0;

/// Upper bound of the nominal samples a refinement keeps (`nominal_samples`): 60 s at 100 Hz.
pub const MAX_SAMPLES: usize = 6000;

/// Eq. 19-20 (corrected) for one arm: `p' = p_n + zeta (p - p_n)`,
/// `q' = exp(zeta w / 2) q_n` with `w = 2 log(q conj(q_n))`; `zeta = 1` gives the measured pose.
pub fn blend_arm(nominal: &Pose, measured: &Pose, zeta: f64) -> Pose {
    let w = rotation_error(&measured.q, &nominal.q);
    Pose::new(
        nominal.p + (measured.p - nominal.p) * zeta,
        Quat::from_rotation_vector(&(w * zeta)) * nominal.q,
    )
}

/// The blend of section III for the bi-manual task: each arm's pose (the exact inverse of
/// eq. 1-4) is blended on its own (eq. 19-20), then the absolute/relative pose is formed again
/// on the nominal's branch of eq. 5.
pub fn blend(nominal: &CoopPose, measured: &CoopPose, zeta: f64) -> CoopPose {
    let (n1, n2) = arms_from_absolute_relative(nominal);
    let (m1, m2) = arms_from_absolute_relative(measured);
    let b1 = blend_arm(&n1, &m1, zeta);
    let b2 = blend_arm(&n2, &m2, zeta);
    // q_r keeps the sign of its branch, which the inverse of eq. 1-5 needs
    absolute_relative_near(&b1, &b2, &nominal.q_a)
}

/// Eq. 19-20 (corrected) for the relative task alone: `pose` with its relative position and
/// orientation moved from the nominal's towards the measured ones by `zeta`,
/// `p_r' = p_r,n + zeta (p_r - p_r,n)`, `q_r' = exp(zeta w / 2) q_r,n` with
/// `w = 2 log(q_r conj(q_r,n))` (on the nominal's branch of `q_r`). The relative pose is arm 2
/// in arm 1's frame (eq. 3-4), so arm 1 stays where `pose` has it and arm 2 moves.
pub fn blend_relative(
    pose: &CoopPose,
    nominal: &CoopPose,
    measured: &CoopPose,
    zeta: f64,
) -> CoopPose {
    let w = rotation_error(&measured.q_r, &nominal.q_r);
    let (arm1, _) = arms_from_absolute_relative(pose);
    with_relative(
        &arm1,
        &(nominal.p_r + (measured.p_r - nominal.p_r) * zeta),
        &(Quat::from_rotation_vector(&(w * zeta)) * nominal.q_r),
    )
}

/// The samples where the parts are joined and the environment holds the relative pose
/// (`docs/teaching.md`, the joined parts): the recorded relative task is blended there with
/// its own weight `zeta`, reached over `ramp` samples inside each end of `samples`.
#[derive(Debug, Clone, PartialEq)]
pub struct JoinedSpan {
    pub samples: Range<usize>,
    pub zeta: f64,
    pub ramp: usize,
}

impl JoinedSpan {
    /// How far sample `k` is inside the span, 0 (outside) to 1 (past the ramps).
    fn depth(&self, k: usize) -> f64 {
        if !self.samples.contains(&k) {
            return 0.0;
        }
        let ramp = self.ramp.max(1) as f64;
        let from_start = (k - self.samples.start + 1) as f64;
        let to_end = (self.samples.end - k) as f64;
        (from_start.min(to_end) / ramp).min(1.0)
    }
}

/// The nominal path sampled on a uniform time grid: what refinement edits and re-encodes.
#[derive(Debug, Clone, PartialEq)]
pub struct NominalPath {
    /// Time stamps from 0 (s), uniform.
    pub times: Vec<f64>,
    /// Phase of each sample, `x_k = exp(-alpha_x t_k / tau)` (eq. 10).
    pub phases: Vec<f64>,
    pub poses: Vec<CoopPose>,
}

impl NominalPath {
    /// Samples `dmp` at `rate` Hz from its start to `tau` (at `nu = 1`).
    pub fn sample(dmp: &BimanualDmp, rate: f64) -> Result<Self, LearnError> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(LearnError::InvalidSetting {
                name: "rate",
                reason: format!("must be finite and > 0, got {rate:?}"),
            });
        }
        let n = (dmp.tau() * rate).round() as usize + 1;
        if !(3..=MAX_SAMPLES).contains(&n) {
            return Err(LearnError::InvalidSetting {
                name: "rate",
                reason: format!("{n} samples over {:.2} s (3..={MAX_SAMPLES})", dmp.tau()),
            });
        }
        let dt = dmp.tau() / (n - 1) as f64;
        let mut state = dmp.start_state();
        let alpha = dmp.settings().alpha_x;
        let mut path = NominalPath {
            times: Vec::with_capacity(n),
            phases: Vec::with_capacity(n),
            poses: Vec::with_capacity(n),
        };
        for k in 0..n {
            if k > 0 {
                dmp.step(&mut state, dt, 1.0)?;
            }
            let t = k as f64 * dt;
            path.times.push(t);
            path.phases.push((-alpha * t / dmp.tau()).exp());
            path.poses.push(dmp_pose(&state));
        }
        Ok(path)
    }

    /// The sample index nearest to phase `x` (samples are uniform in time).
    pub fn index_of_phase(&self, x: f64, alpha_x: f64) -> usize {
        phase_index(x, alpha_x, self.times.len())
    }

    /// Re-encodes the path into forward and reverse SS-DMPs with `settings` (eq. 6-16).
    pub fn encode(&self, settings: &DmpSettings) -> Result<BimanualDmp, LearnError> {
        crate::pipeline::encode_path(*settings, &self.times, &self.poses)
    }

    /// [`NominalPath::encode`] with a fitter built for this path's times (the times do not
    /// change when a blend moves the poses).
    pub fn encode_with(&self, fitter: &DmpFitter) -> Result<BimanualDmp, LearnError> {
        crate::pipeline::encode_path_with(fitter, &self.poses)
    }

    /// Blends the recorded poses (index, pose) into the path (eq. 19-20) with weight `zeta`;
    /// a sample recorded twice counts with its last pose. Where a contiguous recorded stretch
    /// ends inside the path, its correction there (each arm's shift and turn) carries on past
    /// the end over `extend` samples and then fades out over `extend` more (a raised cosine),
    /// so the path leaves the stretch without a kink and keeps its corrected direction: the
    /// part of an insertion the operator could not reach yet follows the corrected mouth
    /// instead of heading for the walls. Samples of other stretches are not touched by that.
    /// The path's start is pinned: the weight ramps up from 0 over its first `extend` samples
    /// (the skill starts where its initial configuration puts the robot). Within `joined` the
    /// relative task of a recorded sample takes the span's weight instead of `zeta`
    /// ([`blend_relative`]; eased in from the arms' blend over the span's ramps). Returns the
    /// range of samples that changed (empty when none did).
    pub fn blend_in(
        &mut self,
        recorded: &[(usize, CoopPose)],
        zeta: f64,
        extend: usize,
        joined: Option<&JoinedSpan>,
    ) -> Range<usize> {
        let n = self.poses.len();
        let mut last: Vec<Option<CoopPose>> = vec![None; n];
        for (k, pose) in recorded {
            if *k < n {
                last[*k] = Some(*pose);
            }
        }
        let before = self.poses.clone();
        // the start pose stays (the robot starts there, in the configuration chosen for it):
        // the weight ramps up over the first `extend` samples
        let pin = |k: usize| (k as f64 / extend.max(1) as f64).min(1.0);
        let mut changed = n..0;
        let mut mark = |k: usize| changed = changed.start.min(k)..changed.end.max(k + 1);
        for k in 0..n {
            if let Some(pose) = &last[k] {
                let arms = blend(&self.poses[k], pose, zeta * pin(k));
                self.poses[k] = match joined.map(|j| (j, j.depth(k))) {
                    Some((j, depth)) if depth > 0.0 => {
                        let held = blend_relative(&arms, &self.poses[k], pose, j.zeta * pin(k));
                        blend_relative(&arms, &arms, &held, depth)
                    }
                    _ => arms,
                };
                mark(k);
            }
        }
        // carry each stretch's end corrections past its ends
        let weight = |d: usize| {
            if d <= extend {
                1.0
            } else {
                let u = (d - extend) as f64 / extend.max(1) as f64;
                0.5 * (1.0 + (std::f64::consts::PI * u.min(1.0)).cos())
            }
        };
        let mut k = 0;
        while k < n {
            if last[k].is_none() {
                k += 1;
                continue;
            }
            let a = k;
            while k < n && last[k].is_some() {
                k += 1;
            }
            let b = k - 1;
            for (end, step) in [(a, -1i64), (b, 1i64)] {
                let (c1, c2) = arm_correction(&before[end], &self.poses[end]);
                for d in 1..=2 * extend {
                    let j = end as i64 + step * d as i64;
                    if j < 0 || j >= n as i64 || last[j as usize].is_some() {
                        break;
                    }
                    let j = j as usize;
                    self.poses[j] = apply_correction(&self.poses[j], &c1, &c2, weight(d) * pin(j));
                    mark(j);
                }
            }
        }
        if changed.is_empty() {
            0..0
        } else {
            changed
        }
    }
}

/// Each arm's shift and turn (rotation vector) from `from` to `to` (world axes).
type ArmCorrection = (Vector3<f64>, Vector3<f64>);

fn arm_correction(from: &CoopPose, to: &CoopPose) -> (ArmCorrection, ArmCorrection) {
    let (f1, f2) = arms_from_absolute_relative(from);
    let (t1, t2) = arms_from_absolute_relative(to);
    (
        (t1.p - f1.p, rotation_error(&t1.q, &f1.q)),
        (t2.p - f2.p, rotation_error(&t2.q, &f2.q)),
    )
}

fn apply_correction(c: &CoopPose, c1: &ArmCorrection, c2: &ArmCorrection, w: f64) -> CoopPose {
    let (a1, a2) = arms_from_absolute_relative(c);
    let moved = |a: &Pose, k: &ArmCorrection| {
        Pose::new(a.p + k.0 * w, Quat::from_rotation_vector(&(k.1 * w)) * a.q)
    };
    absolute_relative_near(&moved(&a1, c1), &moved(&a2, c2), &c.q_a)
}

/// Index of phase `x` on `n` samples uniform in time from `x = 1` to `x = exp(-alpha_x)`.
pub fn phase_index(x: f64, alpha_x: f64, n: usize) -> usize {
    if n < 2 || !x.is_finite() || x <= 0.0 {
        return if x >= 1.0 || n < 2 {
            0
        } else {
            n.saturating_sub(1)
        };
    }
    let s = -x.ln() / alpha_x; // t / tau
    ((s * (n - 1) as f64).round().max(0.0) as usize).min(n - 1)
}

/// Unit path directions per sample for eq. 18: the positional tangent `t` over `[p_a; p_r]`
/// and the rotation axis `s` over `[w_a; w_r]` (6-D each, world / absolute frame as the task
/// velocities). Where the path pauses (t = dp/dx undefined, docs/architecture.md errata on eq. 18) the chord to
/// the nearest sample at least `min_step` (m, rad) away is used, ahead of the sample, or behind
/// it at the end of the path: an operator can push through a pause. A path that never moves
/// that far gets zeros (no push moves it).
pub fn tangents(poses: &[CoopPose], min_step: [f64; 2]) -> Vec<[f64; 12]> {
    PathTangents::new(poses, min_step).dirs
}

/// [`tangents`] kept up to date as the path changes: each sample remembers which samples its
/// chords read, so after a blend only the samples whose chords read a changed one are
/// computed again (the teaching worker's re-encode, docs/teaching.md).
#[derive(Debug, Clone)]
pub struct PathTangents {
    /// Per sample: `[t; s]` as [`tangents`] returns them.
    pub dirs: Vec<[f64; 12]>,
    /// Per sample and chord (`t`, `s`): the samples its search read (inclusive).
    reads: Vec<[(usize, usize); 2]>,
    /// Per chord and sample: each task's path length from the start, an upper bound of every
    /// chord between two samples (`[|p_a|, |p_r|]` in m, `[|w_a|, |w_r|]` in rad), so that a
    /// search skips the samples too near to reach `min_step` (pauses, slow turns) without
    /// computing their chords.
    lengths: [Vec<[f64; 2]>; 2],
    min_step: [f64; 2],
}

impl PathTangents {
    pub fn new(poses: &[CoopPose], min_step: [f64; 2]) -> Self {
        let n = poses.len();
        let mut t = PathTangents {
            dirs: vec![[0.0; 12]; n],
            reads: vec![[(0, 0); 2]; n],
            lengths: [vec![[0.0; 2]; n], vec![[0.0; 2]; n]],
            min_step,
        };
        t.measure(poses);
        for k in 0..n {
            t.compute(poses, k);
        }
        t
    }

    /// Brings the directions up to date after the samples in `changed` moved (`poses` has the
    /// same length as at [`PathTangents::new`]).
    pub fn update(&mut self, poses: &[CoopPose], changed: Range<usize>) {
        if changed.is_empty() {
            return;
        }
        self.measure(poses);
        for k in 0..poses.len().min(self.dirs.len()) {
            let touched = |&(lo, hi): &(usize, usize)| lo < changed.end && hi >= changed.start;
            if self.reads[k].iter().any(touched) {
                self.compute(poses, k);
            }
        }
    }

    /// The path lengths of [`PathTangents::lengths`]; a turn's angle is bounded by its
    /// half-angle sine `s` as `2 s / sqrt(1 - s^2)` (no logarithm needed for a bound).
    fn measure(&mut self, poses: &[CoopPose]) {
        let angle = |a: &Quat, b: &Quat| {
            let s2 = (*a * b.conj()).vector().norm_squared();
            if s2 < 0.5 {
                2.0 * (s2 / (1.0 - s2)).sqrt()
            } else {
                std::f64::consts::PI
            }
        };
        for k in 1..poses.len().min(self.dirs.len()) {
            let (a, b) = (&poses[k - 1], &poses[k]);
            let [p, w] = &mut self.lengths;
            p[k] = [
                p[k - 1][0] + (b.p_a - a.p_a).norm(),
                p[k - 1][1] + (b.p_r - a.p_r).norm(),
            ];
            w[k] = [
                w[k - 1][0] + angle(&b.q_a, &a.q_a),
                w[k - 1][1] + angle(&b.q_r, &a.q_r),
            ];
        }
    }

    fn compute(&mut self, poses: &[CoopPose], k: usize) {
        let n = poses.len();
        let pos = |c: &CoopPose| [c.p_a.x, c.p_a.y, c.p_a.z, c.p_r.x, c.p_r.y, c.p_r.z];
        for which in 0..2 {
            let d = |j: usize| -> [f64; 6] {
                if which == 0 {
                    let (a, b) = (pos(&poses[k]), pos(&poses[j]));
                    std::array::from_fn(|i| b[i] - a[i])
                } else {
                    let wa = rotation_error(&poses[j].q_a, &poses[k].q_a);
                    let wr = rotation_error(&poses[j].q_r, &poses[k].q_r);
                    [wa.x, wa.y, wa.z, wr.x, wr.y, wr.z]
                }
            };
            let norm = |v: &[f64; 6]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let min = self.min_step[which];
            let far = |j: usize| norm(&d(j)) >= min;
            // the chord between samples i < j is at most the path length between them, which
            // grows with j - i: the samples nearer than that cannot be far (the margin covers
            // the rounding of the sums)
            let lengths = &self.lengths[which];
            let may_reach = |i: &[f64; 2], j: &[f64; 2]| {
                ((j[0] - i[0]).powi(2) + (j[1] - i[1]).powi(2)) * (1.0 + 1e-9) >= min * min
            };
            let ahead = k + 1 + lengths[k + 1..].partition_point(|j| !may_reach(&lengths[k], j));
            let behind = || lengths[..k].partition_point(|i| may_reach(i, &lengths[k]));
            // ahead of the sample, else behind it (the path's end), else nothing moves
            let (found, reads) = match (ahead..n).find(|&j| far(j)) {
                Some(j) => (Some(d(j)), (k, j)),
                None => match (0..behind()).rev().find(|&j| far(j)) {
                    Some(j) => (Some(d(j).map(|x| -x)), (j, n - 1)),
                    None => (None, (0, n - 1)),
                },
            };
            let dir = found.map_or([0.0; 6], |v| {
                let l = norm(&v);
                v.map(|x| x / l)
            });
            self.dirs[k][6 * which..6 * which + 6].copy_from_slice(&dir);
            self.reads[k][which] = reads;
        }
    }
}

/// Settings of [`StiffnessEstimator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSettings {
    /// Forgetting factor `alpha_s` in (0, 1]: `w_s(x_i) = alpha_s w_s(x_{i-1})`.
    pub alpha_s: f64,
    /// Window length `L` (samples), 1..=[`MAX_WINDOW`].
    pub window: usize,
    /// Force magnitude (N) above which contact starts; `p_0` is the position there.
    pub contact_force: f64,
    /// Displacements smaller than this (m) carry no stiffness information.
    pub min_displacement: f64,
}

/// Upper bound of [`EstimatorSettings::window`].
pub const MAX_WINDOW: usize = 4096;

impl Default for EstimatorSettings {
    fn default() -> Self {
        EstimatorSettings {
            alpha_s: 0.95,
            window: 40,
            contact_force: 2.0,
            min_displacement: 1e-6,
        }
    }
}

impl EstimatorSettings {
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad =
            |name: &'static str, reason: String| Err(LearnError::InvalidSetting { name, reason });
        if !(self.alpha_s.is_finite() && self.alpha_s > 0.0 && self.alpha_s <= 1.0) {
            return bad(
                "alpha_s",
                format!("must be in (0, 1], got {}", self.alpha_s),
            );
        }
        if !(1..=MAX_WINDOW).contains(&self.window) {
            return bad(
                "window",
                format!("must be in 1..={MAX_WINDOW}, got {}", self.window),
            );
        }
        if !(self.contact_force.is_finite() && self.contact_force > 0.0) {
            return bad(
                "contact_force",
                format!("must be finite and > 0, got {}", self.contact_force),
            );
        }
        if !(self.min_displacement.is_finite() && self.min_displacement >= 0.0) {
            return bad(
                "min_displacement",
                format!("must be finite and >= 0, got {}", self.min_displacement),
            );
        }
        Ok(())
    }
}

/// Eq. 25 and the exponentially weighted least squares after it, per axis of one 3-D task
/// coordinate (absolute or relative position): `F_i = Sigma_i (p_i - p_{0,i})`,
/// `Sigma_i = (X^T W_s X)^-1 X^T W_s Y` over the last `L` samples with weights `alpha_s^age`.
/// Contact starts where `|F|` first exceeds `contact_force` (re-armed when it falls below half
/// of it; before contact `Sigma = 0`); the contact position `p_0` is estimated with `Sigma`
/// (an intercept in the regression: detecting contact by a force threshold places the onset
/// past the true contact point, which would bias `Sigma` upwards). Allocation-free after
/// [`StiffnessEstimator::new`].
#[derive(Debug, Clone)]
pub struct StiffnessEstimator {
    settings: EstimatorSettings,
    x: Vec<[f64; 3]>,
    y: Vec<[f64; 3]>,
    head: usize,
    len: usize,
    p0: Option<[f64; 3]>,
    sigma: [f64; 3],
}

impl StiffnessEstimator {
    pub fn new(settings: EstimatorSettings) -> Result<Self, LearnError> {
        settings.validate()?;
        Ok(StiffnessEstimator {
            settings,
            x: vec![[0.0; 3]; settings.window],
            y: vec![[0.0; 3]; settings.window],
            head: 0,
            len: 0,
            p0: None,
            sigma: [0.0; 3],
        })
    }

    /// Adds one sample (position `p`, force `f` on the environment) and returns `Sigma`.
    pub fn update(&mut self, p: &Vector3<f64>, f: &Vector3<f64>) -> [f64; 3] {
        let fm = f.norm();
        if self.p0.is_none() && fm >= self.settings.contact_force {
            self.p0 = Some([p.x, p.y, p.z]);
            self.len = 0;
        } else if self.p0.is_some() && fm < 0.5 * self.settings.contact_force {
            self.p0 = None;
            self.len = 0;
            self.sigma = [0.0; 3];
        }
        let Some(p0) = self.p0 else {
            return self.sigma;
        };
        let l = self.settings.window;
        self.x[self.head] = [p.x - p0[0], p.y - p0[1], p.z - p0[2]];
        self.y[self.head] = [f.x, f.y, f.z];
        self.head = (self.head + 1) % l;
        self.len = (self.len + 1).min(l);
        for i in 0..3 {
            // weighted affine fit F = Sigma (p - p_onset) + b: the contact position
            // p_0 = p_onset - b / Sigma is estimated with the stiffness
            let (mut s0, mut sx, mut sy, mut sxx, mut sxy, mut w) = (0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
            for age in 0..self.len {
                let j = (self.head + l - 1 - age) % l;
                let (x, y) = (self.x[j][i], self.y[j][i]);
                s0 += w;
                sx += w * x;
                sy += w * y;
                sxx += w * x * x;
                sxy += w * x * y;
                w *= self.settings.alpha_s;
            }
            let var = sxx - sx * sx / s0;
            let min = self.settings.min_displacement;
            // keep the last estimate while the window holds no displacement along this axis
            if var > min * min {
                self.sigma[i] = (sxy - sx * sy / s0) / var;
            }
        }
        self.sigma
    }

    /// The current estimate.
    pub fn sigma(&self) -> [f64; 3] {
        self.sigma
    }

    /// The position where contact was detected (the force threshold), once it started.
    pub fn contact_onset(&self) -> Option<[f64; 3]> {
        self.p0
    }
}

/// Phase-indexed profiles recorded during teaching: per nominal sample the last value seen when
/// the phase crossed it (`None`: never reached).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Profiles {
    /// Speed scale `nu` of the speed-learning pass (eq. 16).
    pub nu: Vec<Option<f64>>,
    /// Measured absolute and relative wrench `[F_a, M_a, F_r, M_r]` (eq. 21-24).
    pub force: Vec<Option<[f64; 12]>>,
    /// Estimated environment stiffness `[Sigma_a, Sigma_r]` (diagonals, eq. 25).
    pub stiffness: Vec<Option<[f64; 6]>>,
}

/// Fits a phase signal to the recorded samples of a profile (eq. 16); `None` when fewer than
/// two samples were recorded.
pub fn fit_profile<const D: usize>(
    settings: &DmpSettings,
    phases: &[f64],
    values: &[Option<[f64; D]>],
) -> Result<Option<PhaseSignal>, LearnError> {
    let mut x = Vec::new();
    let mut v = Vec::new();
    for (p, val) in phases.iter().zip(values) {
        if let Some(val) = val {
            x.push(*p);
            v.extend_from_slice(val);
        }
    }
    if x.len() < 2 {
        return Ok(None);
    }
    // fit on increasing phase (time runs the other way)
    let idx: Vec<usize> = (0..x.len()).rev().collect();
    let xs: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
    let vs: Vec<f64> = idx
        .iter()
        .flat_map(|&i| v[i * D..(i + 1) * D].to_vec())
        .collect();
    Ok(Some(PhaseSignal::fit(settings, &xs, &vs, D)?))
}

/// `values` with every unrecorded sample set to the nearest recorded one (ties: the earlier);
/// all `None` stays all `None`.
pub fn fill_nearest<T: Copy>(values: &[Option<T>]) -> Vec<Option<T>> {
    let recorded: Vec<usize> = (0..values.len()).filter(|&k| values[k].is_some()).collect();
    if recorded.is_empty() {
        return values.to_vec();
    }
    (0..values.len())
        .map(|k| {
            let j = match recorded.binary_search(&k) {
                Ok(i) => recorded[i],
                Err(0) => recorded[0],
                Err(i) if i == recorded.len() => recorded[i - 1],
                Err(i) => {
                    let (a, b) = (recorded[i - 1], recorded[i]);
                    if k - a <= b - k {
                        a
                    } else {
                        b
                    }
                }
            };
            values[j]
        })
        .collect()
}

/// The refined skill: `base` with the re-encoded DMP and the refinement slots filled (nu,
/// force, stiffness fitted over the whole path; cycles). With `model`, the initial
/// configuration is optimised again along the refined path (`crate::config::optimise` with
/// the skill's configuration settings): the path the robot now follows may need another
/// redundancy resolution than the observed one (a corrected hand orientation can bring a wrist
/// to its limit or singularity). Where this session never went, `base`'s profiles (an earlier
/// session) carry on; `nu` keeps the forward strokes only (`nu >= FORWARD_MIN_NU`: a stop or a backward stroke is a
/// correction, not a speed to play back); where no session went, `nu` continues the nearest recorded speed (a
/// skill must not stop where nobody pushed), the force and the environment stiffness are zero
/// (no contact was seen there); a stiffness sample counts only along axes whose measured force
/// reaches [`STIFFNESS_MIN_FORCE`]. The `W_a` schedule is derived from the absolute force
/// ([`w_a_schedule`], [`WaSettings::default`]); without an absolute contact it stays `None`.
pub fn refined_skill(
    base: &Skill,
    path: &NominalPath,
    profiles: &Profiles,
    cycles: u32,
    model: Option<&pbd_dualarm::Model>,
) -> Result<Skill, LearnError> {
    let settings = *base.dmp.settings();
    let mut skill = base.clone();
    skill.dmp = path.encode(&settings)?;
    // where this session did not go, the base skill's profiles (an earlier session) carry on
    let r = &base.refinement;
    // the speed of a playback is the forward speed: a backward stroke is a correction
    let forward: Vec<Option<[f64; 1]>> = profiles
        .nu
        .iter()
        .map(|v| v.filter(|v| *v >= FORWARD_MIN_NU).map(|v| [v]))
        .collect();
    let nu = merged(&path.phases, &forward, &r.nu)?;
    let force = merged(&path.phases, &profiles.force, &r.force)?;
    // an axis the environment does not push back along has no environment stiffness: the
    // estimate there is what fast free-space pushes make of inertia and noise
    let gated: Vec<Option<[f64; 6]>> = profiles
        .stiffness
        .iter()
        .zip(&profiles.force)
        .map(|(s, f)| {
            s.map(|s| {
                let f = f.unwrap_or([0.0; 12]);
                std::array::from_fn(|i| {
                    let axis = if i < 3 { i } else { 3 + i };
                    if f[axis].abs() >= STIFFNESS_MIN_FORCE {
                        s[i]
                    } else {
                        0.0
                    }
                })
            })
        })
        .collect();
    let stiffness = merged(&path.phases, &gated, &r.stiffness)?;
    let fitted_nu = fit_profile(&settings, &path.phases, &fill_nearest(&nu))?;
    let touched = force.iter().any(Option::is_some);
    let (fitted_force, fitted_stiffness) = if touched {
        // where teaching never went there was no contact
        let zeros = |v: &[Option<[f64; 12]>]| {
            v.iter()
                .map(|x| Some(x.unwrap_or([0.0; 12])))
                .collect::<Vec<_>>()
        };
        // the estimate is bounded before the fit: a latched or welded coupling reads as
        // 1e5-1e6 N/m, which would make the fit ring (eq. 34 needs nothing above kappa)
        let zeros6 = |v: &[Option<[f64; 6]>]| {
            v.iter()
                .map(|x| {
                    Some(
                        x.unwrap_or([0.0; 6])
                            .map(|s| s.clamp(0.0, STIFFNESS_FIT_MAX)),
                    )
                })
                .collect::<Vec<_>>()
        };
        (
            fit_profile(&settings, &path.phases, &zeros(&force))?,
            fit_profile(&settings, &path.phases, &zeros6(&stiffness))?,
        )
    } else {
        (None, None)
    };
    // the W_a schedule from the recorded absolute forces (same weight on its 6 axes)
    let w_a = if touched {
        let f_a: Vec<f64> = force
            .iter()
            .map(|f| f.map_or(0.0, |f| Vector3::new(f[0], f[1], f[2]).norm()))
            .collect();
        match w_a_schedule(&path.times, &f_a, &WaSettings::default())? {
            Some(w) => {
                let rows: Vec<Option<[f64; 6]>> = w.iter().map(|w| Some([*w; 6])).collect();
                fit_profile(&settings, &path.phases, &rows)?
            }
            None => None,
        }
    } else {
        None
    };
    skill.refinement.w_a = w_a.or(r.w_a.clone());
    skill.refinement.nu = fitted_nu.or(r.nu.clone());
    skill.refinement.force = fitted_force.or(r.force.clone());
    skill.refinement.stiffness = fitted_stiffness.or(r.stiffness.clone());
    skill.refinement.cycles = base.refinement.cycles + cycles;
    if let Some(model) = model {
        let config = &base.provenance.config_settings;
        let step = ((1.0 / (path.times[1] - path.times[0])) / config.path_rate)
            .round()
            .max(1.0) as usize;
        let mut picked: Vec<usize> = (0..path.poses.len()).step_by(step).collect();
        if picked.last() != Some(&(path.poses.len() - 1)) {
            picked.push(path.poses.len() - 1);
        }
        let arms: Vec<[Pose; 2]> = picked
            .iter()
            .map(|&k| {
                let (a, b) = arms_from_absolute_relative(&path.poses[k]);
                [a, b]
            })
            .collect();
        let result = crate::config::optimise(model, &arms, config, |_, _| {})?;
        skill.initial_configuration = crate::skill::InitialConfiguration::from_result(
            &result,
            config,
            picked.iter().map(|&k| path.phases[k]).collect(),
        );
    }
    Ok(skill)
}

/// How the absolute-task weight `W_a` (eq. 28-32) is scheduled from the learned force profile
/// (paper section V: only the relative task matters until the parts meet the environment, and
/// the weights are raised before an absolute force is detected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaSettings {
    /// An absolute force `|F_a|` above this marks the absolute contact onset [N], > 0.
    pub onset_force: f64,
    /// The force is the running median over this window [s of nominal time], >= 0 (a person
    /// pushing hard accelerates the parts: short inertial spikes of a few newtons are no
    /// contact).
    pub median_s: f64,
    /// The weight is fully up this long before the onset [s of nominal time], >= 0.
    pub lead_s: f64,
    /// Duration of the smooth (C2, quintic) rise from `low` to 1 [s], > 0.
    pub ramp_s: f64,
    /// The weight before the rise, in [0, 1]. Not 0 by default: in eq. 32 a weight `w` of
    /// the absolute rows takes effect once `w^2 J_a H^-1 J_a^T` outgrows `lambda`, so a rise
    /// from exactly 0 switches the absolute feed-forward on within a few per cent of the ramp
    /// (a jerk that drove a wrist into its limit in the plant); at 0.05 the absolute spring is
    /// 1/20 of its stiffness and the rise is smooth (the paper: "very low values of weights are
    /// needed to enable execution of the absolute task also").
    pub low: f64,
}

impl Default for WaSettings {
    fn default() -> Self {
        WaSettings {
            onset_force: 5.0,
            median_s: 0.3,
            lead_s: 0.5,
            ramp_s: 2.0,
            low: 0.05,
        }
    }
}

/// The `W_a` weight at each nominal time `times` (s, increasing) from the absolute force
/// magnitudes `f_a` recorded there: `low` until `t_on - lead_s - ramp_s`, a quintic
/// smooth-step (zero first and second derivative at both ends, so the torques and joint
/// velocities have no jump) up to 1 at `t_on - lead_s`, 1 after, where `t_on` is the first
/// time the running median of `|F_a|` over `median_s` reaches `onset_force`. `None` when no
/// absolute contact was recorded (keep `W_a = I`).
pub fn w_a_schedule(
    times: &[f64],
    f_a: &[f64],
    s: &WaSettings,
) -> Result<Option<Vec<f64>>, LearnError> {
    let bad = |reason: &str| {
        Err(LearnError::InvalidSetting {
            name: "w_a schedule",
            reason: reason.into(),
        })
    };
    if !(s.onset_force.is_finite() && s.onset_force > 0.0) {
        return bad("onset_force must be finite and > 0");
    }
    if !(s.median_s.is_finite() && s.median_s >= 0.0) {
        return bad("median_s must be finite and >= 0");
    }
    if !(s.lead_s.is_finite() && s.lead_s >= 0.0 && s.ramp_s.is_finite() && s.ramp_s > 0.0) {
        return bad("lead_s must be >= 0 and ramp_s > 0");
    }
    if !(s.low.is_finite() && (0.0..=1.0).contains(&s.low)) {
        return bad("low must be in [0, 1]");
    }
    if times.len() != f_a.len() {
        return bad("times and forces differ in length");
    }
    if times.iter().chain(f_a).any(|v| !v.is_finite()) {
        return bad("non-finite time or force");
    }
    let half = s.median_s / 2.0;
    let mut window = Vec::new();
    let onset = (0..times.len()).find(|&k| {
        window.clear();
        window.extend(
            (0..times.len())
                .filter(|&j| (times[j] - times[k]).abs() <= half)
                .map(|j| f_a[j]),
        );
        window.sort_by(f64::total_cmp);
        window[window.len() / 2] >= s.onset_force
    });
    let Some(k) = onset else {
        return Ok(None);
    };
    let full = times[k] - s.lead_s;
    let start = full - s.ramp_s;
    Ok(Some(
        times
            .iter()
            .map(|&t| {
                let u = ((t - start) / s.ramp_s).clamp(0.0, 1.0);
                let smooth = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                s.low + (1.0 - s.low) * smooth
            })
            .collect(),
    ))
}

/// A recorded profile with the unrecorded samples taken from `earlier` (a previous session's
/// fitted profile) where there is one.
fn merged<const D: usize>(
    phases: &[f64],
    recorded: &[Option<[f64; D]>],
    earlier: &Option<PhaseSignal>,
) -> Result<Vec<Option<[f64; D]>>, LearnError> {
    let Some(e) = earlier.as_ref().filter(|e| e.dim() == D) else {
        return Ok(recorded.to_vec());
    };
    phases
        .iter()
        .zip(recorded)
        .map(|(x, v)| match v {
            Some(v) => Ok(Some(*v)),
            None => {
                let y = e.eval(*x)?;
                Ok(Some(std::array::from_fn(|i| y[i])))
            }
        })
        .collect()
}

/// A position as a `[p_a; p_r]` 6-vector (the order of [`tangents`]).
pub fn task_position(c: &CoopPose) -> [f64; 6] {
    [c.p_a.x, c.p_a.y, c.p_a.z, c.p_r.x, c.p_r.y, c.p_r.z]
}

/// `c` with its position moved by `d` (`[p_a; p_r]`).
pub fn shifted(c: &CoopPose, d: &[f64; 6]) -> CoopPose {
    CoopPose {
        p_a: c.p_a + Vector3::new(d[0], d[1], d[2]),
        p_r: c.p_r + Vector3::new(d[3], d[4], d[5]),
        ..*c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pbd_dualarm::absolute_relative;

    fn pose(x: f64, angle: f64) -> CoopPose {
        let q1 = Quat::from_axis_angle(&Vector3::z(), angle).unwrap();
        let q2 = Quat::from_axis_angle(&Vector3::x(), 0.3).unwrap() * q1;
        absolute_relative(
            &Pose::new(Vector3::new(x, 0.1, 0.9), q1),
            &Pose::new(Vector3::new(x, -0.2, 0.95), q2),
        )
    }

    #[test]
    fn blend_is_eq_19_20_per_arm() {
        let n = pose(0.4, 0.1);
        let m = pose(0.5, 0.5);
        // zeta = 0 keeps the nominal, zeta = 1 gives the measured pose
        let b0 = blend(&n, &m, 0.0);
        let b1 = blend(&n, &m, 1.0);
        assert!((b0.p_a - n.p_a).norm() < 1e-12 && (b1.p_a - m.p_a).norm() < 1e-12);
        assert!(rotation_error(&b1.q_a, &m.q_a).norm() < 1e-9);
        assert!(rotation_error(&b1.q_r, &m.q_r).norm() < 1e-9);
        // zeta = 0.8: each arm 80 % of the way, position and angle (closed form)
        let b = blend(&n, &m, 0.8);
        let (a1, _) = arms_from_absolute_relative(&b);
        let (n1, _) = arms_from_absolute_relative(&n);
        assert!((a1.p.x - (0.4 + 0.8 * 0.1)).abs() < 1e-12);
        let turned = rotation_error(&a1.q, &n1.q);
        assert!((turned.z - 0.8 * 0.4).abs() < 1e-9, "{turned:?}");
        assert!(
            b.q_r
                .to_array()
                .iter()
                .zip(n.q_r.to_array())
                .map(|(a, b)| a * b)
                .sum::<f64>()
                > 0.0
        );
    }

    #[test]
    fn tangents_bridge_a_pause() {
        // moves along x, pauses (5 equal samples), moves along y
        let mut poses = Vec::new();
        for k in 0..5 {
            poses.push(pose(0.4 + 0.01 * k as f64, 0.0));
        }
        for _ in 0..5 {
            poses.push(pose(0.44, 0.0));
        }
        for k in 1..5 {
            let mut p = pose(0.44, 0.0);
            p.p_a.y += 0.01 * k as f64;
            poses.push(p);
        }
        let t = tangents(&poses, [1e-3, 1e-3]);
        assert!((t[0][0] - 1.0).abs() < 1e-9, "{:?}", t[0]);
        // inside the pause: the chord to the next sample that moves (along y)
        assert!((t[6][1] - 1.0).abs() < 1e-9, "{:?}", t[6]);
        // the last sample: the chord from behind
        assert!((t[13][1] - 1.0).abs() < 1e-9, "{:?}", t[13]);
        // no rotation anywhere: s = 0
        assert!(t.iter().all(|v| v[6..].iter().all(|x| *x == 0.0)));
    }

    #[test]
    fn updated_tangents_equal_tangents_computed_afresh() {
        // a path with pauses in position and in rotation, blended twice: after each blend the
        // updated directions are those of the new path computed from scratch
        let mut poses = Vec::new();
        for k in 0..120 {
            let s = (k as f64 / 20.0).floor() * 0.02 + if k % 40 < 20 { 0.0 } else { 0.001 };
            poses.push(pose(0.4 + s, 0.01 * (k / 7) as f64));
        }
        let mut path = NominalPath {
            times: (0..120).map(|k| k as f64 * 0.01).collect(),
            phases: vec![1.0; 120],
            poses,
        };
        let step = [0.015, 0.02];
        let mut t = PathTangents::new(&path.poses, step);
        for (stretch, dz) in [(30..50, 0.02), (100..118, -0.03)] {
            let rec: Vec<(usize, CoopPose)> = stretch
                .map(|k| {
                    let mut p = path.poses[k];
                    p.p_r.z += dz;
                    p.q_r = Quat::from_axis_angle(&Vector3::y(), 0.2).unwrap() * p.q_r;
                    (k, p)
                })
                .collect();
            let changed = path.blend_in(&rec, 0.8, 4, None);
            assert!(!changed.is_empty());
            t.update(&path.poses, changed);
            assert_eq!(t.dirs, tangents(&path.poses, step));
        }
        // nothing changed: nothing to do
        let before = t.dirs.clone();
        t.update(&path.poses, 0..0);
        assert_eq!(t.dirs, before);
    }

    #[test]
    fn tangents_skip_only_samples_that_cannot_reach_the_step() {
        // oracle: every sample ahead (then behind) tried in turn with the exact chord
        let exhaustive = |poses: &[CoopPose], min: [f64; 2]| -> Vec<[f64; 12]> {
            let chord = |k: usize, j: usize| -> [[f64; 6]; 2] {
                let (a, b) = (task_position(&poses[k]), task_position(&poses[j]));
                let wa = rotation_error(&poses[j].q_a, &poses[k].q_a);
                let wr = rotation_error(&poses[j].q_r, &poses[k].q_r);
                [
                    std::array::from_fn(|i| b[i] - a[i]),
                    [wa.x, wa.y, wa.z, wr.x, wr.y, wr.z],
                ]
            };
            let norm = |v: &[f64; 6]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            (0..poses.len())
                .map(|k| {
                    let mut out = [0.0; 12];
                    for w in 0..2 {
                        let far = |j: &usize| norm(&chord(k, *j)[w]) >= min[w];
                        let v = match (k + 1..poses.len()).find(far) {
                            Some(j) => chord(k, j)[w],
                            None => (0..k)
                                .rev()
                                .find(far)
                                .map_or([0.0; 6], |j| chord(k, j)[w].map(|x| -x)),
                        };
                        let l = norm(&v);
                        if l > 0.0 {
                            out[6 * w..6 * w + 6].copy_from_slice(&v.map(|x| x / l));
                        }
                    }
                    out
                })
                .collect()
        };
        // moves and pauses, a slow turn, a turn back and forth, a stretch that never turns
        let poses: Vec<CoopPose> = (0..300)
            .map(|k| {
                let u = k as f64;
                let x = 0.4 + 0.002 * (u.min(80.0) + (u - 150.0).max(0.0));
                let angle = if k < 200 {
                    0.0004 * u + 0.02 * (u / 9.0).sin()
                } else {
                    0.08
                };
                pose(x, angle)
            })
            .collect();
        for step in [[0.03, 0.03], [0.015, 0.005], [0.5, 1.0]] {
            assert_eq!(
                PathTangents::new(&poses, step).dirs,
                exhaustive(&poses, step),
                "{step:?}"
            );
        }
    }

    #[test]
    fn estimator_recovers_a_spring_and_its_contact_point() {
        let mut e = StiffnessEstimator::new(EstimatorSettings::default()).unwrap();
        let p0 = Vector3::new(0.5, 0.0, 0.9);
        let k = Vector3::new(2000.0, 0.0, 20000.0);
        let mut rng = crate::synth::Rng::new(3);
        let mut sigma = [0.0; 3];
        for i in 0..400 {
            // free motion first, then pressing in along x and z
            let s = (i as f64 - 100.0).max(0.0) * 2e-5;
            let p = p0 + Vector3::new(s + 0.002, 0.01 * (i as f64 * 0.05).sin(), 0.5 * s + 1e-4);
            let pen = (p - p0).map(|v| v.max(0.0));
            let f = if i < 100 {
                Vector3::new(0.1, 0.0, 0.0)
            } else {
                k.component_mul(&pen) + rng.normal3(0.05)
            };
            sigma = e.update(&p, &f);
        }
        assert!((sigma[0] - 2000.0).abs() < 0.1 * 2000.0, "{sigma:?}");
        assert!((sigma[2] - 20000.0).abs() < 0.1 * 20000.0, "{sigma:?}");
        assert!(sigma[1].abs() < 200.0, "{sigma:?}");
        // contact started at the first sample above 2 N, not at p0 itself
        assert!(e.contact_onset().is_some());
        assert!(StiffnessEstimator::new(EstimatorSettings {
            window: 0,
            ..Default::default()
        })
        .is_err());
        assert!(StiffnessEstimator::new(EstimatorSettings {
            alpha_s: f64::NAN,
            ..Default::default()
        })
        .is_err());
    }

    /// 40 samples 1 mm apart along x, and the path of them.
    fn straight_path() -> (Vec<CoopPose>, NominalPath) {
        let poses: Vec<CoopPose> = (0..40).map(|k| pose(0.4 + 0.001 * k as f64, 0.0)).collect();
        let path = NominalPath {
            times: (0..40).map(|k| k as f64 * 0.01).collect(),
            phases: vec![1.0; 40],
            poses: poses.clone(),
        };
        (poses, path)
    }

    #[test]
    fn blend_in_carries_the_correction_past_a_stretch_end() {
        let (poses, mut path) = straight_path();
        // samples 10..=19 pushed 1 cm along z
        let rec: Vec<(usize, CoopPose)> = (10..20)
            .map(|k| {
                let mut p = poses[k];
                p.p_a.z += 0.01;
                (k, p)
            })
            .collect();
        // the stretch, 8 samples past each end
        assert_eq!(path.blend_in(&rec, 0.8, 4, None), 2..28);
        let dz = |k: usize| path.poses[k].p_a.z - poses[k].p_a.z;
        for k in 6..=23 {
            // the stretch, and its end corrections carried on for 4 samples both ways
            assert!((dz(k) - 0.008).abs() < 1e-12, "{k}: {}", dz(k));
        }
        // then a raised-cosine fade over 4 samples, then untouched
        assert!((dz(25) - 0.004).abs() < 1e-12, "{}", dz(25));
        assert!(dz(24) < 0.008 && dz(24) > dz(25) && dz(26) < dz(25) && dz(27) < 1e-12);
        assert!(dz(28).abs() < 1e-15 && dz(39).abs() < 1e-15);
        assert!((dz(4) - 0.004).abs() < 1e-12, "{}", dz(4));
        // the path's start is pinned (weight k / 4 on the first 4 samples)
        let w3 = 0.5 * (1.0 + (0.75 * std::f64::consts::PI).cos()) * 0.75;
        assert!((dz(3) - 0.008 * w3).abs() < 1e-12, "{}", dz(3));
        assert!(dz(1).abs() < 1e-15 && dz(0).abs() < 1e-15);
        // x moved with the path: only z changed
        assert!((path.poses[15].p_a.x - poses[15].p_a.x).abs() < 1e-15);
    }

    #[test]
    fn the_relative_task_takes_the_joined_weight_inside_the_span() {
        let (poses, mut path) = straight_path();
        // every sample recorded with the hands 1 cm further apart (relative y) and B turned
        // 0.2 rad more about relative z; the parts are joined on samples 20..30
        let turn = Quat::from_axis_angle(&Vector3::z(), 0.2).unwrap();
        let rec: Vec<(usize, CoopPose)> = (0..40)
            .map(|k| {
                let mut p = poses[k];
                p.p_r.y += 0.01;
                p.q_r = turn * p.q_r;
                (k, p)
            })
            .collect();
        let joined = JoinedSpan {
            samples: 20..30,
            zeta: 1.0,
            ramp: 2,
        };
        path.blend_in(&rec, 0.5, 1, Some(&joined));
        let mut arms_only = NominalPath {
            poses: poses.clone(),
            ..path.clone()
        };
        arms_only.blend_in(&rec, 0.5, 1, None);
        let dy = |k: usize| path.poses[k].p_r.y - poses[k].p_r.y;
        let angle = |k: usize| rotation_error(&path.poses[k].q_r, &poses[k].q_r).z;
        // past the ramps the relative task is the recorded one (eq. 19-20 at zeta = 1) ...
        for k in 21..29 {
            assert!((dy(k) - 0.01).abs() < 1e-12, "{k}: {}", dy(k));
            assert!((angle(k) - 0.2).abs() < 1e-9, "{k}: {}", angle(k));
            // ... and arm 1 where the arms' blend put it (the relative pose moves arm 2)
            let (a1, _) = arms_from_absolute_relative(&path.poses[k]);
            let (b1, _) = arms_from_absolute_relative(&arms_only.poses[k]);
            assert!((a1.p - b1.p).norm() < 1e-12, "{k}");
            assert!(rotation_error(&a1.q, &b1.q).norm() < 1e-9, "{k}");
        }
        // on a ramp's first sample half way from the arms' blend, outside the span the arms'
        // blend alone
        let half = 0.5 * (arms_only.poses[20].p_r.y - poses[20].p_r.y + 0.01);
        assert!((dy(20) - half).abs() < 1e-12, "{} {half}", dy(20));
        for k in (0..20).chain(30..40) {
            assert_eq!(path.poses[k], arms_only.poses[k], "{k}");
        }
    }

    #[test]
    fn fill_nearest_continues_the_closest_sample() {
        let v = [None, Some(1.0), None, None, Some(4.0), None];
        let f: Vec<f64> = fill_nearest(&v).into_iter().map(Option::unwrap).collect();
        assert_eq!(f, [1.0, 1.0, 1.0, 4.0, 4.0, 4.0]);
        assert!(fill_nearest::<f64>(&[None, None])
            .iter()
            .all(Option::is_none));
    }

    #[test]
    fn phase_index_inverts_the_grid() {
        let alpha = 4.0;
        let n = 101;
        for k in [0usize, 1, 37, 99, 100] {
            let x = (-alpha * k as f64 / (n - 1) as f64).exp();
            assert_eq!(phase_index(x, alpha, n), k);
        }
        assert_eq!(phase_index(2.0, alpha, n), 0);
        assert_eq!(phase_index(1e-9, alpha, n), n - 1);
    }

    #[test]
    fn w_a_rises_smoothly_before_the_absolute_contact() {
        let times: Vec<f64> = (0..1001).map(|k| k as f64 * 0.01).collect();
        // absolute contact from t = 7 s on (a 1 N blip at 2 s stays below the onset)
        let f: Vec<f64> = times
            .iter()
            .map(|&t| {
                if t >= 7.0 {
                    5.0
                } else if (t - 2.0).abs() < 0.005 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let s = WaSettings {
            ramp_s: 1.0,
            low: 0.0,
            ..WaSettings::default()
        };
        let w = w_a_schedule(&times, &f, &s).unwrap().unwrap();
        let at = |t: f64| w[(t / 0.01).round() as usize];
        // low until 7 - 0.5 - 1 = 5.5 s, 1 from 6.5 s, the quintic in between
        assert_eq!(at(5.5), 0.0);
        assert_eq!(at(6.5), 1.0);
        assert_eq!(at(9.0), 1.0);
        assert!((at(6.0) - 0.5).abs() < 1e-12);
        let u: f64 = 0.25;
        assert!((at(5.75) - u.powi(3) * (10.0 - 15.0 * u + 6.0 * u * u)).abs() < 1e-12);
        // no jump: the largest step is the quintic's peak slope 15/8 per ramp_s
        let step = w
            .windows(2)
            .map(|p| (p[1] - p[0]).abs())
            .fold(0.0, f64::max);
        assert!(step <= 1.875 * 0.01 / s.ramp_s + 1e-12, "{step}");
        // the slope vanishes at both ends of the rise
        assert!(at(5.51) < 1e-4 && 1.0 - at(6.49) < 1e-4);
        // a higher floor
        let low = WaSettings { low: 0.2, ..s };
        assert_eq!(w_a_schedule(&times, &f, &low).unwrap().unwrap()[0], 0.2);
        // no absolute contact: no schedule (W_a = I)
        assert!(w_a_schedule(&times, &vec![0.5; times.len()], &s)
            .unwrap()
            .is_none());
        // bad settings and input
        for bad in [
            WaSettings {
                onset_force: 0.0,
                ..s
            },
            WaSettings { ramp_s: 0.0, ..s },
            WaSettings {
                lead_s: f64::NAN,
                ..s
            },
            WaSettings { low: 1.5, ..s },
        ] {
            assert!(matches!(
                w_a_schedule(&times, &f, &bad),
                Err(LearnError::InvalidSetting { .. })
            ));
        }
        assert!(w_a_schedule(&times[..10], &f, &s).is_err());
    }
}
