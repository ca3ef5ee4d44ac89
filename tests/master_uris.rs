//! The URIS system through the packed FMUs (`cargo run --release -- pack` writes them to
//! `target/fmu/`; the project's test command packs before it runs the tests).

use std::path::PathBuf;

use uris::algorithm::{Algorithm, RunConfig, SystemSource};
use uris::import::Verbosity;

fn fmu_dir() -> PathBuf {
    let dir = uris::pack::default_out_dir();
    for id in ["uris_vehicle", "uris_controller"] {
        let f = dir.join(format!("{id}.fmu"));
        assert!(
            f.is_file(),
            "{} is missing: run `cargo run --release -- pack` first",
            f.display()
        );
    }
    dir
}

fn config(steps: u64, seed: i32) -> RunConfig {
    RunConfig {
        system: SystemSource::DefaultUris,
        fmu_dirs: vec![fmu_dir()],
        start_time: Some(0.0),
        stop_time: Some(steps as f64),
        step: Some(1.0),
        seed: Some(seed),
        keep_series: true,
        verbosity: Verbosity::Error,
        ..RunConfig::default()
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
    let learners: Vec<&str> = e.summary.learners.keys().map(String::as_str).collect();
    assert_eq!(
        learners,
        [
            "controller.oa_h",
            "controller.oa_v",
            "controller.tf_h",
            "controller.tf_v"
        ]
    );
    for (name, l) in &e.summary.learners {
        assert!(
            (0.0..=1.0).contains(&l.null_q) && (0.0..=1.0).contains(&l.active_share),
            "{name}: {l:?}"
        );
        assert!(l.avg_reward <= 0.0, "{name}: rewards are never positive");
        assert!(l.active_steps <= 300);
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
    let pairs = [
        ("u", "u_setpoint"),
        ("w", "w_setpoint"),
        ("r", "r_setpoint"),
    ];
    cfg.variables = Some(
        pairs
            .iter()
            .flat_map(|(_, v)| [format!("controller.{v}"), format!("vehicle.{v}")])
            .collect(),
    );
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.order, ["controller", "vehicle"]);
    for (_, v) in pairs {
        let sent = column(&r, &format!("controller.{v}"));
        let received = column(&r, &format!("vehicle.{v}"));
        assert_eq!(sent.len(), 301);
        assert_eq!(sent[1..], received[1..], "{v}");
        assert!(sent[1..].iter().any(|&x| x != 0.0), "{v} never moved");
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
    let scenario = uris::pack::workspace_root().join("fmu-vehicle/resources/scenario.json");
    let end = uris::bench::in_process(steps, &scenario).unwrap();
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
    cfg.params = uris::experiment::preset::with_preset(Some("mission"), &[]).unwrap();
    let r = uris::run_system(&cfg).unwrap();
    let scenario = uris::pack::workspace_root().join("fmu-vehicle/resources/scenario.json");
    let mission = fmu_controller::presets::MISSION.config().unwrap();
    let end = uris::bench::in_process_with(steps, &scenario, mission).unwrap();
    let fmi = [
        column(&r, "vehicle.x"),
        column(&r, "vehicle.y"),
        column(&r, "vehicle.z"),
    ]
    .map(|s| *s.last().unwrap());
    assert_eq!(fmi.map(f64::to_bits), end.map(f64::to_bits));
    // The paper's controller goes elsewhere, and the reflex of the mission preset acts.
    let paper = uris::bench::in_process(steps, &scenario).unwrap();
    assert_ne!(paper, end);
    let reflex = column(&r, "controller.cl_guard_h");
    assert!(reflex.iter().any(|&c| c > 0.0), "the reflex never acted");
    assert!(reflex.iter().all(|&c| (0.0..=1.0).contains(&c)));
}

#[test]
fn jacobi_and_the_other_coordinators_run() {
    let mut cfg = config(100, 1);
    cfg.algorithm = Algorithm::Jacobi;
    cfg.coordination = Some(1);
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
    cfg.coordination = Some(2);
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

#[test]
fn the_mission_and_bench_commands_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mission");
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_uris"))
        .args([
            "mission",
            "--no-pack",
            "--stop-time",
            "600",
            "--window",
            "100",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(stdout.contains("last 100 steps:"), "{stdout}");
    assert!(out.join("episode_1.csv").is_file() && out.join("q_tables.qtab").is_file());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 600);
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_uris"))
        .args([
            "bench",
            "--steps",
            "500",
            "--episodes",
            "2",
            "--repeat",
            "1",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        stdout.contains("1 episode of 500 steps") && stdout.contains("(bit-identical)"),
        "{stdout}"
    );
}
