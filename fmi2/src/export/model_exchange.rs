//! The Model Exchange functions: event mode, discrete-state updates, continuous-time mode,
//! time, states, derivatives, event indicators and nominals.

use super::guard::{finite, guard, out_ref, slice_in, slice_out};
use super::phase::{allowed, EntryPoint, Phase};
use crate::model::Model;
use crate::types::*;

pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::model_exchange("fmi2EnterEventMode", allowed::ENTER_EVENT_MODE),
            &mut |inst| {
                inst.glue.committed_time = inst.glue.time;
                inst.glue.phase = Phase::EventMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::model_exchange("fmi2NewDiscreteStates", allowed::NEW_DISCRETE_STATES),
            &mut |inst| {
                let out = out_ref(event_info, "eventInfo")?;
                let update = inst.model.event_update(&inst.log)?;
                if let Some(t) = update.next_event_time {
                    finite("nextEventTime", t)?;
                }
                inst.glue.terminate_requested |= update.terminate;
                *out = fmi2EventInfo {
                    newDiscreteStatesNeeded: fmi2False,
                    terminateSimulation: if update.terminate {
                        fmi2True
                    } else {
                        fmi2False
                    },
                    nominalsOfContinuousStatesChanged: fmi2False,
                    valuesOfContinuousStatesChanged: if update.values_of_states_changed {
                        fmi2True
                    } else {
                        fmi2False
                    },
                    nextEventTimeDefined: if update.next_event_time.is_some() {
                        fmi2True
                    } else {
                        fmi2False
                    },
                    nextEventTime: update.next_event_time.unwrap_or(0.0),
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::model_exchange(
                "fmi2EnterContinuousTimeMode",
                allowed::ENTER_CONTINUOUS_TIME_MODE,
            ),
            &mut |inst| {
                inst.glue.phase = Phase::ContinuousTimeMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::model_exchange(
                "fmi2CompletedIntegratorStep",
                allowed::COMPLETED_INTEGRATOR_STEP,
            ),
            &mut |inst| {
                let enter = out_ref(enter_event_mode, "enterEventMode")?;
                let term = out_ref(terminate_simulation, "terminateSimulation")?;
                inst.glue.committed_time = inst.glue.time;
                *enter = if inst.model.completed_integrator_step() {
                    fmi2True
                } else {
                    fmi2False
                };
                *term = if inst.glue.terminate_requested {
                    fmi2True
                } else {
                    fmi2False
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::model_exchange("fmi2SetTime", allowed::SET_TIME),
            &mut |inst| {
                let t = finite("time", time)?;
                if t < inst.glue.committed_time {
                    return Err(format!(
                        "time {t} is before {}, the time of the last completed integrator step \
                     or event",
                        inst.glue.committed_time
                    )
                    .into());
                }
                inst.glue.time = t;
                inst.model.set_time(t);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

fn check_len(what: &str, n: usize, expected: usize) -> Result<(), String> {
    if n == expected {
        Ok(())
    } else {
        Err(format!("{what} is {n} but the model has {expected}"))
    }
}

fn number_of_event_indicators<M: Model>() -> usize {
    M::info()
        .model_exchange
        .map_or(0, |m| m.number_of_event_indicators)
}

pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::model_exchange("fmi2SetContinuousStates", allowed::SET_CONTINUOUS_STATES),
            &mut |inst| {
                check_len("nx", nx, inst.model.number_of_states())?;
                let x = slice_in(x, nx, "x[]")?;
                if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                    return Err(format!("x[{i}] = {} is not finite", x[i]).into());
                }
                inst.model.set_states(x);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// The four array getters of Model Exchange: `n` (the argument called `n_name`) must be
/// `expected(model)`, `out` an array of `n` reals (called `out_name` in messages) that `fill`
/// writes.
///
/// # Safety
/// As for the `fmi2Get…` functions that call it: `c` and `out` are what FMI 2.0 requires of the
/// importer.
unsafe fn fill_reals<M: Model>(
    c: fmi2Component,
    entry: EntryPoint,
    (n_name, n): (&str, usize),
    (out_name, out): (&str, *mut fmi2Real),
    expected: fn(&M) -> usize,
    fill: fn(&mut M, &mut [f64]),
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(c, entry, &mut |inst| {
            check_len(n_name, n, expected(&inst.model))?;
            let out = slice_out(out, n, out_name)?;
            fill(&mut inst.model, out);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

pub unsafe fn get_derivatives<M: Model>(
    c: fmi2Component,
    dx: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: the caller's contract is `fill_reals`'s.
    unsafe {
        fill_reals::<M>(
            c,
            EntryPoint::model_exchange("fmi2GetDerivatives", allowed::GET_DERIVATIVES),
            ("nx", nx),
            ("derivatives[]", dx),
            M::number_of_states,
            M::get_derivatives,
        )
    }
}

pub unsafe fn get_event_indicators<M: Model>(
    c: fmi2Component,
    z: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    // SAFETY: the caller's contract is `fill_reals`'s.
    unsafe {
        fill_reals::<M>(
            c,
            EntryPoint::model_exchange("fmi2GetEventIndicators", allowed::GET_EVENT_INDICATORS),
            ("ni", ni),
            ("eventIndicators[]", z),
            |_| number_of_event_indicators::<M>(),
            M::get_event_indicators,
        )
    }
}

pub unsafe fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: the caller's contract is `fill_reals`'s.
    unsafe {
        fill_reals::<M>(
            c,
            EntryPoint::model_exchange("fmi2GetContinuousStates", allowed::GET_CONTINUOUS_STATES),
            ("nx", nx),
            ("x[]", x),
            M::number_of_states,
            |m, x| m.get_states(x),
        )
    }
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: the caller's contract is `fill_reals`'s.
    unsafe {
        fill_reals::<M>(
            c,
            EntryPoint::model_exchange("fmi2GetNominalsOfContinuousStates", allowed::GET_NOMINALS),
            ("nx", nx),
            ("x_nominal[]", x),
            M::number_of_states,
            |m, x| m.get_nominals(x),
        )
    }
}
