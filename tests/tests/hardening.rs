//! Faults get the true message, against real daemons: a served prefix is refused
//! before any state is touched, an unsafe state directory is refused with its fix,
//! grasps the object's class cannot hold are refused, generations grow across
//! restarts, the default state is per prefix, and no transport noise reaches users.

use inhand_client::Client;
use inhand_policies::{Outcome, grasp_id};
use inhand_schemas::{field, status};
use inhand_tests::harness::{Daemon, binary, signal, unique_prefix};
use std::os::unix::fs::PermissionsExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A trial of the can (its class resolved by the daemon) from `from` to `to`.
fn can_trial(client: &mut Client, from: u8, to: u8) -> Outcome {
    Outcome {
        object: client.object("can").unwrap(),
        from: inhand_policies::GraspId::new(from).unwrap(),
        to: inhand_policies::GraspId::new(to).unwrap(),
        success: true,
    }
}

fn inhand(args: &[&str]) -> std::process::Output {
    Command::new(binary("inhand"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("running inhand")
}

#[test]
fn a_second_daemon_on_a_served_prefix_is_refused_before_it_touches_state() {
    let daemon = Daemon::start("served", "event", "");
    let other = tempfile::tempdir().unwrap();
    let state = other.path().join("state");
    let out = Command::new(binary("inhandd"))
        .args(["--service-prefix", &daemon.prefix, "--state-dir"])
        .arg(&state)
        .stdin(Stdio::null())
        .output()
        .expect("running a second inhandd");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "prefix {} is already served by process {}",
            daemon.prefix,
            daemon.pid()
        )),
        "{stderr}"
    );
    assert!(!state.exists(), "the second daemon created its state directory");
    // The first one still serves.
    Client::connect(&daemon.prefix).expect("the first daemon still answers");
}

#[test]
fn a_state_directory_others_can_write_is_refused_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state");
    std::fs::create_dir(&state).unwrap();
    std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o777)).unwrap();
    let out = Command::new(binary("inhandd"))
        .args(["--service-prefix", &unique_prefix("unsafe"), "--state-dir"])
        .arg(&state)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is writable by group or others (mode 0777)"),
        "{stderr}"
    );
    assert!(stderr.contains("chmod go-w"), "{stderr}");
    assert!(!state.join("LOCK").exists());
}

#[test]
fn grasps_the_class_cannot_hold_are_refused_by_the_daemon_and_the_cli() {
    let daemon = Daemon::start("not-held", "event", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let can = client.object("can").unwrap();
    let typo = can_trial(&mut client, 9, 30);
    let refused = client
        .report(typo)
        .expect_err("a grasp the can cannot be held in");
    let rejection = refused.rejection().expect("a refusal");
    assert_eq!(
        (rejection.status, rejection.field, rejection.index),
        (status::INVALID_FIELD, field::TO, 0)
    );
    let refused = client
        .demonstrate(can, &[grasp_id!(9), grasp_id!(30), grasp_id!(8)])
        .expect_err("a demonstration through a grasp the can cannot be held in");
    let rejection = refused.rejection().expect("a refusal");
    assert_eq!((rejection.field, rejection.index), (field::GRASPS, 1));
    assert!(
        refused
            .to_string()
            .contains("grasp 30, number 2 of the sequence, is not a grasp this object can be held in"),
        "{refused}"
    );
    // The model did not learn it.
    let stats = client.stats().unwrap();
    assert_eq!(stats.value.events_folded, 0);
    // The command says why, the same sentence as offline.
    let sentence = "to grasp 30 is not a grasp object 17 can be held in";
    for mode in [
        &["--service-prefix", daemon.prefix.as_str()][..],
        &["--offline"][..],
    ] {
        let mut args = mode.to_vec();
        args.extend([
            "report",
            "--object",
            "can",
            "--from",
            "9",
            "--to",
            "30",
            "--success",
        ]);
        let out = inhand(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(sentence), "{args:?}: {stderr}");
    }
}

#[test]
fn generations_grow_across_restarts() {
    let mut daemon = Daemon::start("generations", "event", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let outcome = can_trial(&mut client, 9, 8);
    let mut last = 0;
    for _ in 0..3 {
        let g = client.report(outcome).unwrap().generation;
        assert!(g > last, "{g} after {last}");
        last = g;
    }
    drop(client);
    assert!(daemon.terminate().success());
    daemon.restart("event");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let now = client.stats().unwrap().generation;
    assert_eq!(
        now, last,
        "the restarted daemon serves the generation it stopped at"
    );
    let next = client.report(outcome).unwrap().generation;
    assert!(next > last, "{next} after a restart at {last}");
}

#[test]
fn the_default_state_directory_is_per_prefix() {
    let home = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("default-state");
    let child = Command::new(binary("inhandd"))
        .args(["--service-prefix", &prefix])
        .env("XDG_STATE_HOME", home.path())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let expected = home.path().join("inhand").join(&prefix).join("ORIGIN");
    let deadline = Instant::now() + Duration::from_secs(30);
    while !expected.exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(child.id(), "TERM");
    let out = child.wait_with_output().unwrap();
    assert!(expected.exists(), "{}", String::from_utf8_lossy(&out.stderr));
    let help = Command::new(binary("inhandd")).arg("--help").output().unwrap();
    assert!(String::from_utf8_lossy(&help.stdout).contains("$XDG_STATE_HOME/inhand/<prefix>"));
}

#[test]
fn no_transport_noise_reaches_users() {
    let daemon = Daemon::start("quiet", "event", "");
    let out = inhand(&[
        "--service-prefix",
        &daemon.prefix,
        "plan",
        "--object",
        "can",
        "--from",
        "9",
        "--to",
        "8",
    ]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.is_empty(), "the client printed: {stderr}");
    let missing = inhand(&["--service-prefix", &unique_prefix("nobody"), "stats"]);
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert!(!stderr.contains("config"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!daemon.log().contains("No config file"), "{}", daemon.log());
}

#[test]
fn every_failure_of_the_command_has_its_documented_exit_code() {
    // A bad prefix is invalid input, said as such.
    let out = inhand(&["--service-prefix", "", "stats"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("'' is not a valid service prefix"));
    // No daemon: 3.
    let out = inhand(&["--service-prefix", &unique_prefix("absent"), "stats"]);
    assert_eq!(out.status.code(), Some(3));
    // A state directory a running daemon holds: 4, naming the process.
    let daemon = Daemon::start("locked", "event", "");
    let state = daemon.state_dir();
    let state = state.to_str().unwrap();
    let out = inhand(&[
        "--offline",
        "--state-dir",
        state,
        "plan",
        "--object",
        "can",
        "--from",
        "9",
        "--to",
        "8",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains(&format!("in use by process {}", daemon.pid())),
        "{stderr}"
    );
    // A missing state directory: 4 as well.
    let out = inhand(&[
        "--offline",
        "--state-dir",
        "/nonexistent/inhand",
        "plan",
        "--object",
        "can",
        "--from",
        "9",
        "--to",
        "8",
    ]);
    assert_eq!(out.status.code(), Some(4));
    // A plot that cannot be written: 1, naming the file.
    let out = inhand(&[
        "experiment",
        "teacher",
        "--quick",
        "--plot",
        "/nonexistent/dir/teacher.png",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("/nonexistent/dir/teacher.png"), "{stderr}");
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    use std::io::Read;
    let mut child = Command::new(binary("inhand"))
        .args(["--offline", "export-model"]) // 135 KB: more than a pipe holds
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.as_mut().unwrap().read_exact(&mut first).unwrap();
    drop(child.stdout.take()); // what `| head -c 16` does
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_client_of_another_user_is_told_why_and_exits_3() {
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    let setpriv = Command::new("setpriv").arg("--version").output().is_ok();
    if !root || !setpriv {
        eprintln!("skipped: needs root and setpriv(1) to run a client as another user");
        return;
    }
    let daemon = Daemon::start("other-user", "event", "");
    // A copy of the client the other user can execute.
    let dir = tempfile::tempdir().unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    let client = dir.path().join("inhand");
    std::fs::copy(binary("inhand"), &client).unwrap();
    std::fs::set_permissions(&client, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = Command::new("setpriv")
        .args(["--reuid=65534", "--regid=65534", "--clear-groups"])
        .arg(&client)
        .args(["--service-prefix", &daemon.prefix, "stats"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("permission denied"), "{stderr}");
    assert!(
        stderr.contains("belongs to user root, who runs the daemon"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

/// A 64 KB tmpfs, unmounted on drop.
struct TinyDisk {
    path: std::path::PathBuf,
    _dir: tempfile::TempDir,
}

impl TinyDisk {
    fn mount() -> Option<TinyDisk> {
        let dir = tempfile::tempdir().ok()?;
        let path = dir.path().join("disk");
        std::fs::create_dir(&path).ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k,mode=0700", "tmpfs"])
            .arg(&path)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(TinyDisk { path, _dir: dir })
    }
}

impl Drop for TinyDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.path).status();
    }
}

#[test]
fn a_full_disk_logs_one_line_per_interval_not_one_per_event() {
    let Some(disk) = TinyDisk::mount() else {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    };
    let state = disk.path.join("state");
    let mut daemon = Daemon::start_with_state("full-disk", "event", &state);
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let outcome = can_trial(&mut client, 9, 8);
    // Fill the disk, then keep retrying like a client that does not give up.
    let (mut taken, mut refused) = (0u64, 0u64);
    let started = Instant::now();
    while refused < 2000 && started.elapsed() < Duration::from_secs(60) {
        match client.report(outcome) {
            Ok(_) => taken += 1,
            Err(inhand_client::CallError::Storage) => refused += 1,
            Err(e) => panic!("after {taken} taken, {refused} refused: {e}"),
        }
    }
    assert!(taken > 100 && refused == 2000, "taken {taken}, refused {refused}");
    drop(client);
    daemon.kill9();
    let log = daemon.log();
    let lines = log.lines().filter(|l| l.contains("could not log events")).count();
    assert!(
        (1..=7).contains(&lines),
        "{lines} error lines for {refused} refused events in {:?}:\n{log}",
        started.elapsed()
    );
}

#[test]
fn a_squatted_prefix_is_a_daemon_that_cannot_be_used_exit_3() {
    // Another program holds `P/stats` (the service every connection opens first)
    // with other payload types.
    let prefix = unique_prefix("squatted");
    let node = inhand_schemas::services::create_node("inhand-test-squatter").unwrap();
    let name = iceoryx2::prelude::ServiceName::new(&format!("{prefix}/stats")).unwrap();
    let _squatter = node
        .service_builder(&name)
        .request_response::<u64, u64>()
        .create()
        .expect("a squatting service");
    let out = inhand(&["--service-prefix", &prefix, "stats"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("does not speak this client's contract"),
        "{stderr}"
    );
}
