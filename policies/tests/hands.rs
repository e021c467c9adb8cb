//! Hand profiles: the shipped ones parse; the Shadow hand changes nothing; the
//! four-fingered hand loses exactly the grasps the digit rule says, and plans for it
//! never pass through one it cannot hold; overrides and bad profiles.

use inhand_policies::*;

fn planner_for(hand: &HandProfile) -> Planner {
    let taxonomy = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&taxonomy).for_hand(hand);
    Planner::new(
        taxonomy,
        objects,
        ExpertTable::shipped(),
        PlannerConfig::default(),
    )
    .unwrap()
}

#[test]
fn the_shadow_hand_holds_every_grasp_and_changes_no_answer() {
    let t = Taxonomy::shipped();
    let shadow = HandProfile::shipped("shadow", &t).unwrap();
    assert_eq!(shadow, HandProfile::default_hand(&t));
    assert_eq!(shadow.grasps().count(), 33);
    assert_eq!(shadow.parts().collect::<Vec<_>>(), HAND_PARTS);
    let (today, with_hand) = (Planner::shipped(), planner_for(&shadow));
    assert_eq!(today.catalog_fingerprint(), with_hand.catalog_fingerprint());
    assert_eq!(with_hand.objects().hand(), "shadow");
    let mut scratch = today.scratch();
    for m in 0..19u32 {
        for a in GraspId::all() {
            for b in GraspId::all() {
                let request = PlanRequest::new(ObjectId(m), a, b);
                assert_eq!(
                    today.plan(&request, &mut scratch).unwrap(),
                    with_hand.plan(&request, &mut scratch).unwrap()
                );
            }
        }
    }
}

#[test]
fn the_four_fingered_hand_loses_what_the_digit_rule_says() {
    let t = Taxonomy::shipped();
    let allegro = HandProfile::shipped("allegro", &t).unwrap();
    // No little finger: the pad grasps of four fingers against the thumb (6, 12, 13,
    // 19, 22) and the index finger extension, whose other three fingers wrap (17).
    let lost: Vec<u8> = GraspId::all()
        .filter(|g| !allegro.can_hold(*g))
        .map(|g| g.get())
        .collect();
    assert_eq!(lost, [6, 12, 13, 17, 19, 22]);
    for g in t.grasps() {
        let why = HandProfile::rule(g, 0b1_1111);
        assert_eq!(why.is_ok(), allegro.can_hold(g.id), "grasp {}: {why:?}", g.id);
        if let Err(why) = why {
            assert!(why.to_string().contains("little"), "grasp {}: {why}", g.id);
        }
    }
    // Its plans never pass through a grasp it cannot hold, and the catalog differs.
    let planner = planner_for(&allegro);
    assert_ne!(
        planner.catalog_fingerprint(),
        Planner::shipped().catalog_fingerprint()
    );
    let mut scratch = planner.scratch();
    let mut reachable = 0;
    for m in 0..19u32 {
        for a in GraspId::all() {
            for b in GraspId::all() {
                let plan = planner
                    .plan(&PlanRequest::new(ObjectId(m), a, b), &mut scratch)
                    .unwrap();
                // (A zero-step plan, from = to, is the start itself, as for a grasp
                // an object class cannot take.)
                if !plan.is_unreachable() && plan.transitions() > 0 {
                    reachable += 1;
                    assert!(
                        plan.grasps().all(|g| allegro.can_hold(g)),
                        "{m}: {a} -> {b}: {plan:?}"
                    );
                }
            }
        }
    }
    assert!(reachable > 1_000, "{reachable}");
    // The pipette case (8 -> 6 -> 22 -> 2 -> 15 on the Shadow hand) goes another way.
    let pen = planner.objects().resolve("pen").unwrap();
    let plan = planner
        .plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), &mut scratch)
        .unwrap();
    assert!(!plan.is_unreachable() && !plan.grasps().any(|g| g == grasp_id!(6) || g == grasp_id!(22)));
}

#[test]
fn overrides_add_and_remove_grasps() {
    let t = Taxonomy::shipped();
    let text = "name = \"mine\"\nparts = [\"palm\", \"thumb\", \"index\", \"middle\", \"ring\"]\n\
                [grasps]\nadd = [22, \"prismatic-4-finger\"]\nremove = [\"tip-pinch\"]\n";
    let hand = HandProfile::parse(text, &t).unwrap();
    assert!(hand.can_hold(grasp_id!(22)) && hand.can_hold(grasp_id!(6)));
    assert!(!hand.can_hold(grasp_id!(24)));
    assert_eq!(hand.grasps().count(), 33 - 6 + 2 - 1);
}

#[test]
fn bad_profiles_are_refused_naming_the_value() {
    let t = Taxonomy::shipped();
    for (text, says) in [
        (
            "name = \"h\"\nparts = [\"tail\"]\n",
            "part 'tail' is not one of palm",
        ),
        (
            "name = \"h\"\nparts = [\"thumb\", \"thumb\"]\n",
            "part 'thumb' is listed twice",
        ),
        ("name = \"h\"\nparts = [\"palm\"]\n", "at least one digit"),
        ("name = \"\"\nparts = [\"thumb\"]\n", "the name is empty"),
        (
            "name = \"h\"\nparts = [\"thumb\"]\n[grasps]\nadd = [34]\n",
            "grasps.add: unknown grasp '34'",
        ),
        (
            "name = \"h\"\nparts = [\"thumb\"]\n[grasps]\nremove = [1.5]\n",
            "grasps.remove entry 1.5 is not a grasp id or name",
        ),
        (
            "name = \"h\"\nparts = [\"thumb\"]\nfingers = 3\n",
            "unknown field `fingers`",
        ),
        ("parts = [\"thumb\"]\n", "missing field `name`"),
    ] {
        let error = HandProfile::parse(text, &t).unwrap_err().to_string();
        assert!(error.contains(says), "{text:?}: {error}");
    }
    let unknown = HandProfile::shipped("barrett", &t).unwrap_err().to_string();
    assert!(
        unknown.contains("'barrett'") && unknown.contains("shadow and allegro"),
        "{unknown}"
    );
}
