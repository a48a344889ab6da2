//! # sfumato
//!
//! Real-time GPU effects for engines built on wgpu: volumetric fog, GPU particle fire,
//! procedural sky, water, electric flash, glow and blurred soft shadows, each a self-contained
//! node with typed parameters, sharing one tileable noise volume.
//!
//! Library code borrows the host's `&wgpu::Device` and `&wgpu::Queue` and records into the
//! host's `CommandEncoder`; it never creates a surface or owns the frame.
//!
//! - [`node`]: the node contract ([`node::EffectNode`], [`node::FrameTargets`], pipeline keys,
//!   [`node::run_nodes`] for hosts without a render graph).
//! - [`effects`]: the effects (one module each, behind cargo features), the [`Effect`] trait
//!   every effect implements and the [`effects::registry`] that lists them.
//! - [`scene`]: build only the nodes a `bevy_ecs::World` asks for, and keep them in step with it.
//! - [`noise`]: the shared noise volume and the noise probe node.
//! - [`remap`], [`view`], [`fullscreen`], [`shader`]: shared building blocks (WGSL twins in
//!   `wgsl/common/`).
#![warn(missing_docs)]

#[cfg(feature = "bevy")]
pub mod bevy;
pub mod bind_cache;
pub mod effects;
pub mod error;
pub mod fullscreen;
pub mod node;
pub mod noise;
pub mod remap;
pub mod scene;
pub mod shader;
pub mod view;

/// The glam of [`View`]'s matrices and vectors (0.33).
pub use glam;
/// The wgpu this crate is built on (`=30.0.2`): hosts that use `sfumato::wgpu` always match
/// the version of the types the nodes take.
pub use wgpu;

pub use effects::{Effect, Stage};
pub use error::{Error, Result};
pub use node::{EffectNode, FrameTargets, NodeStats, Slot};
pub use scene::Scene;
pub use view::View;

/// The README's code, compiled as a doctest so the embedding snippet cannot rot.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
