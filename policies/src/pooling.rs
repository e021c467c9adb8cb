//! Objects of one class pool their evidence: each object has its own transition
//! probabilities, shrunk toward its class's pooled evidence with a bounded strength.
//!
//! The thesis's model is object-dependent (P(S_t+1 | S_t, A_t, O), its line 1137):
//! every object starts from its class (p_ijm = p_ij, 0 where the class cannot hold the
//! grasp, section 4.3.3) and "the learning process will take into account the
//! influence of the object and tune the probabilities differently from an object to
//! another" (line 1470). Learning per class only makes 40 failures on the pen move the
//! spoon's and the test tube's plans as well; learning per object only leaves a new or
//! rarely tried object at the expert prior although its class-mates have been tried
//! thousands of times. Pooling is the middle:
//!
//! ```text
//! class pool, without the object:  q_ij = (ha p_ij + S_ij - s_ijm) / (ha + A_ij - a_ijm)
//! the object:                       p_ijm = (k q_ij + s_ijm) / (k + a_ijm)
//! ```
//!
//! with ha the prior weight and p_ij the prior of eq. 4.19, A and S the attempts and
//! successes of every object of the class, a and s the object's own, and k the pool
//! strength ([`DEFAULT_POOL_STRENGTH`]). The pool leaves the object's own trials out,
//! so they are not counted twice. Why the strength is bounded (a constant, not the
//! class's whole count): the class's evidence then weighs like k trials of the object,
//! however many the class has, so after about k trials of its own an object's own
//! evidence weighs as much as its class's, and it takes over as it grows. A pool
//! strength that grew with A would pin a well-tried class's objects to its mean, the
//! per-class model again. With no class evidence beyond the object's, q = p_ij and, for
//! k = ha, the object's estimate is exactly eq. 4.19 on its own counts.

/// The pool strength k: the class's evidence weighs like this many of the object's own
/// trials (the expert prior's weight ha, [`crate::DEFAULT_PRIOR_WEIGHT`], so an object
/// whose class has no other evidence learns exactly as eq. 4.19 on its own counts; a
/// test holds them equal).
pub const DEFAULT_POOL_STRENGTH: f64 = 10.0;

/// p = (ha * p_init + Ns) / (ha + Na), eq. 4.18-4.19: an object's estimate from its
/// own counts, which pooling generalises (here so the model builds on this file, not
/// the other way round).
pub fn eq_4_19(prior_weight: f64, initial: f64, attempts: u64, successes: u64) -> f64 {
    (prior_weight * initial + successes as f64) / (prior_weight + attempts as f64)
}

/// The largest pool strength [`ClassPool::fitted_strength`] gives: objects that do
/// not differ at all would give an infinite one, the per-class model.
pub const MAX_FITTED_STRENGTH: f64 = 10_000.0;

/// How much the default strength counts for in [`ClassPool::fitted_strength`], in
/// its own unit: the sum over transitions of A - sum a^2 / A - (m - 1), about the
/// trials beyond each object's first of each transition.
pub const MIN_FITTING_TRIALS: f64 = 1000.0;

/// Attempts and successes of one transition.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tries {
    /// Trials.
    pub attempts: u64,
    /// Of which succeeded.
    pub successes: u64,
}

impl Tries {
    /// One more trial.
    pub fn add(&mut self, success: bool) {
        self.attempts += 1;
        self.successes += u64::from(success);
    }
}

/// Which pool each object learns with, and each pool's members.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Pools {
    /// Per object, its pool.
    pub(crate) of: Vec<u32>,
    /// Per pool, its members (ascending).
    pub(crate) members: Vec<Vec<u32>>,
    /// The pool strength k.
    pub(crate) strength: f64,
}

impl Pools {
    /// Every object alone in a pool of its own.
    pub(crate) fn alone(objects: usize) -> Pools {
        Pools {
            of: (0..objects as u32).collect(),
            members: (0..objects as u32).map(|m| vec![m]).collect(),
            strength: DEFAULT_POOL_STRENGTH,
        }
    }

    /// A probability from a prior and counts: eq. 4.19 on the object's own counts when
    /// it is alone in its pool, else pooled with the pool's sums (`pool` for the cell
    /// or candidate slot, None when alone).
    pub(crate) fn estimate(
        &self,
        prior_weight: f64,
        prior: f64,
        own: [u64; 2],
        pool: Option<[u64; 2]>,
    ) -> f64 {
        match pool {
            None => eq_4_19(prior_weight, prior, own[0], own[1]),
            Some([a, s]) => pooled_probability(
                prior_weight,
                prior,
                Tries {
                    attempts: a,
                    successes: s,
                },
                Tries {
                    attempts: own[0],
                    successes: own[1],
                },
                self.strength,
            ),
        }
    }
}

/// One transition of one object: the probability pooled with its class (see the
/// module doc). `class` counts every object of the class, `own` among them.
///
/// ```
/// use inhand_policies::{pooled_probability, Tries};
/// let none = Tries::default();
/// // No evidence at all: the prior.
/// assert_eq!(pooled_probability(10.0, 0.8, none, none, 10.0), 0.8);
/// // Class-mates failed 40 times; this object was never tried: it plans from the pool.
/// let class = Tries { attempts: 40, successes: 0 };
/// let p = pooled_probability(10.0, 0.8, class, none, 10.0);
/// assert!((p - 8.0 / 50.0).abs() < 1e-12);
/// // After 100 successes of its own, its evidence outweighs the pool (worth 10 trials).
/// let own = Tries { attempts: 100, successes: 100 };
/// let class = Tries { attempts: 140, successes: 100 };
/// assert!((pooled_probability(10.0, 0.8, class, own, 10.0) - 101.6 / 110.0).abs() < 1e-12);
/// ```
pub fn pooled_probability(prior_weight: f64, prior: f64, class: Tries, own: Tries, strength: f64) -> f64 {
    let others = Tries {
        attempts: class.attempts.saturating_sub(own.attempts),
        successes: class.successes.saturating_sub(own.successes),
    };
    let pool = eq_4_19(prior_weight, prior, others.attempts, others.successes);
    eq_4_19(strength, pool, own.attempts, own.successes)
}

/// The evidence of one class's objects: the counts per object and transition, the
/// class's sums, and the prior they share; three estimates of each object's
/// probabilities from them: pooled ([`ClassPool::pooled`]), the class's alone
/// ([`ClassPool::class_only`], the per-class model) and the object's alone
/// ([`ClassPool::own_only`]).
#[derive(Clone, Debug)]
pub struct ClassPool {
    n: usize,
    prior: Vec<f64>,
    prior_weight: f64,
    strength: f64,
    class: Vec<Tries>,
    objects: Vec<Vec<Tries>>,
}

impl ClassPool {
    /// A pool of `objects` objects over the n x n `prior` (row-major; n = its square
    /// root), with no trials yet. A `strength` that is not a finite positive number
    /// is taken as [`DEFAULT_POOL_STRENGTH`].
    ///
    /// ```
    /// use inhand_policies::ClassPool;
    /// let prior = [1.0, 0.8, 0.2, 1.0];
    /// let mut pool = ClassPool::new(&prior, 2, 10.0, 10.0);
    /// pool.fold(0, 0, 1, false);
    /// assert_eq!(pool.own_only(1, 0, 1), 0.8); // the other object: untouched alone,
    /// assert!(pool.pooled(1, 0, 1) < 0.8); // moved by its class-mate's failure
    /// assert_eq!(pool.pooled(1, 1, 1), 1.0); // staying always succeeds
    /// ```
    pub fn new(prior: &[f64], objects: usize, prior_weight: f64, strength: f64) -> ClassPool {
        let n = prior.len().isqrt();
        let strength = if strength.is_finite() && strength > 0.0 {
            strength
        } else {
            DEFAULT_POOL_STRENGTH
        };
        ClassPool {
            n,
            prior: prior[..n * n].to_vec(),
            prior_weight,
            strength,
            class: vec![Tries::default(); n * n],
            objects: vec![vec![Tries::default(); n * n]; objects],
        }
    }

    /// States per side.
    pub fn states(&self) -> usize {
        self.n
    }

    /// Objects in the pool.
    pub fn objects(&self) -> usize {
        self.objects.len()
    }

    /// One trial of `from -> to` (0-based states) on `object`; out-of-range or
    /// staying trials are ignored.
    pub fn fold(&mut self, object: usize, from: usize, to: usize, success: bool) {
        let k = from * self.n + to;
        if from >= self.n || to >= self.n || from == to {
            return;
        }
        if let Some(own) = self.objects.get_mut(object) {
            own[k].add(success);
            self.class[k].add(success);
        }
    }

    /// The object's own counts of `from -> to`.
    pub fn tries(&self, object: usize, from: usize, to: usize) -> Tries {
        self.cell(from, to)
            .and_then(|k| self.objects.get(object).map(|o| o[k]))
            .unwrap_or_default()
    }

    fn cell(&self, from: usize, to: usize) -> Option<usize> {
        (from < self.n && to < self.n).then_some(from * self.n + to)
    }

    /// The object's probability of `from -> to`, pooled with its class (staying: 1;
    /// out of range: 0). A transition the prior makes impossible starts at 0 and, as
    /// in eq. 4.19, becomes possible once trials of it succeed.
    pub fn pooled(&self, object: usize, from: usize, to: usize) -> f64 {
        self.pooled_with(object, from, to, self.strength)
    }

    /// [`ClassPool::pooled`] with another pool strength (a fitted one, say).
    pub fn pooled_with(&self, object: usize, from: usize, to: usize, strength: f64) -> f64 {
        self.estimate(from, to, |k| {
            pooled_probability(
                self.prior_weight,
                self.prior[k],
                self.class[k],
                self.tries(object, from, to),
                strength,
            )
        })
    }

    /// The pool strength the counts suggest (empirical Bayes): how much the objects'
    /// success rates differ beyond what their numbers of trials explain, as the
    /// intra-class correlation rho of a beta-binomial, a moment estimate pooled over
    /// every transition two objects or more have tried:
    ///
    /// ```text
    /// rho = sum (B - (m - 1)) / sum (A - sum a^2 / A - (m - 1)),  B = sum a (s/a - mu)^2 / (mu (1 - mu))
    /// ```
    ///
    /// per transition, with m the objects that tried it, A their trials and mu their
    /// pooled rate; then k = 1 / rho - 1, kept in [1, [`MAX_FITTED_STRENGTH`]]. Objects
    /// that do not differ give a large k (the pool's evidence counts for much), objects
    /// that differ a small one. The default strength's rho counts as
    /// [`MIN_FITTING_TRIALS`] of evidence, so the fit moves from it as trials come.
    /// None until two objects have tried a transition that neither always succeeded
    /// nor always failed.
    ///
    /// ```
    /// use inhand_policies::ClassPool;
    /// let mut pool = ClassPool::new(&[1.0, 0.5, 0.5, 1.0], 2, 10.0, 10.0);
    /// assert_eq!(pool.fitted_strength(), None);
    /// // Object 0 succeeds 9 times in 10, object 1 once in 10: they differ, so the
    /// // pool's evidence is worth little to either.
    /// for t in 0..1000 {
    ///     pool.fold(0, 0, 1, t % 10 != 0);
    ///     pool.fold(1, 0, 1, t % 10 == 0);
    /// }
    /// assert!(pool.fitted_strength().unwrap() < 1.5);
    /// ```
    pub fn fitted_strength(&self) -> Option<f64> {
        let (mut above, mut below) = (0.0, 0.0);
        for k in 0..self.n * self.n {
            // One pass: sum a (s/a - mu)^2 = sum s^2 / a - S^2 / A.
            let (mut m, mut a_sum, mut s_sum, mut a_sq, mut s_sq_a) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for own in self.objects.iter().map(|o| o[k]).filter(|t| t.attempts > 0) {
                let (a, s) = (own.attempts as f64, own.successes as f64);
                m += 1.0;
                a_sum += a;
                s_sum += s;
                a_sq += a * a;
                s_sq_a += s * s / a;
            }
            let mu = if a_sum > 0.0 { s_sum / a_sum } else { 0.0 };
            if m < 2.0 || mu <= 0.0 || mu >= 1.0 {
                continue;
            }
            let between = (s_sq_a - s_sum * s_sum / a_sum) / (mu * (1.0 - mu));
            above += between - (m - 1.0);
            below += a_sum - a_sq / a_sum - (m - 1.0);
        }
        if below <= 0.0 {
            return None;
        }
        // Early estimates are noisy: the default's rho counts as MIN_FITTING_TRIALS of
        // evidence, so the fit starts at the default and leaves it as evidence grows.
        let prior_rho = 1.0 / (DEFAULT_POOL_STRENGTH + 1.0);
        let rho = ((above + prior_rho * MIN_FITTING_TRIALS) / (below + MIN_FITTING_TRIALS))
            .clamp(1.0 / (MAX_FITTED_STRENGTH + 1.0), 0.5);
        Some((1.0 / rho - 1.0).clamp(1.0, MAX_FITTED_STRENGTH))
    }

    /// The per-class model: eq. 4.19 on the class's counts, the same for every object.
    pub fn class_only(&self, from: usize, to: usize) -> f64 {
        self.estimate(from, to, |k| {
            eq_4_19(
                self.prior_weight,
                self.prior[k],
                self.class[k].attempts,
                self.class[k].successes,
            )
        })
    }

    /// Per object without pooling: eq. 4.19 on the object's own counts only.
    pub fn own_only(&self, object: usize, from: usize, to: usize) -> f64 {
        self.estimate(from, to, |k| {
            let own = self.tries(object, from, to);
            eq_4_19(self.prior_weight, self.prior[k], own.attempts, own.successes)
        })
    }

    fn estimate(&self, from: usize, to: usize, p: impl FnOnce(usize) -> f64) -> f64 {
        match self.cell(from, to) {
            None => 0.0,
            Some(_) if from == to => 1.0,
            Some(k) => p(k),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_trials_are_not_counted_twice() {
        // One object alone in its class: pooling adds nothing to its own evidence, so
        // with k = ha it is eq. 4.19 on its counts, trial for trial.
        let prior = [1.0, 0.5, 0.5, 1.0];
        let mut pool = ClassPool::new(&prior, 1, 10.0, 10.0);
        for t in 0..50 {
            pool.fold(0, 0, 1, t % 3 == 0);
            assert!((pool.pooled(0, 0, 1) - pool.own_only(0, 0, 1)).abs() < 1e-12);
            assert!((pool.pooled(0, 0, 1) - pool.class_only(0, 1)).abs() < 1e-12);
        }
    }

    #[test]
    fn an_untried_object_follows_its_class_and_a_tried_one_its_own_evidence() {
        let prior = [1.0, 0.8, 0.8, 1.0];
        let mut pool = ClassPool::new(&prior, 3, 10.0, 10.0);
        // Object 0 fails 0 -> 1 always; objects 1 and 2 succeed always.
        for _ in 0..200 {
            pool.fold(0, 0, 1, false);
            pool.fold(1, 0, 1, true);
        }
        // Object 2, never tried, plans from the pool of the other two: about half.
        assert!((pool.pooled(2, 0, 1) - pool.class_only(0, 1)).abs() < 0.01);
        // Objects 0 and 1 have their own answers, unlike the per-class model.
        assert!(pool.pooled(0, 0, 1) < 0.1, "{}", pool.pooled(0, 0, 1));
        assert!(pool.pooled(1, 0, 1) > 0.9, "{}", pool.pooled(1, 0, 1));
        // Bad input is ignored.
        pool.fold(7, 0, 1, true);
        pool.fold(0, 5, 1, true);
        assert_eq!(pool.tries(7, 0, 1), Tries::default());
        assert_eq!(pool.pooled(0, 3, 3), 0.0);
    }

    #[test]
    fn the_default_strength_is_the_prior_weight() {
        assert_eq!(DEFAULT_POOL_STRENGTH, crate::DEFAULT_PRIOR_WEIGHT);
    }

    #[test]
    fn a_bad_strength_is_the_default() {
        for strength in [f64::NAN, 0.0, -3.0, f64::INFINITY] {
            let pool = ClassPool::new(&[1.0, 0.5, 0.5, 1.0], 1, 10.0, strength);
            assert_eq!(pool.strength, DEFAULT_POOL_STRENGTH);
        }
    }
}
