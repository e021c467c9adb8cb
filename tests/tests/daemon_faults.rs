//! Crashed clients and a crashed daemon: slots are reclaimed, other clients keep being
//! served, and connected clients resume after the daemon restarts.

use inhand_client::{CallError, Client, ClientOptions};
use inhand_policies::PlanRequest;
use inhand_policies::{ObjectId, grasp_id};
use inhand_tests::harness::{Daemon, binary, signal};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn streamer(prefix: &str, seed: u64) -> (std::process::Child, std::sync::mpsc::Receiver<String>) {
    let mut child = Command::new(binary("load_client"))
        .args([prefix, &seed.to_string(), "1000000", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("load_client");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

fn lines_within(rx: &std::sync::mpsc::Receiver<String>, n: usize, within: Duration) -> usize {
    let deadline = Instant::now() + within;
    let mut got = 0;
    while got < n {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() || rx.recv_timeout(left).is_err() {
            break;
        }
        got += 1;
    }
    got
}

#[test]
fn a_killed_client_frees_its_slot_and_others_keep_being_served() {
    let daemon = Daemon::start(
        "dead-client",
        "adaptive",
        "[serving]\nmax_clients = 3\ncleanup_interval_ms = 50\n",
    );
    let (mut victim, victim_rx) = streamer(&daemon.prefix, 1);
    let (mut survivor, survivor_rx) = streamer(&daemon.prefix, 2);
    assert_eq!(lines_within(&victim_rx, 5, Duration::from_secs(10)), 5);
    assert_eq!(lines_within(&survivor_rx, 5, Duration::from_secs(10)), 5);
    let mut mine = Client::connect(&daemon.prefix).unwrap();
    // All three slots are taken: a fourth client is refused.
    assert!(
        Client::connect(&daemon.prefix).is_err(),
        "max_clients = 3 should be full"
    );
    signal(victim.id(), "KILL");
    victim.wait().unwrap();
    // The survivor and our client keep being answered.
    assert_eq!(lines_within(&survivor_rx, 20, Duration::from_secs(10)), 20);
    mine.plan(&PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)))
        .unwrap();
    // The dead client's slot is reclaimed: a new client process can connect and run.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let out = Command::new(binary("load_client"))
            .args([daemon.prefix.as_str(), "3", "20"])
            .output()
            .unwrap();
        if out.status.success() {
            assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 20);
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the dead client's slot was not reclaimed"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(lines_within(&survivor_rx, 5, Duration::from_secs(10)) == 5);
    survivor.kill().unwrap();
    survivor.wait().unwrap();
}

#[test]
fn clients_resume_after_the_daemon_is_killed_and_restarted() {
    let mut daemon = Daemon::start("restart", "event", "");
    let options = ClientOptions {
        timeout: Duration::from_millis(300),
        ..ClientOptions::default()
    };
    let mut client = Client::connect_with(&daemon.prefix, options).unwrap();
    let query = PlanRequest::new(ObjectId(8), grasp_id!(9), grasp_id!(8));
    assert_eq!(client.plan(&query).unwrap().value.probability(), 0.8);
    let old_pid = daemon.pid();
    daemon.kill9();
    // Meanwhile: a clear timeout or "unavailable", never a wrong answer or a hang.
    for _ in 0..3 {
        let started = Instant::now();
        match client.plan(&query) {
            Err(CallError::Timeout | CallError::Unavailable) => {}
            other => panic!("with the daemon dead: {other:?}"),
        }
        assert!(started.elapsed() < Duration::from_secs(2));
    }
    daemon.restart("event");
    assert_ne!(daemon.pid(), old_pid);
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match client.plan(&query) {
            Ok(answer) => {
                assert_eq!(answer.value.probability(), 0.8);
                assert_eq!(client.stats().unwrap().value.pid, daemon.pid());
                break;
            }
            Err(CallError::Timeout | CallError::Unavailable) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => panic!("the client did not resume: {e}"),
        }
    }
}

#[test]
fn a_client_connecting_right_after_a_burst_of_kills_gets_its_slot_and_a_full_daemon_names_the_limit() {
    let daemon = Daemon::start(
        "kill-burst",
        "adaptive",
        "[serving]\nmax_clients = 4\ncleanup_interval_ms = 300\n",
    );
    // Every slot taken by a client process, then all of them killed at once.
    let streams: Vec<_> = (0..4).map(|k| streamer(&daemon.prefix, 10 + k)).collect();
    for (_, rx) in &streams {
        assert_eq!(lines_within(rx, 3, Duration::from_secs(10)), 3);
    }
    for (mut child, _) in streams {
        signal(child.id(), "KILL");
        child.wait().unwrap();
    }
    // Right away: the connect waits for the maintenance to free the dead clients'
    // slots instead of being refused.
    let started = Instant::now();
    let mut first = Client::connect(&daemon.prefix).expect("a slot after the kills");
    first
        .plan(&PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)))
        .unwrap();
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "{:?}",
        started.elapsed()
    );
    // Four live clients: the fifth waits its slot_wait, then is told which limit.
    let mut live = vec![first];
    for _ in 0..3 {
        live.push(Client::connect(&daemon.prefix).unwrap());
    }
    let options = ClientOptions {
        slot_wait: Duration::from_millis(300),
        ..ClientOptions::default()
    };
    let refused = Client::connect_with(&daemon.prefix, options).unwrap_err();
    let text = refused.to_string();
    assert!(
        matches!(
            refused,
            inhand_client::ConnectError::NoClientSlot {
                max_clients: Some(4),
                ..
            }
        ),
        "{refused:?}"
    );
    assert!(
        text.contains("serving.max_clients") && text.contains("all 4 client slots"),
        "{text}"
    );
    // One leaves: the next one is served.
    drop(live.pop());
    Client::connect(&daemon.prefix).expect("the slot a client left");
}

#[test]
fn a_client_over_the_default_slot_limit_is_told_the_limit_and_the_daemon_logs_a_sentence() {
    let daemon = Daemon::start(
        "default-slots",
        "adaptive",
        "[serving]\ncleanup_interval_ms = 100\n",
    );
    let mut live = Vec::new();
    let refused = loop {
        let options = ClientOptions {
            slot_wait: Duration::from_millis(300),
            ..ClientOptions::default()
        };
        match Client::connect_with(&daemon.prefix, options) {
            Ok(mut client) => {
                client
                    .plan(&PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)))
                    .unwrap();
                live.push(client);
                assert!(live.len() <= 64, "no limit reached with 64 clients");
            }
            Err(e) => break e,
        }
    };
    let text = refused.to_string();
    assert!(
        matches!(
            refused,
            inhand_client::ConnectError::NoClientSlot {
                max_clients: Some(32),
                ..
            }
        ),
        "{refused:?}"
    );
    assert_eq!(live.len(), 32);
    assert!(
        text.contains("all 32 client slots") && text.contains("serving.max_clients"),
        "{text}"
    );
    // Past a maintenance interval: the daemon logged no iceoryx2 dump of the
    // connection it could not make, and any word on it is the sentence with the key.
    // (Here the client is refused before any server sees it; the dump the issue saw
    // came from a server's degradation handler, now `ports::count_unconnected`.)
    std::thread::sleep(Duration::from_millis(500));
    let log = daemon.log();
    assert!(
        !log.contains("Unable to establish connection") && !log.contains("iceoryx2"),
        "{log}"
    );
    if log.contains("could not connect clients") {
        assert!(log.contains("serving.max_clients"), "{log}");
    }
    // The slots come back when clients leave.
    live.clear();
    Client::connect(&daemon.prefix).expect("a slot once clients left");
}
