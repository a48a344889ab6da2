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
        "sfumato::view",
        "wgsl/common/view.wgsl",
        include_str!("../wgsl/common/view.wgsl"),
    ),
    (
        "sfumato::fullscreen",
        "wgsl/common/fullscreen.wgsl",
        include_str!("../wgsl/common/fullscreen.wgsl"),
    ),
];

/// A naga_oil composer with sfumato's shared modules registered.
///
/// Nodes create their shader modules through it; errors come back as [`Error::Shader`] with
/// naga_oil's file/line diagnostic rather than as a panic inside wgpu.
pub struct ShaderComposer {
    composer: Composer,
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
        Ok(Self { composer })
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
        Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(path),
            source: wgpu::ShaderSource::Naga(Cow::Owned(module)),
        }))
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
    }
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
