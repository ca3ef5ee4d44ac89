//! The master on systems of the demo C FMU: data flow of Gauss-Seidel and Jacobi, the order
//! derived from connections, communication points and the exact stop time, parameters, seeds
//! of parallel episodes, recording options, the logger and the importer API.

mod master_support;

use master_support::*;
use uris::algorithm::{Algorithm, RunConfig, SystemSource};
use uris::import::{Fmu, InstanceOptions, Verbosity};
use uris::system::ParamOverride;

/// Writes the demo FMU and an ssd where `b` is declared before `a` but fed by it.
fn chain(dir: &std::path::Path) -> std::path::PathBuf {
    demo_fmu(dir, "demo");
    let path = dir.join("chain.ssd");
    std::fs::write(
        &path,
        ssd(
            &[
                ("b", "demo.fmu", &[("offset", "Real", "100")]),
                ("a", "demo.fmu", &[]),
            ],
            &[("a", "y", "b", "u")],
        ),
    )
    .unwrap();
    path
}

fn config(system: &std::path::Path, algorithm: Algorithm) -> RunConfig {
    RunConfig {
        start_time: Some(0.0),
        stop_time: Some(1.2),
        step: Some(0.5),
        algorithm,
        keep_series: true,
        verbosity: Verbosity::Error,
        ..RunConfig::new(SystemSource::Path(system.to_owned()))
    }
}

fn column<'a>(r: &'a uris::RunResult, e: usize, name: &str) -> &'a [f64] {
    let i = r
        .columns
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", r.columns));
    &r.episodes[e].series[i]
}

#[test]
fn gauss_seidel_feeds_the_new_outputs_and_jacobi_the_old_ones() {
    let d = scratch("sys");
    let sys = chain(d.path());
    let gs = uris::run_system(&config(&sys, Algorithm::GaussSeidel)).unwrap();
    assert_eq!(
        gs.order,
        ["a", "b"],
        "a feeds b, so a steps first although b is declared first"
    );
    assert!(gs.delayed_connections.is_empty());
    // communication points t0 + n·h, the last one exactly the stop time
    assert_eq!(gs.episodes[0].times, [0.0, 0.5, 1.0, 1.2]);
    assert_eq!(gs.steps, 3);
    let y = column(&gs, 0, "a.y");
    assert_eq!(y[..3], [0.0, 0.5, 1.0]);
    assert!((y[3] - 1.2).abs() < 1e-15);
    // b.z = u + 100, u = a.y after a's step (Gauss-Seidel): a.y at the end of the same step
    let z = column(&gs, 0, "b.z");
    assert_eq!(z[..3], [100.0, 100.5, 101.0]);
    assert!((z[3] - 101.2).abs() < 1e-12);

    let jac = uris::run_system(&config(&sys, Algorithm::Jacobi)).unwrap();
    // Jacobi has no order, and every connection carries the outputs of the step before
    assert!(jac.order.is_empty());
    assert_eq!(jac.delayed_connections, ["a.y -> b.u"]);
    assert!(
        jac.summary_text().contains("(Jacobi)"),
        "{}",
        jac.summary_text()
    );
    // Jacobi: u = a.y at the start of the step
    assert_eq!(column(&jac, 0, "b.z"), [100.0, 100.0, 100.5, 101.0]);
    assert_eq!(column(&jac, 0, "a.count"), [0.0, 1.0, 2.0, 3.0]);
    assert_eq!(column(&jac, 0, "b.odd"), [0.0, 1.0, 0.0, 1.0]);
    let s = &jac.episodes[0].summary;
    assert_eq!(s.integers_final["a.count"], 3);
    assert_eq!(s.booleans_true_share["b.odd"], 2.0 / 3.0);
    assert_eq!(s.steps, 3);
}

#[test]
fn a_cycle_is_broken_at_the_component_declared_first() {
    let d = scratch("sys");
    demo_fmu(d.path(), "demo");
    let path = d.path().join("cycle.ssd");
    std::fs::write(
        &path,
        ssd(
            &[
                ("p", "demo.fmu", &[("offset", "Real", "1")]),
                ("q", "demo.fmu", &[("offset", "Real", "10")]),
            ],
            &[("p", "z", "q", "u"), ("q", "z", "p", "u")],
        ),
    )
    .unwrap();
    let mut cfg = config(&path, Algorithm::GaussSeidel);
    cfg.stop_time = Some(1.5);
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.order, ["p", "q"]);
    assert_eq!(r.delayed_connections, ["q.z -> p.u"]);
    // p.z_{n+1} = q.z_n + 1; q.z_{n+1} = p.z_{n+1} + 10; start: p.z = 1, q.z = 10
    assert_eq!(column(&r, 0, "p.z"), [1.0, 11.0, 22.0, 33.0]);
    assert_eq!(column(&r, 0, "q.z"), [10.0, 21.0, 32.0, 43.0]);
}

#[test]
fn episodes_run_in_parallel_with_distinct_seeds_and_write_results() {
    let d = scratch("sys");
    let sys = chain(d.path());
    let out = d.path().join("out");
    let mut cfg = config(&sys, Algorithm::GaussSeidel);
    cfg.episodes = 3;
    cfg.jobs = Some(3);
    cfg.seed = Some(41);
    cfg.output = Some(out.clone());
    // What an earlier run with more episodes left is removed; other files stay.
    std::fs::create_dir_all(&out).unwrap();
    for stale in ["episode_9.csv", "fmi_calls_9.log", "summary.json"] {
        std::fs::write(out.join(stale), "stale").unwrap();
    }
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("episode_2.csv"), "rewritten").unwrap();
    // ... and said, in one line naming the files this run does not write again
    let said = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let to = said.clone();
    cfg.diagnostics = uris::algorithm::DiagnosticSink::new(move |d| {
        to.lock().unwrap().push((d.severity(), d.to_string()));
    });
    cfg.stop_time = Some(10.0);
    cfg.decimate = 4;
    cfg.variables = Some(vec!["a.seed_out".into(), "b.seed_out".into(), "b.z".into()]);
    cfg.params = vec![ParamOverride {
        component: "b".into(),
        variable: "offset".into(),
        value: "7".into(),
    }];
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.episodes.len(), 3);
    for (k, e) in r.episodes.iter().enumerate() {
        assert_eq!(e.episode, k + 1, "episodes are numbered from 1");
        assert_eq!(e.seed, Some(41 + k as i32));
        // every component with an Integer parameter `seed` gets base + episode
        assert!(
            e.series[0]
                .iter()
                .skip(1)
                .all(|&s| s == f64::from(41 + k as i32)),
            "{:?}",
            e.series[0]
        );
        assert!(e.series[1]
            .iter()
            .skip(1)
            .all(|&s| s == f64::from(41 + k as i32)));
        // decimation: t0, every 4th point, and the last point
        assert_eq!(e.times, [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        // the command-line --param wins over the ssd's offset 100
        assert_eq!(e.series[2][5], 10.0 + 7.0);
        let csv = std::fs::read_to_string(out.join(format!("episode_{}.csv", k + 1))).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "time,a.seed_out,b.seed_out,b.z");
        assert_eq!(lines.len(), 1 + 6);
        assert_eq!(lines[6], format!("10,{s},{s},17", s = 41 + k));
    }
    assert!(!out.join("episode_9.csv").exists() && !out.join("fmi_calls_9.log").exists());
    let said = said.lock().unwrap();
    let removed: Vec<&(uris::algorithm::Severity, String)> = said
        .iter()
        .filter(|(_, m)| m.starts_with("removed"))
        .collect();
    assert_eq!(removed.len(), 1, "{said:?}");
    assert_eq!(removed[0].0, uris::algorithm::Severity::Note);
    assert_eq!(
        removed[0].1,
        format!(
            "removed 2 files of an earlier run in {} that this run does not rewrite (episode_9.csv, fmi_calls_9.log)",
            out.display()
        )
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 20);
    assert_eq!(summary["order"], serde_json::json!(["a", "b"]));
    assert_eq!(summary["episodes"][2]["seed"], 43);
    assert_eq!(
        summary["episodes"][1]["summary"]["integers_final"]["a.count"],
        20
    );
    assert_eq!(summary["mean"]["episodes"], 3);
    assert_eq!(
        summary["mean"]["integers_final"]["b.seed_out"], 42.0,
        "mean of 41, 42, 43"
    );
    assert_eq!(summary["mean"]["booleans_true_share"]["a.odd"], 0.5);
    assert!(r.summary_text().contains("mean over 3 episodes:"));
}

#[test]
fn cli_run_prints_a_summary_and_logs_fmi_calls() {
    let d = scratch("sys");
    let sys = chain(d.path());
    let out = d.path().join("out");
    let r = uris(&[
        "run",
        sys.to_str().unwrap(),
        "--stop-time",
        "2",
        "--step",
        "0.5",
        "--log-fmi-calls",
        "--verbosity",
        "info",
        "-o",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{stderr}");
    assert!(
        stdout.contains("1 episode(s) x 4 steps of 0.5 s (Gauss-Seidel: a, b)"),
        "{stdout}"
    );
    assert!(stdout.contains("b.count = 4"), "{stdout}");
    // the FMU's printf-style message, formatted by the C shim; the URI is percent-encoded
    assert!(
        stderr.contains("[a] info logAll: instantiated with resources at file:///"),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: input a.u is not connected"),
        "{stderr}"
    );
    let calls = std::fs::read_to_string(out.join("fmi_calls_1.log")).unwrap();
    assert!(
        calls.contains(
            "[a] fmi2DoStep(currentCommunicationPoint=1.5, communicationStepSize=0.5) -> OK"
        ),
        "{calls}"
    );
    assert!(
        calls.contains("[b] fmi2SetReal(vr=[0], value=[2.0]) -> OK"),
        "{calls}"
    );
    assert!(calls.contains("[b] fmi2FreeInstance()"));
    assert!(calls.starts_with("[b] fmi2Instantiate(instanceName=\"b\", fmuType=fmi2CoSimulation, guid=\"{d3m0-0000-0001}\""), "{calls}");
    let csv = std::fs::read_to_string(out.join("episode_1.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "time,b.y,b.z,b.count,b.seed_out,b.odd,a.y,a.z,a.count,a.seed_out,a.odd"
    );
    assert_eq!(csv.lines().count(), 1 + 5);
}

#[test]
fn cli_info_lists_capabilities_and_variables() {
    let d = scratch("sys");
    let f = demo_fmu(d.path(), "demo");
    let r = uris(&["info", f.to_str().unwrap()]);
    let s = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success());
    for needle in [
        "model name      demo",
        "GUID            {d3m0-0000-0001}",
        "canGetAndSetFMUstate = true",
        "11 variables",
        "fail_time",
        "logAll, logError",
    ] {
        assert!(s.contains(needle), "{needle:?} not in {s}");
    }
    assert!(
        s.lines()
            .any(|l| l.starts_with("seed ") && l.contains("Integer") && l.contains("parameter")),
        "{s}"
    );
}

#[test]
fn instances_share_one_library_and_round_trip_their_state() {
    let d = scratch("sys");
    let fmu = Fmu::open(demo_fmu(d.path(), "demo")).unwrap();
    assert!(fmu.unpacked_dir().join("resources/readme.txt").is_file());
    let mut a = fmu.instantiate("a", InstanceOptions::default()).unwrap();
    let mut b = fmu.instantiate("b", InstanceOptions::default()).unwrap();
    for i in [&mut a, &mut b] {
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
    }
    a.set_real(&[0], &[3.0]).unwrap();
    a.do_step(0.0, 1.0, false).unwrap();
    let state = a.get_state().unwrap();
    let bytes = a.serialize_state(&state).unwrap();
    a.do_step(1.0, 1.0, false).unwrap();
    let mut v = [0.0; 2];
    a.get_real(&[1, 2], &mut v).unwrap();
    assert_eq!(v, [2.0, 3.0]);
    let mut n = [0];
    b.get_integer(&[0], &mut n).unwrap();
    assert_eq!(n, [0], "instances are independent");
    a.set_state(&state).unwrap();
    a.get_real(&[1], &mut v[..1]).unwrap();
    assert_eq!(v[0], 1.0);
    let restored = a.deserialize_state(&bytes).unwrap();
    a.do_step(1.0, 1.0, false).unwrap();
    a.set_state(&restored).unwrap();
    a.get_integer(&[0], &mut n).unwrap();
    assert_eq!(n, [1]);
    a.free_state(state).unwrap();
    a.free_state(restored).unwrap();
    // a bad value reference is an error naming the call, not a crash
    let e = a.get_real(&[99], &mut v[..1]).unwrap_err();
    assert_eq!(e.call, "fmi2GetReal");
    assert_eq!(e.instance, "a");
    // length mismatches are caught before the FMU is called
    assert!(a.set_real(&[0, 3], &[1.0]).is_err());
    let mut odd = [false];
    a.get_boolean(&[0], &mut odd).unwrap();
    assert!(odd[0]);
    // instances move to other threads
    let h = std::thread::spawn(move || {
        b.do_step(0.0, 0.5, true).unwrap();
        let mut y = [0.0];
        b.get_real(&[1], &mut y).unwrap();
        y[0]
    });
    assert_eq!(h.join().unwrap(), 0.5);
    a.terminate().unwrap();
}

#[test]
fn systems_load_from_ssp_archives_and_directories() {
    let d = scratch("sys");
    let fmu = std::fs::read(demo_fmu(d.path(), "demo")).unwrap();
    let text = ssd(
        &[("a", "resources/demo.fmu", &[("offset", "Real", "2")])],
        &[],
    );
    let ssp = d.path().join("sys.ssp");
    write_zip(
        &ssp,
        &[
            Entry::File("SystemStructure.ssd", text.clone().into_bytes()),
            Entry::File("resources/demo.fmu", fmu.clone()),
        ],
    );
    let mut cfg = config(&ssp, Algorithm::GaussSeidel);
    cfg.variables = Some(vec!["a.z".into()]);
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.episodes[0].series[0], [2.0; 4]);
    // a directory holding SystemStructure.ssd
    let dir = d.path().join("unpacked");
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    std::fs::write(dir.join("SystemStructure.ssd"), text).unwrap();
    std::fs::write(dir.join("resources/demo.fmu"), fmu).unwrap();
    cfg.system = SystemSource::Path(dir);
    assert_eq!(
        uris::run_system(&cfg).unwrap().episodes[0].series[0],
        [2.0; 4]
    );
    // a source that is not next to the ssd is looked up in --fmu-dir
    let lone = d.path().join("lone.ssd");
    std::fs::write(&lone, ssd(&[("a", "elsewhere/demo.fmu", &[])], &[])).unwrap();
    cfg.system = SystemSource::Path(lone);
    assert!(uris::run_system(&cfg).is_err());
    cfg.fmu_dirs = vec![d.path().to_owned()];
    assert!(uris::run_system(&cfg).is_ok());
}

#[test]
fn an_explicit_order_replaces_the_derived_one() {
    let d = scratch("sys");
    let sys = chain(d.path());
    let mut cfg = config(&sys, Algorithm::GaussSeidel);
    cfg.order = Some(vec!["b".into(), "a".into()]);
    let r = uris::run_system(&cfg).unwrap();
    assert_eq!(r.order, ["b", "a"]);
    assert_eq!(r.delayed_connections, ["a.y -> b.u"]);
    // b now steps first and sees a.y at the start of the step, as under Jacobi
    assert_eq!(column(&r, 0, "b.z"), [100.0, 100.0, 100.5, 101.0]);
    for (order, needle) in [
        (vec!["a"], "missing b"),
        (vec!["a", "a"], "named twice"),
        (vec!["a", "c"], "unknown component \"c\""),
    ] {
        cfg.order = Some(order.into_iter().map(String::from).collect());
        let e = uris::run_system(&cfg).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
}
