//! The plugins and the generic systems that run any [`SfumatoEffect`] inside Bevy.

use std::collections::HashMap;
use std::marker::PhantomData;

use bevy_app::{App, Plugin};
use bevy_camera::{Camera, Camera3d, CameraMainTextureUsages, Hdr};
use bevy_core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy_core_pipeline::tonemapping::tonemapping;
use bevy_ecs::change_detection::DetectChanges;
use bevy_ecs::component::Component;
use bevy_ecs::entity::Entity;
use bevy_ecs::query::With;
use bevy_ecs::resource::Resource;
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};
use bevy_ecs::system::{Commands, Query, Res, ResMut};
use bevy_render::diagnostic::RecordDiagnostics;
use bevy_render::render_resource::TextureUsages;
use bevy_render::renderer::{RenderAdapter, RenderContext, RenderQueue, ViewQuery};
use bevy_render::sync_world::RenderEntity;
use bevy_render::view::{ExtractedView, ViewDepthStencilTexture, ViewTarget};
use bevy_render::{Extract, ExtractSchedule, GpuResourceAppExt, Render, RenderApp, RenderSystems};

use super::effect::{extract_inputs, EffectInputs, EffectStage};
use super::render::{
    extract_clock, provide_noise, record_noise_stats, EffectViews, SfumatoClock,
    SfumatoRenderContext,
};
use super::stats::{EffectStats, SfumatoStats};
use crate::effects::registry::{self, Visitor};
use crate::effects::Effect;
use crate::node::{EffectNode, FrameTargets, NodeStats, PrepareContext, Slot};
use crate::view::View;

/// Usages the plugin adds to the main (HDR) texture of a camera that carries an effect: the
/// nodes write it from compute passes (`STORAGE_BINDING`), sample or copy it
/// (`TEXTURE_BINDING | COPY_SRC`) and may copy into it (`COPY_DST`).
pub const MAIN_TEXTURE_USAGES: TextureUsages = crate::node::COLOR_USAGES;

/// Adds every effect of [`crate::effects::registry`] (the effects compiled in by cargo
/// features, and the debug [`crate::noise::NoiseProbe`]). Add it after Bevy's render plugins (`RenderPlugin`, `CorePipelinePlugin`), as any
/// post-process plugin.
///
/// An app with the plugin and no sfumato component on any camera creates no sfumato pipeline,
/// buffer or texture; the noise volume exists only while some camera's settings read it.
#[derive(Default)]
pub struct SfumatoPlugin;

impl Plugin for SfumatoPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(SfumatoCorePlugin);
        struct Add<'a>(&'a mut App);
        impl Visitor for Add<'_> {
            fn visit<E: Effect>(&mut self) {
                self.0.add_plugins(SfumatoEffectPlugin::<E>::default());
            }
        }
        registry::for_each(&mut Add(app));
    }
}

/// System sets of the plugin.
///
/// In `Core3d`: [`SfumatoSystems::AfterMainPass`] (after `Core3dSystems::MainPass`, before
/// `Core3dSystems::EarlyPostProcess`) and [`SfumatoSystems::BeforeTonemapping`] (in
/// `Core3dSystems::PostProcess`, before `tonemapping`) hold the effects' pass systems, each also
/// in its own [`SfumatoSystems::Effect`] set. In `Render` (inside `RenderSystems::Prepare`, in
/// this order): [`SfumatoSystems::NoiseRequests`], [`SfumatoSystems::Noise`],
/// [`SfumatoSystems::Nodes`].
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum SfumatoSystems {
    /// `Core3d`: effects of [`EffectStage::AfterMainPass`].
    AfterMainPass,
    /// `Core3d`: effects of [`EffectStage::BeforeTonemapping`].
    BeforeTonemapping,
    /// `Core3d`: the pass system of the effect with this [`Effect::NAME`].
    Effect(&'static str),
    /// `Render`: each effect states the noise volume its views read.
    NoiseRequests,
    /// `Render`: the shared noise volume is created, replaced or dropped.
    Noise,
    /// `Render`: nodes are created, updated or dropped for this frame's views.
    Nodes,
}

impl SfumatoSystems {
    fn stage(stage: EffectStage) -> Self {
        match stage {
            EffectStage::AfterMainPass => SfumatoSystems::AfterMainPass,
            EffectStage::BeforeTonemapping => SfumatoSystems::BeforeTonemapping,
        }
    }
}

/// The state every effect plugin shares: the render-world context (composer, noise volume),
/// the clock, the stats and the system sets. Added by [`SfumatoPlugin`] and by each
/// [`SfumatoEffectPlugin`] if missing.
#[derive(Default)]
pub struct SfumatoCorePlugin;

/// The last effect added of each Bevy stage with its [`crate::effects::Stage`], so that the
/// effects of one Bevy stage run in [`crate::effects::Stage`] order (registry order within one).
#[derive(Resource, Default)]
struct EffectOrder(HashMap<EffectStage, (crate::effects::Stage, &'static str)>);

impl Plugin for SfumatoCorePlugin {
    fn build(&self, app: &mut App) {
        let stats = SfumatoStats::default();
        app.insert_resource(stats.clone());
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .insert_resource(stats)
            .init_resource::<SfumatoClock>()
            .init_resource::<EffectOrder>()
            .init_gpu_resource::<SfumatoRenderContext>()
            .add_systems(ExtractSchedule, extract_clock)
            .configure_sets(
                Render,
                (
                    SfumatoSystems::NoiseRequests,
                    SfumatoSystems::Noise,
                    SfumatoSystems::Nodes,
                )
                    .chain()
                    .in_set(RenderSystems::Prepare),
            )
            .add_systems(
                Render,
                (
                    provide_noise.in_set(SfumatoSystems::Noise),
                    record_noise_stats.in_set(RenderSystems::Cleanup),
                ),
            );
    }

    fn finish(&self, app: &mut App) {
        // In `finish`, after every plugin's `build`: `Core3dPlugin` (re)creates the `Core3d`
        // schedule when it is built, which would drop sets configured before it.
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.configure_sets(
            Core3d,
            (
                SfumatoSystems::AfterMainPass
                    .after(Core3dSystems::MainPass)
                    .before(Core3dSystems::EarlyPostProcess),
                SfumatoSystems::BeforeTonemapping
                    .in_set(Core3dSystems::PostProcess)
                    .before(tonemapping),
            ),
        );
    }
}

/// Runs one [`Effect`] in Bevy: extracts its settings from every active camera, adds the
/// texture usages its node needs, creates and updates one node per view in
/// `RenderSystems::Prepare`, and records the node's passes in `Core3d` at the effect's stage
/// with Bevy's own device, queue and command encoder, inside a diagnostics time span named
/// [`Effect::SPAN`].
pub struct SfumatoEffectPlugin<E>(PhantomData<fn() -> E>);

impl<E> Default for SfumatoEffectPlugin<E> {
    fn default() -> Self {
        Self(PhantomData)
    }
}

impl<E: Effect> Plugin for SfumatoEffectPlugin<E> {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<SfumatoCorePlugin>() {
            app.add_plugins(SfumatoCorePlugin);
        }
        // The nodes write linear HDR from compute: a camera with the settings renders HDR.
        // (Fails only if the user registered it already, which is fine.)
        let _ = app.try_register_required_components::<E, Hdr>();
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app
            .init_gpu_resource::<EffectViews<E>>()
            .init_resource::<EffectInputs<E>>()
            .add_systems(ExtractSchedule, (extract_effect::<E>, extract_inputs::<E>))
            .add_systems(
                Render,
                (
                    configure_view_usages::<E>
                        .after(RenderSystems::ExtractCommands)
                        .before(RenderSystems::CreateViews),
                    request_noise::<E>.in_set(SfumatoSystems::NoiseRequests),
                    prepare_effect::<E>.in_set(SfumatoSystems::Nodes),
                    record_effect_stats::<E>.in_set(RenderSystems::Cleanup),
                ),
            );
    }

    fn finish(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        let stage = EffectStage::from(E::STAGE);
        let mut order = render_app.world_mut().resource_mut::<EffectOrder>();
        let previous = order.0.get(&stage).copied();
        if previous.is_none_or(|(s, _)| s <= E::STAGE) {
            order.0.insert(stage, (E::STAGE, E::NAME));
        }
        let system = encode_effect::<E>
            .in_set(SfumatoSystems::stage(stage))
            .in_set(SfumatoSystems::Effect(E::NAME));
        match previous {
            Some((s, prev)) if s <= E::STAGE => {
                render_app.add_systems(Core3d, system.after(SfumatoSystems::Effect(prev)))
            }
            Some((_, prev)) => {
                render_app.add_systems(Core3d, system.before(SfumatoSystems::Effect(prev)))
            }
            None => render_app.add_systems(Core3d, system),
        };
    }
}

/// The settings of one view, extracted by value (a render-world component of sfumato's own,
/// so that the settings type itself is never inserted into the render world).
#[derive(Component, Clone)]
pub(crate) struct Extracted<E: Effect>(pub(crate) E);

fn extract_effect<E: Effect>(
    mut commands: Commands,
    cameras: Extract<Query<(RenderEntity, &Camera, Option<&E>)>>,
) {
    for (entity, camera, settings) in &cameras {
        match settings {
            Some(s) if camera.is_active => {
                commands.entity(entity).try_insert(Extracted(s.clone()));
            }
            _ => {
                commands.entity(entity).try_remove::<Extracted<E>>();
            }
        }
    }
}

fn is_float_hdr(format: wgpu::TextureFormat) -> bool {
    matches!(
        format,
        wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
    )
}

/// Before Bevy allocates the view's textures: storage (and copy) usages on the HDR main texture,
/// `TEXTURE_BINDING` on the depth texture for effects that sample it (as Bevy's volumetric fog
/// does). A non-HDR main texture gets nothing (it cannot be a storage texture); the pass system
/// then reports the camera.
#[allow(clippy::type_complexity)]
fn configure_view_usages<E: Effect>(
    mut views: Query<(
        &ExtractedView,
        &Extracted<E>,
        &mut CameraMainTextureUsages,
        Option<&mut Camera3d>,
    )>,
) {
    for (view, extracted, mut usages, camera_3d) in &mut views {
        if is_float_hdr(view.target_format) && !usages.0.contains(MAIN_TEXTURE_USAGES) {
            usages.0 |= MAIN_TEXTURE_USAGES;
        }
        if extracted.0.reads().contains(&Slot::Depth) {
            if let Some(mut c) = camera_3d {
                c.depth_texture_usages.0 |= TextureUsages::TEXTURE_BINDING.bits();
            }
        }
    }
}

fn request_noise<E: Effect>(
    mut cx: ResMut<SfumatoRenderContext>,
    views: Query<(Entity, &Extracted<E>)>,
) {
    for (entity, Extracted(settings)) in &views {
        cx.reads(entity, settings.reads());
        if let Some(desc) = settings.noise_request() {
            cx.request(desc);
        }
    }
}

/// Creates, updates or drops this effect's nodes for this frame's views.
fn prepare_effect<E: Effect>(
    mut views: ResMut<EffectViews<E>>,
    cx: Res<SfumatoRenderContext>,
    inputs: Res<EffectInputs<E>>,
    query: Query<(Entity, &Extracted<E>)>,
) {
    views.map.retain(|entity, _| query.contains(*entity));
    let inputs_changed = inputs.is_changed();
    for (entity, Extracted(settings)) in &query {
        let state = views.map.entry(entity).or_default();
        let reads_noise = settings.noise_request().is_some();
        let generation = reads_noise.then_some(cx.noise_generation);
        if state.node.is_none() || state.noise_generation != generation {
            state.node = None;
            if reads_noise && cx.noise.is_none() {
                state.fail(
                    entity,
                    "the noise volume these settings read could not be created".to_string(),
                );
                continue;
            }
            let volume = if reads_noise { cx.noise.clone() } else { None };
            match settings
                .validate(&inputs.0)
                .and_then(|()| settings.create(&inputs.0, volume))
            {
                Ok(node) => {
                    state.node = Some(node);
                    state.settings = Some(settings.clone());
                    state.noise_generation = generation;
                    state.error = None;
                }
                Err(e) => state.fail(entity, e.to_string()),
            }
        } else if inputs_changed || state.settings.as_ref() != Some(settings) {
            if let Some(node) = state.node.as_mut() {
                match settings.update(&inputs.0, node) {
                    Ok(()) => {
                        state.settings = Some(settings.clone());
                        state.error = None;
                    }
                    Err(e) => state.fail(entity, e.to_string()),
                }
            }
        }
    }
}

/// The effect's pass system in `Core3d`, run once per view by Bevy's camera driver: prepares the
/// node with this frame's targets (Bevy ping-pongs the main texture, so the current one is only
/// known here, as in Bevy's own post-process systems) and encodes it into Bevy's command encoder.
#[allow(clippy::type_complexity)]
fn encode_effect<E: Effect>(
    view: ViewQuery<
        (
            &ViewTarget,
            &ExtractedView,
            Option<&ViewDepthStencilTexture>,
        ),
        With<Extracted<E>>,
    >,
    mut views: ResMut<EffectViews<E>>,
    mut cx: ResMut<SfumatoRenderContext>,
    clock: Res<SfumatoClock>,
    queue: Res<RenderQueue>,
    adapter: Res<RenderAdapter>,
    mut ctx: RenderContext,
) {
    let entity = view.entity();
    let (target, extracted, depth) = view.into_inner();
    let Some(state) = views.map.get_mut(&entity) else {
        return;
    };
    if state.node.is_none() {
        return;
    }

    let format = target.main_texture_format();
    let main = target.main_texture();
    if !is_float_hdr(format) {
        state.fail(
            entity,
            format!(
                "the camera's main texture is {format:?}: sfumato writes linear HDR from compute \
                 passes and needs an HDR camera (`Hdr` component: Rgba16Float)"
            ),
        );
        return;
    }
    if !main.usage().contains(MAIN_TEXTURE_USAGES) {
        state.fail(
            entity,
            format!(
                "the camera's main texture lacks usages {:?}",
                MAIN_TEXTURE_USAGES.difference(main.usage())
            ),
        );
        return;
    }
    let reads_depth = state
        .settings
        .as_ref()
        .is_some_and(|s| s.reads().contains(&Slot::Depth));
    if reads_depth {
        let Some(depth) = depth else {
            state.fail(entity, "the view has no depth texture".to_string());
            return;
        };
        let texture: &wgpu::Texture = depth.texture();
        if !texture.usage().contains(TextureUsages::TEXTURE_BINDING) {
            state.fail(
                entity,
                "the view's depth texture lacks TEXTURE_BINDING".to_string(),
            );
            return;
        }
        if !matches!(&state.depth, Some((t, _)) if t == texture) {
            let view = texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("sfumato depth"),
                aspect: wgpu::TextureAspect::DepthOnly,
                ..Default::default()
            });
            state.depth = Some((texture.clone(), view));
        }
    }

    let color: &wgpu::TextureView = target.main_texture_view();
    let mut targets = match FrameTargets::new(color, format, main.width(), main.height()) {
        Ok(t) => t,
        Err(e) => {
            state.fail(entity, e.to_string());
            return;
        }
    };
    if reads_depth {
        if let Some((_, depth_view)) = &state.depth {
            targets = targets.with_depth(depth_view);
        }
    }
    // In-place read-write of the main texture where the device allows it (Bevy requests
    // TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES by default): saves the nodes a full-screen copy.
    let rw = match state.read_write {
        Some((f, rw)) if f == format => rw,
        _ => {
            let adapter: &wgpu::Adapter = &adapter;
            let device = ctx.render_device().wgpu_device();
            let rw = crate::node::color_read_write_supported(adapter, device, format);
            state.read_write = Some((format, rw));
            rw
        }
    };
    targets = targets.with_color_read_write(rw);
    let rg11b10_storage = *state.rg11b10_storage.get_or_insert_with(|| {
        let adapter: &wgpu::Adapter = &adapter;
        let device = ctx.render_device().wgpu_device();
        crate::node::storage_write_supported(adapter, device, wgpu::TextureFormat::Rg11b10Ufloat)
    });
    targets = targets.with_rg11b10_storage(rg11b10_storage);

    // the camera's rotation (a camera's scale is not read) and its position
    let view = View {
        view_rotation: glam::Mat3::from_quat(extracted.world_from_view.rotation()).transpose(),
        camera_position: extracted.world_from_view.translation().as_dvec3(),
        clip_from_view: extracted.clip_from_view,
        viewport: [main.width(), main.height()],
        time: clock.time,
        delta_time: clock.delta,
        frame: clock.frame,
        ..View::default()
    };

    // an environment cubemap made by a producer earlier in this view (the sky)
    let reads_environment = state
        .settings
        .as_ref()
        .is_some_and(|s| s.reads().contains(&Slot::EnvironmentCubemap));
    let environment = reads_environment
        .then(|| cx.view_environment.get(&entity).cloned())
        .flatten();
    if let Some(env) = &environment {
        targets = targets.with_environment(env);
    }
    let cx = &mut *cx;
    if let Some(node) = state.node.as_mut() {
        node.set_consumed(cx.view_reads.get(&entity).map_or(&[], Vec::as_slice));
    }
    let composer = match cx.composer() {
        Ok(c) => c,
        Err(e) => {
            state.fail(entity, e);
            return;
        }
    };
    let device = ctx.render_device().clone();
    let Some(node) = state.node.as_mut() else {
        return;
    };
    let prepared = {
        let mut pcx = PrepareContext {
            device: device.wgpu_device(),
            queue: &queue,
            composer,
            view: &view,
        };
        node.prepare(&mut pcx, &targets)
    };
    if let Err(e) = prepared {
        state.fail(entity, e.to_string());
        return;
    }
    if let Some(env) = node.output(Slot::EnvironmentCubemap) {
        cx.view_environment.insert(entity, env);
    }

    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let span = diagnostics.time_span(ctx.command_encoder(), E::SPAN);
    let encoder = ctx.command_encoder();
    encoder.push_debug_group(E::SPAN);
    let encoded = node.encode(encoder, &targets);
    encoder.pop_debug_group();
    span.end(ctx.command_encoder());
    match encoded {
        Ok(()) => state.error = None,
        Err(e) => state.fail(entity, e.to_string()),
    }
}

fn record_effect_stats<E: Effect>(views: Res<EffectViews<E>>, stats: Res<SfumatoStats>) {
    let mut node = NodeStats::default();
    let mut nodes = 0;
    let mut error: Option<&String> = None;
    for state in views.map.values() {
        if let Some(n) = &state.node {
            node = node + n.stats();
            nodes += 1;
        }
        if let Some(e) = &state.error {
            error = Some(e);
        }
    }
    let mut s = stats.lock();
    let index = match s.effects.iter().position(|e| e.label == E::NAME) {
        Some(i) => i,
        None => {
            s.effects.push(EffectStats {
                label: E::NAME,
                ..EffectStats::default()
            });
            s.effects.len() - 1
        }
    };
    let entry = &mut s.effects[index];
    entry.views = views.map.len();
    entry.nodes = nodes;
    entry.node = node;
    if entry.error.as_ref() != error {
        entry.error = error.cloned();
    }
}
