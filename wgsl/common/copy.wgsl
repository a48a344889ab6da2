// Compute copy of a 2D color texture into a storage texture of the same size (def OUT_RGBA32F
// for rgba32float, else rgba16float). On GPUs where a transfer copy of a storage-capable image
// is slow, this reaches the bandwidth floor (one read + one write per pixel).
@group(0) @binding(0) var src: texture_2d<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(1) var dst: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(1) var dst: texture_storage_2d<rgba16float, write>;
#endif

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(src);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    textureStore(dst, vec2<i32>(id.xy), textureLoad(src, vec2<i32>(id.xy), 0));
}
