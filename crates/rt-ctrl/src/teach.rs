//! Teach mode: incremental refinement by kinesthetic guidance (paper section III) in the
//! 2 kHz loop.
//!
//! The robot tracks the skill's nominal path (its SS-DMP) under the bi-manual impedance law
//! with the teaching stiffness. The operator pushes the wrists; the loop never measures that
//! push, it infers it from the impedance deviation (eq. 17): the impedance wrench
//! `K e + D edot` is what the controller exerts against the push, so the push is its negative.
//! Its component along the path tangent `t(x)` and rotation axis `s(x)` gives the speed scale
//! (eq. 18) `nu = k1 F . t + k2 M . s` (6-D over the absolute and relative task, with a
//! continuous dead band, a bound and a first-order filter); `nu < 0` runs the reversed DMP
//! (footnote 2). Where the nominal pauses the tangent is the chord to the nearest sample that
//! moves ([`pbd_learn::refine::tangents`]). With `catch_up_s` set, `nu` also carries the phase
//! towards the nominal sample nearest the robot (beyond the paper: a robot pushed ahead of its
//! reference past a corner of the path, or parts latched ahead of the phase, where eq. 18's
//! chord has no component along the motion; `catch_up_across` keeps it to pushes across the
//! path, `catch_up_before_absolute_insertion` to the relative insertion and what follows it
//! up to the absolute insertion; docs/teaching.md).
//!
//! Each time the phase crosses a nominal sample it records `nu`, the measured
//! absolute/relative wrench (eq. 21-24 from both wrist F/T readings, payload weight removed)
//! and the environment stiffness estimate (eq. 25, [`pbd_learn::refine::StiffnessEstimator`]
//! on the absolute and relative positions; `record_nu` / `record_contact` = false drop one).
//! The actual absolute/relative pose is recorded for the sample the robot stands at, with the
//! positional deflection along each task's part of `t` there removed (a push along the path
//! moves the phase, eq. 18; only the push across it deforms the path; orientations are kept
//! whole, a learned rotation may be the error being corrected; from the relative insertion's
//! end to the path's end, where the latch holds the parts, the relative deviation is kept
//! whole too): inside the skill's relative insertion the sample nearest the robot (the phase
//! runs behind a pushed robot, by 4 cm in the bore), elsewhere the phase's own. At
//! every change of direction the stretch recorded since the previous change (at least
//! `min_turn_samples` of them: a shorter flicker of the push is no pass) is blended into the
//! nominal (eq. 19-20, per arm, `zeta`; where the stretch ends inside the path its end
//! correction carries on for `blend_extend` samples and fades over as many, so the path has no
//! kink and the unreached rest of an insertion follows the corrected mouth; where the parts
//! are joined, from the skill's relative insertion to its release, the relative task at
//! `zeta_joined`, docs/teaching.md) and
//! re-encoded into forward and reverse DMPs by a worker thread; the new DMP replaces the old
//! one between two ticks and continues from the current DMP state (same phase, pose and
//! velocity: no jump in the reference), and the old one travels back to the worker to be
//! freed. The stretch after the last change (the speed pass from start to end) is not
//! blended; each sample's `nu` is the one of the last sweep over it (eq. 16).
//!
//! Everything the loop does here is allocation-free: the queues are `rtrb` rings allocated
//! up front, and boxes only move through them.

use std::path::PathBuf;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use pbd_dmp::{BimanualDmp, BimanualSystem, DmpFitter, DmpState};
use pbd_dualarm::{CoopPose, Data, Model, Pose, Vector12};
use pbd_learn::refine::{
    phase_index, refined_skill, EstimatorSettings, JoinedSpan, NominalPath, PathTangents, Profiles,
    StiffnessEstimator,
};
use pbd_learn::Skill;
use pbd_quat::{rotation_error, Quat};

use crate::config::TeachConfig;

/// The DMP the loop plays and the path directions that go with it.
pub struct TeachDmp {
    pub dmp: BimanualDmp,
    pub tangents: Vec<[f64; 12]>,
    /// Positions `[p_a; p_r]` of the nominal samples it was fit to (the catch-up's measure of
    /// where along the path the robot is).
    pub positions: Vec<[f64; 6]>,
    /// Refinement cycles blended into it.
    pub cycle: u32,
    /// Wall time of the blend and re-encoding (ms).
    pub reencode_ms: f64,
}

/// One nominal sample crossed by the phase.
#[derive(Debug, Clone, Copy)]
pub struct CrossedSample {
    pub index: u32,
    pub nu: f64,
    /// Measured `[F_a, M_a, F_r, M_r]` (robot on environment, eq. 21-24).
    pub force: [f64; 12],
    /// `[Sigma_a, Sigma_r]` (eq. 25).
    pub stiffness: [f64; 6],
}

/// What the loop sends the worker (moved through a ring allocated once: a boxed sample would
/// allocate on the loop).
#[allow(clippy::large_enum_variant)]
pub enum ToWorker {
    Sample(CrossedSample),
    /// The robot's pose for the nominal sample `index` it stands at (deflection along the path
    /// removed).
    Pose {
        index: u32,
        pose: CoopPose,
    },
    /// The direction changed: blend what was recorded since the previous change (`cycle` is
    /// the new cycle count).
    Turn {
        cycle: u32,
    },
    /// A DMP the loop no longer uses (freed off the loop).
    Retire(Box<TeachDmp>),
    /// Write the refined skill to this path.
    Save(Box<PathBuf>),
}

/// What the worker reports back (besides new DMPs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorkerReport {
    /// A save finished: `ok`, and the cycles in the file.
    Saved { ok: bool, cycles: u32 },
    /// Blending or re-encoding failed (the loop keeps the current DMP).
    ReencodeFailed,
}

/// Counters a caller can read.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TeachStatus {
    pub cycle: u32,
    pub phase: f64,
    pub nu: f64,
    /// +1 forward, -1 backward, 0 before the first push.
    pub direction: i8,
    pub handovers: u32,
    /// Samples the worker ring could not take (should stay 0).
    pub dropped: u64,
}

/// The move from where the robot stands to the start of the path (minimum-jerk per arm),
/// before the operator takes over.
#[derive(Debug, Clone, Copy)]
struct Approach {
    from: [Pose; 2],
    to: [Pose; 2],
    q_a: Quat,
    tick: u64,
    ticks: u64,
}

/// The loop's side of teach mode.
pub struct Teach {
    approach: Option<Approach>,
    cfg: TeachConfig,
    current: Box<TeachDmp>,
    state: DmpState<BimanualSystem>,
    alpha_x: f64,
    n: usize,
    nu: f64,
    direction: i8,
    cycle: u32,
    /// Samples crossed since the last turn.
    since_turn: usize,
    last_index: Option<usize>,
    /// The nominal sample the robot stood at when its pose was last recorded.
    last_pose_index: Option<usize>,
    /// The samples of the skill's relative insertion: there a pose is recorded at the sample
    /// nearest the robot, elsewhere at the phase's.
    robot_indexed: std::ops::Range<usize>,
    /// The nominal samples where the catch-up acts (all without
    /// `catch_up_before_absolute_insertion`).
    catch_up_span: std::ops::Range<usize>,
    /// The nominal samples from the relative insertion's end to the path's end: once latched
    /// the parts stay joined (teach mode keeps the grippers closed, past the release too), so
    /// a recorded relative deviation is the parts' own pose and is kept whole.
    joined_samples: std::ops::Range<usize>,
    estimators: [StiffnessEstimator; 2],
    sigma: [f64; 6],
    force: [f64; 12],
    ticks: u64,
    v_prev: Vector12,
    handovers: u32,
    dropped: u64,
    to_worker: rtrb::Producer<ToWorker>,
    from_worker: rtrb::Consumer<Box<TeachDmp>>,
    reports: rtrb::Consumer<WorkerReport>,
    worker: Option<JoinHandle<()>>,
    /// Ticks at which the DMPs of pending turns take over (oldest first).
    due: [u64; MAX_PENDING],
    n_due: usize,
    /// Lockstep: wait for a re-encoding that is due (a bit-identical log); paced: take it when
    /// it is ready.
    deterministic: bool,
}

/// Turns whose re-encoding may be pending at once.
pub const MAX_PENDING: usize = 16;

/// Setting up teach mode failed.
#[derive(Debug, thiserror::Error)]
pub enum TeachError {
    #[error("teach skill {path}: {detail}")]
    Skill { path: String, detail: String },
    #[error("teach: {0}")]
    Setup(String),
}

/// How much nearer [m, over `|p_a| + |p_r|`] another sample must be to the robot than the
/// phase's own before the phase catches up with it.
pub const CATCH_UP_MIN_GAIN: f64 = 1e-3;

/// Over how much more of the push's norm the catch-up fades out past `catch_up_across`.
pub const ACROSS_FADE: f64 = 0.2;

/// Capacity of the loop -> worker ring (samples between two turns at most; 60 s at 100 Hz).
pub const WORKER_RING: usize = 8192;

impl Teach {
    /// Loads the skill, samples its nominal path, starts the worker. Off the loop.
    /// `deterministic`: each re-encoded DMP takes over exactly `handover_ticks` after its
    /// turn, waiting for the worker if needed (lockstep); otherwise as soon as it is ready.
    pub fn new(cfg: &TeachConfig, model: &Model, deterministic: bool) -> Result<Teach, TeachError> {
        let err = |detail: String| TeachError::Skill {
            path: cfg.skill.clone(),
            detail,
        };
        let skill =
            Skill::load(std::path::Path::new(&cfg.skill)).map_err(|e| err(e.to_string()))?;
        let path =
            NominalPath::sample(&skill.dmp, cfg.sample_rate).map_err(|e| err(e.to_string()))?;
        let path_tangents = PathTangents::new(&path.poses, [cfg.tangent_min_step; 2]);
        let fitter =
            DmpFitter::new(*skill.dmp.settings(), &path.times).map_err(|e| err(e.to_string()))?;
        let n = path.poses.len();
        let est = EstimatorSettings {
            alpha_s: cfg.alpha_s,
            window: cfg.window,
            contact_force: cfg.contact_force,
            ..EstimatorSettings::default()
        };
        let estimators = [
            StiffnessEstimator::new(est).map_err(|e| TeachError::Setup(e.to_string()))?,
            StiffnessEstimator::new(est).map_err(|e| TeachError::Setup(e.to_string()))?,
        ];
        let current = Box::new(TeachDmp {
            dmp: skill.dmp.clone(),
            tangents: path_tangents.dirs.clone(),
            positions: sample_positions(&path.poses),
            cycle: 0,
            reencode_ms: 0.0,
        });
        let state = current.dmp.start_state();
        let alpha_x = current.dmp.settings().alpha_x;
        let (to_worker, worker_in) = rtrb::RingBuffer::new(WORKER_RING);
        let (dmp_out, from_worker) = rtrb::RingBuffer::new(8);
        let (report_out, reports) = rtrb::RingBuffer::new(64);
        let robot_indexed = skill
            .relative_insertion_phases()
            .map_or(0..0, |(start, end)| {
                phase_index(start, alpha_x, n)..phase_index(end, alpha_x, n) + 1
            });
        // the whole path, or with `catch_up_before_absolute_insertion` from the relative
        // insertion's start to the absolute insertion's (the end of the path without one)
        let catch_up_span = if cfg.catch_up_before_absolute_insertion {
            skill
                .relative_insertion_phases()
                .map_or(0..0, |(start, _)| {
                    let end = skill
                        .absolute_insertion_phases()
                        .map_or(current.dmp.final_phase(), |(x, _)| x);
                    phase_index(start, alpha_x, n)..phase_index(end, alpha_x, n)
                })
        } else {
            0..n
        };
        let joined_samples = skill
            .joined_phases()
            .map_or(0..0, |(from, _)| phase_index(from, alpha_x, n)..n);
        let joined = skill.joined_phases().map(|(from, to)| JoinedSpan {
            samples: phase_index(from, alpha_x, n)..phase_index(to, alpha_x, n),
            zeta: cfg.zeta_joined,
            ramp: cfg.blend_extend,
        });
        let worker = Worker {
            model: model.clone(),
            skill,
            joined,
            path,
            zeta: cfg.zeta,
            extend: cfg.blend_extend,
            record_contact: cfg.record_contact,
            record_nu: cfg.record_nu,
            tangents: path_tangents,
            fitter,
            profiles: Profiles {
                nu: vec![None; n],
                force: vec![None; n],
                stiffness: vec![None; n],
            },
            pending: Vec::with_capacity(n),
            cycles: 0,
        };
        let handle = std::thread::Builder::new()
            .name("pbd-teach".into())
            .spawn(move || {
                if !deterministic {
                    yield_to_the_loop();
                }
                worker.run(worker_in, dmp_out, report_out)
            })
            .map_err(|e| TeachError::Setup(e.to_string()))?;
        Ok(Teach {
            approach: None,
            cfg: cfg.clone(),
            current,
            state,
            alpha_x,
            n,
            nu: 0.0,
            direction: 0,
            cycle: 0,
            since_turn: 0,
            last_index: None,
            last_pose_index: None,
            robot_indexed,
            catch_up_span,
            joined_samples,
            estimators,
            sigma: [0.0; 6],
            force: [0.0; 12],
            ticks: 0,
            v_prev: Vector12::zeros(),
            handovers: 0,
            dropped: 0,
            to_worker,
            from_worker,
            reports,
            worker: Some(handle),
            due: [0; MAX_PENDING],
            n_due: 0,
            deterministic,
        })
    }

    /// Status counters.
    pub fn status(&self) -> TeachStatus {
        TeachStatus {
            cycle: self.cycle,
            phase: self.state.phase(),
            nu: self.nu,
            direction: self.direction,
            handovers: self.handovers,
            dropped: self.dropped,
        }
    }

    /// The measured extended wrench and the stiffness estimate of the last tick.
    pub fn measured(&self) -> (&[f64; 12], &[f64; 6]) {
        (&self.force, &self.sigma)
    }

    /// Takes a DMP the worker finished, if any and due (between ticks: continues from the
    /// current state, so the reference does not jump). Returns the re-encode time (ms) on a
    /// hand-over.
    pub fn take_update(&mut self) -> Option<f64> {
        if self.n_due == 0 || (self.deterministic && self.ticks < self.due[0]) {
            return None;
        }
        let next = if self.deterministic {
            // lockstep: simulated time waits for the worker (bounded; a late DMP is taken
            // when it comes)
            let t0 = Instant::now();
            loop {
                match self.from_worker.pop() {
                    Ok(d) => break d,
                    Err(_) if t0.elapsed() < Duration::from_secs(2) => std::hint::spin_loop(),
                    Err(_) => return None,
                }
            }
        } else {
            self.from_worker.pop().ok()?
        };
        self.due.copy_within(1..self.n_due, 0);
        self.n_due -= 1;
        let old = std::mem::replace(&mut self.current, next);
        let ms = self.current.reencode_ms;
        self.handovers += 1;
        if let Err(rtrb::PushError::Full(ToWorker::Retire(b))) =
            self.to_worker.push(ToWorker::Retire(old))
        {
            // the ring is full only when the worker is stuck: leaking beats freeing on the loop
            std::mem::forget(b);
            self.dropped += 1;
        }
        Some(ms)
    }

    /// A report of the worker, if any.
    pub fn take_report(&mut self) -> Option<WorkerReport> {
        self.reports.pop().ok()
    }

    /// Entering teach mode with the arms at `arms`: the first entry moves to the start of the
    /// path over `[teach] approach_s` (then 0.5 s to settle) before the operator takes over;
    /// a re-entry (after a safe hold) continues at the current phase.
    pub fn enter(&mut self, arms: [Pose; 2], dt: f64) {
        if self.ticks > 0 || self.cfg.approach_s <= 0.0 {
            return;
        }
        let start =
            crate::controller::dmp_state_reference(&self.state, &self.v_prev, dt, true).pose;
        let (t1, t2) = pbd_dualarm::arms_from_absolute_relative(&start);
        self.approach = Some(Approach {
            from: arms,
            to: [t1, t2],
            q_a: start.q_a,
            tick: 0,
            ticks: ((self.cfg.approach_s + 0.5) / dt).round() as u64,
        });
    }

    /// Steps the DMP at the speed computed last tick and returns the reference (pose,
    /// velocity, acceleration by difference).
    pub fn reference(&mut self, dt: f64) -> pbd_dualarm::Reference {
        if let Some(a) = self.approach.as_mut() {
            let u = (a.tick as f64 * dt / self.cfg.approach_s).min(1.0);
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let arm = |i: usize| {
                let w = rotation_error(&a.to[i].q, &a.from[i].q);
                Pose::new(
                    a.from[i].p + (a.to[i].p - a.from[i].p) * s,
                    Quat::from_rotation_vector(&(w * s)) * a.from[i].q,
                )
            };
            let pose = pbd_dualarm::absolute_relative_near(&arm(0), &arm(1), &a.q_a);
            a.tick += 1;
            if a.tick >= a.ticks {
                self.approach = None;
            }
            return pbd_dualarm::Reference::at_rest(pose);
        }
        let x_end = self.current.dmp.final_phase();
        let phase = self.state.phase();
        // stop at both ends of the path
        let nu = if (phase <= x_end && self.nu > 0.0) || (phase >= 1.0 && self.nu < 0.0) {
            0.0
        } else {
            self.nu
        };
        let _ = self.current.dmp.step(&mut self.state, dt, nu);
        let r =
            crate::controller::dmp_state_reference(&self.state, &self.v_prev, dt, self.ticks == 0);
        self.v_prev = r.velocity;
        self.ticks += 1;
        r
    }

    /// After the control law: infers the push (eq. 17-18) for the next tick's `nu`, takes the
    /// measured task wrench `f_e` (eq. 21-24), updates the stiffness estimate (eq. 25), records
    /// crossed samples and turns. Returns `Some(cycle)` when the direction changed this tick.
    pub fn after_law(
        &mut self,
        data: &Data,
        f_e: &Vector12,
        reference: &CoopPose,
        dt: f64,
    ) -> Option<u32> {
        if self.approach.is_some() {
            return None;
        }
        let k = phase_index(self.state.phase(), self.alpha_x, self.n);
        let dir = self.current.tangents[k];
        // eq. 17: the push is minus the impedance wrench K e + D edot
        let w = &data.control.wrench;
        let mut along = 0.0;
        let mut turn = 0.0;
        let mut push_sq = 0.0;
        for i in 0..3 {
            along -= w[i] * dir[i] + w[6 + i] * dir[3 + i];
            turn -= w[3 + i] * dir[6 + i] + w[9 + i] * dir[9 + i];
            push_sq += w[i] * w[i] + w[6 + i] * w[6 + i];
        }
        let actual = data.coop.geometry.pose;
        // eq. 18 with a continuous dead band, a bound and a first-order filter, plus the
        // catch-up with a robot moved along the path ahead of its reference (where the push
        // runs across the path)
        let raw = self.cfg.k1 * along
            + self.cfg.k2 * turn
            + self.catch_up(&actual, k, along.abs(), push_sq.sqrt());
        let db = self.cfg.dead_band;
        let shaped = (raw.abs() - db)
            .max(0.0)
            .copysign(raw)
            .clamp(-self.cfg.nu_max, self.cfg.nu_max);
        let a = (dt / self.cfg.nu_filter_s.max(dt)).min(1.0);
        self.nu += a * (shaped - self.nu);
        if self.nu.abs() < 1e-3 {
            self.nu = if shaped == 0.0 { 0.0 } else { self.nu };
        }
        let mut turned = None;
        // a change of direction needs |nu| above `turn_nu` the other way (hysteresis: a push
        // hovering around the dead band is not a new cycle)
        let d = if self.nu > self.cfg.turn_nu {
            1
        } else if self.nu < -self.cfg.turn_nu {
            -1
        } else {
            0
        };
        if d != 0 && d != self.direction {
            // a stretch shorter than `min_turn_samples` is no pass: it is blended with the next
            if self.direction != 0 && self.since_turn >= self.cfg.min_turn_samples {
                self.since_turn = 0;
                self.cycle += 1;
                turned = Some(self.cycle);
                if self.n_due < MAX_PENDING
                    && self
                        .to_worker
                        .push(ToWorker::Turn { cycle: self.cycle })
                        .is_ok()
                {
                    self.due[self.n_due] = self.ticks + self.cfg.handover_ticks;
                    self.n_due += 1;
                } else {
                    self.dropped += 1;
                }
            }
            self.direction = d;
        }
        self.force.copy_from_slice(f_e.as_slice());
        if self.ticks.is_multiple_of(self.cfg.decimation.max(1)) {
            let sa = self.estimators[0].update(&actual.p_a, &Vector3::new(f_e[0], f_e[1], f_e[2]));
            let sr = self.estimators[1].update(&actual.p_r, &Vector3::new(f_e[6], f_e[7], f_e[8]));
            self.sigma = [sa[0], sa[1], sa[2], sr[0], sr[1], sr[2]];
        }
        // record the samples the phase crossed since the last tick
        for index in crossed(self.last_index, k) {
            let sample = CrossedSample {
                index: index as u32,
                nu: self.nu,
                force: self.force,
                stiffness: self.sigma,
            };
            if self.to_worker.push(ToWorker::Sample(sample)).is_err() {
                self.dropped += 1;
            }
            self.since_turn += 1;
        }
        self.last_index = Some(k);
        self.record_pose(&actual, reference, k);
        turned
    }

    /// Records the robot's pose for the nominal samples it crossed since the last tick. Inside
    /// the skill's relative insertion the sample it stands at is the one nearest it within
    /// `record_window_s` of the phase's sample `k`: the phase runs behind a pushed robot by the
    /// deflection that drives eq. 18 (some 4 cm of the relative task at the teaching
    /// stiffness), and across a tilted bore that lag would read as a lateral correction
    /// (docs/teaching.md, the loop's row "recording"). Elsewhere it is `k`.
    fn record_pose(&mut self, actual: &CoopPose, reference: &CoopPose, k: usize) {
        let w = (self.cfg.record_window_s * self.cfg.sample_rate).round() as usize;
        let j = if self.robot_indexed.contains(&k) {
            nearest_sample(&self.current.positions, actual, k, w).0
        } else {
            k
        };
        for index in crossed(self.last_pose_index, j) {
            let at = if index == k {
                *reference
            } else {
                at_sample(&self.current.positions[index], reference)
            };
            let sample = ToWorker::Pose {
                index: index as u32,
                pose: without_along_path(
                    actual,
                    &at,
                    &self.current.tangents[index],
                    self.joined_samples.contains(&index),
                ),
            };
            if self.to_worker.push(sample).is_err() {
                self.dropped += 1;
            }
        }
        self.last_pose_index = Some(j);
    }

    /// The speed that brings the phase to where along the path the robot is within
    /// `catch_up_s`: the nominal sample nearest the robot's positions within
    /// `catch_up_window_s` of the phase's sample `k`, when it is nearer by more than
    /// [`CATCH_UP_MIN_GAIN`] (a pause's equal samples, or a robot beside the path, do not
    /// move the phase), weighted by how much the push (`along` its norm `push`) runs across
    /// the path ([`across_weight`]). 0 when off, or outside `catch_up_span`.
    fn catch_up(&self, actual: &CoopPose, k: usize, along: f64, push: f64) -> f64 {
        if self.cfg.catch_up_s <= 0.0 || !self.catch_up_span.contains(&k) {
            return 0.0;
        }
        let weight = across_weight(along, push, self.cfg.catch_up_across);
        if weight == 0.0 {
            return 0.0;
        }
        let w = (self.cfg.catch_up_window_s * self.cfg.sample_rate).round() as usize;
        let (best, gain) = nearest_sample(&self.current.positions, actual, k, w);
        if gain < CATCH_UP_MIN_GAIN {
            return 0.0;
        }
        weight * (best as f64 - k as f64) / (self.cfg.sample_rate * self.cfg.catch_up_s)
    }

    /// Asks the worker to write the refined skill to `path` (off the loop). `false` when the
    /// queue is full (the path comes back to be freed by the caller).
    pub fn save(&mut self, path: Box<PathBuf>) -> Result<(), Box<PathBuf>> {
        match self.to_worker.push(ToWorker::Save(path)) {
            Ok(()) => Ok(()),
            Err(rtrb::PushError::Full(ToWorker::Save(p))) => Err(p),
            // rtrb hands back the value that was pushed: an invariant, not an input
            Err(_) => unreachable!("pushed a Save"),
        }
    }

    /// Writes the refined skill to `path` and waits for the worker (at the end of a run, off
    /// the loop). `Ok(cycles)` on success.
    pub fn finish(mut self, path: Option<PathBuf>, timeout: Duration) -> Result<u32, String> {
        let t0 = Instant::now();
        let mut result = Ok(self.cycle);
        if let Some(p) = path {
            while self
                .to_worker
                .push(ToWorker::Save(Box::new(p.clone())))
                .is_err()
            {
                if t0.elapsed() > timeout {
                    return Err("teach worker busy".into());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            result = loop {
                if let Ok(WorkerReport::Saved { ok, cycles }) = self.reports.pop() {
                    break if ok {
                        Ok(cycles)
                    } else {
                        Err(format!("could not write {}", p.display()))
                    };
                }
                if t0.elapsed() > timeout {
                    break Err(format!("saving {} timed out", p.display()));
                }
                std::thread::sleep(Duration::from_millis(1));
            };
        }
        self.stop_worker();
        result
    }

    fn stop_worker(&mut self) {
        if let Some(h) = self.worker.take() {
            // dropping the producer ends the worker once it has drained the ring
            let (dummy, _) = rtrb::RingBuffer::new(1);
            drop(std::mem::replace(&mut self.to_worker, dummy));
            let _ = h.join();
        }
    }
}

impl Drop for Teach {
    fn drop(&mut self) {
        self.stop_worker();
    }
}

/// The positions `[p_a; p_r]` of nominal samples.
fn sample_positions(poses: &[CoopPose]) -> Vec<[f64; 6]> {
    poses
        .iter()
        .map(|c| [c.p_a.x, c.p_a.y, c.p_a.z, c.p_r.x, c.p_r.y, c.p_r.z])
        .collect()
}

/// The samples a step from sample `last` to `now` crossed (either way), `last` itself not
/// included; `now` alone when there is no `last`.
fn crossed(last: Option<usize>, now: usize) -> impl Iterator<Item = usize> {
    let from = last.unwrap_or(now);
    let (lo, hi) = if from <= now {
        (from, now)
    } else {
        (now, from)
    };
    (lo..=hi).filter(move |&i| Some(i) != last)
}

/// The nominal sample nearest the robot (over `|p_a| + |p_r|`) within `w` samples of `k`,
/// the first of equal ones from `k` outwards (a pause's equal samples stay at the phase), and
/// how much nearer it is than sample `k` [m].
fn nearest_sample(positions: &[[f64; 6]], actual: &CoopPose, k: usize, w: usize) -> (usize, f64) {
    let distance = |j: usize| {
        let s = &positions[j];
        (actual.p_a - Vector3::new(s[0], s[1], s[2])).norm()
            + (actual.p_r - Vector3::new(s[3], s[4], s[5])).norm()
    };
    let d_k = distance(k);
    let (mut best, mut d_best) = (k, d_k);
    for step in 1..=w {
        for j in [k.checked_sub(step), Some(k + step)].into_iter().flatten() {
            if j < positions.len() {
                let d = distance(j);
                if d < d_best {
                    (best, d_best) = (j, d);
                }
            }
        }
    }
    (best, d_k - d_best)
}

/// How far the catch-up acts for a push of norm `push` whose component along the path is
/// `along` (both >= 0): 1 while `along <= across push`, fading linearly to 0 at
/// `(across + ACROSS_FADE) push`, so `nu` does not jump where the push turns; 1 for
/// `across >= 1`.
fn across_weight(along: f64, push: f64, across: f64) -> f64 {
    if across >= 1.0 {
        return 1.0;
    }
    let excess = along - across * push;
    if excess <= 0.0 {
        1.0
    } else {
        (1.0 - excess / (ACROSS_FADE * push)).max(0.0)
    }
}

/// `pose` with its positions replaced by a nominal sample's `[p_a; p_r]`.
fn at_sample(s: &[f64; 6], pose: &CoopPose) -> CoopPose {
    CoopPose {
        p_a: Vector3::new(s[0], s[1], s[2]),
        p_r: Vector3::new(s[3], s[4], s[5]),
        ..*pose
    }
}

/// `actual` with its positional deviation from `reference` along the path removed, per task:
/// the absolute deviation loses its component along the absolute part of the tangent, the
/// relative one along the relative part (a push along the path moves the phase, eq. 18; it
/// must not stretch the path). A task that does not move at this point keeps its whole
/// deviation, and so do the orientations: a learned rotation can be the very error the
/// operator corrects, so a correction along the rotation axis is kept. Where the parts are
/// `joined` the relative deviation is kept whole: the latch holds it, so it is the parts' own
/// pose, not a lag along the path (docs/teaching.md, the latched relative pose).
fn without_along_path(
    actual: &CoopPose,
    reference: &CoopPose,
    dir: &[f64; 12],
    joined: bool,
) -> CoopPose {
    let remove = |d: Vector3<f64>, t: Vector3<f64>| {
        let n = t.norm();
        if n > 0.2 {
            let u = t / n;
            d - u * d.dot(&u)
        } else {
            d
        }
    };
    let t_a = Vector3::new(dir[0], dir[1], dir[2]);
    let t_r = Vector3::new(dir[3], dir[4], dir[5]);
    CoopPose {
        p_a: reference.p_a + remove(actual.p_a - reference.p_a, t_a),
        p_r: if joined {
            actual.p_r
        } else {
            reference.p_r + remove(actual.p_r - reference.p_r, t_r)
        },
        ..*actual
    }
}

/// Paced, the worker runs at `SCHED_IDLE` (Linux; per thread): the loop thread and the plant it
/// waits on take the cores first and the re-encode fills their idle time, so a re-encode does not
/// delay a tick (docs/teaching.md). Where it is refused the worker keeps normal scheduling.
fn yield_to_the_loop() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: a valid sched_param; 0 = the calling thread.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) };
}

/// The worker: owns the nominal path and the skill, blends and re-encodes, saves.
struct Worker {
    skill: Skill,
    /// The robot, for the initial configuration of the refined path.
    model: Model,
    path: NominalPath,
    zeta: f64,
    extend: usize,
    /// Where the parts are joined (`[teach] zeta_joined`; none without a relative insertion).
    joined: Option<JoinedSpan>,
    /// Keep the samples' forces and stiffness (`[teach] record_contact`).
    record_contact: bool,
    /// Keep the samples' `nu` (`[teach] record_nu`).
    record_nu: bool,
    /// The path's directions (eq. 18), updated where a blend changed the path.
    tangents: PathTangents,
    /// The DMP fit's basis and regressions on the path's time grid (built once).
    fitter: DmpFitter,
    profiles: Profiles,
    /// Samples recorded since the last turn.
    pending: Vec<(usize, CoopPose)>,
    cycles: u32,
}

impl Worker {
    /// Blends the samples recorded since the last turn into the path (eq. 19-20) and updates
    /// the tangents where it changed.
    fn blend_pending(&mut self) {
        let changed =
            self.path
                .blend_in(&self.pending, self.zeta, self.extend, self.joined.as_ref());
        self.tangents.update(&self.path.poses, changed);
        self.pending.clear();
    }

    fn run(
        mut self,
        mut input: rtrb::Consumer<ToWorker>,
        mut dmps: rtrb::Producer<Box<TeachDmp>>,
        mut reports: rtrb::Producer<WorkerReport>,
    ) {
        loop {
            match input.pop() {
                Ok(ToWorker::Sample(s)) => {
                    let k = s.index as usize;
                    if k < self.path.poses.len() {
                        if self.record_nu {
                            self.profiles.nu[k] = Some(s.nu);
                        }
                        if self.record_contact {
                            self.profiles.force[k] = Some(s.force);
                            self.profiles.stiffness[k] = Some(s.stiffness);
                        }
                    }
                }
                Ok(ToWorker::Pose { index, pose }) => {
                    if (index as usize) < self.path.poses.len() {
                        self.pending.push((index as usize, pose));
                    }
                }
                Ok(ToWorker::Turn { cycle }) => {
                    let t0 = Instant::now();
                    self.blend_pending();
                    self.cycles = cycle;
                    match self.path.encode_with(&self.fitter) {
                        Ok(dmp) => {
                            let next = Box::new(TeachDmp {
                                dmp,
                                tangents: self.tangents.dirs.clone(),
                                positions: sample_positions(&self.path.poses),
                                cycle,
                                reencode_ms: t0.elapsed().as_secs_f64() * 1e3,
                            });
                            let _ = dmps.push(next);
                        }
                        Err(_) => {
                            let _ = reports.push(WorkerReport::ReencodeFailed);
                        }
                    }
                }
                Ok(ToWorker::Retire(b)) => drop(b),
                Ok(ToWorker::Save(p)) => {
                    // the stroke since the last turn counts too (no pull back needed)
                    self.blend_pending();
                    let ok = refined_skill(
                        &self.skill,
                        &self.path,
                        &self.profiles,
                        self.cycles,
                        Some(&self.model),
                    )
                    .and_then(|s| s.save(&p))
                    .is_ok();
                    let _ = reports.push(WorkerReport::Saved {
                        ok,
                        cycles: self.cycles,
                    });
                }
                Err(_) => {
                    if input.is_abandoned() {
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The relative part of a straight nominal along y, 1 mm per sample (the absolute part
    /// still), and its tangents.
    fn straight_bore(n: usize) -> (Vec<[f64; 6]>, Vec<[f64; 12]>) {
        let positions = (0..n)
            .map(|j| [0.5, 0.0, 1.0, 0.0, j as f64 * 1e-3, 0.0])
            .collect();
        let mut t = [0.0; 12];
        t[4] = 1.0;
        (positions, vec![t; n])
    }

    fn pose(p_r: Vector3<f64>) -> CoopPose {
        CoopPose {
            p_a: Vector3::new(0.5, 0.0, 1.0),
            q_a: Quat::default(),
            p_r,
            q_r: Quat::default(),
        }
    }

    /// The bore runs 6 deg off the nominal; the phase is at sample 10 and the robot, pushed
    /// along the bore, 40 mm ahead of it. Recorded at the robot's own sample, the pose keeps
    /// the bore's lateral offset there (`50 mm sin 6 deg`); recorded at the phase's sample
    /// with the deflection along the path removed, it would carry the lateral offset of a
    /// point 40 mm further on (the 4 mm of docs/teaching.md, "recording").
    #[test]
    fn a_pose_is_recorded_at_the_sample_the_robot_stands_at() {
        let (positions, tangents) = straight_bore(200);
        let tilt = 6f64.to_radians();
        let along = 0.050;
        let robot = pose(Vector3::new(along * tilt.sin(), along * tilt.cos(), 0.0));
        let k = 10;
        let (j, gain) = nearest_sample(&positions, &robot, k, 100);
        assert_eq!(j, (along * tilt.cos() * 1e3).round() as usize);
        // nearer than the phase's sample by the lag less the lateral offset
        let (x, y) = (robot.p_r.x, robot.p_r.y - positions[j][4]);
        let lag = robot.p_r.y - positions[k][4];
        let expected = x.hypot(lag) - x.hypot(y);
        assert!(
            (gain - expected).abs() < 1e-12,
            "nearer by {gain} m, not {expected}"
        );
        let at_robot = without_along_path(
            &robot,
            &at_sample(&positions[j], &robot),
            &tangents[j],
            false,
        );
        assert!((at_robot.p_r.x - along * tilt.sin()).abs() < 1e-12);
        assert!((at_robot.p_r.y - positions[j][4]).abs() < 1e-12);
        // at the phase: the robot's lateral offset lands 40 mm earlier on the path, where the
        // bore is only `10 mm tan 6 deg` off
        let at_phase = without_along_path(
            &robot,
            &at_sample(&positions[k], &robot),
            &tangents[k],
            false,
        );
        assert!((at_phase.p_r.y - positions[k][4]).abs() < 1e-12);
        assert!((at_phase.p_r.x - along * tilt.sin()).abs() < 1e-12);
        // a window of 0 is the phase's own sample (eq. 19 as printed)
        assert_eq!(nearest_sample(&positions, &robot, k, 0), (k, 0.0));
    }

    /// Where the parts are joined the relative deviation is the parts' own pose (the latch
    /// holds it): none of it is removed, whichever way the path's relative part runs there
    /// (past the release it is the hands parting, which the closed grippers of a teach session
    /// never do). The absolute deviation loses its part along the path either way.
    #[test]
    fn a_joined_relative_deviation_is_kept_whole() {
        let mut dir = [0.0; 12];
        dir[2] = -0.6; // the absolute task goes down
        dir[4] = 0.8; // the relative one parts along y
        let reference = pose(Vector3::new(0.0, 0.20, 0.0));
        let robot = CoopPose {
            p_a: Vector3::new(0.503, 0.0, 0.990),
            ..pose(Vector3::new(0.002, 0.215, 0.001))
        };
        let joined = without_along_path(&robot, &reference, &dir, true);
        assert_eq!(joined.p_r, robot.p_r);
        let apart = without_along_path(&robot, &reference, &dir, false);
        assert!((apart.p_r - Vector3::new(0.002, 0.20, 0.001)).norm() < 1e-12);
        for recorded in [joined, apart] {
            assert!((recorded.p_a - Vector3::new(0.503, 0.0, 1.0)).norm() < 1e-12);
        }
    }

    #[test]
    fn the_catch_up_fades_out_as_the_push_turns_along_the_path() {
        // 1 whatever the push at `across` 1; below it full up to `across`, half way through
        // the fade, none past it; no push: full
        assert_eq!(across_weight(10.0, 10.0, 1.0), 1.0);
        assert_eq!(across_weight(3.0, 10.0, 0.3), 1.0);
        assert!((across_weight(4.0, 10.0, 0.3) - 0.5).abs() < 1e-12);
        assert_eq!(across_weight(5.0, 10.0, 0.3), 0.0);
        assert_eq!(across_weight(9.0, 10.0, 0.3), 0.0);
        assert_eq!(across_weight(0.0, 0.0, 0.3), 1.0);
    }

    /// In a pause (equal samples) the phase's own sample is kept, not the first of the pause.
    #[test]
    fn a_pause_keeps_the_phase_sample() {
        let positions = vec![[0.5, 0.0, 1.0, 0.0, 0.0, 0.0]; 50];
        let robot = pose(Vector3::new(0.002, 0.0, 0.0));
        assert_eq!(nearest_sample(&positions, &robot, 30, 20), (30, 0.0));
    }

    #[test]
    fn the_paced_worker_yields_to_the_loop() {
        let policy = std::thread::spawn(|| {
            super::yield_to_the_loop();
            // SAFETY: plain syscall; 0 = the calling thread.
            unsafe { libc::sched_getscheduler(0) }
        })
        .join()
        .unwrap();
        assert_eq!(policy, libc::SCHED_IDLE);
        // the calling thread is untouched
        // SAFETY: as above.
        assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_OTHER);
    }
}
