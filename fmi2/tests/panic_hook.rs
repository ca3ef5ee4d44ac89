//! A panic inside an FMI call goes to the FMI logger only: the host's panic hook (which prints
//! the message and a backtrace on stderr) does not see it. Panics outside FMI calls still reach
//! the host's hook. (A file of its own: the panic hook is process-wide.)

mod common;

use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use fmi2::types::fmi2Status::{fmi2Fatal as FATAL, fmi2OK as OK};
use fmi2::types::*;

fmi2::export_fmu!(common::Dummy);

static HOOK_CALLS: AtomicUsize = AtomicUsize::new(0);

#[test]
fn a_panic_inside_an_fmi_call_does_not_reach_the_hosts_panic_hook() {
    std::panic::set_hook(Box::new(|_| {
        HOOK_CALLS.fetch_add(1, Ordering::SeqCst);
    }));
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let name = CString::new("hook").unwrap();
    let guid = CString::new(fmi2::xml::guid(&INFO)).unwrap();
    unsafe {
        let c = fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            null(),
            &callbacks,
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null());
        assert_eq!(fmi2SetInteger(c, &MODE, 1, &2), OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, fmi2True), FATAL);
        assert_eq!(HOOK_CALLS.load(Ordering::SeqCst), 0, "the host's hook ran");
        fmi2FreeInstance(c);
    }
    let outside = std::panic::catch_unwind(|| panic!("outside any FMI call"));
    assert!(outside.is_err());
    assert_eq!(
        HOOK_CALLS.load(Ordering::SeqCst),
        1,
        "the host's hook is still in place"
    );
}
