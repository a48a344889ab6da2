//! Water: the seed's noise-normal surface with Fresnel-like reflections ("Water"), and an FFT
//! ocean (Tessendorf) that reflects the environment.
//!
//! A compute node ([`WaterNode`]) over the host's HDR colour and depth, for 0 to
//! [`MAX_PLANES`] horizontal [`WaterPlane`]s (rectangles at a height, gathered from the world
//! like fog's lights), configured per view by [`Water`].
//!
//! # Geometry
//! Each pixel's ray (through its centre, camera-relative, built in f64 like fog's) is
//! intersected with every plane; the nearest hit in front of the camera, inside its rectangle
//! and nearer than the host's surface (the distance reconstructed from the host depth; sky
//! pixels — far plane, reverse-Z 0, non-finite — count as [`Water::max_distance`]) is water.
//! Pixels without water are not written. Plane centres are made camera-relative in f64, so a
//! plane 1e5 wide seen from close by keeps its precision. Water does not write the host
//! depth: later nodes see the surface behind it.
//!
//! # Classic (the seed, exactly)
//! `p` = the hit on the flat plane. Noise coordinate `u = o + (p_x, p_z, 0)·s`
//! (`s` = [`Water::noise_scale`]; `o` = the camera's `(x s, z s)` minus the slide
//! `d·v·t` along the unit wind direction `d` at [`Water::wave_speed`] `v`, and
//! [`Water::morph_speed`]·t on the third axis, wrapped in f64). With `n` = noise channel r:
//! `x = k (n(u) − 0.5)`, `z = k (n(u + 0.5) − 0.5)` (`k` = [`Water::normal_scale`]),
//! `y = √max(0, 1 − x² − z²)`, `N = normalise(x, y, z)`. `V` = unit vector to the camera,
//! `R = reflect(−V, N)`, `r_color` = the environment at `R` (the cubemap, else
//! [`Water::sky_color`]), `out = lerp(w_color, r_color, saturate(b + (1 − V·N)^f))` with
//! `(1 − V·N)` clamped to \[0, 2\] (under the surface `V·N < 0`), `x^0 = 1`. Alpha becomes 1.
//!
//! # Ocean
//! The spectrum ([`Spectrum`], [`spectrum`]) gives `h₀(k)` per cascade on the CPU (f64,
//! once per settings change). Per frame on the GPU: `spectrum` evolves it to `h̃(k, t)` and
//! the packed fields of height, choppy displacement `D = −i k̂ h̃` and derivatives; `2 log₂ n`
//! radix-2 Stockham stages (rows then columns, all cascades per dispatch) invert them;
//! `assemble` writes two Rgba16Float texture arrays (`λD_x, h, λD_z, foam` and
//! `∂h/∂x, ∂h/∂z, λ∂D_x/∂x, λ∂D_z/∂z`) and the Jacobian foam
//! `foam = max(foam_prev·e^{−decay Δt}, saturate((threshold − J)·amount))`,
//! `J = (1 + λ∂D_x/∂x)(1 + λ∂D_z/∂z) − (λ∂D_x/∂z)²`. The render kernel marches each ray
//! through each plane's slab (level ± the strict height bound `Σ|h₀|`) in
//! [`Water::steps`] uniform steps on `g(t) = y(t) − h(xz(t) − D(xz(t)))` (one fixed-point step
//! inverts the horizontal displacement), refines the first sign change with 4 secant steps, and
//! shades: slopes `∂h/∂x / (1 + λ∂D_x/∂x)` summed over cascades × [`Water::normal_scale`],
//! Schlick Fresnel `F = 0.02 + 0.98 (1 − V·N)⁵`, reflection `R` mirrored above the horizon,
//! glint `sun·(N·H)^p·F`, the host colour behind the surface through `T = e^{−a·d}`
//! (`d` = host distance − water distance; 0 transmittance over the sky) mixed with
//! `lerp(deep, shallow, T)`, a crest tint `sss·saturate(h / (slab/2))`, and foam.
//! `out = lerp(refr + sss, refl, F) + glint`, then `lerp(·, foam_color, foam)`.
//! Why a per-pixel compute intersection rather than a projected grid: the design's
//! compute-first rule (the H100 is weak at raster), and no geometry to build; the figures are
//! owed (BENCHMARKS.md, untimed).
//!
//! Every output is clamped to \[0, 65504\] with NaN → 0.
//!
//! # Resources
//! Nothing when no plane is in view. Classic: one uniform (1 KiB), the fallback cube (only
//! without an environment) and the shared noise volume (only with
//! [`crate::noise::NoiseSource::Volume`], default 128³ R8). Ocean: per cascade `n²` × (32 B
//! spectrum + 4 × 16 B FFT fields + 4 B foam + 2 × 8 B textures), the stage table, and
//! where the colour cannot be bound `read_write` a scratch copy of it.

mod bindings;
mod gpu;
pub mod node;
mod plan;
pub mod settings;
pub mod spectrum;

pub use gpu::CASCADE_FORMAT;
pub use node::WaterNode;
pub use settings::{
    validate_planes, Foam, Spectrum, Water, WaterPlane, WaterTier, COLOR_MAX, FFT_SIZE_RANGE,
    MAX_CASCADES, MAX_PLANES, MAX_STEPS, POSITION_MAX, WIND_MAX,
};

use std::sync::Arc;

use bevy_ecs::world::World;

use crate::effects::{Effect, Stage};
use crate::error::Result;
use crate::node::Slot;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};

const WRITES: &[Slot] = &[Slot::HdrColor];

/// Water: one [`WaterNode`] per view entity with [`Water`], drawing every [`WaterPlane`] of
/// the world (gathered each frame). With feature `bevy`, a plane entity's `GlobalTransform`
/// moves [`WaterPlane::center`] (read in the entity's local space) and scales
/// [`WaterPlane::size`] by the transform's x and z scale.
impl Effect for Water {
    const NAME: &'static str = "water";
    const SPAN: &'static str = "sfumato_water";
    const STAGE: Stage = Stage::Water;
    type Inputs = Vec<WaterPlane>;
    type Node = WaterNode;

    fn reads(&self) -> &'static [Slot] {
        node::reads(self)
    }

    fn writes(&self) -> &'static [Slot] {
        WRITES
    }

    fn validate(&self, planes: &Vec<WaterPlane>) -> Result<()> {
        Water::validate(self)?;
        validate_planes(planes)
    }

    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        self.volume_request()
    }

    fn gather(world: &mut World, planes: &mut Vec<WaterPlane>) {
        planes.clear();
        #[cfg(feature = "bevy")]
        {
            use bevy_transform::components::GlobalTransform;
            let mut q = world.query::<(&WaterPlane, Option<&GlobalTransform>)>();
            planes.extend(q.iter(world).map(|(p, t)| {
                let mut p = *p;
                if let Some(t) = t {
                    let s = t.compute_transform().scale;
                    p.center = t.transform_point(p.center);
                    p.size *= glam::Vec2::new(s.x.abs(), s.z.abs());
                }
                p
            }));
        }
        #[cfg(not(feature = "bevy"))]
        planes.extend(world.query::<&WaterPlane>().iter(world).copied());
    }

    fn create(
        &self,
        planes: &Vec<WaterPlane>,
        noise: Option<Arc<NoiseVolume>>,
    ) -> Result<WaterNode> {
        WaterNode::new(*self, planes, noise)
    }

    fn update(&self, planes: &Vec<WaterPlane>, node: &mut WaterNode) -> Result<()> {
        if node.params() != self {
            node.set_params(*self)?;
        }
        if node.planes() != planes.as_slice() {
            node.set_planes(planes)?;
        }
        Ok(())
    }
}
