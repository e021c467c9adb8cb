//! Solved posed tasks handed between two threads without allocating: a server's
//! request thread looks tasks up and lends the storage of its least recently used one
//! to the thread that solves a missing task, which hands it back solved. The tables
//! (about 288 KB each at 792 states) are made once, at set-up, and only move: no
//! allocation and no free on either side afterwards.

use super::model::{PosedModel, PosedTask};
use super::request::PosedRequest;
use crate::objects::ObjectId;
use crate::taxonomy::GraspId;

/// What a solved task answers: the object's model (and its version, so a task solved
/// on an older model never matches), the task grasp and pose, and the horizon. A
/// request that avoids anything has no key: its table is solved for it alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskKey {
    /// The object.
    pub object: ObjectId,
    /// Its model's version ([`super::PosedModels::get`]).
    pub version: u64,
    /// The task grasp.
    pub to: GraspId,
    /// The task pose (`None`: any pose).
    pub pose: Option<usize>,
    /// Steps.
    pub horizon: usize,
}

impl TaskKey {
    /// The key of what `request` asks of `model` (version `version`), or `None` when it
    /// avoids anything.
    ///
    /// # Real-time
    /// No allocation.
    pub fn of(
        model: &PosedModel,
        version: u64,
        request: &PosedRequest<'_>,
        default_horizon: usize,
    ) -> Option<TaskKey> {
        request.avoid().is_empty().then(|| TaskKey {
            object: model.object(),
            version,
            to: request.grasps.to,
            pose: request.to_pose,
            horizon: request.horizon_or(default_horizon),
        })
    }
}

#[derive(Clone, Debug)]
struct Slot {
    key: Option<TaskKey>,
    used: u64,
    /// `None` while lent.
    task: Option<Box<PosedTask>>,
}

/// Up to `capacity` solved tasks, least recently used lent first. There are as many
/// tables as slots, and a lent table leaves its slot empty, so a table handed back
/// always finds an empty slot.
///
/// ```
/// use inhand_policies::*;
/// let planner = Planner::shipped();
/// let models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), HandProfile::default_hand(planner.taxonomy()));
/// let pen = planner.objects().resolve("pen").unwrap();
/// let (model, version) = models.get(pen).unwrap();
/// let request = PosedRequest::new(PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), None, None);
/// let key = TaskKey::of(model, version, &request, 9).unwrap();
///
/// let mut prepared = PreparedTasks::new(2, models.max_states());
/// assert!(prepared.get(&key).is_none());
/// // The solving side fills a lent table and hands it back.
/// let mut table = prepared.lend().unwrap();
/// model.solve_into(key.to, key.pose, key.horizon, &request.avoid(), &mut table).unwrap();
/// prepared.give_back(Some(key), table);
/// let start = request.start(model.poses().default_pose());
/// let walk = prepared.get(&key).unwrap().walk(model, start);
/// assert_eq!(walk, model.solve(grasp_id!(15), None, 9).unwrap().walk(model, start));
/// ```
#[derive(Clone, Debug)]
pub struct PreparedTasks {
    slots: Vec<Slot>,
    tick: u64,
}

impl PreparedTasks {
    /// Room for `capacity` tasks (at least 1) of models of up to `max_states` states,
    /// about 11 x 33 x `max_states` bytes each. Allocates: set-up only.
    pub fn new(capacity: usize, max_states: usize) -> PreparedTasks {
        PreparedTasks {
            slots: (0..capacity.max(1))
                .map(|_| Slot {
                    key: None,
                    used: 0,
                    task: Some(Box::new(PosedTask::with_capacity(
                        max_states + 1,
                        crate::solver::MAX_HORIZON,
                    ))),
                })
                .collect(),
            tick: 0,
        }
    }

    /// The task solved for `key`, if it is here.
    ///
    /// # Real-time
    /// No allocation: a scan of the slots.
    pub fn get(&mut self, key: &TaskKey) -> Option<&PosedTask> {
        self.tick += 1;
        let tick = self.tick;
        let slot = self
            .slots
            .iter_mut()
            .find(|s| s.key.as_ref() == Some(key) && s.task.is_some())?;
        slot.used = tick;
        slot.task.as_deref()
    }

    /// Lends the table of the least recently used task (an empty one first), which
    /// leaves its slot empty; `None` when every table is lent.
    ///
    /// # Real-time
    /// No allocation: the table only moves.
    pub fn lend(&mut self) -> Option<Box<PosedTask>> {
        let slot = self
            .slots
            .iter_mut()
            .filter(|s| s.task.is_some())
            .min_by_key(|s| (s.key.is_some(), s.used))?;
        slot.key = None;
        slot.task.take()
    }

    /// Takes a lent table back, solved for `key` (`None`: it holds nothing usable),
    /// into an empty slot.
    ///
    /// # Real-time
    /// No allocation or free: the table only moves.
    pub fn give_back(&mut self, key: Option<TaskKey>, task: Box<PosedTask>) {
        self.tick += 1;
        if let Some(slot) = self.slots.iter_mut().find(|s| s.task.is_none()) {
            *slot = Slot {
                key,
                used: self.tick,
                task: Some(task),
            };
        }
    }

    /// Tasks it keeps at most.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// Tables lent and not handed back.
    pub fn lent(&self) -> usize {
        self.slots.iter().filter(|s| s.task.is_none()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{HandProfile, PlanRequest, Planner, PoseCatalog, PosedModels};

    #[test]
    fn lending_takes_the_least_recently_used_and_every_table_finds_its_way_back() {
        let planner = Planner::shipped();
        let models = PosedModels::build(
            &planner,
            PoseCatalog::shipped(planner.objects()),
            HandProfile::default_hand(planner.taxonomy()),
        );
        let pen = planner.objects().resolve("pen").unwrap();
        let (model, version) = models.get(pen).unwrap();
        let key = |to: u8| {
            let request = PosedRequest::new(
                PlanRequest::new(pen, crate::grasp_id!(8), GraspId::new(to).unwrap()),
                None,
                None,
            );
            TaskKey::of(model, version, &request, 9).unwrap()
        };
        let mut prepared = PreparedTasks::new(2, models.max_states());
        for to in [15, 14] {
            let table = prepared.lend().unwrap();
            prepared.give_back(Some(key(to)), table);
        }
        assert!(prepared.get(&key(15)).is_some());
        // 14 is now the least recently used: lent first, and its key is gone.
        let table = prepared.lend().unwrap();
        assert!(prepared.get(&key(14)).is_none());
        assert!(prepared.get(&key(15)).is_some());
        let second = prepared.lend().unwrap();
        assert_eq!((prepared.lend().is_none(), prepared.lent()), (true, 2));
        prepared.give_back(None, table);
        prepared.give_back(Some(key(6)), second);
        assert_eq!(prepared.lent(), 0);
        assert!(prepared.get(&key(6)).is_some() && prepared.get(&key(15)).is_none());
        let avoided = [crate::grasp_id!(6)];
        let avoiding = PosedRequest::new(
            PlanRequest {
                avoided: &avoided,
                ..PlanRequest::new(pen, crate::grasp_id!(8), crate::grasp_id!(15))
            },
            None,
            None,
        );
        assert_eq!(TaskKey::of(model, version, &avoiding, 9), None);
    }
}
