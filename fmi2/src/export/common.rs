//! The functions of both interfaces: version and platform, instantiation and freeing, debug
//! logging, the experiment set-up, initialization, termination, reset and the (unsupported)
//! directional derivatives.

use std::collections::HashSet;
use std::os::raw::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::fmu_state::Snapshot;
use super::guard::{c_str, finite, guard, panic_message, slice_in, InsideFmu};
use super::instance::{CheckedRefs, GlueState, Instance, VariableIndex};
use super::phase::{allowed, EntryPoint, Phase};
use crate::logger::FmiLogger;
use crate::model::{Environment, Model};
use crate::types::*;
use crate::uri::resource_dir;
use crate::xml::{guid, log_categories};

/// `fmi2GetTypesPlatform`; generic, as every entry point, so that `export_fmu!` calls all alike.
#[must_use]
pub fn get_types_platform<M: Model>() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[must_use]
pub fn get_version<M: Model>() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: c_int,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null; the importer passes a valid callback struct.
    let callbacks = unsafe { *functions };
    let _inside = InsideFmu::enter();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let info = M::info();
        let categories = log_categories(info).into_iter().map(|(n, _)| n).collect();
        // SAFETY: the importer passes NUL-terminated strings or NULL.
        let name = unsafe { c_str(instance_name, "instanceName") };
        let log = FmiLogger::new(
            callbacks.logger,
            callbacks.componentEnvironment,
            name.as_ref().map_or("?", |s| s),
            logging_on != fmi2False,
            categories,
        );
        let fail = |log: &FmiLogger, msg: String| {
            log.error(&format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        let name = match name {
            Ok(n) if n.trim().is_empty() => {
                return fail(
                    &log,
                    format!("instanceName {n:?} is blank; give each instance a name"),
                )
            }
            Ok(n) => n.to_string(),
            Err(e) => return fail(&log, e),
        };
        let model_exchange = match fmu_type {
            0 => true,
            1 => false,
            t => return fail(&log, format!("unknown fmuType {t}")),
        };
        if model_exchange && info.model_exchange.is_none() {
            return fail(
                &log,
                format!(
                    "{} does not implement Model Exchange",
                    info.model_identifier
                ),
            );
        }
        let expected = guid(info);
        // SAFETY: as above.
        match unsafe { c_str(fmu_guid, "fmuGUID") } {
            Ok(g) if g == expected => {}
            Ok(g) => {
                return fail(
                    &log,
                    format!(
                        "GUID {g:?} does not match {expected:?} of this FMU's modelDescription.xml"
                    ),
                )
            }
            Err(e) => return fail(&log, e),
        }
        let resource_dir = if resource_location.is_null() {
            log.warning("fmi2Instantiate: fmuResourceLocation is NULL; no resources available");
            None
        } else {
            // SAFETY: as above.
            match unsafe { c_str(resource_location, "fmuResourceLocation") }.and_then(resource_dir)
            {
                Ok(dir) => Some(dir),
                Err(e) => {
                    log.warning(&format!("fmi2Instantiate: {e}; no resources available"));
                    None
                }
            }
        };
        let env = Environment {
            instance_name: name,
            resource_dir,
            model_exchange,
        };
        let model = match M::new(&env, &log) {
            Ok(m) => m,
            Err(e) => return fail(&log, e.message),
        };
        let inst = Box::new(Instance {
            model,
            log,
            env,
            guid: expected,
            variables: VariableIndex::new::<M>(),
            glue: GlueState::INITIAL,
            strings: Vec::new(),
            checked: CheckedRefs::default(),
            live_states: HashSet::new(),
        });
        Box::into_raw(inst).cast::<c_void>()
    }));
    match result {
        Ok(c) => c,
        Err(payload) => {
            let log = FmiLogger::new(
                callbacks.logger,
                callbacks.componentEnvironment,
                "?",
                false,
                Vec::new(),
            );
            let _ = catch_unwind(AssertUnwindSafe(|| {
                log.send(
                    fmi2Status::fmi2Fatal,
                    crate::logger::CATEGORY_ERROR,
                    &format!(
                        "fmi2Instantiate: panic in the model: {}",
                        panic_message(payload.as_ref())
                    ),
                );
            }));
            std::ptr::null_mut()
        }
    }
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from `instantiate::<M>` and is freed once (the importer's obligation).
    let inst = unsafe { Box::from_raw(c.cast::<Instance<M>>()) };
    let _inside = InsideFmu::enter();
    let _ = catch_unwind(AssertUnwindSafe(move || {
        // The FMU states still alive belong to this instance and die with it.
        for &p in &inst.live_states {
            // SAFETY: every address in `live_states` came from `Box::into_raw` of a
            // `Snapshot<M>` in `store_snapshot` and has not been freed (freeing removes it).
            drop(unsafe { Box::from_raw(p as *mut Snapshot<M>) });
        }
        drop(inst);
    }));
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING),
            &mut |inst| {
                let ptrs = slice_in(categories, n, "categories[]")?;
                let mut names = Vec::with_capacity(n);
                for (i, &p) in ptrs.iter().enumerate() {
                    names.push(c_str(p, &format!("categories[{i}]"))?);
                }
                inst.log
                    .set_debug_logging(logging_on != fmi2False, &names)?;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetupExperiment", allowed::SETUP_EXPERIMENT),
            &mut |inst| {
                let start = finite("startTime", start_time)?;
                // Some importers say "defined" with +inf to mean "no stop time".
                let stop = if stop_time_defined != fmi2False && stop_time != f64::INFINITY {
                    Some(finite("stopTime", stop_time)?)
                } else {
                    None
                };
                if stop.is_some_and(|s| s < start) {
                    return Err(
                        format!("stopTime {stop_time} is before startTime {start_time}").into(),
                    );
                }
                inst.glue.start_time = start;
                inst.glue.time = start;
                inst.glue.committed_time = start;
                inst.glue.stop_time = stop;
                inst.glue.experiment_set_up = true;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common(
                "fmi2EnterInitializationMode",
                allowed::ENTER_INITIALIZATION_MODE,
            ),
            &mut |inst| {
                if !inst.glue.experiment_set_up {
                    return Err(
                        "fmi2SetupExperiment must be called first (it gives the start time)".into(),
                    );
                }
                inst.model
                    .enter_initialization(inst.glue.start_time, &inst.log)?;
                inst.glue.phase = Phase::InitializationMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common(
                "fmi2ExitInitializationMode",
                allowed::EXIT_INITIALIZATION_MODE,
            ),
            &mut |inst| {
                inst.model.exit_initialization(&inst.log)?;
                inst.glue.phase = if inst.env.model_exchange {
                    Phase::EventMode
                } else {
                    Phase::StepComplete
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2Terminate", allowed::TERMINATE),
            &mut |inst| {
                inst.model.terminate(&inst.log)?;
                inst.glue.phase = Phase::Terminated;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2Reset", allowed::RESET),
            &mut |inst| {
                inst.model = M::new(&inst.env, &inst.log)?;
                inst.glue = GlueState::INITIAL;
                inst.strings.clear();
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _v_unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common(
                "fmi2GetDirectionalDerivative",
                allowed::GET_DIRECTIONAL_DERIVATIVE,
            ),
            &mut |_| Err("not supported: providesDirectionalDerivative is false".into()),
        )
    }
}
