//! The state directory: its lock, its origin id, durable writes, and the errors of
//! everything that reads or writes it.
//!
//! ```text
//! LOCK                         exclusive lock, holds the owner's pid
//! ORIGIN                       this robot's 128-bit origin id, hex
//! log-<first seq>.log          segments of the event log ([`crate::record`])
//! snapshot-<last seq>.bin      learned counts up to a sequence number ([`crate::snapshot`])
//! ```

use crate::ledger::Origin;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Why the state could not be opened or recovered.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Another process holds the state directory.
    #[error(
        "state directory {dir} is in use by process {pid} (another inhandd?); stop it or use another --state-dir"
    )]
    Locked {
        /// The directory.
        dir: PathBuf,
        /// The holder's pid as it wrote it.
        pid: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        error: std::io::Error,
    },
    /// Damage that cannot be skipped safely.
    #[error(
        "{path} is damaged at byte {offset}: {message}; acknowledged events would be lost, so inhandd does not start. To start anyway, keeping the damaged file aside as *.damaged, run inhandd with --salvage"
    )]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Where.
        offset: u64,
        /// What.
        message: String,
    },
    /// A record or a snapshot could not be encoded.
    #[error("encoding durable state: {0}")]
    Encode(String),
    /// The state was made for another taxonomy or object set.
    #[error(
        "{path} was written for other grasp types or object classes (catalog fingerprint {found:016x}, this daemon's {expected:016x}); use another --state-dir"
    )]
    Catalog {
        /// The snapshot.
        path: PathBuf,
        /// Its fingerprint.
        found: u64,
        /// Ours.
        expected: u64,
    },
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |error| StoreError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Writes `bytes` to `path` so that after a crash either the old file or the whole
/// new one is there: a temporary file (owner-only), fsync, rename, fsync of the
/// directory.
pub(crate) fn write_durably(dir: &Path, tmp_name: &str, path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    use std::os::unix::fs::OpenOptionsExt;
    let tmp = dir.join(tmp_name);
    let mut f = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(&tmp)
        .map_err(io(&tmp))?;
    f.write_all(bytes).and_then(|_| f.sync_all()).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))?;
    sync_dir(dir)
}

/// Fsyncs a directory so a rename or a new file in it is durable.
pub(crate) fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

/// The open state directory: holds the lock for as long as it lives.
pub struct StateDir {
    dir: PathBuf,
    _lock: File,
    /// This robot's origin id.
    pub origin: Origin,
}

impl StateDir {
    /// Opens an existing state directory to read it, sharing its lock (so not while a
    /// daemon owns it). Returns the directory and its origin id.
    pub fn open_read_only(dir: &Path) -> Result<(PathBuf, Origin), StoreError> {
        let lock_path = dir.join("LOCK");
        let mut lock = File::open(&lock_path).map_err(io(&lock_path))?;
        if lock.try_lock_shared().is_err() {
            let mut pid = String::new();
            let _ = lock.read_to_string(&mut pid);
            return Err(StoreError::Locked {
                dir: dir.to_path_buf(),
                pid: pid.trim().to_string(),
            });
        }
        let origin_path = dir.join("ORIGIN");
        let text = std::fs::read_to_string(&origin_path).map_err(io(&origin_path))?;
        Ok((dir.to_path_buf(), parse_origin(&origin_path, &text)?))
    }

    /// Creates (0700) or opens `dir`, takes its exclusive lock and reads or makes the
    /// origin id.
    pub fn open(dir: &Path) -> Result<StateDir, StoreError> {
        use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)
            .map_err(io(dir))?;
        let lock_path = dir.join("LOCK");
        let mut lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o600)
            .open(&lock_path)
            .map_err(io(&lock_path))?;
        if lock.try_lock().is_err() {
            let mut pid = String::new();
            let _ = lock.read_to_string(&mut pid);
            return Err(StoreError::Locked {
                dir: dir.to_path_buf(),
                pid: pid.trim().to_string(),
            });
        }
        lock.set_len(0).map_err(io(&lock_path))?;
        writeln!(lock, "{}", std::process::id()).map_err(io(&lock_path))?;
        let origin_path = dir.join("ORIGIN");
        let origin = match std::fs::read_to_string(&origin_path) {
            Ok(text) => parse_origin(&origin_path, &text)?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let origin = Origin(rand::random::<u128>() | 1);
                write_durably(dir, "ORIGIN.tmp", &origin_path, format!("{origin}\n").as_bytes())?;
                origin
            }
            Err(e) => return Err(io(&origin_path)(e)),
        };
        Ok(StateDir {
            dir: dir.to_path_buf(),
            _lock: lock,
            origin,
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }
}

fn parse_origin(path: &Path, text: &str) -> Result<Origin, StoreError> {
    text.parse().map_err(|_| StoreError::Corrupt {
        path: path.to_path_buf(),
        offset: 0,
        message: "not a 32-digit hex origin id".into(),
    })
}

pub(crate) fn numbered(dir: &Path, prefix: &str, suffix: &str) -> Result<Vec<(u64, PathBuf)>, StoreError> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if let Some(n) = name
            .strip_prefix(prefix)
            .and_then(|r| r.strip_suffix(suffix))
            .and_then(|n| n.parse().ok())
        {
            out.push((n, entry.path()));
        }
    }
    out.sort();
    Ok(out)
}
