//! Starts real `inhandd` processes with unique service prefixes and state
//! directories, so daemon tests run in parallel and leave nothing behind.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A directory next to the running test binary's: `target/<profile>`.
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    let deps = exe.parent().expect("a directory");
    if deps.ends_with("deps") {
        deps.parent().expect("target/<profile>").to_path_buf()
    } else {
        deps.to_path_buf()
    }
}

/// The path of a workspace binary, built by `cargo test --workspace`.
pub fn binary(name: &str) -> PathBuf {
    let path = target_dir().join(name);
    assert!(
        path.exists(),
        "{} is missing: run the tests with `cargo test --workspace`, which builds every binary",
        path.display()
    );
    path
}

/// A unique service prefix for this test.
pub fn unique_prefix(test: &str) -> String {
    format!(
        "inhand-test-{}-{}-{}",
        std::process::id(),
        test,
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// A running daemon; killed on drop if still running.
pub struct Daemon {
    child: Option<Child>,
    /// Its service prefix.
    pub prefix: String,
    dir: tempfile::TempDir,
    config: String,
    state: Option<PathBuf>,
}

impl Daemon {
    /// Starts `inhandd` in `mode` with extra TOML `config` and waits until it answers.
    pub fn start(test: &str, mode: &str, config: &str) -> Daemon {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let mut daemon = Daemon {
            child: None,
            prefix: unique_prefix(test),
            dir,
            config: config.to_string(),
            state: None,
        };
        daemon.spawn(mode);
        daemon
    }

    /// Like [`Daemon::start`] with no extra config, on the state directory `state`
    /// (a test's own disk, say).
    pub fn start_with_state(test: &str, mode: &str, state: &Path) -> Daemon {
        let mut daemon = Daemon {
            child: None,
            prefix: unique_prefix(test),
            dir: tempfile::tempdir().expect("a temporary directory"),
            config: String::new(),
            state: Some(state.to_path_buf()),
        };
        daemon.spawn(mode);
        daemon
    }

    /// The state directory.
    pub fn state_dir(&self) -> PathBuf {
        if let Some(state) = &self.state {
            return state.clone();
        }
        self.dir.path().join("state")
    }

    /// Restarts with extra command-line arguments.
    pub fn restart_with(&mut self, mode: &str, extra: &[&str]) {
        assert!(self.child.is_none(), "restart only a stopped daemon");
        self.spawn_with(mode, extra);
    }

    fn spawn(&mut self, mode: &str) {
        self.spawn_with(mode, &[]);
    }

    fn spawn_with(&mut self, mode: &str, extra: &[&str]) {
        let config_path = self.dir.path().join("inhandd.toml");
        std::fs::write(&config_path, &self.config).expect("writing the config");
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(self.dir.path().join("inhandd.log"))
            .expect("the log file");
        let child = Command::new(binary("inhandd"))
            .arg("--service-prefix")
            .arg(&self.prefix)
            .arg("--state-dir")
            .arg(self.state_dir())
            .arg("--mode")
            .arg(mode)
            .arg("--config")
            .arg(&config_path)
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("starting inhandd");
        self.child = Some(child);
        self.wait_ready();
    }

    /// Starts another daemon on this one's state directory (and a new prefix) and
    /// returns its exit status and log, without waiting for it to serve.
    pub fn run_once(&self, extra: &[&str]) -> (std::process::ExitStatus, String) {
        let out = Command::new(binary("inhandd"))
            .arg("--service-prefix")
            .arg(unique_prefix("once"))
            .arg("--state-dir")
            .arg(self.state_dir())
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .output()
            .expect("running inhandd");
        (out.status, String::from_utf8_lossy(&out.stderr).into_owned())
    }

    /// Like [`Daemon::run_once`], on a copy of the state directory (so it can run
    /// while this daemon holds the original); the copy is stopped with SIGTERM once it
    /// serves, or returns early if it refuses to start.
    pub fn run_once_on_copy(&self, extra: &[&str]) -> (std::process::ExitStatus, String) {
        let copy = self
            .dir
            .path()
            .join(format!("copy-{}", COUNTER.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(&copy).expect("a copy directory");
        for entry in std::fs::read_dir(self.state_dir()).expect("the state directory") {
            let entry = entry.expect("an entry");
            if entry.file_name() != "LOCK" {
                std::fs::copy(entry.path(), copy.join(entry.file_name())).expect("copying state");
            }
        }
        let mut child = Command::new(binary("inhandd"))
            .arg("--service-prefix")
            .arg(unique_prefix("copy"))
            .arg("--state-dir")
            .arg(&copy)
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("running inhandd");
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if child.try_wait().expect("waiting").is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        if child.try_wait().expect("waiting").is_none() {
            signal(child.id(), "TERM");
        }
        let out = child.wait_with_output().expect("its output");
        (out.status, String::from_utf8_lossy(&out.stderr).into_owned())
    }

    /// Restarts a daemon that was stopped or killed, same prefix and state.
    pub fn restart(&mut self, mode: &str) {
        assert!(self.child.is_none(), "restart only a stopped daemon");
        self.spawn(mode);
    }

    fn wait_ready(&mut self) {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            if inhand_client::Client::connect(&self.prefix).is_ok() {
                return;
            }
            if let Some(status) = self.child.as_mut().and_then(|c| c.try_wait().ok().flatten()) {
                panic!("inhandd exited early with {status}: {}", self.log());
            }
            assert!(
                Instant::now() < deadline,
                "inhandd did not answer within 30 s: {}",
                self.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The daemon's log so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(self.dir.path().join("inhandd.log")).unwrap_or_default()
    }

    /// Its process id.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().map(Child::id).expect("a running daemon")
    }

    /// SIGKILL, and reap.
    pub fn kill9(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }

    /// SIGTERM, then waits for the exit status.
    pub fn terminate(&mut self) -> std::process::ExitStatus {
        let mut child = self.child.take().expect("a running daemon");
        signal(child.id(), "TERM");
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            if let Some(status) = child.try_wait().expect("waiting for inhandd") {
                return status;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                panic!("inhandd did not stop within 30 s of SIGTERM: {}", self.log());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Where the daemon keeps its files (for tests that look at them).
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        self.kill9();
        reclaim_dead_nodes();
    }
}

/// Sends a signal by name with `kill(1)`.
pub fn signal(pid: u32, name: &str) {
    let status = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(pid.to_string())
        .status()
        .expect("kill(1)");
    assert!(status.success(), "kill -{name} {pid} failed");
}

/// Removes what killed processes left in shared memory. Bounded: iceoryx2's cleanup
/// can wait on a shared-memory object a killed process never sized (until a daemon's
/// sweep removes it), so it runs on a thread given 5 s, then left to finish alone.
pub fn reclaim_dead_nodes() {
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    let cleaner = std::thread::spawn(move || {
        if let Ok(node) = inhand_schemas::services::create_node("inhand-test") {
            let _ = node.try_cleanup_dead_nodes();
        }
        let _ = done_tx.send(());
    });
    if done_rx.recv_timeout(Duration::from_secs(5)).is_ok() {
        let _ = cleaner.join();
    }
}

/// A raw client of one endpoint, for sending malformed requests: it writes the
/// request bytes itself and returns a copy of the response.
pub struct RawClient<E: inhand_schemas::Endpoint> {
    _node: iceoryx2::node::Node<inhand_schemas::services::Ipc>,
    client: iceoryx2::port::client::Client<inhand_schemas::services::Ipc, E::Request, u128, E::Response, ()>,
    wake: iceoryx2::port::notifier::Notifier<inhand_schemas::services::Ipc>,
}

impl<E: inhand_schemas::Endpoint> RawClient<E> {
    /// Opens the endpoint of the daemon at `prefix`.
    pub fn open(prefix: &str) -> RawClient<E> {
        let node = inhand_schemas::services::create_node("inhand-test").expect("a node");
        let client = inhand_schemas::services::open::<E>(&node, prefix, 1)
            .expect("the endpoint")
            .client_builder()
            .create()
            .expect("a client port");
        let wake = inhand_schemas::services::open_wake(&node, prefix, inhand_schemas::services::Wake::Server)
            .expect("the wake service")
            .notifier_builder()
            .create()
            .expect("a notifier");
        RawClient {
            _node: node,
            client,
            wake,
        }
    }

    /// Sends a request written as raw bytes (`bytes` cover the payload from its start;
    /// the rest is zero) and returns the response, or `None` after `timeout`.
    pub fn send_bytes(&self, bytes: &[u8], timeout: Duration) -> Option<E::Response> {
        let mut request = self.client.loan_uninit().expect("a request loan");
        let size = std::mem::size_of::<E::Request>();
        let slot = request.payload_mut();
        // SAFETY: the request types are plain data (any byte pattern is a value); we
        // write at most `size` bytes into the slot, zeroing the rest.
        let request = unsafe {
            let ptr = slot.as_mut_ptr().cast::<u8>();
            ptr.write_bytes(0, size);
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), ptr, bytes.len().min(size));
            request.assume_init()
        };
        self.exchange(request, timeout)
    }

    /// Sends a typed request and returns the response, or `None` after `timeout`.
    pub fn send(&self, value: E::Request, timeout: Duration) -> Option<E::Response> {
        let request = self
            .client
            .loan_uninit()
            .expect("a request loan")
            .write_payload(value);
        self.exchange(request, timeout)
    }

    /// Sends all `values` before reading any answer (up to the service's in-flight
    /// limit), then returns each answer in order; `None` for one that did not come.
    pub fn send_all(&self, values: &[E::Request], timeout: Duration) -> Vec<Option<E::Response>> {
        let pending: Vec<_> = values
            .iter()
            .map(|v| {
                self.client
                    .loan_uninit()
                    .expect("a request loan")
                    .write_payload(*v)
                    .send()
                    .expect("sending")
            })
            .collect();
        let _ = self.wake.notify();
        let deadline = Instant::now() + timeout;
        let mut answers: Vec<Option<E::Response>> = vec![None; pending.len()];
        while Instant::now() < deadline && answers.iter().any(Option::is_none) {
            for (p, a) in pending.iter().zip(answers.iter_mut()) {
                if a.is_none()
                    && let Some(response) = p.receive().expect("receiving")
                {
                    *a = Some(*response.payload());
                }
            }
            std::thread::sleep(Duration::from_micros(50));
        }
        answers
    }

    fn exchange(
        &self,
        request: iceoryx2::request_mut::RequestMut<
            inhand_schemas::services::Ipc,
            E::Request,
            u128,
            E::Response,
            (),
        >,
        timeout: Duration,
    ) -> Option<E::Response> {
        let pending = request.send().expect("sending");
        let _ = self.wake.notify();
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Some(response) = pending.receive().expect("receiving") {
                return Some(*response.payload());
            }
            std::thread::sleep(Duration::from_micros(50));
        }
        None
    }
}

/// Runs `inhand` against the daemon at `prefix` (or `--offline` when `None`) with
/// `args` and optional stdin; returns the exit code, stdout and stderr.
pub fn inhand(prefix: Option<&str>, args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    use std::io::Write;
    let mut cmd = Command::new(binary("inhand"));
    match prefix {
        Some(p) => cmd.args(["--service-prefix", p]),
        None => cmd.arg("--offline"),
    };
    let mut child = cmd
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting inhand");
    // Fed from a thread: a large batch fills both pipes, and writing all of stdin
    // before reading stdout would wait forever.
    let writer = child.stdin.take().map(|mut pipe| {
        let input = stdin.unwrap_or("").to_string();
        std::thread::spawn(move || {
            let _ = pipe.write_all(input.as_bytes());
        })
    });
    let out = child.wait_with_output().expect("inhand's output");
    if let Some(writer) = writer {
        writer.join().expect("the stdin writer");
    }
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Every attempt the daemon's model holds, over all objects and transitions (from its
/// model export).
pub fn total_attempts(client: &mut inhand_client::Client) -> u64 {
    client
        .model()
        .expect("the model")
        .value
        .attempts
        .iter()
        .map(|a| u64::from(*a))
        .sum()
}

/// Folds `events` (outcomes reported without actions) into `core` as the daemon's
/// learner does: each counts for the candidate the model names at that moment, which
/// after enough failures is not always the first; then the touched objects are
/// re-solved. What a test replays to check answers at a generation.
pub fn fold_as_reported(core: &mut inhand_policies::Planner, events: &[inhand_policies::Outcome]) {
    let trials: Vec<_> = events.iter().map(|&o| (o, None)).collect();
    let mut candidates = Vec::with_capacity(trials.len());
    core.fold_reported(&trials, &mut candidates)
        .expect("a reported outcome folds");
    core.resolve_outcomes(events.iter().copied());
}
