//! Taxonomy, object classes, classifier and the prior table parser.

use inhand_policies::*;

#[test]
fn taxonomy_has_the_33_feix_grasps() {
    let t = Taxonomy::shipped();
    assert_eq!(t.len(), 33);
    let tip = t.grasp(grasp_id!(24)).unwrap();
    assert_eq!((tip.name.as_str(), tip.slug.as_str()), ("Tip Pinch", "tip-pinch"));
    assert_eq!(
        (tip.kind, tip.opposition, tip.thumb),
        (GraspKind::Precision, Opposition::Pad, Thumb::Abducted)
    );
    assert_eq!(
        (tip.vf1.to_string(), tip.vf2.to_string()),
        ("1".to_string(), "2".to_string())
    );
    let tool = t.grasp(grasp_id!(5)).unwrap();
    assert_eq!(tool.vf3.unwrap().to_string(), "(1)");
    assert_eq!(t.grasp(grasp_id!(17)).unwrap().vf2.to_string(), "3-5");
    assert_eq!(t.grasp(grasp_id!(1)).unwrap().vf1.to_string(), "P");
    for g in t.grasps() {
        assert_eq!(t.parse_grasp(&g.slug).unwrap(), g.id);
        assert_eq!(t.parse_grasp(&g.id.to_string()).unwrap(), g.id);
        assert_eq!(t.parse_grasp(&g.name.to_uppercase()).unwrap(), g.id);
    }
    for bad in ["0", "34", "abc", "", "-1", "9999999999999", "tip pinch!"] {
        let err = t.parse_grasp(bad).unwrap_err();
        assert!(err.to_string().contains("1-33"), "{err}");
    }
    assert_eq!(t.parse_grasp("tip pinch").unwrap(), grasp_id!(24));
}

#[test]
fn malformed_taxonomy_is_refused() {
    assert!(Taxonomy::parse("").is_err());
    let bad_id = "[[grasp]]\nid = 2\nname = \"A\"\ntype = \"power\"\nopposition = \"palm\"\nthumb = \"abducted\"\nvf1 = \"P\"\nvf2 = \"2-5\"\n";
    assert!(matches!(
        Taxonomy::parse(bad_id),
        Err(TaxonomyError::Invalid { id: 2, .. })
    ));
    let bad_vf = bad_id.replace("id = 2", "id = 1").replace("2-5", "2-9");
    assert!(Taxonomy::parse(&bad_vf).unwrap_err().to_string().contains("vf2"));
    let bad_kind = bad_id.replace("id = 2", "id = 1").replace("power", "strong");
    assert!(Taxonomy::parse(&bad_kind).is_err());
}

#[test]
fn every_member_object_resolves_to_its_class() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    let expected = [
        ("key", "key"),
        ("mug handle", "mug-handle"),
        ("pen", "pen"),
        ("spoon", "pen"),
        ("test tube", "pen"),
        ("ladle", "ladle"),
        ("marker", "ladle"),
        ("screwdriver", "ladle"),
        ("hammer", "ladle"),
        ("mug body", "mug-body"),
        ("phone", "phone"),
        ("remote control", "phone"),
        ("orange", "orange"),
        ("rubik's cube", "orange"),
        ("book", "book"),
        ("sponge", "book"),
        ("bottle", "bottle"),
        ("can", "bottle"),
        ("spray", "bottle"),
    ];
    for (name, class) in expected {
        for spelling in [name.to_string(), name.to_uppercase(), name.replace(' ', "-")] {
            let id = objects
                .resolve(&spelling)
                .unwrap_or_else(|e| panic!("{spelling}: {e}"));
            assert_eq!(objects.class_of(id).unwrap().slug, class, "{spelling}");
        }
    }
    let total: usize = objects.classes().iter().map(|c| c.members.len()).sum();
    assert_eq!(total, expected.len());
    assert_eq!((objects.class_count(), objects.object_count()), (9, 19));
    let err = objects.resolve("anvil").unwrap_err().to_string();
    assert!(
        err.contains("unknown object 'anvil'") && err.contains("inhand objects"),
        "{err}"
    );
}

#[test]
fn an_object_id_is_stable_and_a_class_is_not_an_object() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    // Class k's first object is object k (the one named as the class), the others
    // follow in file order: what a state directory from per-class days relies on.
    for (k, class) in objects.classes().iter().enumerate() {
        let first = objects.known(ObjectId(k as u32)).unwrap();
        assert_eq!(first.class, ClassId(k as u8));
        assert_eq!(first.name, class.members[0]);
        assert_eq!(slugify(&first.name), class.slug);
    }
    let rest: Vec<&str> = objects.objects()[9..].iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        rest,
        [
            "spoon",
            "test tube",
            "marker",
            "screwdriver",
            "hammer",
            "remote control",
            "rubik's cube",
            "sponge",
            "can",
            "spray"
        ]
    );
    // A class slug that no object is named is refused with the class's objects.
    let text = "[[class]]\nslug = \"writing\"\nname = \"Writing\"\ncompatible = [2, 3]\ndiameter_mm = { mean = 15.0, variance = 15.0 }\nlength_mm = { mean = 130.0, variance = 200.0 }\n[[object]]\nname = \"pen\"\nclass = \"writing\"\ndiameter_mm = 10.0\nlength_mm = 150.0\n[[object]]\nname = \"chalk\"\nclass = \"writing\"\ndiameter_mm = 10.0\nlength_mm = 80.0\n";
    let catalog = ObjectCatalog::parse(text, &t).unwrap();
    let e = catalog.resolve("Writing").unwrap_err().to_string();
    assert_eq!(
        e,
        "'Writing' is a class, not an object: name one of its objects (pen, chalk)"
    );
    assert_eq!(catalog.resolve("chalk").unwrap(), ObjectId(1));
}

#[test]
fn compatible_grasps_follow_fig_4_6() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    let class = |name: &str| objects.class_of(objects.resolve(name).unwrap()).unwrap();
    let ids = |name: &str| {
        class(name)
            .compatible_grasps()
            .iter()
            .map(|g| g.get())
            .collect::<Vec<_>>()
    };
    assert_eq!(ids("mug handle"), vec![6, 7, 8, 9, 25, 30, 31]);
    assert_eq!(
        ids("can"),
        vec![1, 4, 6, 7, 8, 9, 13, 14, 17, 20, 22, 25, 27, 31, 33]
    );
    assert_eq!(ids("pen"), ids("hammer"));
    assert_eq!(
        ids("orange"),
        vec![4, 9, 11, 13, 14, 15, 16, 22, 25, 26, 27, 28, 31, 33]
    );
}

#[test]
fn classifier_recognises_every_class_at_its_table_4_4_means() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    for (i, class) in objects.classes().iter().enumerate() {
        let c = objects
            .classify(class.diameter_mm.mean, class.length_mm.mean)
            .unwrap();
        assert_eq!(c.class, ClassId(i as u8), "{} at its means", class.slug);
        let sum: f64 = c.posterior[..c.count].iter().sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(
            c.posterior[i] > 0.5,
            "{}: posterior {}",
            class.slug,
            c.posterior[i]
        );
    }
    // A pen-sized cylinder, and one far from every class: still a proper posterior.
    let pen = objects.classify(15.0, 130.0).unwrap();
    assert_eq!(objects.class(pen.class).unwrap().slug, "pen");
    let far = objects.classify(9000.0, 9000.0).unwrap();
    assert!((far.posterior[..far.count].iter().sum::<f64>() - 1.0).abs() < 1e-12);
    for (d, l) in [
        (f64::NAN, 10.0),
        (10.0, f64::NAN),
        (-1.0, 10.0),
        (0.0, 10.0),
        (10.0, f64::INFINITY),
        (1e5, 1.0),
    ] {
        assert!(objects.classify(d, l).is_err(), "{d} x {l}");
    }
}

#[test]
fn prior_table_round_trips_through_text() {
    let table = ExpertTable::shipped();
    let text = table.to_text("a comment\nanother");
    assert_eq!(ExpertTable::parse(&text).unwrap(), table);
    assert!(text.starts_with("# a comment\n# another\n"));
}

fn fault(text: &str) -> (usize, usize, String) {
    let e = ExpertTable::parse(text).unwrap_err();
    (e.line, e.column, e.message)
}

#[test]
fn malformed_prior_tables_name_line_and_column() {
    // Unknown symbol.
    let (l, c, m) = fault("grasps 3\n2 | a\n3 | N x\n");
    assert_eq!((l, c), (3, 7));
    assert!(m.contains("'x'") && m.contains("3-2"), "{m}");
    // No header.
    let (l, c, m) = fault("# only a comment\n2 | a\n");
    assert_eq!((l, c), (2, 1));
    assert!(m.contains("grasps N"), "{m}");
    // Bad count.
    let (l, c, _) = fault("grasps many\n");
    assert_eq!((l, c), (1, 8));
    // Wrong row number.
    let (l, c, m) = fault("grasps 3\n3 | a a\n");
    assert_eq!((l, c), (2, 1));
    assert!(m.contains("expected row 2"), "{m}");
    // Too few entries: the column just past the row's end.
    let (l, c, m) = fault("grasps 3\n2 | a\n3 | a\n");
    assert_eq!((l, c), (3, 6));
    assert!(m.contains("needs 2 entries"), "{m}");
    // Too many entries.
    let (l, c, _) = fault("grasps 3\n2 | a h\n");
    assert_eq!((l, c), (2, 7));
    // Missing '|'.
    let (l, c, _) = fault("grasps 3\n2 a\n");
    assert_eq!((l, c), (2, 3));
    // Table ends early.
    let (l, _, m) = fault("grasps 4\n2 | a\n3 | a a\n");
    assert_eq!(l, 4);
    assert!(m.contains("row 4"), "{m}");
    // Rows beyond the count.
    let (l, _, _) = fault("grasps 2\n2 | a\n3 | a a\n");
    assert_eq!(l, 3);
    // Comments and blank lines are fine anywhere; lowercase n is not a symbol.
    assert!(ExpertTable::parse("\n# x\ngrasps 2 # two\n\n2 | N # fine\n").is_ok());
    assert_eq!(fault("grasps 2\n2 | n\n").1, 5);
}

#[test]
fn a_table_of_the_wrong_size_does_not_build_a_planner() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    let small = ExpertTable::parse("grasps 2\n2 | a\n").unwrap();
    let err = Planner::new(t, objects, small, PlannerConfig::default()).unwrap_err();
    assert!(
        err.to_string().contains("2 grasps") && err.to_string().contains("33"),
        "{err}"
    );
}

#[test]
fn a_users_table_changes_the_plans() {
    // Make 9 <-> 8 impossible: the coke-can plan must find another way.
    let mut table = ExpertTable::shipped();
    table.set(grasp_id!(9), grasp_id!(8), Category::Impossible);
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    let planner = Planner::new(
        t,
        objects,
        ExpertTable::parse(&table.to_text("")).unwrap(),
        PlannerConfig::default(),
    )
    .unwrap();
    let can = planner.objects().resolve("can").unwrap();
    let plan = planner
        .plan(
            &PlanRequest::new(can, grasp_id!(9), grasp_id!(8)),
            &mut planner.scratch(),
        )
        .unwrap();
    assert_eq!(plan.transitions(), 2);
    assert!((plan.probability() - 0.64).abs() < 1e-12);
}

#[test]
fn the_shipped_objects_are_table_4_3s_with_table_4_2s_cylinders() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    // Table 4.2, in centimetres: (diameter, length); the phone and the remote share a row.
    let table_4_2 = [
        ("key", 1, 6),
        ("mug handle", 1, 4),
        ("pen", 1, 15),
        ("spoon", 1, 9),
        ("test tube", 2, 17),
        ("ladle", 2, 15),
        ("marker", 2, 15),
        ("screwdriver", 2, 10),
        ("hammer", 2, 25),
        ("mug body", 7, 10),
        ("phone", 5, 14),
        ("remote control", 5, 14),
        ("orange", 7, 7),
        ("rubik's cube", 6, 6),
        ("book", 15, 2),
        ("sponge", 10, 2),
        ("bottle", 9, 25),
        ("can", 7, 12),
        ("spray", 5, 13),
    ];
    assert_eq!(objects.objects().len(), 19);
    for (name, d, l) in table_4_2 {
        let known = objects.object(name).unwrap();
        assert_eq!(known.name, name);
        assert_eq!(
            (known.diameter_mm, known.length_mm),
            (f64::from(d) * 10.0, f64::from(l) * 10.0)
        );
        // Its class is the one its name resolves to, and lists it.
        assert_eq!(
            objects.class_of(objects.resolve(name).unwrap()).unwrap().slug,
            objects.class(known.class).unwrap().slug
        );
        assert!(objects.class(known.class).unwrap().members.contains(&known.name));
    }
    assert!(objects.object("RUBIK'S CUBE").is_some());
    assert!(objects.object("anvil").is_none());
}

#[test]
fn a_bad_object_entry_is_refused_with_its_name() {
    let t = Taxonomy::shipped();
    let class = "[[class]]\nslug = \"pen\"\nname = \"Pen\"\ncompatible = [2, 3]\ndiameter_mm = { mean = 15.0, variance = 15.0 }\nlength_mm = { mean = 130.0, variance = 200.0 }\n";
    let object = |name: &str, class: &str, d: &str| {
        format!("[[object]]\nname = \"{name}\"\nclass = \"{class}\"\ndiameter_mm = {d}\nlength_mm = 150.0\n")
    };
    let refused = |text: String| ObjectCatalog::parse(&text, &t).unwrap_err().to_string();
    let e = refused(format!("{class}{}", object("pen", "mug", "10.0")));
    assert!(e.contains("object 'pen'") && e.contains("no class 'mug'"), "{e}");
    let e = refused(format!(
        "{class}{}{}",
        object("pen", "pen", "10.0"),
        object("Pen", "pen", "12.0")
    ));
    assert!(e.contains("two objects have this name"), "{e}");
    let e = refused(format!("{class}{}", object("stylus", "pen", "nan")));
    assert!(
        e.contains("object 'stylus'") && e.contains("diameter NaN mm"),
        "{e}"
    );
    let e = refused(format!("{class}{}", object("!!", "pen", "10.0")));
    assert!(e.contains("a name needs a letter"), "{e}");
    let e = refused(class.to_string());
    assert!(
        e.contains("class 'pen'") && e.contains("no [[object]] of this class"),
        "{e}"
    );
    let ok = ObjectCatalog::parse(&format!("{class}{}", object("Stylus", "pen", "9.5")), &t).unwrap();
    assert_eq!(ok.classes()[0].members, ["stylus"]);
}
