//! The export glue through the generated C functions: call sequence, argument checks, FMU
//! state, logging, panics, Model Exchange.

mod common;

use std::ffi::{c_void, CStr, CString};
use std::os::raw::{c_char, c_int};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use common::*;
use fmi2::types::fmi2Status::{
    fmi2Discard as DISCARD, fmi2Error as ERROR, fmi2Fatal as FATAL, fmi2OK as OK,
};
use fmi2::types::*;

fmi2::export_fmu!(common::Dummy);

// ---- the recording logger (C shim in tests/support/logger.c) -------------------------------

extern "C" {
    fn fmi2_test_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

#[derive(Clone, Debug)]
struct Record {
    env: usize,
    instance: String,
    status: c_int,
    category: String,
    format: String,
    message: String,
}

#[derive(Default)]
struct Log(Mutex<Vec<Record>>);

unsafe fn owned(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

#[no_mangle]
unsafe extern "C" fn fmi2_test_record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let log = &*(env as *const Log);
    log.0.lock().unwrap().push(Record {
        env: env as usize,
        instance: owned(instance),
        status,
        category: owned(category),
        format: owned(format),
        message: owned(message),
    });
}

// ---- a small harness ------------------------------------------------------------------------

const CS: c_int = 1;
const ME: c_int = 0;

struct Fmu {
    c: fmi2Component,
    log: Box<Log>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

fn the_guid() -> CString {
    CString::new(fmi2::xml::guid(&INFO)).unwrap()
}

fn callbacks(log: &Log, with_logger: bool) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: if with_logger {
            Some(fmi2_test_logger)
        } else {
            None
        },
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    })
}

impl Fmu {
    fn try_new(
        kind: c_int,
        guid: &CStr,
        resources: Option<&str>,
        logging_on: bool,
    ) -> (Option<Self>, Box<Log>) {
        let log = Box::<Log>::default();
        let cb = callbacks(&log, true);
        let name = CString::new("inst").unwrap();
        let res = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                kind,
                guid.as_ptr(),
                res.as_ref().map_or(null(), |r| r.as_ptr()),
                &*cb,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        if c.is_null() {
            (None, log)
        } else {
            (
                Some(Self {
                    c,
                    log,
                    _callbacks: cb,
                }),
                Box::default(),
            )
        }
    }
    fn new(kind: c_int) -> Self {
        Self::try_new(kind, &the_guid(), Some("file:///fmu/resources"), true)
            .0
            .expect("instantiates")
    }
    /// A CS instance that has left initialization (StepComplete).
    fn ready() -> Self {
        let f = Self::new(CS);
        f.init();
        f
    }
    fn init(&self) {
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(self.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                OK
            );
            assert_eq!(fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), OK);
        }
    }
    fn records(&self) -> Vec<Record> {
        self.log.0.lock().unwrap().clone()
    }
    fn messages(&self) -> Vec<String> {
        self.records().into_iter().map(|r| r.message).collect()
    }
    fn logged(&self, needle: &str) -> bool {
        self.messages().iter().any(|m| m.contains(needle))
    }
    fn get_real(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(
            unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) },
            OK,
            "{:?}",
            self.messages()
        );
        v
    }
    fn set_real(&self, vr: u32, v: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &vr, 1, &v) }
    }
    fn set_integer(&self, vr: u32, v: i32) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, &vr, 1, &v) }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Where a case starts.
#[derive(Clone, Copy, Debug)]
enum Stage {
    Instantiated,
    Initialization,
    StepComplete,
    Event,
    ContinuousTime,
    /// A Model Exchange instance, just instantiated.
    MeInstantiated,
}

fn at(stage: Stage) -> Fmu {
    let kind = if matches!(
        stage,
        Stage::Event | Stage::ContinuousTime | Stage::MeInstantiated
    ) {
        ME
    } else {
        CS
    };
    let f = Fmu::new(kind);
    unsafe {
        match stage {
            Stage::Instantiated | Stage::MeInstantiated => {}
            Stage::Initialization => {
                assert_eq!(
                    fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                    OK
                );
                assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            }
            Stage::StepComplete | Stage::Event => f.init(),
            Stage::ContinuousTime => {
                f.init();
                assert_eq!(fmi2EnterContinuousTimeMode(f.c), OK);
            }
        }
    }
    f
}

struct Case {
    what: &'static str,
    stage: Stage,
    call: fn(&Fmu) -> fmi2Status,
    status: fmi2Status,
    /// A text the log must contain (empty: the log must hold no error).
    message: &'static str,
}

/// Runs each case on a fresh instance and checks its status and its log; after an error the
/// instance must refuse a step (it is in the Error state).
fn check(cases: &[Case]) {
    for case in cases {
        let f = at(case.stage);
        let status = (case.call)(&f);
        let msgs = f.messages();
        assert_eq!(status, case.status, "{}: {msgs:?}", case.what);
        if case.message.is_empty() {
            assert!(
                f.records().iter().all(|r| r.status < 3),
                "{}: unexpected error {msgs:?}",
                case.what
            );
        } else {
            assert!(
                msgs.iter().any(|m| m.contains(case.message)),
                "{}: {:?} not in {msgs:?}",
                case.what,
                case.message
            );
        }
        if status == ERROR {
            assert_eq!(
                unsafe { fmi2DoStep(f.c, 0.0, 1.0, fmi2True) },
                ERROR,
                "{}: still usable",
                case.what
            );
            assert!(
                f.logged("fmi2DoStep: Illegal call sequence."),
                "{}",
                case.what
            );
        }
    }
}

// ---- tests ----------------------------------------------------------------------------------

#[test]
fn version_and_platform() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
    }
}

#[test]
fn call_sequence_and_arguments() {
    use Stage::*;
    let nan = |f: &Fmu| f.set_real(U, f64::NAN);
    check(&[
        Case { what: "step before init", stage: Instantiated, call: |f| f.step(0.0, 1.0), status: ERROR, message: "fmi2DoStep: Illegal call sequence." },
        Case { what: "exit without enter", stage: Instantiated, call: |f| unsafe { fmi2ExitInitializationMode(f.c) }, status: ERROR, message: "fmi2ExitInitializationMode: Illegal call sequence." },
        Case { what: "get before init", stage: Instantiated, call: |f| { let mut v = 0.0; unsafe { fmi2GetReal(f.c, &U, 1, &mut v) } }, status: ERROR, message: "fmi2GetReal: Illegal call sequence." },
        Case { what: "setup twice", stage: StepComplete, call: |f| unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0) }, status: ERROR, message: "Illegal call sequence" },
        Case { what: "terminate twice", stage: StepComplete, call: |f| unsafe { assert_eq!(fmi2Terminate(f.c), OK); fmi2Terminate(f.c) }, status: ERROR, message: "fmi2Terminate: Illegal call sequence." },
        Case { what: "ME function in CS", stage: Instantiated, call: |f| { let mut n = [0.0]; unsafe { fmi2GetNominalsOfContinuousStates(f.c, n.as_mut_ptr(), 1) } }, status: ERROR, message: "not available in an instance for Co-Simulation" },
        Case { what: "CS function in ME", stage: Event, call: |f| unsafe { fmi2DoStep(f.c, 0.0, 1.0, 0) }, status: ERROR, message: "fmi2DoStep: Illegal call sequence." },
        Case { what: "cancel step", stage: StepComplete, call: |f| unsafe { fmi2CancelStep(f.c) }, status: ERROR, message: "fmi2CancelStep: Illegal call sequence." },
        // nvr == 0 with NULL arrays is a no-op in every getter and setter.
        Case { what: "nvr 0 get", stage: StepComplete, call: |f| unsafe {
            let s = [fmi2GetReal(f.c, null(), 0, null_mut()), fmi2GetInteger(f.c, null(), 0, null_mut()),
                     fmi2GetBoolean(f.c, null(), 0, null_mut()), fmi2GetString(f.c, null(), 0, null_mut())];
            *s.iter().max().unwrap()
        }, status: OK, message: "" },
        Case { what: "nvr 0 set", stage: StepComplete, call: |f| unsafe {
            let s = [fmi2SetReal(f.c, null(), 0, null()), fmi2SetInteger(f.c, null(), 0, null()),
                     fmi2SetBoolean(f.c, null(), 0, null()), fmi2SetString(f.c, null(), 0, null())];
            *s.iter().max().unwrap()
        }, status: OK, message: "" },
        Case { what: "NULL vr with nvr 1", stage: StepComplete, call: |f| { let mut v = 0.0; unsafe { fmi2GetReal(f.c, null(), 1, &mut v) } }, status: ERROR, message: "vr[] is NULL" },
        Case { what: "NULL value with nvr 1", stage: StepComplete, call: |f| unsafe { fmi2SetReal(f.c, &U, 1, null()) }, status: ERROR, message: "value[] is NULL" },
        Case { what: "unknown vr", stage: StepComplete, call: |f| { let mut v = 0.0; unsafe { fmi2GetReal(f.c, &4711, 1, &mut v) } }, status: ERROR, message: "unknown value reference 4711" },
        Case { what: "wrong type", stage: StepComplete, call: |f| { let mut v = 0; unsafe { fmi2GetInteger(f.c, &TAU, 1, &mut v) } }, status: ERROR, message: "value reference 0 (tau) is a Real, not a Integer" },
        Case { what: "wrong type set", stage: StepComplete, call: |f| f.set_integer(U, 1), status: ERROR, message: "(u) is a Real" },
        Case { what: "NaN input", stage: StepComplete, call: nan, status: ERROR, message: "value NaN for vr 2 is not finite" },
        Case { what: "inf input", stage: StepComplete, call: |f| f.set_real(U, f64::INFINITY), status: ERROR, message: "not finite" },
        Case { what: "set output", stage: StepComplete, call: |f| f.set_real(Y, 1.0), status: ERROR, message: "variable y (vr 3, causality output" },
        Case { what: "set output before init", stage: Instantiated, call: |f| f.set_real(Y, 1.0), status: ERROR, message: "cannot be set" },
        Case { what: "set calculated parameter", stage: Instantiated, call: |f| f.set_real(GAIN2, 1.0), status: ERROR, message: "causality calculatedParameter" },
        Case { what: "set constant", stage: Instantiated, call: |f| f.set_real(PI, 3.0), status: ERROR, message: "variability constant" },
        Case { what: "fixed parameter after init", stage: StepComplete, call: |f| f.set_real(TAU, 2.0), status: ERROR, message: "variable tau (vr 0, causality parameter, variability fixed) cannot be set in state StepComplete" },
        Case { what: "fixed Integer after init", stage: StepComplete, call: |f| f.set_integer(MODE, 1), status: ERROR, message: "cannot be set" },
        Case { what: "fixed parameter in init", stage: Initialization, call: |f| f.set_real(TAU, 2.0), status: OK, message: "" },
        Case { what: "fixed parameter before init", stage: Instantiated, call: |f| f.set_real(TAU, 2.0), status: OK, message: "" },
        Case { what: "tunable parameter after init", stage: StepComplete, call: |f| f.set_real(K, 3.0), status: OK, message: "" },
        Case { what: "local state before init", stage: Instantiated, call: |f| f.set_real(X, 0.1), status: OK, message: "" },
        Case { what: "local state after init", stage: StepComplete, call: |f| f.set_real(X, 0.1), status: ERROR, message: "cannot be set" },
        Case { what: "model rejects", stage: Instantiated, call: |f| f.set_real(TAU, -1.0), status: ERROR, message: "fmi2SetReal: tau must be > 0, got -1" },
        Case { what: "ME continuous input in CT", stage: ContinuousTime, call: |f| f.set_real(U, 1.0), status: OK, message: "" },
        Case { what: "ME tunable in CT", stage: ContinuousTime, call: |f| f.set_real(K, 1.0), status: ERROR, message: "cannot be set in state ContinuousTimeMode" },
        Case { what: "ME tunable in event mode", stage: Event, call: |f| f.set_real(K, 1.0), status: OK, message: "" },
        Case { what: "stop time +inf", stage: Instantiated, call: |f| unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, f64::INFINITY) }, status: OK, message: "" },
        Case { what: "stop time NaN", stage: Instantiated, call: |f| unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, f64::NAN) }, status: ERROR, message: "stopTime must be finite" },
        Case { what: "stop before start", stage: Instantiated, call: |f| unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 5.0, 1, 1.0) }, status: ERROR, message: "stopTime 1 is before startTime 5" },
        Case { what: "step size 0", stage: StepComplete, call: |f| f.step(0.0, 0.0), status: ERROR, message: "communicationStepSize must be > 0" },
        Case { what: "step size NaN", stage: StepComplete, call: |f| f.step(0.0, f64::NAN), status: ERROR, message: "communicationStepSize must be > 0" },
        Case { what: "wrong communication point", stage: StepComplete, call: |f| f.step(1.0, 1.0), status: ERROR, message: "currentCommunicationPoint 1 is not the time of the FMU 0" },
        Case { what: "model step error", stage: Instantiated, call: |f| { f.set_integer(MODE, 1); f.init(); f.step(0.0, 1.0) }, status: ERROR, message: "fmi2DoStep: mode 1 makes the step fail" },
        Case { what: "input derivatives", stage: StepComplete, call: |f| unsafe { fmi2SetRealInputDerivatives(f.c, &U, 1, &1, &1.0) }, status: ERROR, message: "canInterpolateInputs is false" },
        Case { what: "output derivatives", stage: StepComplete, call: |f| { let mut v = 0.0; unsafe { fmi2GetRealOutputDerivatives(f.c, &Y, 1, &1, &mut v) } }, status: ERROR, message: "maxOutputDerivativeOrder is 0" },
        Case { what: "directional derivative", stage: StepComplete, call: |f| { let mut v = 0.0; unsafe { fmi2GetDirectionalDerivative(f.c, &Y, 1, &U, 1, &1.0, &mut v) } }, status: ERROR, message: "providesDirectionalDerivative is false" },
        Case { what: "unknown log category", stage: StepComplete, call: |f| { let c = c"nope".as_ptr(); unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, &c) } }, status: ERROR, message: "unknown log category \"nope\"" },
        Case { what: "NULL FMUstate slot", stage: StepComplete, call: |f| unsafe { fmi2GetFMUstate(f.c, null_mut()) }, status: ERROR, message: "FMUstate is NULL" },
        Case { what: "SetFMUstate NULL", stage: StepComplete, call: |f| unsafe { fmi2SetFMUstate(f.c, null_mut()) }, status: ERROR, message: "FMUstate is NULL" },
        Case { what: "status kind unknown", stage: StepComplete, call: |f| { let mut v = 0.0; unsafe { fmi2GetRealStatus(f.c, 9, &mut v) } }, status: ERROR, message: "unknown fmi2StatusKind 9" },
        Case { what: "pending status", stage: StepComplete, call: |f| { let mut v = OK; unsafe { fmi2GetStatus(f.c, 1, &mut v) } }, status: DISCARD, message: "fmi2PendingStatus is not available" },
        Case { what: "integer status", stage: StepComplete, call: |f| { let mut v = 0; unsafe { fmi2GetIntegerStatus(f.c, 0, &mut v) } }, status: DISCARD, message: "not available" },
        Case { what: "ME wrong nx", stage: ContinuousTime, call: |f| { let mut x = [0.0; 2]; unsafe { fmi2GetContinuousStates(f.c, x.as_mut_ptr(), 2) } }, status: ERROR, message: "nx is 2 but the model has 1" },
        Case { what: "ME wrong ni", stage: Event, call: |f| { let mut z = [0.0; 3]; unsafe { fmi2GetEventIndicators(f.c, z.as_mut_ptr(), 3) } }, status: ERROR, message: "ni is 3 but the model has 1" },
        Case { what: "ME NaN state", stage: ContinuousTime, call: |f| unsafe { fmi2SetContinuousStates(f.c, &f64::NAN, 1) }, status: ERROR, message: "x[0] = NaN is not finite" },
        Case { what: "ME states in event mode", stage: Event, call: |f| unsafe { fmi2SetContinuousStates(f.c, &1.0, 1) }, status: ERROR, message: "fmi2SetContinuousStates: Illegal call sequence." },
        Case { what: "ME NULL eventInfo", stage: Event, call: |f| unsafe { fmi2NewDiscreteStates(f.c, null_mut()) }, status: ERROR, message: "eventInfo is NULL" },
        // FMI 2.0 §2.1.6: fmi2SetupExperiment comes before fmi2EnterInitializationMode.
        Case { what: "enter init without setup", stage: Instantiated, call: |f| unsafe { fmi2EnterInitializationMode(f.c) }, status: ERROR, message: "fmi2SetupExperiment must be called first" },
        // With a stop time, no step may end after it.
        Case { what: "step past stopTime", stage: Instantiated, call: |f| unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 2.5), OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmi2ExitInitializationMode(f.c), OK);
            assert_eq!(f.step(0.0, 2.0), OK);
            assert_eq!(f.step(2.0, 0.5), OK, "ending on the stop time is fine");
            f.step(2.5, 0.5)
        }, status: ERROR, message: "ends after stopTime 2.5" },
        Case { what: "step past stopTime at once", stage: Instantiated, call: |f| unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 2.5), OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmi2ExitInitializationMode(f.c), OK);
            f.step(0.0, 3.0)
        }, status: ERROR, message: "ends after stopTime" },
        // A step size the time cannot represent.
        Case { what: "step below the time's resolution", stage: Instantiated, call: |f| unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 1e17, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmi2ExitInitializationMode(f.c), OK);
            f.step(1e17, 1.0)
        }, status: ERROR, message: "below the resolution of the time" },
        Case { what: "large time, resolvable step", stage: Instantiated, call: |f| unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 1e15, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            assert_eq!(fmi2ExitInitializationMode(f.c), OK);
            f.step(1e15, 1.0)
        }, status: OK, message: "" },
        // ME: the time advances in Continuous-Time Mode only, and never before a completed step.
        Case { what: "ME SetTime in event mode", stage: Event, call: |f| unsafe { fmi2SetTime(f.c, 0.5) }, status: ERROR, message: "fmi2SetTime: Illegal call sequence." },
        Case { what: "ME SetTime back after completed step", stage: ContinuousTime, call: |f| unsafe {
            assert_eq!(fmi2SetTime(f.c, 0.2), OK);
            assert_eq!(fmi2SetTime(f.c, 0.1), OK, "a rejected trial step may go back");
            let (mut e, mut t) = (0, 0);
            assert_eq!(fmi2CompletedIntegratorStep(f.c, 1, &mut e, &mut t), OK);
            assert_eq!(fmi2SetTime(f.c, 0.3), OK);
            fmi2SetTime(f.c, 0.05)
        }, status: ERROR, message: "time 0.05 is before 0.1" },
        Case { what: "ME SetTime before the event", stage: ContinuousTime, call: |f| unsafe {
            assert_eq!(fmi2SetTime(f.c, 0.2), OK);
            assert_eq!(fmi2EnterEventMode(f.c), OK);
            assert_eq!(fmi2EnterContinuousTimeMode(f.c), OK);
            fmi2SetTime(f.c, 0.15)
        }, status: ERROR, message: "is before 0.2" },
        // FMI 2.0.3: derivatives and nominals may be read in Initialization Mode.
        Case { what: "ME derivatives in init", stage: MeInstantiated, call: |f| unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), OK);
            let mut v = [0.0];
            fmi2GetDerivatives(f.c, v.as_mut_ptr(), 1).max(fmi2GetNominalsOfContinuousStates(f.c, v.as_mut_ptr(), 1))
        }, status: OK, message: "" },
    ]);
}

#[test]
fn a_model_error_returns_the_status_of_its_kind() {
    let with_label = |label: &CStr| {
        let f = Fmu::new(CS);
        let p = label.as_ptr();
        assert_eq!(unsafe { fmi2SetString(f.c, &LABEL, 1, &p) }, OK);
        f.init();
        f
    };
    // Discard: the step did not happen, the time stays, the instance is in StepFailed.
    let f = with_label(c"discard");
    assert_eq!(f.step(0.0, 1.0), DISCARD);
    assert!(f.logged("fmi2DoStep: label discard makes the step discard"));
    let mut last = OK;
    assert_eq!(unsafe { fmi2GetStatus(f.c, 0, &mut last) }, OK);
    assert_eq!(last, DISCARD);
    let mut t = f64::NAN;
    assert_eq!(unsafe { fmi2GetRealStatus(f.c, 2, &mut t) }, OK);
    assert_eq!(t, 0.0);
    assert_eq!(f.get_real(Y), 0.5);
    assert_eq!(unsafe { fmi2Terminate(f.c) }, OK);
    // Fatal: then only fmi2FreeInstance.
    let g = with_label(c"fatal");
    assert_eq!(g.step(0.0, 1.0), FATAL);
    assert!(g.logged("fmi2DoStep: label fatal makes the step fatal"));
    assert_eq!(unsafe { fmi2Terminate(g.c) }, ERROR);
}

#[test]
fn null_component_is_an_error() {
    unsafe {
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 1.0, 0), ERROR);
        assert_eq!(fmi2GetReal(null_mut(), null(), 0, null_mut()), ERROR);
        assert_eq!(fmi2Reset(null_mut()), ERROR);
        fmi2FreeInstance(null_mut());
    }
}

#[test]
fn instantiate_checks() {
    let g = the_guid();
    // GUID mismatch: NULL and a message naming both GUIDs.
    let (f, log) = Fmu::try_new(CS, c"{00000000-0000-0000-0000-000000000000}", None, false);
    assert!(f.is_none());
    let msgs: Vec<String> = log
        .0
        .lock()
        .unwrap()
        .iter()
        .map(|r| r.message.clone())
        .collect();
    assert!(
        msgs.iter()
            .any(|m| m.contains("fmi2Instantiate: GUID") && m.contains(g.to_str().unwrap())),
        "{msgs:?}"
    );
    // Unknown fmuType.
    let (f, log) = Fmu::try_new(7, &g, None, false);
    assert!(f.is_none());
    assert!(log.0.lock().unwrap()[0]
        .message
        .contains("unknown fmuType 7"));
    // NULL GUID, NULL callbacks.
    unsafe {
        let log = Log::default();
        let cb = callbacks(&log, true);
        assert!(fmi2Instantiate(c"a".as_ptr(), CS, null(), null(), &*cb, 0, 0).is_null());
        assert!(log.0.lock().unwrap()[0].message.contains("fmuGUID is NULL"));
        assert!(fmi2Instantiate(c"a".as_ptr(), CS, g.as_ptr(), null(), null(), 0, 0).is_null());
        // A NULL logger is allowed: the instance works and simply does not log.
        let cb = callbacks(&log, false);
        let c = fmi2Instantiate(c"quiet".as_ptr(), CS, g.as_ptr(), null(), &*cb, 0, 1);
        assert!(!c.is_null());
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 0), ERROR);
        fmi2FreeInstance(c);
    }
    // ME of a model without Model Exchange: NULL with a log line.
    unsafe {
        let log = Log::default();
        let cb = callbacks(&log, true);
        let gcs = CString::new(fmi2::xml::guid(&CS_ONLY_INFO)).unwrap();
        let c = fmi2::export::instantiate::<CsOnly>(
            c"x".as_ptr(),
            ME,
            gcs.as_ptr(),
            null(),
            &*cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log.0.lock().unwrap()[0]
            .message
            .contains("cs_only does not implement Model Exchange"));
        let c = fmi2::export::instantiate::<CsOnly>(
            c"x".as_ptr(),
            CS,
            gcs.as_ptr(),
            null(),
            &*cb,
            0,
            0,
        );
        assert!(!c.is_null());
        fmi2::export::free_instance::<CsOnly>(c);
    }
}

#[test]
fn resource_location() {
    // A file: URI reaches the model, anything else is a warning and no resource directory.
    let (f, _) = Fmu::try_new(CS, &the_guid(), Some("file:///fmu/a%20b/"), true);
    let f = f.unwrap();
    assert_eq!(f.messages(), ["resources in /fmu/a b"]);
    let (f, _) = Fmu::try_new(CS, &the_guid(), Some("http://example.org/r"), true);
    let f = f.unwrap();
    assert!(!f.logged("resources in"));
    assert!(
        f.logged("is not a file: URI; no resources available"),
        "{:?}",
        f.messages()
    );
    assert_eq!(f.records()[0].status, 1);
}

#[test]
fn resource_uri_decoding() {
    use fmi2::uri::resource_dir;
    for (uri, expected) in [
        ("file:///a%20b/resources", Some("/a b/resources")),
        ("file:///a%20b/resources/", Some("/a b/resources")),
        ("file:/a/b/", Some("/a/b")),
        ("file:/a/b", Some("/a/b")),
        ("file://localhost/a/b", Some("/a/b")),
        ("FILE:///x", Some("/x")),
        ("file:///", Some("/")),
        ("file:///a%2Fb%25c", Some("/a/b%c")),
        ("file:///%C3%A4", Some("/ä")),
        ("file:///a?query#frag", Some("/a")),
        ("file://remote/a", None),
        ("file:relative/path", None),
        ("http://x/y", None),
        ("no scheme", None),
        ("file:///bad%2", None),
        ("file:///bad%zz", None),
    ] {
        let got = resource_dir(uri).ok();
        assert_eq!(got.as_deref(), expected.map(std::path::Path::new), "{uri}");
    }
}

#[test]
fn logger_gets_format_env_and_instance_name() {
    let f = Fmu::ready();
    let recs = f.records();
    assert!(!recs.is_empty());
    let env = &*f.log as *const Log as usize;
    for r in &recs {
        assert_eq!(r.format, "%s");
        assert_eq!(r.env, env);
        assert_eq!(r.instance, "inst");
    }
    // A message containing printf directives arrives verbatim.
    let bad = CString::new("%n%s%d").unwrap();
    let p = bad.as_ptr();
    unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, &p) };
    assert!(
        f.logged("unknown log category \"%n%s%d\""),
        "{:?}",
        f.messages()
    );
}

#[test]
fn disabled_categories_are_filtered() {
    // Logging off: the model's OK messages are dropped, errors still arrive.
    let (f, _) = Fmu::try_new(CS, &the_guid(), None, false);
    let f = f.unwrap();
    f.init();
    assert!(!f.logged("initialized"));
    assert!(
        !f.logged("fmuResourceLocation is NULL"),
        "warnings are filtered too"
    );
    assert_eq!(f.step(5.0, 1.0), ERROR);
    let recs = f.records();
    assert_eq!(recs.len(), 1, "{recs:?}");
    assert_eq!(
        (recs[0].status, recs[0].category.as_str()),
        (3, "logStatusError")
    );

    // Only logEvents enabled.
    let f = Fmu::new(CS);
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 1, cats.as_ptr()) },
        OK
    );
    f.init();
    assert!(f.logged("no events yet"));
    assert!(!f.logged("initialized"));
    // All on again with no category list; then off.
    assert_eq!(unsafe { fmi2SetDebugLogging(f.c, fmi2True, 0, null()) }, OK);
    assert_eq!(f.set_integer(MODE, 0), ERROR); // fixed parameter: error, always logged
    let f = Fmu::ready();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2False, 0, null()) },
        OK
    );
    let before = f.records().len();
    assert_eq!(f.step(0.0, 1.0), OK);
    assert_eq!(f.records().len(), before);
}

#[test]
fn model_warnings_pass_when_enabled() {
    let f = Fmu::new(CS);
    assert_eq!(f.set_integer(MODE, 3), OK);
    f.init();
    assert_eq!(f.step(0.0, 1.0), OK);
    let r = f
        .records()
        .into_iter()
        .find(|r| r.message == "mode 3 warns")
        .expect("warning sent");
    assert_eq!((r.status, r.category.as_str()), (1, "logModel"));
}

#[test]
fn time_is_start_plus_n_h() {
    let f = Fmu::new(CS);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2False, 0.0, 10.0, fmi2False, 0.0),
            OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    }
    let h = 0.1;
    for n in 0..1000 {
        let t = 10.0 + n as f64 * h;
        assert_eq!(f.step(t, h), OK, "{:?}", f.messages());
    }
    let mut last = 0.0;
    assert_eq!(unsafe { fmi2GetRealStatus(f.c, 2, &mut last) }, OK);
    assert_eq!(last, 10.0 + 999.0 * h + h);
    let mut st = ERROR;
    assert_eq!(unsafe { fmi2GetStatus(f.c, 0, &mut st) }, OK);
    assert_eq!(st, OK);
    let mut term = fmi2True;
    assert_eq!(unsafe { fmi2GetBooleanStatus(f.c, 3, &mut term) }, OK);
    assert_eq!(term, fmi2False);
    // A tiny rounding difference in the communication point is accepted.
    assert_eq!(f.step(110.0 * (1.0 + 1e-12), h), OK);
    // Far from 0 the tolerance stays a rounding allowance, not a fraction of the time.
    let g = Fmu::new(CS);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(g.c, fmi2False, 0.0, 1e9, fmi2False, 0.0),
            OK
        );
        assert_eq!(fmi2EnterInitializationMode(g.c), OK);
        assert_eq!(fmi2ExitInitializationMode(g.c), OK);
    }
    assert_eq!(g.step(1e9, 1.0), OK);
    assert_eq!(g.step(1e9 + 1.5, 1.0), ERROR, "half a step off at t = 1e9");
    assert!(g.logged("is not the time of the FMU"));
}

#[test]
fn values_and_strings() {
    let f = Fmu::new(CS);
    let s = c"new \"label\"";
    unsafe {
        assert_eq!(fmi2SetString(f.c, &LABEL, 1, &s.as_ptr()), OK);
        assert_eq!(fmi2SetString(f.c, &LABEL, 1, &null()), ERROR);
    }
    let f = Fmu::new(CS);
    unsafe { assert_eq!(fmi2SetString(f.c, &LABEL, 1, &s.as_ptr()), OK) };
    assert_eq!(f.set_real(U, 1.0), OK);
    f.init();
    let mut out = [null(); 2];
    unsafe {
        assert_eq!(
            fmi2GetString(f.c, [LABEL, LABEL].as_ptr(), 2, out.as_mut_ptr()),
            OK
        );
        assert_eq!(CStr::from_ptr(out[0]), s);
        assert_eq!(CStr::from_ptr(out[1]), s);
    }
    assert_eq!(f.get_real(GAIN2), 4.0);
    assert_eq!(f.step(0.0, 1.0), OK);
    let expected = 2.0 + (0.5 - 2.0) * (-1.0f64).exp();
    assert_eq!(f.get_real(Y), expected);
    let mut b = 7;
    unsafe { assert_eq!(fmi2GetBoolean(f.c, &ABOVE, 1, &mut b), OK) };
    assert_eq!(b, fmi2True);
    let vrs = [Y, X, U, K];
    let mut vals = [0.0; 4];
    unsafe { assert_eq!(fmi2GetReal(f.c, vrs.as_ptr(), 4, vals.as_mut_ptr()), OK) };
    assert_eq!(vals, [expected, expected, 1.0, 2.0]);
}

#[test]
fn set_is_all_or_nothing() {
    let f = Fmu::ready();
    let vrs = [U, Y];
    let vals = [7.0, 1.0];
    assert_eq!(
        unsafe { fmi2SetReal(f.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        ERROR
    );
    assert_eq!(f.get_real(U), 0.0, "u was not set because y could not be");
}

/// The glue keeps the last reference list each getter and setter found valid: a kept list
/// does not make a different one valid, nor one valid in a state valid in another.
#[test]
fn kept_reference_lists_do_not_pass_other_lists() {
    let f = Fmu::ready();
    let mut vals = [0.0; 3];
    for _ in 0..2 {
        let vrs = [Y, X, U];
        unsafe { assert_eq!(fmi2GetReal(f.c, vrs.as_ptr(), 3, vals.as_mut_ptr()), OK) };
    }
    let other = [Y, X, 4711];
    unsafe {
        assert_eq!(
            fmi2GetReal(f.c, other.as_ptr(), 3, vals.as_mut_ptr()),
            ERROR
        )
    };
    assert!(f
        .messages()
        .iter()
        .any(|m| m.contains("unknown value reference 4711")));

    // The same list, set before initialization and after it.
    let f = Fmu::new(CS);
    assert_eq!(f.set_real(TAU, 2.0), OK);
    f.init();
    assert_eq!(f.set_real(TAU, 2.0), ERROR);
    assert!(f.messages().iter().any(|m| m.contains(
        "(vr 0, causality parameter, variability fixed) cannot be set in state StepComplete"
    )));

    // A list that differs from the kept one in its last reference only.
    let f = Fmu::ready();
    let (ok, bad, vals) = ([U, K], [U, Y], [1.0, 3.0]);
    for _ in 0..2 {
        unsafe { assert_eq!(fmi2SetReal(f.c, ok.as_ptr(), 2, vals.as_ptr()), OK) };
    }
    unsafe { assert_eq!(fmi2SetReal(f.c, bad.as_ptr(), 2, vals.as_ptr()), ERROR) };
    assert!(f
        .messages()
        .iter()
        .any(|m| m.contains("variable y (vr 3, causality output")));
}

/// Steps `n` times from `t` with input `u` and returns the outputs after each step.
fn run(f: &Fmu, t: f64, n: usize, u: f64) -> Vec<u64> {
    assert_eq!(f.set_real(U, u), OK);
    (0..n)
        .map(|i| {
            assert_eq!(f.step(t + i as f64, 1.0), OK, "{:?}", f.messages());
            f.get_real(Y).to_bits()
        })
        .collect()
}

#[test]
fn fmu_state_rolls_back_bit_identically() {
    let f = Fmu::ready();
    run(&f, 0.0, 3, 0.7);
    let mut s: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut s), OK) };
    assert!(!s.is_null());
    let first = run(&f, 3.0, 20, 1.3);
    unsafe { assert_eq!(fmi2SetFMUstate(f.c, s), OK) };
    let again = run(&f, 3.0, 20, 1.3);
    assert_eq!(first, again);
    // Time is part of the state: stepping from the later time is now wrong.
    unsafe { assert_eq!(fmi2SetFMUstate(f.c, s), OK) };
    assert_eq!(f.step(23.0, 1.0), ERROR);
    // Restoring from the Error state is allowed and makes the instance usable again.
    unsafe { assert_eq!(fmi2SetFMUstate(f.c, s), OK) };
    assert_eq!(run(&f, 3.0, 20, 1.3), first);
    // GetFMUstate into an existing state overwrites it.
    let s_before = s;
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut s), OK) };
    assert_eq!(s, s_before);
    let later = run(&f, 23.0, 5, 0.0);
    unsafe { assert_eq!(fmi2SetFMUstate(f.c, s), OK) };
    assert_eq!(run(&f, 23.0, 5, 0.0), later);
    unsafe {
        assert_eq!(fmi2FreeFMUstate(f.c, &mut s), OK);
        assert!(s.is_null());
        assert_eq!(fmi2FreeFMUstate(f.c, &mut s), OK, "freeing NULL is a no-op");
    }
}

fn serialized(f: &Fmu, s: fmi2FMUstate) -> Vec<u8> {
    let mut size = 0usize;
    unsafe { assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut size), OK) };
    let mut buf = vec![0u8; size];
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr().cast(), size),
            OK
        )
    };
    buf
}

#[test]
fn serialize_roundtrip_across_instances() {
    let a = Fmu::ready();
    run(&a, 0.0, 4, 0.9);
    let mut s: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(a.c, &mut s), OK) };
    let bytes = serialized(&a, s);
    assert_eq!(&bytes[..8], b"FMI2STAT");
    let expected = run(&a, 4.0, 10, 0.2);

    // Another instance restores the bytes and continues identically.
    let b = Fmu::ready();
    let mut t: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(b.c, bytes.as_ptr().cast(), bytes.len(), &mut t),
            OK,
            "{:?}",
            b.messages()
        );
        assert_eq!(fmi2SetFMUstate(b.c, t), OK);
    }
    assert_eq!(run(&b, 4.0, 10, 0.2), expected);
    assert_eq!(
        serialized(&b, t),
        bytes,
        "deserialize then serialize gives the same bytes"
    );
    unsafe {
        fmi2FreeFMUstate(a.c, &mut s);
        fmi2FreeFMUstate(b.c, &mut t);
    }
}

#[test]
fn corrupt_serialized_states_are_errors() {
    use fmi2::export::reseal_serialized_state as reseal;
    let a = Fmu::ready();
    run(&a, 0.0, 2, 0.5);
    let mut s: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(a.c, &mut s), OK) };
    let good = serialized(&a, s);
    let guid_at = 8 + 4 + 8; // magic, version, string length
    let flip = |i: usize| {
        let mut b = good.clone();
        b[i] ^= 0x01; // stays ASCII inside the GUID string
        b
    };
    let resealed = |mut b: Vec<u8>| {
        reseal(&mut b);
        b
    };
    let mut long = good.clone();
    long.push(0);
    let mut version = good.clone();
    version[8] = 1;
    let n = good.len();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", Vec::new(), "too short"),
        ("magic", flip(0), "wrong magic bytes"),
        ("version", version, "format version 1"),
        ("guid", flip(guid_at + 1), "checksum mismatch"),
        (
            "guid, resealed",
            resealed(flip(guid_at + 1)),
            "serialized state is for GUID",
        ),
        (
            "truncated by one",
            good[..n - 1].to_vec(),
            "checksum mismatch",
        ),
        ("half", good[..n / 2].to_vec(), "checksum mismatch"),
        (
            "overlong, resealed",
            resealed(long),
            "1 bytes after its end",
        ),
        (
            "length field, resealed",
            resealed(flip(n - 16)),
            "length field",
        ),
        (
            "phase, resealed",
            resealed(flip(guid_at + 38 + 1)),
            "corrupt: state",
        ),
    ];
    for (what, bytes, message) in cases {
        let b = Fmu::ready();
        let mut t: fmi2FMUstate = null_mut();
        let st =
            unsafe { fmi2DeSerializeFMUstate(b.c, bytes.as_ptr().cast(), bytes.len(), &mut t) };
        assert_eq!(st, ERROR, "{what}");
        assert!(t.is_null(), "{what}: no state handed out");
        assert!(
            b.logged(message),
            "{what}: {message:?} not in {:?}",
            b.messages()
        );
    }
    // Any one changed byte is refused.
    let b = Fmu::ready();
    for i in 0..n {
        for bit in [0x01, 0x80] {
            let mut bytes = good.clone();
            bytes[i] ^= bit;
            let mut t: fmi2FMUstate = null_mut();
            let st =
                unsafe { fmi2DeSerializeFMUstate(b.c, bytes.as_ptr().cast(), bytes.len(), &mut t) };
            assert_eq!(st, ERROR, "byte {i} ^ {bit:#x}");
            unsafe { assert_eq!(fmi2Reset(b.c), OK) };
        }
    }
    // Serialize with a wrong size.
    let mut buf = vec![0u8; good.len() + 1];
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(a.c, s, buf.as_mut_ptr().cast(), buf.len()),
            ERROR
        )
    };
    assert!(a.logged("see fmi2SerializedFMUstateSize"));
}

#[test]
fn fmu_states_are_checked_against_a_registry_not_by_reading_them() {
    let a = Fmu::ready();
    let b = Fmu::ready();
    let mut s: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(fmi2GetFMUstate(a.c, &mut s), OK);
        // Another instance's state is refused.
        assert_eq!(fmi2SetFMUstate(b.c, s), ERROR);
        assert!(b.logged("not a live state of this instance"));
        // A stray pointer is refused without being dereferenced.
        let mut junk = 0u64;
        let stray: fmi2FMUstate = (&raw mut junk).cast();
        assert_eq!(fmi2Reset(a.c), OK);
        a.init();
        assert_eq!(fmi2SetFMUstate(a.c, stray), ERROR);
        assert_eq!(fmi2Reset(a.c), OK, "states survive a reset");
        a.init();
        assert_eq!(fmi2SetFMUstate(a.c, s), OK);
        // A double free is an error, found without reading freed memory.
        let copy = s;
        assert_eq!(fmi2FreeFMUstate(a.c, &mut s), OK);
        let mut again = copy;
        assert_eq!(fmi2FreeFMUstate(a.c, &mut again), ERROR);
        assert!(a.logged("already freed"));
        // States still alive when the instance is freed are freed with it (no leak, no error).
        let mut t: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(b.c, &mut t), OK);
    }
}

#[test]
fn blank_instance_names_are_refused() {
    for name in ["", "  ", "\t\n"] {
        let log = Box::<Log>::default();
        let cb = callbacks(&log, true);
        let n = CString::new(name).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                n.as_ptr(),
                CS,
                the_guid().as_ptr(),
                null(),
                &*cb,
                fmi2False,
                fmi2False,
            )
        };
        assert!(c.is_null(), "{name:?} accepted");
        let msgs: Vec<String> = log
            .0
            .lock()
            .unwrap()
            .iter()
            .map(|r| r.message.clone())
            .collect();
        assert!(
            msgs.iter().any(|m| m.contains("is blank")),
            "{name:?}: {msgs:?}"
        );
    }
}

#[test]
fn panic_is_fatal_and_contained() {
    let f = Fmu::new(CS);
    assert_eq!(f.set_integer(MODE, 2), OK);
    f.init();
    let mut s: fmi2FMUstate = null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut s), OK) };
    assert_eq!(f.step(0.0, 1.0), FATAL);
    let fatal = f
        .records()
        .into_iter()
        .find(|r| r.status == 4)
        .expect("fatal logged");
    assert!(
        fatal
            .message
            .contains("fmi2DoStep: panic in the model: mode 2 makes the step panic (at "),
        "{fatal:?}"
    );
    assert!(
        fatal.message.contains("common/mod.rs:"),
        "location: {fatal:?}"
    );
    // Every further call is refused, even those allowed after an error.
    let mut v = 0.0;
    unsafe {
        assert_eq!(fmi2GetReal(f.c, &Y, 1, &mut v), ERROR);
        assert_eq!(fmi2SetFMUstate(f.c, s), ERROR);
        assert_eq!(fmi2Reset(f.c), ERROR);
    }
    assert!(
        f.logged("fmi2Reset: the instance had a fatal error; only fmi2FreeInstance is allowed.")
    );
    // The process lives on, and a new instance works.
    let g = Fmu::ready();
    assert_eq!(g.step(0.0, 1.0), OK);
}

#[test]
fn two_instances_are_independent() {
    let a = Fmu::ready();
    let b = Fmu::ready();
    assert_eq!(a.set_real(U, 1.0), OK);
    assert_eq!(b.set_real(U, -1.0), OK);
    for i in 0..5 {
        assert_eq!(a.step(i as f64, 1.0), OK);
    }
    assert_eq!(b.get_real(Y), 0.5, "b did not move");
    assert_eq!(b.step(0.0, 1.0), OK, "b has its own time");
    assert!(a.get_real(Y) > 1.9 && b.get_real(Y) < 0.0);
    // An error in one leaves the other alone.
    assert_eq!(a.step(99.0, 1.0), ERROR);
    assert_eq!(b.step(1.0, 1.0), OK);
    assert!(!b.logged("currentCommunicationPoint"));
}

#[test]
fn threads_run_instances_in_parallel() {
    // Four instances in four threads, each with its own input, against the same runs made one
    // after the other in this thread.
    let input = |k: usize| 0.3 + 0.2 * k as f64;
    let serial: Vec<Vec<u64>> = (0..4)
        .map(|k| run(&Fmu::ready(), 0.0, 200, input(k)))
        .collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..4)
            .map(|k| sc.spawn(move || run(&Fmu::ready(), 0.0, 200, input(k))))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(parallel, serial);
    assert_ne!(serial[0], serial[1], "the inputs make the runs differ");
}

#[test]
fn reset_returns_to_instantiated_with_start_values() {
    let f = Fmu::new(CS);
    assert_eq!(f.set_real(TAU, 3.0), OK);
    f.init();
    run(&f, 0.0, 3, 1.0);
    unsafe { assert_eq!(fmi2Reset(f.c), OK) };
    assert_eq!(f.step(0.0, 1.0), ERROR, "not initialized after reset");
    unsafe { assert_eq!(fmi2Reset(f.c), OK, "reset from the Error state") };
    f.init();
    assert_eq!(f.get_real(TAU), 1.0);
    assert_eq!(f.get_real(Y), 0.5);
    assert_eq!(f.step(0.0, 1.0), OK);
}

#[test]
fn terminate_then_read() {
    let f = Fmu::ready();
    assert_eq!(f.step(0.0, 1.0), OK);
    unsafe { assert_eq!(fmi2Terminate(f.c), OK) };
    let _ = f.get_real(Y);
    assert_eq!(f.step(1.0, 1.0), ERROR);
}

#[test]
fn model_exchange() {
    let f = Fmu::new(ME);
    let mut nominal = [0.0];
    unsafe {
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(f.c, nominal.as_mut_ptr(), 1),
            OK
        );
        assert_eq!(nominal, [2.0]);
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), OK);
        let mut info = fmi2EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(f.c, &mut info), OK);
        assert_eq!(
            (info.nextEventTimeDefined, info.nextEventTime),
            (fmi2True, 10.0)
        );
        assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
        assert_eq!(fmi2EnterContinuousTimeMode(f.c), OK);
        assert_eq!(f.set_real(U, 1.0), OK);

        // Explicit Euler on the FMI calls reaches the analytic solution closely.
        let (mut t, h) = (0.0, 1e-3);
        let mut x = [0.0];
        let mut dx = [0.0];
        let mut z = [0.0];
        let mut crossed = None;
        assert_eq!(fmi2GetContinuousStates(f.c, x.as_mut_ptr(), 1), OK);
        assert_eq!(x, [0.5]);
        for _ in 0..2000 {
            assert_eq!(fmi2GetDerivatives(f.c, dx.as_mut_ptr(), 1), OK);
            x[0] += h * dx[0];
            t += h;
            assert_eq!(fmi2SetTime(f.c, t), OK);
            assert_eq!(fmi2SetContinuousStates(f.c, x.as_ptr(), 1), OK);
            assert_eq!(fmi2GetEventIndicators(f.c, z.as_mut_ptr(), 1), OK);
            if z[0] > 0.0 && crossed.is_none() {
                crossed = Some(t);
            }
            let (mut enter, mut term) = (fmi2True, fmi2True);
            assert_eq!(
                fmi2CompletedIntegratorStep(f.c, fmi2True, &mut enter, &mut term),
                OK
            );
            assert_eq!((enter, term), (fmi2False, fmi2False));
        }
        let exact = 2.0 - 1.5 * (-2.0f64).exp();
        assert!((x[0] - exact).abs() < 1e-3, "{} vs {exact}", x[0]);
        assert_eq!(f.get_real(Y), x[0]);
        // x − 1 crosses 0 at t = ln(1.5/1) ≈ 0.405.
        let tc = crossed.expect("indicator crossed");
        assert!((tc - 1.5f64.ln()).abs() < 2e-3, "{tc}");

        assert_eq!(fmi2EnterEventMode(f.c), OK);
        assert_eq!(
            fmi2SetContinuousStates(f.c, x.as_ptr(), 1),
            ERROR,
            "only in continuous-time mode"
        );
    }
    // Through an FMU state, ME keeps its mode and time.
    let g = Fmu::new(ME);
    g.init();
    unsafe {
        assert_eq!(fmi2EnterContinuousTimeMode(g.c), OK);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(g.c, &mut s), OK);
        assert_eq!(fmi2EnterEventMode(g.c), OK);
        assert_eq!(fmi2SetFMUstate(g.c, s), OK);
        assert_eq!(
            fmi2SetContinuousStates(g.c, &0.25, 1),
            OK,
            "back in continuous-time mode"
        );
        // An ME state does not fit a CS instance.
        let cs = Fmu::ready();
        let bytes = serialized(&g, s);
        let mut t: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(cs.c, bytes.as_ptr().cast(), bytes.len(), &mut t),
            ERROR
        );
        assert!(cs.logged("other interface type"));
        assert_eq!(fmi2FreeFMUstate(g.c, &mut s), OK);
    }
}
