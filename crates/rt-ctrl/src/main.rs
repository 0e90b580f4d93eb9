//! `pbd-ctrl`: the controller daemon, its control client and two plumbing tools:
//!
//! - `pbd-ctrl wire-layout` prints the sizes, offsets and type names of the wire structs as JSON
//!   (the Python plant's ctypes mirror is tested against it);
//! - `pbd-ctrl echo-hold [--prefix P] [--spin] [--ticks N] [--kp KP] [--kd KD]
//!   [--startup-timeout-ms T] [--idle-timeout-ms T] [--corrupt-seq-at K]` answers every plant
//!   state with a command of the same `seq` holding a joint PD around the first received
//!   configuration (no gravity compensation: it proves the IPC contract, it is not a
//!   controller). It exits after N ticks or when the plant has been silent for the idle
//!   timeout, and prints a JSON summary. `--corrupt-seq-at K` answers tick K with a wrong
//!   `seq` (to test the plant's check).
//!
//! - `pbd-ctrl ctl --prefix P status|stop|mode M|gripper open|close open|close|load SCRIPT.toml|save-skill PATH|nu-scale X`
//!   talks to a running daemon's control service (iceoryx2 request-response `P/control`) and prints the
//!   answer as JSON.
//! - `pbd-ctrl run [--config scenario.toml] [--paced] [--mode M] [--prefix P] [--log PATH]
//!   [--duration S] [--no-spawn] [--plant-arg ARG]...` runs the controller daemon: spawns and
//!   supervises the plant, runs the lockstep (or paced) loop with the watchdog, writes the MCAP
//!   log and prints loop statistics (a JSON line `{"pbd_ctrl": {...}}` on stdout, a readable
//!   summary on stderr). See `pbd_rt_ctrl::daemon` and `pbd_rt_ctrl::config`.

use core::time::Duration;
use std::process::ExitCode;
use std::time::Instant;

use pbd_rt_ctrl::ipc::{IceoryxPlant, IpcSettings, WaitMode};
use pbd_rt_ctrl::plant::{Plant, PlantError};
use pbd_rt_ctrl::wire::{self, PlantCommand, PlantState, N_JOINTS};

const USAGE: &str = "usage: pbd-ctrl run [--config F] [--paced] [--mode hold|joint|cartesian|script|dmp|teach|play|zero] [--prefix P] [--log PATH] [--duration S] [--no-spawn] [--plant-arg ARG]...\n       pbd-ctrl ctl --prefix P status|stop|mode M|gripper open|close open|close|load SCRIPT.toml|save-skill PATH|nu-scale X\n       pbd-ctrl wire-layout\n       pbd-ctrl echo-hold [--prefix P] [--spin] [--ticks N] [--kp KP] [--kd KD] [--startup-timeout-ms T] [--idle-timeout-ms T] [--corrupt-seq-at K]";

#[derive(Debug)]
struct EchoArgs {
    prefix: String,
    spin: bool,
    ticks: u64,
    kp: f64,
    kd: f64,
    startup_timeout: Duration,
    idle_timeout: Duration,
    corrupt_seq_at: Option<u64>,
}

fn parse_echo(args: &[String]) -> Result<EchoArgs, String> {
    let mut a = EchoArgs {
        prefix: "pbd".into(),
        spin: false,
        ticks: u64::MAX,
        kp: 300.0,
        kd: 15.0,
        startup_timeout: Duration::from_secs(30),
        idle_timeout: Duration::from_secs(2),
        corrupt_seq_at: None,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        let num = |name: &str, v: String| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{name}: not a finite number: {v:?}"))
        };
        let int = |name: &str, v: String| -> Result<u64, String> {
            v.parse::<u64>()
                .map_err(|_| format!("{name}: not a non-negative integer: {v:?}"))
        };
        match flag.as_str() {
            "--prefix" => a.prefix = value("--prefix")?,
            "--spin" => a.spin = true,
            "--ticks" => a.ticks = int("--ticks", value("--ticks")?)?,
            "--kp" => a.kp = num("--kp", value("--kp")?)?,
            "--kd" => a.kd = num("--kd", value("--kd")?)?,
            "--startup-timeout-ms" => {
                a.startup_timeout = Duration::from_millis(int(flag, value(flag)?)?)
            }
            "--idle-timeout-ms" => a.idle_timeout = Duration::from_millis(int(flag, value(flag)?)?),
            "--corrupt-seq-at" => a.corrupt_seq_at = Some(int(flag, value(flag)?)?),
            other => return Err(format!("unknown option {other:?}")),
        }
    }
    Ok(a)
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
    let mut q_ref: Option<[f64; N_JOINTS]> = None;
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
            a.startup_timeout
        } else {
            a.idle_timeout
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
    let opt = |v: Option<u64>| v.map_or("null".to_string(), |x| x.to_string());
    println!(
        "{{\"ticks\":{},\"first_seq\":{},\"last_seq\":{},\"seq_gaps\":{},\"ended_by\":\"{}\",\"mean_compute_us\":{:.3},\"max_compute_us\":{:.3},\"dead_nodes_cleaned\":{},\"wait\":\"{}\"}}",
        s.ticks,
        opt(s.first_seq),
        opt(s.last_seq),
        s.seq_gaps,
        s.ended_by,
        if s.ticks > 0 { s.sum_compute_ns as f64 / s.ticks as f64 / 1e3 } else { 0.0 },
        s.max_compute_ns as f64 / 1e3,
        cleanup.cleanups,
        if a.spin { "spin" } else { "event" },
    );
    Ok(())
}

fn parse_run(args: &[String]) -> Result<pbd_rt_ctrl::config::Config, String> {
    use pbd_rt_ctrl::config::{Config, Mode};
    let mut cfg: Option<Config> = None;
    let mut overrides: Vec<(String, String)> = Vec::new();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        match flag.as_str() {
            "--config" => {
                let path = value()?;
                cfg = Some(Config::load(std::path::Path::new(&path)).map_err(|e| e.to_string())?)
            }
            "--paced" | "--no-spawn" | "--spin" => overrides.push((flag.clone(), String::new())),
            "--mode" | "--prefix" | "--log" | "--duration" | "--plant-arg" => {
                overrides.push((flag.clone(), value()?))
            }
            other => return Err(format!("unknown option {other:?}")),
        }
    }
    let mut cfg = cfg.unwrap_or_default();
    for (k, v) in overrides {
        match k.as_str() {
            "--paced" => cfg.looping.paced = true,
            "--no-spawn" => cfg.plant.spawn = false,
            "--spin" => cfg.plant.spin = true,
            "--mode" => {
                cfg.mode = Mode::parse(&v).ok_or_else(|| {
                    format!("unknown mode {v:?} (hold, joint, cartesian, script, dmp, zero)")
                })?
            }
            "--prefix" => cfg.plant.prefix = v,
            "--log" => cfg.log.path = v,
            "--duration" => {
                cfg.plant.duration = v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| format!("--duration: not a positive number: {v:?}"))?
            }
            "--plant-arg" => cfg.plant.args.push(v),
            _ => {}
        }
    }
    cfg.validate().map_err(|e| e.to_string())?;
    Ok(cfg)
}

fn ctl_cmd(args: &[String]) -> ExitCode {
    use pbd_rt_ctrl::config::Mode;
    use pbd_rt_ctrl::service::{kind, request, ControlRequest};
    let mut prefix = None;
    let mut rest: Vec<&str> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--prefix" {
            prefix = it.next().cloned();
        } else {
            rest.push(a);
        }
    }
    let fail = |msg: String| {
        eprintln!("pbd-ctrl ctl: {msg}\n{USAGE}");
        ExitCode::from(2)
    };
    let Some(prefix) = prefix else {
        return fail("--prefix P is required (the daemon's service prefix)".into());
    };
    let mut req = ControlRequest::default();
    match rest.as_slice() {
        ["status"] => req.kind = kind::STATUS,
        ["stop"] => req.kind = kind::STOP,
        ["mode", m] => match Mode::parse(m) {
            Some(m) => {
                req.kind = kind::SET_MODE;
                req.mode = m.code();
            }
            None => return fail(format!("unknown mode {m:?}")),
        },
        ["gripper", l, r] => {
            let g = |s: &str| match s {
                "open" | "0" => Some(0),
                "close" | "closed" | "1" => Some(1),
                _ => None,
            };
            match (g(l), g(r)) {
                (Some(a), Some(b)) => {
                    req.kind = kind::GRIPPER;
                    req.gripper = [a, b];
                }
                _ => return fail("gripper values are open|close".into()),
            }
        }
        [verb @ ("load" | "save-skill"), path] => {
            let abs = if *verb == "load" {
                std::fs::canonicalize(path).map(|p| p.display().to_string())
            } else {
                std::path::absolute(path).map(|p| p.display().to_string())
            }
            .unwrap_or_else(|_| path.to_string());
            let b = abs.as_bytes();
            if b.len() > req.path.len() {
                return fail("path longer than 256 bytes".into());
            }
            req.kind = if *verb == "load" {
                kind::LOAD_SCRIPT
            } else {
                kind::SAVE_SKILL
            };
            req.path[..b.len()].copy_from_slice(b);
            req.path_len = b.len() as u64;
        }
        ["nu-scale", v] => match v.parse::<f64>() {
            Ok(x) => {
                req.kind = kind::NU_SCALE;
                req.value = x;
            }
            Err(_) => return fail(format!("nu-scale needs a number, got {v:?}")),
        },
        _ => return fail(format!("unknown request {rest:?}")),
    }
    match request(&prefix, &req, Duration::from_secs(5)) {
        Ok(r) => {
            println!("{}", r.to_json());
            if r.ok == 1 {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Err(e) => {
            eprintln!("pbd-ctrl ctl: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_cmd(args: &[String]) -> ExitCode {
    let cfg = match parse_run(args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("pbd-ctrl run: {e}\n{USAGE}");
            return ExitCode::from(2);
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
            match s.ended_by {
                "plant-lost" | "plant-exited-at-start" | "transport-error" | "startup-timeout" => {
                    ExitCode::FAILURE
                }
                _ => ExitCode::SUCCESS,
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
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("wire-layout") => {
            println!("{}", wire::layout_json());
            ExitCode::SUCCESS
        }
        Some("run") => run_cmd(&args[1..]),
        Some("ctl") => ctl_cmd(&args[1..]),
        Some("echo-hold") => match parse_echo(&args[1..]) {
            Ok(a) => match echo_hold(&a) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("pbd-ctrl echo-hold: {e}");
                    ExitCode::FAILURE
                }
            },
            Err(e) => {
                eprintln!("pbd-ctrl echo-hold: {e}\n{USAGE}");
                ExitCode::from(2)
            }
        },
        _ => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
    }
}
