//! `export_fmu!`: the C entry points of one model type, made from
//! [`fmi2_function_table!`](crate::fmi2_function_table).

/// Exports every FMI 2.0 function (common, Co-Simulation and Model Exchange sets) with C ABI for
/// a type implementing [`Model`](crate::Model). Use once, in the cdylib face crate.
///
/// Each entry point `fmi2Xyz` passes its arguments unchanged to `fmi2::export::xyz::<Model>`.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::fmi2_function_table!(
            [$crate::__export_entry_points]
            status = $crate::types::fmi2Status;
            model = $model;
        );
    };
}

/// The callback of [`export_fmu!`]: one `#[no_mangle] extern "C"` function per table entry.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_entry_points {
    (model = $model:ty;
     $( $group:ident {
         $( $c_name:ident $rust_name:ident ( $($arg:ident : $ty:ty),* ) $(-> $ret:ty)? ; )*
     } )*) => {
        $($(
            // `unused_unsafe`: the version and platform functions are safe to call.
            #[allow(unsafe_code, unused_unsafe)]
            #[no_mangle]
            pub unsafe extern "C" fn $c_name($($arg: $ty),*) $(-> $ret)? {
                // SAFETY: the importer's arguments, passed on unchanged (see `fmi2::export`).
                unsafe { $crate::export::$rust_name::<$model>($($arg),*) }
            }
        )*)*
    };
}
