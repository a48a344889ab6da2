// One texel per invocation from `src` into `dst` (+1): consecutive dispatches that ping-pong two
// textures depend on each other. READ_STORAGE: `src` is a read-only storage texture (no layout
// change between the dispatches), else a sampled texture (storage -> sampled each time). Used
// by the `overhead` example only.
#ifdef READ_STORAGE
@group(0) @binding(0) var src: texture_storage_2d<rgba16float, read>;
#else
@group(0) @binding(0) var src: texture_2d<f32>;
#endif
@group(0) @binding(1) var dst: texture_storage_2d<rgba16float, write>;

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    if (any(id.xy >= size)) {
        return;
    }
#ifdef READ_STORAGE
    let v = textureLoad(src, vec2<i32>(id.xy));
#else
    let v = textureLoad(src, vec2<i32>(id.xy), 0);
#endif
    textureStore(dst, vec2<i32>(id.xy), v + vec4<f32>(1.0));
}
