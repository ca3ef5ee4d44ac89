//! Safe extraction of an FMU (or SSP) zip archive into a private temporary directory.

use std::fs;
use std::io::{self, Read as _};
use std::path::{Component, Path, PathBuf};

use tempfile::TempDir;

use super::ImportError;

/// Validates one entry name of an archive and returns the relative path it may be extracted to.
///
/// Rejected: absolute names (`/x`, `C:\x`, `\\server`), any `..` component, backslashes (the FMI
/// standard requires forward slashes), and empty or NUL-containing names. `.` components are
/// dropped.
pub fn checked_entry_path(name: &str) -> Result<PathBuf, EntryNameError> {
    let bad = |kind| EntryNameError {
        name: name.to_owned(),
        kind,
    };
    if name.is_empty() {
        return Err(bad(EntryNameProblem::Empty));
    }
    if name.contains('\0') {
        return Err(bad(EntryNameProblem::Nul));
    }
    if name.contains('\\') {
        return Err(bad(EntryNameProblem::Backslash));
    }
    let bytes = name.as_bytes();
    if name.starts_with('/') || (bytes.len() >= 2 && bytes[1] == b':') {
        return Err(bad(EntryNameProblem::Absolute));
    }
    let mut out = PathBuf::new();
    for comp in Path::new(name).components() {
        match comp {
            Component::Normal(c) => out.push(c),
            Component::CurDir => {}
            Component::ParentDir => return Err(bad(EntryNameProblem::LeavesArchive)),
            Component::RootDir | Component::Prefix(_) => {
                return Err(bad(EntryNameProblem::Absolute));
            }
        }
    }
    if out.as_os_str().is_empty() {
        return Err(bad(EntryNameProblem::NoFile));
    }
    Ok(out)
}

/// An archive entry name that is not extracted (see [`checked_entry_path`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", match .kind {
    EntryNameProblem::Empty => "empty entry name".to_owned(),
    EntryNameProblem::Nul => format!("entry name {:?} contains a NUL byte", .name),
    EntryNameProblem::Backslash => format!("entry name {:?} contains a backslash", .name),
    EntryNameProblem::Absolute => format!("entry name {:?} is an absolute path", .name),
    EntryNameProblem::LeavesArchive => format!("entry name {:?} leaves the archive (`..`)", .name),
    EntryNameProblem::NoFile => format!("entry name {:?} names no file", .name),
})]
pub struct EntryNameError {
    pub name: String,
    pub kind: EntryNameProblem,
}

/// What is wrong with an entry name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntryNameProblem {
    Empty,
    Nul,
    Backslash,
    Absolute,
    /// A `..` component.
    LeavesArchive,
    /// Only `.` components.
    NoFile,
}

/// Most entries an archive may have.
pub const MAX_ENTRIES: usize = 10_000;
/// Most bytes an archive may unpack to, all entries together (a zip bomb of 1.4 MB unpacked to
/// 1 GiB before this limit). The bytes actually written are counted, not the sizes the archive
/// declares.
pub const MAX_UNPACKED_BYTES: u64 = 512 << 20;

/// Most bytes of `modelDescription.xml` read into memory, whichever way it is read (from the
/// archive directly or from the extracted file).
pub const MAX_DESCRIPTION_BYTES: u64 = 128 << 20;

/// Reads all of `r`, at most `limit` bytes: more is an error (the reader stops at `limit + 1`
/// bytes, so a zip bomb never gets into memory).
pub fn read_limited(r: impl io::Read, limit: u64) -> Result<Vec<u8>, String> {
    let mut buf = Vec::new();
    io::Read::take(r, limit + 1)
        .read_to_end(&mut buf)
        .map_err(|e| e.to_string())?;
    if buf.len() as u64 > limit {
        return Err(format!(
            "larger than {} MiB: not an FMU this master opens",
            limit >> 20
        ));
    }
    Ok(buf)
}

/// Extracts `archive` into a new temporary directory (removed when the returned value drops),
/// at most [`MAX_ENTRIES`] entries and [`MAX_UNPACKED_BYTES`] bytes.
pub fn extract(archive: &Path) -> Result<TempDir, ImportError> {
    extract_within(archive, MAX_ENTRIES, MAX_UNPACKED_BYTES)
}

fn extract_within(
    archive: &Path,
    max_entries: usize,
    max_bytes: u64,
) -> Result<TempDir, ImportError> {
    if archive.is_dir() {
        return Err(ImportError::Directory {
            path: archive.to_owned(),
        });
    }
    let file = fs::File::open(archive).map_err(|e| ImportError::Io {
        path: archive.to_owned(),
        source: e,
    })?;
    let mut zip =
        zip::ZipArchive::new(io::BufReader::new(file)).map_err(|e| ImportError::NotZip {
            path: archive.to_owned(),
            reason: e.to_string(),
        })?;
    let dir = tempfile::Builder::new()
        .prefix("uris-fmu-")
        .tempdir()
        .map_err(|e| ImportError::Io {
            path: std::env::temp_dir(),
            source: e,
        })?;
    let bad = |reason: String| ImportError::BadArchive {
        path: archive.to_owned(),
        reason,
    };
    if zip.len() > max_entries {
        return Err(bad(format!(
            "{} entries, more than the {max_entries} an FMU may have",
            zip.len()
        )));
    }
    let mut budget = max_bytes;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| bad(e.to_string()))?;
        let name = entry.name().to_owned();
        let rel = checked_entry_path(&name).map_err(|e| bad(e.to_string()))?;
        if entry.is_symlink() {
            return Err(bad(format!("entry {name:?} is a symbolic link")));
        }
        let target = dir.path().join(&rel);
        if entry.is_dir() {
            fs::create_dir_all(&target).map_err(|e| ImportError::Io {
                path: target.clone(),
                source: e,
            })?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(|e| ImportError::Io {
                path: parent.to_owned(),
                source: e,
            })?;
        }
        let mut out = fs::File::create(&target).map_err(|e| ImportError::Io {
            path: target.clone(),
            source: e,
        })?;
        let mut limited = io::Read::take(&mut entry, budget + 1);
        let written =
            io::copy(&mut limited, &mut out).map_err(|e| bad(format!("entry {name:?}: {e}")))?;
        if written > budget {
            return Err(bad(format!(
                "unpacks to more than {max_bytes} bytes (at entry {name:?}): not an FMU this \
                 master opens"
            )));
        }
        budget -= written;
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::{checked_entry_path, extract_within};

    #[test]
    fn reads_are_limited() {
        assert_eq!(
            super::read_limited(&[1u8, 2, 3][..], 3).unwrap(),
            vec![1, 2, 3]
        );
        let e = super::read_limited(&[0u8; 4][..], 3).unwrap_err();
        assert!(e.contains("larger than"), "{e}");
        // An endless reader stops at the limit.
        assert!(super::read_limited(std::io::repeat(7), 1 << 20).is_err());
    }

    /// A zip of `entries` files, each `size` zero bytes (they compress to almost nothing).
    fn zip_of(dir: &std::path::Path, entries: usize, size: usize) -> std::path::PathBuf {
        use std::io::Write;
        let path = dir.join("x.zip");
        let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let zeros = vec![0u8; size];
        for i in 0..entries {
            z.start_file(format!("resources/f{i}"), opts).unwrap();
            z.write_all(&zeros).unwrap();
        }
        z.finish().unwrap();
        path
    }

    #[test]
    fn extraction_is_bounded_in_entries_and_in_bytes_written() {
        let d = tempfile::tempdir().unwrap();
        let small = zip_of(d.path(), 3, 1000);
        assert!(extract_within(&small, 3, 3000).is_ok());
        let e = extract_within(&small, 2, u64::MAX).unwrap_err().to_string();
        assert!(e.contains("3 entries, more than the 2"), "{e}");
        let e = extract_within(&small, 10, 2999).unwrap_err().to_string();
        assert!(e.contains("unpacks to more than 2999 bytes"), "{e}");
        // A bomb: 4 MiB of zeros compress to a few kB.
        let bomb = zip_of(d.path(), 1, 4 << 20);
        assert!(std::fs::metadata(&bomb).unwrap().len() < 64 << 10);
        let e = extract_within(&bomb, 10, 1 << 20).unwrap_err().to_string();
        assert!(e.contains("unpacks to more than"), "{e}");
    }

    fn check(name: &str, ok: Option<&str>) {
        let got = checked_entry_path(name);
        match ok {
            Some(p) => assert_eq!(got.as_deref().ok(), Some(std::path::Path::new(p)), "{name}"),
            None => assert!(got.is_err(), "{name} should be rejected, got {got:?}"),
        }
    }

    #[test]
    fn entry_names() {
        check("modelDescription.xml", Some("modelDescription.xml"));
        check("binaries/linux64/a.so", Some("binaries/linux64/a.so"));
        check("./resources/x.json", Some("resources/x.json"));
        check("resources/", Some("resources"));
        check("../evil.so", None);
        check("resources/../../evil", None);
        check("a/..", None);
        check("/etc/passwd", None);
        check("C:/windows", None);
        check("binaries\\win64\\a.dll", None);
        check("", None);
        check(".", None);
        check("a\0b", None);
    }
}
