//! Loading an FMU binary (`libloading`, `RTLD_NOW | RTLD_LOCAL`) and the tables of its `fmi2*`
//! functions, made from the signatures of `fmi2::fmi2_function_table!`.

use std::os::raw::c_int;
use std::path::Path;

use libloading::os::unix::{Library as Dl, RTLD_LOCAL, RTLD_NOW};

/// Why a library could not be used.
pub enum LoadError {
    Open(String),
    MissingSymbol(&'static str),
}

macro_rules! function_table {
    ($(#[$doc:meta])* struct $table:ident;
     $( $c_name:ident $field:ident ( $($arg:ident : $ty:ty),* ) $(-> $ret:ty)? ; )*) => {
        $(#[$doc])*
        /// Statuses are returned as `c_int` (converted with [`fmi2::types::fmi2Status::from_raw`]) so that an
        /// out-of-range value from a faulty FMU is not undefined behaviour.
        #[allow(non_snake_case)]
        pub struct $table {
            $( pub $field: unsafe extern "C" fn($($ty),*) $(-> $ret)?, )*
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
                        let name = concat!(stringify!($c_name), "\0");
                        // SAFETY: as above.
                        match unsafe { lib.get::<unsafe extern "C" fn($($ty),*) $(-> $ret)?>(name.as_bytes()) } {
                            Ok(f) => *f,
                            Err(_) => return Err(LoadError::MissingSymbol(stringify!($c_name))),
                        }
                    }, )*
                })
            }
        }
    };
}

/// The callback of `fmi2::fmi2_function_table!`: one table per group of functions.
macro_rules! function_tables {
    (common { $($common:tt)* }
     co_simulation { $($cs:tt)* }
     model_exchange { $($me:tt)* }) => {
        function_table! {
            /// Every function of the FMI 2.0 common set (both interfaces need these).
            struct Functions;
            $($common)*
        }
        function_table! {
            /// The functions of the FMI 2.0 Co-Simulation set (resolved only if all are exported).
            struct CsFunctions;
            $($cs)*
        }
        function_table! {
            /// The functions of the FMI 2.0 Model Exchange set (resolved only if all are exported).
            struct MeFunctions;
            $($me)*
        }
    };
}

fmi2::fmi2_function_table!([function_tables] status = c_int;);

/// A loaded FMU binary; unloaded on drop (after every instance, which hold an `Arc` to it).
pub struct Library {
    /// The loaded binary (none for the isolation stand-in); the function tables are plain
    /// addresses into it and are only used while `self` lives.
    _lib: Option<Dl>,
    pub functions: Functions,
    /// The Co-Simulation functions, when the binary exports them all.
    pub cs_functions: Option<CsFunctions>,
    /// The first Co-Simulation function the binary does not export, if any.
    pub cs_missing: Option<&'static str>,
    /// The Model Exchange functions, when the binary exports them all.
    pub me_functions: Option<MeFunctions>,
    /// The first Model Exchange function the binary does not export, if any.
    pub me_missing: Option<&'static str>,
}

fn split<T>(r: Result<T, LoadError>) -> (Option<T>, Option<&'static str>) {
    match r {
        Ok(t) => (Some(t), None),
        Err(LoadError::MissingSymbol(s)) => (None, Some(s)),
        Err(LoadError::Open(_)) => (None, None),
    }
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
        let (cs_functions, cs_missing) = split(unsafe { CsFunctions::resolve(&lib) });
        // SAFETY: as above.
        let (me_functions, me_missing) = split(unsafe { MeFunctions::resolve(&lib) });
        Ok(Self {
            _lib: Some(lib),
            functions,
            cs_functions,
            cs_missing,
            me_functions,
            me_missing,
        })
    }

    /// Tables of functions that are not a loaded binary's (the isolation trampolines).
    pub(crate) fn from_functions(functions: Functions, cs_functions: CsFunctions) -> Self {
        Self {
            _lib: None,
            functions,
            cs_functions: Some(cs_functions),
            cs_missing: None,
            me_functions: None,
            me_missing: Some("fmi2EnterEventMode (not forwarded by --isolate)"),
        }
    }
}
