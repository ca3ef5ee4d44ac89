//! The two URIS FMUs for the tests: the archives built into `uris-study` (its build script
//! builds and packs them from the sources whenever those change, so no test runs FMUs older
//! than its sources), written to `$CARGO_TARGET_TMPDIR/uris-fmus`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The directory holding `uris_vehicle.fmu` and `uris_controller.fmu`.
pub fn dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("uris-fmus");
        uris_study::fmus::write(&dir).expect("write the built-in FMUs");
        dir
    })
}
