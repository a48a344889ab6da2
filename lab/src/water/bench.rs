//! The water's error-against-time sweep (`effect=water`), on the sea frame
//! ([`super::frame::WaterFrame::sea`]) at the bench size:
//! - `classic_noise`: Classic with the shared volume at 32³, 64³, 128³ (R8) and with ALU noise,
//!   each against the f64 reference (analytic noise);
//! - `ocean_fft_size`: Ocean with 3 cascades at n = 64, 128, 256 (quick: 64, 128), against
//!   the Ocean image at n = 512 (quick: 256) — the waves a smaller FFT leaves out, and the
//!   band a cascade hands to the next;
//! - `ocean_cascades`: Ocean at n = 128 with 1, 2, 3 cascades against 3 cascades (cascade c's
//!   waves do not depend on the count: the error is the finer bands left out).
//!
//! Each row's output is one fresh frame rendered after the timed frames (the Ocean reads the
//! colour behind its surface, so the timed frames, which draw over their own output, are not
//! the picture).

use std::sync::Arc;

use super::frame::WaterFrame;
use super::reference;
use super::stability::sea_case;
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{time_nodes, BenchCase, BenchConfig};
use crate::harness::offscreen::Offscreen;
use crate::render::{render_once, RenderOnce};
use sfumato::effects::water::{Water, WaterNode, WaterPlane};
use sfumato::node::EffectNode;
use sfumato::noise::{NoiseFormat, NoiseSource, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;

/// A row's picture and timings.
type Timed = (
    Vec<[f32; 4]>,
    std::collections::BTreeMap<String, crate::harness::TimingStats>,
);

struct Bench<'a> {
    ctx: &'a HeadlessContext,
    cfg: &'a BenchConfig,
    frame: WaterFrame,
    planes: Vec<WaterPlane>,
    target: Offscreen,
    composer: ShaderComposer,
}

impl Bench<'_> {
    fn run(&mut self, water: Water, volume: Option<Arc<NoiseVolume>>) -> Result<Timed> {
        let node = WaterNode::new(water, &self.planes, volume)?;
        let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
        self.target.upload(&self.ctx.queue, &self.frame.color);
        let t = time_nodes(
            self.ctx,
            &mut self.composer,
            &mut nodes,
            &self.target,
            &self.frame.view,
            self.cfg,
        )?;
        self.target.upload(&self.ctx.queue, &self.frame.color);
        let mut refs: Vec<&mut dyn EffectNode> = nodes.iter_mut().map(|n| &mut **n as _).collect();
        let out = render_once(
            self.ctx,
            &mut refs,
            RenderOnce {
                target: &self.target,
                view: &self.frame.view,
                composer: &mut self.composer,
                in_place: None,
            },
        )?;
        Ok((out, t))
    }
}

/// Runs the sweep.
///
/// # Errors
/// Node, profiler and device errors.
pub fn run(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let case = sea_case(Water::CLASSIC, cfg.width, cfg.height);
    let target = Offscreen::new(
        &ctx.device,
        cfg.width,
        cfg.height,
        wgpu::TextureFormat::Rgba16Float,
        true,
    );
    let mut composer = ShaderComposer::new()?;
    target.write_depth(&ctx.device, &ctx.queue, &mut composer, &case.frame.depth)?;
    let mut b = Bench {
        ctx,
        cfg,
        frame: case.frame.clone(),
        planes: case.planes.clone(),
        target,
        composer,
    };
    let floor_bytes = u64::from(cfg.width) * u64::from(cfg.height) * 16;
    let mut row = |knob: &str,
                   value: String,
                   is_default: bool,
                   scene: &str,
                   out,
                   r: &Arc<Vec<[f64; 4]>>,
                   timing| {
        emit(BenchCase {
            effect: "water",
            knob: knob.into(),
            value,
            is_default,
            scene: scene.into(),
            output: out,
            reference: r.clone(),
            channels: 3,
            timing,
            scope: "water".into(),
            floor_bytes,
        });
    };
    // Classic against the f64 reference
    let sky = Water::CLASSIC.sky_color.as_dvec3().to_array();
    let r = Arc::new(reference::classic_image(
        &Water::CLASSIC,
        &case.planes,
        &case.frame,
        &|_| sky,
    ));
    for size in [32u32, 64, 128] {
        let desc = NoiseVolumeDesc {
            size,
            format: NoiseFormat::R8Unorm,
        };
        let vol = Arc::new(NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            &mut b.composer,
            desc,
        )?);
        let w = Water {
            volume: desc,
            ..Water::CLASSIC
        };
        let (out, t) = b.run(w, Some(vol))?;
        row(
            "classic_noise",
            format!("volume_{size}"),
            size == 128,
            "sea",
            out,
            &r,
            t,
        );
    }
    let alu = Water {
        noise_source: NoiseSource::Alu,
        ..Water::CLASSIC
    };
    let (out, t) = b.run(alu, None)?;
    row("classic_noise", "alu".into(), false, "sea", out, &r, t);
    // Ocean: FFT sizes against the largest
    let sizes: &[u32] = if cfg.quick {
        &[64, 128]
    } else {
        &[64, 128, 256]
    };
    let top = if cfg.quick { 256 } else { 512 };
    let ocean = |n: u32, cascades: u32| Water {
        fft_size: n,
        cascades,
        ..Water::CALM_SEA
    };
    let (best, _) = b.run(ocean(top, 3), None)?;
    let r = Arc::new(best.iter().map(|p| p.map(f64::from)).collect::<Vec<_>>());
    for &n in sizes {
        let (out, t) = b.run(ocean(n, 3), None)?;
        row("ocean_fft_size", n.to_string(), n == 128, "sea", out, &r, t);
    }
    // Ocean: cascade counts against 3
    let (three, t3) = b.run(ocean(128, 3), None)?;
    let r = Arc::new(three.iter().map(|p| p.map(f64::from)).collect::<Vec<_>>());
    for c in [1u32, 2] {
        let (out, t) = b.run(ocean(128, c), None)?;
        row("ocean_cascades", c.to_string(), false, "sea", out, &r, t);
    }
    row("ocean_cascades", "3".into(), true, "sea", three, &r, t3);
    Ok(())
}
