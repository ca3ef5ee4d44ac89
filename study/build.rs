//! Builds both FMUs of the workspace and packs them into `$OUT_DIR/<id>.fmu`, which
//! `src/fmus.rs` embeds in the binary: `uris mission`, `uris experiment` and the tests then use
//! FMUs made from the sources they were compiled with, from any directory, without `cargo` at
//! run time.
//!
//! The two `cdylib`s are built by a nested `cargo build --release` into a target directory of
//! their own (`<target>/fmu-build`): the outer build holds the lock of its own profile directory,
//! so sharing it would deadlock a `--release` build. Cargo reruns this script when a source of
//! the FMUs changes (the directories below), and the nested build recompiles only what changed.
//!
//! An archive is a zip (deflate, forward slashes, regular files only, no symbolic links, the
//! zip format's fixed 1980 timestamps): `modelDescription.xml` (the committed, generated
//! `modelDescription/<id>.xml`), `binaries/linux64/<id>.so`, the crate's `resources/` and
//! `documentation/index.html`.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The FMUs of this workspace: (model identifier, crate directory).
const FMUS: [(&str, &str); 2] = [
    ("uris_vehicle", "fmu-vehicle"),
    ("uris_controller", "fmu-controller"),
];

/// What the FMUs are made of, relative to the workspace root: a change of any reruns this script.
const INPUTS: [&str; 8] = [
    "Cargo.toml",
    "Cargo.lock",
    "state-codec",
    "fmi2",
    "fmu-vehicle",
    "fmu-controller",
    "modelDescription/uris_vehicle.xml",
    "modelDescription/uris_controller.xml",
];

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let manifest = PathBuf::from(env("CARGO_MANIFEST_DIR")?);
    let root = manifest
        .parent()
        .ok_or("the study crate has no parent directory")?
        .to_owned();
    let out = PathBuf::from(env("OUT_DIR")?);
    for input in INPUTS {
        println!("cargo:rerun-if-changed={}", root.join(input).display());
    }
    let target = fmu_target_dir(&out);
    build(&root, &target)?;
    let release = target.join("release");
    for (id, crate_dir) in FMUS {
        pack(&root, &release, id, crate_dir, &out)?;
    }
    Ok(())
}

fn env(name: &str) -> Result<String, String> {
    std::env::var(name).map_err(|_| format!("{name} is not set (this script runs under cargo)"))
}

/// `<target>/fmu-build`, where `OUT_DIR` is `<target>[/<triple>]/<profile>/build/<pkg>-<hash>/out`.
fn fmu_target_dir(out: &Path) -> PathBuf {
    out.ancestors()
        .nth(4)
        .map_or_else(|| out.join("fmu-build"), |t| t.join("fmu-build"))
}

/// `cargo build --release -p uris_vehicle -p uris_controller` into `target`.
fn build(root: &Path, target: &Path) -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(root)
        .args(["build", "--release", "--manifest-path"])
        .arg(root.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(target);
    for (id, _) in FMUS {
        cmd.args(["-p", id]);
    }
    // The outer build's linting wrapper (clippy) and target directory are not the FMUs'.
    cmd.env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET_DIR");
    let output = cmd
        .output()
        .map_err(|e| format!("cannot run {}: {e}", Path::new(&cargo).display()))?;
    if !output.status.success() {
        return Err(format!(
            "cargo build --release -p uris_vehicle -p uris_controller failed ({}):\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    Ok(())
}

/// Writes `<out>/<id>.fmu` from the built library, the committed model description, the
/// crate's resources and documentation.
fn pack(root: &Path, release: &Path, id: &str, crate_dir: &str, out: &Path) -> Result<(), String> {
    let md = root.join("modelDescription").join(format!("{id}.xml"));
    let so = release.join(format!("lib{id}.so"));
    for p in [&md, &so] {
        if !p.is_file() {
            return Err(format!("{id}: {} does not exist", p.display()));
        }
    }
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let dest = out.join(format!("{id}.fmu"));
    let tmp = out.join(format!(".{id}.fmu.partial"));
    let file = fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    add_file(&mut zip, &md, "modelDescription.xml", opts)?;
    // The library stored, not deflated: every run unpacks it (inflating 1 MB took most of
    // the 10 ms of opening the two archives), and the archive is read far more often than it
    // is copied.
    add_file(
        &mut zip,
        &so,
        &format!("binaries/linux64/{id}.so"),
        opts.compression_method(zip::CompressionMethod::Stored)
            .unix_permissions(0o755),
    )?;
    let resources = root.join(crate_dir).join("resources");
    if resources.is_dir() {
        add_dir(&mut zip, &resources, "resources", opts)?;
    }
    let doc = root
        .join(crate_dir)
        .join("documentation")
        .join("index.html");
    if !doc.is_file() {
        return Err(format!("{id}: {} is missing", doc.display()));
    }
    add_file(&mut zip, &doc, "documentation/index.html", opts)?;
    zip.finish()
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    fs::rename(&tmp, &dest).map_err(|e| format!("{}: {e}", dest.display()))
}

fn add_dir(
    zip: &mut zip::ZipWriter<fs::File>,
    dir: &Path,
    prefix: &str,
    opts: zip::write::SimpleFileOptions,
) -> Result<(), String> {
    let io = |e: std::io::Error| format!("{}: {e}", dir.display());
    let mut entries: Vec<_> = fs::read_dir(dir)
        .map_err(io)?
        .collect::<std::io::Result<Vec<_>>>()
        .map_err(io)?;
    entries.sort_by_key(fs::DirEntry::file_name);
    for entry in entries {
        let path = entry.path();
        let ty = entry.file_type().map_err(io)?;
        let Some(name) = path.file_name().and_then(|n| n.to_str()).map(str::to_owned) else {
            return Err(format!("{}: file name is not UTF-8", path.display()));
        };
        let zip_name = format!("{prefix}/{name}");
        if ty.is_symlink() {
            return Err(format!("{}: symbolic links are not packed", path.display()));
        } else if ty.is_dir() {
            add_dir(zip, &path, &zip_name, opts)?;
        } else {
            add_file(zip, &path, &zip_name, opts)?;
        }
    }
    Ok(())
}

fn add_file(
    zip: &mut zip::ZipWriter<fs::File>,
    path: &Path,
    name: &str,
    opts: zip::write::SimpleFileOptions,
) -> Result<(), String> {
    let bytes = fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    zip.start_file(name, opts)
        .map_err(|e| format!("{name}: {e}"))?;
    zip.write_all(&bytes)
        .map_err(|e| format!("{}: {e}", path.display()))
}
