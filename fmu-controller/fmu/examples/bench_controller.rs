//! Benchmark of one controller step through the exported C functions, as an importer runs it:
//! `fmi2SetReal` (10 sensors), `fmi2SetBoolean` (target_visible), `fmi2DoStep`, `fmi2GetReal`
//! (the 3 set-points) per step; all four learners, default sparse traces (cut-off 1e-4).
//!
//! `cargo run --release -p uris_controller --example bench_controller [steps] [batches]`
//! (defaults: 200000 steps in 10 batches). Prints the median per-step time over the batches.

use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::time::Instant;

use fmi2::types::*;
use fmi2::Model;
use uris_controller::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeInstance,
    fmi2GetReal, fmi2Instantiate, fmi2SetBoolean, fmi2SetReal, fmi2SetupExperiment, fmi2Terminate,
    vr, ControllerFmu,
};

fn main() {
    let mut args = std::env::args()
        .skip(1)
        .map(|a| a.parse::<usize>().expect("steps and batches are integers"));
    let steps = args.next().unwrap_or(200_000);
    let batches = args.next().unwrap_or(10).max(1);
    let per_batch = (steps / batches).max(1);

    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let name = CString::new("bench").unwrap();
    let guid = CString::new(fmi2::xml::guid(ControllerFmu::info())).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            null(),
            &callbacks,
            fmi2False,
            fmi2False,
        )
    };
    assert!(!c.is_null(), "fmi2Instantiate failed");
    let ok = fmi2Status::fmi2OK;
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            ok
        );
        assert_eq!(fmi2EnterInitializationMode(c), ok);
        assert_eq!(fmi2ExitInitializationMode(c), ok);
    }

    let sensor_vrs: [fmi2ValueReference; 10] = [
        0,
        1,
        2,
        3,
        4,
        5,
        vr::SONAR_DOWN,
        vr::TARGET_X,
        vr::TARGET_X + 1,
        vr::TARGET_X + 2,
    ];
    let out_vrs = [vr::U, vr::W, vr::R];
    let visible_vr = vr::TARGET_VISIBLE;
    let mut out = [0.0; 3];
    let mut checksum = 0.0;
    let mut per_step_ns = Vec::with_capacity(batches);
    let mut n = 0usize;
    for _ in 0..batches {
        let start = Instant::now();
        for _ in 0..per_batch {
            let (reals, visible) = sensors_at(n);
            let visible = if visible { fmi2True } else { fmi2False };
            unsafe {
                assert_eq!(
                    fmi2SetReal(c, sensor_vrs.as_ptr(), sensor_vrs.len(), reals.as_ptr()),
                    ok
                );
                assert_eq!(fmi2SetBoolean(c, &visible_vr, 1, &visible), ok);
                assert_eq!(fmi2DoStep(c, n as f64, 1.0, fmi2True), ok);
                assert_eq!(
                    fmi2GetReal(c, out_vrs.as_ptr(), out_vrs.len(), out.as_mut_ptr()),
                    ok
                );
            }
            checksum += out[0] + out[1] + out[2];
            n += 1;
        }
        per_step_ns.push(start.elapsed().as_nanos() as f64 / per_batch as f64);
    }
    let mut null_q = [0.0; 4];
    let null_vrs: Vec<fmi2ValueReference> = (0..4).map(|l| vr::STATS + 4 * l + 2).collect();
    unsafe {
        assert_eq!(
            fmi2GetReal(c, null_vrs.as_ptr(), 4, null_q.as_mut_ptr()),
            ok
        );
        assert_eq!(fmi2Terminate(c), ok);
        fmi2FreeInstance(c);
    }
    let mut sorted = per_step_ns.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    println!("uris_controller C-ABI step: {n} steps in {batches} batches of {per_batch}");
    println!(
        "per-step time per batch (µs): {}",
        per_step_ns
            .iter()
            .map(|t| format!("{:.3}", t / 1000.0))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!("median per step: {:.3} µs (target < 5 µs)", median / 1000.0);
    println!(
        "never-updated shares oa_h oa_v tf_h tf_v: {null_q:.3?}; set-point checksum {checksum:.3}"
    );
}

/// Varied, realistic sensor values: obstacles approach and recede on different sonars, the
/// bottom comes and goes, the target wanders around the desired position and out of view.
fn sensors_at(k: usize) -> ([f64; 10], bool) {
    let t = k as f64;
    let mut r = [0.0; 10];
    for (i, x) in r.iter_mut().take(6).enumerate() {
        *x = (4.0 + 4.0 * (0.013 * t + 0.3 * i as f64).sin() + 0.05 * (1.7 * t + i as f64).sin())
            .clamp(0.0, 6.0);
    }
    r[6] = (3.5 + 3.5 * (0.007 * t).cos()).min(6.0);
    let visible = (0.005 * t).sin() > -0.3;
    if visible {
        r[7] = 4.0 + 8.0 * (0.011 * t).sin().abs();
        r[8] = 2.5 * (0.017 * t).cos();
        r[9] = 1.5 * (0.023 * t).sin();
    }
    (r, visible)
}
