//! Running `inhandd` as a service: the service manager's notifications (a socket this
//! test listens on stands in for systemd) and the configuration search path.

use inhand_tests::harness::{binary, signal, unique_prefix};
use std::os::unix::net::UnixDatagram;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Reads notification datagrams until one contains `line`, at most `within`.
fn wait_for(socket: &UnixDatagram, line: &str, within: Duration, seen: &mut Vec<String>) -> bool {
    let deadline = Instant::now() + within;
    let mut buf = [0u8; 4096];
    while Instant::now() < deadline {
        socket
            .set_read_timeout(Some((deadline - Instant::now()).max(Duration::from_millis(1))))
            .expect("a read timeout");
        match socket.recv(&mut buf) {
            Ok(n) => {
                let text = String::from_utf8_lossy(&buf[..n]).into_owned();
                let found = text.lines().any(|l| l == line);
                seen.push(text);
                if found {
                    return true;
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                break;
            }
            Err(e) => panic!("reading the notify socket: {e}"),
        }
    }
    false
}

#[test]
fn notifies_ready_watchdog_and_stopping_through_notify_socket() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let socket_path = dir.path().join("notify.sock");
    let socket = UnixDatagram::bind(&socket_path).expect("binding the notify socket");
    let prefix = unique_prefix("sdnotify");
    let child = Command::new(binary("inhandd"))
        .args([
            "--service-prefix",
            &prefix,
            "--mode",
            "event",
            "--config",
            "/dev/null",
        ])
        .arg("--state-dir")
        .arg(dir.path().join("state"))
        .env("NOTIFY_SOCKET", &socket_path)
        .env("WATCHDOG_USEC", "400000")
        .env_remove("WATCHDOG_PID")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting inhandd");
    let mut seen = Vec::new();
    assert!(
        wait_for(&socket, "READY=1", Duration::from_secs(30), &mut seen),
        "no READY=1; got {seen:?}"
    );
    // Ready means serving: a client connects at once.
    let client = inhand_client::Client::connect(&prefix).expect("the daemon serves once it said READY=1");
    assert!(
        seen.iter().any(|m| m.contains("STATUS=serving prefix")),
        "READY carries a status line: {seen:?}"
    );
    // The watchdog thread pings every half interval while the request loop passes.
    let mut pings = 0;
    let started = Instant::now();
    while pings < 3 && started.elapsed() < Duration::from_secs(10) {
        if wait_for(&socket, "WATCHDOG=1", Duration::from_secs(2), &mut seen) {
            pings += 1;
        }
    }
    assert_eq!(
        pings, 3,
        "three WATCHDOG=1 within 10 s at a 400 ms interval; got {seen:?}"
    );
    drop(client);
    signal(child.id(), "TERM");
    assert!(
        wait_for(&socket, "STOPPING=1", Duration::from_secs(30), &mut seen),
        "no STOPPING=1 after SIGTERM; got {seen:?}"
    );
    let out = child.wait_with_output().expect("its exit");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn without_notify_socket_nothing_is_sent_and_the_daemon_serves() {
    // No NOTIFY_SOCKET: a watchdog variable alone starts no watchdog thread.
    let dir = tempfile::tempdir().expect("a temporary directory");
    let prefix = unique_prefix("nonotify");
    let child = Command::new(binary("inhandd"))
        .args(["--service-prefix", &prefix, "--config", "/dev/null"])
        .arg("--state-dir")
        .arg(dir.path().join("state"))
        .env_remove("NOTIFY_SOCKET")
        .env("WATCHDOG_USEC", "400000")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting inhandd");
    let deadline = Instant::now() + Duration::from_secs(30);
    while inhand_client::Client::connect(&prefix).is_err() {
        assert!(Instant::now() < deadline, "the daemon did not serve within 30 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(child.id(), "TERM");
    let out = child.wait_with_output().expect("its exit");
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(
        !log.contains("watchdog"),
        "no watchdog without a service manager: {log}"
    );
}

/// Starts `inhandd` without `--config`, with `XDG_CONFIG_HOME` at `config_home`, and
/// returns (exit status once stopped or failed, stderr, the horizon it served).
fn run_with_config_home(
    config_home: &std::path::Path,
    state: &std::path::Path,
) -> (bool, String, Option<u32>) {
    let prefix = unique_prefix("confpath");
    let mut child = Command::new(binary("inhandd"))
        .args(["--service-prefix", &prefix])
        .arg("--state-dir")
        .arg(state)
        .env("XDG_CONFIG_HOME", config_home)
        .env_remove("NOTIFY_SOCKET")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting inhandd");
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut horizon = None;
    while Instant::now() < deadline {
        if child.try_wait().expect("waiting").is_some() {
            break;
        }
        if let Ok(client) = inhand_client::Client::connect(&prefix) {
            horizon = Some(client.daemon().horizon);
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if child.try_wait().expect("waiting").is_none() {
        signal(child.id(), "TERM");
    }
    let out = child.wait_with_output().expect("its exit");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        horizon,
    )
}

#[test]
fn reads_the_user_configuration_from_xdg_config_home() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let home = dir.path().join("config");
    std::fs::create_dir_all(home.join("inhand")).expect("the config directory");
    let file = home.join("inhand").join("inhandd.toml");
    std::fs::write(&file, "[planner]\nhorizon = 5\n").expect("writing the config");
    let (ok, log, horizon) = run_with_config_home(&home, &dir.path().join("state"));
    assert!(ok, "{log}");
    assert_eq!(horizon, Some(5), "the searched file's horizon is served: {log}");
    assert!(
        log.contains(&file.display().to_string()),
        "the log names the file read: {log}"
    );

    // A bad file found on the search path is refused naming it, with TOML's caret.
    std::fs::write(&file, "[planner]\nhorizon = = 5\n").expect("writing the config");
    let (ok, log, horizon) = run_with_config_home(&home, &dir.path().join("state"));
    assert!(!ok && horizon.is_none(), "a bad config must not start: {log}");
    assert!(
        log.contains(&format!("inhandd: {}: config:", file.display())),
        "{log}"
    );
    assert!(
        log.contains("line 2") && log.contains('^') && log.lines().count() >= 3,
        "{log}"
    );

    // Nothing on the search path: the embedded defaults.
    std::fs::remove_file(&file).expect("removing the config");
    let (ok, log, horizon) = run_with_config_home(&home, &dir.path().join("state"));
    assert!(ok, "{log}");
    assert_eq!(
        horizon,
        Some(inhand_policies::PlannerConfig::default().horizon as u32),
        "{log}"
    );
}

#[test]
fn help_names_the_configuration_search_path() {
    let out = Command::new(binary("inhandd"))
        .arg("--help")
        .output()
        .expect("inhandd --help");
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(help.contains("/etc/inhand/inhandd.toml"), "{help}");
    assert!(help.contains("$XDG_CONFIG_HOME/inhand/inhandd.toml"), "{help}");
}

#[test]
fn model_updates_announce_each_generation_to_subscribers_and_inhand_watch() {
    use inhand_client::prelude::*;
    let daemon = inhand_tests::harness::Daemon::start("updates", "adaptive", "");
    let mut client = Client::connect(&daemon.prefix).expect("connecting");
    let updates = client
        .subscribe_updates()
        .expect("subscribing to the model updates");
    let pen = client.object("pen").expect("pen");
    let (from, to) = (client.grasp("8").expect("8"), client.grasp("6").expect("6"));
    let mut last_generation = 0;
    for success in [true, false, true] {
        last_generation = client
            .report(Outcome {
                object: pen,
                from,
                to,
                success,
            })
            .expect("a report")
            .generation;
    }
    // Three events in one or more generations, the last the third report's.
    let mut events = 0;
    let mut changed = 0u64;
    let mut newest = None;
    let started = Instant::now();
    while events < 3 && started.elapsed() < Duration::from_secs(10) {
        if let Some(update) = updates.next(Duration::from_millis(500)).expect("an update") {
            assert!(update.generation > update.previous_generation, "{update:?}");
            events += update.events;
            changed |= update.changed;
            newest = Some(update);
        }
    }
    let newest = newest.expect("at least one update");
    assert_eq!(events, 3, "every folded event is announced once");
    assert_eq!(changed, 1 << pen.0, "only the pen changed");
    assert_eq!(
        newest.generation, last_generation,
        "the newest update is the last report's generation"
    );
    let stats = client.stats().expect("stats").value;
    assert_eq!(
        newest.model_fingerprint, stats.model_fingerprint,
        "the fingerprint is the stats service's"
    );
    assert_eq!(newest.events_folded, stats.events_folded);
    assert_eq!(newest.objects, stats.object_count);

    // `inhand watch`: one JSON line per update, from the generation it started at.
    let watch = Command::new(binary("inhand"))
        .args([
            "--service-prefix",
            &daemon.prefix,
            "--json",
            "watch",
            "--count",
            "1",
            "--for-s",
            "20",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("inhand watch");
    let watch_pid = watch.id();
    let started = Instant::now();
    let bottle = client.object("bottle").expect("the bottle class");
    let (nine, eight) = (client.grasp("9").expect("9"), client.grasp("8").expect("8"));
    // Report until the watcher has seen one (it subscribes some ms after starting).
    let mut reported = Vec::new();
    while started.elapsed() < Duration::from_secs(15) {
        let answer = client
            .report(Outcome {
                object: bottle,
                from: nine,
                to: eight,
                success: true,
            })
            .expect("a report");
        reported.push(answer.generation);
        std::thread::sleep(Duration::from_millis(200));
        if !std::path::Path::new(&format!("/proc/{watch_pid}")).exists()
            || std::fs::read_to_string(format!("/proc/{watch_pid}/stat")).is_ok_and(|s| s.contains(") Z "))
        {
            break;
        }
    }
    let out = watch.wait_with_output().expect("its output");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1, "--count 1 prints one line: {text}");
    let doc: serde_json::Value = serde_json::from_str(lines[0]).expect("a JSON line");
    assert_eq!(doc["changed"], serde_json::json!(["bottle"]), "{doc}");
    let generation = doc["generation"].as_u64().expect("a generation");
    assert!(
        reported.contains(&generation),
        "a generation a report named: {doc} {reported:?}"
    );
    assert!(doc["events"].as_u64() >= Some(1), "{doc}");
}

#[test]
fn watch_needs_the_daemon_and_checks_its_flags() {
    let (code, _, stderr) = inhand_tests::harness::inhand(None, &["watch", "--count", "1"], None);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("watching needs the daemon"), "{stderr}");
    let (code, _, stderr) =
        inhand_tests::harness::inhand(Some("nonexistent-prefix-x"), &["watch", "--for-s", "nan"], None);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--for-s") && stderr.contains("nan"), "{stderr}");
}
