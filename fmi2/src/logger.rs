//! The importer's logger as the glue and the model see it: category filtering and the `"%s"`
//! call convention.

use std::ffi::{CStr, CString};

use crate::model::{LogLevel, Logger};
use crate::types::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};

/// Category of the messages the glue sends about errors (always sent).
pub const CATEGORY_ERROR: &str = "logStatusError";
/// Category of the glue's warnings and of "not available" status answers.
pub const CATEGORY_WARNING: &str = "logStatusWarning";

/// Sends messages to `fmi2CallbackFunctions::logger` as
/// `logger(componentEnvironment, instanceName, status, category, "%s", message)`.
///
/// Messages below `fmi2Error` are sent only when logging is on and their category is enabled;
/// `fmi2Error` and `fmi2Fatal` are always sent. A NULL logger sends nothing.
pub struct FmiLogger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    logging_on: bool,
    /// Declared categories (the model's and the glue's).
    categories: Vec<&'static str>,
    /// Parallel to `categories`.
    enabled: Vec<bool>,
    /// `true` when no category list was given: undeclared categories are enabled too.
    all_enabled: bool,
}

impl FmiLogger {
    #[must_use]
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
        categories: Vec<&'static str>,
    ) -> Self {
        let enabled = vec![true; categories.len()];
        Self {
            callback,
            env,
            instance_name: to_cstring(instance_name),
            logging_on,
            categories,
            enabled,
            all_enabled: true,
        }
    }

    /// `fmi2SetDebugLogging`: off disables everything below `fmi2Error`; on with no categories
    /// enables all; on with categories enables exactly those (an unknown name is an error).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        if !on {
            self.logging_on = false;
            return Ok(());
        }
        if categories.is_empty() {
            self.logging_on = true;
            self.all_enabled = true;
            self.enabled.fill(true);
            return Ok(());
        }
        let mut enabled = vec![false; self.categories.len()];
        for &c in categories {
            match self.categories.iter().position(|&k| k == c) {
                Some(i) => enabled[i] = true,
                None => {
                    return Err(format!(
                        "unknown log category {c:?}; the categories are {}",
                        self.categories.join(", ")
                    ))
                }
            }
        }
        self.logging_on = true;
        self.all_enabled = false;
        self.enabled = enabled;
        Ok(())
    }

    /// Whether a message of this status and category would be sent.
    #[must_use]
    pub fn wants(&self, status: fmi2Status, category: &str) -> bool {
        if self.callback.is_none() {
            return false;
        }
        if status >= fmi2Status::fmi2Error {
            return true;
        }
        if !self.logging_on {
            return false;
        }
        match self.categories.iter().position(|&k| k == category) {
            Some(i) => self.enabled[i],
            None => self.all_enabled,
        }
    }

    /// Sends one message if [`Self::wants`] it.
    pub fn send(&self, status: fmi2Status, category: &str, message: &str) {
        if !self.wants(status, category) {
            return;
        }
        let Some(callback) = self.callback else {
            return;
        };
        let category = to_cstring(category);
        let message = to_cstring(message);
        const FORMAT: &CStr = c"%s";
        // SAFETY: the importer gave this callback for exactly this call convention; every
        // string passed is a valid NUL-terminated C string that outlives the call.
        unsafe {
            callback(
                self.env,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                FORMAT.as_ptr(),
                message.as_ptr(),
            );
        }
    }

    /// An error of the glue, in [`CATEGORY_ERROR`].
    pub fn error(&self, message: &str) {
        self.send(fmi2Status::fmi2Error, CATEGORY_ERROR, message);
    }

    /// A warning of the glue, in [`CATEGORY_WARNING`].
    pub fn warning(&self, message: &str) {
        self.send(fmi2Status::fmi2Warning, CATEGORY_WARNING, message);
    }
}

impl Logger for FmiLogger {
    fn log(&self, level: LogLevel, category: &str, message: &str) {
        let status = match level {
            LogLevel::Ok => fmi2Status::fmi2OK,
            LogLevel::Warning => fmi2Status::fmi2Warning,
            LogLevel::Error => fmi2Status::fmi2Error,
        };
        self.send(status, category, message);
    }
}

/// A C string of `s`, with interior NULs replaced so that nothing is cut off silently.
fn to_cstring(s: &str) -> CString {
    CString::new(s)
        .unwrap_or_else(|_| CString::new(s.replace('\0', "\u{FFFD}")).unwrap_or_default())
}
