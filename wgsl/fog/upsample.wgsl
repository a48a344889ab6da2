// Marched at half resolution, pass B (entry point `upsample`): the depth-aware (joint
// bilateral) upsample of march.wgsl's `march_half` samples and the composite out = f T + S at
// full resolution. Defs: those of sfumato::fog_common (DEPTH_MS, COLOR_RW, OUT_RGBA32F).
#import sfumato::fog_common::{fog, load_color, load_depth, store_color, finish, segment, outside}

@group(0) @binding(8) var half_in: texture_2d<f32>;
@group(0) @binding(9) var half_len_in: texture_2d<f32>;

/// Pass B: the 4 half-resolution samples nearest to the pixel (block centres at full-resolution
/// coordinates 2b + 1), each weighted bilinearly times max(0, 1 - |L_i - L| / (tol L)); the
/// nearest-length sample when every weight vanishes. out = f T + S.
fn shade(id: vec2<u32>, f: vec4<f32>, depth: f32) -> vec4<f32> {
    let lp = segment(id, depth).len;
    // half-resolution coordinates of the pixel centre: (x + 0.5) / 2 - 0.5
    let hc = vec2<f32>(id) * 0.5 - vec2<f32>(0.25);
    let fl = floor(hc);
    let fr = hc - fl;
    let i0 = vec2<i32>(fl);
    let hmax = vec2<i32>(fog.half_size) - vec2<i32>(1);
    let x0 = clamp(i0.x, 0, hmax.x);
    let x1 = clamp(i0.x + 1, 0, hmax.x);
    let y0 = clamp(i0.y, 0, hmax.y);
    let y1 = clamp(i0.y + 1, 0, hmax.y);
    var coords = array<vec2<i32>, 4>(vec2<i32>(x0, y0), vec2<i32>(x1, y0), vec2<i32>(x0, y1), vec2<i32>(x1, y1));
    var bil = array<f32, 4>((1.0 - fr.x) * (1.0 - fr.y), fr.x * (1.0 - fr.y), (1.0 - fr.x) * fr.y, fr.x * fr.y);
    let inv_tol = 1.0 / (fog.depth_tolerance * lp + 1e-30);
    var acc = vec4<f32>(0.0);
    var wsum = 0.0;
    var nearest = vec4<f32>(0.0);
    var nearest_dl = 3.4e38;
    for (var k = 0u; k < 4u; k++) {
        let v = textureLoad(half_in, coords[k], 0);
        let dl = abs(textureLoad(half_len_in, coords[k], 0).r - lp);
        let w = bil[k] * max(1.0 - dl * inv_tol, 0.0);
        acc += v * w;
        wsum += w;
        if (dl < nearest_dl) {
            nearest = v;
            nearest_dl = dl;
        }
    }
    let st = select(nearest, acc / wsum, wsum > 0.0);
    return finish(f.xyz * st.w + st.xyz, f.w);
}

@compute @workgroup_size(16, 16, 1)
fn upsample(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (outside(gid)) {
        return;
    }
    let id = gid.xy;
    store_color(id, shade(id, load_color(id), load_depth(id)));
}
