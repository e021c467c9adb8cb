//! `serving.priority` and `serving.lock_memory`, as a real-time stack runs them: the
//! request thread alone runs SCHED_FIFO at the configured priority (the learner, the
//! worker and the rest keep the normal policy), every page is locked, and a process
//! without the right is refused at start with a sentence naming what it lacks and
//! how systemd gives it.

use inhand_client::Client;
use inhand_policies::{ObjectId, PlanRequest, grasp_id};
use inhand_tests::harness::{Daemon, binary, unique_prefix};
use std::process::Command;

/// `(policy, rt_priority)` of thread `tid` of process `pid` (`/proc/.../stat` fields 41
/// and 40: 0 normal, 1 SCHED_FIFO, 5 SCHED_IDLE).
fn policy(pid: u32, tid: &str) -> (u32, u32) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/stat")).unwrap();
    // The command name may hold spaces: fields count from after its ')'.
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    // Field 3 is `state`, so field n is fields[n - 3].
    (fields[41 - 3].parse().unwrap(), fields[40 - 3].parse().unwrap())
}

/// Every thread of `pid` by name.
fn threads(pid: u32) -> Vec<(String, String)> {
    std::fs::read_dir(format!("/proc/{pid}/task"))
        .unwrap()
        .flatten()
        .map(|t| {
            let tid = t.file_name().to_string_lossy().into_owned();
            let name = std::fs::read_to_string(t.path().join("comm"))
                .unwrap()
                .trim()
                .to_string();
            (tid, name)
        })
        .collect()
}

/// Whether this process may run anything SCHED_FIFO and lock unbounded memory (root
/// with its capabilities here; a CI runner may not be).
fn privileged() -> bool {
    let fifo = Command::new("chrt")
        .args(["-f", "1", "true"])
        .status()
        .is_ok_and(|s| s.success());
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let caps = status
        .lines()
        .find_map(|l| l.strip_prefix("CapEff:"))
        .and_then(|h| u64::from_str_radix(h.trim(), 16).ok())
        .unwrap_or(0);
    fifo && caps & (1 << 14) != 0
}

#[test]
fn the_request_thread_alone_runs_sched_fifo_and_every_page_is_locked() {
    if !privileged() {
        // Without the rights the daemon must refuse: the next test checks how.
        let dir = tempfile::tempdir().unwrap();
        let config = dir.path().join("rt.toml");
        std::fs::write(&config, "[serving]\npriority = 7\n").unwrap();
        let out = Command::new(binary("inhandd"))
            .args(["--service-prefix", &unique_prefix("rt-unprivileged"), "--config"])
            .arg(&config)
            .arg("--state-dir")
            .arg(dir.path().join("state"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&out.stderr).contains("serving.priority = 7"));
        return;
    }
    let daemon = Daemon::start(
        "realtime",
        "adaptive",
        "[serving]\npriority = 7\nlock_memory = true\n",
    );
    let mut client = Client::connect(&daemon.prefix).unwrap();
    client
        .plan(&PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)))
        .unwrap();
    let pid = daemon.pid();
    let all = threads(pid);
    // The request thread is the process's main thread.
    assert_eq!(policy(pid, &pid.to_string()), (1, 7), "{all:?}");
    for (tid, name) in &all {
        if tid.as_str() != pid.to_string() {
            assert_ne!(policy(pid, tid).0, 1, "{name} runs SCHED_FIFO too");
        }
    }
    for name in ["inhand-learner", "inhand-worker", "inhand-maintain"] {
        assert!(all.iter().any(|(_, n)| n == name), "{name} missing: {all:?}");
    }
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let locked_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmLck:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap();
    // Its heap, its stacks and every shared-memory segment it mapped.
    assert!(locked_kb > 20_000, "VmLck {locked_kb} kB");
    assert!(daemon.log().contains("the request thread runs SCHED_FIFO"));
}

#[test]
fn without_the_rights_the_daemon_refuses_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    for (config, needles) in [
        (
            "[serving]\npriority = 30\n",
            &[
                "serving.priority = 30",
                "has no CAP_SYS_NICE",
                "RLIMIT_RTPRIO is 0",
                "LimitRTPRIO=30",
                "RestrictRealtime=no",
            ][..],
        ),
        (
            "[serving]\nlock_memory = true\n",
            &[
                "serving.lock_memory = true",
                "RLIMIT_MEMLOCK is 8192 KiB",
                "no CAP_IPC_LOCK",
                "LimitMEMLOCK=infinity",
            ][..],
        ),
    ] {
        let path = dir.path().join("rt.toml");
        std::fs::write(&path, config).unwrap();
        // No capability to lend the right, and the limits an unprivileged service has.
        let out = Command::new("prlimit")
            .args(["--rtprio=0:0", "--memlock=8388608:8388608", "setpriv"])
            .args(["--inh-caps=-all", "--bounding-set=-sys_nice,-ipc_lock", "--"])
            .arg(binary("inhandd"))
            .args(["--service-prefix", &unique_prefix("rt-refused"), "--config"])
            .arg(&path)
            .arg("--state-dir")
            .arg(dir.path().join("state"))
            .output()
            .expect("prlimit and setpriv (util-linux)");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{config}: {stderr}");
        for needle in needles {
            assert!(stderr.contains(needle), "{config}: {needle:?} in {stderr}");
        }
    }
}

/// The nice value of thread `tid` of `pid` (`/proc/.../stat` field 19).
fn nice(pid: u32, tid: &str) -> i64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/stat")).unwrap();
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    after.split_whitespace().nth(19 - 3).unwrap().parse().unwrap()
}

#[test]
fn the_maintenance_thread_yields_the_cpu_and_the_worker_does_not() {
    let daemon = Daemon::start("lanes-nice", "adaptive", "");
    let pid = daemon.pid();
    let all = threads(pid);
    let of = |name: &str| {
        let (tid, _) = all
            .iter()
            .find(|(_, n)| n == name)
            .unwrap_or_else(|| panic!("{name}: {all:?}"));
        nice(pid, tid)
    };
    assert_eq!(of("inhand-maintain"), 10);
    assert_eq!(of("inhand-worker"), 0);
    assert_eq!(nice(pid, &pid.to_string()), 0, "the request thread");
}
