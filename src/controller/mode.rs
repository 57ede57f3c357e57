//! Which controller runs: the catalogue of controller modes (docs/model.md
//! §6, the paper's Figs. 12–13) and what each mode switches on. Apart from
//! the controller so that the parameters, which name a mode, need not reach it.

use crate::catalogue::Catalogue;

crate::catalogue! {
    serde;
    /// Which controller runs (docs/model.md §6, the paper's Figs. 12–13).
    ///
    /// The names (`open-loop`, `rtzrc`, ...) are the same in files, on the
    /// command line and in the FMU's enumeration, whose codes are the
    /// 1-based positions here.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum ControllerMode {
        /// "Without control algorithm": duty from Eq. 14 directly, no RTZ, no tracking.
        OpenLoop = "open-loop":
            "without control algorithm: duty from Eq. 14 directly, no RTZ, no current tracking",
        /// The paper's controller: RTZ (Eq. 15) plus real-time current tracking (Eq. 12).
        Rtzrc = "rtzrc":
            "the paper's controller: return-to-zero (Eq. 15) plus real-time current tracking (Eq. 12)",
        /// PID on the current error, with RTZ, anti-windup and integrator reset.
        Pid = "pid": "PID on the current error with RTZ, anti-windup and integrator reset on RTZ",
        /// RTZ alone.
        RtzOnly = "rtz-only": "return-to-zero alone",
        /// Current tracking alone.
        TrackingOnly = "tracking-only": "real-time current tracking alone",
        /// RTZRC with Eq. 14 corrected by a force map learned across presses and
        /// the displacement predicted one period ahead (docs/model.md §6).
        RtzrcLearnedMap = "rtzrc-learned-map":
            "RTZRC with Eq. 14 corrected by the force error learned across presses (force sensor) and the displacement predicted one period ahead; RTZRC itself while the force reading is absent or implausible",
    }
}

impl ControllerMode {
    /// The FMU's code of the mode: its 1-based position in [`Self::ALL`].
    pub fn code(self) -> i32 {
        Catalogue::code(self)
    }

    pub fn from_code(code: i32) -> Option<Self> {
        Catalogue::from_code(code)
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::named(&name.trim().to_ascii_lowercase().replace('_', "-"))
    }

    /// The mode called `name`, or the error every front end shows.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::from_name(name).ok_or_else(|| {
            format!(
                "unknown controller mode `{name}`; known modes: {}",
                Self::names()
            )
        })
    }

    pub(super) fn uses_rtz(self) -> bool {
        matches!(
            self,
            ControllerMode::Rtzrc
                | ControllerMode::Pid
                | ControllerMode::RtzOnly
                | ControllerMode::RtzrcLearnedMap
        )
    }

    pub(super) fn uses_tracking(self) -> bool {
        matches!(
            self,
            ControllerMode::Rtzrc | ControllerMode::TrackingOnly | ControllerMode::RtzrcLearnedMap
        )
    }

    /// Whether the mode reads the pedal force sensor (the others never look at it).
    pub fn uses_force_sensor(self) -> bool {
        self == ControllerMode::RtzrcLearnedMap
    }

    /// Whether the mode learns from one press for the next, so that a fair
    /// score needs presses before the scored ones.
    pub fn learns_across_presses(self) -> bool {
        self == ControllerMode::RtzrcLearnedMap
    }
}
