//! The Ray backend: `scripts/ray_sweep.py`, compiled into the binary, run with a Python that has
//! `ray` installed. The driver connects to the cluster at `--address` (or starts a local Ray
//! instance with `--jobs` CPUs), puts this very binary and the two `.fmu` archives into Ray's
//! object store, and submits one task per pending episode; a task writes the three files into a
//! directory of its node's temporary space (once per node and content) and runs `uris
//! sweep-episode` there. Nothing is read from a shared disk. The driver writes each row into
//! `<output>/episodes/` as it comes back, as `uris sweep-episode` printed it.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::{Episode, SweepConfig, SweepError};

/// The driver, as the binary carries it.
pub const DRIVER: &str = include_str!("../../../scripts/ray_sweep.py");

/// Options of the Ray backend.
#[derive(Clone, Debug, Default)]
pub struct RayOptions {
    /// Address of a running Ray cluster (`ray start --head` prints it); `None`: the driver starts
    /// a local Ray instance and shuts it down at the end.
    pub address: Option<String>,
    /// The Python interpreter (default: `$URIS_PYTHON`, else `.venv/bin/python` of the current
    /// directory, else `python3`).
    pub python: Option<PathBuf>,
}

/// The interpreter that runs the driver.
#[must_use]
pub fn python(opts: &RayOptions) -> PathBuf {
    if let Some(p) = &opts.python {
        return p.clone();
    }
    if let Some(p) = std::env::var_os("URIS_PYTHON").filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let venv = PathBuf::from(".venv/bin/python");
    if venv.is_file() {
        return venv;
    }
    PathBuf::from("python3")
}

/// Checks before anything runs that the interpreter exists and has `ray`.
pub fn check_python(opts: &RayOptions) -> Result<(), SweepError> {
    let python = python(opts);
    let out = Command::new(&python)
        .args(["-c", "import ray"])
        .output()
        .map_err(|e| {
            SweepError::Backend(format!(
                "cannot run {} for the Ray backend: {e} (--python names an interpreter with ray: pip install '{}')",
                python.display(),
                ray_requirement()
            ))
        })?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    Err(SweepError::Backend(format!(
        "{} cannot import ray ({}): pip install '{}' (the repository's requirements.txt pins it), or --python",
        python.display(),
        last.trim(),
        ray_requirement()
    )))
}

/// The `ray` requirement pinned in the repository's `requirements.txt`, compiled in, so that an
/// installed `uris` names it without the repository (e.g. `ray==2.60.0`).
#[must_use]
pub fn ray_requirement() -> &'static str {
    include_str!("../../../requirements.txt")
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("ray==") || l.starts_with("ray["))
        .unwrap_or("ray")
}

fn driver_command(
    python: &Path,
    driver: &Path,
    uris: &Path,
    pending_file: &Path,
    cfg: &SweepConfig,
) -> Command {
    let mut cmd = Command::new(python);
    cmd.arg(driver)
        .arg("--uris")
        .arg(uris)
        .arg("--fmu-dir")
        .arg(&cfg.fmu_dir)
        .arg("--episodes")
        .arg(pending_file)
        .arg("--output")
        .arg(&cfg.output)
        .arg("--retries")
        .arg(cfg.retries.to_string());
    if let Some(a) = &cfg.ray.address {
        cmd.arg("--address").arg(a);
    }
    if let Some(j) = cfg.jobs {
        cmd.arg("--num-cpus").arg(j.to_string());
    }
    if cfg.verbose {
        cmd.arg("--verbose");
    }
    cmd
}

/// Runs `pending` on Ray through the driver.
pub fn run(pending: &[&Episode], cfg: &SweepConfig) -> Result<(), SweepError> {
    let backend = |m: String| SweepError::Backend(m);
    let uris = std::env::current_exe()
        .map_err(|e| backend(format!("cannot find the uris binary to ship to Ray: {e}")))?;
    let work = tempfile::tempdir()
        .map_err(|e| backend(format!("a temporary directory for the Ray driver: {e}")))?;
    let driver = work.path().join("ray_sweep.py");
    std::fs::write(&driver, DRIVER).map_err(|e| backend(format!("{}: {e}", driver.display())))?;
    let pending_file = work.path().join("episodes.json");
    let text = serde_json::to_string(pending).map_err(|e| backend(e.to_string()))?;
    std::fs::write(&pending_file, text)
        .map_err(|e| backend(format!("{}: {e}", pending_file.display())))?;
    let python = python(&cfg.ray);
    let status = driver_command(&python, &driver, &uris, &pending_file, cfg)
        .status()
        .map_err(|e| {
            backend(format!(
                "cannot run {} for the Ray backend: {e} (--python names an interpreter with ray: pip install '{}')",
                python.display(),
                ray_requirement()
            ))
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(backend(format!(
            "the Ray driver ({}) stopped with {status}",
            python.display()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Backend;

    #[test]
    fn the_message_names_the_pinned_ray_without_the_repository() {
        let pin = ray_requirement();
        assert!(pin.starts_with("ray==") && pin.len() > 5, "{pin}");
        let e = check_python(&RayOptions {
            address: None,
            python: Some("/nonexistent/python".into()),
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains(&format!("pip install '{pin}'")), "{e}");
        assert!(!e.contains("-r requirements.txt"), "{e}");
    }

    #[test]
    fn the_driver_gets_the_binary_the_fmus_the_episodes_and_the_options() {
        let cfg = SweepConfig {
            file: "s.toml".into(),
            output: "out".into(),
            backend: Backend::Ray,
            jobs: Some(2),
            retries: 3,
            fmu_dir: "fmus".into(),
            ray: RayOptions {
                address: Some("127.0.0.1:6379".into()),
                python: Some("py".into()),
            },
            verbose: false,
            force: false,
        };
        assert_eq!(python(&cfg.ray), Path::new("py"));
        let cmd = driver_command(
            Path::new("py"),
            Path::new("d.py"),
            Path::new("bin/uris"),
            Path::new("e.json"),
            &cfg,
        );
        let args: Vec<String> = cmd
            .get_args()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            args.join(" "),
            "d.py --uris bin/uris --fmu-dir fmus --episodes e.json --output out --retries 3 \
             --address 127.0.0.1:6379 --num-cpus 2"
        );
        assert!(DRIVER.contains("sweep-episode"));
    }
}
