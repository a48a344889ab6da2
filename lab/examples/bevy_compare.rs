//! sfumato's glow and fog against Bevy 0.20.1's own `Bloom::NATURAL` and `VolumetricFog`, in one
//! headless Bevy app: the same PBR scene, the same camera, the same 1920×1080 target, one
//! configuration after another. Every pass is timed by the same timer: Bevy's
//! `RenderDiagnosticsPlugin` time spans (GPU timestamp queries written into the command
//! encoder around the pass), `render/bloom/elapsed_gpu` and `render/volumetric_lighting/elapsed_gpu`
//! for Bevy, `render/sfumato_glow/elapsed_gpu` and `render/sfumato_fog/elapsed_gpu` for sfumato
//! (the plugin wraps each node in such a span).
//!
//! ```sh
//! cargo build --release --features bevy-compare --ignore-rust-version --example bevy_compare
//! WGPU_BACKEND=vulkan ./target/release/examples/bevy_compare --out target/bevy_compare
//! ```
//!
//! Writes `bevy_compare.csv`, `bevy_compare.md` (the table for BENCHMARKS.md) and one PNG per
//! configuration (what was timed) into `--out`. `--quick` is a smoke run (320×180, few frames)
//! for lavapipe; its times are no performance figures.
//!
//! The scene: a ground plane, a ring of boxes, an emissive sphere (the glow source) and one
//! point light with shadows, which is Bevy's `VolumetricLight` and sfumato's `FogLight` at once,
//! inside a `FogVolume` box for Bevy's fog. `Msaa::Off` for the compared rows; three extra rows
//! time glow, Bloom and VolumetricFog with MSAA 4,
//! Bevy's default.
//! Tonemapping `AcesFitted` (no LUT feature needed).

mod support;

use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use bevy_app::{App, PluginsState, TaskPoolPlugin};
use bevy_asset::{AssetPlugin, Assets, Handle};
use bevy_camera::{Camera, Camera3d, Hdr, RenderTarget};
use bevy_color::{Color, LinearRgba};
use bevy_core_pipeline::tonemapping::Tonemapping;
use bevy_core_pipeline::CorePipelinePlugin;
use bevy_diagnostic::{DiagnosticPath, DiagnosticsPlugin, DiagnosticsStore, FrameCountPlugin};
use bevy_ecs::prelude::*;
use bevy_image::{Image, ImagePlugin};
use bevy_light::{FogVolume, LightPlugin, PointLight, VolumetricFog, VolumetricLight};
use bevy_mesh::{Mesh, Mesh3d, MeshPlugin, Meshable};
use bevy_pbr::{MeshMaterial3d, PbrPlugin, StandardMaterial};
use bevy_post_process::bloom::Bloom;
use bevy_post_process::PostProcessPlugin;
use bevy_render::diagnostic::RenderDiagnosticsPlugin;
use bevy_render::gpu_readback::{Readback, ReadbackComplete};
use bevy_render::renderer::{RenderAdapterInfo, RenderDevice};
use bevy_render::view::Msaa;
use bevy_render::{RenderApp, RenderPlugin};
use bevy_shape::{Cuboid, Plane3d, Sphere};
use bevy_time::TimePlugin;
use bevy_transform::components::Transform;
use bevy_transform::TransformPlugin;
use bevy_window::{ExitCondition, WindowPlugin};
use glam::Vec3;
use sfumato::bevy::{SfumatoPlugin, SfumatoStats};
use sfumato::effects::fog::{Fog, FogLight, FogTier, MarchResolution};
use sfumato::effects::glow::Glow;

const USAGE: &str = "\
bevy_compare: sfumato glow/fog vs Bevy Bloom::NATURAL/VolumetricFog, GPU time per pass

usage: bevy_compare [--quick] [--size WxH] [--frames WARMUP] [--timed-frames N]
                    [--effects a,b,...] [--out DIR]

  --size WxH          target size (default 1920x1080; --quick: 320x180)
  --frames N          warm-up frames per configuration (default 10; --quick: 3)
  --timed-frames N    timed frames per configuration (default 60; --quick: 5)
  --effects a,b       configurations to run (default all): sfumato_glow, bevy_bloom,
                      sfumato_fog_marched, bevy_volumetric_fog, sfumato_fog_integrated,
                      sfumato_glow_msaa4, bevy_bloom_msaa4, bevy_volumetric_fog_msaa4
  --out DIR           output directory (default target/bevy_compare)";

/// Ray-march steps of both fogs (Bevy's default `step_count`).
const STEPS: u32 = 64;

/// One timed configuration of the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Setup {
    SfumatoGlow,
    BevyBloom,
    SfumatoFogMarched,
    BevyVolumetricFog,
    SfumatoFogIntegrated,
}

struct Config {
    name: &'static str,
    setup: Setup,
    /// MSAA sample count of the camera (1 = `Msaa::Off`).
    msaa: u32,
    /// The diagnostics span that times this configuration's pass.
    span: &'static str,
    what: &'static str,
}

const CONFIGS: &[Config] = &[
    Config {
        name: "sfumato_glow",
        setup: Setup::SfumatoGlow,
        msaa: 1,
        span: "sfumato_glow",
        what: "sfumato Glow::NATURAL (compute, 5 mips, max 512)",
    },
    Config {
        name: "bevy_bloom",
        setup: Setup::BevyBloom,
        msaa: 1,
        span: "bloom",
        what: "Bevy Bloom::NATURAL (fragment)",
    },
    Config {
        name: "sfumato_fog_marched",
        setup: Setup::SfumatoFogMarched,
        msaa: 1,
        span: "sfumato_fog",
        what: "sfumato Fog Marched, 64 steps, 128³ noise volume (compute)",
    },
    Config {
        name: "bevy_volumetric_fog",
        setup: Setup::BevyVolumetricFog,
        msaa: 1,
        span: "volumetric_lighting",
        what: "Bevy VolumetricFog, 64 steps, 1 point light with shadows (fragment)",
    },
    Config {
        name: "sfumato_fog_integrated",
        setup: Setup::SfumatoFogIntegrated,
        msaa: 1,
        span: "sfumato_fog",
        what: "sfumato Fog Integrated (closed form, no march)",
    },
    // The same passes with MSAA 4 (Bevy's default), for comparison with earlier Bevy figures;
    Config {
        name: "sfumato_glow_msaa4",
        setup: Setup::SfumatoGlow,
        msaa: 4,
        span: "sfumato_glow",
        what: "sfumato Glow::NATURAL, MSAA 4",
    },
    Config {
        name: "bevy_bloom_msaa4",
        setup: Setup::BevyBloom,
        msaa: 4,
        span: "bloom",
        what: "Bevy Bloom::NATURAL, MSAA 4",
    },
    Config {
        name: "bevy_volumetric_fog_msaa4",
        setup: Setup::BevyVolumetricFog,
        msaa: 4,
        span: "volumetric_lighting",
        what: "Bevy VolumetricFog, 64 steps, MSAA 4",
    },
];

/// The pairs whose ratio the table reports: (sfumato, Bevy).
const PAIRS: &[(&str, &str)] = &[
    ("sfumato_glow", "bevy_bloom"),
    ("sfumato_fog_marched", "bevy_volumetric_fog"),
];

struct Measured {
    config: &'static Config,
    ms: Vec<f64>,
    frames: usize,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = (q * (sorted.len() - 1) as f64).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

impl Measured {
    fn sorted(&self) -> Vec<f64> {
        let mut v = self.ms.clone();
        v.sort_by(f64::total_cmp);
        v
    }
    fn median(&self) -> f64 {
        percentile(&self.sorted(), 0.5)
    }
    fn p90(&self) -> f64 {
        percentile(&self.sorted(), 0.9)
    }
}

struct Bench {
    app: App,
    camera: Entity,
    width: u32,
    height: u32,
    pixels: Arc<Mutex<Option<Vec<u8>>>>,
}

impl Bench {
    fn new(width: u32, height: u32) -> Self {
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
            LightPlugin,
        ));
        app.add_plugins((
            CorePipelinePlugin,
            PostProcessPlugin,
            PbrPlugin::default(),
            RenderDiagnosticsPlugin,
            SfumatoPlugin,
        ));
        while app.plugins_state() == PluginsState::Adding {
            bevy_tasks::tick_global_task_pools_on_main_thread();
        }
        app.finish();
        app.cleanup();

        let mut image =
            Image::new_target_texture(width, height, wgpu::TextureFormat::Rgba8UnormSrgb, None);
        image.texture_descriptor.usage |= wgpu::TextureUsages::COPY_SRC;
        let target: Handle<Image> = app.world_mut().resource_mut::<Assets<Image>>().add(image);
        spawn_scene(app.world_mut());
        let camera = app
            .world_mut()
            .spawn((
                Camera3d::default(),
                Camera::default(),
                RenderTarget::Image(target.clone().into()),
                Hdr,
                Msaa::Off,
                Tonemapping::AcesFitted,
                Transform::from_xyz(-9.0, 3.5, 13.0).looking_at(Vec3::new(0.0, 1.2, 0.0), Vec3::Y),
            ))
            .id();
        let pixels = Arc::new(Mutex::new(None));
        let slot = pixels.clone();
        app.world_mut().spawn(Readback::texture(target)).observe(
            move |event: On<ReadbackComplete>| {
                *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(event.data.clone());
            },
        );
        Self {
            app,
            camera,
            width,
            height,
            pixels,
        }
    }

    fn update(&mut self) {
        self.app.update();
        // One frame at a time: the GPU times of frame n are read back before frame n + 1.
        let _ = self
            .app
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(wgpu::PollType::wait_indefinitely());
        if self.app.should_exit().is_some() {
            eprintln!("bevy_compare: the app asked to exit (a render error, see the log)");
            std::process::exit(1);
        }
    }

    fn apply(&mut self, setup: Setup, msaa: u32) {
        let mut cam = self.app.world_mut().entity_mut(self.camera);
        cam.remove::<(Glow, Bloom, Fog, VolumetricFog)>();
        cam.insert(Msaa::from_samples(msaa));
        match setup {
            Setup::SfumatoGlow => {
                cam.insert(Glow::NATURAL);
            }
            Setup::BevyBloom => {
                cam.insert(Bloom::NATURAL);
            }
            Setup::SfumatoFogMarched => {
                // full resolution, like Bevy's VolumetricFog (sfumato's default marches at half)
                cam.insert(Fog {
                    tier: FogTier::Marched,
                    steps: STEPS,
                    max_distance: 60.0,
                    march_resolution: MarchResolution::Full,
                    ..Fog::MARCHED
                });
            }
            Setup::SfumatoFogIntegrated => {
                cam.insert(Fog {
                    max_distance: 60.0,
                    ..Fog::INTEGRATED
                });
            }
            Setup::BevyVolumetricFog => {
                cam.insert(VolumetricFog {
                    step_count: STEPS,
                    ambient_intensity: 0.0,
                    ..Default::default()
                });
            }
        }
    }

    /// The latest measurement of `render/<span>/elapsed_gpu`, with its time stamp.
    fn latest(&self, span: &str) -> Option<(Instant, f64)> {
        let path = DiagnosticPath::new(format!("render/{span}/elapsed_gpu"));
        let store = self.app.world().resource::<DiagnosticsStore>();
        store
            .get(&path)
            .and_then(|d| d.measurement())
            .map(|m| (m.time, m.value))
    }

    fn measure(&mut self, config: &'static Config, warmup: u32, timed: u32) -> Measured {
        self.apply(config.setup, config.msaa);
        for _ in 0..warmup.max(1) {
            self.update();
        }
        let mut last = self.latest(config.span).map(|(t, _)| t);
        let mut ms = Vec::with_capacity(timed as usize);
        let mut frames = 0;
        while ms.len() < timed as usize && frames < 4 * timed as usize + 20 {
            self.update();
            frames += 1;
            if let Some((t, v)) = self.latest(config.span) {
                if Some(t) != last {
                    last = Some(t);
                    ms.push(v);
                }
            }
        }
        Measured { config, ms, frames }
    }

    /// Waits for a readback of the current frame and writes it as PNG.
    fn screenshot(&mut self, path: &Path) -> std::io::Result<()> {
        *self.pixels.lock().unwrap_or_else(|e| e.into_inner()) = None;
        for _ in 0..8 {
            self.update();
            let data = self.pixels.lock().unwrap_or_else(|e| e.into_inner()).take();
            if let Some(data) = data {
                let row = (self.width * 4) as usize;
                let stride = row.div_ceil(256) * 256;
                let rgba: Vec<u8> = data
                    .chunks(stride)
                    .take(self.height as usize)
                    .flat_map(|r| r[..row].iter().copied())
                    .collect();
                return support::image::write_png(path, self.width, self.height, &rgba);
            }
        }
        Err(std::io::Error::other("no readback arrived"))
    }
}

fn spawn_scene(world: &mut World) {
    let (plane, cube, sphere) = {
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        (
            meshes.add(Plane3d::default().mesh().size(40.0, 40.0)),
            meshes.add(Cuboid::new(1.0, 2.0, 1.0)),
            meshes.add(Sphere::new(0.6).mesh().uv(48, 24)),
        )
    };
    let (ground, boxes, emissive) = {
        let mut materials = world.resource_mut::<Assets<StandardMaterial>>();
        (
            materials.add(StandardMaterial {
                base_color: Color::srgb(0.35, 0.36, 0.38),
                perceptual_roughness: 0.9,
                ..Default::default()
            }),
            materials.add(StandardMaterial {
                base_color: Color::srgb(0.6, 0.45, 0.3),
                ..Default::default()
            }),
            materials.add(StandardMaterial {
                base_color: Color::BLACK,
                emissive: LinearRgba::rgb(40.0, 18.0, 6.0),
                ..Default::default()
            }),
        )
    };
    world.spawn((Mesh3d(plane), MeshMaterial3d(ground), Transform::default()));
    for i in 0..8 {
        let a = i as f32 * std::f32::consts::TAU / 8.0;
        world.spawn((
            Mesh3d(cube.clone()),
            MeshMaterial3d(boxes.clone()),
            Transform::from_xyz(5.0 * a.cos(), 1.0, 5.0 * a.sin()),
        ));
    }
    world.spawn((
        Mesh3d(sphere),
        MeshMaterial3d(emissive),
        Transform::from_xyz(0.0, 1.2, 0.0),
    ));
    // One light for both fogs: Bevy's point light (volumetric, with shadows) and sfumato's
    // FogLight on the same entity (its position offset is local: at the light).
    world.spawn((
        PointLight {
            intensity: 400_000.0,
            range: 40.0,
            shadow_maps_enabled: true,
            ..Default::default()
        },
        VolumetricLight,
        FogLight::STREET_LIGHT,
        Transform::from_xyz(0.0, 3.2, 0.0),
    ));
    world.spawn((
        FogVolume::default(),
        Transform::from_scale(Vec3::new(40.0, 12.0, 40.0))
            .with_translation(Vec3::new(0.0, 4.0, 0.0)),
    ));
}

fn main() {
    let args = support::args::parse(USAGE);
    let (width, height) = args
        .size
        .unwrap_or(if args.quick { (320, 180) } else { (1920, 1080) });
    let warmup = args.frames.unwrap_or(if args.quick { 3 } else { 10 });
    let timed = args.frames_timed.unwrap_or(if args.quick { 5 } else { 60 });
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| "target/bevy_compare".into());
    let configs: Vec<&'static Config> = match &args.effects {
        None => CONFIGS.iter().collect(),
        Some(names) => {
            let mut v = Vec::new();
            for n in names {
                match CONFIGS.iter().find(|c| c.name == n) {
                    Some(c) => v.push(c),
                    None => {
                        eprintln!("error: unknown configuration `{n}`\n\n{USAGE}");
                        std::process::exit(2);
                    }
                }
            }
            v
        }
    };
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        std::process::exit(1);
    }

    let mut bench = Bench::new(width, height);
    let info = bench
        .app
        .sub_app(RenderApp)
        .world()
        .get_resource::<RenderAdapterInfo>()
        .map(|i| {
            format!(
                "{} ({:?}, {} {})",
                i.name, i.backend, i.driver, i.driver_info
            )
        })
        .unwrap_or_else(|| "unknown adapter".to_string());
    println!("adapter: {info}\ntarget: {width}x{height}, warm-up {warmup}, timed {timed}");

    let mut results: Vec<Measured> = Vec::new();
    for config in configs {
        let m = bench.measure(config, warmup, timed);
        let png = out.join(format!("{}.png", config.name));
        if let Err(e) = bench.screenshot(&png) {
            eprintln!("warning: screenshot {}: {e}", png.display());
        }
        let stats = bench.app.world().resource::<SfumatoStats>().snapshot();
        let errors: Vec<String> = stats
            .effects
            .iter()
            .filter_map(|e| e.error.as_ref().map(|m| format!("{}: {m}", e.label)))
            .collect();
        if !errors.is_empty() {
            eprintln!("warning: sfumato errors: {errors:?}");
        }
        println!(
            "{:<24} {:>3} samples in {:>3} frames: median {:.4} ms, p90 {:.4} ms",
            config.name,
            m.ms.len(),
            m.frames,
            m.median(),
            m.p90()
        );
        if m.ms.len() < timed as usize {
            eprintln!(
                "warning: {}: only {} of {timed} GPU times (span `render/{}/elapsed_gpu`)",
                config.name,
                m.ms.len(),
                config.span
            );
        }
        results.push(m);
    }

    let mut csv =
        String::from("config,span,what,msaa,width,height,samples,median_ms,p90_ms,min_ms,max_ms\n");
    for m in &results {
        let s = m.sorted();
        csv.push_str(&format!(
            "{},{},{},{},{width},{height},{},{:.5},{:.5},{:.5},{:.5}\n",
            m.config.name,
            m.config.span,
            support::table::csv_field(m.config.what),
            m.config.msaa,
            s.len(),
            m.median(),
            m.p90(),
            s.first().copied().unwrap_or(f64::NAN),
            s.last().copied().unwrap_or(f64::NAN),
        ));
    }
    let mut md = format!(
        "GPU time per pass, {width}×{height}, Msaa::Off unless stated, {timed} timed frames after {warmup} \
         warm-up frames, Bevy `RenderDiagnosticsPlugin` time spans (GPU timestamps) for every \
         row. Adapter: {info}.\n\n\
         | pass | diagnostic | median ms | p90 ms | samples |\n|---|---|---|---|---|\n"
    );
    for m in &results {
        md.push_str(&format!(
            "| {} | `render/{}/elapsed_gpu` | {:.4} | {:.4} | {} |\n",
            m.config.what,
            m.config.span,
            m.median(),
            m.p90(),
            m.ms.len()
        ));
    }
    md.push_str(
        "\n| sfumato | Bevy | median ratio sfumato / Bevy | Bevy / sfumato |\n|---|---|---|---|\n",
    );
    for (a, b) in PAIRS {
        let get = |n: &str| results.iter().find(|m| m.config.name == n);
        if let (Some(x), Some(y)) = (get(a), get(b)) {
            let r = x.median() / y.median();
            md.push_str(&format!("| {a} | {b} | {r:.3} | {:.1}× |\n", 1.0 / r));
        }
    }
    println!("\n{md}");
    for (name, text) in [("bevy_compare.csv", &csv), ("bevy_compare.md", &md)] {
        let path = out.join(name);
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("error: cannot write {}: {e}", path.display());
            std::process::exit(1);
        }
    }
    println!("wrote {}", out.display());
}
