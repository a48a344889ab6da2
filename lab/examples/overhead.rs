//! Where GPU time goes outside the shaders: the fixed cost of a compute pass, the effect of
//! per-pass timestamps, and of re-uploading the input before each frame. Prints a CSV:
//! `case,scope,gpu_ms_median,gpu_ms_p90` (node-level scopes are encoder timestamps around
//! the whole case; pass-level scopes are compute-pass timestamp writes).
//!
//! Then fog rows: Classic and Integrated, the march with 1 and 4 lights and a 128³ instead of
//! the default 64³ volume (the measurement probes that split the march and the composite
//! were removed after `85532a6`; their figures are in BENCHMARKS.md). Last, the bloom's node
//! time (per-dispatch timestamps inside its pass were a measurement hatch of the product,
//! removed after `85532a6`; those figures are in BENCHMARKS.md too).
//!
//! Each case runs with and without the [`ClockWarmer`] load in front of every frame (`warm` /
//! `cold`): a GPU that idles between frames drops its clock.
//!
//! `cargo run --release --example overhead -- [--size WxH] [--effects glow,fog] [--quick]`
//! (default 1920×1080, both effects). `--quick` runs only the bloom rows that choose its
//! default ([`QUICK_GLOW`]: node time and the steady-state cost per node) and
//! the two copy rows of the bandwidth floor, for a device lease with little time left.

mod support;

use std::collections::BTreeMap;

use glam::DVec3;
use sfumato::effects::fog::{Fog, FogNode};
use sfumato::effects::glow::{Glow, GlowNode};
use sfumato::node::{compute_pass, run_nodes, EffectNode, FrameTargets, PrepareContext};
use sfumato::noise::{NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::{ShaderComposer, ShaderDef, ShaderDefs};
use sfumato::View;
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::fog::synthetic::{street_lights, write_depth, Projection, SyntheticFrame};
use sfumato_lab::glow::bench_scene;
use sfumato_lab::harness::{ClockWarmer, GpuTimer, Offscreen, TimingStats};

/// `k` encodes of one node in one frame under its one node scope: the steady-state cost of a
/// node is that scope's time / `k` (consecutive encodes are ordered through the color each reads
/// and writes, as a frame orders the node after what rendered its input), free of the fixed
/// cost of the scope's own timestamps and the frame's first dependency.
struct Repeat<N> {
    inner: N,
    k: u32,
}

impl<N: EffectNode> EffectNode for Repeat<N> {
    fn label(&self) -> &'static str {
        self.inner.label()
    }

    fn inputs(&self) -> &'static [sfumato::Slot] {
        self.inner.inputs()
    }

    fn outputs(&self) -> &'static [sfumato::Slot] {
        self.inner.outputs()
    }

    fn prepare(
        &mut self,
        cx: &mut PrepareContext<'_>,
        targets: &FrameTargets<'_>,
    ) -> sfumato::Result<()> {
        self.inner.prepare(cx, targets)
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> sfumato::Result<()> {
        for _ in 0..self.k {
            self.inner.encode(encoder, targets)?;
        }
        Ok(())
    }

    fn stats(&self) -> sfumato::NodeStats {
        self.inner.stats()
    }
}

/// Each scope's time / `k` (the steady-state rows: `k` encodes under one scope).
fn per_node(stats: &BTreeMap<String, TimingStats>, k: u32) -> BTreeMap<String, TimingStats> {
    stats
        .iter()
        .map(|(scope, s)| {
            let d = f64::from(k);
            (
                scope.clone(),
                TimingStats {
                    median_ms: s.median_ms / d,
                    p90_ms: s.p90_ms / d,
                    frames: s.frames,
                },
            )
        })
        .collect()
}

const FRAMES: u32 = 60;
const WARMUP: u32 = 10;

/// The targets and view of the node cases: each frame restores the input from `pristine` with a
/// GPU copy (no CPU upload that would idle the GPU between frames).
struct Rig<'a> {
    ctx: &'a HeadlessContext,
    pristine: &'a Offscreen,
    target: &'a Offscreen,
    view: &'a View,
}

type Warm<'w> = dyn FnMut(bool, bool, &mut wgpu::CommandEncoder) -> sfumato_lab::Result<()> + 'w;

impl Rig<'_> {
    /// Times `nodes` over WARMUP + FRAMES pipelined frames (the clock warmer's load before each
    /// frame when `hot`; per-pass timestamps when `per_pass`).
    fn time(
        &self,
        composer: &mut ShaderComposer,
        nodes: &mut [Box<dyn EffectNode>],
        warm: &mut Warm<'_>,
        hot: bool,
        per_pass: bool,
    ) -> sfumato_lab::Result<BTreeMap<String, TimingStats>> {
        let ctx = self.ctx;
        let mut timer = GpuTimer::new(&ctx.device)?;
        for i in 0..WARMUP + FRAMES {
            timer.set_recording(i >= WARMUP);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            enc.copy_texture_to_texture(
                self.pristine.color.as_image_copy(),
                self.target.color.as_image_copy(),
                self.pristine.color.size(),
            );
            warm(hot, i == 0, &mut enc)?;
            {
                let t: FrameTargets<'_> = self
                    .target
                    .targets()?
                    .with_profiler(timer.profiler())
                    .with_pass_timing(per_pass);
                let mut cx = PrepareContext {
                    device: &ctx.device,
                    queue: &ctx.queue,
                    composer,
                    view: self.view,
                };
                run_nodes(nodes, &mut cx, &mut enc, &t)?;
            }
            timer.resolve(&mut enc);
            let index = ctx.queue.submit([enc.finish()]);
            timer.end_frame_pipelined(&ctx.device, &ctx.queue, Some(index))?;
        }
        timer.flush(&ctx.device, &ctx.queue)?;
        Ok(timer.stats())
    }
}

/// The bloom rows `--quick` times: the default.
const QUICK_GLOW: [&str; 1] = ["natural"];

fn main() -> sfumato_lab::Result<()> {
    let args = support::args::parse("usage: overhead [--size WxH] [--effects glow,fog] [--quick]");
    let quick = args.quick;
    // `--quick`: only the rows of a QUICK_GLOW variant
    let keep = |kind: &str| !quick || QUICK_GLOW.contains(&kind);
    // `--effects`: the node sections to run (default both)
    let want = |e: &str| {
        args.effects
            .as_ref()
            .is_none_or(|v| v.iter().any(|x| x == e))
    };
    let (w, h) = args.size.unwrap_or((1920, 1080));
    let ctx = HeadlessContext::new()?;
    eprintln!("overhead: {} at {w}x{h}", ctx.adapter_line());
    let mut composer = ShaderComposer::new()?;
    println!("case,scope,gpu_ms_median,gpu_ms_p90");
    let print = |case: &str, stats: &BTreeMap<String, TimingStats>| {
        for (k, s) in stats {
            println!("{case},{k},{:.5},{:.5}", s.median_ms, s.p90_ms);
        }
    };

    // 1. empty passes: 1 and 12 in a row, with and without per-pass timestamps
    let module = composer.create_module(
        &ctx.device,
        "wgsl/harness/empty.wgsl",
        include_str!("../wgsl/harness/empty.wgsl"),
        &Default::default(),
    )?;
    let pipe = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("empty"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
    let sink = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 256,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipe.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: sink.as_entire_binding(),
        }],
    });
    let dep_pipe = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("dependent"),
            layout: None,
            module: &module,
            entry_point: Some("dependent"),
            compilation_options: Default::default(),
            cache: None,
        });
    let dep_sink = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 2048 * 4,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let dep_bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &dep_pipe.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: dep_sink.as_entire_binding(),
        }],
    });
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, true);
    let mut warmer = ClockWarmer::new(&ctx)?;
    match &warmer {
        Some(w) => eprintln!(
            "overhead: clock warmer {} FMA rounds per thread (~{} ms)",
            w.iterations(),
            ClockWarmer::TARGET_MS
        ),
        None => eprintln!("overhead: no clock warmer on this adapter"),
    }
    // the warmer load before a frame, with its pre-roll before the first frame of a series
    let mut warm =
        |on: bool, first: bool, enc: &mut wgpu::CommandEncoder| -> sfumato_lab::Result<()> {
            match (&mut warmer, on) {
                (Some(wm), true) => {
                    if first {
                        wm.encode_preroll(&ctx.device, enc, &target)?;
                    }
                    wm.encode(&ctx.device, enc, &target)
                }
                _ => Ok(()),
            }
        };
    // kind: "empty" (independent 1-workgroup passes), "chain" (dependent 32-workgroup
    // dispatches, one pass each), "chain1" (the same dispatches inside one compute pass)
    for (kind, n, per_pass, hot) in [
        ("empty", 1, true, false),
        ("empty", 12, true, false),
        ("empty", 12, false, false),
        ("empty", 1, true, true),
        ("empty", 12, true, true),
        ("empty", 12, false, true),
        ("chain", 12, false, true),
        ("chain", 12, true, true),
        ("chain1", 12, false, true),
    ]
    .into_iter()
    .filter(|_| !quick)
    {
        let mut timer = GpuTimer::new(&ctx.device)?;
        for i in 0..WARMUP + FRAMES {
            timer.set_recording(i >= WARMUP);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            warm(hot, i == 0, &mut enc)?;
            {
                let t = target
                    .targets()?
                    .with_profiler(timer.profiler())
                    .with_pass_timing(per_pass);
                let q = timer.profiler().begin_query("all", &mut enc);
                let t = t.with_parent_scope(&q);
                match kind {
                    "chain1" => compute_pass(&mut enc, &t, "p00", |pass| {
                        pass.set_pipeline(&dep_pipe);
                        pass.set_bind_group(0, &dep_bg, &[]);
                        for _ in 0..n {
                            pass.dispatch_workgroups(32, 1, 1);
                        }
                    }),
                    _ => {
                        for p in 0..n {
                            let chain = kind == "chain";
                            compute_pass(&mut enc, &t, &format!("p{p:02}"), |pass| {
                                if chain {
                                    pass.set_pipeline(&dep_pipe);
                                    pass.set_bind_group(0, &dep_bg, &[]);
                                    pass.dispatch_workgroups(32, 1, 1);
                                } else {
                                    pass.set_pipeline(&pipe);
                                    pass.set_bind_group(0, &bg, &[]);
                                    pass.dispatch_workgroups(1, 1, 1);
                                }
                            });
                        }
                    }
                }
                timer.profiler().end_query(&mut enc, q);
            }
            timer.resolve(&mut enc);
            let index = ctx.queue.submit([enc.finish()]);
            timer.end_frame_pipelined(&ctx.device, &ctx.queue, Some(index))?;
        }
        timer.flush(&ctx.device, &ctx.queue)?;
        let stats: BTreeMap<_, _> = timer
            .stats()
            .into_iter()
            .filter(|(k, _)| k == "all" || k.ends_with("p00") || k.ends_with("p11"))
            .collect();
        print(
            &format!("{kind}_x{n}_perpass_{per_pass}_warm_{hot}"),
            &stats,
        );
    }

    // 1b. what bounds a full-screen pass: the same rgba16f copy with other workgroup shapes and
    // pixels per invocation (8x8, 1 px is what the nodes use), and a transfer copy
    // `rw` rows: one read_write texture loaded and stored in place (the in-place composite's
    // traffic), where the device has read_write Rgba16Float storage
    let copy_dst = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, false);
    for (wx, wy, px, rw) in [
        (8u32, 8u32, 1u32, false),
        (16, 16, 1, false),
        (32, 8, 1, false),
        (8, 8, 2, false),
        (16, 16, 2, false),
        (8, 8, 4, false),
        (16, 16, 1, true),
        (16, 16, 2, true),
        (8, 8, 4, true),
    ]
    .into_iter()
    // `--quick`: 8×8 workgroups, 1 px (the nodes' shape) and 4 px (the bandwidth floor the
    // bloom rows are read against) an invocation
    .filter(|&(wx, _, px, rw)| !quick || (wx == 8 && px != 2 && !rw))
    {
        if rw && !copy_dst.read_write {
            eprintln!("overhead: no read_write Rgba16Float storage, rw copy rows skipped");
            continue;
        }
        let mut defs: ShaderDefs = [
            ("WG_X", ShaderDef::UInt(wx)),
            ("WG_Y", ShaderDef::UInt(wy)),
            ("PX", ShaderDef::UInt(px)),
        ]
        .into_iter()
        .collect();
        if rw {
            defs.insert("RW", ShaderDef::Bool(true));
        }
        let pipe = composer.compute_pipeline(
            &ctx.device,
            "wgsl/harness/copy_variants.wgsl",
            include_str!("../wgsl/harness/copy_variants.wgsl"),
            &defs,
            "copy variant",
        )?;
        let copy_bind = |src: &wgpu::TextureView, dst: &wgpu::TextureView| {
            let entries = [
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(dst),
                },
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(src),
                },
            ];
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &pipe.get_bind_group_layout(0),
                entries: if rw { &entries[..1] } else { &entries },
            })
        };
        let bg = copy_bind(&target.color_view, &copy_dst.color_view);
        // the copy back (for the steady-state rows: 20 copies ping-ponging, each reading what
        // the one before wrote)
        let bg_back = copy_bind(&copy_dst.color_view, &target.color_view);
        let groups = [w.div_ceil(wx * px).max(1), h.div_ceil(wy * px).max(1)];
        let reps: &[u32] = if (wx, wy, px, rw) == (8, 8, 4, false) {
            &[1, 20]
        } else {
            &[1]
        };
        for &k in reps {
            let mut timer = GpuTimer::new(&ctx.device)?;
            for i in 0..WARMUP + FRAMES {
                timer.set_recording(i >= WARMUP);
                let mut enc = ctx.device.create_command_encoder(&Default::default());
                warm(true, i == 0, &mut enc)?;
                {
                    // scopes as the node rows have them: `node` (encoder timestamps) around
                    // `node/copy` (the pass's own; k > 1: none)
                    let t = copy_dst
                        .targets()?
                        .with_profiler(timer.profiler())
                        .with_pass_timing(k == 1);
                    let q = timer.profiler().begin_query("node", &mut enc);
                    for r in 0..k {
                        compute_pass(&mut enc, &t.with_parent_scope(&q), "copy", |pass| {
                            pass.set_pipeline(&pipe);
                            pass.set_bind_group(0, if r % 2 == 0 { &bg } else { &bg_back }, &[]);
                            pass.dispatch_workgroups(groups[0], groups[1], 1);
                        });
                    }
                    timer.profiler().end_query(&mut enc, q);
                }
                timer.resolve(&mut enc);
                let index = ctx.queue.submit([enc.finish()]);
                timer.end_frame_pipelined(&ctx.device, &ctx.queue, Some(index))?;
            }
            timer.flush(&ctx.device, &ctx.queue)?;
            let rw_tag = if rw { "rw_" } else { "" };
            if k == 1 {
                print(&format!("copy_{rw_tag}wg{wx}x{wy}_px{px}"), &timer.stats());
            } else {
                print(
                    &format!("copy_wg{wx}x{wy}_px{px}_x{k}_per_node"),
                    &per_node(&timer.stats(), k),
                );
            }
        }
    }

    // 1c. what a dependency between dispatches costs through textures: 12 dispatches of one
    // pass at a mid-chain size (240x135) and a level-1 size (960x540), ping-ponging two
    // textures read as sampled textures (a layout transition before each) or as read-only
    // storage textures (none), against 12 independent ones (one source, 12 destinations)
    for [tw, th] in [[240u32, 135u32], [960, 540]]
        .into_iter()
        .filter(|_| !quick)
    {
        let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
        let views: Vec<wgpu::TextureView> = (0..13)
            .map(|_| {
                ctx.device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some("pingpong"),
                        size: wgpu::Extent3d {
                            width: tw,
                            height: th,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: wgpu::TextureFormat::Rgba16Float,
                        usage,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
            })
            .collect();
        for kind in ["indep", "sampled", "storage"] {
            let mut defs = ShaderDefs::new();
            if kind == "storage" {
                defs.insert("READ_STORAGE", ShaderDef::Bool(true));
            }
            let pipe = composer.compute_pipeline(
                &ctx.device,
                "wgsl/harness/pingpong.wgsl",
                include_str!("../wgsl/harness/pingpong.wgsl"),
                &defs,
                "pingpong",
            )?;
            let bind = |a: &wgpu::TextureView, b: &wgpu::TextureView| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: None,
                    layout: &pipe.get_bind_group_layout(0),
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(a),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(b),
                        },
                    ],
                })
            };
            // first a dispatch from the target (ordered after the clock warmer, which binds
            // it), then the 12 measured ones
            let binds: Vec<wgpu::BindGroup> = std::iter::once(bind(&target.color_view, &views[0]))
                .chain((0..12).map(|i| match kind {
                    "indep" => bind(&views[0], &views[i + 1]),
                    _ => bind(&views[i % 2], &views[1 - i % 2]),
                }))
                .collect();
            let mut timer = GpuTimer::new(&ctx.device)?;
            for i in 0..WARMUP + FRAMES {
                timer.set_recording(i >= WARMUP);
                let mut enc = ctx.device.create_command_encoder(&Default::default());
                warm(true, i == 0, &mut enc)?;
                {
                    let t = target
                        .targets()?
                        .with_profiler(timer.profiler())
                        .with_pass_timing(true);
                    compute_pass(&mut enc, &t, "all", |pass| {
                        pass.set_pipeline(&pipe);
                        for b in &binds {
                            pass.set_bind_group(0, b, &[]);
                            pass.dispatch_workgroups(tw.div_ceil(16), th.div_ceil(16), 1);
                        }
                    });
                }
                timer.resolve(&mut enc);
                let index = ctx.queue.submit([enc.finish()]);
                timer.end_frame_pipelined(&ctx.device, &ctx.queue, Some(index))?;
            }
            timer.flush(&ctx.device, &ctx.queue)?;
            print(&format!("tex12_{kind}_{tw}x{th}"), &timer.stats());
        }
    }

    // 2. glow default and fog integrated: per-pass timing on/off, clock warmer on/off (the scene
    // is uploaded before every frame)
    let scene = bench_scene(w, h);
    let pristine = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, false);
    let mut frame = SyntheticFrame::street(w, h, DVec3::ZERO, Projection::Standard);
    frame.view.time = 0.0;
    write_depth(&ctx, &mut composer, &target, &frame.depth)?;
    // every node case: the input restored from `pristine` into `target` before each frame
    let rig = Rig {
        ctx: &ctx,
        pristine: &pristine,
        target: &target,
        view: &frame.view,
    };
    let cases: [(&str, bool, bool); 4] = [
        ("perpass_warm", true, true),
        ("nodeonly_warm", false, true),
        ("perpass_cold", true, false),
        ("nodeonly_cold", false, false),
    ];
    for effect in ["glow", "fog"] {
        if !want(effect) || quick {
            continue;
        }
        for (name, per_pass, hot) in cases {
            let mut nodes: Vec<Box<dyn EffectNode>> = match effect {
                "glow" => vec![Box::new(GlowNode::new(Glow::NATURAL)?)],
                _ => vec![Box::new(FogNode::new(
                    Fog::INTEGRATED,
                    &street_lights(4, DVec3::ZERO),
                    None,
                )?)],
            };
            let input = if effect == "glow" {
                &scene
            } else {
                &frame.color
            };
            // the input lives in `pristine`; each frame restores it with a GPU copy (no CPU
            // upload that would idle the GPU between frames)
            pristine.upload(&ctx.queue, input);
            let stats = rig.time(&mut composer, &mut nodes, &mut warm, hot, per_pass)?;
            print(&format!("{effect}_{name}"), &stats);
        }
    }

    // 3. fog rows (in place, warm, per-pass timestamps on; row = node scope, `fog/<tier>` =
    // the pass): Classic and Integrated, the march's noise volume size
    pristine.upload(&ctx.queue, &frame.color);
    let v = Fog::MARCHED.volume;
    let v128 = NoiseVolumeDesc { size: 128, ..v };
    let classic = Fog {
        tier: sfumato::effects::fog::FogTier::Classic,
        ..Fog::INTEGRATED
    };
    let m128 = Fog {
        volume: v128,
        ..Fog::MARCHED
    };
    let rows: Vec<(&str, Fog, usize)> = vec![
        ("classic_l4", classic, 4),
        ("integrated_l4", Fog::INTEGRATED, 4),
        ("integrated_l1", Fog::INTEGRATED, 1),
        ("march_l4", Fog::MARCHED, 4),
        ("march_l4_vol128", m128, 4),
        ("march_l1", Fog::MARCHED, 1),
    ];
    for (name, fog, lights) in rows.into_iter().filter(|_| want("fog") && !quick) {
        let volume = match fog.volume_request() {
            Some(desc) => Some(std::sync::Arc::new(NoiseVolume::new(
                &ctx.device,
                &ctx.queue,
                &mut composer,
                desc,
            )?)),
            None => None,
        };
        let node = FogNode::new(fog, &street_lights(lights, DVec3::ZERO), volume)?;
        let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
        let stats = rig.time(&mut composer, &mut nodes, &mut warm, true, true)?;
        print(name, &stats);
    }

    // 4. the bloom: node time (no per-pass timestamps) and each dispatch between its own
    // timestamps (serialised: their sum exceeds the node time), the default and other level
    // counts
    pristine.upload(&ctx.queue, &scene);
    let three = Glow {
        mips: 3,
        ..Glow::NATURAL
    };
    // the shortest chains (down1 and the composite; one level between them): what the
    // full-resolution passes and the scope cost without the small levels
    let one = Glow {
        mips: 1,
        ..Glow::NATURAL
    };
    let two = Glow {
        mips: 2,
        ..Glow::NATURAL
    };
    // (the rows of the fusions and per-pass variants that lost, `six*`, `mm512_*_bilinear*`,
    // `*_cb`, `*_fbs`, `*_tc*`, `*_unfused`: docs/bench/overhead_efece87.csv,
    // docs/bench/overhead_b11f584.csv and BENCHMARKS.md, measured at commits where they still
    // build, the last being 85532a6)
    // max_mip_dimension 512 (f = 4 at 1920×1080) with 4 or 6 levels (the default has 5)
    let m512 = |mips: u32| Glow {
        max_mip_dimension: Some(512),
        mips,
        ..Glow::NATURAL
    };
    let variants = [
        ("natural", Glow::NATURAL),
        ("mm512_m4", m512(4)),
        ("mm512_m6", m512(6)),
        ("mips1", one),
        ("mips2", two),
        ("mips3", three),
    ];
    for (kind, g) in variants
        .into_iter()
        .filter(|(kind, ..)| want("glow") && keep(kind))
    {
        let node = GlowNode::new(g)?;
        let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
        let stats = rig.time(&mut composer, &mut nodes, &mut warm, true, false)?;
        print(&format!("glow_{kind}_node"), &stats);
    }
    // 5. the steady-state cost per node: `k` encodes of one node under one node scope
    // (`Repeat`), its time / k against k = 1, for the default bloom and the fastest copy
    for (kind, g) in [("natural", Glow::NATURAL), ("mm512_m6", m512(6))]
        .into_iter()
        .filter(|(kind, ..)| want("glow") && keep(kind))
    {
        for k in [1u32, 20] {
            let node = GlowNode::new(g)?;
            let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(Repeat { inner: node, k })];
            let stats = rig.time(&mut composer, &mut nodes, &mut warm, true, false)?;
            print(&format!("glow_{kind}_x{k}_per_node"), &per_node(&stats, k));
        }
    }
    ctx.check_errors()
}
