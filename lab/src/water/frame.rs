//! A deterministic synthetic host frame for the water's tests, bench, stability cases and
//! showcase: a sea floor (a checkered plane below the water), an optional pillar standing out
//! of the water (it occludes the water: the depth test), and sky, ray-cast analytically in f64;
//! and the one-shot render of a water node over it.

use glam::{DVec3, DVec4, Vec3};

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::offscreen::Offscreen;
use crate::render::{render_once, RenderOnce};
use sfumato::effects::water::WaterNode;
use sfumato::shader::ShaderComposer;
use sfumato::view::View;

/// Sky colour of the host frame (what the host drew where nothing is).
pub const SKY: [f32; 3] = [0.3, 0.45, 0.7];
/// Floor colour (the two checker shades are this and 1.5×).
pub const FLOOR: [f64; 3] = [0.25, 0.22, 0.15];
/// Pillar colour.
pub const PILLAR: [f64; 3] = [0.5, 0.1, 0.1];

/// A host frame: camera, color and depth, row-major.
#[derive(Clone, Debug)]
pub struct WaterFrame {
    /// The camera.
    pub view: View,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// HDR color (linear).
    pub color: Vec<[f32; 4]>,
    /// Depth-buffer values.
    pub depth: Vec<f32>,
}

/// What the frame contains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenery {
    /// Height of the floor (None: no floor, sky below the horizon too).
    pub floor: Option<f64>,
    /// A pillar (axis-aligned box) from `min` to `max`.
    pub pillar: Option<(DVec3, DVec3)>,
    /// Reverse-Z infinite projection (Bevy's) instead of the standard one.
    pub reverse_z: bool,
}

impl Default for Scenery {
    fn default() -> Self {
        Self {
            floor: Some(-3.0),
            pillar: Some((DVec3::new(2.0, -3.0, -14.0), DVec3::new(4.0, 3.0, -12.0))),
            reverse_z: true,
        }
    }
}

fn hit_box(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        if d[a].abs() < 1e-300 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (n, f) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        t0 = t0.max(n.min(f));
        t1 = t1.min(n.max(f));
    }
    (t0 <= t1 && t0 > 0.0).then_some(t0)
}

/// The unit direction of pixel `(x, y)`'s ray (through its centre), in f64.
pub fn pixel_dir(view: &View, x: u32, y: u32) -> DVec3 {
    (view.world_point(x, y, 0.5) - view.camera_position).normalize()
}

impl WaterFrame {
    /// A `width × height` frame seen from `eye` towards `target`, vertical fov `fov` (rad),
    /// near 0.1, far 1e4 (standard) or infinite (reverse-Z).
    pub fn new(
        width: u32,
        height: u32,
        eye: DVec3,
        target: DVec3,
        fov: f32,
        scenery: Scenery,
    ) -> Self {
        let aspect = width.max(1) as f32 / height.max(1) as f32;
        // look_at in f32 around the origin, then the exact f64 camera position
        let mut view = View::look_at(
            Vec3::ZERO,
            (target - eye).as_vec3(),
            fov,
            [width, height],
            0.1,
            1e4,
        );
        view.camera_position = eye;
        if scenery.reverse_z {
            view.clip_from_view =
                glam::camera::rh::proj::directx::perspective_infinite_reverse(fov, aspect, 0.1);
        }
        let clip_from_rel = view.clip_from_view.as_dmat4() * view.view_from_world_relative();
        let sky_depth = if scenery.reverse_z { 0.0 } else { 1.0 };
        let mut color = Vec::with_capacity((width * height) as usize);
        let mut depth = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let d = pixel_dir(&view, x, y);
                let mut best: Option<(f64, [f64; 3])> = None;
                if let Some(fy) = scenery.floor {
                    let t = (fy - eye.y) / d.y;
                    if t > 0.0 && t.is_finite() {
                        let p = eye + d * t;
                        let k = ((p.x / 2.0).floor() + (p.z / 2.0).floor()).rem_euclid(2.0);
                        best = Some((t, FLOOR.map(|c| c * (1.0 + 0.5 * k))));
                    }
                }
                if let Some((lo, hi)) = scenery.pillar {
                    if let Some(t) = hit_box(eye, d, lo, hi) {
                        if best.is_none_or(|(b, _)| t < b) {
                            best = Some((t, PILLAR));
                        }
                    }
                }
                match best {
                    Some((t, c)) => {
                        let clip = clip_from_rel * DVec4::from((d * t, 1.0));
                        depth.push((clip.z / clip.w) as f32);
                        color.push([c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
                    }
                    None => {
                        depth.push(sky_depth);
                        color.push([SKY[0], SKY[1], SKY[2], 1.0]);
                    }
                }
            }
        }
        Self {
            view,
            width,
            height,
            color,
            depth,
        }
    }

    /// The frame of most tests: `width × height` from (0, 3, 0) towards (0, 0, −20), 60° fov,
    /// the default scenery.
    pub fn sea(width: u32, height: u32) -> Self {
        Self::new(
            width,
            height,
            DVec3::new(0.0, 3.0, 0.0),
            DVec3::new(0.0, 0.0, -20.0),
            std::f32::consts::FRAC_PI_3,
            Scenery::default(),
        )
    }
}

/// Renders `node` over `frame` once into a fresh `format` target (in place where the device
/// can bind the color `read_write` and `in_place`), with `env` as the frame's environment.
///
/// # Errors
/// Node and device errors.
pub fn render(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    node: &mut WaterNode,
    frame: &WaterFrame,
    format: wgpu::TextureFormat,
    in_place: bool,
    env: Option<&wgpu::TextureView>,
) -> Result<Vec<[f32; 4]>> {
    let target = Offscreen::new(&ctx.device, frame.width, frame.height, format, true);
    target.upload(&ctx.queue, &frame.color);
    target.write_depth(&ctx.device, &ctx.queue, composer, &frame.depth)?;
    match env {
        None => render_once(
            ctx,
            &mut [node],
            RenderOnce {
                target: &target,
                view: &frame.view,
                composer,
                in_place: Some(in_place),
            },
        ),
        Some(env) => {
            // render_once builds its own targets: do the same frame by hand with the cubemap
            let targets = target
                .targets()?
                .with_color_read_write(in_place && target.read_write)
                .with_environment(env);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            let mut cx = sfumato::node::PrepareContext {
                device: &ctx.device,
                queue: &ctx.queue,
                composer,
                view: &frame.view,
            };
            use sfumato::EffectNode;
            sfumato::node::check_inputs(node.label(), node.inputs(), &targets)?;
            node.prepare(&mut cx, &targets)?;
            node.encode(&mut enc, &targets)?;
            ctx.queue.submit([enc.finish()]);
            let out = target.read(&ctx.device, &ctx.queue)?;
            ctx.check_errors()?;
            Ok(out)
        }
    }
}

/// A host environment cubemap of `size²` per face, each face one constant colour
/// (`faces[i]`, layer order +X, −X, +Y, −Y, +Z, −Z), `Rgba16Float`: the texture and its
/// `Cube` view.
pub fn face_cubemap(
    ctx: &HeadlessContext,
    size: u32,
    faces: [[f32; 3]; 6],
) -> (wgpu::Texture, wgpu::TextureView) {
    let t = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("water test cubemap"),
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
    for (layer, c) in faces.iter().enumerate() {
        let texel: Vec<u16> = [c[0], c[1], c[2], 1.0]
            .iter()
            .map(|v| crate::readback::f32_to_f16(*v))
            .collect();
        let data: Vec<u16> = (0..size * size).flat_map(|_| texel.clone()).collect();
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &t,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: 0,
                    z: layer as u32,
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

/// The face of a cube lookup in direction `r` (largest |component|; ties to the first): the
/// layer index in +X, −X, +Y, −Y, +Z, −Z order, and how much the largest component exceeds
/// the second (1: the face centre, 0: an edge).
pub fn cube_face(r: DVec3) -> (usize, f64) {
    let a = r.abs();
    let (axis, major) = if a.x >= a.y && a.x >= a.z {
        (0, a.x)
    } else if a.y >= a.z {
        (1, a.y)
    } else {
        (2, a.z)
    };
    let mut others = [a.x, a.y, a.z];
    others[axis] = 0.0;
    let second = others.iter().copied().fold(0.0, f64::max);
    let face = 2 * axis + usize::from(r[axis] < 0.0);
    (
        face,
        if major > 0.0 {
            1.0 - second / major
        } else {
            0.0
        },
    )
}
