use std::path::PathBuf;

/// Every failure of the bake, each naming the file and the problem in one line.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    #[error(transparent)]
    Format(#[from] sketch_formats::FormatError),
    #[error("{path}: {message}")]
    Input { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error("{0}")]
    Unfinished(String),
    /// A command-line value that cannot be used (beyond what the parser checks).
    #[error("{0}")]
    Usage(String),
}

impl BakeError {
    pub fn input(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        BakeError::Input {
            path: path.into(),
            message: message.into(),
        }
    }
}
