//! `pbd-rt-ctrl`: the controller side of the plant <-> controller contract.
//!
//! - [`wire`]: the `#[repr(C)]` state/command types (single source of truth of the layout).
//! - [`plant`]: the [`plant::Plant`] trait the controller loop talks to, so the iceoryx2
//!   simulation transport can later be replaced by a hardware adapter (e.g. KUKA FRI).
//! - [`ipc`]: the iceoryx2 implementation of [`plant::Plant`] (lockstep with the MuJoCo plant).
//! - [`config`]: the `scenario.toml` schema (`pbd-ctrl run --config`), defaults for everything,
//!   typed errors.
//! - [`controller`]: one tick, transport-free and allocation-free: watchdog (sequence, NaN/inf,
//!   range) with safe hold and recovery, modes zero / hold / joint / cartesian / script / dmp / teach / play through
//!   `pbd_dualarm`'s bi-manual impedance law (eq. 28-32), payloads, grippers.
//! - [`daemon`]: `pbd-ctrl run`: the supervised plant child, the lockstep or paced loop, loop
//!   statistics, the end conditions (signal, plant exit or loss, stop request).
//! - [`logger`]: MCAP logging from a logger thread through a wait-free ring (channels
//!   `/pbd/state`, `/pbd/command`, `/pbd/reference`, `/pbd/loop_stats`, `/pbd/events`, and
//!   the standard ROS 2 topics of [`ros2`] for Foxglove's 3D panel).
//! - [`ros2`]: CDR encoding and schemas of `JointState`, `TFMessage`, `WrenchStamped`, `String`.
//! - [`pacing`]: absolute deadlines (`clock_nanosleep(TIMER_ABSTIME)`), `SCHED_FIFO`, `mlockall`.
//! - [`service`]: the control service (iceoryx2 request-response `P/control`) and its client.
//! - [`signals`]: SIGINT/SIGTERM as a flag read on every tick.
//! - [`stats`]: allocation-free histograms (p50/p99/p99.9/max).

pub mod config;
pub mod controller;
pub mod daemon;
pub mod ipc;
pub mod logger;
pub mod pacing;
pub mod plant;
pub mod ros2;
pub mod service;
pub mod signals;
pub mod stats;
pub mod teach;
pub mod wire;
