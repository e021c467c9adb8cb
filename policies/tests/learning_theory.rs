//! The learning curves against what theory predicts for them (section 4.6.2).
//!
//! Each parent set s learns a Dirichlet posterior mean q = (h q0 + N) / (h + N_s). Its
//! counts are multinomial draws from the teacher's q*, so, with eps = h / (h + N_s),
//! q - q* = eps (q0 - q*) + (1 - eps) (qhat - q*) where qhat is the empirical frequency:
//!
//! E|q - q*|^2 = eps^2 |q0 - q*|^2 + (1 - eps)^2 (1 - sum q*^2) / N_s.
//!
//! For the Bhattacharyya distance, around the mean m = eps q0 + (1 - eps) q* the second
//! order term of -ln sum sqrt(q q*) is sum (q - m)^2 / (8 q*), whose expectation over
//! the multinomial is (1 - eps)^2 (k - 1) / (8 N_s) for k actions with q* > 0:
//!
//! E D_B ~ -ln sum sqrt(m q*) + (1 - eps)^2 (k - 1) / (8 N_s).
//!
//! The tests run the seed's setting (the orange, a stochastic teacher, random parent
//! sets, first transition or every transition observed) over five seeds, and compare
//! the measured squared Euclidean distance and the Bhattacharyya distance with these
//! expectations, given the counts N_s each run reached.

use inhand_policies::sim::*;
use inhand_policies::*;
use rand::SeedableRng;

/// Expected squared Euclidean distance and expected Bhattacharyya distance of the
/// learner to the teacher, given the learner's counts.
fn predicted(learner: &DemonstratedPolicy, teacher: &DemonstratedPolicy) -> (f64, f64) {
    let (n, h) = (learner.states(), learner.weight());
    let (mut euclidean2, mut bhattacharyya) = (0.0, 0.0);
    for (s, t) in learner.parent_sets() {
        let ns = learner.demonstrations().total(s, t) as f64;
        let eps = h / (h + ns);
        let (mut bias2, mut sum_q2, mut overlap, mut k) = (0.0, 0.0, 0.0, 0usize);
        for a in 0..n {
            let (q0, qt) = (learner.prior_q(s, t, a), teacher.q(s, t, a));
            bias2 += (q0 - qt).powi(2);
            sum_q2 += qt * qt;
            overlap += ((eps * q0 + (1.0 - eps) * qt) * qt).sqrt();
            k += usize::from(qt > 0.0);
        }
        let noise = if ns > 0.0 { (1.0 - eps).powi(2) / ns } else { 0.0 };
        euclidean2 += eps * eps * bias2 + noise * (1.0 - sum_q2);
        bhattacharyya += -overlap.max(1e-300).ln() + noise * k.saturating_sub(1) as f64 / 8.0;
    }
    (euclidean2, bhattacharyya)
}

/// Per seed and checkpoint: (observed, measured d_E^2, predicted, measured D_B, predicted).
fn curves(observe: Observe, checkpoints: &[u64], seeds: std::ops::RangeInclusive<u64>) -> Vec<[f64; 5]> {
    let planner = Planner::shipped();
    let orange = planner.objects().resolve("orange").unwrap();
    let prior = planner.model().matrix(orange).unwrap().to_vec();
    let mut out = Vec::new();
    for seed in seeds {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let teacher = Teacher::new(
            &prior,
            33,
            9,
            TEACHER_NOISE_VARIANCE,
            TeacherBehaviour::Stochastic,
            &mut rng,
        );
        let mut learner = DemonstratedPolicy::from_matrix(&prior, 33, 9, DEFAULT_POLICY_PRIOR_WEIGHT);
        let mut observed = 0;
        for &checkpoint in checkpoints {
            let session = TeacherSession {
                selection: Selection::Batch,
                observe,
                set_size: 100,
                transitions: checkpoint - observed,
            };
            let curve = learn_from_teacher(&mut learner, &teacher, session, &mut rng, &mut |_| {});
            observed += curve.last().unwrap().observed;
            let (e2, b) = predicted(&learner, &teacher.policy);
            out.push([
                observed as f64,
                euclidean_distance(&learner, &teacher.policy).powi(2),
                e2,
                bhattacharyya_distance(&learner, &teacher.policy),
                b,
            ]);
        }
    }
    out
}

/// Margins: the measured value is a sum over 182 parent sets of independent terms, so
/// its spread about the expectation is a few per cent of it at these counts; a single
/// run is held to 20% of its prediction and the mean of five runs to 8%. The
/// Bhattacharyya figure adds the error of a second-order approximation (it grows as the
/// learner nears the teacher and terms of order 1/N_s^2 weigh more): 25% and 12%.
fn check(rows: &[[f64; 5]], checkpoints: &[u64]) {
    for (k, &checkpoint) in checkpoints.iter().enumerate() {
        let at: Vec<&[f64; 5]> = rows.iter().skip(k).step_by(checkpoints.len()).collect();
        let mut ratios = (0.0, 0.0);
        for r in &at {
            let (re, rb) = (r[1] / r[2], r[3] / r[4]);
            assert!(
                (0.8..=1.2).contains(&re),
                "at {checkpoint}: d_E^2 {} predicted {} ({re:.3})",
                r[1],
                r[2]
            );
            assert!(
                (0.75..=1.25).contains(&rb),
                "at {checkpoint}: D_B {} predicted {} ({rb:.3})",
                r[3],
                r[4]
            );
            ratios.0 += re / at.len() as f64;
            ratios.1 += rb / at.len() as f64;
        }
        assert!(
            (0.92..=1.08).contains(&ratios.0),
            "at {checkpoint}: mean d_E^2 ratio {:.3}",
            ratios.0
        );
        assert!(
            (0.88..=1.12).contains(&ratios.1),
            "at {checkpoint}: mean D_B ratio {:.3}",
            ratios.1
        );
    }
}

#[test]
fn first_transition_learning_follows_the_dirichlet_prediction() {
    let checkpoints = [2_000, 10_000, 40_000];
    let rows = curves(Observe::First, &checkpoints, 1..=5);
    for r in &rows {
        eprintln!(
            "first {:>6.0}: d_E^2 {:.4} / {:.4}  D_B {:.4} / {:.4}",
            r[0], r[1], r[2], r[3], r[4]
        );
    }
    check(&rows, &checkpoints);
    // And the curve falls as theory says: to under a fifth of its start by 40,000.
    let start = curves(Observe::First, &[1], 1..=1)[0][2];
    assert!(rows[2][2] < start / 5.0, "{} from {start}", rows[2][2]);
}

#[test]
fn every_transition_learning_follows_the_dirichlet_prediction() {
    let checkpoints = [2_000, 10_000, 40_000];
    let rows = curves(Observe::All, &checkpoints, 1..=5);
    for r in &rows {
        eprintln!(
            "all {:>6.0}: d_E^2 {:.4} / {:.4}  D_B {:.4} / {:.4}",
            r[0], r[1], r[2], r[3], r[4]
        );
    }
    check(&rows, &checkpoints);
}
