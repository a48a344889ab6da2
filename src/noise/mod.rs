//! Noise: the shared tileable noise volume, the analytic noise it stores (f64 reference here,
//! WGSL twin in `wgsl/common/noise.wgsl`), and a probe node that samples or computes it.
//!
//! In WGSL, `#import sfumato::noise::{sample_noise_volume, noise_alu, noise_fbm,
//! noise_turbulence, tile_gradient_noise}`.

pub mod probe;
pub mod volume;

pub use probe::{NoiseProbe, NoiseProbeNode, NoiseSource, ProbeLayout};
pub use volume::{NoiseFormat, NoiseVolume, NoiseVolumeDesc};
