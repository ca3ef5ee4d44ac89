//! `uris pack`: build the two FMU crates and write `.fmu` archives (zip, deflate, forward
//! slashes, regular files only) from the committed model descriptions and the built libraries.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};

/// The FMUs of this workspace: (model identifier, crate directory).
pub const FMUS: [(&str, &str); 2] = [
    ("uris_vehicle", "fmu-vehicle"),
    ("uris_controller", "fmu-controller"),
];

/// The workspace root (where this crate's Cargo.toml is).
#[must_use]
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from)
}

/// Default output directory of `uris pack`.
#[must_use]
pub fn default_out_dir() -> PathBuf {
    target_dir(&workspace_root()).join("fmu")
}

/// Runs `cargo build --release -p uris_vehicle -p uris_controller` in the workspace root.
pub fn build_release() -> Result<()> {
    let root = workspace_root();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(&root).args(["build", "--release"]);
    for (id, _) in FMUS {
        cmd.args(["-p", id]);
    }
    let status = cmd
        .status()
        .map_err(|e| Error::Other(format!("cannot run {}: {e}", Path::new(&cargo).display())))?;
    if !status.success() {
        return Err(Error::Other(format!(
            "cargo build --release -p uris_vehicle -p uris_controller failed ({status})"
        )));
    }
    Ok(())
}

fn add_dir(
    zip: &mut zip::ZipWriter<fs::File>,
    dir: &Path,
    prefix: &str,
    opts: zip::write::SimpleFileOptions,
) -> Result<()> {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .collect::<std::io::Result<Vec<_>>>()
        .map_err(|e| Error::io(dir, e))?;
    entries.sort_by_key(fs::DirEntry::file_name);
    for entry in entries {
        let path = entry.path();
        let ty = entry.file_type().map_err(|e| Error::io(&path, e))?;
        let Some(name) = path.file_name().and_then(|n| n.to_str()).map(str::to_owned) else {
            return Err(Error::Other(format!(
                "{}: file name is not UTF-8",
                path.display()
            )));
        };
        let zip_name = format!("{prefix}/{name}");
        if ty.is_symlink() {
            return Err(Error::Other(format!(
                "{}: symbolic links are not packed",
                path.display()
            )));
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
) -> Result<()> {
    let bytes = fs::read(path).map_err(|e| Error::io(path, e))?;
    zip.start_file(name, opts)
        .map_err(|e| Error::Other(format!("{name}: {e}")))?;
    zip.write_all(&bytes).map_err(|e| Error::io(path, e))?;
    Ok(())
}

/// Writes `<out>/<id>.fmu` for both FMUs from already built libraries; returns the paths.
pub fn write_fmus(out: &Path) -> Result<Vec<PathBuf>> {
    let root = workspace_root();
    let release = target_dir(&root).join("release");
    fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let mut written = Vec::new();
    for (id, crate_dir) in FMUS {
        let md = root.join("modelDescription").join(format!("{id}.xml"));
        let so = release.join(format!("lib{id}.so"));
        for p in [&md, &so] {
            if !p.is_file() {
                return Err(Error::Other(format!(
                    "{id}: {} does not exist",
                    p.display()
                )));
            }
        }
        let dest = out.join(format!("{id}.fmu"));
        let tmp = out.join(format!(".{id}.fmu.partial"));
        let file = fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        let mut zip = zip::ZipWriter::new(file);
        add_file(&mut zip, &md, "modelDescription.xml", opts)?;
        add_file(
            &mut zip,
            &so,
            &format!("binaries/linux64/{id}.so"),
            opts.unix_permissions(0o755),
        )?;
        let resources = root.join(crate_dir).join("resources");
        if resources.is_dir() {
            add_dir(&mut zip, &resources, "resources", opts)?;
        }
        let doc = root
            .join(crate_dir)
            .join("documentation")
            .join("index.html");
        if doc.is_file() {
            add_file(&mut zip, &doc, "documentation/index.html", opts)?;
        } else {
            eprintln!(
                "warning: {id}: {} is missing; the FMU has no documentation",
                doc.display()
            );
        }
        zip.finish()
            .map_err(|e| Error::Other(format!("{}: {e}", tmp.display())))?;
        fs::rename(&tmp, &dest).map_err(|e| Error::io(&dest, e))?;
        written.push(dest);
    }
    Ok(written)
}

/// Build and write both FMUs.
pub fn pack(out: &Path) -> Result<Vec<PathBuf>> {
    build_release()?;
    write_fmus(out)
}
