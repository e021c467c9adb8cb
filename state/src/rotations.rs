//! Rotation trials as the state directory keeps them: pose classes by name, not by
//! index, so a poses file that adds, removes or reorders classes never moves a count
//! to another pose (a count whose pose the current file lacks is set aside, and said).

use crate::counts::Tally;
use inhand_policies::{GraspId, ObjectId, PoseCatalog, Rotation};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The longest pose-class name kept (the shipped ones are at most 15 bytes).
pub const MAX_POSE_NAME: usize = 64;

/// A rotation of one object class: grasp kept, pose class `from` to `to`, by name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NamedRotation {
    /// The object class.
    pub object: ObjectId,
    /// The grasp held throughout.
    pub grasp: GraspId,
    /// The pose class before (e.g. "along+").
    pub from: String,
    /// The pose class aimed at.
    pub to: String,
}

impl NamedRotation {
    /// The rotation `rotation` of `object` named by `poses`' classes (`None`: a pose
    /// index outside them).
    pub fn of(poses: &PoseCatalog, object: ObjectId, rotation: Rotation) -> Option<NamedRotation> {
        let names = poses.of(object).names();
        Some(NamedRotation {
            object,
            grasp: rotation.grasp,
            from: names.get(rotation.from)?.clone(),
            to: names.get(rotation.to)?.clone(),
        })
    }

    /// The indices of its pose classes in `poses` (`None`: one is not there).
    pub fn resolve(&self, poses: &PoseCatalog) -> Option<Rotation> {
        let set = poses.of(self.object);
        Some(Rotation {
            grasp: self.grasp,
            from: set.parse(&self.from).ok()?,
            to: set.parse(&self.to).ok()?,
        })
    }

    /// Whether it could have been logged: two different, non-empty names, each at most
    /// [`MAX_POSE_NAME`] bytes.
    pub(crate) fn is_valid(&self) -> bool {
        let name = |s: &str| !s.is_empty() && s.len() <= MAX_POSE_NAME;
        name(&self.from) && name(&self.to) && self.from != self.to
    }
}

/// Trial counts per rotation.
///
/// ```
/// use inhand_policies::{ObjectId, grasp_id};
/// use inhand_state::{NamedRotation, RotationCounts, Tally};
/// let mut counts = RotationCounts::default();
/// let turn = NamedRotation { object: ObjectId(2), grasp: grasp_id!(14), from: "along+".into(), to: "across+".into() };
/// counts.add(turn.clone(), Tally::of(false));
/// counts.add(turn.clone(), Tally::of(true));
/// assert_eq!(counts.get(&turn), Tally { attempts: 2, successes: 1 });
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "Vec<RotationEntry>", try_from = "Vec<RotationEntry>")]
pub struct RotationCounts(Arc<BTreeMap<NamedRotation, Tally>>);

/// One entry of [`RotationCounts`] as it is encoded.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct RotationEntry {
    object: ObjectId,
    grasp: GraspId,
    from: String,
    to: String,
    attempts: u64,
    successes: u64,
}

impl RotationCounts {
    /// Adds a tally to a rotation (saturating).
    pub fn add(&mut self, rotation: NamedRotation, tally: Tally) {
        let e = Arc::make_mut(&mut self.0).entry(rotation).or_default();
        e.attempts = e.attempts.saturating_add(tally.attempts);
        e.successes = e.successes.saturating_add(tally.successes);
    }

    /// The tally of a rotation (zero if never tried).
    pub fn get(&self, rotation: &NamedRotation) -> Tally {
        self.0.get(rotation).copied().unwrap_or_default()
    }

    /// Every rotation tried, in order.
    pub fn iter(&self) -> impl Iterator<Item = (&NamedRotation, Tally)> + '_ {
        self.0.iter().map(|(r, t)| (r, *t))
    }

    /// Rotations with a tally.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when no rotation was tried.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The counts as rotations of `poses` (what a daemon or an offline model adds
    /// with [`inhand_policies::PosedModels::add_rotation_trials`]), and the rotations
    /// whose pose classes `poses` does not have (counted under another poses file).
    pub fn resolve(&self, poses: &PoseCatalog) -> (Vec<(ObjectId, Rotation, Tally)>, Vec<NamedRotation>) {
        let (mut known, mut unknown) = (Vec::new(), Vec::new());
        for (named, tally) in self.iter() {
            match named.resolve(poses) {
                Some(rotation) => known.push((named.object, rotation, tally)),
                None => unknown.push(named.clone()),
            }
        }
        (known, unknown)
    }
}

impl From<RotationCounts> for Vec<RotationEntry> {
    fn from(counts: RotationCounts) -> Vec<RotationEntry> {
        counts
            .iter()
            .map(|(r, t)| RotationEntry {
                object: r.object,
                grasp: r.grasp,
                from: r.from.clone(),
                to: r.to.clone(),
                attempts: t.attempts,
                successes: t.successes,
            })
            .collect()
    }
}

impl TryFrom<Vec<RotationEntry>> for RotationCounts {
    type Error = &'static str;
    fn try_from(entries: Vec<RotationEntry>) -> Result<RotationCounts, &'static str> {
        let mut counts = RotationCounts::default();
        for e in entries {
            let rotation = NamedRotation {
                object: e.object,
                grasp: e.grasp,
                from: e.from,
                to: e.to,
            };
            if !rotation.is_valid() || e.successes > e.attempts {
                return Err("rotation counts out of range");
            }
            counts.add(
                rotation,
                Tally {
                    attempts: e.attempts,
                    successes: e.successes,
                },
            );
        }
        Ok(counts)
    }
}
