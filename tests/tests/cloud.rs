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
