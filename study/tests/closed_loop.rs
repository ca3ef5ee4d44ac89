//! Sign conventions end to end, in closed loop with the vehicle library (`fmu_vehicle`):
//! a positive yaw-rate set-point turns the prow towards a target the camera reports at
//! positive Y (starboard), which target following codes as a positive yaw angle; a positive
//! heave set-point moves the vehicle towards a target reported at positive Z (below); target
//! recovery spins towards the side where the target was last seen and finds it again within a
//! fraction of a turn. The vehicle starts at the default scenario's initial pose, turned so the
//! target sits at a chosen bearing; sensor noise is off. (In the study, beside the one wiring of
//! the vehicle's sensors to the controller, `uris_study::wiring`.)

use fmu_controller::learners::TF_H;
use fmu_controller::recovery::Recovery;
use fmu_controller::{Config, Sensors};
use fmu_vehicle::{Scenario, Setpoints, Vehicle, VehicleConfig, VehicleParams};

/// A noise-free vehicle at the default initial pose, turned so that the target is at body
/// bearing `bearing_deg` (positive towards starboard), at rest.
fn vehicle_with_target_at(bearing_deg: f64) -> Vehicle {
    let config = VehicleConfig {
        params: VehicleParams {
            sonar_noise_sd: 0.0,
            camera_noise_rel: 0.0,
            ..VehicleParams::default()
        },
        ..VehicleConfig::default()
    };
    let mut v = Vehicle::new(config, Scenario::default_shared(), 0.0).unwrap();
    let target = v.target_position();
    let mut s = *v.state();
    s.psi = (target.y - s.y).atan2(target.x - s.x) - bearing_deg.to_radians();
    v.set_state(s);
    v
}

fn sensors(v: &Vehicle) -> Sensors {
    uris_study::wiring::controller_sensors(v.sensors())
}

/// Steps `n` iterations of 1 s at the set-points; returns the sensors after each.
fn drive(v: &mut Vehicle, sp: Setpoints, n: usize) -> Vec<Sensors> {
    (0..n)
        .map(|_| {
            v.set_setpoints(sp);
            let t = v.time();
            v.step(t, 1.0).unwrap();
            sensors(v)
        })
        .collect()
}

fn bearing_deg(s: &Sensors) -> f64 {
    s.target[1].atan2(s.target[0]).to_degrees()
}

/// TF-h's yaw bin of a visible target (bin 5 is the centre, higher bins are starboard).
fn yaw_bin(s: &Sensors) -> usize {
    TF_H.observe(s).state % 11
}

#[test]
fn yaw_rate_of_the_camera_side_turns_towards_the_target() {
    for side in [1.0, -1.0] {
        let mut v = vehicle_with_target_at(side * 20.0);
        let before = drive(&mut v, Setpoints::default(), 1)[0];
        assert!(before.target_visible, "side {side}: {before:?}");
        assert_eq!(before.target[1].signum(), side, "camera Y sign: {before:?}");
        let b0 = bearing_deg(&before);
        assert!((b0 - side * 20.0).abs() < 2.0, "bearing {b0}");
        if side > 0.0 {
            assert!(yaw_bin(&before) > 5);
        } else {
            assert!(yaw_bin(&before) < 5);
        }
        // Turn towards the side of the camera's Y for one iteration: r > 0 is to starboard.
        let after = drive(
            &mut v,
            Setpoints {
                r: side * 0.5,
                ..Setpoints::default()
            },
            1,
        )[0];
        assert!(after.target_visible, "side {side}: {after:?}");
        let b1 = bearing_deg(&after);
        // The target's bearing moves towards the prow by several degrees.
        assert!(
            side * b1 < side * b0 - 3.0,
            "side {side}: bearing {b0} → {b1}"
        );
    }
}

#[test]
fn positive_heave_moves_towards_a_target_below() {
    let mut v = vehicle_with_target_at(0.0);
    let z0 = v.state().z;
    let before = drive(&mut v, Setpoints::default(), 1)[0];
    assert!(before.target_visible);
    let after = drive(
        &mut v,
        Setpoints {
            w: 0.5,
            ..Setpoints::default()
        },
        2,
    )[1];
    assert!(
        v.state().z > z0 + 0.1,
        "w > 0 dives: z {z0} → {}",
        v.state().z
    );
    assert!(after.target_visible);
    // Body Z (+ down) of the target falls by what the vehicle dived.
    let dz = (before.target[2] - after.target[2]) - (v.state().z - z0);
    assert!(
        dz.abs() < 0.1,
        "target Z {:?} → {:?}",
        before.target,
        after.target
    );
}

/// Iterations of target recovery until the target is in view again, after a sighting at the
/// body-frame side `seen_side` (sign of Y) and with the target really at `bearing` degrees.
fn recovery_iterations(bearing: f64, seen_side: f64) -> Option<usize> {
    let cfg = Config::default();
    let mut rec = Recovery::new(
        cfg.recovery_r,
        cfg.recovery_w,
        cfg.recovery_w_distance,
        Recovery::turn_iterations(cfg.recovery_r, cfg.recovery_r_angle),
        cfg.recovery_u,
    );
    rec.observe(&Sensors {
        target_visible: true,
        target: [6.0, seen_side * 3.0, 0.0],
        ..Sensors::default()
    });
    let mut v = vehicle_with_target_at(bearing);
    let mut s = drive(&mut v, Setpoints::default(), 1)[0];
    assert!(!s.target_visible, "{bearing}° is outside the field of view");
    for k in 1..=30 {
        rec.observe(&s);
        let [u, r] = rec.horizontal();
        s = drive(
            &mut v,
            Setpoints {
                u,
                r,
                w: rec.vertical(),
            },
            1,
        )[0];
        if s.target_visible {
            return Some(k);
        }
    }
    None
}

#[test]
fn recovery_spins_towards_the_side_the_target_was_last_seen() {
    for side in [1.0, -1.0] {
        // The target left the field of view on `side` and is now 50° off the prow there.
        let right = recovery_iterations(side * 50.0, side).unwrap();
        assert!(right <= 2, "side {side}: {right} iterations");
        // Spinning the other way round needs most of a turn: the test can tell the two apart.
        let wrong = recovery_iterations(side * 50.0, -side);
        assert!(wrong.is_none_or(|k| k >= 6), "side {side}: {wrong:?}");
    }
}
