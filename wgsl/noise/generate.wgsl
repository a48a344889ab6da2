// Writes one slab of one mip level of the noise volume as packed texel words into a staging
// buffer (copied into the texture afterwards, so every format works without storage-texture
// support). Level 0 evaluates `noise_alu` at texel centres; `MIP` levels average 2x2x2 texels of
// the level above. Defs: FORMAT_R8 | FORMAT_RGBA16F (default RGBA8), MIP.
#import sfumato::noise::noise_alu

struct Gen {
    /// Texels per side of level 0 (the noise period).
    base_size: u32,
    /// Texels per side of the level written.
    level_size: u32,
    /// First slice of this slab.
    z0: u32,
    /// Slices in this slab.
    depth: u32,
    /// u32 words per buffer row (padded to 256 bytes).
    row_words: u32,
    /// u32 words per slice.
    slice_words: u32,
    /// Work units per row (R8: 4 texels, else 1 texel).
    units_per_row: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> gen: Gen;
@group(0) @binding(1) var<storage, read_write> out_words: array<u32>;
#ifdef MIP
@group(0) @binding(2) var src_level: texture_3d<f32>;
#endif

/// f32 -> IEEE binary16 bits, round to nearest even (twin of `readback::f32_to_f16`; written
/// out so no f16 shader capability is needed).
fn f16_bits(f: f32) -> u32 {
    let x = bitcast<u32>(f);
    let sign = (x >> 16u) & 0x8000u;
    let exp = i32((x >> 23u) & 0xffu);
    let man = x & 0x7fffffu;
    if (exp == 0xff) {
        return sign | 0x7c00u | select(0u, 0x200u, man != 0u);
    }
    let e = exp - 127 + 15;
    if (e >= 0x1f) {
        return sign | 0x7c00u;
    }
    if (e <= 0) {
        if (e < -10) {
            return sign;
        }
        let m = man | 0x800000u;
        let shift = u32(14 - e);
        let half = 1u << (shift - 1u);
        let rem = m & ((1u << shift) - 1u);
        var r = m >> shift;
        if (rem > half || (rem == half && (r & 1u) == 1u)) {
            r += 1u;
        }
        return sign | r;
    }
    let rem = man & 0x1fffu;
    var r = (u32(e) << 10u) | (man >> 13u);
    if (rem > 0x1000u || (rem == 0x1000u && (r & 1u) == 1u)) {
        r += 1u;
    }
    return sign | r;
}

fn pack_half2(v: vec2<f32>) -> u32 {
    return f16_bits(v.x) | (f16_bits(v.y) << 16u);
}

fn texel_value(p: vec3<u32>) -> vec4<f32> {
#ifdef MIP
    let b = vec3<i32>(p) * 2;
    var s = vec4<f32>(0.0);
    for (var dz = 0; dz < 2; dz++) {
        for (var dy = 0; dy < 2; dy++) {
            for (var dx = 0; dx < 2; dx++) {
                s += textureLoad(src_level, b + vec3<i32>(dx, dy, dz), 0);
            }
        }
    }
    return s * 0.125;
#else
    let u = (vec3<f32>(p) + vec3<f32>(0.5)) / f32(gen.base_size);
    return noise_alu(u);
#endif
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= gen.units_per_row || id.y >= gen.level_size || id.z >= gen.depth) {
        return;
    }
    let z = gen.z0 + id.z;
    let row = id.z * gen.slice_words + id.y * gen.row_words;
#ifdef FORMAT_R8
    var v = vec4<f32>(0.0);
    for (var i = 0u; i < 4u; i++) {
        let x = id.x * 4u + i;
        if (x < gen.level_size) {
            v[i] = texel_value(vec3<u32>(x, id.y, z)).r;
        }
    }
    out_words[row + id.x] = pack4x8unorm(v);
#else
#ifdef FORMAT_RGBA16F
    let v = texel_value(vec3<u32>(id.x, id.y, z));
    out_words[row + 2u * id.x] = pack_half2(v.xy);
    out_words[row + 2u * id.x + 1u] = pack_half2(v.zw);
#else
    out_words[row + id.x] = pack4x8unorm(texel_value(vec3<u32>(id.x, id.y, z)));
#endif
#endif
}
