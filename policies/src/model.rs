//! The learned transition model: per object class, the success probability of every
//! transition as the expert prior held as pseudo-counts plus observed trials (eq. 4.19).

use crate::objects::{ObjectCatalog, ObjectId};
use crate::prior::{CategoryProbabilities, ExpertTable};
use crate::taxonomy::{GraspId, State, Taxonomy};

/// Default weight of the prior in imaginary attempts (ha of eq. 4.18).
///
/// 10: one failed trial of a simple transition moves it from 0.8 to 0.73 (8 / 11), so
/// a single unlucky physical trial does not reroute plans, while after about ten
/// consistent outcomes the robot's own data weighs as much as the expert's guess; a
/// complex transition (0.2) that succeeds three times in a row rises to 0.38, above
/// two simple steps' 0.64 only once it keeps succeeding. Physical trials are costly,
/// so the prior must yield within tens of trials, not hundreds.
pub const DEFAULT_PRIOR_WEIGHT: f64 = 10.0;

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

/// Why a model could not be built or an outcome not folded.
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
    /// An outcome names an object class the model does not have.
    #[error("object {0} is not a known object class")]
    Object(ObjectId),
    /// An outcome names a grasp outside the taxonomy.
    #[error("grasp {0} is not in the taxonomy")]
    Grasp(GraspId),
    /// An outcome's from and to are the same grasp: staying is not a trial.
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
}

/// Pseudo-counts and observed counts for every transition of every object class.
#[derive(Clone, Debug, PartialEq)]
pub struct TransitionModel {
    n: usize,
    prior_weight: f64,
    /// Per object: p_init (row-major n x n).
    initial: Vec<Vec<f64>>,
    /// Per object: attempts, successes (row-major n x n).
    attempts: Vec<Vec<u64>>,
    successes: Vec<Vec<u64>>,
    /// Per object: the current p, kept in step with the counts.
    p: Vec<Vec<f64>>,
}

impl TransitionModel {
    /// The object-dependent prior of section 4.3.3: p_ijm = p_ij from the expert table,
    /// 0 where grasp i or j is not compatible with the object, held as `prior_weight`
    /// imaginary attempts; no observations yet.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let model = TransitionModel::from_prior(&t, &objects, &ExpertTable::shipped(),
    ///     CategoryProbabilities::default(), DEFAULT_PRIOR_WEIGHT).unwrap();
    /// let can = objects.resolve("can").unwrap();
    /// assert_eq!(model.probability(can, GraspId(9), GraspId(8)), 0.8);
    /// ```
    pub fn from_prior(
        taxonomy: &Taxonomy,
        objects: &ObjectCatalog,
        table: &ExpertTable,
        probabilities: CategoryProbabilities,
        prior_weight: f64,
    ) -> Result<TransitionModel, ModelError> {
        // Written so that NaN fails.
        if !(prior_weight > 0.0 && prior_weight <= 1e9) {
            return Err(ModelError::PriorWeight(prior_weight));
        }
        let CategoryProbabilities { simple, complex } = probabilities;
        if !(0.0 <= complex && complex <= simple && simple <= 1.0) {
            return Err(ModelError::CategoryProbabilities { simple, complex });
        }
        if table.len() != taxonomy.len() {
            return Err(ModelError::TableSize {
                table: table.len(),
                taxonomy: taxonomy.len(),
            });
        }
        let n = taxonomy.len();
        let mut initial = Vec::with_capacity(objects.len());
        for class in objects.classes() {
            let mut matrix = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    let (gi, gj) = (GraspId::from_index(i), GraspId::from_index(j));
                    matrix[i * n + j] = if i == j {
                        1.0
                    } else if class.is_compatible(gi) && class.is_compatible(gj) {
                        probabilities.of(table.get(gi, gj))
                    } else {
                        0.0
                    };
                }
            }
            initial.push(matrix);
        }
        Ok(TransitionModel::from_initial(n, prior_weight, initial))
    }

    /// A model over `n` states from explicit initial probabilities (one row-major
    /// n x n matrix per object), for synthetic models in tests and benchmarks.
    /// Values are clamped to [0, 1] (NaN to 0) and the diagonal set to 1.
    pub fn from_initial(n: usize, prior_weight: f64, mut initial: Vec<Vec<f64>>) -> TransitionModel {
        for matrix in &mut initial {
            matrix.resize(n * n, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let v = &mut matrix[i * n + j];
                    *v = if i == j {
                        1.0
                    } else if v.is_nan() {
                        0.0
                    } else {
                        v.clamp(0.0, 1.0)
                    };
                }
            }
        }
        let objects = initial.len();
        TransitionModel {
            n,
            prior_weight,
            p: initial.clone(),
            initial,
            attempts: vec![vec![0; n * n]; objects],
            successes: vec![vec![0; n * n]; objects],
        }
    }

    /// Number of states (grasp types).
    pub fn states(&self) -> usize {
        self.n
    }

    /// Number of object classes.
    pub fn objects(&self) -> usize {
        self.p.len()
    }

    /// ha, the prior's weight in imaginary attempts.
    pub fn prior_weight(&self) -> f64 {
        self.prior_weight
    }

    /// The current success probability of `from -> to` for `object`: 1 for staying,
    /// 0 for anything outside the model.
    pub fn probability(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        let (i, j) = (from.index(), to.index());
        if from.0 == 0 || to.0 == 0 || i >= self.n || j >= self.n {
            return 0.0;
        }
        self.p.get(object.index()).map_or(0.0, |m| m[i * self.n + j])
    }

    /// The next-state distribution of action a_{from,to} taken in grasp `from`
    /// (eq. 4.9-4.12): success to `to` with p, else the failure state.
    pub fn action_outcomes(&self, object: ObjectId, from: GraspId, to: GraspId) -> [(State, f64); 2] {
        let p = self.probability(object, from, to);
        [(State::Grasp(to), p), (State::Failure, 1.0 - p)]
    }

    /// The row-major n x n probability matrix of an object (what the solver reads).
    pub fn matrix(&self, object: ObjectId) -> Option<&[f64]> {
        self.p.get(object.index()).map(Vec::as_slice)
    }

    /// The prior probability p_init of `from -> to` for `object`.
    pub fn initial_probability(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        let (i, j) = (from.index(), to.index());
        if from.0 == 0 || to.0 == 0 || i >= self.n || j >= self.n {
            return 0.0;
        }
        self.initial
            .get(object.index())
            .map_or(0.0, |m| m[i * self.n + j])
    }

    /// Observed (attempts, successes) of `from -> to` for `object`.
    pub fn observed(&self, object: ObjectId, from: GraspId, to: GraspId) -> (u64, u64) {
        let (i, j) = (from.index(), to.index());
        if from.0 == 0 || to.0 == 0 || i >= self.n || j >= self.n || object.index() >= self.objects() {
            return (0, 0);
        }
        let k = i * self.n + j;
        (
            self.attempts[object.index()][k],
            self.successes[object.index()][k],
        )
    }

    /// Folds one trial into the model: Na += 1, Ns += success, and
    /// p = (ha * p_init + Ns) / (ha + Na) (eq. 4.19). Integer counts and one formula,
    /// so replaying the same outcomes in any order gives a bit-identical model.
    ///
    /// # Real-time
    /// O(1), no allocation; touches one matrix cell.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let mut model = TransitionModel::from_prior(&t, &objects, &ExpertTable::shipped(),
    ///     CategoryProbabilities::default(), 10.0).unwrap();
    /// let can = objects.resolve("can").unwrap();
    /// model.fold_outcome(Outcome { object: can, from: GraspId(9), to: GraspId(8), success: false }).unwrap();
    /// assert_eq!(model.probability(can, GraspId(9), GraspId(8)), (10.0 * 0.8 + 0.0) / (10.0 + 1.0));
    /// ```
    pub fn fold_outcome(&mut self, outcome: Outcome) -> Result<(), ModelError> {
        self.add_observed(Observed {
            object: outcome.object,
            from: outcome.from,
            to: outcome.to,
            attempts: 1,
            successes: u64::from(outcome.success),
        })
    }

    /// Adds observed counts to one transition (what an import of another robot's
    /// trials does): Na += attempts, Ns += successes, then eq. 4.19. Folding N outcomes
    /// one by one and adding their totals at once give bit-identical models.
    ///
    /// # Real-time
    /// O(1), no allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut a = Planner::shipped();
    /// let mut b = Planner::shipped();
    /// let can = a.objects().resolve("can").unwrap();
    /// let (from, to) = (GraspId(9), GraspId(8));
    /// for success in [true, false, true] {
    ///     a.fold_outcome(Outcome { object: can, from, to, success }).unwrap();
    /// }
    /// b.add_observed(&[Observed { object: can, from, to, attempts: 3, successes: 2 }]).unwrap();
    /// assert_eq!(a.model().fingerprint(), b.model().fingerprint());
    /// ```
    pub fn add_observed(&mut self, observed: Observed) -> Result<(), ModelError> {
        let m = observed.object.index();
        if m >= self.objects() {
            return Err(ModelError::Object(observed.object));
        }
        for g in [observed.from, observed.to] {
            if g.0 == 0 || g.index() >= self.n {
                return Err(ModelError::Grasp(g));
            }
        }
        if observed.from == observed.to {
            return Err(ModelError::SameGrasp(observed.from));
        }
        if observed.successes > observed.attempts {
            return Err(ModelError::Counts {
                attempts: observed.attempts,
                successes: observed.successes,
            });
        }
        let k = observed.from.index() * self.n + observed.to.index();
        self.attempts[m][k] = self.attempts[m][k].saturating_add(observed.attempts);
        self.successes[m][k] = self.successes[m][k].saturating_add(observed.successes);
        self.p[m][k] = eq_4_19(
            self.prior_weight,
            self.initial[m][k],
            self.attempts[m][k],
            self.successes[m][k],
        );
        Ok(())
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

impl TransitionModel {
    /// A 64-bit FNV-1a fingerprint of everything the model holds (size, prior weight,
    /// prior probabilities, counts): equal models have equal fingerprints, so two
    /// robots, or a replay and the live daemon, can be compared cheaply.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut a = Planner::shipped();
    /// let b = Planner::shipped();
    /// assert_eq!(a.model().fingerprint(), b.model().fingerprint());
    /// let can = a.objects().resolve("can").unwrap();
    /// a.fold_outcome(Outcome { object: can, from: GraspId(9), to: GraspId(8), success: true }).unwrap();
    /// assert_ne!(a.model().fingerprint(), b.model().fingerprint());
    /// ```
    pub fn fingerprint(&self) -> u64 {
        let mut hash = Fnv1a::default();
        hash.write_u64(self.n as u64);
        hash.write_u64(self.p.len() as u64);
        hash.write_u64(self.prior_weight.to_bits());
        for m in 0..self.p.len() {
            for k in 0..self.n * self.n {
                hash.write_u64(self.initial[m][k].to_bits());
                hash.write_u64(self.attempts[m][k]);
                hash.write_u64(self.successes[m][k]);
            }
        }
        hash.finish()
    }
}

/// 64-bit FNV-1a (bytes, or whole 64-bit words): tiny, stable across platforms and
/// releases (unlike `DefaultHasher`).
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds a u64 as one word (FNV-1a over 64-bit words: 8 times fewer steps than
    /// bytes, which matters for a model of 30,000 counts hashed every generation).
    pub fn write_u64(&mut self, value: u64) {
        self.0 ^= value;
        self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
    }

    /// The hash so far.
    pub fn finish(self) -> u64 {
        self.0
    }
}

/// p = (ha * p_init + Ns) / (ha + Na), eq. 4.18-4.19.
pub fn eq_4_19(prior_weight: f64, initial: f64, attempts: u64, successes: u64) -> f64 {
    (prior_weight * initial + successes as f64) / (prior_weight + attempts as f64)
}
