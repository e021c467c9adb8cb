//! The ranking's integer-key sort against the plain comparator it replaced, on random
//! candidates with exact ties, near-ties (within the tie tolerance), values that differ
//! only below the 64-bit keys' cuts or are near-ties across a cut (0.75 and 100 ulps
//! above), missing qualities and every merge method.

use inhand_policies::{
    Candidate, GraspId, MAX_CANDIDATES, MergeMethod, RankedCandidate, probability_tie, rank_candidates,
};
use proptest::prelude::*;
use std::cmp::Ordering;

/// The reference: snap near-ties (descending runs keep their head), then sort
/// positions by selected, the method's keys, quality (missing last), grasp, position.
fn reference(
    candidates: &[Candidate],
    relevance: &dyn Fn(GraspId) -> f64,
    method: MergeMethod,
) -> Vec<usize> {
    let n = candidates.len();
    let rel: Vec<f64> = candidates.iter().map(|c| relevance(c.grasp)).collect();
    let (selected, score): (Vec<bool>, Vec<f64>) = candidates
        .iter()
        .zip(&rel)
        .map(|(c, &r)| match method {
            MergeMethod::QualityFirst { threshold } => (c.quality.is_none_or(|q| q >= threshold), r),
            MergeMethod::RelevanceFirst { threshold } => (r >= threshold, r),
            MergeMethod::Weighted { quality_weight } => (
                true,
                quality_weight * c.quality.unwrap_or(0.0) + (1.0 - quality_weight) * r,
            ),
        })
        .unzip();
    let snap = |v: &[f64]| {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
        let mut keys = vec![0.0; n];
        let mut head = f64::NAN;
        for &i in &order {
            if !probability_tie(v[i], head) {
                head = v[i];
            }
            keys[i] = head;
        }
        keys
    };
    let (rk, sk) = (snap(&rel), snap(&score));
    let quality = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(x), Some(y)) => y.partial_cmp(&x).unwrap(),
        (Some(_), None) => Ordering::Less,
        (None, Some(_)) => Ordering::Greater,
        (None, None) => Ordering::Equal,
    };
    let desc = |a: f64, b: f64| b.partial_cmp(&a).unwrap();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| {
        let (a, b) = (&candidates[x], &candidates[y]);
        selected[y]
            .cmp(&selected[x])
            .then_with(|| match method {
                MergeMethod::QualityFirst { .. } => desc(rk[x], rk[y]),
                MergeMethod::RelevanceFirst { .. } => {
                    quality(a.quality, b.quality).then_with(|| desc(rk[x], rk[y]))
                }
                MergeMethod::Weighted { .. } => desc(sk[x], sk[y]).then_with(|| desc(rk[x], rk[y])),
            })
            .then_with(|| quality(a.quality, b.quality))
            .then_with(|| a.grasp.cmp(&b.grasp))
            .then_with(|| x.cmp(&y))
    });
    order
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn integer_key_ranking_equals_the_comparator(
        raw in prop::collection::vec((1u8..=12, prop::option::of(prop::sample::select(vec![0.0, -0.0, 0.2, 0.5, 0.5, 0.7, 1.0, 0.3 + 1e-14, 0.7 + 1e-16, 0.7 + 3e-16, 0.7 * (1.0 + 1e-6)]))), 1..=MAX_CANDIDATES),
        relevances in prop::collection::vec(prop::sample::select(vec![0.0, 0.8, 0.64, 0.512, 0.8 * (1.0 + 5e-13), 0.8 * (1.0 + 9e-13), 0.8 + 1e-16, 0.8 + 2e-16, 0.8 * (1.0 + 1e-6), 0.75, f64::from_bits(0.75f64.to_bits() + 100), 0.1, 1.0]), 12),
        method in 0u8..3,
        parameter in prop::sample::select(vec![0.0, 0.1, 0.5, 0.64, 0.9, 1.0]),
    ) {
        let candidates: Vec<Candidate> = raw
            .iter()
            .enumerate()
            .map(|(i, &(g, quality))| Candidate { grasp: GraspId::new(g).unwrap(), quality, id: Some(i as u64) })
            .collect();
        let relevance = |g: GraspId| relevances[usize::from(g.get()) - 1];
        let method = match method {
            0 => MergeMethod::QualityFirst { threshold: parameter },
            1 => MergeMethod::RelevanceFirst { threshold: parameter },
            _ => MergeMethod::Weighted { quality_weight: parameter },
        };
        let mut out = vec![RankedCandidate::EMPTY; candidates.len()];
        let n = rank_candidates(&candidates, relevance, method, &mut out).unwrap();
        prop_assert_eq!(n, candidates.len());
        let got: Vec<usize> = out.iter().map(|r| r.index).collect();
        prop_assert_eq!(got, reference(&candidates, &relevance, method));
        for r in &out {
            prop_assert_eq!(r.candidate, candidates[r.index]);
            prop_assert_eq!(r.relevance.to_bits(), relevance(r.candidate.grasp).to_bits());
        }
    }
}
