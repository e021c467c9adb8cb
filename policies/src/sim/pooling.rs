//! The pooling experiment (issue 34): simulated objects of one class whose true
//! transitions differ, tried by a robot, and three ways to learn them from the same
//! trials: per object pooled with the class ([`ClassPool::pooled`]), per class only
//! (the model before objects were its unit) and per object without pooling.

use crate::pooling::ClassPool;
use rand::Rng;

/// Objects of one class: the class's hand differs from the prior by a noise of width
/// `class_spread` on every feasible transition, and each object differs from the
/// class by one of width `object_spread` (uniform noises, probabilities kept in
/// [0.01, 0.99]); transitions the prior makes impossible stay impossible.
#[derive(Clone, Debug)]
pub struct SimulatedObjects {
    n: usize,
    /// True p of each object, row-major n x n.
    pub truth: Vec<Vec<f64>>,
    /// The feasible transitions (cells i * n + j, i != j, prior > 0).
    feasible: Vec<usize>,
}

impl SimulatedObjects {
    /// `objects` objects around a class drawn from the n x n `prior`.
    ///
    /// ```
    /// use inhand_policies::sim::SimulatedObjects;
    /// use rand::SeedableRng;
    /// let prior = [1.0, 0.8, 0.2, 1.0];
    /// let class = SimulatedObjects::new(&prior, 2, 3, 0.2, 0.1, &mut rand::rngs::StdRng::seed_from_u64(1));
    /// assert_eq!(class.truth.len(), 3);
    /// assert!(class.truth.iter().all(|p| p[0] == 1.0 && (0.01..=0.99).contains(&p[1])));
    /// ```
    pub fn new(
        prior: &[f64],
        n: usize,
        objects: usize,
        class_spread: f64,
        object_spread: f64,
        rng: &mut impl Rng,
    ) -> SimulatedObjects {
        let feasible: Vec<usize> = (0..n * n).filter(|&k| k / n != k % n && prior[k] > 0.0).collect();
        let noise = |rng: &mut dyn rand::RngCore, width: f64| {
            if width > 0.0 {
                rng.random_range(-width..width)
            } else {
                0.0
            }
        };
        let mut class: Vec<f64> = (0..n * n)
            .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
            .collect();
        for &k in &feasible {
            class[k] = (prior[k] + noise(rng, class_spread)).clamp(0.01, 0.99);
        }
        let truth = (0..objects)
            .map(|_| {
                let mut p = class.clone();
                for &k in &feasible {
                    p[k] = (class[k] + noise(rng, object_spread)).clamp(0.01, 0.99);
                }
                p
            })
            .collect();
        SimulatedObjects { n, truth, feasible }
    }

    /// The feasible transitions, as cells.
    pub fn feasible(&self) -> &[usize] {
        &self.feasible
    }
}

/// A pooling run: how many trials, how often to measure, the weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoolingRun {
    /// Trials in all, over every object.
    pub trials: u64,
    /// Measure every this many trials.
    pub every: u64,
    /// ha of eq. 4.19.
    pub prior_weight: f64,
    /// The pool strength k.
    pub strength: f64,
}

/// The three estimates' distances to the truth after some trials: the mean over the
/// objects (each weighing the same) of the mean absolute error over the feasible
/// transitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoolingPoint {
    /// Trials so far.
    pub trials: u64,
    /// Per object, pooled with the class.
    pub pooled: f64,
    /// Per class only.
    pub class_only: f64,
    /// Per object, without pooling.
    pub own_only: f64,
    /// Per object, pooled with the strength the counts suggest
    /// ([`ClassPool::fitted_strength`]; the run's until it can be fitted).
    pub fitted: f64,
    /// That strength.
    pub fitted_strength: f64,
}

/// Tries random feasible transitions on the objects of `class`, object k chosen with
/// weight 1 / (k + 1) (a few objects tried often, most rarely, as a robot meets them),
/// and measures the three estimates. `progress` is called at each measurement.
pub fn learn_objects(
    prior: &[f64],
    class: &SimulatedObjects,
    run: PoolingRun,
    rng: &mut impl Rng,
    progress: &mut dyn FnMut(u64),
) -> Vec<PoolingPoint> {
    let n = class.n;
    let objects = class.truth.len();
    let mut pool = ClassPool::new(prior, objects, run.prior_weight, run.strength);
    let weights: Vec<f64> = (0..objects).map(|k| 1.0 / (k + 1) as f64).collect();
    let total: f64 = weights.iter().sum();
    let measure = |pool: &ClassPool, trials: u64| {
        let strength = pool.fitted_strength().unwrap_or(run.strength);
        let mut point = PoolingPoint {
            trials,
            pooled: 0.0,
            class_only: 0.0,
            own_only: 0.0,
            fitted: 0.0,
            fitted_strength: strength,
        };
        let cells = class.feasible.len().max(1) as f64;
        for (o, truth) in class.truth.iter().enumerate() {
            for &k in &class.feasible {
                let (i, j) = (k / n, k % n);
                point.pooled += (pool.pooled(o, i, j) - truth[k]).abs();
                point.class_only += (pool.class_only(i, j) - truth[k]).abs();
                point.own_only += (pool.own_only(o, i, j) - truth[k]).abs();
                point.fitted += (pool.pooled_with(o, i, j, strength) - truth[k]).abs();
            }
        }
        let scale = 1.0 / (cells * objects.max(1) as f64);
        point.pooled *= scale;
        point.class_only *= scale;
        point.own_only *= scale;
        point.fitted *= scale;
        point
    };
    let mut points = vec![measure(&pool, 0)];
    if class.feasible.is_empty() || objects == 0 {
        return points;
    }
    let every = run.every.max(1);
    for t in 1..=run.trials {
        let mut pick = rng.random::<f64>() * total;
        let object = weights
            .iter()
            .position(|&w| {
                pick -= w;
                pick < 0.0
            })
            .unwrap_or(objects - 1);
        let k = class.feasible[rng.random_range(0..class.feasible.len())];
        let success = rng.random::<f64>() < class.truth[object][k];
        pool.fold(object, k / n, k % n, success);
        if t % every == 0 || t == run.trials {
            points.push(measure(&pool, t));
            progress(t);
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn pooling_beats_both_once_trials_come_in() {
        let planner = crate::Planner::shipped();
        let pen = planner.objects().resolve("pen").unwrap();
        let prior = planner.model().matrix(pen).unwrap().to_vec();
        let class = SimulatedObjects::new(
            &prior,
            33,
            6,
            0.2,
            0.15,
            &mut rand::rngs::StdRng::seed_from_u64(3),
        );
        let run = PoolingRun {
            trials: 20_000,
            every: 5_000,
            prior_weight: 10.0,
            strength: 10.0,
        };
        let points = learn_objects(
            &prior,
            &class,
            run,
            &mut rand::rngs::StdRng::seed_from_u64(4),
            &mut |_| {},
        );
        assert_eq!(points.len(), 5);
        // Before any trial the three are the prior.
        assert_eq!(points[0].pooled, points[0].class_only);
        assert_eq!(points[0].pooled, points[0].own_only);
        for p in &points[1..] {
            assert!(p.pooled < p.class_only && p.pooled < p.own_only, "{p:?}");
        }
        // The per-class model stops at the objects' spread; the pooled one goes on.
        let last = points[4];
        assert!(last.pooled < 0.85 * last.class_only, "{last:?}");
        // Objects that do not differ: the fitted strength is far larger (their pool
        // is worth more), and the fitted estimate comes closer than the fixed one.
        let same = SimulatedObjects::new(&prior, 33, 6, 0.2, 0.0, &mut rand::rngs::StdRng::seed_from_u64(3));
        let alike = learn_objects(
            &prior,
            &same,
            run,
            &mut rand::rngs::StdRng::seed_from_u64(4),
            &mut |_| {},
        );
        let (differ, alike) = (points[4], alike[4]);
        assert!(
            alike.fitted_strength > 4.0 * differ.fitted_strength,
            "{differ:?} {alike:?}"
        );
        assert!(alike.fitted < alike.pooled, "{alike:?}");
    }
}
