// Tile and region coordinates of the shared-memory kernels (the bloom's fused levels): texel
// coordinates clamped to a level's extent as a clamp-to-edge sampler does, the texels of a
// square region, and the region of the next coarser level of an exact 2x pyramid (texel X of
// level k covers texels 2X, 2X+1 of level k-1).
#define_import_path sfumato::tile

/// Coordinate `c` of a level of size `size`, clamped to its extent (as clamp-to-edge).
fn clamp_to(c: vec2<i32>, size: vec2<u32>) -> vec2<u32> {
    return vec2<u32>(clamp(c, vec2<i32>(0), vec2<i32>(size) - vec2<i32>(1)));
}

/// Texel `n` (n < w^2) of the w x w region at `o` of a level of size `size`: its coordinate,
/// clamped to the level.
fn region_texel(n: u32, w: u32, o: vec2<i32>, size: vec2<u32>) -> vec2<u32> {
    return clamp_to(o + vec2<i32>(i32(n % w), i32(n / w)), size);
}

/// The origin of the region of the next coarser level under a region from `o`.
fn next_origin(o: vec2<i32>) -> vec2<i32> {
    return ((2 * o - vec2<i32>(1)) >> vec2<u32>(2u)) - vec2<i32>(1);
}
