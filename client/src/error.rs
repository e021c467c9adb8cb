//! Why a connection or a call failed, in words a person can act on.

use inhand_policies::{UnknownGrasp, UnknownObject};
use inhand_schemas::{BadResponse, Refusal, Rejection};

/// Why a connection could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConnectError {
    /// No daemon serves the prefix.
    #[error(
        "no inhandd is serving prefix '{prefix}': start one with `inhandd --service-prefix {prefix}` (or use --offline)"
    )]
    NoDaemon {
        /// The prefix tried.
        prefix: String,
    },
    /// The prefix cannot name a service.
    #[error(
        "'{prefix}' is not a valid service prefix: use 1 to 200 letters, digits and -_./ (the default is 'inhand')"
    )]
    InvalidPrefix {
        /// The prefix given.
        prefix: String,
    },
    /// This process may not use the daemon's shared memory.
    #[error(
        "permission denied: the daemon's services at prefix '{prefix}' belong to user {owner}, who runs the daemon; run clients as that user (see the README, \"Users and permissions\")"
    )]
    PermissionDenied {
        /// The prefix tried.
        prefix: String,
        /// The owner of iceoryx2's directory: a user name or `uid N`.
        owner: String,
    },
    /// No iceoryx2 node could be made (iceoryx2's directory is another user's, ...).
    #[error(transparent)]
    Node(#[from] inhand_schemas::services::NodeCreateError),
    /// Services exist but do not match this client's contract.
    #[error("the daemon at prefix '{prefix}' does not speak this client's contract: {what}")]
    Incompatible {
        /// The prefix tried.
        prefix: String,
        /// What did not match.
        what: &'static str,
    },
    /// The daemon publishes no policy tables (`serving.policy_tables = false`, or a
    /// daemon older than the tables), or published none in time.
    #[error(
        "no policy tables at prefix '{prefix}': the daemon serving it does not publish them (set serving.policy_tables = true) or is not running"
    )]
    NoTables {
        /// The prefix tried.
        prefix: String,
    },
    /// Every client slot of a service stayed taken while the client waited: as many
    /// clients are connected as the daemon allows.
    #[error(
        "all {} client slots of '{prefix}/{service}' stayed taken for {waited:?}: as many clients are connected as the daemon allows; raise serving.max_clients in the daemon's configuration, or close a client",
        match max_clients { Some(n) => n.to_string(), None => "the".to_string() }
    )]
    NoClientSlot {
        /// The prefix tried.
        prefix: String,
        /// The service whose slots are taken (`plan`).
        service: &'static str,
        /// Its limit, when iceoryx2 says (`serving.max_clients`, or the endpoint's own).
        max_clients: Option<usize>,
        /// How long the client waited for one.
        waited: std::time::Duration,
    },
    /// The transport failed.
    #[error("shared-memory transport failed: {0}")]
    Transport(&'static str),
}

/// Why a call failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CallError {
    /// No answer within the timeout.
    #[error("the daemon did not answer in time")]
    Timeout,
    /// The daemon is not there (stopped, crashed or restarting); later calls reconnect.
    #[error("the daemon is not running or is restarting")]
    Unavailable,
    /// The daemon refused the request: the planner's reason, as the offline planner
    /// words it (with the field and value at fault).
    #[error(transparent)]
    Refused(Refusal),
    /// The learner's queue stayed full for the whole timeout.
    #[error("the daemon's learner stayed busy; retry later")]
    Busy,
    /// The daemon is stopping.
    #[error("the daemon is shutting down")]
    ShuttingDown,
    /// The daemon could not write the event to its log, so it did not take it.
    #[error("the daemon could not store the event (disk full?); it was not taken")]
    Storage,
    /// The daemon's answer broke the contract.
    #[error(transparent)]
    Protocol(#[from] BadResponse),
    /// The transport failed.
    #[error("shared-memory transport failed: {0}")]
    Transport(&'static str),
    /// No fleet bridge serves the prefix (only [`crate::Client::fleet`] needs one).
    #[error(
        "no fleet bridge serves this prefix: start `inhand-bridge --service-prefix <prefix>` beside the daemon"
    )]
    NoBridge,
    /// A grasp name the daemon's catalog does not have.
    #[error(transparent)]
    UnknownGrasp(#[from] UnknownGrasp),
    /// An object name the daemon's catalog does not have.
    #[error(transparent)]
    UnknownObject(#[from] UnknownObject),
}

impl CallError {
    /// The rejection on the wire, when the daemon refused the request.
    pub fn rejection(&self) -> Option<Rejection> {
        match self {
            CallError::Refused(refusal) => Some(refusal.rejection()),
            _ => None,
        }
    }
}

/// Why a publish-subscribe service of the daemon at `prefix` could not be opened:
/// `missing` when it does not exist; `what` names the service in the other errors.
pub(crate) fn subscription_failed(
    prefix: &str,
    e: inhand_schemas::services::ServiceOpenError,
    missing: ConnectError,
    what: &'static str,
) -> ConnectError {
    use inhand_schemas::services::ServiceOpenError;
    match e {
        ServiceOpenError::InvalidName => ConnectError::InvalidPrefix {
            prefix: prefix.into(),
        },
        ServiceOpenError::DoesNotExist => missing,
        ServiceOpenError::PermissionDenied => ConnectError::PermissionDenied {
            prefix: prefix.into(),
            owner: inhand_schemas::services::iceoryx2_owner(),
        },
        ServiceOpenError::Incompatible => ConnectError::Incompatible {
            prefix: prefix.into(),
            what,
        },
        ServiceOpenError::Full | ServiceOpenError::Unavailable => {
            ConnectError::Transport("a publish-subscribe service cannot be opened now")
        }
    }
}
