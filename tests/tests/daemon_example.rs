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
