//! The maintenance threads: reclaim dead clients' iceoryx2 resources away from the
//! request thread, and remove the entries iceoryx2 itself cannot.
//!
//! Why iceoryx2 cannot clean some dead nodes: every file in a node's directory (its
//! details, one tag per service and per port) is a static storage created with
//! permission `0600` and switched to its final `0400` once written; the node's
//! monitor files are created `0200` and switched the same way. iceoryx2 skips files
//! still in the `0600`/`0200` state because they look "being created". A client
//! SIGKILLed inside one of those few instructions leaves such a file for good:
//! - a dead node's directory holds a `0600` tag: the cleanup removes everything
//!   else, cannot remove the non-empty directory, reports a failed cleanup and keeps
//!   the node, so every later cleanup tries (and fails) again;
//! - a directory with no monitor (killed between details and monitor), a monitor
//!   left in its `0200` initial state, or one whose state file is gone (killed while
//!   its node was being removed at exit): never listed as a live or dead node iceoryx2
//!   can clean, never removed;
//! - worse, a shared-memory object (`/dev/shm/iox2_*`) is created write-only and made
//!   readable once initialised; one left unfinished stays, and one never even sized
//!   hangs iceoryx2's cleanup: when it opens it to detach the dead port, its open loop
//!   retries a zero-size mapping with no timeout, so the cleanup (and whatever thread
//!   runs it) waits until someone removes the object.
//!
//! So the work is split over two threads: `inhand-reclaim` runs iceoryx2's cleanup
//! (which may block), `inhand-sweep` removes what iceoryx2 cannot (and never calls
//! iceoryx2), which also unblocks a hung cleanup within [`STALE_AFTER`].
//!
//! Why removing them is safe:
//! - Only a node's own process writes in its directory. Once iceoryx2's monitor says
//!   the node is dead (the process's lock on its state file is gone), nobody can be
//!   finishing those files. A tag still `0600` means its process died inside the
//!   tag's creation, and iceoryx2 creates a service tag before registering the node
//!   with the service and a port tag before anything else of the port: nothing in
//!   any service refers to it. After removing those files, iceoryx2's own cleanup
//!   runs again and does the rest (deregistration, the monitor).
//! - An entry with no usable monitor belongs to a process that never finished
//!   creating its node, so it never opened a service or a port; a shared-memory
//!   object that is still write-only was never initialised, and iceoryx2 itself never
//!   uses one (openers wait for it to become readable, then give up). Such entries are
//!   removed only once [`STALE_AFTER`] old: creating them takes microseconds, so only
//!   a process killed (or stopped that long) in the middle is affected.

use crate::log_limit::RepeatLimiter;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use inhand_schemas::services::Ipc;
use std::collections::HashSet;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// How old an entry without a usable monitor must be before it is removed.
pub(crate) const STALE_AFTER: Duration = Duration::from_secs(5);

/// A static storage (node details, service or port tag) still being created.
const STORAGE_INIT_MODE: u32 = 0o600;
/// A monitor file still being created.
const MONITOR_INIT_MODE: u32 = 0o200;

/// What one maintenance pass did.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PassReport {
    /// Dead nodes iceoryx2 cleaned up (on its own or after our sweep).
    pub(crate) cleaned: u64,
    /// Dead nodes whose cleanup still failed.
    pub(crate) failed: u64,
    /// Files and directories of unfinished nodes we removed.
    pub(crate) removed: u64,
}

/// Where iceoryx2 keeps its nodes, and how it names their files.
#[derive(Debug, Clone)]
pub(crate) struct NodeDir {
    dir: PathBuf,
    prefix: String,
    monitor_suffix: String,
}

impl NodeDir {
    /// The node directory of iceoryx2's configuration `config`.
    pub(crate) fn of(config: &Config) -> NodeDir {
        let text = |bytes: &[u8]| String::from_utf8_lossy(bytes).into_owned();
        NodeDir {
            dir: PathBuf::from(config.global.node_dir().to_string()),
            prefix: text(config.global.prefix.as_bytes()),
            monitor_suffix: text(config.global.node.monitor_suffix.as_bytes()),
        }
    }

    /// A node directory at `dir` with iceoryx2's default names (for tests).
    #[cfg(test)]
    fn at(dir: &Path) -> NodeDir {
        NodeDir {
            dir: dir.to_path_buf(),
            prefix: "iox2_".into(),
            monitor_suffix: ".node_monitor".into(),
        }
    }

    /// The state file of node `id`'s monitor; its context and owner lock add suffixes.
    fn monitor(&self, id: &str) -> PathBuf {
        self.dir
            .join(format!("{}{id}{}", self.prefix, self.monitor_suffix))
    }

    fn monitor_files(&self, id: &str) -> [PathBuf; 3] {
        let state = self.monitor(id);
        let with = |s: &str| PathBuf::from(format!("{}{s}", state.display()));
        [with("_context"), with("_owner_lock"), state]
    }

    /// Removes the `0600` files of the directories of `dead` nodes, so iceoryx2's
    /// cleanup can finish them. Returns files removed.
    fn clear_unfinished_storage(&self, dead: &HashSet<String>) -> u64 {
        let mut removed = 0;
        for id in dead {
            let Ok(entries) = std::fs::read_dir(self.dir.join(id)) else {
                continue;
            };
            for entry in entries.flatten() {
                if mode(&entry.path()) == Some(STORAGE_INIT_MODE)
                    && std::fs::remove_file(entry.path()).is_ok()
                {
                    removed += 1;
                }
            }
        }
        removed
    }

    /// Removes entries of nodes that never finished being created and are older than
    /// `stale_after`: directories with no monitor, and monitors still in their initial
    /// state (with their directory). Returns files and directories removed.
    fn remove_unfinished_nodes(&self, now: SystemTime, stale_after: Duration) -> u64 {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return 0;
        };
        let old = |path: &Path| {
            std::fs::symlink_metadata(path)
                .and_then(|m| m.modified())
                .is_ok_and(|t| now.duration_since(t).is_ok_and(|age| age >= stale_after))
        };
        let mut removed = 0;
        let mut ids = HashSet::new();
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(id) = self.node_id_of(&name) {
                ids.insert(id);
            }
        }
        for id in ids {
            let files = self.monitor_files(&id);
            let [context, _, state] = &files;
            // No state file: nobody can hold the lock a live node holds on it (a node
            // torn down halfway by a kill during its own exit, or never finished).
            let unfinished = !state.exists()
                || mode(context) == Some(MONITOR_INIT_MODE)
                || mode(state) == Some(MONITOR_INIT_MODE);
            let dir = self.dir.join(&id);
            let newest_is_old =
                files.iter().filter(|f| f.exists()).all(|f| old(f)) && (!dir.exists() || old(&dir));
            if !unfinished || !newest_is_old {
                continue;
            }
            removed += remove_dir_files(&dir);
            for f in &files {
                if std::fs::remove_file(f).is_ok() {
                    removed += 1;
                }
            }
        }
        removed
    }

    /// The node id a node-directory entry belongs to: a directory named by the id, or
    /// a monitor file `<prefix><id><suffix>[_context|_owner_lock]`.
    fn node_id_of(&self, name: &str) -> Option<String> {
        let is_id = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
        if is_id(name) {
            return Some(name.to_string());
        }
        let rest = name.strip_prefix(&self.prefix)?;
        let (id, tail) = rest.split_once(self.monitor_suffix.as_str())?;
        (is_id(id) && matches!(tail, "" | "_context" | "_owner_lock")).then(|| id.to_string())
    }
}

/// Where POSIX shared memory lives on Linux.
const SHM_DIR: &str = "/dev/shm";

/// Removes iceoryx2 shared-memory objects named `<prefix>*` in `dir` that were never
/// initialised (still not readable by their owner: sized or not) and are older than
/// `stale_after`.
fn remove_unfinished_shared_memory(dir: &Path, prefix: &str, now: SystemTime, stale_after: Duration) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(prefix) {
            continue;
        }
        let Ok(meta) = entry.path().symlink_metadata() else {
            continue;
        };
        let unfinished = meta.is_file() && meta.permissions().mode() & 0o400 == 0;
        let stale = meta
            .modified()
            .is_ok_and(|t| now.duration_since(t).is_ok_and(|age| age >= stale_after));
        if unfinished && stale && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Removes the plain files in `dir` and then `dir`; returns entries removed.
fn remove_dir_files(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        if entry.file_type().is_ok_and(|t| t.is_file()) && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    if std::fs::remove_dir(dir).is_ok() {
        removed += 1;
    }
    removed
}

/// The permission bits of `path`, not following a symlink.
fn mode(path: &Path) -> Option<u32> {
    std::fs::symlink_metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.permissions().mode() & 0o7777)
}

/// One reclaim pass: iceoryx2's dead-node cleanup, then the removal of the unfinished
/// files that made it fail, then its cleanup again for the nodes that unblocked.
/// May block while a never-sized shared-memory object exists (see the module doc).
pub(crate) fn reclaim(node: &Node<Ipc>, dir: &NodeDir) -> PassReport {
    let first = node.try_cleanup_dead_nodes();
    let mut report = PassReport {
        cleaned: first.cleanups,
        failed: first.failed_cleanups,
        removed: 0,
    };
    if first.failed_cleanups > 0 {
        let dead = dead_nodes(node.config());
        report.removed += dir.clear_unfinished_storage(&dead);
        let second = node.try_cleanup_dead_nodes();
        report.cleaned += second.cleanups;
        report.failed = second.failed_cleanups;
    }
    report
}

/// One sweep: removes stale unfinished node entries and never-sized shared memory.
/// Never calls iceoryx2, so it cannot hang where iceoryx2's cleanup can.
fn sweep(dir: &NodeDir) -> u64 {
    let now = SystemTime::now();
    remove_unfinished_shared_memory(Path::new(SHM_DIR), &dir.prefix, now, STALE_AFTER)
        + dir.remove_unfinished_nodes(now, STALE_AFTER)
}

/// Says, in one sentence per minute at most, that clients could not be connected
/// ([`crate::ports::UNCONNECTED`]), with the limit and the key that raises it.
struct Unconnected {
    seen: u64,
    max_clients: usize,
    limiter: RepeatLimiter,
}

impl Unconnected {
    fn new(max_clients: usize) -> Unconnected {
        Unconnected {
            seen: 0,
            max_clients,
            limiter: RepeatLimiter::new(Duration::from_secs(60)),
        }
    }

    fn report(&mut self) {
        let now = crate::ports::UNCONNECTED.load(std::sync::atomic::Ordering::Relaxed);
        if now == self.seen || self.limiter.allow().is_none() {
            return;
        }
        tracing::warn!(
            connections = now - self.seen,
            max_clients = self.max_clients,
            "could not connect clients to the daemon's services: all {} client slots may be taken (serving.max_clients raises the limit) or a client was killed while it connected; those clients are refused, the others served",
            self.max_clients
        );
        self.seen = now;
    }
}

/// The ids of the nodes iceoryx2 reports dead.
fn dead_nodes(config: &Config) -> HashSet<String> {
    let mut dead = HashSet::new();
    let _ = Node::<Ipc>::list(config, |state| {
        if let NodeState::Dead(view) = &state {
            dead.insert(view.id().value().to_string());
        }
        CallbackProgression::Continue
    });
    dead
}

/// The two maintenance threads; [`Maintenance::stop`] ends them.
pub(crate) struct Maintenance {
    stop_reclaim: crossbeam_channel::Sender<()>,
    stop_sweep: crossbeam_channel::Sender<()>,
    reclaim: std::thread::JoinHandle<()>,
    sweep: std::thread::JoinHandle<()>,
    first_pass: crossbeam_channel::Receiver<PassReport>,
}

impl Maintenance {
    /// Starts both threads; each runs a pass at once and then every `interval`. Both
    /// run under `SCHED_IDLE`, so they never compete with the request thread or clients.
    pub(crate) fn start(interval: Duration, max_clients: usize) -> std::io::Result<Maintenance> {
        let dir = NodeDir::of(inhand_schemas::services::iceoryx2_config());
        let (stop_sweep, sweep_stop) = crossbeam_channel::bounded::<()>(0);
        let sweep_dir = dir.clone();
        let sweep = std::thread::Builder::new()
            .name("inhand-sweep".into())
            .spawn(move || {
                lower_priority();
                loop {
                    let removed = sweep(&sweep_dir);
                    if removed > 0 {
                        tracing::debug!(removed, "removed unfinished iceoryx2 entries of killed processes");
                    }
                    if !matches!(
                        sweep_stop.recv_timeout(interval),
                        Err(crossbeam_channel::RecvTimeoutError::Timeout)
                    ) {
                        break;
                    }
                }
            })?;
        let (stop_reclaim, reclaim_stop) = crossbeam_channel::bounded::<()>(0);
        let (first_tx, first_pass) = crossbeam_channel::bounded::<PassReport>(1);
        let reclaim = std::thread::Builder::new().name("inhand-reclaim".into()).spawn(move || {
            lower_priority();
            let node = match inhand_schemas::services::create_node("inhandd-maintenance") {
                Ok(node) => node,
                Err(e) => {
                    tracing::error!(error = %e, "maintenance: cannot create an iceoryx2 node; dead clients are not reclaimed");
                    return;
                }
            };
            let mut failures = RepeatLimiter::new(Duration::from_secs(60));
            let mut unconnected = Unconnected::new(max_clients);
            let mut failing_passes = 0u32;
            let mut first = Some(first_tx);
            loop {
                let report = reclaim(&node, &dir);
                if let Some(tx) = first.take() {
                    let _ = tx.send(report);
                }
                if report.cleaned > 0 || report.removed > 0 {
                    tracing::debug!(cleaned = report.cleaned, removed = report.removed, "reclaimed dead clients");
                }
                // A failure can be another process cleaning the same node right now:
                // only one that persists for three passes is worth a line.
                failing_passes = if report.failed > 0 { failing_passes + 1 } else { 0 };
                if failing_passes >= 3
                    && let Some(repeats) = failures.allow()
                {
                    tracing::warn!(
                        failed = report.failed,
                        repeats,
                        node_dir = %dir.dir.display(),
                        "dead iceoryx2 nodes that could not be cleaned up (another user's, or damaged)"
                    );
                }
                unconnected.report();
                if !matches!(reclaim_stop.recv_timeout(interval), Err(crossbeam_channel::RecvTimeoutError::Timeout)) {
                    break;
                }
            }
        })?;
        Ok(Maintenance {
            stop_reclaim,
            stop_sweep,
            reclaim,
            sweep,
            first_pass,
        })
    }

    /// Waits (at most `timeout`) for the first reclaim pass, so a dead daemon's server
    /// is gone before this one opens its services.
    pub(crate) fn wait_first_pass(&self, timeout: Duration) -> Option<PassReport> {
        self.first_pass.recv_timeout(timeout).ok()
    }

    /// Stops the reclaim thread first (the sweep unblocks it if iceoryx2 hangs), then
    /// the sweep.
    pub(crate) fn stop(self) {
        drop(self.stop_reclaim);
        let _ = self.reclaim.join();
        drop(self.stop_sweep);
        let _ = self.sweep.join();
    }
}

/// Puts the calling thread in `SCHED_IDLE`: it runs only on a CPU nothing else wants,
/// and any woken request thread or client preempts it at once (a niced thread still
/// gets slices of milliseconds next to a busy request thread's clients). Falls back to
/// nice 19 where the policy cannot be set; best effort.
fn lower_priority() {
    // SAFETY: plain syscalls on the calling thread (pid 0 = the caller; Linux applies
    // scheduling policies per thread).
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) != 0 {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            let _ = libc::setpriority(libc::PRIO_PROCESS, tid, 19);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn file(path: &Path, mode: u32) {
        fs::write(path, b"").unwrap();
        fs::set_permissions(path, fs::Permissions::from_mode(mode)).unwrap();
    }

    #[test]
    fn unfinished_storage_of_dead_nodes_is_cleared_and_finished_files_are_kept() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = NodeDir::at(tmp.path());
        let node = tmp.path().join("123");
        fs::create_dir(&node).unwrap();
        file(&node.join("iox2_node.details"), 0o400);
        file(&node.join("iox2_7.port_tag"), 0o600);
        let alive = tmp.path().join("456");
        fs::create_dir(&alive).unwrap();
        file(&alive.join("iox2_8.port_tag"), 0o600);
        let removed = dir.clear_unfinished_storage(&HashSet::from(["123".to_string()]));
        assert_eq!(removed, 1);
        assert!(node.join("iox2_node.details").exists());
        assert!(!node.join("iox2_7.port_tag").exists());
        assert!(
            alive.join("iox2_8.port_tag").exists(),
            "a node not reported dead is left alone"
        );
    }

    #[test]
    fn unfinished_nodes_are_removed_only_once_stale_and_finished_monitors_never() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = NodeDir::at(tmp.path());
        // No monitor at all.
        fs::create_dir(tmp.path().join("1")).unwrap();
        file(&tmp.path().join("1").join("iox2_node.details"), 0o600);
        // A monitor in its initial state.
        fs::create_dir(tmp.path().join("2")).unwrap();
        file(&tmp.path().join("iox2_2.node_monitor"), 0o200);
        file(&tmp.path().join("iox2_2.node_monitor_context"), 0o200);
        // A monitor torn down halfway: its state file (the one a live node locks) gone.
        file(&tmp.path().join("iox2_4.node_monitor_context"), 0o400);
        file(&tmp.path().join("iox2_4.node_monitor_owner_lock"), 0o600);
        // A finished monitor: the node's liveness is iceoryx2's to judge.
        fs::create_dir(tmp.path().join("3")).unwrap();
        file(&tmp.path().join("iox2_3.node_monitor"), 0o600);
        file(&tmp.path().join("iox2_3.node_monitor_context"), 0o400);
        file(&tmp.path().join("iox2_3.node_monitor_owner_lock"), 0o600);
        // Not stale yet: nothing removed.
        assert_eq!(dir.remove_unfinished_nodes(SystemTime::now(), STALE_AFTER), 0);
        let later = SystemTime::now() + STALE_AFTER + Duration::from_secs(1);
        assert_eq!(dir.remove_unfinished_nodes(later, STALE_AFTER), 2 + 3 + 2);
        assert!(!tmp.path().join("iox2_4.node_monitor_context").exists());
        assert!(!tmp.path().join("1").exists());
        assert!(!tmp.path().join("2").exists());
        assert!(!tmp.path().join("iox2_2.node_monitor").exists());
        assert!(tmp.path().join("3").exists());
        assert!(tmp.path().join("iox2_3.node_monitor_owner_lock").exists());
    }

    #[test]
    fn only_stale_unfinished_shared_memory_of_our_prefix_is_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let at = |name: &str, mode: u32, bytes: &[u8]| {
            let path = tmp.path().join(name);
            fs::write(&path, bytes).unwrap();
            fs::set_permissions(&path, fs::Permissions::from_mode(mode)).unwrap();
            path
        };
        let never_sized = at("iox2_a.connection", 0o200, b"");
        let never_finished = at("iox2_e.event_mgmt", 0o200, b"half made");
        let sized = at("iox2_b.connection", 0o600, b"data");
        let readable_empty = at("iox2_c.dynamic", 0o600, b"");
        let other = at("other_d", 0o200, b"");
        let now = SystemTime::now();
        assert_eq!(
            remove_unfinished_shared_memory(tmp.path(), "iox2_", now, STALE_AFTER),
            0
        );
        let later = now + STALE_AFTER + Duration::from_secs(1);
        assert_eq!(
            remove_unfinished_shared_memory(tmp.path(), "iox2_", later, STALE_AFTER),
            2
        );
        assert!(!never_sized.exists() && !never_finished.exists());
        assert!(sized.exists() && readable_empty.exists() && other.exists());
    }

    #[test]
    fn only_node_entries_are_recognised() {
        let dir = NodeDir::at(Path::new("/nonexistent"));
        assert_eq!(dir.node_id_of("42").as_deref(), Some("42"));
        assert_eq!(
            dir.node_id_of("iox2_42.node_monitor_context").as_deref(),
            Some("42")
        );
        assert_eq!(dir.node_id_of("iox2_42.node_monitor_other"), None);
        assert_eq!(dir.node_id_of("iox2_x.node_monitor"), None);
        assert_eq!(dir.node_id_of("notes.txt"), None);
    }
}
