//! A quick study of controller configurations, in-process against the pure libraries (the same
//! data flow as the master: controller on the sensors at t, then the vehicle over [t, t + 1];
//! `uris bench` shows this loop is bit-identical to the FMU path).
//!
//! ```text
//! cargo run --release --example mission_study -- [--iterations N] [--seeds A-B] [--window W]
//!     [--preset paper|mission] [--coordination 0|1|2] [--verbose] [name=value ...]
//! ```
//!
//! Each `name=value` sets a controller parameter (as `--param controller.name=value` would) on
//! top of the preset. For every seed it prints the share of iterations with the target in view
//! and the collisions in the last `W` iterations (default 10,000) and over the whole episode,
//! and each behavior's mean control level in the window; `--verbose` also lists the late
//! collisions with what the controller was doing. The episodes run on one thread per core.

use std::sync::{Arc, Mutex};

use fmu_controller::{params, Controller, Preset};
use fmu_vehicle::{Scenario, Setpoints, Vehicle, VehicleConfig};

struct Args {
    iterations: u64,
    seeds: Vec<i32>,
    window: u64,
    preset: &'static Preset,
    changes: Vec<(String, f64)>,
    coordination: Option<f64>,
    verbose: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        iterations: 100_000,
        seeds: (1..=8).collect(),
        window: 10_000,
        preset: Preset::named("mission").ok_or("no mission preset")?,
        changes: Vec::new(),
        coordination: None,
        verbose: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = || it.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--iterations" => a.iterations = value()?.parse().map_err(|e| format!("{e}"))?,
            "--window" => a.window = value()?.parse().map_err(|e| format!("{e}"))?,
            "--seeds" => {
                let v = value()?;
                let (lo, hi) = v.split_once('-').unwrap_or((&v, &v));
                let lo: i32 = lo.parse().map_err(|e| format!("{e}"))?;
                let hi: i32 = hi.parse().map_err(|e| format!("{e}"))?;
                a.seeds = (lo..=hi).collect();
            }
            "--preset" => {
                let v = value()?;
                a.preset = Preset::named(&v).ok_or(format!("no preset '{v}'"))?;
            }
            "--coordination" => {
                a.coordination = Some(value()?.parse().map_err(|e| format!("{e}"))?);
            }
            "--verbose" => a.verbose = true,
            kv => {
                let (k, v) = kv
                    .split_once('=')
                    .ok_or(format!("'{kv}' is not name=value"))?;
                a.changes
                    .push((k.to_string(), v.parse().map_err(|e| format!("{k}: {e}"))?));
            }
        }
    }
    Ok(a)
}

#[derive(Default, Clone)]
struct Figures {
    visible_window: u64,
    collisions_window: u32,
    collisions: u32,
    /// Mean control level of (OA, TF, TR) in each plane over the window.
    cl_h: [f64; 3],
    cl_v: [f64; 3],
    /// Losses of the target in the window, by the behavior with the largest horizontal control
    /// level in the step before (OA, TF, TR, reflex).
    losses: [u32; 4],
    /// Losses of the target in the window by where it was last seen: yaw beyond ±24°, pitch
    /// beyond ±18°, farther than 15 m, elsewhere (occlusion, a sharp move).
    loss_where: [u32; 4],
    log: Vec<String>,
}

fn episode(a: &Args, seed: i32) -> Result<Figures, String> {
    let mut config = a.preset.config()?;
    config.seed = i64::from(seed) as u64;
    for (k, v) in &a.changes {
        params::set(&mut config, k, *v)?;
    }
    if let Some(c) = a.coordination {
        params::set(&mut config, "coordination", c)?;
    }
    config.validate().map_err(|e| e.to_string())?;
    let mut controller = Controller::new(config).map_err(|e| e.to_string())?;
    let vc = VehicleConfig {
        seed,
        ..VehicleConfig::default()
    };
    let mut vehicle = Vehicle::new(vc, Scenario::default_shared(), 0.0)?;
    let mut f = Figures::default();
    let mut recent: std::collections::VecDeque<String> = std::collections::VecDeque::new();
    let start = a.iterations.saturating_sub(a.window);
    for k in 0..a.iterations {
        let sensors = uris::bench::controller_sensors(vehicle.sensors());
        let was_visible = vehicle.sensors().target_visible;
        let out = controller.step(&sensors);
        vehicle.set_setpoints(Setpoints {
            u: out.u,
            w: out.w,
            r: out.r,
        });
        let before = vehicle.collisions();
        vehicle.step(k as f64, 1.0)?;
        let hit = vehicle.collisions() - before;
        f.collisions += hit;
        if k >= start && was_visible && !vehicle.sensors().target_visible {
            let levels = [out.cl_h[0], out.cl_h[1], out.cl_h[2], out.guard_cl[0]];
            let mut best = 0;
            for (b, &l) in levels.iter().enumerate() {
                if l > levels[best] {
                    best = b;
                }
            }
            f.losses[best] += 1;
            let [x, y, z] = sensors.target;
            let (yaw, pitch) = (y.atan2(x).to_degrees(), z.atan2(x).to_degrees());
            let w = if yaw.abs() > 24.0 {
                0
            } else if pitch.abs() > 18.0 {
                1
            } else if x > 15.0 {
                2
            } else {
                3
            };
            f.loss_where[w] += 1;
        }
        if k >= start {
            f.visible_window += u64::from(sensors.target_visible);
            f.collisions_window += hit;
            for b in 0..3 {
                f.cl_h[b] += out.cl_h[b] / a.window as f64;
                f.cl_v[b] += out.cl_v[b] / a.window as f64;
            }
            if a.verbose {
                let p = vehicle.state();
                recent.push_back(format!(
                    "  seed {seed} it {k} u {:.2} v {:.2}: at ({:.2}, {:.2}, {:.2}) ψ {:.0}°, sonars {:?}, down {:.2}, set-points u {:.2} w {:.2} r {:.2}, cl_h {:?} act_h {:?} cl_v {:?}",
                    p.u, p.v, p.x, p.y, p.z, p.psi.to_degrees() % 360.0,
                    sensors.horizontal.map(|v| (v * 100.0).round() / 100.0),
                    sensors.down, out.u, out.w, out.r,
                    out.cl_h.map(|v| (v * 100.0).round() / 100.0),
                    out.act_h.map(|v| (v * 100.0).round() / 100.0),
                    out.cl_v.map(|v| (v * 100.0).round() / 100.0),
                ));
                if recent.len() > 6 {
                    recent.pop_front();
                }
                if hit > 0 {
                    f.log.extend(recent.drain(..));
                    f.log.push("  --".into());
                }
            }
        }
    }
    Ok(f)
}

fn main() {
    let a = match parse() {
        Ok(a) => Arc::new(a),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let queue = Arc::new(Mutex::new(a.seeds.clone()));
    let results = Arc::new(Mutex::new(Vec::new()));
    let workers = std::thread::available_parallelism().map_or(1, usize::from);
    let handles: Vec<_> = (0..workers)
        .map(|_| {
            let (a, queue, results) = (a.clone(), queue.clone(), results.clone());
            std::thread::spawn(move || loop {
                let Some(seed) = queue.lock().expect("queue").pop() else {
                    break;
                };
                let r = episode(&a, seed);
                results.lock().expect("results").push((seed, r));
            })
        })
        .collect();
    for h in handles {
        h.join().expect("worker");
    }
    let mut results = Arc::try_unwrap(results)
        .ok()
        .expect("workers done")
        .into_inner()
        .expect("results");
    results.sort_by_key(|r| r.0);
    let mut shares = Vec::new();
    let mut late = 0;
    for (seed, r) in &results {
        match r {
            Ok(f) => {
                let share = 100.0 * f.visible_window as f64 / a.window as f64;
                shares.push(share);
                late += f.collisions_window;
                println!(
                    "seed {seed:3}: in view {share:5.1} %  collisions late {:2} all {:4}  cl_h OA {:.2} TF {:.2} TR {:.2}  cl_v OA {:.2} TF {:.2} TR {:.2}  losses by OA/TF/TR/reflex {:?} at yaw/pitch/far/other {:?}",
                    f.collisions_window, f.collisions, f.cl_h[0], f.cl_h[1], f.cl_h[2],
                    f.cl_v[0], f.cl_v[1], f.cl_v[2], f.losses, f.loss_where
                );
                for l in &f.log {
                    println!("{l}");
                }
            }
            Err(e) => println!("seed {seed:3}: error: {e}"),
        }
    }
    if !shares.is_empty() {
        let n = shares.len() as f64;
        let mean = shares.iter().sum::<f64>() / n;
        let min = shares.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "mean in view {mean:.1} % (min {min:.1} %), late collisions {late}, episodes with a late collision {}",
            results
                .iter()
                .filter(|(_, r)| r.as_ref().is_ok_and(|f| f.collisions_window > 0))
                .count()
        );
    }
}
