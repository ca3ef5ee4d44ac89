//! Regression against the golden results `tests/golden/<name>_out.csv`: the vehicle FMU alone,
//! driven by the fixed input profile `tests/golden/profiles/<name>.csv` through the `uris`
//! master in Co-Simulation (communication step 1 s, seed 1, noise-free sensors), must reproduce
//! every recorded output within [`REL_TOL`]. The path is deterministic, so the tolerance only
//! absorbs the last digits of floating-point rounding; a code change that moves a trajectory by
//! more fails here. Regenerate with `scripts/regen-golden` (see tests/golden/README.md).
//!
//! The vehicle FMU is the one built into `uris-study` (`csv_support::vehicle_fmu`).

mod csv_support;

use csv_support::{repo, vehicle_fmu, CsvTable};

use std::path::PathBuf;

use uris::import::Verbosity;
use uris::system::ParamOverride;
use uris::{RunConfig, SystemSource};

/// |actual − golden| ≤ REL_TOL · max(|golden|, 1), for every column and time.
const REL_TOL: f64 = 1e-9;

/// The first deviation beyond the tolerance: (column, time, actual, golden).
fn first_deviation(
    golden: &CsvTable,
    times: &[f64],
    column: impl Fn(&str) -> Option<Vec<f64>>,
) -> Result<(), String> {
    let gt = golden
        .column("time")
        .ok_or("golden file has no time column")?;
    if gt.len() != times.len() {
        return Err(format!("{} rows, golden has {}", times.len(), gt.len()));
    }
    let close = |a: f64, g: f64| (a - g).abs() <= REL_TOL * g.abs().max(1.0);
    for (k, (&a, &g)) in times.iter().zip(&gt).enumerate() {
        if !close(a, g) {
            return Err(format!("row {k}: time {a}, golden {g}"));
        }
    }
    for name in golden.columns.iter().filter(|c| *c != "time") {
        let want = golden.column(name).unwrap_or_default();
        let got = column(name).ok_or_else(|| format!("no column {name} in the run"))?;
        for (k, (&a, &g)) in got.iter().zip(&want).enumerate() {
            if !close(a, g) {
                return Err(format!(
                    "{name} at t = {}: {a}, golden {g} (difference {:.3e})",
                    gt[k],
                    a - g
                ));
            }
        }
    }
    Ok(())
}

fn profile(name: &str) -> PathBuf {
    repo().join(format!("tests/golden/profiles/{name}.csv"))
}

/// The stop time of a profile: its last row's time.
fn stop_time(name: &str) -> f64 {
    let t = CsvTable::read(&profile(name));
    *t.column("time").expect("time").last().expect("a row")
}

fn config(name: &str, step: f64, decimate: u64) -> RunConfig {
    let param = |variable: &str, value: &str| ParamOverride {
        component: "uris_vehicle".into(),
        variable: variable.into(),
        value: value.into(),
    };
    RunConfig {
        input: Some(profile(name)),
        start_time: Some(0.0),
        stop_time: Some(stop_time(name)),
        step: Some(step),
        seed: Some(1),
        params: vec![param("sonar_noise_sd", "0"), param("camera_noise_rel", "0")],
        decimate,
        keep_series: true,
        verbosity: Verbosity::Error,
        ..RunConfig::new(SystemSource::Path(vehicle_fmu()))
    }
}

/// Runs profile `name` through the master and compares it with its golden result.
fn check(name: &str) {
    let golden = CsvTable::read(&repo().join(format!("tests/golden/{name}_out.csv")));
    let r = uris::run_system(&config(name, 1.0, 1)).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(
        r.system, "uris_vehicle",
        "a bare .fmu is named by its modelIdentifier"
    );
    let ep = &r.episodes[0];
    let column = |n: &str| {
        let i = r
            .columns
            .iter()
            .position(|c| *c == format!("uris_vehicle.{n}"))?;
        Some(ep.series[i].clone())
    };
    if let Err(e) = first_deviation(&golden, &ep.times, column) {
        panic!("{name}: the trajectory moved beyond {REL_TOL:e} relative: {e} (intended? scripts/regen-golden)");
    }
}

#[test]
fn straight_matches_its_golden_result() {
    check("straight");
}

#[test]
fn turn_matches_its_golden_result() {
    check("turn");
}

#[test]
fn dive_matches_its_golden_result() {
    check("dive");
}

#[test]
fn wall_matches_its_golden_result() {
    check("wall");
}

#[test]
fn loop_matches_its_golden_result() {
    check("loop");
}

/// The profiles are what the suite claims: the smooth ones never touch anything, the wall run
/// collides twice (hit, back off, hit again).
#[test]
fn golden_results_have_the_contacts_their_profiles_are_for() {
    let collisions = |name: &str| {
        let t = CsvTable::read(&repo().join(format!("tests/golden/{name}_out.csv")));
        *t.column("collisions")
            .expect("collisions")
            .last()
            .expect("a row")
    };
    for name in ["straight", "turn", "dive", "loop"] {
        assert_eq!(collisions(name), 0.0, "{name}");
    }
    assert_eq!(collisions("wall"), 2.0);
}

/// The comparison is not vacuous: a deviation just beyond the tolerance in one cell fails it.
#[test]
fn a_deviation_beyond_the_tolerance_is_detected() {
    let golden = CsvTable::read(&repo().join("tests/golden/turn_out.csv"));
    let times = golden.column("time").unwrap();
    let same = |n: &str| golden.column(n);
    assert!(first_deviation(&golden, &times, same).is_ok());
    let moved = |n: &str| {
        let mut c = golden.column(n)?;
        if n == "y" {
            c[150] += 2.0 * REL_TOL * c[150].abs().max(1.0);
        }
        Some(c)
    };
    let e = first_deviation(&golden, &times, moved).unwrap_err();
    assert!(e.starts_with("y at t = 150"), "{e}");
}

/// The communication step does not change the trajectory: the RK4 sub-steps of the internal
/// step (0.01 s) are the same whether the master calls every 1 s or every 0.1 s; only the
/// rounding of the sub-step boundaries differs.
#[test]
fn a_tenth_of_the_communication_step_gives_the_same_trajectory() {
    for name in ["straight", "wall"] {
        let fine = uris::run_system(&config(name, 0.1, 10)).unwrap();
        let golden = CsvTable::read(&repo().join(format!("tests/golden/{name}_out.csv")));
        let ep = &fine.episodes[0];
        let gx = golden.column("x").unwrap();
        let gy = golden.column("y").unwrap();
        assert_eq!(ep.times.len(), gx.len(), "{name}: one row per second");
        let col = |n: &str| {
            let i = fine
                .columns
                .iter()
                .position(|c| *c == format!("uris_vehicle.{n}"))
                .unwrap();
            &ep.series[i]
        };
        let dev = col("x")
            .iter()
            .zip(&gx)
            .chain(col("y").iter().zip(&gy))
            .map(|(a, g)| (a - g).abs())
            .fold(0.0, f64::max);
        assert!(
            dev < 1e-9,
            "{name}: position moved by {dev:e} m at a step of 0.1 s"
        );
        assert_eq!(
            col("collisions").last(),
            golden.column("collisions").unwrap().last()
        );
    }
}

/// The documented command line (`scripts/regen-golden`) writes what the library path checks.
#[test]
fn the_command_line_writes_the_golden_result() {
    let out = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_uris"))
        .arg("run")
        .arg(vehicle_fmu())
        .arg("--input")
        .arg(profile("dive"))
        .args([
            "--start-time",
            "0",
            "--stop-time",
            "200",
            "--step",
            "1",
            "--seed",
            "1",
        ])
        .args(["--param", "uris_vehicle.sonar_noise_sd=0"])
        .args(["--param", "uris_vehicle.camera_noise_rel=0"])
        .args(["--verbosity", "error", "--output"])
        .arg(out.path())
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let run = CsvTable::read(&out.path().join("episode_1.csv"));
    let golden = CsvTable::read(&repo().join("tests/golden/dive_out.csv"));
    let times = run.column("time").unwrap();
    first_deviation(&golden, &times, |n| {
        run.column(&format!("uris_vehicle.{n}"))
    })
    .unwrap();
}

/// Bad input files stop the run before anything is instantiated, with a line naming the file.
#[test]
fn bad_input_files_are_errors_naming_the_file_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let run = |text: &str| {
        let p = dir.path().join("p.csv");
        std::fs::write(&p, text).unwrap();
        let cfg = RunConfig {
            input: Some(p),
            stop_time: Some(2.0),
            ..config("straight", 1.0, 1)
        };
        uris::run_system(&cfg).unwrap_err().to_string()
    };
    let e = run("time,x\n0,1\n");
    assert!(
        e.contains("p.csv") && e.contains("\"x\"") && e.contains("not an input"),
        "{e}"
    );
    let e = run("time,no_such_input\n0,1\n");
    assert!(e.contains("no variable \"no_such_input\""), "{e}");
    let e = run("time,u_setpoint\n0,fast\n");
    assert!(e.contains("p.csv:2") && e.contains("not a number"), "{e}");
    let e = run("time,other.u_setpoint\n0,1\n");
    assert!(e.contains("no variable \"other.u_setpoint\""), "{e}");
}

/// In a system of several components the columns are `component.variable`; an input that the
/// system already connects cannot also come from the file.
#[test]
fn an_input_file_cannot_feed_a_connected_input() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.csv");
    std::fs::write(&p, "time,vehicle.u_setpoint\n0,0.5\n").unwrap();
    let cfg = RunConfig {
        fmu_dirs: vec![vehicle_fmu().parent().unwrap().to_owned()],
        input: Some(p),
        stop_time: Some(2.0),
        step: Some(1.0),
        verbosity: Verbosity::Error,
        ..RunConfig::new(uris_study::system::uris_system())
    };
    let e = uris::run_system(&cfg).unwrap_err().to_string();
    assert!(
        e.contains("vehicle.u_setpoint")
            && e.contains("already connected to controller.u_setpoint"),
        "{e}"
    );
}
