//! The planner: taxonomy, objects, prior, learned model and precomputed policies
//! behind one validated, typed query API (what the daemon and the CLI call). What it
//! learns from (folding trials, counting demonstrations, and the checks before) is in
//! `planner/learn.rs`.

use crate::actions::ActionLibrary;
use crate::demonstrations::DemonstrationCounts;
use crate::hand::HandProfile;
use crate::learning::{DEFAULT_POLICY_PRIOR_WEIGHT, DemonstratedChoices, DemonstratedPolicy, greedy_walk};
use crate::model::{CatalogSize, DEFAULT_PRIOR_WEIGHT, ModelError, TransitionModel};
use crate::objects::{ObjectCatalog, ObjectId};
use crate::plan::Plan;
use crate::policy::PolicySet;
use crate::prior::{CategoryProbabilities, ExpertTable};
use crate::rank::{RankError, RankRequest, RankedCandidate, rank_checked};
use crate::request::{MAX_AVOIDED, MAX_EXCLUDED, PlanError, PlanRequest};
use crate::solver::{
    DEFAULT_HORIZON, MAX_ALTERNATIVES, MAX_HORIZON, MAX_PLAN_LEN, ProbMatrix, Query, Scratch, SolveError,
    ValueTable, k_best, plan_constrained, solve_constrained,
};
use crate::taxonomy::Taxonomy;
use std::sync::Arc;

mod learn;
mod register;

pub use learn::NoSuchSequence;

/// Settings of a planner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerConfig {
    /// D, the most transitions in a plan (1..=[`MAX_HORIZON`]; seed: 9).
    pub horizon: usize,
    /// ha, the prior's weight in imaginary attempts.
    pub prior_weight: f64,
    /// Probabilities of simple and complex transitions.
    pub probabilities: CategoryProbabilities,
    /// h_i of eq. 4.23: the weight, in imaginary demonstrations, of the Algorithm 1
    /// policy that demonstrations update (seed: 30).
    pub policy_prior_weight: f64,
    /// k, the strength in imaginary trials of an object's class pool
    /// ([`crate::pooled_probability`]): how many of its own trials it takes for an
    /// object's evidence to weigh as much as its class-mates'.
    pub pool_strength: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            horizon: DEFAULT_HORIZON,
            prior_weight: DEFAULT_PRIOR_WEIGHT,
            probabilities: CategoryProbabilities::default(),
            policy_prior_weight: DEFAULT_POLICY_PRIOR_WEIGHT,
            pool_strength: crate::pooling::DEFAULT_POOL_STRENGTH,
        }
    }
}

/// Why a planner could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlannerBuildError {
    /// Horizon outside 1..=MAX_HORIZON.
    #[error("horizon {0} is outside 1..={max}", max = MAX_HORIZON)]
    Horizon(usize),
    /// The demonstrated policy's prior weight is not a finite number in (0, 1e9].
    #[error("policy prior weight {0} is not a finite number in (0, 1e9]")]
    PolicyPriorWeight(f64),
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Planner state: everything a query reads.
#[derive(Clone, Debug)]
pub struct Planner {
    /// Never changed after the build: shared between clones (the daemon clones a
    /// planner for every generation it publishes).
    taxonomy: Arc<Taxonomy>,
    objects: Arc<ObjectCatalog>,
    table: Arc<ExpertTable>,
    config: PlannerConfig,
    model: TransitionModel,
    /// Solved on first use: a planner built only for its catalog (a command talking
    /// to the daemon) never solves, and [`Planner::with_hand`] does not solve twice.
    policies: std::sync::OnceLock<PolicySet>,
    /// Per object; shared between clones until one of them learns a demonstration.
    demonstrations: Vec<Arc<DemonstrationCounts>>,
}

impl Planner {
    /// Builds the model from the prior and solves every (object, task).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let planner = Planner::new(t, objects, ExpertTable::shipped(), PlannerConfig::default()).unwrap();
    /// assert_eq!(planner.horizon(), 9);
    /// ```
    pub fn new(
        taxonomy: Taxonomy,
        objects: ObjectCatalog,
        table: ExpertTable,
        config: PlannerConfig,
    ) -> Result<Planner, PlannerBuildError> {
        if !(1..=MAX_HORIZON).contains(&config.horizon) {
            return Err(PlannerBuildError::Horizon(config.horizon));
        }
        // Written so NaN fails.
        if !(config.policy_prior_weight > 0.0 && config.policy_prior_weight <= 1e9) {
            return Err(PlannerBuildError::PolicyPriorWeight(config.policy_prior_weight));
        }
        // The hand the classes were restricted to, so its action sequences; a profile
        // read from a file is given with `Planner::with_hand`.
        let hand = HandProfile::shipped(objects.hand(), &taxonomy)
            .unwrap_or_else(|_| HandProfile::default_hand(&taxonomy));
        let actions = hand.transition_actions(&taxonomy, &ActionLibrary::shipped());
        let model = TransitionModel::from_prior(
            &taxonomy,
            &objects,
            &table,
            config.probabilities,
            config.prior_weight,
        )?
        .with_actions(actions)
        // The object is the unit; its class is its pool.
        .with_pools(&objects.pool_of(), config.pool_strength)?;
        // Shared until an object's first demonstration (make_mut copies then).
        let empty = Arc::new(DemonstrationCounts::new(taxonomy.len()));
        let demonstrations = vec![empty; objects.object_count()];
        Ok(Planner {
            taxonomy: Arc::new(taxonomy),
            objects: Arc::new(objects),
            table: Arc::new(table),
            config,
            model,
            policies: std::sync::OnceLock::new(),
            demonstrations,
        })
    }

    /// This planner with `hand`'s action sequences behind its transitions (the classes
    /// are restricted with [`ObjectCatalog::for_hand`] before [`Planner::new`]; this
    /// is for a profile read from a file, which `new` cannot look up by name). Counts
    /// already held go to each transition's first candidate.
    pub fn with_hand(mut self, hand: &HandProfile) -> Planner {
        let actions = hand.transition_actions(&self.taxonomy, &ActionLibrary::shipped());
        self.model = self.model.with_actions(actions);
        self.policies = std::sync::OnceLock::new();
        self
    }

    /// The shipped taxonomy, objects and prior with default settings.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let plan = planner.plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), &mut planner.scratch()).unwrap();
    /// assert_eq!(plan.grasps().collect::<Vec<_>>(), vec![grasp_id!(8), grasp_id!(6), grasp_id!(22), grasp_id!(2), grasp_id!(15)]);
    /// ```
    pub fn shipped() -> Planner {
        let taxonomy = Taxonomy::shipped();
        let objects = ObjectCatalog::shipped(&taxonomy);
        Planner::new(
            taxonomy,
            objects,
            ExpertTable::shipped(),
            PlannerConfig::default(),
        )
        .expect("the shipped data builds a planner")
    }

    /// Working memory for constrained queries; make one per thread at set-up.
    pub fn scratch(&self) -> Scratch {
        Scratch::new(self.taxonomy.len(), MAX_HORIZON)
    }

    /// The taxonomy.
    pub fn taxonomy(&self) -> &Taxonomy {
        &self.taxonomy
    }

    /// The object classes.
    pub fn objects(&self) -> &ObjectCatalog {
        &self.objects
    }

    /// The expert table the model was initialised from.
    pub fn prior_table(&self) -> &ExpertTable {
        &self.table
    }

    /// The settings.
    pub fn config(&self) -> PlannerConfig {
        self.config
    }

    /// D, the default horizon.
    pub fn horizon(&self) -> usize {
        self.config.horizon
    }

    /// The learned model.
    pub fn model(&self) -> &TransitionModel {
        &self.model
    }

    /// The precomputed policies.
    ///
    /// They are solved on the first call (every (object, task), backward induction
    /// over the horizon), so a server calls this once before it answers queries.
    pub fn policies(&self) -> &PolicySet {
        self.policies
            .get_or_init(|| PolicySet::solve(&self.model, self.config.horizon))
    }

    /// The policies to update in place (solved first if they were not yet), with the
    /// model they are solved on.
    fn policies_mut(&mut self) -> (&mut PolicySet, &TransitionModel) {
        if self.policies.get().is_none() {
            let _ = self
                .policies
                .set(PolicySet::solve(&self.model, self.config.horizon));
        }
        let policies = self.policies.get_mut().expect("the policies were set just above");
        (policies, &self.model)
    }

    /// How many grasp types and object classes this planner has.
    pub fn catalog_size(&self) -> CatalogSize {
        CatalogSize {
            grasps: self.taxonomy.len(),
            objects: self.objects.object_count(),
        }
    }

    /// The object-independent prior as a row-major n x n matrix (diagonal 1).
    pub fn prior_matrix(&self) -> Vec<f64> {
        let n = self.taxonomy.len();
        let mut p = vec![0.0; n * n];
        for a in self.taxonomy.grasps().iter().map(|g| g.id) {
            for b in self.taxonomy.grasps().iter().map(|g| g.id) {
                p[a.index() * n + b.index()] = if a == b {
                    1.0
                } else {
                    self.config.probabilities.of(self.table.get(a, b))
                };
            }
        }
        p
    }

    fn matrix(&self, object: ObjectId) -> Result<ProbMatrix<'_>, PlanError> {
        self.model
            .matrix(object)
            .and_then(|p| ProbMatrix::new(self.taxonomy.len(), p))
            .ok_or(PlanError::Object(object))
    }

    /// Checks a request ([`PlanRequest::check`]) and converts its constraints to solver
    /// states.
    fn prepare(
        &self,
        request: &PlanRequest<'_>,
        alternatives: usize,
        excluded: &mut [(u16, u16); MAX_EXCLUDED],
        avoided: &mut [u16; MAX_AVOIDED],
    ) -> Result<(ProbMatrix<'_>, usize), PlanError> {
        request.check(self.catalog_size(), alternatives)?;
        let matrix = self.matrix(request.object)?;
        for (slot, &(a, b)) in excluded.iter_mut().zip(request.excluded) {
            *slot = (a.index() as u16, b.index() as u16);
        }
        for (slot, &g) in avoided.iter_mut().zip(request.avoided) {
            *slot = g.index() as u16;
        }
        Ok((matrix, request.horizon.unwrap_or(self.config.horizon)))
    }

    /// The most likely grasp sequence (`from == to`: one grasp, probability 1; no
    /// sequence with p > 0: the unreachable plan, not an error).
    ///
    /// # Arguments
    /// * `request` - object, grasps, optional exclusions, avoided grasps and horizon.
    /// * `scratch` - from [`Planner::scratch`]; used only when the request has
    ///   constraints or its own horizon.
    ///
    /// # Real-time
    /// No allocation or locking. Without constraints: a lookup walk over the
    /// precomputed policy. With constraints: one backward induction in `scratch`.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// let plan = planner.plan(&PlanRequest::new(can, grasp_id!(9), grasp_id!(8)), &mut planner.scratch()).unwrap();
    /// assert_eq!(plan.probability(), 0.8);
    /// ```
    pub fn plan(&self, request: &PlanRequest<'_>, scratch: &mut Scratch) -> Result<Plan, PlanError> {
        let mut excluded = [(0u16, 0u16); MAX_EXCLUDED];
        let mut avoided = [0u16; MAX_AVOIDED];
        let (matrix, horizon) = self.prepare(request, 0, &mut excluded, &mut avoided)?;
        let (from, to) = (request.from.index(), request.to.index());
        if request.excluded.is_empty() && request.avoided.is_empty() && horizon == self.config.horizon {
            return Ok(self.with_actions(
                request.object,
                self.policies().plan(&self.model, request.object, from, to),
            ));
        }
        let query = Query {
            matrix,
            from,
            to,
            horizon,
            excluded: &excluded[..request.excluded.len()],
            avoided: &avoided[..request.avoided.len()],
            solved: self.policies().solved(request.object, request.to.index()),
        };
        plan_constrained(&query, scratch)
            .map(|plan| self.with_actions(request.object, plan))
            .map_err(map_solve_error)
    }

    /// `plan` with the action sequence the model names for each step.
    #[inline]
    fn with_actions(&self, object: ObjectId, plan: Plan) -> Plan {
        plan.with_actions(|i, j| self.model.named_sequence_at(object, i, j))
    }

    /// The `k` best distinct sequences under the request's constraints, best first,
    /// written to `out[..returned]` (`out[0]` is the plan).
    ///
    /// # Real-time
    /// No allocation or locking: Yen's algorithm over `scratch`.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let mut out = [Plan::UNREACHABLE; 3];
    /// let n = planner.alternatives(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), 3,
    ///     &mut planner.scratch(), &mut out).unwrap();
    /// assert_eq!(n, 3);
    /// assert!(out[0].probability() >= out[1].probability());
    /// ```
    pub fn alternatives(
        &self,
        request: &PlanRequest<'_>,
        k: usize,
        scratch: &mut Scratch,
        out: &mut [Plan],
    ) -> Result<usize, PlanError> {
        if k == 0 || k > MAX_ALTERNATIVES || k > out.len() {
            return Err(PlanError::Alternatives(k));
        }
        let mut excluded = [(0u16, 0u16); MAX_EXCLUDED];
        let mut avoided = [0u16; MAX_AVOIDED];
        let (matrix, horizon) = self.prepare(request, k, &mut excluded, &mut avoided)?;
        let query = Query {
            matrix,
            from: request.from.index(),
            to: request.to.index(),
            horizon,
            excluded: &excluded[..request.excluded.len()],
            avoided: &avoided[..request.avoided.len()],
            solved: self.policies().solved(request.object, request.to.index()),
        };
        let found = k_best(&query, k, scratch, out).map_err(map_solve_error)?;
        for plan in &mut out[..found] {
            *plan = self.with_actions(request.object, *plan);
        }
        Ok(found)
    }

    /// The greedy walk of the demonstrated policy of eq. 4.23: at each grasp, the next
    /// grasp of highest q = (h q0 + N) / (h + N_total), where q0 is Algorithm 1 on the
    /// learned model and N the demonstrated choices toward this task. With excluded
    /// transitions or avoided grasps, q0 is Algorithm 1 on the model with them removed
    /// (one backward induction in `scratch`) and the walk never takes them. The plan's
    /// probabilities are the model's along the walk; a walk that does not reach the
    /// task within the horizon, or gets stuck, is the unreachable plan.
    ///
    /// # Arguments
    /// * `request` - object, grasps, optional exclusions, avoided grasps and horizon
    ///   (the most transitions of the walk; q0 always looks the planner's horizon ahead).
    /// * `scratch` - from [`Planner::scratch`]; used only when the request has
    ///   constraints.
    ///
    /// # Real-time
    /// No allocation or locking: O(horizon x grasps) lookups in the precomputed
    /// policy and the demonstration counts (plus one backward induction with
    /// constraints).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let demo = [grasp_id!(8), grasp_id!(6), grasp_id!(22), grasp_id!(5), grasp_id!(15)];
    /// for _ in 0..50 {
    ///     planner.demonstrate(pen, &demo).unwrap();
    /// }
    /// let request = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
    /// let plan = planner.plan_demonstrated(&request, &mut planner.scratch()).unwrap();
    /// assert_eq!(plan.grasps().collect::<Vec<_>>(), demo);
    /// ```
    pub fn plan_demonstrated(
        &self,
        request: &PlanRequest<'_>,
        scratch: &mut Scratch,
    ) -> Result<Plan, PlanError> {
        let mut excluded = [(0u16, 0u16); MAX_EXCLUDED];
        let mut avoided = [0u16; MAX_AVOIDED];
        let (matrix, horizon) = self.prepare(request, 0, &mut excluded, &mut avoided)?;
        let (excluded, avoided) = (
            &excluded[..request.excluded.len()],
            &avoided[..request.avoided.len()],
        );
        let (from, to) = (request.from.index(), request.to.index());
        let Some(demonstrations) = self.demonstrations.get(request.object.index()) else {
            return Err(PlanError::Object(request.object));
        };
        let steps = self.policies().horizon();
        let table = if excluded.is_empty() && avoided.is_empty() {
            self.policies().table(request.object, to)
        } else {
            let query = Query {
                matrix,
                from,
                to,
                horizon: steps,
                excluded,
                avoided,
                solved: self.policies().solved(request.object, to),
            };
            Some(solve_constrained(&query, scratch).map_err(map_solve_error)?)
        };
        let Some(table) = table else {
            return Err(PlanError::Object(request.object));
        };
        let choices = ConstrainedChoices {
            table,
            matrix,
            steps,
            demonstrations,
            weight: self.config.policy_prior_weight,
            excluded,
            avoided,
        };
        let mut states = [0u16; MAX_PLAN_LEN];
        let Some(len) = greedy_walk(&choices, from, to, horizon, &mut states) else {
            return Ok(Plan::UNREACHABLE);
        };
        let plan = Plan::from_states(&states[..len], |i, j| matrix.get(i, j)).unwrap_or(Plan::UNREACHABLE);
        Ok(self.with_actions(request.object, plan))
    }

    /// The demonstrated policy of an object as a table (q0 from this planner's solved
    /// model, its demonstrations, its prior weight): for entropies and distances.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let ball = planner.objects().resolve("orange").unwrap();
    /// let policy = planner.demonstrated_policy(ball).unwrap();
    /// let (state, task) = policy.most_uncertain(1)[0];
    /// assert!(policy.normalised_entropy(state, task) > 0.9);
    /// ```
    pub fn demonstrated_policy(&self, object: ObjectId) -> Option<DemonstratedPolicy> {
        let counts = self.demonstrations(object)?;
        Some(
            DemonstratedPolicy::from_policies(
                &self.model,
                self.policies(),
                object,
                self.config.policy_prior_weight,
            )
            .with_demonstrations(counts.clone()),
        )
    }

    /// Ranks candidate initial grasps for reaching the request's task. A candidate's
    /// relevance is V* of its grasp for the task ([`PolicySet::relevance`]), a value
    /// lookup; its sequence is [`Planner::ranked_plan`], built only for the entries
    /// a caller reads.
    ///
    /// # Real-time
    /// No allocation or locking: one lookup per candidate, sorts of integer keys.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// let candidates = [Candidate { grasp: grasp_id!(9), quality: Some(0.7), id: None },
    ///                   Candidate { grasp: grasp_id!(1), quality: Some(0.9), id: Some(7) }];
    /// let mut out = [RankedCandidate::EMPTY; 2];
    /// planner.rank(&RankRequest::new(can, grasp_id!(8), &candidates), &mut out).unwrap();
    /// assert_eq!(out[0].candidate.grasp, grasp_id!(9));
    /// ```
    pub fn rank(&self, request: &RankRequest<'_>, out: &mut [RankedCandidate]) -> Result<usize, RankError> {
        request.check(self.catalog_size())?;
        let (object, to) = (request.object, request.task.index());
        rank_checked(
            request.candidates,
            |g| self.policies().relevance(object, g.index(), to),
            request.method,
            out,
        )
    }

    /// The sequence from a ranked candidate's grasp to the request's task: the plan
    /// whose probability is its relevance (up to rounding in the last bits, see
    /// [`PolicySet::relevance`]).
    ///
    /// # Real-time
    /// No allocation or locking: one lookup walk.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// let candidates = [Candidate { grasp: grasp_id!(9), quality: None, id: None }];
    /// let request = RankRequest::new(can, grasp_id!(8), &candidates);
    /// let mut out = [RankedCandidate::EMPTY; 1];
    /// planner.rank(&request, &mut out).unwrap();
    /// let plan = planner.ranked_plan(&request, &out[0]);
    /// assert!(probability_tie(plan.probability(), out[0].relevance));
    /// assert_eq!(plan.grasps().collect::<Vec<_>>(), [grasp_id!(9), grasp_id!(8)]);
    /// ```
    pub fn ranked_plan(&self, request: &RankRequest<'_>, ranked: &RankedCandidate) -> Plan {
        let plan = self.policies().plan(
            &self.model,
            request.object,
            ranked.candidate.grasp.index(),
            request.task.index(),
        );
        self.with_actions(request.object, plan)
    }

    /// Fingerprint of the taxonomy and object classes (their parsed content), so a
    /// client and a daemon can check they speak of the same grasps and objects.
    pub fn catalog_fingerprint(&self) -> u64 {
        Planner::catalog_fingerprint_of(&self.taxonomy, &self.objects)
    }

    /// [`Planner::catalog_fingerprint`] of a planner built on `taxonomy` and `objects`,
    /// without building it (no policies solved).
    ///
    /// ```
    /// use inhand_policies::Planner;
    /// let planner = Planner::shipped();
    /// let fingerprint = Planner::catalog_fingerprint_of(planner.taxonomy(), planner.objects());
    /// assert_eq!(fingerprint, planner.catalog_fingerprint());
    /// ```
    pub fn catalog_fingerprint_of(taxonomy: &Taxonomy, objects: &ObjectCatalog) -> u64 {
        let mut hash = crate::model::Fnv1a::default();
        for g in taxonomy.grasps() {
            hash.write(g.slug.as_bytes());
            hash.write(&[g.id.get(), g.vf1.parts, g.vf2.parts, g.vf3.map_or(0, |v| v.parts)]);
        }
        for c in objects.classes() {
            hash.write(c.slug.as_bytes());
            for m in &c.members {
                hash.write(m.as_bytes());
            }
            for g in c.compatible_grasps() {
                hash.write(&[g.get()]);
            }
        }
        hash.finish()
    }

    /// Re-solves the objects `touched` and their pools' members, once each.
    fn resolve_touched(&mut self, touched: &[u32]) {
        // Counts added to an object move its whole pool.
        let mut objects: Vec<u32> = touched
            .iter()
            .flat_map(|&m| self.model.pool_members(ObjectId(m)).iter().copied())
            .collect();
        objects.sort_unstable();
        objects.dedup();
        for m in objects {
            let (policies, model) = self.policies_mut();
            policies.resolve_object(model, ObjectId(m));
        }
    }

    /// The key-grasp analysis on the object-independent prior, best first.
    #[cfg(feature = "key-grasps")]
    pub fn key_grasps(&self) -> Vec<crate::keygrasps::KeyGraspScore> {
        crate::keygrasps::key_grasps(self.taxonomy.len(), &self.prior_matrix())
    }
}

/// The demonstrated policy at one object under a request's constraints, for the greedy
/// walk: q0 from Algorithm 1 on the solved (or constrained) values, normalised over
/// the allowed moves, so an unconstrained walk is bit for bit
/// [`DemonstratedPolicy::greedy_sequence`]'s.
struct ConstrainedChoices<'a> {
    table: &'a ValueTable,
    matrix: ProbMatrix<'a>,
    steps: usize,
    demonstrations: &'a DemonstrationCounts,
    weight: f64,
    excluded: &'a [(u16, u16)],
    avoided: &'a [u16],
}

impl DemonstratedChoices for ConstrainedChoices<'_> {
    fn states(&self) -> usize {
        self.matrix.states()
    }
    fn weight(&self) -> f64 {
        self.weight
    }
    fn prior(&self, state: usize, _: usize, action: usize) -> f64 {
        self.table.action_value(self.matrix, state, action, self.steps)
    }
    fn prior_sum(&self, state: usize, task: usize) -> f64 {
        (0..self.states())
            .filter(|&j| self.allowed(state, j))
            .map(|j| self.prior(state, task, j))
            .sum()
    }
    fn count(&self, state: usize, task: usize, action: usize) -> u64 {
        self.demonstrations.count(state, task, action)
    }
    fn total(&self, state: usize, task: usize) -> u64 {
        self.demonstrations.total(state, task)
    }
    fn allowed(&self, state: usize, action: usize) -> bool {
        action != state
            && !self.avoided.contains(&(action as u16))
            && !self.excluded.contains(&(state as u16, action as u16))
    }
}

fn map_solve_error(e: SolveError) -> PlanError {
    match e {
        SolveError::Horizon(h) => PlanError::Horizon(h),
        SolveError::Alternatives(k) => PlanError::Alternatives(k),
        // Checked before solving (PlanRequest::check), with the grasp and its position.
        SolveError::TaskAvoided => PlanError::Scratch,
        // States were validated against the taxonomy, so only a scratch made for
        // another model can fail here.
        SolveError::State(_) | SolveError::ScratchSize => PlanError::Scratch,
    }
}
