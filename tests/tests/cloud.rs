//! `inhand classify --cloud FILE`: a point cloud file (PLY binary, PCD ASCII, XYZ,
//! in mm or metres) of a synthetic object is fitted and classed as its true
//! dimensions are, offline and through a daemon alike; bad files are refused naming
//! where and what.

use inhand_cloud::synthetic::{Scene, cylinder};
use inhand_tests::harness::{Daemon, inhand};
use serde_json::Value;

fn ply(points: &[[f32; 3]]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        points.len()
    )
    .into_bytes();
    for c in points.iter().flatten() {
        out.extend(c.to_le_bytes());
    }
    out
}

fn pcd_metres(points: &[[f32; 3]]) -> String {
    let mut out = format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA ascii\n",
        n = points.len()
    );
    for p in points {
        out.push_str(&format!(
            "{} {} {}\n",
            p[0] / 1000.0,
            p[1] / 1000.0,
            p[2] / 1000.0
        ));
    }
    out
}

fn classify(prefix: Option<&str>, args: &[&str]) -> (i32, Value, String) {
    let mut all = vec!["--json", "classify"];
    all.extend_from_slice(args);
    let (code, out, err) = inhand(prefix, &all, None);
    (code, serde_json::from_str(&out).unwrap_or(Value::Null), err)
}

#[test]
fn a_cloud_file_is_fitted_and_classed_offline_and_through_the_daemon() {
    let dir = tempfile::tempdir().unwrap();
    let daemon = Daemon::start("cloud-cli", "spin", "");
    // A pen (15 x 130 mm) and a can-sized mug body (74 x 105 mm), half seen.
    for (slug, d, l) in [("pen", 15.0, 130.0), ("mug-body", 74.17, 105.33)] {
        let cloud = cylinder(
            d,
            l,
            &Scene {
                points: 4_000,
                ..Scene::default()
            },
        );
        let binary = dir.path().join(format!("{slug}.ply"));
        std::fs::write(&binary, ply(&cloud.points)).unwrap();
        let metres = dir.path().join(format!("{slug}.pcd"));
        std::fs::write(&metres, pcd_metres(&cloud.points)).unwrap();
        let (code, doc, err) = classify(None, &["--cloud", binary.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(doc["class"], slug, "{doc}");
        let fit = &doc["fit"];
        assert_eq!(fit["method"], "cylinder");
        assert_eq!(fit["points"], 4_000);
        assert!((fit["diameter_mm"].as_f64().unwrap() - d).abs() < 2.0, "{fit}");
        assert!((fit["length_mm"].as_f64().unwrap() - l).abs() < 6.0, "{fit}");
        assert!(fit["inlier_fraction"].as_f64().unwrap() > 0.6, "{fit}");
        // The same points in metres, as ASCII PCD, give the same class.
        let (code, in_metres, err) = classify(None, &["--cloud", metres.to_str().unwrap(), "--units", "m"]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(in_metres["class"], slug);
        // Through the daemon: the fit here, the class there; the same answer.
        let (code, served, err) = classify(Some(&daemon.prefix), &["--cloud", binary.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(served, doc);
    }
}

#[test]
fn bad_cloud_files_are_refused_naming_where_and_what() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &[u8]| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let bad = write("bad.xyz", b"1 2 3\n4 5\n");
    let (code, _, err) = classify(None, &["--cloud", &bad]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.xyz, line 2: expected three numbers (x y z), found '4 5'"),
        "{err}"
    );
    let mut points = cylinder(
        15.0,
        130.0,
        &Scene {
            points: 100,
            ..Scene::default()
        },
    )
    .points;
    points[17][2] = f32::NAN;
    let nan = write("nan.ply", &ply(&points));
    let (code, _, err) = classify(None, &["--cloud", &nan]);
    assert_eq!(code, 2);
    assert!(err.contains("point 17 is not finite: ("), "{err}");
    let few = write("few.xyz", b"1 2 3\n4 5 6\n");
    let (code, _, err) = classify(None, &["--cloud", &few]);
    assert_eq!(code, 2);
    assert!(err.contains("2 points: at least 20 are needed"), "{err}");
    let (code, _, err) = classify(None, &["--cloud", "/nonexistent/cloud.ply"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read /nonexistent/cloud.ply"), "{err}");
    // Metres read as millimetres are too small, and the answer says what to do.
    let pcd = write(
        "metres.xyz",
        pcd_metres(
            &cylinder(
                15.0,
                130.0,
                &Scene {
                    points: 200,
                    ..Scene::default()
                },
            )
            .points,
        )
        .as_bytes(),
    );
    let (code, _, err) = classify(None, &["--cloud", &pcd]);
    assert_eq!(code, 2);
    assert!(err.contains("--units m"), "{err}");
    let (code, _, err) = inhand(None, &["classify", "--cloud", &pcd, "--diameter-mm", "15"], None);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn the_daemons_classify_cloud_service_answers_as_the_fit_and_refuses_in_its_words() {
    use inhand_client::prelude::*;
    use inhand_cloud::FitOptions;
    let daemon = Daemon::start("cloud-service", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let objects = inhand_policies::Planner::shipped().objects().clone();
    for (d, l, points) in [
        (15.0, 130.0, 2_000),
        (66.0, 115.0, 20_000),
        (40.0, 133.34, 65_536),
    ] {
        let cloud = cylinder(
            d,
            l,
            &Scene {
                points,
                ..Scene::default()
            },
        )
        .points;
        let (fit, class) = inhand_cloud::classify_cloud(&objects, &cloud, &FitOptions::default()).unwrap();
        let answer = client.classify_cloud(&cloud).unwrap().value;
        assert_eq!(answer.fit, fit, "{d} x {l}, {points} points");
        assert_eq!(answer.classification, class);
    }
    // Refused in the fit's words: before sending (too many) or by the daemon.
    let words = |e: CloudError| e.to_string();
    let many = vec![[1.0f32, 2.0, 3.0]; MAX_CLOUD_POINTS + 1];
    match client.classify_cloud(&many) {
        Err(CallError::Refused(r)) => {
            assert_eq!(r.to_string(), words(CloudError::TooMany(MAX_CLOUD_POINTS + 1)))
        }
        other => panic!("{other:?}"),
    }
    let mut bad = cylinder(
        15.0,
        130.0,
        &Scene {
            points: 500,
            ..Scene::default()
        },
    )
    .points;
    bad[321] = [f32::NAN, 0.0, 1.0];
    let expected = inhand_cloud::fit_cylinder(&bad, &FitOptions::default()).unwrap_err();
    match client.classify_cloud(&bad) {
        Err(CallError::Refused(r)) => assert_eq!(r.to_string(), expected.to_string()),
        other => panic!("{other:?}"),
    }
    for (cloud, what) in [
        (vec![[1.0f32, 2.0, 3.0]; 5], "too few"),
        (vec![[1.0f32, 2.0, 3.0]; 50], "one place"),
    ] {
        let expected = inhand_cloud::fit_cylinder(&cloud, &FitOptions::default()).unwrap_err();
        match client.classify_cloud(&cloud) {
            Err(CallError::Refused(r)) => assert_eq!(r.to_string(), expected.to_string(), "{what}"),
            other => panic!("{what}: {other:?}"),
        }
    }
    // The plans of the request thread are served meanwhile, without allocating.
    let plan = client
        .plan(&PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)))
        .unwrap()
        .value;
    assert!(plan.probability() > 0.0);
    assert_eq!(client.stats().unwrap().value.hot_path_allocations, 0);
}

#[test]
fn every_bad_cloud_field_gets_its_status() {
    use inhand_schemas::*;
    use inhand_tests::harness::RawClient;
    use std::time::Duration;
    let daemon = Daemon::start("cloud-raw", "spin", "");
    let raw = RawClient::<ClassifyCloudEndpoint>::open(&daemon.prefix);
    let cloud = cylinder(
        15.0,
        130.0,
        &Scene {
            points: 3_000,
            ..Scene::default()
        },
    )
    .points;
    let valid = || {
        let mut r: Box<WireClassifyCloudRequest> = bytemuck::zeroed_box();
        r.header = RequestHeader::new(61);
        r.point_count = cloud.len() as u32;
        r.points[..cloud.len()].copy_from_slice(&cloud);
        r
    };
    let send = |r: &WireClassifyCloudRequest| {
        raw.send_bytes(bytemuck::bytes_of(r), Duration::from_secs(10))
            .expect("answered")
    };
    let good = send(&valid());
    assert_eq!((good.header.sequence, good.header.status), (61, status::OK));
    assert_eq!((good.method, good.class), (1, 2), "a cylinder, the pen: {good:?}");
    type Change = Box<dyn Fn(&mut WireClassifyCloudRequest)>;
    let cases: Vec<(&str, Change, u32, u32, u32)> = vec![
        (
            "version 3",
            Box::new(|r| r.header.version = 3),
            status::UNSUPPORTED_VERSION,
            field::VERSION,
            0,
        ),
        (
            "reserved",
            Box::new(|r| r._reserved = 1),
            status::INVALID_FIELD,
            field::RESERVED,
            0,
        ),
        (
            "65,537 points",
            Box::new(|r| r.point_count = 65_537),
            status::CAPACITY_EXCEEDED,
            field::POINT_COUNT,
            0,
        ),
        (
            "u32::MAX points",
            Box::new(|r| r.point_count = u32::MAX),
            status::CAPACITY_EXCEEDED,
            field::POINT_COUNT,
            0,
        ),
        (
            "19 points",
            Box::new(|r| r.point_count = 19),
            status::INVALID_FIELD,
            field::POINT_COUNT,
            0,
        ),
        (
            "NaN at 2999",
            Box::new(|r| r.points[2999][1] = f32::NAN),
            status::INVALID_FIELD,
            field::POINTS,
            2999,
        ),
        (
            "infinity at 0",
            Box::new(|r| r.points[0][0] = f32::INFINITY),
            status::INVALID_FIELD,
            field::POINTS,
            0,
        ),
        (
            "all in one place",
            Box::new(|r| r.points[..3000].fill([5.0, 5.0, 5.0])),
            status::INVALID_FIELD,
            field::POINTS,
            0,
        ),
    ];
    for (what, change, status, field, index) in cases {
        let mut r = valid();
        change(&mut r);
        let answer = send(&r);
        assert_eq!(
            (
                answer.header.status,
                answer.header.bad_field,
                answer.header.bad_index
            ),
            (status, field, index),
            "{what}"
        );
        assert_eq!(
            (answer.class_count, answer.method),
            (0, 0),
            "{what}: no answer in a refusal"
        );
    }
    // A NaN past the count is not read.
    let mut r = valid();
    r.points[3000] = [f32::NAN; 3];
    assert_eq!(send(&r).header.status, status::OK);
}
