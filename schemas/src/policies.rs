//! `P/policies`: every generation's policy tables, published by the daemon as one
//! read-only sample, read in place by clients: a plan without a round trip.
//!
//! A sample is a [`WirePoliciesHeader`] (the iceoryx2 user header) and a slice of
//! `u64` words holding four arrays, at the word offsets the header gives:
//!
//! | array | element | index | count |
//! |---|---|---|---|
//! | probabilities | `f64` | `(object * n + from) * n + to` | objects x n x n |
//! | values | `f64` | `((object * n + task) * (horizon + 1) + steps) * n + state` | objects x n x (horizon + 1) x n |
//! | next | `u16` | as values | the same, padded to whole words |
//! | actions | `[u8; 4]` | as probabilities | objects x n x n, padded to whole words |
//!
//! `actions` holds each transition's named action sequence: its action codes
//! (PROTOCOL.md "Actions"), then zeros; what a plan step carries.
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
//! at horizon 9 takes 1.10 MB instead of the 6 MB of fixed arrays at the contract's
//! maxima; plain `u64` words, so any language maps them as arrays of doubles and
//! 16-bit integers.

use crate::codes::{GRASPS, MAX_OBJECTS, SCHEMA_VERSION};
use crate::rejection::{BadResponse, probability};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    CatalogSize, Choices, GraspId, MAX_HORIZON, MAX_SEQUENCE_ACTIONS, ObjectId, Plan, PlanError, PlanRequest,
    Planner, ProbMatrix,
};

/// Appended to the prefix: `P/policies`.
pub const POLICIES_SUFFIX: &str = "policies";

/// The user header of a `P/policies` sample: what the tables are of, and where each
/// array starts in the sample's words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PoliciesHeader.v2")]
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
    /// Word offset of the named action sequences (v2).
    pub actions_at: u64,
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
    /// assert_eq!(layout.words(), 9_801 + 98_010 + 24_503 + 4_901);
    /// assert!(PoliciesLayout::new(CatalogSize { grasps: 33, objects: 33 }, 9).is_none());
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
        let expected = [
            layout.words(),
            0,
            layout.values_at(),
            layout.next_at(),
            layout.actions_at(),
        ];
        let given = [
            header.words,
            header.probabilities_at,
            header.values_at,
            header.next_at,
            header.actions_at,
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

    /// Word offset of the named action sequences.
    pub fn actions_at(&self) -> usize {
        self.next_at() + self.cells().div_ceil(4)
    }

    /// Entries of the actions (one per transition, as the probabilities).
    fn transitions(&self) -> usize {
        self.objects * self.grasps * self.grasps
    }

    /// Words in a sample.
    pub fn words(&self) -> usize {
        self.actions_at() + self.transitions().div_ceil(2)
    }

    /// Index of the value and next grasp of `state` toward `task` with `steps`
    /// transitions left.
    #[inline]
    fn cell(&self, object: usize, task: usize, steps: usize, state: usize) -> usize {
        ((object * self.grasps + task) * (self.horizon + 1) + steps) * self.grasps + state
    }
}

/// A generation's tables as a sample holds them, kept by the daemon's publisher
/// between generations: a new generation re-encodes only the tables it does not
/// share with the one encoded before (a fold re-solves a few tasks of one object),
/// then the whole image is copied into the loaned sample.
#[derive(Debug, Clone)]
pub struct TablesImage {
    layout: PoliciesLayout,
    words: Vec<u64>,
}

impl TablesImage {
    /// An image of `layout`'s size, every table still to be written (allocates;
    /// set-up only).
    pub fn new(layout: PoliciesLayout) -> TablesImage {
        TablesImage {
            layout,
            words: vec![0; layout.words()],
        }
    }

    /// Encodes `planner`'s tables. `since` is the planner of the last update (still
    /// alive, so a table it shares with `planner` is the same allocation, unchanged):
    /// only the tables it does not share are written, and every probability. `None`
    /// writes everything. Returns how many (object, task) tables were written, or
    /// `None`, writing nothing, when the planner's sizes are not the layout's.
    ///
    /// # Real-time
    /// No allocation: a pass over the tables that changed and the probabilities.
    ///
    /// ```
    /// use inhand_policies::*;
    /// use inhand_schemas::{PoliciesLayout, TablesImage};
    /// let mut planner = Planner::shipped();
    /// let layout = PoliciesLayout::new(planner.catalog_size(), planner.horizon()).unwrap();
    /// let mut image = TablesImage::new(layout);
    /// assert_eq!(image.update(&planner, None), Some(19 * 33));
    /// let before = planner.clone();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// planner.fold_outcomes(&[Outcome { object: pen, from: grasp_id!(8), to: grasp_id!(6), success: false }]).unwrap();
    /// let written = image.update(&planner, Some(&before)).unwrap();
    /// assert!(written > 0 && written < 33);
    /// ```
    pub fn update(&mut self, planner: &Planner, since: Option<&Planner>) -> Option<usize> {
        let layout = self.layout;
        let (n, m, h) = (layout.grasps, layout.objects, layout.horizon);
        if planner.catalog_size() != layout.size() || planner.policies().horizon() != h {
            return None;
        }
        let since = since.filter(|s| s.catalog_size() == layout.size() && s.policies().horizon() == h);
        let (probabilities, rest) = self.words.split_at_mut(layout.values_at());
        let (values, rest) = rest.split_at_mut(layout.cells());
        let (next, actions) = rest.split_at_mut(layout.actions_at() - layout.next_at());
        let probabilities: &mut [f64] = bytemuck::cast_slice_mut(probabilities);
        let values: &mut [f64] = bytemuck::cast_slice_mut(values);
        let next: &mut [u16] = &mut bytemuck::cast_slice_mut(next)[..layout.cells()];
        let actions: &mut [[u8; MAX_SEQUENCE_ACTIONS]] =
            &mut bytemuck::cast_slice_mut(actions)[..layout.transitions()];
        for object in 0..m {
            let at = object * n * n;
            let id = ObjectId(object as u32);
            let row = planner.model().matrix(id);
            match row {
                Some(row) if row.len() == n * n => probabilities[at..at + n * n].copy_from_slice(row),
                _ => probabilities[at..at + n * n].fill(0.0),
            }
            for (k, slot) in actions[at..at + n * n].iter_mut().enumerate() {
                *slot = planner.model().named_sequence_at(id, k / n, k % n).padded();
            }
        }
        let mut written = 0;
        for object in 0..m {
            let id = ObjectId(object as u32);
            for task in 0..n {
                if since.is_some_and(|s| planner.policies().shares_table(s.policies(), id, task)) {
                    continue;
                }
                written += 1;
                let table = planner.policies().table(id, task);
                for steps in 0..=h {
                    let at = layout.cell(object, task, steps, 0);
                    let (v, c) =
                        table.map_or((&[][..], &[][..]), |t| (t.values_at(steps), t.choices_at(steps)));
                    if v.len() == n && c.len() == n {
                        values[at..at + n].copy_from_slice(v);
                        for (slot, &choice) in next[at..at + n].iter_mut().zip(c) {
                            // Grasp ids on the wire; u16::MAX (none) and anything else
                            // out of range become 0.
                            *slot = if usize::from(choice) < n { choice + 1 } else { 0 };
                        }
                    } else {
                        values[at..at + n].fill(0.0);
                        next[at..at + n].fill(0);
                    }
                }
            }
        }
        Some(written)
    }

    /// The header of a sample of this image.
    pub fn header(&self, stamp: PoliciesStamp) -> WirePoliciesHeader {
        let layout = self.layout;
        WirePoliciesHeader {
            version: SCHEMA_VERSION,
            grasps: layout.grasps as u32,
            objects: layout.objects as u32,
            horizon: layout.horizon as u32,
            generation: stamp.generation,
            fingerprint: stamp.fingerprint,
            catalog_fingerprint: stamp.catalog_fingerprint,
            published_unix_ns: stamp.published_unix_ns,
            words: layout.words() as u64,
            probabilities_at: 0,
            values_at: layout.values_at() as u64,
            next_at: layout.next_at() as u64,
            actions_at: layout.actions_at() as u64,
        }
    }

    /// Copies the image into a loaned sample's words (made whole by
    /// [`crate::sample::publish_slice`]); false, writing nothing, when the sizes differ.
    ///
    /// # Real-time
    /// No allocation: one copy.
    pub fn write_to(&self, words: &mut [u64]) -> bool {
        if words.len() != self.words.len() {
            return false;
        }
        words.copy_from_slice(&self.words);
        true
    }

    /// The image's words, as a sample holds them.
    pub fn words(&self) -> &[u64] {
        &self.words
    }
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
    actions: &'a [[u8; MAX_SEQUENCE_ACTIONS]],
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
    #[inline]
    pub fn checked(
        layout: PoliciesLayout,
        header: &'a WirePoliciesHeader,
        words: &'a [u64],
    ) -> PolicyTables<'a> {
        let words = &words[..layout.words().min(words.len())];
        let (probabilities, rest) = words.split_at(layout.values_at().min(words.len()));
        let (values, rest) = rest.split_at(layout.cells().min(rest.len()));
        let (next, actions) = rest.split_at((layout.actions_at() - layout.next_at()).min(rest.len()));
        PolicyTables {
            layout,
            header,
            probabilities: bytemuck::cast_slice(probabilities),
            values: bytemuck::cast_slice(values),
            next: bytemuck::cast_slice(next),
            actions: bytemuck::cast_slice(actions),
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
    #[inline]
    pub fn plan(&self, object: ObjectId, from: GraspId, to: GraspId) -> Result<Plan, PlanLookupError> {
        PlanRequest::new(object, from, to)
            .check(self.size(), 0)
            .map_err(PlanLookupError::Refused)?;
        let table = TaskTable {
            tables: self,
            object: object.index(),
            task: to.index(),
        };
        let mut plan = inhand_policies::walk_choices(&table, from.index(), to.index(), self.layout.horizon)
            .map_err(PlanLookupError::Malformed)?;
        // Each step's named actions, checked as a response's are.
        let n = self.layout.grasps;
        for k in 0..plan.transitions() {
            let (i, j) = (usize::from(plan.states()[k]), usize::from(plan.states()[k + 1]));
            let codes =
                self.actions
                    .get((object.index() * n + i) * n + j)
                    .ok_or(PlanLookupError::Malformed(BadResponse(
                        "policy tables shorter than their header",
                    )))?;
            let sequence = crate::endpoint::plan::read_actions(codes).map_err(PlanLookupError::Malformed)?;
            plan.set_step_actions(k, sequence);
        }
        Ok(plan)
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

    /// The object's success probabilities as the core's solver takes them: what a
    /// client solves a constrained query over in process
    /// ([`inhand_policies::plan_constrained`]), answering what the daemon would for
    /// this generation. `None` for an object outside the catalog.
    pub fn matrix(&self, object: ObjectId) -> Option<ProbMatrix<'a>> {
        let n = self.layout.grasps;
        let at = object.index().checked_mul(n * n)?;
        ProbMatrix::new(n, self.probabilities.get(at..at + n * n)?)
    }

    /// The arrays as they lie in the sample (see the module's table for indexing).
    pub fn arrays(&self) -> (&'a [f64], &'a [f64], &'a [u16]) {
        (self.probabilities, self.values, self.next)
    }

    /// The named action sequences as they lie in the sample, indexed as the
    /// probabilities.
    pub fn actions(&self) -> &'a [[u8; MAX_SEQUENCE_ACTIONS]] {
        self.actions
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

/// The layouts of this module's payloads ([`crate::layout`]).
pub fn layouts() -> Vec<crate::layout::TypeLayout> {
    vec![crate::wire_layout!(WirePoliciesHeader {
        version,
        grasps,
        objects,
        horizon,
        generation,
        fingerprint,
        catalog_fingerprint,
        published_unix_ns,
        words,
        probabilities_at,
        values_at,
        next_at,
        actions_at
    })]
}
