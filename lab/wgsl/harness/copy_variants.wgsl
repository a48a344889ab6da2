// Copy of a 2D rgba16float texture into a storage texture with a chosen workgroup shape
// (WG_X x WG_Y) and PX x PX pixels per invocation: measures what bounds a full-screen pass
// (bandwidth, or workgroup count) on the adapter. RW: instead, each pixel of one read_write
// storage texture is loaded and stored negated (what an in-place composite moves). Used by the
// `overhead` example only.
#ifdef RW
@group(0) @binding(1) var dst: texture_storage_2d<rgba16float, read_write>;
#else
@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var dst: texture_storage_2d<rgba16float, write>;
#endif

@compute @workgroup_size(#{WG_X}, #{WG_Y}, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    for (var dy = 0u; dy < #{PX}u; dy++) {
        for (var dx = 0u; dx < #{PX}u; dx++) {
            // pixel blocks of WG x WG interleave so a workgroup's loads stay contiguous per step
            let wg = vec2<u32>(#{WG_X}u, #{WG_Y}u);
            let base = (id.xy / wg) * wg * #{PX}u + id.xy % wg;
            let p = base + vec2<u32>(dx, dy) * wg;
            if (p.x < size.x && p.y < size.y) {
#ifdef RW
                // (negated: a store the compiler cannot drop; the values only flip sign)
                textureStore(dst, vec2<i32>(p), -textureLoad(dst, vec2<i32>(p)));
#else
                textureStore(dst, vec2<i32>(p), textureLoad(src, vec2<i32>(p), 0));
#endif
            }
        }
    }
}
