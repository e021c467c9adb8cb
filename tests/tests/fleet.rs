//! Fleet learning over Zenoh, loopback only: three daemons and three bridges joined by
//! explicit `tcp/127.0.0.1` endpoints with multicast scouting off. Outcomes reported
//! at one robot reach the others; a bridge killed with SIGKILL catches up after its
//! restart; a partition heals; after every process restarted no count is doubled
//! (each model holds exactly the sum of the robots' own counts) and the three model
//! fingerprints are equal. Also measures the convergence time (report acknowledged
//! at A, then visible in C's model, which its plans are answered from).

use inhand_client::Client;
use inhand_policies::{ObjectId, Outcome, grasp_id};
use inhand_tests::harness::{Daemon, binary, signal};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `inhand-bridge`; killed on drop.
struct Bridge {
    child: Option<Child>,
    config: PathBuf,
    log: PathBuf,
}

impl Bridge {
    fn start(dir: &Path, name: &str, prefix: &str, listen: u16, connect: &[u16]) -> Bridge {
        let endpoints = |ports: &[u16]| {
            ports
                .iter()
                .map(|p| format!("\"tcp/127.0.0.1:{p}\""))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let config = dir.join(format!("{name}.toml"));
        std::fs::write(
            &config,
            format!(
                "service_prefix = \"{prefix}\"\nrobot = \"{name}\"\n[zenoh]\nlisten = [{}]\nconnect = [{}]\n\
                 multicast_scouting = false\n[fleet]\npublish_interval_s = 0.05\nresync_interval_s = 1\n",
                endpoints(&[listen]),
                endpoints(connect)
            ),
        )
        .unwrap();
        let mut bridge = Bridge {
            child: None,
            config,
            log: dir.join(format!("{name}.log")),
        };
        bridge.spawn();
        bridge
    }

    fn spawn(&mut self) {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .unwrap();
        self.child = Some(
            Command::new(binary("inhand-bridge"))
                .arg("--config")
                .arg(&self.config)
                .env("INHAND_LOG", "info,zenoh=warn")
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(log)
                .spawn()
                .expect("starting inhand-bridge"),
        );
    }

    fn kill9(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    fn terminate(&mut self) -> std::process::ExitStatus {
        let mut c = self.child.take().expect("running");
        signal(c.id(), "TERM");
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            if let Some(status) = c.try_wait().unwrap() {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "the bridge did not stop within 20 s of SIGTERM:\n{}",
                self.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        self.kill9();
    }
}

/// Free loopback ports (bound and released; the bridges bind them right after).
fn ports(n: usize) -> Vec<u16> {
    let listeners: Vec<_> = (0..n)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0").unwrap())
        .collect();
    listeners.iter().map(|l| l.local_addr().unwrap().port()).collect()
}

/// The transition each robot reports: its own, so sums are easy to check.
fn outcome(robot: usize, k: u64) -> Outcome {
    let (object, from, to) = [
        (ObjectId(8), grasp_id!(9), grasp_id!(8)),
        (ObjectId(2), grasp_id!(8), grasp_id!(6)),
        (ObjectId(8), grasp_id!(8), grasp_id!(9)),
    ][robot];
    Outcome {
        object,
        from,
        to,
        success: k % 3 != 1,
    }
}

/// Waits until `done`, at most `limit`, polling every 20 ms.
fn wait_until(limit: Duration, what: &str, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !done() {
        assert!(Instant::now() < deadline, "not within {limit:?}: {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every robot's model holds exactly the sum of the robots' own counts, and all
/// three fingerprints are equal.
fn converged(clients: &mut [Client]) -> bool {
    // A daemon just restarted answers its client's next call after a reconnect.
    let Ok(models) = clients
        .iter_mut()
        .map(|c| c.model().map(|a| a.value))
        .collect::<Result<Vec<_>, _>>()
    else {
        return false;
    };
    let cells = models[0].attempts.len();
    let sums: Vec<(u64, u64)> = (0..cells)
        .map(|cell| {
            models.iter().fold((0, 0), |(a, s), m| {
                (
                    a + u64::from(m.own_attempts[cell]),
                    s + u64::from(m.own_successes[cell]),
                )
            })
        })
        .collect();
    let exact = models.iter().all(|m| {
        (0..cells).all(|cell| (u64::from(m.attempts[cell]), u64::from(m.successes[cell])) == sums[cell])
    });
    let fingerprints: Vec<u64> = models.iter().map(|m| m.source.model_fingerprint).collect();
    exact && fingerprints.iter().all(|&f| f == fingerprints[0])
}

/// What `to` holds of `from`'s log: the last sequence number imported.
fn imported_last(to: &mut Client, from: u128) -> u64 {
    to.imports()
        .unwrap()
        .value
        .origins()
        .iter()
        .find(|o| o.origin == from)
        .map_or(0, |o| o.last)
}

#[test]
fn three_robots_share_what_they_learn_through_kills_partitions_and_restarts() {
    let dir = tempfile::tempdir().unwrap();
    let mut daemons: Vec<Daemon> = ["fleet-a", "fleet-b", "fleet-c"]
        .iter()
        .map(|n| Daemon::start(n, "event", ""))
        .collect();
    let p = ports(3);
    let names = ["alpha", "bravo", "charlie"];
    let mut bridges = vec![
        Bridge::start(dir.path(), names[0], &daemons[0].prefix, p[0], &[]),
        Bridge::start(dir.path(), names[1], &daemons[1].prefix, p[1], &[p[0]]),
        Bridge::start(dir.path(), names[2], &daemons[2].prefix, p[2], &[p[0], p[1]]),
    ];
    let mut clients: Vec<Client> = daemons
        .iter()
        .map(|d| Client::connect(&d.prefix).unwrap())
        .collect();
    let origins: Vec<u128> = clients
        .iter_mut()
        .map(|c| c.model().unwrap().value.source.origin)
        .collect();
    let logs = |bridges: &[Bridge]| {
        bridges
            .iter()
            .map(Bridge::log)
            .collect::<Vec<_>>()
            .join("\n---\n")
    };

    // Each robot learns; every robot ends with everyone's counts.
    for k in 0..10 {
        for (robot, client) in clients.iter_mut().enumerate() {
            client.report(outcome(robot, k)).unwrap();
        }
    }
    wait_until(Duration::from_secs(30), "three robots converge", || {
        converged(&mut clients)
    });

    // `inhand fleet` lists all three, present, none behind.
    wait_until(
        Duration::from_secs(10),
        "the fleet lists three present robots",
        || {
            clients[2]
                .fleet()
                .is_ok_and(|f| f.value.len() == 3 && f.value.iter().all(|p| p.present && !p.name.is_empty()))
        },
    );
    let (code, out, err) =
        inhand_tests::harness::inhand(Some(&daemons[2].prefix), &["--json", "fleet"], None);
    assert_eq!(code, 0, "{err}");
    let rows: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows[0]["name"], "charlie");
    assert_eq!(rows[0]["own"], true);
    let listed: Vec<&str> = rows.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert!(
        listed.contains(&"alpha") && listed.contains(&"bravo"),
        "{listed:?}"
    );
    assert!(rows.iter().all(|r| r["behind"] == 0), "{rows:?}");
    let (code, out, _) = inhand_tests::harness::inhand(Some(&daemons[2].prefix), &["stats"], None);
    assert_eq!(code, 0);
    assert!(out.contains("imported from 2 robots"), "{out}");

    // Convergence time: one report acknowledged at A until C's model includes it.
    let mut latencies = Vec::new();
    for k in 0..40 {
        let started = Instant::now();
        let generation = clients[0].report(outcome(0, 100 + k)).unwrap().generation;
        let seq = generation - 1;
        wait_until(Duration::from_secs(20), "C imports A's report", || {
            imported_last(&mut clients[2], origins[0]) >= seq
        });
        latencies.push(started.elapsed());
    }
    latencies.sort();
    eprintln!(
        "convergence A -> C over 40 reports: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        latencies[19].as_secs_f64() * 1e3,
        latencies[39].as_secs_f64() * 1e3,
        latencies[39].as_secs_f64() * 1e3
    );

    // B's bridge killed while A keeps reporting: B catches up after its restart.
    bridges[1].kill9();
    for k in 0..15 {
        clients[0].report(outcome(0, 200 + k)).unwrap();
    }
    let a_last = clients[0].stats().unwrap().value.last_sequence;
    bridges[1].spawn();
    wait_until(
        Duration::from_secs(30),
        "B catches up after its bridge's SIGKILL",
        || imported_last(&mut clients[1], origins[0]) >= a_last,
    );

    // A partition: C's bridge stopped; A and B learn; C heals on its return.
    assert!(
        bridges[2].terminate().success(),
        "SIGTERM stops the bridge cleanly"
    );
    for k in 0..5 {
        clients[0].report(outcome(0, 300 + k)).unwrap();
        clients[1].report(outcome(1, 300 + k)).unwrap();
    }
    wait_until(Duration::from_secs(10), "C's absence is seen", || {
        clients[0]
            .fleet()
            .is_ok_and(|f| f.value.iter().any(|p| p.origin == origins[2] && !p.present))
    });
    bridges[2].spawn();
    wait_until(Duration::from_secs(30), "the partition heals", || {
        converged(&mut clients)
    });

    // B's daemon restarted under its running bridge: the bridge reconnects, and B
    // still gets what A learns meanwhile.
    assert!(daemons[1].terminate().success());
    for k in 0..4 {
        clients[0].report(outcome(0, 350 + k)).unwrap();
    }
    daemons[1].restart("event");
    wait_until(
        Duration::from_secs(30),
        "B converges after its daemon's restart",
        || converged(&mut clients),
    );

    // Every process restarted (daemons by SIGKILL too): nothing doubled.
    for b in bridges.iter_mut() {
        b.kill9();
    }
    drop(clients);
    for (i, d) in daemons.iter_mut().enumerate() {
        if i == 0 {
            d.kill9();
        } else {
            assert!(d.terminate().success());
        }
        d.restart("event");
    }
    for b in bridges.iter_mut() {
        b.spawn();
    }
    let mut clients: Vec<Client> = daemons
        .iter()
        .map(|d| Client::connect(&d.prefix).unwrap())
        .collect();
    for k in 0..3 {
        for (robot, client) in clients.iter_mut().enumerate() {
            client.report(outcome(robot, 400 + k)).unwrap();
        }
    }
    wait_until(Duration::from_secs(30), "converged after every restart", || {
        converged(&mut clients)
    });
    // And stays so: resyncs and repeated deliveries add nothing.
    std::thread::sleep(Duration::from_millis(2500));
    assert!(
        converged(&mut clients),
        "a resync doubled a count:\n{}",
        logs(&bridges)
    );
    let totals: Vec<u32> = clients
        .iter_mut()
        .map(|c| c.model().unwrap().value.attempts.iter().sum())
        .collect();
    // 10 + 40 + 15 + 5 + 4 + 3 reports at A, 10 + 5 + 3 at B, 10 + 3 at C.
    assert_eq!(totals, vec![77 + 18 + 13; 3], "{}", logs(&bridges));
    for b in bridges.iter_mut() {
        assert!(b.terminate().success());
    }
    assert!(logs(&bridges).contains("imported a robot's counts"));
}
