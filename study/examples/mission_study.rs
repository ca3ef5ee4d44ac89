//! A quick study of controller configurations, in-process against the pure libraries (the same
//! data flow as the master: controller on the sensors at t, then the vehicle over [t, t + 1];
//! `uris bench` shows this loop is bit-identical to the FMU path).
//!
//! ```text
//! cargo run --release --example mission_study -- [--iterations N] [--seeds A-B] [--window W]
//!     [--preset paper|mission] [--coordination 0|1|2] [--verbose] [--trace N]
//!     [--gap-trace N] [--detail] [name=value ...]
//! ```
//!
//! Each `name=value` sets a controller parameter (as `--param controller.name=value` would) on
//! top of the preset. For every seed it prints the share of iterations with the target in view
//! and the collisions in the last `W` iterations (default 10,000) and over the whole episode,
//! and each behavior's mean control level in the window; `--verbose` also lists the late
//! collisions with what the controller was doing, `--gap-trace N` every gap out of view longer
//! than N iterations, and `--detail` the share in view per block of 10,000 iterations (how
//! much it moves late in an episode), target following's first losses at the edge of the image
//! and its table's edge rows. The episodes run on one thread per core.

use std::sync::{Arc, Mutex};

use fmu_controller::{params, Controller, Preset};
use fmu_vehicle::{Scenario, Vehicle, VehicleConfig};

struct Args {
    iterations: u64,
    seeds: Vec<i32>,
    window: u64,
    preset: &'static Preset,
    changes: Vec<(String, f64)>,
    coordination: Option<f64>,
    verbose: bool,
    /// Iterations listed before each late collision (`--trace N`, implies `--verbose`).
    trace: usize,
    /// Gaps out of view longer than this are listed iteration by iteration (`--gap-trace N`).
    gap_trace: Option<u64>,
    /// `--detail`: the share in view per block of 10,000 iterations, TF-h's first losses at
    /// the edge of the image, and its table's edge rows at the end.
    detail: bool,
    /// `--world N`: a generated world instead of the default pool.
    world: Option<u64>,
    /// `--sample FROM,EVERY`: one line every EVERY iterations from FROM.
    sample: Option<(u64, u64)>,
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
        trace: 6,
        gap_trace: None,
        detail: false,
        world: None,
        sample: None,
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
            "--world" => a.world = Some(value()?.parse().map_err(|e| format!("{e}"))?),
            "--detail" => a.detail = true,
            "--sample" => {
                let v = value()?;
                let (f, e) = v.split_once(',').ok_or("--sample FROM,EVERY")?;
                a.sample = Some((
                    f.parse().map_err(|e| format!("{e}"))?,
                    e.parse().map_err(|e| format!("{e}"))?,
                ));
            }
            "--gap-trace" => a.gap_trace = Some(value()?.parse().map_err(|e| format!("{e}"))?),
            "--trace" => {
                a.trace = value()?.parse().map_err(|e| format!("{e}"))?;
                a.verbose = true;
            }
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
    /// Losses in the window after which TF-h's greedy action was an untried one (the row's
    /// best Q still 0 in the state it acted in).
    losses_untried: u32,
    /// Iterations out of view in the window, by the length of the gap they belong to:
    /// ≤ 10, 11–60, > 60 iterations.
    gap_iterations: [u64; 3],
    /// Out-of-view iterations in the window in which (reflex, OA, TR) had the largest
    /// horizontal control level.
    unseen_control: [u64; 3],
    /// Out-of-view iterations in the window after the tenth of their gap, by why the camera
    /// does not see the target (ground truth): behind or outside the horizontal field of view,
    /// outside the vertical one only, beyond the camera's range, behind an obstacle.
    unseen_why: [u64; 5],
    /// The same iterations by [`why_unseen_facing`]: far, vertical, occluded, only the heading.
    unseen_facing: [u64; 4],
    log: Vec<String>,
    /// Losses at yaw led by TF-h, by the applied yaw-rate set-point ([`turn_class`]).
    yaw_loss_turn: [u32; 4],
    /// The same by TF-h's own yaw-rate action.
    yaw_loss_tf_turn: [u32; 4],
    /// Iterations in view per block of 10,000.
    blocks: Vec<u32>,
    /// Window iterations in view by the target's body X: < 2, 2–4, 4–7, 7–12, ≥ 12 m.
    x_hist: [u64; 5],
    /// Window iterations in view by the target's |yaw|: < 10°, 10–20°, ≥ 20°.
    yaw_hist: [u64; 3],
}

/// A yaw-rate set-point times the sign of the target's bearing: away (< −0.1), none, weak
/// (≤ 0.6) or strong towards it.
fn turn_class(toward: f64) -> usize {
    if toward < -0.1 {
        0
    } else if toward <= 0.1 {
        1
    } else if toward <= 0.6 {
        2
    } else {
        3
    }
}

fn episode(a: &Args, seed: i32) -> Result<Figures, String> {
    let mut config = a.preset.config().map_err(|e| e.to_string())?;
    config.seed = i64::from(seed) as u64;
    for (k, v) in &a.changes {
        params::set(&mut config, k, *v).map_err(|e| e.to_string())?;
    }
    if let Some(c) = a.coordination {
        params::set(&mut config, "coordination", c).map_err(|e| e.to_string())?;
    }
    config.validate().map_err(|e| e.to_string())?;
    let mut controller = Controller::new(config).map_err(|e| e.to_string())?;
    let vc = VehicleConfig {
        seed,
        ..VehicleConfig::default()
    };
    let scenario = match a.world {
        Some(w) => {
            std::sync::Arc::new(fmu_vehicle::worldgen::scenario(w).map_err(|e| e.to_string())?)
        }
        None => Scenario::default_shared(),
    };
    let mut vehicle = Vehicle::new(vc, scenario, 0.0).map_err(|e| e.to_string())?;
    let mut f = Figures::default();
    let mut recent: std::collections::VecDeque<String> = std::collections::VecDeque::new();
    let start = a.iterations.saturating_sub(a.window);
    let tf_def = controller.config().defs[2];
    let mut gap = 0u64;
    let mut gap_log: Vec<String> = Vec::new();
    for k in 0..a.iterations {
        let sensors = uris_study::wiring::controller_sensors(vehicle.sensors());
        let was_visible = vehicle.sensors().target_visible;
        let tf_state = tf_def.observe(&sensors).state;
        let out = controller.step(&sensors);
        let untried = was_visible && controller.tables()[2].value(tf_state) == 0.0;
        if k >= start {
            if sensors.target_visible {
                if a.gap_trace.is_some_and(|n| gap > n) && f.log.len() < 2000 {
                    f.log.append(&mut gap_log);
                    f.log.push(format!("  -- gap of {gap}"));
                }
                gap_log.clear();
                if gap > 0 {
                    f.gap_iterations[usize::from(gap > 10) + usize::from(gap > 60)] += gap;
                }
                gap = 0;
            } else {
                gap += 1;
                if gap > 10 {
                    f.unseen_why[why_unseen(&vehicle)] += 1;
                    f.unseen_facing[why_unseen_facing(&vehicle)] += 1;
                }
                if a.gap_trace.is_some() && gap <= 200 {
                    let p = vehicle.state();
                    let t = vehicle.target_position();
                    gap_log.push(format!(
                        "  gap {gap} it {k}: at ({:.2}, {:.2}, {:.2}) ψ {:.0}° u {:.2}, target ({:.1}, {:.1}, {:.1}) why {} facing {} search {}, sonars {:?} down {:.2}, set-points u {:.2} w {:.2} r {:.2}, reflex/OA/TF/TR act h {:.2} {:?} cl h {:.2} {:?}",
                        p.x, p.y, p.z, p.psi.to_degrees().rem_euclid(360.0), p.u, t.x, t.y, t.z,
                        why_unseen(&vehicle),
                        why_unseen_facing(&vehicle),
                        controller.recovery().directed.map_or_else(String::new, |d| format!(
                            "{} for {} turned {:.0}° span {:.0}° bearing {:.0}° spin {}",
                            if d.going { "go" } else { "sweep" }, d.phase_for,
                            d.turned.to_degrees(), (d.sweep_hi - d.sweep_lo).to_degrees(),
                            d.bearing.to_degrees(), d.spin
                        )),
                        sensors.horizontal.map(|v| (v * 100.0).round() / 100.0),
                        sensors.down, out.u, out.w, out.r,
                        out.guard_act[0], out.act_h.map(|v| (v * 100.0).round() / 100.0),
                        out.guard_cl[0], out.cl_h.map(|v| (v * 100.0).round() / 100.0),
                    ));
                }
                let l = [out.guard_cl[0], out.cl_h[0], out.cl_h[2]];
                let b = if l[0] >= l[1] && l[0] >= l[2] {
                    0
                } else if l[1] >= l[2] {
                    1
                } else {
                    2
                };
                f.unseen_control[b] += 1;
            }
        }
        if let Some((from, every)) = a.sample {
            if k >= from && (k - from) % every == 0 && f.log.len() < 3000 {
                let p = vehicle.state();
                let t = vehicle.target_position();
                let tfa = controller.learners()[2]
                    .chosen()
                    .map(|(_, a)| tf_def.action(a));
                f.log.push(format!(
                    "  it {k}: visible {} target body ({:.1}, {:.1}, {:.1}) at ({:.1}, {:.1}) vehicle ({:.1}, {:.1}) ψ {:.0}° u {:.2}; out u {:.2} r {:.2} w {:.2} TF's own {:?} cl_h {:?} reflex {:.2}",
                    sensors.target_visible, sensors.target[0], sensors.target[1], sensors.target[2],
                    t.x, t.y, p.x, p.y, p.psi.to_degrees().rem_euclid(360.0), p.u, out.u, out.r, out.w,
                    tfa.map(|v| (v.u, v.r)),
                    out.cl_h.map(|v| (v * 100.0).round() / 100.0), out.guard_cl[0],
                ));
            }
        }
        vehicle.set_setpoints(uris_study::wiring::vehicle_setpoints(&out));
        let mut hit_line = None;
        let before = vehicle.collisions();
        let pre = *vehicle.state();
        vehicle.step(k as f64, 1.0).map_err(|e| e.to_string())?;
        let hit = vehicle.collisions() - before;
        if hit > 0 && k >= start && a.verbose {
            hit_line = Some(describe_hit(seed, k, &vehicle, &pre, &sensors, &out));
        }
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
            f.losses_untried += u32::from(untried);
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
            if best == 1 && w == 0 {
                let tf_r = controller.learners()[2]
                    .chosen()
                    .map_or(0.0, |(_, a)| tf_def.action(a).r);
                f.yaw_loss_tf_turn[turn_class(tf_r * yaw.signum())] += 1;
                if a.detail && f.log.len() < 60 {
                    let (st, act) = controller.learners()[2].chosen().unwrap_or((0, 0));
                    let row = controller.tables()[2].row(tf_state);
                    let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    f.log.push(format!(
                        "  TF yaw loss it {k}: target ({x:.2}, {y:.2}) yaw {yaw:.1}° state {tf_state} (chosen in {st}) action {act} u {:.2} r {tf_r:+.2} Q {:.2} best {best:.2}, applied r {:+.2} cl_h {:?}",
                        tf_def.action(act).u, row[act], out.r, out.cl_h.map(|v| (v * 100.0).round() / 100.0)
                    ));
                }
                f.yaw_loss_turn[turn_class(out.r * yaw.signum())] += 1;
            }
        }
        if sensors.target_visible {
            let b = (k / 10_000) as usize;
            if f.blocks.len() <= b {
                f.blocks.resize(b + 1, 0);
            }
            f.blocks[b] += 1;
        }
        if k >= start && sensors.target_visible {
            let [x, y, _] = sensors.target;
            f.x_hist[[2.0, 4.0, 7.0, 12.0].iter().filter(|&&b| x >= b).count()] += 1;
            f.yaw_hist[[10.0, 20.0]
                .iter()
                .filter(|&&b| y.atan2(x).to_degrees().abs() >= b)
                .count()] += 1;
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
                    "  seed {seed} it {k} u {:.2} v {:.2}: at ({:.2}, {:.2}, {:.2}) ψ {:.0}°, sonars {:?}, down {:.2}, set-points u {:.2} w {:.2} r {:.2}, cl_h {:?} act_h {:?} cl_v {:?} reflex cl {:?} visible {}",
                    p.u, p.v, p.x, p.y, p.z, p.psi.to_degrees() % 360.0,
                    sensors.horizontal.map(|v| (v * 100.0).round() / 100.0),
                    sensors.down, out.u, out.w, out.r,
                    out.cl_h.map(|v| (v * 100.0).round() / 100.0),
                    out.act_h.map(|v| (v * 100.0).round() / 100.0),
                    out.cl_v.map(|v| (v * 100.0).round() / 100.0),
                    out.guard_cl.map(|v| (v * 100.0).round() / 100.0),
                    sensors.target_visible,
                ));
                if recent.len() > a.trace {
                    recent.pop_front();
                }
                if hit > 0 {
                    f.log.extend(recent.drain(..));
                    f.log.extend(hit_line.take());
                    f.log.push("  --".into());
                }
            }
        }
    }
    if a.detail {
        // TF-h's table at the end: per X bin, for the two edge yaw bins on each side, the
        // greedy yaw rate toward (+) or away (−) from the target and the best Q each way.
        let t = controller.tables()[2];
        let (nx, ny) = (tf_def.vars[0].bins.n, tf_def.vars[1].bins.n);
        for xb in 0..nx {
            let mut line = format!("  TF X bin {xb:2}:");
            for yb in [0, 1, ny - 2, ny - 1] {
                let row = t.row(xb * ny + yb);
                let side = if yb < ny / 2 { -1.0 } else { 1.0 };
                let (mut best_to, mut best_away, mut best, mut best_r) =
                    (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0);
                let mut untried = 0;
                for (a_i, &q) in row.iter().enumerate() {
                    let r = tf_def.action(a_i).r * side;
                    if !t.updated[(xb * ny + yb) * t.n_actions + a_i] {
                        untried += 1;
                    }
                    if r > 0.1 {
                        best_to = best_to.max(q)
                    } else if r < -0.1 {
                        best_away = best_away.max(q)
                    }
                    if q > best {
                        best = q;
                        best_r = r;
                    }
                }
                line.push_str(&format!(" | y{yb:2} greedy r {best_r:+.2} Q to {best_to:6.1} away {best_away:6.1} untried {untried:2}"));
            }
            f.log.push(line);
        }
    }
    if gap > 0 {
        f.gap_iterations[usize::from(gap > 10) + usize::from(gap > 60)] += gap;
    }
    Ok(f)
}

/// Why the camera does not see the target now: 0 behind or outside the horizontal field of
/// view (or in view again, seen at the next sample), 1 outside the vertical one only, 2 beyond
/// range, 3 behind an obstacle.
fn why_unseen(vehicle: &Vehicle) -> usize {
    use fmu_vehicle::geometry::{segment_blocked, V3};
    let s = vehicle.state();
    let p = &vehicle.config().params;
    let pos = V3::new(s.x, s.y, s.z);
    let rel = vehicle.target_position() - pos;
    let (sin, cos) = s.psi.sin_cos();
    let b = V3::new(cos * rel.x + sin * rel.y, -sin * rel.x + cos * rel.y, rel.z);
    if b.x <= 0.0 || b.y.atan2(b.x).abs() > p.camera_fov_h {
        0
    } else if b.z.atan2(b.x).abs() > p.camera_fov_v {
        1
    } else if b.norm() > p.camera_range {
        2
    } else if segment_blocked(
        &vehicle.scenario().obstacles,
        &pos,
        &vehicle.target_position(),
    ) {
        3
    } else {
        // In view by the geometry (the camera's noise or the sample's timing): counted apart.
        4
    }
}

/// Why the camera would not see the target even if the vehicle faced it (ground truth): beyond
/// its range (0), above or below its vertical field of view (1), behind an obstacle (2); 3: it
/// would, so only the heading keeps it out of view.
fn why_unseen_facing(vehicle: &Vehicle) -> usize {
    use fmu_vehicle::geometry::{segment_blocked, V3};
    let s = vehicle.state();
    let p = &vehicle.config().params;
    let pos = V3::new(s.x, s.y, s.z);
    let target = vehicle.target_position();
    let rel = target - pos;
    let level = rel.x.hypot(rel.y);
    if rel.norm() > p.camera_range {
        0
    } else if rel.z.atan2(level).abs() > p.camera_fov_v {
        1
    } else if segment_blocked(&vehicle.scenario().obstacles, &pos, &target) {
        2
    } else {
        3
    }
}

/// Names of the surfaces of the default scenario's contact bits: pool faces, then obstacles.
const POOL_FACES: [&str; 6] = [
    "wall x-", "wall x+", "wall y-", "wall y+", "surface", "bottom",
];

/// One line on a late collision: the surface hit, where it lies from the vehicle (body
/// bearing, positive to starboard, and elevation, positive below), who had control in each
/// plane, and the velocities before and after the step.
fn describe_hit(
    seed: i32,
    k: u64,
    vehicle: &Vehicle,
    pre: &fmu_vehicle::State,
    sensors: &fmu_controller::Sensors,
    out: &fmu_controller::Outputs,
) -> String {
    use fmu_vehicle::geometry::V3;
    let s = vehicle.state();
    let sc = vehicle.scenario();
    let pos = V3::new(s.x, s.y, s.z);
    // (name, clearance, normal from the surface towards the vehicle)
    let mut best = (String::new(), f64::INFINITY, V3::zeros());
    for (j, ob) in sc.obstacles.iter().enumerate() {
        let d = ob.surface_distance(&pos);
        if d.distance < best.1 {
            best = (format!("obstacle {j}"), d.distance, d.normal);
        }
    }
    let (lo, hi) = (sc.pool.min, sc.pool.max);
    let faces = [
        (pos.x - lo.x, V3::new(1.0, 0.0, 0.0)),
        (hi.x - pos.x, V3::new(-1.0, 0.0, 0.0)),
        (pos.y - lo.y, V3::new(0.0, 1.0, 0.0)),
        (hi.y - pos.y, V3::new(0.0, -1.0, 0.0)),
        (pos.z - lo.z, V3::new(0.0, 0.0, 1.0)),
        (hi.z - pos.z, V3::new(0.0, 0.0, -1.0)),
    ];
    for (name, (d, n)) in POOL_FACES.iter().zip(faces) {
        if d < best.1 {
            best = ((*name).to_string(), d, n);
        }
    }
    let to = -best.2;
    let (sin, cos) = s.psi.sin_cos();
    let (bx, by) = (cos * to.x + sin * to.y, -sin * to.x + cos * to.y);
    let bearing = by.atan2(bx).to_degrees();
    let elevation = to.z.atan2(bx.hypot(by)).to_degrees();
    let who = |levels: &[f64]| {
        let names = ["reflex", "OA", "TF", "TR"];
        let mut b = 0;
        for (i, &l) in levels.iter().enumerate() {
            if l > levels[b] {
                b = i;
            }
        }
        format!("{} {:.2}", names[b], levels[b])
    };
    format!(
        "  HIT seed {seed} it {k}: {} at bearing {bearing:.0}° elevation {elevation:.0}°, clearance {:.3}; control h {} v {}; reflex act h {:.2} v {:.2}; before u {:.2} v {:.2} w {:.2} r {:.2}, after u {:.2} v {:.2} w {:.2}; set-points u {:.2} w {:.2} r {:.2}; sonars {:?} down {:.2}; visible {}",
        best.0,
        best.1 - vehicle.config().params.radius,
        who(&[out.guard_cl[0], out.cl_h[0], out.cl_h[1], out.cl_h[2]]),
        who(&[out.guard_cl[1], out.cl_v[0], out.cl_v[1], out.cl_v[2]]),
        out.guard_act[0],
        out.guard_act[1],
        pre.u,
        pre.v,
        pre.w,
        pre.r,
        s.u,
        s.v,
        s.w,
        out.u,
        out.w,
        out.r,
        sensors.horizontal.map(|v| (v * 100.0).round() / 100.0),
        sensors.down,
        sensors.target_visible,
    )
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
                    "seed {seed:3}: in view {share:5.1} %  collisions late {:2} all {:4}  cl_h OA {:.2} TF {:.2} TR {:.2}  cl_v OA {:.2} TF {:.2} TR {:.2}  losses by OA/TF/TR/reflex {:?} at yaw/pitch/far/other {:?} untried {}  out of view in gaps <=10/11-60/>60 {:?} led by reflex/OA/TR {:?} after 10 why h/v/far/occluded/in-geometry {:?} if facing far/v/occluded/seeable {:?} yaw-loss turn away/none/weak/strong {:?} TF's own {:?} X <2/2-4/4-7/7-12/>12 {:?} |yaw| <10/10-20/>20 {:?}",
                    f.collisions_window, f.collisions, f.cl_h[0], f.cl_h[1], f.cl_h[2],
                    f.cl_v[0], f.cl_v[1], f.cl_v[2], f.losses, f.loss_where,
                    f.losses_untried, f.gap_iterations, f.unseen_control, f.unseen_why,
                    f.unseen_facing, f.yaw_loss_turn, f.yaw_loss_tf_turn, f.x_hist, f.yaw_hist
                );
                if a.detail {
                    let b: Vec<String> = f
                        .blocks
                        .iter()
                        .map(|&v| format!("{:.0}", f64::from(v) / 100.0))
                        .collect();
                    println!("  blocks {}", b.join(" "));
                }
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
        let count = |p: &dyn Fn(&Figures) -> bool| {
            results
                .iter()
                .filter(|(_, r)| r.as_ref().is_ok_and(p))
                .count()
        };
        let in_view = |f: &Figures| 10 * f.visible_window >= 9 * a.window;
        println!(
            "mean in view {mean:.1} % (min {min:.1} %), late collisions {late}, episodes with a late collision {}, episodes >= 90 % in view {}, episodes meeting both goals {} of {}",
            count(&|f| f.collisions_window > 0),
            count(&in_view),
            count(&|f| in_view(f) && f.collisions_window == 0),
            results.len()
        );
        let mut facing = [0u64; 4];
        for f in results.iter().filter_map(|(_, r)| r.as_ref().ok()) {
            for (t, v) in facing.iter_mut().zip(f.unseen_facing) {
                *t += v;
            }
        }
        let all = facing.iter().sum::<u64>().max(1) as f64;
        println!(
            "out of view after the tenth iteration of a gap, if it faced the target: far {:.1} %, outside the vertical field {:.1} %, occluded {:.1} %, seeable {:.1} % (of {} iterations)",
            100.0 * facing[0] as f64 / all,
            100.0 * facing[1] as f64 / all,
            100.0 * facing[2] as f64 / all,
            100.0 * facing[3] as f64 / all,
            all
        );
    }
}
