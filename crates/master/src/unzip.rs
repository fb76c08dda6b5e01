//! A private temporary directory and a zip extraction that refuses every entry that could
//! write outside it, or write more than the limits allow.
//!
//! Extraction directories are named `fsmc-fmu-<pid>-<process start>-...` and registered while
//! they live: a signal handler can remove them all ([`remove_live_directories`]), and a
//! directory left by a process that is gone (killed with SIGKILL, or an FMU that called
//! `exit()` or crashed) is recognised by its name and removed at the next start
//! ([`remove_stale_directories`]).

use std::fs;
use std::io::{self, Read};
#[cfg(unix)]
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

use super::MasterError;

/// The name prefix of the directories FMUs are extracted into.
pub(crate) const EXTRACTION_PREFIX: &str = "fsmc-fmu-";

/// How much an FMU may unpack to. Checked against the sizes the archive declares before
/// anything is written, and against the bytes actually decompressed while writing (an entry
/// that holds more than it declares is refused at its declared size).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExtractionLimits {
    /// All entries together, bytes.
    pub total_bytes: u64,
    /// One entry, bytes.
    pub entry_bytes: u64,
    /// The number of entries.
    pub entries: usize,
}

impl Default for ExtractionLimits {
    /// 1 GiB in all, 512 MiB per entry, 100 000 entries: far above real FMUs (binaries for a
    /// few platforms and their resources), far below what fills a temporary directory.
    fn default() -> Self {
        ExtractionLimits {
            total_bytes: 1 << 30,
            entry_bytes: 512 << 20,
            entries: 100_000,
        }
    }
}

/// Bytes in MiB, for messages.
fn mib(bytes: u64) -> String {
    format!("{:.1} MiB", bytes as f64 / f64::from(1u32 << 20))
}

/// The directories of this process that are alive now (a signal handler removes them).
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes every temporary directory of this process that is still alive, e.g. from a
/// signal handler just before the process exits (their libraries may still be loaded: on
/// Linux the mapped files stay valid after removal).
pub fn remove_live_directories() {
    for path in live().drain(..) {
        let _ = fs::remove_dir_all(path);
    }
}

/// The start time of process `pid` in clock ticks since boot (`/proc/<pid>/stat`, field 22),
/// which with the pid identifies a process even after its pid is reused.
fn process_start(pid: u32) -> Option<u64> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may contain spaces.
    let after_name = &stat[stat.rfind(')')? + 1..];
    after_name.split_whitespace().nth(19)?.parse().ok()
}

/// This process's `<pid>-<start time>`, the part of a directory name that says who owns it.
fn owner_tag() -> String {
    let pid = std::process::id();
    format!("{pid}-{}", process_start(pid).unwrap_or(0))
}

/// Removes the directories `<prefix><pid>-<start>-...` in `base` whose process is gone: no
/// process has that pid, or the one that has it started at another time. Only directories of
/// this user are touched, and nothing at all without `/proc` (where liveness is unknown).
/// Returns the directories removed.
pub(crate) fn remove_stale_directories(base: &Path, prefix: &str) -> Vec<PathBuf> {
    let Ok(me) = fs::metadata("/proc/self") else {
        return Vec::new();
    };
    let Ok(entries) = fs::read_dir(base) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        let mut fields = rest.split('-');
        let (Some(Ok(pid)), Some(Ok(start))) = (
            fields.next().map(str::parse::<u32>),
            fields.next().map(str::parse::<u64>),
        ) else {
            continue;
        };
        let path = entry.path();
        // symlink_metadata: a link of this name is not followed, and not ours.
        let ours = fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir() && same_owner(&m, &me));
        if ours && process_start(pid) != Some(start) && fs::remove_dir_all(&path).is_ok() {
            removed.push(path);
        }
    }
    removed
}

/// Whether `m` belongs to the user that owns `me`. Only Unix has owners here; elsewhere there is
/// no `/proc` either, so [`remove_stale_directories`] returns before asking (the module is
/// compiled into the FMU binary for Windows and macOS too).
#[cfg(unix)]
fn same_owner(m: &fs::Metadata, me: &fs::Metadata) -> bool {
    m.uid() == me.uid()
}

#[cfg(not(unix))]
fn same_owner(_: &fs::Metadata, _: &fs::Metadata) -> bool {
    false
}

/// A directory created fresh (mode 0700) under the system temp dir, removed with its content on
/// drop (and by [`remove_live_directories`]).
#[derive(Debug)]
pub(crate) struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// `<temp>/<prefix><pid>-<process start>-<unique>`.
    pub(crate) fn new(prefix: &str) -> io::Result<TempDir> {
        let base = std::env::temp_dir();
        let owner = owner_tag();
        // A stack address adds entropy between threads of one process; `create_dir` fails on an
        // existing name, so a collision only costs another attempt.
        let marker = 0u8;
        let address = &marker as *const u8 as usize;
        for attempt in 0u32..1000 {
            let nanos = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0);
            let name = format!("{prefix}{owner}-{nanos:x}-{address:x}-{attempt}");
            let path = base.join(name);
            #[cfg_attr(not(unix), allow(unused_mut))]
            let mut builder = fs::DirBuilder::new();
            // Private to this user where the OS has modes (the FMU binary, which contains
            // this module, is built for Windows too).
            #[cfg(unix)]
            builder.mode(0o700);
            match builder.create(&path) {
                Ok(()) => {
                    // Absolute and free of symlinks, for the resource URI.
                    return match fs::canonicalize(&path) {
                        Ok(path) => {
                            live().push(path.clone());
                            Ok(TempDir { path })
                        }
                        Err(e) => {
                            let _ = fs::remove_dir(&path);
                            Err(e)
                        }
                    };
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
        Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            "could not find a free temporary directory name",
        ))
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        live().retain(|p| p != &self.path);
        let _ = fs::remove_dir_all(&self.path);
    }
}

/// Why an entry name is refused, before the zip crate's own check.
fn suspicious_name(name: &str) -> Option<&'static str> {
    let bytes = name.as_bytes();
    if name.contains('\0') {
        Some("the name contains a NUL byte")
    } else if name.contains('\\') {
        Some("the name contains a backslash")
    } else if name.starts_with('/') {
        Some("the name is an absolute path")
    } else if bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' {
        Some("the name starts with a drive letter")
    } else {
        None
    }
}

/// Extracts every entry of the zip archive `fmu` into the existing, empty directory `target`.
///
/// Refused (the whole extraction fails, naming the FMU and the entry): names that are absolute,
/// start with a drive letter, contain a backslash or NUL, or climb out of `target` (the zip
/// crate's `enclosed_name()` returns `None`); symbolic links; duplicate entries; more entries
/// or more content than `limits` allow, by the sizes the archive declares (checked for all
/// entries before anything is written) or by the bytes an entry really holds (writing stops
/// one byte past its declared size).
pub(crate) fn extract(
    fmu: &Path,
    target: &Path,
    limits: &ExtractionLimits,
) -> Result<(), MasterError> {
    let file = fs::File::open(fmu).map_err(|error| MasterError::Io {
        path: fmu.to_path_buf(),
        action: "opening the FMU".into(),
        error,
    })?;
    let mut archive =
        zip::ZipArchive::new(io::BufReader::new(file)).map_err(|e| MasterError::Zip {
            fmu: fmu.to_path_buf(),
            message: e.to_string(),
        })?;
    if archive.len() > limits.entries {
        return Err(MasterError::Zip {
            fmu: fmu.to_path_buf(),
            message: format!(
                "{} entries, more than the {} an FMU may have",
                archive.len(),
                limits.entries
            ),
        });
    }
    // The declared sizes first: a zip bomb is refused before a byte of it is written.
    let mut declared = Vec::with_capacity(archive.len());
    let mut declared_total = 0u64;
    for index in 0..archive.len() {
        let entry = archive.by_index_raw(index).map_err(|e| MasterError::Zip {
            fmu: fmu.to_path_buf(),
            message: format!("entry #{index}: {e}"),
        })?;
        let refuse = |reason: String| MasterError::UnsafeEntry {
            fmu: fmu.to_path_buf(),
            entry: String::from_utf8_lossy(entry.name_raw()).into_owned(),
            reason,
        };
        if entry.size() > limits.entry_bytes {
            return Err(refuse(format!(
                "it unpacks to {} ({} bytes), more than the {} one entry may take",
                mib(entry.size()),
                entry.size(),
                mib(limits.entry_bytes)
            )));
        }
        declared_total = declared_total.saturating_add(entry.size());
        if declared_total > limits.total_bytes {
            return Err(refuse(format!(
                "with it the FMU unpacks to more than the {} it may take in all",
                mib(limits.total_bytes)
            )));
        }
        declared.push(entry.size());
    }
    for (index, &size) in declared.iter().enumerate() {
        let mut entry = archive.by_index(index).map_err(|e| MasterError::Zip {
            fmu: fmu.to_path_buf(),
            message: format!("entry #{index}: {e}"),
        })?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let refuse = |reason: &str| MasterError::UnsafeEntry {
            fmu: fmu.to_path_buf(),
            entry: name.clone(),
            reason: reason.to_string(),
        };
        if let Some(reason) = suspicious_name(&name) {
            return Err(refuse(reason));
        }
        let Some(relative) = entry.enclosed_name() else {
            return Err(refuse("the path escapes the extraction directory"));
        };
        if entry.is_symlink() {
            return Err(refuse("symbolic links are not allowed in an FMU"));
        }
        let destination = target.join(&relative);
        let io_error = |action: &str, error: io::Error| MasterError::Io {
            path: destination.clone(),
            action: format!("{action} (extracting {name:?} from {})", fmu.display()),
            error,
        };
        if entry.is_dir() {
            fs::create_dir_all(&destination).map_err(|e| io_error("creating the directory", e))?;
            continue;
        }
        if relative.as_os_str().is_empty() {
            return Err(refuse("the entry has an empty file name"));
        }
        if let Some(parent) = destination.parent() {
            fs::create_dir_all(parent).map_err(|e| io_error("creating the directory", e))?;
        }
        // `create_new` never follows or overwrites anything already there, so a duplicate
        // entry is an error.
        let mut out = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&destination)
            .map_err(|e| {
                if e.kind() == io::ErrorKind::AlreadyExists {
                    refuse("a file of this name was already extracted (duplicate entry)")
                } else {
                    io_error("creating the file", e)
                }
            })?;
        let written = io::copy(&mut (&mut entry).take(size + 1), &mut out)
            .map_err(|e| io_error("writing the file", e))?;
        if written > size {
            return Err(refuse(&format!(
                "it holds more than the {size} bytes its header declares"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use zip::write::SimpleFileOptions;

    /// Writes a zip with the given (name, content) file entries into `dir`.
    fn make_zip(dir: &Path, entries: &[(&str, &[u8])]) -> PathBuf {
        let path = dir.join("test.fmu");
        let file = fs::File::create(&path).unwrap();
        let mut writer = zip::ZipWriter::new(file);
        for (name, content) in entries {
            writer
                .start_file(*name, SimpleFileOptions::default())
                .unwrap();
            writer.write_all(content).unwrap();
        }
        writer.finish().unwrap();
        path
    }

    fn refused(entries: &[(&str, &[u8])]) -> (String, String) {
        let dir = TempDir::new("fsmc-unzip-test-").unwrap();
        let fmu = make_zip(dir.path(), entries);
        let target = dir.path().join("out");
        fs::create_dir(&target).unwrap();
        match extract(&fmu, &target, &ExtractionLimits::default()) {
            Err(MasterError::UnsafeEntry {
                fmu: named,
                entry,
                reason,
            }) => {
                assert_eq!(named, fmu);
                let text = MasterError::UnsafeEntry {
                    fmu: named,
                    entry: entry.clone(),
                    reason: reason.clone(),
                }
                .to_string();
                assert!(
                    text.contains("test.fmu") && text.contains(&format!("{entry:?}")),
                    "{text}"
                );
                (entry, reason)
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn temp_dir_is_fresh_and_removed() {
        let a = TempDir::new("fsmc-unzip-test-").unwrap();
        let b = TempDir::new("fsmc-unzip-test-").unwrap();
        assert_ne!(a.path(), b.path());
        assert!(a.path().is_absolute() && a.path().is_dir());
        fs::write(a.path().join("f"), b"x").unwrap();
        let path = a.path().to_path_buf();
        drop(a);
        assert!(!path.exists());
    }

    #[test]
    fn extracts_a_benign_archive() {
        let dir = TempDir::new("fsmc-unzip-test-").unwrap();
        let fmu = make_zip(
            dir.path(),
            &[
                ("modelDescription.xml", b"<x/>"),
                ("binaries/linux64/m.so", b"ELF"),
                ("resources/a/../b.txt", b"b"),
                ("./c.txt", b"c"),
            ],
        );
        let target = dir.path().join("out");
        fs::create_dir(&target).unwrap();
        extract(&fmu, &target, &ExtractionLimits::default()).unwrap();
        assert_eq!(
            fs::read(target.join("modelDescription.xml")).unwrap(),
            b"<x/>"
        );
        assert_eq!(
            fs::read(target.join("binaries/linux64/m.so")).unwrap(),
            b"ELF"
        );
        assert_eq!(fs::read(target.join("resources/b.txt")).unwrap(), b"b");
        assert_eq!(fs::read(target.join("c.txt")).unwrap(), b"c");
    }

    #[test]
    fn refuses_escaping_paths() {
        for name in [
            "../x",
            "a/../../x",
            "/etc/x",
            "C:/x",
            "C:\\x",
            "..\\x",
            "a\\..\\..\\x",
            "\\\\server\\share\\x",
        ] {
            let (entry, reason) = refused(&[("ok.txt", b"ok"), (name, b"evil")]);
            assert_eq!(entry, name, "{reason}");
        }
    }

    #[test]
    fn refuses_symlinks() {
        let dir = TempDir::new("fsmc-unzip-test-").unwrap();
        let path = dir.path().join("test.fmu");
        let mut writer = zip::ZipWriter::new(fs::File::create(&path).unwrap());
        writer
            .add_symlink(
                "resources/link",
                "/etc/passwd",
                SimpleFileOptions::default(),
            )
            .unwrap();
        writer.finish().unwrap();
        let target = dir.path().join("out");
        fs::create_dir(&target).unwrap();
        let err = extract(&path, &target, &ExtractionLimits::default()).unwrap_err();
        assert!(
            matches!(&err, MasterError::UnsafeEntry { entry, reason, .. }
                if entry == "resources/link" && reason.contains("symbolic link")),
            "{err}"
        );
    }

    /// The bytes of all files under `dir`.
    fn bytes_under(dir: &Path) -> u64 {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                if e.file_type().unwrap().is_dir() {
                    bytes_under(&e.path())
                } else {
                    e.metadata().unwrap().len()
                }
            })
            .sum()
    }

    /// A zip of `entries` entries of `size` zero bytes each, deflated (1000:1).
    fn zeros_zip(dir: &Path, entries: usize, size: usize) -> PathBuf {
        let path = dir.join("bomb.fmu");
        let mut writer = zip::ZipWriter::new(fs::File::create(&path).unwrap());
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(size as u64 >= u32::MAX as u64);
        let zeros = vec![0u8; 1 << 20];
        for k in 0..entries {
            writer
                .start_file(format!("resources/zeros{k}"), options)
                .unwrap();
            for _ in 0..size / zeros.len() {
                writer.write_all(&zeros).unwrap();
            }
        }
        writer.finish().unwrap();
        path
    }

    #[test]
    fn zip_bombs_are_refused_before_anything_is_written() {
        let dir = TempDir::new("fsmc-unzip-test-").unwrap();
        let limits = ExtractionLimits {
            total_bytes: 48 << 20,
            entry_bytes: 32 << 20,
            entries: 10,
        };
        // One entry of 64 MiB (a 64 KiB archive): over the per-entry limit.
        let bomb = zeros_zip(dir.path(), 1, 64 << 20);
        assert!(fs::metadata(&bomb).unwrap().len() < 1 << 20);
        let target = dir.path().join("out");
        fs::create_dir(&target).unwrap();
        let err = extract(&bomb, &target, &limits).unwrap_err().to_string();
        assert!(
            err.contains("resources/zeros0")
                && err.contains("64.0 MiB")
                && err.contains("32.0 MiB one entry may take"),
            "{err}"
        );
        assert_eq!(bytes_under(&target), 0, "nothing was written");
        // Three entries of 24 MiB: each is allowed, together they are over the total.
        let bomb = zeros_zip(dir.path(), 3, 24 << 20);
        let err = extract(&bomb, &target, &limits).unwrap_err().to_string();
        assert!(
            err.contains("resources/zeros2") && err.contains("48.0 MiB it may take in all"),
            "{err}"
        );
        assert_eq!(bytes_under(&target), 0, "nothing was written");
        // Too many entries.
        let many = zeros_zip(dir.path(), 11, 0);
        let err = extract(&many, &target, &limits).unwrap_err().to_string();
        assert!(err.contains("11 entries, more than the 10"), "{err}");
        // Within the limits all is extracted.
        let fine = zeros_zip(dir.path(), 2, 16 << 20);
        extract(&fine, &target, &limits).unwrap();
        assert_eq!(bytes_under(&target), 32 << 20);
    }

    #[test]
    fn an_entry_larger_than_declared_is_cut_at_its_declared_size() {
        let dir = TempDir::new("fsmc-unzip-test-").unwrap();
        let honest = zeros_zip(dir.path(), 1, 8 << 20);
        // Declare 1000 bytes in the local header (offset 22) and the central directory
        // entry (offset 24 from its signature): the deflate stream still holds 8 MiB.
        let mut bytes = fs::read(&honest).unwrap();
        assert_eq!(&bytes[..4], b"PK\x03\x04");
        bytes[22..26].copy_from_slice(&1000u32.to_le_bytes());
        let central = bytes
            .windows(4)
            .position(|w| w == b"PK\x01\x02")
            .expect("a central directory entry");
        bytes[central + 24..central + 28].copy_from_slice(&1000u32.to_le_bytes());
        let lying = dir.path().join("lying.fmu");
        fs::write(&lying, &bytes).unwrap();
        let target = dir.path().join("out");
        fs::create_dir(&target).unwrap();
        let result = extract(&lying, &target, &ExtractionLimits::default());
        assert!(
            result.is_err(),
            "an entry that lies about its size is refused"
        );
        assert!(
            bytes_under(&target) <= 1001,
            "{} bytes written for a declared 1000",
            bytes_under(&target)
        );
    }

    #[test]
    fn stale_directories_of_dead_processes_are_removed() {
        let base = TempDir::new("fsmc-unzip-test-").unwrap();
        let prefix = "fsmc-sweep-";
        // A process that has exited: its pid names no process (or a newer one).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = base.path().join(format!("{prefix}{dead}-12345-0-0-0"));
        // This process's pid with another start time: a pid reused since.
        let reused = base
            .path()
            .join(format!("{prefix}{}-1-0-0-0", std::process::id()));
        // This very process: alive, kept.
        let alive = base.path().join(format!("{prefix}{}-0-0-0", owner_tag()));
        let other = base.path().join("someone-else-1-2");
        for dir in [&stale, &reused, &alive, &other] {
            fs::create_dir(dir).unwrap();
            fs::write(dir.join("binary.so"), b"x").unwrap();
        }
        let mut removed = remove_stale_directories(base.path(), prefix);
        removed.sort();
        let mut expected = vec![stale.clone(), reused.clone()];
        expected.sort();
        assert_eq!(removed, expected);
        assert!(!stale.exists() && !reused.exists());
        assert!(alive.exists() && other.exists());
    }

    #[test]
    fn live_directories_are_registered_until_dropped() {
        let a = TempDir::new("fsmc-unzip-test-").unwrap();
        assert!(live().contains(&a.path().to_path_buf()));
        let name = a.path().file_name().unwrap().to_str().unwrap().to_string();
        assert!(
            name.starts_with(&format!("fsmc-unzip-test-{}-", owner_tag())),
            "{name}"
        );
        let path = a.path().to_path_buf();
        drop(a);
        assert!(!live().contains(&path));
    }

    #[test]
    fn refuses_duplicates_and_non_zip() {
        let dir = TempDir::new("fsmc-unzip-test-").unwrap();
        let not_zip = dir.path().join("plain.fmu");
        fs::write(&not_zip, b"this is no zip").unwrap();
        let err = extract(&not_zip, dir.path(), &ExtractionLimits::default()).unwrap_err();
        assert!(matches!(err, MasterError::Zip { .. }), "{err}");
        assert!(err.to_string().contains("plain.fmu"), "{err}");

        let (entry, reason) = refused(&[("a/b", b"1"), ("a/./b", b"2")]);
        assert_eq!(entry, "a/./b");
        assert!(reason.contains("duplicate"), "{reason}");
    }
}
