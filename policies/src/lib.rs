//! # inhand-policies: the planning science of inhand
//!
//! Grasp-sequence planning for in-hand manipulation after U. Prieur's thesis: states
//! are the 33 Feix grasp types plus an absorbing failure state; per object (the
//! thesis's p_ijm; its class gives its feasible grasps, its prior and its pool) each
//! transition has a success probability; a finite-horizon MDP gives the most likely
//! grasp sequence to the task grasp and ranks candidate initial grasps.
//!
//! Why it is shaped this way:
//! - **Pure.** No I/O, threads or clock: data files are parsed from `&str` that the
//!   caller hands in, and the shipped data is embedded, so the daemon, the CLI and the
//!   tests all compute the same thing and replay is deterministic.
//! - **Precompute, then look up.** [`PolicySet`] solves every (object, task) by
//!   backward induction once; a plan query is a walk over stored choices. Constrained
//!   replans and k-best run on the fly over a [`Scratch`] reserved at set-up, so no
//!   query allocates.
//! - **One judge.** [`Planner`] checks a query with [`PlanRequest::check`] (and
//!   [`RankRequest::check`], [`Outcome::check`], [`Demonstration::check`]) before it
//!   answers, and answers with typed `Copy` errors that carry the field, the value and
//!   the reason. The checks are pure functions of a [`CatalogSize`], so a client judges
//!   a daemon's refusal the same way.
//! - **Ids that cannot be wrong.** [`GraspId`] is made only for 1-33 ([`GraspId::new`],
//!   [`grasp_id!`] at compile time); [`Plan::grasps`] reads a plan as grasp ids. Names
//!   typed by a person are matched by one rule ([`slugify`], [`grasp_key`],
//!   [`object_key`]).
//! - **One algorithm per file.** The solver is [`ValueTable`] (backward induction,
//!   `solver/backward_induction.rs`), [`plan_constrained`] (`solver/constrained.rs`)
//!   and [`k_best`] (`solver/k_best.rs`); the greedy walk of eq. 4.23 exists once
//!   (`learning::greedy_walk`), used by the planner, [`DemonstratedPolicy`] and the
//!   simulations.
//! - **The object is the unit; it pools with its class.** [`ObjectId`] names an
//!   object, [`ClassId`] a class. [`Planner`]'s model gives each object its own
//!   probabilities, shrunk toward its class's evidence (its own trials left out) with
//!   a bounded strength k ([`PlannerConfig::pool_strength`], [`pooled_probability`]):
//!   `q = (ha p + S - s) / (ha + A - a)`, `p_object = (k q + s) / (k + a)`, with S, A
//!   the class's successes and attempts and s, a the object's. The class's evidence
//!   weighs like k of the object's trials, so a new or rarely tried object plans from
//!   its class and its own evidence takes over as it grows (`pooling.rs` says why;
//!   `docs/learning.md` measures it against per class only and per object alone).
//! - **What a controller does not need is optional.** The simulated teacher and robot
//!   ([`sim`], with `rand`) and the key-grasp analysis (with `nalgebra`) are the
//!   default features `sim` and `key-grasps`; the client library builds without them.
//!
//! ```
//! use inhand_policies::*;
//! let planner = Planner::shipped();
//! let pen = planner.objects().resolve("test tube").unwrap();
//! let plan = planner.plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), &mut planner.scratch()).unwrap();
//! assert!((plan.probability() - 0.8f64.powi(4)).abs() < 1e-12); // the seed's pipette plan
//! ```

#![warn(missing_docs)]

/// A [`GraspId`] from a literal id, checked when compiling: `grasp_id!(8)` is grasp 8,
/// `grasp_id!(0)` and `grasp_id!(34)` do not compile. For ids known only at run time,
/// use [`GraspId::new`].
///
/// ```
/// assert_eq!(inhand_policies::grasp_id!(15).get(), 15);
/// ```
///
/// ```compile_fail
/// let _ = inhand_policies::grasp_id!(34);
/// ```
#[macro_export]
macro_rules! grasp_id {
    ($id:expr) => {
        const {
            match $crate::GraspId::new($id) {
                Ok(g) => g,
                Err(_) => panic!("grasp ids are 1 to 33"),
            }
        }
    };
}

mod actions;
mod cells;
mod cloud;
mod demonstrations;
mod fnv;
mod graph;
mod hand;
#[cfg(feature = "key-grasps")]
mod keygrasps;
mod learning;
mod limits;
mod model;
mod names;
mod objects;
mod plan;
mod planner;
mod policy;
mod pooling;
mod poses;
mod prior;
mod rank;
mod request;
#[cfg(feature = "sim")]
pub mod sim;
mod solver;
mod taxonomy;
mod trials;

pub use actions::{
    Action, ActionLibrary, ActionLibraryError, ActionSequence, ActionSequenceError, HAND_PARTS,
    MAX_CANDIDATE_SEQUENCES, MAX_SEQUENCE_ACTIONS, SHIPPED_ACTIONS, TransitionActions, UnknownAction,
    category_of_shortest, derive_sequences,
};
pub use cloud::{
    CloudError, CylinderFit, FitMethod, MAX_CLOUD_POINTS, MIN_CLOUD_POINTS, MIN_SPAN_MM, check_cloud,
    cloud_span,
};
pub use demonstrations::{
    DemonstratedCount, Demonstration, DemonstrationCounts, DemonstrationError, check_sequence,
};
pub use graph::{GraphStyle, transition_graph_dot};
pub use hand::{DEFAULT_MAX_ACTIONS, HandError, HandPrior, HandProfile, MissingParts, SHIPPED_HANDS};
#[cfg(feature = "key-grasps")]
pub use keygrasps::{KeyGraspScore, key_grasps};
pub use learning::{
    DEFAULT_POLICY_PRIOR_WEIGHT, DemonstratedPolicy, bhattacharyya_distance, euclidean_distance,
};
pub use model::{
    CatalogSize, DEFAULT_PRIOR_WEIGHT, Fnv1a, FoldError, ModelError, Observed, Outcome, TransitionModel,
    eq_4_19,
};
pub use names::{GraspKey, grasp_key, object_key, slugify};
pub use objects::{
    CatalogError, ClassId, Classification, ClassifyError, Gaussian, KnownObject, MAX_OBJECT_CLASSES,
    MAX_OBJECT_NAME, ObjectCatalog, ObjectChangeError, ObjectClass, ObjectId, Registered, SHIPPED_OBJECTS,
    UnknownObject, check_cylinder,
};
pub use plan::{Plan, Step};
pub use planner::{NoSuchSequence, Planner, PlannerBuildError, PlannerConfig};
pub use policy::PolicySet;
pub use pooling::{ClassPool, DEFAULT_POOL_STRENGTH, MAX_FITTED_STRENGTH, Tries, pooled_probability};
pub use poses::{
    Avoid, PoseCatalog, PoseKind, PoseSet, PosedAlternativesScratch, PosedError, PosedModel, PosedModels,
    PosedPlan, PosedRequest, PosedState, PosedTask, PosedTaskCache, PosesFileError, PreparedTasks, Rotation,
    RotationOutcome, SHIPPED_POSES, TaskKey, UnknownPose, rank_posed,
};
pub use prior::{
    Category, CategoryProbabilities, EXCLUDED_GRASPS, ExpertTable, HOOK_GRASPS, OVERRIDES, PairDerivation,
    PriorParseError, SHIPPED_PRIOR, SHIPPED_PRIOR_HEADER, derive_pair, derive_table, is_transfer_grasp,
};
pub use rank::{
    Candidate, DEFAULT_QUALITY_THRESHOLD, DEFAULT_QUALITY_WEIGHT, DEFAULT_RELEVANCE_THRESHOLD,
    MAX_CANDIDATES, MergeMethod, RankError, RankRequest, RankedCandidate, rank_candidates,
};
pub use request::{MAX_AVOIDED, MAX_EXCLUDED, PlanError, PlanRequest};
pub use solver::{
    CellChange, Choices, DEFAULT_HORIZON, Listed, MAX_ALTERNATIVES, MAX_HORIZON, MAX_PLAN_LEN, Mask,
    ProbMatrix, Query, Scratch, SolveError, Solved, Successors, TIE_TOLERANCE, ValueTable, k_best,
    plan_constrained, probability_tie, solve_constrained, walk_choices,
};
pub use taxonomy::{
    Grasp, GraspId, GraspIdError, GraspKind, Opposition, SHIPPED_TAXONOMY, State, Taxonomy, TaxonomyError,
    Thumb, UnknownGrasp, VirtualFinger, VirtualFingerError,
};
pub use trials::rank_trials;
