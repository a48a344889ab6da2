//! Scene building and pruning, frame targets, pipeline caching.

use bevy_ecs::world::World;
use sfumato::noise::{NoiseFormat, NoiseProbe, NoiseSource, NoiseVolumeDesc};
use sfumato::{Error, FrameTargets, Scene, View};
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::stability::probe_reference;
use sfumato_lab::harness::{compare, Offscreen};

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn frame(ctx: &HeadlessContext, scene: &mut Scene, target: &Offscreen) -> sfumato_lab::Result<()> {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let view = View::default();
    scene.render(&ctx.device, &ctx.queue, &view, &mut enc, &target.targets()?)?;
    ctx.queue.submit([enc.finish()]);
    ctx.check_errors()
}

#[test]
fn empty_scene_creates_nothing() {
    let ctx = ctx();
    let mut world = World::new();
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    let target = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba16Float, false);
    frame(&ctx, &mut scene, &target).unwrap();
    let s = scene.stats();
    assert_eq!(s.pipelines, 0);
    assert_eq!(s.gpu_bytes, 0);
    assert_eq!(s.passes_per_frame, 0);
    assert!(!s.noise_volume);
    assert!(scene.noise_volume().is_none());
    assert!(scene.nodes().is_empty());
}

#[test]
fn alu_only_scene_has_no_noise_volume() {
    let ctx = ctx();
    let mut world = World::new();
    world.spawn(NoiseProbe::ALU);
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert!(scene.noise_volume().is_none());
    assert_eq!(
        scene.stats().pipelines,
        0,
        "pipelines are built on first use"
    );
    let target = Offscreen::new(&ctx.device, 16, 16, wgpu::TextureFormat::Rgba16Float, false);
    frame(&ctx, &mut scene, &target).unwrap();
    let s = scene.stats();
    assert!(!s.noise_volume);
    assert_eq!(s.pipelines, 1);
    assert_eq!(s.passes_per_frame, 1);
    assert_eq!(s.gpu_bytes, 32, "only the probe's uniform");
}

#[test]
fn volume_created_once_at_largest_size_and_best_format() {
    let ctx = ctx();
    let mut world = World::new();
    let req = |size, format| NoiseProbe {
        volume: NoiseVolumeDesc { size, format },
        ..NoiseProbe::DEFAULT
    };
    world.spawn(req(32, NoiseFormat::Rgba16Float));
    world.spawn(req(64, NoiseFormat::R8Unorm));
    world.spawn(req(16, NoiseFormat::Rgba8Unorm));
    world.spawn(NoiseProbe::ALU);
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    let vol = scene.noise_volume().expect("volume readers are present");
    assert_eq!(
        vol.desc(),
        NoiseVolumeDesc {
            size: 64,
            format: NoiseFormat::Rgba16Float
        }
    );
    let vol_bytes = vol.bytes();
    assert_eq!(
        vol_bytes,
        (0..7).map(|l| (64u64 >> l).pow(3) * 8).sum::<u64>()
    );
    let target = Offscreen::new(&ctx.device, 16, 16, wgpu::TextureFormat::Rgba16Float, false);
    frame(&ctx, &mut scene, &target).unwrap();
    let s = scene.stats();
    assert!(s.noise_volume);
    assert_eq!(scene.nodes().len(), 4);
    // three volume probes share one pipeline key per node; the ALU probe has its own
    assert_eq!(s.pipelines, 4);
    assert_eq!(s.gpu_bytes, vol_bytes + 4 * 32);
}

#[test]
fn invalid_parameters_rejected_before_gpu_work() {
    let ctx = ctx();
    let mut world = World::new();
    world.spawn(NoiseProbe {
        scale: [0.0, 1.0],
        ..NoiseProbe::DEFAULT
    });
    match Scene::build(&mut world, &ctx.device, &ctx.queue) {
        Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "scale.x"),
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("accepted scale 0"),
    }
    let mut world = World::new();
    world.spawn(NoiseProbe {
        volume: NoiseVolumeDesc {
            size: 48,
            format: NoiseFormat::Rgba8Unorm,
        },
        ..NoiseProbe::DEFAULT
    });
    assert!(matches!(
        Scene::build(&mut world, &ctx.device, &ctx.queue),
        Err(Error::InvalidParameter { name: "size", .. })
    ));
}

#[test]
fn zero_size_target_is_a_typed_error() {
    let ctx = ctx();
    let t = Offscreen::new(&ctx.device, 4, 4, wgpu::TextureFormat::Rgba16Float, false);
    for (w, h) in [(0, 0), (0, 5), (5, 0)] {
        assert!(matches!(
            FrameTargets::new(&t.color_view, t.color.format(), w, h),
            Err(Error::InvalidTargetSize { .. })
        ));
    }
}

#[test]
fn odd_sizes_render_and_match_reference() {
    let ctx = ctx();
    for (w, h) in [(1, 1), (1, 7), (13, 1), (17, 9)] {
        let mut world = World::new();
        let p = NoiseProbe {
            source: NoiseSource::Alu,
            scale: [0.7, 0.4],
            ..NoiseProbe::DEFAULT
        };
        world.spawn(p);
        let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
        let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba32Float, false);
        frame(&ctx, &mut scene, &target).unwrap();
        let out = target.read(&ctx.device, &ctx.queue).unwrap();
        let m = compare(&out, &probe_reference(&p, w, h, 0.0), w, 4);
        assert!(m.max_abs < 2e-6, "{w}x{h}: {m:?}");
        assert_eq!(m.nan_count + m.inf_count, 0);
    }
}

#[test]
fn pipelines_cached_by_target_format() {
    let ctx = ctx();
    let mut world = World::new();
    world.spawn(NoiseProbe::ALU);
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    let a = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba16Float, false);
    let b = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba32Float, false);
    frame(&ctx, &mut scene, &a).unwrap();
    frame(&ctx, &mut scene, &b).unwrap();
    frame(&ctx, &mut scene, &a).unwrap();
    frame(&ctx, &mut scene, &a).unwrap();
    assert_eq!(scene.stats().pipelines, 2);
    // a format the compute path cannot write is a typed error, not a validation panic
    let c = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba8Unorm, false);
    assert!(matches!(
        frame(&ctx, &mut scene, &c),
        Err(sfumato_lab::Error::Sfumato(Error::UnsupportedFormat { .. }))
    ));
}

/// `Scene::update` re-reads the world: changed values reach the existing nodes (no pipeline is
/// compiled again), entities that gain or lose an effect gain or lose its node, and the noise
/// volume follows the request. Nodes run in stage order (probe, fog, glow).
#[cfg(all(feature = "glow", feature = "fog"))]
#[test]
fn update_follows_the_world_without_rebuilding_pipelines() {
    use sfumato::effects::fog::{Fog, FogLight};
    use sfumato::effects::glow::Glow;
    let ctx = ctx();
    let mut world = World::new();
    let probe = world.spawn(NoiseProbe::ALU).id();
    let glow = world.spawn(Glow::NATURAL).id();
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    let labels = |s: &Scene| s.nodes().iter().map(|n| n.label()).collect::<Vec<_>>();
    assert_eq!(labels(&scene), ["noise_probe", "glow"]);
    let target = Offscreen::new(&ctx.device, 24, 16, wgpu::TextureFormat::Rgba16Float, false);
    frame(&ctx, &mut scene, &target).unwrap();
    let before = target.read(&ctx.device, &ctx.queue).unwrap();
    let pipelines = scene.stats().pipelines;
    assert!(pipelines >= 2, "{pipelines}");

    // values change: the same nodes get them, nothing compiles again, the image changes
    world.get_mut::<Glow>(glow).unwrap().intensity = 0.5;
    world.get_mut::<NoiseProbe>(probe).unwrap().scale = [2.0, 3.0];
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert_eq!(
        scene.node_mut::<Glow>(glow).unwrap().params().intensity,
        0.5
    );
    assert_eq!(
        scene.node_mut::<NoiseProbe>(probe).unwrap().params().scale,
        [2.0, 3.0]
    );
    frame(&ctx, &mut scene, &target).unwrap();
    assert_eq!(scene.stats().pipelines, pipelines);
    assert_ne!(target.read(&ctx.device, &ctx.queue).unwrap(), before);

    // fog appears on the glow entity, lit by the lights the world holds at each update
    world.entity_mut(glow).insert(Fog::INTEGRATED);
    world.spawn(FogLight::default());
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert_eq!(labels(&scene), ["noise_probe", "fog", "glow"]);
    assert_eq!(scene.node_mut::<Fog>(glow).unwrap().lights().len(), 1);
    world.spawn(FogLight::default());
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert_eq!(scene.node_mut::<Fog>(glow).unwrap().lights().len(), 2);

    // a noise request appears and goes: the volume follows it
    assert!(scene.noise_volume().is_none());
    *world.get_mut::<Fog>(glow).unwrap() = Fog::MARCHED;
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert!(scene.noise_volume().is_some());
    *world.get_mut::<Fog>(glow).unwrap() = Fog::INTEGRATED;
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert!(scene.noise_volume().is_none());

    // an invalid value is a typed error and the node keeps its parameters
    world.get_mut::<Glow>(glow).unwrap().intensity = f32::NAN;
    assert!(matches!(
        scene.update(&mut world, &ctx.device, &ctx.queue),
        Err(Error::InvalidParameter { .. })
    ));
    assert_eq!(
        scene.node_mut::<Glow>(glow).unwrap().params().intensity,
        0.5
    );

    // effects removed: their nodes go
    world.entity_mut(glow).remove::<(Glow, Fog)>();
    world.get_mut::<NoiseProbe>(probe).unwrap().scale = [1.0, 1.0];
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert_eq!(labels(&scene), ["noise_probe"]);
}

/// A color texture that does not match what the host declares is a typed error up front.
#[test]
fn frame_targets_check_the_host_texture() {
    let ctx = ctx();
    let t = Offscreen::new(&ctx.device, 8, 6, wgpu::TextureFormat::Rgba16Float, false);
    let wrong_format = FrameTargets::new(&t.color_view, wgpu::TextureFormat::Rgba32Float, 8, 6);
    assert!(matches!(
        wrong_format,
        Err(Error::InvalidTarget {
            target: "color",
            ..
        })
    ));
    let wrong_size = FrameTargets::new(&t.color_view, t.color.format(), 8, 5);
    assert!(matches!(
        wrong_size,
        Err(Error::InvalidTarget {
            target: "color",
            ..
        })
    ));
    let no_storage = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: 8,
            height: 6,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let v = no_storage.create_view(&Default::default());
    assert!(matches!(
        FrameTargets::new(&v, wgpu::TextureFormat::Rgba16Float, 8, 6),
        Err(Error::InvalidTarget {
            target: "color",
            ..
        })
    ));
    assert!(FrameTargets::new(&t.color_view, t.color.format(), 8, 6).is_ok());
}

/// A producer of [`Slot::EnvironmentCubemap`] that makes its cubemap only when consumed, and a
/// consumer that records the environment it was prepared and encoded with.
mod handoff {
    use std::sync::{Arc, Mutex};

    use sfumato::node::PrepareContext;
    use sfumato::{EffectNode, FrameTargets, NodeStats, Result, Slot};

    #[derive(Default)]
    pub struct Log {
        pub producer_consumed: Vec<Slot>,
        pub made: usize,
        pub prepared_with: Option<Option<wgpu::Texture>>,
        pub encoded_with: Option<Option<wgpu::Texture>>,
    }

    pub struct Producer {
        pub log: Arc<Mutex<Log>>,
        pub wanted: bool,
        pub cube: Option<(wgpu::Texture, wgpu::TextureView)>,
    }

    impl EffectNode for Producer {
        fn label(&self) -> &'static str {
            "producer"
        }
        fn inputs(&self) -> &'static [Slot] {
            &[Slot::HdrColor]
        }
        fn outputs(&self) -> &'static [Slot] {
            &[Slot::EnvironmentCubemap]
        }
        fn set_consumed(&mut self, slots: &[Slot]) {
            self.wanted = slots.contains(&Slot::EnvironmentCubemap);
            self.log.lock().unwrap().producer_consumed = slots.to_vec();
        }
        fn prepare(&mut self, cx: &mut PrepareContext<'_>, _: &FrameTargets<'_>) -> Result<()> {
            if self.wanted && self.cube.is_none() {
                let t = cx.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("test cube"),
                    size: wgpu::Extent3d {
                        width: 1,
                        height: 1,
                        depth_or_array_layers: 6,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba16Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                });
                let v = t.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::Cube),
                    ..Default::default()
                });
                self.cube = Some((t, v));
                self.log.lock().unwrap().made += 1;
            }
            Ok(())
        }
        fn encode(&mut self, _: &mut wgpu::CommandEncoder, _: &FrameTargets<'_>) -> Result<()> {
            Ok(())
        }
        fn stats(&self) -> NodeStats {
            NodeStats::default()
        }
        fn output(&self, slot: Slot) -> Option<wgpu::TextureView> {
            (slot == Slot::EnvironmentCubemap)
                .then(|| self.cube.as_ref().map(|(_, v)| v.clone()))
                .flatten()
        }
    }

    pub struct Consumer {
        pub log: Arc<Mutex<Log>>,
    }

    impl EffectNode for Consumer {
        fn label(&self) -> &'static str {
            "consumer"
        }
        fn inputs(&self) -> &'static [Slot] {
            &[Slot::HdrColor, Slot::EnvironmentCubemap]
        }
        fn outputs(&self) -> &'static [Slot] {
            &[Slot::HdrColor]
        }
        fn prepare(&mut self, _: &mut PrepareContext<'_>, t: &FrameTargets<'_>) -> Result<()> {
            self.log.lock().unwrap().prepared_with =
                Some(t.environment().map(|v| v.texture().clone()));
            Ok(())
        }
        fn encode(&mut self, _: &mut wgpu::CommandEncoder, t: &FrameTargets<'_>) -> Result<()> {
            self.log.lock().unwrap().encoded_with =
                Some(t.environment().map(|v| v.texture().clone()));
            Ok(())
        }
        fn stats(&self) -> NodeStats {
            NodeStats::default()
        }
    }
}

#[test]
fn a_produced_environment_reaches_later_consumers_and_is_made_only_when_consumed() {
    use handoff::{Consumer, Log, Producer};
    use std::sync::{Arc, Mutex};
    let ctx = ctx();
    let target = Offscreen::new(&ctx.device, 4, 4, wgpu::TextureFormat::Rgba16Float, false);
    let mut composer = sfumato::shader::ShaderComposer::new().unwrap();
    let view = View::default();
    let run = |nodes: &mut [Box<dyn sfumato::EffectNode>],
               composer: &mut sfumato::shader::ShaderComposer,
               host: Option<&wgpu::TextureView>| {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let mut cx = sfumato::node::PrepareContext {
            device: &ctx.device,
            queue: &ctx.queue,
            composer,
            view: &view,
        };
        let t = target.targets().unwrap();
        let t = match host {
            Some(h) => t.with_environment(h),
            None => t,
        };
        sfumato::node::run_nodes(nodes, &mut cx, &mut enc, &t).unwrap();
        ctx.queue.submit([enc.finish()]);
    };
    let producer = |log: &Arc<Mutex<Log>>| -> Box<dyn sfumato::EffectNode> {
        Box::new(Producer {
            log: log.clone(),
            wanted: false,
            cube: None,
        })
    };

    // no consumer: the producer hears nobody reads the cubemap and makes none
    let log = Arc::new(Mutex::new(Log::default()));
    run(&mut [producer(&log)], &mut composer, None);
    assert_eq!(log.lock().unwrap().made, 0);
    assert_eq!(
        log.lock().unwrap().producer_consumed,
        vec![sfumato::Slot::HdrColor]
    );

    // producer then consumer: the consumer is prepared and encoded with the producer's cubemap,
    // made once over two frames
    let log = Arc::new(Mutex::new(Log::default()));
    let mut nodes = [
        producer(&log),
        Box::new(Consumer { log: log.clone() }) as Box<_>,
    ];
    run(&mut nodes, &mut composer, None);
    run(&mut nodes, &mut composer, None);
    {
        let l = log.lock().unwrap();
        assert_eq!(l.made, 1);
        assert!(l
            .producer_consumed
            .contains(&sfumato::Slot::EnvironmentCubemap));
        let prepared = l
            .prepared_with
            .clone()
            .unwrap()
            .expect("environment handed on");
        assert_eq!(Some(&prepared), l.encoded_with.clone().unwrap().as_ref());
    }
    let made = nodes[0].output(sfumato::Slot::EnvironmentCubemap).unwrap();
    assert_eq!(
        log.lock().unwrap().prepared_with.clone().unwrap().as_ref(),
        Some(made.texture())
    );

    // the host's cubemap alone reaches the consumer; a consumer before the producer keeps it
    let host_tex = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host cube"),
        size: wgpu::Extent3d {
            width: 2,
            height: 2,
            depth_or_array_layers: 6,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let host_view = host_tex.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    let log = Arc::new(Mutex::new(Log::default()));
    let mut nodes = [
        Box::new(Consumer { log: log.clone() }) as Box<_>,
        producer(&log),
    ];
    run(&mut nodes, &mut composer, Some(&host_view));
    let l = log.lock().unwrap();
    assert_eq!(l.prepared_with.clone().unwrap().as_ref(), Some(&host_tex));
    assert_eq!(l.encoded_with.clone().unwrap().as_ref(), Some(&host_tex));
    assert_eq!(
        l.made, 1,
        "the consumer reads it, so the producer makes it for later nodes"
    );
}
