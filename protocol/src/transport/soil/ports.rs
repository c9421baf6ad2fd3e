//! The soil's iceoryx2 ports: the window and control servers, the wake
//! listener, a wake notifier per client, and the calls waiting for their
//! replies. Plumbing only: what a request means is [`super::session`]'s.

use std::collections::HashMap;
use std::rc::Rc;
use std::time::Duration;

use iceoryx2::active_request::ActiveRequest;
use iceoryx2::identifiers::{UniqueClientId, UniqueNodeId};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response::PortFactory as RrFactory;

use super::super::{
    MAX_VEHICLES, RunConfig, ServiceFailure, SetupError, Svc, create_node, open_wake_service,
    service_name,
};
use super::session::Peer;
use crate::wire::{
    CONTROLLER_ID, Control, ControlReply, MAX_WHEELS, PROTOCOL_VERSION, WindowHeader, WindowReply,
    WindowRequest, status,
};

type WindowActive = ActiveRequest<Svc, WindowRequest, (), WindowReply, ()>;
type ControlActive = ActiveRequest<Svc, Control, (), ControlReply, ()>;

/// Errors of [`SoilEndpoint::new`](super::SoilEndpoint::new).
#[derive(Debug, thiserror::Error)]
pub enum SoilCreateError {
    /// The node, a name or the wake service could not be set up.
    #[error("setting up the soil failed: {0}")]
    Setup(#[from] SetupError),
    /// A service could not be created; `AlreadyExists` means another soil
    /// server already serves this run.
    #[error("creating service {} failed: {}", .0.service, .0.detail)]
    Service(ServiceFailure),
    /// A port (server, listener) could not be created.
    #[error("creating a port of {} failed: {}", .0.service, .0.detail)]
    Port(ServiceFailure),
}

/// Errors of receiving requests and waiting for them.
#[derive(Debug, thiserror::Error)]
pub enum ReceiveError {
    /// The blocking wait failed.
    #[error("waiting for requests failed: {0}")]
    Wait(String),
    /// A signal interrupted the wait.
    #[error("the wait for requests was interrupted by a signal")]
    Interrupted,
    /// Receiving a request failed.
    #[error("receiving a {what} request failed: {detail}")]
    Receive {
        /// `window` or `control`.
        what: &'static str,
        /// iceoryx2's error.
        detail: String,
    },
}

/// Errors of sending one reply.
#[derive(Debug, thiserror::Error)]
pub enum ReplyError {
    /// No shared memory for the reply.
    #[error("loaning the reply to vehicle {vehicle_id} failed: {detail}")]
    Loan {
        /// The vehicle.
        vehicle_id: u32,
        /// iceoryx2's error.
        detail: String,
    },
    /// Sending the reply failed (the vehicle may be gone).
    #[error("sending the reply to vehicle {vehicle_id} failed: {detail}")]
    Send {
        /// The vehicle.
        vehicle_id: u32,
        /// iceoryx2's error.
        detail: String,
    },
}

/// A window request waiting for its reply. If dropped unanswered, the
/// vehicle gets [`status::DROPPED`].
#[derive(Debug)]
pub struct WindowCall {
    active: Option<WindowActive>,
    notifier: Option<Rc<Notifier<Svc>>>,
    header: WindowHeader,
    n_wheels: u32,
}

impl WindowCall {
    fn new(active: WindowActive, notifier: Option<Rc<Notifier<Svc>>>) -> Self {
        let (header, n_wheels) = (active.payload().header, active.payload().n_wheels);
        Self {
            active: Some(active),
            notifier,
            header,
            n_wheels,
        }
    }

    /// The request, read in place from shared memory (no copy).
    pub fn request(&self) -> &WindowRequest {
        self.active
            .as_ref()
            .expect("an unanswered call holds its request")
            .payload()
    }

    /// The sending vehicle.
    pub fn vehicle_id(&self) -> u32 {
        self.header.vehicle_id
    }

    /// A reply with `code`, the request's header and no surface motion.
    pub(super) fn status_reply(&self, code: u32) -> WindowReply {
        WindowReply {
            header: self.header,
            status: code,
            n_wheels: self.n_wheels.min(MAX_WHEELS as u32),
            ..WindowReply::default()
        }
    }

    /// Sends `reply` with the request's header to the sender only, then
    /// wakes it.
    pub(super) fn send(&mut self, reply: &WindowReply) -> Result<(), ReplyError> {
        let vehicle_id = self.vehicle_id();
        let Some(active) = self.active.take() else {
            return Ok(());
        };
        let mut reply = *reply;
        reply.header = self.header;
        answer(active, reply, vehicle_id, &self.notifier)
    }
}

impl Drop for WindowCall {
    fn drop(&mut self) {
        if self.active.is_some() {
            let reply = self.status_reply(status::DROPPED);
            let _ = self.send(&reply);
        }
    }
}

/// A command waiting for its reply. If dropped unanswered, the sender gets
/// [`status::DROPPED`].
#[derive(Debug)]
pub struct ControlCall {
    active: Option<ControlActive>,
    notifier: Option<Rc<Notifier<Svc>>>,
    request: Control,
    run_id: u64,
    /// The sending process, if its client is listed by the service.
    pub(super) node: Option<UniqueNodeId>,
    pub(super) pid: Option<i32>,
}

impl ControlCall {
    /// The command (a copy of the shared memory payload).
    pub fn request(&self) -> &Control {
        &self.request
    }

    /// The command's kind, one of [`control_kind`](crate::wire::control_kind).
    pub fn kind(&self) -> u32 {
        self.request.kind
    }

    /// The sender's vehicle id ([`CONTROLLER_ID`] for the controller).
    pub fn vehicle_id(&self) -> u32 {
        self.request.vehicle_id
    }

    /// Process id of the sender, when iceoryx2 knows it (attach only).
    pub fn pid(&self) -> Option<i32> {
        self.pid
    }

    /// The sending process as the session knows it.
    pub(super) fn peer(&self) -> Option<Peer> {
        self.node.map(|n| Peer(n.value()))
    }

    /// Sends `reply` to the sender only, with the soil's version and run
    /// and the request's kind and vehicle id, then wakes it.
    pub(super) fn send(&mut self, reply: &ControlReply) -> Result<(), ReplyError> {
        let vehicle_id = self.vehicle_id();
        let Some(active) = self.active.take() else {
            return Ok(());
        };
        let mut reply = *reply;
        reply.protocol_version = PROTOCOL_VERSION;
        reply.run_id = self.run_id;
        reply.kind = self.request.kind;
        reply.vehicle_id = self.request.vehicle_id;
        answer(active, reply, vehicle_id, &self.notifier)
    }
}

impl Drop for ControlCall {
    fn drop(&mut self) {
        if self.active.is_some() {
            let reply = ControlReply::for_request(
                &self.request,
                self.run_id,
                status::DROPPED,
                "the soil dropped the command without answering",
            );
            let _ = self.send(&reply);
        }
    }
}

/// Sends `reply` on the channel of request `active` (from `vehicle_id`),
/// closes it, then wakes the client.
fn answer<Req, Resp>(
    active: ActiveRequest<Svc, Req, (), Resp, ()>,
    reply: Resp,
    vehicle_id: u32,
    notifier: &Option<Rc<Notifier<Svc>>>,
) -> Result<(), ReplyError>
where
    Req: std::fmt::Debug + IceoryxSend + ?Sized,
    Resp: std::fmt::Debug + ZeroCopySend,
{
    let result = active
        .loan_uninit()
        .map_err(|e| ReplyError::Loan {
            vehicle_id,
            detail: format!("{e:?}"),
        })
        .and_then(|r| {
            r.write_payload(reply).send().map_err(|e| ReplyError::Send {
                vehicle_id,
                detail: format!("{e:?}"),
            })
        });
    drop(active);
    wake(notifier);
    result
}

/// Wakes the client behind `notifier`, if there is one.
fn wake(notifier: &Option<Rc<Notifier<Svc>>>) {
    if let Some(n) = notifier {
        // A vehicle that is gone has no listener; nothing to do then.
        let _ = n.notify();
    }
}

/// Creates the run's request-response service `name` for requests `Req`
/// and replies `Resp`, with the soil as its only server and room for every
/// client.
fn create_service<Req, Resp>(
    node: &Node<Svc>,
    name: &str,
) -> Result<RrFactory<Svc, Req, (), Resp, ()>, SoilCreateError>
where
    Req: std::fmt::Debug + IceoryxSend,
    Resp: std::fmt::Debug + IceoryxSend,
{
    node.service_builder(&service_name(name)?)
        .request_response::<Req, Resp>()
        .max_servers(1)
        .max_clients(MAX_VEHICLES)
        .max_nodes(MAX_VEHICLES + 2)
        .max_active_requests_per_client(2)
        .max_response_buffer_size(2)
        .create()
        .map_err(|e| SoilCreateError::Service(ServiceFailure::new(name, e)))
}

/// Which request-response service a client belongs to.
#[derive(Debug, Clone, Copy)]
enum Which {
    Window,
    Control,
}

/// The soil's iceoryx2 node and ports.
#[derive(Debug)]
pub(super) struct SoilPorts {
    run: RunConfig,
    window_service: RrFactory<Svc, WindowRequest, (), WindowReply, ()>,
    control_service: RrFactory<Svc, Control, (), ControlReply, ()>,
    window_server: Server<Svc, WindowRequest, (), WindowReply, ()>,
    control_server: Server<Svc, Control, (), ControlReply, ()>,
    wake_listener: Listener<Svc>,
    notifiers: HashMap<u32, Rc<Notifier<Svc>>>,
    /// The node of each client seen (its id's value), looked up once.
    client_nodes: HashMap<u128, UniqueNodeId>,
    // Last: dropped after every port.
    node: Node<Svc>,
}

impl SoilPorts {
    /// Creates the run's services and becomes their only server.
    pub(super) fn new(run: &RunConfig) -> Result<Self, SoilCreateError> {
        let node = create_node(run, &run.soil_node_name())?;
        let window_name = run.window_service_name();
        let window_service = create_service::<WindowRequest, WindowReply>(&node, &window_name)?;
        let control_name = run.control_service_name();
        let control_service = create_service::<Control, ControlReply>(&node, &control_name)?;
        let window_server = window_service
            .server_builder()
            .create()
            .map_err(|e| SoilCreateError::Port(ServiceFailure::new(&window_name, e)))?;
        let control_server = control_service
            .server_builder()
            .create()
            .map_err(|e| SoilCreateError::Port(ServiceFailure::new(&control_name, e)))?;
        let wake_name = run.soil_wake_service_name();
        let wake_listener = open_wake_service(&node, &wake_name)?
            .listener_builder()
            .create()
            .map_err(|e| SoilCreateError::Port(ServiceFailure::new(&wake_name, e)))?;
        Ok(Self {
            run: run.clone(),
            window_service,
            control_service,
            window_server,
            control_server,
            wake_listener,
            notifiers: HashMap::new(),
            client_nodes: HashMap::new(),
            node,
        })
    }

    /// The next control request.
    pub(super) fn receive_control(&mut self) -> Result<Option<ControlCall>, ReceiveError> {
        let Some(active) = self
            .control_server
            .receive()
            .map_err(|e| ReceiveError::Receive {
                what: "control",
                detail: format!("{e:?}"),
            })?
        else {
            return Ok(None);
        };
        let request = *active.payload();
        let node = self.client_node(active.origin(), Which::Control);
        let notifier = self.notifier_for(request.vehicle_id);
        Ok(Some(ControlCall {
            active: Some(active),
            notifier,
            request,
            run_id: self.run.run_id(),
            node,
            pid: None,
        }))
    }

    /// The next window request, with the process that sent it.
    pub(super) fn receive_window(
        &mut self,
    ) -> Result<Option<(WindowCall, Option<Peer>)>, ReceiveError> {
        let Some(active) = self
            .window_server
            .receive()
            .map_err(|e| ReceiveError::Receive {
                what: "window",
                detail: format!("{e:?}"),
            })?
        else {
            return Ok(None);
        };
        let vehicle_id = active.payload().header.vehicle_id;
        let peer = self
            .client_node(active.origin(), Which::Window)
            .map(|n| Peer(n.value()));
        // Even a sender that never attached waits on its own wake service.
        let notifier = self.notifier_for(vehicle_id);
        Ok(Some((WindowCall::new(active, notifier), peer)))
    }

    /// Sleeps until a client notifies the soil or `timeout` passes.
    pub(super) fn wait(&self, timeout: Duration) -> Result<(), ReceiveError> {
        match self.wake_listener.timed_wait(|_| {}, timeout) {
            Ok(_) => Ok(()),
            Err(ListenerWaitError::InterruptSignal) => Err(ReceiveError::Interrupted),
            Err(e) => Err(ReceiveError::Wait(format!("{e:?}"))),
        }
    }

    /// Process id of a live node, if iceoryx2 knows it.
    pub(super) fn pid_of(&self, node_id: UniqueNodeId) -> Option<i32> {
        match Node::<Svc>::state_of(self.run.iceoryx2_config(), node_id) {
            Ok(Some(NodeState::Alive(v))) => v.details().as_ref().map(|d| d.process_id().value()),
            _ => None,
        }
    }

    /// Forgets the wake notifier of `vehicle_id` (it left or never came).
    pub(super) fn forget(&mut self, vehicle_id: u32) {
        if vehicle_id != CONTROLLER_ID {
            self.notifiers.remove(&vehicle_id);
        }
    }

    /// Forgets the clients of nodes that are not `alive`.
    pub(super) fn forget_clients(&mut self, alive: impl Fn(u128) -> bool) {
        self.client_nodes.retain(|_, node| alive(node.value()));
    }

    fn notifier_for(&mut self, vehicle_id: u32) -> Option<Rc<Notifier<Svc>>> {
        if let Some(n) = self.notifiers.get(&vehicle_id) {
            return Some(n.clone());
        }
        let name = self.run.vehicle_wake_service_name(vehicle_id);
        let notifier = open_wake_service(&self.node, &name)
            .ok()?
            .notifier_builder()
            .create()
            .ok()?;
        let notifier = Rc::new(notifier);
        self.notifiers.insert(vehicle_id, notifier.clone());
        Some(notifier)
    }

    fn client_node(&mut self, client: UniqueClientId, which: Which) -> Option<UniqueNodeId> {
        if let Some(node) = self.client_nodes.get(&client.value()) {
            return Some(*node);
        }
        let mut found = None;
        let mut visit = |d: &iceoryx2::service::dynamic_config::request_response::ClientDetails| {
            if d.client_id == client {
                found = Some(d.node_id);
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        };
        match which {
            Which::Window => self
                .window_service
                .dynamic_config()
                .list_clients(&mut visit),
            Which::Control => self
                .control_service
                .dynamic_config()
                .list_clients(&mut visit),
        };
        if let Some(node) = found {
            self.client_nodes.insert(client.value(), node);
        }
        found
    }
}
