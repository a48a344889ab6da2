//! Electric flash: the seed's procedural beam ("Electric flash") between pairs of 3D
//! endpoints, and a modern tier of jagged bolts with branches and flicker whose HDR core
//! drives the glow node.
//!
//! A tiled compute node ([`FlashNode`]) that adds light to the host's HDR color, depth-tested
//! against the host's depth, for 0 to [`MAX_BEAMS`] beams ([`FlashBeam`], gathered from the
//! world), configured per view by [`Flash`].
//!
//! # Beam space
//! Each beam is a camera-facing ribbon around its segment `a → b` of half-width `w`
//! ([`FlashBeam::width`]). For a pixel's ray (origin on the near plane, unit direction `r`,
//! through the pixel's centre, camera-relative in f32 from f64 matrices) the closest approach
//! to the beam's line gives the beam parameter `s` (world units from `a`) and the signed
//! distance `h` along `normalize(d̂ × r)` (`d̂` the beam's unit direction): `x = 2s/|b − a| − 1`
//! (−1 at `a`, 1 at `b`), `y = h/w`. The pixel is on the ribbon when `|x| ≤ 1`, `|y| ≤ 1`,
//! the closest point lies in front of the near plane (ray parameter ≥ 0) and passes the depth
//! test there against the host's depth (`≤` with standard depth, `≥` with reverse-Z, told
//! apart by [`crate::View::depth_grows_with_distance`]). So every pixel sees the beam as a
//! tube of radius `w` facing it, at any view angle. A ray parallel to the beam (the beam seen
//! end-on, or the camera on its line) meets nothing; coincident endpoints draw nothing.
//!
//! # The two tiers (`n(u)` = noise channel r in \[0, 1\] at tile coordinates `u`,
//! `o = (o_x, o_y, o_z)` = three uniform hashes of the beam's seed, `g` = [`Flash::falloff`])
//! - **Classic** (the seed): `u = (o_x + ½·noise_scale·(x + 1), o_y + flow·|y| − φ, o_z + φ)`
//!   with `φ = (time·noise_speed) mod 1` (f64): the y mapping is mirrored and slides outwards,
//!   the third axis slides so the noise morphs. Beam position `b = (2n(u) − 1)(1 − x²)`,
//!   pinned at both nodes; `glow = max(0, 1 − |y − b|^g)²` (the seed's formula, with the
//!   negative base that `|y − b| > 1` gives clamped to 0, and `d⁰ = 1`); ambient
//!   `(1 − x²)(1 − |y|)`; light = `rgb·(glow + ambient_weight·ambient)`, `rgb` =
//!   `tint·color·intensity`.
//! - **Bolt**: strike `k = ⌊time·strike_rate⌋ mod 2³²` (f64). For bolt `j` of
//!   [`Flash::bolts`], hashes of (seed, k, j) give offsets `o_j` and a flicker draw `ρ_j`;
//!   the bolt's path is `b_j(x) = (2n(o_x + noise_scale·(x + 1), o_y, o_z + φ) − 1)(1 − x²)`,
//!   its light `(1 − flicker·ρ_j)·(4·core + glow)` with `core = max(0, 1 − |y − b_j|/ r)²`,
//!   `r = max(core_width, 0.75·pixel)` (`pixel` = one pixel's size in y units at the
//!   point, so a far bolt never aliases below 1.5 pixels). Each bolt forks
//!   [`Flash::branches`] branches: from `x0` in \[−0.7, 0.7\] in one direction for a length
//!   in \[0.15, 0.5\] (x units), `y = b_j(x0) + slope·t + ½t(2n(…) − 1)` (`t` from the fork,
//!   slope in ±1.5), a core `2·(1 − t/len)·core` that fades to its tip. Plus a softer
//!   ambient bow `ambient_weight·(1 − x²)(1 − |y|)²` that fades into the ribbon's edge. The exact hashes are in `wgsl/flash/flash.wgsl`; `sfumato_lab::flash::reference`
//!   restates every formula in f64.
//!
//! Outputs are finite and bounded: Classic adds at most `rgb·(1 + ambient)` per beam, Bolt
//! `rgb·(bolts·(5 + 2·branches) + ambient)`; the color is read with NaN → 0, clamped to
//! `[0, 65504]`, the sum clamped to `[0, 65504]`, alpha passed through.
//!
//! # Tiles: cost scales with covered pixels
//! On the CPU, per frame, in f64: each beam's box of radius `w` around its segment is clipped
//! against the near plane in clip space (an endpoint behind the camera is cut there), its
//! projected convex hull is tested against the 16×16 tiles of its bounds (separating axes),
//! and each touched tile lists its beams (in beam order; at most [`MAX_TILE_ENTRIES`] pairs).
//! The GPU runs one 16×16 workgroup per touched tile; each invocation loops over its tile's
//! beams and does one read-add-write of its pixel. No beam on screen: nothing is recorded.
//!
//! # Resources
//! A uniform, three storage buffers (beams 48 B each, tiles 16 B each, indices 4 B each; grown
//! to the next power of two, never shrunk), and — only where the host color cannot be bound
//! `read_write` — a scratch copy of the color (one full-screen compute copy per frame, timed
//! as `flash/copy`). The noise volume only with [`crate::noise::NoiseSource::Volume`] (default
//! 64³ R8: channel r alone is read).

mod bindings;
mod gpu;
pub mod node;
mod plan;
pub mod settings;

pub use gpu::TILE;
pub use node::FlashNode;
pub use plan::{strike, touched_tiles};
pub use settings::{
    validate_beams, Flash, FlashBeam, FlashTier, COLOR_MAX, FALLOFF_MAX, MAX_BEAMS, MAX_BOLTS,
    MAX_BRANCHES, MAX_TILE_ENTRIES, POSITION_MAX, WIDTH_RANGE,
};

use std::sync::Arc;

use bevy_ecs::world::World;

use crate::effects::{Effect, Stage};
use crate::error::Result;
use crate::node::Slot;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};

const READS: &[Slot] = &[Slot::HdrColor, Slot::Depth];
const READS_VOLUME: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::NoiseVolume];
const WRITES: &[Slot] = &[Slot::HdrColor];

/// Flash: one [`FlashNode`] per view entity with [`Flash`], drawing every [`FlashBeam`] entity
/// of the world (gathered each frame). With feature `bevy`, a beam entity's `GlobalTransform`
/// places it: [`FlashBeam::a`] and [`FlashBeam::b`] are then read in the entity's local space;
/// without one they are world positions.
impl Effect for Flash {
    const NAME: &'static str = "flash";
    const SPAN: &'static str = "sfumato_flash";
    const STAGE: Stage = Stage::Additive;
    type Inputs = Vec<FlashBeam>;
    type Node = FlashNode;

    fn reads(&self) -> &'static [Slot] {
        if self.volume_request().is_some() {
            READS_VOLUME
        } else {
            READS
        }
    }

    fn writes(&self) -> &'static [Slot] {
        WRITES
    }

    fn validate(&self, beams: &Vec<FlashBeam>) -> Result<()> {
        Flash::validate(self)?;
        validate_beams(beams)
    }

    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        self.volume_request()
    }

    fn gather(world: &mut World, beams: &mut Vec<FlashBeam>) {
        beams.clear();
        #[cfg(feature = "bevy")]
        {
            use bevy_transform::components::GlobalTransform;
            let mut q = world.query::<(&FlashBeam, Option<&GlobalTransform>)>();
            beams.extend(q.iter(world).map(|(b, t)| {
                let mut b = *b;
                if let Some(t) = t {
                    b.a = t.transform_point(b.a);
                    b.b = t.transform_point(b.b);
                }
                b
            }));
        }
        #[cfg(not(feature = "bevy"))]
        beams.extend(world.query::<&FlashBeam>().iter(world).copied());
    }

    fn create(&self, beams: &Vec<FlashBeam>, noise: Option<Arc<NoiseVolume>>) -> Result<FlashNode> {
        FlashNode::new(*self, beams, noise)
    }

    fn update(&self, beams: &Vec<FlashBeam>, node: &mut FlashNode) -> Result<()> {
        if node.params() != self {
            node.set_params(*self)?;
        }
        if node.beams() != beams.as_slice() {
            node.set_beams(beams)?;
        }
        Ok(())
    }
}
