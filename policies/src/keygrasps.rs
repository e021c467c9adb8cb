//! Key grasps (section 4.3.2): grasps most used as stepping stones, by linkability and
//! by how often a random walk over the prior visits them.

use nalgebra::{DMatrix, DVector};

/// One grasp's figures, both normalised to sum 100 over all grasps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyGraspScore {
    /// 0-based state.
    pub state: usize,
    /// Sum of the success probabilities of its transitions, normalised.
    pub linkability: f64,
    /// Long-run visit frequency of the random walk, normalised.
    pub frequency: f64,
    /// linkability + frequency.
    pub score: f64,
}

/// Ranks the states of a row-major n x n probability matrix (diagonal ignored).
///
/// Linkability: sum over j != i of p_ij (the seed's "number of possible next grasps
/// weighted by their probability of success").
///
/// Frequency: the seed ran a 10,000-step random walk choosing the next grasp in
/// proportion to p_ij and counted visits. We compute the walk's exact stationary
/// distribution instead: per connected group of grasps, the solution of pi P = pi,
/// sum pi = 1 (an LU solve), weighted by the share of grasps in that group (a walk
/// started at a uniformly drawn grasp); isolated grasps get 0. For a symmetric table,
/// such as any half-matrix prior, pi_i is proportional to grasp i's linkability
/// within its group, so the two figures agree when the graph is connected.
///
/// Returns the scores best first (ties by state index).
///
/// ```
/// // A path 0 - 1 - 2: the middle grasp links most.
/// let p = [1.0, 0.8, 0.0,  0.8, 1.0, 0.8,  0.0, 0.8, 1.0];
/// let ranking = inhand_policies::key_grasps(3, &p);
/// assert_eq!(ranking[0].state, 1);
/// assert!((ranking[0].frequency - 50.0).abs() < 1e-9);
/// ```
pub fn key_grasps(n: usize, p: &[f64]) -> Vec<KeyGraspScore> {
    assert_eq!(p.len(), n * n, "key_grasps needs an n x n matrix");
    let w = |i: usize, j: usize| if i == j { 0.0 } else { p[i * n + j].max(0.0) };
    let out_weight: Vec<f64> = (0..n).map(|i| (0..n).map(|j| w(i, j)).sum()).collect();
    let link_total: f64 = out_weight.iter().sum();

    // Connected groups over the undirected support.
    let mut group = vec![usize::MAX; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if group[start] != usize::MAX || out_weight[start] <= 0.0 {
            continue;
        }
        let id = groups.len();
        let mut members = vec![start];
        group[start] = id;
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for (j, g) in group.iter_mut().enumerate() {
                if *g == usize::MAX && (w(i, j) > 0.0 || w(j, i) > 0.0) {
                    *g = id;
                    members.push(j);
                }
            }
            k += 1;
        }
        groups.push(members);
    }
    let linked: usize = groups.iter().map(Vec::len).sum();
    let mut frequency = vec![0.0; n];
    for members in &groups {
        let m = members.len();
        // Rows: (P^T - I) pi = 0 with one equation replaced by sum pi = 1.
        let mut a = DMatrix::<f64>::zeros(m, m);
        for (r, &i) in members.iter().enumerate() {
            for (c, &j) in members.iter().enumerate() {
                let pji = if out_weight[j] > 0.0 {
                    w(j, i) / out_weight[j]
                } else {
                    0.0
                };
                a[(r, c)] = pji - if r == c { 1.0 } else { 0.0 };
            }
        }
        for c in 0..m {
            a[(m - 1, c)] = 1.0;
        }
        let mut b = DVector::<f64>::zeros(m);
        b[m - 1] = 1.0;
        let pi = a.lu().solve(&b).unwrap_or_else(|| {
            // Singular only when the group's walk has no unique stationary state
            // (a directed trap); fall back to out-weight shares.
            let total: f64 = members.iter().map(|&i| out_weight[i]).sum();
            DVector::from_iterator(m, members.iter().map(|&i| out_weight[i] / total))
        });
        for (r, &i) in members.iter().enumerate() {
            frequency[i] = pi[r].max(0.0) * m as f64 / linked as f64;
        }
    }
    let freq_total: f64 = frequency.iter().sum();
    let mut scores: Vec<KeyGraspScore> = (0..n)
        .map(|i| {
            let linkability = if link_total > 0.0 {
                100.0 * out_weight[i] / link_total
            } else {
                0.0
            };
            let frequency = if freq_total > 0.0 {
                100.0 * frequency[i] / freq_total
            } else {
                0.0
            };
            KeyGraspScore {
                state: i,
                linkability,
                frequency,
                score: linkability + frequency,
            }
        })
        .collect();
    // Sums of the same figures in another order differ in the last bits: snap runs of
    // near-equal scores to one key so ties fall to the state index (a total order).
    scores.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut keys = Vec::with_capacity(n);
    let mut head = f64::NAN;
    for s in &scores {
        if !crate::solver::probability_tie(s.score, head) {
            head = s.score;
        }
        keys.push((head, s.state));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| keys[b].0.total_cmp(&keys[a].0).then(keys[a].1.cmp(&keys[b].1)));
    let scores: Vec<KeyGraspScore> = order.into_iter().map(|i| scores[i]).collect();
    scores
}
