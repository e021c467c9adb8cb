//! The example controller runs against a real daemon and the daemon learns from it.

use inhand_tests::harness::{Daemon, target_dir};

#[test]
fn the_example_controller_drives_the_daemon() {
    let daemon = Daemon::start("example", "adaptive", "");
    let controller = target_dir().join("examples").join("controller");
    assert!(
        controller.exists(),
        "build the examples with `cargo test --workspace`"
    );
    let out = std::process::Command::new(controller)
        .args([daemon.prefix.as_str(), "40"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("after 40 episodes"), "{text}");
    let folded: u64 = text
        .split("events folded ")
        .nth(1)
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no event count in: {text}"));
    assert!(folded >= 40, "every episode reports at least one outcome: {text}");
    let mut client = inhand_client::Client::connect(&daemon.prefix).unwrap();
    let stats = client.stats().unwrap().value;
    assert_eq!(stats.events_folded, folded);
    assert_eq!(
        stats.header.generation,
        folded + 1,
        "one event at a time, one generation each"
    );
}

#[test]
fn the_example_controller_rides_through_a_daemon_restart() {
    let mut daemon = Daemon::start("example-restart", "adaptive", "");
    let controller = target_dir().join("examples").join("controller");
    let mut child = std::process::Command::new(controller)
        .args([daemon.prefix.as_str(), "100000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Let it run, then restart the daemon under it (SIGKILL: the harshest restart).
    std::thread::sleep(std::time::Duration::from_millis(500));
    daemon.kill9();
    std::thread::sleep(std::time::Duration::from_millis(300));
    daemon.restart("adaptive");
    // It keeps going: events reach the new daemon.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let mut client = inhand_client::Client::connect(&daemon.prefix).unwrap();
    while client.stats().unwrap().value.events_folded < 20 {
        assert!(
            std::time::Instant::now() < deadline,
            "no events after the restart"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the controller died at the restart"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("daemon unavailable during"), "{text}");
    assert!(text.contains("daemon back after"), "{text}");
}
