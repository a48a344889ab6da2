//! The crate's error type.

use std::fmt;

/// Result alias used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in sfumato. Invalid parameters are reported before any GPU work.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// No GPU adapter matched the request. The message names the fix.
    #[error("no GPU adapter found{filter}: {hint}")]
    NoAdapter {
        /// Description of the filter that was applied (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`), empty if none.
        filter: String,
        /// How to fix it.
        hint: &'static str,
    },
    /// The adapter refused to create a device.
    #[error("requesting a device failed: {0}")]
    RequestDevice(#[from] wgpu::RequestDeviceError),
    /// A shader failed to compose or validate; carries naga_oil's message with file and line.
    #[error("shader `{path}` failed to compose:\n{message}")]
    Shader {
        /// Path of the shader (as registered with the composer).
        path: String,
        /// naga_oil's rendered diagnostic (file, line, column and message).
        message: String,
    },
    /// A frame target of zero width or height.
    #[error("invalid target size {width}x{height}: both must be at least 1")]
    InvalidTargetSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// A texture format that this node cannot write or read.
    #[error("{node}: unsupported texture format {format:?} ({reason})")]
    UnsupportedFormat {
        /// Node or resource that rejected the format.
        node: &'static str,
        /// The format passed in.
        format: wgpu::TextureFormat,
        /// Why it is not supported.
        reason: &'static str,
    },
    /// A parameter outside its documented range (or NaN). Raised before any GPU work.
    #[error("{effect}: parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The effect or resource the parameter belongs to.
        effect: &'static str,
        /// Parameter name.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// The documented valid range.
        reason: &'static str,
    },
    /// A node needs an input slot that the frame does not provide.
    #[error("{node}: missing input {slot}")]
    MissingInput {
        /// Node name.
        node: &'static str,
        /// The slot that is missing.
        slot: crate::node::Slot,
    },
    /// Reading GPU results back failed (buffer mapping or device poll).
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// The GPU device reported a validation or out-of-memory error.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// GPU timing could not be set up.
    #[error("GPU profiler: {0}")]
    Profiler(String),
}

impl Error {
    /// Short machine-readable kind, used in CSV outputs (`error:<kind>`).
    pub fn kind(&self) -> &'static str {
        match self {
            Error::NoAdapter { .. } => "no_adapter",
            Error::RequestDevice(_) => "request_device",
            Error::Shader { .. } => "shader",
            Error::InvalidTargetSize { .. } => "invalid_target_size",
            Error::UnsupportedFormat { .. } => "unsupported_format",
            Error::InvalidParameter { .. } => "invalid_parameter",
            Error::MissingInput { .. } => "missing_input",
            Error::Readback(_) => "readback",
            Error::Gpu(_) => "gpu",
            Error::Profiler(_) => "profiler",
        }
    }

    /// Builds an [`Error::InvalidParameter`].
    pub fn invalid(
        effect: &'static str,
        name: &'static str,
        value: impl fmt::Display,
        reason: &'static str,
    ) -> Self {
        Error::InvalidParameter {
            effect,
            name,
            value: value.to_string(),
            reason,
        }
    }
}

/// Checks that `value` is finite and within `[min, max]`; otherwise an [`Error::InvalidParameter`].
pub fn check_range(
    effect: &'static str,
    name: &'static str,
    value: f32,
    min: f32,
    max: f32,
    reason: &'static str,
) -> Result<()> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(Error::invalid(effect, name, value, reason))
    }
}
