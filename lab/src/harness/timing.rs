//! GPU timing with wgpu-profiler: warm-up frames, then median and p90 per scope.

use std::collections::BTreeMap;

use wgpu_profiler::{GpuProfiler, GpuProfilerSettings, GpuTimerQueryResult};

use crate::error::{Error, Result};
use crate::harness::metrics::median_p90;

/// Median and p90 of one scope over the timed frames, in milliseconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimingStats {
    /// Median GPU time (ms).
    pub median_ms: f64,
    /// 90th percentile GPU time (ms).
    pub p90_ms: f64,
    /// Frames that contributed.
    pub frames: usize,
}

/// Collects GPU scope times over many frames. Scope names are `/`-joined paths
/// (`node` and `node/pass`).
pub struct GpuTimer {
    profiler: GpuProfiler,
    samples: BTreeMap<String, Vec<f64>>,
    recording: bool,
    /// Recording flag of each ended frame whose results are not processed yet (in order).
    pending: std::collections::VecDeque<bool>,
    previous: Option<wgpu::SubmissionIndex>,
}

fn flatten(prefix: &str, results: &[GpuTimerQueryResult], out: &mut BTreeMap<String, Vec<f64>>) {
    for r in results {
        let name = if prefix.is_empty() {
            r.label.clone()
        } else {
            format!("{prefix}/{}", r.label)
        };
        if let Some(t) = &r.time {
            out.entry(name.clone())
                .or_default()
                .push((t.end - t.start) * 1e3);
        }
        flatten(&name, &r.nested_queries, out);
    }
}

impl GpuTimer {
    /// Creates a profiler on `device` (timer queries need `TIMESTAMP_QUERY`; without it every
    /// scope reports nothing).
    ///
    /// # Errors
    /// [`Error::Profiler`] if wgpu-profiler rejects the settings.
    pub fn new(device: &wgpu::Device) -> Result<Self> {
        let profiler = GpuProfiler::new(
            device,
            GpuProfilerSettings {
                enable_timer_queries: true,
                enable_debug_groups: true,
                max_num_pending_frames: 4,
            },
        )
        .map_err(|e| Error::Profiler(e.to_string()))?;
        Ok(Self {
            profiler,
            samples: BTreeMap::new(),
            recording: true,
            pending: std::collections::VecDeque::new(),
            previous: None,
        })
    }

    /// The profiler, to pass in [`sfumato::FrameTargets::with_profiler`].
    pub fn profiler(&self) -> &GpuProfiler {
        &self.profiler
    }

    /// Whether results of finished frames are kept (false during warm-up).
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    /// Resolves this frame's queries into `encoder` (call before `finish`).
    pub fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.profiler.resolve_queries(encoder);
    }

    /// Ends the frame after its submission, waits for the GPU and collects the finished results.
    ///
    /// # Errors
    /// [`Error::Profiler`] if the profiler's frame bookkeeping fails, [`Error::Readback`] on
    /// device poll failure.
    pub fn end_frame(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<()> {
        self.end_frame_pipelined(device, queue, None)?;
        self.flush(device, queue)
    }

    /// Ends the frame whose submission is `submitted` without draining the GPU: waits only for
    /// the previous frame, so one frame is always queued and the GPU never idles between frames
    /// (an idle GPU drops its clocks, and a per-frame drain measured the glow chain up to 4×
    /// slower than in a pipelined Bevy app on the same card). Call [`GpuTimer::flush`] at the end.
    ///
    /// # Errors
    /// As [`GpuTimer::end_frame`].
    pub fn end_frame_pipelined(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        submitted: Option<wgpu::SubmissionIndex>,
    ) -> Result<()> {
        self.profiler
            .end_frame()
            .map_err(|e| Error::Profiler(e.to_string()))?;
        self.pending.push_back(self.recording);
        if let Some(prev) = self.previous.take() {
            device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(prev),
                    timeout: None,
                })
                .map_err(|e| Error::Readback(e.to_string()))?;
        }
        self.previous = submitted;
        self.collect(queue);
        Ok(())
    }

    /// Waits for all submitted work and collects every remaining result.
    ///
    /// # Errors
    /// [`Error::Readback`] on device poll failure.
    pub fn flush(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<()> {
        crate::context::wait_idle(device)?;
        self.previous = None;
        self.collect(queue);
        Ok(())
    }

    fn collect(&mut self, queue: &wgpu::Queue) {
        while let Some(results) = self
            .profiler
            .process_finished_frame(queue.get_timestamp_period())
        {
            if self.pending.pop_front().unwrap_or(false) {
                flatten("", &results, &mut self.samples);
            }
        }
    }

    /// Forgets all collected samples.
    pub fn clear(&mut self) {
        self.samples.clear();
    }

    /// Statistics per scope path.
    pub fn stats(&self) -> BTreeMap<String, TimingStats> {
        self.samples
            .iter()
            .map(|(k, v)| {
                let (median_ms, p90_ms) = median_p90(v);
                (
                    k.clone(),
                    TimingStats {
                        median_ms,
                        p90_ms,
                        frames: v.len(),
                    },
                )
            })
            .collect()
    }
}

/// Times a node the way published rows need: `warmup` untimed frames, then `frames` frames with
/// node-level scopes only (per-pass timestamps serialise the GPU at every pass boundary and
/// inflate chains of small passes), then a short detail run with every pass timed for the
/// per-pass breakdown. [`FrameTimer::stats`] merges both: node paths (no `/`) from the
/// node-level run, pass paths (`node/pass`) from the detail run.
pub struct FrameTimer {
    node: GpuTimer,
    pass: GpuTimer,
    warmup: u32,
    frames: u32,
    detail: u32,
    /// `None`: not created yet; `Some(None)`: off on this adapter.
    warmer: Option<Option<crate::harness::warm::ClockWarmer>>,
}

impl FrameTimer {
    /// Frames of the detail run (after 2 warm-up frames of its own): a third of `frames`, ≥ 5.
    pub fn new(device: &wgpu::Device, warmup: u32, frames: u32) -> Result<Self> {
        Ok(Self {
            node: GpuTimer::new(device)?,
            pass: GpuTimer::new(device)?,
            warmup,
            frames,
            detail: (frames / 3).max(5),
            warmer: None,
        })
    }

    /// Records the [`crate::harness::ClockWarmer`] load (on the first call also its pre-roll)
    /// into `encoder`, ordered before this
    /// frame's passes on `target` (call once per iteration, in the frame's own encoder just
    /// before the timed work, so the GPU goes from the load straight into the timed passes as it
    /// would from the rest of a game's frame). Does nothing on CPU adapters and on targets that
    /// are not `read_write`.
    ///
    /// # Errors
    /// Shader errors creating the warmer.
    pub fn keep_warm(
        &mut self,
        ctx: &crate::context::HeadlessContext,
        encoder: &mut wgpu::CommandEncoder,
        target: &crate::harness::Offscreen,
    ) -> Result<()> {
        let first = self.warmer.is_none();
        if first {
            self.warmer = Some(crate::harness::warm::ClockWarmer::new(ctx)?);
        }
        if let Some(Some(w)) = &mut self.warmer {
            if first {
                w.encode_preroll(&ctx.device, encoder, target)?;
            }
            w.encode(&ctx.device, encoder, target)?;
        }
        Ok(())
    }

    /// Total iterations to run (`i` in `0..total()`).
    pub fn total(&self) -> u32 {
        self.warmup + self.frames + 2 + self.detail
    }

    fn in_node_run(&self, i: u32) -> bool {
        i < self.warmup + self.frames
    }

    /// Attaches the profiler of iteration `i` (and its pass-timing mode) to `targets`.
    pub fn attach<'a>(
        &'a self,
        i: u32,
        targets: sfumato::node::FrameTargets<'a>,
    ) -> sfumato::node::FrameTargets<'a> {
        if self.in_node_run(i) {
            targets
                .with_profiler(self.node.profiler())
                .with_pass_timing(false)
        } else {
            targets
                .with_profiler(self.pass.profiler())
                .with_pass_timing(true)
        }
    }

    /// The profiler of iteration `i`, for scopes a caller opens itself.
    pub fn profiler(&self, i: u32) -> &GpuProfiler {
        if self.in_node_run(i) {
            self.node.profiler()
        } else {
            self.pass.profiler()
        }
    }

    /// Resolves iteration `i`'s queries into `encoder`, submits it and collects what finished
    /// (frames are pipelined: only the previous frame is waited for).
    ///
    /// # Errors
    /// As [`GpuTimer::end_frame`].
    pub fn submit(
        &mut self,
        i: u32,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut encoder: wgpu::CommandEncoder,
    ) -> Result<()> {
        let node_run = self.in_node_run(i);
        let timer = if node_run {
            &mut self.node
        } else {
            &mut self.pass
        };
        let recording = if node_run {
            i >= self.warmup
        } else {
            i >= self.warmup + self.frames + 2
        };
        timer.set_recording(recording);
        timer.resolve(&mut encoder);
        let index = queue.submit([encoder.finish()]);
        timer.end_frame_pipelined(device, queue, Some(index))
    }

    /// Waits for the GPU, collects what is left and returns [`FrameTimer::stats`].
    ///
    /// # Errors
    /// [`Error::Readback`] on device poll failure.
    pub fn finish(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<BTreeMap<String, TimingStats>> {
        self.node.flush(device, queue)?;
        self.pass.flush(device, queue)?;
        Ok(self.stats())
    }

    /// Node paths from the node-level run, pass paths from the detail run.
    pub fn stats(&self) -> BTreeMap<String, TimingStats> {
        let mut s: BTreeMap<String, TimingStats> = self
            .node
            .stats()
            .into_iter()
            .filter(|(k, _)| !k.contains('/'))
            .collect();
        s.extend(
            self.pass
                .stats()
                .into_iter()
                .filter(|(k, _)| k.contains('/')),
        );
        s
    }
}
