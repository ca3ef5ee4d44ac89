//! The two URIS FMUs, built and packed from the workspace's sources by `build.rs` and embedded
//! in the program: `uris pack` writes them out, `uris mission` writes them to the default
//! directory before it runs, `uris experiment` and `uris sweep` unpack them into a private
//! temporary directory ([`study_dir`]), and the tests use them,
//! so nothing runs FMUs older than the sources it was compiled with, and no command needs the
//! repository or `cargo` at run time.

use std::fs;
use std::path::{Path, PathBuf};

use uris::{Error, Result};

/// The FMUs: (model identifier, the `.fmu` archive).
pub const FMUS: [(&str, &[u8]); 2] = [
    (
        "uris_vehicle",
        include_bytes!(concat!(env!("OUT_DIR"), "/uris_vehicle.fmu")),
    ),
    (
        "uris_controller",
        include_bytes!(concat!(env!("OUT_DIR"), "/uris_controller.fmu")),
    ),
];

/// Where `uris pack` writes and the study's commands look by default: `$CARGO_TARGET_DIR/fmu`
/// when that is set, else `target/fmu`, relative to the current directory.
#[must_use]
pub fn default_out_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .filter(|d| !d.is_empty())
        .map_or_else(|| PathBuf::from("target"), PathBuf::from)
        .join("fmu")
}

/// Writes `<out>/<id>.fmu` for both FMUs (each through a temporary file of its own renamed into
/// place, so processes and threads writing the same directory at once leave whole archives; an
/// archive already there with the same bytes is left as it is); returns the paths.
pub fn write(out: &Path) -> Result<Vec<PathBuf>> {
    fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut written = Vec::new();
    for (id, bytes) in FMUS {
        let dest = out.join(format!("{id}.fmu"));
        if fs::read(&dest).is_ok_and(|b| b == bytes) {
            // as new as the program that wrote it (what tests/python checks against the sources)
            fs::File::options()
                .write(true)
                .open(&dest)
                .and_then(|f| f.set_modified(std::time::SystemTime::now()))
                .map_err(|e| Error::io(&dest, e))?;
            written.push(dest);
            continue;
        }
        // One name per process and call: threads of one process write at once too.
        static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = out.join(format!(".{id}.fmu.{}.{call}.partial", std::process::id()));
        fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
        fs::rename(&tmp, &dest).map_err(|e| Error::io(&dest, e))?;
        written.push(dest);
    }
    Ok(written)
}

/// Both FMUs in a private temporary directory, removed on drop.
pub struct Unpacked {
    dir: tempfile::TempDir,
}

impl Unpacked {
    /// Writes both FMUs into a new temporary directory.
    pub fn new() -> Result<Self> {
        let dir = tempfile::Builder::new()
            .prefix("uris-fmus-")
            .tempdir()
            .map_err(|e| Error::io(Path::new("a temporary directory"), e))?;
        write(dir.path())?;
        Ok(Self { dir })
    }

    /// The directory holding `uris_vehicle.fmu` and `uris_controller.fmu`.
    #[must_use]
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }
}

/// The FMU directory of a study command: `fmu_dir` when given; else the default directory,
/// where the built-in FMUs are written first unless `no_pack` (then it must hold them already).
/// `say` is told each file written.
pub fn prepare_dir(
    fmu_dir: Option<PathBuf>,
    no_pack: bool,
    say: &mut dyn FnMut(&Path) -> Result<()>,
) -> Result<PathBuf> {
    if let Some(d) = fmu_dir {
        return Ok(d);
    }
    let out = default_out_dir();
    if !no_pack {
        for p in write(&out)? {
            say(&p)?;
        }
    }
    Ok(out)
}

/// The FMU directory of `uris experiment` and `uris sweep`: `fmu_dir` when given; with
/// `no_pack` the default directory as it is; else the built-in FMUs unpacked into a private
/// temporary directory ([`Unpacked`], returned to be kept while they run), so nothing is
/// written where the user is. The flag says the FMUs are the built-in ones, unpacked.
pub fn study_dir(fmu_dir: Option<PathBuf>, no_pack: bool) -> Result<(PathBuf, Option<Unpacked>)> {
    match fmu_dir {
        Some(d) => Ok((d, None)),
        None if no_pack => Ok((default_out_dir(), None)),
        None => {
            let u = Unpacked::new()?;
            Ok((u.dir().to_path_buf(), Some(u)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_fmus_open_and_name_themselves() {
        let fmus = Unpacked::new().unwrap();
        for (id, _) in FMUS {
            let fmu = uris::import::Fmu::open(fmus.dir().join(format!("{id}.fmu"))).unwrap();
            assert_eq!(fmu.model_description().model_name, id);
        }
    }

    /// Test threads of one process write the same directory at once (`tests/csv_support`):
    /// every write succeeds and leaves whole archives. With one temporary name per process,
    /// a thread's rename found its file already renamed by another.
    #[test]
    fn threads_writing_one_directory_at_once_all_succeed() {
        let dir = tempfile::tempdir().unwrap();
        for _ in 0..3 {
            let _ = fs::remove_dir_all(dir.path().join("fmus"));
            std::thread::scope(|s| {
                let writers: Vec<_> = (0..8)
                    .map(|_| s.spawn(|| write(&dir.path().join("fmus"))))
                    .collect();
                for w in writers {
                    w.join().unwrap().unwrap();
                }
            });
            for (id, bytes) in FMUS {
                let path = dir.path().join("fmus").join(format!("{id}.fmu"));
                assert!(fs::read(path).unwrap() == *bytes, "{id}.fmu");
            }
        }
    }
}
