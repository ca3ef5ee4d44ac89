//! The controller through its exported C functions, as an importer sees it (what the fmpy
//! low-level tests also check from Python): set-points stay in range, saved tables reload,
//! a corrupt table file is an error and not a crash, FMU state round trips.

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use fmi2::types::*;
use fmi2::Model;
use uris_controller::{
    fmi2DeSerializeFMUstate, fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode,
    fmi2FreeFMUstate, fmi2FreeInstance, fmi2GetFMUstate, fmi2GetReal, fmi2Instantiate,
    fmi2SerializeFMUstate, fmi2SerializedFMUstateSize, fmi2SetBoolean, fmi2SetFMUstate,
    fmi2SetInteger, fmi2SetReal, fmi2SetString, fmi2SetupExperiment, fmi2Terminate,
};
use uris_controller::{vr, ControllerFmu, VARIABLES};

const OK: fmi2Status = fmi2Status::fmi2OK;
const SENSORS: [fmi2ValueReference; 10] = [0, 1, 2, 3, 4, 5, 6, 8, 9, 10];
const OUTPUTS: std::ops::Range<fmi2ValueReference> = 100..131;

/// One instance; freed on drop. No logger (the glue accepts NULL and sends nothing).
struct Fmu(fmi2Component, std::cell::Cell<usize>);

impl Fmu {
    fn new(name: &str) -> Self {
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let name = CString::new(name).unwrap();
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
        assert!(!c.is_null());
        Self(c, std::cell::Cell::new(0))
    }
    fn set_string(&self, r: fmi2ValueReference, s: &str) {
        let s = CString::new(s).unwrap();
        let p = s.as_ptr();
        assert_eq!(unsafe { fmi2SetString(self.0, &r, 1, &p) }, OK);
    }
    fn set_int(&self, r: fmi2ValueReference, v: i32) {
        assert_eq!(unsafe { fmi2SetInteger(self.0, &r, 1, &v) }, OK);
    }
    fn set_bool(&self, r: fmi2ValueReference, v: bool) {
        let v = if v { fmi2True } else { fmi2False };
        assert_eq!(unsafe { fmi2SetBoolean(self.0, &r, 1, &v) }, OK);
    }
    fn init(&self) -> fmi2Status {
        assert_eq!(
            unsafe { fmi2SetupExperiment(self.0, fmi2False, 0.0, 0.0, fmi2False, 0.0) },
            OK
        );
        assert_eq!(unsafe { fmi2EnterInitializationMode(self.0) }, OK);
        unsafe { fmi2ExitInitializationMode(self.0) }
    }
    fn outputs(&self) -> Vec<f64> {
        let vrs: Vec<_> = OUTPUTS.collect();
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(
            unsafe { fmi2GetReal(self.0, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) },
            OK
        );
        v
    }
    /// Set the sensors of sequence index `k`, do the instance's next 1 s step, return all
    /// outputs.
    fn step(&self, k: usize) -> Vec<f64> {
        let (reals, visible) = sensors_at(k);
        assert_eq!(
            unsafe { fmi2SetReal(self.0, SENSORS.as_ptr(), SENSORS.len(), reals.as_ptr()) },
            OK
        );
        self.set_bool(vr::TARGET_VISIBLE, visible);
        let n = self.1.get();
        self.1.set(n + 1);
        assert_eq!(unsafe { fmi2DoStep(self.0, n as f64, 1.0, fmi2True) }, OK);
        self.outputs()
    }
    fn terminate(&self) -> fmi2Status {
        unsafe { fmi2Terminate(self.0) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.0) };
    }
}

/// A varied sensor sequence: obstacles come and go, the target wanders in and out of view.
fn sensors_at(k: usize) -> ([f64; 10], bool) {
    let t = k as f64;
    let mut r = [0.0; 10];
    for (i, x) in r.iter_mut().take(6).enumerate() {
        *x = (4.0 + 4.0 * (0.013 * t + 0.3 * i as f64).sin()).min(6.0);
    }
    r[6] = (3.5 + 3.5 * (0.007 * t).cos()).min(6.0);
    let visible = (0.005 * t).sin() > -0.3;
    if visible {
        r[7] = 4.0 + 6.0 * (0.011 * t).sin();
        r[8] = 2.0 * (0.017 * t).cos();
        r[9] = 1.5 * (0.023 * t).sin();
    }
    (r, visible)
}

/// A fresh directory, removed when the returned guard drops.
fn scratch_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

#[test]
fn constant_sensors_give_set_points_in_range() {
    for coordination in 0..3 {
        let f = Fmu::new("constant");
        f.set_int(vr::COORDINATION, coordination);
        assert_eq!(f.init(), OK);
        // Right after initialization: set-points 0.
        assert_eq!(&f.outputs()[..3], &[0.0, 0.0, 0.0]);
        let reals = [2.0, 6.0, 3.0, 6.0, 6.0, 6.0, 1.5, 5.0, -1.0, 0.5];
        assert_eq!(
            unsafe { fmi2SetReal(f.0, SENSORS.as_ptr(), SENSORS.len(), reals.as_ptr()) },
            OK
        );
        f.set_bool(vr::TARGET_VISIBLE, true);
        let mut seen = Vec::new();
        for k in 0..1000 {
            assert_eq!(unsafe { fmi2DoStep(f.0, k as f64, 1.0, fmi2True) }, OK);
            let o = f.outputs();
            assert!(
                o[..3].iter().all(|v| (-1.0..=1.0).contains(v)),
                "step {k}: {:?}",
                &o[..3]
            );
            seen.push(o[0]);
        }
        // The learners explore: the set-points are not all the same.
        assert!(seen.iter().any(|&u| u != seen[0]));
        assert_eq!(f.terminate(), OK);
    }
}

#[test]
fn saved_tables_reload_to_identical_decisions() {
    let dir = scratch_dir();
    let scratch = |name: &str| dir.path().join(name);
    let path = scratch("trained.qtables");
    let trainer = Fmu::new("trainer");
    trainer.set_string(vr::Q_SAVE_FILE, path.to_str().unwrap());
    assert_eq!(trainer.init(), OK);
    for k in 0..3000 {
        trainer.step(k);
    }
    assert_eq!(trainer.terminate(), OK);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("URIS-QTABLES 1\n"));

    // Two instances loading the file, same seed, learning off: identical decisions; and they
    // are not those of an instance with empty tables.
    let run = |load: bool| {
        let f = Fmu::new("reloaded");
        if load {
            f.set_string(vr::Q_LOAD_FILE, path.to_str().unwrap());
        }
        f.set_int(vr::SEED, 5);
        f.set_bool(vr::LEARNING, false);
        assert_eq!(f.init(), OK);
        // The loaded tables show in the never-updated shares right away.
        let null_q: Vec<f64> = (0..4)
            .map(|l| f.outputs()[(vr::STATS - 100) as usize + 4 * l + 2])
            .collect();
        let decisions: Vec<Vec<f64>> = (3000..3500).map(|k| f.step(k)[..3].to_vec()).collect();
        (null_q, decisions)
    };
    let (null_a, a) = run(true);
    let (null_b, b) = run(true);
    let (null_empty, empty) = run(false);
    assert_eq!(a, b);
    assert_eq!(null_a, null_b);
    assert!(null_a.iter().all(|&n| n < 1.0), "{null_a:?}");
    assert_eq!(null_empty, [1.0; 4]);
    assert_ne!(a, empty);
}

#[test]
fn corrupt_or_missing_table_file_is_an_error_not_a_crash() {
    let dir = scratch_dir();
    let scratch = |name: &str| dir.path().join(name);
    let bad = scratch("corrupt.qtables");
    std::fs::write(&bad, "URIS-QTABLES 1\ntable oa_h 143 25\n1 2 3\n").unwrap();
    let missing = scratch("does-not-exist.qtables");
    let wrong_dims = scratch("wrong-dims.qtables");
    std::fs::write(&wrong_dims, "URIS-QTABLES 1\ntable oa_h 100 25\n").unwrap();
    // Not regular files or far too large: refused before reading (they used to be read to
    // the end, which for /dev/zero is never).
    let huge = scratch("huge.qtables");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(fmu_controller::tables::MAX_TABLE_FILE_BYTES + 1)
        .unwrap();
    let dev_zero = std::path::PathBuf::from("/dev/zero");
    for path in [
        &bad,
        &missing,
        &wrong_dims,
        &huge,
        &dev_zero,
        &dir.path().to_path_buf(),
    ] {
        let f = Fmu::new("corrupt");
        f.set_string(vr::Q_LOAD_FILE, path.to_str().unwrap());
        assert_eq!(f.init(), fmi2Status::fmi2Error, "{}", path.display());
        // The instance is in the error state: stepping is refused, freeing works.
        assert_ne!(unsafe { fmi2DoStep(f.0, 0.0, 1.0, fmi2True) }, OK);
    }
    // An unwritable save path fails at terminate.
    let f = Fmu::new("unwritable");
    f.set_string(
        vr::Q_SAVE_FILE,
        scratch("no-such-dir/x/q.qtables").to_str().unwrap(),
    );
    assert_eq!(f.init(), OK);
    f.step(0);
    assert_eq!(f.terminate(), fmi2Status::fmi2Error);
}

#[test]
fn bad_parameter_values_are_errors() {
    let f = Fmu::new("bad");
    let r = vr::COORDINATION;
    assert_eq!(
        unsafe { fmi2SetInteger(f.0, &r, 1, &7) },
        fmi2Status::fmi2Error
    );
    let f = Fmu::new("bad2");
    let r = vr::real("oa_h_gamma").unwrap();
    assert_eq!(
        unsafe { fmi2SetReal(f.0, &r, 1, &1.5) },
        fmi2Status::fmi2Error
    );
}

#[test]
fn fmu_state_serialize_deserialize_gives_identical_outputs() {
    let f = Fmu::new("state");
    f.set_int(vr::SEED, 11);
    assert_eq!(f.init(), OK);
    for k in 0..800 {
        f.step(k);
    }
    let mut state: fmi2FMUstate = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(f.0, &mut state) }, OK);
    let mut size = 0;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(f.0, state, &mut size) },
        OK
    );
    let mut bytes = vec![0 as fmi2Byte; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.0, state, bytes.as_mut_ptr(), size) },
        OK
    );
    assert_eq!(unsafe { fmi2FreeFMUstate(f.0, &mut state) }, OK);
    // Q tables are in the state: at least the 13,687 f64 entries.
    assert!(size > 13_687 * 8, "{size} bytes");

    let first: Vec<Vec<f64>> = (800..1600).map(|k| f.step(k)).collect();

    // Back in the same instance.
    let mut restored: fmi2FMUstate = null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(f.0, bytes.as_ptr(), size, &mut restored) },
        OK
    );
    assert_eq!(unsafe { fmi2SetFMUstate(f.0, restored) }, OK);
    assert_eq!(unsafe { fmi2FreeFMUstate(f.0, &mut restored) }, OK);
    f.1.set(800);
    let again: Vec<Vec<f64>> = (800..1600).map(|k| f.step(k)).collect();
    assert_eq!(first, again);

    // In another instance.
    let g = Fmu::new("other");
    assert_eq!(g.init(), OK);
    let mut restored: fmi2FMUstate = null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(g.0, bytes.as_ptr(), size, &mut restored) },
        OK
    );
    assert_eq!(unsafe { fmi2SetFMUstate(g.0, restored) }, OK);
    assert_eq!(unsafe { fmi2FreeFMUstate(g.0, &mut restored) }, OK);
    g.1.set(800);
    let other: Vec<Vec<f64>> = (800..1600).map(|k| g.step(k)).collect();
    assert_eq!(first, other);

    // A damaged buffer is refused.
    let mut damaged = bytes.clone();
    damaged.truncate(size - 5);
    let mut s: fmi2FMUstate = null_mut();
    assert_ne!(
        unsafe { fmi2DeSerializeFMUstate(g.0, damaged.as_ptr(), damaged.len(), &mut s) },
        OK
    );
}

#[test]
fn version_strings() {
    let v = unsafe { CStr::from_ptr(uris_controller::fmi2GetVersion()) };
    assert_eq!(v.to_str().unwrap(), "2.0");
}

#[test]
fn every_changed_byte_of_a_state_is_refused_or_harmless() {
    let f = Fmu::new("source");
    f.set_int(vr::SEED, 3);
    assert_eq!(f.init(), OK);
    for k in 0..300 {
        f.step(k);
    }
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0;
    assert_eq!(unsafe { fmi2GetFMUstate(f.0, &mut state) }, OK);
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(f.0, state, &mut size) },
        OK
    );
    let mut good = vec![0 as fmi2Byte; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.0, state, good.as_mut_ptr(), size) },
        OK
    );
    assert_eq!(unsafe { fmi2FreeFMUstate(f.0, &mut state) }, OK);
    let good: Vec<u8> = good.into_iter().map(|b| b as u8).collect();
    let g = Fmu::new("target");
    assert_eq!(g.init(), OK);
    let restore = |bytes: &[u8]| unsafe {
        let mut s: fmi2FMUstate = null_mut();
        let st = fmi2DeSerializeFMUstate(g.0, bytes.as_ptr().cast(), bytes.len(), &mut s);
        if st != OK {
            return st;
        }
        let st = fmi2SetFMUstate(g.0, s);
        fmi2FreeFMUstate(g.0, &mut s);
        st
    };
    // Every byte of the configuration and the head of the controller state, then a sample of
    // the rest (110 kB, mostly the numbers of the Q tables).
    let offsets = (0..1536.min(good.len())).chain((1536..good.len()).step_by(251));
    let (mut tried, mut accepted) = (0, 0);
    for i in offsets {
        for bit in [0x01u8, 0x40, 0x80] {
            let mut bad = good.clone();
            bad[i] ^= bit;
            fmi2::export::reseal_serialized_state(&mut bad);
            tried += 1;
            match restore(&bad) {
                OK => {
                    accepted += 1;
                    // Whatever was accepted must work: a step and every output, no panic.
                    let (reals, visible) = sensors_at(300);
                    let st = unsafe {
                        fmi2SetReal(g.0, SENSORS.as_ptr(), SENSORS.len(), reals.as_ptr())
                    };
                    assert!(st == OK || st == fmi2Status::fmi2Error, "byte {i}: {st:?}");
                    let v = if visible { fmi2True } else { fmi2False };
                    let _ = unsafe { fmi2SetBoolean(g.0, &vr::TARGET_VISIBLE, 1, &v) };
                    let st = unsafe { fmi2DoStep(g.0, 300.0, 1.0, fmi2True) };
                    assert!(
                        st == OK || st == fmi2Status::fmi2Error,
                        "byte {i}: step {st:?}"
                    );
                    let vrs: Vec<_> = OUTPUTS.collect();
                    let mut out = vec![0.0; vrs.len()];
                    let st = unsafe { fmi2GetReal(g.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                    assert!(
                        st == OK || st == fmi2Status::fmi2Error,
                        "byte {i}: get {st:?}"
                    );
                }
                fmi2Status::fmi2Error => {}
                other => panic!("byte {i} ^ {bit:#x}: {other:?}"),
            }
            assert_eq!(restore(&good), OK, "back to the good state after byte {i}");
        }
    }
    assert!(accepted < tried, "every change accepted");
}

#[test]
fn a_state_taken_while_parameters_are_out_of_order_restores() {
    // Before initialization a user sets one value at a time, so the orderings (a range's lower
    // end below its upper end) may not hold for a while; a state taken then must restore (the
    // fuzzer found the controller refusing its own state). Initialization still refuses it.
    let f = Fmu::new("edit");
    let lo = vr::real("oa_h_x_min").unwrap();
    assert_eq!(unsafe { fmi2SetReal(f.0, &lo, 1, &100.0) }, OK);
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0;
    assert_eq!(unsafe { fmi2GetFMUstate(f.0, &mut state) }, OK);
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(f.0, state, &mut size) },
        OK
    );
    let mut bytes = vec![0 as fmi2Byte; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.0, state, bytes.as_mut_ptr(), size) },
        OK
    );
    let mut back: fmi2FMUstate = null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(f.0, bytes.as_ptr(), size, &mut back) },
        OK
    );
    assert_eq!(unsafe { fmi2SetFMUstate(f.0, back) }, OK);
    assert_eq!(unsafe { fmi2FreeFMUstate(f.0, &mut back) }, OK);
    assert_eq!(unsafe { fmi2FreeFMUstate(f.0, &mut state) }, OK);
    assert_eq!(
        f.init(),
        fmi2Status::fmi2Error,
        "the ordering is checked at initialization"
    );
}

/// The controller answers a list from one table of its outputs (`get_reals`) and a single
/// reference by itself (`get_real`): every Real variable, read both ways after some learning,
/// bit for bit.
#[test]
fn one_read_of_every_real_equals_the_reads_of_each() {
    let f = Fmu::new("reads");
    assert_eq!(f.init(), OK);
    for k in 0..300 {
        f.step(k);
    }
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
    assert!(all.iter().all(|v| v.is_finite()));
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
        assert_eq!(o.to_bits(), all[i].to_bits(), "output vr {r}");
    }
    // Backwards and twice each, so that no list is the one the glue kept.
    for (&r, &a) in reals.iter().zip(&all).rev() {
        let mut one = [f64::NAN; 2];
        assert_eq!(
            unsafe { fmi2GetReal(f.0, [r, r].as_ptr(), 2, one.as_mut_ptr()) },
            OK
        );
        assert_eq!(
            [one[0].to_bits(), one[1].to_bits()],
            [a.to_bits(); 2],
            "vr {r}"
        );
    }
}
