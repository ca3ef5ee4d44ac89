//! Sonar and camera geometry on hand-built scenes, contacts, and the seeded noise.

use std::sync::Arc;

use fmu_vehicle::geometry::V3;
use fmu_vehicle::sensors::{camera_view, sample, sonar_range, N_SONARS};
use fmu_vehicle::{rng::NoiseRng, Scenario, Setpoints, Vehicle, VehicleConfig, VehicleParams};

/// A 10 m × 10 m × 5 m pool with one pillar of radius 0.5 m at (5, 8) and the vehicle at
/// (7, 5, 2.5) heading north (+x), so the north wall is 3 m ahead.
fn scene() -> Arc<Scenario> {
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [10, 10, 5]},
        "obstacles": [{"type": "cylinder", "center": [5, 8], "radius": 0.5, "z_min": 0, "z_max": 5}],
        "target": {"waypoints": [[2, 2, 2], [3, 2, 2], [2.5, 3, 2]], "max_speed": 0.0, "speed_period": 100},
        "vehicle": {"position": [7, 5, 2.5], "heading": 0}
    }"#;
    Arc::new(Scenario::from_json(json, "scene").unwrap())
}

fn quiet() -> VehicleParams {
    VehicleParams {
        sonar_noise_sd: 0.0,
        camera_noise_rel: 0.0,
        ..VehicleParams::default()
    }
}

fn check_sonars(pos: V3, psi: f64, want: [f64; N_SONARS]) {
    let (p, sc) = (quiet(), scene());
    for (i, w) in want.iter().enumerate() {
        let got = sonar_range(&p, &sc, &pos, psi, i);
        assert!(
            (got - w).abs() < 1e-9,
            "sonar {i} at {pos:?} heading {psi}: got {got}, want {w}"
        );
    }
}

#[test]
fn sonar_ranges_on_a_hand_built_scene() {
    // Order: 0°, +40°, −40°, +90°, −90°, 180°, down. 6 = no echo within range.
    // ±40° beams hit the north wall (3 m ahead); the nearest ray of the cone is 2.5° closer to
    // the wall normal than the centre ray.
    let d40 = 3.0
        / (40.0 - quiet().sonar_half_angle.to_degrees())
            .to_radians()
            .cos();
    check_sonars(
        V3::new(7.0, 5.0, 2.5),
        0.0,
        [3.0, d40, d40, 5.0, 5.0, 6.0, 2.5],
    );
    // Heading east (+y) from (5, 5): the pillar's surface is 2.5 m ahead, the wall behind 5 m.
    check_sonars(
        V3::new(5.0, 5.0, 1.0),
        std::f64::consts::FRAC_PI_2,
        [2.5, 6.0, 6.0, 5.0, 5.0, 5.0, 4.0],
    );
}

/// A 30 m × 20 m × 8 m pool with a block on the bottom around (5, 10) and a pillar at (25, 10).
fn open_pool() -> Arc<Scenario> {
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [30, 20, 8]},
        "obstacles": [
            {"type": "box", "min": [4, 9, 6], "max": [6, 11, 8]},
            {"type": "cylinder", "center": [25, 10], "radius": 0.5, "z_min": 0, "z_max": 8}
        ],
        "target": {"waypoints": [[2, 2, 2], [3, 2, 2], [2.5, 3, 2]], "max_speed": 0.0, "speed_period": 100},
        "vehicle": {"position": [15, 10, 4], "heading": 0}
    }"#;
    Arc::new(Scenario::from_json(json, "open pool").unwrap())
}

#[test]
fn horizontal_sonars_get_no_echo_from_the_surface_or_the_bottom() {
    let (p, sc) = (quiet(), open_pool());
    let all = |pos: V3, psi: f64| -> Vec<f64> {
        (0..N_SONARS)
            .map(|i| sonar_range(&p, &sc, &pos, psi, i))
            .collect()
    };
    // Just below the surface (the vehicle's radius is 0.25 m) and just above the bottom, in the
    // middle of the pool: the walls are ≥ 10 m away, so no horizontal sonar has an echo. A beam
    // with vertical spread would see the surface at 0.25 / sin(2.5°) ≈ 5.7 m.
    for psi in [0.0, 0.7, -2.0] {
        let top = all(V3::new(15.0, 10.0, 0.25), psi);
        assert_eq!(&top[..6], &[6.0; 6], "at the surface, heading {psi}");
        assert_eq!(top[6], 6.0, "down sonar: bottom 7.75 m below");
        let bottom = all(V3::new(15.0, 10.0, 7.75), psi);
        assert_eq!(&bottom[..6], &[6.0; 6], "at the bottom, heading {psi}");
        assert!((bottom[6] - 0.25).abs() < 1e-9, "down sonar: {}", bottom[6]);
    }
    // The fan still spreads in yaw: from (21, 10, 4) the pillar at (25, 10) spans ±7.2°; aim
    // sonar_0 0.5° beside its edge so that only the +2.5° ray of the fan reaches it.
    let pos = V3::new(21.0, 10.0, 4.0);
    let miss = (0.5_f64 / 4.0).asin() + 0.5_f64.to_radians();
    let r = sonar_range(&p, &sc, &pos, -miss, 0);
    assert!(r < 4.0, "fan ray should hit the pillar, got {r}");
    assert!(
        sonar_range(
            &VehicleParams {
                sonar_half_angle: 0.0,
                ..quiet()
            },
            &sc,
            &pos,
            -miss,
            0
        ) == 6.0,
        "the centre ray alone misses the pillar"
    );
    // The down sonar sees an obstacle on the bottom; a horizontal sonar sees it only at its
    // depth: above the block's top (6 m) the horizontal beams pass over it.
    let over = all(V3::new(5.0, 10.0, 3.0), 0.0);
    assert!(
        (over[6] - 3.0).abs() < 1e-9,
        "down sonar over the block: {}",
        over[6]
    );
    let beside = all(V3::new(9.0, 10.0, 7.0), std::f64::consts::PI);
    assert!(
        (beside[0] - 3.0).abs() < 1e-9,
        "block ahead at its depth: {}",
        beside[0]
    );
    let above = all(V3::new(9.0, 10.0, 5.5), std::f64::consts::PI);
    assert_eq!(above[0], 6.0, "0.5 m above the block's top");
}

#[test]
fn a_wall_3_m_ahead_reads_3_m_and_no_echo_reads_exactly_6() {
    let v = Vehicle::new(
        VehicleConfig {
            params: quiet(),
            ..VehicleConfig::default()
        },
        scene(),
        0.0,
    )
    .unwrap();
    let s = v.sensors();
    assert_eq!(s.sonar[0], 3.0, "sonar_0");
    assert_eq!(s.sonar[5], 6.0, "sonar_180: wall 7 m behind");
    // With noise: near the true range, and the no-echo beam still exactly 6 m.
    let noisy = Vehicle::new(VehicleConfig::default(), scene(), 0.0).unwrap();
    let s = noisy.sensors();
    assert_ne!(s.sonar[0], 3.0);
    assert!(
        (s.sonar[0] - 3.0).abs() < 0.25,
        "sonar_0 with σ = 0.05: {}",
        s.sonar[0]
    );
    assert_eq!(s.sonar[5], 6.0);
}

#[test]
fn noisy_sonar_readings_have_the_configured_spread_and_stay_in_range() {
    let (p, sc) = (VehicleParams::default(), scene());
    let mut rng = NoiseRng::new(5);
    let near_wall = V3::new(9.7, 5.0, 2.5); // 0.3 m from the north wall: noise must not go below 0
    let mut sum = 0.0;
    let mut sq = 0.0;
    let n = 2000;
    for _ in 0..n {
        let s = sample(
            &p,
            &sc,
            &V3::new(7.0, 5.0, 2.5),
            0.0,
            &V3::new(2.0, 2.0, 2.0),
            &mut rng,
        );
        sum += s.sonar[0];
        sq += (s.sonar[0] - 3.0).powi(2);
        let s = sample(&p, &sc, &near_wall, 0.0, &V3::new(2.0, 2.0, 2.0), &mut rng);
        assert!(
            s.sonar.iter().all(|r| (0.0..=6.0).contains(r)),
            "{:?}",
            s.sonar
        );
    }
    let (mean, sd) = (sum / f64::from(n), (sq / f64::from(n)).sqrt());
    assert!(
        (mean - 3.0).abs() < 0.01 && (sd - 0.05).abs() < 0.005,
        "mean {mean}, sd {sd}"
    );
}

#[test]
fn camera_visibility_on_a_hand_built_scene() {
    let (p, sc) = (quiet(), scene());
    let at = V3::new(2.0, 5.0, 2.5);
    // (case, vehicle heading, target position, expected body-frame position or None)
    let cases: [(&str, f64, V3, Option<V3>); 7] = [
        (
            "straight ahead",
            0.0,
            V3::new(6.0, 5.0, 2.5),
            Some(V3::new(4.0, 0.0, 0.0)),
        ),
        (
            "ahead, right and below",
            0.0,
            V3::new(6.0, 6.0, 3.5),
            Some(V3::new(4.0, 1.0, 1.0)),
        ),
        (
            "heading east, target ahead",
            std::f64::consts::FRAC_PI_2,
            V3::new(2.0, 7.0, 2.0),
            Some(V3::new(2.0, 0.0, -0.5)),
        ),
        (
            "outside the horizontal field of view (40°)",
            0.0,
            V3::new(5.0, 5.0 + 3.0 * 40f64.to_radians().tan(), 2.5),
            None,
        ),
        (
            "outside the vertical field of view (25°)",
            0.0,
            V3::new(5.0, 5.0, 2.5 + 3.0 * 25f64.to_radians().tan()),
            None,
        ),
        ("behind the vehicle", 0.0, V3::new(1.0, 5.0, 2.5), None),
        (
            "behind the pillar",
            std::f64::consts::FRAC_PI_2,
            V3::new(2.0, 9.5, 2.5),
            Some(V3::new(4.5, 0.0, 0.0)),
        ),
    ];
    for (name, psi, target, want) in cases {
        let got = camera_view(&p, &sc, &at, psi, &target);
        match (got, want) {
            (Some(g), Some(w)) => assert!((g - w).norm() < 1e-12, "{name}: got {g:?}, want {w:?}"),
            (None, None) => {}
            _ => panic!("{name}: got {got:?}, want {want:?}"),
        }
    }
    // The pillar at (5, 8) hides a target behind it, seen from the west along y = 8.
    let from = V3::new(1.0, 8.0, 2.5);
    assert!(
        camera_view(&p, &sc, &from, 0.0, &V3::new(8.0, 8.0, 2.5)).is_none(),
        "occluded by the pillar"
    );
    assert!(
        camera_view(&p, &sc, &from, 0.0, &V3::new(4.0, 8.0, 2.5)).is_some(),
        "in front of the pillar"
    );
}

#[test]
fn camera_range_is_20_m() {
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [40, 10, 5]},
        "target": {"waypoints": [[2, 2, 2], [3, 2, 2], [2.5, 3, 2]], "max_speed": 0.0, "speed_period": 100},
        "vehicle": {"position": [1, 5, 2.5], "heading": 0}
    }"#;
    let sc = Scenario::from_json(json, "long pool").unwrap();
    let p = quiet();
    let at = V3::new(1.0, 5.0, 2.5);
    assert!(
        camera_view(&p, &sc, &at, 0.0, &V3::new(20.9, 5.0, 2.5)).is_some(),
        "19.9 m"
    );
    assert!(
        camera_view(&p, &sc, &at, 0.0, &V3::new(21.1, 5.0, 2.5)).is_none(),
        "20.1 m"
    );
}

#[test]
fn camera_noise_is_proportional_to_distance_and_zero_when_not_visible() {
    let (p, sc) = (VehicleParams::default(), scene());
    let mut rng = NoiseRng::new(9);
    let at = V3::new(1.0, 5.0, 2.5);
    let mut sq = 0.0;
    let n = 2000;
    for _ in 0..n {
        let s = sample(&p, &sc, &at, 0.0, &V3::new(6.0, 5.0, 2.5), &mut rng);
        assert!(s.target_visible);
        sq += (s.target_body[0] - 5.0).powi(2);
        let hidden = sample(
            &p,
            &sc,
            &at,
            std::f64::consts::PI,
            &V3::new(6.0, 5.0, 2.5),
            &mut rng,
        );
        assert!(!hidden.target_visible);
        assert_eq!(hidden.target_body, [0.0; 3]);
    }
    let sd = (sq / f64::from(n)).sqrt();
    assert!(
        (sd - 0.02 * 5.0).abs() < 0.01,
        "camera noise sd at 5 m: {sd}"
    );
}

fn distance_to_pillar(v: &Vehicle) -> f64 {
    let s = v.state();
    (s.x - 5.0).hypot(s.y - 8.0)
}

#[test]
fn collisions_count_once_per_contact_and_never_penetrate() {
    let mut v = Vehicle::new(VehicleConfig::default(), scene(), 0.0).unwrap();
    let r = v.config().params.radius;
    let mut t = 0.0;
    let mut step = |v: &mut Vehicle, seconds: u32| {
        for _ in 0..seconds {
            v.step(t, 1.0).unwrap();
            t += 1.0;
            assert!(
                v.state().x <= 10.0 - r + 1e-12,
                "through the north wall: x = {}",
                v.state().x
            );
            assert!(distance_to_pillar(v) >= 0.5 + r - 1e-9, "inside the pillar");
        }
    };
    // Full ahead into the north wall, 3 m away, and keep pushing.
    v.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    step(&mut v, 30);
    assert_eq!(v.collisions(), 1, "pushing against the wall is one contact");
    assert!(
        (v.state().x - (10.0 - r)).abs() < 1e-9,
        "resting on the wall at x = {}",
        v.state().x
    );
    assert!(
        v.state().u.abs() < 1e-9,
        "normal velocity removed: u = {}",
        v.state().u
    );
    // Back off, then hit it again: a second contact.
    v.set_setpoints(Setpoints {
        u: -1.0,
        ..Setpoints::default()
    });
    step(&mut v, 5);
    assert_eq!(v.collisions(), 1);
    v.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    step(&mut v, 20);
    assert_eq!(v.collisions(), 2);
}

#[test]
fn contact_with_a_pillar_slides_without_penetrating() {
    // Aim at the pillar slightly off centre: the vehicle touches it once and slides around.
    let json = r#"{
        "pool": {"min": [0, 0, 0], "max": [10, 10, 5]},
        "obstacles": [{"type": "cylinder", "center": [5, 8], "radius": 0.5, "z_min": 0, "z_max": 5}],
        "target": {"waypoints": [[2, 2, 2], [3, 2, 2], [2.5, 3, 2]], "max_speed": 0.0, "speed_period": 100},
        "vehicle": {"position": [1, 7.9, 2.5], "heading": 0}
    }"#;
    let sc = Arc::new(Scenario::from_json(json, "pillar").unwrap());
    let mut v = Vehicle::new(VehicleConfig::default(), sc, 0.0).unwrap();
    v.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    let mut closest = f64::INFINITY;
    for n in 0..15 {
        v.step(f64::from(n), 1.0).unwrap();
        closest = closest.min(distance_to_pillar(&v));
    }
    assert!(
        v.state().x > 5.0 && v.state().x < 9.0,
        "slid past the pillar, not yet at the wall: {:?}",
        v.state()
    );
    assert!(
        closest >= 0.75 - 1e-9,
        "centre came within {closest} m of the pillar axis"
    );
    assert!(closest < 0.75 + 1e-6, "it did touch the pillar: {closest}");
    assert_eq!(v.collisions(), 1, "{:?}", v.state());
}

fn sonar_trace(seed: i32) -> Vec<u64> {
    let sc = Scenario::default_shared();
    let mut v = Vehicle::new(
        VehicleConfig {
            seed,
            ..VehicleConfig::default()
        },
        sc,
        0.0,
    )
    .unwrap();
    v.set_setpoints(Setpoints {
        u: 0.5,
        w: 0.1,
        r: 0.2,
    });
    let mut out = Vec::new();
    for n in 0..200 {
        v.step(f64::from(n), 1.0).unwrap();
        out.extend(v.sensors().sonar.iter().map(|x| x.to_bits()));
        out.extend(v.sensors().target_body.iter().map(|x| x.to_bits()));
    }
    out
}

#[test]
fn same_seed_same_outputs_different_seed_different() {
    assert_eq!(sonar_trace(3), sonar_trace(3));
    assert_ne!(sonar_trace(3), sonar_trace(4));
}

#[test]
fn sensors_are_sampled_at_the_sensor_period_and_held() {
    let config = VehicleConfig {
        sensor_period: 1.0,
        ..VehicleConfig::default()
    };
    let mut v = Vehicle::new(config, Scenario::default_shared(), 0.0).unwrap();
    v.set_setpoints(Setpoints {
        u: 1.0,
        ..Setpoints::default()
    });
    let mut prev = *v.sensors();
    for k in 1..=40 {
        let t = f64::from(k - 1) * 0.25;
        v.step(t, 0.25).unwrap();
        let now = *v.sensors();
        if k % 4 == 0 {
            assert_ne!(now, prev, "a new sample at t = {}", t + 0.25);
        } else {
            assert_eq!(now, prev, "held between samples at t = {}", t + 0.25);
        }
        prev = now;
    }
}

#[test]
fn a_snapshot_continues_bit_identically() {
    let mut v = Vehicle::new(
        VehicleConfig {
            seed: 11,
            ..VehicleConfig::default()
        },
        Scenario::default_shared(),
        0.0,
    )
    .unwrap();
    v.set_setpoints(Setpoints {
        u: 1.0,
        w: 0.2,
        r: 0.3,
    });
    for n in 0..50 {
        v.step(f64::from(n), 1.0).unwrap();
    }
    let snap = v.snapshot();
    let run = |v: &mut Vehicle| {
        (50..150)
            .flat_map(|n| {
                v.step(f64::from(n), 1.0).unwrap();
                let mut bits: Vec<u64> = v.state().to_array().iter().map(|x| x.to_bits()).collect();
                bits.extend(v.sensors().sonar.iter().map(|x| x.to_bits()));
                bits.push(u64::from(v.collisions()));
                bits
            })
            .collect::<Vec<_>>()
    };
    let first = run(&mut v);
    let mut other = Vehicle::new(
        VehicleConfig {
            seed: 11,
            ..VehicleConfig::default()
        },
        Scenario::default_shared(),
        0.0,
    )
    .unwrap();
    other.restore(&snap).unwrap();
    assert_eq!(first, run(&mut other));
}
