//! Loading an FMU binary (`libloading`, `RTLD_NOW | RTLD_LOCAL`) and the table of its `fmi2*`
//! functions.

use std::os::raw::{c_char, c_int};
use std::path::Path;

use libloading::os::unix::{Library as Dl, RTLD_LOCAL, RTLD_NOW};

use fmi2::types::*;

/// Why a library could not be used.
pub enum LoadError {
    Open(String),
    MissingSymbol(&'static str),
}

macro_rules! fmi2_functions {
    ($(#[$doc:meta])* struct $table:ident;
     $( $field:ident : $sym:literal => fn($($arg:ty),*) $(-> $ret:ty)? ; )*) => {
        $(#[$doc])*
        /// Statuses are returned as `c_int` (converted with [`fmi2Status::from_raw`]) so that an
        /// out-of-range value from a faulty FMU is not undefined behaviour.
        #[allow(non_snake_case)]
        pub struct $table {
            $( pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )*
        }

        impl $table {
            /// Resolves every symbol; the first missing one is named in the error.
            ///
            /// # Safety
            /// The symbols must have the FMI 2.0 signatures (the FMU's obligation); the
            /// pointers are valid while `lib` is loaded.
            unsafe fn resolve(lib: &Dl) -> Result<Self, LoadError> {
                Ok(Self {
                    $( $field: {
                        let name = concat!($sym, "\0");
                        // SAFETY: as above.
                        match unsafe { lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(name.as_bytes()) } {
                            Ok(f) => *f,
                            Err(_) => return Err(LoadError::MissingSymbol($sym)),
                        }
                    }, )*
                })
            }
        }
    };
}

fmi2_functions! {
    /// Every function of the FMI 2.0 common and Co-Simulation sets.
    struct Functions;
    get_types_platform: "fmi2GetTypesPlatform" => fn() -> *const c_char;
    get_version: "fmi2GetVersion" => fn() -> *const c_char;
    set_debug_logging: "fmi2SetDebugLogging" => fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> c_int;
    instantiate: "fmi2Instantiate" => fn(fmi2String, c_int, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
    free_instance: "fmi2FreeInstance" => fn(fmi2Component);
    setup_experiment: "fmi2SetupExperiment" => fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> c_int;
    enter_initialization_mode: "fmi2EnterInitializationMode" => fn(fmi2Component) -> c_int;
    exit_initialization_mode: "fmi2ExitInitializationMode" => fn(fmi2Component) -> c_int;
    terminate: "fmi2Terminate" => fn(fmi2Component) -> c_int;
    reset: "fmi2Reset" => fn(fmi2Component) -> c_int;
    get_real: "fmi2GetReal" => fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> c_int;
    get_integer: "fmi2GetInteger" => fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> c_int;
    get_boolean: "fmi2GetBoolean" => fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> c_int;
    get_string: "fmi2GetString" => fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> c_int;
    set_real: "fmi2SetReal" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> c_int;
    set_integer: "fmi2SetInteger" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> c_int;
    set_boolean: "fmi2SetBoolean" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> c_int;
    set_string: "fmi2SetString" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> c_int;
    get_fmu_state: "fmi2GetFMUstate" => fn(fmi2Component, *mut fmi2FMUstate) -> c_int;
    set_fmu_state: "fmi2SetFMUstate" => fn(fmi2Component, fmi2FMUstate) -> c_int;
    free_fmu_state: "fmi2FreeFMUstate" => fn(fmi2Component, *mut fmi2FMUstate) -> c_int;
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" => fn(fmi2Component, fmi2FMUstate, *mut usize) -> c_int;
    serialize_fmu_state: "fmi2SerializeFMUstate" => fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> c_int;
    deserialize_fmu_state: "fmi2DeSerializeFMUstate" => fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> c_int;
    get_directional_derivative: "fmi2GetDirectionalDerivative" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2ValueReference, usize, *const fmi2Real, *mut fmi2Real) -> c_int;
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> c_int;
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real) -> c_int;
    do_step: "fmi2DoStep" => fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> c_int;
    cancel_step: "fmi2CancelStep" => fn(fmi2Component) -> c_int;
    get_status: "fmi2GetStatus" => fn(fmi2Component, c_int, *mut c_int) -> c_int;
    get_real_status: "fmi2GetRealStatus" => fn(fmi2Component, c_int, *mut fmi2Real) -> c_int;
    get_integer_status: "fmi2GetIntegerStatus" => fn(fmi2Component, c_int, *mut fmi2Integer) -> c_int;
    get_boolean_status: "fmi2GetBooleanStatus" => fn(fmi2Component, c_int, *mut fmi2Boolean) -> c_int;
    get_string_status: "fmi2GetStringStatus" => fn(fmi2Component, c_int, *mut fmi2String) -> c_int;
}

fmi2_functions! {
    /// The functions of the FMI 2.0 Model Exchange set (resolved only if all are exported).
    struct MeFunctions;
    enter_event_mode: "fmi2EnterEventMode" => fn(fmi2Component) -> c_int;
    new_discrete_states: "fmi2NewDiscreteStates" => fn(fmi2Component, *mut fmi2EventInfo) -> c_int;
    enter_continuous_time_mode: "fmi2EnterContinuousTimeMode" => fn(fmi2Component) -> c_int;
    completed_integrator_step: "fmi2CompletedIntegratorStep" => fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> c_int;
    set_time: "fmi2SetTime" => fn(fmi2Component, fmi2Real) -> c_int;
    set_continuous_states: "fmi2SetContinuousStates" => fn(fmi2Component, *const fmi2Real, usize) -> c_int;
    get_derivatives: "fmi2GetDerivatives" => fn(fmi2Component, *mut fmi2Real, usize) -> c_int;
    get_event_indicators: "fmi2GetEventIndicators" => fn(fmi2Component, *mut fmi2Real, usize) -> c_int;
    get_continuous_states: "fmi2GetContinuousStates" => fn(fmi2Component, *mut fmi2Real, usize) -> c_int;
    get_nominals_of_continuous_states: "fmi2GetNominalsOfContinuousStates" => fn(fmi2Component, *mut fmi2Real, usize) -> c_int;
}

/// A loaded FMU binary; unloaded on drop (after every instance, which hold an `Arc` to it).
pub struct Library {
    /// Declared first of nothing that needs it: the function tables are plain addresses into
    /// it and are only used while `self` lives.
    _lib: Dl,
    pub functions: Functions,
    /// The Model Exchange functions, when the binary exports them all.
    pub me_functions: Option<MeFunctions>,
}

impl Library {
    pub fn open(path: &Path) -> Result<Self, LoadError> {
        // SAFETY: loading runs the library's initializers, which is what importing an FMU
        // means; the path names the FMU's own binary.
        let lib = unsafe { Dl::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
            .map_err(|e| LoadError::Open(e.to_string()))?;
        // SAFETY: the symbols are the FMU's `fmi2*` functions; `lib` outlives the tables.
        let functions = unsafe { Functions::resolve(&lib) }?;
        // SAFETY: as above.
        let me_functions = unsafe { MeFunctions::resolve(&lib) }.ok();
        Ok(Self {
            _lib: lib,
            functions,
            me_functions,
        })
    }
}

