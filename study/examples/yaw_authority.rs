//! Measures the URIS vehicle's yaw authority: the yaw angle it turns in one 1 s iteration at
//! yaw-rate set-point 1 while it holds a surge set-point u, as a share of the angle at u = 0.
//! The controller's dead reckoning takes these shares as `yaw_authority_astern`,
//! `yaw_authority_astern_half`, `yaw_authority_ahead_half` and `yaw_authority_ahead`
//! (the `mission` preset's values come from this program).
//!
//! `cargo run --release --example yaw_authority`
//!
//! In open water (a 300 m pool), the vehicle first holds u for 20 iterations, then holds
//! (u, r = 1) for 5 more; the turn is the mean of those 5 iterations.

use std::sync::Arc;

use fmu_vehicle::{Scenario, Setpoints, Vehicle, VehicleConfig};

fn turn_per_iteration(u: f64) -> Result<f64, String> {
    let open = r#"{"pool": {"min": [0, 0, 0], "max": [300, 300, 8]},
        "target": {"waypoints": [[2, 2, 2], [8, 2, 2], [5, 8, 3]], "max_speed": 0.2, "speed_period": 100},
        "vehicle": {"position": [150, 150, 3]}}"#;
    let scenario = Arc::new(Scenario::from_json(open, "open water").map_err(|e| e.to_string())?);
    let mut v = Vehicle::new(VehicleConfig::default(), scenario, 0.0).map_err(|e| e.to_string())?;
    v.set_setpoints(Setpoints { u, w: 0.0, r: 0.0 });
    for k in 0..20 {
        v.step(f64::from(k), 1.0).map_err(|e| e.to_string())?;
    }
    v.set_setpoints(Setpoints { u, w: 0.0, r: 1.0 });
    let start = v.state().psi;
    for k in 20..25 {
        v.step(f64::from(k), 1.0).map_err(|e| e.to_string())?;
    }
    Ok((v.state().psi - start) / 5.0)
}

fn main() -> Result<(), String> {
    let rest = turn_per_iteration(0.0)?;
    println!("at surge 0: {rest:.3} rad per iteration at yaw-rate set-point 1");
    for (name, u) in [
        ("yaw_authority_astern", -1.0),
        ("yaw_authority_astern_half", -0.5),
        ("yaw_authority_ahead_half", 0.5),
        ("yaw_authority_ahead", 1.0),
    ] {
        let t = turn_per_iteration(u)?;
        println!(
            "{name} = {:.2}   (surge {u:+.1}: {t:.3} rad per iteration)",
            t / rest
        );
    }
    Ok(())
}
