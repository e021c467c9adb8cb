//! Learning in-hand rotations: trials of a transition that keeps the grasp and turns
//! the object into another pose class, counted per (object, grasp, pose before, pose
//! after) and folded as grasp transitions are (eq. 4.19), over the rotation's prior
//! ([`PosedModel::build`]'s rule).
//!
//! A rotation the prior calls impossible (the hand offers no turn for it in that
//! grasp) can still be learned: its prior is 0 and its probability grows with its
//! successes; its plan steps name no actions, since the hand's library has none.

use super::model::PosedModel;
use super::trials::RotationTrials;
use crate::model::{FoldError, eq_4_19};
use crate::objects::ObjectId;
use crate::taxonomy::GraspId;

/// A rotation within one object's model: grasp kept, pose class `from` to `to`
/// (0-based indices into the object's pose classes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Rotation {
    /// The grasp held throughout.
    pub grasp: GraspId,
    /// The pose class before.
    pub from: usize,
    /// The pose class aimed at.
    pub to: usize,
}

/// One trial of a rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RotationOutcome {
    /// The object class.
    pub object: ObjectId,
    /// What was tried.
    pub rotation: Rotation,
    /// Whether the object reached the pose class aimed at.
    pub success: bool,
}

impl PosedModel {
    /// Checks a rotation against this model: what [`PosedModel::add_rotation_trials`]
    /// would refuse, in the order a request is read (grasp, then the poses).
    ///
    /// # Real-time
    /// No allocation.
    pub fn check_rotation(&self, rotation: Rotation) -> Result<(), FoldError> {
        let grasp = rotation.grasp;
        if grasp.index() >= self.grasps() {
            return Err(FoldError::From(grasp));
        }
        if self.held & (1 << grasp.index()) == 0 {
            return Err(FoldError::FromNotHeld {
                object: self.object(),
                grasp,
            });
        }
        let poses = self.poses().len();
        if rotation.from >= poses {
            return Err(FoldError::FromPose(rotation.from));
        }
        if rotation.to >= poses {
            return Err(FoldError::ToPose(rotation.to));
        }
        if rotation.from == rotation.to {
            return Err(FoldError::SamePose {
                grasp,
                pose: rotation.from,
            });
        }
        Ok(())
    }

    /// Adds trials of `rotation` (`successes` of `attempts`) and sets its probability
    /// to eq. 4.19 over its prior: what a robot's rotation outcomes teach, and how a
    /// replay of them rebuilds the model.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let poses = PoseCatalog::shipped(planner.objects());
    /// let hand = HandProfile::default_hand(planner.taxonomy());
    /// let mut model = PosedModel::build(&planner, pen, poses.of(pen), &hand);
    /// let along = poses.of(pen).parse("along+").unwrap();
    /// let across = poses.of(pen).parse("across+").unwrap();
    /// let turn = Rotation { grasp: grasp_id!(14), from: along, to: across };
    /// let (a, b) = (model.index(PosedState { grasp: grasp_id!(14), pose: along }),
    ///               model.index(PosedState { grasp: grasp_id!(14), pose: across }));
    /// assert_eq!(model.probability(a, b), 0.8); // one rotation: simple
    /// model.add_rotation_trials(turn, 10, 0).unwrap();
    /// assert_eq!(model.probability(a, b), eq_4_19(DEFAULT_PRIOR_WEIGHT, 0.8, 10, 0));
    /// assert_eq!(model.rotation_trials().collect::<Vec<_>>(), [(turn, 10, 0)]);
    /// ```
    pub fn add_rotation_trials(
        &mut self,
        rotation: Rotation,
        attempts: u64,
        successes: u64,
    ) -> Result<(), FoldError> {
        self.check_rotation(rotation)?;
        if successes > attempts {
            return Err(FoldError::Counts { attempts, successes });
        }
        let state = |pose| {
            self.index(super::PosedState {
                grasp: rotation.grasp,
                pose,
            })
        };
        let (from, to) = (state(rotation.from), state(rotation.to));
        let prior = self.probability(from, to);
        let trials = std::sync::Arc::make_mut(&mut self.learned)
            .entry((from as u16, to as u16))
            .or_insert(RotationTrials {
                prior,
                attempts: 0,
                successes: 0,
            });
        trials.attempts = trials.attempts.saturating_add(attempts);
        trials.successes = trials.successes.saturating_add(successes);
        let p = eq_4_19(self.prior_weight, trials.prior, trials.attempts, trials.successes);
        self.set_probability(from, to, p);
        Ok(())
    }

    /// Every rotation tried, with its attempts and successes, in state order.
    pub fn rotation_trials(&self) -> impl Iterator<Item = (Rotation, u64, u64)> + '_ {
        self.learned.iter().filter_map(|(&(from, to), t)| {
            let (a, b) = (self.state(usize::from(from))?, self.state(usize::from(to))?);
            let rotation = Rotation {
                grasp: a.grasp,
                from: a.pose,
                to: b.pose,
            };
            Some((rotation, t.attempts, t.successes))
        })
    }

    /// Takes over the rotations `before` learned (a model rebuilt after an import,
    /// which changes grasp transitions only).
    pub(super) fn keep_rotations_of(&mut self, before: &PosedModel) {
        for (rotation, attempts, successes) in before.rotation_trials() {
            // The same object and poses: checked when they were added.
            let _ = self.add_rotation_trials(rotation, attempts, successes);
        }
    }
}
