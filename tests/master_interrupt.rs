//! Ctrl-C (SIGINT) and SIGTERM: the run stops at its next step, its CSVs have whole rows,
//! summary.json says `interrupted` and what was done, one line says so, and the exit status is
//! 130.

mod master_support;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use master_support::scratch;

/// Starts `uris ARGS`, waits until `ready` holds (at most 60 s), sends `signal`, and returns the
/// exit status and stderr.
fn interrupt(args: &[&str], ready: &dyn Fn() -> bool, signal: &str) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_uris"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !ready() {
        assert!(t0.elapsed() < Duration::from_secs(60), "never ready");
        assert!(
            child.try_wait().unwrap().is_none(),
            "ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn check_run(signal: &str) {
    let d = scratch("interrupt");
    let out = d.path().join("out");
    let csv = out.join("episode_1.csv");
    let ready = || std::fs::metadata(&csv).is_ok_and(|m| m.len() > 100_000);
    let (code, stderr) = interrupt(
        &[
            "run",
            "--episodes",
            "2",
            "--stop-time",
            "1000000",
            "--force",
            "-o",
            out.to_str().unwrap(),
        ],
        &ready,
        signal,
    );
    assert_eq!(code, Some(130), "{stderr}");
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| !l.starts_with("warning"))
        .collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].starts_with("uris: interrupted:"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["interrupted"], true, "{summary}");
    let episodes = summary["episodes"].as_array().unwrap();
    assert!(!episodes.is_empty());
    for e in episodes {
        let steps = e["interrupted_after"].as_u64().expect("steps done");
        let text =
            std::fs::read_to_string(out.join(format!("episode_{}.csv", e["episode"]))).unwrap();
        let mut rows = text.lines();
        let fields = rows.next().unwrap().split(',').count();
        let mut n = 0;
        for row in rows {
            assert_eq!(row.split(',').count(), fields, "a cut row: {row}");
            n += 1;
        }
        // The initial row and one per step done.
        assert_eq!(n, steps + 1);
    }
}

#[test]
fn ctrl_c_stops_a_run_with_whole_results() {
    check_run("-INT");
}

#[test]
fn sigterm_stops_a_run_with_whole_results() {
    check_run("-TERM");
}

#[test]
fn ctrl_c_stops_an_experiment_with_one_line() {
    let d = scratch("interrupt-exp");
    let out = d.path().join("exp");
    let tables = out.join("q_tables");
    let started = Instant::now();
    let ready = || started.elapsed() > Duration::from_millis(1500);
    let (code, stderr) = interrupt(
        &["experiment", "--output", out.to_str().unwrap()],
        &ready,
        "-INT",
    );
    assert_eq!(code, Some(130), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("uris:")).collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].starts_with("uris: interrupted:"), "{stderr}");
    assert!(!out.join("table3.md").exists());
    // No empty q_tables directory is left behind.
    assert!(
        !tables.exists() || std::fs::read_dir(&tables).unwrap().next().is_some(),
        "an empty q_tables/"
    );
}
