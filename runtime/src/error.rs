/// Everything that can go wrong loading or drawing a baked asset.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error(transparent)]
    Format(#[from] sketch_formats::FormatError),
    #[error("{path}: {message}")]
    Asset {
        path: std::path::PathBuf,
        message: String,
    },
}
