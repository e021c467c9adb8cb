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
    // The pen and its class-mates, who pool with it: spoon 9, test tube 10.
    assert_eq!(
        changed,
        1 << pen.0 | 1 << 9 | 1 << 10,
        "only the pen's class changed"
    );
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
    let bottle = client.object("bottle").expect("the bottle class");
    let (nine, eight) = (client.grasp("9").expect("9"), client.grasp("8").expect("8"));
    let mut reported = Vec::new();
    let out = watch_while_reporting(&daemon.prefix, &["watch"], || {
        let outcome = Outcome {
            object: bottle,
            from: nine,
            to: eight,
            success: true,
        };
        reported.push(client.report(outcome).expect("a report").generation);
    });
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1, "--count 1 prints one line: {text}");
    let doc: serde_json::Value = serde_json::from_str(lines[0]).expect("a JSON line");
    assert_eq!(
        doc["changed"],
        serde_json::json!(["bottle", "can", "spray"]),
        "the can and its class-mates: {doc}"
    );
    let generation = doc["generation"].as_u64().expect("a generation");
    assert!(
        reported.contains(&generation),
        "a generation a report named: {doc} {reported:?}"
    );
    assert!(doc["events"].as_u64() >= Some(1), "{doc}");

    // `inhand stats --watch`: the statistics at start, then again after an update.
    let out = watch_while_reporting(&daemon.prefix, &["stats", "--watch"], || {
        let outcome = Outcome {
            object: bottle,
            from: nine,
            to: eight,
            success: false,
        };
        client.report(outcome).expect("a report");
    });
    let docs: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(
        docs.len(),
        2,
        "the statistics at start and after one update: {docs:?}"
    );
    assert!(
        docs[1]["generation"].as_u64() > docs[0]["generation"].as_u64(),
        "{docs:?}"
    );
}

/// Runs `inhand --json <command> --count 1 --for-s 20` against `prefix`, calling
/// `report` every 200 ms until it exits (it subscribes some ms after starting), at
/// most 15 s; returns its output, checked successful.
fn watch_while_reporting(prefix: &str, command: &[&str], mut report: impl FnMut()) -> std::process::Output {
    let watch = Command::new(binary("inhand"))
        .args(["--service-prefix", prefix, "--json"])
        .args(command)
        .args(["--count", "1", "--for-s", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("inhand watching");
    let stat = format!("/proc/{}/stat", watch.id());
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(15) {
        report();
        std::thread::sleep(Duration::from_millis(200));
        // Gone or a zombie: it has exited.
        if std::fs::read_to_string(&stat).map_or(true, |s| s.contains(") Z ")) {
            break;
        }
    }
    let out = watch.wait_with_output().expect("its output");
    assert!(
        out.status.success(),
        "{command:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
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

/// 50 candidates a grasp-synthesis step might write: every grasp the can holds, some
/// twice, with qualities and ids.
fn synthesis_candidates() -> Vec<(u8, Option<f64>, u64)> {
    let grasps: Vec<u8> = (1..=33).collect();
    (0..50)
        .map(|i| {
            let grasp = grasps[(i * 7) % grasps.len()];
            let quality = (i % 5 != 0).then(|| ((i * 37) % 100) as f64 / 100.0);
            (grasp, quality, 1000 + i as u64)
        })
        .collect()
}

#[test]
fn rank_reads_fifty_candidates_from_json_csv_or_stdin_as_the_flags_give_them() {
    use inhand_tests::harness::inhand;
    let candidates = synthesis_candidates();
    let flags: Vec<String> = candidates
        .iter()
        .map(|(g, q, id)| match q {
            Some(q) => format!("{g}:{q}:{id}"),
            None => format!("{g}::{id}"),
        })
        .collect();
    let base = ["--json", "rank", "--object", "can", "--task", "8"];
    let dir = tempfile::tempdir().expect("a temporary directory");
    // JSON, an array of objects; null quality where there is none.
    let json: Vec<serde_json::Value> = candidates
        .iter()
        .map(|(g, q, id)| serde_json::json!({"grasp": g, "quality": q, "id": id}))
        .collect();
    let json_path = dir.path().join("candidates.json");
    std::fs::write(&json_path, serde_json::to_string(&json).unwrap()).unwrap();
    // CSV with a header; an empty quality field where there is none.
    let mut csv = String::from("grasp,quality,id\n");
    for (g, q, id) in &candidates {
        csv.push_str(&format!(
            "{g},{},{id}\n",
            q.map(|q| q.to_string()).unwrap_or_default()
        ));
    }
    let csv_path = dir.path().join("candidates.csv");
    std::fs::write(&csv_path, &csv).unwrap();

    let run = |extra: &[&str], stdin: Option<&str>| {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        let (code, out, err) = inhand(None, &args, stdin);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).expect("a JSON document")
    };
    let from_json = run(&["--candidates", json_path.to_str().unwrap()], None);
    let from_csv = run(&["--candidates", csv_path.to_str().unwrap()], None);
    let from_stdin = run(&["--candidates", "-"], Some(&csv));
    let ranked = from_json["ranked"].as_array().expect("ranked");
    assert_eq!(ranked.len(), 50, "every candidate is ranked");
    assert_eq!(from_json, from_csv);
    assert_eq!(from_json, from_stdin);
    // The flags' form gives the same ranking, where it can say "no quality": 9::1000
    // is not a quality, so compare the candidates with one.
    let with_quality: Vec<&String> = flags.iter().filter(|f| !f.contains("::")).collect();
    let mut args: Vec<&str> = base.to_vec();
    for f in &with_quality {
        args.push("--candidate");
        args.push(f);
    }
    let (code, out, err) = inhand(None, &args, None);
    assert_eq!(code, 0, "{err}");
    let from_flags: serde_json::Value = serde_json::from_str(&out).unwrap();
    let json_q: Vec<serde_json::Value> = json.iter().filter(|c| !c["quality"].is_null()).cloned().collect();
    std::fs::write(&json_path, serde_json::to_string(&json_q).unwrap()).unwrap();
    assert_eq!(
        from_flags,
        run(&["--candidates", json_path.to_str().unwrap()], None)
    );

    // The table has the score and selected columns.
    let (code, table, err) = inhand(
        None,
        &[
            "rank",
            "--object",
            "can",
            "--task",
            "8",
            "--candidates",
            csv_path.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let header = table.lines().nth(1).expect("a header line");
    assert!(header.contains("score") && header.contains("selected"), "{table}");
    assert_eq!(table.lines().count(), 52, "title, header and 50 rows: {table}");

    // Bad files are refused naming the candidate or line.
    for (text, expected) in [
        (
            "[{\"grasp\": 9, \"quality\": 1.5}]",
            "candidate 1: quality '1.5' is not a number in [0, 1]",
        ),
        ("[{\"grasp\": 99}]", "candidate 1:"),
        (
            "[{\"grasp\": 9, \"colour\": 1}]",
            "candidate 1: unknown key \"colour\"",
        ),
        (
            "grasp,quality\n9,0.5\n6,nan\n",
            "line 3: quality 'nan' is not a number in [0, 1]",
        ),
        ("9,0.5,x\n", "line 1: id 'x' is not a whole number"),
        ("grasp,quality,id\n", "no candidates"),
        ("", "no candidates"),
        ("[1, 2", "JSON:"),
    ] {
        let (code, _, err) = inhand(
            None,
            &["rank", "--object", "can", "--task", "8", "--candidates", "-"],
            Some(text),
        );
        assert_eq!(code, 2, "{text}: {err}");
        assert!(
            err.contains("--candidates -: ") && err.contains(expected),
            "{text}: {err}"
        );
    }
    let (code, _, err) = inhand(
        None,
        &[
            "rank",
            "--object",
            "can",
            "--task",
            "8",
            "--candidates",
            "/nonexistent.csv",
        ],
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--candidates /nonexistent.csv"), "{err}");
}

#[test]
fn report_batch_answers_each_line_in_order_offline_words_for_refusals() {
    use inhand_tests::harness::inhand;
    let daemon = inhand_tests::harness::Daemon::start("reportbatch", "adaptive", "");
    let lines = [
        r#"{"object": "can", "from": 9, "to": 8, "success": true}"#,
        r#"{"object": "pen", "from": "prismatic-2-finger", "to": "6", "success": false, "actions": ["synergy-gait"]}"#,
        r#"{"object": "pen", "from": 8, "to": 8, "success": true}"#,
        r#"{"object": "pen", "from": 8, "to": 6}"#,
        r#"{"object": "teapot", "from": 8, "to": 6, "success": true}"#,
        "",
        r#"{"object": "can", "from": 9, "to": 8, "success": false, "colour": 1}"#,
        r#"{"object": "pen", "from": "8@along+", "to": "6@along+", "success": true}"#,
    ];
    let input = lines.join("\n") + "\n";
    let (code, out, err) = inhand(Some(&daemon.prefix), &["report", "--batch"], Some(&input));
    assert_eq!(code, 0, "{err}");
    let answers: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    assert_eq!(answers.len(), 7, "one answer per non-empty line: {out}");
    for a in &answers {
        assert_eq!(a["schema"], "inhand.v1", "{a}");
    }
    assert_eq!(answers[0]["accepted"], true, "{}", answers[0]);
    assert_eq!(
        answers[1]["actions"],
        serde_json::json!(["synergy-gait"]),
        "{}",
        answers[1]
    );
    // Lines sent on one stream batch share the first generation that includes them.
    assert!(answers[0]["generation"].as_u64() > Some(1), "{}", answers[0]);
    assert!(answers[1]["generation"].as_u64() >= answers[0]["generation"].as_u64());
    // A refused line names why, in the words `inhand report` uses, and the rest go on.
    let (_, _, single) = inhand(
        Some(&daemon.prefix),
        &[
            "report",
            "--object",
            "pen",
            "--from",
            "8",
            "--to",
            "8",
            "--success",
        ],
        None,
    );
    assert_eq!(
        format!("inhand: {}", answers[2]["error"].as_str().unwrap()),
        single.trim(),
        "{}",
        answers[2]
    );
    assert!(
        answers[3]["error"].as_str().unwrap().contains("success"),
        "{}",
        answers[3]
    );
    assert!(
        answers[4]["error"].as_str().unwrap().starts_with("object: "),
        "{}",
        answers[4]
    );
    assert!(
        answers[5]["error"].as_str().unwrap().contains("colour"),
        "{}",
        answers[5]
    );
    assert_eq!(answers[6]["from_pose"], "along+", "{}", answers[6]);
    // Three accepted: the daemon folded exactly those.
    let (_, stats, _) = inhand(Some(&daemon.prefix), &["--json", "stats"], None);
    let stats: serde_json::Value = serde_json::from_str(&stats).unwrap();
    assert_eq!(stats["events_folded"], 3, "{stats}");
}

#[test]
fn completions_man_and_version_come_from_the_command_itself() {
    use inhand_tests::harness::inhand;
    for (shell, marker) in [
        ("bash", "complete -F _inhand"),
        ("zsh", "#compdef inhand"),
        ("fish", "complete -c inhand"),
    ] {
        let (code, out, err) = inhand(None, &["completions", shell], None);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains(marker), "{shell}: {}", &out[..out.len().min(300)]);
        for sub in ["plan", "rank", "report", "watch", "completions"] {
            assert!(out.contains(sub), "{shell} completes {sub}");
        }
    }
    let (code, _, err) = inhand(None, &["completions", "tcsh"], None);
    assert_eq!(code, 2);
    assert!(err.contains("tcsh") && err.contains("bash"), "{err}");
    let (code, man, err) = inhand(None, &["man"], None);
    assert_eq!(code, 0, "{err}");
    assert!(man.contains(".TH inhand 1"), "{}", &man[..man.len().min(300)]);
    assert!(
        man.contains("watch") && man.contains("\\-\\-service\\-prefix"),
        "the page lists commands and flags"
    );
    let schema = format!("wire schema {}", inhand_schemas::SCHEMA_VERSION);
    let (code, version, _) = inhand(None, &["--version"], None);
    assert_eq!(code, 0);
    assert!(
        version.contains(env!("CARGO_PKG_VERSION")) && version.contains(&schema),
        "{version}"
    );
    let out = Command::new(binary("inhandd"))
        .arg("--version")
        .output()
        .expect("inhandd --version");
    let version = String::from_utf8_lossy(&out.stdout);
    assert!(
        version.starts_with("inhandd ") && version.contains(&schema),
        "{version}"
    );
}

#[test]
fn every_json_document_starts_with_its_schema_and_absent_values_are_null() {
    use inhand_tests::harness::inhand;
    for args in [
        &["--json", "plan", "--object", "pen", "--from", "8", "--to", "15"][..],
        &[
            "--json",
            "rank",
            "--object",
            "can",
            "--task",
            "8",
            "--candidate",
            "9:0.7",
            "--candidate",
            "6",
        ],
        &["--json", "classify", "--diameter-mm", "15", "--length-mm", "130"],
        &["--json", "grasps"],
        &["--json", "key-grasps"],
        &["--json", "plan", "--object", "pen", "--from", "8", "--to", "99"],
    ] {
        let (_, out, _) = inhand(None, args, None);
        assert!(out.starts_with("{\"schema\":\"inhand.v1\""), "{args:?}: {out}");
    }
    // A rank entry without an id or quality says null, as a plan without
    // alternatives does.
    let (_, out, _) = inhand(
        None,
        &[
            "--json",
            "rank",
            "--object",
            "can",
            "--task",
            "8",
            "--candidate",
            "6",
        ],
        None,
    );
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let entry = doc["ranked"][0].as_object().expect("an entry");
    assert!(entry["id"].is_null() && entry["quality"].is_null(), "{doc}");
    let (_, out, _) = inhand(
        None,
        &["--json", "plan", "--object", "pen", "--from", "8", "--to", "15"],
        None,
    );
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        doc.as_object()
            .unwrap()
            .get("alternatives")
            .is_some_and(|a| a.is_null()),
        "{doc}"
    );
}

/// Runs `inhandd` until it serves, stops it, and returns (success, stderr).
fn run_logging(format: Option<&str>) -> (bool, String) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let prefix = unique_prefix("logfmt");
    let mut command = Command::new(binary("inhandd"));
    command
        .args(["--service-prefix", &prefix, "--config", "/dev/null"])
        .arg("--state-dir")
        .arg(dir.path().join("state"))
        .env_remove("NOTIFY_SOCKET")
        .env_remove("INHAND_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    match format {
        Some(f) => command.env("INHAND_LOG_FORMAT", f),
        None => command.env_remove("INHAND_LOG_FORMAT"),
    };
    let mut child = command.spawn().expect("starting inhandd");
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        if child.try_wait().expect("waiting").is_some() {
            break;
        }
        if inhand_client::Client::connect(&prefix).is_ok() {
            signal(child.id(), "TERM");
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("its exit");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn logs_are_readable_text_or_json_lines() {
    let (ok, text) = run_logging(None);
    assert!(ok, "{text}");
    assert!(
        text.contains("mode=adaptive"),
        "the mode by its configuration name: {text}"
    );
    assert!(
        text.contains("stopped requests=") && text.contains("events_folded=0"),
        "the summary as fields, not Debug: {text}"
    );
    assert!(
        !text.contains("RunSummary") && !text.contains("Adaptive"),
        "{text}"
    );

    let (ok, json) = run_logging(Some("json"));
    assert!(ok, "{json}");
    let lines: Vec<serde_json::Value> = json
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not a JSON line ({e}): {l}")))
        .collect();
    let serving = lines
        .iter()
        .find(|l| l["message"] == "serving")
        .unwrap_or_else(|| panic!("a serving line: {json}"));
    assert_eq!(serving["level"], "INFO");
    assert_eq!(serving["mode"], "adaptive", "{serving}");
    assert!(
        serving["timestamp"].is_string() && serving["target"].is_string(),
        "{serving}"
    );
    let stopped = lines
        .iter()
        .find(|l| l["message"] == "stopped")
        .expect("a stopped line");
    assert_eq!(stopped["events_folded"], 0, "{stopped}");

    let (ok, refused) = run_logging(Some("xml"));
    assert!(!ok);
    assert!(
        refused.contains("INHAND_LOG_FORMAT=xml: expected text or json"),
        "{refused}"
    );
}
