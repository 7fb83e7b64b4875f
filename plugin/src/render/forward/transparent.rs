//! The transparent pass of the modes without light lists of their own to reuse (Forward,
//! ForwardMultiPass, Deferred, DeferredLighting): alpha-blended meshes drawn forward after the
//! opaque frame, each fragment looping over every visible light (`forward.wgsl` with
//! `TRANSPARENT`, + `SHADOWS` when the frame has shadows).
//!
//! Consumes the opaque frame's HDR target and depth buffer, the frame bind group and the
//! alpha-blended draws; produces HDR = α·L + (1 − α)·behind per blended fragment, draws
//! sorted back to front by the view distance of their origins (`stages::transparent_order`),
//! depth test `GreaterEqual`, no depth write. The tiled and clustered modes draw their
//! transparents with their own light lists instead (see those modes).
//!
//! Approximation (documented, as in most engines): sorting is per draw, not per triangle, so
//! intersecting or mutually overlapping transparent meshes can blend in the wrong order; the
//! whole radiance (specular included) is weighted by α; transparent meshes cast shadows like
//! opaque ones (the shadow pass draws every caster) and receive them.

use std::collections::HashMap;

use super::ForwardKey;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::{shaders, stages};

/// Features of the transparent permutation of `forward.wgsl`.
pub fn features(key: ForwardKey, shadows: bool) -> std::collections::BTreeSet<&'static str> {
    let mut f = stages::with_shadows(key.features(), shadows);
    f.insert("TRANSPARENT");
    f
}

/// The transparent permutation's WGSL.
pub fn source(key: ForwardKey, shadows: bool) -> String {
    super::compose(shaders::FORWARD, &features(key, shadows))
}

/// Pipelines by permutation and shadows on/off, built on first use.
#[derive(Default)]
pub struct ForwardTransparent {
    pipelines: HashMap<(ForwardKey, bool, u32), wgpu::RenderPipeline>,
}

impl ForwardTransparent {
    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        layouts: &SharedLayouts,
        key: ForwardKey,
        shadows: bool,
        samples: u32,
    ) -> wgpu::RenderPipeline {
        self.pipelines
            .entry((key, shadows, samples))
            .or_insert_with(|| {
                let material = key.base_color_texture.then_some(&layouts.material_texture);
                let groups =
                    stages::shadowed_layouts(&[Some(&layouts.frame), material], shadows, layouts);
                let label = format!("{}+transparent", key.label_shadowed(shadows));
                stages::transparent_pipeline(device, &label, source(key, shadows), &groups, samples)
            })
            .clone()
    }

    /// Records the `transparent` pass (nothing when the frame has no blended draws).
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        if !ctx.any_transparent() {
            return;
        }
        let key = ForwardKey {
            kinds: ctx.kinds(),
            base_color_texture: false,
        };
        let shadows = ctx.shadow.is_some();
        let samples = ctx.msaa_samples;
        let plain = self.pipeline(ctx.device, ctx.layouts, key, shadows, samples);
        let textured = ctx.any_textured().then(|| {
            self.pipeline(
                ctx.device,
                ctx.layouts,
                ForwardKey {
                    base_color_texture: true,
                    ..key
                },
                shadows,
                samples,
            )
        });
        stages::record_transparent(ctx, encoder, &plain, textured.as_ref(), &|_| {});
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
