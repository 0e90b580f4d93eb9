//! The control computation of one tick, transport-free: [`Controller::tick`] turns a
//! [`PlantState`] into a [`PlantCommand`] (same `seq`) and a [`ReferenceSample`] for the log.
//! Nothing here allocates after [`Controller::new`] (`tests/no_alloc.rs`).
//!
//! Each mode is a small [`Player`] that owns its state (`simple.rs`: zero, hold, joint,
//! cartesian; `script.rs`; `dmp.rs`; `teach.rs`; `play.rs`); they share the [`Robot`] (model, workspace,
//! state, torques, grippers, payloads, the impedance law). The tick checks the state, then runs
//! the safe hold or the active player, and saturates; switching players is an event.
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
//! - `play`: autonomous execution of the skill of `[play] skill` (section IV): a joint-space
//!   move to its initial configuration, then the skill at its learned `nu(x)` times the
//!   operator's `nu_scale`, with the stiffness adapted by eq. 33-34, the `W_a` schedule and
//!   optional force feedback (`play.rs`);
//! - `script`: the same law tracking the `[[script]]` reference (per-arm TCP targets joined
//!   by minimum-jerk segments, mapped to the absolute/relative pose of eq. 1-4 with exact task
//!   velocity and acceleration), gripper and payload switches at segment starts.
//!
//! Payloads: while a gripper is closed its configured mass is compensated at its centre of
//! mass (`-J_i^T [m g; r x m g]`). The measured wrist wrenches are fed back only in play mode
//! on the axes given a force gain (`[play] force_gain`); everywhere else `F_e = 0`, `K_f = 0`:
//! pure impedance. The model carries the plant's joint armature.
//!
//! Watchdog ([`Watchdog`]): a state with a wrong `seq` (not last + 1), a wrong layout version,
//! NaN/inf or out-of-range `q`/`qdot`, or plant silence beyond `timeout_ticks` puts the
//! controller into **safe hold** (gravity compensation at the last healthy posture plus joint
//! damping, no task force) on the same tick; after `recover_ticks` consecutive healthy states
//! it re-enters the commanded mode from the current posture (Cartesian references are
//! re-anchored; a script resumes where it paused).
//!
//! Command faults: a torque the active mode computed that is not finite, or a control law
//! that rejected its input, is never sent (nor turned into zero): event `CommandFault`
//! (value: the first such joint, 400 for a rejection), safe hold on the same tick, and the
//! hold is latched: it is not left by itself, only after a mode is set again (`ctl mode`), so a
//! mode that faults on every tick stays in safe hold instead of cycling. Safe hold itself
//! falls back to gravity compensation without the payloads, then to damping alone, if its
//! torques are not finite.

// index loops over joints and arms read like the equations they implement
#![allow(clippy::needless_range_loop)]

use nalgebra::Vector3;
use pbd_dualarm::{ControlGains, Model};

use crate::config::{Config, Mode};
use crate::logger::{EventKind, ReferenceSample};
use crate::wire::{mode, PlantCommand, PlantState, GRIPPER_OPEN, LAYOUT_VERSION, MAX_JOINTS};

mod dmp;
mod play;
mod robot;
mod script;
mod simple;
mod teach;

pub use dmp::{dmp_state_reference, reference_dmp, GripperStep, PosturePath};
pub use play::{PlaySkill, PlayStatus, Stage as PlayStage};
pub use robot::{DampingSchedule, Robot};
pub use script::ScriptBuffers;

/// One behaviour of the controller (ros2_control's controller): `enter` when it becomes
/// active (a mode switch, the start, or the return from a safe hold: the player decides
/// whether to restart or continue), `tick` on the real-time path (writes `robot.tau`, wire
/// order, and its part of the log record; `false` when the control law rejected its input).
/// Neither may allocate.
pub trait Player {
    fn enter(&mut self, _robot: &mut Robot, _st: &PlantState) {}
    fn tick(
        &mut self,
        robot: &mut Robot,
        st: &PlantState,
        reference: &mut ReferenceSample,
        events: &mut Events,
    ) -> bool;
}

/// The robot model the controller uses when the configuration names none.
pub use pbd_learn::embedded::DEFAULT_URDF;

/// Joint names in wire order of the embedded robot.
pub use crate::wire::LWR_JOINT_NAMES as WIRE_JOINTS;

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
    /// A joint vector of the configuration does not have one entry per joint of the robot.
    #[error("{what}: {len} joint positions given, the robot has {n} joints")]
    JointCount {
        /// The setting.
        what: String,
        /// Its length.
        len: usize,
        /// The robot's joint count.
        n: usize,
    },
    /// Teach mode could not be set up.
    #[error(transparent)]
    Teach(#[from] crate::teach::TeachError),
    /// The skill of play mode.
    #[error("play skill {path}: {detail}")]
    Play {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
}

/// Up to 8 events of one tick, without allocation.
#[derive(Debug, Clone, Copy, Default)]
pub struct Events {
    items: [(u64, f64); 8],
    len: usize,
}

impl Events {
    /// Adds an event (dropped beyond 8 per tick).
    pub fn push(&mut self, kind: EventKind, value: f64) {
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
    /// A NaN, infinite or out-of-range field.
    BadState(BadField),
    /// Wrong layout version.
    LayoutVersion(u64),
    /// The plant's robot is not the controller's: its joint count (the value) or its joint
    /// names differ.
    WrongRobot(u64),
}

/// Which field of a plant state the watchdog refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BadField {
    /// Joint position (wire index): not finite or beyond the URDF limits plus the margin.
    Position(usize),
    /// Joint velocity (wire index): not finite or beyond `max_abs_qdot`.
    Velocity(usize),
    /// Simulation time, wrist wrenches or measured torques not finite.
    Other,
}

impl BadField {
    /// The `BadState` event's value: `i` for position `i`, `100 + i` for velocity `i`, 200 for
    /// the other fields ([`bad_layout_code`] for a wrong layout version).
    pub fn code(self) -> f64 {
        match self {
            BadField::Position(i) => i as f64,
            BadField::Velocity(i) => (100 + i) as f64,
            BadField::Other => 200.0,
        }
    }
}

/// The `BadState` event's value for a state of layout version `v`: `300 + v`.
pub fn bad_layout_code(v: u64) -> f64 {
    300.0 + v as f64
}

/// The `BadState` event's value for a state of another robot with `n` joints: `500 + n`.
pub fn wrong_robot_code(n: u64) -> f64 {
    500.0 + n.min(1000) as f64
}

/// Sequence and range checks of incoming states.
#[derive(Debug, Clone)]
pub struct Watchdog {
    expected: Option<u64>,
    /// The robot's joint count and [`crate::wire::joint_names_hash`].
    n: usize,
    names_hash: u64,
    q_lo: [f64; MAX_JOINTS],
    q_hi: [f64; MAX_JOINTS],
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
        if st.n_joints != self.n as u64 || st.joint_names_hash != self.names_hash {
            return Health::WrongRobot(st.n_joints);
        }
        for i in 0..self.n {
            let q = st.q[i];
            if !q.is_finite() || q < self.q_lo[i] || q > self.q_hi[i] {
                return Health::BadState(BadField::Position(i));
            }
            let qd = st.qdot[i];
            if !qd.is_finite() || qd.abs() > self.max_qdot {
                return Health::BadState(BadField::Velocity(i));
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
            return Health::BadState(BadField::Other);
        }
        if let Some(e) = expected {
            if st.seq != e {
                return Health::WrongSequence(st.seq);
            }
        }
        Health::Ok
    }
}

/// The players, one per mode; `dmp`, `teach` and `play` exist when configured.
struct Players {
    zero: simple::Zero,
    hold: simple::Hold,
    joint: simple::Joint,
    cartesian: simple::Cartesian,
    script: script::Script,
    dmp: Option<dmp::Dmp>,
    teach: Option<teach::TeachPlayer>,
    play: Option<play::Play>,
}

/// The controller: the robot, the players, the watchdog and safe hold.
pub struct Controller {
    robot: Robot,
    players: Players,
    mode: Mode,
    /// The mode entered at the tick the script ends (`Config::after_script`).
    after_script: Option<Mode>,
    safe_hold: bool,
    /// A command fault latched the safe hold (cleared by [`Controller::set_mode`]).
    command_fault: bool,
    recover_ticks: u64,
    /// Ticks since the current mode was (re-)entered.
    mode_ticks: u64,
    gripper_init: Option<[u64; 2]>,
    last_good_q: [f64; MAX_JOINTS],
    have_good_q: bool,
    watchdog: Watchdog,
    /// Torques were saturated on the last tick (joint count).
    pub saturated: usize,
    started: bool,
    /// What setting up noticed but accepted (e.g. a play skill without refinement data), for
    /// the caller to report.
    pub warnings: Vec<String>,
    /// The robot's joints in wire order.
    wire_names: Vec<String>,
}

impl Controller {
    /// Builds the model (from `cfg.urdf` or [`DEFAULT_URDF`]), every player and buffer.
    pub fn new(cfg: &Config) -> Result<Controller, ControllerError> {
        let text = cfg
            .robot_description()
            .map_err(pbd_dualarm::DualArmError::Parse)?;
        let [tool_left, tool_right] = cfg.tool_frames();
        let model = Model::from_urdf_str(&text, tool_left, tool_right)?
            .with_armature(cfg.gains.armature)?;
        let n = model.nv();
        if n > MAX_JOINTS {
            return Err(ControllerError::Model(
                pbd_dualarm::DualArmError::InvalidArgument {
                    what: "model",
                    reason: format!("has {n} joints, the wire carries at most {MAX_JOINTS}"),
                },
            ));
        }
        // wire order: the joints as the URDF lists them
        let wire_names = model.joint_names_in_urdf_order();
        let mut perm = [0usize; MAX_JOINTS];
        let mut effort = [0.0; MAX_JOINTS];
        let mut q_lo = [f64::NEG_INFINITY; MAX_JOINTS];
        let mut q_hi = [f64::INFINITY; MAX_JOINTS];
        for (i, &j) in model.urdf_order.iter().enumerate() {
            perm[i] = j;
            let jt = &model.joints[j];
            effort[i] = jt.effort;
            if jt.limited {
                q_lo[i] = jt.lower - cfg.watchdog.joint_limit_margin;
                q_hi[i] = jt.upper + cfg.watchdog.joint_limit_margin;
            }
        }
        let lengths = |what: String, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(ControllerError::JointCount { what, len, n })
            }
        };
        let home: Vec<f64> = if !cfg.gains.home.is_empty() {
            lengths("gains.home".into(), cfg.gains.home.len())?;
            cfg.gains.home.clone()
        } else if wire_names == crate::wire::LWR_JOINT_NAMES {
            crate::config::DEFAULT_HOME.to_vec()
        } else {
            return Err(ControllerError::JointCount {
                what: "gains.home (no default for this robot)".into(),
                len: 0,
                n,
            });
        };
        for (i, s) in cfg.script.iter().enumerate() {
            if let Some(p) = &s.posture {
                lengths(format!("script[{i}].posture"), p.len())?;
            }
        }
        let damping = pbd_dualarm::Damping::Ratio(cfg.gains.damping_ratio);
        let schedule =
            robot::DampingSchedule::new(cfg.gains.damping_ratio, cfg.gains.damping_every_ticks);
        let mut gains =
            ControlGains::diagonal(&model, cfg.gains.k_pos, cfg.gains.k_rot, cfg.gains.k_null);
        gains.damping = damping;
        gains.k_f = pbd_dualarm::Matrix12::zeros();
        let dmp = if cfg.dmp.path.is_empty() {
            None
        } else {
            let err = |detail: String| ControllerError::Dmp {
                path: cfg.dmp.path.clone(),
                detail,
            };
            let text = crate::config::read_input(std::path::Path::new(&cfg.dmp.path))
                .map_err(|e| err(e.to_string()))?;
            let (d, steps, posture) = reference_dmp(&text, &wire_names).map_err(err)?;
            Some(dmp::Dmp::new(d, steps, posture, cfg.dmp.nu))
        };
        let teach = if cfg.teach.skill.is_empty() {
            None
        } else {
            let mut teach_gains =
                ControlGains::per_arm(&model, cfg.teach.k_pos, cfg.teach.k_rot, cfg.gains.k_null);
            teach_gains.damping = damping;
            teach_gains.k_f = pbd_dualarm::Matrix12::zeros();
            let t = crate::teach::Teach::new(&cfg.teach, &model, !cfg.looping.paced)?;
            Some(teach::TeachPlayer::new(t, teach_gains, schedule))
        };
        let urdf_name = if cfg.urdf.is_empty() {
            "embedded"
        } else {
            &cfg.urdf
        };
        let mut warnings: Vec<String> = model
            .warnings
            .iter()
            .map(|w| format!("robot description {urdf_name}: {w}"))
            .collect();
        let play = if cfg.play.skill.is_empty() {
            None
        } else {
            let err = |detail: String| ControllerError::Play {
                path: cfg.play.skill.clone(),
                detail,
            };
            let text = crate::config::read_input(std::path::Path::new(&cfg.play.skill))
                .map_err(|e| err(e.to_string()))?;
            let (skill, w) = play::PlaySkill::from_json(&text, &wire_names).map_err(err)?;
            warnings.extend(
                w.into_iter()
                    .map(|w| format!("play skill {}: {w}", cfg.play.skill)),
            );
            Some(play::Play::new(
                skill,
                &cfg.play,
                &model,
                cfg.gains.joint_kp,
                cfg.gains.joint_kd,
                cfg.gains.k_null,
                schedule,
            ))
        };
        let sensors = [0, 1].map(|arm| model.frame_index(&cfg.payload.sensor_frames[arm]));
        let sensors = match sensors {
            [Ok(l), Ok(r)] => [l, r],
            [Err(e), _] | [_, Err(e)] => return Err(ControllerError::Model(e)),
        };
        let mut home_q = [0.0; MAX_JOINTS];
        home_q[..n].copy_from_slice(&home);
        let p = &cfg.payload;
        let robot = Robot::new(
            model,
            gains,
            schedule,
            cfg.looping.period_us as f64 * 1e-6,
            perm,
            effort,
            cfg.gains.hold_kd,
            cfg.gains.k_posture,
            [p.left_mass, p.right_mass],
            [Vector3::from(p.left_com), Vector3::from(p.right_com)],
            sensors,
            cfg.gains.velocity_guard,
            (cfg.gains.k_limit, cfg.gains.limit_margin),
            cfg.gains.limit_brake_s,
        );
        Ok(Controller {
            robot,
            players: Players {
                zero: simple::Zero,
                hold: simple::Hold,
                joint: simple::Joint::new(
                    cfg.gains.joint_kp,
                    cfg.gains.joint_kd,
                    cfg.gains.joint_move_time,
                    home_q,
                ),
                cartesian: simple::Cartesian::default(),
                script: script::Script::new(cfg.script.clone()),
                dmp,
                teach,
                play,
            },
            mode: cfg.mode,
            after_script: cfg.after_script,
            safe_hold: false,
            command_fault: false,
            recover_ticks: cfg.watchdog.recover_ticks,
            mode_ticks: 0,
            gripper_init: cfg.gripper,
            last_good_q: [0.0; MAX_JOINTS],
            have_good_q: false,
            watchdog: Watchdog {
                expected: None,
                n,
                names_hash: crate::wire::joint_names_hash(&wire_names),
                q_lo,
                q_hi,
                max_qdot: cfg.watchdog.max_abs_qdot,
                healthy_run: 0,
            },
            saturated: 0,
            started: false,
            warnings,
            wire_names,
        })
    }

    /// The robot's joints in wire order (the URDF's movable joints as it lists them).
    pub fn wire_joint_names(&self) -> &[String] {
        &self.wire_names
    }

    /// Whether `st` comes from a plant of this robot (its joint count and names).
    pub fn same_robot(&self, st: &PlantState) -> bool {
        st.n_joints == self.watchdog.n as u64 && st.joint_names_hash == self.watchdog.names_hash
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
        self.players.script.progress()
    }

    /// Whether mode `m` has what it needs (a script, a DMP, a teach skill).
    pub fn can_enter(&self, m: Mode) -> bool {
        match m {
            Mode::Script => !self.players.script.is_empty(),
            Mode::Dmp => self.players.dmp.is_some(),
            Mode::Teach => self.players.teach.is_some(),
            Mode::Play => self.players.play.is_some(),
            _ => true,
        }
    }

    /// Switches the commanded mode (entered from the current posture on the next tick);
    /// `false` (and nothing changes) when the mode lacks what it needs.
    pub fn set_mode(&mut self, m: Mode, events: &mut Events) -> bool {
        if !self.can_enter(m) {
            return false;
        }
        self.mode = m;
        self.mode_ticks = 0;
        self.command_fault = false;
        if m == Mode::Script {
            self.players.script.restart();
        }
        events.push(EventKind::ModeChanged, m.code() as f64);
        true
    }

    /// Replaces the script by `bufs` (the old buffers are left in `bufs`, to be freed by the
    /// caller off the loop). A running script restarts from the current pose.
    pub fn swap_script(&mut self, bufs: &mut ScriptBuffers) {
        self.players.script.swap(bufs);
        if self.mode == Mode::Script {
            self.mode_ticks = 0;
        }
    }

    /// Sets the gripper commands; a change is event `GripperChanged` (value = left + 2 right,
    /// 1 = closed).
    pub fn set_gripper(&mut self, g: [u64; 2], events: &mut Events) {
        if g != self.robot.gripper_cmd {
            events.push(EventKind::GripperChanged, (g[0] + 2 * g[1]) as f64);
        }
        self.robot.gripper_cmd = g;
    }

    /// Asks teach mode to write the refined skill to `path` (written off the loop; the result
    /// comes as a `SkillSaved` / `SaveFailed` event). `Err` gives the path back (no teach
    /// mode, or the worker queue is full) to be freed off the loop.
    pub fn save_skill(
        &mut self,
        path: Box<std::path::PathBuf>,
    ) -> Result<(), Box<std::path::PathBuf>> {
        match self.players.teach.as_mut() {
            Some(t) => t.teach.save(path),
            None => Err(path),
        }
    }

    /// Ends teach mode after the run (off the loop): writes the refined skill to `path` if
    /// given and stops the worker. `None` without teach mode.
    pub fn finish_teach(
        &mut self,
        path: Option<std::path::PathBuf>,
    ) -> Option<Result<u32, String>> {
        self.players
            .teach
            .take()
            .map(|t| t.teach.finish(path, std::time::Duration::from_secs(30)))
    }

    /// Teach-mode counters, if teach mode is set up.
    pub fn teach_status(&self) -> Option<crate::teach::TeachStatus> {
        self.players.teach.as_ref().map(|t| t.teach.status())
    }

    /// Ticks on which the velocity brake of the Cartesian law acted (`gains.velocity_guard`).
    pub fn velocity_braked(&self) -> u64 {
        self.robot.velocity_braked
    }

    /// Play-mode progress, if play mode is set up.
    pub fn play_status(&self) -> Option<PlayStatus> {
        self.players.play.as_ref().map(|p| p.status())
    }

    /// Sets play mode's operator speed scale (an event); `false` without play mode or outside
    /// (0, `NU_SCALE_MAX`].
    pub fn set_nu_scale(&mut self, s: f64, events: &mut Events) -> bool {
        let ok = self
            .players
            .play
            .as_mut()
            .is_some_and(|p| p.set_nu_scale(s));
        if ok {
            events.push(EventKind::NuScale, s);
        }
        ok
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

    fn player(p: &mut Players, mode: Mode) -> &mut dyn Player {
        match mode {
            Mode::Zero => &mut p.zero,
            Mode::Hold => &mut p.hold,
            Mode::Joint => &mut p.joint,
            Mode::Cartesian => &mut p.cartesian,
            Mode::Script => &mut p.script,
            // set_mode and the configuration make sure these exist; hold otherwise
            Mode::Dmp => match p.dmp.as_mut() {
                Some(d) => d,
                None => &mut p.hold,
            },
            Mode::Teach => match p.teach.as_mut() {
                Some(t) => t,
                None => &mut p.hold,
            },
            Mode::Play => match p.play.as_mut() {
                Some(t) => t,
                None => &mut p.hold,
            },
        }
    }

    /// Safe hold: gravity compensation at the last healthy posture plus joint damping, no
    /// task force; without the payloads, then damping alone, when that is not finite.
    fn safe_hold_torques(&mut self, st: &PlantState) {
        let qd = st.qdot.map(|v| if v.is_finite() { v } else { 0.0 });
        let finite = |t: &[f64; MAX_JOINTS]| t.iter().all(|v| v.is_finite());
        if self.have_good_q {
            let q = self.last_good_q;
            self.robot.hold(&q, &qd, st.gripper_state);
            if !finite(&self.robot.tau) {
                self.robot.hold(&q, &qd, [GRIPPER_OPEN; 2]);
            }
        }
        if !self.have_good_q || !finite(&self.robot.tau) {
            self.robot.tau = qd.map(|v| -self.robot.hold_kd * v);
        }
    }

    /// A command fault (`joint`: the first non-finite torque, 400: the law rejected its
    /// input): event, latched safe hold, the safe hold torques for this tick.
    fn command_fault(&mut self, joint: usize, st: &PlantState, events: &mut Events) {
        events.push(EventKind::CommandFault, joint as f64);
        self.command_fault = true;
        self.enter_safe_hold(events);
        self.safe_hold_torques(st);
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
            self.robot.gripper_cmd = self.gripper_init.unwrap_or(st.gripper_state);
        }
        match self.watchdog.check(st) {
            Health::Ok => {
                self.watchdog.healthy_run += 1;
                self.last_good_q = st.q;
                self.have_good_q = true;
                if self.safe_hold
                    && !self.command_fault
                    && self.watchdog.healthy_run >= self.recover_ticks
                {
                    self.safe_hold = false;
                    self.mode_ticks = 0;
                    events.push(EventKind::Recovered, st.seq as f64);
                }
            }
            Health::WrongSequence(s) => {
                events.push(EventKind::WrongSequence, s as f64);
                self.enter_safe_hold(events);
            }
            Health::BadState(field) => {
                events.push(EventKind::BadState, field.code());
                self.enter_safe_hold(events);
            }
            Health::LayoutVersion(v) => {
                events.push(EventKind::BadState, bad_layout_code(v));
                self.enter_safe_hold(events);
            }
            Health::WrongRobot(n) => {
                events.push(EventKind::BadState, wrong_robot_code(n));
                self.enter_safe_hold(events);
            }
        }
        cmd.seq = st.seq;
        cmd.layout_version = LAYOUT_VERSION;
        cmd.n_joints = self.robot.n as u64;
        reference.seq = st.seq;
        reference.sim_time = if st.sim_time.is_finite() {
            st.sim_time
        } else {
            0.0
        };
        reference.tracking_error = 0.0;
        reference.phase = 0.0;
        reference.nu = 0.0;
        reference.f_measured = [0.0; 12];
        reference.f_desired = [0.0; 12];
        reference.sigma = [0.0; 6];
        let ok = if self.safe_hold || !self.have_good_q {
            self.safe_hold_torques(st);
            cmd.mode = mode::HOLD;
            reference.mode = Mode::SAFE_HOLD_CODE;
            true
        } else {
            reference.mode = self.mode.code();
            cmd.mode = match self.mode {
                Mode::Zero => mode::ZERO_TORQUE,
                Mode::Hold => mode::HOLD,
                Mode::Teach => mode::TEACH,
                _ => mode::PLAY,
            };
            self.robot.load_state(&st.q, &st.qdot);
            let entering = self.mode_ticks == 0;
            if entering {
                self.robot.null_q = st.q;
            }
            let player = Self::player(&mut self.players, self.mode);
            if entering {
                player.enter(&mut self.robot, st);
            }
            player.tick(&mut self.robot, st, reference, events)
        };
        let bad = if ok {
            self.robot.tau.iter().position(|t| !t.is_finite())
        } else {
            Some(400)
        };
        if let Some(joint) = bad {
            self.command_fault(joint, st, events);
            cmd.mode = mode::HOLD;
            reference.mode = Mode::SAFE_HOLD_CODE;
        }
        // saturate to the effort limits and report
        let mut sat = 0;
        for i in 0..self.robot.n {
            let lim = self.robot.effort[i];
            let t = self.robot.tau[i];
            // finite: checked above (safe hold's last fallback is damping of a finite speed)
            cmd.tau[i] = if t.abs() > lim {
                sat += 1;
                t.signum() * lim
            } else {
                t
            };
        }
        if sat > 0 && self.saturated == 0 {
            events.push(EventKind::TorqueSaturated, sat as f64);
        }
        self.saturated = sat;
        cmd.gripper_cmd = self.robot.gripper_cmd;
        let [pl, pr] = self.robot.data.coop.arm_pose;
        reference.tcp_left = pl.p.into();
        reference.tcp_right = pr.p.into();
        self.mode_ticks += 1;
        // the next mode enters on the tick after the script's end, the same tick in every run
        if let Some(next) = self.after_script {
            if self.mode == Mode::Script && !self.safe_hold && self.players.script.progress().2 {
                self.set_mode(next, events);
            }
        }
    }
}
