//! An FMU that ends the simulation itself (`fmi2DoStep` → `fmi2Discard` with
//! `fmi2GetBooleanStatus(fmi2Terminated)` true) ends the run normally; `fmi2Discard` without it is
//! still an error that says so.

mod master_support;

use master_support::{check_fails, demo_pair, scratch, uris};

fn system(dir: &std::path::Path, params: &[(&str, &str, &str)]) -> std::path::PathBuf {
    demo_pair(dir, "sys.ssd", "ender", params)
}

#[test]
fn an_fmu_that_terminates_ends_the_run_with_its_results() {
    let d = scratch("term");
    let sys = system(d.path(), &[("terminate_after", "Integer", "3")]);
    let out = d.path().join("out");
    let r = uris(&[
        "run",
        sys.to_str().unwrap(),
        "--step",
        "0.5",
        "--stop-time",
        "5",
        "--verbosity",
        "quiet",
        "-o",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout
            .contains("episode 1: ended by ender at t = 1.5 (fmi2Terminated) after 3 of 10 steps"),
        "{stdout}"
    );
    // The rows up to the last complete communication point, t = 0, 0.5, 1, 1.5, and the row
    // fmpy records at fmi2LastSuccessfulTime (here 1.5 again).
    let csv = std::fs::read_to_string(out.join("episode_1.csv")).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times, ["0", "0.5", "1", "1.5", "1.5"], "{csv}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ended = &summary["episodes"][0]["ended_by"];
    assert_eq!(ended["component"], "ender", "{summary}");
    assert_eq!(ended["time"], 1.5);
    assert_eq!(ended["steps"], 3);
}

#[test]
fn discard_without_terminated_is_an_error_that_says_so() {
    let d = scratch("discard");
    let sys = system(
        d.path(),
        &[
            ("fail_time", "Real", "1.2"),
            ("fail_status", "Integer", "2"),
        ],
    );
    check_fails(
        &[
            "run",
            sys.to_str().unwrap(),
            "--step",
            "0.5",
            "--stop-time",
            "3",
            "--verbosity",
            "quiet",
        ],
        &[
            "ender: fmi2DoStep returned fmi2Discard at t = 1",
            "fmi2Terminated is false",
        ],
    );
}

/// An FMU that ends the simulation in the middle of a step: the last row is at its
/// fmi2LastSuccessfulTime with the values there (the count one further), as fmpy records it.
#[test]
fn the_state_at_the_termination_time_is_recorded() {
    let d = scratch("term-mid");
    let sys = system(
        d.path(),
        &[
            ("terminate_after", "Integer", "3"),
            ("fail_status", "Integer", "105"),
        ],
    );
    let out = d.path().join("out");
    let r = uris(&[
        "run",
        sys.to_str().unwrap(),
        "--step",
        "0.5",
        "--stop-time",
        "5",
        "--variables",
        "ender.y,ender.count",
        "--verbosity",
        "quiet",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(out.join("episode_1.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    assert_eq!(last, "1.75,1.75,4", "{csv}");
    assert_eq!(csv.lines().count(), 1 + 5, "{csv}");
}
