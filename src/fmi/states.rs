//! The FMI 2.0 Co-Simulation state machine as one table: for each exported
//! function, the states it may be called in (FMI 2.0.4, section 4.2.4).
//! `api.rs` checks the table once, at the top of every call, before the
//! call reaches the instance.
//!
//! This FMU never answers fmi2Pending from fmi2DoStep, so it has no
//! stepInProgress or stepCanceled state; it answers fmi2Discard only when
//! the model has ended (the bench at standstill), which leaves the instance
//! in stepFailed.

use serde::{Deserialize, Serialize};

/// The states an instance can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Machine {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// A call returned fmi2Error: only reading, fmi2Reset, FMU states and
    /// fmi2FreeInstance are accepted.
    Error,
    /// fmi2DoStep answered fmi2Discard because the model has ended: reading,
    /// the status queries, fmi2Terminate, fmi2Reset and FMU states remain.
    StepFailed,
}

impl Machine {
    const fn bit(self) -> u8 {
        1 << self as u8
    }

    pub const ALL: [Machine; 6] = [
        Machine::Instantiated,
        Machine::InitializationMode,
        Machine::StepComplete,
        Machine::Terminated,
        Machine::Error,
        Machine::StepFailed,
    ];
}

const INSTANTIATED: u8 = Machine::Instantiated.bit();
const INITIALIZATION: u8 = Machine::InitializationMode.bit();
const STEP_COMPLETE: u8 = Machine::StepComplete.bit();
const TERMINATED: u8 = Machine::Terminated.bit();
const ERROR: u8 = Machine::Error.bit();
const STEP_FAILED: u8 = Machine::StepFailed.bit();
/// Every state of a live instance.
const ANY: u8 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE | TERMINATED | ERROR | STEP_FAILED;
/// Where values may be read (not before initialization: nothing is computed yet).
const READ: u8 = INITIALIZATION | STEP_COMPLETE | TERMINATED | ERROR | STEP_FAILED;
/// Where the status queries answer (after a step).
const STATUS: u8 = STEP_COMPLETE | STEP_FAILED | TERMINATED;
/// Where values may be written; which variables, the model decides (`models/`).
const WRITE: u8 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE;
/// Never: Model Exchange functions, and fmi2CancelStep without a step in progress.
const NEVER: u8 = 0;

macro_rules! state_table {
    ($($function:ident => $states:expr,)+) => {
        /// The functions that act on an instance.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Function { $($function,)+ }

        impl Function {
            pub const ALL: &[Function] = &[$(Function::$function,)+];

            pub fn name(self) -> &'static str {
                match self { $(Function::$function => stringify!($function),)+ }
            }

            fn states(self) -> u8 {
                match self { $(Function::$function => $states,)+ }
            }
        }
    };
}

state_table! {
    fmi2SetDebugLogging => ANY,
    fmi2SetupExperiment => INSTANTIATED,
    fmi2EnterInitializationMode => INSTANTIATED,
    fmi2ExitInitializationMode => INITIALIZATION,
    fmi2Terminate => STEP_COMPLETE | STEP_FAILED,
    fmi2Reset => ANY,
    fmi2GetReal => READ,
    fmi2GetInteger => READ,
    fmi2GetBoolean => READ,
    fmi2GetString => READ,
    fmi2SetReal => WRITE,
    fmi2SetInteger => WRITE,
    fmi2SetBoolean => WRITE,
    fmi2SetString => WRITE,
    fmi2GetFMUstate => ANY,
    fmi2SetFMUstate => ANY,
    fmi2FreeFMUstate => ANY,
    fmi2SerializedFMUstateSize => ANY,
    fmi2SerializeFMUstate => ANY,
    fmi2DeSerializeFMUstate => ANY,
    fmi2GetDirectionalDerivative => READ,
    fmi2SetRealInputDerivatives => WRITE,
    fmi2GetRealOutputDerivatives => STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR,
    fmi2DoStep => STEP_COMPLETE,
    fmi2CancelStep => NEVER,
    fmi2GetStatus => STATUS,
    fmi2GetRealStatus => STATUS,
    fmi2GetIntegerStatus => STATUS,
    fmi2GetBooleanStatus => STATUS,
    fmi2GetStringStatus => STATUS,
    fmi2EnterEventMode => NEVER,
    fmi2NewDiscreteStates => NEVER,
    fmi2EnterContinuousTimeMode => NEVER,
    fmi2CompletedIntegratorStep => NEVER,
    fmi2SetTime => NEVER,
    fmi2SetContinuousStates => NEVER,
    fmi2GetDerivatives => NEVER,
    fmi2GetEventIndicators => NEVER,
    fmi2GetContinuousStates => NEVER,
    fmi2GetNominalsOfContinuousStates => NEVER,
}

impl Function {
    /// A refused call of this function leaves the instance in its state:
    /// the setters check every value before they write any, so a refused
    /// set changed nothing and the run can go on as before (masters such as
    /// Ecos do, whatever FMI 2.0.4 section 2.1.3 asks of them after an
    /// fmi2Error). Any other refusal puts the instance into the error state.
    pub fn refusal_keeps_state(self) -> bool {
        use Function::*;
        matches!(
            self,
            fmi2SetReal | fmi2SetInteger | fmi2SetBoolean | fmi2SetString
        )
    }

    pub fn allowed_in(self, machine: Machine) -> bool {
        self.states() & machine.bit() != 0
    }

    /// Why a call is refused in `machine`, or `None` if it is allowed.
    pub fn refusal(self, machine: Machine) -> Option<String> {
        if self.allowed_in(machine) {
            return None;
        }
        let allowed: Vec<Machine> = Machine::ALL
            .into_iter()
            .filter(|&m| self.allowed_in(m))
            .collect();
        Some(if self == Function::fmi2CancelStep {
            "fmi2CancelStep: no step in progress (fmi2DoStep never returns fmi2Pending)".into()
        } else if allowed.is_empty() {
            format!(
                "{}: a Model Exchange function; the FMUs of this library are Co-Simulation only",
                self.name()
            )
        } else {
            format!(
                "{} is not allowed in state {machine:?} (allowed in {allowed:?})",
                self.name()
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_matches_the_standard_where_it_is_easy_to_get_wrong() {
        use Function::*;
        // Nothing is computed before initialization: no reading then.
        assert!(!fmi2GetReal.allowed_in(Machine::Instantiated));
        assert!(fmi2GetReal.allowed_in(Machine::Error));
        // After an error only reading, reset and FMU states.
        assert!(!fmi2SetReal.allowed_in(Machine::Error));
        assert!(fmi2SetFMUstate.allowed_in(Machine::Error));
        assert!(!fmi2DoStep.allowed_in(Machine::Terminated));
        assert!(fmi2Reset.allowed_in(Machine::Terminated));
        let message = fmi2DoStep.refusal(Machine::Instantiated).unwrap();
        assert!(message.contains("StepComplete"), "{message}");
    }
}
