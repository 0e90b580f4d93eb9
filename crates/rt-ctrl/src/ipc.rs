//! iceoryx2 transport between the controller and the MuJoCo plant (lockstep).
//!
//! Services, all under a configurable prefix `P` (see [`crate::wire`] for the suffixes):
//!
//! | service            | pattern           | payload        | writer     | reader     |
//! |--------------------|-------------------|----------------|------------|------------|
//! | `P/state`          | publish-subscribe | `PlantState`   | plant      | controller |
//! | `P/command`        | publish-subscribe | `PlantCommand` | controller | plant      |
//! | `P/state_ready`    | event             | -              | plant      | controller |
//! | `P/command_ready`  | event             | -              | controller | plant      |
//!
//! Lockstep tick k: the plant runs `mj_step1`, publishes state k and notifies `state_ready`;
//! the controller wakes up (event wait, or busy polling in [`WaitMode::Spin`]), computes and
//! publishes command k (same `seq`) and notifies `command_ready`; the plant checks the `seq`
//! and runs `mj_step2`.
//!
//! Both sides create their node with iceoryx2's default config, whose
//! `cleanup_dead_nodes_on_creation` removes the resources of dead nodes (a crashed earlier
//! run); [`IceoryxPlant::connect`] additionally calls `try_cleanup_dead_nodes` and reports
//! what it removed in [`IceoryxPlant::cleanup`].

use core::time::Duration;
use std::time::Instant;

use iceoryx2::node::CleanupState;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::plant::{Plant, PlantError};
use crate::wire::{
    PlantCommand, PlantState, COMMAND_EVENT, COMMAND_SERVICE, LAYOUT_VERSION, STATE_EVENT,
    STATE_SERVICE,
};

/// How a blocking wait waits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitMode {
    /// Sleep on the iceoryx2 event until the peer notifies (default; no CPU burnt).
    Event,
    /// Busy-poll the subscriber (lowest latency; burns a core).
    Spin,
}

/// Full service names for a prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// `P/state`
    pub state: String,
    /// `P/command`
    pub command: String,
    /// `P/state_ready`
    pub state_event: String,
    /// `P/command_ready`
    pub command_event: String,
}

impl ServiceNames {
    /// Names under `prefix` (no trailing slash).
    pub fn new(prefix: &str) -> Self {
        let p = prefix.trim_end_matches('/');
        Self {
            state: format!("{p}/{STATE_SERVICE}"),
            command: format!("{p}/{COMMAND_SERVICE}"),
            state_event: format!("{p}/{STATE_EVENT}"),
            command_event: format!("{p}/{COMMAND_EVENT}"),
        }
    }
}

/// Settings of [`IceoryxPlant`], builder style.
#[derive(Debug, Clone)]
pub struct IpcSettings {
    /// Service prefix.
    pub prefix: String,
    /// Node name (shows in `iox2 node list`).
    pub node_name: String,
    /// Event (default) or spin.
    pub wait: WaitMode,
    /// Subscriber buffer (states queued before the controller reads them).
    pub buffer: usize,
}

impl Default for IpcSettings {
    fn default() -> Self {
        Self {
            prefix: "pbd".to_string(),
            node_name: "pbd-ctrl".to_string(),
            wait: WaitMode::Event,
            buffer: 4,
        }
    }
}

impl IpcSettings {
    /// Sets the service prefix.
    pub fn prefix(mut self, prefix: &str) -> Self {
        self.prefix = prefix.to_string();
        self
    }
    /// Sets the wait mode.
    pub fn wait(mut self, wait: WaitMode) -> Self {
        self.wait = wait;
        self
    }
    /// Sets the node name.
    pub fn node_name(mut self, name: &str) -> Self {
        self.node_name = name.to_string();
        self
    }
}

fn setup<E: core::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> PlantError {
    move |e| PlantError::Setup {
        what,
        detail: format!("{e:?}"),
    }
}

/// Longest sleep on an event before checking for SIGINT/SIGTERM again (a signal that arrives
/// outside the wait does not interrupt it).
const SIGNAL_POLL: Duration = Duration::from_millis(100);

fn wait_error(e: iceoryx2::port::listener::ListenerWaitError) -> PlantError {
    if e == iceoryx2::port::listener::ListenerWaitError::InterruptSignal {
        PlantError::Interrupted
    } else {
        PlantError::Wait(format!("{e:?}"))
    }
}

/// A wire message: a `#[repr(C)]` iceoryx2 payload with a layout version.
pub trait WireMessage: Copy + core::fmt::Debug + ZeroCopySend + 'static {
    /// The sender's [`LAYOUT_VERSION`].
    fn layout_version(&self) -> u64;
}

impl WireMessage for PlantState {
    fn layout_version(&self) -> u64 {
        self.layout_version
    }
}

impl WireMessage for PlantCommand {
    fn layout_version(&self) -> u64 {
        self.layout_version
    }
}

/// One side of the lockstep link: receives `In` samples (woken by `in_event`), sends `Out`
/// samples (then notifies `out_event`). The controller is `Endpoint<PlantState, PlantCommand>`,
/// the plant `Endpoint<PlantCommand, PlantState>`.
struct Endpoint<In: WireMessage, Out: WireMessage> {
    sub: Subscriber<ipc::Service, In, ()>,
    publ: Publisher<ipc::Service, Out, ()>,
    listener: Listener<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    in_service: PubSubFactory<ipc::Service, In, ()>,
    out_service: PubSubFactory<ipc::Service, Out, ()>,
    in_event: EventFactory<ipc::Service>,
    out_event: EventFactory<ipc::Service>,
    wait: WaitMode,
    cleanup: CleanupState,
    names: ServiceNames,
    // the node must outlive its ports: declared last, dropped last
    _node: Node<ipc::Service>,
}

fn open_pubsub<T: WireMessage>(
    node: &Node<ipc::Service>,
    name: &str,
    buffer: usize,
) -> Result<PubSubFactory<ipc::Service, T, ()>, PlantError> {
    node.service_builder(&ServiceName::new(name).map_err(setup("service name"))?)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(buffer)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(setup("publish-subscribe service"))
}

fn open_event(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<EventFactory<ipc::Service>, PlantError> {
    node.service_builder(&ServiceName::new(name).map_err(setup("service name"))?)
        .event()
        .open_or_create()
        .map_err(setup("event service"))
}

impl<In: WireMessage, Out: WireMessage> Endpoint<In, Out> {
    /// `in_names` / `out_names`: (pub-sub service, event service) for each direction.
    fn connect(
        settings: &IpcSettings,
        names: ServiceNames,
        inbound: (&str, &str),
        outbound: (&str, &str),
    ) -> Result<Self, PlantError> {
        let node_name = NodeName::new(&settings.node_name).map_err(setup("node name"))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .create::<ipc::Service>()
            .map_err(setup("node"))?;
        let cleanup = node.try_cleanup_dead_nodes();
        // a termination request sets the loop's flag (and interrupts a wait) instead of
        // killing the process
        crate::signals::install().map_err(|e| PlantError::Setup {
            what: "SIGINT/SIGTERM handler",
            detail: e.to_string(),
        })?;
        let in_service = open_pubsub::<In>(&node, inbound.0, settings.buffer)?;
        let out_service = open_pubsub::<Out>(&node, outbound.0, settings.buffer)?;
        let in_event = open_event(&node, inbound.1)?;
        let out_event = open_event(&node, outbound.1)?;
        // one controller per prefix: a second one would interleave its commands with the
        // first one's (dead nodes' ports were cleaned above)
        if out_service.dynamic_config().number_of_publishers() > 0 {
            return Err(PlantError::Setup {
                what: "publisher",
                detail: format!(
                    "another process already publishes on `{}` (a second pbd-ctrl on this prefix?)",
                    outbound.0
                ),
            });
        }
        let sub = in_service
            .subscriber_builder()
            .buffer_size(settings.buffer)
            .create()
            .map_err(setup("subscriber"))?;
        let publ = out_service
            .publisher_builder()
            .create()
            .map_err(setup("publisher"))?;
        let listener = in_event
            .listener_builder()
            .create()
            .map_err(setup("listener"))?;
        let notifier = out_event
            .notifier_builder()
            .create()
            .map_err(setup("notifier"))?;
        Ok(Self {
            sub,
            publ,
            listener,
            notifier,
            in_service,
            out_service,
            in_event,
            out_event,
            wait: settings.wait,
            cleanup,
            names,
            _node: node,
        })
    }

    /// The peer's ports exist: a subscriber for what we send, a publisher of what we receive,
    /// and a listener on our notifications.
    /// Whether the peer's publisher on the inbound service exists.
    fn peer_publishing(&self) -> bool {
        self.in_service.dynamic_config().number_of_publishers() >= 1
    }

    fn peer_present(&self) -> bool {
        self.out_service.dynamic_config().number_of_subscribers() >= 1
            && self.in_service.dynamic_config().number_of_publishers() >= 1
            && self.out_event.dynamic_config().number_of_listeners() >= 1
            && self.in_event.dynamic_config().number_of_notifiers() >= 1
    }

    fn try_take(&mut self, out: &mut In) -> Result<bool, PlantError> {
        match self.sub.receive() {
            Ok(Some(sample)) => {
                let s: &In = &sample;
                if s.layout_version() != LAYOUT_VERSION {
                    return Err(PlantError::LayoutVersion {
                        expected: LAYOUT_VERSION,
                        got: s.layout_version(),
                    });
                }
                *out = *s;
                Ok(true)
            }
            Ok(None) => Ok(false),
            Err(e) => Err(PlantError::Receive(format!("{e:?}"))),
        }
    }

    fn recv(&mut self, out: &mut In, timeout: Duration) -> Result<bool, PlantError> {
        let deadline = Instant::now() + timeout;
        loop {
            // SIGINT/SIGTERM (`crate::signals`, an atomic load): noticed on the tick it
            // arrives, whether or not the wait below is interrupted by it
            if crate::signals::termination_requested() {
                return Err(PlantError::Interrupted);
            }
            if self.try_take(out)? {
                if self.wait == WaitMode::Spin {
                    // keep the event queue from filling up while nobody sleeps on it
                    self.listener.try_wait(|_| {}).map_err(wait_error)?;
                }
                return Ok(true);
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(false);
            }
            match self.wait {
                WaitMode::Event => {
                    // wakes on the peer's notification (or the timeout); a sample published
                    // between `try_take` and here has its notification pending, so none is lost
                    self.listener
                        .timed_wait(|_| {}, (deadline - now).min(SIGNAL_POLL))
                        .map_err(wait_error)?;
                }
                WaitMode::Spin => core::hint::spin_loop(),
            }
        }
    }

    fn send(&mut self, msg: &Out) -> Result<(), PlantError> {
        self.publ
            .send_copy(*msg)
            .map_err(|e| PlantError::Send(format!("{e:?}")))?;
        self.notifier
            .notify()
            .map_err(|e| PlantError::Send(format!("{e:?}")))?;
        Ok(())
    }
}

/// The MuJoCo plant behind iceoryx2, controller side.
pub struct IceoryxPlant {
    ep: Endpoint<PlantState, PlantCommand>,
}

impl IceoryxPlant {
    /// Creates the node (cleaning up dead nodes' resources), opens or creates the four services
    /// and the controller's ports. Does not wait for the plant.
    pub fn connect(settings: &IpcSettings) -> Result<Self, PlantError> {
        let n = ServiceNames::new(&settings.prefix);
        let inbound = (n.state.clone(), n.state_event.clone());
        let outbound = (n.command.clone(), n.command_event.clone());
        let ep = Endpoint::connect(
            settings,
            n,
            (&inbound.0, &inbound.1),
            (&outbound.0, &outbound.1),
        )?;
        Ok(Self { ep })
    }

    /// What the dead-node cleanup at start removed.
    pub fn cleanup(&self) -> CleanupState {
        CleanupState {
            cleanups: self.ep.cleanup.cleanups,
            failed_cleanups: self.ep.cleanup.failed_cleanups,
        }
    }

    /// The service names in use.
    pub fn names(&self) -> &ServiceNames {
        &self.ep.names
    }

    /// Whether the plant's ports exist.
    pub fn plant_present(&self) -> bool {
        self.ep.peer_present()
    }
}

impl Plant for IceoryxPlant {
    fn recv_state(&mut self, out: &mut PlantState, timeout: Duration) -> Result<bool, PlantError> {
        self.ep.recv(out, timeout)
    }

    fn send_command(&mut self, cmd: &PlantCommand) -> Result<(), PlantError> {
        self.ep.send(cmd)
    }

    fn connected(&self) -> bool {
        self.ep.peer_publishing()
    }
}

/// The plant's end of the link, in Rust: what `pbd_sim` does in Python. Used by tests (an
/// in-process plant stand-in) and available to a Rust-side plant or hardware bridge.
pub struct PlantPort {
    ep: Endpoint<PlantCommand, PlantState>,
}

impl PlantPort {
    /// Opens or creates the services under `settings.prefix` with the plant's ports.
    pub fn connect(settings: &IpcSettings) -> Result<Self, PlantError> {
        let n = ServiceNames::new(&settings.prefix);
        let inbound = (n.command.clone(), n.command_event.clone());
        let outbound = (n.state.clone(), n.state_event.clone());
        let ep = Endpoint::connect(
            settings,
            n,
            (&inbound.0, &inbound.1),
            (&outbound.0, &outbound.1),
        )?;
        Ok(Self { ep })
    }

    /// Whether the controller's ports exist.
    pub fn controller_present(&self) -> bool {
        self.ep.peer_present()
    }

    /// Publishes the state of a tick and notifies the controller.
    pub fn publish_state(&mut self, st: &PlantState) -> Result<(), PlantError> {
        self.ep.send(st)
    }

    /// Waits up to `timeout` for the next command.
    pub fn recv_command(
        &mut self,
        out: &mut PlantCommand,
        timeout: Duration,
    ) -> Result<bool, PlantError> {
        self.ep.recv(out, timeout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_prefixed() {
        let n = ServiceNames::new("pbd/run-1/");
        assert_eq!(n.state, "pbd/run-1/state");
        assert_eq!(n.command, "pbd/run-1/command");
        assert_eq!(n.state_event, "pbd/run-1/state_ready");
        assert_eq!(n.command_event, "pbd/run-1/command_ready");
    }
}
