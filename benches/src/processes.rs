//! The processes a run starts (daemons, the echo and socket servers, load clients):
//! started next to this binary, stopped and reaped when dropped: SIGTERM first, so a
//! daemon or the echo server removes its iceoryx2 services, SIGKILL after 5 s.

use inhand_cli::output::Failure;
use inhand_client::Client;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub struct Helper {
    child: Child,
}

impl Drop for Helper {
    fn drop(&mut self) {
        if let Ok(Some(_)) = self.child.try_wait() {
            return;
        }
        if let Ok(pid) = libc::pid_t::try_from(self.child.id()) {
            // SAFETY: kill(2) on our own, not yet reaped child: the pid cannot have
            // been reused.
            unsafe { libc::kill(pid, libc::SIGTERM) };
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn sibling(name: &str) -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    exe.with_file_name(name)
}

pub fn spawn_helper(program: &std::path::Path, args: &[&str]) -> Result<Helper, Failure> {
    let child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| Failure::other(format!("starting {}: {e}", program.display())))?;
    Ok(Helper { child })
}

pub fn wait_for_daemon(prefix: &str) -> Result<(), Failure> {
    let deadline = Instant::now() + Duration::from_secs(30);
    while Client::connect(prefix).is_err() {
        if Instant::now() > deadline {
            return Err(Failure::other(format!(
                "the server at prefix {prefix} did not start"
            )));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(())
}
