//! The Co-Simulation functions: `fmi2DoStep` with its checks of the communication point, the
//! status getters, and the unsupported input and output derivatives and `fmi2CancelStep`.

use std::os::raw::c_int;

use super::guard::{guard, out_ref};
use super::instance::Instance;
use super::phase::{allowed, EntryPoint, Phase};
use crate::model::{ErrorKind, Model, ModelResult};
use crate::types::*;

/// How far two times near `t` may differ by rounding alone, for a step of `h`: 1e-12 of `t`,
/// a billionth of the step and 64 units in the last place of `t`, but never more than 1 % of
/// the step (it used to be 1e-9 of |t|: a whole second at t = 1e9).
fn time_tolerance(t: f64, h: f64) -> f64 {
    let a = t.abs();
    let ulp = f64::from_bits(a.to_bits() + 1) - a;
    (1e-12 * a + 1e-9 * h.abs() + 64.0 * ulp).min(0.01 * h.abs())
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation(
                "fmi2SetRealInputDerivatives",
                allowed::SET_REAL_INPUT_DERIVATIVES,
            ),
            &mut |_| Err("not supported: canInterpolateInputs is false".into()),
        )
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation(
                "fmi2GetRealOutputDerivatives",
                allowed::GET_REAL_OUTPUT_DERIVATIVES,
            ),
            &mut |_| Err("not supported: maxOutputDerivativeOrder is 0".into()),
        )
    }
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2DoStep", allowed::DO_STEP),
            &mut |inst| {
                let t = current_communication_point;
                let h = communication_step_size;
                if !(h > 0.0 && h.is_finite()) {
                    return Err(format!(
                        "communicationStepSize must be > 0 and finite but was {h}"
                    )
                    .into());
                }
                let now = inst.glue.time;
                // Masters compute t as t0 + n·h or as a sum of steps: they may differ from the
                // FMU's time by rounding, never by more (the tolerance does not grow with |t|
                // beyond its rounding).
                if !t.is_finite() || (t - now).abs() > time_tolerance(now, h) {
                    return Err(format!(
                        "currentCommunicationPoint {t} is not the time of the FMU {now}"
                    )
                    .into());
                }
                if let Some(stop) = inst.glue.stop_time {
                    if t + h > stop + time_tolerance(stop, h) {
                        return Err(format!(
                        "the step from {t} by {h} ends after stopTime {stop} (fmi2SetupExperiment)"
                    )
                        .into());
                    }
                }
                // A step size the time cannot resolve would advance the time by something else.
                let advance = (t + h) - t;
                if (advance - h).abs() > 1e-3 * h {
                    return Err(format!(
                        "communicationStepSize {h} is below the resolution of the time {t} \
                     (t + h - t = {advance})"
                    )
                    .into());
                }
                inst.glue.last_step = fmi2Status::fmi2Error;
                if let Err(e) = inst.model.do_step(t, h, &inst.log) {
                    if e.kind == ErrorKind::Discard {
                        // The step did not reach t + h: the time stays, fmi2GetStatus answers
                        // Discard, and the instance is in StepFailed (getters, FMU states,
                        // fmi2Terminate, fmi2Reset) until a state is restored.
                        inst.glue.last_step = fmi2Status::fmi2Discard;
                        inst.glue.phase = Phase::StepFailed;
                    }
                    return Err(e);
                }
                // The end point the master asked for, not an accumulated sum.
                inst.glue.time = t + h;
                inst.glue.last_step = fmi2Status::fmi2OK;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2CancelStep", allowed::CANCEL_STEP),
            &mut |_| Err("canRunAsynchronuously is false: no step is in progress".into()),
        )
    }
}

fn status_kind(kind: c_int) -> Result<fmi2StatusKind, String> {
    Ok(match kind {
        0 => fmi2StatusKind::fmi2DoStepStatus,
        1 => fmi2StatusKind::fmi2PendingStatus,
        2 => fmi2StatusKind::fmi2LastSuccessfulTime,
        3 => fmi2StatusKind::fmi2Terminated,
        k => return Err(format!("unknown fmi2StatusKind {k}")),
    })
}

/// The answer for a status kind that this getter does not provide.
fn not_available<M: Model>(
    inst: &Instance<M>,
    func: &str,
    kind: fmi2StatusKind,
) -> ModelResult<fmi2Status> {
    if inst
        .log
        .wants(fmi2Status::fmi2Discard, crate::logger::CATEGORY_WARNING)
    {
        inst.log.send(
            fmi2Status::fmi2Discard,
            crate::logger::CATEGORY_WARNING,
            &format!("{func}: {kind:?} is not available here"),
        );
    }
    Ok(fmi2Status::fmi2Discard)
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2GetStatus", allowed::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                let value = out_ref(value, "value")?;
                match kind {
                    fmi2StatusKind::fmi2DoStepStatus => {
                        *value = inst.glue.last_step;
                        Ok(fmi2Status::fmi2OK)
                    }
                    k => not_available(inst, "fmi2GetStatus", k),
                }
            },
        )
    }
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2GetRealStatus", allowed::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                let value = out_ref(value, "value")?;
                match kind {
                    fmi2StatusKind::fmi2LastSuccessfulTime => {
                        *value = inst.glue.time;
                        Ok(fmi2Status::fmi2OK)
                    }
                    k => not_available(inst, "fmi2GetRealStatus", k),
                }
            },
        )
    }
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2GetIntegerStatus", allowed::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                out_ref(value, "value")?;
                not_available(inst, "fmi2GetIntegerStatus", kind)
            },
        )
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2GetBooleanStatus", allowed::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                let value = out_ref(value, "value")?;
                match kind {
                    fmi2StatusKind::fmi2Terminated => {
                        *value = if inst.glue.terminate_requested {
                            fmi2True
                        } else {
                            fmi2False
                        };
                        Ok(fmi2Status::fmi2OK)
                    }
                    k => not_available(inst, "fmi2GetBooleanStatus", k),
                }
            },
        )
    }
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::co_simulation("fmi2GetStringStatus", allowed::GET_STATUS),
            &mut |inst| {
                let kind = status_kind(kind)?;
                out_ref(value, "value")?;
                not_available(inst, "fmi2GetStringStatus", kind)
            },
        )
    }
}
