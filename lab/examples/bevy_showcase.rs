//! sfumato's glow and fog in a Bevy 0.20.1 scene through `SfumatoPlugin`.
//!
//! ```sh
//! cargo run --release --features bevy-showcase --ignore-rust-version --example bevy_showcase
//! cargo run --release --features bevy-showcase --ignore-rust-version --example bevy_showcase -- \
//!     --screenshot target/bevy_showcase.png          # headless: render, write the PNG, exit
//! ```
//!
//! Windowed keys: `G` glow on/off, `F` fog on/off, `T` fog tier (Classic → Integrated →
//! Marched), `Space` pause the camera orbit, `Esc` quit. The state is printed on every change.
//!
//! The scene is a ground plane, a ring of boxes, an emissive sphere (what glows) and a point
//! light that is also sfumato's `FogLight` (what the fog glows around). Options: `--size WxH`
//! (default 1280x720), `--frames N` frames before the screenshot (default 8), `--time T` the
//! orbit angle's time in seconds for the screenshot (default 2).

mod support;

use std::sync::{Arc, Mutex};

use bevy_a11y::AccessibilityPlugin;
use bevy_app::{App, AppExit, PluginsState, TaskPoolPlugin, Update};
use bevy_asset::{AssetPlugin, Assets, Handle};
use bevy_camera::{Camera, Camera3d, Hdr, RenderTarget};
use bevy_color::{Color, LinearRgba};
use bevy_core_pipeline::tonemapping::Tonemapping;
use bevy_core_pipeline::CorePipelinePlugin;
use bevy_diagnostic::{DiagnosticsPlugin, FrameCountPlugin};
use bevy_ecs::message::MessageWriter;
use bevy_ecs::prelude::*;
use bevy_image::{Image, ImagePlugin};
use bevy_input::keyboard::KeyCode;
use bevy_input::{ButtonInput, InputPlugin};
use bevy_input_focus::InputFocusPlugin;
use bevy_light::{LightPlugin, PointLight};
use bevy_mesh::{Mesh, Mesh3d, MeshPlugin, Meshable};
use bevy_pbr::{MeshMaterial3d, PbrPlugin, StandardMaterial};
use bevy_post_process::PostProcessPlugin;
use bevy_render::gpu_readback::{Readback, ReadbackComplete};
use bevy_render::renderer::RenderDevice;
use bevy_render::view::Msaa;
use bevy_render::RenderPlugin;
use bevy_shape::{Cuboid, Plane3d, Sphere};
use bevy_time::{Time, TimePlugin};
use bevy_transform::components::Transform;
use bevy_transform::TransformPlugin;
use bevy_window::{ExitCondition, Window, WindowPlugin};
use bevy_winit::WinitPlugin;
use glam::Vec3;
use sfumato::bevy::{SfumatoPlugin, SfumatoStats};
use sfumato::effects::fog::{Fog, FogLight, FogTier};
use sfumato::effects::glow::Glow;

const USAGE: &str = "\
bevy_showcase: sfumato glow and fog in a Bevy scene

usage: bevy_showcase [--screenshot FILE] [--size WxH] [--frames N] [--time T]

  --screenshot FILE   render headlessly (no window), write FILE (PNG) and exit
  --size WxH          window / image size (default 1280x720)
  --frames N          frames rendered before the screenshot (default 8)
  --time T            orbit time of the screenshot in seconds (default 2)

keys (window): G glow, F fog, T fog tier, Space pause orbit, Esc quit";

/// The camera and its orbit.
#[derive(Component)]
struct Orbit {
    paused: bool,
    /// Fixed orbit time (screenshots); `None`: the app's clock.
    fixed_time: Option<f32>,
}

fn orbit_transform(t: f32) -> Transform {
    let a = 0.15 * t - 0.9;
    Transform::from_xyz(13.5 * a.cos(), 3.5, 13.5 * a.sin())
        .looking_at(Vec3::new(0.0, 1.2, 0.0), Vec3::Y)
}

fn fog_settings(tier: FogTier) -> Fog {
    Fog {
        tier,
        max_distance: 60.0,
        ..Fog::INTEGRATED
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
    // Bevy lights the surfaces; sfumato's FogLight on the same entity lights the mist.
    world.spawn((
        PointLight {
            intensity: 400_000.0,
            range: 40.0,
            shadow_maps_enabled: true,
            ..Default::default()
        },
        FogLight::STREET_LIGHT,
        Transform::from_xyz(0.0, 3.2, 0.0),
    ));
}

fn camera_bundle(fixed_time: Option<f32>) -> impl Bundle {
    (
        Camera3d::default(),
        Hdr,
        Msaa::Off,
        Tonemapping::AcesFitted,
        orbit_transform(fixed_time.unwrap_or(0.0)),
        Orbit {
            paused: false,
            fixed_time,
        },
        Glow::NATURAL,
        fog_settings(FogTier::Integrated),
    )
}

fn orbit(time: Res<Time>, mut cameras: Query<(&mut Transform, &Orbit)>) {
    for (mut t, o) in &mut cameras {
        if !o.paused {
            *t = orbit_transform(o.fixed_time.unwrap_or(time.elapsed_secs()));
        }
    }
}

fn keys(
    mut commands: Commands,
    input: Res<ButtonInput<KeyCode>>,
    mut cameras: Query<(Entity, &mut Orbit, Option<&Glow>, Option<&Fog>)>,
    mut tier: Local<Option<FogTier>>,
    mut exit: MessageWriter<AppExit>,
) {
    if input.just_pressed(KeyCode::Escape) {
        exit.write(AppExit::Success);
    }
    let current = *tier.get_or_insert(FogTier::Integrated);
    for (entity, mut orbit, glow, fog) in &mut cameras {
        let mut changed = false;
        if input.just_pressed(KeyCode::KeyG) {
            if glow.is_some() {
                commands.entity(entity).remove::<Glow>();
            } else {
                commands.entity(entity).insert(Glow::NATURAL);
            }
            changed = true;
        }
        if input.just_pressed(KeyCode::KeyF) {
            if fog.is_some() {
                commands.entity(entity).remove::<Fog>();
            } else {
                commands.entity(entity).insert(fog_settings(current));
            }
            changed = true;
        }
        if input.just_pressed(KeyCode::KeyT) {
            let next = match current {
                FogTier::Classic => FogTier::Integrated,
                FogTier::Integrated => FogTier::Marched,
                FogTier::Marched => FogTier::Classic,
            };
            *tier = Some(next);
            if fog.is_some() {
                commands.entity(entity).insert(fog_settings(next));
            }
            changed = true;
        }
        if input.just_pressed(KeyCode::Space) {
            orbit.paused = !orbit.paused;
        }
        if changed {
            let glow_on = glow.is_some() != input.just_pressed(KeyCode::KeyG);
            let fog_on = fog.is_some() != input.just_pressed(KeyCode::KeyF);
            println!(
                "glow {}, fog {} ({:?})",
                if glow_on { "on" } else { "off" },
                if fog_on { "on" } else { "off" },
                tier.unwrap_or(current)
            );
        }
    }
}

fn windowed(width: u32, height: u32) {
    let mut app = App::new();
    app.add_plugins((
        TaskPoolPlugin::default(),
        FrameCountPlugin,
        TimePlugin,
        TransformPlugin,
        DiagnosticsPlugin,
        InputPlugin,
        InputFocusPlugin,
        WindowPlugin {
            primary_window: Some(Window {
                title: "sfumato: glow and fog in Bevy (G, F, T, Space, Esc)".into(),
                resolution: (width, height).into(),
                ..Default::default()
            }),
            ..Default::default()
        },
        AccessibilityPlugin,
        AssetPlugin::default(),
        WinitPlugin::default(),
        RenderPlugin::default(),
        ImagePlugin::default(),
        MeshPlugin,
    ));
    app.add_plugins((
        bevy_camera::CameraPlugin,
        LightPlugin,
        CorePipelinePlugin,
        PostProcessPlugin,
        PbrPlugin::default(),
        SfumatoPlugin,
    ));
    app.add_systems(Update, (orbit, keys));
    app.world_mut().spawn(camera_bundle(None));
    spawn_scene(app.world_mut());
    println!(
        "glow on, fog on (Integrated); keys: G glow, F fog, T fog tier, Space pause, Esc quit"
    );
    app.run();
}

fn screenshot(path: &std::path::Path, width: u32, height: u32, frames: u32, time: f32) {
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
        SfumatoPlugin,
    ));
    app.add_systems(Update, orbit);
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
    app.world_mut().spawn((
        camera_bundle(Some(time)),
        Camera::default(),
        RenderTarget::Image(target.clone().into()),
    ));
    let pixels = Arc::new(Mutex::new(None));
    let slot = pixels.clone();
    app.world_mut()
        .spawn(Readback::texture(target))
        .observe(move |event: On<ReadbackComplete>| {
            *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(event.data.clone());
        });

    let update = |app: &mut App| {
        app.update();
        let _ = app
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(wgpu::PollType::wait_indefinitely());
        if app.should_exit().is_some() {
            eprintln!("bevy_showcase: the app asked to exit (a render error, see the log)");
            std::process::exit(1);
        }
    };
    for _ in 0..frames {
        update(&mut app);
    }
    *pixels.lock().unwrap_or_else(|e| e.into_inner()) = None;
    for _ in 0..8 {
        update(&mut app);
        let data = pixels.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(data) = data {
            let row = (width * 4) as usize;
            let stride = row.div_ceil(256) * 256;
            let rgba: Vec<u8> = data
                .chunks(stride)
                .take(height as usize)
                .flat_map(|r| r[..row].iter().copied())
                .collect();
            if let Err(e) = support::image::write_png(path, width, height, &rgba) {
                eprintln!("error: writing {}: {e}", path.display());
                std::process::exit(1);
            }
            let stats = app.world().resource::<SfumatoStats>().snapshot();
            for e in &stats.effects {
                if let Some(err) = &e.error {
                    eprintln!("warning: sfumato {}: {err}", e.label);
                }
            }
            println!(
                "wrote {} ({width}x{height}); sfumato: {} nodes, {} pipelines, {} GPU bytes, \
                 noise volume {}",
                path.display(),
                stats.nodes(),
                stats.pipelines(),
                stats.gpu_bytes(),
                stats.noise_volume
            );
            return;
        }
    }
    eprintln!("error: no readback arrived");
    std::process::exit(1);
}

fn main() {
    let args = support::args::parse(USAGE);
    let (width, height) = args.size.unwrap_or((1280, 720));
    match &args.screenshot {
        Some(path) => screenshot(
            path,
            width,
            height,
            args.frames.unwrap_or(8),
            args.time.unwrap_or(2.0) as f32,
        ),
        None => windowed(width, height),
    }
}
