//! The per-view uniform shared by every effect: matrices and inverses, camera position, viewport
//! size and time (wrapped on the CPU in f64 so a game running for days keeps full precision).

use glam::camera::rh::proj::directx::perspective;
use glam::camera::rh::view::look_at_mat4;
use glam::{DMat4, DVec3, Mat3, Mat4, Vec3, Vec4};

/// Default period (seconds) that shader time wraps to: 2^12 s ≈ 68 min. Effects that scroll
/// noise derive their offsets with [`View::phase`] instead, so they never see the wrap.
pub const DEFAULT_TIME_PERIOD: f64 = 4096.0;

/// A camera and clock, as the host knows them.
///
/// # Pixel centres
/// Pixel `(x, y)` (row 0 at the top) covers `[x, x+1) × [y, y+1)` of the viewport and its ray
/// goes through the pixel's centre: `uv = ((x + 0.5) / width, (y + 0.5) / height)` with y down,
/// NDC `(2u − 1, 1 − 2v)`. Every node shades at pixel centres ([`View::pixel_uv`],
/// [`View::world_point`]; WGSL `sfumato::view::pixel_uv` and `world_from_uv_depth`), so a
/// pixel's value is the one of its centre, and the f64 references use the same points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// The camera's rotation from world to view space (view space: +X right, +Y up, looking
    /// down −Z; the transpose of the camera's orientation). Orthonormal. Default: identity.
    /// With [`View::camera_position`] it is the camera, stored once: the world-to-view
    /// transform is [`View::view_from_world`].
    pub view_rotation: Mat3,
    /// Camera position in world space, f64 so huge worlds stay exact until upload (nodes work
    /// camera-relative). Default: origin.
    pub camera_position: DVec3,
    /// View to clip projection (wgpu depth convention, 0..1; reverse-Z allowed, see
    /// [`View::depth_grows_with_distance`]). Default: 60° perspective, aspect 1.
    pub clip_from_view: Mat4,
    /// Viewport size in pixels (≥ 1 each). Default: 1×1.
    pub viewport: [u32; 2],
    /// Time since start in seconds, any finite value ≥ 0 (days are fine). Default: 0.
    pub time: f64,
    /// Frame delta in seconds, ≥ 0. Default: 1/60.
    pub delta_time: f64,
    /// Period that [`ViewUniform::time`]`.x` wraps to, > 0. Default: [`DEFAULT_TIME_PERIOD`].
    pub time_period: f64,
    /// Frame counter. Default: 0.
    pub frame: u64,
}

impl Default for View {
    fn default() -> Self {
        Self {
            view_rotation: Mat3::IDENTITY,
            camera_position: DVec3::ZERO,
            clip_from_view: perspective(std::f32::consts::FRAC_PI_3, 1.0, 0.1, 1000.0),
            viewport: [1, 1],
            time: 0.0,
            delta_time: 1.0 / 60.0,
            time_period: DEFAULT_TIME_PERIOD,
            frame: 0,
        }
    }
}

/// Wraps `t` into `[0, period)` in f64; non-finite `t` or `period` gives 0.
pub fn wrap_time(t: f64, period: f64) -> f64 {
    if !t.is_finite() || !period.is_finite() || period <= 0.0 {
        return 0.0;
    }
    let w = t.rem_euclid(period);
    if w >= period {
        0.0
    } else {
        w
    }
}

impl View {
    /// A view looking from `eye` at `target` (+Y up) with a vertical field of view in radians.
    pub fn look_at(
        eye: Vec3,
        target: Vec3,
        fov_y: f32,
        viewport: [u32; 2],
        near: f32,
        far: f32,
    ) -> Self {
        let aspect = viewport[0].max(1) as f32 / viewport[1].max(1) as f32;
        Self {
            view_rotation: Mat3::from_mat4(look_at_mat4(eye, target, Vec3::Y)),
            camera_position: eye.as_dvec3(),
            clip_from_view: perspective(fov_y, aspect, near, far),
            viewport,
            ..Self::default()
        }
    }

    /// Fractional phase of a motion at `speed` cycles per second, `(time · speed) mod 1`, computed
    /// in f64: the way effects scroll noise without losing precision at huge times.
    pub fn phase(&self, speed: f64) -> f32 {
        wrap_time(self.time * speed, 1.0) as f32
    }

    /// World to view, in f64: [`View::view_rotation`] after the translation by
    /// −[`View::camera_position`].
    pub fn view_from_world(&self) -> DMat4 {
        DMat4::from_mat3(self.view_rotation.as_dmat3())
            * DMat4::from_translation(-self.camera_position)
    }

    /// World to view without the translation: what nodes use with camera-relative positions.
    pub fn view_from_world_relative(&self) -> DMat4 {
        DMat4::from_mat3(self.view_rotation.as_dmat3())
    }

    /// The uv of pixel `(x, y)`'s centre: `((x + 0.5) / width, (y + 0.5) / height)`, y down (see
    /// [Pixel centres](View#pixel-centres)).
    pub fn pixel_uv(&self, x: u32, y: u32) -> glam::DVec2 {
        let [w, h] = self.viewport.map(|v| f64::from(v.max(1)));
        glam::DVec2::new((f64::from(x) + 0.5) / w, (f64::from(y) + 0.5) / h)
    }

    /// The world point at pixel `(x, y)`'s centre and depth-buffer value `depth`, in f64 (the
    /// inverse of `clip_from_view · view_from_world`): what a node reconstructs from the
    /// host's depth there. A point at infinity (reverse-Z depth 0 with an infinite far plane)
    /// is non-finite.
    pub fn world_point(&self, x: u32, y: u32, depth: f64) -> DVec3 {
        let uv = self.pixel_uv(x, y);
        let m = (self.clip_from_view.as_dmat4() * self.view_from_world()).inverse();
        let p = m * glam::DVec4::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
        p.truncate() / p.w
    }

    /// Whether depth-buffer values grow with distance under [`View::clip_from_view`]: true for
    /// the standard wgpu convention (near 0, far 1), false for reverse-Z (near 1, far 0; Bevy's
    /// infinite reverse-Z included). Nodes that read the host's depth use this to tell the
    /// far plane (background pixels) from geometry, so hosts need not declare their convention.
    /// It compares the depths of two view-space points on the axis (z = −1 and −2); a
    /// degenerate projection (NaN depths) counts as standard.
    pub fn depth_grows_with_distance(&self) -> bool {
        let p = self.clip_from_view.as_dmat4();
        let depth = |z: f64| {
            let c = p * glam::DVec4::new(0.0, 0.0, z, 1.0);
            c.z / c.w
        };
        depth(-2.0).partial_cmp(&depth(-1.0)) != Some(std::cmp::Ordering::Less)
    }

    /// The uniform as uploaded to the GPU.
    pub fn uniform(&self) -> ViewUniform {
        let view_from_world = self.view_from_world();
        let clip_from_world = self.clip_from_view.as_dmat4() * view_from_world;
        let w = self.viewport[0].max(1) as f32;
        let h = self.viewport[1].max(1) as f32;
        ViewUniform {
            view_from_world: view_from_world.as_mat4().to_cols_array_2d(),
            clip_from_world: clip_from_world.as_mat4().to_cols_array_2d(),
            world_from_view: view_from_world.inverse().as_mat4().to_cols_array_2d(),
            world_from_clip: clip_from_world.inverse().as_mat4().to_cols_array_2d(),
            camera_position: self.camera_position.as_vec3().extend(1.0).to_array(),
            viewport: [w, h, 1.0 / w, 1.0 / h],
            time: Vec4::new(
                wrap_time(self.time, self.time_period) as f32,
                if self.delta_time.is_finite() {
                    self.delta_time.max(0.0) as f32
                } else {
                    0.0
                },
                self.time_period as f32,
                (self.frame % (1 << 24)) as f32,
            )
            .to_array(),
        }
    }
}

/// GPU layout of the view. Must be kept in sync with `struct View` in `wgsl/common/view.wgsl`
/// (a test compares `size_of` with the size naga reports).
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
#[repr(C)]
pub struct ViewUniform {
    /// World to view.
    pub view_from_world: [[f32; 4]; 4],
    /// World to clip.
    pub clip_from_world: [[f32; 4]; 4],
    /// View to world.
    pub world_from_view: [[f32; 4]; 4],
    /// Clip to world.
    pub world_from_clip: [[f32; 4]; 4],
    /// Camera position, w = 1.
    pub camera_position: [f32; 4],
    /// width, height, 1/width, 1/height.
    pub viewport: [f32; 4],
    /// wrapped time, delta, period, frame mod 2^24.
    pub time: [f32; 4],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_wraps_in_f64() {
        let days = 3.0 * 86400.0 + 0.125;
        let v = View {
            time: days,
            ..View::default()
        };
        let u = v.uniform();
        assert_eq!(u.time[0] as f64, wrap_time(days, DEFAULT_TIME_PERIOD));
        assert!(u.time[0] >= 0.0 && (u.time[0] as f64) < DEFAULT_TIME_PERIOD);
        // 3 days + 0.125 s: 259200.125 mod 4096 = 1152.125 exactly
        assert_eq!(u.time[0], 1152.125);
        assert_eq!(wrap_time(f64::NAN, 10.0), 0.0);
        assert_eq!(wrap_time(-1.0, 10.0), 9.0);
        // phase keeps sub-millisecond precision after a year
        let year = View {
            time: 365.0 * 86400.0 + 0.25,
            ..View::default()
        };
        assert!((year.phase(1.0) - 0.25).abs() < 1e-6);
    }

    #[test]
    fn the_camera_is_stored_once() {
        let (eye, target) = (Vec3::new(3.0, 2.0, -5.0), Vec3::new(-1.0, 0.5, 2.0));
        let v = View::look_at(eye, target, 1.0, [16, 9], 0.1, 100.0);
        // the rotation is glam's look-at rotation exactly; the translation follows the f64
        // position (glam's f32 matrix rounds −R·eye: a few ulps of |eye| apart)
        let glam_m = look_at_mat4(eye, target, Vec3::Y).as_dmat4();
        let ours = v.view_from_world();
        for c in 0..3 {
            assert_eq!(ours.col(c), glam_m.col(c));
        }
        let dt = (ours.col(3) - glam_m.col(3)).truncate().length();
        assert!(
            dt <= 8.0 * f64::from(f32::EPSILON) * eye.length() as f64,
            "{dt}"
        );
        // moving the camera moves only the translation, in f64
        let mut far = v;
        far.camera_position += DVec3::new(1e9, 0.0, 0.0);
        let p = DVec3::new(1e9, 0.0, 0.0) + eye.as_dvec3() + DVec3::new(0.25, 0.0, 0.0);
        let local = far.view_from_world().transform_point3(p);
        let near = v
            .view_from_world()
            .transform_point3(eye.as_dvec3() + DVec3::new(0.25, 0.0, 0.0));
        assert!((local - near).length() < 1e-6, "{local} {near}");
        assert_eq!(v.view_from_world_relative().col(3), glam::DVec4::W);
    }

    #[test]
    fn uniform_size_matches_wgsl() {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let src = "#import sfumato::view::View\n@group(0) @binding(0) var<uniform> v: View;\n\
                   @compute @workgroup_size(1) fn main() { let x = v.time.x; }";
        let m = c
            .compose("view_size.wgsl", src, &Default::default())
            .unwrap();
        let ty = m
            .types
            .iter()
            .find(|(_, t)| {
                matches!(t.inner, wgpu::naga::TypeInner::Struct { .. })
                    && t.name.as_deref().is_some_and(|n| n.contains("View"))
            })
            .map(|(_, t)| t.inner.size(m.to_ctx()))
            .unwrap();
        assert_eq!(ty as usize, std::mem::size_of::<ViewUniform>());
    }
}
