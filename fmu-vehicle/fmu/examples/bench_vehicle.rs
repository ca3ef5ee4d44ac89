//! Benchmark of the vehicle alone through its exported C functions: 100,000 `fmi2DoStep` of
//! 1 s (10 million internal RK4 steps at 0.01 s), reading every output after each step, with
//! the set-points changed every step. Prints each run's wall time and the median of three.
//!
//!     cargo run --release -p uris_vehicle --example bench_vehicle [steps]

use std::ffi::CString;
use std::time::Instant;

use fmi2::types::{fmi2CallbackFunctions, fmi2Status, fmi2True};
use fmi2::{Causality, Model, VarType};
use uris_vehicle::VehicleFmu;

fn check(what: &str, s: fmi2Status) {
    assert!(s == fmi2Status::fmi2OK, "{what} returned {s:?}");
}

fn run(steps: u32) -> (f64, f64) {
    let info = VehicleFmu::info();
    let outputs = |ty| {
        info.variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == ty)
            .map(|v| v.vr)
            .collect::<Vec<_>>()
    };
    let (reals, ints, bools) = (
        outputs(VarType::Real),
        outputs(VarType::Integer),
        outputs(VarType::Boolean),
    );
    let name = CString::new("bench").unwrap();
    let guid = CString::new(fmi2::xml::guid(info)).unwrap();
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let mut real_values = vec![0.0; reals.len()];
    let mut int_values = vec![0; ints.len()];
    let mut bool_values = vec![0; bools.len()];
    let inputs = [1u32, 2, 3];
    let mut checksum = 0.0;
    // SAFETY: every pointer passed is valid for the call; the component is freed at the end.
    unsafe {
        let c = uris_vehicle::fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "fmi2Instantiate failed");
        check(
            "fmi2SetupExperiment",
            uris_vehicle::fmi2SetupExperiment(c, 0, 0.0, 0.0, fmi2True, f64::from(steps)),
        );
        check(
            "fmi2EnterInitializationMode",
            uris_vehicle::fmi2EnterInitializationMode(c),
        );
        check(
            "fmi2ExitInitializationMode",
            uris_vehicle::fmi2ExitInitializationMode(c),
        );
        let start = Instant::now();
        for n in 0..steps {
            let t = f64::from(n);
            // A slowly varying manoeuvre so that contacts, sensors and the controller all work.
            let sp = [
                (t * 0.013).sin(),
                0.3 * (t * 0.007).cos(),
                0.5 * (t * 0.021).sin(),
            ];
            check(
                "fmi2SetReal",
                uris_vehicle::fmi2SetReal(c, inputs.as_ptr(), 3, sp.as_ptr()),
            );
            check("fmi2DoStep", uris_vehicle::fmi2DoStep(c, t, 1.0, fmi2True));
            check(
                "fmi2GetReal",
                uris_vehicle::fmi2GetReal(c, reals.as_ptr(), reals.len(), real_values.as_mut_ptr()),
            );
            check(
                "fmi2GetInteger",
                uris_vehicle::fmi2GetInteger(c, ints.as_ptr(), ints.len(), int_values.as_mut_ptr()),
            );
            check(
                "fmi2GetBoolean",
                uris_vehicle::fmi2GetBoolean(
                    c,
                    bools.as_ptr(),
                    bools.len(),
                    bool_values.as_mut_ptr(),
                ),
            );
            checksum += real_values[0];
        }
        let elapsed = start.elapsed().as_secs_f64();
        check("fmi2Terminate", uris_vehicle::fmi2Terminate(c));
        uris_vehicle::fmi2FreeInstance(c);
        (elapsed, checksum + f64::from(int_values[0]))
    }
}

fn main() {
    let steps: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let mut times = Vec::new();
    for i in 0..3 {
        let (t, checksum) = run(steps);
        println!(
            "run {}: {steps} steps of 1 s in {t:.3} s (checksum {checksum:.6})",
            i + 1
        );
        times.push(t);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "median: {:.3} s for {steps} steps ({:.1} ns per internal RK4 step)",
        times[1],
        times[1] / (f64::from(steps) * 100.0) * 1e9
    );
}
