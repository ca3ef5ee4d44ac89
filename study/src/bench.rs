//! `uris bench`: wall-clock figures for the URIS system (not a test).
//!
//! 1. one episode through the two `.fmu` archives (unzip, dlopen, FMI calls, all outputs read
//!    every step, summary statistics; no files written);
//! 2. `episodes` such episodes in parallel (one worker thread per core, as `uris run` does);
//! 3. the same episode in-process against the Rust libraries (`fmu_vehicle::Vehicle`,
//!    `fmu_controller::Controller`), with the same data flow: controller on the sensors at t,
//!    then the vehicle on the new set-points. Its final vehicle position is compared with the
//!    FMI run's, which shows the two loops compute the same trajectory.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use fmu_controller::{Config, Controller};
use fmu_vehicle::{Scenario, Vehicle, VehicleConfig};
use uris::{run_system, Error, Result, RunConfig};

use crate::system::{uris_run_config, uris_system};
use crate::wiring::{controller_sensors, vehicle_setpoints};

const SEED: i32 = 1;

fn fmi_config(fmu_dir: &Path, steps: u64, episodes: usize) -> RunConfig {
    RunConfig {
        start_time: Some(0.0),
        stop_time: Some(steps as f64),
        step: Some(1.0),
        seed: Some(SEED),
        episodes,
        jobs: None,
        variables: Some(vec![
            "vehicle.x".into(),
            "vehicle.y".into(),
            "vehicle.z".into(),
        ]),
        keep_series: true,
        decimate: steps.max(1),
        ..uris_run_config(uris_system(), vec![fmu_dir.to_owned()])
    }
}

/// Runs the in-process loop with the paper's controller in the default scenario; returns the
/// final (x, y, z).
pub fn in_process(steps: u64) -> Result<[f64; 3]> {
    in_process_with(steps, Scenario::default_shared(), Config::default())
}

/// Runs the in-process loop with the controller configuration `controller` (its seed is
/// replaced by the benchmark's) in `scenario`; returns the final (x, y, z).
pub fn in_process_with(
    steps: u64,
    scenario: Arc<Scenario>,
    controller: Config,
) -> Result<[f64; 3]> {
    let config = VehicleConfig {
        seed: SEED,
        ..VehicleConfig::default()
    };
    let mut vehicle =
        Vehicle::new(config, scenario, 0.0).map_err(|e| Error::Other(e.to_string()))?;
    let mut controller = Controller::new(Config {
        seed: i64::from(SEED) as u64,
        ..controller
    })
    .map_err(|e| Error::Other(e.to_string()))?;
    for k in 0..steps {
        let t = k as f64;
        let out = controller.step(&controller_sensors(vehicle.sensors()));
        vehicle.set_setpoints(vehicle_setpoints(&out));
        vehicle
            .step(t, 1.0)
            .map_err(|e| Error::Other(e.to_string()))?;
    }
    let p = vehicle.state();
    Ok([p.x, p.y, p.z])
}

/// All three measurements, as a text report. The single-episode FMI and in-process runs are
/// alternated `repeat` times and the fastest of each is reported (the machine may be shared).
pub fn run(fmu_dir: &Path, steps: u64, episodes: usize, repeat: usize) -> Result<String> {
    let mut out = String::new();
    let mut t_one = f64::INFINITY;
    // The episode alone (instantiation to fmi2FreeInstance) of the fastest FMI run: the rest
    // of `t_one` is opening the archives (unpacking and loading the libraries).
    let mut t_episode = f64::INFINITY;
    let mut t_lib = f64::INFINITY;
    let mut fmi_end = Vec::new();
    let mut end = [f64::NAN; 3];
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let one = run_system(&fmi_config(fmu_dir, steps, 1))?;
        let total = t.elapsed().as_secs_f64();
        if total < t_one {
            t_one = total;
            t_episode = one.episodes[0].wall_seconds;
        }
        fmi_end = one.episodes[0]
            .series
            .iter()
            .map(|s| *s.last().unwrap_or(&f64::NAN))
            .collect();
        let t = Instant::now();
        end = in_process(steps)?;
        t_lib = t_lib.min(t.elapsed().as_secs_f64());
    }
    let _ = writeln!(
        out,
        "FMI, 1 episode of {steps} steps:   {t_one:.3} s wall (best of {repeat})"
    );
    let _ = writeln!(
        out,
        "in-process libraries, 1 episode: {t_lib:.3} s wall (best of {repeat})"
    );
    let _ = writeln!(
        out,
        "FMI path overhead: {:+.1} % ({:+.1} % without opening the archives, {:.1} ms)",
        100.0 * (t_one / t_lib - 1.0),
        100.0 * (t_episode / t_lib - 1.0),
        1e3 * (t_one - t_episode)
    );
    let same = fmi_end.len() == 3
        && fmi_end
            .iter()
            .zip(&end)
            .all(|(a, b)| a.to_bits() == b.to_bits());
    let _ = writeln!(
        out,
        "final vehicle position: FMI {fmi_end:?}, in-process {end:?} ({})",
        if same { "bit-identical" } else { "DIFFERENT" }
    );

    let t = Instant::now();
    let par = run_system(&fmi_config(fmu_dir, steps, episodes))?;
    let t_par = t.elapsed().as_secs_f64();
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let per: Vec<String> = par
        .episodes
        .iter()
        .map(|e| format!("{:.2}", e.wall_seconds))
        .collect();
    let _ = writeln!(
        out,
        "FMI, {episodes} episodes in parallel: {t_par:.3} s wall = {:.2}x one episode ({cores} cores; per episode {} s)",
        t_par / t_one,
        per.join(", ")
    );
    Ok(out)
}
