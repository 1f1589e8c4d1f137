//! File operations inside an output folder that never follow a symbolic link.
//!
//! springnet writes, truncates and deletes only files it made, and never through a link
//! it finds in an output folder: every result file is opened without following a final
//! link (`O_NOFOLLOW` on Unix) after a [`refuse_link`] check, and every folder it
//! creates or empties is checked the same way, so a link named `plots`, `vtk` or
//! `velocity.csv` can never send a write or a deletion elsewhere.
//!
//! [`Manifest`] records the files `generate` and `compare` wrote into a folder
//! (`.springnet-manifest`), so a later call overwrites those and refuses any other.

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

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

/// Opens the file `path` for reading; refused if it is a link.
pub fn open_read(path: &Path) -> io::Result<File> {
    refuse_link(path)?;
    no_follow(OpenOptions::new().read(true))
        .open(path)
        .map_err(|e| nofollow_error(path, e))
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
        io::Read::read_to_string(&mut io::Read::take(file, 1 << 20), &mut text)?;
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
        write(&dir.join(MANIFEST_FILE), text)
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
