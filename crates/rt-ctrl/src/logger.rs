//! MCAP logging off the real-time thread.
//!
//! The 2 kHz thread hands fixed-size [`Record`]s to a preallocated single-producer
//! single-consumer ring ([`LogSink::log`]: no allocation, no lock, no I/O; a full ring drops
//! the record and counts it). A logger thread drains the ring into an MCAP file with one
//! channel per stream, flushes a chunk every second (a crash loses at most the last second)
//! and finalises the file when [`Logger::finish`] is called or the logger is dropped.
//!
//! Encoding: MCAP profile `ros2`, zstd-compressed chunks. Every `/pbd/...` channel is `cdr`
//! (little-endian) with a `pbd_msgs/msg/...` `ros2msg` schema generated from the record's
//! [`StructLayout`] (`uint64 seq`, `float64[32] q`, ...), so Foxglove plots the fields and
//! `pbd.log.read_mcap` returns them as numpy arrays. With a [`RosContext`] the log also holds
//! the standard topics that show the robot in a 3D panel ([`crate::ros2`]): the URDF on
//! `/robot_description`, `/joint_states`, `/tf` (every link and both parts), the parts as
//! cylinders (`/parts`) and the wrist wrenches, plus the scenario as MCAP metadata. Time
//! stamps are simulation time, so a lockstep run with the same inputs writes the same messages.

use crate::ros2::{self, Cdr, TfWriter};
use crate::wire::{
    command_layout, field, state_layout, PlantCommand, PlantState, StructLayout, GRIPPER_CLOSED,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The writing end of a bounded single-producer single-consumer queue (an `rtrb` ring,
/// allocated once) that counts the values it had to drop because the ring was full.
pub struct RingProducer<T> {
    inner: rtrb::Producer<T>,
    dropped: Arc<AtomicU64>,
}

/// The reading end of a [`RingProducer`]'s queue.
pub struct RingConsumer<T> {
    inner: rtrb::Consumer<T>,
    dropped: Arc<AtomicU64>,
}

/// A ring holding up to `capacity` values (at least 1).
pub fn ring<T>(capacity: usize) -> (RingProducer<T>, RingConsumer<T>) {
    let (p, c) = rtrb::RingBuffer::new(capacity.max(1));
    let dropped = Arc::new(AtomicU64::new(0));
    (
        RingProducer {
            inner: p,
            dropped: dropped.clone(),
        },
        RingConsumer { inner: c, dropped },
    )
}

impl<T> RingProducer<T> {
    /// Appends `value`; when the ring is full it is counted as dropped and handed back (so the
    /// caller decides where it is freed). Wait-free and allocation-free.
    pub fn push(&mut self, value: T) -> Result<(), T> {
        self.inner.push(value).map_err(|rtrb::PushError::Full(v)| {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            v
        })
    }
}

impl<T> RingConsumer<T> {
    /// Takes the oldest value, if any.
    pub fn pop(&mut self) -> Option<T> {
        self.inner.pop().ok()
    }

    /// How many values the producer had to drop because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// What the controller tracked at a tick: mode, DMP phase and speed scale, the nominal and
/// actual TCP positions of both arms, the nominal cooperative pose (eq. 1-4: absolute
/// position/orientation, relative position/orientation), the task stiffness diagonal and the
/// `W_a` diagonal, and the TCP tracking error (max over both arms, metres).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    pub seq: u64,
    pub sim_time: f64,
    /// A [`crate::config::Mode::code`], or [`crate::config::Mode::SAFE_HOLD_CODE`].
    pub mode: u64,
    pub phase: f64,
    pub nu: f64,
    pub ref_left: [f64; 3],
    pub ref_right: [f64; 3],
    pub tcp_left: [f64; 3],
    pub tcp_right: [f64; 3],
    pub absolute_position: [f64; 3],
    pub absolute_orientation: [f64; 4],
    pub relative_position: [f64; 3],
    pub relative_orientation: [f64; 4],
    pub stiffness: [f64; 12],
    pub w_a: [f64; 6],
    pub tracking_error: f64,
    /// Teach mode: refinement cycles so far (eq. 19-20).
    pub cycle: u64,
    /// Teach mode: direction along the path, +1 forward, -1 backward, 0 before the first push.
    pub direction: f64,
    /// Teach mode: the operator's push inferred from the impedance deviation (eq. 17),
    /// `[F_a, M_a, F_r, M_r]`.
    pub f_inferred: [f64; 12],
    /// Teach and play mode: the measured absolute/relative wrench `F_e`, robot on environment
    /// (eq. 21-24).
    pub f_measured: [f64; 12],
    /// Teach mode: estimated environment stiffness `[Sigma_a, Sigma_r]` (eq. 25) [N/m]; play
    /// mode: the learned one at the current phase (what eq. 34 subtracts).
    pub sigma: [f64; 6],
    /// Play mode: the learned force profile at the current phase, `F_d` of eq. 29.
    pub f_desired: [f64; 12],
}

/// Loop statistics over the last reporting window (microseconds).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopStatsSample {
    pub seq: u64,
    pub sim_time: f64,
    pub ticks: u64,
    pub overruns: u64,
    pub compute_p50_us: f64,
    pub compute_p99_us: f64,
    pub compute_p999_us: f64,
    pub compute_max_us: f64,
    pub jitter_p50_us: f64,
    pub jitter_p99_us: f64,
    pub jitter_p999_us: f64,
    pub jitter_max_us: f64,
}

/// What an [`EventSample`] reports; the logger writes its description as text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum EventKind {
    Started = 1,
    ModeChanged = 2,
    Segment = 3,
    GripperChanged = 4,
    ServiceRequest = 5,
    PlantTimeout = 10,
    WrongSequence = 11,
    BadState = 12,
    SafeHold = 13,
    Recovered = 14,
    PlantLost = 15,
    CommandFault = 16,
    TorqueSaturated = 20,
    Stopped = 30,
    TeachTurn = 40,
    DmpHandover = 41,
    SkillSaved = 42,
    SaveFailed = 43,
    ReencodeFailed = 44,
    PlayStarted = 50,
    PlayFinished = 51,
    NuScale = 52,
}

impl EventKind {
    /// All kinds.
    pub const ALL: [EventKind; 22] = [
        Self::Started,
        Self::ModeChanged,
        Self::Segment,
        Self::GripperChanged,
        Self::ServiceRequest,
        Self::PlantTimeout,
        Self::WrongSequence,
        Self::BadState,
        Self::SafeHold,
        Self::Recovered,
        Self::PlantLost,
        Self::CommandFault,
        Self::TorqueSaturated,
        Self::Stopped,
        Self::TeachTurn,
        Self::DmpHandover,
        Self::SkillSaved,
        Self::SaveFailed,
        Self::ReencodeFailed,
        Self::PlayStarted,
        Self::PlayFinished,
        Self::NuScale,
    ];

    /// The kind with this numeric code.
    pub fn from_code(code: u64) -> Option<EventKind> {
        Self::ALL.iter().copied().find(|k| *k as u64 == code)
    }

    pub fn describe(self) -> &'static str {
        match self {
            Self::Started => "controller started",
            Self::ModeChanged => "mode changed (value = new mode code)",
            Self::Segment => "script segment started (value = segment index)",
            Self::GripperChanged => "gripper command changed (value = left + 2 right)",
            Self::ServiceRequest => "control service request handled (value = request kind)",
            Self::PlantTimeout => "plant silent past the watchdog limit (value = silent ticks)",
            Self::WrongSequence => {
                "state with an unexpected sequence number (value = received seq)"
            }
            Self::BadState => "state with NaN/inf or out-of-range values (value: i position of joint i, 100 + i its velocity, 200 other fields, 300 + v layout version v)",
            Self::SafeHold => "entered safe hold (damping, no task force)",
            Self::Recovered => "healthy plant again, left safe hold",
            Self::PlantLost => "plant lost",
            Self::CommandFault => {
                "the active mode commanded a non-finite torque or its law rejected its input (value = joint index, 400: rejected): safe hold until a mode is set"
            }
            Self::TorqueSaturated => "torque saturated at the effort limit (value = number of joints saturated)",
            Self::Stopped => "controller stopped",
            Self::TeachTurn => "teach: direction changed, the stretch is blended (value = cycle)",
            Self::DmpHandover => {
                "teach: re-encoded DMP took over at the current phase (value = re-encode ms)"
            }
            Self::SkillSaved => "teach: refined skill written (value = cycles)",
            Self::SaveFailed => "teach: the refined skill could not be written",
            Self::ReencodeFailed => "teach: blending or re-encoding failed, the DMP is kept",
            Self::PlayStarted => {
                "play: at the initial configuration, the skill starts (value = move time s)"
            }
            Self::PlayFinished => "play: the skill's phase reached its end (value = skill s)",
            Self::NuScale => "play: operator speed scale set (value = nu_scale)",
        }
    }
}

/// A discrete event: `kind` as [`EventKind`] and one number whose meaning the kind states.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventSample {
    pub seq: u64,
    pub sim_time: f64,
    pub kind: EventKind,
    pub value: f64,
}

/// Anything the real-time thread logs.
// the records travel by value through a preallocated ring: boxing the large variant would
// allocate on the loop
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub enum Record {
    State(PlantState),
    /// A command with the simulation time of the state it answers.
    Command(PlantCommand, f64),
    Reference(ReferenceSample),
    LoopStats(LoopStatsSample),
    Event(EventSample),
}

/// Layout of [`ReferenceSample`].
pub fn reference_layout() -> StructLayout {
    StructLayout {
        type_name: "pbd::ReferenceSample",
        size: size_of::<ReferenceSample>(),
        align: align_of::<ReferenceSample>(),
        fields: vec![
            field!(ReferenceSample, seq, "u64", 1),
            field!(ReferenceSample, sim_time, "f64", 1),
            field!(ReferenceSample, mode, "u64", 1),
            field!(ReferenceSample, phase, "f64", 1),
            field!(ReferenceSample, nu, "f64", 1),
            field!(ReferenceSample, ref_left, "f64", 3),
            field!(ReferenceSample, ref_right, "f64", 3),
            field!(ReferenceSample, tcp_left, "f64", 3),
            field!(ReferenceSample, tcp_right, "f64", 3),
            field!(ReferenceSample, absolute_position, "f64", 3),
            field!(ReferenceSample, absolute_orientation, "f64", 4),
            field!(ReferenceSample, relative_position, "f64", 3),
            field!(ReferenceSample, relative_orientation, "f64", 4),
            field!(ReferenceSample, stiffness, "f64", 12),
            field!(ReferenceSample, w_a, "f64", 6),
            field!(ReferenceSample, tracking_error, "f64", 1),
            field!(ReferenceSample, cycle, "u64", 1),
            field!(ReferenceSample, direction, "f64", 1),
            field!(ReferenceSample, f_inferred, "f64", 12),
            field!(ReferenceSample, f_measured, "f64", 12),
            field!(ReferenceSample, sigma, "f64", 6),
            field!(ReferenceSample, f_desired, "f64", 12),
        ],
    }
}

/// Layout of [`LoopStatsSample`].
pub fn loop_stats_layout() -> StructLayout {
    StructLayout {
        type_name: "pbd::LoopStatsSample",
        size: size_of::<LoopStatsSample>(),
        align: align_of::<LoopStatsSample>(),
        fields: vec![
            field!(LoopStatsSample, seq, "u64", 1),
            field!(LoopStatsSample, sim_time, "f64", 1),
            field!(LoopStatsSample, ticks, "u64", 1),
            field!(LoopStatsSample, overruns, "u64", 1),
            field!(LoopStatsSample, compute_p50_us, "f64", 1),
            field!(LoopStatsSample, compute_p99_us, "f64", 1),
            field!(LoopStatsSample, compute_p999_us, "f64", 1),
            field!(LoopStatsSample, compute_max_us, "f64", 1),
            field!(LoopStatsSample, jitter_p50_us, "f64", 1),
            field!(LoopStatsSample, jitter_p99_us, "f64", 1),
            field!(LoopStatsSample, jitter_p999_us, "f64", 1),
            field!(LoopStatsSample, jitter_max_us, "f64", 1),
        ],
    }
}

/// The `ros2msg` schema text of a dense layout of `u64`/`f64` fields.
pub fn ros2msg_schema(layout: &StructLayout) -> String {
    layout
        .fields
        .iter()
        .map(|f| {
            let ty = if f.elem == "u64" { "uint64" } else { "float64" };
            if f.count == 1 {
                format!("{ty} {}\n", f.name)
            } else {
                format!("{ty}[{}] {}\n", f.count, f.name)
            }
        })
        .collect()
}

/// Topics of the log channels.
pub mod topic {
    pub const STATE: &str = "/pbd/state";
    pub const COMMAND: &str = "/pbd/command";
    pub const REFERENCE: &str = "/pbd/reference";
    pub const LOOP_STATS: &str = "/pbd/loop_stats";
    pub const EVENTS: &str = "/pbd/events";
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
    pub const JOINT_STATES: &str = "/joint_states";
    pub const TF: &str = "/tf";
    pub const WRENCH_LEFT: &str = "/left_wrist/wrench";
    pub const WRENCH_RIGHT: &str = "/right_wrist/wrench";
    pub const PARTS: &str = "/parts";
}

/// What the standard ROS 2 topics need (`docs/architecture.md`, "The log").
pub struct RosContext {
    /// The robot description (URDF text): published once on `/robot_description` and used
    /// for the link transforms on `/tf`.
    pub urdf: String,
    /// The scenario (TOML text), stored as MCAP metadata `scenario`.
    pub scenario: String,
    /// Period of `/joint_states`, `/tf`, `/parts` and the wrenches in simulation time [s].
    pub period_s: f64,
    /// The TCP frames (left, right) of the description.
    pub tool_frames: [String; 2],
    /// The wrist F/T sensor frames (left, right): the wrenches' `frame_id`.
    pub ft_frames: [String; 2],
    /// Place the assembly scene's tubes in the hands (`/tf`, `/parts`).
    pub parts: bool,
}

/// The standard channels and what writing them needs.
struct RosChannels {
    joint_states: u16,
    tf: u16,
    wrench: [u16; 2],
    /// `/parts`, when there are parts to place.
    parts: Option<u16>,
    tf_writer: TfWriter,
    /// The robot's joints in wire order (the first `n` entries of the state's arrays).
    joint_names: Vec<String>,
    ft_frames: [String; 2],
    period_s: f64,
    /// Simulation time of the next messages, and of the last state seen [s].
    next_time: f64,
    last_time: f64,
}

const EVENT_SCHEMA: &str =
    "uint64 seq\nfloat64 sim_time\nuint64 kind\nfloat64 value\nstring text\n";

/// Why the log could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("log file {path}: {detail}")]
    Io { path: PathBuf, detail: String },
    #[error("the logger thread panicked")]
    Panicked,
    #[error("log file {path}: robot description: {detail}")]
    Robot { path: PathBuf, detail: String },
}

/// What the logger wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogSummary {
    pub messages: u64,
    /// Records the real-time thread dropped because the ring was full.
    pub dropped: u64,
}

/// The real-time side of the logger.
pub struct LogSink {
    producer: RingProducer<Record>,
}

impl LogSink {
    /// Queues a record for the logger thread. Never blocks or allocates.
    pub fn log(&mut self, record: Record) {
        // a full ring drops the record (counted in the summary)
        let _ = self.producer.push(record);
    }
}

/// The logger thread; finalise the file with [`Logger::finish`] (dropping it does the same).
pub struct Logger {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<LogSummary, LogError>>>,
}

struct Channels {
    state: u16,
    command: u16,
    reference: u16,
    loop_stats: u16,
    events: u16,
}

type McapWriter = mcap::Writer<BufWriter<File>>;

/// The schema name of a `pbd` record type (`pbd_msgs/msg/PlantState`, ...).
fn pbd_msg(name: &str) -> String {
    format!("pbd_msgs/msg/{name}")
}

fn add(writer: &mut McapWriter, topic: &str, name: &str, schema: &str) -> mcap::McapResult<u16> {
    let schema_id = writer.add_schema(name, "ros2msg", schema.as_bytes())?;
    writer.add_channel(schema_id, topic, "cdr", &BTreeMap::new())
}

/// The bytes of a dense `repr(C)` struct of `u64`/`f64` fields.
fn raw_bytes<T: Copy>(value: &T) -> &[u8] {
    // SAFETY: the record types are `repr(C)`, made of `u64`/`f64` only and dense (no padding:
    // see the layout tests), so every byte is initialised.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) }
}

impl Logger {
    /// Creates `path` and starts the logger thread with a ring of `capacity` records; with
    /// `ros` the log also holds the standard ROS 2 topics.
    pub fn start(
        path: &Path,
        capacity: usize,
        ros: Option<&RosContext>,
    ) -> Result<(LogSink, Logger), LogError> {
        let io = |e: &dyn std::fmt::Display| LogError::Io {
            path: path.to_path_buf(),
            detail: e.to_string(),
        };
        // the description is checked before the file is created
        let tf_writer = match ros {
            Some(r) => {
                let robot = |detail: String| LogError::Robot {
                    path: path.to_path_buf(),
                    detail,
                };
                let [left, right] = &r.tool_frames;
                let model = pbd_dualarm::Model::from_urdf_str(&r.urdf, left, right)
                    .map_err(|e| robot(e.to_string()))?;
                let names = model.joint_names_in_urdf_order();
                if names.len() > crate::wire::MAX_JOINTS {
                    return Err(robot(format!(
                        "{} joints, the wire carries at most {}",
                        names.len(),
                        crate::wire::MAX_JOINTS
                    )));
                }
                Some((TfWriter::new(model, &names, r.parts).map_err(robot)?, names))
            }
            None => None,
        };
        let file = File::create(path).map_err(|e| io(&e))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("ros2");
        let mut writer =
            McapWriter::with_options(BufWriter::new(file), options).map_err(|e| io(&e))?;
        let channels = (|| -> mcap::McapResult<Channels> {
            Ok(Channels {
                state: add(
                    &mut writer,
                    topic::STATE,
                    &pbd_msg("PlantState"),
                    &ros2msg_schema(&state_layout()),
                )?,
                command: add(
                    &mut writer,
                    topic::COMMAND,
                    &pbd_msg("PlantCommand"),
                    &ros2msg_schema(&command_layout()),
                )?,
                reference: add(
                    &mut writer,
                    topic::REFERENCE,
                    &pbd_msg("ReferenceSample"),
                    &ros2msg_schema(&reference_layout()),
                )?,
                loop_stats: add(
                    &mut writer,
                    topic::LOOP_STATS,
                    &pbd_msg("LoopStatsSample"),
                    &ros2msg_schema(&loop_stats_layout()),
                )?,
                events: add(&mut writer, topic::EVENTS, &pbd_msg("Event"), EVENT_SCHEMA)?,
            })
        })()
        .map_err(|e| io(&e))?;
        let ros_channels = match (ros, tf_writer) {
            (Some(r), Some(tf_writer)) => {
                Some(start_ros(&mut writer, r, tf_writer).map_err(|e| io(&e))?)
            }
            _ => None,
        };
        let (producer, consumer) = ring(capacity);
        let stop = Arc::new(AtomicBool::new(false));
        let thread_stop = stop.clone();
        let thread_path = path.to_path_buf();
        let thread = std::thread::Builder::new()
            .name("pbd-logger".into())
            .spawn(move || {
                // the logger yields to the real-time thread and the plant: lowest CFS weight
                // SAFETY: plain syscalls on the calling thread.
                unsafe {
                    let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
                    libc::setpriority(libc::PRIO_PROCESS, tid, 19);
                }
                drain(
                    writer,
                    channels,
                    ros_channels,
                    consumer,
                    &thread_stop,
                    &thread_path,
                )
            })
            .map_err(|e| io(&e))?;
        Ok((
            LogSink { producer },
            Logger {
                stop,
                thread: Some(thread),
            },
        ))
    }

    /// Writes what is queued, finalises the file and returns what was written.
    pub fn finish(mut self) -> Result<LogSummary, LogError> {
        self.stop_and_join()
    }

    fn stop_and_join(&mut self) -> Result<LogSummary, LogError> {
        self.stop.store(true, Ordering::Release);
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| LogError::Panicked)?,
            None => Err(LogError::Panicked),
        }
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.stop_and_join();
        }
    }
}

/// Adds the standard channels, writes the robot description and the scenario.
fn start_ros(
    writer: &mut McapWriter,
    r: &RosContext,
    (tf_writer, joint_names): (TfWriter, Vec<String>),
) -> mcap::McapResult<RosChannels> {
    let (name, text) = ros2::string_schema();
    let description = add(writer, topic::ROBOT_DESCRIPTION, name, &text)?;
    let (name, text) = ros2::joint_state_schema();
    let joint_states = add(writer, topic::JOINT_STATES, name, &text)?;
    let (name, text) = ros2::tf_schema();
    let tf = add(writer, topic::TF, name, &text)?;
    let (name, text) = ros2::wrench_schema();
    let wrench = [
        add(writer, topic::WRENCH_LEFT, name, &text)?,
        add(writer, topic::WRENCH_RIGHT, name, &text)?,
    ];
    let (name, text) = ros2::marker_array_schema();
    let parts = if tf_writer.parts().is_empty() {
        None
    } else {
        Some(add(writer, topic::PARTS, name, &text)?)
    };
    let mut buf = Vec::with_capacity(r.urdf.len() + 16);
    Cdr::new(&mut buf).string(&r.urdf);
    write_message(writer, description, 0, 0.0, &buf)?;
    writer.write_metadata(&mcap::records::Metadata {
        name: "scenario".into(),
        metadata: BTreeMap::from([("toml".to_string(), r.scenario.clone())]),
    })?;
    Ok(RosChannels {
        joint_states,
        tf,
        wrench,
        parts,
        tf_writer,
        joint_names,
        ft_frames: r.ft_frames.clone(),
        period_s: r.period_s,
        next_time: 0.0,
        last_time: 0.0,
    })
}

fn write_message(
    writer: &mut McapWriter,
    channel_id: u16,
    seq: u64,
    sim_time: f64,
    data: &[u8],
) -> mcap::McapResult<()> {
    let nanos = ros2::sim_nanos(sim_time);
    writer.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id,
            sequence: seq as u32,
            log_time: nanos,
            publish_time: nanos,
        },
        data,
    )
}

impl RosChannels {
    /// Writes the standard topics of state `s` when their period has passed; the number of
    /// messages written.
    fn write(
        &mut self,
        writer: &mut McapWriter,
        buf: &mut Vec<u8>,
        s: &PlantState,
    ) -> mcap::McapResult<u64> {
        if !s.sim_time.is_finite() {
            return Ok(0); // a bad state (the controller's watchdog reports it)
        }
        if s.sim_time < self.last_time {
            self.next_time = s.sim_time; // the plant's clock started again
        }
        self.last_time = s.sim_time;
        if s.sim_time < self.next_time {
            return Ok(0);
        }
        self.next_time = ((s.sim_time / self.period_s).floor() + 1.0) * self.period_s;
        let t = s.sim_time;
        let mut cdr = Cdr::new(buf);
        cdr.header(t, "");
        let n = self.joint_names.len();
        cdr.strings(&self.joint_names);
        cdr.f64s(&s.q[..n]);
        cdr.f64s(&s.qdot[..n]);
        cdr.f64s(&s.tau_measured[..n]);
        write_message(writer, self.joint_states, s.seq, t, buf)?;
        let mut written = 1;
        for (arm, w) in [&s.wrench_left, &s.wrench_right].into_iter().enumerate() {
            Cdr::new(buf).wrench(t, &self.ft_frames[arm], w);
            write_message(writer, self.wrench[arm], s.seq, t, buf)?;
            written += 1;
        }
        let closed = s.gripper_state.map(|g| g == GRIPPER_CLOSED);
        if self.tf_writer.encode(buf, t, &s.q, closed) {
            write_message(writer, self.tf, s.seq, t, buf)?;
            written += 1;
        }
        if let Some(parts) = self.parts {
            ros2::encode_parts(buf, t, self.tf_writer.parts());
            write_message(writer, parts, s.seq, t, buf)?;
            written += 1;
        }
        Ok(written)
    }
}

fn drain(
    mut writer: McapWriter,
    ch: Channels,
    mut ros: Option<RosChannels>,
    mut consumer: RingConsumer<Record>,
    stop: &AtomicBool,
    path: &Path,
) -> Result<LogSummary, LogError> {
    let io = |e: mcap::McapError| LogError::Io {
        path: path.to_path_buf(),
        detail: e.to_string(),
    };
    let mut buf = Vec::with_capacity(1024);
    let mut messages = 0u64;
    let mut last_flush = Instant::now();
    loop {
        // Read the flag before draining: whatever was queued before `finish` gets written.
        let stopping = stop.load(Ordering::Acquire);
        let mut drained_any = false;
        while let Some(record) = consumer.pop() {
            drained_any = true;
            let (channel_id, seq, sim_time) = match &record {
                Record::State(s) => (ch.state, s.seq, s.sim_time),
                Record::Command(c, t) => (ch.command, c.seq, *t),
                Record::Reference(r) => (ch.reference, r.seq, r.sim_time),
                Record::LoopStats(l) => (ch.loop_stats, l.seq, l.sim_time),
                Record::Event(e) => (ch.events, e.seq, e.sim_time),
            };
            let mut cdr = Cdr::new(&mut buf);
            match &record {
                Record::State(s) => cdr.dense(raw_bytes(s)),
                Record::Command(c, _) => cdr.dense(raw_bytes(c)),
                Record::Reference(r) => cdr.dense(raw_bytes(r)),
                Record::LoopStats(l) => cdr.dense(raw_bytes(l)),
                Record::Event(e) => {
                    cdr.u64(e.seq);
                    cdr.f64(e.sim_time);
                    cdr.u64(e.kind as u64);
                    cdr.f64(e.value);
                    cdr.string(e.kind.describe());
                }
            }
            write_message(&mut writer, channel_id, seq, sim_time, &buf).map_err(io)?;
            messages += 1;
            if let (Record::State(s), Some(r)) = (&record, ros.as_mut()) {
                messages += r.write(&mut writer, &mut buf, s).map_err(io)?;
            }
        }
        if stopping {
            break;
        }
        if last_flush.elapsed() >= Duration::from_secs(1) {
            writer.flush().map_err(io)?;
            last_flush = Instant::now();
        }
        if !drained_any {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    writer.finish().map_err(io)?;
    Ok(LogSummary {
        messages,
        dropped: consumer.dropped(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::wire::check_dense;

    #[test]
    fn record_layouts_are_dense() {
        check_dense(&reference_layout());
        check_dense(&loop_stats_layout());
        assert!(ros2msg_schema(&reference_layout()).contains("float64[3] tcp_left\n"));
        assert!(ros2msg_schema(&state_layout()).starts_with("uint64 seq\n"));
    }

    #[test]
    fn ring_keeps_order_and_counts_drops() {
        let (mut p, mut c) = ring::<u64>(4);
        for i in 0..6 {
            let _ = p.push(i);
        }
        assert_eq!(c.dropped(), 2);
        assert_eq!(p.push(7), Err(7), "a full ring hands the value back");
        let got: Vec<u64> = std::iter::from_fn(|| c.pop()).collect();
        assert_eq!(got, vec![0, 1, 2, 3]);
        assert_eq!(p.push(9), Ok(()));
        assert_eq!(c.pop(), Some(9));
    }

    #[test]
    fn writes_a_readable_mcap_file() {
        let dir = std::env::temp_dir().join(format!("pbd-logger-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mcap");
        let (mut sink, logger) = Logger::start(&path, 1024, None).unwrap();
        for k in 0..100u64 {
            let st = PlantState {
                seq: k,
                sim_time: k as f64 * 5e-4,
                ..PlantState::default()
            };
            sink.log(Record::State(st));
            sink.log(Record::Command(
                PlantCommand {
                    seq: k,
                    ..PlantCommand::default()
                },
                st.sim_time,
            ));
        }
        sink.log(Record::Event(EventSample {
            seq: 99,
            sim_time: 0.05,
            kind: EventKind::SafeHold,
            value: 1.0,
        }));
        let summary = logger.finish().unwrap();
        assert_eq!(summary.messages, 201);
        assert_eq!(summary.dropped, 0);
        let bytes = std::fs::read(&path).unwrap();
        let mut n_state = 0;
        let mut n_event = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            match m.channel.topic.as_str() {
                topic::STATE => {
                    assert_eq!(m.data.len(), 4 + size_of::<PlantState>());
                    n_state += 1
                }
                topic::EVENTS => {
                    let text = &m.data[4 + 32 + 4..m.data.len() - 1];
                    assert_eq!(text, EventKind::SafeHold.describe().as_bytes());
                    n_event += 1
                }
                _ => {}
            }
        }
        assert_eq!((n_state, n_event), (100, 1));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// The standard topics come at their rate of simulation time, survive absurd and
    /// non-finite clocks (no endless catch-up) and resume when the plant's clock restarts.
    #[test]
    fn ros_topics_follow_the_simulation_clock() {
        let dir = std::env::temp_dir().join(format!("pbd-logger-ros-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mcap");
        let ros = RosContext {
            urdf: crate::controller::DEFAULT_URDF.into(),
            scenario: "mode = \"hold\"\n".into(),
            period_s: 0.01,
            tool_frames: ["left_tcp".into(), "right_tcp".into()],
            ft_frames: ["left_ft_sensor".into(), "right_ft_sensor".into()],
            parts: true,
        };
        let (mut sink, logger) = Logger::start(&path, 4096, Some(&ros)).unwrap();
        // 0.1 s at 2 kHz, a clock of 1e30 s, NaN, then 0.1 s again from 0
        let times = (0..200)
            .map(|k| k as f64 * 5e-4)
            .chain([1e30, f64::NAN])
            .chain((0..200).map(|k| k as f64 * 5e-4));
        for (k, sim_time) in times.enumerate() {
            let st = PlantState {
                seq: k as u64,
                sim_time,
                ..PlantState::default()
            };
            sink.log(Record::State(st));
        }
        logger.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let mut count = BTreeMap::<String, usize>::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            *count.entry(m.unwrap().channel.topic.clone()).or_default() += 1;
        }
        // 10 per 0.1 s run, 1 at 1e30, none at NaN
        assert_eq!(count[topic::TF], 21);
        assert_eq!(count[topic::JOINT_STATES], 21);
        assert_eq!(count[topic::PARTS], 21);
        assert_eq!(count[topic::ROBOT_DESCRIPTION], 1);
        assert_eq!(count[topic::STATE], 402);
        std::fs::remove_dir_all(&dir).ok();
    }
}
