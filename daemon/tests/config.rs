//! `inhandd` refuses a bad configuration with the key at fault and exit code 2.
//!
//! (This test also makes `cargo test --workspace` build the `inhandd` binary that the
//! workspace-level daemon tests start.)

#[test]
fn bad_configuration_is_refused_with_the_key() {
    for (config, needle) in [
        ("colour = 1\n", "colour"),
        ("[planner]\nprior_weight = nan\n", "planner.prior_weight"),
        (
            "[planner]\npolicy_prior_weight = nan\n",
            "planner.policy_prior_weight",
        ),
        (
            "[planner]\npolicy_prior_weight = 0.0\n",
            "planner.policy_prior_weight",
        ),
        ("[planner]\nhorizon = 0\n", "planner.horizon"),
        ("[serving]\nmode = \"fast\"\n", "fast"),
        ("[learner]\nqueue_capacity = -5\n", "learner.queue_capacity"),
        ("[serving]\ncpu = 5000\n", "serving.cpu"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, config).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_inhandd"))
            .arg("--config")
            .arg(&path)
            .arg("--state-dir")
            .arg(dir.path().join("state"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{config}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{config}: {stderr}");
    }
}

#[test]
fn help_config_prints_every_documented_key() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_inhandd"))
        .arg("--help-config")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for key in [
        "service_prefix",
        "horizon",
        "prior_weight",
        "policy_prior_weight",
        "mode",
        "spin_window_us",
        "max_clients",
        "queue_capacity",
        "summary_interval_s",
    ] {
        assert!(text.contains(key), "{key} missing from --help-config: {text}");
    }
    // What it prints is itself a valid configuration.
    let uncommented: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let config = uncommented.replace("state_dir = \"...\"", "state_dir = \"/tmp/x\"");
    assert!(
        inhand_daemon::DaemonConfig::from_toml(&config).is_ok(),
        "{config}"
    );
}
