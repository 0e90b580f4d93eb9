//! The robot's initial configuration (paper section II, ref. [12]): the torso angle and the
//! arms' redundancy are chosen so that the whole learned task stays within the joint limits
//! with margin and away from singularities.
//!
//! - *Local*: a differential IK along the task path solved as a QP with clarabel,
//!   `min 1/2 |J dq - e|_W^2 + lambda/2 |dq|^2 + mu/2 |N (dq - k (q_mid - q))|^2`
//!   (`N = I - J^+ J`: joint centring in the task's null space only)
//!   subject to `q_min + m <= q + dq <= q_max - m` and `|dq_i| <= dq_max`, where `J = [J1; J2]`
//!   stacks the TCP Jacobians (eq. 26; the TCP targets are the exact inverse of eq. 1-5 of
//!   the nominal) and `e` the TCP pose errors (rotation vectors `2 log(q* conj(q))`).
//! - *Global*: a grid of torso angles times perturbed elbow/redundancy seeds; each candidate
//!   is solved to the task's start pose (torso held), brought to rest there in the task's
//!   null space (the joint centring with the torso free, so that the tracked path has no
//!   start-up transient: it moved the torso, the slowest joint, 0.3 rad over the first
//!   0.6 s of the skill, and the posture path's joint speeds cap a playback's `nu`,
//!   docs/playback.md) and then tracked along the whole path; the candidate
//!   with the best worst-case joint-limit margin and manipulability (and a tracking error
//!   within tolerance) wins. Where no candidate tracks the task within tolerance at the
//!   margin `m`, the search runs again at `m / 2`, then at 0 (the limits themselves): a task
//!   that must pass close to a limit gets a configuration that follows it rather than one held
//!   centimetres off it by the margin ([`SEARCH_MARGIN_FALLBACK`]).
//!
//! - *Alignments*: a redundant arm keeps full rank where two of its joint axes fall on one
//!   line (the LWR's wrist at joint 6 = 0, elbow at joint 4 = 0, shoulder at joint 2 = 0), so
//!   manipulability does not see it; but there the joints on either side turn against each
//!   other at no cost to the task, and a controller that lets the redundancy drift takes the
//!   other branch (half a turn of both). The joints whose neighbours can become collinear are
//!   found from the model ([`alignments`]) and each report gives the closest approach
//!   (`min_alignment_margin_deg`). The search does not forbid a crossing: the bimanual task of
//!   the embedded demonstrations needs the left wrist to bend through its alignment (joint 6
//!   from -1.2 to +1.35 rad; kept 2 deg away, no candidate tracks the task within 3 cm); a
//!   playback follows the posture path through it (docs/playback.md).
//!
//! Manipulability is Yoshikawa's `w_i = sqrt(det(J_i J_i^T))` of each arm's 6 x n TCP
//! Jacobian (torso included); the task's figure is the minimum over both arms and the path.

use crate::synth::Rng;
use crate::LearnError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};
use pbd_dualarm::{cooperative_jacobians, Data, JointKind, Model, Pose};
use pbd_quat::rotation_error;
use serde::{Deserialize, Serialize};

/// The plant's default start configuration (`sim/pbd_sim/plant.py::DEFAULT_Q0`): the naive
/// initial configuration and the base of the search's seeds.
pub const HOME_Q: [f64; 15] = [
    0.0, -0.762, -0.687, 0.322, 1.701, -0.284, -0.8, -1.879, 0.688, -0.647, -0.329, 1.778, 0.286,
    -0.764, 1.783,
];

/// Joint distance to a limit (rad) at which the centring velocity equals its gain.
const BARRIER_RANGE: f64 = 0.35;

/// Settings of the initial-configuration search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigSettings {
    /// Joint-limit margin enforced by the QP (deg).
    pub margin_deg: f64,
    /// Torso angles tried (rad).
    pub torso_grid: Vec<f64>,
    /// Redundancy seeds per torso angle (the first is [`HOME_Q`]'s arms).
    pub seeds_per_torso: usize,
    /// Standard deviation of the seed perturbation of the arm joints (rad).
    pub seed_spread: f64,
    /// Path samples per second of the task.
    pub path_rate: f64,
    /// Damping `lambda`.
    pub damping: f64,
    /// Weight `mu` and gain `k` of the joint-centring term.
    pub centering_weight: f64,
    pub centering_gain: f64,
    /// Largest joint step per QP (rad).
    pub max_step: f64,
    /// Weight of orientation errors relative to position errors (m/rad).
    pub orientation_weight: f64,
    /// QP iterations per path sample while tracking.
    pub track_iterations: usize,
    /// QP iterations to reach the start pose (torso held), and as many again to come to rest
    /// there in the null space.
    pub start_iterations: usize,
    /// A candidate is feasible if its tracking error stays below these.
    pub max_position_error: f64,
    pub max_orientation_error_deg: f64,
    /// Manipulability threshold the chosen configuration must stay above (see the note in
    /// `docs/skill-file.md`).
    pub manipulability_threshold: f64,
}

impl Default for ConfigSettings {
    fn default() -> Self {
        ConfigSettings {
            margin_deg: 6.0,
            torso_grid: vec![-0.6, -0.3, 0.0, 0.3, 0.6],
            seeds_per_torso: 4,
            seed_spread: 0.5,
            path_rate: 10.0,
            damping: 1e-3,
            centering_weight: 1.0,
            centering_gain: 0.2,
            max_step: 0.25,
            orientation_weight: 0.3,
            track_iterations: 2,
            start_iterations: 40,
            max_position_error: 0.005,
            max_orientation_error_deg: 3.0,
            manipulability_threshold: 0.05,
        }
    }
}

/// What a configuration achieves along the task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathReport {
    /// The initial configuration (dof order of the model).
    pub q0: Vec<f64>,
    /// Smallest joint-limit margin over the task (deg; negative: a limit is exceeded).
    pub min_limit_margin_deg: f64,
    /// Joint with the smallest margin.
    pub tightest_joint: String,
    /// Smallest arm manipulability over the task.
    pub min_manipulability: f64,
    /// Smallest distance of an aligning joint from its aligning angles over the task (deg;
    /// `None` when the model has no aligning joints or the report predates the figure).
    #[serde(default)]
    pub min_alignment_margin_deg: Option<f64>,
    /// Largest TCP position / orientation tracking error over the task.
    pub max_position_error: f64,
    pub max_orientation_error_deg: f64,
    /// Joint trajectory along the path (one row per path sample).
    #[serde(skip)]
    pub trajectory: Vec<Vec<f64>>,
}

/// How the differential IK treats limits.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// The QP with limits and centring.
    Qp,
    /// Plain damped least squares without limits (the naive baseline).
    Naive,
}

/// Weighted TCP errors, the stacked Jacobian, manipulability, max position and orientation error.
type TcpErrors = (DVector<f64>, DMatrix<f64>, f64, f64, f64);

struct Ik<'a> {
    model: &'a Model,
    data: Data,
    s: &'a ConfigSettings,
    lo: Vec<f64>,
    hi: Vec<f64>,
    alignments: Vec<Alignment>,
}

/// A revolute joint whose neighbours on an arm's chain (the revolute dofs before and after
/// it) have collinear axes at the joint angles `angles` (rad, ascending, within its range).
/// The relative pose of the two neighbour axes depends on this joint's angle alone (a
/// rotation about an axis keeps that axis' line in place), so the alignment is a property of
/// the joint angle.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    pub dof: usize,
    pub angles: Vec<f64>,
}

/// Distance of two axis lines from being the same line: the lines of dofs `a` and `b` of
/// `arm` in Pluecker coordinates `(z, m = p x z)`, from the TCP Jacobian columns
/// (`[z x (p_tcp - p); z]`, so `m = v - z x p_tcp`), compared up to the axes' sign.
fn line_distance(data: &Data, arm: usize, a: usize, b: usize) -> f64 {
    let j = &data.coop.j_tcp;
    let p_tcp = data.coop.arm_pose[arm].p;
    let line = |c: usize| {
        let v = nalgebra::Vector3::new(j[(6 * arm, c)], j[(6 * arm + 1, c)], j[(6 * arm + 2, c)]);
        let z = nalgebra::Vector3::new(
            j[(6 * arm + 3, c)],
            j[(6 * arm + 4, c)],
            j[(6 * arm + 5, c)],
        );
        (z, v - z.cross(&p_tcp))
    };
    let ((za, ma), (zb, mb)) = (line(a), line(b));
    ((za - zb).norm() + (ma - mb).norm()).min((za + zb).norm() + (ma + mb).norm())
}

/// The joints of both arms whose neighbouring axes can become collinear ([`Alignment`]),
/// found by sweeping each joint over its range (unlimited joints over one turn) with the
/// other joints at zero and refining the closest approaches.
pub fn alignments(model: &Model) -> Result<Vec<Alignment>, LearnError> {
    const SAMPLES: usize = 720;
    let mut data = Data::new(model);
    let mut q = vec![0.0; model.nv()];
    let mut found: Vec<Alignment> = Vec::new();
    for arm in 0..2 {
        let chain: Vec<usize> = model.arms[arm]
            .dofs
            .iter()
            .copied()
            .filter(|&d| model.joints[d].kind == JointKind::Revolute)
            .collect();
        for w in chain.windows(3) {
            let (a, c, b) = (w[0], w[1], w[2]);
            if found.iter().any(|f| f.dof == c) {
                continue;
            }
            let jc = &model.joints[c];
            let (lo, hi) = if jc.limited {
                (jc.lower, jc.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            let mut distance = |x: f64| -> Result<f64, LearnError> {
                q[c] = x;
                cooperative_jacobians(model, &mut data, &q)?;
                Ok(line_distance(&data, arm, a, b))
            };
            let step = (hi - lo) / SAMPLES as f64;
            let d: Vec<f64> = (0..=SAMPLES)
                .map(|k| distance(lo + step * k as f64))
                .collect::<Result<_, _>>()?;
            let mut angles = Vec::new();
            for k in 0..=SAMPLES {
                let left = if k > 0 { d[k - 1] } else { f64::INFINITY };
                let right = if k < SAMPLES { d[k + 1] } else { f64::INFINITY };
                if d[k] > left || d[k] > right || d[k] > 4.0 * step {
                    continue;
                }
                // golden-section search on the bracket around the grid minimum
                let (mut x0, mut x1) = (lo + step * (k as f64 - 1.0), lo + step * (k as f64 + 1.0));
                let r = 0.5 * (5f64.sqrt() - 1.0);
                for _ in 0..60 {
                    let (u, v) = (x1 - r * (x1 - x0), x0 + r * (x1 - x0));
                    if distance(u)? < distance(v)? {
                        x1 = v;
                    } else {
                        x0 = u;
                    }
                }
                let x = 0.5 * (x0 + x1);
                if distance(x)? < 1e-6 && angles.last().is_none_or(|&l: &f64| x - l > step) {
                    angles.push(x.clamp(lo, hi));
                }
            }
            q[c] = 0.0;
            if !angles.is_empty() {
                found.push(Alignment { dof: c, angles });
            }
        }
    }
    Ok(found)
}

/// The smaller of the two arms' manipulabilities (`pbd_dualarm::manipulability_of`).
fn manipulability(j: &DMatrix<f64>) -> f64 {
    let [w1, w2] = pbd_dualarm::manipulability_of(j);
    w1.min(w2)
}

impl<'a> Ik<'a> {
    fn new(model: &'a Model, s: &'a ConfigSettings) -> Result<Self, LearnError> {
        let (lo, hi) = model
            .joints
            .iter()
            .map(|j| {
                if j.limited {
                    (j.lower, j.upper)
                } else {
                    (-1e3, 1e3)
                }
            })
            .unzip();
        Ok(Ik {
            model,
            data: Data::new(model),
            s,
            lo,
            hi,
            alignments: alignments(model)?,
        })
    }

    /// TCP errors `[dp1; dw1; dp2; dw2]` (weighted), the stacked Jacobian and the
    /// manipulability at `q`.
    fn errors(&mut self, q: &[f64], target: &[Pose; 2]) -> Result<TcpErrors, LearnError> {
        cooperative_jacobians(self.model, &mut self.data, q)?;
        let j = self.data.coop.j_tcp.clone();
        let mut e = DVector::zeros(12);
        let (mut ep, mut eo) = (0.0f64, 0.0f64);
        for arm in 0..2 {
            let cur = self.data.coop.arm_pose[arm];
            let dp = target[arm].p - cur.p;
            let dw = rotation_error(&target[arm].q, &cur.q);
            ep = ep.max(dp.norm());
            eo = eo.max(dw.norm());
            e.rows_mut(6 * arm, 3).copy_from(&dp);
            e.rows_mut(6 * arm + 3, 3).copy_from(&dw);
        }
        let w = manipulability(&j);
        Ok((e, j, w, ep, eo))
    }

    /// One differential-IK step from `q` towards `target`; `fixed` pins dofs (torso).
    fn step(
        &mut self,
        q: &mut [f64],
        target: &[Pose; 2],
        mode: Mode,
        fixed: &[usize],
        centering: bool,
    ) -> Result<(), LearnError> {
        let n = q.len();
        let (mut e, mut j, _, _, _) = self.errors(q, target)?;
        let wo = self.s.orientation_weight;
        for arm in 0..2 {
            for r in 3..6 {
                e[6 * arm + r] *= wo;
                for c in 0..n {
                    j[(6 * arm + r, c)] *= wo;
                }
            }
        }
        let jt = j.transpose();
        let mut p = &jt * &j;
        let mut g = &jt * &e; // linear term is -g
        for i in 0..n {
            p[(i, i)] += self.s.damping;
        }
        if mode == Mode::Naive {
            let dq = p.lu().solve(&g).unwrap_or_else(|| DVector::zeros(n));
            for i in 0..n {
                if !fixed.contains(&i) {
                    q[i] += dq[i].clamp(-self.s.max_step, self.s.max_step);
                }
            }
            return Ok(());
        }
        let m = self.s.margin_deg.to_radians();
        if centering {
            // joint centring in the null space of the task only (N = I - J^+ J), so that
            // it costs no tracking accuracy: P += mu N, linear term += mu N k (q_mid - q)
            let jjt = &j * &jt + DMatrix::identity(12, 12) * 1e-6;
            if let Some(inv) = jjt.try_inverse() {
                let nproj = DMatrix::identity(n, n) - &jt * inv * &j;
                // barrier-shaped: joints near a limit are pushed hard, far ones barely
                let v = DVector::from_iterator(
                    n,
                    (0..n).map(|i| {
                        let d = (q[i] - self.lo[i]).min(self.hi[i] - q[i]).max(1e-3);
                        let dir = (0.5 * (self.lo[i] + self.hi[i]) - q[i]).signum();
                        dir * (self.s.centering_gain * (BARRIER_RANGE / d).powi(2))
                            .min(self.s.max_step)
                    }),
                );
                p += &nproj * self.s.centering_weight;
                g += &nproj * v * self.s.centering_weight;
            }
        }
        // bounds on dq: limits with margin (relaxed to 0 if already inside the margin band),
        // step size, pinned dofs
        let mut ub = vec![0.0; n];
        let mut lb = vec![0.0; n];
        for i in 0..n {
            if fixed.contains(&i) {
                ub[i] = 1e-9;
                lb[i] = -1e-9;
                continue;
            }
            ub[i] = (self.hi[i] - m - q[i]).max(0.0).min(self.s.max_step);
            lb[i] = (self.lo[i] + m - q[i]).min(0.0).max(-self.s.max_step);
        }
        let dense: Vec<Vec<f64>> = (0..n)
            .map(|r| {
                (0..n)
                    .map(|c| if c >= r { p[(r, c)] } else { 0.0 })
                    .collect()
            })
            .collect();
        let pm = CscMatrix::from(&dense);
        let mut arows = vec![vec![0.0; n]; 2 * n];
        for i in 0..n {
            arows[i][i] = 1.0;
            arows[n + i][i] = -1.0;
        }
        let am = CscMatrix::from(&arows);
        let mut b = ub.clone();
        b.extend(lb.iter().map(|v| -v));
        let qv: Vec<f64> = g.iter().map(|v| -v).collect();
        let cones = [SupportedConeT::NonnegativeConeT(2 * n)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .map_err(|e| LearnError::Configuration(format!("clarabel settings: {e:?}")))?;
        let mut solver = DefaultSolver::new(&pm, &qv, &am, &b, &cones, settings)
            .map_err(|e| LearnError::Configuration(format!("clarabel: {e:?}")))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                for i in 0..n {
                    q[i] += solver.solution.x[i].clamp(lb[i], ub[i]);
                }
                Ok(())
            }
            other => Err(LearnError::Configuration(format!(
                "QP not solved: {other:?}"
            ))),
        }
    }

    /// Smallest distance of an aligning joint from one of its aligning angles (rad).
    fn alignment_margin(&self, q: &[f64]) -> Option<f64> {
        self.alignments
            .iter()
            .flat_map(|al| al.angles.iter().map(|a| (q[al.dof] - a).abs()))
            .reduce(f64::min)
    }

    fn margin(&self, q: &[f64]) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        for (i, j) in self.model.joints.iter().enumerate() {
            if !j.limited {
                continue;
            }
            let m = (q[i] - j.lower).min(j.upper - q[i]);
            if m < best.0 {
                best = (m, i);
            }
        }
        best
    }

    /// Solves to the start pose from `seed`, brings the redundancy to rest there, then
    /// tracks `path`.
    fn run(
        &mut self,
        seed: &[f64],
        path: &[[Pose; 2]],
        mode: Mode,
    ) -> Result<PathReport, LearnError> {
        let torso = self.model.shared_dofs.clone();
        // the seed inside the limits with margin, then to the start pose with the torso
        // pinned and no centring (so that the seed selects the redundancy branch)
        let m = self.s.margin_deg.to_radians();
        let mut q: Vec<f64> = seed
            .iter()
            .enumerate()
            .map(|(i, v)| match mode {
                Mode::Qp => v.clamp(self.lo[i] + m, self.hi[i] - m),
                Mode::Naive => *v,
            })
            .collect();
        for _ in 0..self.s.start_iterations {
            self.step(&mut q, &path[0], mode, &torso, false)?;
        }
        // then at rest in the null space at the start pose, where the tracking's centring
        // would take it over the first samples (the naive baseline has no centring)
        if mode == Mode::Qp {
            for _ in 0..self.s.start_iterations {
                self.step(&mut q, &path[0], mode, &[], true)?;
            }
        }
        let q0 = q.clone();
        let mut rep = PathReport {
            q0: q0.clone(),
            min_limit_margin_deg: f64::INFINITY,
            tightest_joint: String::new(),
            min_manipulability: f64::INFINITY,
            min_alignment_margin_deg: None,
            max_position_error: 0.0,
            max_orientation_error_deg: 0.0,
            trajectory: Vec::with_capacity(path.len()),
        };
        for (k, target) in path.iter().enumerate() {
            if k > 0 {
                for _ in 0..self.s.track_iterations {
                    self.step(&mut q, target, mode, &[], true)?;
                }
            }
            let (_, _, w, ep, eo) = self.errors(&q, target)?;
            let (m, jm) = self.margin(&q);
            if m.to_degrees() < rep.min_limit_margin_deg {
                rep.min_limit_margin_deg = m.to_degrees();
                rep.tightest_joint = self.model.joints[jm].name.clone();
            }
            rep.min_manipulability = rep.min_manipulability.min(w);
            if let Some(a) = self.alignment_margin(&q) {
                let a = a.to_degrees();
                rep.min_alignment_margin_deg =
                    Some(rep.min_alignment_margin_deg.map_or(a, |m| m.min(a)));
            }
            rep.max_position_error = rep.max_position_error.max(ep);
            rep.max_orientation_error_deg = rep.max_orientation_error_deg.max(eo.to_degrees());
            rep.trajectory.push(q.clone());
        }
        Ok(rep)
    }
}

/// The result of the search: the chosen configuration and the naive baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigResult {
    pub joint_names: Vec<String>,
    pub chosen: PathReport,
    /// [`HOME_Q`] solved to the start pose and tracked with plain damped least squares.
    pub naive: PathReport,
    /// Candidates evaluated and how many were feasible, at `margin_deg`.
    pub candidates: usize,
    pub feasible: usize,
    /// The joint-limit margin of the QP the chosen candidate was tracked with (deg):
    /// [`ConfigSettings::margin_deg`], or a smaller one of [`SEARCH_MARGIN_FALLBACK`] where
    /// no candidate was feasible at it.
    pub margin_deg: f64,
}

/// The fractions of [`ConfigSettings::margin_deg`] the search tries in turn until a candidate
/// tracks the task within tolerance (the last one's best candidate is taken if none does).
pub const SEARCH_MARGIN_FALLBACK: [f64; 3] = [1.0, 0.5, 0.0];

fn score(r: &PathReport, s: &ConfigSettings) -> f64 {
    let track = (r.max_position_error - s.max_position_error).max(0.0) * 1e4
        + (r.max_orientation_error_deg - s.max_orientation_error_deg).max(0.0) * 10.0;
    r.min_limit_margin_deg.min(40.0)
        + 200.0 * r.min_manipulability.min(2.0 * s.manipulability_threshold)
        - track
}

/// Step 8: the initial configuration for a TCP path (both arms' poses per sample; arm 1 is
/// the model's first TCP). `progress` is called after each candidate with (done, total), the
/// total growing by one pass of candidates when the search falls back to a smaller margin.
pub fn optimise(
    model: &Model,
    path: &[[Pose; 2]],
    settings: &ConfigSettings,
    mut progress: impl FnMut(usize, usize),
) -> Result<ConfigResult, LearnError> {
    if path.is_empty() {
        return Err(LearnError::Configuration("empty path".into()));
    }
    if model.nv() != HOME_Q.len() {
        return Err(LearnError::Configuration(format!(
            "the search seeds are for the 15-dof bimanual LWR model, this model has {} dofs",
            model.nv()
        )));
    }
    let naive = Ik::new(model, settings)?.run(&HOME_Q, path, Mode::Naive)?;
    let total = settings.torso_grid.len() * settings.seeds_per_torso;
    let mut done = 0;
    let mut pass = 0;
    loop {
        let at = ConfigSettings {
            margin_deg: settings.margin_deg * SEARCH_MARGIN_FALLBACK[pass],
            ..settings.clone()
        };
        let planned = total * (pass + 1);
        let (chosen, feasible) = search(model, path, &at, &mut || {
            done += 1;
            progress(done, planned)
        })?;
        if feasible > 0 || pass + 1 == SEARCH_MARGIN_FALLBACK.len() {
            return Ok(ConfigResult {
                joint_names: model.joint_names(),
                chosen,
                naive,
                candidates: total,
                feasible,
                margin_deg: at.margin_deg,
            });
        }
        pass += 1;
    }
}

/// One pass of the global search at `settings.margin_deg`: the best candidate by [`score`]
/// and how many candidates were feasible.
fn search(
    model: &Model,
    path: &[[Pose; 2]],
    settings: &ConfigSettings,
    progress: &mut impl FnMut(),
) -> Result<(PathReport, usize), LearnError> {
    let mut ik = Ik::new(model, settings)?;
    let mut rng = Rng::new(12);
    let mut best: Option<(f64, PathReport)> = None;
    let mut feasible = 0;
    for &torso in &settings.torso_grid {
        for k in 0..settings.seeds_per_torso {
            let mut seed = HOME_Q.to_vec();
            seed[0] = torso;
            if k > 0 {
                for v in seed.iter_mut().skip(1) {
                    *v += settings.seed_spread * rng.normal();
                }
            }
            let rep = ik.run(&seed, path, Mode::Qp);
            progress();
            let Ok(rep) = rep else { continue };
            if rep.max_position_error <= settings.max_position_error
                && rep.max_orientation_error_deg <= settings.max_orientation_error_deg
            {
                feasible += 1;
            }
            let sc = score(&rep, settings);
            if best.as_ref().is_none_or(|(b, _)| sc > *b) {
                best = Some((sc, rep));
            }
        }
    }
    let chosen = best
        .map(|b| b.1)
        .ok_or_else(|| LearnError::Configuration("no candidate could be evaluated".into()))?;
    Ok((chosen, feasible))
}

/// Tracks `path` from the configuration `q0` (first solved to the path's start pose with the
/// torso kept and brought to rest there, then followed) with the QP differential IK, or with
/// plain damped least squares when `naive`: how a configuration chosen on one path (the
/// learned one) fares on another (e.g. the ground-truth task that refinement converges to).
pub fn track_from(
    model: &Model,
    q0: &[f64],
    path: &[[Pose; 2]],
    settings: &ConfigSettings,
    naive: bool,
) -> Result<PathReport, LearnError> {
    if path.is_empty() || q0.len() != model.nv() {
        return Err(LearnError::Configuration(format!(
            "need a non-empty path and {} joint values (got {})",
            model.nv(),
            q0.len()
        )));
    }
    let mut ik = Ik::new(model, settings)?;
    ik.run(q0, path, if naive { Mode::Naive } else { Mode::Qp })
}

/// TCP frames of arm 1 and arm 2 in `models/bimanual_lwr4.urdf`.
pub const TCP_FRAMES: [&str; 2] = ["left_tcp", "right_tcp"];

/// Loads the project's robot model (`models/bimanual_lwr4.urdf`, TCPs `left_tcp`/`right_tcp`).
pub fn load_model(urdf: &std::path::Path) -> Result<Model, LearnError> {
    Ok(Model::from_urdf_file(urdf, TCP_FRAMES[0], TCP_FRAMES[1])?)
}
