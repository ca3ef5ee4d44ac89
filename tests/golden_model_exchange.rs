//! The vehicle FMU's Model Exchange interface integrated by the master (`--interface me`,
//! dopri5 at rtol 1e-8, atol = rtol × nominal: the settings fmpy hands CVode in
//! `tests/python/test_golden.py`) against the Co-Simulation golden results
//! `tests/golden/<name>_out.csv`, with the tolerances that file uses for CVode vs CS:
//! - smooth profiles (straight, turn, dive): position 1e-5 m and heading 1e-5 rad at every
//!   second, sonars 1e-3 m, the same target visibility and collision count;
//! - wall: each contact within one internal step (0.01 s) of CS at a 0.01 s step (and not after
//!   it); positions 1e-5 m before the first contact, 0.05 m after (CS projects the sphere out
//!   of the wall after each RK4 sub-step, ME stops it at the event);
//! - loop (17 set-point changes): position 5e-4 m.
//!
//! The vehicle FMU is the one built into `uris-study` (`csv_support::vehicle_fmu`).

mod csv_support;

use csv_support::{repo, vehicle_fmu, CsvTable};

use uris::import::{Interface, Verbosity};
use uris::integrator::Method;
use uris::system::ParamOverride;
use uris::{InterfaceChoice, RunConfig, SystemSource};

/// One run's recorded series by variable name (without the `uris_vehicle.` prefix).
struct Run {
    times: Vec<f64>,
    columns: Vec<String>,
    series: Vec<Vec<f64>>,
}

impl Run {
    fn col(&self, name: &str) -> &[f64] {
        let full = format!("uris_vehicle.{name}");
        let i = self.columns.iter().position(|c| *c == full).unwrap();
        &self.series[i]
    }
}

fn stop_time(name: &str) -> f64 {
    let t = CsvTable::read(&repo().join(format!("tests/golden/profiles/{name}.csv")));
    *t.col("time").last().unwrap()
}

fn run(name: &str, interface: Interface, step: f64) -> Run {
    let param = |variable: &str, value: &str| ParamOverride {
        component: "uris_vehicle".into(),
        variable: variable.into(),
        value: value.into(),
    };
    let me = interface == Interface::ModelExchange;
    let cfg = RunConfig {
        input: Some(repo().join(format!("tests/golden/profiles/{name}.csv"))),
        start_time: Some(0.0),
        stop_time: Some(stop_time(name)),
        step: Some(step),
        seed: Some(1),
        params: vec![param("sonar_noise_sd", "0"), param("camera_noise_rel", "0")],
        keep_series: true,
        verbosity: Verbosity::Error,
        interface: InterfaceChoice {
            all: Some(interface),
            components: Vec::new(),
        },
        solver: me.then_some(Method::Dopri5),
        rtol: me.then_some(1e-8),
        ..RunConfig::new(SystemSource::Path(vehicle_fmu()))
    };
    let r = uris::run_system(&cfg).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(r.model_exchange.len(), usize::from(me));
    let ep = r.episodes.into_iter().next().unwrap();
    Run {
        times: ep.times,
        columns: r.columns,
        series: ep.series,
    }
}

/// max |a − b| over `names` and the rows where `keep(time)`.
fn max_dev(me: &Run, golden: &CsvTable, names: &[&str], keep: impl Fn(f64) -> bool) -> f64 {
    let gt = golden.col("time");
    assert_eq!(me.times, gt, "the same communication points");
    let mut worst: f64 = 0.0;
    for n in names {
        let g = golden.col(n);
        for ((t, a), b) in gt.iter().zip(me.col(n)).zip(&g) {
            if keep(*t) {
                worst = worst.max((a - b).abs());
            }
        }
    }
    worst
}

fn golden(name: &str) -> CsvTable {
    CsvTable::read(&repo().join(format!("tests/golden/{name}_out.csv")))
}

const POSITION: [&str; 3] = ["x", "y", "z"];

fn check_smooth(name: &str) {
    let g = golden(name);
    assert_eq!(*g.col("collisions").last().unwrap(), 0.0);
    let me = run(name, Interface::ModelExchange, 1.0);
    let pos = max_dev(&me, &g, &POSITION, |_| true);
    let psi = max_dev(&me, &g, &["psi"], |_| true);
    let sonars: Vec<&str> = g
        .columns
        .iter()
        .filter(|c| c.starts_with("sonar_"))
        .map(String::as_str)
        .collect();
    let sonar = max_dev(&me, &g, &sonars, |_| true);
    eprintln!(
        "{name}: max |ME - CS| position {pos:.2e} m, heading {psi:.2e} rad, sonars {sonar:.2e} m"
    );
    assert!(pos <= 1e-5, "{name}: position {pos:e} m");
    assert!(psi <= 1e-5, "{name}: heading {psi:e} rad");
    assert!(sonar <= 1e-3, "{name}: sonars {sonar:e} m");
    assert_eq!(me.col("target_visible"), g.col("target_visible"), "{name}");
    assert_eq!(me.col("collisions"), g.col("collisions"), "{name}");
}

#[test]
fn straight_under_me_follows_cs_within_1e_5_m() {
    check_smooth("straight");
}

#[test]
fn turn_under_me_follows_cs_within_1e_5_m() {
    check_smooth("turn");
}

#[test]
fn dive_under_me_follows_cs_within_1e_5_m() {
    check_smooth("dive");
}

/// Times at which the collision count rises, one per new contact.
fn contact_times(times: &[f64], collisions: &[f64]) -> Vec<f64> {
    let n = collisions.last().copied().unwrap_or(0.0) as usize;
    (1..=n)
        .map(|k| {
            let i = collisions.iter().position(|c| *c >= k as f64).unwrap();
            times[i]
        })
        .collect()
}

#[test]
fn wall_contacts_under_me_happen_when_cs_sees_them() {
    let g = golden("wall");
    let cs = run("wall", Interface::CoSimulation, 0.01);
    let me_fine = run("wall", Interface::ModelExchange, 0.01);
    let t_cs = contact_times(&cs.times, cs.col("collisions"));
    let t_me = contact_times(&me_fine.times, me_fine.col("collisions"));
    assert_eq!(t_cs.len(), 2, "{t_cs:?}");
    assert_eq!(t_me.len(), 2, "{t_me:?}");
    for (a, b) in t_cs.iter().zip(&t_me) {
        eprintln!("wall: contact at {a} s (CS at 0.01 s), {b} s (ME recorded at 0.01 s)");
        assert!(
            (a - b).abs() <= 0.01 + 1e-9,
            "contact at {a} s (CS) vs {b} s (ME)"
        );
        assert!(
            *a >= b - 1e-9,
            "CS sees a contact at the end of its sub-step"
        );
    }
    let me = run("wall", Interface::ModelExchange, 1.0);
    let first = t_me[0];
    let before = max_dev(&me, &g, &POSITION, |t| t < first);
    let all = max_dev(&me, &g, &POSITION, |_| true);
    eprintln!(
        "wall: max |ME - CS| position {before:.2e} m before the first contact, {all:.2e} m overall"
    );
    assert!(before <= 1e-5, "before the first contact: {before:e} m");
    assert!(all <= 0.05, "overall: {all:e} m");
    // stopped at the wall y = 0 by the sphere's radius 0.25 m
    assert!(me.col("y").iter().all(|y| *y >= 0.25 - 1e-6));
}

#[test]
fn the_loop_under_me_follows_cs_within_5e_4_m() {
    let g = golden("loop");
    let me = run("loop", Interface::ModelExchange, 1.0);
    let pos = max_dev(&me, &g, &POSITION, |_| true);
    eprintln!("loop: max |ME - CS| position {pos:.2e} m");
    assert!(pos <= 5e-4, "loop: position {pos:e} m");
    assert_eq!(*me.col("collisions").last().unwrap(), 0.0);
}
