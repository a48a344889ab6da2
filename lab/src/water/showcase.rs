//! Water: Classic (the seed) and Ocean side by side over the synthetic sea frame (a sea floor
//! seen through shallow water, a pillar), under the procedural sky at sunset when the `sky`
//! feature is on (the sky's cubemap reflected), else reflecting a small gradient-sky cubemap
//! the showcase creates (the host's sky pixels painted with the same gradient). With `--frames` the
//! waves move (each frame is rendered at its own time by a fresh node, so the foam shown is
//! the foam of the frame's folds; it accumulates over the frames of one node).

use glam::DVec3;

use super::frame::{Scenery, WaterFrame};
use super::stability::sea_case;
use crate::context::HeadlessContext;
use crate::showcase::ShowcaseImage;
use sfumato::effects::water::{Water, WaterTier};
use sfumato::shader::ShaderComposer;

/// The sunset sky in direction `d` (unit): a warm horizon, a blue zenith, a sun glow, dark
/// below the horizon.
pub fn sunset(d: DVec3) -> DVec3 {
    let horizon = DVec3::new(1.6, 0.7, 0.35);
    let zenith = DVec3::new(0.15, 0.3, 0.7);
    let sun = DVec3::new(0.3, 0.12, -1.0).normalize();
    let glow = d.dot(sun).max(0.0).powi(32) * 6.0;
    if d.y < 0.0 {
        horizon * 0.3
    } else {
        horizon.lerp(zenith, d.y.powf(0.5)) + DVec3::new(1.0, 0.6, 0.3) * glow
    }
}

/// A 16² cubemap of a sunset gradient (warm horizon, blue zenith, dark below), Rgba16Float.
pub fn sunset_cubemap(ctx: &HeadlessContext) -> (wgpu::Texture, wgpu::TextureView) {
    let size = 16u32;
    let t = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("water showcase sky"),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 6,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for face in 0..6u32 {
        let mut data = Vec::with_capacity((size * size * 4) as usize);
        for y in 0..size {
            for x in 0..size {
                let (s, tt) = (
                    (f64::from(x) + 0.5) / f64::from(size) * 2.0 - 1.0,
                    (f64::from(y) + 0.5) / f64::from(size) * 2.0 - 1.0,
                );
                // Vulkan cube face orientation
                let d = match face {
                    0 => DVec3::new(1.0, -tt, -s),
                    1 => DVec3::new(-1.0, -tt, s),
                    2 => DVec3::new(s, 1.0, tt),
                    3 => DVec3::new(s, -1.0, -tt),
                    4 => DVec3::new(s, -tt, 1.0),
                    _ => DVec3::new(-s, -tt, -1.0),
                }
                .normalize();
                let c = sunset(d);
                for v in [c.x, c.y, c.z, 1.0] {
                    data.push(crate::readback::f32_to_f16(v as f32));
                }
            }
        }
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &t,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: 0,
                    z: face,
                },
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&data),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(size * 8),
                rows_per_image: Some(size),
            },
            wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: 1,
            },
        );
    }
    let v = t.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    (t, v)
}

/// Renders Classic (left) and Ocean (right), each `width/2` wide, at `time`.
///
/// # Errors
/// Node and device errors.
pub fn render_frame(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<ShowcaseImage> {
    let pw = (width / 2).max(1);
    let mut hdr = vec![[0.0f32, 0.0, 0.0, 1.0]; (width * height) as usize];
    let mut composer = ShaderComposer::new()?;
    for (panel, tier) in [WaterTier::Classic, WaterTier::Ocean]
        .into_iter()
        .enumerate()
    {
        let water = match tier {
            WaterTier::Classic => Water::CLASSIC,
            WaterTier::Ocean => Water::CHOPPY,
        };
        let mut case = sea_case(water, pw, height);
        case.frame = WaterFrame::new(
            pw,
            height,
            DVec3::new(0.0, 4.0, 0.0),
            DVec3::new(0.0, 1.0, -30.0),
            std::f32::consts::FRAC_PI_3,
            Scenery::default(),
        );
        case.frame.view.time = time;
        // a sea to the horizon
        case.planes = vec![sfumato::effects::water::WaterPlane::new(
            glam::Vec3::ZERO,
            glam::Vec2::splat(2e4),
        )];
        #[cfg(feature = "sky")]
        let img = under_the_sky(ctx, &mut composer, &case)?;
        #[cfg(not(feature = "sky"))]
        let img = under_the_gradient(ctx, &mut composer, &mut case)?;
        paste(&mut hdr, width, height, panel as u32 * pw, pw, &img);
    }
    Ok(ShowcaseImage {
        name: "water",
        width,
        height,
        hdr,
        timings: Default::default(),
    })
}

/// The case's sea reflecting [`sunset_cubemap`], the host's sky pixels painted with the same
/// gradient (the showcase without the sky feature).
#[cfg(not(feature = "sky"))]
fn under_the_gradient(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    case: &mut super::stability::WaterCase,
) -> crate::Result<Vec<[f32; 4]>> {
    let (_sky, env) = sunset_cubemap(ctx);
    let (pw, height) = (case.frame.width, case.frame.height);
    for y in 0..height {
        for x in 0..pw {
            let i = (y * pw + x) as usize;
            if case.frame.depth[i] == 0.0 {
                let c = sunset(super::frame::pixel_dir(&case.frame.view, x, y));
                case.frame.color[i] = [c.x as f32, c.y as f32, c.z as f32, 1.0];
            }
        }
    }
    let vol = match case.water.volume_request() {
        Some(d) => Some(std::sync::Arc::new(sfumato::noise::NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            composer,
            d,
        )?)),
        None => None,
    };
    let mut node = sfumato::effects::water::WaterNode::new(case.water, &case.planes, vol)?;
    super::frame::render(
        ctx,
        composer,
        &mut node,
        &case.frame,
        wgpu::TextureFormat::Rgba16Float,
        true,
        Some(&env),
    )
}

/// Copies a `pw`-wide panel into the frame at column `x0`.
fn paste(hdr: &mut [[f32; 4]], width: u32, height: u32, x0: u32, pw: u32, img: &[[f32; 4]]) {
    for y in 0..height {
        for x in 0..pw {
            if x0 + x < width {
                hdr[(y * width + x0 + x) as usize] = img[(y * pw + x) as usize];
            }
        }
    }
}

/// The case's sea under `Sky::SUNSET`, both run by a [`sfumato::Scene`]: the sky fills the
/// background pixels and renders the environment cubemap (made because the water reads it),
/// the water reflects it; the scene creates the one noise volume both ask for.
#[cfg(feature = "sky")]
fn under_the_sky(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    case: &super::stability::WaterCase,
) -> crate::Result<Vec<[f32; 4]>> {
    use sfumato::effects::sky::Sky;
    let mut world = bevy_ecs::world::World::new();
    world.spawn((case.water, Sky::SUNSET));
    for p in &case.planes {
        world.spawn(*p);
    }
    let mut scene = sfumato::Scene::build(&mut world, &ctx.device, &ctx.queue)?;
    let f = &case.frame;
    let target = crate::harness::Offscreen::new(
        &ctx.device,
        f.width,
        f.height,
        wgpu::TextureFormat::Rgba16Float,
        true,
    );
    target.upload(&ctx.queue, &f.color);
    target.write_depth(&ctx.device, &ctx.queue, composer, &f.depth)?;
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    scene.render(
        &ctx.device,
        &ctx.queue,
        &f.view,
        &mut enc,
        &target.targets()?,
    )?;
    ctx.queue.submit([enc.finish()]);
    let out = target.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok(out)
}
