//! Small truths of the master: where nothing gives a step size or a stop time it chooses as
//! fmpy does and says so; a closed stdout pipe is a quiet exit.

mod master_support;

use master_support::{demo_fmu_with, model_description, scratch, uris};

#[test]
fn without_a_step_size_the_master_uses_fmpys_rule_and_says_so() {
    let d = scratch("defaults");
    let md = model_description(None).replace(
        r#"  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.5"/>
"#,
        "",
    );
    assert!(!md.contains("DefaultExperiment"));
    let fmu = demo_fmu_with(d.path(), "bare", &md);
    let out = d.path().join("out");
    let r = uris(&[
        "run",
        fmu.to_str().unwrap(),
        "--stop-time",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    let notes: Vec<&str> = stderr.lines().filter(|l| l.starts_with("note: ")).collect();
    assert_eq!(notes.len(), 1, "{stderr}");
    assert!(
        notes[0].contains("no step size") && notes[0].contains("0.004 s, fmpy's rule"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 500);
    assert_eq!(summary["step"], 0.004);

    // No stop time either: start + 1 s, said as well.
    let r = uris(&["run", fmu.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(
        stderr.contains("note: no stop time") && stderr.contains("running to 1 s"),
        "{stderr}"
    );
    assert!(stderr.contains("0.002 s, fmpy's rule"), "{stderr}");
}

#[test]
fn a_closed_stdout_pipe_is_a_quiet_exit() {
    // `uris info … | head -0`: the reader is gone before anything is written.
    let d = scratch("pipe");
    let fmu = master_support::demo_fmu(d.path(), "demo");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_uris"))
        .args(["info", fmu.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn a_run_that_would_write_gigabytes_or_take_days_needs_force() {
    let d = scratch("huge");
    let fmu = master_support::demo_fmu(d.path(), "demo");
    let out = d.path().join("out");
    let f = fmu.to_str().unwrap();
    let o = out.to_str().unwrap();
    master_support::check_fails(
        &[
            "run",
            f,
            "--step",
            "1e-6",
            "--stop-time",
            "100000",
            "--verbosity",
            "error",
            "-o",
            o,
        ],
        &["would write about", "GB of CSV", "--decimate", "--force"],
    );
    master_support::check_fails(
        &[
            "run",
            f,
            "--step",
            "1e-9",
            "--stop-time",
            "1000",
            "--decimate",
            "1000000000",
            "--verbosity",
            "error",
            "-o",
            o,
        ],
        &["FMU steps", "takes days", "--force"],
    );
    assert!(!out.join("episode_1.csv").exists(), "nothing was started");
}

#[test]
fn a_bad_logger_environment_from_an_fmu_is_not_used() {
    let d = scratch("env");
    let fmu = master_support::demo_fmu(d.path(), "demo");
    let r = uris(&[
        "run",
        fmu.to_str().unwrap(),
        "--stop-time",
        "1",
        "--param",
        "demo.seed=666",
        "-o",
        d.path().join("out").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{:?}: {stderr}", r.status);
    assert!(stderr.contains("with the right environment"), "{stderr}");
    assert!(!stderr.contains("with a bad environment"), "{stderr}");
}

#[test]
fn non_finite_outputs_are_reported_once_per_variable() {
    let d = scratch("nan");
    let fmu = master_support::demo_fmu(d.path(), "demo");
    // z = u + offset overflows to +inf from the first step on.
    let input = d.path().join("in.csv");
    std::fs::write(&input, "time,u\n0,1.7e308\n").unwrap();
    let r = uris(&[
        "run",
        fmu.to_str().unwrap(),
        "--stop-time",
        "2",
        "--step",
        "0.5",
        "--param",
        "demo.offset=1.7e308",
        "--input",
        input.to_str().unwrap(),
        "-o",
        d.path().join("out").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("demo.z is inf"))
        .collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(
        warnings[0].contains("reported once per variable"),
        "{stderr}"
    );
}

#[test]
fn help_and_usage_errors_are_clap_s_own() {
    let r = uris(&["help", "run"]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
    assert!(String::from_utf8_lossy(&r.stdout).contains("--isolate"));
    let r = uris(&["run", "--no-such-option"]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("exit()"), "{stderr}");
}

/// The library prints nothing: a run's warnings and notes reach the caller's sink (the binary's
/// prints them as the tests above read them), as they happen.
#[test]
fn warnings_and_notes_reach_the_callers_sink() {
    use std::sync::{Arc, Mutex};
    use uris::{Diagnostic, DiagnosticSink, RunConfig, SystemSource};

    let d = scratch("sink");
    let md = model_description(None)
        .replace(
            r#"  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.5"/>
"#,
            "",
        )
        .replace(
            r#"canHandleVariableCommunicationStepSize="true""#,
            r#"canHandleVariableCommunicationStepSize="false" canBeInstantiatedOnlyOncePerProcess="true""#,
        );
    let fmu = demo_fmu_with(d.path(), "once", &md);
    let seen = Arc::new(Mutex::new(Vec::new()));
    let sink = {
        let seen = Arc::clone(&seen);
        DiagnosticSink::new(move |d| seen.lock().unwrap().push(d.clone()))
    };
    let cfg = RunConfig {
        step: Some(0.3),
        episodes: 2,
        jobs: Some(2),
        diagnostics: sink,
        ..RunConfig::new(SystemSource::Path(fmu))
    };
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.episodes.len(), 2);
    let seen = seen.lock().unwrap().clone();
    let note = seen
        .iter()
        .find(|d| matches!(d, Diagnostic::Default(_)))
        .unwrap_or_else(|| panic!("{seen:?}"));
    assert_eq!(note.severity(), uris::algorithm::Severity::Note);
    assert!(note.to_string().contains("running to 1 s"), "{note}");
    assert!(seen.contains(&Diagnostic::OncePerProcess), "{seen:?}");
    let short = seen
        .iter()
        .find(|d| matches!(d, Diagnostic::ShorterLastStep { .. }))
        .unwrap_or_else(|| panic!("{seen:?}"));
    assert!(
        short
            .to_string()
            .starts_with("demo cannot handle variable communication step sizes"),
        "{short}"
    );
    // the notes are in the result (and summary.json) as before
    assert!(r.warnings.iter().any(|w| w.contains("running to 1 s")));
}

/// The FMU log messages the verbosity shows go to the caller's sink instead of stderr.
#[test]
fn fmu_log_messages_reach_the_callers_sink() {
    use std::sync::{Arc, Mutex};
    use uris::import::{FmuLogSink, Verbosity};
    use uris::{RunConfig, SystemSource};

    let d = scratch("fmu-log");
    let fmu = demo_fmu_with(d.path(), "logs", &model_description(None));
    let seen = Arc::new(Mutex::new(Vec::new()));
    let sink = {
        let seen = Arc::clone(&seen);
        FmuLogSink::new(move |m| seen.lock().unwrap().push(m.clone()))
    };
    let cfg = RunConfig {
        verbosity: Verbosity::Info,
        fmu_log: Some(sink),
        ..RunConfig::new(SystemSource::Path(fmu))
    };
    uris::run_system(&cfg).unwrap();
    let seen = seen.lock().unwrap();
    assert!(
        seen.iter().any(|m| m.category == "logAll"
            && m.message
                .starts_with("instantiated with resources at file:///")),
        "{seen:?}"
    );
}
