//! Model Exchange FMUs run by the master with its own integrator (`--interface me`, `--solver`):
//! the bouncing ball of `tests/data/ball_fmu.c` (ME only) against its closed-form bounce times,
//! time events, step events, a discrete input, terminateSimulation, ME inside an `.ssd`, and the
//! bad-input cases.

mod csv_support;

use csv_support::CsvTable;

mod master_support;

use std::path::Path;

use master_support::{
    ball_fmu, ball_fmu_with, ball_model_description, bounce_times, check_fails, demo_fmu, scratch,
    ssd, uris,
};

const G: f64 = 9.81;
const E: f64 = 0.8;

/// Runs `uris run <fmu> args… -o <dir>/out`, asserts success; returns the CSV, the summary
/// and stdout.
fn run(dir: &Path, fmu: &Path, args: &[&str]) -> (CsvTable, serde_json::Value, String) {
    let out = dir.join("out");
    let mut all = vec!["run", fmu.to_str().unwrap()];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", out.to_str().unwrap()]);
    let r = uris(&all);
    let stdout = String::from_utf8_lossy(&r.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "uris {all:?}\n{stdout}\n{stderr}");
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (CsvTable::read(&out.join("episode_1.csv")), summary, stdout)
}

/// Each recorded bounce time against the closed form; returns the largest error.
fn check_bounces(csv: &CsvTable, tol: f64) -> f64 {
    let got: Vec<f64> = csv
        .changes("ball.last_bounce_time")
        .into_iter()
        .filter(|t| *t >= 0.0)
        .collect();
    let stop = *csv.col("time").last().unwrap();
    let want: Vec<f64> = bounce_times(1.0, G, E, 200)
        .into_iter()
        .filter(|t| *t <= stop)
        .collect();
    assert_eq!(got.len(), want.len(), "bounces: got {got:?}, want {want:?}");
    assert_eq!(
        *csv.col("ball.bounces").last().unwrap() as usize,
        want.len()
    );
    let mut worst: f64 = 0.0;
    for (k, (a, b)) in got.iter().zip(&want).enumerate() {
        assert!(
            (a - b).abs() <= tol,
            "bounce {}: {a} s, closed form {b} s (error {:.3e})",
            k + 1,
            a - b
        );
        worst = worst.max((a - b).abs());
    }
    // never below the floor by more than the event tolerance
    assert!(csv.col("ball.h").iter().all(|h| *h >= -1e-9));
    worst
}

#[test]
fn dopri5_bounce_times_match_the_closed_form_to_1e_6_s() {
    let d = scratch("ball-dopri5");
    let fmu = ball_fmu(d.path());
    let (csv, summary, stdout) = run(
        d.path(),
        &fmu,
        &["--interface", "me", "--solver", "dopri5", "--step", "0.1"],
    );
    let worst = check_bounces(&csv, 1e-6);
    eprintln!("dopri5: largest bounce time error {worst:.3e} s");
    assert!(
        worst < 1e-9,
        "dopri5 integrates the parabola exactly: {worst:e}"
    );
    assert!(
        stdout.contains("component ball: Model Exchange, dopri5 rtol 1e-6 atol rtol·nominal"),
        "{stdout}"
    );
    let me = &summary["model_exchange"][0];
    assert_eq!(me["component"], "ball");
    assert_eq!(me["solver"]["method"], "dopri5");
    assert_eq!(me["solver"]["rtol"], 1e-6);
    let st = &summary["episodes"][0]["model_exchange"][0];
    assert_eq!(
        st["state_events"],
        csv.changes("ball.bounces").len() as u64 - 1
    );
    assert_eq!(st["time_events"], 0);
}

#[test]
fn an_me_only_fmu_runs_as_model_exchange_by_default() {
    let d = scratch("ball-default");
    let fmu = ball_fmu(d.path());
    let (csv, summary, _) = run(d.path(), &fmu, &["--step", "0.1"]);
    check_bounces(&csv, 1e-6);
    assert_eq!(summary["model_exchange"][0]["solver"]["method"], "dopri5");
}

#[test]
fn fixed_step_solvers_locate_bounces_on_their_hermite_interpolant() {
    // h(t) is a parabola: RK4 and the cubic Hermite interpolant are exact on it. Euler's
    // height is off by about v·Δt/2, which moves each impact by about Δt/2 and the later
    // ones by the sum: a few milliseconds over 3 s.
    for (solver, tol) in [("rk4", 1e-6), ("euler", 5e-2)] {
        let d = scratch(&format!("ball-{solver}"));
        let fmu = ball_fmu(d.path());
        let (csv, summary, stdout) = run(
            d.path(),
            &fmu,
            &[
                "--interface",
                "me",
                "--solver",
                solver,
                "--solver-step",
                "1e-3",
                "--step",
                "0.1",
            ],
        );
        let worst = check_bounces(&csv, tol);
        eprintln!("{solver} at 1 ms: largest bounce time error {worst:.3e} s");
        if solver == "euler" {
            assert!(worst > 1e-4, "Euler is first order: error {worst:e}");
        }
        assert!(
            stdout.contains(&format!(
                "component ball: Model Exchange, {solver} step 0.001 s"
            )),
            "{stdout}"
        );
        assert_eq!(summary["model_exchange"][0]["solver"]["step"], 1e-3);
    }
}

#[test]
fn time_events_land_exactly_and_interleave_with_state_events() {
    let d = scratch("ball-ticks");
    let fmu = ball_fmu(d.path());
    let (csv, summary, _) = run(
        d.path(),
        &fmu,
        &["--step", "0.1", "--param", "ball.tick_period=0.25"],
    );
    check_bounces(&csv, 1e-6);
    let ticks: Vec<f64> = csv
        .changes("ball.last_tick_time")
        .into_iter()
        .filter(|t| *t >= 0.0)
        .collect();
    let want: Vec<f64> = (1..=12).map(|k| f64::from(k) * 0.25).collect();
    assert_eq!(
        ticks, want,
        "each tick at k·0.25 s exactly, the last one at the stop time"
    );
    assert_eq!(*csv.col("ball.ticks").last().unwrap(), 12.0);
    assert_eq!(
        summary["episodes"][0]["model_exchange"][0]["time_events"],
        12
    );
}

#[test]
fn step_events_start_an_event_iteration() {
    let d = scratch("ball-step-events");
    let fmu = ball_fmu(d.path());
    let (csv, summary, _) = run(
        d.path(),
        &fmu,
        &["--step", "0.1", "--param", "ball.step_event_every=3"],
    );
    check_bounces(&csv, 1e-6);
    let completed = *csv.col("ball.completed_steps").last().unwrap() as u64;
    let events = *csv.col("ball.step_events").last().unwrap() as u64;
    assert!(events > 5, "{events} step events");
    assert_eq!(events, completed / 3, "one event iteration per request");
    assert_eq!(
        summary["episodes"][0]["model_exchange"][0]["step_events"],
        events
    );
}

#[test]
fn a_changed_discrete_input_is_set_in_event_mode() {
    // The ball refuses fmi2SetInteger of `level` in Continuous-Time Mode.
    let d = scratch("ball-input");
    let fmu = ball_fmu(d.path());
    let input = d.path().join("level.csv");
    std::fs::write(&input, "time,level\n0,0\n1,5\n2,7\n").unwrap();
    let (csv, summary, _) = run(
        d.path(),
        &fmu,
        &["--step", "0.1", "--input", input.to_str().unwrap()],
    );
    check_bounces(&csv, 1e-6);
    let t = csv.col("time");
    let level = csv.col("ball.level_out");
    // the value in force at a step's start drives the step; a row is the step's end
    for (t, l) in t.iter().zip(&level) {
        let start = t - 0.1;
        let want = if start < 1.0 - 1e-9 {
            0.0
        } else if start < 2.0 - 1e-9 {
            5.0
        } else {
            7.0
        };
        assert_eq!(*l, want, "level_out at t = {t}");
    }
    assert_eq!(
        summary["episodes"][0]["model_exchange"][0]["input_events"],
        2
    );
}

#[test]
fn terminate_simulation_ends_the_run_normally_at_the_bounce() {
    let d = scratch("ball-terminate");
    let fmu = ball_fmu_with(d.path(), "ball", &ball_model_description(10.0));
    let (csv, summary, stdout) = run(
        d.path(),
        &fmu,
        &["--step", "0.1", "--param", "ball.max_bounces=5"],
    );
    let t5 = bounce_times(1.0, G, E, 5)[4];
    let ended = &summary["episodes"][0]["ended_by"];
    assert_eq!(ended["component"], "ball");
    let at = ended["time"].as_f64().unwrap();
    assert!(
        (at - t5).abs() <= 1e-6,
        "ended at {at}, fifth bounce at {t5}"
    );
    assert!(
        stdout.contains("episode 1: ended by ball at t = "),
        "{stdout}"
    );
    // rows up to the last complete communication point before the bounce, then the row at
    // the termination time with the state there (as fmpy records it)
    let times = csv.col("time");
    let bounces = csv.col("ball.bounces");
    let n = times.len();
    assert_eq!(times[n - 1], at, "the last row is at the termination time");
    assert_eq!(bounces[n - 1], 5.0);
    let before = times[n - 2];
    assert!(
        before <= t5 && t5 - before < 0.1 + 1e-9,
        "last full row {before}"
    );
    assert_eq!(bounces[n - 2], 4.0);
}

#[test]
fn an_me_component_in_an_ssd_is_wrapped_as_co_simulation() {
    let d = scratch("ball-ssd");
    ball_fmu(d.path());
    demo_fmu(d.path(), "demo");
    let sys = d.path().join("sys.ssd");
    std::fs::write(
        &sys,
        ssd(
            &[("ball", "ball.fmu", &[]), ("follower", "demo.fmu", &[])],
            &[("ball", "h", "follower", "u")],
        ),
    )
    .unwrap();
    for extra in [
        &[][..],
        &["--interface", "me"][..],
        &["--interface", "ball=me"][..],
    ] {
        let mut args = vec!["--step", "0.1", "--stop-time", "3"];
        args.extend_from_slice(extra);
        let (csv, summary, stdout) = run(d.path(), &sys, &args);
        check_bounces(&csv, 1e-6);
        // Gauss-Seidel, ball first: the CS follower sees the ball's height at the step's end
        // (at t0 its input still has its start value)
        assert_eq!(
            csv.col("follower.z")[1..],
            csv.col("ball.h")[1..],
            "{extra:?}"
        );
        assert!(
            stdout.contains("component ball: Model Exchange, dopri5"),
            "{stdout}"
        );
        assert_eq!(summary["model_exchange"].as_array().unwrap().len(), 1);
    }
    check_fails(
        &[
            "run",
            sys.to_str().unwrap(),
            "--interface",
            "follower=me",
            "--verbosity",
            "quiet",
            "-o",
            d.path().join("x").to_str().unwrap(),
        ],
        &["cannot use Model Exchange", "demo.fmu"],
    );
}

#[test]
fn a_co_simulation_run_has_no_model_exchange_entries() {
    let d = scratch("cs-plain");
    let fmu = demo_fmu(d.path(), "demo");
    let (_, summary, stdout) = run(d.path(), &fmu, &[]);
    assert!(summary.get("model_exchange").is_none(), "{summary}");
    assert!(summary["episodes"][0].get("model_exchange").is_none());
    assert!(!stdout.contains("Model Exchange"), "{stdout}");
}

#[test]
fn bad_interface_solver_and_tolerances_are_one_line_errors() {
    let d = scratch("me-bad");
    let cs = demo_fmu(d.path(), "demo");
    let me = ball_fmu(d.path());
    let out = d.path().join("out");
    let o = out.to_str().unwrap();
    // (quiet: the unconnected inputs' warnings would be lines of their own)
    let check_fails = |args: &[&str], needles: &[&str]| {
        let mut all = args.to_vec();
        all.extend_from_slice(&["--verbosity", "quiet"]);
        check_fails(&all, needles);
    };
    let (cs, me) = (cs.to_str().unwrap(), me.to_str().unwrap());
    check_fails(
        &["run", cs, "--interface", "me", "-o", o],
        &["--interface me", "Model Exchange", "demo.fmu"],
    );
    check_fails(
        &["run", cs, "--solver", "rk4", "-o", o],
        &["--solver applies to Model Exchange components"],
    );
    check_fails(
        &["run", cs, "--rtol", "1e-8", "-o", o],
        &["--rtol applies to Model Exchange components"],
    );
    check_fails(
        &["run", me, "--interface", "cs", "-o", o],
        &["no <CoSimulation> interface"],
    );
    check_fails(
        &["run", me, "--interface", "xx", "-o", o],
        &["--interface \"xx\""],
    );
    check_fails(
        &["run", me, "--solver", "cvode", "-o", o],
        &["--solver \"cvode\""],
    );
    check_fails(&["run", me, "--rtol", "0", "-o", o], &["--rtol 0"]);
    check_fails(&["run", me, "--rtol", "2", "-o", o], &["--rtol 2"]);
    check_fails(&["run", me, "--rtol=-1e-6", "-o", o], &["--rtol -1e-6"]);
    check_fails(&["run", me, "--atol", "0", "-o", o], &["--atol 0"]);
    check_fails(&["run", me, "--atol", "NaN", "-o", o], &["--atol NaN"]);
    check_fails(
        &["run", me, "--solver", "rk4", "--solver-step", "0", "-o", o],
        &["--solver-step 0"],
    );
    check_fails(
        &["run", me, "--solver", "euler", "--rtol", "1e-3", "-o", o],
        &["--rtol and --atol apply to the adaptive solver dopri5"],
    );
    check_fails(
        &["run", me, "--solver-step", "1e-3", "-o", o],
        &["--solver-step applies to the fixed-step solvers"],
    );
    check_fails(
        &["run", me, "--interface", "nobody=me", "-o", o],
        &["--interface: unknown component \"nobody\""],
    );
}

#[test]
fn info_and_fuzz_on_an_me_only_fmu() {
    let d = scratch("ball-info");
    let fmu = ball_fmu(d.path());
    let r = uris(&["info", fmu.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{stdout}");
    assert!(stdout.contains("Model Exchange"), "{stdout}");
    assert!(
        !stdout.contains("Co-Simulation   modelIdentifier"),
        "{stdout}"
    );
    check_fails(
        &["fuzz", fmu.to_str().unwrap(), "--calls", "10"],
        &["the fuzzer drives the Co-Simulation interface"],
    );
}
