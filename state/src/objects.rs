//! The robot's own objects as the log keeps them: each registration, rename and
//! retirement is a record, replayed in order before any count, so a registered
//! object has the same id after every restart.

use inhand_policies::{ClassId, ObjectChangeError, ObjectId, Planner};
use serde::{Deserialize, Serialize};

/// A length in millimetres, compared bit for bit (records are compared exactly).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Millimetres(pub f64);

impl PartialEq for Millimetres {
    fn eq(&self, other: &Millimetres) -> bool {
        self.0.to_bits() == other.0.to_bits()
    }
}

impl Eq for Millimetres {}

/// One change to the catalog's objects.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectChange {
    /// An object registered: the id it took, its name, class and cylinder.
    Registered {
        /// The id (the catalog's next).
        id: u32,
        /// Its name.
        name: String,
        /// Its class index.
        class: u8,
        /// Its cylinder's diameter.
        diameter_mm: Millimetres,
        /// Its cylinder's length.
        length_mm: Millimetres,
    },
    /// An object renamed.
    Renamed {
        /// The object.
        id: u32,
        /// Its new name.
        name: String,
    },
    /// An object retired, its name given up or kept.
    Retired {
        /// The object.
        id: u32,
        /// Its name when retired (checked on replay; it also keeps the record above
        /// the log's shortest payload).
        name: String,
        /// True when its name was given up.
        free_name: bool,
    },
}

/// Why a logged object change does not apply to the planner (a log of another
/// catalog, or damaged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayObjectError {
    /// The planner refused it.
    #[error("logged object change {index}: {error}")]
    Refused {
        /// Its position among the object changes.
        index: usize,
        /// Why.
        error: ObjectChangeError,
    },
    /// A registration whose id is not the one the planner gives.
    #[error("logged object change {index}: registered as object {logged}, the catalog's next is {next}")]
    Id {
        /// Its position among the object changes.
        index: usize,
        /// The id logged.
        logged: u32,
        /// The id the planner gave.
        next: u32,
    },
}

impl ObjectChange {
    /// Applies the change to `planner` (`max_objects` bounds the catalog).
    pub fn apply(&self, planner: &mut Planner, max_objects: usize) -> Result<(), ObjectChangeError> {
        match self {
            ObjectChange::Registered {
                name,
                class,
                diameter_mm,
                length_mm,
                ..
            } => planner
                .register_object(
                    name,
                    diameter_mm.0,
                    length_mm.0,
                    Some(ClassId(*class)),
                    max_objects,
                )
                .map(|_| ()),
            ObjectChange::Renamed { id, name } => planner.rename_object(ObjectId(*id), name),
            ObjectChange::Retired { id, name, free_name } => match planner.objects().known(ObjectId(*id)) {
                Some(o) if &o.name == name => planner.retire_object(ObjectId(*id), *free_name),
                _ => Err(ObjectChangeError::Unknown(inhand_policies::UnknownObject::Name {
                    text: format!("{name} (object {id})"),
                })),
            },
        }
    }
}

/// Applies logged object changes in order (what a recovery does before it adds any
/// count).
pub fn replay_objects(
    changes: &[ObjectChange],
    planner: &mut Planner,
    max_objects: usize,
) -> Result<(), ReplayObjectError> {
    for (index, change) in changes.iter().enumerate() {
        let next = planner.objects().object_count() as u32;
        if let ObjectChange::Registered { id, .. } = change
            && *id != next
        {
            return Err(ReplayObjectError::Id {
                index,
                logged: *id,
                next,
            });
        }
        change
            .apply(planner, max_objects)
            .map_err(|error| ReplayObjectError::Refused { index, error })?;
    }
    Ok(())
}
