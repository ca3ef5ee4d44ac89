//! `uris run --isolate`: every FMU instance in a worker process. A segfault, abort, `exit()` or
//! hang of an FMU fails its episode with a clear error; the other episodes and their results are
//! kept. Without isolation, an FMU calling `exit()` no longer ends the master silently.

mod master_support;

use master_support::{demo_fmu, demo_pair, scratch, ssd, uris};

/// Two components; `bad` misbehaves as `fail_status` says after t = 1.2 in episodes whose seed is
/// a multiple of 3 (seeds 5, 6, 7: the second episode).
fn system(dir: &std::path::Path, fail_status: i32) -> std::path::PathBuf {
    let status = fail_status.to_string();
    demo_pair(
        dir,
        "sys.ssd",
        "bad",
        &[
            ("fail_time", "Real", "1.2"),
            ("fail_status", "Integer", &status),
        ],
    )
}

fn run_isolated(fail_status: i32, extra: &[&str], needles: &[&str]) {
    let d = scratch("iso");
    let sys = system(d.path(), fail_status);
    let out = d.path().join("out");
    let mut args = vec![
        "run",
        sys.to_str().unwrap(),
        "--isolate",
        "--seed",
        "5",
        "--episodes",
        "3",
        "--step",
        "0.5",
        "--stop-time",
        "3",
        "--verbosity",
        "quiet",
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let r = uris(&args);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    for n in needles
        .iter()
        .chain(&["uris: error: episode 2:", "2 of 3 episodes completed"])
    {
        assert!(lines[0].contains(n), "{n:?} not in {stderr}");
    }
    // The other two episodes ran to the end and were written.
    for k in [1, 3] {
        let csv = std::fs::read_to_string(out.join(format!("episode_{k}.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 1 + 7, "episode {k}: {csv}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["episodes"].as_array().unwrap().len(), 2);
    assert_eq!(summary["failed"][0]["episode"], 2);
}

#[test]
fn a_segfault_fails_its_episode_only() {
    run_isolated(100, &[], &["killed by signal 11 (SIGSEGV)", "fmi2DoStep"]);
}

#[test]
fn an_abort_fails_its_episode_only() {
    run_isolated(101, &[], &["killed by signal 6 (SIGABRT)"]);
}

#[test]
fn exit_inside_the_fmu_fails_its_episode_only() {
    run_isolated(102, &[], &["exited with status 0"]);
}

#[test]
fn a_hang_is_ended_by_the_timeout() {
    run_isolated(103, &["--fmu-timeout", "1"], &["did not answer within 1 s"]);
}

#[test]
fn isolated_runs_give_the_same_results_as_in_process_ones() {
    let d = scratch("iso-same");
    let sys = system(d.path(), 3);
    let mut outs = Vec::new();
    for iso in [false, true] {
        let out = d.path().join(format!("out{iso}"));
        let mut args = vec![
            "run",
            sys.to_str().unwrap(),
            "--step",
            "0.25",
            "--stop-time",
            "1",
            "-o",
            out.to_str().unwrap(),
        ];
        if iso {
            args.push("--isolate");
        }
        let r = uris(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        outs.push(std::fs::read_to_string(out.join("episode_1.csv")).unwrap());
    }
    assert_eq!(outs[0], outs[1]);
}

#[test]
fn without_isolation_exit_in_the_fmu_is_an_error_not_a_silent_success() {
    let d = scratch("exit");
    demo_fmu(d.path(), "demo");
    let path = d.path().join("exit.ssd");
    std::fs::write(&path, ssd(&[("exit_now", "demo.fmu", &[])], &[])).unwrap();
    let r = uris(&[
        "run",
        path.to_str().unwrap(),
        "--stop-time",
        "1",
        "--step",
        "0.5",
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("exit()") && stderr.contains("--isolate"),
        "{stderr}"
    );
}

/// An FMU that segfaults in `fmi2FreeInstance` after a whole run: the results and summary.json
/// are written and flushed before any instance is freed; under `--isolate` the crashed worker
/// is reported and the run still succeeds.
fn crash_in_free(isolate: bool) -> (std::process::Output, std::path::PathBuf, tempfile::TempDir) {
    let d = scratch("free-crash");
    let sys = demo_pair(
        d.path(),
        "sys.ssd",
        "bad",
        &[("fail_status", "Integer", "104")],
    );
    let out = d.path().join("out");
    let mut args = vec![
        "run",
        sys.to_str().unwrap(),
        "--step",
        "0.5",
        "--stop-time",
        "5",
        "-o",
        out.to_str().unwrap(),
    ];
    if isolate {
        args.push("--isolate");
    }
    let r = uris(&args);
    (r, out, d)
}

fn assert_whole(out: &std::path::Path) {
    let csv = std::fs::read_to_string(out.join("episode_1.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 11, "{csv}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["episodes"].as_array().unwrap().len(), 1);
}

#[test]
fn a_crash_in_free_instance_loses_no_result() {
    let (r, out, _d) = crash_in_free(false);
    // The process dies in fmi2FreeInstance (SIGSEGV), after everything was written.
    assert!(!r.status.success());
    assert_whole(&out);
}

#[test]
fn an_isolated_crash_in_free_instance_is_reported() {
    let (r, out, _d) = crash_in_free(true);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(
        stderr.contains("fmi2FreeInstance") && stderr.contains("SIGSEGV"),
        "{stderr}"
    );
    assert_whole(&out);
}
