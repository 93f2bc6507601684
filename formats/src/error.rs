use std::path::PathBuf;

/// Everything that can go wrong while reading or writing a baked asset or one of its parts.
/// Messages name the file (where there is one) and the problem, so a CLI can print them as one line.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    /// A file named another one that the [`crate::ReadPolicy`] does not let it read.
    #[error("{path}: {what} refers to {uri:?}, which is refused: {rule}")]
    Refused {
        path: PathBuf,
        what: String,
        uri: String,
        rule: String,
    },
    #[error(
        "{path}: not a baked sketch asset (no {extension} extension); run sketch-bake on it first"
    )]
    NotBaked {
        path: PathBuf,
        extension: &'static str,
    },
    #[error("{path}: baked with format version {found}, this build reads version {supported}; rebake it")]
    IncompatibleVersion {
        path: PathBuf,
        found: u32,
        supported: u32,
    },
}

impl FormatError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        FormatError::Io {
            path: path.into(),
            source,
        }
    }

    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        FormatError::Invalid {
            path: path.into(),
            message: message.into(),
        }
    }
}

/// A problem found inside bytes before the caller knows which file they came from.
/// [`Located::at`] attaches the path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DataError(pub String);

impl DataError {
    pub fn new(message: impl Into<String>) -> Self {
        DataError(message.into())
    }
}

pub trait Located<T> {
    /// Turns a [`DataError`] into a [`FormatError`] that names `path`.
    fn at(self, path: &std::path::Path) -> Result<T, FormatError>;
}

impl<T> Located<T> for Result<T, DataError> {
    fn at(self, path: &std::path::Path) -> Result<T, FormatError> {
        self.map_err(|e| FormatError::invalid(path, e.0))
    }
}
