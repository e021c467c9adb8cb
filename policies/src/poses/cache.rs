//! What a server keeps to answer posed plans: every object's augmented model, shared
//! and versioned so a new generation copies only the object an outcome changed, and a
//! bounded cache of solved tasks in storage made at set-up, so neither a lookup nor
//! the first query of a task allocates.

use super::classes::PoseCatalog;
use super::model::{PosedError, PosedModel, PosedTask};
use super::prepared::TaskKey;
use super::request::PosedRequest;
use super::rotations::{Rotation, RotationOutcome};
use crate::hand::HandProfile;
use crate::model::FoldError;
use crate::objects::ObjectId;
use crate::planner::Planner;
use crate::taxonomy::GraspId;
use std::sync::Arc;

/// Every object class's augmented model, each behind an `Arc` with a version that
/// changes whenever the model does (versions are never reused, so a task solved on a
/// model is known stale by its version alone).
#[derive(Clone, Debug)]
pub struct PosedModels {
    models: Vec<Arc<PosedModel>>,
    versions: Vec<u64>,
    next_version: u64,
    poses: Arc<PoseCatalog>,
    hand: Arc<HandProfile>,
}

impl PosedModels {
    /// The models of every object class of `planner`, for `hand`, with `poses`.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let hand = HandProfile::default_hand(planner.taxonomy());
    /// let models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// assert_eq!(models.get(pen).unwrap().0.states(), 33 * 6);
    /// ```
    pub fn build(planner: &Planner, poses: PoseCatalog, hand: HandProfile) -> PosedModels {
        let objects = planner.objects().object_count();
        let models = (0..objects)
            .map(|o| {
                let object = ObjectId(o as u32);
                Arc::new(PosedModel::build(planner, object, poses.of(object), &hand))
            })
            .collect();
        PosedModels {
            models,
            versions: (1..=objects as u64).collect(),
            next_version: objects as u64 + 1,
            poses: Arc::new(poses),
            hand: Arc::new(hand),
        }
    }

    /// The model of `object` and its version.
    pub fn get(&self, object: ObjectId) -> Option<(&PosedModel, u64)> {
        let i = object.index();
        Some((self.models.get(i)?.as_ref(), self.versions[i]))
    }

    /// Every object class's model, in object order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &PosedModel> + '_ {
        self.models.iter().map(|m| m.as_ref())
    }

    /// The pose classes.
    pub fn poses(&self) -> &PoseCatalog {
        &self.poses
    }

    /// The most states of any object's model (what a task cache is sized for).
    pub fn max_states(&self) -> usize {
        self.models.iter().map(|m| m.states()).max().unwrap_or(0)
    }

    /// Bytes the models hold on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.models.iter().map(|m| m.heap_bytes()).sum()
    }

    fn bump(&mut self, i: usize) {
        self.versions[i] = self.next_version;
        self.next_version += 1;
    }

    /// Follows `planner` after outcomes of `object` from grasp `from`: that object's
    /// model is copied (if another generation still holds it) and its rows out of
    /// `from` updated ([`PosedModel::update_from`]); its version changes.
    pub fn follow_outcome(&mut self, planner: &Planner, object: ObjectId, from: GraspId) {
        let i = object.index();
        if let Some(model) = self.models.get_mut(i) {
            Arc::make_mut(model).update_from(planner, from);
            self.bump(i);
        }
    }

    /// [`PosedModels::follow_outcome`] for only the transitions `from -> to` of `tos`
    /// (ascending; [`PosedModel::update_cells`]): what a batch of trials of `object`
    /// from `from` changed.
    pub fn follow_outcomes(
        &mut self,
        planner: &Planner,
        object: ObjectId,
        from: GraspId,
        tos: impl IntoIterator<Item = GraspId, IntoIter: Clone>,
    ) {
        let i = object.index();
        if let Some(model) = self.models.get_mut(i) {
            Arc::make_mut(model).update_cells(planner, from, tos);
            self.bump(i);
        }
    }

    /// Builds every object's model again from `planner` (after an import, which can
    /// change any grasp transition), keeping the rotations learned; every version
    /// changes.
    pub fn rebuild(&mut self, planner: &Planner) {
        for i in 0..self.models.len() {
            let object = ObjectId(i as u32);
            let mut model = PosedModel::build(planner, object, self.poses.of(object), &self.hand);
            model.keep_rotations_of(&self.models[i]);
            self.models[i] = Arc::new(model);
            self.bump(i);
        }
    }

    /// Checks a rotation outcome: what [`PosedModels::fold_rotation`] would refuse.
    ///
    /// # Real-time
    /// No allocation.
    pub fn check_rotation(&self, outcome: &RotationOutcome) -> Result<(), FoldError> {
        self.models
            .get(outcome.object.index())
            .ok_or(FoldError::Object(outcome.object))?
            .check_rotation(outcome.rotation)
    }

    /// Folds one rotation trial into its object's model (copied if another generation
    /// still holds it); its version changes.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let hand = HandProfile::default_hand(planner.taxonomy());
    /// let mut models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let (_, version) = models.get(pen).unwrap();
    /// let rotation = Rotation { grasp: grasp_id!(14), from: 0, to: 1 };
    /// models.fold_rotation(RotationOutcome { object: pen, rotation, success: false }).unwrap();
    /// assert_ne!(models.get(pen).unwrap().1, version);
    /// assert_eq!(models.rotation_trials().collect::<Vec<_>>(), [(pen, rotation, 1, 0)]);
    /// ```
    pub fn fold_rotation(&mut self, outcome: RotationOutcome) -> Result<(), FoldError> {
        let success = u64::from(outcome.success);
        self.add_rotation_trials(outcome.object, outcome.rotation, 1, success)
    }

    /// Adds trials of a rotation of `object` (a replay of the log or a snapshot's
    /// counts); its version changes.
    pub fn add_rotation_trials(
        &mut self,
        object: ObjectId,
        rotation: Rotation,
        attempts: u64,
        successes: u64,
    ) -> Result<(), FoldError> {
        let i = object.index();
        let model = self.models.get_mut(i).ok_or(FoldError::Object(object))?;
        model.check_rotation(rotation)?;
        Arc::make_mut(model).add_rotation_trials(rotation, attempts, successes)?;
        self.bump(i);
        Ok(())
    }

    /// Every rotation tried, by object, with attempts and successes.
    pub fn rotation_trials(&self) -> impl Iterator<Item = (ObjectId, Rotation, u64, u64)> + '_ {
        self.models.iter().enumerate().flat_map(|(i, m)| {
            m.rotation_trials()
                .map(move |(r, a, s)| (ObjectId(i as u32), r, a, s))
        })
    }
}

#[derive(Clone, Debug)]
struct Slot {
    key: Option<TaskKey>,
    used: u64,
    task: PosedTask,
}

/// Up to `capacity` solved tasks, least recently used replaced first, and one more
/// table for replans (something avoided: solved each time, never kept). Storage is
/// made at set-up, sized for the largest model and any horizon.
#[derive(Clone, Debug)]
pub struct PosedTaskCache {
    slots: Vec<Slot>,
    replan: PosedTask,
    tick: u64,
    solves: u64,
    hits: u64,
}

impl PosedTaskCache {
    /// Room for `capacity` tasks (at least 1) of models of up to `max_states` states:
    /// about 11 x 33 x `max_states` bytes each (288 KB at 792 states). Allocates:
    /// set-up only.
    pub fn new(capacity: usize, max_states: usize) -> PosedTaskCache {
        let table = || PosedTask::with_capacity(max_states + 1, crate::solver::MAX_HORIZON);
        PosedTaskCache {
            slots: (0..capacity.max(1))
                .map(|_| Slot {
                    key: None,
                    used: 0,
                    task: table(),
                })
                .collect(),
            replan: table(),
            tick: 0,
            solves: 0,
            hits: 0,
        }
    }

    /// The solved task `request` asks of `model` (version `version`), solving it into
    /// the least recently used slot on its first query, or, when the request avoids
    /// anything, into the replan table. The request must have passed
    /// [`PosedRequest::check`].
    ///
    /// # Real-time
    /// No allocation or locking: a lookup is a scan of the slots; a first query is one
    /// solve (at most 0.87 ms at 792 states, BENCHMARKS.md) over storage made at set-up.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), HandProfile::default_hand(planner.taxonomy()));
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let (model, version) = models.get(pen).unwrap();
    /// let mut cache = PosedTaskCache::new(4, models.max_states());
    /// let request = PosedRequest::new(PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), None, None);
    /// let start = request.start(model.poses().default_pose());
    /// let first = cache.task(model, version, &request, 9).unwrap().walk(model, start);
    /// let again = cache.task(model, version, &request, 9).unwrap().walk(model, start);
    /// assert_eq!((first, cache.solves(), cache.hits()), (again, 1, 1));
    /// ```
    pub fn task(
        &mut self,
        model: &PosedModel,
        version: u64,
        request: &PosedRequest<'_>,
        default_horizon: usize,
    ) -> Result<&PosedTask, PosedError> {
        let horizon = request.horizon_or(default_horizon);
        let avoid = request.avoid();
        let to = request.grasps.to;
        self.tick += 1;
        if !avoid.is_empty() {
            self.solves += 1;
            model.solve_into(to, request.to_pose, horizon, &avoid, &mut self.replan)?;
            return Ok(&self.replan);
        }
        let key = TaskKey {
            object: model.object(),
            version,
            to,
            pose: request.to_pose,
            horizon,
        };
        let at = match self.slots.iter().position(|s| s.key == Some(key)) {
            Some(at) => {
                self.hits += 1;
                at
            }
            None => {
                let at = (0..self.slots.len())
                    .min_by_key(|&i| (self.slots[i].key.is_some(), self.slots[i].used))
                    .unwrap_or(0);
                let slot = &mut self.slots[at];
                slot.key = None;
                self.solves += 1;
                model.solve_into(to, request.to_pose, horizon, &avoid, &mut slot.task)?;
                slot.key = Some(key);
                at
            }
        };
        let slot = &mut self.slots[at];
        slot.used = self.tick;
        Ok(&slot.task)
    }

    /// Tasks solved (first queries and replans).
    pub fn solves(&self) -> u64 {
        self.solves
    }

    /// Queries answered from a task solved before.
    pub fn hits(&self) -> u64 {
        self.hits
    }

    /// Tasks it keeps at most.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Outcome, PlanRequest};

    #[test]
    fn a_full_cache_replaces_the_least_recently_used_and_a_new_version_solves_again() {
        let mut planner = Planner::shipped();
        let hand = HandProfile::default_hand(planner.taxonomy());
        let mut models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
        let pen = planner.objects().resolve("pen").unwrap();
        let mut cache = PosedTaskCache::new(2, models.max_states());
        let ask = |to: u8| {
            PosedRequest::new(
                PlanRequest::new(pen, grasp_id!(8), GraspId::new(to).unwrap()),
                None,
                None,
            )
        };
        let (model, v) = models.get(pen).unwrap();
        for to in [15, 14, 15, 6, 15] {
            cache.task(model, v, &ask(to), 9).unwrap();
        }
        // 15 and 14 solved, 15 hit, 6 replaced 14 (least recently used), 15 hit.
        assert_eq!((cache.solves(), cache.hits()), (3, 2));
        cache.task(model, v, &ask(14), 9).unwrap();
        assert_eq!(cache.solves(), 4, "14 was replaced");

        let start = ask(15).start(model.poses().default_pose());
        let before = cache.task(model, v, &ask(15), 9).unwrap().walk(model, start);
        let second = model.state(usize::from(before.states()[1])).unwrap();
        assert_eq!(second.pose, start.pose, "the pen's best plan keeps its pose");
        for _ in 0..20 {
            let outcome = Outcome {
                object: pen,
                from: grasp_id!(8),
                to: second.grasp,
                success: false,
            };
            planner.fold_outcome(outcome).unwrap();
        }
        models.follow_outcome(&planner, pen, grasp_id!(8));
        let (model, v2) = models.get(pen).unwrap();
        assert_ne!(v, v2);
        let solves = cache.solves();
        let after = cache.task(model, v2, &ask(15), 9).unwrap().walk(model, start);
        assert_eq!(cache.solves(), solves + 1, "a new version is solved again");
        let fresh = model.solve(grasp_id!(15), None, 9).unwrap().walk(model, start);
        assert_eq!(after, fresh);
        // The failed transition is left for an equally likely one (ties abound in the
        // prior) or a worse one.
        assert_ne!(after.states()[1], before.states()[1], "{before:?} {after:?}");
        assert!(after.probability() <= before.probability());
    }
}
