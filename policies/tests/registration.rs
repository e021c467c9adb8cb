//! Objects registered at run time: a planner that registered them learns exactly as
//! one whose catalog had them from the start, and bad registrations are refused in
//! sentences that name what was wrong, changing nothing.

use inhand_policies::*;
use rand::{Rng, SeedableRng};

const EXTRA: &str = "
[[object]]
name = \"stylus\"
class = \"pen\"
diameter_mm = 9.0
length_mm = 140.0

[[object]]
name = \"red mug\"
class = \"mug-body\"
diameter_mm = 80.0
length_mm = 95.0
";

fn outcomes(planner: &Planner, seed: u64, count: usize) -> Vec<Outcome> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let objects = planner.objects().object_count() as u32;
    let mut out = Vec::new();
    while out.len() < count {
        let object = ObjectId(rng.random_range(0..objects));
        let held = planner.objects().class_of(object).unwrap().compatible_grasps();
        let (from, to) = (
            held[rng.random_range(0..held.len())],
            held[rng.random_range(0..held.len())],
        );
        if from != to {
            out.push(Outcome {
                object,
                from,
                to,
                success: rng.random_bool(0.6),
            });
        }
    }
    out
}

fn bits(planner: &Planner) -> Vec<u64> {
    (0..planner.objects().object_count() as u32)
        .flat_map(|m| {
            planner
                .model()
                .matrix(ObjectId(m))
                .unwrap()
                .iter()
                .map(|p| p.to_bits())
        })
        .collect()
}

#[test]
fn a_registered_object_learns_as_one_of_the_catalog_from_the_start() {
    let t = Taxonomy::shipped();
    let with = ObjectCatalog::parse(&format!("{SHIPPED_OBJECTS}{EXTRA}"), &t).unwrap();
    let mut from_start =
        Planner::new(t.clone(), with, ExpertTable::shipped(), PlannerConfig::default()).unwrap();
    let mut registered = Planner::shipped();
    // Trials before the registration, the mug body's among them (alone in its class
    // until the red mug joins it), then after.
    let before = outcomes(&registered, 1, 400);
    let mug_body = registered.objects().resolve("mug body").unwrap();
    let mug_trials: Vec<Outcome> = outcomes(&registered, 2, 2000)
        .into_iter()
        .filter(|o| o.object == mug_body)
        .collect();
    assert!(!mug_trials.is_empty());
    for planner in [&mut registered, &mut from_start] {
        planner.fold_outcomes(&before).unwrap();
        planner.fold_outcomes(&mug_trials).unwrap();
    }
    let stylus = registered
        .register_object("Stylus", 9.0, 140.0, Some(ClassId(2)), 64)
        .unwrap();
    let mug = registered
        .register_object("red mug", 80.0, 95.0, None, 64)
        .unwrap();
    assert_eq!((stylus.id, mug.id), (ObjectId(19), ObjectId(20)));
    assert_eq!(
        registered.objects().class(mug.class).unwrap().slug,
        "mug-body",
        "classified"
    );
    assert_eq!(registered.objects().objects(), from_start.objects().objects());
    assert_eq!(bits(&registered), bits(&from_start));
    let after = outcomes(&registered, 3, 600);
    for planner in [&mut registered, &mut from_start] {
        planner.fold_outcomes(&after).unwrap();
    }
    assert_eq!(bits(&registered), bits(&from_start));
    assert_eq!(registered.model().fingerprint(), from_start.model().fingerprint());
    let mut scratch = registered.scratch();
    for m in 0..21u32 {
        for (from, to) in [(8, 15), (9, 8), (6, 22), (1, 33)] {
            let request = PlanRequest::new(
                ObjectId(m),
                GraspId::new(from).unwrap(),
                GraspId::new(to).unwrap(),
            );
            assert_eq!(
                format!("{:?}", registered.plan(&request, &mut scratch)),
                format!("{:?}", from_start.plan(&request, &mut from_start.scratch())),
                "object {m}: {from} -> {to}"
            );
        }
    }
}

#[test]
fn bad_registrations_renames_and_retirements_are_refused_changing_nothing() {
    let mut planner = Planner::shipped();
    let before = bits(&planner);
    let e = |r: Result<Registered, ObjectChangeError>| r.unwrap_err().to_string();
    assert_eq!(
        e(planner.register_object("Can", 60.0, 120.0, None, 64)),
        "the name 'can' is object 17's already"
    );
    assert!(
        e(planner.register_object("", 60.0, 120.0, None, 64)).starts_with("object name '' is not a name")
    );
    assert!(e(planner.register_object(&"x".repeat(33), 60.0, 120.0, None, 64)).contains("1 to 32 bytes"));
    assert!(e(planner.register_object("jar;", 60.0, 120.0, None, 64)).starts_with("object name 'jar;'"));
    assert_eq!(
        e(planner.register_object("jar", f64::NAN, 120.0, None, 64)),
        "diameter NaN mm is not a finite length in (0, 10000] mm"
    );
    assert_eq!(
        e(planner.register_object("jar", 60.0, -1.0, Some(ClassId(8)), 64)),
        "length -1 mm is not a finite length in (0, 10000] mm"
    );
    assert!(e(planner.register_object("jar", 60.0, 1e6, None, 64)).starts_with("length 1000000 mm"));
    assert!(
        e(planner.register_object("jar", 60.0, 120.0, Some(ClassId(9)), 64)).starts_with("unknown class '9'")
    );
    assert_eq!(
        e(planner.register_object("orange", 60.0, 120.0, Some(ClassId(8)), 64)),
        "the name 'orange' is object 6's already"
    );
    assert_eq!(
        e(planner.register_object("jar", 60.0, 120.0, None, 19)),
        "the catalog holds 19 objects, as many as it can"
    );
    assert_eq!(planner.objects().object_count(), 19);
    assert_eq!(bits(&planner), before);
    assert!(planner.objects().class_by_slug("mug body").is_ok());
    assert_eq!(
        planner.objects().class_by_slug("jar").unwrap_err().to_string(),
        "unknown class 'jar': expected one of key, mug-handle, pen, ladle, mug-body, phone, orange, book, bottle"
    );
    // Retired: kept, still planned for, its outcomes refused; its name given up
    // only when said.
    let spray = planner.objects().resolve("spray").unwrap();
    planner.retire_object(spray, false).unwrap();
    let trial = Outcome {
        object: spray,
        from: grasp_id!(9),
        to: grasp_id!(8),
        success: true,
    };
    assert_eq!(planner.check_outcome(trial), Err(FoldError::Retired(spray)));
    assert_eq!(
        FoldError::Retired(spray).to_string(),
        "object 18 is retired: its history is kept, it learns no more"
    );
    assert!(
        planner
            .plan(
                &PlanRequest::new(spray, grasp_id!(9), grasp_id!(8)),
                &mut planner.scratch()
            )
            .is_ok()
    );
    assert_eq!(
        e(planner.register_object("spray", 60.0, 120.0, None, 64)),
        "the name 'spray' is object 18's already"
    );
    assert_eq!(
        planner.retire_object(spray, true).unwrap_err().to_string(),
        "object 18 is retired already"
    );
    let can = planner.objects().resolve("can").unwrap();
    planner.retire_object(can, true).unwrap();
    assert!(planner.objects().resolve("can").is_err(), "its name given up");
    let new_can = planner.register_object("can", 66.0, 115.0, None, 64).unwrap();
    assert_eq!(new_can.id, ObjectId(19));
    // Renames keep the id.
    planner.rename_object(new_can.id, "Tin can").unwrap();
    assert_eq!(planner.objects().resolve("tin can"), Ok(new_can.id));
    assert_eq!(
        planner
            .rename_object(new_can.id, "bottle")
            .unwrap_err()
            .to_string(),
        "the name 'bottle' is object 8's already"
    );
}
