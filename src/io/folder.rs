//! File operations inside an output folder that never follow a symbolic link.
//!
//! springnet writes, truncates and deletes only files it made, and never through a link
//! it finds in an output folder: every result file is opened without following a final
//! link (`O_NOFOLLOW` on Unix) after a [`refuse_link`] check, and every folder it
//! creates or empties is checked the same way, so a link named `plots`, `vtk` or
//! `velocity.csv` can never send a write or a deletion elsewhere.
//!
//! [`Manifest`] records the files springnet wrote into a folder (`.springnet-manifest`),
//! so that a later call overwrites or deletes those and no other. It is kept in one
//! place, here: while a process holds an output folder's lock ([`super::lock`]), every
//! file created in it through this module ([`create`], [`write()`], [`rename`], or
//! [`record`] for a file another library opens by name) is added to that folder's
//! manifest before it is created, so a writer added later is covered with no work of
//! its own, and a crash leaves no file unrecorded.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

/// The error for a link where springnet would write, read or delete.
pub fn link_error(path: &Path) -> io::Error {
    io::Error::other(format!(
        "`{}` is a symbolic link: springnet never writes, reads or deletes through a link in \
         an output folder; remove the link (or choose another --out)",
        path.display()
    ))
}

/// `Err` (naming `path`) when `path` is a symbolic link; `Ok` when it is anything else
/// or does not exist.
pub fn refuse_link(path: &Path) -> io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.file_type().is_symlink() => Err(link_error(path)),
        _ => Ok(()),
    }
}

/// Whether `path` is a symbolic link.
pub fn is_link(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
}

/// What an entry that springnet must not open as its own file is ("a FIFO (named
/// pipe)", "a socket", …), judged without following a link; `None` for a regular file,
/// a folder, or nothing at all.
pub fn special_kind(path: &Path) -> Option<&'static str> {
    let kind = std::fs::symlink_metadata(path).ok()?.file_type();
    if kind.is_symlink() {
        return Some("a symbolic link");
    }
    (!kind.is_file() && !kind.is_dir()).then(|| super::special_file_kind(&kind))
}

/// Why springnet does not open an entry of kind `what` ([`special_kind`]) as one of its
/// files, for a message.
pub fn why_not_opened(what: &str) -> &'static str {
    match what {
        "a FIFO (named pipe)" => {
            "opening a FIFO waits, possibly forever, for another process to open its other end"
        }
        "a socket" => "a socket cannot be opened, read or written as a file",
        "a character device" | "a block device" => {
            "writing to a device writes into the device itself, and reading one may never end"
        }
        "a FIFO (named pipe) or a socket" => {
            "it appeared after springnet looked, and cannot be opened as a file"
        }
        _ => "it cannot be opened as a file",
    }
}

/// The message for a FIFO, socket or device at `path` where springnet would write, read
/// or delete one of its files, with why ([`why_not_opened`]).
pub fn special_message(path: &Path, what: &str) -> String {
    format!(
        "`{}` is {what}, not a regular file: springnet writes, reads and removes only \
         regular files in its output folder ({}); remove it, or choose another --out",
        path.display(),
        why_not_opened(what)
    )
}

/// The error for a FIFO, socket or device where springnet would write, read or delete
/// one of its files ([`special_message`]).
pub fn special_error(path: &Path, what: &str) -> io::Error {
    io::Error::other(special_message(path, what))
}

/// The message for a folder at `path`, where springnet writes a file.
pub fn folder_message(path: &Path) -> String {
    format!(
        "`{}` is a folder, but springnet writes a file of that name there: move the folder \
         away (springnet never removes a folder with what it holds), or choose another --out",
        path.display()
    )
}

/// `Err` (naming `path`) when `path` is a folder: springnet is about to write a file there.
fn refuse_folder(path: &Path) -> io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.is_dir() => Err(io::Error::other(folder_message(path))),
        _ => Ok(()),
    }
}

/// `Err` (naming `path` and what it is) when `path` is a symbolic link, a FIFO, a
/// socket or a device; `Ok` when it is a regular file, a folder, or does not exist.
pub fn refuse_special(path: &Path) -> io::Result<()> {
    match special_kind(path) {
        Some("a symbolic link") => Err(link_error(path)),
        Some(what) => Err(special_error(path, what)),
        None => Ok(()),
    }
}

/// `extra` open flags plus `O_NOFOLLOW` and `O_NONBLOCK` (a FIFO put there after the
/// check fails at once instead of blocking; regular files ignore it). One call: the
/// flags of `custom_flags` replace each other.
fn no_follow(options: &mut OpenOptions) -> &mut OpenOptions {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    options
}

/// After the open: the file is a regular one (closes the race with a FIFO or a device
/// put at `path` between the check and the open).
fn regular(path: &Path, file: File) -> io::Result<File> {
    let kind = file.metadata()?.file_type();
    match kind.is_file() {
        true => Ok(file),
        false => Err(special_error(path, super::special_file_kind(&kind))),
    }
}

/// The error for a file at a name springnet writes that its record does not name.
pub fn foreign_error(path: &Path) -> io::Error {
    io::Error::other(format!(
        "`{}` was not written by springnet (the folder's {MANIFEST_FILE} does not name it), \
         and springnet overwrites only its own files: move it away, or choose another --out",
        path.display()
    ))
}

/// Records `path` as springnet's before it is written, unless a file is there already
/// that the record does not name: a user's, which is never written over.
pub fn record_own(path: &Path) -> io::Result<()> {
    if std::fs::symlink_metadata(path).is_ok() && !is_recorded(path) {
        return Err(foreign_error(path));
    }
    record(path)
}

/// Creates (or truncates) the file `path` for writing; refused if it is a link, a FIFO,
/// a socket or a device, or a file of the user's in a recorded output folder.
pub fn create(path: &Path) -> io::Result<File> {
    refuse_special(path)?;
    refuse_folder(path)?;
    refuse_linked_folder(path)?;
    record_own(path)?;
    let file = no_follow(OpenOptions::new().write(true).create(true).truncate(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))?;
    regular(path, file)
}

/// Opens the existing file `path` to append to it; refused if it is a link, a FIFO, a
/// socket or a device.
pub fn append(path: &Path) -> io::Result<File> {
    refuse_special(path)?;
    let file = no_follow(OpenOptions::new().append(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))?;
    regular(path, file)
}

/// Opens the existing file `path` for writing (not truncated); refused if it is a link,
/// a FIFO, a socket or a device.
pub fn open_write(path: &Path) -> io::Result<File> {
    refuse_special(path)?;
    let file = no_follow(OpenOptions::new().write(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))?;
    regular(path, file)
}

/// Opens the file `path` for reading; refused if it is a link, or anything but a
/// regular file (opened without blocking, so a FIFO is refused at once).
pub fn open_read(path: &Path) -> io::Result<File> {
    refuse_special(path)?;
    let file = no_follow(OpenOptions::new().read(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))?;
    if file.metadata()?.is_dir() {
        return Err(io::Error::other(format!(
            "`{}` is a folder, not a regular file: springnet reads only the files it wrote here",
            path.display()
        )));
    }
    regular(path, file)
}

/// A link that appeared between the check and the open (`ELOOP`) is named as such; so
/// is a FIFO with no reader that appeared meanwhile (`ENXIO`, opened without blocking).
fn nofollow_error(path: &Path, error: io::Error) -> io::Error {
    #[cfg(unix)]
    match error.raw_os_error() {
        Some(libc::ELOOP) => return link_error(path),
        Some(libc::ENXIO) => return special_error(path, "a FIFO (named pipe) or a socket"),
        _ => {}
    }
    let _ = path;
    error
}

/// Writes `bytes` to the file `path` (created or truncated); refused if it is a link.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    io::Write::write_all(&mut create(path)?, bytes.as_ref())
}

/// Renames the file `from` to `to` (replacing it), recording `to`; refused if either is
/// a link.
pub fn rename(from: &Path, to: &Path) -> io::Result<()> {
    refuse_special(from)?;
    refuse_special(to)?;
    refuse_folder(to)?;
    refuse_linked_folder(to)?;
    if std::fs::symlink_metadata(to).is_ok() && !is_recorded(to) {
        return Err(foreign_error(to));
    }
    record(to)?;
    std::fs::rename(from, to)
}

/// [`rename`] of a new file `from` over an earlier `to`, swapping the two names at once
/// and then removing the earlier file (left at `from`), where the system can: renaming
/// over an existing file makes ext4 (with its default `auto_da_alloc`) write the new
/// file's data out at once, 0.2 ms a picture here (the 40 × 40 sheet's six pictures:
/// 1.2 – 1.6 ms against 0.1 ms for the swap). `to` names the earlier file or the new
/// one at every moment, as with a rename; a crash between the two steps leaves the
/// earlier file at `from`, a staged name the next drawing removes.
pub fn replace(from: &Path, to: &Path) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    if std::fs::symlink_metadata(to).is_ok_and(|m| m.is_file()) {
        refuse_special(from)?;
        refuse_linked_folder(to)?;
        if !is_recorded(to) {
            return Err(foreign_error(to));
        }
        if exchange(from, to).is_ok() {
            return remove_file(from);
        }
    }
    rename(from, to)
}

/// Swaps the files at `a` and `b` in one step (Linux's `renameat2` with
/// `RENAME_EXCHANGE`; refused by file systems that cannot).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    /// `RENAME_EXCHANGE` of `<linux/fs.h>`.
    const RENAME_EXCHANGE: libc::c_uint = 2;
    let a = std::ffi::CString::new(a.as_os_str().as_bytes())?;
    let b = std::ffi::CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both paths are NUL-terminated strings that live across the call.
    let done = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            RENAME_EXCHANGE,
        )
    };
    match done {
        0 => Ok(()),
        _ => Err(io::Error::last_os_error()),
    }
}

/// Creates the folder `path` (and its parents) if needed; refused if it is a link.
pub fn create_dir(path: &Path) -> io::Result<()> {
    refuse_link(path)?;
    refuse_linked_way(path)?;
    std::fs::create_dir_all(path)?;
    refuse_link(path)
}

/// Removes the file `path` if it exists (a link is removed itself, never its target).
pub fn remove_file(path: &Path) -> io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// Removes the folder `path` if it exists and is empty; anything in it is kept.
pub fn remove_dir_if_empty(path: &Path) -> io::Result<()> {
    refuse_link(path)?;
    match std::fs::read_dir(path).map(|mut entries| entries.next().is_none()) {
        Ok(true) => std::fs::remove_dir(path),
        _ => Ok(()),
    }
}

/// The first entry of `out_dir` where springnet would write that is a symbolic link, a
/// FIFO, a socket or a device (with what it is): an entry of `out_dir` named in
/// `names`, or any entry of its subfolders named in `folders`. Found by `lstat` alone:
/// nothing is opened, so nothing can block.
pub fn find_special(
    out_dir: &Path,
    names: &[&str],
    folders: &[&str],
) -> Option<(PathBuf, &'static str)> {
    for name in names.iter().chain(folders) {
        let path = out_dir.join(name);
        if let Some(what) = special_kind(&path) {
            return Some((path, what));
        }
    }
    for folder in folders {
        let Ok(entries) = std::fs::read_dir(out_dir.join(folder)) else {
            continue;
        };
        for entry in entries.flatten() {
            if let Some(what) = special_kind(&entry.path()) {
                return Some((entry.path(), what));
            }
        }
    }
    None
}

/// The name of the record of what springnet wrote into a folder.
pub const MANIFEST_FILE: &str = ".springnet-manifest";

/// The record's temporary while it is rewritten ([`Manifest::write`]).
pub const MANIFEST_TEMPORARY: &str = ".springnet-manifest.tmp";

/// The record of the files (paths relative to the folder, `/`-separated) that
/// springnet wrote into a folder.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Manifest {
    /// The files, in the order they were first written.
    pub files: Vec<String>,
}

/// The largest manifest read: 10⁶ VTK frames take 29 MB.
const MANIFEST_MAX_BYTES: u64 = 256 << 20;

const MANIFEST_HEADER: &str =
    "# Files written here by springnet; it overwrites or removes only these.";

impl Manifest {
    /// Reads `dir/.springnet-manifest` (empty when there is none); a link is refused.
    pub fn read(dir: &Path) -> io::Result<Self> {
        let path = dir.join(MANIFEST_FILE);
        let file = match open_read(&path) {
            Ok(file) => file,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Self::default()),
            Err(e) => return Err(e),
        };
        let mut text = String::new();
        io::Read::read_to_string(&mut io::Read::take(file, MANIFEST_MAX_BYTES), &mut text)?;
        // Every record springnet writes begins with its header: a file without it is
        // not springnet's, and the names it lists are no warrant to remove anything.
        if !text.is_empty() && text.lines().next() != Some(MANIFEST_HEADER) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "`{}` does not begin with springnet's header line, so springnet did not \
                     write it, and it removes or overwrites only the files its own record \
                     names: remove that file if it is yours (springnet then treats every \
                     file there as the user's), or choose another --out",
                    path.display()
                ),
            ));
        }
        Ok(Self {
            files: text
                .lines()
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(str::to_owned)
                .collect(),
        })
    }

    /// Whether `name` is recorded.
    pub fn holds(&self, name: &str) -> bool {
        self.files.iter().any(|f| f == name)
    }

    /// Records `name` (once).
    pub fn add(&mut self, name: &str) {
        if !self.holds(name) {
            self.files.push(name.to_owned());
        }
    }

    /// Writes the record to `dir/.springnet-manifest`, atomically (a temporary renamed
    /// over it), so a process ended meanwhile leaves the old record or the new one.
    pub fn write(&self, dir: &Path) -> io::Result<()> {
        let mut text = format!("{MANIFEST_HEADER}\n");
        for file in &self.files {
            text.push_str(file);
            text.push('\n');
        }
        let (path, temporary) = (dir.join(MANIFEST_FILE), dir.join(MANIFEST_TEMPORARY));
        refuse_special(&path)?;
        refuse_special(&temporary)?;
        let mut file = no_follow(OpenOptions::new().write(true).create(true).truncate(true))
            .open(&temporary)
            .map_err(|e| nofollow_error(&temporary, e))?;
        io::Write::write_all(&mut file, text.as_bytes())?;
        drop(file);
        std::fs::rename(&temporary, &path)?;
        reload(dir)
    }
}

/// Prepares `dir` for a command that writes the files `names` (relative, `/`-separated)
/// into it: refuses a link at any of them, and, unless `force`, any of them that exists
/// but is not in the folder's manifest (a file springnet did not write). Returns the
/// manifest with `names` added, already written, so an interrupted call leaves a
/// record of what it may have written.
pub fn claim(dir: &Path, names: &[String], force: bool) -> Result<Manifest, String> {
    let show = |e: io::Error| e.to_string();
    refuse_link(&dir.join(MANIFEST_FILE)).map_err(show)?;
    let mut manifest = Manifest::read(dir).map_err(show)?;
    let mut foreign = Vec::new();
    for name in names {
        let path = dir.join(name);
        let mut parent = Path::new(name.as_str()).parent();
        while let Some(folder) = parent.filter(|p| !p.as_os_str().is_empty()) {
            refuse_link(&dir.join(folder)).map_err(show)?;
            parent = folder.parent();
        }
        refuse_link(&path).map_err(show)?;
        if path.exists() && !manifest.holds(name) {
            foreign.push(name.as_str());
        }
    }
    if !foreign.is_empty() && !force {
        return Err(format!(
            "`{}` holds {} that springnet did not write here ({}): pass --force to overwrite \
             them, or choose another --out",
            dir.display(),
            if foreign.len() == 1 {
                "a file"
            } else {
                "files"
            },
            foreign.join(", ")
        ));
    }
    create_dir(dir).map_err(show)?;
    for name in names {
        manifest.add(name);
    }
    manifest.write(dir).map_err(show)?;
    Ok(manifest)
}

/// An output folder whose files are being recorded.
struct Recording {
    /// The folder, canonical.
    dir: PathBuf,
    /// The folder as this process names it (made absolute, links not resolved).
    given: PathBuf,
    /// Its device and inode when recording began: the folder at `given` must stay it.
    id: Option<(u64, u64)>,
    /// What its manifest holds.
    recorded: HashSet<String>,
    /// Guards of this process on it ([`super::lock::OutputLock`]s).
    holders: usize,
}

/// The folders this process records into (one per held output lock).
static RECORDING: Mutex<Vec<Recording>> = Mutex::new(Vec::new());

fn recordings() -> std::sync::MutexGuard<'static, Vec<Recording>> {
    // Every change is one push, retain or insert: a poisoned list is still consistent.
    RECORDING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// From now on, files created in `dir` are recorded in its manifest (until as many
/// [`stop_recording`] as calls of this). The output lock calls it.
pub(crate) fn start_recording(dir: &Path) -> io::Result<()> {
    let canonical = dir.canonicalize()?;
    let mut all = recordings();
    if let Some(existing) = all.iter_mut().find(|r| r.dir == canonical) {
        existing.holders += 1;
        return Ok(());
    }
    let manifest = Manifest::read(&canonical)?;
    all.push(Recording {
        given: std::path::absolute(dir)?,
        id: folder_id(dir),
        dir: canonical,
        recorded: manifest.files.into_iter().collect(),
        holders: 1,
    });
    Ok(())
}

/// Ends one [`start_recording`] of `dir`.
pub(crate) fn stop_recording(dir: &Path) {
    let Ok(canonical) = dir.canonicalize() else {
        return;
    };
    let mut all = recordings();
    all.iter_mut()
        .filter(|r| r.dir == canonical)
        .for_each(|r| r.holders -= 1);
    all.retain(|r| r.holders > 0);
}

/// Re-reads the manifest of `dir` if it is being recorded (after it was rewritten).
fn reload(dir: &Path) -> io::Result<()> {
    let canonical = dir.canonicalize()?;
    let mut all = recordings();
    if let Some(recording) = all.iter_mut().find(|r| r.dir == canonical) {
        recording.recorded = Manifest::read(dir)?.files.into_iter().collect();
    }
    Ok(())
}

/// The recorded folder that holds `path` (the innermost), and `path`'s name in it.
fn recording_of<'a>(all: &'a mut [Recording], path: &Path) -> Option<(&'a mut Recording, String)> {
    let name = path.file_name()?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let parent = parent.canonicalize().ok()?;
    let recording = all
        .iter_mut()
        .filter(|r| parent.starts_with(&r.dir))
        .max_by_key(|r| r.dir.components().count())?;
    let inside = parent.strip_prefix(&recording.dir).ok()?.join(name);
    let parts: Vec<String> = inside
        .components()
        .map(|c| match c {
            Component::Normal(part) => Some(part.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect::<Option<_>>()?;
    Some((recording, parts.join("/")))
}

/// Adds `path` (a file about to be created) to the manifest of the recorded output
/// folder that holds it; nothing when none does. Call it before another library
/// creates a file by name (plotters); [`create`], [`write()`] and [`rename`] call it.
pub fn record(path: &Path) -> io::Result<()> {
    let mut all = recordings();
    let Some((recording, name)) = recording_of(&mut all, path) else {
        return Ok(());
    };
    if is_record(&name) || recording.recorded.contains(&name) {
        return Ok(());
    }
    let manifest = recording.dir.join(MANIFEST_FILE);
    refuse_special(&manifest)?;
    let fresh = !manifest.exists();
    let mut file = no_follow(OpenOptions::new().append(true).create(true))
        .open(&manifest)
        .map_err(|e| nofollow_error(&manifest, e))?;
    let line = match fresh {
        true => format!("{MANIFEST_HEADER}\n{name}\n"),
        false => format!("{name}\n"),
    };
    io::Write::write_all(&mut file, line.as_bytes())?;
    recording.recorded.insert(name);
    Ok(())
}

/// Whether springnet wrote `path`: it is in the manifest of its recorded output folder.
/// A path in no recorded folder counts as springnet's (the caller's own rules apply).
pub fn is_recorded(path: &Path) -> bool {
    let mut all = recordings();
    match recording_of(&mut all, path) {
        Some((recording, name)) => is_record(&name) || recording.recorded.contains(&name),
        None => true,
    }
}

/// The device and inode of the folder at `path` (links followed).
fn folder_id(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// The error for a recorded output folder that is no longer the folder at its path.
fn swapped_error(given: &Path) -> io::Error {
    io::Error::other(format!(
        "`{}` is no longer the output folder this command began writing into (it was moved, \
         or replaced by another folder or a link): springnet writes no file elsewhere; the \
         files written so far are in the folder that was moved",
        given.display()
    ))
}

/// Refuses `path` when a folder on its way inside a recorded output folder is a symbolic
/// link (`out/vtk`, or any folder deeper, swapped for a link while a run writes), or when
/// the output folder itself was moved or replaced (by a link, or another folder) since
/// recording began: the file would land elsewhere.
fn refuse_linked_folder(path: &Path) -> io::Result<()> {
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(folder) => refuse_linked_way(folder),
        None => Ok(()),
    }
}

/// [`refuse_linked_folder`] for the folder `folder` itself (about to be written into or
/// created).
fn refuse_linked_way(folder: &Path) -> io::Result<()> {
    let Ok(folder) = std::path::absolute(folder) else {
        return Ok(());
    };
    let watched: Vec<(PathBuf, Option<(u64, u64)>)> = recordings()
        .iter()
        .filter(|r| folder.starts_with(&r.given))
        .map(|r| (r.given.clone(), r.id))
        .collect();
    for (given, id) in &watched {
        // Every folder from the file's up to (not including) the output folder: none may
        // be a link. The output folder itself must still be the one recorded.
        for ancestor in folder.ancestors().take_while(|a| a != given) {
            if is_link(ancestor) {
                return Err(link_error(ancestor));
            }
        }
        if is_link(given) || folder_id(given) != *id {
            return Err(swapped_error(given));
        }
    }
    if !watched.is_empty() {
        return Ok(());
    }
    // The path names the folder otherwise (another spelling): each link on its way
    // whose own folder lies inside a recorded output folder is refused.
    for ancestor in folder.ancestors() {
        if !is_link(ancestor) {
            continue;
        }
        let Some(above) = ancestor.parent().and_then(|a| a.canonicalize().ok()) else {
            continue;
        };
        if recordings().iter().any(|r| above.starts_with(&r.dir)) {
            return Err(link_error(ancestor));
        }
    }
    Ok(())
}

/// Whether `name` (relative to a folder) is the record itself or its temporary.
fn is_record(name: &str) -> bool {
    name == MANIFEST_FILE || name == MANIFEST_TEMPORARY
}

/// Whether `dir` has a manifest.
pub fn has_manifest(dir: &Path) -> bool {
    std::fs::symlink_metadata(dir.join(MANIFEST_FILE)).is_ok()
}

/// The files the manifest of `dir` names for which `remove` says so, in the order
/// [`remove_recorded`] removes them: by `rank`, then as recorded.
pub fn recorded_to_remove(
    dir: &Path,
    remove: impl Fn(&str) -> bool,
    rank: impl Fn(&str) -> u8,
) -> io::Result<Vec<String>> {
    refuse_special(&dir.join(MANIFEST_FILE))?;
    let mut gone: Vec<String> = Manifest::read(dir)?
        .files
        .into_iter()
        .filter(|name| remove(name))
        .collect();
    gone.sort_by_key(|name| rank(name));
    Ok(gone)
}

/// Removes every file the manifest of `dir` names for which `remove` says so (through
/// no link: a recorded name whose folder is a link is refused), lowest `rank` first
/// (then in the order recorded), then each folder they leave empty, and drops them from
/// the manifest. Nothing else in `dir` is touched. `removed` counts the files gone so
/// far; each removal and its count are one [`crate::interrupt::critical`] section, so
/// the watchdog reads a true count.
///
/// A stop asked for meanwhile ([`crate::interrupt`]) ends it between two files with an
/// `Interrupted` error; the record still names every file not yet removed.
pub fn remove_recorded(
    dir: &Path,
    remove: impl Fn(&str) -> bool,
    rank: impl Fn(&str) -> u8,
    removed: &std::sync::atomic::AtomicUsize,
) -> io::Result<()> {
    let gone = recorded_to_remove(dir, &remove, rank)?;
    let kept: Vec<String> = Manifest::read(dir)?
        .files
        .into_iter()
        .filter(|name| !remove(name))
        .collect();
    let mut folders: Vec<PathBuf> = Vec::new();
    for name in &gone {
        let relative = Path::new(name.as_str());
        if relative
            .components()
            .any(|c| !matches!(c, Component::Normal(_)))
        {
            continue; // not a name springnet writes: never leave the folder
        }
        let mut parent = relative.parent();
        while let Some(folder) = parent.filter(|p| !p.as_os_str().is_empty()) {
            refuse_link(&dir.join(folder))?;
            if !folders.iter().any(|f| f == folder) {
                folders.push(folder.to_path_buf());
            }
            parent = folder.parent();
        }
        crate::interrupt::check()
            .map_err(|stop| io::Error::new(io::ErrorKind::Interrupted, stop))?;
        crate::interrupt::critical(|| {
            remove_file(&dir.join(relative))?;
            removed.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            io::Result::Ok(())
        })?;
    }
    // Deepest first, so a folder emptied by its subfolder's removal goes too.
    folders.sort_by_key(|f| std::cmp::Reverse(f.components().count()));
    for folder in folders {
        remove_dir_if_empty(&dir.join(folder))?;
    }
    match kept.is_empty() {
        // A folder springnet emptied holds nothing of its own, not even a record.
        true => remove_file(&dir.join(MANIFEST_FILE))?,
        false => return Manifest { files: kept }.write(dir),
    }
    reload(dir)
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn replace_puts_the_new_file_in_place_of_the_earlier_and_removes_it() {
        let base = std::env::temp_dir().join(format!("springnet-replace-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        let (new, old) = (base.join(".tmp-a.png"), base.join("a.png"));
        std::fs::write(&old, "earlier").unwrap();
        std::fs::write(&new, "new").unwrap();
        replace(&new, &old).unwrap();
        assert_eq!(std::fs::read_to_string(&old).unwrap(), "new");
        assert!(
            !new.exists(),
            "the earlier file is removed from the staged name"
        );
        // With nothing at the name, a plain rename.
        let (new, fresh) = (base.join(".tmp-b.png"), base.join("b.png"));
        std::fs::write(&new, "b").unwrap();
        replace(&new, &fresh).unwrap();
        assert_eq!(std::fs::read_to_string(&fresh).unwrap(), "b");
        assert!(!new.exists());
        // A folder at the name is refused, as by `rename`, and the new file stays.
        let (new, folder) = (base.join(".tmp-c.png"), base.join("c.png"));
        std::fs::write(&new, "c").unwrap();
        std::fs::create_dir(&folder).unwrap();
        assert!(replace(&new, &folder).is_err());
        assert!(new.exists() && folder.is_dir());
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_link_anywhere_between_the_output_folder_and_a_file_is_refused() {
        let base = std::env::temp_dir().join(format!("springnet-deep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let (out, elsewhere) = (base.join("out"), base.join("elsewhere"));
        std::fs::create_dir_all(out.join("a/b")).unwrap();
        std::fs::create_dir_all(elsewhere.join("b")).unwrap();
        start_recording(&out).unwrap();
        write(&out.join("a/b/first.txt"), "1").unwrap();
        // Two levels above the file: `out/a` becomes a link to a folder with a `b/`.
        std::fs::rename(out.join("a"), base.join("a-moved")).unwrap();
        std::os::unix::fs::symlink(&elsewhere, out.join("a")).unwrap();
        let refused = write(&out.join("a/b/second.txt"), "2").unwrap_err();
        assert!(
            refused.to_string().contains("is a symbolic link"),
            "{refused}"
        );
        assert!(refused
            .to_string()
            .contains(&format!("{}", out.join("a").display())));
        assert!(create_dir(&out.join("a/b/c")).is_err());
        assert_eq!(std::fs::read_dir(elsewhere.join("b")).unwrap().count(), 0);
        // The output folder itself replaced by another folder: refused too.
        std::fs::remove_file(out.join("a")).unwrap();
        std::fs::rename(&out, base.join("out-moved")).unwrap();
        std::fs::create_dir_all(out.join("a/b")).unwrap();
        let refused = write(&out.join("a/b/third.txt"), "3").unwrap_err();
        assert!(
            refused.to_string().contains("no longer the output folder"),
            "{refused}"
        );
        assert_eq!(std::fs::read_dir(out.join("a/b")).unwrap().count(), 0);
        stop_recording(&out);
        let _ = std::fs::remove_dir_all(&base);
    }
}
