//! Volumetric fog: the seed's per-pixel light volumes ("Volumetric lighting"), the exact
//! in-scattering integral of the same model, and a ray-marched heterogeneous noise medium.
//!
//! A full-screen compute node ([`FogNode`]) over the host's HDR color and depth, for 0 to
//! [`MAX_LIGHTS`] point lights ([`FogLight`], in a storage buffer), configured per view by
//! [`Fog`].
//!
//! # Geometry
//! For each pixel the segment runs from the camera `p0` to the fragment `p1`, reconstructed from
//! the depth buffer with a camera-relative inverse view-projection computed in f64 (so world
//! coordinates of 1e6 lose nothing; lights are made camera-relative in f64 as well, after the
//! f32 rounding of [`FogLight::position`] itself: ≤ 2⁻²⁴·|x| per coordinate). A pixel
//! whose reconstruction is non-finite (sky with reverse-Z infinite projections), behind the
//! camera or farther than [`Fog::max_distance`] gets the segment of length `max_distance`
//! along its view direction. Standard depth at the far plane reconstructs to the far plane.
//!
//! # The three tiers (`f` = the host color `f_col`, `m` = [`Fog::mist_color`] `m_col`,
//! `l_i` = [`FogLight::color`], `c_i, q_i` = the light's [`Attenuation`])
//! - **Classic** (the seed, exactly per light): `t = ((l − p0)·(p1 − p0)) / ((p1 − p0)·(p1 − p0))`
//!   clamped to \[0, 1\] (`t = 0` for a zero-length segment), `p = p0 + t(p1 − p0)`,
//!   `d = |l − p|`, `a_i = 1/(c_i + q_i d²)`. Several lights:
//!   `out = f·max(0, 1 − Σ a_i) + m·Σ l_i a_i`.
//!   For one light with `c ≥ 1` this is the seed's `l·(f(1 − a) + m·a)` except that `f` is not
//!   multiplied by `l`: the seed's background is "uncolored lit", a host's HDR color is already
//!   lit. The scene is dimmed once by the total mist (clamped at 0 so `c < 1` or overlapping
//!   lights cannot make it negative); the per-light coronas add up.
//! - **Integrated**: the seed's `a` read as a mist density along the segment. The optical depth
//!   of light `i` is the exact integral `τ_i = σ ∫₀^L dx / (c_i + q_i r_i(x)²)` (σ =
//!   [`Fog::density`], `L = |p1 − p0|`), in closed form: with `x0` the unclamped projection of
//!   the light on the ray, `h` its distance from the line, `A = c + q h²`, `k = √(q/A)`:
//!   `τ_i = σ (atan(k(L − x0)) − atan(−k x0)) / √(qA)` (`σL/c` for `q = 0`, `0` for `L = 0`;
//!   the shader uses the atan-difference identity and `atan(z)/z` so it never divides by `k`).
//!   With `τ = Σ τ_i` and `E = Σ l_i τ_i` the on-screen result is the emission–absorption
//!   solution `out = f·e^{−τ} + m·E·(1 − e^{−τ})/τ`: the mist that glows also hides the scene.
//!   It is exact for one light (or lights of one color); for differently colored lights each
//!   light's share of the glow is its share of the optical depth. The seed's formula is this
//!   model's first order in τ with the integral replaced by the peak of its integrand.
//! - **Marched**: the same medium modulated by noise, `D(x) = 2·saturate(0.5 + contrast·(n −
//!   0.5))` with `n` the noise (channel r) at `camera_tile + (x − camera)·noise_scale`
//!   (`camera_tile = camera·scale + offset + phase(scroll)`, wrapped in f64). `steps` samples at
//!   `(j + ξ)/steps` of the segment (`ξ` = per-pixel PCG hash of x, y, frame; 0.5 without
//!   jitter), each a step of length Δ = L/steps with `ρ = Σ 1/(c_i + q_i r_i²)`,
//!   `k = σ·D·ρ`: in-scattering `+= T·σDΔ·φ(kΔ)·m·Σ l_i ρ_i` with `φ(u) = (1 − e^{−u})/u`
//!   (the energy-conserving exact solution of a step with constant coefficients, `→ S·Δ` as
//!   `k → 0`, bounded by `m·Σlρ/ρ` as `k → ∞`), `T *= e^{−kΔ}`; `out = f·T + in-scattering`.
//!   With `contrast = 0` (D ≡ 1) and one light it converges to Integrated.
//!
//! All tiers read the color with NaN → 0 and clamp to `[0, 65504]`, and clamp the output to
//! `[0, 65504]`; alpha passes through (sanitized, never fogged). With 0 lights every tier
//! writes the sanitized input and nothing else. No light is cut early: every light is
//! evaluated at every pixel, exactly as the f64 reference (`sfumato_lab::fog::reference`) does.
//!
//! # Resolution of the march
//! Marched marches one ray per pixel ([`MarchResolution::Full`]) or, by default, one ray per
//! 2×2 block ([`MarchResolution::Half`]): the block's ray runs through its centre to the depth
//! of its farthest or nearest pixel (a checkerboard over the blocks), and a full-resolution pass
//! upsamples `T` and the in-scattering `S` with bilinear weights times a segment-length
//! similarity `max(0, 1 − |L_i − L|/(tol·L))` ([`UPSAMPLE_DEPTH_TOLERANCE`]; the nearest-length
//! sample where all weights vanish), then composites `out = f·T + S`. The f64 model of that
//! algorithm is `sfumato_lab::fog::reference::image_half`.
//!
//! # Kernels and their memory traffic
//! One WGSL file per kernel family, one entry point per kernel (`wgsl/fog/`, over the shared
//! `sfumato::fog_common` module of `common.wgsl`); per pixel of a `w×h` target:
//! - `analytic.wgsl` `classic` / `integrated`: 1 color read, 1 depth read, 1 color write;
//!   1–8 lights are uniform operands, more are `n` light reads (48 B each) per pixel.
//! - `march.wgsl` `march` (Marched, [`MarchResolution::Full`]): the same, plus `steps` noise
//!   fetches (trilinear: 8 texels of the volume, or ALU noise) per pixel.
//! - `march.wgsl` `march_half` ([`MarchResolution::Half`], per 2×2 block): 4 depth reads,
//!   `steps` noise fetches, 12 bytes written (`S, T` as Rgba16Float, `L` as R32Float); then
//!   `upsample.wgsl` `upsample` per pixel: 1 color and 1 depth read, 4 × 12 bytes of the half
//!   textures, 1 color write.
//! - Without `read_write` color, one more color read and write (the copy).
//!
//! Measured times are in BENCHMARKS.md ("Volumetric fog").
//!
//! # Resources
//! Classic and Integrated never create or bind the noise volume (their kernels declare no
//! noise binding); only Marched with [`crate::noise::NoiseSource::Volume`] asks the scene for one
//! ([`Fog::volume`], default 64³ R8). The node owns one uniform (its parameters, the view as
//! four ray columns and up to 8 lights) and the light buffer,
//! at half resolution two ⌈w/2⌉×⌈h/2⌉ textures (Rgba16Float `S, T` and R32Float `L`), and —
//! only where the host color cannot be bound `read_write`
//! ([`crate::node::FrameTargets::color_read_write`]) — a scratch copy of the color (one compute
//! copy per frame, timed as `fog/copy`).

mod bindings;
mod gpu;
pub mod node;
mod plan;
pub mod settings;

pub use node::FogNode;
pub use settings::{
    validate_lights, Attenuation, Fog, FogLight, FogTier, MarchResolution, ATTENUATION_MAX,
    COLOR_MAX, C_MIN, MAX_LIGHTS, MAX_STEPS, POSITION_MAX, UPSAMPLE_DEPTH_TOLERANCE,
};

use std::sync::Arc;

use bevy_ecs::world::World;

use crate::effects::{Effect, Stage};
use crate::error::Result;
use crate::node::Slot;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};

const FOG_READS: &[Slot] = &[Slot::HdrColor, Slot::Depth];
const FOG_READS_VOLUME: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::NoiseVolume];
const FOG_WRITES: &[Slot] = &[Slot::HdrColor];

/// Fog: one [`FogNode`] per view entity with [`Fog`], lit by every [`FogLight`] entity of the
/// world (gathered each frame). With feature `bevy`, a light entity's `GlobalTransform`
/// places it: [`FogLight::position`] is then read in the entity's local space (the default
/// `Vec3::ZERO` puts the light at the entity's origin); without one it is a world position.
impl Effect for Fog {
    const NAME: &'static str = "fog";
    const SPAN: &'static str = "sfumato_fog";
    const STAGE: Stage = Stage::Fog;
    type Inputs = Vec<FogLight>;
    type Node = FogNode;

    fn reads(&self) -> &'static [Slot] {
        if self.volume_request().is_some() {
            FOG_READS_VOLUME
        } else {
            FOG_READS
        }
    }

    fn writes(&self) -> &'static [Slot] {
        FOG_WRITES
    }

    fn validate(&self, lights: &Vec<FogLight>) -> Result<()> {
        Fog::validate(self)?;
        validate_lights(lights)
    }

    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        self.volume_request()
    }

    fn gather(world: &mut World, lights: &mut Vec<FogLight>) {
        lights.clear();
        #[cfg(feature = "bevy")]
        {
            use bevy_transform::components::GlobalTransform;
            let mut q = world.query::<(&FogLight, Option<&GlobalTransform>)>();
            lights.extend(q.iter(world).map(|(l, t)| {
                let mut l = *l;
                if let Some(t) = t {
                    l.position = t.transform_point(l.position);
                }
                l
            }));
        }
        #[cfg(not(feature = "bevy"))]
        lights.extend(world.query::<&FogLight>().iter(world).copied());
    }

    fn create(&self, lights: &Vec<FogLight>, noise: Option<Arc<NoiseVolume>>) -> Result<FogNode> {
        FogNode::new(*self, lights, noise)
    }

    fn update(&self, lights: &Vec<FogLight>, node: &mut FogNode) -> Result<()> {
        if node.params() != self {
            node.set_params(*self)?;
        }
        if node.lights() != lights.as_slice() {
            node.set_lights(lights)?;
        }
        Ok(())
    }
}
