//! The physics against closed forms, with thrust given directly, and the onboard controller.

use std::sync::Arc;

use fmu_vehicle::{Scenario, Setpoints, State, Vehicle, VehicleConfig, VehicleParams};

/// An empty 1 km pool, 100 m deep, with the vehicle in the middle heading north.
fn open_water() -> Arc<Scenario> {
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [1000, 1000, 100]},
        "target": {"waypoints": [[10, 10, 5], [20, 10, 5], [15, 20, 5]], "max_speed": 0.2, "speed_period": 100},
        "vehicle": {"position": [500, 500, 50], "heading": 0}
    }"#;
    Arc::new(Scenario::from_json(json, "open water").unwrap())
}

fn vehicle(scenario: Arc<Scenario>, internal_step: f64) -> Vehicle {
    let config = VehicleConfig {
        internal_step,
        ..VehicleConfig::default()
    };
    Vehicle::new(config, scenario, 0.0).unwrap()
}

fn run(v: &mut Vehicle, seconds: u32) {
    for n in 0..seconds {
        v.step(f64::from(n), 1.0).unwrap();
    }
}

/// Reads one velocity of the state.
type Velocity = fn(&State) -> f64;

/// Positive root of a·s² + b·s = f: the speed where the force f equals the damping.
fn terminal(a: f64, b: f64, f: f64) -> f64 {
    (-b + (b * b + 4.0 * a * f).sqrt()) / (2.0 * a)
}

#[test]
fn direct_thrust_settles_at_the_closed_form_terminal_speeds() {
    let p = VehicleParams::default();
    let surge = terminal(-p.x_uu, -p.x_u, 2.0 * p.thrust_fwd);
    assert!(
        (surge - 0.513).abs() < 1e-3,
        "nominal top surge speed ≈ 0.51 m/s, got {surge}"
    );
    // (name, thruster commands, which velocity, closed-form value)
    let cases: [(&str, [f64; 4], Velocity, f64); 5] = [
        ("surge forward", [1.0, 1.0, 0.0, 0.0], |s| s.u, surge),
        (
            "surge reverse",
            [-1.0, -1.0, 0.0, 0.0],
            |s| s.u,
            -terminal(-p.x_uu, -p.x_u, 2.0 * p.thrust_rev),
        ),
        (
            "heave down (against buoyancy)",
            [0.0, 0.0, 1.0, 1.0],
            |s| s.w,
            terminal(-p.z_ww, -p.z_w, 2.0 * p.thrust_fwd - p.buoyancy_margin),
        ),
        (
            "heave up (with buoyancy)",
            [0.0, 0.0, -1.0, -1.0],
            |s| s.w,
            -terminal(-p.z_ww, -p.z_w, 2.0 * p.thrust_rev + p.buoyancy_margin),
        ),
        (
            "yaw to starboard",
            [1.0, -1.0, 0.0, 0.0],
            |s| s.r,
            terminal(
                -p.n_rr,
                -p.n_r,
                p.thruster_arm * (p.thrust_fwd + p.thrust_rev),
            ),
        ),
    ];
    for (name, commands, get, want) in cases {
        let mut v = vehicle(open_water(), 0.01);
        v.set_commands(commands);
        run(&mut v, 60);
        let got = get(v.state());
        assert!(
            (got - want).abs() < 1e-6,
            "{name}: settled at {got}, closed form {want}"
        );
        assert_eq!(v.collisions(), 0, "{name}: touched a wall");
    }
}

#[test]
fn without_thrust_the_vehicle_rises_and_stops_at_the_surface() {
    let mut v = vehicle(Scenario::default_shared(), 0.01);
    v.set_commands([0.0; 4]);
    let z0 = v.state().z;
    let mut last = z0;
    for n in 0..200 {
        v.step(f64::from(n), 1.0).unwrap();
        let z = v.state().z;
        assert!(
            z <= last + 1e-12,
            "depth increased at t = {n}: {last} → {z}"
        );
        assert!(
            z >= v.config().params.radius - 1e-12,
            "broke the surface: z = {z}"
        );
        last = z;
    }
    let s = v.state();
    assert!(
        (s.z - v.config().params.radius).abs() < 1e-12,
        "resting depth {} (sphere touching the surface)",
        s.z
    );
    assert!(s.w.abs() < 1e-12, "still moving vertically: w = {}", s.w);
    assert_eq!(
        v.collisions(),
        0,
        "reaching the surface is a contact, not a collision"
    );
}

/// Largest position difference between internal steps 0.01 s and 0.001 s over 100 s, with the
/// drive chosen by `drive(k)` for the k-th 10 s interval.
fn rk4_difference(params: VehicleParams, drive: impl Fn(&mut Vehicle, f64)) -> (f64, f64) {
    let make = |dt| {
        let config = VehicleConfig {
            internal_step: dt,
            params,
            ..VehicleConfig::default()
        };
        Vehicle::new(config, open_water(), 0.0).unwrap()
    };
    let (mut coarse, mut fine) = (make(0.01), make(0.001));
    let mut worst: f64 = 0.0;
    for n in 0..100 {
        let k = f64::from(n / 10);
        drive(&mut coarse, k);
        drive(&mut fine, k);
        coarse.step(f64::from(n), 1.0).unwrap();
        fine.step(f64::from(n), 1.0).unwrap();
        let (a, b) = (coarse.state(), fine.state());
        worst = worst.max(((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt());
    }
    let moved = (coarse.state().x - 500.0).hypot(coarse.state().y - 500.0);
    (worst, moved)
}

#[test]
fn rk4_at_10_ms_agrees_with_1_ms_over_100_s() {
    // Thrust given directly, changing every 10 s (turns, dives, reversals).
    let (worst, moved) = rk4_difference(VehicleParams::default(), |v, k| {
        v.set_commands([
            (0.7 * k).sin(),
            (0.7 * k + 1.0).sin(),
            (1.3 * k).cos(),
            (1.3 * k).cos(),
        ]);
    });
    assert!(
        moved > 5.0,
        "the profile should move the vehicle, moved {moved} m"
    );
    assert!(
        worst < 1e-6,
        "RK4 0.01 s vs 0.001 s: largest position difference {worst:e} m"
    );
}

#[test]
fn rk4_with_the_onboard_controller_converges_to_a_looser_bound() {
    // The thrust saturation, the anti-windup and the dead zone are not smooth, so RK4 loses
    // its order around each switching instant: measured 1.8e-5 m, asserted below 1e-4 m.
    let (worst, moved) = rk4_difference(VehicleParams::default(), |v, k| {
        v.set_setpoints(Setpoints {
            u: (0.7 * k).sin(),
            w: 0.5 * (1.3 * k).cos(),
            r: (0.4 * k).sin(),
        })
    });
    assert!(
        moved > 5.0,
        "the profile should move the vehicle, moved {moved} m"
    );
    assert!(
        worst < 1e-4,
        "RK4 0.01 s vs 0.001 s with the controller: {worst:e} m"
    );
}

#[test]
fn onboard_controller_reaches_each_full_setpoint_within_2_percent() {
    let p = VehicleParams::default();
    // (name, set-points, which velocity, target)
    let cases: [(&str, Setpoints, Velocity, f64); 6] = [
        (
            "surge +1",
            Setpoints {
                u: 1.0,
                ..Setpoints::default()
            },
            |s| s.u,
            p.u_max,
        ),
        // Full reverse thrust only reaches the reverse terminal speed (< u_max): thrust-limited.
        (
            "surge -1 (thrust-limited)",
            Setpoints {
                u: -1.0,
                ..Setpoints::default()
            },
            |s| s.u,
            -terminal(-p.x_uu, -p.x_u, 2.0 * p.thrust_rev),
        ),
        (
            "heave +1 (down)",
            Setpoints {
                w: 1.0,
                ..Setpoints::default()
            },
            |s| s.w,
            p.w_max,
        ),
        // Rising at 0.4 m/s needs 8.6 N of reverse thrust; the two thrusters give 8 N.
        (
            "heave -1 (up, thrust-limited)",
            Setpoints {
                w: -1.0,
                ..Setpoints::default()
            },
            |s| s.w,
            -terminal(-p.z_ww, -p.z_w, 2.0 * p.thrust_rev + p.buoyancy_margin),
        ),
        (
            "yaw +1",
            Setpoints {
                r: 1.0,
                ..Setpoints::default()
            },
            |s| s.r,
            p.r_max,
        ),
        (
            "surge 0.5",
            Setpoints {
                u: 0.5,
                ..Setpoints::default()
            },
            |s| s.u,
            0.5 * p.u_max,
        ),
    ];
    for (name, sp, get, want) in cases {
        let mut v = vehicle(open_water(), 0.01);
        v.set_setpoints(sp);
        run(&mut v, 30);
        for n in 30..40 {
            v.step(f64::from(n), 1.0).unwrap();
            let got = get(v.state());
            assert!(
                (got - want).abs() <= 0.02 * want.abs(),
                "{name}: {got} at t = {}, want {want} ± 2 %",
                n + 1
            );
        }
    }
}

#[test]
fn onboard_controller_settles_quickly() {
    let mut v = vehicle(open_water(), 0.01);
    v.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    run(&mut v, 10);
    assert!(
        (v.state().u - 0.5).abs() < 0.01,
        "surge after 10 s: {}",
        v.state().u
    );
}

#[test]
fn zero_setpoints_hold_the_vehicle_at_its_depth() {
    // From trim, and from thrusters at rest (the controller must catch the buoyancy).
    for (name, start_in_trim) in [("from trim", true), ("thrusters off at start", false)] {
        let mut v = vehicle(open_water(), 0.01);
        if !start_in_trim {
            let mut s = *v.state();
            s.thrust = [0.0; 4];
            v.set_state(s);
        }
        let z0 = v.state().z;
        v.set_setpoints(Setpoints::default());
        let mut max_dev: f64 = 0.0;
        for n in 0..300 {
            v.step(f64::from(n), 1.0).unwrap();
            max_dev = max_dev.max((v.state().z - z0).abs());
        }
        let s = v.state();
        assert!(max_dev < 0.02, "{name}: depth moved up to {max_dev} m");
        assert!(
            s.w.abs() < 1e-6 && s.u.abs() < 1e-9 && s.r.abs() < 1e-9,
            "{name}: still moving {s:?}"
        );
        assert!(
            (s.x - 500.0).abs() < 1e-9 && (s.y - 500.0).abs() < 1e-9,
            "{name}: drifted horizontally"
        );
    }
}

#[test]
fn step_size_does_not_change_the_trajectory() {
    // One 1 s step or ten 0.1 s steps: the same sub-step grid, so the same trajectory.
    let mut a = vehicle(open_water(), 0.01);
    let mut b = vehicle(open_water(), 0.01);
    let sp = Setpoints {
        u: 0.8,
        w: -0.3,
        r: 0.6,
    };
    a.set_setpoints(sp);
    b.set_setpoints(sp);
    for n in 0..20 {
        a.step(f64::from(n), 1.0).unwrap();
        for k in 0..10 {
            b.step(f64::from(n) + f64::from(k) * 0.1, 0.1).unwrap();
        }
    }
    let (sa, sb) = (a.state().to_array(), b.state().to_array());
    for i in 0..sa.len() {
        assert!(
            (sa[i] - sb[i]).abs() < 1e-9,
            "state {i}: {} vs {}",
            sa[i],
            sb[i]
        );
    }
    assert!((b.time() - 20.0).abs() < 1e-12);
}

#[test]
fn invalid_configuration_is_an_error_naming_the_parameter() {
    let cases = [
        (
            VehicleConfig {
                internal_step: 0.0,
                ..VehicleConfig::default()
            },
            "internal_step",
        ),
        (
            VehicleConfig {
                sensor_period: -1.0,
                ..VehicleConfig::default()
            },
            "sensor_period",
        ),
        (
            VehicleConfig {
                params: VehicleParams {
                    thruster_tau: f64::NAN,
                    ..VehicleParams::default()
                },
                ..VehicleConfig::default()
            },
            "thruster_tau",
        ),
    ];
    for (config, name) in cases {
        let e = Vehicle::new(config, open_water(), 0.0).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
    let mut v = vehicle(open_water(), 0.01);
    assert!(v.step(0.0, 0.0).is_err());
    assert!(v.step(0.0, f64::INFINITY).is_err());
}
