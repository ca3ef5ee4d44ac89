//! `export_fmu!`: the C entry points of one model type.

/// Exports every FMI 2.0 function (common, Co-Simulation and Model Exchange sets) with C ABI for
/// a type implementing [`Model`](crate::Model). Use once, in the cdylib face crate.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[allow(unsafe_code)]
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::os::raw::c_char {
            $crate::export::get_types_platform()
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::os::raw::c_char {
            $crate::export::get_version()
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::types::fmi2Component,
            logging_on: $crate::types::fmi2Boolean,
            n: usize,
            categories: *const $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_debug_logging::<$model>(c, logging_on, n, categories) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::types::fmi2String,
            fmu_type: ::std::os::raw::c_int,
            guid: $crate::types::fmi2String,
            resource_location: $crate::types::fmi2String,
            functions: *const $crate::types::fmi2CallbackFunctions,
            visible: $crate::types::fmi2Boolean,
            logging_on: $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Component {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    guid,
                    resource_location,
                    functions,
                    visible,
                    logging_on,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::types::fmi2Component) {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::free_instance::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::types::fmi2Component,
            tolerance_defined: $crate::types::fmi2Boolean,
            tolerance: $crate::types::fmi2Real,
            start_time: $crate::types::fmi2Real,
            stop_time_defined: $crate::types::fmi2Boolean,
            stop_time: $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::enter_initialization_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::exit_initialization_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::terminate::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::reset::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_real::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_integer::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_boolean::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_string::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_real::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_integer::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_boolean::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::types::fmi2Component,
            vr: *const $crate::types::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_string::<$model>(c, vr, nvr, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::types::fmi2Component,
            state: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_fmu_state::<$model>(c, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::types::fmi2Component,
            state: $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_fmu_state::<$model>(c, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::types::fmi2Component,
            state: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::free_fmu_state::<$model>(c, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::types::fmi2Component,
            state: $crate::types::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::serialized_fmu_state_size::<$model>(c, state, size) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::types::fmi2Component,
            state: $crate::types::fmi2FMUstate,
            buffer: *mut $crate::types::fmi2Byte,
            size: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::serialize_fmu_state::<$model>(c, state, buffer, size) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::types::fmi2Component,
            buffer: *const $crate::types::fmi2Byte,
            size: usize,
            state: *mut $crate::types::fmi2FMUstate,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::deserialize_fmu_state::<$model>(c, buffer, size, state) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::types::fmi2Component,
            _v_unknown: *const $crate::types::fmi2ValueReference,
            _n_unknown: usize,
            _v_known: *const $crate::types::fmi2ValueReference,
            _n_known: usize,
            _dv_known: *const $crate::types::fmi2Real,
            _dv_unknown: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_directional_derivative::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::types::fmi2Component,
            _vr: *const $crate::types::fmi2ValueReference,
            _nvr: usize,
            _order: *const $crate::types::fmi2Integer,
            _value: *const $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_real_input_derivatives::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::types::fmi2Component,
            _vr: *const $crate::types::fmi2ValueReference,
            _nvr: usize,
            _order: *const $crate::types::fmi2Integer,
            _value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_real_output_derivatives::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::types::fmi2Component,
            current_communication_point: $crate::types::fmi2Real,
            communication_step_size: $crate::types::fmi2Real,
            no_set_prior: $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_prior,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::cancel_step::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Status,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_real_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Integer,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_integer_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_boolean_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::types::fmi2Component,
            kind: ::std::os::raw::c_int,
            value: *mut $crate::types::fmi2String,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_string_status::<$model>(c, kind, value) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterEventMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::enter_event_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(
            c: $crate::types::fmi2Component,
            event_info: *mut $crate::types::fmi2EventInfo,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::new_discrete_states::<$model>(c, event_info) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
            c: $crate::types::fmi2Component,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::enter_continuous_time_mode::<$model>(c) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: $crate::types::fmi2Component,
            no_set_prior: $crate::types::fmi2Boolean,
            enter_event_mode: *mut $crate::types::fmi2Boolean,
            terminate_simulation: *mut $crate::types::fmi2Boolean,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe {
                $crate::export::completed_integrator_step::<$model>(
                    c,
                    no_set_prior,
                    enter_event_mode,
                    terminate_simulation,
                )
            }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetTime(
            c: $crate::types::fmi2Component,
            time: $crate::types::fmi2Real,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_time::<$model>(c, time) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: $crate::types::fmi2Component,
            x: *const $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::set_continuous_states::<$model>(c, x, nx) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDerivatives(
            c: $crate::types::fmi2Component,
            dx: *mut $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_derivatives::<$model>(c, dx, nx) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: $crate::types::fmi2Component,
            z: *mut $crate::types::fmi2Real,
            ni: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_event_indicators::<$model>(c, z, ni) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetContinuousStates(
            c: $crate::types::fmi2Component,
            x: *mut $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_continuous_states::<$model>(c, x, nx) }
        }
        #[allow(unsafe_code)]
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
            c: $crate::types::fmi2Component,
            x: *mut $crate::types::fmi2Real,
            nx: usize,
        ) -> $crate::types::fmi2Status {
            // SAFETY: the importer's arguments, passed on unchanged (see `export`).
            unsafe { $crate::export::get_nominals_of_continuous_states::<$model>(c, x, nx) }
        }
    };
}
