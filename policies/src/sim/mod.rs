//! Simulations for the learning experiments (section 5.1): a human teacher and a robot
//! whose hand differs from the prior. They drive `inhand experiment` and the tests that
//! reproduce the seed's observations; no part of the planner depends on them.
//!
//! Seeded randomness only (`rand` with explicit seeds): experiments replay exactly.

mod robot;
mod teacher;
mod walk;

pub use robot::{SimulatedRobot, TrialPoint, TrialRun, TrialStrategy, learn_from_trials};
pub use teacher::{
    LearningPoint, MAX_DEMONSTRATION_STEPS, Observe, Selection, TEACHER_NOISE_VARIANCE, Teacher,
    TeacherBehaviour, TeacherSession, learn_from_teacher,
};
pub use walk::sampled_walk_frequency;
