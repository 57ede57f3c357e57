//! What can go wrong in the measurement workflow, each with what it concerns
//! and, where there is one, the fix.

/// An error of the measurement workflow.
#[derive(Debug, thiserror::Error)]
pub enum MeasurementError {
    /// A measurement file, located by file, line and column.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A versioned file (a rig's parameter file).
    #[error(transparent)]
    File(#[from] crate::versioned::VersionedFileError),
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Parameters the simulation refuses.
    #[error("invalid parameters: {0}")]
    Params(#[from] crate::params::ParamError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: already exists; pass --force to overwrite it")]
    Exists { path: String },
    #[error("cannot write the parameter file: {0}")]
    Serialize(#[from] serde_json::Error),
    #[error("unknown rig `{name}`; this build has: {known}")]
    UnknownRig { name: String, known: String },
    #[error("unknown effect `{name}` of the {rig} rig; known: {known}")]
    UnknownEffect {
        rig: &'static str,
        name: String,
        known: String,
    },
    /// A parameter name the registry does not have; the reason says what was meant.
    #[error("{reason}")]
    UnknownParameter { reason: String },
    /// A command-line option (or what stands for one) with a value that cannot work.
    #[error("{option}: {message}")]
    Option { option: String, message: String },
    #[error("the simulation diverged (non-finite force); try other starting values or bounds")]
    Diverged,
    #[error("a worker thread panicked while {0}")]
    Panicked(&'static str),
}

/// The workflow's result.
pub type Result<T, E = MeasurementError> = std::result::Result<T, E>;

impl MeasurementError {
    /// A bad option value: `option` as the user wrote it, `message` with the fix.
    pub fn option(option: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Option {
            option: option.into(),
            message: message.into(),
        }
    }

    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// A problem with a measurement file, located as precisely as known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct DataError {
    pub file: String,
    pub line: Option<u64>,
    pub column: Option<String>,
    pub message: String,
}

impl DataError {
    fn render(&self) -> String {
        let mut s = self.file.clone();
        if let Some(line) = self.line {
            s.push_str(&format!(":{line}"));
        }
        if let Some(col) = &self.column {
            s.push_str(&format!(": column `{col}`"));
        }
        s.push_str(": ");
        s.push_str(&self.message);
        s
    }
}
