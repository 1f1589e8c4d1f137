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

fn no_follow(options: &mut OpenOptions) -> &mut OpenOptions {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    options
}

/// Creates (or truncates) the file `path` for writing; refused if it is a link.
pub fn create(path: &Path) -> io::Result<File> {
    refuse_link(path)?;
    record(path)?;
    no_follow(OpenOptions::new().write(true).create(true).truncate(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))
}

/// Opens the existing file `path` to append to it; refused if it is a link.
pub fn append(path: &Path) -> io::Result<File> {
    refuse_link(path)?;
    no_follow(OpenOptions::new().append(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))
}

/// Opens the existing file `path` for writing (not truncated); refused if it is a link.
pub fn open_write(path: &Path) -> io::Result<File> {
    refuse_link(path)?;
    no_follow(OpenOptions::new().write(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))
}

/// Opens the file `path` for reading; refused if it is a link, or anything but a
/// regular file (opened without blocking, so a FIFO is refused at once).
pub fn open_read(path: &Path) -> io::Result<File> {
    refuse_link(path)?;
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = no_follow(&mut options)
        .open(path)
        .map_err(|e| nofollow_error(path, e))?;
    if !file.metadata()?.is_file() {
        return Err(io::Error::other(format!(
            "`{}` is not a regular file: springnet reads only the files it wrote here",
            path.display()
        )));
    }
    Ok(file)
}

/// A link that appeared between the check and the open (`ELOOP`) is named as such.
fn nofollow_error(path: &Path, error: io::Error) -> io::Error {
    #[cfg(unix)]
    if error.raw_os_error() == Some(libc::ELOOP) {
        return link_error(path);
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
    refuse_link(from)?;
    refuse_link(to)?;
    record(to)?;
    std::fs::rename(from, to)
}

/// Creates the folder `path` (and its parents) if needed; refused if it is a link.
pub fn create_dir(path: &Path) -> io::Result<()> {
    refuse_link(path)?;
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

/// The first symbolic link in `out_dir` where springnet would write: an entry of
/// `out_dir` named in `names`, or any entry of its subfolders named in `folders`.
pub fn find_link(out_dir: &Path, names: &[&str], folders: &[&str]) -> Option<PathBuf> {
    for name in names.iter().chain(folders) {
        let path = out_dir.join(name);
        if is_link(&path) {
            return Some(path);
        }
    }
    for folder in folders {
        let Ok(entries) = std::fs::read_dir(out_dir.join(folder)) else {
            continue;
        };
        for entry in entries.flatten() {
            if entry.file_type().is_ok_and(|t| t.is_symlink()) {
                return Some(entry.path());
            }
        }
    }
    None
}

/// The name of the record of what springnet wrote into a folder.
pub const MANIFEST_FILE: &str = ".springnet-manifest";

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

    /// Writes the record to `dir/.springnet-manifest`.
    pub fn write(&self, dir: &Path) -> io::Result<()> {
        let mut text = format!("{MANIFEST_HEADER}\n");
        for file in &self.files {
            text.push_str(file);
            text.push('\n');
        }
        write(&dir.join(MANIFEST_FILE), text)?;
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
    if name == MANIFEST_FILE || recording.recorded.contains(&name) {
        return Ok(());
    }
    let manifest = recording.dir.join(MANIFEST_FILE);
    refuse_link(&manifest)?;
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
        Some((recording, name)) => recording.recorded.contains(&name),
        None => true,
    }
}

/// Whether `dir` has a manifest.
pub fn has_manifest(dir: &Path) -> bool {
    std::fs::symlink_metadata(dir.join(MANIFEST_FILE)).is_ok()
}

/// Removes every file the manifest of `dir` names for which `remove` says so (through
/// no link: a recorded name whose folder is a link is refused), then each folder they
/// leave empty, and drops them from the manifest. Nothing else in `dir` is touched.
pub fn remove_recorded(dir: &Path, remove: impl Fn(&str) -> bool) -> io::Result<()> {
    refuse_link(&dir.join(MANIFEST_FILE))?;
    let manifest = Manifest::read(dir)?;
    let (gone, kept): (Vec<String>, Vec<String>) =
        manifest.files.into_iter().partition(|name| remove(name));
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
        remove_file(&dir.join(relative))?;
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
