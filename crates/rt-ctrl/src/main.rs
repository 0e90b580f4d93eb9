//! `pbd-ctrl`: the controller daemon, its control client and two plumbing tools
//! (`pbd-ctrl --help`, and `--help` on each subcommand):
//!
//! - `pbd-ctrl run` runs the controller daemon: spawns and supervises the plant, runs the
//!   lockstep (or paced) loop with the watchdog, writes the MCAP log and prints loop statistics
//!   (a JSON line `{"pbd_ctrl": {...}}` on stdout, a readable summary on stderr). See
//!   `pbd_rt_ctrl::daemon` and `pbd_rt_ctrl::config`.
//! - `pbd-ctrl ctl --prefix P status|stop|mode M|gripper L R|load SCRIPT.toml|save-skill PATH|nu-scale X`
//!   talks to a running daemon's control service (iceoryx2 request-response `P/control`) and
//!   prints the answer as JSON (mode and error by name, the reason of a refusal).
//! - `pbd-ctrl wire-layout` prints the sizes, offsets and type names of the wire structs as JSON
//!   (the Python plant's ctypes mirror is tested against it).
//! - `pbd-ctrl echo-hold` answers every plant state with a command of the same `seq` holding a
//!   joint PD around the first received configuration (no gravity compensation: it proves the
//!   IPC contract, it is not a controller).
//! - `pbd-ctrl completions bash|zsh|fish|elvish|powershell` prints a shell completion script.
//!
//! Exit codes: 0 success, 1 failure (one line on stderr naming what and where), 2 usage error.

use core::time::Duration;
use std::process::ExitCode;
use std::time::Instant;

use pbd_rt_ctrl::ipc::{IceoryxPlant, IpcSettings, WaitMode};
use pbd_rt_ctrl::plant::{Plant, PlantError};
use pbd_rt_ctrl::wire::{self, PlantCommand, PlantState, MAX_JOINTS};

use clap::{Args, CommandFactory, Parser, Subcommand, ValueEnum};
use pbd_rt_ctrl::config::{Config, Mode};
use pbd_rt_ctrl::service::{kind, request, ControlRequest};

#[derive(Parser)]
#[command(
    name = "pbd-ctrl",
    version,
    about = "The 2 kHz bi-manual controller daemon and its tools",
    args_override_self = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the controller daemon with the plant (a scenario file, overridden by the options).
    Run(RunArgs),
    /// Send one request to a running daemon's control service and print the answer as JSON.
    Ctl(CtlArgs),
    /// Print the wire structs' sizes, offsets and type names as JSON.
    WireLayout,
    /// Answer every plant state with a joint PD hold (an IPC contract check, not a controller).
    EchoHold(EchoArgs),
    /// Print a shell completion script.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

fn parse_mode(s: &str) -> Result<Mode, String> {
    Mode::parse(s).ok_or_else(|| {
        let names: Vec<&str> = Mode::ALL.iter().map(|m| m.name()).collect();
        format!("unknown mode {s:?} (one of {})", names.join(", "))
    })
}

fn positive(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
        .ok_or_else(|| format!("not a positive number: {s:?}"))
}

fn finite(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("not a finite number: {s:?}"))
}

#[derive(Args)]
#[command(args_override_self = true)]
struct RunArgs {
    /// Scenario file (TOML; every key optional, see examples/scenario.toml).
    #[arg(long, value_name = "FILE")]
    config: Option<std::path::PathBuf>,
    /// Absolute 2 kHz deadlines (SCHED_FIFO and mlockall when permitted) instead of lockstep.
    #[arg(long)]
    paced: bool,
    /// The mode to start in.
    #[arg(long, value_parser = parse_mode)]
    mode: Option<Mode>,
    /// iceoryx2 service prefix ("" = pbd/ctrl-<pid>).
    #[arg(long)]
    prefix: Option<String>,
    /// MCAP log path ("" disables the log).
    #[arg(long, value_name = "PATH")]
    log: Option<String>,
    /// Simulated seconds the plant runs.
    #[arg(long, value_name = "S", value_parser = positive)]
    duration: Option<f64>,
    /// Do not spawn the plant: wait for one started separately.
    #[arg(long)]
    no_spawn: bool,
    /// Busy-poll on both sides.
    #[arg(long)]
    spin: bool,
    /// The plant's command line, replacing `[plant] command` (e.g. "python3 -m pbd_sim").
    #[arg(long, value_name = "COMMAND")]
    plant: Option<String>,
    /// One more argument for the plant (repeatable, e.g. --plant-arg=--no-grasp).
    #[arg(long = "plant-arg", value_name = "ARG", allow_hyphen_values = true)]
    plant_args: Vec<String>,
}

#[derive(Args)]
#[command(args_override_self = true)]
struct CtlArgs {
    /// The daemon's service prefix (its `[plant] prefix`), before the request.
    #[arg(long)]
    prefix: String,
    #[command(subcommand)]
    request: Request,
}

#[derive(Clone, Copy, ValueEnum)]
enum Grip {
    #[value(alias = "0")]
    Open,
    #[value(alias = "closed", alias = "1")]
    Close,
}

#[derive(Subcommand)]
enum Request {
    /// Status only.
    Status,
    /// Stop the daemon (finalises the log, terminates the plant).
    Stop,
    /// Switch to a mode.
    Mode {
        /// zero, hold, joint, cartesian, script, dmp, teach or play.
        #[arg(value_parser = parse_mode)]
        mode: Mode,
    },
    /// Set both gripper commands.
    Gripper {
        /// Left gripper.
        left: Grip,
        /// Right gripper.
        right: Grip,
    },
    /// Load the [[script]] segments of a TOML file (played in mode script).
    Load {
        /// The TOML file.
        path: std::path::PathBuf,
    },
    /// Teach mode: write the refined skill to a file.
    SaveSkill {
        /// Where to write it.
        path: std::path::PathBuf,
    },
    /// Play mode: set the operator's speed scale, in (0, 4].
    NuScale {
        /// The scale.
        #[arg(value_parser = positive)]
        value: f64,
    },
}

#[derive(Args)]
#[command(args_override_self = true)]
struct EchoArgs {
    /// iceoryx2 service prefix.
    #[arg(long, default_value = "pbd")]
    prefix: String,
    /// Busy-poll for states instead of waiting on the event.
    #[arg(long)]
    spin: bool,
    /// Stop after this many ticks.
    #[arg(long, default_value_t = u64::MAX)]
    ticks: u64,
    /// Joint stiffness [N m/rad].
    #[arg(long, default_value_t = 300.0, value_parser = finite)]
    kp: f64,
    /// Joint damping [N m s/rad].
    #[arg(long, default_value_t = 15.0, value_parser = finite)]
    kd: f64,
    /// Wait this long for the first state [ms].
    #[arg(long, default_value_t = 30_000)]
    startup_timeout_ms: u64,
    /// Exit after this much plant silence [ms].
    #[arg(long, default_value_t = 2_000)]
    idle_timeout_ms: u64,
    /// Answer tick K with a wrong seq (to test the plant's check).
    #[arg(long, value_name = "K")]
    corrupt_seq_at: Option<u64>,
}

/// Summary of an echo-hold run.
struct EchoStats {
    ticks: u64,
    first_seq: Option<u64>,
    last_seq: Option<u64>,
    seq_gaps: u64,
    max_compute_ns: u128,
    sum_compute_ns: u128,
    ended_by: &'static str,
}

fn echo_hold(a: &EchoArgs) -> Result<(), PlantError> {
    let (startup_timeout, idle_timeout) = (
        Duration::from_millis(a.startup_timeout_ms),
        Duration::from_millis(a.idle_timeout_ms),
    );
    let settings = IpcSettings::default()
        .prefix(&a.prefix)
        .node_name("pbd-ctrl-echo")
        .wait(if a.spin {
            WaitMode::Spin
        } else {
            WaitMode::Event
        });
    let mut plant = IceoryxPlant::connect(&settings)?;
    let cleanup = plant.cleanup();
    eprintln!(
        "pbd-ctrl echo-hold: services {:?} ready ({} dead nodes cleaned up, {} failed)",
        plant.names().state,
        cleanup.cleanups,
        cleanup.failed_cleanups
    );
    let mut st = PlantState::default();
    let mut cmd = PlantCommand {
        mode: wire::mode::ECHO,
        ..PlantCommand::default()
    };
    let mut q_ref: Option<[f64; MAX_JOINTS]> = None;
    let mut s = EchoStats {
        ticks: 0,
        first_seq: None,
        last_seq: None,
        seq_gaps: 0,
        max_compute_ns: 0,
        sum_compute_ns: 0,
        ended_by: "ticks",
    };
    while s.ticks < a.ticks {
        let timeout = if s.ticks == 0 {
            startup_timeout
        } else {
            idle_timeout
        };
        let got = match plant.recv_state(&mut st, timeout) {
            Ok(got) => got,
            Err(PlantError::Interrupted) => {
                s.ended_by = "signal";
                break;
            }
            Err(e) => return Err(e),
        };
        if !got {
            s.ended_by = if s.ticks == 0 {
                "startup-timeout"
            } else {
                "idle-timeout"
            };
            break;
        }
        let t0 = Instant::now();
        if let Some(last) = s.last_seq {
            if st.seq != last + 1 {
                s.seq_gaps += 1;
            }
        }
        s.first_seq.get_or_insert(st.seq);
        s.last_seq = Some(st.seq);
        let qr = *q_ref.get_or_insert(st.q);
        for (((tau, r), q), qd) in cmd.tau.iter_mut().zip(&qr).zip(&st.q).zip(&st.qdot) {
            *tau = a.kp * (r - q) - a.kd * qd;
        }
        cmd.gripper_cmd = st.gripper_state;
        cmd.n_joints = st.n_joints; // a plumbing peer: whatever robot the plant has
        cmd.seq = if a.corrupt_seq_at == Some(st.seq) {
            st.seq.wrapping_add(7)
        } else {
            st.seq
        };
        plant.send_command(&cmd)?;
        let dt = t0.elapsed().as_nanos();
        s.max_compute_ns = s.max_compute_ns.max(dt);
        s.sum_compute_ns += dt;
        s.ticks += 1;
    }
    let mean_us = if s.ticks > 0 {
        s.sum_compute_ns as f64 / s.ticks as f64 / 1e3
    } else {
        0.0
    };
    println!(
        "{}",
        serde_json::json!({
            "ticks": s.ticks,
            "first_seq": s.first_seq,
            "last_seq": s.last_seq,
            "seq_gaps": s.seq_gaps,
            "ended_by": s.ended_by,
            "mean_compute_us": mean_us,
            "max_compute_us": s.max_compute_ns as f64 / 1e3,
            "dead_nodes_cleaned": cleanup.cleanups,
            "wait": if a.spin { "spin" } else { "event" },
        })
    );
    Ok(())
}

/// The scenario of `run`: the file (or the defaults), then the options on top, validated.
fn run_config(a: &RunArgs) -> Result<Config, String> {
    let mut cfg = match &a.config {
        Some(path) => Config::load(path).map_err(|e| e.to_string())?,
        None => Config::default(),
    };
    cfg.looping.paced |= a.paced;
    cfg.plant.spawn &= !a.no_spawn;
    cfg.plant.spin |= a.spin;
    if let Some(m) = a.mode {
        cfg.mode = m;
    }
    if let Some(p) = &a.prefix {
        cfg.plant.prefix = p.clone();
    }
    if let Some(l) = &a.log {
        cfg.log.path = l.clone();
    }
    if let Some(d) = a.duration {
        cfg.plant.duration = d;
    }
    if let Some(cmd) = &a.plant {
        cfg.plant.command = cmd.split_whitespace().map(str::to_string).collect();
        if cfg.plant.command.is_empty() {
            return Err("--plant: empty command".into());
        }
    }
    cfg.plant.args.extend(a.plant_args.iter().cloned());
    cfg.validate().map_err(|e| e.to_string())?;
    Ok(cfg)
}

fn ctl_cmd(a: &CtlArgs) -> ExitCode {
    let prefix = &a.prefix;
    let mut req = ControlRequest::default();
    let fail = |msg: String| {
        eprintln!("pbd-ctrl ctl: {msg}");
        ExitCode::FAILURE
    };
    match &a.request {
        Request::Status => req.kind = kind::STATUS,
        Request::Stop => req.kind = kind::STOP,
        Request::Mode { mode } => {
            req.kind = kind::SET_MODE;
            req.mode = mode.code();
        }
        Request::Gripper { left, right } => {
            req.kind = kind::GRIPPER;
            req.gripper = [*left as u64, *right as u64];
        }
        Request::Load { path } | Request::SaveSkill { path } => {
            let load = matches!(a.request, Request::Load { .. });
            let abs = if load {
                std::fs::canonicalize(path)
            } else {
                std::path::absolute(path)
            }
            .map_err(|e| format!("{}: {e}", path.display()));
            let abs = match abs {
                Ok(p) => p.display().to_string(),
                Err(e) => return fail(e),
            };
            let b = abs.as_bytes();
            if b.len() > req.path.len() {
                return fail(format!("{abs}: path longer than {} bytes", req.path.len()));
            }
            req.kind = if load {
                kind::LOAD_SCRIPT
            } else {
                kind::SAVE_SKILL
            };
            req.path[..b.len()].copy_from_slice(b);
            req.path_len = b.len() as u64;
        }
        Request::NuScale { value } => {
            req.kind = kind::NU_SCALE;
            req.value = *value;
        }
    }
    match request(prefix, &req, Duration::from_secs(5)) {
        Ok(r) => {
            println!("{}", r.to_json());
            if r.ok == 1 {
                ExitCode::SUCCESS
            } else {
                eprintln!("pbd-ctrl ctl: refused: {}", r.reason());
                ExitCode::FAILURE
            }
        }
        Err(e) => fail(e),
    }
}

fn run_cmd(a: &RunArgs) -> ExitCode {
    let cfg = match run_config(a) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("pbd-ctrl run: {e}");
            return ExitCode::FAILURE;
        }
    };
    match pbd_rt_ctrl::daemon::run_with_service(&cfg) {
        Ok(s) => {
            eprintln!(
                "pbd-ctrl run: {} ticks ({:.3} s simulated in {:.3} s wall, {:.1}x real time), ended by {}, {} faults",
                s.ticks,
                s.sim_s,
                s.wall_s,
                if s.wall_s > 0.0 { s.sim_s / s.wall_s } else { 0.0 },
                s.ended_by,
                s.faults
            );
            let c = s.compute;
            eprintln!(
                "pbd-ctrl run: compute us p50 {:.2} p99 {:.2} p99.9 {:.2} max {:.2}",
                c.p50_us, c.p99_us, c.p999_us, c.max_us
            );
            if cfg.looping.paced {
                let j = s.jitter;
                eprintln!(
                    "pbd-ctrl run: period jitter us p50 {:.2} p99 {:.2} p99.9 {:.2} max {:.2}, overruns {}",
                    j.p50_us, j.p99_us, j.p999_us, j.max_us, s.overruns
                );
            }
            if s.tracking_max > 0.0 {
                eprintln!(
                    "pbd-ctrl run: TCP tracking error rms {:.3} mm, max {:.3} mm",
                    s.tracking_rms * 1e3,
                    s.tracking_max * 1e3
                );
            }
            println!("{}", s.to_json());
            if s.ended_by.is_failure() {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            eprintln!("pbd-ctrl run: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let cli = Cli::parse();
    match &cli.command {
        Command::WireLayout => {
            println!("{}", wire::layout_json());
            ExitCode::SUCCESS
        }
        Command::Run(a) => run_cmd(a),
        Command::Ctl(a) => ctl_cmd(a),
        Command::EchoHold(a) => match echo_hold(a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("pbd-ctrl echo-hold: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Completions { shell } => {
            clap_complete::generate(
                *shell,
                &mut Cli::command(),
                "pbd-ctrl",
                &mut std::io::stdout(),
            );
            ExitCode::SUCCESS
        }
    }
}
