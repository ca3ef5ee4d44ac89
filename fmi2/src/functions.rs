//! The FMI 2.0 functions, each written once: its C name, the name of its Rust counterpart and
//! its signature (`fmi2FunctionTypes.h`). [`fmi2_function_table!`](crate::fmi2_function_table)
//! hands the whole list to a macro of the caller's, which makes of it what that side needs: the
//! C entry points of [`export_fmu!`](crate::export_fmu) on the FMU side, the importer's
//! function-pointer tables on the master side.

/// Invokes `callback! { <extra tokens> common { … } co_simulation { … } model_exchange { … } }`
/// with one entry per FMI 2.0 function, in the order of the standard's header:
///
/// ```text
/// fmi2GetReal get_real (c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize,
///     value: *mut fmi2Real) -> <status>;
/// ```
///
/// (every type as a `$crate::types` or `std::os::raw` path). `status` is the type that stands
/// for `fmi2Status`, as a return value and behind `fmi2GetStatus`'s pointer: the FMU side
/// returns `fmi2Status` itself, an importer takes a `c_int` so that an out-of-range value from
/// a faulty FMU is not undefined behaviour. The tokens after `status = …;` are passed on to the
/// callback unchanged, before the groups.
///
/// ```ignore
/// fmi2::fmi2_function_table!([my_macro] status = std::os::raw::c_int; extra tokens);
/// ```
#[macro_export]
macro_rules! fmi2_function_table {
    ([$($callback:tt)*] status = $status:ty; $($extra:tt)*) => {
        $($callback)*! {
            $($extra)*
            common {
                fmi2GetTypesPlatform get_types_platform () -> *const ::std::os::raw::c_char;
                fmi2GetVersion get_version () -> *const ::std::os::raw::c_char;
                fmi2SetDebugLogging set_debug_logging (
                    c: $crate::types::fmi2Component,
                    logging_on: $crate::types::fmi2Boolean,
                    n_categories: usize,
                    categories: *const $crate::types::fmi2String
                ) -> $status;
                fmi2Instantiate instantiate (
                    instance_name: $crate::types::fmi2String,
                    fmu_type: ::std::os::raw::c_int,
                    fmu_guid: $crate::types::fmi2String,
                    resource_location: $crate::types::fmi2String,
                    functions: *const $crate::types::fmi2CallbackFunctions,
                    visible: $crate::types::fmi2Boolean,
                    logging_on: $crate::types::fmi2Boolean
                ) -> $crate::types::fmi2Component;
                fmi2FreeInstance free_instance (c: $crate::types::fmi2Component);
                fmi2SetupExperiment setup_experiment (
                    c: $crate::types::fmi2Component,
                    tolerance_defined: $crate::types::fmi2Boolean,
                    tolerance: $crate::types::fmi2Real,
                    start_time: $crate::types::fmi2Real,
                    stop_time_defined: $crate::types::fmi2Boolean,
                    stop_time: $crate::types::fmi2Real
                ) -> $status;
                fmi2EnterInitializationMode enter_initialization_mode (
                    c: $crate::types::fmi2Component
                ) -> $status;
                fmi2ExitInitializationMode exit_initialization_mode (
                    c: $crate::types::fmi2Component
                ) -> $status;
                fmi2Terminate terminate (c: $crate::types::fmi2Component) -> $status;
                fmi2Reset reset (c: $crate::types::fmi2Component) -> $status;
                fmi2GetReal get_real (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *mut $crate::types::fmi2Real
                ) -> $status;
                fmi2GetInteger get_integer (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *mut $crate::types::fmi2Integer
                ) -> $status;
                fmi2GetBoolean get_boolean (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *mut $crate::types::fmi2Boolean
                ) -> $status;
                fmi2GetString get_string (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *mut $crate::types::fmi2String
                ) -> $status;
                fmi2SetReal set_real (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *const $crate::types::fmi2Real
                ) -> $status;
                fmi2SetInteger set_integer (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *const $crate::types::fmi2Integer
                ) -> $status;
                fmi2SetBoolean set_boolean (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *const $crate::types::fmi2Boolean
                ) -> $status;
                fmi2SetString set_string (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    value: *const $crate::types::fmi2String
                ) -> $status;
                fmi2GetFMUstate get_fmu_state (
                    c: $crate::types::fmi2Component,
                    state: *mut $crate::types::fmi2FMUstate
                ) -> $status;
                fmi2SetFMUstate set_fmu_state (
                    c: $crate::types::fmi2Component,
                    state: $crate::types::fmi2FMUstate
                ) -> $status;
                fmi2FreeFMUstate free_fmu_state (
                    c: $crate::types::fmi2Component,
                    state: *mut $crate::types::fmi2FMUstate
                ) -> $status;
                fmi2SerializedFMUstateSize serialized_fmu_state_size (
                    c: $crate::types::fmi2Component,
                    state: $crate::types::fmi2FMUstate,
                    size: *mut usize
                ) -> $status;
                fmi2SerializeFMUstate serialize_fmu_state (
                    c: $crate::types::fmi2Component,
                    state: $crate::types::fmi2FMUstate,
                    buffer: *mut $crate::types::fmi2Byte,
                    size: usize
                ) -> $status;
                fmi2DeSerializeFMUstate deserialize_fmu_state (
                    c: $crate::types::fmi2Component,
                    buffer: *const $crate::types::fmi2Byte,
                    size: usize,
                    state: *mut $crate::types::fmi2FMUstate
                ) -> $status;
                fmi2GetDirectionalDerivative get_directional_derivative (
                    c: $crate::types::fmi2Component,
                    v_unknown: *const $crate::types::fmi2ValueReference,
                    n_unknown: usize,
                    v_known: *const $crate::types::fmi2ValueReference,
                    n_known: usize,
                    dv_known: *const $crate::types::fmi2Real,
                    dv_unknown: *mut $crate::types::fmi2Real
                ) -> $status;
            }
            co_simulation {
                fmi2SetRealInputDerivatives set_real_input_derivatives (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    order: *const $crate::types::fmi2Integer,
                    value: *const $crate::types::fmi2Real
                ) -> $status;
                fmi2GetRealOutputDerivatives get_real_output_derivatives (
                    c: $crate::types::fmi2Component,
                    vr: *const $crate::types::fmi2ValueReference,
                    nvr: usize,
                    order: *const $crate::types::fmi2Integer,
                    value: *mut $crate::types::fmi2Real
                ) -> $status;
                fmi2DoStep do_step (
                    c: $crate::types::fmi2Component,
                    current_communication_point: $crate::types::fmi2Real,
                    communication_step_size: $crate::types::fmi2Real,
                    no_set_prior_state: $crate::types::fmi2Boolean
                ) -> $status;
                fmi2CancelStep cancel_step (c: $crate::types::fmi2Component) -> $status;
                fmi2GetStatus get_status (
                    c: $crate::types::fmi2Component,
                    kind: ::std::os::raw::c_int,
                    value: *mut $status
                ) -> $status;
                fmi2GetRealStatus get_real_status (
                    c: $crate::types::fmi2Component,
                    kind: ::std::os::raw::c_int,
                    value: *mut $crate::types::fmi2Real
                ) -> $status;
                fmi2GetIntegerStatus get_integer_status (
                    c: $crate::types::fmi2Component,
                    kind: ::std::os::raw::c_int,
                    value: *mut $crate::types::fmi2Integer
                ) -> $status;
                fmi2GetBooleanStatus get_boolean_status (
                    c: $crate::types::fmi2Component,
                    kind: ::std::os::raw::c_int,
                    value: *mut $crate::types::fmi2Boolean
                ) -> $status;
                fmi2GetStringStatus get_string_status (
                    c: $crate::types::fmi2Component,
                    kind: ::std::os::raw::c_int,
                    value: *mut $crate::types::fmi2String
                ) -> $status;
            }
            model_exchange {
                fmi2EnterEventMode enter_event_mode (c: $crate::types::fmi2Component) -> $status;
                fmi2NewDiscreteStates new_discrete_states (
                    c: $crate::types::fmi2Component,
                    event_info: *mut $crate::types::fmi2EventInfo
                ) -> $status;
                fmi2EnterContinuousTimeMode enter_continuous_time_mode (
                    c: $crate::types::fmi2Component
                ) -> $status;
                fmi2CompletedIntegratorStep completed_integrator_step (
                    c: $crate::types::fmi2Component,
                    no_set_prior_state: $crate::types::fmi2Boolean,
                    enter_event_mode: *mut $crate::types::fmi2Boolean,
                    terminate_simulation: *mut $crate::types::fmi2Boolean
                ) -> $status;
                fmi2SetTime set_time (
                    c: $crate::types::fmi2Component,
                    time: $crate::types::fmi2Real
                ) -> $status;
                fmi2SetContinuousStates set_continuous_states (
                    c: $crate::types::fmi2Component,
                    x: *const $crate::types::fmi2Real,
                    nx: usize
                ) -> $status;
                fmi2GetDerivatives get_derivatives (
                    c: $crate::types::fmi2Component,
                    derivatives: *mut $crate::types::fmi2Real,
                    nx: usize
                ) -> $status;
                fmi2GetEventIndicators get_event_indicators (
                    c: $crate::types::fmi2Component,
                    event_indicators: *mut $crate::types::fmi2Real,
                    ni: usize
                ) -> $status;
                fmi2GetContinuousStates get_continuous_states (
                    c: $crate::types::fmi2Component,
                    x: *mut $crate::types::fmi2Real,
                    nx: usize
                ) -> $status;
                fmi2GetNominalsOfContinuousStates get_nominals_of_continuous_states (
                    c: $crate::types::fmi2Component,
                    x_nominal: *mut $crate::types::fmi2Real,
                    nx: usize
                ) -> $status;
            }
        }
    };
}
