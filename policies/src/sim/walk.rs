//! The key-grasp random walk as the seed ran it (4.3.2): a finite, sampled walk.

use rand::{Rng, SeedableRng};

/// Visit frequencies of a `steps`-step random walk over the row-major n x n
/// probability matrix `p` (diagonal ignored), choosing each next grasp in proportion
/// to p ("following the p_ij values"), started at `start`; normalised to sum 100.
/// The seed ran 10,000 steps. [`crate::key_grasps`] gives the walk's exact long-run
/// frequencies; this shows the sampling noise the seed's figure carried. A state
/// with no way out ends the walk early (its visits so far are kept).
///
/// ```
/// // A path 0 - 1 - 2: the walk alternates between the middle and an end.
/// let p = [1.0, 0.8, 0.0,  0.8, 1.0, 0.8,  0.0, 0.8, 1.0];
/// let f = inhand_policies::sim::sampled_walk_frequency(3, &p, 10_000, 0, 7);
/// assert!((f[1] - 50.0).abs() < 0.1);
/// assert!((f[0] - 25.0).abs() < 2.0);
/// ```
pub fn sampled_walk_frequency(n: usize, p: &[f64], steps: u64, start: usize, seed: u64) -> Vec<f64> {
    assert_eq!(p.len(), n * n, "sampled_walk_frequency needs an n x n matrix");
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let weight = |i: usize, j: usize| if i == j { 0.0 } else { p[i * n + j].max(0.0) };
    let mut visits = vec![0u64; n];
    let mut s = start.min(n.saturating_sub(1));
    let mut taken = 0u64;
    for _ in 0..steps {
        let total: f64 = (0..n).map(|j| weight(s, j)).sum();
        if total <= 0.0 {
            break;
        }
        let mut x = rng.random::<f64>() * total;
        let mut next = s;
        for j in 0..n {
            let w = weight(s, j);
            if w > 0.0 {
                next = j;
                if x < w {
                    break;
                }
                x -= w;
            }
        }
        s = next;
        visits[s] += 1;
        taken += 1;
    }
    visits
        .into_iter()
        .map(|v| {
            if taken == 0 {
                0.0
            } else {
                100.0 * v as f64 / taken as f64
            }
        })
        .collect()
}
