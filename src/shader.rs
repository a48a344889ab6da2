//! Shader composition with naga_oil: the shared modules in `wgsl/common/` and effect shaders
//! built with shader defs, handed to wgpu as `ShaderSource::Naga`.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};

use naga_oil::compose::{
    ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderDefValue, ShaderLanguage,
    ShaderType,
};

use crate::error::{Error, Result};

/// Value of one shader def (`#ifdef NAME`, `#if NAME == 3`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShaderDef {
    /// A boolean def; `true` enables `#ifdef` blocks.
    Bool(bool),
    /// A signed integer def.
    Int(i32),
    /// An unsigned integer def.
    UInt(u32),
}

/// An ordered, hashable set of shader defs (part of every pipeline key).
pub type ShaderDefs = BTreeMap<&'static str, ShaderDef>;

/// The shared WGSL modules, in registration order (a module may import only earlier ones).
/// `(import path, file path, source)`.
pub const COMMON_MODULES: &[(&str, &str, &str)] = &[
    (
        "sfumato::math",
        "wgsl/common/math.wgsl",
        include_str!("../wgsl/common/math.wgsl"),
    ),
    (
        "sfumato::tile",
        "wgsl/common/tile.wgsl",
        include_str!("../wgsl/common/tile.wgsl"),
    ),
    (
        "sfumato::bloom",
        "wgsl/glow/common.wgsl",
        include_str!("../wgsl/glow/common.wgsl"),
    ),
    (
        "sfumato::bloom_chain",
        "wgsl/glow/chain.wgsl",
        include_str!("../wgsl/glow/chain.wgsl"),
    ),
    (
        "sfumato::bloom_region",
        "wgsl/glow/region.wgsl",
        include_str!("../wgsl/glow/region.wgsl"),
    ),
    (
        "sfumato::remap",
        "wgsl/common/remap.wgsl",
        include_str!("../wgsl/common/remap.wgsl"),
    ),
    (
        "sfumato::noise",
        "wgsl/common/noise.wgsl",
        include_str!("../wgsl/common/noise.wgsl"),
    ),
    (
        "sfumato::fog_common",
        "wgsl/fog/common.wgsl",
        include_str!("../wgsl/fog/common.wgsl"),
    ),
    (
        "sfumato::view",
        "wgsl/common/view.wgsl",
        include_str!("../wgsl/common/view.wgsl"),
    ),
    (
        "sfumato::fullscreen",
        "wgsl/common/fullscreen.wgsl",
        include_str!("../wgsl/common/fullscreen.wgsl"),
    ),
    (
        "sfumato::sky_atmosphere",
        "wgsl/sky/atmosphere.wgsl",
        include_str!("../wgsl/sky/atmosphere.wgsl"),
    ),
];

/// A naga_oil composer with sfumato's shared modules registered.
///
/// Nodes create their shader modules through it; errors come back as [`Error::Shader`] with
/// naga_oil's file/line diagnostic rather than as a panic inside wgpu.
pub struct ShaderComposer {
    composer: Composer,
    /// The device the cached pipelines belong to (the cache empties when another one comes).
    device: Option<wgpu::Device>,
    /// Per key type `K` and object type `T`, a `HashMap<K, T>` (see [`ShaderComposer::cached`]).
    objects: HashMap<std::any::TypeId, Box<dyn std::any::Any + Send + Sync>>,
    created: u64,
}

/// What identifies a cached compute pipeline: shader file, defs and entry point (its layout is
/// derived from the shader).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct PipelineId {
    path: &'static str,
    defs: ShaderDefs,
    entry: &'static str,
}

impl std::fmt::Debug for ShaderComposer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShaderComposer").finish_non_exhaustive()
    }
}

fn to_naga_defs(defs: &ShaderDefs) -> HashMap<String, ShaderDefValue> {
    defs.iter()
        .map(|(k, v)| {
            let v = match *v {
                ShaderDef::Bool(b) => ShaderDefValue::Bool(b),
                ShaderDef::Int(i) => ShaderDefValue::Int(i),
                ShaderDef::UInt(u) => ShaderDefValue::UInt(u),
            };
            ((*k).to_string(), v)
        })
        .collect()
}

impl ShaderComposer {
    /// Creates a validating composer and registers every module of [`COMMON_MODULES`].
    ///
    /// # Errors
    /// [`Error::Shader`] if a shared module fails to parse (a bug in the crate).
    pub fn new() -> Result<Self> {
        let mut composer = Composer::default();
        for (_, path, source) in COMMON_MODULES {
            let added = composer
                .add_composable_module(ComposableModuleDescriptor {
                    source,
                    file_path: path,
                    language: ShaderLanguage::Wgsl,
                    as_name: None,
                    additional_imports: &[],
                    shader_defs: HashMap::new(),
                })
                .map(|_| ());
            if let Err(e) = added {
                return Err(Error::Shader {
                    path: (*path).to_string(),
                    message: e.emit_to_string(&composer),
                });
            }
        }
        Ok(Self {
            composer,
            device: None,
            objects: HashMap::new(),
            created: 0,
        })
    }

    /// Composes `source` (which may `#import sfumato::...`) with `defs` into a validated naga module.
    ///
    /// # Errors
    /// [`Error::Shader`] carrying naga_oil's rendered message (file and line).
    pub fn compose(
        &mut self,
        path: &str,
        source: &str,
        defs: &ShaderDefs,
    ) -> Result<wgpu::naga::Module> {
        self.composer
            .make_naga_module(NagaModuleDescriptor {
                source,
                file_path: path,
                shader_type: ShaderType::Wgsl,
                shader_defs: to_naga_defs(defs),
                additional_imports: &[],
            })
            .map_err(|e| Error::Shader {
                path: path.to_string(),
                message: e.emit_to_string(&self.composer),
            })
    }

    /// Composes and creates a `wgpu::ShaderModule` from the naga IR.
    ///
    /// # Errors
    /// As [`ShaderComposer::compose`].
    pub fn create_module(
        &mut self,
        device: &wgpu::Device,
        path: &str,
        source: &str,
        defs: &ShaderDefs,
    ) -> Result<wgpu::ShaderModule> {
        let module = self.compose(path, source, defs)?;
        with_error_scope(device, || {
            Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(path),
                source: wgpu::ShaderSource::Naga(Cow::Owned(module)),
            }))
        })
    }

    /// Composes `source` and creates a compute pipeline of its entry point `main` with an
    /// automatic layout (every sfumato pass: one bind group, derived from the shader).
    ///
    /// # Errors
    /// As [`ShaderComposer::compose`].
    pub fn compute_pipeline(
        &mut self,
        device: &wgpu::Device,
        path: &str,
        source: &str,
        defs: &ShaderDefs,
        label: &str,
    ) -> Result<wgpu::ComputePipeline> {
        let module = self.create_module(device, path, source, defs)?;
        with_error_scope(device, || {
            Ok(
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(label),
                    layout: None,
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    cache: None,
                }),
            )
        })
    }
}

impl ShaderComposer {
    /// The compute pipeline of `entry` in `source` (registered as `path`) composed with `defs`,
    /// with an automatic layout; created on first use and shared by every node and view that
    /// asks for the same `(path, defs, entry)` through this composer (a clone of the cached
    /// handle). One composer per device: [`crate::Scene`] and the Bevy plugin keep one each, so
    /// two cameras with the same effect compile its pipelines once. Creation runs inside error
    /// scopes ([`with_error_scope`]).
    ///
    /// # Errors
    /// [`Error::Shader`] if the source fails to compose, [`Error::Gpu`] if wgpu rejects the
    /// module or pipeline.
    pub fn pipeline(
        &mut self,
        device: &wgpu::Device,
        path: &'static str,
        source: &str,
        defs: &ShaderDefs,
        entry: &'static str,
    ) -> Result<wgpu::ComputePipeline> {
        let id = PipelineId {
            path,
            defs: defs.clone(),
            entry,
        };
        self.cached(device, id, |c| {
            let module = c.create_module(device, path, source, defs)?;
            let label = format!("{path}:{entry}");
            Ok(
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(&label),
                    layout: None,
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                }),
            )
        })
    }

    /// The GPU object (pipeline, layout, a node's pipeline-and-layout pair...) cached under a
    /// typed `key`, created with `create` on first use inside error scopes
    /// ([`with_error_scope`]) and shared, as a clone of the handle, by every node and view
    /// that asks this composer for the same key. Effects key their pipelines with their own
    /// key types, so keys of different effects never collide. The cache empties when another
    /// device is passed (one composer per device is the intended use).
    ///
    /// # Errors
    /// `create`'s error, or [`Error::Gpu`] if wgpu rejects what it creates.
    pub fn cached<K, T>(
        &mut self,
        device: &wgpu::Device,
        key: K,
        create: impl FnOnce(&mut ShaderComposer) -> Result<T>,
    ) -> Result<T>
    where
        K: std::hash::Hash + Eq + Send + Sync + 'static,
        T: Clone + Send + Sync + 'static,
    {
        if self.device.as_ref() != Some(device) {
            self.objects.clear();
            self.device = Some(device.clone());
        }
        let tid = std::any::TypeId::of::<HashMap<K, T>>();
        let hit = self
            .objects
            .get(&tid)
            .and_then(|m| m.downcast_ref::<HashMap<K, T>>())
            .and_then(|m| m.get(&key));
        if let Some(v) = hit {
            return Ok(v.clone());
        }
        let v = with_error_scope(device, || create(self))?;
        self.created += 1;
        let map = self
            .objects
            .entry(tid)
            .or_insert_with(|| Box::new(HashMap::<K, T>::new()));
        if let Some(m) = map.downcast_mut::<HashMap<K, T>>() {
            m.insert(key, v.clone());
        }
        Ok(v)
    }

    /// How many objects [`ShaderComposer::cached`] (and [`ShaderComposer::pipeline`]) has
    /// created (cache misses) since the composer was created: pipelines compiled.
    pub fn pipelines_created(&self) -> u64 {
        self.created
    }
}

/// Runs `create` (shader module, pipeline or layout creation) inside validation and
/// out-of-memory error scopes: a failure wgpu reports for it comes back as [`Error::Gpu`] from
/// here (and from the node's `prepare`) instead of reaching only the device's uncaptured-error
/// handler.
///
/// # Errors
/// `create`'s own error, else [`Error::Gpu`] with wgpu's message.
pub fn with_error_scope<T>(device: &wgpu::Device, create: impl FnOnce() -> Result<T>) -> Result<T> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let r = create();
    let v = ready(validation.pop());
    let o = ready(oom.pop());
    let value = r?;
    match v.or(o) {
        Some(e) => Err(Error::Gpu(e.to_string())),
        None => Ok(value),
    }
}

/// Polls a future that native wgpu resolves at once (error-scope pops); a future that is not
/// ready after a few polls counts as "no error" rather than blocking the frame.
fn ready<F: std::future::Future<Output = Option<wgpu::Error>>>(fut: F) -> Option<wgpu::Error> {
    use std::task::{Context, Poll, RawWaker, RawWakerVTable, Waker};
    fn clone(_: *const ()) -> RawWaker {
        RawWaker::new(std::ptr::null(), &VTABLE)
    }
    fn noop(_: *const ()) {}
    static VTABLE: RawWakerVTable = RawWakerVTable::new(clone, noop, noop, noop);
    // SAFETY: the vtable's functions ignore the data pointer, so a null pointer is fine.
    let waker = unsafe { Waker::from_raw(RawWaker::new(std::ptr::null(), &VTABLE)) };
    let mut cx = Context::from_waker(&waker);
    let mut fut = std::pin::pin!(fut);
    for _ in 0..64 {
        if let Poll::Ready(v) = fut.as_mut().poll(&mut cx) {
            return v;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_modules_compose() {
        let mut c = ShaderComposer::new().unwrap();
        let src = "#import sfumato::remap::{bounce}\n#import sfumato::noise::{noise_alu}\n\
            @compute @workgroup_size(1) fn main() { let x = bounce(0.5) + noise_alu(vec3(0.1)).x; }";
        let m = c.compose("test.wgsl", src, &ShaderDefs::new()).unwrap();
        assert!(m.entry_points.iter().any(|e| e.name == "main"));
    }

    #[test]
    fn shader_error_is_typed_with_file_and_line() {
        let mut c = ShaderComposer::new().unwrap();
        let src = "@compute @workgroup_size(1)\nfn main() {\n  let x: f32 = undefined_thing;\n}";
        match c.compose("broken.wgsl", src, &ShaderDefs::new()) {
            Err(Error::Shader { path, message }) => {
                assert_eq!(path, "broken.wgsl");
                assert!(message.contains("broken.wgsl"), "{message}");
                assert!(message.contains(":3:"), "line number missing: {message}");
            }
            other => panic!("expected a shader error, got {other:?}"),
        }
    }
}
