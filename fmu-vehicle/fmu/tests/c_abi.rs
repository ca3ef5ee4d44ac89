//! The vehicle through its exported C functions: the conformance defects a call-sequence fuzzer
//! found, each with the call that showed it (hangs on tiny periods and large times, corrupt
//! states accepted, unbounded scenario files, provisional rebuilds before initialization).

use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::sync::mpsc;
use std::time::Duration;

use fmi2::types::*;
use fmi2::Model;
use uris_vehicle::{
    fmi2DeSerializeFMUstate, fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode,
    fmi2FreeFMUstate, fmi2FreeInstance, fmi2GetBoolean, fmi2GetFMUstate, fmi2GetInteger,
    fmi2GetReal, fmi2Instantiate, fmi2NewDiscreteStates, fmi2SerializeFMUstate,
    fmi2SerializedFMUstateSize, fmi2SetFMUstate, fmi2SetReal, fmi2SetString, fmi2SetupExperiment,
};
use uris_vehicle::{vr, VehicleFmu, VARIABLES};

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERROR: fmi2Status = fmi2Status::fmi2Error;

/// One instance (no logger); freed on drop.
struct Fmu(fmi2Component);

impl Fmu {
    fn new(model_exchange: bool) -> Self {
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let name = CString::new("vehicle").unwrap();
        let guid = CString::new(fmi2::xml::guid(VehicleFmu::info())).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                if model_exchange { 0 } else { 1 },
                guid.as_ptr(),
                null(),
                &callbacks,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null());
        Self(c)
    }
    fn set_real(&self, r: fmi2ValueReference, v: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.0, &r, 1, &v) }
    }
    fn setup(&self, start: f64) {
        assert_eq!(
            unsafe { fmi2SetupExperiment(self.0, fmi2False, 0.0, start, fmi2False, 0.0) },
            OK
        );
    }
    fn init(&self, start: f64) -> fmi2Status {
        self.setup(start);
        assert_eq!(unsafe { fmi2EnterInitializationMode(self.0) }, OK);
        unsafe { fmi2ExitInitializationMode(self.0) }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.0, t, h, fmi2True) }
    }
    /// Every Real, Integer and Boolean variable.
    fn read_all(&self) -> fmi2Status {
        let of = |ty| {
            VARIABLES
                .iter()
                .filter(|v| v.ty == ty)
                .map(|v| v.vr)
                .collect::<Vec<_>>()
        };
        let (reals, ints, bools) = (
            of(fmi2::VarType::Real),
            of(fmi2::VarType::Integer),
            of(fmi2::VarType::Boolean),
        );
        let mut r = vec![0.0; reals.len()];
        let mut i = vec![0; ints.len()];
        let mut b = vec![0; bools.len()];
        unsafe {
            [
                fmi2GetReal(self.0, reals.as_ptr(), reals.len(), r.as_mut_ptr()),
                fmi2GetInteger(self.0, ints.as_ptr(), ints.len(), i.as_mut_ptr()),
                fmi2GetBoolean(self.0, bools.as_ptr(), bools.len(), b.as_mut_ptr()),
            ]
            .into_iter()
            .max()
            .unwrap()
        }
    }
    fn position(&self) -> [f64; 4] {
        let vrs = [vr::X, vr::Y, vr::PSI, vr::SONAR_0];
        let mut v = [0.0; 4];
        assert_eq!(
            unsafe { fmi2GetReal(self.0, vrs.as_ptr(), 4, v.as_mut_ptr()) },
            OK
        );
        v
    }
    fn state_bytes(&self) -> Vec<u8> {
        let mut s: fmi2FMUstate = null_mut();
        let mut size = 0;
        let mut bytes;
        unsafe {
            assert_eq!(fmi2GetFMUstate(self.0, &mut s), OK);
            assert_eq!(fmi2SerializedFMUstateSize(self.0, s, &mut size), OK);
            bytes = vec![0u8; size];
            assert_eq!(
                fmi2SerializeFMUstate(self.0, s, bytes.as_mut_ptr().cast(), size),
                OK
            );
            assert_eq!(fmi2FreeFMUstate(self.0, &mut s), OK);
        }
        bytes
    }
    /// Deserializes `bytes` and sets the state; the status of the first call that failed.
    fn restore(&self, bytes: &[u8]) -> fmi2Status {
        let mut s: fmi2FMUstate = null_mut();
        unsafe {
            let st = fmi2DeSerializeFMUstate(self.0, bytes.as_ptr().cast(), bytes.len(), &mut s);
            if st != OK {
                return st;
            }
            let st = fmi2SetFMUstate(self.0, s);
            fmi2FreeFMUstate(self.0, &mut s);
            st
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.0) };
    }
}

/// Runs `f` on another thread and fails if it has not returned after `secs` (a hang, not a
/// speed check: every call here takes milliseconds).
fn within<T: Send + 'static>(secs: u64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs))
        .unwrap_or_else(|_| panic!("{what}: no answer after {secs} s"))
}

#[test]
fn tiny_internal_step_or_sensor_period_is_an_error_not_a_hang() {
    for (var, name) in [
        (vr::INTERNAL_STEP, "internal_step"),
        (vr::SENSOR_PERIOD, "sensor_period"),
    ] {
        for bad in [1e-300, 5e-324, 1e-7, 0.0, -1.0] {
            let f = Fmu::new(false);
            assert_eq!(f.set_real(var, bad), ERROR, "{name} = {bad}");
        }
        let f = Fmu::new(false);
        assert_eq!(
            f.set_real(var, 1e-6),
            OK,
            "{name} at the documented minimum"
        );
    }
    // A step that would need more than 1e7 sub-steps is refused at once.
    let status = within(30, "huge step", || {
        let f = Fmu::new(false);
        assert_eq!(f.set_real(vr::INTERNAL_STEP, 1e-6), OK);
        assert_eq!(f.init(0.0), OK);
        f.step(0.0, 100.0)
    });
    assert_eq!(status, ERROR);
}

#[test]
fn tiny_periods_inside_a_serialized_state_are_refused() {
    let f = Fmu::new(false);
    assert_eq!(f.init(0.0), OK);
    assert_eq!(f.step(0.0, 1.0), OK);
    let good = f.state_bytes();
    // internal_step (0.01) is followed by sensor_period (1.0) in the model's payload.
    let internal_step = good
        .windows(16)
        .position(|w| w[..8] == 0.01f64.to_le_bytes() && w[8..] == 1.0f64.to_le_bytes())
        .expect("the periods are in the state");
    for (value, at) in [(0.01, internal_step), (1.0, internal_step + 8)] {
        let mut bad = good.clone();
        bad[at..at + 8].copy_from_slice(&1e-300f64.to_le_bytes());
        fmi2::export::reseal_serialized_state(&mut bad);
        let g = Fmu::new(false);
        assert_eq!(g.init(0.0), OK);
        assert_eq!(g.restore(&bad), ERROR, "period {value} replaced by 1e-300");
    }
    assert_eq!(f.restore(&good), OK);
}

#[test]
fn the_cost_and_result_of_a_step_do_not_depend_on_the_time() {
    // Far from 0 the vehicle moves exactly as from 0: its arithmetic is in elapsed time.
    let run = |start: f64| {
        within(60, "run", move || {
            let f = Fmu::new(false);
            assert_eq!(f.set_real(vr::U_SETPOINT, 0.6), OK);
            assert_eq!(f.set_real(vr::R_SETPOINT, 0.2), OK);
            assert_eq!(f.init(start), OK);
            for k in 0..50 {
                assert_eq!(f.step(start + f64::from(k), 1.0), OK, "start {start}");
            }
            f.position()
        })
    };
    let at_zero = run(0.0);
    for start in [1e9, 1e15] {
        assert_eq!(run(start), at_zero, "start {start}");
    }
    // Where h is below the resolution of t, the step is an error (it used to never return).
    let status = within(30, "1e17", || {
        let f = Fmu::new(false);
        assert_eq!(f.init(1e17), OK);
        f.step(1e17, 1.0)
    });
    assert_eq!(status, ERROR);
}

#[test]
fn every_changed_byte_of_a_state_is_refused_or_harmless() {
    for model_exchange in [false, true] {
        let f = Fmu::new(model_exchange);
        assert_eq!(f.set_real(vr::U_SETPOINT, 0.8), OK);
        assert_eq!(f.init(0.0), OK);
        if !model_exchange {
            // Drive into the wall so that contact bits are set.
            for k in 0..40 {
                assert_eq!(f.step(f64::from(k), 1.0), OK);
            }
        }
        let good = f.state_bytes();
        let g = Fmu::new(model_exchange);
        assert_eq!(g.init(0.0), OK);
        let mut accepted = 0;
        for i in 0..good.len() {
            for bit in [0x01u8, 0x10, 0x80] {
                let mut bad = good.clone();
                bad[i] ^= bit;
                fmi2::export::reseal_serialized_state(&mut bad);
                match g.restore(&bad) {
                    OK => {
                        accepted += 1;
                        // Whatever was accepted must work: no panic (fmi2Fatal) anywhere.
                        let read = g.read_all();
                        assert!(read == OK || read == ERROR, "byte {i}: read {read:?}");
                        if model_exchange {
                            let mut info = fmi2EventInfo::default();
                            let st = unsafe { fmi2NewDiscreteStates(g.0, &mut info) };
                            assert!(st == OK || st == ERROR, "byte {i}: {st:?}");
                        } else {
                            let st = g.step(40.0, 1.0);
                            assert!(st == OK || st == ERROR, "byte {i}: {st:?}");
                        }
                    }
                    ERROR => {}
                    other => panic!("byte {i} ^ {bit:#x}: {other:?}"),
                }
                assert_eq!(
                    g.restore(&good),
                    OK,
                    "back to the good state after byte {i}"
                );
            }
        }
        // Most changes are in numbers that may take any finite value; the rest are refused.
        assert!(accepted < 3 * good.len(), "every change accepted");
    }
}

#[test]
fn scenario_files_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let huge = dir.path().join("huge.json");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(64 << 20)
        .unwrap();
    for (path, why) in [
        ("/dev/zero", "not a regular file"),
        (huge.to_str().unwrap(), "larger than"),
    ] {
        let message = within(30, path, {
            let path = path.to_string();
            move || {
                let f = Fmu::new(false);
                let p = CString::new(path).unwrap();
                let ptr = p.as_ptr();
                assert_eq!(unsafe { fmi2SetString(f.0, &vr::SCENARIO, 1, &ptr) }, OK);
                f.init(0.0)
            }
        });
        assert_eq!(message, ERROR, "{path} ({why})");
    }
    // The message, through the model.
    let e = fmu_vehicle::Scenario::from_file(std::path::Path::new("/dev/zero"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let e = fmu_vehicle::Scenario::from_file(&huge)
        .unwrap_err()
        .to_string();
    assert!(e.contains("larger than"), "{e}");
}

#[test]
fn getters_before_initialization_build_the_vehicle_once_per_parameter_change() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("pool.json");
    std::fs::write(
        &scenario,
        r#"{
            "pool": {"min": [0, 0, 0], "max": [10, 11, 5]},
            "target": {"waypoints": [[2, 2, 2], [8, 2, 2], [5, 8, 3]], "max_speed": 0.2, "speed_period": 100},
            "vehicle": {"position": [6, 5, 2], "heading": 0}
        }"#,
    )
    .unwrap();
    let f = Fmu::new(false);
    let p = CString::new(scenario.to_str().unwrap()).unwrap();
    let ptr = p.as_ptr();
    assert_eq!(unsafe { fmi2SetString(f.0, &vr::SCENARIO, 1, &ptr) }, OK);
    f.setup(0.0);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.0) }, OK);
    assert_eq!(
        f.position()[0],
        6.0,
        "the provisional vehicle is in the file's pool"
    );
    // Reading again does not go back to the file: it is gone, and the values stay.
    std::fs::remove_file(&scenario).unwrap();
    let vrs = vec![vr::X; 100_000];
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(
        unsafe { fmi2GetReal(f.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) },
        OK
    );
    assert!(out.iter().all(|&x| x == 6.0));
    // A parameter change builds it again (and now the file is missing: zeros until init fails).
    assert_eq!(f.set_real(vr::U_SETPOINT, 0.1), OK);
    assert_eq!(f.position()[0], 0.0);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.0) }, ERROR);
}

/// Every Real variable read one by one, and then all of them in one call, bit for bit.
fn every_real_one_by_one_and_at_once(f: &Fmu, when: &str) {
    let reals: Vec<_> = VARIABLES
        .iter()
        .filter(|v| v.ty == fmi2::VarType::Real)
        .map(|v| v.vr)
        .collect();
    let mut all = vec![f64::NAN; reals.len()];
    assert_eq!(
        unsafe { fmi2GetReal(f.0, reals.as_ptr(), reals.len(), all.as_mut_ptr()) },
        OK
    );
    // The outputs alone, in the order of the model description (one run: one copy).
    let outputs: Vec<_> = VARIABLES
        .iter()
        .filter(|v| v.ty == fmi2::VarType::Real && v.causality == fmi2::Causality::Output)
        .map(|v| v.vr)
        .collect();
    let mut out = vec![f64::NAN; outputs.len()];
    assert_eq!(
        unsafe { fmi2GetReal(f.0, outputs.as_ptr(), outputs.len(), out.as_mut_ptr()) },
        OK
    );
    for (r, o) in outputs.iter().zip(&out) {
        let i = reals.iter().position(|x| x == r).unwrap();
        assert_eq!(o.to_bits(), all[i].to_bits(), "{when}: output vr {r}");
    }
    // Backwards and twice each, so that no list is the one the glue kept.
    for (&r, &a) in reals.iter().zip(&all).rev() {
        let mut one = [f64::NAN; 2];
        assert_eq!(
            unsafe { fmi2GetReal(f.0, [r, r].as_ptr(), 2, one.as_mut_ptr()) },
            OK
        );
        assert_eq!(one[0].to_bits(), a.to_bits(), "{when}: vr {r}");
        assert_eq!(one[1].to_bits(), a.to_bits(), "{when}: vr {r}");
    }
}

/// The vehicle answers a list from one table of its outputs (`get_reals`) and a single
/// reference by itself (`get_real`): both give the same values, before initialization (the
/// provisional vehicle), after steps, and in Model Exchange (where `der_*` are evaluated).
#[test]
fn one_read_of_every_real_equals_the_reads_of_each() {
    let f = Fmu::new(false);
    assert_eq!(f.set_real(vr::U_SETPOINT, 0.4), OK);
    f.setup(0.0);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.0) }, OK);
    every_real_one_by_one_and_at_once(&f, "initialization");
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.0) }, OK);
    assert_eq!(f.set_real(vr::R_SETPOINT, -0.3), OK);
    for k in 0..20 {
        assert_eq!(f.step(f64::from(k), 1.0), OK);
    }
    every_real_one_by_one_and_at_once(&f, "after 20 steps");

    let f = Fmu::new(true);
    assert_eq!(f.set_real(vr::W_SETPOINT, 0.5), OK);
    assert_eq!(f.init(0.0), OK);
    every_real_one_by_one_and_at_once(&f, "Model Exchange, event mode");
}
