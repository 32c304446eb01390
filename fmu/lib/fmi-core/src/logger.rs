//! Messages to the importer's logger, filtered by category. Where a message goes is the
//! skin's business ([`LogSink`]: FMI 2.0's printf-like logger, FMI 3.0's message
//! callback); which categories are on, and how a message is made safe to pass to C, is
//! decided here.

use crate::categories::CATEGORIES;
use crate::status::Status;
use std::ffi::{CStr, CString};
use std::fmt;
use std::sync::Arc;

/// Where an instance's messages go: the importer's callback, called with C strings that
/// outlive the call (a message never holds a NUL).
pub trait LogSink: fmt::Debug {
    /// Passes one message on.
    fn log(&self, status: Status, instance_name: &CStr, category: &CStr, message: &CStr);
}

/// A sink that drops every message (an importer without a logger, tests, examples).
#[derive(Debug)]
struct Silent;

impl LogSink for Silent {
    fn log(&self, _: Status, _: &CStr, _: &CStr, _: &CStr) {}
}

/// The importer's logger for one instance and the categories switched on.
#[derive(Clone, Debug)]
pub struct Logger {
    sink: Arc<dyn LogSink>,
    instance_name: CString,
    enabled: [bool; CATEGORIES.len()],
}

impl Logger {
    /// A logger into `sink`. Status categories are on from the start (errors must reach
    /// the user); events only with debug logging on.
    pub fn new(sink: impl LogSink + 'static, instance_name: CString, logging_on: bool) -> Self {
        Logger {
            sink: Arc::new(sink),
            instance_name,
            enabled: [logging_on, true, true, true],
        }
    }

    /// A logger that drops every message.
    pub fn silent() -> Self {
        Self::new(Silent, c"silent".to_owned(), false)
    }

    /// SetDebugLogging: with no categories, all are switched to `on`; otherwise the
    /// named ones. An unknown name is returned (the caller reports it) and changes
    /// nothing.
    pub fn set_categories<'n>(&mut self, on: bool, names: &[&'n str]) -> Result<(), &'n str> {
        if names.is_empty() {
            self.enabled = [on; CATEGORIES.len()];
            return Ok(());
        }
        let mut enabled = self.enabled;
        for &name in names {
            let i = CATEGORIES
                .iter()
                .position(|(c, _)| *c == name)
                .ok_or(name)?;
            enabled[i] = on;
        }
        self.enabled = enabled;
        Ok(())
    }

    /// Sends `message` to the importer if its category is on.
    pub fn log(&self, status: Status, category: &str, message: &str) {
        let Some(i) = CATEGORIES.iter().position(|(c, _)| *c == category) else {
            return;
        };
        if !self.enabled[i] {
            return;
        }
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let category = CString::new(category).unwrap_or_default();
        self.sink.log(status, &self.instance_name, &category, &text);
    }

    /// Logs an error (category logStatusError).
    pub fn error(&self, message: &str) {
        self.log(Status::Error, "logStatusError", message);
    }

    /// Logs a model event (category logEvents).
    pub fn event(&self, message: &str) {
        self.log(Status::Ok, "logEvents", message);
    }
}
