//! The lab's errors: the product's, plus what only a headless tool meets (no adapter, readback,
//! the profiler).

/// Errors of the lab's context, readback, timing and renders.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An error of the product crate (parameters, shaders, targets).
    #[error(transparent)]
    Sfumato(#[from] sfumato::Error),
    /// No adapter matches the backend / name filter.
    #[error("no GPU adapter found{filter}: {hint}")]
    NoAdapter {
        /// The `WGPU_ADAPTER_NAME` filter, formatted (` matching "x"`), or empty.
        filter: String,
        /// How to fix it.
        hint: &'static str,
    },
    /// Device creation failed.
    #[error("requesting a device failed: {0}")]
    RequestDevice(#[from] wgpu::RequestDeviceError),
    /// Mapping or decoding a readback failed.
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// A texture format the readback cannot decode.
    #[error("readback: unsupported texture format {0:?}")]
    UnsupportedFormat(wgpu::TextureFormat),
    /// A validation or device error reported by wgpu while the lab ran GPU work.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The GPU profiler failed.
    #[error("GPU profiler: {0}")]
    Profiler(String),
}

/// The lab's result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Short machine-readable kind, used in CSV outputs (`error:<kind>`): the product's
    /// [`sfumato::Error::kind`] for its errors.
    pub fn kind(&self) -> &'static str {
        match self {
            Error::Sfumato(e) => e.kind(),
            Error::NoAdapter { .. } => "no_adapter",
            Error::RequestDevice(_) => "request_device",
            Error::Readback(_) => "readback",
            Error::UnsupportedFormat(_) => "unsupported_format",
            Error::Gpu(_) => "gpu",
            Error::Profiler(_) => "profiler",
        }
    }
}
