//! Writing result files without losing data: a command's outputs never replace one of its
//! inputs or one another (compared by file identity, so a symlink or a hard link to an input
//! counts as the input), and every result is written to a temporary file in the target's
//! directory and renamed over the target only when complete, so an interrupted or failed
//! write leaves the previous file as it was.

#![forbid(unsafe_code)]

use std::ffi::OsString;
use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file a command reads or writes, with what it is for messages (`"--reference"`, `"the
/// figure"`, ...).
#[derive(Debug, Clone, Copy)]
pub struct Role<'a> {
    pub what: &'a str,
    pub path: &'a Path,
}

impl<'a> Role<'a> {
    pub fn new(what: &'a str, path: &'a Path) -> Role<'a> {
        Role { what, path }
    }
}

/// The identity of the file `path` names, or of the file it would name once created: the
/// device and inode of an existing file (so that symlinks and hard links to it are the same
/// file), else the canonical parent directory and the file name.
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    #[cfg(unix)]
    Existing {
        device: u64,
        inode: u64,
    },
    New {
        directory: PathBuf,
        name: OsString,
    },
    /// The parent directory does not exist yet either: compared by the path as written,
    /// made absolute and without `.` components.
    Unresolved(PathBuf),
}

fn identity(path: &Path) -> Identity {
    if let Some(existing) = existing_identity(path) {
        return existing;
    }
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    if let (Some(parent), Some(name)) = (absolute.parent(), absolute.file_name())
        && let Ok(directory) = fs::canonicalize(parent)
    {
        return Identity::New {
            directory,
            name: name.to_os_string(),
        };
    }
    Identity::Unresolved(absolute.components().collect())
}

/// An existing file's device and inode.
#[cfg(unix)]
fn existing_identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    let metadata = fs::metadata(path).ok()?;
    Some(Identity::Existing {
        device: metadata.dev(),
        inode: metadata.ino(),
    })
}

/// Without inodes (Windows: this library is compiled into the FMU binary for Windows too): an
/// existing file's canonical directory and name, which see through symlinks, not hard links.
#[cfg(not(unix))]
fn existing_identity(path: &Path) -> Option<Identity> {
    let canonical = fs::canonicalize(path).ok()?;
    Some(Identity::New {
        directory: canonical.parent()?.to_path_buf(),
        name: canonical.file_name()?.to_os_string(),
    })
}

/// Whether `a` and `b` name the same file (existing or to be created).
pub fn same_file(a: &Path, b: &Path) -> bool {
    identity(a) == identity(b)
}

/// Refuses a command whose outputs include one of its inputs, or the same file twice.
/// The message names both roles and the paths as given.
pub fn check_outputs(inputs: &[Role<'_>], outputs: &[Role<'_>]) -> Result<(), String> {
    for (k, output) in outputs.iter().enumerate() {
        for input in inputs {
            if same_file(output.path, input.path) {
                return Err(format!(
                    "{} {} is the same file as {} {}: refusing to overwrite an input",
                    output.what,
                    output.path.display(),
                    input.what,
                    input.path.display()
                ));
            }
        }
        for other in &outputs[..k] {
            if same_file(output.path, other.path) {
                return Err(format!(
                    "{} {} is the same file as {} {}: one output would overwrite the other",
                    output.what,
                    output.path.display(),
                    other.what,
                    other.path.display()
                ));
            }
        }
    }
    Ok(())
}

/// The temporary name beside `path` that [`write_atomically`] writes first.
fn temporary_beside(path: &Path) -> PathBuf {
    let mut name = OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".{}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Writes `path` through `write`, into a temporary file in the same directory that is
/// renamed over `path` only after `write` succeeded and the data were flushed. On any error
/// the temporary file is removed and `path` is left as it was.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<fs::File>) -> io::Result<()>,
) -> io::Result<()> {
    write_via_temporary(path, |temporary| {
        let mut out = BufWriter::new(fs::File::create(temporary)?);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()
    })
}

/// Like [`write_atomically`] for a writer that insists on opening the file itself (a
/// plotting backend): `write` gets the temporary path to create.
pub fn write_via_temporary<E: From<io::Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let temporary = temporary_beside(path);
    let result = write(&temporary).and_then(|()| fs::rename(&temporary, path).map_err(E::from));
    if result.is_err() {
        let _ = fs::remove_file(&temporary);
    }
    result
}

/// Writes `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> io::Result<()> {
    write_atomically(path, |out| out.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fsmc-files-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn same_file_sees_through_links_and_spellings() {
        let dir = scratch("identity");
        let input = dir.join("reference.csv");
        fs::write(&input, "x").unwrap();
        let symlink = dir.join("link.csv");
        std::os::unix::fs::symlink(&input, &symlink).unwrap();
        let hardlink = dir.join("hard.csv");
        fs::hard_link(&input, &hardlink).unwrap();
        assert!(same_file(&input, &symlink));
        assert!(same_file(&input, &hardlink));
        fs::create_dir(dir.join("sub")).unwrap();
        assert!(same_file(&input, &dir.join("./sub/../reference.csv")));
        assert!(!same_file(&input, &dir.join("other.csv")));
        // Files that do not exist yet: the same name in the same directory.
        assert!(same_file(
            &dir.join("new.csv"),
            &dir.join(".").join("new.csv")
        ));
        assert!(!same_file(&dir.join("new.csv"), &dir.join("new.svg")));
        assert!(same_file(
            Path::new("no/such/dir/a.csv"),
            Path::new("no/such/dir/./a.csv")
        ));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn check_outputs_names_both_roles() {
        let dir = scratch("check");
        let input = dir.join("design.toml");
        fs::write(&input, "x").unwrap();
        let err = check_outputs(
            &[Role::new("--design", &input)],
            &[Role::new("--output", &input)],
        )
        .unwrap_err();
        assert!(
            err.contains("--output") && err.contains("--design") && err.contains("input"),
            "{err}"
        );
        let csv = dir.join("r.svg");
        let err = check_outputs(
            &[],
            &[Role::new("--out", &csv), Role::new("the figure", &csv)],
        )
        .unwrap_err();
        assert!(err.contains("the figure") && err.contains("--out"), "{err}");
        check_outputs(
            &[Role::new("--design", &input)],
            &[Role::new("--output", &dir.join("a.fmu"))],
        )
        .unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file() {
        let dir = scratch("atomic");
        let path = dir.join("out.csv");
        fs::write(&path, "old").unwrap();
        let err = write_atomically(&path, |out| {
            out.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk full");
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        write_text(&path, "new").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        // No temporary file stays behind either way.
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, [OsString::from("out.csv")]);
        fs::remove_dir_all(&dir).unwrap();
    }
}
