//! The control computation of one tick, transport-free: [`Controller::tick`] turns a
//! [`PlantState`] into a [`PlantCommand`] (same `seq`) and a [`ReferenceSample`] for the log.
//! Nothing here allocates after [`Controller::new`] (`tests/no_alloc.rs`).
//!
//! Modes ([`Mode`]):
//! - `zero`: zero torque;
//! - `hold`: gravity (and payload) compensation plus joint damping `-hold_kd qdot`;
//! - `joint`: joint impedance `kp (q_d - q) + kd (qdot_d - qdot)` plus compensation, `q_d` a
//!   minimum-jerk move from the posture at entry to `home`;
//! - `cartesian`: the bi-manual impedance law of `pbd_dualarm::control_law` (eq. 28-32) holding
//!   the cooperative pose at entry;
//! - `dmp`: the same law tracking a `pbd_dmp::BimanualDmp` (absolute and relative pose on one
//!   phase) stepped every tick at speed scale `nu` (negative: backwards, footnote 2's reverse
//!   DMP); reference velocity from the DMP's scaled velocities, acceleration by difference;
//! - `teach`: kinesthetic refinement ([`crate::teach`]): the skill of `[teach] skill` under
//!   the per-arm teaching stiffness, its phase driven by the operator's push (eq. 17-18), the
//!   path blended and re-encoded at every change of direction (eq. 19-20);
//! - `script`: the same law tracking the `[[script]]` reference (per-arm TCP targets joined
//!   by minimum-jerk segments, mapped to the absolute/relative pose of eq. 1-4 with exact task
//!   velocity and acceleration), gripper and payload switches at segment starts.
//!
//! Payloads: while a gripper is closed its configured mass is compensated at its centre of
//! mass (`-J_i^T [m g; r x m g]`). The measured wrist wrenches are not fed back (`F_e = 0`,
//! `K_f = 0`): pure impedance. The model carries the plant's joint armature.
//!
//! Watchdog ([`Watchdog`]): a state with a wrong `seq` (not last + 1), a wrong layout version,
//! NaN/inf or out-of-range `q`/`qdot`, or plant silence beyond `timeout_ticks` puts the
//! controller into **safe hold** (gravity compensation at the last healthy posture plus joint
//! damping, no task force) on the same tick; after `recover_ticks` consecutive healthy states
//! it re-enters the commanded mode from the current posture (Cartesian references are
//! re-anchored; a script resumes where it paused).

// index loops over joints and arms read like the equations they implement
#![allow(clippy::needless_range_loop)]

use nalgebra::{Vector3, Vector6};
use pbd_dmp::{BimanualDmp, BimanualSystem, DmpState};
use pbd_dualarm::{
    absolute_relative, control_law, cooperative_jacobians, gravity_torques, ControlGains,
    ControlInput, CoopGeometry, CoopPose, Data, Model, Pose, Reference, Vector12,
};
use pbd_quat::{rotation_error, Quat};

use crate::config::{Config, Mode, Segment};
use crate::logger::{EventKind, ReferenceSample};
use crate::teach::{Teach, WorkerReport};
use crate::wire::{mode, PlantCommand, PlantState, GRIPPER_CLOSED, LAYOUT_VERSION, N_JOINTS};

/// The robot model the controller uses when the configuration names none.
pub const DEFAULT_URDF: &str = include_str!("../../../models/bimanual_lwr4.urdf");

/// Joint names in wire order.
pub const WIRE_JOINTS: [&str; N_JOINTS] = [
    "torso_joint",
    "left_joint_1",
    "left_joint_2",
    "left_joint_3",
    "left_joint_4",
    "left_joint_5",
    "left_joint_6",
    "left_joint_7",
    "right_joint_1",
    "right_joint_2",
    "right_joint_3",
    "right_joint_4",
    "right_joint_5",
    "right_joint_6",
    "right_joint_7",
];

/// Setting up the controller failed.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// The robot model.
    #[error("robot model: {0}")]
    Model(#[from] pbd_dualarm::DualArmError),
    /// The DMP file of mode `dmp`.
    #[error("DMP {path}: {detail}")]
    Dmp {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// The model lacks a joint of the wire contract.
    #[error("robot model has no joint {0:?} (wire joint order)")]
    MissingJoint(&'static str),
    /// Teach mode could not be set up.
    #[error(transparent)]
    Teach(#[from] crate::teach::TeachError),
}

/// Up to 8 events of one tick, without allocation.
#[derive(Debug, Clone, Copy, Default)]
pub struct Events {
    items: [(u64, f64); 8],
    len: usize,
}

impl Events {
    /// Adds an event (dropped beyond 8 per tick).
    pub fn push_kind(&mut self, kind: EventKind, value: f64) {
        self.push(kind, value)
    }
    fn push(&mut self, kind: EventKind, value: f64) {
        if self.len < self.items.len() {
            self.items[self.len] = (kind as u64, value);
            self.len += 1;
        }
    }
    /// Clears.
    pub fn clear(&mut self) {
        self.len = 0;
    }
    /// The events (kind code, value).
    pub fn iter(&self) -> impl Iterator<Item = (EventKind, f64)> + '_ {
        self.items[..self.len]
            .iter()
            .filter_map(|&(k, v)| EventKind::from_code(k).map(|k| (k, v)))
    }
    /// Number of events.
    pub fn len(&self) -> usize {
        self.len
    }
    /// No events.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// What the watchdog found in a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Health {
    /// Consistent.
    Ok,
    /// `seq` is not the previous + 1.
    WrongSequence(u64),
    /// NaN/inf or out of range at this joint (wire index; 100 + i for velocities, 200 for
    /// other fields).
    BadState(usize),
    /// Wrong layout version.
    LayoutVersion(u64),
}

/// Sequence and range checks of incoming states.
#[derive(Debug, Clone)]
pub struct Watchdog {
    expected: Option<u64>,
    q_lo: [f64; N_JOINTS],
    q_hi: [f64; N_JOINTS],
    max_qdot: f64,
    /// Consecutive healthy states.
    pub healthy_run: u64,
}

impl Watchdog {
    fn check(&mut self, st: &PlantState) -> Health {
        let expected = self.expected;
        self.expected = Some(st.seq.wrapping_add(1));
        if st.layout_version != LAYOUT_VERSION {
            return Health::LayoutVersion(st.layout_version);
        }
        for i in 0..N_JOINTS {
            let q = st.q[i];
            if !q.is_finite() || q < self.q_lo[i] || q > self.q_hi[i] {
                return Health::BadState(i);
            }
            let qd = st.qdot[i];
            if !qd.is_finite() || qd.abs() > self.max_qdot {
                return Health::BadState(100 + i);
            }
        }
        if !st.sim_time.is_finite()
            || st
                .wrench_left
                .iter()
                .chain(&st.wrench_right)
                .chain(&st.tau_measured)
                .any(|x| !x.is_finite())
        {
            return Health::BadState(200);
        }
        if let Some(e) = expected {
            if st.seq != e {
                return Health::WrongSequence(st.seq);
            }
        }
        Health::Ok
    }
}

#[derive(Debug, Clone, Copy)]
struct ArmTarget {
    p: Vector3<f64>,
    q: Quat,
}

#[derive(Debug, Clone, Copy)]
struct ResolvedSegment {
    start: f64,
    duration: f64,
    from: [ArmTarget; 2],
    to: [ArmTarget; 2],
    gripper: Option<[u64; 2]>,
    payload_mass: Option<[f64; 2]>,
    left_com: Option<[f64; 3]>,
    k_pos: Option<f64>,
    k_rot: Option<f64>,
    posture_from: [f64; N_JOINTS],
    posture_to: [f64; N_JOINTS],
}

fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let s2 = s * s;
    let s3 = s2 * s;
    (
        10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2,
        30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2,
        60.0 * s - 180.0 * s2 + 120.0 * s3,
    )
}

/// The buffers of a script, built off the real-time thread and swapped in by
/// [`Controller::swap_script`] (no allocation on the loop).
pub struct ScriptBuffers {
    cfg: Vec<Segment>,
    resolved: Vec<ResolvedSegment>,
}

impl ScriptBuffers {
    /// Buffers for `segments`.
    pub fn new(segments: Vec<Segment>) -> Self {
        let n = segments.len();
        ScriptBuffers {
            cfg: segments,
            resolved: Vec::with_capacity(n),
        }
    }
}

/// A gripper command of a skill, given when the DMP phase reaches `phase` (eq. 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperStep {
    pub phase: f64,
    /// Which hands the command applies to (left, right).
    pub hands: [bool; 2],
    /// `GRIPPER_OPEN` or `GRIPPER_CLOSED`.
    pub command: u64,
}

/// The reference of a `[dmp] path`: a skill file (`pbd-learn`, format `pbd-skill`: its `dmp`
/// and its gripper events) or a bare `BimanualDmp` JSON (`pbd-dmp`, no gripper events).
fn reference_dmp(text: &str) -> Result<(BimanualDmp, Vec<GripperStep>), String> {
    let format = serde_json::from_str::<serde_json::Value>(text)
        .map_err(|e| e.to_string())?
        .get("format")
        .and_then(|f| f.as_str().map(str::to_owned));
    if format.as_deref() != Some(pbd_learn::skill::SKILL_FORMAT) {
        return Ok((
            BimanualDmp::from_json(text).map_err(|e| e.to_string())?,
            Vec::new(),
        ));
    }
    let skill = pbd_learn::Skill::from_json(text).map_err(|e| e.to_string())?;
    let mut steps = skill
        .gripper
        .iter()
        .map(|g| {
            let hands = match g.arm.as_str() {
                "left" => [true, false],
                "right" => [false, true],
                "both" => [true, true],
                other => return Err(format!("gripper event: unknown arm {other:?}")),
            };
            let command = match g.action.as_str() {
                "open" => crate::wire::GRIPPER_OPEN,
                "close" => crate::wire::GRIPPER_CLOSED,
                other => return Err(format!("gripper event: unknown action {other:?}")),
            };
            if !g.x.is_finite() {
                return Err("gripper event: phase is not finite".into());
            }
            Ok(GripperStep {
                phase: g.x,
                hands,
                command,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    // the phase decreases along the movement: events in the order they are reached
    steps.sort_by(|a, b| b.phase.total_cmp(&a.phase));
    Ok((skill.dmp, steps))
}

/// The controller: model, workspace, mode, watchdog.
pub struct Controller {
    model: Model,
    data: Data,
    gains: ControlGains,
    hold_kd: f64,
    joint_kp: f64,
    joint_kd: f64,
    joint_move_time: f64,
    home: [f64; N_JOINTS],
    dt: f64,
    /// wire index -> model dof index
    perm: [usize; N_JOINTS],
    effort: [f64; N_JOINTS],
    mode: Mode,
    safe_hold: bool,
    recover_ticks: u64,
    /// Ticks since the current mode was (re-)entered.
    mode_ticks: u64,
    mode_entry_q: [f64; N_JOINTS],
    reference: Reference,
    null_q: [f64; N_JOINTS],
    k_posture: f64,
    segments_cfg: Vec<Segment>,
    segments: Vec<ResolvedSegment>,
    script_time: f64,
    script_segment: usize,
    script_started: bool,
    gripper_cmd: [u64; 2],
    gripper_init: Option<[u64; 2]>,
    payload_mass: [f64; 2],
    payload_com: [Vector3<f64>; 2],
    last_good_q: [f64; N_JOINTS],
    have_good_q: bool,
    watchdog: Watchdog,
    // scratch (model order)
    q: Vec<f64>,
    qd: Vec<f64>,
    qd0: Vec<f64>,
    tau: [f64; N_JOINTS],
    zero12: Vector12,
    /// Torques were saturated on the last tick (joint count).
    pub saturated: usize,
    started: bool,
    dmp: Option<(BimanualDmp, DmpState<BimanualSystem>)>,
    dmp_nu: f64,
    /// The skill's gripper events and how many of them were given (forward playback).
    dmp_gripper: Vec<GripperStep>,
    dmp_gripper_done: usize,
    v_prev: Vector12,
    teach: Option<Teach>,
    teach_gains: ControlGains,
}

impl Controller {
    /// Builds the model (from `cfg.urdf` or [`DEFAULT_URDF`]) and every buffer.
    pub fn new(cfg: &Config) -> Result<Controller, ControllerError> {
        let urdf_text;
        let text = if cfg.urdf.is_empty() {
            DEFAULT_URDF
        } else {
            urdf_text = std::fs::read_to_string(&cfg.urdf)
                .map_err(|e| pbd_dualarm::DualArmError::Parse(format!("{}: {e}", cfg.urdf)))?;
            &urdf_text
        };
        let model = Model::from_urdf_str(text, "left_tcp", "right_tcp")?
            .with_armature(cfg.gains.armature)?;
        let mut perm = [0usize; N_JOINTS];
        let mut effort = [0.0; N_JOINTS];
        let mut q_lo = [f64::NEG_INFINITY; N_JOINTS];
        let mut q_hi = [f64::INFINITY; N_JOINTS];
        for (i, name) in WIRE_JOINTS.iter().enumerate() {
            let j = model
                .joint_index(name)
                .ok_or(ControllerError::MissingJoint(name))?;
            perm[i] = j;
            let jt = &model.joints[j];
            effort[i] = jt.effort;
            if jt.limited {
                q_lo[i] = jt.lower - cfg.watchdog.joint_limit_margin;
                q_hi[i] = jt.upper + cfg.watchdog.joint_limit_margin;
            }
        }
        if model.nv() != N_JOINTS {
            return Err(ControllerError::Model(
                pbd_dualarm::DualArmError::InvalidArgument {
                    what: "model",
                    reason: format!("has {} dofs, the wire carries {N_JOINTS}", model.nv()),
                },
            ));
        }
        let mut gains =
            ControlGains::diagonal(&model, cfg.gains.k_pos, cfg.gains.k_rot, cfg.gains.k_null);
        gains.damping = pbd_dualarm::Damping::Ratio(cfg.gains.damping_ratio);
        gains.k_f = pbd_dualarm::Matrix12::zeros();
        let data = Data::new(&model);
        let mut home = [0.0; N_JOINTS];
        home.copy_from_slice(&cfg.gains.home);
        let p = &cfg.payload;
        let dmp = if cfg.dmp.path.is_empty() {
            None
        } else {
            let err = |detail: String| ControllerError::Dmp {
                path: cfg.dmp.path.clone(),
                detail,
            };
            let text = std::fs::read_to_string(&cfg.dmp.path).map_err(|e| err(e.to_string()))?;
            let (d, steps) = reference_dmp(&text).map_err(err)?;
            let st = d.start_state();
            Some((d, st, steps))
        };
        let (dmp, dmp_gripper) = match dmp {
            Some((d, st, steps)) => (Some((d, st)), steps),
            None => (None, Vec::new()),
        };
        let teach = if cfg.teach.skill.is_empty() {
            None
        } else {
            Some(Teach::new(&cfg.teach, &model, !cfg.looping.paced)?)
        };
        let mut teach_gains =
            ControlGains::per_arm(&model, cfg.teach.k_pos, cfg.teach.k_rot, cfg.gains.k_null);
        teach_gains.damping = pbd_dualarm::Damping::Ratio(cfg.gains.damping_ratio);
        teach_gains.k_f = pbd_dualarm::Matrix12::zeros();
        Ok(Controller {
            teach,
            teach_gains,
            dmp,
            dmp_nu: cfg.dmp.nu,
            dmp_gripper,
            dmp_gripper_done: 0,
            v_prev: Vector12::zeros(),
            gains,
            hold_kd: cfg.gains.hold_kd,
            joint_kp: cfg.gains.joint_kp,
            joint_kd: cfg.gains.joint_kd,
            joint_move_time: cfg.gains.joint_move_time.max(1e-3),
            home,
            dt: cfg.looping.period_us as f64 * 1e-6,
            perm,
            effort,
            mode: cfg.mode,
            safe_hold: false,
            recover_ticks: cfg.watchdog.recover_ticks,
            mode_ticks: 0,
            mode_entry_q: [0.0; N_JOINTS],
            reference: Reference::at_rest(CoopPose::default()),
            null_q: [0.0; N_JOINTS],
            k_posture: cfg.gains.k_posture,
            segments: Vec::with_capacity(cfg.script.len()),
            segments_cfg: cfg.script.clone(),
            script_time: 0.0,
            script_segment: usize::MAX,
            script_started: false,
            gripper_cmd: [0; 2],
            gripper_init: cfg.gripper,
            payload_mass: [p.left_mass, p.right_mass],
            payload_com: [Vector3::from(p.left_com), Vector3::from(p.right_com)],
            last_good_q: [0.0; N_JOINTS],
            have_good_q: false,
            watchdog: Watchdog {
                expected: None,
                q_lo,
                q_hi,
                max_qdot: cfg.watchdog.max_abs_qdot,
                healthy_run: 0,
            },
            q: vec![0.0; N_JOINTS],
            qd: vec![0.0; N_JOINTS],
            qd0: vec![0.0; N_JOINTS],
            tau: [0.0; N_JOINTS],
            zero12: Vector12::zeros(),
            saturated: 0,
            started: false,
            data,
            model,
        })
    }

    /// The commanded mode (what runs when not in safe hold).
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// In safe hold.
    pub fn in_safe_hold(&self) -> bool {
        self.safe_hold
    }

    /// Script progress: (time, segment index, done).
    pub fn script_progress(&self) -> (f64, usize, bool) {
        let total: f64 = self.segments_cfg.iter().map(|s| s.duration).sum();
        (
            self.script_time,
            self.script_segment,
            self.script_started && self.script_time >= total,
        )
    }

    /// Switches the commanded mode (re-entered from the current posture on the next tick).
    pub fn set_mode(&mut self, m: Mode, events: &mut Events) -> bool {
        if (m == Mode::Script && self.segments_cfg.is_empty())
            || (m == Mode::Dmp && self.dmp.is_none())
            || (m == Mode::Teach && self.teach.is_none())
        {
            return false;
        }
        self.mode = m;
        self.mode_ticks = 0;
        if m == Mode::Script {
            self.script_started = false;
        }
        events.push(EventKind::ModeChanged, m.code() as f64);
        true
    }

    /// Replaces the script by `bufs` (the old buffers are left in `bufs`, to be freed by the
    /// caller off the loop). A running script restarts from the current pose.
    pub fn swap_script(&mut self, bufs: &mut ScriptBuffers) {
        core::mem::swap(&mut self.segments_cfg, &mut bufs.cfg);
        core::mem::swap(&mut self.segments, &mut bufs.resolved);
        self.segments.clear();
        self.script_started = false;
        if self.mode == Mode::Script {
            self.mode_ticks = 0;
        }
    }

    /// Sets the gripper commands.
    pub fn set_gripper(&mut self, g: [u64; 2]) {
        self.gripper_cmd = g;
    }

    /// The plant has been silent for `ticks` periods beyond the watchdog limit: safe hold.
    pub fn plant_silent(&mut self, ticks: u64, events: &mut Events) {
        events.push(EventKind::PlantTimeout, ticks as f64);
        self.enter_safe_hold(events);
        self.watchdog.expected = None; // a returning plant may restart its sequence
    }

    fn enter_safe_hold(&mut self, events: &mut Events) {
        self.watchdog.healthy_run = 0;
        if !self.safe_hold {
            self.safe_hold = true;
            events.push(EventKind::SafeHold, 0.0);
        }
    }

    /// One tick: checks `st`, computes `cmd` (with `cmd.seq = st.seq`) and fills `reference`.
    pub fn tick(
        &mut self,
        st: &PlantState,
        cmd: &mut PlantCommand,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) {
        if !self.started {
            self.started = true;
            self.gripper_cmd = self.gripper_init.unwrap_or(st.gripper_state);
        }
        let health = self.watchdog.check(st);
        match health {
            Health::Ok => {
                self.watchdog.healthy_run += 1;
                self.last_good_q = st.q;
                self.have_good_q = true;
                if self.safe_hold && self.watchdog.healthy_run >= self.recover_ticks {
                    self.safe_hold = false;
                    self.mode_ticks = 0;
                    events.push(EventKind::Recovered, st.seq as f64);
                }
            }
            Health::WrongSequence(s) => {
                events.push(EventKind::WrongSequence, s as f64);
                self.enter_safe_hold(events);
            }
            Health::BadState(i) => {
                events.push(EventKind::BadState, i as f64);
                self.enter_safe_hold(events);
            }
            Health::LayoutVersion(v) => {
                events.push(EventKind::BadState, 300.0 + v as f64);
                self.enter_safe_hold(events);
            }
        }
        cmd.seq = st.seq;
        cmd.layout_version = LAYOUT_VERSION;
        reference.seq = st.seq;
        reference.sim_time = if st.sim_time.is_finite() {
            st.sim_time
        } else {
            0.0
        };
        reference.tracking_error = 0.0;
        reference.phase = 0.0;
        reference.nu = 0.0;
        let ok = if self.safe_hold || !self.have_good_q {
            self.safe_hold_torques(st);
            cmd.mode = mode::HOLD;
            reference.mode = 100;
            true
        } else {
            reference.mode = self.mode.code();
            cmd.mode = match self.mode {
                Mode::Zero => mode::ZERO_TORQUE,
                Mode::Hold => mode::HOLD,
                _ => mode::PLAY,
            };
            self.nominal_torques(st, reference, events)
        };
        if !ok {
            // the control law rejected its input (cannot happen with a checked state):
            // fall back to the safe hold torques for this tick
            events.push(EventKind::BadState, 400.0);
            self.safe_hold_torques(st);
            cmd.mode = mode::HOLD;
        }
        // saturate to the effort limits and report
        let mut sat = 0;
        for i in 0..N_JOINTS {
            let lim = self.effort[i];
            let t = self.tau[i];
            cmd.tau[i] = if t.abs() > lim {
                sat += 1;
                t.signum() * lim
            } else if t.is_finite() {
                t
            } else {
                0.0
            };
        }
        if sat > 0 && self.saturated == 0 {
            events.push(EventKind::TorqueSaturated, sat as f64);
        }
        self.saturated = sat;
        cmd.gripper_cmd = self.gripper_cmd;
        let [pl, pr] = self.data.coop.arm_pose;
        reference.tcp_left = pl.p.into();
        reference.tcp_right = pr.p.into();
        self.mode_ticks += 1;
    }

    fn load_state(&mut self, q: &[f64; N_JOINTS], qd: &[f64; N_JOINTS]) {
        for i in 0..N_JOINTS {
            self.q[self.perm[i]] = q[i];
            self.qd[self.perm[i]] = qd[i];
        }
    }

    /// Gravity + payload torques at `self.q` into `self.tau` (wire order); also runs FK and
    /// the TCP Jacobians.
    fn compensation(&mut self, gripper: [u64; 2]) {
        // inputs are checked by the watchdog, so these cannot fail
        let _ = cooperative_jacobians(&self.model, &mut self.data, &self.q);
        let _ = gravity_torques(&self.model, &mut self.data, &self.q);
        for i in 0..N_JOINTS {
            self.tau[i] = self.data.gravity[self.perm[i]];
        }
        self.add_payload(gripper);
    }

    fn add_payload(&mut self, gripper: [u64; 2]) {
        for arm in 0..2 {
            let m = self.payload_mass[arm];
            if m <= 0.0 || gripper[arm] != GRIPPER_CLOSED {
                continue;
            }
            let pose = self.data.coop.arm_pose[arm];
            let r = pose.q.rotate(&self.payload_com[arm]);
            let f = Vector3::new(0.0, 0.0, m * 9.81); // what the motors must push up
            let mom = r.cross(&f);
            let j = &self.data.coop.j_tcp;
            for i in 0..N_JOINTS {
                let c = self.perm[i];
                let mut acc = 0.0;
                for k in 0..3 {
                    acc += j[(6 * arm + k, c)] * f[k] + j[(6 * arm + 3 + k, c)] * mom[k];
                }
                self.tau[i] += acc;
            }
        }
    }

    fn safe_hold_torques(&mut self, st: &PlantState) {
        let mut qd = [0.0; N_JOINTS];
        for i in 0..N_JOINTS {
            qd[i] = if st.qdot[i].is_finite() {
                st.qdot[i]
            } else {
                0.0
            };
        }
        if self.have_good_q {
            let q = self.last_good_q;
            self.load_state(&q, &qd);
            self.compensation(st.gripper_state);
        } else {
            self.tau = [0.0; N_JOINTS];
        }
        for i in 0..N_JOINTS {
            self.tau[i] -= self.hold_kd * qd[i];
        }
    }

    fn nominal_torques(
        &mut self,
        st: &PlantState,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) -> bool {
        self.load_state(&st.q, &st.qdot);
        if self.mode_ticks == 0 {
            self.mode_entry_q = st.q;
            self.null_q = st.q;
        }
        match self.mode {
            Mode::Zero => {
                self.tau = [0.0; N_JOINTS];
                let _ = cooperative_jacobians(&self.model, &mut self.data, &self.q);
                true
            }
            Mode::Hold => {
                self.compensation(st.gripper_state);
                for i in 0..N_JOINTS {
                    self.tau[i] -= self.hold_kd * st.qdot[i];
                }
                true
            }
            Mode::Joint => {
                self.compensation(st.gripper_state);
                let t = self.mode_ticks as f64 * self.dt;
                let (s, sd, _) = min_jerk(t / self.joint_move_time);
                for i in 0..N_JOINTS {
                    let d = self.home[i] - self.mode_entry_q[i];
                    let qd_ref = d * sd / self.joint_move_time;
                    self.tau[i] += self.joint_kp * (self.mode_entry_q[i] + d * s - st.q[i])
                        + self.joint_kd * (qd_ref - st.qdot[i]);
                }
                true
            }
            Mode::Dmp => {
                self.dmp_reference(reference);
                self.cartesian(st, reference)
            }
            Mode::Teach => {
                self.teach_reference(reference, events);
                let ok = self.cartesian(st, reference);
                if ok {
                    self.teach_after_law(st, reference, events);
                }
                ok
            }
            Mode::Cartesian | Mode::Script => {
                if self.mode_ticks == 0 {
                    let _ = cooperative_jacobians(&self.model, &mut self.data, &self.q);
                    let [p1, p2] = self.data.coop.arm_pose;
                    if self.mode == Mode::Cartesian {
                        self.reference = Reference::at_rest(absolute_relative(&p1, &p2));
                    } else if !self.script_started {
                        self.start_script(p1, p2);
                    } else {
                        // resumed after a safe hold: the current segment continues from here
                        if let Some(seg) = self.segments.get_mut(self.script_segment) {
                            seg.from = [
                                ArmTarget { p: p1.p, q: p1.q },
                                ArmTarget { p: p2.p, q: p2.q },
                            ];
                            let el = self.script_time - seg.start;
                            seg.start = self.script_time;
                            seg.duration = (seg.duration - el).max(0.05);
                        }
                    }
                }
                if self.mode == Mode::Script {
                    self.script_reference(reference, events);
                }
                self.cartesian(st, reference)
            }
        }
    }

    /// Steps the DMP (allocation-free) and sets the reference: pose from the DMP state,
    /// velocity `|nu| / tau` times the scaled velocities (eq. 6-9), acceleration by finite
    /// difference. A re-entry (after a safe hold) continues from the current phase.
    fn dmp_reference(&mut self, reference: &mut ReferenceSample) {
        let Some((dmp, state)) = self.dmp.as_mut() else {
            return;
        };
        let first = self.mode_ticks == 0;
        if dmp.step(state, self.dt, self.dmp_nu).is_err() {
            return;
        }
        // the skill's gripper commands, each once, when the phase passes it
        while let Some(g) = self.dmp_gripper.get(self.dmp_gripper_done) {
            if state.phase() > g.phase {
                break;
            }
            for (cmd, &hand) in self.gripper_cmd.iter_mut().zip(&g.hands) {
                if hand {
                    *cmd = g.command;
                }
            }
            self.dmp_gripper_done += 1;
        }
        self.reference = dmp_state_reference(state, &self.v_prev, self.dt, first);
        self.v_prev = self.reference.velocity;
        let pose = self.reference.pose;
        reference.phase = state.phase();
        reference.nu = self.dmp_nu;
        let (a1, a2) = pbd_dualarm::arms_from_absolute_relative(&pose);
        reference.ref_left = a1.p.into();
        reference.ref_right = a2.p.into();
    }

    /// Teach mode before the law: a finished re-encoding takes over between ticks, then the
    /// DMP steps at the `nu` inferred last tick.
    fn teach_reference(&mut self, reference: &mut ReferenceSample, events: &mut Events) {
        let Some(teach) = self.teach.as_mut() else {
            return;
        };
        if self.mode_ticks == 0 {
            let _ = cooperative_jacobians(&self.model, &mut self.data, &self.q);
            teach.enter(self.data.coop.arm_pose, self.dt);
        }
        if let Some(ms) = teach.take_update() {
            events.push(EventKind::DmpHandover, ms);
        }
        while let Some(r) = teach.take_report() {
            match r {
                WorkerReport::Saved { ok: true, cycles } => {
                    events.push(EventKind::SkillSaved, cycles as f64)
                }
                WorkerReport::Saved { ok: false, .. } => events.push(EventKind::SaveFailed, 0.0),
                WorkerReport::ReencodeFailed => events.push(EventKind::ReencodeFailed, 0.0),
            }
        }
        self.reference = teach.reference(self.dt);
        let st = teach.status();
        reference.phase = st.phase;
        reference.nu = st.nu;
        reference.cycle = u64::from(st.cycle);
    }

    /// Teach mode after the law: the push, the wrenches, the recording (see [`crate::teach`]).
    fn teach_after_law(
        &mut self,
        st: &PlantState,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) {
        let Some(teach) = self.teach.as_mut() else {
            return;
        };
        let payload = [0, 1].map(|arm| {
            let m = if st.gripper_state[arm] == GRIPPER_CLOSED {
                self.payload_mass[arm]
            } else {
                0.0
            };
            (m, self.payload_com[arm])
        });
        let pose = self.reference.pose;
        if let Some(cycle) = teach.after_law(
            &self.data,
            [&st.wrench_left, &st.wrench_right],
            payload,
            &pose,
            self.dt,
        ) {
            events.push(EventKind::TeachTurn, cycle as f64);
        }
        let w = &self.data.control.wrench;
        for i in 0..12 {
            reference.f_inferred[i] = -w[i];
        }
        let (f, sigma) = teach.measured();
        reference.f_measured = *f;
        reference.sigma = *sigma;
    }

    /// Asks teach mode to write the refined skill to `path` (written off the loop; the result
    /// comes as a `SkillSaved` / `SaveFailed` event). `Err` gives the path back (no teach
    /// mode, or the worker queue is full) to be freed off the loop.
    pub fn save_skill(
        &mut self,
        path: Box<std::path::PathBuf>,
    ) -> Result<(), Box<std::path::PathBuf>> {
        match self.teach.as_mut() {
            Some(t) => t.save(path),
            None => Err(path),
        }
    }

    /// Ends teach mode after the run (off the loop): writes the refined skill to `path` if
    /// given and stops the worker. `None` without teach mode.
    pub fn finish_teach(
        &mut self,
        path: Option<std::path::PathBuf>,
    ) -> Option<Result<u32, String>> {
        self.teach
            .take()
            .map(|t| t.finish(path, std::time::Duration::from_secs(30)))
    }

    /// Teach-mode counters, if teach mode is set up.
    pub fn teach_status(&self) -> Option<crate::teach::TeachStatus> {
        self.teach.as_ref().map(|t| t.status())
    }

    fn start_script(&mut self, p1: Pose, p2: Pose) {
        self.segments.clear();
        let mut cur = [
            ArmTarget { p: p1.p, q: p1.q },
            ArmTarget { p: p2.p, q: p2.q },
        ];
        let mut posture = self.null_q;
        let mut start = 0.0;
        for s in &self.segments_cfg {
            let mut to = cur;
            if let Some(p) = s.left_pos {
                to[0].p = Vector3::from(p);
            }
            if let Some(q) = s.left_quat {
                to[0].q = Quat::normalize(q[0], q[1], q[2], q[3])
                    .unwrap_or(cur[0].q)
                    .aligned_with(&cur[0].q);
            }
            if let Some(p) = s.right_pos {
                to[1].p = Vector3::from(p);
            }
            if let Some(q) = s.right_quat {
                to[1].q = Quat::normalize(q[0], q[1], q[2], q[3])
                    .unwrap_or(cur[1].q)
                    .aligned_with(&cur[1].q);
            }
            let mut posture_to = posture;
            if let Some(p) = &s.posture {
                if p.len() == N_JOINTS {
                    posture_to.copy_from_slice(p);
                }
            }
            self.segments.push(ResolvedSegment {
                posture_from: posture,
                posture_to,
                start,
                duration: s.duration,
                from: cur,
                to,
                gripper: s.gripper,
                payload_mass: s.payload_mass,
                left_com: s.left_com,
                k_pos: s.k_pos,
                k_rot: s.k_rot,
            });
            start += s.duration;
            cur = to;
            posture = posture_to;
        }
        self.script_time = 0.0;
        self.script_segment = usize::MAX;
        self.script_started = true;
    }

    fn script_reference(&mut self, reference: &mut ReferenceSample, events: &mut Events) {
        let n = self.segments.len();
        if n == 0 {
            return;
        }
        let t = self.script_time;
        let mut i = 0;
        while i + 1 < n && t >= self.segments[i].start + self.segments[i].duration {
            i += 1;
        }
        if i != self.script_segment {
            self.script_segment = i;
            let seg = self.segments[i];
            events.push(EventKind::Segment, i as f64);
            if let Some(g) = seg.gripper {
                self.gripper_cmd = g;
            }
            if let Some(m) = seg.payload_mass {
                self.payload_mass = m;
            }
            if let Some(c) = seg.left_com {
                self.payload_com[0] = Vector3::from(c);
            }
            if let Some(k) = seg.k_pos {
                self.set_k(0, k);
            }
            if let Some(k) = seg.k_rot {
                self.set_k(1, k);
            }
        }
        let seg = self.segments[i];
        let (s, sd, sdd) = min_jerk((t - seg.start) / seg.duration);
        let inv = 1.0 / seg.duration;
        let mut poses = [Pose::new(Vector3::zeros(), Quat::IDENTITY); 2];
        let mut tw = Vector12::zeros();
        let mut acc = Vector12::zeros();
        for arm in 0..2 {
            let (a, b) = (seg.from[arm], seg.to[arm]);
            let dp = b.p - a.p;
            let rv = rotation_error(&b.q, &a.q);
            poses[arm] = Pose::new(a.p + dp * s, Quat::from_rotation_vector(&(rv * s)) * a.q);
            tw.fixed_rows_mut::<3>(6 * arm)
                .copy_from(&(dp * (sd * inv)));
            tw.fixed_rows_mut::<3>(6 * arm + 3)
                .copy_from(&(rv * (sd * inv)));
            acc.fixed_rows_mut::<3>(6 * arm)
                .copy_from(&(dp * (sdd * inv * inv)));
            acc.fixed_rows_mut::<3>(6 * arm + 3)
                .copy_from(&(rv * (sdd * inv * inv)));
        }
        for j in 0..N_JOINTS {
            self.null_q[j] = seg.posture_from[j] + (seg.posture_to[j] - seg.posture_from[j]) * s;
        }
        let g = CoopGeometry::new(&poses[0], &poses[1]);
        self.reference = Reference {
            pose: g.pose,
            velocity: g.velocity_map() * tw,
            acceleration: g.task_acceleration(&tw, &acc),
        };
        reference.ref_left = poses[0].p.into();
        reference.ref_right = poses[1].p.into();
        reference.phase = t;
        reference.nu = 1.0;
        self.script_time += self.dt;
    }

    /// Sets the translational (`block` 0) or rotational (1) stiffness of both tasks (the
    /// damping follows from its ratio).
    fn set_k(&mut self, block: usize, k: f64) {
        for i in 0..12 {
            if (i / 3) % 2 == block {
                self.gains.k[(i, i)] = k;
            }
        }
    }

    fn cartesian(&mut self, st: &PlantState, reference: &mut ReferenceSample) -> bool {
        // null-space: pull towards the posture (at mode entry, or the script's)
        for i in 0..N_JOINTS {
            self.qd0[self.perm[i]] = self.k_posture * (self.null_q[i] - st.q[i]);
        }
        let input = ControlInput {
            q: &self.q,
            qd: &self.qd,
            reference: &self.reference,
            f_desired: &self.zero12,
            f_measured: &self.zero12,
            qd0: &self.qd0,
        };
        let gains = active_gains(self.mode, &self.gains, &self.teach_gains);
        if control_law(&self.model, &mut self.data, gains, &input).is_err() {
            return false;
        }
        for i in 0..N_JOINTS {
            self.tau[i] = self.data.control.tau_raw[self.perm[i]];
        }
        self.add_payload(st.gripper_state);
        if matches!(self.mode, Mode::Cartesian | Mode::Dmp | Mode::Teach) {
            let (a, b) = pbd_dualarm::arms_from_absolute_relative(&self.reference.pose);
            reference.ref_left = a.p.into();
            reference.ref_right = b.p.into();
        }
        let [pl, pr] = self.data.coop.arm_pose;
        let el = (Vector3::from(reference.ref_left) - pl.p).norm();
        let er = (Vector3::from(reference.ref_right) - pr.p).norm();
        reference.tracking_error = el.max(er);
        let pose = &self.reference.pose;
        reference.absolute_position = pose.p_a.into();
        reference.absolute_orientation = pose.q_a.to_array();
        reference.relative_position = pose.p_r.into();
        reference.relative_orientation = pose.q_r.to_array();
        let gains = active_gains(self.mode, &self.gains, &self.teach_gains);
        for i in 0..12 {
            reference.stiffness[i] = gains.k[(i, i)];
        }
        let w: Vector6<f64> = gains.w_a;
        reference.w_a = w.into();
        true
    }
}

/// The reference of a DMP state: pose, velocity `|nu| / tau` times the scaled velocities
/// (eq. 6-9), acceleration by difference from `v_prev` (zero on the `first` step).
pub(crate) fn dmp_state_reference(
    state: &DmpState<BimanualSystem>,
    v_prev: &Vector12,
    dt: f64,
    first: bool,
) -> Reference {
    let ((pa, oa), (pr, or)) = state.system();
    let k = state.speed_over_tau();
    let pose = CoopPose {
        p_a: Vector3::new(pa.y[0], pa.y[1], pa.y[2]),
        q_a: oa.q,
        p_r: Vector3::new(pr.y[0], pr.y[1], pr.y[2]),
        q_r: or.q,
    };
    let mut v = Vector12::zeros();
    for i in 0..3 {
        v[i] = k * pa.z[i];
        v[3 + i] = k * oa.eta[i];
        v[6 + i] = k * pr.z[i];
        v[9 + i] = k * or.eta[i];
    }
    let acceleration = if first {
        Vector12::zeros()
    } else {
        (v - v_prev) / dt
    };
    Reference {
        pose,
        velocity: v,
        acceleration,
    }
}

/// The Cartesian gains of `mode`: the per-arm teaching stiffness in teach mode.
fn active_gains<'a>(
    mode: Mode,
    gains: &'a ControlGains,
    teach: &'a ControlGains,
) -> &'a ControlGains {
    if mode == Mode::Teach {
        teach
    } else {
        gains
    }
}
