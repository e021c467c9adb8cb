//! What a daemon answers when it does not answer: a [`Rejection`] on the wire (status,
//! field, index), the core's own error it stands for ([`Refusal`], rebuilt by a client
//! from what it asked), and a response that broke the contract ([`BadResponse`]).

use crate::codes::{GRASPS, field, status};
use crate::header::ResponseHeader;
use inhand_policies::{
    ClassifyError, DemonstrationError, FoldError, GraspId, ObjectId, PlanError, PosedError, RankError,
};

/// Why a request was refused: a status and the field (and list position) at fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rejection {
    /// A [`status`] code other than OK.
    pub status: u32,
    /// A [`field`] code.
    pub field: u32,
    /// Position in a list field, else 0.
    pub index: u32,
}

impl Rejection {
    /// An INVALID_FIELD rejection.
    pub fn invalid(field: u32, index: usize) -> Rejection {
        Rejection {
            status: status::INVALID_FIELD,
            field,
            index: u32::try_from(index).unwrap_or(u32::MAX),
        }
    }

    /// A CAPACITY_EXCEEDED rejection.
    pub fn capacity(field: u32) -> Rejection {
        Rejection {
            status: status::CAPACITY_EXCEEDED,
            field,
            index: 0,
        }
    }

    /// A verdict about no field in particular: OK, busy, shutting down, storage failed.
    pub fn status(status: u32) -> Rejection {
        Rejection {
            status,
            field: field::NONE,
            index: 0,
        }
    }

    /// The rejection a response header carries.
    pub fn of(header: &ResponseHeader) -> Rejection {
        Rejection {
            status: header.status,
            field: header.bad_field,
            index: header.bad_index,
        }
    }

    /// Writes it into a response header.
    ///
    /// # Real-time
    /// No allocation.
    pub fn write(self, header: &mut ResponseHeader) {
        header.status = self.status;
        header.bad_field = self.field;
        header.bad_index = self.index;
    }

    /// The field's name, `None` when the rejection is about no field.
    pub fn field_name(&self) -> Option<&'static str> {
        (self.field != field::NONE).then(|| field::name(self.field))
    }
}

impl core::fmt::Display for Rejection {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "the daemon refused the request: {}", status::name(self.status))?;
        if let Some(name) = self.field_name() {
            write!(f, " in field {name}")?;
            if self.index > 0 {
                write!(f, " (entry {})", self.index)?;
            }
        }
        Ok(())
    }
}

/// A refusal in the core's words: the error the planner gave, rebuilt by the client
/// from what it asked (so it reads as the offline planner's), or the bare rejection
/// when it is about the contract itself (another schema version, a reserved word).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// A plan, replan or alternatives query.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A plan over grasps and poses.
    #[error(transparent)]
    Posed(#[from] PosedError),
    /// A ranking.
    #[error(transparent)]
    Rank(#[from] RankError),
    /// A classification.
    #[error(transparent)]
    Classify(#[from] ClassifyError),
    /// A point cloud to fit and classify.
    #[error(transparent)]
    Cloud(#[from] inhand_policies::CloudError),
    /// An outcome event.
    #[error(transparent)]
    Outcome(#[from] FoldError),
    /// A demonstration, or a request for an object's demonstrations.
    #[error(transparent)]
    Demonstration(#[from] DemonstrationError),
    /// Another robot's counts.
    #[error(transparent)]
    Import(#[from] ImportFault),
    /// About the contract, not the query.
    #[error("{0}")]
    Contract(Rejection),
}

impl Refusal {
    /// The rejection as the wire carries it.
    pub fn rejection(&self) -> Rejection {
        match *self {
            Refusal::Plan(e) => e.into(),
            Refusal::Posed(e) => e.into(),
            Refusal::Rank(e) => e.into(),
            Refusal::Classify(e) => e.into(),
            Refusal::Cloud(e) => e.into(),
            Refusal::Outcome(e) => e.into(),
            Refusal::Demonstration(e) => e.into(),
            Refusal::Import(e) => e.into(),
            Refusal::Contract(r) => r,
        }
    }

    /// The core error that, asked again, gives the daemon's `rejection`; the bare
    /// rejection when none does (the daemon judged differently, or about the contract).
    pub fn matching<E: Into<Refusal> + Into<Rejection> + Copy>(
        rejection: Rejection,
        core: Option<E>,
    ) -> Refusal {
        match core {
            Some(e) if Into::<Rejection>::into(e) == rejection => e.into(),
            _ => Refusal::Contract(rejection),
        }
    }
}

/// What was wrong with a response the daemon wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("malformed response from the daemon: {0}")]
pub struct BadResponse(pub &'static str);

/// True for a probability.
pub(crate) fn probability(p: f64) -> bool {
    (0.0..=1.0).contains(&p)
}

/// Why an import was refused, in words a client rebuilds from what it sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ImportFault {
    /// Origin 0 names no robot.
    #[error("origin 0 is not a robot's origin id")]
    NoOrigin,
    /// The daemon's own origin: a robot does not import itself.
    #[error("origin {0:032x} is this robot's own: its counts are already in the model")]
    Own(u128),
    /// `first` beyond `last`.
    #[error("sequence range {first}..{last} is reversed")]
    Sequence {
        /// First.
        first: u64,
        /// Last.
        last: u64,
    },
    /// Counts indexed by another catalog.
    #[error(
        "the counts index a catalog of {objects} objects and {grasps} grasps (fingerprint {fingerprint:016x}) that is not this daemon's: import only from robots with the same taxonomy and objects"
    )]
    Catalog {
        /// Object classes sent.
        objects: u32,
        /// Grasps sent.
        grasps: u32,
        /// Fingerprint sent.
        fingerprint: u64,
    },
    /// A cell with more successes than attempts, a stay, or beyond the object count.
    #[error(
        "cell {cell} (object {object} {from}->{to}): {attempts} attempts, {successes} successes is not a count of a transition"
    )]
    Cell {
        /// Cell index.
        cell: usize,
        /// Its object.
        object: ObjectId,
        /// Its start grasp.
        from: GraspId,
        /// Its end grasp.
        to: GraspId,
        /// Attempts sent.
        attempts: u64,
        /// Successes sent.
        successes: u64,
    },
    /// Fewer counts than imported from that robot before: not a newer export of it.
    #[error(
        "object {object} {from}->{to}: fewer counts than imported from this robot before, so not a newer export of it"
    )]
    Fewer {
        /// Its object.
        object: ObjectId,
        /// Its start grasp.
        from: GraspId,
        /// Its end grasp.
        to: GraspId,
    },
}

impl From<ImportFault> for Rejection {
    fn from(e: ImportFault) -> Rejection {
        let cell = |object: ObjectId, from: GraspId, to: GraspId| {
            (object.index() * GRASPS + from.index()) * GRASPS + to.index()
        };
        match e {
            ImportFault::NoOrigin | ImportFault::Own(_) => Rejection::invalid(field::ORIGIN, 0),
            ImportFault::Sequence { .. } => Rejection::invalid(field::SEQUENCE, 0),
            ImportFault::Catalog { .. } => Rejection::invalid(field::CATALOG, 0),
            ImportFault::Cell { cell, .. } => Rejection::invalid(field::COUNTS, cell),
            ImportFault::Fewer { object, from, to } => Rejection {
                status: status::INVALID_FIELD,
                field: field::COUNTS,
                index: cell(object, from, to) as u32,
            },
        }
    }
}
