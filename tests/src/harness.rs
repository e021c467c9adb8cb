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
        };
        daemon.spawn(mode);
        daemon
    }

    /// The state directory.
    pub fn state_dir(&self) -> PathBuf {
        self.dir.path().join("state")
    }

    fn spawn(&mut self, mode: &str) {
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
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("starting inhandd");
        self.child = Some(child);
        self.wait_ready();
    }

    /// Restarts a daemon that was stopped or killed, same prefix and state.
    pub fn restart(&mut self, mode: &str) {
        assert!(self.child.is_none(), "restart only a stopped daemon");
        self.spawn(mode);
    }

    fn wait_ready(&mut self) {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            if inhand_client::Planner::connect(&self.prefix).is_ok() {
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

/// Removes what killed processes left in shared memory.
pub fn reclaim_dead_nodes() {
    if let Ok(node) = iceoryx2::prelude::NodeBuilder::new()
        .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
        .create::<iceoryx2::prelude::ipc::Service>()
    {
        let _ = node.try_cleanup_dead_nodes();
    }
}
