//! The controller's view of the plant, independent of the transport.
//!
//! The controller loop only talks to a [`Plant`]: it receives the state of tick k and sends the
//! command for tick k. [`crate::ipc::IceoryxPlant`] implements it over iceoryx2 shared memory
//! for the MuJoCo plant in lockstep; a hardware adapter (e.g. KUKA FRI) can implement the same
//! trait later. Implementations must not allocate in [`Plant::recv_state`] and
//! [`Plant::send_command`]: they run on the 2 kHz thread. (The iceoryx2 0.10 publisher itself
//! allocates one 48-byte `Arc` per sent sample inside its loan; `tests/no_alloc.rs` pins that
//! this is the only allocation on the tick.)

use core::time::Duration;

use crate::wire::{PlantCommand, PlantState};

/// Transport failures of a [`Plant`].
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// Setting up the transport failed (service creation, port creation, ...).
    #[error("plant transport setup failed: {what}: {detail}")]
    Setup {
        /// Which resource.
        what: &'static str,
        /// The underlying error, formatted.
        detail: String,
    },
    /// Receiving a state failed.
    #[error("receiving the plant state failed: {0}")]
    Receive(String),
    /// Sending a command failed.
    #[error("sending the command failed: {0}")]
    Send(String),
    /// Waiting for the plant failed (signal, broken listener).
    #[error("waiting for the plant failed: {0}")]
    Wait(String),
    /// SIGINT / SIGTERM arrived while waiting (a clean shutdown request, not a fault).
    #[error("interrupted by a termination request")]
    Interrupted,
    /// A state arrived with a layout version this controller does not understand.
    #[error("plant state has layout version {got}, expected {expected}")]
    LayoutVersion {
        /// Version this binary was built with.
        expected: u64,
        /// Version in the sample.
        got: u64,
    },
}

/// A plant as seen by the controller: states in, commands out, one of each per tick.
pub trait Plant {
    /// Waits up to `timeout` for the next state and copies it into `out`. Returns `Ok(false)` on
    /// timeout (the watchdog decides what a silent plant means). States are delivered in the
    /// order they were sent; in lockstep there is exactly one per tick.
    fn recv_state(&mut self, out: &mut PlantState, timeout: Duration) -> Result<bool, PlantError>;

    /// Sends the command for the state last received (`cmd.seq` must be that state's `seq`).
    fn send_command(&mut self, cmd: &PlantCommand) -> Result<(), PlantError>;

    /// Whether the plant still publishes states. `false` once it has closed its state port:
    /// a plant that ends its run early (e.g. `--stop-after-release`) closes its ports before
    /// it exits, so its silence from then on is the end of the run, not a fault. A plant that
    /// dies keeps its port until the next dead-node cleanup: that silence stays a fault.
    fn connected(&self) -> bool {
        true
    }
}
