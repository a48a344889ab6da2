// An (almost) empty compute kernel: measures the fixed cost of a pass.
@group(0) @binding(0) var<storage, read_write> sink: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x == 0xffffffffu) {
        sink[0] = 1u;
    }
}

// A small dependent dispatch (the chain case, 32 workgroups = 2048 invocations, `sink` of
// 2048 words): every invocation reads and writes `sink`, so
// consecutive dispatches need a barrier, as the small levels of a mip chain do.
@compute @workgroup_size(64)
fn dependent(@builtin(global_invocation_id) id: vec3<u32>) {
    sink[id.x] = sink[id.x] + 1u;
}
