//! `inhand hands` and `--hand`: the shipped profiles are listed with what each holds
//! and why not the rest; an offline plan for the four-fingered hand avoids what it
//! cannot hold; a profile file works; a bad hand is refused naming it.

use inhand_tests::harness::inhand;
use serde_json::Value;

#[test]
fn hands_lists_the_profiles_and_why_a_grasp_is_not_held() {
    let (code, out, err) = inhand(None, &["--json", "hands"], None);
    assert_eq!(code, 0, "{err}");
    let doc: Value = serde_json::from_str(&out).unwrap();
    let hands = doc["hands"].as_array().unwrap();
    assert_eq!(hands[0]["name"], "shadow");
    assert_eq!(hands[0]["default"], true);
    assert_eq!(hands[0]["holds"].as_array().unwrap().len(), 33);
    let allegro = &hands[1];
    assert_eq!(allegro["name"], "allegro");
    let lost: Vec<u64> = allegro["does_not_hold"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["grasp"].as_u64().unwrap())
        .collect();
    assert_eq!(lost, [6, 12, 13, 17, 19, 22]);
    assert!(
        allegro["does_not_hold"][0]["why"]
            .as_str()
            .unwrap()
            .contains("little")
    );
    let (code, table, _) = inhand(None, &["hands"], None);
    assert_eq!(code, 0);
    assert!(
        table.contains("allegro: four-fingered hand") && table.contains("holds 27 of 33 grasps"),
        "{table}"
    );
}

#[test]
fn an_offline_plan_for_another_hand_avoids_what_it_cannot_hold() {
    let plan = |hand: &[&str]| {
        let mut args = vec!["--json"];
        args.extend_from_slice(hand);
        args.extend_from_slice(&["plan", "--object", "pen", "--from", "8", "--to", "15"]);
        let (code, out, err) = inhand(None, &args, None);
        assert_eq!(code, 0, "{err}");
        let doc: Value = serde_json::from_str(&out).unwrap();
        doc["sequence"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g.as_u64().unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(plan(&[]), [8, 6, 22, 2, 15]);
    assert_eq!(plan(&["--hand", "shadow"]), [8, 6, 22, 2, 15]);
    let allegro = plan(&["--hand", "allegro"]);
    assert!(
        !allegro.contains(&6) && !allegro.contains(&22) && allegro.last() == Some(&15),
        "{allegro:?}"
    );
    // A profile file of one's own: the Shadow hand's parts, minus grasp 6.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(
        &file,
        "name = \"mine\"\nparts = [\"palm\", \"thumb\", \"index\", \"middle\", \"ring\", \"little\"]\n[grasps]\nremove = [6]\n",
    )
    .unwrap();
    let mine = plan(&["--hand", file.to_str().unwrap()]);
    assert!(!mine.contains(&6) && mine.last() == Some(&15), "{mine:?}");
}

#[test]
fn a_bad_hand_is_refused_naming_it() {
    // (`inhand` of the harness adds --offline; the last case names a prefix instead.)
    for (args, says) in [
        (
            vec![
                "--hand", "barrett", "plan", "--object", "pen", "--from", "8", "--to", "15",
            ],
            "--hand barrett: unknown hand 'barrett'",
        ),
        (
            vec![
                "--hand",
                "/no/such/hand.toml",
                "plan",
                "--object",
                "pen",
                "--from",
                "8",
                "--to",
                "15",
            ],
            "--hand /no/such/hand.toml:",
        ),
        (
            vec![
                "--hand", "allegro", "plan", "--object", "pen", "--from", "8", "--to", "15",
            ],
            "--hand needs --offline",
        ),
    ] {
        let offline = !args.contains(&"allegro");
        let (code, _, err) = inhand((!offline).then_some("inhand-test-hands-none"), &args, None);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
