//! What a model folds and why it can refuse: one trial ([`Outcome`]), counts of trials
//! ([`Observed`]), the catalog size they are checked against, and the errors of
//! building a model and of folding into it. Apart from the model itself so the
//! model's file stays its counts and probabilities.

use crate::objects::ObjectId;
use crate::taxonomy::GraspId;

/// One executed transition attempt and its result.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Outcome {
    /// The object class handled.
    pub object: ObjectId,
    /// Grasp before the attempt.
    pub from: GraspId,
    /// Grasp aimed at.
    pub to: GraspId,
    /// True when `to` was reached.
    pub success: bool,
}

/// Why a model could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The prior weight is not a finite number in (0, 1e9].
    #[error("prior weight {0} is not a finite number in (0, 1e9]")]
    PriorWeight(f64),
    /// The category probabilities are not ordered 0 <= complex <= simple <= 1.
    #[error(
        "category probabilities simple {simple}, complex {complex} must satisfy 0 <= complex <= simple <= 1"
    )]
    CategoryProbabilities {
        /// Given for simple.
        simple: f64,
        /// Given for complex.
        complex: f64,
    },
    /// The expert table's size is not the taxonomy's.
    #[error("the prior table has {table} grasps but the taxonomy has {taxonomy}")]
    TableSize {
        /// Grasps in the table.
        table: usize,
        /// Grasps in the taxonomy.
        taxonomy: usize,
    },
    /// The pools do not name every object once.
    #[error("pools name {given} objects but the model has {objects}: give each object's pool")]
    Pools {
        /// Objects in the model.
        objects: usize,
        /// Pools given.
        given: usize,
    },
    /// The pool strength is not a finite number above 0.
    #[error("pool strength {0} is not a finite number above 0")]
    PoolStrength(f64),
}

/// Why an outcome or observed counts could not be folded into the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FoldError {
    /// The object is not in the model.
    #[error("object {0} is not a known object")]
    Object(ObjectId),
    /// The object is retired: its history is kept, it learns no more.
    #[error("object {0} is retired: its history is kept, it learns no more")]
    Retired(ObjectId),
    /// The grasp before the attempt is outside the taxonomy.
    #[error("from grasp {0} is not in the taxonomy")]
    From(GraspId),
    /// The grasp aimed at is outside the taxonomy.
    #[error("to grasp {0} is not in the taxonomy")]
    To(GraspId),
    /// The object cannot be held in the grasp before the attempt (Fig. 4.6).
    #[error(
        "from grasp {grasp} is not a grasp object {object} can be held in (its class's compatible grasps, Fig. 4.6)"
    )]
    FromNotHeld {
        /// The object.
        object: ObjectId,
        /// The grasp given.
        grasp: GraspId,
    },
    /// The object cannot be held in the grasp aimed at (Fig. 4.6).
    #[error(
        "to grasp {grasp} is not a grasp object {object} can be held in (its class's compatible grasps, Fig. 4.6)"
    )]
    ToNotHeld {
        /// The object.
        object: ObjectId,
        /// The grasp given.
        grasp: GraspId,
    },
    /// From and to are the same grasp: staying is not a trial.
    #[error("from and to are both grasp {0}: staying is not a transition")]
    SameGrasp(GraspId),
    /// More successes than attempts.
    #[error("{successes} successes out of {attempts} attempts")]
    Counts {
        /// Attempts given.
        attempts: u64,
        /// Successes given.
        successes: u64,
    },
    /// The hand offers no such action sequence for the transition.
    #[error("the hand offers no such action sequence for {from}->{to}")]
    Sequence {
        /// Grasp before.
        from: GraspId,
        /// Grasp aimed at.
        to: GraspId,
    },
    /// The transition has no candidate action sequence of that index.
    #[error(
        "transition {from}->{to} has {candidates} candidate action sequences; there is no candidate {candidate}"
    )]
    Candidate {
        /// Grasp before.
        from: GraspId,
        /// Grasp aimed at.
        to: GraspId,
        /// The index given.
        candidate: usize,
        /// How many the hand offers.
        candidates: usize,
    },
    /// The pose class before the attempt is not one of the object's (numbered from 1,
    /// as requests name them).
    #[error("from pose {} is not one of this object's pose classes", .0 + 1)]
    FromPose(usize),
    /// The pose class aimed at is not one of the object's.
    #[error("to pose {} is not one of this object's pose classes", .0 + 1)]
    ToPose(usize),
    /// A rotation names no pose class or the same one twice: staying is not a trial.
    #[error("from and to are both {grasp}@{}: a trial changes the grasp or the pose class", .pose + 1)]
    SamePose {
        /// The grasp.
        grasp: GraspId,
        /// The pose class (0-based).
        pose: usize,
    },
    /// A trial that changes both the grasp and the pose class (one transition of the
    /// augmented model changes one of them).
    #[error(
        "from {from}@{} to {to}@{} changes both the grasp and the pose class; one transition changes one of them",
        .from_pose + 1, .to_pose + 1
    )]
    GraspAndPose {
        /// Grasp before.
        from: GraspId,
        /// Its pose class (0-based).
        from_pose: usize,
        /// Grasp aimed at.
        to: GraspId,
        /// Its pose class (0-based).
        to_pose: usize,
    },
    /// A rotation needs both pose classes named.
    #[error("from and to are both grasp {0}: a rotation names the pose class before and after (GRASP@POSE)")]
    RotationPoses(GraspId),
}

/// How many grasp types and object classes a planner (or a daemon) has: what a request
/// is checked against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CatalogSize {
    /// Grasp types in the taxonomy.
    pub grasps: usize,
    /// Object classes.
    pub objects: usize,
}

impl Outcome {
    /// Checks the outcome against a catalog's size: what folding it would refuse.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let size = CatalogSize { grasps: 33, objects: 9 };
    /// let trial = Outcome { object: ObjectId(8), from: grasp_id!(9), to: grasp_id!(9), success: true };
    /// assert_eq!(trial.check(size), Err(FoldError::SameGrasp(grasp_id!(9))));
    /// ```
    pub fn check(&self, size: CatalogSize) -> Result<(), FoldError> {
        Observed {
            object: self.object,
            from: self.from,
            to: self.to,
            attempts: 1,
            successes: u64::from(self.success),
        }
        .check(size)
    }
}

/// Counts observed on one transition: attempts and how many succeeded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Observed {
    /// The object class.
    pub object: ObjectId,
    /// Grasp before the attempts.
    pub from: GraspId,
    /// Grasp aimed at.
    pub to: GraspId,
    /// Attempts.
    pub attempts: u64,
    /// Of those, successes (at most `attempts`).
    pub successes: u64,
}

impl Observed {
    /// Checks the counts against a catalog's size: what folding them would refuse.
    pub fn check(&self, size: CatalogSize) -> Result<(), FoldError> {
        if self.object.index() >= size.objects {
            return Err(FoldError::Object(self.object));
        }
        if self.from.index() >= size.grasps {
            return Err(FoldError::From(self.from));
        }
        if self.to.index() >= size.grasps {
            return Err(FoldError::To(self.to));
        }
        if self.from == self.to {
            return Err(FoldError::SameGrasp(self.from));
        }
        if self.successes > self.attempts {
            return Err(FoldError::Counts {
                attempts: self.attempts,
                successes: self.successes,
            });
        }
        Ok(())
    }
}
