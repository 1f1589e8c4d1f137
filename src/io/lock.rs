//! One run per output folder: an exclusive OS lock on the folder itself.
//!
//! [`OutputLock::acquire`] opens the output folder (creating it if need be) and takes an
//! exclusive, non-blocking `flock(2)` on it. The lock lives
//! as long as the returned guard and the operating system drops it when the process
//! ends, however it ends (`kill -9` included): there is no stale lock file to clean up,
//! and nothing is written into the folder. A second process asking for the same folder
//! gets [`LockError::Busy`] at once, with the holder's process id where the system tells
//! it (Linux: `/proc/locks`).
//!
//! Within one process the lock is shared: acquiring a folder this process already holds
//! returns another guard on the same lock (the CLI holds it across a run and its plots,
//! the runner holds it for library callers).
//!
//! While it is held, every file springnet creates in the folder is recorded in its
//! manifest ([`super::folder`]).
//!
//! On systems other than Unix the folder is not locked.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, Weak};
use thiserror::Error;

/// Why an output folder could not be locked.
#[derive(Debug, Error)]
pub enum LockError {
    /// Another process holds the lock.
    #[error("`{}`: {}", path.display(), self.reason())]
    Busy {
        /// The folder.
        path: PathBuf,
        /// The process holding the lock, where the system says.
        holder: Option<u32>,
    },
    /// The folder could not be created, opened or locked.
    #[error("`{}`: {}", path.display(), self.reason())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

impl LockError {
    /// The folder.
    pub fn path(&self) -> &Path {
        match self {
            Self::Busy { path, .. } | Self::Io { path, .. } => path,
        }
    }

    /// What is wrong, without the folder.
    pub fn reason(&self) -> String {
        match self {
            Self::Busy { holder, .. } => format!(
                "another springnet process{} is writing into this folder; wait for it to \
                 finish, or choose another output folder",
                match holder {
                    Some(pid) => format!(" (process id {pid})"),
                    None => String::new(),
                }
            ),
            Self::Io { source, .. } => format!("cannot lock this output folder: {source}"),
        }
    }
}

impl From<LockError> for crate::runner::RunnerError {
    fn from(error: LockError) -> Self {
        Self::OutputFolder(crate::io::run_dir::RunDirError::Refused {
            path: error.path().to_path_buf(),
            message: error.reason(),
        })
    }
}

/// The exclusive lock on an output folder, held until this guard (and every other guard
/// of this process on the same folder) is dropped.
#[derive(Debug, Clone)]
#[must_use = "the folder is unlocked when the guard is dropped"]
pub struct OutputLock {
    _held: Arc<Held>,
}

/// One locked folder.
#[derive(Debug)]
struct Held {
    /// The folder's device and inode.
    id: (u64, u64),
    /// The open folder that carries the lock (unlocked when closed).
    _file: Option<std::fs::File>,
    /// The folder, if this process created it (then removed again if still empty).
    created: Option<PathBuf>,
    /// The folder: what is created in it is recorded in its manifest while it is held.
    dir: PathBuf,
}

impl Drop for Held {
    fn drop(&mut self) {
        super::folder::stop_recording(&self.dir);
        if let Some(path) = &self.created {
            // Only an empty folder goes: a run that stopped before writing anything.
            let _ = std::fs::remove_dir(path);
        }
    }
}

/// The folders this process holds.
static HELD: Mutex<Vec<Weak<Held>>> = Mutex::new(Vec::new());

impl OutputLock {
    /// Creates `dir` if it does not exist and locks it for this process, or says which
    /// process holds it. Never blocks.
    pub fn acquire(dir: &Path) -> Result<Self, LockError> {
        let io = |source| LockError::Io {
            path: dir.to_path_buf(),
            source,
        };
        let created = match std::fs::metadata(dir) {
            Ok(_) => None,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(dir).map_err(io)?;
                Some(dir.to_path_buf())
            }
            Err(e) => return Err(io(e)),
        };
        let metadata = std::fs::metadata(dir).map_err(io)?;
        if !metadata.is_dir() {
            return Err(io(std::io::Error::other(
                "it is a file, not a folder: give an output folder (the `--out` of a run)",
            )));
        }
        let id = folder_id(&metadata);
        // Poisoning cannot leave the list inconsistent: every change is one push/retain.
        let mut held = HELD.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        held.retain(|weak| weak.strong_count() > 0);
        if let Some(existing) = held
            .iter()
            .filter_map(Weak::upgrade)
            .find(|existing| existing.id == id)
        {
            return Ok(Self { _held: existing });
        }
        let file = lock_folder(dir)?;
        super::folder::start_recording(dir).map_err(io)?;
        let guard = Arc::new(Held {
            id,
            _file: file,
            created,
            dir: dir.to_path_buf(),
        });
        held.push(Arc::downgrade(&guard));
        Ok(Self { _held: guard })
    }
}

#[cfg(unix)]
fn folder_id(metadata: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (metadata.dev(), metadata.ino())
}

#[cfg(not(unix))]
fn folder_id(_: &std::fs::Metadata) -> (u64, u64) {
    (0, 0)
}

#[cfg(unix)]
fn lock_folder(dir: &Path) -> Result<Option<std::fs::File>, LockError> {
    use std::os::unix::io::AsRawFd;
    let io = |source| LockError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(dir).map_err(io)?;
    // `flock` rather than `File::try_lock` (Rust 1.89), to keep the crate's MSRV; the
    // same system call.
    // SAFETY: `file` is an open descriptor for the whole call.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
        return Ok(Some(file));
    }
    let error = std::io::Error::last_os_error();
    if error.kind() == std::io::ErrorKind::WouldBlock {
        let metadata = file.metadata().map_err(io)?;
        return Err(LockError::Busy {
            path: dir.to_path_buf(),
            holder: holder(&metadata),
        });
    }
    Err(io(error))
}

#[cfg(not(unix))]
fn lock_folder(_: &Path) -> Result<Option<std::fs::File>, LockError> {
    Ok(None)
}

/// The process holding the `flock` on the file of `metadata`, from `/proc/locks`.
#[cfg(unix)]
fn holder(metadata: &std::fs::Metadata) -> Option<u32> {
    use std::os::unix::fs::MetadataExt;
    let locks = std::fs::read_to_string("/proc/locks").ok()?;
    let dev = metadata.dev();
    // Linux prints the device as `major:minor` in hex (glibc's encoding of `st_dev`).
    let major = ((dev >> 32) & 0xffff_f000) | ((dev >> 8) & 0x0fff);
    let minor = ((dev >> 12) & 0xffff_ff00) | (dev & 0xff);
    let wanted = format!("{major:02x}:{minor:02x}:{}", metadata.ino());
    holder_in(&locks, &wanted)
}

/// The pid of the granted `FLOCK` on `device` (`major:minor:inode`) in `/proc/locks` text.
#[cfg(unix)]
fn holder_in(locks: &str, device: &str) -> Option<u32> {
    locks.lines().find_map(|line| {
        // `1: FLOCK  ADVISORY  WRITE 1234 fd:01:5678 0 EOF`; waiters read `1: -> FLOCK …`.
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            [_, "FLOCK", _, _, pid, id, ..] if *id == device => pid.parse().ok(),
            _ => None,
        }
    })
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn proc_locks_lines_give_the_holder_and_skip_waiters() {
        let text = "1: POSIX  ADVISORY  WRITE 99 fd:01:42 0 EOF\n\
                    2: FLOCK  ADVISORY  WRITE 1234 fd:01:42 0 EOF\n\
                    2: -> FLOCK  ADVISORY  WRITE 77 fd:01:42 0 EOF\n";
        assert_eq!(holder_in(text, "fd:01:42"), Some(1234));
        assert_eq!(holder_in(text, "fd:01:43"), None);
    }

    #[test]
    fn a_folder_is_shared_within_the_process_and_freed_with_its_last_guard() {
        let dir = std::env::temp_dir().join(format!("springnet-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = OutputLock::acquire(&dir).unwrap();
        let again = OutputLock::acquire(&dir).unwrap();
        // Another open file description is refused, as another process would be.
        assert!(matches!(lock_folder(&dir), Err(LockError::Busy { .. })));
        drop(first);
        assert!(lock_folder(&dir).is_err(), "still held by the second guard");
        drop(again);
        // The folder was created by the lock and left empty: it is gone again.
        assert!(!dir.exists());
    }
}
