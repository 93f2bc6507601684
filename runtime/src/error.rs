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
    /// A model or style the scene cannot draw.
    #[error("scene: {0}")]
    Scene(String),
    #[error("render parameters: {0}")]
    Params(String),
    /// No adapter or device (headless rendering).
    #[error("GPU: {0}")]
    Gpu(String),
    #[error("{path}: {message}")]
    Output {
        path: std::path::PathBuf,
        message: String,
    },
}
