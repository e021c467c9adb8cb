//! The processes a run starts (daemons, the echo and socket servers, load clients):
//! started next to this binary, killed and reaped when dropped.

use inhand_cli::output::Failure;
use inhand_client::Client;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub struct Helper {
    child: Child,
}

impl Drop for Helper {
    fn drop(&mut self) {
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
