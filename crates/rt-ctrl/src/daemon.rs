//! `pbd-ctrl run`: the controller loop with its plant process, watchdog, pacing and log.
//!
//! Start-up (allocations allowed): the robot model and every buffer ([`Controller::new`]), the
//! iceoryx2 ports (dead nodes' resources cleaned first), the logger thread and its ring, the
//! histograms; then the plant child is spawned (`plant.command`, then `--prefix P --duration T`
//! and `plant.args`, with `PYTHONPATH=plant.pythonpath`, `PR_SET_PDEATHSIG` so it dies with the
//! daemon even on `SIGKILL`). The loop (no allocation): receive state k, [`Controller::tick`],
//! send command k, queue state/command/reference/events for the logger; every
//! `stats_every_ticks` a loop-statistics record. With `loop.paced` each tick starts on an
//! absolute deadline (`clock_nanosleep(TIMER_ABSTIME)`), after `SCHED_FIFO`/`mlockall` were
//! requested (warning and fallback when refused).
//!
//! Ends on SIGINT/SIGTERM, on the plant's exit (normal at the end of its duration; a crash is a
//! `PlantLost` event; an exit before the first state ends the run at once, `ended_by`
//! `plant-exited-at-start`, exit status 1) or after `loop.idle_exit_s` of silence; the log is
//! finalised in every case and the child is terminated and reaped.

use core::time::Duration;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Instant;

use crate::config::{Config, Mode};
use crate::controller::{Controller, ControllerError, Events};
use crate::ipc::{IceoryxPlant, IpcSettings, WaitMode};
use crate::logger::{
    EventKind, EventSample, LogError, LogSink, LogSummary, Logger, Record, ReferenceSample,
    RosContext,
};
use crate::pacing;
use crate::plant::{Plant, PlantError};
use crate::stats::{LoopMeter, Summary};
use crate::wire::{PlantCommand, PlantState};

/// Why a run could not start or failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Controller set-up.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// Transport.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// Log file.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The plant process could not be started.
    #[error("starting the plant {command:?}: {detail}")]
    Spawn {
        /// The command line.
        command: Vec<String>,
        /// The OS error.
        detail: String,
    },
}

/// Why a run ended (`ended_by` in the run summary, by [`EndReason::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndReason {
    /// The spawned plant ran its duration and exited.
    PlantFinished,
    /// A `stop` request on the control service.
    StopRequest,
    /// SIGTERM or SIGINT.
    Signal,
    /// An external plant was silent for `[loop] idle_exit_s`.
    IdleTimeout,
    /// The spawned plant exited before its first state.
    PlantExitedAtStart,
    /// No first state within `[loop] startup_timeout_s`.
    StartupTimeout,
    /// The spawned plant exited with an error while running.
    PlantLost,
    /// The iceoryx2 transport failed.
    TransportError,
    /// The plant's first state is of another robot (joint count or names).
    WrongRobot,
}

impl EndReason {
    /// The name in the run summary.
    pub fn name(self) -> &'static str {
        match self {
            EndReason::PlantFinished => "plant-finished",
            EndReason::StopRequest => "stop-request",
            EndReason::Signal => "signal",
            EndReason::IdleTimeout => "idle-timeout",
            EndReason::PlantExitedAtStart => "plant-exited-at-start",
            EndReason::StartupTimeout => "startup-timeout",
            EndReason::PlantLost => "plant-lost",
            EndReason::TransportError => "transport-error",
            EndReason::WrongRobot => "wrong-robot",
        }
    }

    /// A run that ended this way failed (`pbd-ctrl run` exits 1).
    pub fn is_failure(self) -> bool {
        matches!(
            self,
            EndReason::PlantExitedAtStart
                | EndReason::StartupTimeout
                | EndReason::PlantLost
                | EndReason::TransportError
                | EndReason::WrongRobot
        )
    }
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Ticks answered.
    pub ticks: u64,
    /// Why the loop ended.
    pub ended_by: EndReason,
    /// Watchdog faults (events of the fault kinds).
    pub faults: u64,
    /// Controller compute time per tick ([`Controller::tick`]: checks, model, control law;
    /// without the transport's send).
    pub compute: Summary,
    /// Wake-up latency against the deadline (paced only).
    pub jitter: Summary,
    /// Deadlines missed (paced only): a tick that ends `k` periods late misses `k`.
    pub overruns: u64,
    /// The longest run of consecutive missed deadlines (paced only); a robot interface such as
    /// Franka's stops after 20 lost packets.
    pub overrun_run_max: u64,
    /// Wall time of the loop [s].
    pub wall_s: f64,
    /// Simulated time covered [s].
    pub sim_s: f64,
    /// RMS and max of the TCP tracking error in Cartesian modes [m].
    pub tracking_rms: f64,
    /// Max tracking error [m].
    pub tracking_max: f64,
    /// The plant's exit status code (spawned plant).
    pub plant_exit: Option<i32>,
    /// What the logger wrote.
    pub log: Option<LogSummary>,
    /// Real-time scheduling obtained (paced).
    pub realtime: Option<pacing::RealtimeStatus>,
    /// Whether the script finished.
    pub script_done: bool,
    /// Teach mode: counters at the end, and the refined skill written (`Ok(path)`) or why not.
    pub teach: Option<(crate::teach::TeachStatus, Option<Result<String, String>>)>,
    /// Play mode: progress at the end (stage, times of the skill's start, release and end).
    pub play: Option<crate::controller::PlayStatus>,
    /// Ticks on which the velocity brake of the Cartesian law acted on some joint.
    pub velocity_braked: u64,
}

impl RunSummary {
    /// One JSON line (`{"pbd_ctrl": {...}}`); non-finite numbers are `null`.
    pub fn to_json(&self) -> String {
        let (msgs, dropped) = self
            .log
            .as_ref()
            .map_or((0, 0), |l| (l.messages, l.dropped));
        serde_json::json!({ "pbd_ctrl": {
            "ticks": self.ticks,
            "ended_by": self.ended_by.name(),
            "faults": self.faults,
            "compute": self.compute.to_json(),
            "jitter": self.jitter.to_json(),
            "overruns": self.overruns,
            "overrun_run_max": self.overrun_run_max,
            "wall_s": self.wall_s,
            "sim_s": self.sim_s,
            "realtime_factor": if self.wall_s > 0.0 { self.sim_s / self.wall_s } else { 0.0 },
            "tracking_rms_mm": self.tracking_rms * 1e3,
            "tracking_max_mm": self.tracking_max * 1e3,
            "plant_exit": self.plant_exit,
            "log_messages": msgs,
            "log_dropped": dropped,
            "sched_fifo": self.realtime.as_ref().is_some_and(|r| r.fifo),
            "mlockall": self.realtime.as_ref().is_some_and(|r| r.locked),
            "script_done": self.script_done,
            "velocity_braked": self.velocity_braked,
            "teach": self.teach_json(),
            "play": self.play_json(),
        }})
        .to_string()
    }

    fn play_json(&self) -> serde_json::Value {
        let Some(p) = &self.play else {
            return serde_json::Value::Null;
        };
        let t = |v: f64| serde_json::Value::from(if v.is_finite() { Some(v) } else { None });
        serde_json::json!({
            "stage": p.stage.name(),
            "phase": p.phase,
            "nu_scale": p.nu_scale,
            "move_s": t(p.move_s),
            "skill_start_s": t(p.skill_start),
            "release_s": t(p.release),
            "skill_end_s": t(p.skill_end),
            // the execution time of the skill: start to release (end without a release)
            "execution_s": t(if p.release.is_finite() { p.release } else { p.skill_end } - p.skill_start),
        })
    }

    fn teach_json(&self) -> serde_json::Value {
        let Some((t, saved)) = &self.teach else {
            return serde_json::Value::Null;
        };
        let saved = match saved {
            None => serde_json::Value::Null,
            Some(Ok(p)) => serde_json::json!({ "ok": true, "path": p }),
            Some(Err(e)) => serde_json::json!({ "ok": false, "error": e }),
        };
        serde_json::json!({
            "cycles": t.cycle,
            "handovers": t.handovers,
            "phase": t.phase,
            "dropped": t.dropped,
            "saved": saved,
        })
    }
}

/// How long one wait for the plant's first state lasts before the daemon looks whether the
/// plant process is still alive.
const STARTUP_SLICE: Duration = Duration::from_millis(100);

/// The supervised plant process: terminated (SIGTERM, then SIGKILL after 2 s) and reaped
/// when dropped.
pub struct PlantChild {
    child: Option<Child>,
    status: Option<ExitStatus>,
}

impl PlantChild {
    /// Spawns `cfg.plant.command` for `prefix`.
    pub fn spawn(cfg: &Config, prefix: &str) -> Result<PlantChild, RunError> {
        let p = &cfg.plant;
        let mut argv: Vec<String> = p.command.clone();
        argv.extend([
            "--prefix".to_string(),
            prefix.to_string(),
            "--duration".to_string(),
            format!("{}", p.duration),
            // one tick of the controller is one step of the plant
            "--timestep".to_string(),
            format!("{}", cfg.looping.period_us as f64 * 1e-6),
        ]);
        if p.spin {
            argv.push("--spin".into());
        }
        if !p.record.is_empty() {
            argv.extend(["--record".to_string(), p.record.clone()]);
        }
        if !cfg.urdf.is_empty() {
            // the plant simulates the robot the controller models
            let [tl, tr] = cfg.tool_frames();
            let [fl, fr] = &cfg.payload.sensor_frames;
            argv.extend(
                [
                    "--urdf",
                    &cfg.urdf,
                    "--tool-frames",
                    tl,
                    tr,
                    "--ft-frames",
                    fl,
                    fr,
                ]
                .map(String::from),
            );
        }
        argv.extend(p.args.iter().cloned());
        let mut cmd = Command::new(&argv[0]);
        cmd.args(&argv[1..]).stdin(Stdio::null());
        if !p.pythonpath.is_empty() {
            let pp = match std::env::var("PYTHONPATH") {
                Ok(old) if !old.is_empty() => format!("{}:{old}", p.pythonpath),
                _ => p.pythonpath.clone(),
            };
            cmd.env("PYTHONPATH", pp);
        }
        // SAFETY: prctl is async-signal-safe; it only asks the kernel to SIGKILL the child
        // when this process dies, so the plant is never orphaned.
        let pin = cfg.looping.cpu;
        let ncpu = crate::pacing::n_cpus();
        unsafe {
            use std::os::unix::process::CommandExt;
            cmd.pre_exec(move || {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                if pin >= 0 {
                    // the plant keeps off the loop's CPU
                    crate::pacing::set_affinity_of(pin as usize, true, ncpu);
                }
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|e| RunError::Spawn {
            command: argv.clone(),
            detail: e.to_string(),
        })?;
        Ok(PlantChild {
            child: Some(child),
            status: None,
        })
    }

    /// The child's pid.
    pub fn id(&self) -> Option<u32> {
        self.child.as_ref().map(|c| c.id())
    }

    /// The exit status if the child has exited (reaps it).
    pub fn try_exit(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            if let Some(c) = self.child.as_mut() {
                if let Ok(Some(s)) = c.try_wait() {
                    self.status = Some(s);
                }
            }
        }
        self.status
    }

    /// Waits up to `timeout` for the child to exit on its own.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if let Some(s) = self.try_exit() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    }

    /// SIGTERM, up to 2 s grace, SIGKILL; always reaps.
    pub fn terminate(&mut self) -> Option<ExitStatus> {
        if self.try_exit().is_some() {
            return self.status;
        }
        if let Some(c) = self.child.as_mut() {
            // SAFETY: signalling our own child by pid.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
        }
        if self.wait_exit(Duration::from_secs(2)).is_none() {
            if let Some(c) = self.child.as_mut() {
                let _ = c.kill();
                if let Ok(s) = c.wait() {
                    self.status = Some(s);
                }
            }
        }
        self.status
    }
}

impl Drop for PlantChild {
    fn drop(&mut self) {
        self.terminate();
    }
}

fn ensure_parent(path: &Path) {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            let _ = std::fs::create_dir_all(dir);
        }
    }
}

/// The plant's silences: before the first state (start-up timeout, an exit at once), while
/// running (the watchdog's report, a finished or lost plant, the idle exit).
struct SilenceMonitor {
    since: Option<Instant>,
    reported: bool,
    /// Silence that is reported to the watchdog (`timeout_ticks` periods).
    timeout: Duration,
    startup: Duration,
    idle_exit_s: f64,
    period_ns: u64,
    watchdog_ticks: u64,
}

/// The loop's side of a wait without a state.
struct Waiting<'a> {
    ticks: u64,
    /// The spawned plant has simulated its duration or closed its state port: its exit is the
    /// end of the run.
    end_expected: bool,
    status: &'a mut LoopStatus,
    commands: &'a mut dyn Commands,
}

impl SilenceMonitor {
    fn new(cfg: &Config) -> Self {
        let period_ns = cfg.looping.period_us * 1000;
        SilenceMonitor {
            since: None,
            reported: false,
            timeout: Duration::from_nanos(period_ns * cfg.watchdog.timeout_ticks),
            startup: Duration::from_secs_f64(cfg.looping.startup_timeout_s),
            idle_exit_s: cfg.looping.idle_exit_s,
            period_ns,
            watchdog_ticks: cfg.watchdog.timeout_ticks,
        }
    }

    /// A state arrived: the silence is over.
    fn state_arrived(&mut self) {
        self.since = None;
        self.reported = false;
    }

    /// How long one receive waits: start-up in slices (a plant that dies while starting is
    /// noticed at once), one period when paced, else the watchdog's silence.
    fn wait(&self, ticks: u64, paced: bool) -> Duration {
        if ticks == 0 {
            self.startup.min(STARTUP_SLICE)
        } else if paced {
            Duration::from_nanos(self.period_ns)
        } else {
            self.timeout
        }
    }

    /// No state within the wait: the reason the run ends, or `None` to wait on. Reports the
    /// silence to the controller once (safe hold) and serves the control service meanwhile, so
    /// status is current and a stop acts now, not when the plant resumes.
    fn no_state(
        &mut self,
        w: Waiting<'_>,
        child: Option<&mut PlantChild>,
        lp: &mut Loop,
        ctrl: &mut Controller,
    ) -> Option<EndReason> {
        let since = *self.since.get_or_insert_with(Instant::now);
        if w.ticks == 0 {
            if let Some(s) = child.and_then(|c| c.try_exit()) {
                eprintln!("pbd-ctrl: the plant exited before its first state ({s})");
                lp.events
                    .push(EventKind::PlantLost, s.code().unwrap_or(-1) as f64);
                lp.flush_events();
                return Some(EndReason::PlantExitedAtStart);
            }
            return (since.elapsed() >= self.startup).then_some(EndReason::StartupTimeout);
        }
        if let Some(c) = child {
            let exited = if w.end_expected {
                c.wait_exit(Duration::from_secs(20))
            } else {
                c.try_exit()
            };
            if let Some(s) = exited {
                if s.success() {
                    return Some(EndReason::PlantFinished);
                }
                lp.events
                    .push(EventKind::PlantLost, s.code().unwrap_or(-1) as f64);
                ctrl.plant_silent(self.watchdog_ticks, &mut lp.events);
                lp.flush_events();
                return Some(EndReason::PlantLost);
            }
        }
        if !self.reported && since.elapsed() >= self.timeout {
            self.reported = true;
            let n = since.elapsed().as_nanos() as u64 / self.period_ns.max(1);
            ctrl.plant_silent(n, &mut lp.events);
            lp.flush_events();
        }
        if self.idle_exit_s > 0.0 && since.elapsed().as_secs_f64() >= self.idle_exit_s {
            return Some(EndReason::IdleTimeout);
        }
        w.status.faults = lp.faults;
        if lp.serve(w.commands, ctrl, w.status) {
            return Some(EndReason::StopRequest);
        }
        None
    }
}

struct Loop {
    sink: Option<LogSink>,
    events: Events,
    faults: u64,
    seq: u64,
    sim_time: f64,
}

impl Loop {
    fn log(&mut self, r: Record) {
        if let Some(s) = self.sink.as_mut() {
            s.log(r);
        }
    }

    /// One tick's records (state, command, reference) and the events it raised, at the tick's
    /// sequence number and simulated time `sim`.
    fn record_tick(
        &mut self,
        st: &PlantState,
        cmd: &PlantCommand,
        reference: &ReferenceSample,
        sim: f64,
    ) {
        self.seq = st.seq;
        self.sim_time = sim;
        self.log(Record::State(*st));
        self.log(Record::Command(*cmd, sim));
        self.log(Record::Reference(*reference));
        if !self.events.is_empty() {
            self.flush_events();
        }
    }
    /// The control service's turn (`commands.poll`), then the events it caused are logged;
    /// `true` when it asked the loop to stop.
    fn serve(
        &mut self,
        commands: &mut dyn Commands,
        ctrl: &mut Controller,
        status: &LoopStatus,
    ) -> bool {
        let stop = commands.poll(ctrl, &mut self.events, status);
        if stop || !self.events.is_empty() {
            self.flush_events();
        }
        stop
    }

    /// Logs and clears the pending events.
    fn flush_events(&mut self) {
        let (seq, t) = (self.seq, self.sim_time);
        let mut i = 0;
        while i < self.events.len() {
            if let Some((kind, value)) = self.events.iter().nth(i) {
                if matches!(
                    kind,
                    EventKind::PlantTimeout
                        | EventKind::WrongSequence
                        | EventKind::BadState
                        | EventKind::PlantLost
                        | EventKind::CommandFault
                ) {
                    self.faults += 1;
                }
                let e = EventSample {
                    seq,
                    sim_time: t,
                    kind,
                    value,
                };
                if let Some(s) = self.sink.as_mut() {
                    s.log(Record::Event(e));
                }
            }
            i += 1;
        }
        self.events.clear();
    }
}

/// Requests from outside the loop (control service), polled between ticks.
pub trait Commands {
    /// Called every `poll_every` ticks with the controller; returns `true` to stop the loop.
    fn poll(&mut self, ctrl: &mut Controller, events: &mut Events, status: &LoopStatus) -> bool;
}

/// No external commands.
pub struct NoCommands;

impl Commands for NoCommands {
    fn poll(&mut self, _: &mut Controller, _: &mut Events, _: &LoopStatus) -> bool {
        false
    }
}

/// What the loop exposes to [`Commands::poll`].
#[derive(Debug, Clone, Copy, Default)]
pub struct LoopStatus {
    /// Ticks so far.
    pub ticks: u64,
    /// Last state's seq.
    pub seq: u64,
    /// Last state's simulation time.
    pub sim_time: f64,
    /// Faults so far.
    pub faults: u64,
    /// Last tracking error [m].
    pub tracking_error: f64,
}

/// What the log's standard ROS 2 topics need (None with `[log] ros_rate_hz = 0`).
fn ros_context(cfg: &Config) -> Result<Option<RosContext>, String> {
    if cfg.log.ros_rate_hz <= 0.0 {
        return Ok(None);
    }
    Ok(Some(RosContext {
        urdf: cfg.robot_description()?.into_owned(),
        scenario: cfg.source.clone(),
        period_s: 1.0 / cfg.log.ros_rate_hz,
        tool_frames: cfg.tool_frames().map(String::from),
        ft_frames: cfg.payload.sensor_frames.clone(),
        parts: cfg.log.parts,
    }))
}

/// Runs the controller against `plant` until the end condition (see the module docs).
/// `child` is the supervised plant process, if any.
pub fn run_loop(
    cfg: &Config,
    plant: &mut dyn Plant,
    ctrl: &mut Controller,
    mut child: Option<&mut PlantChild>,
    log_path: Option<&Path>,
    commands: &mut dyn Commands,
) -> Result<RunSummary, RunError> {
    let (sink, logger) = match log_path {
        Some(p) => {
            ensure_parent(p);
            let ros = ros_context(cfg).map_err(|detail| LogError::Robot {
                path: p.to_path_buf(),
                detail,
            })?;
            let (s, l) = Logger::start(p, cfg.log.capacity, ros.as_ref())?;
            (Some(s), Some(l))
        }
        None => (None, None),
    };
    let mut lp = Loop {
        sink,
        events: Events::default(),
        faults: 0,
        seq: 0,
        sim_time: 0.0,
    };
    let period_ns = cfg.looping.period_us * 1000;
    let mut silence = SilenceMonitor::new(cfg);
    let paced = cfg.looping.paced;
    let realtime = prepare_loop_thread(cfg);
    let mut meter = LoopMeter::new(period_ns);
    let mut st = PlantState::default();
    let mut cmd = PlantCommand::default();
    let mut reference = ReferenceSample::default();
    let mut ticks = 0u64;
    let mut first_sim: Option<f64> = None;
    let mut last_sim = 0.0;
    let mut status = LoopStatus::default();
    lp.events.push_started();
    lp.flush_events();
    let mut t_start = Instant::now();
    // the last tick of a plant that runs `duration` seconds starts at duration - period
    let end_sim = cfg.plant.duration - 1.5 * period_ns as f64 * 1e-9;
    let ended_by: EndReason;
    loop {
        if paced {
            meter.sleep_to_deadline();
        }
        match plant.recv_state(&mut st, silence.wait(ticks, paced)) {
            Ok(true) => {}
            Ok(false) => {
                // a spawned plant ends its run when it has simulated its duration, or earlier
                // when it closes its state port (its own stop condition, e.g. after release)
                let end_expected = child.is_some() && (last_sim >= end_sim || !plant.connected());
                let waiting = Waiting {
                    ticks,
                    end_expected,
                    status: &mut status,
                    commands: &mut *commands,
                };
                match silence.no_state(waiting, child.as_deref_mut(), &mut lp, ctrl) {
                    Some(reason) => {
                        ended_by = reason;
                        break;
                    }
                    None => {
                        if paced || ticks == 0 {
                            meter.restart_deadlines();
                        }
                        continue;
                    }
                }
            }
            Err(PlantError::Interrupted) => {
                ended_by = EndReason::Signal;
                break;
            }
            Err(PlantError::LayoutVersion { got, .. }) => {
                lp.events
                    .push(EventKind::BadState, crate::controller::bad_layout_code(got));
                lp.flush_events();
                continue;
            }
            Err(e) => {
                eprintln!("pbd-ctrl: {e}");
                ended_by = EndReason::TransportError;
                break;
            }
        }
        silence.state_arrived();
        if ticks == 0 && !ctrl.same_robot(&st) {
            eprintln!(
                "pbd-ctrl: the plant simulates another robot: {} joints (names hash {:#018x}), \
                 the controller's robot has {} ({:?}, hash {:#018x}); give both the same URDF",
                st.n_joints,
                st.joint_names_hash,
                ctrl.wire_joint_names().len(),
                ctrl.wire_joint_names(),
                crate::wire::joint_names_hash(ctrl.wire_joint_names()),
            );
            lp.events.push(
                EventKind::BadState,
                crate::controller::wrong_robot_code(st.n_joints),
            );
            lp.flush_events();
            ended_by = EndReason::WrongRobot;
            break;
        }
        if ticks == 0 {
            // wall time counts from the first state (not the plant's start-up)
            t_start = Instant::now();
        }
        let t0 = pacing::now_ns();
        ctrl.tick(&st, &mut cmd, &mut reference, &mut lp.events);
        let t1 = pacing::now_ns();
        if let Err(e) = plant.send_command(&cmd) {
            eprintln!("pbd-ctrl: {e}");
            ended_by = EndReason::TransportError;
            break;
        }
        meter.compute(t1 - t0);
        ticks += 1;
        let sim = if st.sim_time.is_finite() {
            st.sim_time
        } else {
            last_sim
        };
        first_sim.get_or_insert(sim);
        last_sim = sim;
        lp.record_tick(&st, &cmd, &reference, sim);
        if Mode::from_code(reference.mode).is_some_and(Mode::tracks_a_reference) {
            meter.tracking(reference.tracking_error);
        }
        if ticks.is_multiple_of(cfg.looping.stats_every_ticks) {
            let window = meter.window(st.seq, sim, ticks);
            lp.log(Record::LoopStats(window));
        }
        if ticks.is_multiple_of(64) {
            status = LoopStatus {
                ticks,
                seq: st.seq,
                sim_time: sim,
                faults: lp.faults,
                tracking_error: reference.tracking_error,
            };
            if lp.serve(commands, ctrl, &status) {
                ended_by = EndReason::StopRequest;
                break;
            }
        }
        if paced && ticks == 1 {
            // the first state arrived whenever the plant was up: deadlines start from here
            meter.first_state();
        } else if paced {
            meter.next_deadline();
        }
    }
    let wall_s = t_start.elapsed().as_secs_f64();
    let (tracking_rms, tracking_max) = meter.tracking_rms_max();
    let teach = finish_teach(cfg, ctrl, &mut lp.events);
    lp.events.push(EventKind::Stopped, ticks as f64);
    lp.flush_events();
    let plant_exit = match child {
        Some(c) => c.terminate().and_then(|s| s.code()),
        None => None,
    };
    drop(lp.sink.take());
    let log = match logger {
        Some(l) => Some(l.finish()?),
        None => None,
    };
    Ok(RunSummary {
        ticks,
        ended_by,
        faults: lp.faults,
        compute: meter.compute_summary(),
        jitter: meter.jitter_summary(),
        overruns: meter.overruns(),
        overrun_run_max: meter.overrun_run_max(),
        wall_s,
        sim_s: first_sim.map_or(0.0, |f| last_sim - f + period_ns as f64 * 1e-9),
        tracking_rms,
        tracking_max,
        plant_exit,
        log,
        realtime,
        script_done: ctrl.script_progress().2,
        velocity_braked: ctrl.velocity_braked(),
        teach,
        play: ctrl.play_status(),
    })
}

/// The loop thread's CPU (`loop.cpu`) and, paced, real-time scheduling; what could not be had
/// is a warning, not an error.
fn prepare_loop_thread(cfg: &Config) -> Option<pacing::RealtimeStatus> {
    if cfg.looping.cpu >= 0 && !pacing::set_affinity(cfg.looping.cpu as usize, false) {
        eprintln!(
            "pbd-ctrl: warning: could not pin the loop to CPU {}",
            cfg.looping.cpu
        );
    }
    cfg.looping.paced.then(|| {
        let s = pacing::enter_realtime(80);
        for w in &s.warnings {
            eprintln!("pbd-ctrl: warning: {w}");
        }
        s
    })
}

/// Teach mode at the end of a run: the refined skill written to `[teach] save_path` (off the
/// loop, which has ended), with its event; the counters and where it went or why not.
#[allow(clippy::type_complexity)]
fn finish_teach(
    cfg: &Config,
    ctrl: &mut Controller,
    events: &mut Events,
) -> Option<(crate::teach::TeachStatus, Option<Result<String, String>>)> {
    let status = ctrl.teach_status()?;
    let path = (!cfg.teach.save_path.is_empty()).then(|| PathBuf::from(&cfg.teach.save_path));
    let shown = path.as_ref().map(|p| p.display().to_string());
    let saved = ctrl.finish_teach(path).and_then(|r| match (r, shown) {
        (Ok(cycles), Some(p)) => {
            events.push(EventKind::SkillSaved, cycles as f64);
            Some(Ok(p))
        }
        (Err(e), _) => {
            eprintln!("pbd-ctrl run: teach: {e}");
            events.push(EventKind::SaveFailed, 0.0);
            Some(Err(e))
        }
        (Ok(_), None) => None,
    });
    Some((status, saved))
}

impl Events {
    fn push_started(&mut self) {
        self.push(EventKind::Started, 0.0);
    }
}

/// Number of iceoryx2 nodes whose process died without cleaning up.
pub fn dead_nodes() -> usize {
    use iceoryx2::prelude::*;
    let mut n = 0;
    let _ = iceoryx2::node::Node::<ipc::Service>::list(Config::global_config(), |state| {
        if matches!(state, iceoryx2::node::NodeState::Dead(_)) {
            n += 1;
        }
        CallbackProgression::Continue
    });
    n
}

/// The prefix a run uses: `plant.prefix` or `pbd/ctrl-<pid>`.
pub fn run_prefix(cfg: &Config) -> String {
    if cfg.plant.prefix.is_empty() {
        format!("pbd/ctrl-{}", std::process::id())
    } else {
        cfg.plant.prefix.clone()
    }
}

/// `pbd-ctrl run`: connect, spawn the plant (if configured), loop, finalise; the summary is
/// printed by the caller.
pub fn run(cfg: &Config, commands: &mut dyn Commands) -> Result<RunSummary, RunError> {
    keep_threads_off_loop_cpu(cfg);
    let prefix = run_prefix(cfg);
    let mut ctrl = Controller::new(cfg)?;
    for w in &ctrl.warnings {
        eprintln!("pbd-ctrl run: warning: {w}");
    }
    let settings = IpcSettings::default()
        .prefix(&prefix)
        .node_name("pbd-ctrl")
        .wait(if cfg.plant.spin || cfg.looping.spin {
            WaitMode::Spin
        } else {
            WaitMode::Event
        });
    let mut plant = IceoryxPlant::connect(&settings)?;
    let cleanup = plant.cleanup();
    eprintln!(
        "pbd-ctrl run: services under {prefix:?} ({} dead nodes cleaned up, {} failed, {} remain), mode {}",
        cleanup.cleanups,
        cleanup.failed_cleanups,
        dead_nodes(),
        ctrl.mode().name()
    );
    let log_path: Option<PathBuf> = if cfg.log.path.is_empty() {
        None
    } else {
        Some(PathBuf::from(&cfg.log.path))
    };
    let mut child = if cfg.plant.spawn {
        let c = PlantChild::spawn(cfg, &prefix)?;
        eprintln!("pbd-ctrl run: plant pid {}", c.id().unwrap_or(0));
        Some(c)
    } else {
        None
    };
    let _ = std::io::stderr().flush();
    run_loop(
        cfg,
        &mut plant,
        &mut ctrl,
        child.as_mut(),
        log_path.as_deref(),
        commands,
    )
}

/// With `[loop] cpu` set, restricts the calling thread to the other CPUs before any helper
/// thread (control service, logger) is spawned, so that they inherit that mask and only the
/// loop thread, which pins itself in [`run_loop`], runs on the loop's CPU.
fn keep_threads_off_loop_cpu(cfg: &Config) {
    if cfg.looping.cpu >= 0 {
        pacing::set_affinity(cfg.looping.cpu as usize, true);
    }
}

/// [`run`] with the control service `P/control` (see [`crate::service`]); without it (and a
/// warning) if the service cannot be created.
pub fn run_with_service(cfg: &Config) -> Result<RunSummary, RunError> {
    keep_threads_off_loop_cpu(cfg);
    let mut cfg = cfg.clone();
    cfg.plant.prefix = run_prefix(&cfg);
    // stale resources of dead nodes (a crashed earlier run): iceoryx2 removes them when our
    // first node is created (default config `cleanup_dead_nodes_on_creation`), and
    // `IceoryxPlant::connect` retries what is left; report both counts
    let found = dead_nodes();
    eprintln!(
        "pbd-ctrl run: {found} dead iceoryx2 nodes found at start (their resources are removed)"
    );
    match crate::service::ServiceCommands::start(&cfg.plant.prefix, &cfg) {
        Ok(mut svc) => run(&cfg, &mut svc),
        Err(e) => {
            eprintln!("pbd-ctrl run: warning: no control service: {e}");
            run(&cfg, &mut NoCommands)
        }
    }
}
