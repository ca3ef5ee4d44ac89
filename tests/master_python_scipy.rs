//! A pythonfmu FMU whose model imports numpy and scipy (`tests/python/fmus/scipy_decay.py`),
//! built with the project venv's pythonfmu and run by the `uris` binary, in-process and with
//! `--isolate`, one episode and three.
//!
//! pythonfmu's binary finalizes an interpreter it initialized itself when its library is
//! unloaded (at the latest at exit), and scipy's and numpy's extension modules crash in that
//! finalization: such a run wrote its results and then died with SIGSEGV (exit 139). The master
//! now initializes the interpreter before loading the FMU (`master/src/import/python.rs`), and
//! these tests check that every process — the master and each `__worker` — ends with 0.
//!
//! The interpreter is the venv's that `scripts/test` makes (`.venv/bin/python`, with the
//! pinned pythonfmu, numpy and scipy of requirements.txt), as the Python tests use it. Without
//! that venv the tests skip with a message; with it, a missing package is a failure.

mod master_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use master_support::scratch;

const RATE: f64 = 0.5;
const STEP: f64 = 0.1;
const STEPS: usize = 10;
/// erf(0.1 k), k = 0..=10, correctly rounded (the model's scipy.special.erf is within 1 ulp).
const ERF: [f64; 11] = [
    0.0,
    0.1124629160182849,
    0.22270258921047847,
    0.3286267594591274,
    0.42839235504666845,
    0.5204998778130465,
    0.6038560908479259,
    0.6778011938374184,
    0.7421009647076605,
    0.7969082124228322,
    0.8427007929497149,
];

fn venv_python() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    p.is_file().then_some(p)
}

/// The venv's interpreter, or `None` after saying why the test is skipped.
fn python_or_skip(test: &str) -> Option<PathBuf> {
    let p = venv_python();
    if p.is_none() {
        eprintln!(
            "{test}: SKIPPED: no .venv/bin/python (scripts/test makes the venv with pythonfmu, \
             numpy and scipy)"
        );
    }
    p
}

/// ScipyDecay.fmu, built once per test binary with the venv's pythonfmu.
fn scipy_fmu(python: &Path) -> &'static Path {
    static FMU: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FMU.get_or_init(|| {
        let dir = scratch("pythonfmu-scipy");
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/fmus/scipy_decay.py");
        let out = Command::new(python)
            .args(["-m", "pythonfmu", "build", "-f"])
            .arg(&script)
            .arg("-d")
            .arg(dir.path())
            .output()
            .expect("run the venv's python");
        assert!(
            out.status.success(),
            "pythonfmu build failed (run scripts/test to install requirements.txt):\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let fmu = dir.path().join("ScipyDecay.fmu");
        assert!(fmu.is_file(), "pythonfmu wrote no ScipyDecay.fmu");
        (dir, fmu)
    })
    .1
}

/// A stand-in for the worker executable that runs the real `uris __worker` in a subshell and
/// appends its exit status to `log`: the master kills the process it started once the
/// instance is freed, so the status of the worker's own exit is seen only this way.
fn recording_worker(dir: &Path, log: &Path) -> PathBuf {
    let script = dir.join("worker.sh");
    std::fs::write(
        &script,
        format!(
            // the pipe from the master is stdin: handed on by hand, as `&` gives /dev/null
            "#!/bin/sh\nexec 3<&0\n( '{}' \"$@\" <&3 3<&-; echo $? >> '{}' ) &\nwait\n",
            env!("CARGO_BIN_EXE_uris"),
            log.display()
        ),
    )
    .unwrap();
    let mut perm = std::fs::metadata(&script).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o755);
    std::fs::set_permissions(&script, perm).unwrap();
    script
}

fn run(python: &Path, fmu: &Path, out: &Path, extra: &[&str], worker: Option<&Path>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_uris"));
    cmd.arg("run")
        .arg(fmu)
        .args(["--stop-time", "1", "--step", "0.1", "-o"])
        .arg(out)
        .arg("--python")
        .arg(python)
        .args(extra)
        .env_remove("PYTHONPATH")
        .env_remove("LD_PRELOAD");
    if let Some(w) = worker {
        cmd.env("URIS_WORKER_EXE", w);
    }
    cmd.output().expect("run the uris binary")
}

/// Exit 0, and every episode's CSV whole and right, and summary.json with each episode.
fn check(out: &Output, dir: &Path, episodes: usize) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(0),
        "uris run ended with {:?} (139 = SIGSEGV at exit); stderr:\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("error"), "{stderr}");
    for e in 1..=episodes {
        let csv = std::fs::read_to_string(dir.join(format!("episode_{e}.csv"))).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("time,ScipyDecay.x,ScipyDecay.erf_t"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), STEPS + 1, "episode {e}: {csv}");
        for (k, row) in rows.iter().enumerate() {
            let t = k as f64 * STEP;
            assert!((row[0] - t).abs() < 1e-12, "episode {e} row {k}: {row:?}");
            let x = (-RATE * t).exp();
            assert!(
                (row[1] - x).abs() < 1e-9,
                "episode {e}: x({t}) = {} != {x}",
                row[1]
            );
            assert!(
                (row[2] - ERF[k]).abs() < 1e-15,
                "episode {e}: erf({t}) = {}",
                row[2]
            );
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], STEPS);
    assert_eq!(
        summary["columns"],
        serde_json::json!(["ScipyDecay.x", "ScipyDecay.erf_t"])
    );
    assert_eq!(summary["episodes"].as_array().unwrap().len(), episodes);
    assert_eq!(summary["failed"], serde_json::json!([]));
    for ep in summary["episodes"].as_array().unwrap() {
        assert_eq!(ep["summary"]["steps"], STEPS);
        assert!(ep["ended_by"].is_null(), "{ep}");
    }
}

/// Waits (up to a minute) for `n` recorded worker exits and returns them.
fn worker_exits(log: &Path, n: usize) -> Vec<String> {
    let start = Instant::now();
    loop {
        let got: Vec<String> = std::fs::read_to_string(log)
            .unwrap_or_default()
            .lines()
            .map(str::to_owned)
            .collect();
        if got.len() >= n || start.elapsed() > Duration::from_secs(60) {
            return got;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn scipy_fmu_runs_in_process_and_exits_0() {
    let Some(python) = python_or_skip("scipy_fmu_runs_in_process_and_exits_0") else {
        return;
    };
    let fmu = scipy_fmu(&python);
    let dir = scratch("scipy-run");
    let out = dir.path().join("one");
    check(&run(&python, fmu, &out, &[], None), &out, 1);
    let out = dir.path().join("three");
    check(
        &run(&python, fmu, &out, &["--episodes", "3"], None),
        &out,
        3,
    );
}

#[test]
fn scipy_fmu_runs_isolated_and_every_worker_exits_0() {
    let Some(python) = python_or_skip("scipy_fmu_runs_isolated_and_every_worker_exits_0") else {
        return;
    };
    let fmu = scipy_fmu(&python);
    let dir = scratch("scipy-isolate");
    for (tag, episodes) in [("one", 1), ("three", 3)] {
        let log = dir.path().join(format!("{tag}.exits"));
        let worker = recording_worker(dir.path(), &log);
        let out = dir.path().join(tag);
        let n = episodes.to_string();
        let res = run(
            &python,
            fmu,
            &out,
            &["--isolate", "--episodes", &n],
            Some(&worker),
        );
        check(&res, &out, episodes);
        let exits = worker_exits(&log, episodes);
        assert_eq!(
            exits,
            vec!["0"; episodes],
            "worker exit statuses (139 = SIGSEGV)"
        );
    }
}

#[test]
fn scipy_fmu_info_exits_0() {
    let Some(python) = python_or_skip("scipy_fmu_info_exits_0") else {
        return;
    };
    let fmu = scipy_fmu(&python);
    // `info` has no --python: the venv's interpreter first on PATH, as a user of the venv has it
    let bin = python.parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for extra in [None, Some("--check-binary")] {
        let out = Command::new(env!("CARGO_BIN_EXE_uris"))
            .arg("info")
            .arg(fmu)
            .args(extra)
            .env("PATH", &path)
            .env_remove("PYTHONPATH")
            .output()
            .expect("run the uris binary");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(0),
            "info {extra:?}: {:?}\n{stderr}",
            out.status
        );
        assert!(
            stdout.contains("erf_t") && stdout.contains("rate"),
            "{stdout}"
        );
    }
}
