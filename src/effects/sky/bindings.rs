//! The sky node's own GPU resources (LUTs, the environment cubemap) and its bind groups: one
//! per kernel, with exactly the bindings of the kernel's automatic layout
//! ([`SkyPipelineKey::bindings`]).

use super::gpu::LUT_FORMAT;
use super::node::{missing, LABEL};
use super::plan::SkyPipelineKey;
use crate::error::{Error, Result};
use crate::node::Slot;
use crate::noise::NoiseVolume;

/// A node-owned 2D texture (a LUT) with its view.
pub(super) struct Lut {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

impl Lut {
    pub fn new(device: &wgpu::Device, label: &str, size: [u32; 2]) -> Self {
        let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
        let (texture, view) = crate::node::texture_2d(device, label, size, LUT_FORMAT, usage);
        Self { texture, view }
    }
    pub fn size(&self) -> [u32; 2] {
        [self.texture.width(), self.texture.height()]
    }
    pub fn bytes(&self) -> u64 {
        u64::from(self.texture.width()) * u64::from(self.texture.height()) * 8
    }
}

/// The three LUTs of the Atmospheric tier.
pub(super) struct Luts {
    pub transmittance: Lut,
    pub multiscattering: Lut,
    pub sky_view: Lut,
}

/// The environment cubemap: the texture, its `D2Array` storage view and its `Cube` view.
pub(super) struct Cube {
    pub texture: wgpu::Texture,
    pub storage: wgpu::TextureView,
    pub cube: wgpu::TextureView,
}

impl Cube {
    pub fn new(device: &wgpu::Device, size: u32) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sfumato sky environment cubemap"),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: 6,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: LUT_FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let storage = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("sfumato sky cubemap storage"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let cube = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("sfumato sky cubemap"),
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        });
        Self {
            texture,
            storage,
            cube,
        }
    }
    pub fn bytes(&self) -> u64 {
        u64::from(self.texture.width()).pow(2) * 6 * 8
    }
}

/// The host's views a screen kernel binds: colour, depth and (Classic with the host cubemap
/// background) the environment cubemap.
pub(super) type HostViews<'a> = (
    &'a wgpu::TextureView,
    &'a wgpu::TextureView,
    Option<&'a wgpu::TextureView>,
);

/// The node-owned resources a bind group may use.
pub(super) struct Resources<'a> {
    pub uniform: &'a wgpu::Buffer,
    pub sampler: &'a wgpu::Sampler,
    pub luts: Option<&'a Luts>,
    pub cube: Option<&'a Cube>,
    pub volume: Option<&'a NoiseVolume>,
}

/// The bind group of `key` over `r` (and the host's views for screen kernels).
pub(super) fn create_group(
    device: &wgpu::Device,
    pipe: &wgpu::ComputePipeline,
    key: &SkyPipelineKey,
    r: &Resources<'_>,
    host: Option<HostViews<'_>>,
) -> Result<wgpu::BindGroup> {
    let (uniform, sampler, luts) = (r.uniform, r.sampler, r.luts);
    let lut = |f: fn(&Luts) -> &Lut| {
        luts.map(|l| &f(l).view)
            .ok_or(Error::NotPrepared { node: LABEL })
    };
    let mut entries = Vec::new();
    for b in key.bindings() {
        use wgpu::BindingResource as R;
        let resource = match b {
            0 => uniform.as_entire_binding(),
            1 => R::TextureView(host.ok_or(missing(Slot::Depth))?.1),
            2 => R::TextureView(host.ok_or(missing(Slot::HdrColor))?.0),
            3 => R::TextureView(&r.cube.ok_or(Error::NotPrepared { node: LABEL })?.storage),
            4 => R::TextureView(r.volume.ok_or(missing(Slot::NoiseVolume))?.view()),
            5 => R::Sampler(r.volume.ok_or(missing(Slot::NoiseVolume))?.sampler()),
            6 | 11 => R::TextureView(lut(|l| &l.transmittance)?),
            7 | 12 => R::TextureView(lut(|l| &l.multiscattering)?),
            8 | 13 => R::TextureView(lut(|l| &l.sky_view)?),
            9 => R::Sampler(sampler),
            _ => R::TextureView(
                host.and_then(|h| h.2)
                    .ok_or(missing(Slot::EnvironmentCubemap))?,
            ),
        };
        entries.push(wgpu::BindGroupEntry {
            binding: b,
            resource,
        });
    }
    Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sfumato sky"),
        layout: &pipe.get_bind_group_layout(0),
        entries: &entries,
    }))
}
