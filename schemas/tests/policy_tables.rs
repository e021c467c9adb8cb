//! The policy tables' encoding and reading, without a daemon: what a `TablesImage`
//! holds reads back to the planner's own plans and values; a header or a size that
//! does not fit is refused; bad entries are reported, never read out of bounds; and
//! no header, words or ids make a reader panic.

use inhand_policies::{GraspId, ObjectId, Outcome, PlanRequest, Planner};
use inhand_schemas::{
    BadResponse, PlanLookupError, PoliciesLayout, PoliciesStamp, PolicyTables, TablesImage,
    WirePoliciesHeader,
};
use proptest::prelude::*;

fn grasp(id: u8) -> GraspId {
    GraspId::new(id).unwrap()
}

/// The tables of `planner`, as the daemon writes them into a sample.
fn encode(planner: &Planner) -> (WirePoliciesHeader, Vec<u64>) {
    let layout = PoliciesLayout::new(planner.catalog_size(), planner.horizon()).unwrap();
    let mut image = TablesImage::new(layout);
    assert_eq!(image.update(planner, None), Some(19 * 33));
    let stamp = PoliciesStamp {
        generation: 7,
        fingerprint: planner.model().fingerprint(),
        catalog_fingerprint: planner.catalog_fingerprint(),
        published_unix_ns: 1,
    };
    (image.header(stamp), image.words().to_vec())
}

/// A planner that has learned a little, so tables differ from the prior's.
fn learned() -> Planner {
    let mut planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let outcomes = [
        Outcome {
            object: pen,
            from: grasp(8),
            to: grasp(6),
            success: false,
        },
        Outcome {
            object: pen,
            from: grasp(6),
            to: grasp(22),
            success: false,
        },
        Outcome {
            object: pen,
            from: grasp(8),
            to: grasp(6),
            success: false,
        },
    ];
    planner.fold_outcomes(&outcomes).unwrap();
    planner
}

#[test]
fn tables_read_back_to_the_planners_plans_and_values() {
    for planner in [Planner::shipped(), learned()] {
        let (header, words) = encode(&planner);
        // 19 objects of 15,246 words each, and one.
        assert_eq!(header.words, 19 * 15_246 + 1);
        let tables = PolicyTables::new(&header, &words).unwrap();
        assert_eq!((tables.generation(), tables.horizon()), (7, 9));
        let mut scratch = planner.scratch();
        for m in 0..19u32 {
            for from in 1..=33 {
                for to in 1..=33 {
                    let (object, from, to) = (ObjectId(m), grasp(from), grasp(to));
                    let expected = planner
                        .plan(&PlanRequest::new(object, from, to), &mut scratch)
                        .unwrap();
                    assert_eq!(
                        tables.plan(object, from, to).unwrap(),
                        expected,
                        "{m} {from} -> {to}"
                    );
                    let relevance = planner.policies().relevance(object, from.index(), to.index());
                    assert_eq!(tables.value(object, from, to).to_bits(), relevance.to_bits());
                }
            }
        }
    }
}

#[test]
fn an_update_rewrites_what_changed_to_the_full_encoding() {
    let before = Planner::shipped();
    let layout = PoliciesLayout::new(before.catalog_size(), before.horizon()).unwrap();
    let mut image = TablesImage::new(layout);
    image.update(&before, None).unwrap();
    let mut after = before.clone();
    let pen = after.objects().resolve("pen").unwrap();
    let outcome = Outcome {
        object: pen,
        from: grasp(8),
        to: grasp(6),
        success: false,
    };
    after.fold_outcomes(&[outcome, outcome]).unwrap();
    let written = image.update(&after, Some(&before)).unwrap();
    // Only the tables of the pen's class (pen, spoon, test tube) can change, and not
    // all of them do.
    assert!(written > 0 && written <= 3 * 33, "{written}");
    let (_, full) = encode(&after);
    assert_eq!(image.words(), &full[..]);
    // Nothing changed: only the probabilities are written.
    assert_eq!(image.update(&after, Some(&after)), Some(0));
    assert_eq!(image.words(), &full[..]);
    // A planner of other sizes is refused, writing nothing.
    let small = PoliciesLayout::new(before.catalog_size(), 3).unwrap();
    let mut small = TablesImage::new(small);
    assert_eq!(small.update(&after, None), None);
    assert!(small.words().iter().all(|&w| w == 0));
}

#[test]
fn headers_and_sizes_that_do_not_fit_are_refused() {
    let (header, words) = encode(&Planner::shipped());
    let refused = |h: WirePoliciesHeader, len: usize| PolicyTables::new(&h, &words[..len]).unwrap_err();
    let all = words.len();
    let cases: [(WirePoliciesHeader, usize, &str); 9] = [
        (
            WirePoliciesHeader { version: 1, ..header },
            all,
            "another schema version",
        ),
        (
            WirePoliciesHeader { grasps: 34, ..header },
            all,
            "larger than the contract",
        ),
        (
            WirePoliciesHeader { grasps: 0, ..header },
            all,
            "larger than the contract",
        ),
        (
            WirePoliciesHeader {
                objects: 33,
                ..header
            },
            all,
            "larger than the contract",
        ),
        (
            WirePoliciesHeader {
                horizon: 33,
                ..header
            },
            all,
            "larger than the contract",
        ),
        (WirePoliciesHeader { horizon: 8, ..header }, all, "do not match"),
        (
            WirePoliciesHeader {
                values_at: 0,
                ..header
            },
            all,
            "do not match",
        ),
        (
            WirePoliciesHeader {
                words: header.words + 1,
                ..header
            },
            all,
            "do not match",
        ),
        (header, all - 1, "do not match"),
    ];
    for (h, len, why) in cases {
        let BadResponse(said) = refused(h, len);
        assert!(said.contains(why), "{h:?}: {said}");
    }
}

#[test]
fn bad_entries_are_reported_not_followed() {
    let planner = Planner::shipped();
    let (header, mut words) = encode(&planner);
    let layout = PoliciesLayout::of(&header, words.len()).unwrap();
    let (pen, from, to) = (ObjectId(0), grasp(8), grasp(15));
    // The pen's 8 -> 15 starts 8 -> 6: its next grasp at the full horizon.
    let cell = ((pen.index() * 33 + to.index()) * 10 + 9) * 33 + from.index();
    let at = layout.next_at() + cell / 4;
    let shift = 16 * (cell % 4);
    let original = words[at];
    assert_eq!((original >> shift) & 0xffff, 6);
    for (bad, why) in [(34u64, "outside the taxonomy"), (0xffff, "outside the taxonomy")] {
        words[at] = (original & !(0xffff << shift)) | (bad << shift);
        let tables = PolicyTables::new(&header, &words).unwrap();
        let error = tables.plan(pen, from, to).unwrap_err();
        assert!(
            matches!(error, PlanLookupError::Malformed(BadResponse(s)) if s.contains(why)),
            "{error:?}"
        );
    }
    words[at] = original;
    // A step probability that is not one.
    let p = pen.index() * 33 * 33 + from.index() * 33 + grasp(6).index();
    for bad in [f64::NAN, -0.5, 1.5] {
        let saved = words[p];
        words[p] = bad.to_bits();
        let tables = PolicyTables::new(&header, &words).unwrap();
        assert!(matches!(
            tables.plan(pen, from, to),
            Err(PlanLookupError::Malformed(_))
        ));
        words[p] = saved;
    }
    // Ids outside the catalog are the planner's refusal, as the plan service's.
    let tables = PolicyTables::new(&header, &words).unwrap();
    let error = tables.plan(ObjectId(19), from, to).unwrap_err();
    let expected = PlanRequest::new(ObjectId(19), from, to)
        .check(planner.catalog_size(), 0)
        .unwrap_err();
    assert_eq!(error, PlanLookupError::Refused(expected));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Any header and words (small sizes, so the layout can fit): a reader refuses
    /// them or answers every id without panicking.
    #[test]
    fn no_header_words_or_ids_panic_a_reader(
        grasps in 0u32..6, objects in 0u32..4, horizon in 0u32..5,
        offsets in proptest::collection::vec(0u64..400, 4),
        words in proptest::collection::vec(any::<u64>(), 0..400),
        honest in any::<bool>(),
        ids in proptest::collection::vec((0u8..20, 1u8..=33, 1u8..=33, 0usize..40), 1..20),
    ) {
        let mut header = WirePoliciesHeader {
            version: 1, grasps, objects, horizon,
            words: offsets[0], probabilities_at: offsets[1], values_at: offsets[2], next_at: offsets[3],
            ..Default::default()
        };
        let mut words = words;
        let size = inhand_policies::CatalogSize { grasps: grasps as usize, objects: objects as usize };
        if let (true, Some(layout)) = (honest, PoliciesLayout::new(size, horizon as usize)) {
            // Sizes that fit, contents random.
            header.words = layout.words() as u64;
            header.probabilities_at = 0;
            header.values_at = layout.values_at() as u64;
            header.next_at = layout.next_at() as u64;
            words.resize(layout.words(), 0x3fe0_0000_0000_0000);
        }
        if let Ok(tables) = PolicyTables::new(&header, &words) {
            for (m, a, b, steps) in ids {
                let (object, a, b) = (ObjectId(u32::from(m)), grasp(a), grasp(b));
                let _ = tables.plan(object, a, b);
                let _ = tables.value_at(object, a, b, steps);
                let _ = tables.next(object, a, b, steps);
                let _ = tables.probability(object, a, b);
                let _ = tables.matrix(object);
            }
        }
    }
}
