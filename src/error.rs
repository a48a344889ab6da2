//! The crate's error type.

use std::fmt;

/// Result alias used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in sfumato. Invalid parameters are reported before any GPU work.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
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
    /// `encode` was called on a node that has not been prepared (no successful `prepare` yet).
    #[error("{node}: not prepared (call prepare before encode)")]
    NotPrepared {
        /// Node name.
        node: &'static str,
    },
    /// `encode` was called with targets other than the ones the last `prepare` saw (another
    /// color view, size or format): prepare again with these targets.
    #[error("{node}: the targets differ from the ones prepared ({what})")]
    TargetsChanged {
        /// Node name.
        node: &'static str,
        /// What differs.
        what: &'static str,
    },
    /// A host texture handed to [`crate::node::FrameTargets`] that the nodes cannot use: wrong
    /// format, size or usages. Checked before any node records work.
    #[error("frame target `{target}`: {reason} (got {got})")]
    InvalidTarget {
        /// Which target (`color`, `depth`, `glow source`...).
        target: &'static str,
        /// What the nodes need.
        reason: &'static str,
        /// What the host's texture has, formatted.
        got: String,
    },
    /// The GPU device reported a validation or out-of-memory error (captured by the error scope
    /// around shader and pipeline creation in `prepare`).
    #[error("GPU error: {0}")]
    Gpu(String),
}

impl Error {
    /// Short machine-readable kind, used in CSV outputs (`error:<kind>`).
    pub fn kind(&self) -> &'static str {
        match self {
            Error::Shader { .. } => "shader",
            Error::InvalidTargetSize { .. } => "invalid_target_size",
            Error::UnsupportedFormat { .. } => "unsupported_format",
            Error::InvalidParameter { .. } => "invalid_parameter",
            Error::MissingInput { .. } => "missing_input",
            Error::NotPrepared { .. } => "not_prepared",
            Error::TargetsChanged { .. } => "targets_changed",
            Error::InvalidTarget { .. } => "invalid_target",
            Error::Gpu(_) => "gpu",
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
