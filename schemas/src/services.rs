//! Every service's name and settings, and the one place that opens them, used by the
//! daemon ([`open_or_create`], which applies the settings) and clients ([`open`], which
//! checks the settings the protocol relies on).
//!
//! A daemon with prefix `P` serves `P/plan`, `P/rank`, `P/classify`, `P/outcome`,
//! `P/demonstration`, `P/demonstrations`, `P/stats` and `P/model`, plus two event services for the request-with-events
//! pattern: clients notify `P/wake-server` after sending; the daemon notifies the
//! listener named in the request's user header (a `u128` listener id, 0 = none) on
//! `P/wake-client` after answering.

use crate::contract::Endpoint;
use iceoryx2::node::Node;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, request_response};

pub use crate::settings::{DEFAULT_PREFIX, Ipc, ServiceSettings, Wake};

/// A request/response service of this contract: requests carry a `u128` user header
/// (the client's listener id, or 0).
pub type Service<Req, Resp> = request_response::PortFactory<Ipc, Req, u128, Resp, ()>;

/// Why a service could not be opened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ServiceOpenError {
    /// The prefix does not make a valid service name.
    #[error("the service prefix is not a valid iceoryx2 service name (letters, digits and -_./)")]
    InvalidName,
    /// No such service: no daemon serves this prefix.
    #[error("no daemon serves this prefix")]
    DoesNotExist,
    /// A service of that name exists with other payload types or settings (another
    /// version of inhand, or another program using the prefix).
    #[error("the service exists with other payload types or settings (another inhand version?)")]
    Incompatible,
    /// The service belongs to another user.
    #[error("the service belongs to another user (permission denied)")]
    PermissionDenied,
    /// Every node slot of the service is taken (as many processes have it open as
    /// the daemon allows).
    #[error("every node slot of the service is taken (serving.max_clients processes have it open)")]
    Full,
    /// The service exists but cannot be opened now (being created or removed).
    #[error("the service exists but cannot be opened now (being created or removed)")]
    Unavailable,
}

/// The full service name `prefix/suffix`.
pub fn service_name(prefix: &str, suffix: &str) -> Result<ServiceName, ServiceOpenError> {
    let name = format!("{prefix}/{suffix}");
    ServiceName::new(&name).map_err(|_| ServiceOpenError::InvalidName)
}

/// Checks a prefix: non-empty, at most 200 bytes, letters, digits and `-_./`.
pub fn validate_prefix(prefix: &str) -> Result<(), ServiceOpenError> {
    let ok = !prefix.is_empty()
        && prefix.len() <= 200
        && prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '/'));
    if ok {
        Ok(())
    } else {
        Err(ServiceOpenError::InvalidName)
    }
}

/// Why an iceoryx2 node could not be created.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NodeCreateError {
    /// iceoryx2's directory (its `root-path`, `/tmp/iceoryx2` by default) or a file in it
    /// belongs to another user: clients and the daemon must run as the same user.
    #[error(
        "permission denied: iceoryx2's directory {root} belongs to user {owner}, who runs the daemon; run clients as that user (see the README, \"Users and permissions\")"
    )]
    PermissionDenied {
        /// iceoryx2's root directory.
        root: String,
        /// Its owner: the user name, or `uid N`.
        owner: String,
    },
    /// Any other failure of iceoryx2's node creation.
    #[error("cannot create an iceoryx2 node ({0})")]
    Other(&'static str),
}

/// The iceoryx2 configuration inhand's programs use: the global one (iceoryx2 looks
/// for `config/iceoryx2.toml`, then the user's and the system's), loaded without its
/// console noise, with dead-node cleanup taken off node creation, destruction and
/// service opening.
///
/// Quiet: iceoryx2 warns "No config file was loaded" when there is none, the normal
/// case for inhand. The log level is raised to errors for the lookup only and restored
/// after, so a program's own iceoryx2 log settings are kept; with `IOX2_LOG_LEVEL` set
/// in the environment the lookup logs as that says.
///
/// No cleanup on the way: iceoryx2 cleans every dead node of the system when a node is
/// created, and a service's dead nodes when it is opened. That makes a controller's
/// connect cost a scan of every dead process, and it can hang (a process killed while
/// creating a shared-memory object leaves one iceoryx2's cleanup waits on forever).
/// The daemon's maintenance threads do this work for everyone, off every request path.
pub fn iceoryx2_config() -> &'static Config {
    static CONFIG: std::sync::OnceLock<Config> = std::sync::OnceLock::new();
    CONFIG.get_or_init(|| {
        let global = if std::env::var_os("IOX2_LOG_LEVEL").is_some() {
            set_log_level_from_env_or(LogLevel::Info);
            Config::global_config()
        } else {
            let before = iceoryx2_log::get_log_level();
            set_log_level(LogLevel::Error);
            let global = Config::global_config();
            set_log_level(match before {
                0 => LogLevel::Trace,
                1 => LogLevel::Debug,
                2 => LogLevel::Info,
                3 => LogLevel::Warn,
                4 => LogLevel::Error,
                _ => LogLevel::Fatal,
            });
            global
        };
        let mut config = global.clone();
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config.global.service.cleanup_dead_nodes_on_open = false;
        config
    })
}

/// Creates the iceoryx2 node of an inhand program, named `name` (shown by
/// `iox2 node list`): quiet ([`iceoryx2_config`]), with iceoryx2's signal handling
/// off (each program handles its own signals), and a permission failure explained.
pub fn create_node(name: &str) -> Result<Node<Ipc>, NodeCreateError> {
    let config = iceoryx2_config();
    let mut builder = NodeBuilder::new()
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled);
    if let Ok(name) = NodeName::new(name) {
        builder = builder.name(&name);
    }
    builder.create::<Ipc>().map_err(|e| match e {
        iceoryx2::node::NodeCreationFailure::InsufficientPermissions => permission_denied(config),
        iceoryx2::node::NodeCreationFailure::InternalError => {
            // iceoryx2 reports some permission failures as internal errors: look.
            match permission_denied(config) {
                denied @ NodeCreateError::PermissionDenied { .. } => denied,
                NodeCreateError::Other(_) => NodeCreateError::Other("internal error"),
            }
        }
        iceoryx2::node::NodeCreationFailure::SystemCorrupted => {
            NodeCreateError::Other("iceoryx2's files were removed while in use")
        }
        _ => NodeCreateError::Other("no unique node id"),
    })
}

/// The owner of iceoryx2's root directory (the user the daemon runs as, when it
/// created it): a user name, or `uid N`.
pub fn iceoryx2_owner() -> String {
    use std::os::unix::fs::MetadataExt;
    let root = iceoryx2_config().global.root_path().to_string();
    std::fs::metadata(&root)
        .map(|m| user_name(m.uid()))
        .unwrap_or_else(|_| "unknown".into())
}

/// The name of user `uid`, or `uid N` when it has none.
fn user_name(uid: u32) -> String {
    let mut buf = vec![0 as libc::c_char; 4096];
    // SAFETY: zeroed `passwd` is a valid out-parameter; getpwuid_r writes at most
    // `buf.len()` bytes into `buf` and points `result` at `pwd` or null.
    unsafe {
        let mut pwd: libc::passwd = std::mem::zeroed();
        let mut result = std::ptr::null_mut();
        if libc::getpwuid_r(uid, &mut pwd, buf.as_mut_ptr(), buf.len(), &mut result) == 0
            && !result.is_null()
            && !pwd.pw_name.is_null()
        {
            return std::ffi::CStr::from_ptr(pwd.pw_name)
                .to_string_lossy()
                .into_owned();
        }
    }
    format!("uid {uid}")
}

/// The permission failure of iceoryx2's root or node directory, if it is one.
fn permission_denied(config: &Config) -> NodeCreateError {
    use std::os::unix::fs::MetadataExt;
    let root = config.global.root_path().to_string();
    let nodes = config.global.node_dir().to_string();
    for dir in [&root, &nodes] {
        let Ok(meta) = std::fs::metadata(dir) else {
            continue;
        };
        let Ok(path) = std::ffi::CString::new(dir.as_str()) else {
            continue;
        };
        // SAFETY: `path` is a valid C string for the duration of the call.
        let denied = unsafe { libc::access(path.as_ptr(), libc::W_OK | libc::X_OK) } != 0;
        if denied {
            return NodeCreateError::PermissionDenied {
                root: root.clone(),
                owner: user_name(meta.uid()),
            };
        }
    }
    NodeCreateError::Other("insufficient permissions")
}

/// Ports the daemon's own threads open on one service at most, beside its clients':
/// the request thread, the learner, the worker, the maintenance thread, the table
/// and update publishers, with room to spare.
const DAEMON_PORTS: usize = 8;

fn nodes(settings: ServiceSettings) -> usize {
    // Every client is a node; so is each of the daemon's threads that opens services.
    settings.max_clients + DAEMON_PORTS
}

/// Daemon side: opens or creates an endpoint with the daemon's settings. Fire-and-forget
/// requests are off, so every request's response is awaited and none overwrites another.
pub fn open_or_create<E: Endpoint>(
    node: &Node<Ipc>,
    prefix: &str,
    settings: ServiceSettings,
) -> Result<Service<E::Request, E::Response>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, E::SUFFIX)?)
        .request_response::<E::Request, E::Response>()
        .request_user_header::<u128>()
        .enable_fire_and_forget_requests(false)
        .max_clients(E::max_clients(settings))
        .max_servers(1)
        .max_nodes(nodes(settings))
        .max_active_requests_per_client(E::active_requests(settings))
        .max_loaned_requests(E::active_requests(settings))
        .max_response_buffer_size(1)
        .open_or_create()
        .map_err(|e| {
            use iceoryx2::service::builder::request_response::RequestResponseOpenOrCreateError as E;
            match e {
                E::RequestResponseOpenError(o) => open_error(o),
                E::RequestResponseCreateError(_) => ServiceOpenError::Unavailable,
                _ => ServiceOpenError::Unavailable,
            }
        })
}

fn open_error(e: iceoryx2::service::builder::request_response::RequestResponseOpenError) -> ServiceOpenError {
    use iceoryx2::service::builder::request_response::RequestResponseOpenError as O;
    match e {
        O::DoesNotExist => ServiceOpenError::DoesNotExist,
        O::IncompatibleRequestOrResponseType
        | O::IncompatibleAttributes
        | O::IncompatibleMessagingPattern
        | O::IncompatibleOverflowBehaviorForRequests
        | O::IncompatibleOverflowBehaviorForResponses
        | O::IncompatibleBehaviorForFireAndForgetRequests
        | O::DoesNotSupportRequestedAmountOfActiveRequestsPerClient
        | O::DoesNotSupportRequestedResponseBufferSize => ServiceOpenError::Incompatible,
        O::InsufficientPermissions => ServiceOpenError::PermissionDenied,
        O::ExceedsMaxNumberOfNodes => ServiceOpenError::Full,
        _ => ServiceOpenError::Unavailable,
    }
}

/// Client side: opens an existing endpoint, checking what the protocol relies on
/// (payload types by name, size and alignment; fire-and-forget off; one response per
/// request; at least `active` requests in flight).
pub fn open<E: Endpoint>(
    node: &Node<Ipc>,
    prefix: &str,
    active: usize,
) -> Result<Service<E::Request, E::Response>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, E::SUFFIX)?)
        .request_response::<E::Request, E::Response>()
        .request_user_header::<u128>()
        .enable_fire_and_forget_requests(false)
        .max_active_requests_per_client(active)
        .open()
        .map_err(open_error)
}

/// The node name of the daemon serving a prefix: `inhandd-<pid>`, so a second daemon
/// (or an operator running `iox2 node list`) can tell which process serves it.
pub fn daemon_node_name(pid: u32) -> String {
    format!("inhandd-{pid}")
}

/// Who serves a prefix, as far as iceoryx2 can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Served {
    /// No server is attached to any of the prefix's services.
    No,
    /// A live daemon serves it: its process id (from its node name).
    By(u32),
    /// A server is attached but no live inhand daemon node: a daemon that died and is
    /// not cleaned up yet, or another program.
    Unnamed,
}

/// Whether a daemon serves `prefix` now ([`Served`]), judged over every endpoint the
/// daemon serves: a daemon killed mid-way leaves server ports that iceoryx2's cleanup
/// (which any process may be running) removes one service at a time, so the stats
/// service can be free while the plan service still counts the dead server.
pub fn served_by(node: &Node<Ipc>, prefix: &str) -> Served {
    macro_rules! each_endpoint {
        (request { $($r:ident $R:ident $rt:ty),* $(,)? }
         events { $($e:ident $E:ident $et:ty),* $(,)? }
         worker { $($w:ident $W:ident $wt:ty),* $(,)? }
         maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
         bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
            [
                $(served_at::<$rt>(node, prefix),)*
                $(served_at::<$et>(node, prefix),)*
                $(served_at::<$wt>(node, prefix),)*
                $(served_at::<$mt>(node, prefix),)*
            ]
        };
    }
    let all = crate::for_each_endpoint!(each_endpoint);
    if let Some(by) = all.iter().find(|s| matches!(s, Served::By(_))) {
        return *by;
    }
    if all.contains(&Served::Unnamed) {
        return Served::Unnamed;
    }
    Served::No
}

/// [`served_by`] for one endpoint's service.
fn served_at<E: Endpoint>(node: &Node<Ipc>, prefix: &str) -> Served {
    let Ok(service) = open::<E>(node, prefix, 1) else {
        return Served::No;
    };
    if service.dynamic_config().number_of_servers() == 0 {
        return Served::No;
    }
    let mut served = Served::Unnamed;
    let _ = service.nodes(|state| {
        if let iceoryx2::node::NodeState::Alive(view) = &state
            && let Some(details) = iceoryx2::node::NodeView::details(view)
            && let Some(pid) = details.name().as_str().strip_prefix("inhandd-").and_then(|p| p.parse::<u32>().ok())
            // Opening the service to look attached this process's own node.
            && pid != std::process::id()
        {
            served = Served::By(pid);
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    served
}

/// Daemon side: opens or creates one of the event services with the daemon's limits.
pub fn wake_service(
    node: &Node<Ipc>,
    prefix: &str,
    wake: Wake,
    settings: ServiceSettings,
) -> Result<event::PortFactory<Ipc>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, wake.suffix())?)
        .event()
        .max_nodes(nodes(settings))
        .max_listeners(settings.max_clients + DAEMON_PORTS)
        .max_notifiers(settings.max_clients + DAEMON_PORTS)
        .open_or_create()
        .map_err(|_| ServiceOpenError::Unavailable)
}

/// Client side: opens one of the daemon's event services.
pub fn open_wake(
    node: &Node<Ipc>,
    prefix: &str,
    wake: Wake,
) -> Result<event::PortFactory<Ipc>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, wake.suffix())?)
        .event()
        .open()
        .map_err(|e| match e {
            iceoryx2::service::builder::event::EventOpenError::DoesNotExist => ServiceOpenError::DoesNotExist,
            iceoryx2::service::builder::event::EventOpenError::InsufficientPermissions => {
                ServiceOpenError::PermissionDenied
            }
            _ => ServiceOpenError::Unavailable,
        })
}

/// The model updates' publish-subscribe service ([`crate::updates`]).
pub type ModelUpdatesService =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, crate::WireModelUpdate, ()>;

/// Daemon side: opens or creates `P/model-updates`: one publisher, a subscriber per
/// client, history 1 (a new subscriber gets the latest update), a buffer of
/// [`crate::MODEL_UPDATES_BUFFER`] whose oldest sample a slow subscriber loses.
pub fn model_updates_service(
    node: &Node<Ipc>,
    prefix: &str,
    settings: ServiceSettings,
) -> Result<ModelUpdatesService, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, crate::MODEL_UPDATES_SUFFIX)?)
        .publish_subscribe::<crate::WireModelUpdate>()
        .max_publishers(1)
        .max_subscribers(settings.max_clients)
        .max_nodes(nodes(settings))
        .history_size(1)
        .subscriber_max_buffer_size(crate::MODEL_UPDATES_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| {
            use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError as E;
            match e {
                E::PublishSubscribeOpenError(o) => policies_open_error(o),
                _ => ServiceOpenError::Unavailable,
            }
        })
}

/// Client side: opens `P/model-updates`.
pub fn open_model_updates(node: &Node<Ipc>, prefix: &str) -> Result<ModelUpdatesService, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, crate::MODEL_UPDATES_SUFFIX)?)
        .publish_subscribe::<crate::WireModelUpdate>()
        .history_size(1)
        .subscriber_max_buffer_size(crate::MODEL_UPDATES_BUFFER)
        .enable_safe_overflow(true)
        .open()
        .map_err(policies_open_error)
}

/// The policy tables' publish-subscribe service ([`crate::policies`]).
pub type PoliciesService =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, [u64], crate::WirePoliciesHeader>;

/// Samples a subscriber of `P/policies` may hold at once: the one it reads and the
/// newer one it takes before letting the old one go.
pub const POLICIES_BORROWED: usize = 2;

/// Daemon side: opens or creates `P/policies` with the daemon's limits: one
/// publisher, a subscriber per client, history 1 (a late subscriber gets the current
/// tables at once), a buffer of 1 that the newest sample overwrites (only the
/// latest generation matters).
pub fn policies_service(
    node: &Node<Ipc>,
    prefix: &str,
    settings: ServiceSettings,
) -> Result<PoliciesService, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, crate::POLICIES_SUFFIX)?)
        .publish_subscribe::<[u64]>()
        .user_header::<crate::WirePoliciesHeader>()
        .max_publishers(1)
        .max_subscribers(settings.max_clients)
        .max_nodes(nodes(settings))
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(POLICIES_BORROWED)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| {
            use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError as E;
            match e {
                E::PublishSubscribeOpenError(o) => policies_open_error(o),
                _ => ServiceOpenError::Unavailable,
            }
        })
}

/// Client side: opens `P/policies`, requiring what a view relies on (the payload
/// types, history, two borrowed samples, overwriting of the oldest).
pub fn open_policies(node: &Node<Ipc>, prefix: &str) -> Result<PoliciesService, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, crate::POLICIES_SUFFIX)?)
        .publish_subscribe::<[u64]>()
        .user_header::<crate::WirePoliciesHeader>()
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(POLICIES_BORROWED)
        .enable_safe_overflow(true)
        .open()
        .map_err(policies_open_error)
}

fn policies_open_error(
    e: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError,
) -> ServiceOpenError {
    use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as O;
    match e {
        O::DoesNotExist => ServiceOpenError::DoesNotExist,
        O::IncompatibleTypes
        | O::IncompatibleMessagingPattern
        | O::IncompatibleAttributes
        | O::DoesNotSupportRequestedMinBufferSize
        | O::DoesNotSupportRequestedMinHistorySize
        | O::DoesNotSupportRequestedMinSubscriberBorrowedSamples
        | O::IncompatibleOverflowBehavior => ServiceOpenError::Incompatible,
        O::InsufficientPermissions => ServiceOpenError::PermissionDenied,
        _ => ServiceOpenError::Unavailable,
    }
}
