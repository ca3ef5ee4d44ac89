//! The URIS system through the packed FMUs (the ones built into `uris-study`, from the current
//! sources).

mod uris_fmus;

use std::sync::Arc;

use fmu_controller::coordination::Coordination;
use uris::algorithm::{Algorithm, RunConfig};
use uris::import::Verbosity;
use uris::section::Figure;
use uris_study::system::{uris_run_config, uris_system};
use uris_study::CoordinationParam;

fn config(steps: u64, seed: i32) -> RunConfig {
    RunConfig {
        start_time: Some(0.0),
        stop_time: Some(steps as f64),
        step: Some(1.0),
        seed: Some(seed),
        keep_series: true,
        verbosity: Verbosity::Error,
        ..uris_run_config(uris_system(), vec![uris_fmus::dir().to_owned()])
    }
}

fn column<'a>(r: &'a uris::RunResult, name: &str) -> &'a [f64] {
    let i = r
        .columns
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &r.episodes[0].series[i]
}

#[test]
fn the_default_system_runs_and_summarises_by_variable_names() {
    let r = uris::run_system(&config(300, 1)).unwrap();
    assert_eq!(r.order, ["controller", "vehicle"]);
    assert_eq!(
        r.delayed_connections.len(),
        11,
        "the 11 sensor connections carry the outputs at t"
    );
    assert!(
        r.warnings.is_empty(),
        "every input is connected: {:?}",
        r.warnings
    );
    let e = &r.episodes[0];
    assert_eq!(e.times.len(), 301);
    assert_eq!(*e.times.last().unwrap(), 300.0);
    let section = e.summary.sections.get("learners").unwrap();
    let learners: Vec<&str> = section.rows.keys().map(String::as_str).collect();
    assert_eq!(
        learners,
        [
            "controller.oa_h",
            "controller.oa_v",
            "controller.tf_h",
            "controller.tf_v"
        ]
    );
    for name in section.rows.keys() {
        let real = |c| match section.figure(name, c) {
            Some(Figure::Real(v)) => v,
            f => panic!("{name}.{c}: {f:?}"),
        };
        assert!(
            (0.0..=1.0).contains(&real("null_q")) && (0.0..=1.0).contains(&real("active_share")),
            "{name}: {:?}",
            section.rows[name]
        );
        assert!(
            real("avg_reward") <= 0.0,
            "{name}: rewards are never positive"
        );
        assert!(matches!(section.figure(name, "active_steps"), Some(Figure::Count(n)) if n <= 300));
    }
    assert!(e.summary.integers_final.contains_key("vehicle.collisions"));
    let seen = e.summary.booleans_true_share["vehicle.target_visible"];
    assert!((0.0..=1.0).contains(&seen));
    // sensors and set-points stay in their ranges (what the vehicle receives: the next test)
    assert!(column(&r, "vehicle.sonar_0")
        .iter()
        .all(|s| (0.0..=6.0 + 1.0).contains(s)));
    assert!(column(&r, "controller.u_setpoint")
        .iter()
        .all(|u| (-1.0..=1.0).contains(u)));
}

#[test]
fn the_vehicle_receives_the_set_points_the_controller_computed_in_the_same_step() {
    // Gauss-Seidel, controller first: before the vehicle steps from t_n, its inputs are the
    // controller's outputs after the controller's step from t_n (recorded at t_n+1).
    let mut cfg = config(300, 3);
    // Every connection from the controller to the vehicle, as the system description has them.
    let system = uris::system::ssd::parse_ssd(uris_study::system::URIS_SYSTEM.ssd, None).unwrap();
    let pairs: Vec<(String, String)> = system
        .connections
        .iter()
        .filter(|c| c.from.component == "controller" && c.to.component == "vehicle")
        .map(|c| (c.from.to_string(), c.to.to_string()))
        .collect();
    assert_eq!(pairs.len(), 3, "{pairs:?}");
    cfg.variables = Some(
        pairs
            .iter()
            .flat_map(|(from, to)| [from.clone(), to.clone()])
            .collect(),
    );
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.order, ["controller", "vehicle"]);
    for (from, to) in &pairs {
        let sent = column(&r, from);
        let received = column(&r, to);
        assert_eq!(sent.len(), 301);
        assert_eq!(sent[1..], received[1..], "{from} -> {to}");
        assert!(sent[1..].iter().any(|&x| x != 0.0), "{from} never moved");
    }
}

#[test]
fn runs_are_reproducible_and_seeds_matter() {
    let a = uris::run_system(&config(200, 7)).unwrap();
    let b = uris::run_system(&config(200, 7)).unwrap();
    let c = uris::run_system(&config(200, 8)).unwrap();
    let bits = |r: &uris::RunResult| -> Vec<u64> {
        r.episodes[0]
            .series
            .iter()
            .flatten()
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b), "same seed, bit-identical trajectories");
    assert_ne!(
        column(&a, "vehicle.sonar_0"),
        column(&c, "vehicle.sonar_0"),
        "another seed, other sensor noise"
    );
}

#[test]
fn the_fmi_path_equals_the_libraries_in_process() {
    let steps = 300;
    let r = uris::run_system(&config(steps, 1)).unwrap();
    let end = uris_study::bench::in_process(steps).unwrap();
    let fmi = [
        column(&r, "vehicle.x"),
        column(&r, "vehicle.y"),
        column(&r, "vehicle.z"),
    ]
    .map(|s| *s.last().unwrap());
    assert_eq!(
        fmi.map(f64::to_bits),
        end.map(f64::to_bits),
        "FMI {fmi:?} vs in-process {end:?}"
    );
}

#[test]
fn the_mission_preset_through_the_fmus_is_the_library_configuration() {
    // `--preset mission` is start values of the controller FMU; the same changes applied to the
    // library's configuration give the same trajectory bit for bit.
    let steps = 3000;
    let mut cfg = config(steps, 1);
    cfg.params = uris_study::experiment::preset::with_preset(Some("mission"), &[]).unwrap();
    let r = uris::run_system(&cfg).unwrap();
    let scenario = fmu_vehicle::Scenario::default_shared();
    let mission = fmu_controller::presets::MISSION.config().unwrap();
    let end = uris_study::bench::in_process_with(steps, scenario, mission).unwrap();
    let fmi = [
        column(&r, "vehicle.x"),
        column(&r, "vehicle.y"),
        column(&r, "vehicle.z"),
    ]
    .map(|s| *s.last().unwrap());
    assert_eq!(fmi.map(f64::to_bits), end.map(f64::to_bits));
    // The paper's controller goes elsewhere, and the reflex of the mission preset acts.
    let paper = uris_study::bench::in_process(steps).unwrap();
    assert_ne!(paper, end);
    let reflex = column(&r, "controller.cl_guard_h");
    assert!(reflex.iter().any(|&c| c > 0.0), "the reflex never acted");
    assert!(reflex.iter().all(|&c| (0.0..=1.0).contains(&c)));
}

#[test]
fn jacobi_and_the_other_coordinators_run() {
    let mut cfg = config(100, 1);
    cfg.algorithm = Algorithm::Jacobi;
    cfg.start_values = vec![Arc::new(CoordinationParam(Coordination::Competitive))];
    let r = uris::run_system(&cfg).unwrap();
    let act = column(&r, "controller.cl_oa_h");
    assert!(
        act.iter().all(|c| *c == 0.0 || *c == 1.0),
        "competitive coordination gives full control or none"
    );
    // Jacobi: the vehicle steps from t_n on the controller's outputs at t_n (a step behind)
    cfg.variables = Some(vec![
        "controller.u_setpoint".into(),
        "vehicle.u_setpoint".into(),
        "controller.cl_oa_h".into(),
    ]);
    let r = uris::run_system(&cfg).unwrap();
    let (sent, received) = (
        column(&r, "controller.u_setpoint"),
        column(&r, "vehicle.u_setpoint"),
    );
    assert_eq!(received[1..], sent[..sent.len() - 1]);
    assert!(
        r.delayed_connections.len() > 3,
        "{:?}",
        r.delayed_connections
    );
    // cooperative coordination blends the behaviors: OA's share is strictly between 0 and 1
    // at some steps, which the competitive coordinator above never gives
    cfg.start_values = vec![Arc::new(CoordinationParam(Coordination::Cooperative))];
    cfg.stop_time = Some(2000.0);
    cfg.episodes = 2;
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.episodes.len(), 2);
    let share = column(&r, "controller.cl_oa_h");
    assert!(
        share.iter().any(|c| *c > 0.0 && *c < 1.0),
        "cooperative coordination never blended"
    );
}

/// `uris` after `cargo install`: a copy of the binary in a directory of its own, run from an
/// empty one with no repository around, runs the mission, the experiment and the benchmark with
/// the FMUs built into it.
#[test]
fn the_mission_experiment_and_bench_commands_run_anywhere() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    let work = dir.path().join("work");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    let uris = bin.join("uris");
    std::fs::copy(env!("CARGO_BIN_EXE_uris"), &uris).unwrap();
    let run = |args: &[&str]| {
        let r = std::process::Command::new(&uris)
            .args(args)
            .current_dir(&work)
            .env_remove("CARGO_TARGET_DIR")
            .env_remove("CARGO")
            .env_remove("CARGO_MANIFEST_DIR")
            .env("PATH", "/usr/bin:/bin")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&r.stdout).into_owned();
        assert!(
            r.status.success(),
            "uris {args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        stdout
    };
    let stdout = run(&["mission", "--stop-time", "600", "--window", "100"]);
    assert!(
        stdout.starts_with(
            "wrote target/fmu/uris_vehicle.fmu\nwrote target/fmu/uris_controller.fmu\n"
        ),
        "{stdout}"
    );
    assert!(stdout.contains("last 100 steps:"), "{stdout}");
    let out = work.join("results/mission");
    assert!(out.join("episode_1.csv").is_file() && out.join("q_tables.qtab").is_file());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 600);
    for (id, bytes) in uris_study::fmus::FMUS {
        let written = std::fs::read(work.join(format!("target/fmu/{id}.fmu"))).unwrap();
        assert!(written == bytes, "{id}.fmu is the built-in archive");
    }
    // --no-pack runs the FMUs already there
    let stdout = run(&[
        "mission",
        "--no-pack",
        "--stop-time",
        "100",
        "--window",
        "10",
    ]);
    assert!(!stdout.contains("wrote"), "{stdout}");

    let stdout = run(&[
        "experiment",
        "--episodes",
        "1",
        "--iterations",
        "300",
        "--window",
        "100",
        "--coordinators",
        "hybrid",
    ]);
    assert!(stdout.contains("results in results/experiment"), "{stdout}");
    assert!(!stdout.contains("wrote target/fmu"), "{stdout}");
    let summary = std::fs::read_to_string(work.join("results/experiment/summary.json")).unwrap();
    assert!(
        summary.contains("\"fmu_dir\": \"built into uris\""),
        "{summary}"
    );
    assert!(work.join("results/experiment/table3.md").is_file());

    let stdout = run(&[
        "bench",
        "--steps",
        "500",
        "--episodes",
        "2",
        "--repeat",
        "1",
    ]);
    assert!(
        stdout.contains("1 episode of 500 steps") && stdout.contains("(bit-identical)"),
        "{stdout}"
    );
}
