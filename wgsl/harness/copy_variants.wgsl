// Copy of a 2D rgba16float texture into a storage texture with a chosen workgroup shape
// (WG_X x WG_Y) and PX x PX pixels per invocation: measures what bounds a full-screen pass
// (bandwidth, or workgroup count) on the adapter. Used by the `overhead` example only.
@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var dst: texture_storage_2d<rgba16float, write>;

@compute @workgroup_size(#{WG_X}, #{WG_Y}, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(src);
    for (var dy = 0u; dy < #{PX}u; dy++) {
        for (var dx = 0u; dx < #{PX}u; dx++) {
            // pixel blocks of WG x WG interleave so a workgroup's loads stay contiguous per step
            let wg = vec2<u32>(#{WG_X}u, #{WG_Y}u);
            let base = (id.xy / wg) * wg * #{PX}u + id.xy % wg;
            let p = base + vec2<u32>(dx, dy) * wg;
            if (p.x < size.x && p.y < size.y) {
                textureStore(dst, vec2<i32>(p), textureLoad(src, vec2<i32>(p), 0));
            }
        }
    }
}
