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
    /// No adapter or device (headless rendering), or an error of the GPU API.
    #[error("GPU: {0}")]
    Gpu(String),
    /// The device lacks a capability or a limit the renderer needs (named in the message).
    #[error("this GPU device cannot run the sketch renderer: it lacks {0}")]
    Unsupported(String),
    #[error("{path}: {message}")]
    Output {
        path: std::path::PathBuf,
        message: String,
    },
}
