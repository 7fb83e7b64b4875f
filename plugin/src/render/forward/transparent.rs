//! The transparent pass of the modes without light lists of their own to reuse (Forward,
//! ForwardMultiPass, Deferred, DeferredLighting): alpha-blended meshes drawn forward after the
//! opaque frame, each fragment looping over every visible light (`forward.wgsl` with
//! `TRANSPARENT`, + `SHADOWS` when the frame has shadows).
//!
//! Consumes the opaque frame's HDR target and depth buffer, the frame bind group and the
//! alpha-blended draws; produces HDR = α·L + (1 − α)·behind per blended fragment, draws
//! sorted back to front by the view distance of their origins (`render::transparent`),
//! depth test `GreaterEqual`, no depth write. The tiled and clustered modes draw their
//! transparents with their own light lists instead (see those modes).
//!
//! Approximation (documented, as in most engines): sorting is per draw, not per triangle, so
//! intersecting or mutually overlapping transparent meshes can blend in the wrong order; the
//! whole radiance (specular included) is weighted by α; transparent meshes cast shadows like
//! opaque ones (the shadow pass draws every caster) and receive them.

use super::ForwardKey;
use crate::render::frame::FrameCtx;
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::transparent::{TransparentPipelines, TransparentShader};
use crate::render::{shaders, stages};

/// Features of the transparent permutation of `forward.wgsl`.
pub fn features(key: ForwardKey, shadows: bool) -> ShaderDefs {
    let mut f = stages::with_shadows(key.features(), shadows);
    f.insert(ShaderDefs::TRANSPARENT);
    f
}

/// The transparent permutation's WGSL.
pub fn source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    shaders::compose(shaders::FORWARD, features(key, shadows))
}

/// Forward's transparent pass (no group 2): [`TransparentPipelines`] with this shader.
#[derive(Default)]
pub struct ForwardTransparent {
    pipelines: TransparentPipelines,
}

impl ForwardTransparent {
    /// Chooses the `transparent` pass's pipelines (the mode's `select`).
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let shader = TransparentShader {
            group2: None,
            label: |key, shadows| key.label_shadowed(shadows),
            source,
        };
        self.pipelines.select(ctx, &shader);
    }

    /// Records the `transparent` pass (nothing when the frame has no blended draws).
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        self.pipelines.record(ctx, encoder, &|_| {});
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::tests::validate;

    /// Every transparent permutation of the forward-family shaders validates, and the opaque
    /// ones keep alpha 1 (no `opacity`).
    #[test]
    fn every_transparent_permutation_validates() {
        for key in ForwardKey::all() {
            for shadows in [false, true] {
                let label = format!("{}+transparent", key.label_shadowed(shadows));
                let forward = source(key, shadows);
                validate(&label, &forward);
                assert!(forward.contains("opacity(in)"));
                validate(
                    &format!("clustered {label}"),
                    &crate::render::clustered::transparent_source(key, shadows),
                );
                validate(
                    &format!("tiled {label}"),
                    &crate::render::tiled::forward::transparent_source(key, shadows),
                );
                assert!(!key.source_shadowed(shadows).contains("opacity(in)"));
            }
        }
    }
}
