//! Simulations for the learning experiments (section 5.1): a human teacher, a robot
//! whose hand differs from the prior, and objects of one class that differ from each
//! other. They drive `inhand experiment` and the tests that
//! reproduce the seed's observations; no part of the planner depends on them.
//!
//! Seeded randomness only (`rand` with explicit seeds): experiments replay exactly.

mod pooling;
mod robot;
mod teacher;
mod walk;

pub use pooling::{PoolingPoint, PoolingRun, SimulatedObjects, learn_objects};
pub use robot::{SimulatedRobot, TrialPoint, TrialRun, TrialStrategy, learn_from_trials};
pub use teacher::{
    LearningPoint, MAX_DEMONSTRATION_STEPS, Observe, Selection, TEACHER_NOISE_VARIANCE, Teacher,
    TeacherBehaviour, TeacherSession, learn_from_teacher,
};
pub use walk::sampled_walk_frequency;
