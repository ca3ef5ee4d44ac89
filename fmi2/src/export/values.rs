//! `fmi2Get*` and `fmi2Set*`: value references checked against the declaration, settability
//! per causality, variability and state, non-finite reals refused.

use std::ffi::CString;

use super::guard::{c_str, guard, slice_in, slice_out};
use super::instance::Instance;
use super::phase::{allowed, EntryPoint, Phase};
use crate::model::{Model, ValueReference, VarType};
use crate::types::*;

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetReal", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    inst.variables.find::<M>(VarType::Real, *r)?;
                    *o = inst.model.get_real(*r);
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetInteger", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    inst.variables.find::<M>(VarType::Integer, *r)?;
                    *o = inst.model.get_integer(*r);
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetBoolean", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    inst.variables.find::<M>(VarType::Boolean, *r)?;
                    *o = if inst.model.get_boolean(*r) {
                        fmi2True
                    } else {
                        fmi2False
                    };
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2GetString", allowed::GET),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let out = slice_out(value, nvr, "value[]")?;
                for r in refs {
                    inst.variables.find::<M>(VarType::String, *r)?;
                }
                inst.strings.clear();
                for (r, o) in refs.iter().zip(out.iter_mut()) {
                    let s = inst.model.get_string(*r);
                    let s = CString::new(s)
                        .map_err(|_| format!("string value of vr {r} contains a NUL byte"))?;
                    // The heap buffer of a CString does not move when the Vec grows.
                    *o = s.as_ptr();
                    inst.strings.push(s);
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// Checks that variable `vr` of type `ty` exists and may be set in the current state.
fn check_set<M: Model>(inst: &Instance<M>, ty: VarType, vr: ValueReference) -> Result<(), String> {
    let idx = inst.variables.find::<M>(ty, vr)?;
    let s = inst.variables.settable[idx];
    let allowed = match inst.glue.phase {
        Phase::Instantiated => s.instantiated,
        Phase::InitializationMode => s.initialization,
        Phase::StepComplete | Phase::EventMode => s.initialized,
        Phase::ContinuousTimeMode => s.continuous_time,
        _ => false,
    };
    if allowed {
        Ok(())
    } else {
        let v = &M::info().variables[idx];
        Err(format!(
            "variable {} (vr {vr}, causality {}, variability {}) cannot be set in state {:?}",
            v.name,
            v.causality.name(),
            v.variability.name(),
            inst.glue.phase
        ))
    }
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetReal", allowed::SET_REAL),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                for (&r, &v) in refs.iter().zip(vals) {
                    check_set(inst, VarType::Real, r)?;
                    if !v.is_finite() {
                        return Err(format!("value {v} for vr {r} is not finite").into());
                    }
                }
                for (&r, &v) in refs.iter().zip(vals) {
                    inst.model.set_real(r, v)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetInteger", allowed::SET_OTHER),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                for &r in refs {
                    check_set(inst, VarType::Integer, r)?;
                }
                for (&r, &v) in refs.iter().zip(vals) {
                    inst.model.set_integer(r, v)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetBoolean", allowed::SET_OTHER),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                for &r in refs {
                    check_set(inst, VarType::Boolean, r)?;
                }
                for (&r, &v) in refs.iter().zip(vals) {
                    inst.model.set_boolean(r, v != fmi2False)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` and the pointer arguments are what FMI 2.0 requires of the importer
    // (the contract of `guard` and of the argument helpers, which check for NULL).
    unsafe {
        guard::<M>(
            c,
            EntryPoint::common("fmi2SetString", allowed::SET_OTHER),
            &mut |inst| {
                let refs = slice_in(vr, nvr, "vr[]")?;
                let vals = slice_in(value, nvr, "value[]")?;
                for (i, (&r, &p)) in refs.iter().zip(vals).enumerate() {
                    check_set(inst, VarType::String, r)?;
                    c_str(p, &format!("value[{i}]"))?;
                }
                for (i, (&r, &p)) in refs.iter().zip(vals).enumerate() {
                    inst.model
                        .set_string(r, c_str(p, &format!("value[{i}]"))?)?;
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}
