//! The state directory: its lock, its origin id, durable writes, and the errors of
//! everything that reads or writes it.
//!
//! ```text
//! LOCK                         exclusive lock, holds the owner's pid
//! ORIGIN                       this robot's 128-bit origin id, hex
//! log-<first seq>.log          segments of the event log ([`crate::record`])
//! snapshot-<last seq>.bin      learned counts up to a sequence number ([`crate::snapshot`])
//! ```

use crate::origin::Origin;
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
    /// A log record that may have been acknowledged is damaged.
    #[error(
        "{path} is damaged at byte {offset}: {why}. Starting would lose {lost}, which may have been acknowledged, so inhandd does not start. To start anyway, keeping the records before the damage and the damaged file aside as *.damaged, run inhandd with --salvage"
    )]
    DamagedLog {
        /// The segment.
        path: PathBuf,
        /// Where the damaged record starts.
        offset: u64,
        /// What is wrong with it.
        why: String,
        /// What salvaging would drop.
        lost: Lost,
    },
    /// Nothing to rebuild the learned model from.
    #[error(
        "{path}: no usable snapshot ({why}) and the log does not go back to the first event, so the learned model cannot be rebuilt. To start from the expert prior instead, losing the {lost} learned events and keeping the damaged files aside as *.damaged, run inhandd with --salvage"
    )]
    Unrecoverable {
        /// The newest snapshot.
        path: PathBuf,
        /// Why each snapshot was skipped.
        why: String,
        /// Events that would be lost.
        lost: u64,
    },
    /// A file of the state directory is a symbolic link (or not a plain file).
    #[error(
        "{path} is a symbolic link or not a regular file: inhandd does not follow links inside its state directory; remove it (a link placed there could make inhandd overwrite the file it points to)"
    )]
    NotAFile {
        /// The file.
        path: PathBuf,
    },
    /// The state directory could be changed by someone else.
    #[error("state directory {dir} {why}; {fix}")]
    Unsafe {
        /// The directory.
        dir: PathBuf,
        /// What is wrong.
        why: String,
        /// How to fix it.
        fix: String,
    },
    /// A record or a snapshot could not be encoded.
    #[error("encoding durable state: {0}")]
    Encode(String),
    /// The state was made for another taxonomy or object set.
    #[error(
        "{path} was written for other grasp types, object classes or another hand (catalog fingerprint {found:016x}, this daemon's {expected:016x}); use another --state-dir, or the hand it was written for"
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
    move |error| {
        // O_NOFOLLOW on a symlink fails with ELOOP.
        if error.raw_os_error() == Some(libc::ELOOP) {
            StoreError::NotAFile {
                path: path.to_path_buf(),
            }
        } else {
            StoreError::Io {
                path: path.to_path_buf(),
                error,
            }
        }
    }
}

/// Open options that refuse a symbolic link as the last component (`O_NOFOLLOW`):
/// every file of the state directory is opened through these, so a link placed in it
/// by someone else cannot redirect a write (or a read) of inhandd's.
pub(crate) fn nofollow() -> OpenOptions {
    use std::os::unix::fs::OpenOptionsExt;
    let mut options = OpenOptions::new();
    options.custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC);
    options
}

/// Reads a whole file of the state directory, refusing links and non-files.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>, StoreError> {
    let mut file = nofollow().read(true).open(path).map_err(io(path))?;
    if !file.metadata().map_err(io(path))?.is_file() {
        return Err(StoreError::NotAFile {
            path: path.to_path_buf(),
        });
    }
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).map_err(io(path))?;
    Ok(bytes)
}

/// Creates a new owner-only file (`O_EXCL`, so never an existing file or a link).
pub(crate) fn create_new(path: &Path) -> Result<File, StoreError> {
    use std::os::unix::fs::OpenOptionsExt;
    nofollow()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
        .map_err(io(path))
}

/// Refuses a state directory this user does not own, or that others may write in.
fn check_ownership(dir: &Path) -> Result<(), StoreError> {
    use std::os::unix::fs::MetadataExt;
    let meta = std::fs::metadata(dir).map_err(io(dir))?;
    // SAFETY: geteuid has no preconditions.
    let me = unsafe { libc::geteuid() };
    let unsafe_dir = |why: String, fix: String| StoreError::Unsafe {
        dir: dir.to_path_buf(),
        why,
        fix,
    };
    if !meta.is_dir() {
        return Err(unsafe_dir(
            "is not a directory".into(),
            "give --state-dir a directory".into(),
        ));
    }
    if meta.uid() != me {
        return Err(unsafe_dir(
            format!("belongs to uid {}, not to this user (uid {me})", meta.uid()),
            format!(
                "another user could change its files under inhandd; run inhandd as its owner, or `chown -R {me} {}` if it is yours",
                dir.display()
            ),
        ));
    }
    let mode = meta.mode() & 0o7777;
    if mode & 0o022 != 0 {
        return Err(unsafe_dir(
            format!("is writable by group or others (mode {mode:04o})"),
            format!("run `chmod go-w {}` (inhandd creates it 0700)", dir.display()),
        ));
    }
    Ok(())
}

/// Writes `bytes` to `path` so that after a crash either the old file or the whole
/// new one is there: a temporary file (owner-only), fsync, rename, fsync of the
/// directory.
pub(crate) fn write_durably(dir: &Path, tmp_name: &str, path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let tmp = dir.join(tmp_name);
    // A temporary left by a crash (or anything placed there) is removed, not opened:
    // removing a link removes the link, and the new file is created exclusively.
    match std::fs::remove_file(&tmp) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&tmp)(e)),
        _ => {}
    }
    let mut f = create_new(&tmp)?;
    f.write_all(bytes).and_then(|_| f.sync_all()).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))?;
    sync_dir(dir)
}

/// Fsyncs a directory so a rename or a new file in it is durable.
pub(crate) fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

/// The open state directory: holds the lock for as long as it lives.
#[derive(Debug)]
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
        let mut lock = nofollow().read(true).open(&lock_path).map_err(io(&lock_path))?;
        if lock.try_lock_shared().is_err() {
            let mut pid = String::new();
            let _ = lock.read_to_string(&mut pid);
            return Err(StoreError::Locked {
                dir: dir.to_path_buf(),
                pid: pid.trim().to_string(),
            });
        }
        let origin_path = dir.join("ORIGIN");
        let text = String::from_utf8_lossy(&read(&origin_path)?).into_owned();
        Ok((dir.to_path_buf(), parse_origin(&origin_path, &text)?))
    }

    /// Creates (0700) or opens `dir`, checks that only this user can change it, takes
    /// its exclusive lock and reads or makes the origin id. Every file in it is opened
    /// without following links.
    pub fn open(dir: &Path) -> Result<StateDir, StoreError> {
        use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)
            .map_err(io(dir))?;
        check_ownership(dir)?;
        let lock_path = dir.join("LOCK");
        let mut lock = nofollow()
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
        let origin = match read(&origin_path) {
            Ok(text) => parse_origin(&origin_path, &String::from_utf8_lossy(&text))?,
            Err(StoreError::Io { error, .. }) if error.kind() == std::io::ErrorKind::NotFound => {
                let origin = Origin(rand::random::<u128>() | 1);
                write_durably(dir, "ORIGIN.tmp", &origin_path, format!("{origin}\n").as_bytes())?;
                origin
            }
            Err(e) => return Err(e),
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

/// Records damage would drop (beside the damaged one itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Lost {
    /// Whole records after the damage.
    pub records: u64,
    /// Their lowest and highest sequence numbers.
    pub range: Option<(u64, u64)>,
}

impl std::fmt::Display for Lost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.range {
            None => write!(f, "the damaged record and nothing after it"),
            Some((a, z)) => write!(
                f,
                "the damaged record and the {} after it (sequence numbers {a} to {z})",
                self.records
            ),
        }
    }
}
