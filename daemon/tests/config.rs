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

#[test]
fn the_environment_is_a_layer_between_the_files_and_the_flags() {
    use inhand_daemon::{ConfigLayer, DaemonConfig, ServingLayer, ServingMode};
    let file =
        ConfigLayer::from_toml("[planner]\nhorizon = 5\n[serving]\nmode = \"event\"\nmax_clients = 8\n")
            .unwrap();
    let env = ConfigLayer::from_env([
        ("INHANDD_PLANNER__HORIZON".to_string(), "6".to_string()),
        ("INHANDD_SERVING__MODE".into(), "spin".into()),
        ("INHANDD_STATE_DIR".into(), "/tmp/inhand-env".into()),
        // Not a configuration key of this daemon's prefix: ignored.
        ("INHAND_LOG".into(), "debug".into()),
    ])
    .unwrap();
    let flags = ConfigLayer {
        serving: ServingLayer {
            mode: Some(ServingMode::Adaptive),
            ..Default::default()
        },
        ..Default::default()
    };
    let config = DaemonConfig::from_layers([file, env, flags]).unwrap();
    assert_eq!(config.planner.horizon, 6, "the environment replaces the file");
    assert_eq!(
        config.mode,
        ServingMode::Adaptive,
        "the flags replace the environment"
    );
    assert_eq!(config.services.max_clients, 8, "the file's other keys stay");
    assert_eq!(config.state_dir, std::path::PathBuf::from("/tmp/inhand-env"));
}

#[test]
fn a_bad_environment_variable_is_refused_naming_it() {
    for (variable, value, needle) in [
        ("INHANDD_SERVING__COLOUR", "1", "INHANDD_SERVING__COLOUR"),
        ("INHANDD_SERVING__MODE", "fast", "fast"),
        ("INHANDD_PLANNER__HORIZON", "0", "planner.horizon = 0"),
        ("INHANDD_PLANNER__PRIOR_WEIGHT", "nan", "planner.prior_weight"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_inhandd"))
            .arg("--state-dir")
            .arg(dir.path().join("state"))
            .env(variable, value)
            .env("XDG_CONFIG_HOME", dir.path())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{variable}={value}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{variable}={value}: {stderr}");
    }
}
