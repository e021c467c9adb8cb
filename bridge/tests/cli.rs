//! The `inhand-bridge` command line: the documented configuration, and bad input
//! refused with the key and the value before anything starts. (Being an integration
//! test of this package also makes `cargo test --workspace` build the binary, which
//! the workspace's fleet and ROS 2 tests start.)

use std::process::Command;

fn bridge(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_inhand-bridge"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn help_config_prints_every_key_with_its_default() {
    let (code, out, _) = bridge(&["--help-config"]);
    assert_eq!(code, 0);
    for key in [
        "service_prefix",
        "robot",
        "[zenoh]",
        "mode",
        "connect",
        "listen",
        "multicast_scouting",
        "config_file",
        "[fleet]",
        "publish_interval_s",
        "resync_interval_s",
        "[ros]",
        "domain_id",
        "namespace",
        "node_name",
    ] {
        assert!(out.contains(key), "{key} missing from --help-config");
    }
}

#[test]
fn bad_configuration_is_refused_with_the_key_and_the_value() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bridge.toml");
    std::fs::write(&path, "[fleet]\npublish_interval_s = -1\n").unwrap();
    let (code, _, err) = bridge(&["--config", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("fleet.publish_interval_s = -1: seconds in 0.05-3600"),
        "{err}"
    );
    let (code, _, err) = bridge(&["--robot", "robot one"]);
    assert_eq!(code, 2);
    assert!(err.contains("--robot: robot = \"robot one\""), "{err}");
    let (code, _, err) = bridge(&["--config", "/nonexistent/bridge.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/bridge.toml"), "{err}");
}
