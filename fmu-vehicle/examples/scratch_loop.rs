use fmu_vehicle::dynamics::{Drive, PreparedDrive, State};
use fmu_vehicle::rk4::rk4_step_free;
use fmu_vehicle::{Coefficients, Scenario, Setpoints, Vehicle, VehicleConfig, VehicleParams};
use std::time::Instant;
fn main() {
    let c = Coefficients::new(&VehicleParams::default());
    let n = 10_000_000u64;
    let scen = std::sync::Arc::new(match std::env::var("SCEN") {
        Ok(f) => Scenario::from_file(std::path::Path::new(&f)).unwrap(),
        Err(_) => (*Scenario::default_shared()).clone(),
    });
    let period: f64 = std::env::var("PERIOD")
        .map(|s| s.parse().unwrap())
        .unwrap_or(1.0);
    let settle = std::env::var_os("SETTLE").is_some();
    for _ in 0..3 {
        let mut s = State {
            z: 3.0,
            ..State::default()
        };
        let mut sc = s.psi.sin_cos();
        let t0 = Instant::now();
        for k in 0..n / 100 {
            let t = k as f64;
            let d = PreparedDrive::new(
                &c,
                &Drive::Setpoints(Setpoints {
                    u: (t * 0.013).sin(),
                    w: 0.3 * (t * 0.007).cos(),
                    r: 0.5 * (t * 0.021).sin(),
                }),
            );
            for _ in 0..100 {
                (s, sc) = rk4_step_free(&c, &s, &d, sc, std::hint::black_box(0.01));
                if settle {
                    for v in [&mut s.u, &mut s.v, &mut s.w, &mut s.r] {
                        if v.abs() < 1e-145 {
                            *v = 0.0f64.copysign(*v);
                        }
                    }
                }
            }
        }
        let el = t0.elapsed().as_secs_f64();
        let cfg = VehicleConfig {
            sensor_period: period,
            ..VehicleConfig::default()
        };
        let mut v = Vehicle::new(cfg, scen.clone(), 0.0).unwrap();
        let t1 = Instant::now();
        for k in 0..n / 100 {
            let t = k as f64;
            v.set_setpoints(Setpoints {
                u: (t * 0.013).sin(),
                w: 0.3 * (t * 0.007).cos(),
                r: 0.5 * (t * 0.021).sin(),
            });
            v.step(t, 1.0).unwrap();
        }
        let el1 = t1.elapsed().as_secs_f64();
        println!(
            "rk4 {:.1} ns, vehicle {:.1} ns per sub-step, collisions {} ({})",
            el / n as f64 * 1e9,
            el1 / n as f64 * 1e9,
            v.collisions(),
            s.x + sc.0
        );
    }
}
