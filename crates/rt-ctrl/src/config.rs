//! `pbd-ctrl run --config scenario.toml`: every setting has a default, so an empty file (or no
//! file) is a valid configuration. Unknown keys are errors (a typo must not be silently ignored).
//!
//! ```toml
//! mode = "hold"                 # hold | joint | cartesian | script | dmp | teach | play | zero
//! after_script = "dmp"          # optional: the mode entered at the tick the script ends
//! urdf = "models/bimanual_6dof.urdf"   # the robot (default: the embedded bimanual_lwr4)
//! tool_frames = ["l_tool0", "r_tool0"] # its TCP frames (default: left_tcp, right_tcp)
//! [plant]                       # the plant process pbd-ctrl spawns and supervises
//! spawn = true
//! command = [".venv/bin/python", "-m", "pbd_sim"]   # default: see `default_python`
//! pythonpath = ""
//! args = ["--no-grasp"]         # extra plant arguments
//! duration = 5.0                # simulated seconds the plant runs (--duration)
//! prefix = "pbd/ctrl"           # iceoryx2 service prefix (default "pbd/ctrl-<pid>")
//! [loop]
//! paced = false                 # real-time pacing at 1/period
//! period_us = 500
//! startup_timeout_s = 60.0
//! stats_every_ticks = 2000
//! [watchdog]
//! timeout_ticks = 200           # plant silence (in periods) that puts the controller in safe hold
//! recover_ticks = 20            # consecutive healthy states before leaving safe hold
//! max_abs_qdot = 20.0           # rad/s; beyond: out-of-range state
//! joint_limit_margin = 0.2      # rad beyond the URDF limits: out-of-range state
//! [log]
//! path = "out/run.mcap"         # "" disables logging
//! [gains]
//! hold_kd = 2.0                 # joint damping of hold / safe hold [N m s/rad]
//! joint_kp = 300.0
//! joint_kd = 30.0
//! joint_move_time = 2.0         # seconds of the minimum-jerk move to `home`
//! home = [0.0, ...]             # one position per joint, wire order (default for the embedded
//!                               # robot: the plant's start posture; other robots must give it)
//! k_pos = 4000.0                # Cartesian task stiffness [N/m] (physical)
//! k_rot = 150.0                 # [N m/rad]
//! k_null = 10.0
//! [payload]                     # loads compensated while the gripper is closed
//! left_mass = 0.15
//! left_com = [0.04, 0.0, 0.0]   # centre of mass in the TCP frame
//! [[script]]                    # the Cartesian reference of mode "script", one entry a segment
//! duration = 1.5
//! left_pos = [0.45, 0.14, 0.95] # optional; omitted: keep the previous target
//! left_quat = [0, 1, 0, 0]      # wxyz, optional
//! gripper = [1, 1]              # optional; applied at the segment's start
//! [dmp]                         # the reference of mode "dmp"
//! path = "skill.json"           # a pbd-learn skill file or a BimanualDmp JSON (eq. 1-4)
//! nu = 1.0                      # speed scale
//! ```

use std::path::Path;

use serde::Deserialize;

use crate::wire::MAX_JOINTS;

/// What went wrong reading the configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("config {path}: {detail}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        detail: String,
    },
    /// TOML syntax or schema error (with line/column from the parser).
    #[error("config {path}: {detail}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        detail: String,
    },
    /// A value is out of its range.
    #[error("config: {what}: {reason}")]
    Invalid {
        /// The key.
        what: String,
        /// Why.
        reason: String,
    },
}

/// Control mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Zero torque.
    Zero,
    /// Gravity compensation plus joint damping.
    #[default]
    Hold,
    /// Joint impedance to `gains.home` (minimum-jerk move from the start posture).
    Joint,
    /// Bi-manual Cartesian impedance holding the pose at entry.
    Cartesian,
    /// Bi-manual Cartesian impedance tracking the `[[script]]` reference.
    Script,
    /// Bi-manual Cartesian impedance tracking a `BimanualDmp` (`[dmp] path`) played at `nu`.
    Dmp,
    /// Kinesthetic teaching (section III): the skill of `[teach] skill` under the teaching
    /// stiffness, driven and deformed by the operator's push (eq. 17-20).
    Teach,
    /// Autonomous execution (section IV) of the skill of `[play] skill`: the move to its
    /// initial configuration, then the skill at its learned speed with adapted stiffness
    /// (eq. 33-34), the `W_a` schedule (eq. 28-32) and optional force feedback.
    Play,
}

impl Mode {
    /// Every mode.
    pub const ALL: [Mode; 8] = [
        Mode::Zero,
        Mode::Hold,
        Mode::Joint,
        Mode::Cartesian,
        Mode::Script,
        Mode::Dmp,
        Mode::Teach,
        Mode::Play,
    ];
    /// The reference channel's `mode` while the watchdog holds the robot in safe hold (not a
    /// mode one can switch to; distinct from every [`Mode::code`]).
    pub const SAFE_HOLD_CODE: u64 = 9;
    /// The mode of a [`Mode::code`].
    pub fn from_code(code: u64) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.code() == code)
    }
    /// The modes that track a Cartesian reference whose error the run summary reports.
    pub fn tracks_a_reference(self) -> bool {
        matches!(self, Mode::Cartesian | Mode::Script | Mode::Dmp)
    }
    /// Parses a mode name (`hold`, `joint`, ...).
    pub fn parse(s: &str) -> Option<Mode> {
        Some(match s {
            "zero" => Mode::Zero,
            "hold" => Mode::Hold,
            "joint" => Mode::Joint,
            "cartesian" => Mode::Cartesian,
            "script" => Mode::Script,
            "dmp" => Mode::Dmp,
            "teach" => Mode::Teach,
            "play" => Mode::Play,
            _ => return None,
        })
    }
    /// The name [`Mode::parse`] accepts.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Zero => "zero",
            Mode::Hold => "hold",
            Mode::Joint => "joint",
            Mode::Cartesian => "cartesian",
            Mode::Script => "script",
            Mode::Dmp => "dmp",
            Mode::Teach => "teach",
            Mode::Play => "play",
        }
    }
    /// Numeric code (logged in the reference channel and `PlantCommand::mode` detail).
    pub fn code(self) -> u64 {
        match self {
            Mode::Zero => 0,
            Mode::Hold => 1,
            Mode::Joint => 4,
            Mode::Cartesian => 5,
            Mode::Script => 3,
            Mode::Dmp => 6,
            Mode::Teach => 7,
            Mode::Play => 8,
        }
    }
}

/// The plant process.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Spawn and supervise the plant (false: connect to one started elsewhere).
    pub spawn: bool,
    /// Program and its first arguments.
    pub command: Vec<String>,
    /// `PYTHONPATH` for the child ("" leaves it alone).
    pub pythonpath: String,
    /// Extra plant arguments.
    pub args: Vec<String>,
    /// Simulated seconds.
    pub duration: f64,
    /// iceoryx2 service prefix ("" = `pbd/ctrl-<pid>`).
    pub prefix: String,
    /// Busy-poll on both sides.
    pub spin: bool,
    /// An MP4 of the run, rendered offscreen by the plant (`--record`; "" none).
    pub record: String,
}

/// The Python that runs the plant by default: the active virtual environment's
/// (`$VIRTUAL_ENV/bin/python`), else `.venv/bin/python` of the working directory (the
/// repository's, where `make` installs `pbd_sim`), else `python3` from `PATH`.
pub fn default_python() -> String {
    let venv = std::env::var_os("VIRTUAL_ENV")
        .map(|v| Path::new(&v).join("bin/python"))
        .filter(|p| p.exists());
    let local = Path::new(".venv/bin/python");
    match venv {
        Some(p) => p.display().to_string(),
        None if local.exists() => local.display().to_string(),
        None => "python3".into(),
    }
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            spawn: true,
            command: vec![default_python(), "-m".into(), "pbd_sim".into()],
            pythonpath: String::new(),
            args: Vec::new(),
            duration: 5.0,
            prefix: String::new(),
            spin: false,
            record: String::new(),
        }
    }
}

/// Loop timing.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopConfig {
    /// Real-time pacing on absolute deadlines.
    pub paced: bool,
    /// Tick period [us].
    pub period_us: u64,
    /// How long to wait for the first state [s].
    pub startup_timeout_s: f64,
    /// Ticks per loop-statistics record.
    pub stats_every_ticks: u64,
    /// Exit after the plant has been silent this long [s] (external plants; 0 = never).
    pub idle_exit_s: f64,
    /// The controller busy-polls for states (the plant still waits on its event unless
    /// `plant.spin`): lowest wake-up latency, burns one core.
    pub spin: bool,
    /// Pin the loop thread to this CPU and the plant child to the others (-1: no pinning).
    pub cpu: i64,
}

impl Default for LoopConfig {
    fn default() -> Self {
        Self {
            paced: false,
            period_us: 500,
            startup_timeout_s: 60.0,
            stats_every_ticks: 2000,
            idle_exit_s: 0.0,
            spin: false,
            cpu: -1,
        }
    }
}

/// Watchdog limits.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WatchdogConfig {
    /// Plant silence, in tick periods, that triggers the safe hold.
    pub timeout_ticks: u64,
    /// Consecutive healthy states needed to leave the safe hold.
    pub recover_ticks: u64,
    /// Joint speed beyond which a state is out of range [rad/s].
    pub max_abs_qdot: f64,
    /// Distance beyond the URDF joint limits at which a state is out of range [rad].
    pub joint_limit_margin: f64,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        Self {
            timeout_ticks: 200,
            recover_ticks: 20,
            max_abs_qdot: 20.0,
            joint_limit_margin: 0.2,
        }
    }
}

/// MCAP log.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LogConfig {
    /// Output file ("" = no log).
    pub path: String,
    /// Ring capacity in records, [`LOG_CAPACITY_MIN`]..=[`LOG_CAPACITY_MAX`] (a tick writes
    /// three records; the logger drains the ring every millisecond).
    pub capacity: usize,
    /// Rate of the standard ROS 2 topics (`/joint_states`, `/tf`, the wrist wrenches) in
    /// simulation time [Hz], 0 (off) ..= [`ROS_RATE_MAX_HZ`] (`docs/architecture.md`, "The log").
    pub ros_rate_hz: f64,
    /// The assembly scene's tubes as held parts on `/tf` and `/parts` (false for a robot or a
    /// scene without them, e.g. `--scene bare`).
    pub parts: bool,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            path: "out/run.mcap".into(),
            capacity: 1 << 15,
            ros_rate_hz: 100.0,
            parts: true,
        }
    }
}

/// Largest `[log] ros_rate_hz` (the loop rate) [Hz].
pub const ROS_RATE_MAX_HZ: f64 = 2000.0;

/// The embedded robot's start posture in the plant (`pbd_sim.plant.DEFAULT_Q0`, compared by
/// a test): `gains.home` of that robot when the configuration gives none.
pub const DEFAULT_HOME: [f64; 15] = pbd_learn::config::HOME_Q;

/// Gains.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GainsConfig {
    /// Joint damping of hold and safe hold [N m s/rad].
    pub hold_kd: f64,
    /// Joint impedance stiffness [N m/rad].
    pub joint_kp: f64,
    /// Joint impedance damping [N m s/rad].
    pub joint_kd: f64,
    /// Duration of the minimum-jerk move to `home` [s].
    pub joint_move_time: f64,
    /// Home posture (one value per joint, wire order; empty: the embedded robot's start
    /// posture, see [`DEFAULT_HOME`]), at most [`MAX_JOINTS`].
    pub home: Vec<f64>,
    /// Cartesian translational stiffness of the absolute and relative task [N/m] (physical:
    /// a static push `F` deflects the task by `F / k_pos`).
    pub k_pos: f64,
    /// Cartesian rotational stiffness [N m/rad].
    pub k_rot: f64,
    /// Damping ratio of the Cartesian impedance on the task-space inertia (1 = critical).
    pub damping_ratio: f64,
    /// The damping is designed on the task-space inertia every this many ticks and kept in
    /// between (1..=100000; 1 = every tick, ~7 us more per tick).
    pub damping_every_ticks: u64,
    /// Null-space joint damping gain `K_n` [1/s].
    pub k_null: f64,
    /// Null-space posture gain: `qdot_0 = k_posture (q_posture - q)` [1/s].
    pub k_posture: f64,
    /// Joint armature [kg m^2] added to the model's inertia (the plant's rotor inertia).
    pub armature: f64,
    /// Share of each joint's URDF velocity limit above which the Cartesian law brakes the
    /// joint (a damper on the excess), 0.1..=1.
    pub velocity_guard: f64,
    /// Joint-limit avoidance in the null space (eq. 30's `qdot_0`): within `limit_margin` of a
    /// URDF limit a joint is driven back at `k_limit` times its depth in that band [1/s],
    /// 0..=50 (0: off).
    pub k_limit: f64,
    /// Width of that band [rad or m], 0..=1.
    pub limit_margin: f64,
    /// The velocity brake also caps a joint's speed towards a URDF limit at its distance to
    /// that limit over this time [s] (the joint approaches the limit no faster than an
    /// exponential of this time constant, whatever the task asks), 0..=1 (0: off).
    pub limit_brake_s: f64,
}

impl Default for GainsConfig {
    fn default() -> Self {
        Self {
            hold_kd: 2.0,
            joint_kp: 300.0,
            joint_kd: 30.0,
            joint_move_time: 2.0,
            home: Vec::new(),
            k_pos: 4000.0,
            k_rot: 150.0,
            damping_ratio: 1.0,
            damping_every_ticks: 200,
            k_null: 10.0,
            k_posture: 2.0,
            armature: 0.01,
            velocity_guard: 0.85,
            k_limit: 5.0,
            limit_margin: 0.15,
            limit_brake_s: 0.1,
        }
    }
}

/// Loads compensated while a gripper is closed (their weight at their centre of mass).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PayloadConfig {
    /// Mass in the left hand [kg], 0..=[`PAYLOAD_MASS_MAX`].
    pub left_mass: f64,
    /// Its centre of mass in the left TCP frame [m], within [`PAYLOAD_COM_MAX`].
    pub left_com: [f64; 3],
    /// Mass in the right hand [kg], 0..=[`PAYLOAD_MASS_MAX`].
    pub right_mass: f64,
    /// Its centre of mass in the right TCP frame [m], within [`PAYLOAD_COM_MAX`].
    pub right_com: [f64; 3],
    /// The wrist F/T sensor frames (left, right) of the URDF whose readings teach and play
    /// mode map to task wrenches (eq. 21-24), the payload's weight removed.
    pub sensor_frames: [String; 2],
}

impl Default for PayloadConfig {
    fn default() -> Self {
        Self {
            left_mass: 0.0,
            left_com: [0.0; 3],
            right_mass: 0.0,
            right_com: [0.0; 3],
            sensor_frames: ["left_ft_sensor".into(), "right_ft_sensor".into()],
        }
    }
}

/// One segment of the scripted Cartesian reference: minimum-jerk from the previous targets to
/// these, over `duration` seconds.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Segment {
    /// Name (logged with the events).
    pub name: String,
    /// Duration [s] (> 0).
    pub duration: f64,
    /// Left TCP target position (world), or keep.
    pub left_pos: Option<[f64; 3]>,
    /// Left TCP target orientation (w, x, y, z), or keep.
    pub left_quat: Option<[f64; 4]>,
    /// Right TCP target position, or keep.
    pub right_pos: Option<[f64; 3]>,
    /// Right TCP target orientation, or keep.
    pub right_quat: Option<[f64; 4]>,
    /// Gripper commands at the segment's start (0 open, 1 closed), or keep.
    pub gripper: Option<[u64; 2]>,
    /// Payload masses (left, right) from this segment on [kg], 0..=[`PAYLOAD_MASS_MAX`], or
    /// keep.
    pub payload_mass: Option<[f64; 2]>,
    /// Payload centre of mass of the left hand in its TCP frame [m], within
    /// [`PAYLOAD_COM_MAX`], or keep.
    pub left_com: Option<[f64; 3]>,
    /// Translational stiffness from this segment on [N/m], 1..=1e5, or keep.
    pub k_pos: Option<f64>,
    /// Rotational stiffness from this segment on [N m/rad], 0.1..=1e4, or keep.
    pub k_rot: Option<f64>,
    /// Null-space posture target (15 joint positions, wire order) reached at the segment's
    /// end (minimum-jerk from the previous one), or keep. Steers the redundancy (e.g. to an
    /// IK solution away from the joint limits); the task is unaffected.
    pub posture: Option<Vec<f64>>,
}

/// The DMP reference of mode `dmp`.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DmpConfig {
    /// A skill file (`pbd-learn`'s, its DMP and joint path are played) or a bare `BimanualDmp`
    /// JSON (pbd-dmp's format; `pbd.dmp.BimanualDmp.save` writes it); "" = none.
    pub path: String,
    /// Speed scale `nu` (eq. 16-18; negative plays backwards).
    pub nu: f64,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            path: String::new(),
            nu: 1.0,
        }
    }
}

/// Teach mode (kinesthetic refinement, speed and stiffness learning; section III).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TeachConfig {
    /// The skill file to refine (`pbd-learn observe` writes one).
    pub skill: String,
    /// Where the refined skill is written when the run ends ("" = only on `ctl save-skill`).
    pub save_path: String,
    /// Duration of the move from where the robot stands to the start of the path when teach
    /// mode is first entered [s], 0..=60 (0: none); 0.5 s to settle follow.
    pub approach_s: f64,
    /// Teaching stiffness each hand feels on its own [N/m] (paper: 500), mapped to the task as
    /// `K_a = 2 k`, `K_r = k / 2` (`ControlGains::per_arm`).
    pub k_pos: f64,
    /// Rotational teaching stiffness per hand [N m/rad] (paper: 300; default 20, see the docs).
    pub k_rot: f64,
    /// Eq. 18 gain on the push along the path tangent [1/N].
    pub k1: f64,
    /// Eq. 18 gain on the moment about the path's rotation axis [1/(N m)].
    pub k2: f64,
    /// Dead band of `nu` (a push giving less moves nothing).
    pub dead_band: f64,
    /// Bound of `|nu|`, in (0, 10].
    pub nu_max: f64,
    /// `|nu|` the other way that makes a change of direction (a new cycle), in [0, nu_max].
    pub turn_nu: f64,
    /// Time constant of the first-order filter on `nu` [s].
    pub nu_filter_s: f64,
    /// Eq. 19-20 blend weight `zeta` in [0, 1] (paper: 0.8).
    pub zeta: f64,
    /// Blend weight of the relative task where the parts are joined (from the end of the
    /// skill's relative insertion to its release), in [0, 1], default 1: the environment holds
    /// the relative pose there, so the recorded one is the parts' own (docs/teaching.md).
    pub zeta_joined: f64,
    /// Samples past the end of a recorded stretch (inside the path) over which its end
    /// correction carries on, then fades over as many (no kink; the unreached rest of an
    /// insertion follows the corrected part), 0..=1000.
    pub blend_extend: usize,
    /// Nominal samples a stretch must cross before a change of direction counts as a cycle
    /// (a shorter flicker is blended with the next stretch), 1..=1000.
    pub min_turn_samples: usize,
    /// Ticks from a turn to the hand-over of its re-encoded DMP in lockstep (the loop waits for
    /// the worker there, so runs are bit-identical), 1..=100000; paced mode takes it as soon as
    /// it is ready.
    pub handover_ticks: u64,
    /// Nominal samples per second of nominal time (recording and re-encoding grid), 10..=500.
    pub sample_rate: f64,
    /// Chord [m over `[p_a; p_r]`, rad over `[w_a; w_r]`] that defines the path direction of
    /// eq. 18: the direction to the first nominal sample this far away (so pauses and
    /// millimetre wiggles of a learned path do not turn it), 1e-6..=0.1.
    pub tangent_min_step: f64,
    /// EW-LS forgetting factor `alpha_s` in (0, 1] (eq. 25).
    pub alpha_s: f64,
    /// EW-LS window `L` in samples, 1..=4096.
    pub window: usize,
    /// Estimator sample every this many ticks (1..=1000).
    pub decimation: u64,
    /// Contact starts above this force [N].
    pub contact_force: f64,
    /// Time constant [s] in which the phase catches up with a robot the operator has moved
    /// along the path ahead of (or behind) its reference, 0..=10 (0: off, eq. 18 alone;
    /// docs/teaching.md, the loop's row "catch-up").
    pub catch_up_s: f64,
    /// How far along the nominal path from the phase the catch-up looks for the sample
    /// nearest the robot [s of nominal time], 0..=5.
    pub catch_up_window_s: f64,
    /// The catch-up acts in full while the operator's positional push runs mostly across the
    /// path, its component along the path direction at most this fraction of its norm, and
    /// fades out linearly as that component grows by another 0.2 of the norm, 0..=1 (1:
    /// whatever the push; below 1 a push along the path, forward or back, is eq. 18's alone,
    /// and a push the path cannot follow, as after a latch made ahead of the phase, moves the
    /// phase to where the robot stands; docs/teaching.md, the loop's row "catch-up").
    pub catch_up_across: f64,
    /// The catch-up acts only from the start of the skill's relative insertion to the start of
    /// its absolute insertion, where the parts latch ahead of the phase and are carried joined
    /// (`false`: along the whole path; docs/teaching.md, the loop's row "catch-up").
    pub catch_up_before_absolute_insertion: bool,
    /// Inside the skill's relative insertion the robot's pose is recorded at the nominal sample
    /// nearest the robot within this much of the phase's [s of nominal time], 0..=5 (0: at the
    /// phase's own sample, as eq. 19 indexes it; docs/teaching.md, the loop's row "recording").
    pub record_window_s: f64,
    /// Record the measured wrenches and the environment stiffness along the phase (eq. 21-25);
    /// `false` records `nu` alone and the saved skill keeps the force and stiffness profiles it
    /// came with (a speed pass that teaches `nu(x)` only, docs/teaching.md).
    pub record_contact: bool,
    /// Record `nu` along the phase (eq. 16); `false` keeps the skill's own `nu(x)`.
    pub record_nu: bool,
}

impl Default for TeachConfig {
    fn default() -> Self {
        Self {
            skill: String::new(),
            save_path: String::new(),
            approach_s: 3.0,
            k_pos: 500.0,
            k_rot: 20.0,
            k1: 0.08,
            k2: 0.02,
            dead_band: 0.1,
            nu_max: 2.0,
            turn_nu: 0.2,
            nu_filter_s: 0.03,
            zeta: 0.8,
            zeta_joined: 1.0,
            blend_extend: 50,
            min_turn_samples: 5,
            handover_ticks: 20,
            sample_rate: 100.0,
            tangent_min_step: 0.03,
            alpha_s: 0.95,
            window: 40,
            decimation: 10,
            contact_force: 2.0,
            catch_up_s: 0.0,
            catch_up_window_s: 1.0,
            catch_up_across: 1.0,
            catch_up_before_absolute_insertion: false,
            record_window_s: 1.0,
            record_contact: true,
            record_nu: true,
        }
    }
}

/// Largest input file the daemon reads (scenario, script, URDF, DMP, skill) [bytes].
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Reads a text file of at most [`MAX_INPUT_BYTES`] (a device such as `/dev/zero` or a huge
/// file is refused, not read without end).
pub fn read_input(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} MiB", MAX_INPUT_BYTES >> 20),
        ));
    }
    Ok(text)
}

/// Smallest and largest `[log] capacity` [records].
pub const LOG_CAPACITY_MIN: usize = 1024;
pub const LOG_CAPACITY_MAX: usize = 1 << 22;

/// Largest payload mass per hand [kg] (`[payload]`, script segments).
pub const PAYLOAD_MASS_MAX: f64 = 50.0;
/// Largest distance of a payload's centre of mass from its TCP [m].
pub const PAYLOAD_COM_MAX: f64 = 1.0;

/// A payload centre of mass: finite and within [`PAYLOAD_COM_MAX`] of the TCP.
fn check_com(what: &str, c: &[f64; 3]) -> Result<(), ConfigError> {
    let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    if !(n.is_finite() && n <= PAYLOAD_COM_MAX) {
        return Err(ConfigError::Invalid {
            what: what.into(),
            reason: format!("must be finite and within {PAYLOAD_COM_MAX} m of the TCP, got {c:?}"),
        });
    }
    Ok(())
}

/// Each `(name, value, lo, hi)` of the table `table` finite and in `[lo, hi]`.
fn in_ranges(table: &str, checks: &[(&str, f64, f64, f64)]) -> Result<(), ConfigError> {
    for &(w, v, lo, hi) in checks {
        if !(v.is_finite() && v >= lo && v <= hi) {
            return Err(ConfigError::Invalid {
                what: format!("{table}.{w}"),
                reason: format!("must be in [{lo}, {hi}], got {v:?}"),
            });
        }
    }
    Ok(())
}

impl TeachConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        let bad = |what: &str, reason: String| {
            Err(ConfigError::Invalid {
                what: format!("teach.{what}"),
                reason,
            })
        };
        in_ranges(
            "teach",
            &[
                ("approach_s", self.approach_s, 0.0, 60.0),
                ("k_pos", self.k_pos, 1.0, 1e5),
                ("k_rot", self.k_rot, 0.1, 1e4),
                ("k1", self.k1, 0.0, 10.0),
                ("k2", self.k2, 0.0, 10.0),
                ("dead_band", self.dead_band, 0.0, 1.0),
                ("nu_max", self.nu_max, 1e-3, 10.0),
                ("turn_nu", self.turn_nu, 0.0, self.nu_max),
                ("nu_filter_s", self.nu_filter_s, 0.0, 1.0),
                ("zeta", self.zeta, 0.0, 1.0),
                ("zeta_joined", self.zeta_joined, 0.0, 1.0),
                ("sample_rate", self.sample_rate, 10.0, 500.0),
                ("tangent_min_step", self.tangent_min_step, 1e-6, 0.1),
                ("alpha_s", self.alpha_s, 1e-6, 1.0),
                ("contact_force", self.contact_force, 1e-3, 1e3),
                ("catch_up_s", self.catch_up_s, 0.0, 10.0),
                ("catch_up_window_s", self.catch_up_window_s, 0.0, 5.0),
                ("catch_up_across", self.catch_up_across, 0.0, 1.0),
                ("record_window_s", self.record_window_s, 0.0, 5.0),
            ],
        )?;
        if !(1..=4096).contains(&self.window) {
            return bad(
                "window",
                format!("must be in 1..=4096, got {}", self.window),
            );
        }
        if self.blend_extend > 1000 {
            return bad(
                "blend_extend",
                format!("must be in 0..=1000, got {}", self.blend_extend),
            );
        }
        if !(1..=1000).contains(&self.min_turn_samples) {
            return bad(
                "min_turn_samples",
                format!("must be in 1..=1000, got {}", self.min_turn_samples),
            );
        }
        if !(1..=100_000).contains(&self.handover_ticks) {
            return bad(
                "handover_ticks",
                format!("must be in 1..=100000, got {}", self.handover_ticks),
            );
        }
        if !(1..=1000).contains(&self.decimation) {
            return bad(
                "decimation",
                format!("must be in 1..=1000, got {}", self.decimation),
            );
        }
        Ok(())
    }
}

/// Play mode (autonomous execution of a skill, section IV).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlayConfig {
    /// The skill file to play (refined by teach mode, or straight from `pbd-learn observe`).
    pub skill: String,
    /// Peak joint speed of the minimum-jerk move to the skill's initial configuration
    /// [rad/s], 0.01..=2.
    pub move_speed: f64,
    /// Shortest duration of that move [s], 0.1..=60.
    pub move_min_s: f64,
    /// Hold at the initial configuration before the skill starts [s], 0..=10.
    pub settle_s: f64,
    /// Operator speed scale on top of the learned `nu(x)`, (0, 4] (`ctl nu-scale X`).
    pub nu_scale: f64,
    /// Play at the learned `nu(x)` (eq. 16); `false`: the demonstration's speed, `nu = 1`.
    pub learned_speed: bool,
    /// Bounds of the learned `nu(x)` as played, 0.05..=nu_max..=4. The default floor 1.5 plays
    /// no stretch slower than 1.5 times its demonstrated pace, the slowest the simulated
    /// teacher's speed pass asks for: the dips of a learned `nu(x)` below it are where the
    /// pass met a contact's resistance or the teacher braked, and the contacts are slowed by
    /// `contact_nu` instead (docs/playback.md, "Play's speed defaults"). A teacher who wants a
    /// stretch slower sets it lower; a fit that dips towards 0 would stall the phase.
    pub nu_min: f64,
    pub nu_max: f64,
    /// Adapt the positional stiffness along the phase from the learned environment stiffness,
    /// `K = max(kappa - Sigma, floor)` (eq. 33-34); `false`: `K = kappa` everywhere.
    pub adapt_stiffness: bool,
    /// Target stiffness `kappa` [N/m] (paper: 1000), 1..=1e5.
    pub kappa: f64,
    /// Smallest adapted stiffness [N/m] (paper: 100), in (0, kappa].
    pub floor: f64,
    /// Time constant of the first-order filter a rise of the adapted positional stiffness
    /// (eq. 34) goes through [s], 0..=5 (0: none; a stiffness that jumps up injects energy; a
    /// drop is followed at once).
    pub stiffness_filter_s: f64,
    /// How far ahead along the skill the adapted stiffness of the absolute and the relative
    /// task reads the learned `Sigma(x)` [s of the skill's nominal time], each 0..=2 (0: at
    /// the phase only): `K` of eq. 34 uses the largest `Sigma` over that stretch, so it is
    /// down before a contact that comes earlier than it came while teaching
    /// (docs/playback.md).
    pub stiffness_lead_s: [f64; 2],
    /// Largest `nu` around the onset of the first contact the learned `Sigma(x)` of the
    /// absolute and of the relative task shows, each 0.05..=4 (4: no cap): from
    /// `stiffness_lead_s` of the task before the onset to `contact_s` after it (a contact's
    /// impact grows with the speed it is met at; docs/playback.md).
    pub contact_nu: [f64; 2],
    /// How long after a learned contact's onset the speed stays at most `contact_nu` [s of
    /// the skill's nominal time], 0..=5 (0: no such cap).
    pub contact_s: f64,
    /// The phase waits for a robot that lags its reference (the larger hand's position error,
    /// phase stopping): above the lag `wait_lag_m[0]` [m] (0.001..=1) it slows, down to
    /// [`WAIT_SHARE_MIN`] of its speed at `wait_lag_m[1]` (above the first, ..=2) and beyond,
    /// linear between. So the phase-indexed stiffness, contact speed and gripper events act
    /// where the robot is, not where it should be (docs/playback.md, waiting for the robot);
    /// `[1.0, 2.0]` turns it off in practice.
    pub wait_lag_m: [f64; 2],
    /// Rotational stiffness of the absolute and relative task [N m/rad], 0.1..=1e4 (not
    /// adapted: the estimator of eq. 25 is positional).
    pub k_rot: f64,
    /// Follow the skill's `W_a` schedule (`refinement.w_a`, eq. 28-32); `false`: `W_a = I`.
    pub w_a_schedule: bool,
    /// Force feedback gain `g` per task axis `[F_a, M_a, F_r, M_r]`, 0..=10 (0: off, the
    /// default): on an axis with `g > 0`, `K_f = 1 + g` acts on `F_d(x) - F_e` with the learned
    /// force profile as `F_d` and the measured wrench as `F_e` (eq. 29), so the contact force
    /// settles at `F_d + K e / (1 + g)`.
    pub force_gain: [f64; 12],
    /// Share of the joint velocity limits the posture path may use, (0, 1]: the played speed
    /// is at most the `nu` at which the skill's posture path moves some joint at this share of
    /// its URDF limit (see docs/playback.md).
    pub velocity_fraction: f64,
    /// Null-space posture gain of play mode, `qdot_0 = k_posture (q_posture(x) - q)` [1/s],
    /// 0..=50 (default 6, stiffer than `gains.k_posture`; where the posture path turns a wrist
    /// through its alignment the gain decides which branch the wrist takes, see
    /// docs/playback.md).
    pub k_posture: f64,
}

impl Default for PlayConfig {
    fn default() -> Self {
        Self {
            skill: String::new(),
            move_speed: 0.4,
            move_min_s: 1.0,
            settle_s: 0.5,
            nu_scale: 1.0,
            learned_speed: true,
            nu_min: 1.5,
            nu_max: 3.0,
            adapt_stiffness: true,
            kappa: 1000.0,
            floor: 100.0,
            stiffness_filter_s: 0.1,
            stiffness_lead_s: [0.0, 0.1],
            contact_nu: [1.0, 1.2],
            contact_s: 0.8,
            wait_lag_m: [0.05, 0.12],
            k_rot: 60.0,
            w_a_schedule: true,
            force_gain: [0.0; 12],
            velocity_fraction: 1.0,
            k_posture: 6.0,
        }
    }
}

/// Bound of `[play] nu_scale` and of `ctl nu-scale`.
pub const NU_SCALE_MAX: f64 = 4.0;

/// The share of its speed a phase that waits for a lagging robot keeps at the lag
/// `[play] wait_lag_m[1]` and beyond: it never stops, so a robot held back by a contact still
/// ends the skill.
pub const WAIT_SHARE_MIN: f64 = 0.1;

impl PlayConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        let bad = |what: &str, reason: String| {
            Err(ConfigError::Invalid {
                what: format!("play.{what}"),
                reason,
            })
        };
        in_ranges(
            "play",
            &[
                ("move_speed", self.move_speed, 0.01, 2.0),
                ("move_min_s", self.move_min_s, 0.1, 60.0),
                ("settle_s", self.settle_s, 0.0, 10.0),
                ("nu_scale", self.nu_scale, 1e-3, NU_SCALE_MAX),
                ("nu_max", self.nu_max, 0.05, NU_SCALE_MAX),
                ("nu_min", self.nu_min, 0.05, self.nu_max),
                ("kappa", self.kappa, 1.0, 1e5),
                ("floor", self.floor, 1e-3, self.kappa),
                ("stiffness_filter_s", self.stiffness_filter_s, 0.0, 5.0),
                ("stiffness_lead_s[0]", self.stiffness_lead_s[0], 0.0, 2.0),
                ("stiffness_lead_s[1]", self.stiffness_lead_s[1], 0.0, 2.0),
                ("contact_nu[0]", self.contact_nu[0], 0.05, NU_SCALE_MAX),
                ("contact_nu[1]", self.contact_nu[1], 0.05, NU_SCALE_MAX),
                ("contact_s", self.contact_s, 0.0, 5.0),
                ("wait_lag_m[0]", self.wait_lag_m[0], 1e-3, 1.0),
                (
                    "wait_lag_m[1]",
                    self.wait_lag_m[1],
                    self.wait_lag_m[0] + 1e-3,
                    2.0,
                ),
                ("k_rot", self.k_rot, 0.1, 1e4),
                ("velocity_fraction", self.velocity_fraction, 0.01, 1.0),
                ("k_posture", self.k_posture, 0.0, 50.0),
            ],
        )?;
        if let Some(i) = self
            .force_gain
            .iter()
            .position(|g| !(g.is_finite() && (0.0..=10.0).contains(g)))
        {
            return bad(
                &format!("force_gain[{i}]"),
                format!("must be in [0, 10], got {}", self.force_gain[i]),
            );
        }
        Ok(())
    }
}

/// The whole configuration.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Initial control mode.
    pub mode: Mode,
    /// The mode the controller enters by itself at the tick the script ends (none: the script's
    /// last target is held). Unlike a `ctl ... mode` sent when `status` reports the script
    /// done, the switch falls on the same tick in every run.
    pub after_script: Option<Mode>,
    /// Initial gripper commands (default: keep what the plant reports).
    pub gripper: Option<[u64; 2]>,
    /// The plant process.
    pub plant: PlantConfig,
    /// Loop timing.
    #[serde(rename = "loop")]
    pub looping: LoopConfig,
    /// Watchdog.
    pub watchdog: WatchdogConfig,
    /// Log.
    pub log: LogConfig,
    /// Gains.
    pub gains: GainsConfig,
    /// Payloads.
    pub payload: PayloadConfig,
    /// Script of mode `script`.
    pub script: Vec<Segment>,
    /// DMP of mode `dmp`.
    pub dmp: DmpConfig,
    /// Teach mode.
    pub teach: TeachConfig,
    /// Play mode.
    pub play: PlayConfig,
    /// URDF of the robot model ("" = the embedded `bimanual_lwr4`); a spawned plant is given
    /// the same file, tool frames and F/T sensor frames (`--urdf`, `--tool-frames`,
    /// `--ft-frames`).
    pub urdf: String,
    /// The TCP frames (left, right) of `urdf`: arms 1 and 2 of eq. 1-5 ("" = `left_tcp`,
    /// `right_tcp`; see [`Config::tool_frames`]).
    pub tool_frames: [String; 2],
    /// The TOML text the configuration was read from (stored in the log).
    #[serde(skip)]
    pub source: String,
}

fn finite(what: &str, v: f64, min: f64) -> Result<(), ConfigError> {
    if !v.is_finite() || v < min {
        return Err(ConfigError::Invalid {
            what: what.into(),
            reason: format!("must be finite and >= {min}, got {v:?}"),
        });
    }
    Ok(())
}

/// A TOML error on one line: `line L, column C (`the line`): message` (the parser's own rendering draws the
/// line with a caret over several lines).
fn one_line(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let start = before.rfind('\n').map_or(0, |i| i + 1);
            let column = before.len() - start + 1;
            let source: String = text[start..]
                .lines()
                .next()
                .unwrap_or("")
                .trim()
                .chars()
                .take(80)
                .collect();
            format!("line {line}, column {column} (`{source}`): {msg}")
        }
        None => msg,
    }
}

impl Config {
    /// Parses TOML text (`path` only names it in errors) and validates it.
    pub fn from_toml(text: &str, path: &str) -> Result<Config, ConfigError> {
        let mut c: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.into(),
            detail: one_line(text, &e),
        })?;
        c.source = text.into();
        c.validate()?;
        Ok(c)
    }

    /// The TCP frames (left, right): `tool_frames`, `left_tcp` / `right_tcp` where empty.
    pub fn tool_frames(&self) -> [&str; 2] {
        fn pick<'a>(s: &'a str, default: &'static str) -> &'a str {
            if s.is_empty() {
                default
            } else {
                s
            }
        }
        [
            pick(&self.tool_frames[0], "left_tcp"),
            pick(&self.tool_frames[1], "right_tcp"),
        ]
    }

    /// The robot description's URDF text: the file `urdf`, or the embedded default when it
    /// is empty. The error names the file.
    pub fn robot_description(&self) -> Result<std::borrow::Cow<'static, str>, String> {
        if self.urdf.is_empty() {
            return Ok(pbd_learn::embedded::DEFAULT_URDF.into());
        }
        read_input(Path::new(&self.urdf))
            .map(Into::into)
            .map_err(|e| format!("{}: {e}", self.urdf))
    }

    /// Reads and validates a file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = read_input(path).map_err(|e| ConfigError::Read {
            path: path.display().to_string(),
            detail: e.to_string(),
        })?;
        Config::from_toml(&text, &path.display().to_string())
    }

    /// Range checks.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.gains;
        for (w, v) in [
            ("gains.hold_kd", g.hold_kd),
            ("gains.joint_kp", g.joint_kp),
            ("gains.joint_kd", g.joint_kd),
            ("gains.joint_move_time", g.joint_move_time),
            ("gains.k_pos", g.k_pos),
            ("gains.k_rot", g.k_rot),
            ("gains.damping_ratio", g.damping_ratio),
            ("gains.k_null", g.k_null),
            ("gains.k_posture", g.k_posture),
            ("gains.armature", g.armature),
            ("plant.duration", self.plant.duration),
            ("loop.startup_timeout_s", self.looping.startup_timeout_s),
            ("loop.idle_exit_s", self.looping.idle_exit_s),
            ("watchdog.max_abs_qdot", self.watchdog.max_abs_qdot),
            (
                "watchdog.joint_limit_margin",
                self.watchdog.joint_limit_margin,
            ),
            ("payload.left_mass", self.payload.left_mass),
            ("payload.right_mass", self.payload.right_mass),
        ] {
            finite(w, v, 0.0)?;
        }
        if g.home.len() > MAX_JOINTS || g.home.iter().any(|x| !x.is_finite()) {
            return Err(ConfigError::Invalid {
                what: "gains.home".into(),
                reason: format!("needs at most {MAX_JOINTS} finite joint positions"),
            });
        }
        in_ranges(
            "gains",
            &[
                ("velocity_guard", g.velocity_guard, 0.1, 1.0),
                ("k_limit", g.k_limit, 0.0, 50.0),
                ("limit_margin", g.limit_margin, 0.0, 1.0),
                ("limit_brake_s", g.limit_brake_s, 0.0, 1.0),
            ],
        )?;
        in_ranges(
            "log",
            &[("ros_rate_hz", self.log.ros_rate_hz, 0.0, ROS_RATE_MAX_HZ)],
        )?;
        if !(LOG_CAPACITY_MIN..=LOG_CAPACITY_MAX).contains(&self.log.capacity) {
            return Err(ConfigError::Invalid {
                what: "log.capacity".into(),
                reason: format!(
                    "must be in {LOG_CAPACITY_MIN}..={LOG_CAPACITY_MAX} records, got {}",
                    self.log.capacity
                ),
            });
        }
        let p = &self.payload;
        in_ranges(
            "payload",
            &[
                ("left_mass", p.left_mass, 0.0, PAYLOAD_MASS_MAX),
                ("right_mass", p.right_mass, 0.0, PAYLOAD_MASS_MAX),
            ],
        )?;
        check_com("payload.left_com", &p.left_com)?;
        check_com("payload.right_com", &p.right_com)?;
        if !(1..=100_000).contains(&g.damping_every_ticks) {
            return Err(ConfigError::Invalid {
                what: "gains.damping_every_ticks".into(),
                reason: format!("must be in 1..=100000, got {}", g.damping_every_ticks),
            });
        }
        if self.looping.period_us == 0 || self.looping.period_us > 1_000_000 {
            return Err(ConfigError::Invalid {
                what: "loop.period_us".into(),
                reason: "must be in 1..=1000000".into(),
            });
        }
        if self.looping.stats_every_ticks == 0 || self.watchdog.timeout_ticks == 0 {
            return Err(ConfigError::Invalid {
                what: "loop.stats_every_ticks / watchdog.timeout_ticks".into(),
                reason: "must be >= 1".into(),
            });
        }
        if self.plant.spawn && self.plant.command.is_empty() {
            return Err(ConfigError::Invalid {
                what: "plant.command".into(),
                reason: "empty".into(),
            });
        }
        if let Some(gr) = self.gripper {
            if gr.iter().any(|&x| x > 1) {
                return Err(ConfigError::Invalid {
                    what: "gripper".into(),
                    reason: "each must be 0 (open) or 1 (closed)".into(),
                });
            }
        }
        for (i, s) in self.script.iter().enumerate() {
            let what = |k: &str| format!("script[{i}].{k}");
            if !(s.duration.is_finite() && s.duration > 0.0) {
                return Err(ConfigError::Invalid {
                    what: what("duration"),
                    reason: format!("must be > 0, got {}", s.duration),
                });
            }
            for q in [s.left_quat, s.right_quat].into_iter().flatten() {
                let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !n.is_finite() || (n - 1.0).abs() > 1e-3 {
                    return Err(ConfigError::Invalid {
                        what: what("quat"),
                        reason: format!("not a unit quaternion: {q:?}"),
                    });
                }
            }
            let vals = s.left_pos.iter().chain(s.right_pos.iter()).flatten();
            if vals.clone().any(|x| !x.is_finite()) {
                return Err(ConfigError::Invalid {
                    what: what("pos"),
                    reason: "non-finite value".into(),
                });
            }
            let mut ranges = Vec::new();
            if let Some(m) = s.payload_mass {
                ranges.push(("payload_mass[0]", m[0], 0.0, PAYLOAD_MASS_MAX));
                ranges.push(("payload_mass[1]", m[1], 0.0, PAYLOAD_MASS_MAX));
            }
            if let Some(k) = s.k_pos {
                ranges.push(("k_pos", k, 1.0, 1e5));
            }
            if let Some(k) = s.k_rot {
                ranges.push(("k_rot", k, 0.1, 1e4));
            }
            in_ranges(&format!("script[{i}]"), &ranges)?;
            if let Some(c) = s.left_com {
                check_com(&what("left_com"), &c)?;
            }
            if let Some(p) = &s.posture {
                if p.len() > MAX_JOINTS || p.iter().any(|x| !x.is_finite()) {
                    return Err(ConfigError::Invalid {
                        what: what("posture"),
                        reason: format!("needs at most {MAX_JOINTS} finite joint positions"),
                    });
                }
            }
            if let Some(gr) = s.gripper {
                if gr.iter().any(|&x| x > 1) {
                    return Err(ConfigError::Invalid {
                        what: what("gripper"),
                        reason: "each must be 0 (open) or 1 (closed)".into(),
                    });
                }
            }
        }
        if !self.dmp.nu.is_finite() {
            return Err(ConfigError::Invalid {
                what: "dmp.nu".into(),
                reason: "must be finite".into(),
            });
        }
        self.teach.validate()?;
        self.play.validate()?;
        self.needs(self.mode, "mode")?;
        if let Some(m) = self.after_script {
            if m == Mode::Script {
                return Err(ConfigError::Invalid {
                    what: "after_script".into(),
                    reason: "the script cannot follow itself".into(),
                });
            }
            self.needs(m, "after_script")?;
        }
        Ok(())
    }

    /// What mode `m` (given as `key`) needs: a skill for teach, play and dmp, a script for
    /// script.
    fn needs(&self, m: Mode, key: &str) -> Result<(), ConfigError> {
        let missing = match m {
            Mode::Teach if self.teach.skill.is_empty() => {
                Some(("teach.skill", "[teach] skill = \"skill.json\""))
            }
            Mode::Play if self.play.skill.is_empty() => {
                Some(("play.skill", "[play] skill = \"skill.json\""))
            }
            Mode::Dmp if self.dmp.path.is_empty() => {
                Some(("dmp.path", "[dmp] path = \"skill.json\""))
            }
            Mode::Script if self.script.is_empty() => {
                Some(("script", "at least one [[script]] segment"))
            }
            _ => None,
        };
        match missing {
            Some((what, needed)) => Err(ConfigError::Invalid {
                what: what.into(),
                reason: format!("{key} \"{}\" needs {needed}", m.name()),
            }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_config_is_all_defaults() {
        let c = Config::from_toml("", "x").unwrap();
        assert_eq!(c.mode, Mode::Hold);
        assert_eq!(c.looping.period_us, 500);
        assert!(c.gains.home.is_empty());
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        assert!(matches!(
            Config::from_toml("mode = \"fly\"", "x"),
            Err(ConfigError::Parse { .. })
        ));
        assert!(matches!(
            Config::from_toml("[gains]\nk_pos = -1.0", "x"),
            Err(ConfigError::Invalid { .. })
        ));
        assert!(matches!(
            Config::from_toml("[gains]\nkpos = 1.0", "x"),
            Err(ConfigError::Parse { .. })
        ));
        assert!(matches!(
            Config::from_toml("mode = \"script\"", "x"),
            Err(ConfigError::Invalid { .. })
        ));
        assert!(matches!(
            Config::from_toml("[[script]]\nduration = 1.0\nleft_quat = [1, 1, 0, 0]", "x"),
            Err(ConfigError::Invalid { .. })
        ));
        assert!(Config::from_toml(
            "[[script]]\nduration = 1.0\nleft_pos = [0.4, 0.1, 0.9]\ngripper = [1, 0]",
            "x"
        )
        .is_ok());
    }
}

#[cfg(test)]
mod example_tests {
    use super::*;

    #[test]
    fn the_documented_example_scenario_parses() {
        let c =
            Config::from_toml(include_str!("../../../examples/scenario.toml"), "scenario").unwrap();
        assert_eq!(c.mode, Mode::Cartesian);
        assert_eq!(c.payload.left_mass, 0.15);
        let d = Config::default();
        assert_eq!(c.watchdog.timeout_ticks, d.watchdog.timeout_ticks);
        assert_eq!(c.gains.k_pos, d.gains.k_pos);
    }
}
