//! The control service: iceoryx2 request-response `P/control` ([`ControlRequest`] ->
//! [`ControlResponse`]) served by a thread next to the real-time loop, and its client
//! (`pbd-ctrl ctl ...`).
//!
//! Requests: status, switch mode, set the grippers, load a reference (a TOML file with
//! `[[script]]` segments, played in mode `script`), stop. The service thread does everything that
//! allocates (parsing, building the new script's buffers) and hands the result to the loop through
//! a wait-free ring; the loop applies it between ticks (every 64 ticks, see
//! [`crate::daemon::Commands`]) and publishes its status through a second ring, so the 2 kHz
//! thread never blocks or allocates for the service. Replaced buffers travel back to the service
//! thread to be freed there.

use core::time::Duration;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use iceoryx2::prelude::*;

use crate::config::{Config, Mode, Segment, NU_SCALE_MAX};
use crate::controller::{Controller, Events, ScriptBuffers};
use crate::daemon::{Commands, LoopStatus};
use crate::logger::{ring, EventKind, RingConsumer, RingProducer};

/// Slots of the rings between the service thread and the loop. Every message the loop takes goes
/// back through the garbage ring, and the service keeps at most this many in flight, so that
/// ring never fills (nothing is freed on the loop, nothing leaks).
const RING_CAPACITY: usize = 64;

/// Service suffix: `P/control`.
pub const CONTROL_SERVICE: &str = "control";

/// Request kinds.
pub mod kind {
    /// Status only.
    pub const STATUS: u64 = 1;
    /// Switch to `mode` (a [`crate::config::Mode::code`]).
    pub const SET_MODE: u64 = 2;
    /// Set the gripper commands to `gripper`.
    pub const GRIPPER: u64 = 3;
    /// Load the `[[script]]` of the TOML file `path` (played in mode `script`).
    pub const LOAD_SCRIPT: u64 = 4;
    /// Stop the daemon (finalises the log, terminates the plant).
    pub const STOP: u64 = 5;
    /// Teach mode: write the refined skill to `path`.
    pub const SAVE_SKILL: u64 = 6;
    /// Play mode: set the operator's speed scale to `value`, (0, `NU_SCALE_MAX`].
    pub const NU_SCALE: u64 = 7;
}

/// A control request.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("pbd::ControlRequest")]
pub struct ControlRequest {
    /// One of [`kind`].
    pub kind: u64,
    /// Mode code for [`kind::SET_MODE`].
    pub mode: u64,
    /// Gripper commands for [`kind::GRIPPER`].
    pub gripper: [u64; 2],
    /// Number for [`kind::NU_SCALE`].
    pub value: f64,
    /// Length of `path`.
    pub path_len: u64,
    /// UTF-8 path for [`kind::LOAD_SCRIPT`].
    pub path: [u8; 256],
}

impl Default for ControlRequest {
    fn default() -> Self {
        Self {
            kind: kind::STATUS,
            mode: 0,
            gripper: [0; 2],
            value: 0.0,
            path_len: 0,
            path: [0; 256],
        }
    }
}

/// Why a request was refused ([`ControlResponse::error`]), by code: 0 none, 1 unknown
/// request kind, 2 unknown mode, 3 bad gripper command, 4 bad file, 5 loop busy, 6 not
/// available (e.g. no teach mode set up), 7 value out of range.
pub const ERROR_NAMES: [&str; 8] = [
    "none",
    "unknown-request",
    "unknown-mode",
    "bad-gripper",
    "bad-file",
    "loop-busy",
    "not-available",
    "out-of-range",
];

/// Longest reason a refusal carries back ([`ControlResponse::reason`]) [bytes].
pub const REASON_MAX: usize = 240;

/// The daemon's answer: whether the request was accepted, and the status.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("pbd::ControlResponse")]
pub struct ControlResponse {
    /// 1 accepted, 0 rejected.
    pub ok: u64,
    /// Why rejected, an index into [`ERROR_NAMES`].
    pub error: u64,
    /// Length of `reason`.
    pub reason_len: u64,
    /// Why rejected, in words (UTF-8, cut at a character boundary to [`REASON_MAX`] bytes).
    pub reason: [u8; REASON_MAX],
    /// Commanded mode code.
    pub mode: u64,
    /// 1 while in safe hold.
    pub safe_hold: u64,
    /// Ticks so far.
    pub ticks: u64,
    /// Last state's seq.
    pub seq: u64,
    /// Last state's simulation time [s].
    pub sim_time: f64,
    /// Watchdog faults so far.
    pub faults: u64,
    /// Last TCP tracking error [m].
    pub tracking_error: f64,
    /// Script time [s].
    pub script_time: f64,
    /// 1 when the script finished.
    pub script_done: u64,
    /// Teach mode: refinement cycles so far.
    pub teach_cycle: u64,
    /// Teach mode: DMP phase.
    pub teach_phase: f64,
    /// Teach mode: speed scale `nu`.
    pub teach_nu: f64,
    /// Play mode: stage (0 no play mode, 1 move, 2 settle, 3 skill, 4 done).
    pub play_stage: u64,
    /// Play mode: DMP phase, speed scale `nu` and the operator's `nu_scale`.
    pub play_phase: f64,
    pub play_nu: f64,
    pub play_nu_scale: f64,
}

impl Default for ControlResponse {
    fn default() -> Self {
        Self {
            ok: 0,
            error: 0,
            reason_len: 0,
            reason: [0; REASON_MAX],
            mode: 0,
            safe_hold: 0,
            ticks: 0,
            seq: 0,
            sim_time: 0.0,
            faults: 0,
            tracking_error: 0.0,
            script_time: 0.0,
            script_done: 0,
            teach_cycle: 0,
            teach_phase: 0.0,
            teach_nu: 0.0,
            play_stage: 0,
            play_phase: 0.0,
            play_nu: 0.0,
            play_nu_scale: 0.0,
        }
    }
}

impl ControlResponse {
    /// Sets the reason (cut to [`REASON_MAX`] bytes at a character boundary).
    pub fn set_reason(&mut self, reason: &str) {
        let mut n = reason.len().min(REASON_MAX);
        while !reason.is_char_boundary(n) {
            n -= 1;
        }
        self.reason[..n].copy_from_slice(&reason.as_bytes()[..n]);
        self.reason_len = n as u64;
    }

    /// The reason, empty when accepted.
    pub fn reason(&self) -> String {
        let n = (self.reason_len as usize).min(REASON_MAX);
        String::from_utf8_lossy(&self.reason[..n]).into_owned()
    }

    /// The answer as one JSON object: `ok`, `error` (a name of [`ERROR_NAMES`]) and `reason`,
    /// `mode` (a name, see [`Mode::name`]) and the status.
    pub fn to_json(&self) -> String {
        let stage = ["none", "move", "settle", "skill", "done"]
            .get(self.play_stage as usize)
            .unwrap_or(&"none");
        serde_json::json!({
            "ok": self.ok == 1,
            "error": ERROR_NAMES.get(self.error as usize).copied().unwrap_or("unknown"),
            "error_code": self.error,
            "reason": self.reason(),
            "mode": Mode::from_code(self.mode).map_or("unknown", Mode::name),
            "mode_code": self.mode,
            "safe_hold": self.safe_hold == 1,
            "ticks": self.ticks,
            "seq": self.seq,
            "sim_time": self.sim_time,
            "faults": self.faults,
            "tracking_error": self.tracking_error,
            "script_time": self.script_time,
            "script_done": self.script_done == 1,
            "teach_cycle": self.teach_cycle,
            "teach_phase": self.teach_phase,
            "teach_nu": self.teach_nu,
            "play_stage": stage,
            "play_phase": self.play_phase,
            "play_nu": self.play_nu,
            "play_nu_scale": self.play_nu_scale,
        })
        .to_string()
    }
}

/// A checked command on its way to the loop ([`vet`]).
pub enum ToLoop {
    /// See [`kind::SET_MODE`].
    SetMode(Mode),
    /// See [`kind::GRIPPER`].
    Gripper([u64; 2]),
    /// See [`kind::LOAD_SCRIPT`]: the parsed script's buffers.
    Script(Box<ScriptBuffers>),
    /// See [`kind::SAVE_SKILL`].
    SaveSkill(Option<Box<std::path::PathBuf>>),
    /// See [`kind::NU_SCALE`].
    NuScale(f64),
    /// See [`kind::STOP`].
    Stop,
}

impl ToLoop {
    /// The request kind it came from (the `ServiceRequest` event's value).
    pub fn kind(&self) -> u64 {
        match self {
            ToLoop::SetMode(_) => kind::SET_MODE,
            ToLoop::Gripper(_) => kind::GRIPPER,
            ToLoop::Script(_) => kind::LOAD_SCRIPT,
            ToLoop::SaveSkill(_) => kind::SAVE_SKILL,
            ToLoop::NuScale(_) => kind::NU_SCALE,
            ToLoop::Stop => kind::STOP,
        }
    }
}

#[derive(Clone, Copy, Default)]
struct Snapshot {
    status: LoopStatus,
    mode: u64,
    safe_hold: bool,
    script_time: f64,
    script_done: bool,
    teach: Option<crate::teach::TeachStatus>,
    play: Option<crate::controller::PlayStatus>,
    /// Which modes have what they need (`Controller::can_enter`), by mode code.
    available: [bool; 9],
    /// The robot's joint count (0 before the loop's first snapshot).
    n_joints: usize,
}

/// The loop's side of the service (implements [`Commands`]).
pub struct ServiceCommands {
    to_loop: RingConsumer<Box<ToLoop>>,
    from_loop: RingProducer<Snapshot>,
    garbage: RingProducer<Box<ToLoop>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ServiceCommands {
    /// Starts the service thread for `prefix/control`.
    pub fn start(prefix: &str, base: &Config) -> Result<ServiceCommands, String> {
        let (to_loop_p, to_loop_c) = ring::<Box<ToLoop>>(RING_CAPACITY);
        let (snap_p, snap_c) = ring::<Snapshot>(RING_CAPACITY);
        let (garbage_p, garbage_c) = ring::<Box<ToLoop>>(RING_CAPACITY);
        let stop = Arc::new(AtomicBool::new(false));
        let name = format!("{}/{CONTROL_SERVICE}", prefix.trim_end_matches('/'));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let thread_stop = stop.clone();
        let base = base.clone();
        let thread = std::thread::Builder::new()
            .name("pbd-control".into())
            .spawn(move || {
                serve(
                    &name,
                    base,
                    to_loop_p,
                    snap_c,
                    garbage_c,
                    &thread_stop,
                    ready_tx,
                )
            })
            .map_err(|e| e.to_string())?;
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .map_err(|e| e.to_string())??;
        Ok(ServiceCommands {
            to_loop: to_loop_c,
            from_loop: snap_p,
            garbage: garbage_p,
            stop,
            thread: Some(thread),
        })
    }
}

impl Drop for ServiceCommands {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        // anything still queued is freed here (off the loop, which has ended)
        while let Some(msg) = self.to_loop.pop() {
            drop(msg);
        }
    }
}

impl Commands for ServiceCommands {
    fn poll(&mut self, ctrl: &mut Controller, events: &mut Events, status: &LoopStatus) -> bool {
        let mut stop = false;
        while let Some(mut msg) = self.to_loop.pop() {
            events.push(EventKind::ServiceRequest, msg.kind() as f64);
            match &mut *msg {
                ToLoop::SetMode(m) => {
                    ctrl.set_mode(*m, events);
                }
                ToLoop::Gripper(g) => ctrl.set_gripper(*g, events),
                ToLoop::Script(bufs) => ctrl.swap_script(bufs),
                ToLoop::SaveSkill(path) => {
                    if let Some(p) = path.take() {
                        if let Err(back) = ctrl.save_skill(p) {
                            *path = Some(back); // freed with the message, off the loop
                        }
                    }
                }
                ToLoop::NuScale(v) => {
                    ctrl.set_nu_scale(*v, events);
                }
                ToLoop::Stop => stop = true,
            }
            // hand the message (and the replaced script buffers) back to be freed off the loop
            // never full: the service keeps at most RING_CAPACITY messages in flight (`serve`);
            // if it were, leaking beats freeing on the loop
            if let Err(msg) = self.garbage.push(msg) {
                std::mem::forget(msg);
            }
        }
        let (t, _, done) = ctrl.script_progress();
        // a full ring drops this snapshot; the service keeps the previous one
        let _ = self.from_loop.push(Snapshot {
            status: *status,
            mode: ctrl.mode().code(),
            safe_hold: ctrl.in_safe_hold(),
            script_time: t,
            script_done: done,
            teach: ctrl.teach_status(),
            play: ctrl.play_status(),
            available: core::array::from_fn(|c| {
                Mode::from_code(c as u64).is_some_and(|m| ctrl.can_enter(m))
            }),
            n_joints: ctrl.wire_joint_names().len(),
        });
        stop
    }
}

/// The `[[script]]` segments of the file named by `bytes`, their postures checked against the
/// robot's `n_joints` (when known).
fn load_script(bytes: &[u8], n_joints: usize) -> Result<Vec<Segment>, String> {
    let path = std::str::from_utf8(bytes).map_err(|e| format!("script path: {e}"))?;
    let text = crate::config::read_input(std::path::Path::new(path))
        .map_err(|e| format!("{path}: {e}"))?;
    let mut cfg = Config::from_toml(&text, path).map_err(|e| match e {
        // a range error names the field; the file is named here
        crate::config::ConfigError::Invalid { .. } => format!("{path}: {e}"),
        e => e.to_string(),
    })?;
    if cfg.script.is_empty() {
        return Err(format!("{path}: no [[script]] segments"));
    }
    let wrong = cfg.script.iter().enumerate().find_map(|(i, s)| {
        s.posture
            .as_ref()
            .filter(|p| n_joints > 0 && p.len() != n_joints)
            .map(|p| (i, p.len()))
    });
    if let Some((i, len)) = wrong {
        return Err(format!(
            "{path}: script[{i}].posture: {len} joint positions given, the robot has {n_joints} joints"
        ));
    }
    Ok(std::mem::take(&mut cfg.script))
}

/// A path the refined skill can be written to (checked by creating the file).
fn writable_path(bytes: &[u8]) -> Result<std::path::PathBuf, String> {
    let path = std::str::from_utf8(bytes).map_err(|e| format!("path: {e}"))?;
    if path.is_empty() {
        return Err("empty path".into());
    }
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| format!("{path}: {e}"))?;
    Ok(path.into())
}

fn serve(
    name: &str,
    base: Config,
    mut to_loop: RingProducer<Box<ToLoop>>,
    mut snaps: RingConsumer<Snapshot>,
    mut garbage: RingConsumer<Box<ToLoop>>,
    stop: &AtomicBool,
    ready: std::sync::mpsc::Sender<Result<(), String>>,
) {
    let setup = || -> Result<_, String> {
        let node = NodeBuilder::new()
            .name(&NodeName::new("pbd-ctrl-service").map_err(|e| format!("{e:?}"))?)
            .create::<ipc::Service>()
            .map_err(|e| format!("{e:?}"))?;
        let service = node
            .service_builder(&ServiceName::new(name).map_err(|e| format!("{e:?}"))?)
            .request_response::<ControlRequest, ControlResponse>()
            .open_or_create()
            .map_err(|e| format!("{e:?}"))?;
        let server = service
            .server_builder()
            .create()
            .map_err(|e| format!("{e:?}"))?;
        Ok((node, service, server))
    };
    let (_node, _service, server) = match setup() {
        Ok(x) => {
            let _ = ready.send(Ok(()));
            x
        }
        Err(e) => {
            let _ = ready.send(Err(format!("control service {name}: {e}")));
            return;
        }
    };
    // what the modes have before the loop's first snapshot says it: the configuration's inputs
    let mut last = Snapshot {
        available: core::array::from_fn(|c| {
            Mode::from_code(c as u64).is_some_and(|m| match m {
                Mode::Script => !base.script.is_empty(),
                Mode::Dmp => !base.dmp.path.is_empty(),
                Mode::Teach => !base.teach.skill.is_empty(),
                Mode::Play => !base.play.skill.is_empty(),
                _ => true,
            })
        }),
        ..Snapshot::default()
    };
    // messages pushed to the loop and not yet handed back (bounds the garbage ring's use)
    let mut in_flight = 0usize;
    while !stop.load(Ordering::Acquire) {
        while let Some(s) = snaps.pop() {
            last = s;
        }
        while let Some(g) = garbage.pop() {
            drop(g);
            in_flight -= 1;
        }
        let req = match server.receive() {
            Ok(Some(r)) => r,
            Ok(None) => {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            Err(_) => {
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
        };
        let r: ControlRequest = *req;
        let mut resp = ControlResponse {
            ok: 1,
            ..ControlResponse::default()
        };
        let msg = match vet(&r, &last.available()) {
            Ok(m) => m,
            Err(refusal) => {
                eprintln!("pbd-ctrl control service: {}", refusal.reason);
                resp.ok = 0;
                resp.error = refusal.error;
                resp.set_reason(&refusal.reason);
                None
            }
        };
        if let Some(m) = msg {
            let loads_script = matches!(m, ToLoop::Script(_));
            if in_flight >= RING_CAPACITY || to_loop.push(Box::new(m)).is_err() {
                resp.ok = 0;
                resp.error = 5;
                resp.set_reason("the loop's request queue is full; retry");
            } else {
                in_flight += 1;
            }
            if resp.ok == 1 && loads_script {
                // the loop has a script from its next poll on
                last.available[Mode::Script.code() as usize] = true;
            }
        }
        // give the loop a moment to apply it, so the status reflects the request
        if resp.ok == 1 && r.kind != kind::STATUS {
            std::thread::sleep(Duration::from_millis(20));
            while let Some(s) = snaps.pop() {
                last = s;
            }
        }
        let st = last.status;
        resp.mode = last.mode;
        resp.safe_hold = last.safe_hold as u64;
        resp.ticks = st.ticks;
        resp.seq = st.seq;
        resp.sim_time = st.sim_time;
        resp.faults = st.faults;
        resp.tracking_error = st.tracking_error;
        resp.script_time = last.script_time;
        resp.script_done = last.script_done as u64;
        if let Some(t) = last.teach {
            resp.teach_cycle = u64::from(t.cycle);
            resp.teach_phase = t.phase;
            resp.teach_nu = t.nu;
        }
        if let Some(p) = last.play {
            resp.play_stage = p.stage as u64 + 1;
            resp.play_phase = p.phase;
            resp.play_nu = p.nu;
            resp.play_nu_scale = p.nu_scale;
        }
        let _ = req.send_copy(resp);
    }
}

/// What the loop has, as the service last heard it: which modes can be entered (by mode code)
/// and whether teach and play mode are set up.
#[derive(Debug, Clone, Copy, Default)]
pub struct Availability {
    /// `Controller::can_enter`, by mode code.
    pub modes: [bool; 9],
    /// Teach mode is set up (a `[teach] skill`).
    pub teach: bool,
    /// Play mode is set up (a `[play] skill`).
    pub play: bool,
    /// The robot's joint count, which a script's postures must have (0: not known yet).
    pub n_joints: usize,
}

impl Snapshot {
    fn available(&self) -> Availability {
        Availability {
            modes: self.available,
            teach: self.teach.is_some(),
            play: self.play.is_some(),
            n_joints: self.n_joints,
        }
    }
}

/// A refused request: the response's error code ([`ControlResponse::error`]) and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// Error code, see [`ControlResponse::error`].
    pub error: u64,
    /// One line naming what was wrong.
    pub reason: String,
}

fn refuse(error: u64, reason: impl Into<String>) -> Refusal {
    Refusal {
        error,
        reason: reason.into(),
    }
}

/// Checks one request off the loop and prepares what the loop applies: `Ok(None)` for a status
/// request, `Ok(Some(..))` for a command, `Err` with the reason otherwise. Script files are read
/// and parsed here (bounded by [`crate::config::read_input`]); a save path is checked by creating
/// the file. Every field of the request is untrusted (it is fuzzed, `fuzz/`).
pub fn vet(r: &ControlRequest, have: &Availability) -> Result<Option<ToLoop>, Refusal> {
    let path = || &r.path[..(r.path_len as usize).min(r.path.len())];
    match r.kind {
        kind::STATUS => Ok(None),
        kind::SET_MODE => match Mode::from_code(r.mode) {
            // refused when the mode has nothing to run (from the configuration until the
            // loop's first snapshot, then from the loop)
            Some(m) if !have.modes.get(r.mode as usize).copied().unwrap_or(false) => Err(refuse(
                6,
                format!(
                    "mode {}: nothing to run (no [[script]], [dmp] path, [teach] skill or [play] skill)",
                    m.name()
                ),
            )),
            Some(m) => Ok(Some(ToLoop::SetMode(m))),
            None => Err(refuse(2, format!("unknown mode code {}", r.mode))),
        },
        kind::GRIPPER if r.gripper.iter().all(|&g| g <= 1) => Ok(Some(ToLoop::Gripper(r.gripper))),
        kind::GRIPPER => Err(refuse(
            3,
            format!("gripper commands {:?}: each must be 0 (open) or 1 (closed)", r.gripper),
        )),
        kind::LOAD_SCRIPT => load_script(path(), have.n_joints)
            .map(|segs| Some(ToLoop::Script(Box::new(ScriptBuffers::new(segs)))))
            .map_err(|e| refuse(4, e)),
        kind::SAVE_SKILL if !have.teach => Err(refuse(6, "save-skill: no teach mode ([teach] skill)")),
        kind::SAVE_SKILL => writable_path(path())
            .map(|p| Some(ToLoop::SaveSkill(Some(Box::new(p)))))
            .map_err(|e| refuse(4, format!("save-skill: {e}"))),
        kind::NU_SCALE if !have.play => Err(refuse(6, "nu-scale: no play mode ([play] skill)")),
        kind::NU_SCALE if r.value.is_finite() && r.value > 0.0 && r.value <= NU_SCALE_MAX => {
            Ok(Some(ToLoop::NuScale(r.value)))
        }
        kind::NU_SCALE => Err(refuse(
            7,
            format!("nu-scale {:e}: must be in (0, {NU_SCALE_MAX}]", r.value),
        )),
        kind::STOP => Ok(Some(ToLoop::Stop)),
        k => Err(refuse(1, format!("unknown request kind {k}"))),
    }
}

/// Client side: sends one request to `prefix/control` and waits up to `timeout` for the answer.
pub fn request(
    prefix: &str,
    req: &ControlRequest,
    timeout: Duration,
) -> Result<ControlResponse, String> {
    let name = format!("{}/{CONTROL_SERVICE}", prefix.trim_end_matches('/'));
    let node = NodeBuilder::new()
        .name(&NodeName::new("pbd-ctrl-client").map_err(|e| format!("{e:?}"))?)
        .create::<ipc::Service>()
        .map_err(|e| format!("{e:?}"))?;
    let service = node
        .service_builder(&ServiceName::new(&name).map_err(|e| format!("{e:?}"))?)
        .request_response::<ControlRequest, ControlResponse>()
        .open()
        .map_err(|e| format!("no control service {name:?} (is pbd-ctrl run up?): {e:?}"))?;
    let client = service
        .client_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let t0 = std::time::Instant::now();
    // the server's connection to a new client is set up on its next receive: retry the send
    while t0.elapsed() < timeout {
        let pending = client.send_copy(*req).map_err(|e| format!("{e:?}"))?;
        let t1 = std::time::Instant::now();
        while t1.elapsed() < Duration::from_millis(500) && t0.elapsed() < timeout {
            if let Some(r) = pending.receive().map_err(|e| format!("{e:?}"))? {
                return Ok(*r);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if req.kind != kind::STATUS {
            break; // do not repeat a command
        }
    }
    Err(format!("no answer from {name:?} within {timeout:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_whose_postures_do_not_fit_the_robot_is_refused() {
        let dir = std::env::temp_dir().join(format!("pbd-service-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("script.toml");
        std::fs::write(
            &path,
            "[[script]]\nduration = 1.0\nposture = [0.0, 0.1, 0.2]\n",
        )
        .unwrap();
        let p = path.display().to_string();
        assert_eq!(load_script(p.as_bytes(), 3).unwrap().len(), 1);
        // before the loop's first snapshot the count is not known: the loop copies at most
        // MAX_JOINTS entries, so nothing can go out of bounds
        assert_eq!(load_script(p.as_bytes(), 0).unwrap().len(), 1);
        let e = load_script(p.as_bytes(), 15).unwrap_err();
        assert!(
            e.contains("script[0].posture: 3 joint positions given, the robot has 15 joints"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
