//! Mode `play`: autonomous execution of a skill (paper section IV). From wherever the robot
//! stands it moves in joint space (minimum jerk, bounded peak speed) to the skill's initial
//! configuration, settles, then plays the skill's SS-DMP through the bi-manual impedance law
//! (eq. 28-32) at the learned speed `nu(x)` (eq. 16) times the operator's `nu_scale`, with
//! - the positional stiffness adapted along the phase from the learned environment stiffness,
//!   `K = max(kappa - Sigma(x), floor)` per axis of the absolute and relative task (eq. 33-34);
//! - the absolute-task weight `W_a(x)` of the skill's schedule (`refinement.w_a`, eq. 28-32);
//! - optional force feedback `K_f (F_d(x) - F_e)` per axis with the learned force profile as
//!   `F_d` (eq. 29; off by default);
//! - the skill's gripper events and its posture path in the null space (as mode `dmp`);
//! - the speed never above what keeps the posture path within `velocity_fraction` of the
//!   joint velocity limits ([`PosturePath::limit_speed`]), whatever `nu(x)` and `nu_scale` ask,
//!   and at most a task's `contact_nu` around the onsets of the contacts its learned `Sigma(x)`
//!   shows ([`contact_speed_caps`]): a contact's impact grows with the speed it is met at;
//! - the phase waiting for a robot that lags its reference (`wait_lag_m`), so that the
//!   phase-indexed stiffness, contact speed and gripper events act where the robot is.
//!
//! At the end of the phase it holds the skill's final pose. A skill without refinement data
//! plays at `nu = 1` with `K = kappa` and `W_a = I` (a warning at load).

use nalgebra::Vector6;
use pbd_dmp::{BimanualDmp, BimanualSystem, DmpState, PhaseSignal};
use pbd_dualarm::{adapted_stiffness_matrix, ControlGains, Matrix12, Model, Reference, Vector12};
use pbd_learn::Skill;

use super::dmp::{
    dmp_state_reference, give_gripper_events, gripper_steps, nominal_time, posture_path,
    GripperStep, PosturePath,
};
use super::robot::{DampingSchedule, OwnLaw, Robot, PLAY_VELOCITY_BRAKE};
use super::simple::Joint;
use super::{Events, Player};
use crate::config::{PlayConfig, NU_SCALE_MAX, WAIT_SHARE_MIN};
use crate::logger::{EventKind, ReferenceSample};
use crate::wire::{PlantState, MAX_JOINTS};

/// Phases at which `Sigma(x)` is read ahead of the robot over `[play] stiffness_lead_s`.
const STIFFNESS_LEAD_SAMPLES: usize = 8;

/// The positional axes of the extended task `[p_a, w_a, p_r, w_r]` (what eq. 34 adapts).
const POSITION_AXES: [usize; 6] = [0, 1, 2, 6, 7, 8];

/// The shortest stretch of nominal time [s] over which a task's learned `Sigma(x)` must stay
/// at the stiffness floor's level (`kappa - floor`, eq. 34) to count as a contact whose onset
/// the robot approaches at `[play] contact_nu` (shorter bursts are the estimator reading a
/// teaching push, docs/playback.md).
const CONTACT_MIN_S: f64 = 0.5;

/// Off the loop: the speed cap of each sample at `phases` (decreasing) from the learned
/// environment stiffness `sigma` (`[Sigma_a, Sigma_r]`): around the onset of each task's first
/// contact, its largest axis of `Sigma` rising to `kappa - floor` and staying there for at
/// least [`CONTACT_MIN_S`] of nominal time (eq. 10, `tau`, `alpha_x`), the samples from
/// `stiffness_lead_s` of that task before the onset to `contact_s` after it are capped at
/// that task's `contact_nu`; elsewhere infinity. A contact present from the first sample has
/// no onset. Later rises of the same task's `Sigma` are the parts already in contact read
/// again (after the latch the estimator loses the relative stiffness in the transport and
/// reads it back when the joined tube is loaded, docs/playback.md): they are not capped.
fn contact_speed_caps(
    phases: &[f64],
    sigma: &PhaseSignal,
    tau: f64,
    alpha_x: f64,
    cfg: &PlayConfig,
) -> Vec<f64> {
    let mut caps = vec![f64::INFINITY; phases.len()];
    if cfg.contact_s <= 0.0 || phases.is_empty() || sigma.dim() != 6 {
        return caps;
    }
    let t: Vec<f64> = phases
        .iter()
        .map(|&x| nominal_time(x, tau, alpha_x))
        .collect();
    let values: Vec<Vec<f64>> = phases
        .iter()
        .map(|&x| sigma.eval(x).unwrap_or_else(|_| vec![0.0; 6]))
        .collect();
    let level = cfg.kappa - cfg.floor;
    for task in 0..2 {
        let on: Vec<bool> = values
            .iter()
            .map(|v| v[3 * task..3 * task + 3].iter().any(|s| *s >= level))
            .collect();
        let Some(onset) = first_sustained_onset(&on, &t) else {
            continue;
        };
        let (from, to) = (onset - cfg.stiffness_lead_s[task], onset + cfg.contact_s);
        for (cap, tj) in caps.iter_mut().zip(&t) {
            if (from..=to).contains(tj) {
                *cap = cap.min(cfg.contact_nu[task]);
            }
        }
    }
    caps
}

/// The nominal time `t` of the first sample where `on` turns true after a false one and stays
/// true for at least [`CONTACT_MIN_S`].
fn first_sustained_onset(on: &[bool], t: &[f64]) -> Option<f64> {
    let mut k = 1;
    while k < on.len() {
        if !on[k] || on[k - 1] {
            k += 1;
            continue;
        }
        let end = (k..on.len()).take_while(|&j| on[j]).last().unwrap_or(k);
        if t[end] - t[k] >= CONTACT_MIN_S {
            return Some(t[k]);
        }
        k = end + 1;
    }
    None
}

/// A skill as play mode needs it (loaded and checked off the loop).
pub struct PlaySkill {
    dmp: BimanualDmp,
    gripper: Vec<GripperStep>,
    posture: PosturePath,
    /// The skill's initial configuration, wire order.
    start_q: [f64; MAX_JOINTS],
    nu: Option<PhaseSignal>,
    stiffness: Option<PhaseSignal>,
    force: Option<PhaseSignal>,
    w_a: Option<PhaseSignal>,
}

impl PlaySkill {
    /// Reads a skill file's text for the robot whose joints are `wire` (wire order); `Err`
    /// names what is wrong (a skill for another robot: the joints that differ). Also returns
    /// warnings (missing refinement data).
    pub fn from_json<S: AsRef<str>>(
        text: &str,
        wire: &[S],
    ) -> Result<(PlaySkill, Vec<String>), String> {
        let skill = Skill::from_json(text).map_err(|e| e.to_string())?;
        let ic = &skill.initial_configuration;
        let wire: Vec<&str> = wire.iter().map(AsRef::as_ref).collect();
        let missing: Vec<&str> = wire
            .iter()
            .copied()
            .filter(|w| !ic.joint_names.iter().any(|n| n == w))
            .collect();
        let extra: Vec<&str> = ic
            .joint_names
            .iter()
            .map(String::as_str)
            .filter(|n| !wire.contains(n))
            .collect();
        if !missing.is_empty() || !extra.is_empty() {
            return Err(format!(
                "the skill is for another robot ({}): joints {missing:?} missing, {extra:?} unknown to this robot",
                skill.provenance.robot
            ));
        }
        // `Skill::from_json` checked the lengths of `q` and the dimensions of the profiles
        let start_q: [f64; MAX_JOINTS] = std::array::from_fn(|i| {
            let k = wire
                .get(i)
                .and_then(|w| ic.joint_names.iter().position(|n| n == w));
            k.map_or(0.0, |k| ic.q[k])
        });
        let r = &skill.refinement;
        let mut warnings = Vec::new();
        let absent: Vec<&str> = [
            ("nu", r.nu.is_none()),
            ("stiffness", r.stiffness.is_none()),
            ("w_a", r.w_a.is_none()),
        ]
        .iter()
        .filter(|(_, a)| *a)
        .map(|(n, _)| *n)
        .collect();
        if !absent.is_empty() {
            warnings.push(format!(
                "the skill has no refinement.{} (not refined by teaching?): played with {}",
                absent.join(", refinement."),
                [
                    r.nu.is_none().then_some("nu = 1"),
                    r.stiffness.is_none().then_some("K = kappa"),
                    r.w_a.is_none().then_some("W_a = I"),
                ]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join(", ")
            ));
        }
        Ok((
            PlaySkill {
                gripper: gripper_steps(&skill)?,
                posture: posture_path(ic, &wire)?,
                start_q,
                nu: r.nu.clone(),
                stiffness: r.stiffness.clone(),
                force: r.force.clone(),
                w_a: r.w_a.clone(),
                dmp: skill.dmp,
            },
            warnings,
        ))
    }
}

/// Where the player is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stage {
    /// Joint-space move to the initial configuration.
    #[default]
    Move,
    /// Holding the initial configuration before the skill starts.
    Settle,
    /// Playing the skill.
    Skill,
    /// The phase reached its end: holding the final pose.
    Done,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Move => "move",
            Stage::Settle => "settle",
            Stage::Skill => "skill",
            Stage::Done => "done",
        }
    }
}

/// Play-mode progress (for the status and the run summary); times are simulation times [s],
/// `NaN` until reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlayStatus {
    pub stage: Stage,
    pub phase: f64,
    pub nu: f64,
    pub nu_scale: f64,
    /// Duration of the move to the initial configuration [s].
    pub move_s: f64,
    pub skill_start: f64,
    /// First gripper opening of the skill (the release).
    pub release: f64,
    pub skill_end: f64,
}

/// The play player.
pub struct Play {
    skill: PlaySkill,
    cfg: PlayConfig,
    mover: Joint,
    stage_ticks: u64,
    state: DmpState<BimanualSystem>,
    v_prev: Vector12,
    first: bool,
    target: Reference,
    gripper_done: usize,
    gains: ControlGains,
    damping: DampingSchedule,
    /// Positional stiffness diagonal the damping was last designed for.
    k_designed: [f64; 6],
    /// The stiffness filter starts at eq. 34's value.
    first_k: bool,
    nu: f64,
    /// The larger hand's position error of the last tick [m] (what the phase waits for).
    lag: f64,
    /// Evaluation buffers of the phase signals (no allocation on the tick).
    scratch: Vec<f64>,
    sigma: [f64; 6],
    /// The phase factor between two of the `STIFFNESS_LEAD_SAMPLES` phases read ahead over
    /// the longer of `stiffness_lead_s` (eq. 10; `None` without a lead).
    lead_step: Option<f64>,
    f_desired: Vector12,
    f_fed_desired: Vector12,
    f_fed_measured: Vector12,
    status: PlayStatus,
}

impl Play {
    /// Off the loop: the skill, the configuration, the law's gains (`k_null`, damping ratio).
    pub fn new(
        mut skill: PlaySkill,
        cfg: &PlayConfig,
        model: &Model,
        joint_kp: f64,
        joint_kd: f64,
        k_null: f64,
        damping: DampingSchedule,
    ) -> Play {
        let mut gains = ControlGains::diagonal(model, cfg.kappa, cfg.k_rot, k_null);
        gains.k_f = Matrix12::zeros();
        for (i, g) in cfg.force_gain.iter().enumerate() {
            if *g > 0.0 {
                gains.k_f[(i, i)] = 1.0 + g;
            }
        }
        let n_basis = [&skill.nu, &skill.stiffness, &skill.force, &skill.w_a]
            .iter()
            .filter_map(|s| s.as_ref().map(PhaseSignal::n_basis))
            .max()
            .unwrap_or(0);
        let wire = &model.urdf_order;
        let v_max: [f64; MAX_JOINTS] = std::array::from_fn(|i| {
            wire.get(i)
                .map_or(f64::INFINITY, |&k| model.joints[k].velocity)
        });
        let (tau, alpha_x) = (skill.dmp.tau(), skill.dmp.settings().alpha_x);
        let caps = skill.stiffness.as_ref().map_or_else(Vec::new, |sigma| {
            contact_speed_caps(&skill.posture.phases, sigma, tau, alpha_x, cfg)
        });
        skill
            .posture
            .limit_speed(tau, alpha_x, &v_max, cfg.velocity_fraction, &caps);
        let state = skill.dmp.start_state();
        let start_q = skill.start_q;
        let lead = cfg.stiffness_lead_s[0].max(cfg.stiffness_lead_s[1]);
        let lead_step =
            (lead > 0.0).then(|| (-alpha_x * lead / (tau * STIFFNESS_LEAD_SAMPLES as f64)).exp());
        Play {
            skill,
            cfg: cfg.clone(),
            mover: Joint::new(joint_kp, joint_kd, cfg.move_min_s, start_q),
            stage_ticks: 0,
            state,
            v_prev: Vector12::zeros(),
            first: true,
            target: Reference::at_rest(Default::default()),
            gripper_done: 0,
            gains,
            damping,
            k_designed: [0.0; 6],
            first_k: true,
            nu: 0.0,
            lag: 0.0,
            scratch: vec![0.0; n_basis],
            sigma: [0.0; 6],
            lead_step,
            f_desired: Vector12::zeros(),
            f_fed_desired: Vector12::zeros(),
            f_fed_measured: Vector12::zeros(),
            status: PlayStatus {
                stage: Stage::Move,
                phase: 1.0,
                nu: 0.0,
                nu_scale: cfg.nu_scale,
                move_s: f64::NAN,
                skill_start: f64::NAN,
                release: f64::NAN,
                skill_end: f64::NAN,
            },
        }
    }

    pub fn status(&self) -> PlayStatus {
        self.status
    }

    /// Sets the operator's speed scale; `false` (unchanged) outside (0, NU_SCALE_MAX].
    pub fn set_nu_scale(&mut self, s: f64) -> bool {
        if !(s.is_finite() && s > 0.0 && s <= NU_SCALE_MAX) {
            return false;
        }
        self.status.nu_scale = s;
        true
    }

    fn set_stage(&mut self, stage: Stage) {
        self.stage_ticks = 0;
        self.status.stage = stage;
    }

    /// `signal(x)` into `out` (its length is the signal's dimension, checked at load); `false`
    /// without a signal.
    fn eval(signal: &Option<PhaseSignal>, x: f64, scratch: &mut [f64], out: &mut [f64]) -> bool {
        match signal {
            Some(s) => s.eval_into(x, &mut scratch[..s.n_basis()], out).is_ok(),
            None => false,
        }
    }

    /// The phase-dependent parts of the law at phase `x`: `nu`, `K` (eq. 33-34), `W_a`, `F_d`.
    fn schedule(&mut self, x: f64, dt: f64) {
        let cfg = &self.cfg;
        let mut v = [0.0; 12];
        self.nu =
            if cfg.learned_speed && Self::eval(&self.skill.nu, x, &mut self.scratch, &mut v[..1]) {
                v[0].clamp(cfg.nu_min, cfg.nu_max)
            } else {
                1.0
            } * self.status.nu_scale;
        self.nu = self.nu.min(self.skill.posture.speed_limit_at(x));
        // the phase waits for a robot that lags its reference (phase stopping)
        let [free, stop] = cfg.wait_lag_m;
        let lag = if self.lag.is_finite() { self.lag } else { stop };
        self.nu *= ((stop - lag) / (stop - free)).clamp(WAIT_SHARE_MIN, 1.0);
        if cfg.adapt_stiffness
            && Self::eval(&self.skill.stiffness, x, &mut self.scratch, &mut v[..6])
        {
            // a fit may dip below zero between samples: no negative environment stiffness
            for (s, val) in self.sigma.iter_mut().zip(&v[..6]) {
                *s = val.max(0.0);
            }
            // anticipation: per task the largest Sigma over the next `stiffness_lead_s` of
            // nominal time (eq. 10), so the stiffness is down before a contact that comes
            // earlier than it came while teaching
            if let Some(step) = self.lead_step {
                let lead = cfg.stiffness_lead_s[0].max(cfg.stiffness_lead_s[1]);
                let mut ahead = x;
                for i in 1..=STIFFNESS_LEAD_SAMPLES {
                    ahead = (ahead * step).max(self.skill.dmp.final_phase());
                    let t_ahead = lead * i as f64 / STIFFNESS_LEAD_SAMPLES as f64;
                    if Self::eval(&self.skill.stiffness, ahead, &mut self.scratch, &mut v[..6]) {
                        for (j, (s, val)) in self.sigma.iter_mut().zip(&v[..6]).enumerate() {
                            if t_ahead <= cfg.stiffness_lead_s[j / 3] {
                                *s = s.max(*val);
                            }
                        }
                    }
                }
            }
        } else {
            self.sigma = [0.0; 6];
        }
        let sa = [self.sigma[0], self.sigma[1], self.sigma[2]];
        let sr = [self.sigma[3], self.sigma[4], self.sigma[5]];
        // inputs are checked at load and by the configuration: this cannot fail
        if let Ok(k) =
            adapted_stiffness_matrix(cfg.kappa, &sa, &sr, cfg.floor, cfg.k_rot, cfg.k_rot)
        {
            // a spring that stiffens at once injects energy (`1/2 dK e^2`; a time-varying
            // stiffness is not passive): a rise of eq. 34 goes through a first-order filter.
            // A spring that softens only gives energy up, so a drop is followed at once (the
            // contact the lower stiffness is for comes with it, not 0.1 s after it)
            let a = if self.first_k || cfg.stiffness_filter_s <= 0.0 {
                1.0
            } else {
                (dt / cfg.stiffness_filter_s).min(1.0)
            };
            for i in POSITION_AXES {
                let (target, now) = (k[(i, i)], self.gains.k[(i, i)]);
                self.gains.k[(i, i)] = if target < now {
                    target
                } else {
                    now + a * (target - now)
                };
            }
            self.first_k = false;
        }
        // the damping follows a stiffness change of more than 10 % at once
        let k = POSITION_AXES.map(|i| self.gains.k[(i, i)]);
        if k.iter()
            .zip(&self.k_designed)
            .any(|(k, d)| (k - d).abs() > 0.1 * d)
        {
            self.damping.refresh();
            self.k_designed = k;
        }
        let mut w = Vector6::repeat(1.0);
        if cfg.w_a_schedule && Self::eval(&self.skill.w_a, x, &mut self.scratch, &mut v[..6]) {
            for i in 0..6 {
                w[i] = v[i].clamp(0.0, 1.0);
            }
        }
        self.gains.w_a = w;
        if Self::eval(&self.skill.force, x, &mut self.scratch, &mut v) {
            self.f_desired.copy_from_slice(&v);
        } else {
            self.f_desired = Vector12::zeros();
        }
    }

    fn cartesian(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
    ) -> bool {
        let f_e = robot.environment_wrench(st);
        let mut fed = false;
        for i in 0..12 {
            let on = self.gains.k_f[(i, i)] != 0.0;
            fed |= on;
            self.f_fed_desired[i] = if on { self.f_desired[i] } else { 0.0 };
            self.f_fed_measured[i] = if on { f_e[i] } else { 0.0 };
        }
        let forces = fed.then_some((&self.f_fed_desired, &self.f_fed_measured));
        let law = OwnLaw {
            gains: &mut self.gains,
            damping: &mut self.damping,
            k_posture: self.cfg.k_posture,
            velocity_brake: PLAY_VELOCITY_BRAKE,
        };
        let ok = robot.impedance(st, &self.target, Some(law), forces, reference);
        reference.f_measured.copy_from_slice(f_e.as_slice());
        reference
            .f_desired
            .copy_from_slice(self.f_desired.as_slice());
        reference.sigma = self.sigma;
        ok
    }
}

impl Player for Play {
    /// The first entry starts the move to the initial configuration; a re-entry (after a safe
    /// hold or a mode switch) moves again if the skill had not started, else continues from
    /// the current phase.
    fn enter(&mut self, robot: &mut Robot, st: &PlantState) {
        self.lag = 0.0;
        match self.status.stage {
            Stage::Move | Stage::Settle => {
                let span = (0..robot.n)
                    .map(|i| (self.skill.start_q[i] - st.q[i]).abs())
                    .fold(0.0, f64::max);
                // a minimum-jerk move peaks at 15/8 of its mean speed
                self.mover.move_time =
                    (1.875 * span / self.cfg.move_speed).max(self.cfg.move_min_s);
                self.mover.enter(robot, st);
                self.status.move_s = self.mover.move_time;
                self.set_stage(Stage::Move);
            }
            Stage::Skill | Stage::Done => self.first = true,
        }
    }

    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) -> bool {
        let dt = robot.dt;
        match self.status.stage {
            Stage::Move | Stage::Settle => {
                let ok = self.mover.tick(robot, st, reference, events);
                self.stage_ticks += 1;
                let t = self.stage_ticks as f64 * dt;
                if self.status.stage == Stage::Move && t >= self.mover.move_time {
                    self.set_stage(Stage::Settle);
                } else if self.status.stage == Stage::Settle && t >= self.cfg.settle_s {
                    self.set_stage(Stage::Skill);
                    self.first = true;
                    self.status.skill_start = st.sim_time;
                    events.push(EventKind::PlayStarted, self.status.move_s);
                }
                reference.phase = 1.0;
                ok
            }
            Stage::Skill | Stage::Done => {
                let x = self.state.phase();
                self.schedule(x, dt);
                if self.skill.dmp.step(&mut self.state, dt, self.nu).is_ok() {
                    let opened = give_gripper_events(
                        &self.skill.gripper,
                        &mut self.gripper_done,
                        self.state.phase(),
                        &mut robot.gripper_cmd,
                    );
                    if opened && self.status.release.is_nan() {
                        self.status.release = st.sim_time;
                    }
                    self.target = dmp_state_reference(&self.state, &self.v_prev, dt, self.first);
                    self.skill.posture.at(self.state.phase(), &mut robot.null_q);
                    self.v_prev = self.target.velocity;
                    self.first = false;
                }
                if self.status.stage == Stage::Skill
                    && self.state.phase() <= self.skill.dmp.final_phase()
                {
                    self.set_stage(Stage::Done);
                    self.status.skill_end = st.sim_time;
                    events.push(
                        EventKind::PlayFinished,
                        st.sim_time - self.status.skill_start,
                    );
                }
                self.status.phase = self.state.phase();
                self.status.nu = self.nu;
                reference.phase = self.state.phase();
                reference.nu = self.nu;
                let ok = self.cartesian(robot, st, reference);
                self.lag = reference.tracking_error;
                ok
            }
        }
    }
}
