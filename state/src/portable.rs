//! Portable models: the `inhand export-model --json` document ([`ModelDocument`], one
//! serde type that the command writes and `inhandd --import` reads), the counts an
//! import takes from it ([`Export`]), and what importing adds ([`plan_import`]).

use crate::counts::{Counts, Tally, Transition};
use crate::ledger::Ledger;
use crate::origin::{ImportDetail, Origin};
use crate::record::Record;
use crate::rotations::NamedRotation;
use indexmap::IndexMap;
use inhand_policies::{GraspId, ObjectCatalog, ObjectId, Taxonomy};
use serde::{Deserialize, Serialize};

/// The model document: grasps, objects and their classes, every transition
/// probability, and, when it comes from a robot's state, whose counts they are. Maps
/// are keyed by object name. Field order is the JSON key order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelDocument {
    /// The planning horizon.
    pub horizon: usize,
    /// The taxonomy, in id order.
    pub grasps: Vec<GraspName>,
    /// The objects, in id order: by stable id, name and cylinder, so another robot
    /// tells an object of the same name and another shape from its own.
    pub objects: Vec<ObjectEntry>,
    /// The object classes, in index order.
    pub classes: Vec<ClassName>,
    /// Per object name, p(grasp i+1 -> grasp j+1) as rows (diagonal 1).
    pub p: IndexMap<String, Vec<Vec<f64>>>,
    /// ha: the prior's weight in imaginary attempts.
    pub prior_weight: f64,
    /// The robot whose own counts `observed` holds (32 hex digits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<String>,
    /// The sequence numbers of its log the counts cover.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sequence: Option<SequenceRange>,
    /// Per object name, this robot's own trial counts.
    #[serde(default)]
    pub observed: IndexMap<String, Vec<ObservedEntry>>,
    /// Per object name, the demonstrated choices (not imported: `inhandd --import`
    /// merges other robots' trials).
    #[serde(default)]
    pub demonstrations: IndexMap<String, Vec<ChoiceEntry>>,
    /// h of eq. 4.23: the weight of the policy demonstrations update.
    #[serde(default)]
    pub policy_prior_weight: f64,
    /// The hand the robot plans for (`inhand hands`); absent in exports made before
    /// hand profiles, which were all the Shadow hand's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<String>,
    /// Per object name, this robot's own trials of action sequences other than a
    /// transition's first candidate (part of `observed`'s counts), by action names.
    /// Absent from exports that carry totals only (a daemon's model endpoint).
    #[serde(default, skip_serializing_if = "IndexMap::is_empty")]
    pub sequences: IndexMap<String, Vec<ObservedSequenceEntry>>,
    /// Per object name, this robot's own rotation trials (grasp kept, pose class
    /// changed), pose classes by name.
    #[serde(default, skip_serializing_if = "IndexMap::is_empty")]
    pub rotations: IndexMap<String, Vec<ObservedRotationEntry>>,
}

/// Trials of one action sequence of a transition, in the document.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObservedSequenceEntry {
    /// Grasp id before.
    pub from: u64,
    /// Grasp id aimed at.
    pub to: u64,
    /// The actions, by name (`policies/data/actions.toml`).
    pub actions: Vec<String>,
    /// Attempts.
    pub attempts: u64,
    /// Successes.
    pub successes: u64,
}

/// Trials of one rotation, in the document.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObservedRotationEntry {
    /// The grasp held.
    pub grasp: u64,
    /// The pose class before, by name.
    pub from: String,
    /// The pose class after.
    pub to: String,
    /// Attempts.
    pub attempts: u64,
    /// Successes.
    pub successes: u64,
}

/// A grasp of the document.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GraspName {
    /// Its id.
    pub id: u64,
    /// Its name, e.g. "Tip Pinch".
    pub name: String,
}

/// An object of the document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectEntry {
    /// Its stable id.
    pub id: u64,
    /// Its name, e.g. "test tube".
    pub name: String,
    /// Its class's slug, e.g. "pen".
    pub class: String,
    /// Its cylinder's diameter, mm.
    pub diameter_mm: f64,
    /// Its cylinder's length, mm.
    pub length_mm: f64,
}

impl std::fmt::Display for ObjectEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "'{}' ({}, {} x {} mm)",
            self.name, self.class, self.diameter_mm, self.length_mm
        )
    }
}

/// An object class of the document.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassName {
    /// Its slug, e.g. "bottle".
    pub name: String,
    /// Its objects' names.
    pub members: Vec<String>,
}

/// The document's entries of a catalog's objects and classes.
pub fn catalog_entries(objects: &ObjectCatalog) -> (Vec<ObjectEntry>, Vec<ClassName>) {
    let entries = objects
        .objects()
        .iter()
        .enumerate()
        .map(|(m, o)| ObjectEntry {
            id: m as u64,
            name: o.name.clone(),
            class: objects.class(o.class).map(|c| c.slug.clone()).unwrap_or_default(),
            diameter_mm: o.diameter_mm,
            length_mm: o.length_mm,
        })
        .collect();
    let classes = objects
        .classes()
        .iter()
        .map(|c| ClassName {
            name: c.slug.clone(),
            members: c.members.clone(),
        })
        .collect();
    (entries, classes)
}

/// A range of log sequence numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SequenceRange {
    /// The first.
    pub first: u64,
    /// The last.
    pub last: u64,
}

/// Trials of one transition, in the document.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObservedEntry {
    /// Grasp id before.
    pub from: u64,
    /// Grasp id aimed at.
    pub to: u64,
    /// Attempts.
    pub attempts: u64,
    /// Successes.
    pub successes: u64,
}

/// A demonstrated choice, in the document.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChoiceEntry {
    /// The grasp the person was in.
    pub state: u64,
    /// The task grasp.
    pub task: u64,
    /// The grasp chosen.
    pub action: u64,
    /// How often.
    pub count: u64,
}

/// Why an export was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// Another number of grasp types.
    #[error("the export has {export} grasp types, this daemon {ours}")]
    GraspCount {
        /// In the export.
        export: usize,
        /// Here.
        ours: usize,
    },
    /// A grasp of another name or id.
    #[error("grasp {id} is '{export}' in the export but '{ours}' here: another taxonomy")]
    Grasp {
        /// The id here.
        id: GraspId,
        /// Its name in the export.
        export: String,
        /// Its name here.
        ours: String,
    },
    /// Another number of object classes.
    #[error("the export has {export} object classes, this daemon {ours}")]
    ClassCount {
        /// In the export.
        export: usize,
        /// Here.
        ours: usize,
    },
    /// An object class of another name.
    #[error("object class '{export}' differs from this daemon's '{ours}': another class set")]
    Class {
        /// Its slug in the export.
        export: String,
        /// The slug here.
        ours: String,
    },
    /// An object whose id names another object here: never merged.
    #[error("object {id} of the export is {export}, here {ours}: not the same object, not merged")]
    ObjectDiffers {
        /// The id.
        id: u64,
        /// The export's object.
        export: Box<ObjectEntry>,
        /// This daemon's.
        ours: Box<ObjectEntry>,
    },
    /// An object this daemon does not have.
    #[error("object {id} of the export, {export}, is not known here")]
    ObjectUnknownHere {
        /// The id.
        id: u64,
        /// The export's object.
        export: Box<ObjectEntry>,
    },
    /// Counts of another hand: its transitions are other actions, some impossible here.
    #[error("the export is of hand '{export}', this daemon plans for hand '{ours}': another hand")]
    Hand {
        /// The export's hand.
        export: String,
        /// This daemon's.
        ours: String,
    },
    /// No origin: the document does not come from a robot's state.
    #[error("no \"origin\": export it from a daemon or with --state-dir")]
    NoOrigin,
    /// The origin is not an id.
    #[error("origin '{0}' is not 32 hex digits")]
    Origin(String),
    /// No sequence range.
    #[error("no \"sequence\": {{\"first\", \"last\"}}")]
    NoSequence,
    /// A sequence range that covers nothing.
    #[error("sequence range {first}..{last} is empty or reversed")]
    Sequence {
        /// Its first.
        first: u64,
        /// Its last.
        last: u64,
    },
    /// Counts of an object the export does not list.
    #[error("unknown object '{0}': the export's \"objects\" do not list it")]
    UnknownObject(String),
    /// Counts that cannot be: a grasp outside the taxonomy, a stay, more successes
    /// than attempts.
    #[error("observed.{class}: entry out of range: from {from} to {to}, {successes} of {attempts}")]
    Entry {
        /// The class slug.
        class: String,
        /// Grasp id before.
        from: u64,
        /// Grasp id aimed at.
        to: u64,
        /// Attempts.
        attempts: u64,
        /// Successes.
        successes: u64,
    },
    /// Sequence counts that cannot be: a grasp outside the taxonomy, a stay, actions
    /// outside the library, more successes than attempts, or more trials than the
    /// transition's total.
    #[error("sequences.{class}: entry from {from} to {to} ({actions}): {reason}")]
    SequenceEntry {
        /// The class slug.
        class: String,
        /// Grasp id before.
        from: u64,
        /// Grasp id aimed at.
        to: u64,
        /// The actions as written.
        actions: String,
        /// What is wrong.
        reason: String,
    },
    /// Rotation counts that cannot be: a grasp outside the taxonomy, a pose class name
    /// empty or the same twice, more successes than attempts.
    #[error(
        "rotations.{class}: entry out of range: grasp {grasp} from '{from}' to '{to}', {successes} of {attempts}"
    )]
    RotationEntry {
        /// The class slug.
        class: String,
        /// The grasp id.
        grasp: u64,
        /// Pose class before.
        from: String,
        /// Pose class after.
        to: String,
        /// Attempts.
        attempts: u64,
        /// Successes.
        successes: u64,
    },
    /// A robot's own export.
    #[error("this export was made by this robot itself")]
    Own,
    /// Fewer counts than already imported from the same robot: not a newer export.
    #[error(
        "object {object} {from}->{to} has fewer counts ({attempts}/{successes}) than already imported from this robot ({before_attempts}/{before_successes})"
    )]
    Fewer {
        /// The object class.
        object: ObjectId,
        /// Grasp before.
        from: GraspId,
        /// Grasp aimed at.
        to: GraspId,
        /// Attempts in the export.
        attempts: u64,
        /// Successes in the export.
        successes: u64,
        /// Attempts imported before.
        before_attempts: u64,
        /// Successes imported before.
        before_successes: u64,
    },
    /// A transition imported before is missing: not a newer export of that robot.
    #[error("object {object} {from}->{to} was imported before but is missing from this export")]
    Missing {
        /// The object class.
        object: ObjectId,
        /// Grasp before.
        from: GraspId,
        /// Grasp aimed at.
        to: GraspId,
    },
}

/// The learned counts another robot exported, as `inhandd --import` takes them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Export {
    /// The exporting robot.
    pub origin: Origin,
    /// The first sequence number its export covers.
    pub first: u64,
    /// The last.
    pub last: u64,
    /// Its own counts up to `last`.
    pub counts: Counts,
    /// Its own per-sequence and rotation counts up to `last`, cumulative like
    /// `counts` (empty when the export carries totals only).
    pub detail: ImportDetail,
}

impl ModelDocument {
    /// The counts to import, checked against this robot's taxonomy, object classes and
    /// hand (names and members must match: counts of another catalog mean other
    /// things; an export without a hand is the Shadow hand's).
    pub fn export(&self, taxonomy: &Taxonomy, objects: &ObjectCatalog) -> Result<Export, ImportError> {
        let hand = self.hand.as_deref().unwrap_or("shadow");
        if hand != objects.hand() {
            return Err(ImportError::Hand {
                export: hand.to_string(),
                ours: objects.hand().to_string(),
            });
        }
        let ours = taxonomy.grasps();
        if self.grasps.len() != ours.len() {
            return Err(ImportError::GraspCount {
                export: self.grasps.len(),
                ours: ours.len(),
            });
        }
        for (g, mine) in self.grasps.iter().zip(ours) {
            if g.id != u64::from(mine.id.get()) || g.name != mine.name {
                return Err(ImportError::Grasp {
                    id: mine.id,
                    export: g.name.clone(),
                    ours: mine.name.clone(),
                });
            }
        }
        let classes = objects.classes();
        if self.classes.len() != classes.len() {
            return Err(ImportError::ClassCount {
                export: self.classes.len(),
                ours: classes.len(),
            });
        }
        for (c, mine) in self.classes.iter().zip(classes) {
            if c.name != mine.slug {
                return Err(ImportError::Class {
                    export: c.name.clone(),
                    ours: mine.slug.clone(),
                });
            }
        }
        let (ours, _) = catalog_entries(objects);
        for o in &self.objects {
            match ours.get(o.id as usize) {
                Some(mine) if mine == o => {}
                Some(mine) => {
                    return Err(ImportError::ObjectDiffers {
                        id: o.id,
                        export: Box::new(o.clone()),
                        ours: Box::new(mine.clone()),
                    });
                }
                None => {
                    return Err(ImportError::ObjectUnknownHere {
                        id: o.id,
                        export: Box::new(o.clone()),
                    });
                }
            }
        }
        let object_of = |name: &String| {
            self.objects
                .iter()
                .find(|o| &o.name == name)
                .map(|o| ObjectId(o.id as u32))
                .ok_or_else(|| ImportError::UnknownObject(name.clone()))
        };
        let origin = self.origin.as_deref().ok_or(ImportError::NoOrigin)?;
        let origin: Origin = origin
            .parse()
            .map_err(|_| ImportError::Origin(origin.to_string()))?;
        let SequenceRange { first, last } = self.sequence.ok_or(ImportError::NoSequence)?;
        if first > last.max(1) {
            return Err(ImportError::Sequence { first, last });
        }
        let mut counts = Counts::default();
        for (slug, entries) in &self.observed {
            let object = object_of(slug)?;
            for e in entries {
                let grasp = |id: u64| {
                    u8::try_from(id)
                        .ok()
                        .and_then(|id| GraspId::new(id).ok())
                        .filter(|&g| taxonomy.grasp(g).is_some())
                };
                let bad = || ImportError::Entry {
                    class: slug.clone(),
                    from: e.from,
                    to: e.to,
                    attempts: e.attempts,
                    successes: e.successes,
                };
                let (Some(from), Some(to)) = (grasp(e.from), grasp(e.to)) else {
                    return Err(bad());
                };
                if from == to || e.successes > e.attempts {
                    return Err(bad());
                }
                let transition = Transition { object, from, to };
                counts.add(
                    transition,
                    Tally {
                        attempts: e.attempts,
                        successes: e.successes,
                    },
                );
            }
        }
        let detail = self.detail(taxonomy, objects, &counts)?;
        Ok(Export {
            origin,
            first,
            last,
            counts,
            detail,
        })
    }

    /// The sequence and rotation counts, checked (the catalog was checked before).
    fn detail(
        &self,
        taxonomy: &Taxonomy,
        objects: &ObjectCatalog,
        counts: &Counts,
    ) -> Result<ImportDetail, ImportError> {
        let _ = objects;
        let class_of = |name: &String| {
            self.objects
                .iter()
                .find(|o| &o.name == name)
                .map(|o| ObjectId(o.id as u32))
                .ok_or_else(|| ImportError::UnknownObject(name.clone()))
        };
        let grasp = |id: u64| {
            u8::try_from(id)
                .ok()
                .and_then(|id| GraspId::new(id).ok())
                .filter(|&g| taxonomy.grasp(g).is_some())
        };
        let mut detail = ImportDetail::default();
        let library = inhand_policies::ActionLibrary::shipped();
        for (slug, entries) in &self.sequences {
            let object = class_of(slug)?;
            for e in entries {
                let bad = |reason: String| ImportError::SequenceEntry {
                    class: slug.clone(),
                    from: e.from,
                    to: e.to,
                    actions: e.actions.join(","),
                    reason,
                };
                let (Some(from), Some(to)) = (grasp(e.from), grasp(e.to)) else {
                    return Err(bad("a grasp outside the taxonomy".into()));
                };
                if from == to {
                    return Err(bad("a stay is not a transition".into()));
                }
                let actions = library
                    .parse_sequence(&e.actions.join(","))
                    .map_err(|e| bad(e.to_string()))?;
                if actions.is_empty() {
                    return Err(bad("no actions".into()));
                }
                if e.successes > e.attempts {
                    return Err(bad(format!(
                        "{} successes of {} attempts",
                        e.successes, e.attempts
                    )));
                }
                let t = Transition { object, from, to };
                let tally = Tally {
                    attempts: e.attempts,
                    successes: e.successes,
                };
                detail.sequences.add(t, actions, tally);
                let counted: u64 = detail
                    .sequences
                    .iter()
                    .filter(|(u, _, _)| *u == t)
                    .map(|(_, _, c)| c.attempts)
                    .sum();
                if counted > counts.get(t).attempts {
                    return Err(bad(format!(
                        "{counted} trials of other sequences, more than the transition's {} in \"observed\"",
                        counts.get(t).attempts
                    )));
                }
            }
        }
        for (slug, entries) in &self.rotations {
            let object = class_of(slug)?;
            for e in entries {
                let named = grasp(e.grasp).map(|grasp| NamedRotation {
                    object,
                    grasp,
                    from: e.from.clone(),
                    to: e.to.clone(),
                });
                match named {
                    Some(r) if r.is_valid() && e.successes <= e.attempts => detail.rotations.add(
                        r,
                        Tally {
                            attempts: e.attempts,
                            successes: e.successes,
                        },
                    ),
                    _ => {
                        return Err(ImportError::RotationEntry {
                            class: slug.clone(),
                            grasp: e.grasp,
                            from: e.from.clone(),
                            to: e.to.clone(),
                            attempts: e.attempts,
                            successes: e.successes,
                        });
                    }
                }
            }
        }
        Ok(detail)
    }
}

/// What importing an export would do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ImportPlan {
    /// Nothing: counts up to this sequence number of that robot are already in.
    AlreadyImported {
        /// The last sequence number already imported from it.
        last: u64,
    },
    /// Nothing: a newer export, but with no counts beyond those imported (its robot's
    /// log grew by other records). Not logged, so exchanges of unchanged counts never
    /// grow a log.
    NothingNew {
        /// The last sequence number imported from it (0: none).
        last: u64,
    },
    /// Log and apply this record (the counts the export adds to what was imported).
    Apply(Record),
}

/// Decides what an import adds: exports are cumulative, so a newer export of the same
/// robot adds only its difference, and the same export twice adds nothing.
pub fn plan_import(ledger: &Ledger, own_origin: Origin, export: &Export) -> Result<ImportPlan, ImportError> {
    if export.origin == own_origin {
        return Err(ImportError::Own);
    }
    let before = ledger.imports.get(&export.origin);
    if let Some(before) = before
        && export.last <= before.last
    {
        return Ok(ImportPlan::AlreadyImported { last: before.last });
    }
    let mut delta = Counts::default();
    for (t, now) in export.counts.iter() {
        let was = before.map(|b| b.counts.get(t)).unwrap_or_default();
        if now.attempts < was.attempts || now.successes < was.successes {
            return Err(ImportError::Fewer {
                object: t.object,
                from: t.from,
                to: t.to,
                attempts: now.attempts,
                successes: now.successes,
                before_attempts: was.attempts,
                before_successes: was.successes,
            });
        }
        let added = Tally {
            attempts: now.attempts - was.attempts,
            successes: now.successes - was.successes,
        };
        if added != Tally::default() {
            delta.add(t, added);
        }
    }
    if let Some(before) = before
        && let Some((t, _)) = before.counts.iter().find(|(t, _)| !export.counts.contains(*t))
    {
        return Err(ImportError::Missing {
            object: t.object,
            from: t.from,
            to: t.to,
        });
    }
    // The detail grows as the totals do, but an export may not carry it (the runtime
    // import, a daemon's model endpoint): what it carries beyond what was imported is
    // added, and what it lacks is not taken as fewer.
    let mut detail = ImportDetail::default();
    let was = before.map(|b| &b.detail);
    let grown = |now: Tally, was: Tally| Tally {
        attempts: now.attempts.saturating_sub(was.attempts),
        successes: now.successes.saturating_sub(was.successes),
    };
    for (t, actions, now) in export.detail.sequences.iter() {
        let before = was.map(|w| w.sequences.get(t, actions)).unwrap_or_default();
        let added = grown(now, before);
        if added.attempts > 0 {
            detail.sequences.add(t, actions, added);
        }
    }
    for (r, now) in export.detail.rotations.iter() {
        let before = was.map(|w| w.rotations.get(r)).unwrap_or_default();
        let added = grown(now, before);
        if added.attempts > 0 {
            detail.rotations.add(r.clone(), added);
        }
    }
    if delta.is_empty() && detail.is_empty() {
        return Ok(ImportPlan::NothingNew {
            last: before.map_or(0, |b| b.last),
        });
    }
    Ok(ImportPlan::Apply(Record::Import {
        seq: ledger.last_seq + 1,
        origin: export.origin,
        first: export.first,
        last: export.last,
        counts: delta,
        detail,
    }))
}
