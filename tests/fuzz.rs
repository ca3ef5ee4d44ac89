//! The call-sequence fuzzer (`uris fuzz`, `uris::fuzz`): both URIS FMUs answer 20,000 random
//! FMI 2.0 calls as the standard's state machines say (the long run is a documented command);
//! and the fuzzer does find the defects of an FMU that checks nothing.

mod master_support;
mod uris_fmus;

use std::path::PathBuf;

use master_support::{demo_fmu, scratch, uris};
use uris::fuzz::{fuzz, FindingKind, FuzzOptions};
use uris::import::Fmu;

fn packed(name: &str) -> PathBuf {
    uris_fmus::dir().join(name)
}

fn clean_run(name: &str, seed: u64) {
    let fmu = Fmu::open(packed(name)).unwrap();
    let report = fuzz(
        &fmu,
        &FuzzOptions {
            calls: 20_000,
            seed,
            ..FuzzOptions::default()
        },
    )
    .unwrap();
    assert!(report.findings.is_empty(), "{}", report.text());
    assert!(report.calls >= 20_000);
    // The sequences get deep: steps, restored states and (ME) integrator steps succeed.
    let ok = |f: &str| report.per_function.get(f).map_or(0, |s| s.ok);
    assert!(ok("fmi2ExitInitializationMode") > 50, "{}", report.text());
    assert!(ok("fmi2SetFMUstate") > 50, "{}", report.text());
    assert!(ok("fmi2DeSerializeFMUstate") > 50, "{}", report.text());
    if report.interfaces.len() == 2 {
        assert!(ok("fmi2CompletedIntegratorStep") > 20, "{}", report.text());
        assert!(ok("fmi2NewDiscreteStates") > 20, "{}", report.text());
    }
    assert!(ok("fmi2DoStep") > 100, "{}", report.text());
}

#[test]
fn the_vehicle_answers_20000_random_calls_as_the_standard_says() {
    clean_run("uris_vehicle.fmu", 1);
}

#[test]
fn the_controller_answers_20000_random_calls_as_the_standard_says() {
    clean_run("uris_controller.fmu", 2);
}

#[test]
fn the_fuzzer_finds_the_defects_of_an_fmu_that_checks_nothing() {
    // The demo FMU of the master's tests accepts any call in any state.
    let dir = scratch("fuzz");
    let path = demo_fmu(dir.path(), "demo");
    let out = uris(&[
        "fuzz",
        path.to_str().unwrap(),
        "--calls",
        "3000",
        "--no-hostile-pointers",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(stderr.contains("findings in"), "{stderr}");
    assert!(stdout.contains("IllegalAccepted"), "{stdout}");
    // The same through the library, with the kinds.
    let fmu = Fmu::open(&path).unwrap();
    let report = fuzz(
        &fmu,
        &FuzzOptions {
            calls: 3000,
            hostile_pointers: false,
            ..FuzzOptions::default()
        },
    )
    .unwrap();
    assert!(
        report
            .findings
            .iter()
            .any(|f| f.kind == FindingKind::IllegalAccepted && f.function == "fmi2DoStep"),
        "{}",
        report.text()
    );
}

#[test]
fn fuzz_cli_bad_arguments_are_one_line() {
    master_support::check_fails(&["fuzz", "no/such.fmu"], &["no/such.fmu"]);
    let dir = scratch("fuzz-cli");
    let path = demo_fmu(dir.path(), "demo");
    master_support::check_fails(
        &["fuzz", path.to_str().unwrap(), "--call-timeout", "0"],
        &["--call-timeout must be positive"],
    );
}

/// The modelDescription.xml of `tests/data/fuzz_fmu.c`.
const FUZZ_MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="fuzzme" guid="{fuzz-0000-0001}" generationTool="hand" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="fuzzme"/>
  <CoSimulation modelIdentifier="fuzzme" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="p" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="0" causality="output" variability="discrete"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/><Unknown index="4"/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"#;

/// `tests/data/fuzz_fmu.c` built with `defines` and packed as `dir/<name>.fmu`.
fn fuzz_fmu(dir: &std::path::Path, name: &str, defines: &[&str]) -> PathBuf {
    let so = dir.join(format!("{name}.so"));
    let mut flags: Vec<&str> = defines.to_vec();
    flags.push("-lm");
    master_support::compile_source("fuzz_fmu.c", &so, &flags);
    let path = dir.join(format!("{name}.fmu"));
    master_support::write_zip(
        &path,
        &[
            master_support::Entry::File("modelDescription.xml", FUZZ_MD.as_bytes().to_vec()),
            master_support::Entry::File("binaries/linux64/fuzzme.so", std::fs::read(&so).unwrap()),
        ],
    );
    path
}

fn fuzz_cli(path: &std::path::Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let mut args = vec!["fuzz", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = uris(&args);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_correct_fmu_without_states_gives_no_findings_and_the_open_cases_apart() {
    // SetTime in Event Mode (no states), GetXxxStatus answering Discard, EnterInitializationMode
    // after Reset without SetupExperiment, blank names, stop < start: none is a finding.
    let dir = scratch("fuzz-strict");
    let path = fuzz_fmu(dir.path(), "strict", &[]);
    let (code, stdout, stderr) = fuzz_cli(&path, &["--calls", "6000"]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("no findings"), "{stdout}");
    assert!(stdout.contains("the standard leaves this open"), "{stdout}");
    assert!(
        stdout.contains("fmi2Instantiate: a blank instanceName"),
        "{stdout}"
    );
    // fmi2Instantiate is counted: one per instance and the five bad calls.
    let fmu = Fmu::open(&path).unwrap();
    let report = fuzz(
        &fmu,
        &FuzzOptions {
            calls: 6000,
            ..FuzzOptions::default()
        },
    )
    .unwrap();
    assert!(report.findings.is_empty(), "{}", report.text());
    let inst = report.per_function["fmi2Instantiate"];
    assert_eq!(inst.calls, report.instances + 5, "{}", report.text());
    // OK: the instances, and the blank names this FMU takes (open, not findings).
    assert!(inst.ok >= report.instances, "{}", report.text());
    assert!(
        report.per_function["fmi2SetTime"].ok > 20,
        "{}",
        report.text()
    );
    assert!(
        report.per_function["fmi2GetStatus"].discard > 0,
        "{}",
        report.text()
    );
}

#[test]
fn fixed_internal_steps_are_not_taken_for_a_hang() {
    // Before: fmi2DoStep(t, 1e300) without a stop time, and the watchdog's exit(3).
    let dir = scratch("fuzz-fixed");
    let path = fuzz_fmu(dir.path(), "fixed", &["-DFIXED_STEPS"]);
    let (code, stdout, stderr) = fuzz_cli(&path, &["--calls", "4000", "--call-timeout", "2"]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("no findings"), "{stdout}");
}

#[test]
fn a_crash_is_a_finding_with_its_minimized_calls_and_the_campaign_goes_on() {
    let dir = scratch("fuzz-crash");
    let path = fuzz_fmu(dir.path(), "crash", &["-DCRASH_GET_REAL"]);
    let (code, stdout, stderr) = fuzz_cli(&path, &["--calls", "3000"]);
    assert_eq!(code, Some(1), "{stdout}\n{stderr}");
    assert!(stderr.contains("findings in"), "{stderr}");
    assert!(stdout.contains("Crash in fmi2GetReal"), "{stdout}");
    assert!(stdout.contains("SIGSEGV"), "{stdout}");
    assert!(stdout.contains("minimized to"), "{stdout}");
    assert!(stdout.contains("fmi2DoStep"), "{stdout}");
    // The campaign went on past the first crash: the calls asked for were made.
    let calls: u64 = stdout.split_whitespace().next().unwrap().parse().unwrap();
    assert!(calls >= 3000, "{stdout}");
}

#[test]
fn a_hang_is_a_finding_and_the_campaign_goes_on() {
    let dir = scratch("fuzz-hang");
    let path = fuzz_fmu(dir.path(), "hang", &["-DHANG_TERMINATE"]);
    let (code, stdout, stderr) = fuzz_cli(&path, &["--calls", "1500", "--call-timeout", "0.2"]);
    assert_eq!(code, Some(1), "{stdout}\n{stderr}");
    assert!(stdout.contains("Hang in fmi2Terminate"), "{stdout}");
    let calls: u64 = stdout.split_whitespace().next().unwrap().parse().unwrap();
    assert!(calls >= 1500, "{stdout}");
}

#[test]
fn a_write_past_the_buffer_and_a_refused_legal_call_name_their_clauses() {
    let dir = scratch("fuzz-clauses");
    let path = fuzz_fmu(dir.path(), "overflow", &["-DOVERFLOW"]);
    let (code, stdout, _) = fuzz_cli(&path, &["--calls", "2000"]);
    assert_eq!(code, Some(1), "{stdout}");
    assert!(stdout.contains("WritePastEnd in fmi2GetReal"), "{stdout}");
    assert!(stdout.contains("breaks FMI 2.0.5 §2.1.7"), "{stdout}");
    let path = fuzz_fmu(dir.path(), "noder", &["-DNO_DERIVATIVES_IN_INIT"]);
    let (code, stdout, _) = fuzz_cli(&path, &["--calls", "4000"]);
    assert_eq!(code, Some(1), "{stdout}");
    assert!(
        stdout.contains("LegalRefused in fmi2GetDerivatives (state Initialization)"),
        "{stdout}"
    );
    assert!(stdout.contains("breaks FMI 2.0.5 §3.2.3"), "{stdout}");
}

#[test]
fn hostile_pointers_are_opt_in_and_their_crashes_are_reported() {
    // The demo FMU frees whatever FMU state it is handed: a freed one is a double free.
    let dir = scratch("fuzz-hostile");
    let path = demo_fmu(dir.path(), "demo");
    let (code, stdout, stderr) = fuzz_cli(&path, &["--calls", "3000", "--hostile-pointers"]);
    assert_eq!(code, Some(1), "{stdout}\n{stderr}");
    assert!(stdout.contains("calls on"), "{stdout}");
    assert!(stderr.contains("findings in"), "{stderr}");
}
