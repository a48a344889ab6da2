//! `SfumatoPlugin` in a headless Bevy 0.20.1 app (no window, no winit): a camera renders HDR
//! into an `Image`, a few frames run through `app.update()`, the image comes back through Bevy's
//! `Readback`, and the tests check what glow and fog did to its pixels, that nothing is NaN, and
//! what the plugin created (pruning).
//!
//! The scene needs no `bevy_pbr` (too heavy for CI): a render-world system of this test copies
//! an 8×8 "emissive" square of HDR value 16 into the middle of the camera's main texture right
//! after Bevy's main pass (a `copy_buffer_to_texture` in `Core3d`, before sfumato's sets); the
//! rest is the camera's clear color, and the depth stays cleared (reverse-Z 0: every pixel is
//! sky, so fog rays run `Fog::max_distance`). Tonemapping is off, so the image holds the linear
//! HDR values the effects wrote.
//!
//! Run: `cargo test --features bevy --ignore-rust-version --test bevy_plugin` (lavapipe in CI).
#![cfg(all(feature = "bevy", feature = "glow", feature = "fog"))]

use std::sync::{Arc, Mutex, MutexGuard};

use bevy_app::{App, PluginsState, TaskPoolPlugin};
use bevy_asset::{AssetPlugin, Assets, Handle};
use bevy_camera::{Camera, Camera3d, CameraMainTextureUsages, Hdr, RenderTarget};
use bevy_core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy_core_pipeline::tonemapping::{DebandDither, Tonemapping};
use bevy_core_pipeline::CorePipelinePlugin;
use bevy_diagnostic::{DiagnosticPath, DiagnosticsPlugin, DiagnosticsStore, FrameCountPlugin};
use bevy_ecs::prelude::*;
use bevy_image::{Image, ImagePlugin};
use bevy_mesh::MeshPlugin;
use bevy_render::diagnostic::RenderDiagnosticsPlugin;
use bevy_render::error_handler::{RenderErrorHandler, RenderErrorPolicy};
use bevy_render::gpu_readback::{Readback, ReadbackComplete};
use bevy_render::renderer::{RenderContext, RenderDevice, ViewQuery};
use bevy_render::sync_world::RenderEntity;
use bevy_render::view::{Msaa, ViewTarget};
use bevy_render::{Extract, ExtractSchedule, RenderApp, RenderPlugin, RenderStartup};
use bevy_time::TimePlugin;
use bevy_transform::components::Transform;
use bevy_transform::TransformPlugin;
use bevy_window::{ExitCondition, WindowPlugin};
use sfumato::bevy::{SfumatoPlugin, SfumatoStats, SfumatoStatsSnapshot, SfumatoSystems};
use sfumato::effects::fog::{Fog, FogLight, FogTier};
use sfumato::effects::glow::Glow;
use sfumato::noise::{NoiseFormat, NoiseVolumeDesc};
use wgpu::util::DeviceExt;

/// Image side (rows of 128 × 8 bytes are 256-aligned, so the readback has no row padding).
const SIZE: u32 = 128;
/// The emissive square: side and HDR value.
const SQUARE: u32 = 8;
const SQUARE_VALUE: f32 = 16.0;
/// Frames per configuration (pipelines are built synchronously; the readback lags 1–2 frames).
const FRAMES: usize = 3;

/// Bevy apps share global task pools; run the tests of this file one at a time.
static SERIAL: Mutex<()> = Mutex::new(());
/// wgpu errors that reached Bevy's render error handler (validation, out of memory).
static RENDER_ERRORS: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// The square's texels as a `copy_buffer_to_texture` source (rows padded to 256 bytes).
#[derive(Resource)]
struct SquareBuffer(wgpu::Buffer);

fn init_square(mut commands: Commands, device: Res<RenderDevice>) {
    let row = 256usize;
    let mut bytes = vec![0u8; row * SQUARE as usize];
    let texel = [
        f16_bits(SQUARE_VALUE),
        f16_bits(SQUARE_VALUE),
        f16_bits(SQUARE_VALUE),
        f16_bits(1.0),
    ];
    for y in 0..SQUARE as usize {
        for x in 0..SQUARE as usize {
            for (c, v) in texel.iter().enumerate() {
                let o = y * row + x * 8 + c * 2;
                bytes[o..o + 2].copy_from_slice(&v.to_le_bytes());
            }
        }
    }
    let buffer = device
        .wgpu_device()
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test emissive square"),
            contents: &bytes,
            usage: wgpu::BufferUsages::COPY_SRC,
        });
    commands.insert_resource(SquareBuffer(buffer));
}

/// Marks the camera whose main texture gets the square.
#[derive(Component, Clone)]
struct DrawSquare;

/// Copies the square into the middle of the current main texture (after Bevy's main pass).
fn draw_square(
    view: ViewQuery<&ViewTarget, With<DrawSquare>>,
    square: Option<Res<SquareBuffer>>,
    mut ctx: RenderContext,
) {
    let Some(square) = square else { return };
    let target = view.into_inner();
    let origin = (SIZE - SQUARE) / 2;
    ctx.command_encoder().copy_buffer_to_texture(
        wgpu::TexelCopyBufferInfo {
            buffer: &square.0,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(256),
                rows_per_image: Some(SQUARE),
            },
        },
        wgpu::TexelCopyTextureInfo {
            texture: target.main_texture(),
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: origin,
                y: origin,
                z: 0,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::Extent3d {
            width: SQUARE,
            height: SQUARE,
            depth_or_array_layers: 1,
        },
    );
}

type SquareCameras<'w, 's> = Query<'w, 's, (RenderEntity, Has<DrawSquare>), With<Camera>>;

fn extract_draw_square(mut commands: Commands, cameras: Extract<SquareCameras>) {
    for (entity, draw) in &cameras {
        if draw {
            commands.entity(entity).insert(DrawSquare);
        } else {
            commands.entity(entity).remove::<DrawSquare>();
        }
    }
}

/// A headless app rendering one camera into a `SIZE²` Rgba16Float image.
struct Harness {
    app: App,
    camera: Entity,
    pixels: Arc<Mutex<Option<Vec<u8>>>>,
}

impl Harness {
    fn new() -> Self {
        RENDER_ERRORS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
        sfumato_lab::context::quiet_wsi();
        let mut app = App::new();
        app.add_plugins((
            TaskPoolPlugin::default(),
            FrameCountPlugin,
            TimePlugin,
            TransformPlugin,
            DiagnosticsPlugin,
            WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..Default::default()
            },
            AssetPlugin::default(),
            RenderPlugin {
                synchronous_pipeline_compilation: true,
                ..Default::default()
            },
            ImagePlugin::default(),
            MeshPlugin,
            bevy_camera::CameraPlugin,
            CorePipelinePlugin,
            RenderDiagnosticsPlugin,
            SfumatoPlugin,
        ));
        app.insert_resource(RenderErrorHandler(|error, _, _| {
            RENDER_ERRORS
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(format!("{:?}: {}", error.ty, error.description));
            RenderErrorPolicy::StopRendering
        }));
        {
            let render_app = app.sub_app_mut(RenderApp);
            render_app
                .add_systems(RenderStartup, init_square)
                .add_systems(ExtractSchedule, extract_draw_square)
                .add_systems(
                    Core3d,
                    draw_square
                        .after(Core3dSystems::MainPass)
                        .before(SfumatoSystems::AfterMainPass),
                );
        }
        while app.plugins_state() == PluginsState::Adding {
            bevy_tasks::tick_global_task_pools_on_main_thread();
        }
        app.finish();
        app.cleanup();

        let mut image =
            Image::new_target_texture(SIZE, SIZE, wgpu::TextureFormat::Rgba16Float, None);
        image.texture_descriptor.usage |= wgpu::TextureUsages::COPY_SRC;
        let handle: Handle<Image> = app.world_mut().resource_mut::<Assets<Image>>().add(image);
        let camera = app
            .world_mut()
            .spawn((
                Camera3d::default(),
                Camera::default(),
                RenderTarget::Image(handle.clone().into()),
                Hdr,
                Msaa::Off,
                Tonemapping::None,
                DebandDither::Disabled,
                // The test's square is copied into the main texture.
                CameraMainTextureUsages::default().with(wgpu::TextureUsages::COPY_DST),
                Transform::default(),
                DrawSquare,
            ))
            .id();
        let pixels = Arc::new(Mutex::new(None));
        let slot = pixels.clone();
        app.world_mut().spawn(Readback::texture(handle)).observe(
            move |event: On<ReadbackComplete>| {
                *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(event.data.clone());
            },
        );
        Self {
            app,
            camera,
            pixels,
        }
    }

    fn update(&mut self) {
        self.app.update();
        self.app
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("device poll");
        let errors = RENDER_ERRORS.lock().unwrap_or_else(|e| e.into_inner());
        assert!(errors.is_empty(), "wgpu errors: {errors:?}");
        assert!(self.app.should_exit().is_none(), "the app asked to exit");
    }

    /// Runs `FRAMES` frames, then returns the image of a frame rendered after them (linear RGBA).
    fn render(&mut self) -> Vec<[f32; 4]> {
        for _ in 0..FRAMES {
            self.update();
        }
        *self.pixels.lock().unwrap_or_else(|e| e.into_inner()) = None;
        for _ in 0..8 {
            self.update();
            let data = self.pixels.lock().unwrap_or_else(|e| e.into_inner()).take();
            if let Some(data) = data {
                assert_eq!(data.len(), (SIZE * SIZE * 8) as usize, "readback size");
                return data
                    .chunks_exact(8)
                    .map(|t| {
                        let c = |i: usize| f16_to_f32(u16::from_le_bytes([t[i], t[i + 1]]));
                        [c(0), c(2), c(4), c(6)]
                    })
                    .collect();
            }
        }
        panic!("no readback arrived");
    }

    fn stats(&self) -> SfumatoStatsSnapshot {
        self.app.world().resource::<SfumatoStats>().snapshot()
    }

    /// The latest GPU time (ms) of the diagnostics span `span`, if one was measured.
    fn gpu_ms(&self, span: &str) -> Option<f64> {
        let path = DiagnosticPath::new(format!("render/{span}/elapsed_gpu"));
        self.app
            .world()
            .resource::<DiagnosticsStore>()
            .get(&path)
            .and_then(|d| d.measurement())
            .map(|m| m.value)
    }

    /// A second HDR camera rendering the same scene into its own image.
    fn second_camera(&mut self) -> Entity {
        let mut image =
            Image::new_target_texture(SIZE, SIZE, wgpu::TextureFormat::Rgba16Float, None);
        image.texture_descriptor.usage |= wgpu::TextureUsages::COPY_SRC;
        let handle: Handle<Image> = self
            .app
            .world_mut()
            .resource_mut::<Assets<Image>>()
            .add(image);
        self.app
            .world_mut()
            .spawn((
                Camera3d::default(),
                Camera {
                    order: 1,
                    ..Default::default()
                },
                RenderTarget::Image(handle.into()),
                Hdr,
                Msaa::Off,
                Tonemapping::None,
                DebandDither::Disabled,
                CameraMainTextureUsages::default().with(wgpu::TextureUsages::COPY_DST),
                Transform::default(),
                DrawSquare,
            ))
            .id()
    }

    fn camera(&mut self) -> EntityWorldMut<'_> {
        self.app.world_mut().entity_mut(self.camera)
    }
}

fn at(img: &[[f32; 4]], x: u32, y: u32) -> [f32; 4] {
    img[(y * SIZE + x) as usize]
}

fn luma(p: [f32; 4]) -> f32 {
    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
}

fn assert_finite(img: &[[f32; 4]], what: &str) {
    let bad = img.iter().flatten().filter(|v| !v.is_finite()).count();
    assert_eq!(bad, 0, "{what}: {bad} non-finite values");
}

/// Everything an effect left behind: nothing.
fn assert_nothing_created(s: &SfumatoStatsSnapshot, what: &str) {
    assert_eq!(s.nodes(), 0, "{what}: nodes {s:?}");
    assert_eq!(s.pipelines(), 0, "{what}: pipelines {s:?}");
    assert_eq!(s.gpu_bytes(), 0, "{what}: GPU bytes {s:?}");
    assert!(!s.noise_volume, "{what}: noise volume {s:?}");
    for e in &s.effects {
        assert_eq!(e.views, 0, "{what}: {e:?}");
        assert!(e.error.is_none(), "{what}: {e:?}");
    }
}

#[test]
fn bevy_glow_brightens_around_emissive_and_prunes() {
    let _serial = serial();
    let mut h = Harness::new();

    // The plugin alone: no sfumato component on any camera creates nothing.
    let base = h.render();
    assert_finite(&base, "baseline");
    let s = h.stats();
    assert!(s.frames > 0, "stats were never written: {s:?}");
    assert_nothing_created(&s, "no sfumato component");
    let c = SIZE / 2;
    let ring = (c + SQUARE / 2 + 4, c); // 4 px right of the square's edge
    let far = (4, 4);
    assert!(
        (at(&base, c, c)[0] - SQUARE_VALUE).abs() < 1e-3,
        "the square is in the baseline: {:?}",
        at(&base, c, c)
    );
    let base_ring = luma(at(&base, ring.0, ring.1));
    assert!(
        base_ring < 0.1,
        "baseline ring is the clear color: {base_ring}"
    );

    // Glow on the camera: one node, no noise volume, light spreads around the square.
    h.camera().insert(Glow::NATURAL);
    let glow = h.render();
    assert_finite(&glow, "glow");
    let s = h.stats();
    let g = s.effect("glow").expect("glow stats");
    assert_eq!((g.views, g.nodes), (1, 1), "{g:?}");
    assert!(g.error.is_none(), "{g:?}");
    assert!(g.node.pipelines > 0 && g.node.gpu_bytes > 0, "{g:?}");
    assert!(!s.noise_volume, "glow reads no noise volume: {s:?}");
    assert_eq!(s.effect("fog").map_or(0, |f| f.nodes), 0, "{s:?}");
    let glow_ring = luma(at(&glow, ring.0, ring.1));
    println!(
        "glow: ring {base_ring:.4} -> {glow_ring:.4}, far {:.4} -> {:.4}, square {:.3} -> {:.3}",
        luma(at(&base, far.0, far.1)),
        luma(at(&glow, far.0, far.1)),
        luma(at(&base, c, c)),
        luma(at(&glow, c, c)),
    );
    assert!(
        glow_ring > base_ring + 0.02,
        "glow brightens next to the emissive square: {base_ring} -> {glow_ring}"
    );
    assert!(
        glow_ring - base_ring
            > 4.0 * (luma(at(&glow, far.0, far.1)) - luma(at(&base, far.0, far.1))),
        "the glow falls off with distance from the square"
    );
    assert!(
        luma(at(&glow, c, c)) < luma(at(&base, c, c)),
        "energy-conserving glow takes light from the square"
    );
    // The node's passes are timed by Bevy's own diagnostics (what `bevy_compare` reads).
    let ms = h
        .gpu_ms("sfumato_glow")
        .expect("render/sfumato_glow/elapsed_gpu");
    assert!(ms.is_finite() && ms > 0.0, "glow GPU time {ms}");
    let max = glow.iter().flatten().fold(0f32, |m, v| m.max(*v));
    assert!(max <= 65504.0, "bounded: {max}");

    // A second camera with the same glow: a second node, no pipeline compiled again (one
    // pipeline cache per device, shared by every view).
    let compiled = s.pipelines_compiled;
    assert!(
        compiled > 0,
        "glow's pipelines come from the shared cache: {s:?}"
    );
    let second = h.second_camera();
    h.app.world_mut().entity_mut(second).insert(Glow::NATURAL);
    let _ = h.render();
    let s2 = h.stats();
    let g2 = s2.effect("glow").expect("glow stats");
    assert_eq!((g2.views, g2.nodes), (2, 2), "{g2:?}");
    assert_eq!(s2.pipelines_compiled, compiled, "{s2:?}");
    h.app.world_mut().entity_mut(second).despawn();

    // Removing the component drops the node again.
    h.camera().remove::<Glow>();
    let after = h.render();
    assert_finite(&after, "glow removed");
    assert_nothing_created(&h.stats(), "glow removed");
    assert!(
        (luma(at(&after, ring.0, ring.1)) - base_ring).abs() < 1e-3,
        "the image is the baseline again"
    );
}

#[test]
fn bevy_fog_brightens_toward_light() {
    let _serial = serial();
    let mut h = Harness::new();
    h.camera().remove::<DrawSquare>();
    let base = h.render();
    assert_finite(&base, "baseline");
    assert_nothing_created(&h.stats(), "no sfumato component");

    // A light 5 units in front of the camera (Bevy cameras look down -Z): at the image centre.
    // The light entity's transform places it; `FogLight::position` is a local offset.
    let light = h
        .app
        .world_mut()
        .spawn((FogLight::STREET_LIGHT, Transform::from_xyz(0.0, 0.0, -5.0)))
        .id();
    h.camera().insert(Fog::INTEGRATED);
    let fog = h.render();
    assert_finite(&fog, "fog");
    let s = h.stats();
    let f = s.effect("fog").expect("fog stats");
    assert_eq!((f.views, f.nodes), (1, 1), "{f:?}");
    assert!(f.error.is_none(), "{f:?}");
    assert!(f.node.pipelines > 0, "{f:?}");
    assert!(
        !s.noise_volume,
        "integrated fog reads no noise volume: {s:?}"
    );
    let c = SIZE / 2;
    let centre = luma(at(&fog, c, c));
    let corner = luma(at(&fog, 2, 2));
    let base_centre = luma(at(&base, c, c));
    println!("fog: centre {base_centre:.4} -> {centre:.4}, corner -> {corner:.4}");
    assert!(
        centre > 3.0 * base_centre,
        "fog glows around the light: {base_centre} -> {centre}"
    );
    assert!(
        centre > 1.2 * corner,
        "brighter toward the light: centre {centre}, corner {corner}"
    );
    assert!(corner > base_centre, "the mist is lit everywhere a little");
    let ms = h
        .gpu_ms("sfumato_fog")
        .expect("render/sfumato_fog/elapsed_gpu");
    assert!(ms.is_finite() && ms > 0.0, "fog GPU time {ms}");

    // Moving the light moves the glow (lights are extracted every frame).
    h.app
        .world_mut()
        .entity_mut(light)
        .insert(Transform::from_xyz(2.0, 0.0, -5.0));
    let moved = h.render();
    assert_finite(&moved, "moved light");
    let right = luma(at(&moved, c + 30, c));
    let left = luma(at(&moved, c - 30, c));
    assert!(
        right > left,
        "the glow follows the light to the right: {left} vs {right}"
    );

    // Marched fog reads the noise volume: it exists while the camera asks for it, only then.
    let marched = Fog {
        tier: FogTier::Marched,
        steps: 8,
        volume: NoiseVolumeDesc {
            size: 16,
            format: NoiseFormat::Rgba8Unorm,
        },
        ..Fog::INTEGRATED
    };
    h.camera().insert(marched);
    let img = h.render();
    assert_finite(&img, "marched");
    let s = h.stats();
    assert!(
        s.noise_volume && s.noise_bytes > 0,
        "marched fog: noise volume {s:?}"
    );
    assert!(
        s.effect("fog")
            .is_some_and(|f| f.nodes == 1 && f.error.is_none()),
        "{s:?}"
    );

    // Multisampled depth (MSAA 4): fog reads sample 0 and still lights the mist.
    h.camera().insert((Msaa::Sample4, Fog::INTEGRATED));
    let img = h.render();
    assert_finite(&img, "msaa");
    let s = h.stats();
    assert!(
        s.effect("fog")
            .is_some_and(|f| f.nodes == 1 && f.error.is_none()),
        "msaa fog: {s:?}"
    );
    let msaa_centre = luma(at(&img, c, c));
    assert!(
        msaa_centre > 3.0 * base_centre,
        "msaa fog glows around the light: {base_centre} -> {msaa_centre}"
    );

    h.camera().insert(Msaa::Off).remove::<Fog>();
    let img = h.render();
    assert_finite(&img, "fog removed");
    assert_nothing_created(&h.stats(), "fog removed");
}

/// IEEE half bits of `v` (normal range, round to nearest; enough for the test's constants).
fn f16_bits(v: f32) -> u16 {
    let b = v.to_bits();
    if b & 0x7fff_ffff == 0 {
        return (b >> 16) as u16;
    }
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    let mant = b & 0x7f_ffff;
    assert!(
        (1..31).contains(&exp),
        "f16_bits: {v} out of the normal range"
    );
    sign | ((exp as u16) << 10) | ((mant + 0x1000) >> 13) as u16
}

/// f32 value of IEEE half bits (subnormals, infinities and NaN included).
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let mant = f32::from(h & 0x3ff);
    match exp {
        0 => sign * mant * 2f32.powi(-24),
        31 if mant == 0.0 => sign * f32::INFINITY,
        31 => f32::NAN,
        _ => sign * (1.0 + mant / 1024.0) * 2f32.powi(exp - 15),
    }
}

#[test]
fn bevy_f16_helpers_round_trip() {
    for v in [0.0f32, 1.0, 16.0, 0.5, 65504.0] {
        assert_eq!(f16_to_f32(f16_bits(v)), v);
    }
    assert!(f16_to_f32(0x7e00).is_nan());
}

#[test]
fn bevy_flash_draws_beams_from_entity_transforms_and_prunes() {
    use sfumato::effects::flash::{Flash, FlashBeam};
    use sfumato::noise::NoiseSource;
    let _serial = serial();
    let mut h = Harness::new();
    h.camera().remove::<DrawSquare>();
    let base = h.render();
    assert_finite(&base, "baseline");
    assert_nothing_created(&h.stats(), "no sfumato component");

    // A beam 5 units in front of the camera (Bevy cameras look down -Z), across the centre;
    // its entity's transform places it, `FlashBeam::a`/`b` are local. Depth is cleared to
    // reverse-Z 0 (sky): the beam passes the depth test everywhere.
    let beam = h
        .app
        .world_mut()
        .spawn((
            FlashBeam {
                width: 0.3,
                ..FlashBeam::new(
                    glam::Vec3::new(-1.5, 0.0, 0.0),
                    glam::Vec3::new(1.5, 0.0, 0.0),
                )
            },
            Transform::from_xyz(0.0, 0.0, -5.0),
        ))
        .id();
    h.camera().insert(Flash {
        noise: NoiseSource::Alu,
        ..Flash::CLASSIC
    });
    let img = h.render();
    assert_finite(&img, "flash");
    let s = h.stats();
    let f = s.effect("flash").expect("flash stats");
    assert_eq!((f.views, f.nodes), (1, 1), "{f:?}");
    assert!(f.error.is_none() && f.node.pipelines > 0, "{f:?}");
    assert!(!s.noise_volume, "ALU noise reads no volume: {s:?}");
    let c = SIZE / 2;
    // the Classic glow + ambient bow on the beam's axis near its middle is ≥ 0.5 × colour
    let centre = luma(at(&img, c, c));
    let above = luma(at(&img, c, c - 40));
    println!(
        "flash: centre {:.4} -> {centre:.4}, 40 px above {above:.4}",
        luma(at(&base, c, c))
    );
    assert!(
        centre > luma(at(&base, c, c)) + 0.1,
        "the beam lights the centre: {centre}"
    );
    assert!(
        above < 1e-3 + luma(at(&base, c, c - 40)),
        "nothing 40 px above: {above}"
    );

    // Moving the entity moves the beam (beams are gathered every frame).
    h.app
        .world_mut()
        .entity_mut(beam)
        .insert(Transform::from_xyz(0.0, 1.0, -5.0));
    let moved = h.render();
    assert_finite(&moved, "moved beam");
    // y = 1 at distance 5 under Bevy's 45° fov: 64 px · 1/(5 tan 22.5°) ≈ 31 px above
    let up = luma(at(&moved, c, c - 31));
    let mid = luma(at(&moved, c, c + 10));
    assert!(
        up > mid + 0.1,
        "the beam follows its entity up: {up} vs {mid}"
    );

    // The volume tier of Bolt asks for the noise volume, MSAA depth is read at sample 0.
    h.camera().insert((Msaa::Sample4, Flash::ARC));
    let img = h.render();
    assert_finite(&img, "bolt msaa");
    let s = h.stats();
    assert!(s.noise_volume, "bolt reads the noise volume: {s:?}");
    assert!(
        s.effect("flash")
            .is_some_and(|f| f.nodes == 1 && f.error.is_none()),
        "{s:?}"
    );

    h.camera().insert(Msaa::Off).remove::<Flash>();
    let img = h.render();
    assert_finite(&img, "flash removed");
    assert_nothing_created(&h.stats(), "flash removed");
}

/// Water as a camera component: a plane entity 1 unit below the camera (its transform places
/// it) fills the lower half of the view; Classic with ALU noise and `b = 1` reflects exactly
/// the constant sky colour (no environment cubemap in this view), the upper half keeps the
/// clear colour; removing the component removes everything it created.
#[cfg(feature = "water")]
#[test]
fn bevy_water_draws_the_plane_and_prunes() {
    use sfumato::effects::water::{Water, WaterPlane};
    let _serial = serial();
    let mut h = Harness::new();
    h.camera().remove::<DrawSquare>();
    let base = h.render();
    assert_nothing_created(&h.stats(), "no sfumato component");
    let plane = h
        .app
        .world_mut()
        .spawn((WaterPlane::DEFAULT, Transform::from_xyz(0.0, -1.0, 0.0)))
        .id();
    let water = Water {
        noise_source: sfumato::noise::NoiseSource::Alu,
        normal_scale: 0.0,
        b: 1.0,
        ..Water::CLASSIC
    };
    h.camera().insert(water);
    let img = h.render();
    assert_finite(&img, "water");
    let s = h.stats();
    let w = s.effect("water").expect("water stats");
    assert_eq!((w.views, w.nodes), (1, 1), "{w:?}");
    assert!(w.error.is_none() && w.node.pipelines > 0, "{w:?}");
    assert!(!s.noise_volume, "ALU noise: no volume {s:?}");
    let c = SIZE / 2;
    let low = at(&img, c, SIZE - 4);
    let sky = water.sky_color;
    for ch in 0..3 {
        assert!(
            (low[ch] - sky[ch]).abs() < 2e-3,
            "water pixel {low:?} vs sky colour {sky}"
        );
    }
    assert_eq!(
        at(&img, c, 4),
        at(&base, c, 4),
        "above the horizon nothing changes"
    );
    // Moving the plane above the camera: the water now fills the upper half.
    h.app
        .world_mut()
        .entity_mut(plane)
        .insert(Transform::from_xyz(0.0, 1.0, 0.0));
    let img = h.render();
    let high = at(&img, c, 4);
    assert!((high[2] - sky[2]).abs() < 2e-3, "plane above: {high:?}");
    h.camera().remove::<Water>();
    let img = h.render();
    assert_finite(&img, "water removed");
    assert_nothing_created(&h.stats(), "water removed");
}

/// The sky as a camera component: every pixel of the test camera is background (depth cleared
/// to reverse-Z 0), so the sky replaces the clear colour everywhere; its absence creates
/// nothing, a clear sky no noise volume, clouds the volume.
#[cfg(feature = "sky")]
#[test]
fn bevy_sky_draws_the_background_and_prunes() {
    use sfumato::effects::sky::Sky;
    let _serial = serial();
    let mut h = Harness::new();
    h.camera().remove::<DrawSquare>();
    let base = h.render();
    assert_nothing_created(&h.stats(), "no sky");

    h.camera().insert(Sky::CLEAR_NOON);
    let img = h.render();
    assert_finite(&img, "sky");
    let s = h.stats();
    let k = s.effect("sky").expect("sky stats");
    assert_eq!((k.views, k.nodes), (1, 1), "{k:?}");
    assert!(k.error.is_none(), "{k:?}");
    assert!(!s.noise_volume, "a clear sky reads no noise: {s:?}");
    let c = SIZE / 2;
    let top = at(&img, c, 4);
    println!("sky: base {:?} -> top {top:?}", at(&base, c, 4));
    // above the horizon a clear noon sky is blue: more blue than red, and not the clear colour
    assert!(top[2] > 1.2 * top[0] && top[2] > 0.05, "{top:?}");
    assert!(img != base);
    let ms = h
        .gpu_ms("sfumato_sky")
        .expect("render/sfumato_sky/elapsed_gpu");
    assert!(ms.is_finite() && ms > 0.0, "sky GPU time {ms}");

    h.camera().insert(Sky::SCATTERED);
    let img = h.render();
    assert_finite(&img, "clouds");
    let s = h.stats();
    assert!(
        s.noise_volume && s.noise_bytes > 0,
        "clouds read the volume: {s:?}"
    );

    h.camera().remove::<Sky>();
    let img = h.render();
    assert_finite(&img, "sky removed");
    assert_nothing_created(&h.stats(), "sky removed");
}

/// Sky and water on one camera: the sky's environment cubemap (made because the water reads
/// it) reaches the water through the plugin. A flat mirror (`normal_scale` 0, `b` 1: the
/// reflection alone) 1 unit below a level camera shows at row `SIZE − 1 − r` the sky the camera
/// sees at row `r`; the bound is the cubemap's own agreement with the sky pass (≤ 3e-2 of the
/// value, `lab/tests/sky.rs`) plus filtering across one 128² face texel.
#[cfg(all(feature = "sky", feature = "water"))]
#[test]
fn bevy_water_reflects_the_sky_cubemap_of_the_same_camera() {
    use sfumato::effects::sky::Sky;
    use sfumato::effects::water::{Water, WaterPlane};
    let _serial = serial();
    let mut h = Harness::new();
    h.camera().remove::<DrawSquare>();
    h.app
        .world_mut()
        .spawn((WaterPlane::DEFAULT, Transform::from_xyz(0.0, -1.0, 0.0)));
    let water = Water {
        noise_source: sfumato::noise::NoiseSource::Alu,
        normal_scale: 0.0,
        b: 1.0,
        ..Water::CLASSIC
    };
    h.camera().insert((Sky::CLEAR_NOON, water));
    let img = h.render();
    assert_finite(&img, "sky and water");
    let s = h.stats();
    for name in ["sky", "water"] {
        let e = s.effect(name).expect("stats");
        assert!(e.error.is_none() && e.nodes == 1, "{name}: {e:?}");
    }
    let c = SIZE / 2;
    for r in [4u32, 12, 24] {
        let sky = at(&img, c, r);
        let mirror = at(&img, c, SIZE - 1 - r);
        let fallback = water.sky_color;
        let peak = sky[0].max(sky[1]).max(sky[2]);
        assert!(
            (0..3).any(|ch| (sky[ch] - fallback[ch]).abs() > 0.2 * peak),
            "the sky at row {r} {sky:?} must differ from the fallback {fallback}"
        );
        for ch in 0..3 {
            assert!(
                (mirror[ch] - sky[ch]).abs() <= 0.05 * peak + 1e-3,
                "row {r}: reflection {mirror:?} against the sky {sky:?}"
            );
        }
    }
}
