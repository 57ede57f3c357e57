//! The master's side of an instance, the same for every model of this
//! library: its name, its logger and log categories, where the instance is
//! in the FMI state machine, and the refusal type every call answers with.

use std::ffi::{CStr, CString};

pub use super::states::Machine;
use super::types::*;
use super::xml::LOG_CATEGORIES;

/// Log category indices (positions in `LOG_CATEGORIES`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Warning = 0,
    Discard = 1,
    Error = 2,
    Fatal = 3,
    Calls = 4,
    Events = 5,
}

/// A refused call: fmi2Error with this message.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal(pub String);

pub type Answer = Result<fmi2Status, Refusal>;

pub fn refuse<T>(message: impl Into<String>) -> Result<T, Refusal> {
    Err(Refusal(message.into()))
}

pub struct Logger {
    pub callback: fmi2CallbackLogger,
    pub environment: fmi2ComponentEnvironment,
}

pub struct Host {
    pub name: CString,
    logger: Logger,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
    pub(crate) machine: Machine,
    /// Messages logged so far (counted for the tests of "every refusal is logged").
    pub logged: u64,
}

impl Host {
    pub fn new(name: &CStr, logger: Logger, logging_on: bool) -> Self {
        Self {
            name: name.to_owned(),
            logger,
            logging_on,
            // Logging on at instantiation: every category but the call trace.
            categories: std::array::from_fn(|k| k != Category::Calls as usize),
            machine: Machine::Instantiated,
            logged: 0,
        }
    }

    /// Sends a message to the master's logger. Errors and fatal errors always
    /// go out (fmi2Error means "look at the log"); warnings, discards and the
    /// call trace only while logging is on and their category is enabled.
    pub fn log(&mut self, status: fmi2Status, category: Category, message: &str) {
        if !self.logs(category) {
            return;
        }
        self.logged += 1;
        let Some(callback) = self.logger.callback else {
            return;
        };
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let category = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        // SAFETY: the master's logger, called as the standard says, with a
        // fixed "%s" format so the text is never interpreted.
        unsafe {
            callback(
                self.logger.environment,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }

    /// Whether a message of `category` would go out now (format it only then).
    pub fn logs(&self, category: Category) -> bool {
        let always = matches!(category, Category::Error | Category::Fatal);
        always || self.logging_on && self.categories[category as usize]
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Answer {
        let mut enabled = [categories.is_empty(); LOG_CATEGORIES.len()];
        for name in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == name) {
                Some(k) => enabled[k] = true,
                None => {
                    return refuse(format!(
                        "fmi2SetDebugLogging: unknown log category `{name}`; the categories are {}",
                        LOG_CATEGORIES.map(|(c, _)| c).join(", ")
                    ));
                }
            }
        }
        self.logging_on = on;
        self.categories = enabled;
        Ok(fmi2OK)
    }
}
