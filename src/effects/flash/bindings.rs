//! The flash node's bind group (one layout per pipeline key, derived from the shader), its key,
//! and the grow-only storage buffers it binds.

use super::node::missing;
use super::plan::FlashPipelineKey;
use crate::error::Result;
use crate::node::Slot;
use crate::noise::NoiseVolume;

/// A storage buffer that grows to the next power of two and never shrinks.
#[derive(Default)]
pub(super) struct Grow {
    pub buffer: Option<wgpu::Buffer>,
}

impl Grow {
    /// Makes room for `bytes`; true when a new buffer was created.
    pub fn ensure(&mut self, device: &wgpu::Device, label: &str, bytes: u64) -> bool {
        let need = bytes.max(16).next_power_of_two();
        if self.buffer.as_ref().is_some_and(|b| b.size() >= need) {
            return false;
        }
        self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: need,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }));
        true
    }

    pub fn size(&self) -> u64 {
        self.buffer.as_ref().map_or(0, |b| b.size())
    }
}

/// What one bind group binds.
#[derive(Clone, PartialEq)]
pub(super) struct BindKey {
    pub color: wgpu::TextureView,
    pub depth: wgpu::TextureView,
    pub key: FlashPipelineKey,
    pub generation: u64,
}

/// The node's resources a bind group may use.
pub(super) struct BindResources<'a> {
    pub uniform: &'a wgpu::Buffer,
    pub beams: &'a wgpu::Buffer,
    pub tiles: &'a wgpu::Buffer,
    pub indices: &'a wgpu::Buffer,
    /// The scratch copy of the color (copy path).
    pub scratch: Option<&'a wgpu::TextureView>,
    pub volume: Option<&'a NoiseVolume>,
}

/// The bind group of `k` for `pipe` (bindings as in `wgsl/flash/flash.wgsl`).
pub(super) fn bind_group(
    device: &wgpu::Device,
    pipe: &wgpu::ComputePipeline,
    k: &BindKey,
    r: &BindResources<'_>,
) -> Result<wgpu::BindGroup> {
    fn buf(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        }
    }
    let view = |binding, v| wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(v),
    };
    let mut entries = vec![
        buf(0, r.uniform),
        buf(1, r.beams),
        buf(2, r.tiles),
        buf(3, r.indices),
        view(4, &k.depth),
        view(5, &k.color),
    ];
    if !k.key.in_place {
        entries.push(view(6, r.scratch.ok_or(missing(Slot::HdrColor))?));
    }
    if k.key.noise_volume {
        let vol = r.volume.ok_or(missing(Slot::NoiseVolume))?;
        entries.push(view(7, vol.view()));
        entries.push(wgpu::BindGroupEntry {
            binding: 8,
            resource: wgpu::BindingResource::Sampler(vol.sampler()),
        });
    }
    crate::shader::with_error_scope(device, || {
        Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sfumato flash"),
            layout: &pipe.get_bind_group_layout(0),
            entries: &entries,
        }))
    })
}
