//! The house's rules, checked from Cargo's own view of the workspace: dependencies
//! point down the layout, and a controller that links `inhand-client` compiles no
//! CLI, plotting stack, benchmark machinery or daemon.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn cargo(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("running cargo");
    assert!(
        out.status.success(),
        "cargo {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

#[test]
fn the_client_links_no_cli_plotting_bench_or_daemon_crate() {
    let tree = cargo(&[
        "tree",
        "--offline",
        "-p",
        "inhand-client",
        "-e",
        "normal",
        "--prefix",
        "none",
    ]);
    let crates: Vec<&str> = tree.lines().filter_map(|l| l.split_whitespace().next()).collect();
    for banned in [
        "clap",
        "plotters",
        "image",
        "indicatif",
        "hdrhistogram",
        "tempfile",
        "core_affinity",
        "inhand-daemon",
        "inhand-cli",
        "inhand-state",
        "inhand-benches",
        // The cylinder fit: a client sends clouds, the daemon fits them.
        "inhand-cloud",
        // The planner's simulations and key-grasp analysis are default features
        // the client leaves off.
        "rand",
        "nalgebra",
    ] {
        assert!(!crates.contains(&banned), "inhand-client links {banned}:\n{tree}");
    }
    assert!(crates.contains(&"iceoryx2") && crates.contains(&"inhand-schemas"));
}

#[test]
fn dependencies_point_down_the_layout() {
    // Each crate and the workspace crates it may depend on (normal and build
    // dependencies), as the layout in BEST_PRACTICES.md has it.
    let allowed: BTreeMap<&str, &[&str]> = [
        ("inhand-policies", &[][..]),
        // The cylinder fit of point clouds: geometry over the planner's classifier.
        ("inhand-cloud", &["inhand-policies"][..]),
        ("inhand-schemas", &["inhand-policies"][..]),
        ("inhand-state", &["inhand-policies"][..]),
        (
            "inhand-daemon",
            &[
                "inhand-policies",
                "inhand-cloud",
                "inhand-schemas",
                "inhand-state",
            ][..],
        ),
        ("inhand-client", &["inhand-policies", "inhand-schemas"][..]),
        // The bridge sits beside the daemon and talks to it as a client does.
        (
            "inhand-bridge",
            &[
                "inhand-policies",
                "inhand-schemas",
                "inhand-state",
                "inhand-client",
            ][..],
        ),
        (
            "inhand-cli",
            &[
                "inhand-policies",
                "inhand-cloud",
                "inhand-schemas",
                "inhand-state",
                "inhand-client",
            ][..],
        ),
        (
            "inhand-benches",
            &[
                "inhand-policies",
                "inhand-cloud",
                "inhand-schemas",
                "inhand-state",
                "inhand-client",
                "inhand-daemon",
                "inhand-cli",
            ][..],
        ),
    ]
    .into_iter()
    .collect();
    let metadata: Value = serde_json::from_str(&cargo(&[
        "metadata",
        "--offline",
        "--no-deps",
        "--format-version",
        "1",
    ]))
    .unwrap();
    let packages = metadata["packages"].as_array().unwrap();
    for package in packages {
        let name = package["name"].as_str().unwrap();
        if name == "inhand-tests" {
            continue; // workspace tests may use anything
        }
        let may = allowed
            .get(name)
            .unwrap_or_else(|| panic!("{name} is not in the layout"));
        for dep in package["dependencies"].as_array().unwrap() {
            let dep_name = dep["name"].as_str().unwrap();
            let kind = dep["kind"].as_str().unwrap_or("normal");
            if dep_name.starts_with("inhand-") && kind != "dev" {
                assert!(
                    may.contains(&dep_name),
                    "{name} depends on {dep_name}, which is not below it"
                );
            }
        }
    }
    assert_eq!(
        packages.len(),
        allowed.len() + 1,
        "every crate of the workspace is in the layout"
    );
}

/// The `.rs` files under `dir` (recursively), with their text.
fn sources(dir: &Path) -> Vec<(PathBuf, String)> {
    sources_with(dir, &["rs"])
}

/// The files under `dir` (recursively) with one of `extensions`, with their text.
fn sources_with(dir: &Path, extensions: &[&str]) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .extension()
                .is_some_and(|e| extensions.iter().any(|x| e == *x))
            {
                let text = std::fs::read_to_string(&path).unwrap();
                out.push((path, text));
            }
        }
    }
    out
}

#[test]
fn every_iceoryx2_node_is_made_by_create_node() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let one_place = root.join("schemas/src/services.rs");
    for krate in [
        "policies", "schemas", "state", "daemon", "client", "cli", "benches", "tests",
    ] {
        for (path, text) in sources(&root.join(krate)) {
            if path == one_place || path.ends_with("tests/tests/layout.rs") {
                continue;
            }
            assert!(
                !text.contains("NodeBuilder"),
                "{} makes an iceoryx2 node itself: use inhand_schemas::services::create_node",
                path.display()
            );
        }
    }
}

#[test]
fn the_state_directory_is_opened_only_through_dir_rs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let opening = [
        "OpenOptions::new()",
        "File::open(",
        "File::create(",
        "fs::read(",
        "fs::read_to_string(",
        "fs::write(",
    ];
    for (path, text) in sources(&root.join("state/src")) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name == "dir.rs" || name.starts_with("tests") {
            continue;
        }
        for call in opening {
            assert!(
                !text.contains(call),
                "{} opens a file with {call}: go through state/src/dir.rs (nofollow, read, create_new)",
                path.display()
            );
        }
    }
}

#[test]
fn network_tests_stay_on_loopback_with_multicast_scouting_off() {
    // Every test or bench that configures Zenoh (a bridge's [zenoh] table or a Zenoh
    // session of its own) names 127.0.0.1 endpoints and turns multicast scouting off,
    // so nothing is sent outside 127.0.0.0/8.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut checked = 0;
    for dir in ["tests", "python/tests", "benches"] {
        for (path, text) in sources_with(&root.join(dir), &["rs", "py"]) {
            if path.ends_with("tests/layout.rs")
                || !(text.contains("[zenoh]") || text.contains("zenoh.Config()"))
            {
                continue;
            }
            checked += 1;
            let name = path.display();
            assert!(
                text.contains("multicast_scouting = false")
                    || text.contains("\"scouting/multicast/enabled\", \"false\""),
                "{name} configures Zenoh without turning multicast scouting off"
            );
            for endpoint in text.split("tcp/").skip(1) {
                assert!(
                    endpoint.starts_with("127.0.0.1") || endpoint.starts_with("{"),
                    "{name} names a Zenoh endpoint outside loopback: tcp/{}",
                    &endpoint[..endpoint.len().min(20)]
                );
            }
        }
    }
    assert!(
        checked >= 4,
        "only {checked} files configure Zenoh: is this check still looking?"
    );
}
