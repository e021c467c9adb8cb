//! The seed's learning-from-demonstration observations (5.1.1), with fixed seeds and
//! sensible margins. Sizes are reduced from the seed's to keep the suite short.

use inhand_policies::sim::*;
use inhand_policies::*;
use rand::SeedableRng;

struct Setup {
    prior: Vec<f64>,
}

fn orange() -> Setup {
    let planner = Planner::shipped();
    let orange = planner.objects().resolve("orange").unwrap();
    Setup {
        prior: planner.model().matrix(orange).unwrap().to_vec(),
    }
}

fn run(
    s: &Setup,
    behaviour: TeacherBehaviour,
    selection: Selection,
    observe: Observe,
    set_size: usize,
    transitions: u64,
    seed: u64,
) -> Vec<LearningPoint> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let teacher = Teacher::new(&s.prior, 33, 9, TEACHER_NOISE_VARIANCE, behaviour, &mut rng);
    let mut learner = DemonstratedPolicy::from_matrix(&s.prior, 33, 9, DEFAULT_POLICY_PRIOR_WEIGHT);
    let session = TeacherSession {
        selection,
        observe,
        set_size,
        transitions,
    };
    learn_from_teacher(&mut learner, &teacher, session, &mut rng, &mut |_| {})
}

#[test]
fn batch_and_active_both_end_closer_to_the_teacher() {
    let s = orange();
    let batch = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Batch,
        Observe::All,
        100,
        20_000,
        3,
    );
    let active = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Active,
        Observe::All,
        100,
        20_000,
        3,
    );
    for (name, c, factor) in [("batch", &batch, 0.7), ("active", &active, 0.9)] {
        let (first, last) = (c[0], *c.last().unwrap());
        assert!(last.observed >= 20_000);
        assert!(
            last.euclidean < factor * first.euclidean,
            "{name}: {} -> {}",
            first.euclidean,
            last.euclidean
        );
        assert!(
            last.bhattacharyya < factor * first.bhattacharyya,
            "{name}: {} -> {}",
            first.bhattacharyya,
            last.bhattacharyya
        );
    }
}

#[test]
fn a_greedy_teacher_drives_entropy_down_and_is_not_the_stochastic_teacher() {
    let s = orange();
    let greedy = run(
        &s,
        TeacherBehaviour::Greedy,
        Selection::Batch,
        Observe::All,
        100,
        20_000,
        3,
    );
    let stochastic = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Batch,
        Observe::All,
        100,
        20_000,
        3,
    );
    let (first, last) = (greedy[0], *greedy.last().unwrap());
    assert!(
        last.entropy < 0.6 * first.entropy,
        "entropy {} -> {}",
        first.entropy,
        last.entropy
    );
    // Distances are to each run's own teacher: the greedy learner ends far from a
    // stochastic policy, the stochastic one close to it.
    let end_stochastic = stochastic.last().unwrap().euclidean;
    assert!(
        last.euclidean > 2.0 * end_stochastic,
        "greedy {} vs stochastic {}",
        last.euclidean,
        end_stochastic
    );
}

#[test]
fn active_learning_with_set_size_1_plateaus_and_larger_sets_end_closer() {
    // The seed's setting (5.1.1, Fig. 5.10): the first transition of each demonstration.
    let s = orange();
    let one = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Active,
        Observe::First,
        1,
        4_000,
        5,
    );
    let ten = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Active,
        Observe::First,
        10,
        4_000,
        5,
    );
    let at = |c: &[LearningPoint], n: u64| c.iter().find(|p| p.observed >= n).copied().unwrap();
    let (start, mid, end) = (one[0], at(&one, 2_000), *one.last().unwrap());
    // The second 2,000 transitions gain less than a fifth of what the first did: it
    // keeps asking for the parent set whose entropy cannot drop.
    let (early, late) = (start.euclidean - mid.euclidean, mid.euclidean - end.euclidean);
    assert!(
        late < 0.2 * early,
        "set size 1: {} -> {} -> {}",
        start.euclidean,
        mid.euclidean,
        end.euclidean
    );
    assert!(
        ten.last().unwrap().euclidean < end.euclidean,
        "set size 10 {} vs 1 {}",
        ten.last().unwrap().euclidean,
        end.euclidean
    );
}

#[test]
fn batch_wins_the_long_run_in_first_transition_learning() {
    let s = orange();
    let batch = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Batch,
        Observe::First,
        100,
        20_000,
        7,
    );
    let active = run(
        &s,
        TeacherBehaviour::Stochastic,
        Selection::Active,
        Observe::First,
        100,
        20_000,
        7,
    );
    let (b, a) = (batch.last().unwrap(), active.last().unwrap());
    assert!(
        b.euclidean < 0.8 * a.euclidean,
        "batch {} vs active {}",
        b.euclidean,
        a.euclidean
    );
}

#[test]
fn the_learned_policy_starts_as_algorithm_1_and_plans_like_the_model() {
    let planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let policy = DemonstratedPolicy::from_model(planner.model(), pen, 9, 30.0).unwrap();
    // The greedy walk of Algorithm 1's policy is the optimal plan.
    let walk = policy.greedy_sequence(7, 14, 9).unwrap();
    let plan = planner
        .plan(
            &PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)),
            &mut planner.scratch(),
        )
        .unwrap();
    assert_eq!(walk.iter().map(|&s| s as u16).collect::<Vec<_>>(), plan.states());
    // q sums to 1 at a parent set, and H' is in [0, 1].
    let mut q = vec![0.0; 33];
    policy.distribution(7, 14, &mut q);
    assert!((q.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let h = policy.normalised_entropy(7, 14);
    assert!((0.0..=1.0).contains(&h));
}

fn trials(strategy: TrialStrategy, n: u64, seed: u64) -> Vec<TrialPoint> {
    let planner = Planner::shipped();
    let orange = planner.objects().resolve("orange").unwrap();
    let prior = planner.model().matrix(orange).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let robot = SimulatedRobot::new(prior, 33, 0.3, 0.15, &mut rng);
    learn_from_trials(
        planner.model(),
        orange,
        &robot,
        TrialRun {
            strategy,
            trials: n,
            every: 25,
            horizon: 9,
        },
        &mut rng,
        &mut |_| {},
    )
}

fn trials_to_reach(curve: &[TrialPoint], quality: f64) -> Option<u64> {
    curve
        .iter()
        .find(|p| p.relative_success >= quality)
        .map(|p| p.trials)
}

#[test]
fn active_trials_reach_a_plan_quality_sooner_than_random_and_learning_p_beats_the_seeds_policy_counts() {
    for seed in [11, 12] {
        let random = trials(TrialStrategy::Random, 600, seed);
        let active = trials(TrialStrategy::Active, 600, seed);
        let counts = trials(TrialStrategy::PolicyCounts, 600, seed);
        let target = 0.75;
        let (r, a) = (trials_to_reach(&random, target), trials_to_reach(&active, target));
        let a = a.unwrap_or_else(|| panic!("seed {seed}: active never reached {target}: {active:?}"));
        let r = r.unwrap_or(u64::MAX);
        assert!(
            a * 2 <= r,
            "seed {seed}: active reached {target} after {a} trials, random after {r}"
        );
        let (end_random, end_counts) = (
            random.last().unwrap().relative_success,
            counts.last().unwrap().relative_success,
        );
        // The seed's primitive method, as section 5.1.2 defines it (its own per-task
        // counts raised and lowered, floored at 0), climbs little in 600 trials, while
        // learning P climbs far: the seed's own conclusion.
        let start = counts[0].relative_success;
        assert!(
            end_random > end_counts + 0.1 && end_counts < start + 0.1,
            "seed {seed}: learning P {end_random} vs policy counts {end_counts} (from {start})"
        );
    }
}

/// Noise clamped to 1 makes exact ties; the greedy walk must never come back to a
/// state it has been in (that would loop for ever), over many noise draws and every
/// (start, task) pair.
#[test]
fn the_greedy_walk_never_revisits_a_state_under_clamped_noise() {
    let planner = Planner::shipped();
    let orange = planner.objects().resolve("orange").unwrap();
    let prior = planner.model().matrix(orange).unwrap().to_vec();
    let n = 33;
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let (mut walks, mut reached) = (0, 0);
    for draw in 0..60 {
        // Large noise: many feasible p clamp to exactly 1 (ties) or 0.
        let noisy: Vec<f64> = prior
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                if k / n == k % n || v <= 0.0 {
                    v
                } else if rand::Rng::random::<f64>(&mut rng) < 0.5 {
                    1.0
                } else {
                    v
                }
            })
            .collect();
        let policy = DemonstratedPolicy::from_matrix(&noisy, n, 9, 30.0);
        for from in 0..n {
            for to in (0..n).filter(|&t| t != from) {
                walks += 1;
                if let Some(states) = policy.greedy_sequence(from, to, 9) {
                    reached += 1;
                    let mut seen = states.clone();
                    seen.sort_unstable();
                    seen.dedup();
                    assert_eq!(
                        seen.len(),
                        states.len(),
                        "draw {draw}: {from} -> {to} revisits: {states:?}"
                    );
                    assert_eq!((states[0], *states.last().unwrap()), (from, to));
                }
            }
        }
    }
    assert!(
        reached > walks / 10,
        "only {reached} of {walks} walks reached their task"
    );
}
