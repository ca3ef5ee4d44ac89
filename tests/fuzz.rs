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
