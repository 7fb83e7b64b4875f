//! Tiled light culling and the two modes built on it: `TiledForward` and `TiledDeferred`.
//!
//! The screen is cut into **16×16-pixel tiles**, each holding 2×2 **8×8-pixel list tiles**;
//! one compute workgroup of 16×16 = 256 threads per tile ([`cull`], `tile_cull.wgsl`):
//! 1. reads the tile's depths (with MSAA every sample of the multisampled depth) and reduces
//!    them in shared memory to min/max per list tile and per tile (reverse Z: depth 0 is
//!    infinitely far, i.e. no geometry; a (list) tile without geometry gets an empty list);
//! 2. builds the frusta in view space: 4 side planes through the eye and the NDC corners
//!    (unprojected with `clip_from_view⁻¹`), near/far from the depth bounds;
//! 3. tests every punctual light's view-space bounding sphere (point: position + range; spot:
//!    the tightest sphere around its cone, computed on the CPU per frame, 16 B per light) in
//!    parallel against the 16×16 tile, then the survivors against each 8×8 list tile: inside
//!    all 6 planes by ≥ −radius **and** touching the frustum's AABB. Both tests
//!    are conservative (no false negatives; `tests/tiled_oracle.rs` checks this against a CPU
//!    oracle and prints the false-positive ratio). Directional lights are never culled: the
//!    frame's lights are sorted directional first, and shading loops over those before the
//!    tile's list.
//!
//! Why two levels: a light listed for a 16×16 tile is shaded at all its 256 pixels, and along the
//! slanted floor of the many-lights scene a tile's depth range covers floor outside most
//! spheres; 8×8 list tiles with their own depth bounds shade fewer such pixels (evaluations
//! per in-range pair, bench modes: see README), while culling all N lights only once per 16×16
//! tile keeps the O(tiles × N) part as before (an 8×8 workgroup grid would make it 4×).
//!
//! A 16×16 tile keeps at most **[`TILE_CAPACITY`] = 256** light indices (and so does every
//! list tile, except on targets so large that the lists would pass one storage binding's
//! 128 MiB: then [`cull::list_capacity`], 128 at 4096²); further lights of that tile are
//! dropped (never garbage) and counted in an
//! atomic overflow counter, read back without
//! stalling into `RenderReport::light_list_overflow` one (occasionally two) frames late
//! ([`cull::OverflowCounter`]). The count is (tile, light) pairs dropped.
//!
//! | mode | passes | memory (960×540: 60×34 tiles) |
//! | --- | --- | --- |
//! | `TiledForward` ([`forward`]) | depth pre-pass, `tile cull`, `tiled forward` (meshes again, depth `GreaterEqual`, no write; each fragment loops over its list tile's list); MSAA 4×: all three on the multisampled targets | lists 4 B × list tiles × 257 = 8.4 MB (120 × 68) |
//! | `TiledDeferred` ([`deferred`]) | `tiled g-buffer` (MRT: emitted + ambient → HDR, base+metallic `Rgba16Float` (see [`deferred::BASE_FORMAT`] for why not 8-bit sRGB), oct normal+roughness+reflectance `Rgba16Float`, depth), ONE compute pass `tile cull + shade` (lists stay in 5 KB of workgroup memory), `tiled deferred copy` (lit texture → HDR) | 24 B/px = 12.4 MB |
//!
//! Cost: culling is O(tiles × punctual lights) sphere tests (plus 4 workgroup barriers per
//! tile); shading O(pixels × lights per tile) instead of forward's O(pixels × lights)
//! (measured times: `docs/benchmarks.md`, `bench modes`).
//!
//! On lavapipe a pass's timestamps seem to include the rasterization of the render pass before
//! it (the depth pre-pass reads ≈ 2 ms, the cull after it 20–40 ms, while a synthetic shader
//! with the cull's depth load and 4 barriers takes ≈ 8 ms), so compare totals, not passes.
//! The oracle's false-positive ratio (listed lights whose sphere misses the exact list-tile
//! volume) is 5.8–6.3 %, and ≈ 16 % of listed lights reach no pixel centre of their list tile
//! (with 16×16 lists: 6–8 % and ≈ 20 %).
//!
//! The HDR target has neither `STORAGE_BINDING` nor `COPY_DST`, so tiled deferred writes its own
//! `Rgba16Float` storage texture and copies it with a full-screen triangle (with
//! `STORAGE_BINDING` on the HDR target the compute pass could write it directly).

pub mod cull;
mod debug;
pub mod deferred;
pub mod forward;

#[cfg(test)]
mod tests;

pub use cull::{LIST_TILE_SIZE, TILE_CAPACITY, TILE_SIZE};
pub use debug::{TileListsReadback, debug_read_tile_lists};
pub use deferred::TiledDeferredMode;
pub use forward::TiledForwardMode;
