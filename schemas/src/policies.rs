//! `P/policies`: every generation's policy tables, published by the daemon as one
//! read-only sample, read in place by clients: a plan without a round trip.
//!
//! A sample is a [`WirePoliciesHeader`] (the iceoryx2 user header) and a slice of
//! `u64` words holding three arrays, at the word offsets the header gives:
//!
//! | array | element | index | count |
//! |---|---|---|---|
//! | probabilities | `f64` | `(object * n + from) * n + to` | objects x n x n |
//! | values | `f64` | `((object * n + task) * (horizon + 1) + steps) * n + state` | objects x n x (horizon + 1) x n |
//! | next | `u16` | as values | the same, padded to whole words |
//!
//! `n` is the taxonomy's grasp count, `horizon` the daemon's. A value is V*, the best
//! success probability of reaching `task` from `state` within `steps` transitions;
//! `next` is the grasp id (1-based) of the move that achieves it, 0 where there is
//! none (at the task itself, or where the task cannot be reached). The plan from
//! `from` to `task` is the walk: with k = horizon transitions left, take
//! `next[.., k, state]`, k - 1, ..., until the task ([`PolicyTables::plan`]).
//!
//! Why it is shaped this way: one sample per generation, so a reader never sees a
//! table half replaced (iceoryx2 samples are immutable once sent, and a reader holds
//! the one it reads); a slice sized when the daemon starts, so a catalog of 9 objects
//! at horizon 9 takes 1.06 MB instead of the 6 MB of fixed arrays at the contract's
//! maxima; plain `u64` words, so any language maps them as arrays of doubles and
//! 16-bit integers.

use crate::codes::{GRASPS, MAX_OBJECTS, SCHEMA_VERSION};
use crate::rejection::{BadResponse, probability};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    CatalogSize, Choices, GraspId, MAX_HORIZON, ObjectId, Plan, PlanError, PlanRequest, Planner,
};
use std::mem::MaybeUninit;

/// Appended to the prefix: `P/policies`.
pub const POLICIES_SUFFIX: &str = "policies";

/// The user header of a `P/policies` sample: what the tables are of, and where each
/// array starts in the sample's words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PoliciesHeader.v1")]
#[repr(C)]
pub struct WirePoliciesHeader {
    /// [`SCHEMA_VERSION`].
    pub version: u32,
    /// n, the taxonomy's grasp count (1 to [`GRASPS`]).
    pub grasps: u32,
    /// Object classes (1 to [`MAX_OBJECTS`]).
    pub objects: u32,
    /// The horizon the tables were solved for (1 to the contract's most transitions).
    pub horizon: u32,
    /// The model generation, as the request/response services name it.
    pub generation: u64,
    /// The model's fingerprint (the stats service's `model_fingerprint`).
    pub fingerprint: u64,
    /// The taxonomy's and object classes' fingerprint (the stats service's).
    pub catalog_fingerprint: u64,
    /// When the daemon published the sample, ns since the Unix epoch.
    pub published_unix_ns: u64,
    /// Words in the sample.
    pub words: u64,
    /// Word offset of the probabilities.
    pub probabilities_at: u64,
    /// Word offset of the values.
    pub values_at: u64,
    /// Word offset of the next grasps.
    pub next_at: u64,
}

/// The sizes and offsets of a sample's arrays, from the catalog and horizon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoliciesLayout {
    grasps: usize,
    objects: usize,
    horizon: usize,
}

impl PoliciesLayout {
    /// The layout for `size` solved at `horizon`, or `None` beyond the contract's
    /// limits.
    ///
    /// ```
    /// use inhand_policies::CatalogSize;
    /// use inhand_schemas::PoliciesLayout;
    /// let layout = PoliciesLayout::new(CatalogSize { grasps: 33, objects: 9 }, 9).unwrap();
    /// assert_eq!(layout.words(), 9_801 + 98_010 + 24_503);
    /// assert!(PoliciesLayout::new(CatalogSize { grasps: 33, objects: 17 }, 9).is_none());
    /// ```
    pub fn new(size: CatalogSize, horizon: usize) -> Option<PoliciesLayout> {
        let fits = (1..=GRASPS).contains(&size.grasps)
            && (1..=MAX_OBJECTS).contains(&size.objects)
            && (1..=MAX_HORIZON).contains(&horizon);
        fits.then_some(PoliciesLayout {
            grasps: size.grasps,
            objects: size.objects,
            horizon,
        })
    }

    /// The layout a header describes, checked: the version, sizes within the
    /// contract, offsets and word count as this layout computes them, and `len` (the
    /// sample's words) equal to the word count.
    pub fn of(header: &WirePoliciesHeader, len: usize) -> Result<PoliciesLayout, BadResponse> {
        if header.version != SCHEMA_VERSION {
            return Err(BadResponse("policy tables of another schema version"));
        }
        let size = CatalogSize {
            grasps: header.grasps as usize,
            objects: header.objects as usize,
        };
        let layout = PoliciesLayout::new(size, header.horizon as usize)
            .ok_or(BadResponse("policy tables larger than the contract allows"))?;
        let expected = [layout.words(), 0, layout.values_at(), layout.next_at()];
        let given = [
            header.words,
            header.probabilities_at,
            header.values_at,
            header.next_at,
        ];
        if expected.iter().zip(given).any(|(&e, g)| e as u64 != g) || len != layout.words() {
            return Err(BadResponse("policy tables whose sizes do not match their header"));
        }
        Ok(layout)
    }

    /// The catalog size the tables are for.
    pub fn size(&self) -> CatalogSize {
        CatalogSize {
            grasps: self.grasps,
            objects: self.objects,
        }
    }

    /// The horizon the tables were solved for.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Entries in the values (and in the next grasps).
    fn cells(&self) -> usize {
        self.objects * self.grasps * (self.horizon + 1) * self.grasps
    }

    /// Word offset of the values (the probabilities come first, at 0).
    pub fn values_at(&self) -> usize {
        self.objects * self.grasps * self.grasps
    }

    /// Word offset of the next grasps.
    pub fn next_at(&self) -> usize {
        self.values_at() + self.cells()
    }

    /// Words in a sample.
    pub fn words(&self) -> usize {
        self.next_at() + self.cells().div_ceil(4)
    }

    /// Index of the value and next grasp of `state` toward `task` with `steps`
    /// transitions left.
    #[inline]
    fn cell(&self, object: usize, task: usize, steps: usize, state: usize) -> usize {
        ((object * self.grasps + task) * (self.horizon + 1) + steps) * self.grasps + state
    }
}

/// Writes a generation's tables into a loaned sample: the header and every word.
/// Returns false, writing nothing, when `words` is not the layout's size or the
/// planner has other sizes than the layout.
///
/// # Real-time
/// No allocation: one pass over the planner's tables (the daemon's publisher thread,
/// off the learner and the request thread).
pub fn write_tables(
    planner: &Planner,
    layout: PoliciesLayout,
    stamp: PoliciesStamp,
    header: &mut WirePoliciesHeader,
    words: &mut [MaybeUninit<u64>],
) -> bool {
    let (n, m, h) = (layout.grasps, layout.objects, layout.horizon);
    if words.len() != layout.words()
        || planner.catalog_size() != layout.size()
        || planner.policies().horizon() != h
    {
        return false;
    }
    let model = planner.model();
    let (probabilities, rest) = words.split_at_mut(layout.values_at());
    let (values, next) = rest.split_at_mut(layout.cells());
    for object in 0..m {
        let row = model.matrix(ObjectId(object as u8)).unwrap_or(&[]);
        let at = object * n * n;
        for (i, slot) in probabilities[at..at + n * n].iter_mut().enumerate() {
            slot.write(row.get(i).copied().unwrap_or(0.0).to_bits());
        }
    }
    // The next grasps, four to a word in memory order.
    let mut packed = [0u8; 8];
    let mut filled = 0;
    let mut word = 0;
    for object in 0..m {
        for task in 0..n {
            let table = planner.policies().table(ObjectId(object as u8), task);
            for steps in 0..=h {
                let at = layout.cell(object, task, steps, 0);
                let (v, c) = table.map_or((&[][..], &[][..]), |t| (t.values_at(steps), t.choices_at(steps)));
                for state in 0..n {
                    values[at + state].write(v.get(state).copied().unwrap_or(0.0).to_bits());
                    let choice = c.get(state).copied().unwrap_or(u16::MAX);
                    let id = if usize::from(choice) < n { choice + 1 } else { 0 };
                    packed[filled * 2..filled * 2 + 2].copy_from_slice(&id.to_ne_bytes());
                    filled += 1;
                    if filled == 4 {
                        next[word].write(u64::from_ne_bytes(packed));
                        (word, filled, packed) = (word + 1, 0, [0; 8]);
                    }
                }
            }
        }
    }
    if filled > 0 {
        next[word].write(u64::from_ne_bytes(packed));
    }
    *header = WirePoliciesHeader {
        version: SCHEMA_VERSION,
        grasps: n as u32,
        objects: m as u32,
        horizon: h as u32,
        generation: stamp.generation,
        fingerprint: stamp.fingerprint,
        catalog_fingerprint: stamp.catalog_fingerprint,
        published_unix_ns: stamp.published_unix_ns,
        words: layout.words() as u64,
        probabilities_at: 0,
        values_at: layout.values_at() as u64,
        next_at: layout.next_at() as u64,
    };
    true
}

/// What a sample says about the generation its tables are of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoliciesStamp {
    /// The model generation.
    pub generation: u64,
    /// The model's fingerprint.
    pub fingerprint: u64,
    /// The catalog's fingerprint.
    pub catalog_fingerprint: u64,
    /// When it was published, ns since the Unix epoch.
    pub published_unix_ns: u64,
}

/// A sample's tables, read in place.
#[derive(Debug, Clone, Copy)]
pub struct PolicyTables<'a> {
    layout: PoliciesLayout,
    header: &'a WirePoliciesHeader,
    probabilities: &'a [f64],
    values: &'a [f64],
    next: &'a [u16],
}

impl<'a> PolicyTables<'a> {
    /// Reads a sample, checking its header and sizes ([`PoliciesLayout::of`]).
    pub fn new(header: &'a WirePoliciesHeader, words: &'a [u64]) -> Result<PolicyTables<'a>, BadResponse> {
        let layout = PoliciesLayout::of(header, words.len())?;
        Ok(PolicyTables::checked(layout, header, words))
    }

    /// A sample whose header gave `layout` ([`PoliciesLayout::of`] on the same
    /// header and words): no check again, so a reader checks once per sample.
    /// Other words than the layout's give tables that read as malformed, never out
    /// of bounds.
    ///
    /// # Real-time
    /// No allocation: slices of the sample.
    pub fn checked(
        layout: PoliciesLayout,
        header: &'a WirePoliciesHeader,
        words: &'a [u64],
    ) -> PolicyTables<'a> {
        let words = &words[..layout.words().min(words.len())];
        let (probabilities, rest) = words.split_at(layout.values_at().min(words.len()));
        let (values, next) = rest.split_at(layout.cells().min(rest.len()));
        PolicyTables {
            layout,
            header,
            probabilities: bytemuck::cast_slice(probabilities),
            values: bytemuck::cast_slice(values),
            next: bytemuck::cast_slice(next),
        }
    }

    /// The header.
    pub fn header(&self) -> &'a WirePoliciesHeader {
        self.header
    }

    /// The model generation the tables are of.
    pub fn generation(&self) -> u64 {
        self.header.generation
    }

    /// The catalog size.
    pub fn size(&self) -> CatalogSize {
        self.layout.size()
    }

    /// The horizon the tables were solved for.
    pub fn horizon(&self) -> usize {
        self.layout.horizon
    }

    /// The daemon's plan from `from` to `to` for `object` (its plan service's
    /// answer without constraints, at its horizon): the walk along the tables. Ids
    /// are checked as the planner checks them ([`PlanRequest::check`]), and every
    /// entry the walk reads is checked as a response's fields are.
    ///
    /// # Real-time
    /// No allocation or locking: at most `horizon` steps over the sample.
    pub fn plan(&self, object: ObjectId, from: GraspId, to: GraspId) -> Result<Plan, PlanLookupError> {
        PlanRequest::new(object, from, to)
            .check(self.size(), 0)
            .map_err(PlanLookupError::Refused)?;
        let table = TaskTable {
            tables: self,
            object: object.index(),
            task: to.index(),
        };
        inhand_policies::walk_choices(&table, from.index(), to.index(), self.layout.horizon)
            .map_err(PlanLookupError::Malformed)
    }

    /// V*: the best success probability of reaching `to` from `from` within the
    /// horizon, the relevance the rank service ranks by (0 for ids outside the
    /// catalog).
    ///
    /// # Real-time
    /// No allocation: one lookup.
    pub fn value(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        self.value_at(object, from, to, self.layout.horizon)
    }

    /// V* with `steps` transitions left (at most the horizon; 0 otherwise, and for
    /// ids outside the catalog).
    pub fn value_at(&self, object: ObjectId, from: GraspId, to: GraspId, steps: usize) -> f64 {
        if !self.contains(object, from, to) || steps > self.layout.horizon {
            return 0.0;
        }
        let at = self.layout.cell(object.index(), to.index(), steps, from.index());
        self.values.get(at).copied().unwrap_or(0.0)
    }

    /// The next grasp from `state` toward `task` with `steps` transitions left
    /// (`None` at the task, where it cannot be reached, or for ids and steps outside
    /// the tables).
    pub fn next(&self, object: ObjectId, state: GraspId, task: GraspId, steps: usize) -> Option<GraspId> {
        if !self.contains(object, state, task) || steps > self.layout.horizon {
            return None;
        }
        let at = self
            .layout
            .cell(object.index(), task.index(), steps, state.index());
        let id = *self.next.get(at)?;
        GraspId::try_from(u32::from(id))
            .ok()
            .filter(|g| g.index() < self.layout.grasps)
    }

    /// The learned success probability of the transition `from -> to` (0 for ids
    /// outside the catalog).
    pub fn probability(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        if !self.contains(object, from, to) {
            return 0.0;
        }
        let n = self.layout.grasps;
        let at = (object.index() * n + from.index()) * n + to.index();
        self.probabilities.get(at).copied().unwrap_or(0.0)
    }

    /// The arrays as they lie in the sample (see the module's table for indexing).
    pub fn arrays(&self) -> (&'a [f64], &'a [f64], &'a [u16]) {
        (self.probabilities, self.values, self.next)
    }

    fn contains(&self, object: ObjectId, a: GraspId, b: GraspId) -> bool {
        object.index() < self.layout.objects
            && a.index() < self.layout.grasps
            && b.index() < self.layout.grasps
    }
}

/// Why a plan could not be read from the tables.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlanLookupError {
    /// The ids are not the catalog's: the planner's own refusal.
    #[error(transparent)]
    Refused(PlanError),
    /// An entry the walk read is not what the daemon writes.
    #[error(transparent)]
    Malformed(BadResponse),
}

/// One (object, task) of a sample, as a walk reads it.
struct TaskTable<'t, 'a> {
    tables: &'t PolicyTables<'a>,
    object: usize,
    task: usize,
}

impl Choices for TaskTable<'_, '_> {
    type Error = BadResponse;

    #[inline]
    fn value(&self, state: usize, steps: usize) -> Result<f64, BadResponse> {
        let at = self.tables.layout.cell(self.object, self.task, steps, state);
        match self.tables.values.get(at) {
            Some(&v) if probability(v) => Ok(v),
            _ => Err(BadResponse("policy value outside [0, 1]")),
        }
    }

    #[inline]
    fn next(&self, state: usize, steps: usize) -> Result<u16, BadResponse> {
        let at = self.tables.layout.cell(self.object, self.task, steps, state);
        match self.tables.next.get(at) {
            Some(0) => Ok(u16::MAX),
            Some(&id) if usize::from(id) <= self.tables.layout.grasps => Ok(id - 1),
            _ => Err(BadResponse("policy table names a grasp outside the taxonomy")),
        }
    }

    #[inline]
    fn probability(&self, from: usize, to: usize) -> Result<f64, BadResponse> {
        let n = self.tables.layout.grasps;
        match self.tables.probabilities.get((self.object * n + from) * n + to) {
            Some(&p) if probability(p) => Ok(p),
            _ => Err(BadResponse("step probability outside [0, 1]")),
        }
    }
}
