#define_import_path antumbra::receives

// The receives-shadows bit of the deferred G-buffers (NotShadowReceiver → 0), kept in the sign
// of a channel that is otherwise ≥ 0: reflectance (Deferred, TiledDeferred) or Y(F0)
// (DeferredLighting). Non-receivers store −max(x, GBUFFER_SIGN_MIN), so even x = 0 keeps its
// sign through f16 stores (which truncate toward 0), and |x| keeps the full f16 precision a
// plain x has; decoding returns at most GBUFFER_SIGN_MIN more than a 0 stored (F0 = 0.16·r²
// ≈ 2e-9 for reflectance). Frames without shadows store x as it is.

const GBUFFER_SIGN_MIN: f32 = 1e-4;

fn gbuffer_pack_receives(x: f32, receives: bool) -> f32 {
    return select(-max(x, GBUFFER_SIGN_MIN), x, receives);
}

fn gbuffer_receives(stored: f32) -> bool {
    return stored >= 0.0;
}

fn gbuffer_unpack(stored: f32) -> f32 {
    return abs(stored);
}
