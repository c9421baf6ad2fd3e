//! What both client endpoints share: connecting to the run's soil (node,
//! own wake listener, clients of the soil's services, a notifier on the
//! soil's wake service) and one blocking exchange that watches the soil's
//! liveness.

use std::fmt::Debug;
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;

use super::{
    RunConfig, ServiceFailure, SetupError, Svc, create_node, open_wake_service, service_name,
};
use crate::wire::{Control, ControlReply, WindowReply, WindowRequest, control_kind, status};

/// Timeouts of a client endpoint ([`VehicleEndpoint`](super::VehicleEndpoint)
/// or [`ControllerEndpoint`](super::ControllerEndpoint)).
#[derive(Debug, Clone)]
pub struct VehicleOptions {
    /// How long `connect` waits for the soil server to
    /// appear.
    pub connect_timeout: Duration,
    /// How long one window or command waits for its reply before
    /// [`ExchangeError::Timeout`]. Covers the soil's computing time.
    pub reply_timeout: Duration,
    /// How often a waiting exchange checks that the soil's node is alive
    /// (so a dead soil is reported within about this time).
    pub liveness_interval: Duration,
}

impl Default for VehicleOptions {
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(5),
            reply_timeout: Duration::from_secs(10),
            liveness_interval: Duration::from_millis(100),
        }
    }
}

/// Errors of connecting a client endpoint to the soil.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The node, a name or a wake service could not be set up.
    #[error("setting up the client failed: {0}")]
    Setup(#[from] SetupError),
    /// No soil server appeared within the connect timeout.
    #[error("no soil server for run {token} within {waited:?} (last error: {last})")]
    NoServer {
        /// Run token.
        token: String,
        /// Time waited.
        waited: Duration,
        /// The last reason the services could not be opened.
        last: String,
    },
    /// A service exists but cannot be opened, e.g.
    /// `IncompatibleRequestOrResponseType` when the two sides were built
    /// with different wire types.
    #[error("opening service {} failed: {}", .0.service, .0.detail)]
    Service(ServiceFailure),
    /// A port (client, notifier, listener) could not be created.
    #[error("creating a port of {} failed: {}", .0.service, .0.detail)]
    Port(ServiceFailure),
}

/// Errors of one exchange (a window or a command) with the soil.
#[derive(Debug, thiserror::Error)]
pub enum ExchangeError {
    /// The soil's node is dead (its process was killed or crashed).
    #[error("the soil server of run {token} is dead (no reply to the {what})")]
    ServerDead {
        /// Run token.
        token: String,
        /// `window` or the command's name.
        what: &'static str,
    },
    /// No reply within [`VehicleOptions::reply_timeout`] although the soil's
    /// node is alive.
    #[error("no reply to the {what} within {waited:?} (soil alive but not answering)")]
    Timeout {
        /// `window` or the command's name.
        what: &'static str,
        /// Time waited.
        waited: Duration,
    },
    /// The soil answered with an error status.
    #[error("the soil refused the {what}: {} ({status}): {message}", status::name(*status))]
    Rejected {
        /// `window` or the command's name.
        what: &'static str,
        /// One of [`status`].
        status: u32,
        /// The soil's explanation.
        message: String,
    },
    /// The reply is not for the request sent (header differs).
    #[error("the soil's reply does not match the {what} sent")]
    Mismatch {
        /// `window` or the command's name.
        what: &'static str,
    },
    /// iceoryx2 failed to loan, send, receive or wait.
    #[error("iceoryx2 failed to {op} the {what}: {detail}")]
    Ipc {
        /// `loan`, `send`, `notify`, `receive`, `wait` or `list nodes`.
        op: &'static str,
        /// `window` or the command's name.
        what: &'static str,
        /// iceoryx2's error.
        detail: String,
    },
    /// A signal interrupted the wait.
    #[error("the wait for the {what} reply was interrupted by a signal")]
    Interrupted {
        /// `window` or the command's name.
        what: &'static str,
    },
}

/// A client's connection to the soil of a run.
#[derive(Debug)]
pub(crate) struct Connection {
    run: RunConfig,
    options: VehicleOptions,
    /// Only vehicles send windows; the controller has none.
    window_client: Option<Client<Svc, WindowRequest, (), WindowReply, ()>>,
    control_client: Client<Svc, Control, (), ControlReply, ()>,
    soil_notifier: Notifier<Svc>,
    listener: Listener<Svc>,
    server_node: UniqueNodeId,
    // Last: dropped after every port.
    _node: Node<Svc>,
}

impl Connection {
    /// Connects node `node_name`, woken through the wake service of
    /// `vehicle_id`, to the run's soil, waiting up to
    /// [`VehicleOptions::connect_timeout`] for the soil server to appear;
    /// with `windows`, also as a client of the window service.
    pub(crate) fn connect(
        run: &RunConfig,
        node_name: &str,
        vehicle_id: u32,
        windows: bool,
        options: VehicleOptions,
    ) -> Result<Self, ConnectError> {
        let node = create_node(run, node_name)?;

        // Own wake service first, so the soil finds our listener.
        let wake_name = run.vehicle_wake_service_name(vehicle_id);
        let listener = open_wake_service(&node, &wake_name)?
            .listener_builder()
            .create()
            .map_err(|e| ConnectError::Port(ServiceFailure::new(&wake_name, e)))?;

        let (window_service, control_service, server_node) =
            open_services(&node, run, windows, &options)?;
        let window_name = run.window_service_name();
        let control_name = run.control_service_name();
        let window_client = match window_service {
            Some(w) => Some(
                w.client_builder()
                    .create()
                    .map_err(|e| ConnectError::Port(ServiceFailure::new(&window_name, e)))?,
            ),
            None => None,
        };
        let control_client = control_service
            .client_builder()
            .create()
            .map_err(|e| ConnectError::Port(ServiceFailure::new(&control_name, e)))?;
        let soil_wake = run.soil_wake_service_name();
        let soil_notifier = open_wake_service(&node, &soil_wake)?
            .notifier_builder()
            .create()
            .map_err(|e| ConnectError::Port(ServiceFailure::new(&soil_wake, e)))?;

        Ok(Self {
            run: run.clone(),
            options,
            window_client,
            control_client,
            soil_notifier,
            listener,
            server_node,
            _node: node,
        })
    }

    /// The run.
    pub(crate) fn run(&self) -> &RunConfig {
        &self.run
    }

    /// The soil server's node id value.
    pub(crate) fn soil_node_id(&self) -> u128 {
        self.server_node.value()
    }

    /// Sends a command and returns the reply whatever its status.
    pub(crate) fn control_raw(&mut self, request: &Control) -> Result<ControlReply, ExchangeError> {
        let what = control_kind::name(request.kind);
        let pending = self
            .control_client
            .loan_uninit()
            .map_err(|e| ipc("loan", what, e))?
            .write_payload(*request)
            .send()
            .map_err(|e| ipc("send", what, e))?;
        let reply = self.await_reply(&pending, what)?;
        drop(pending);
        if reply.kind != request.kind || reply.vehicle_id != request.vehicle_id {
            return Err(ExchangeError::Mismatch { what });
        }
        Ok(reply)
    }

    /// Sends a command and waits for its reply; an error status is
    /// [`ExchangeError::Rejected`].
    pub(crate) fn control(&mut self, request: &Control) -> Result<ControlReply, ExchangeError> {
        let reply = self.control_raw(request)?;
        if reply.status != status::OK {
            return Err(ExchangeError::Rejected {
                what: control_kind::name(request.kind),
                status: reply.status,
                message: reply.message_str(),
            });
        }
        Ok(reply)
    }

    /// Sends one window and blocks until its reply, the soil's death, or
    /// the reply timeout. A reply with an error status is
    /// [`ExchangeError::Rejected`].
    pub(crate) fn exchange(
        &mut self,
        request: &WindowRequest,
    ) -> Result<WindowReply, ExchangeError> {
        const WHAT: &str = "window";
        let client = self
            .window_client
            .as_ref()
            .expect("a vehicle connection has a window client");
        let pending = client
            .loan_uninit()
            .map_err(|e| ipc("loan", WHAT, e))?
            .write_payload(*request)
            .send()
            .map_err(|e| ipc("send", WHAT, e))?;
        let reply = self.await_reply(&pending, WHAT)?;
        drop(pending);
        if reply.status != status::OK {
            return Err(ExchangeError::Rejected {
                what: WHAT,
                status: reply.status,
                message: status::name(reply.status).to_owned(),
            });
        }
        if reply.header != request.header {
            return Err(ExchangeError::Mismatch { what: WHAT });
        }
        Ok(reply)
    }

    /// Whether the soil's node is alive (listed and not dead).
    pub(crate) fn soil_alive(&self) -> Result<bool, ExchangeError> {
        match Node::<Svc>::state_of(self.run.iceoryx2_config(), self.server_node) {
            Ok(Some(NodeState::Dead(_))) | Ok(None) => Ok(false),
            Ok(Some(_)) => Ok(true),
            Err(e) => Err(ipc("list nodes", "liveness check", e)),
        }
    }

    fn await_reply<Req, Resp>(
        &self,
        pending: &PendingResponse<Svc, Req, (), Resp, ()>,
        what: &'static str,
    ) -> Result<Resp, ExchangeError>
    where
        Req: Debug + ZeroCopySend,
        Resp: Debug + ZeroCopySend + Copy,
    {
        self.soil_notifier
            .notify()
            .map_err(|e| ipc("notify", what, e))?;
        let start = Instant::now();
        let deadline = start + self.options.reply_timeout;
        let mut next_check = start + self.options.liveness_interval;
        loop {
            if let Some(response) = pending.receive().map_err(|e| ipc("receive", what, e))? {
                return Ok(*response.payload());
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(ExchangeError::Timeout {
                    what,
                    waited: now - start,
                });
            }
            if now >= next_check {
                if !self.soil_alive()? {
                    return Err(ExchangeError::ServerDead {
                        token: self.run.token().to_owned(),
                        what,
                    });
                }
                next_check = Instant::now() + self.options.liveness_interval;
            }
            let slice = deadline.min(next_check).saturating_duration_since(now);
            match self.listener.timed_wait(|_| {}, slice) {
                Ok(_) => {}
                Err(ListenerWaitError::InterruptSignal) => {
                    return Err(ExchangeError::Interrupted { what });
                }
                Err(e) => {
                    return Err(ExchangeError::Ipc {
                        op: "wait",
                        what,
                        detail: format!("{e:?}"),
                    });
                }
            }
        }
    }
}

type WindowService = iceoryx2::service::port_factory::request_response::PortFactory<
    Svc,
    WindowRequest,
    (),
    WindowReply,
    (),
>;
type ControlService = iceoryx2::service::port_factory::request_response::PortFactory<
    Svc,
    Control,
    (),
    ControlReply,
    (),
>;

/// Opens the soil's services (the window service only with `windows`),
/// retrying until each lists a server or the connect timeout passes;
/// returns them with the soil's node id.
fn open_services(
    node: &Node<Svc>,
    run: &RunConfig,
    windows: bool,
    options: &VehicleOptions,
) -> Result<(Option<WindowService>, ControlService, UniqueNodeId), ConnectError> {
    let window_name = run.window_service_name();
    let control_name = run.control_service_name();
    let window_sn = service_name(&window_name)?;
    let control_sn = service_name(&control_name)?;
    let start = Instant::now();
    loop {
        let attempt = (|| -> Result<_, (bool, String)> {
            let w = if windows {
                let w = node
                    .service_builder(&window_sn)
                    .request_response::<WindowRequest, WindowReply>()
                    .open()
                    .map_err(|e| classify_open(&window_name, format!("{e:?}")))?;
                let mut served = false;
                w.dynamic_config().list_servers(|_| {
                    served = true;
                    CallbackProgression::Stop
                });
                if !served {
                    return Err((false, "services exist but have no server yet".to_owned()));
                }
                Some(w)
            } else {
                None
            };
            let c = node
                .service_builder(&control_sn)
                .request_response::<Control, ControlReply>()
                .open()
                .map_err(|e| classify_open(&control_name, format!("{e:?}")))?;
            let mut server = None;
            c.dynamic_config().list_servers(|d| {
                server = Some(d.node_id);
                CallbackProgression::Stop
            });
            match server {
                Some(s) => Ok((w, c, s)),
                None => Err((false, "services exist but have no server yet".to_owned())),
            }
        })();
        match attempt {
            Ok(v) => return Ok(v),
            Err((true, detail)) => {
                return Err(ConnectError::Service(ServiceFailure {
                    service: if windows {
                        format!("{window_name} / {control_name}")
                    } else {
                        control_name.clone()
                    },
                    detail,
                }));
            }
            Err((false, last)) => {
                let waited = start.elapsed();
                if waited >= options.connect_timeout {
                    return Err(ConnectError::NoServer {
                        token: run.token().to_owned(),
                        waited,
                        last,
                    });
                }
                // A plain sleep between attempts, not a busy loop.
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
}

fn ipc(op: &'static str, what: &'static str, e: impl Debug) -> ExchangeError {
    ExchangeError::Ipc {
        op,
        what,
        detail: format!("{e:?}"),
    }
}

/// `(fatal, text)`: a missing service is worth retrying, anything else
/// (incompatible types, permissions, ...) is not.
fn classify_open(service: &str, detail: String) -> (bool, String) {
    let retry = detail.contains("DoesNotExist")
        || detail.contains("HangsInCreation")
        || detail.contains("IsBeingCreated")
        || detail.contains("InternalFailure");
    (!retry, format!("{service}: {detail}"))
}
