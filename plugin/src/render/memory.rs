//! GPU memory of the screen-sized targets, per pixel, and the renderer's driver-workaround
//! controls (`render::workarounds`).
//!
//! Consumes the textures the renderer and its current mode actually allocated (read back from
//! wgpu: format, layers, samples, size); produces bytes per output pixel. Counts the shared HDR
//! and depth targets (and their MSAA twins), and the mode's own G-buffers, accumulators and
//! light buffers; not the game's output target, the shadow atlas or the light-list buffers
//! (those scale with lights and settings, not with pixels).

use crate::render::workarounds::{BlendProbe, Workarounds};
use crate::render::{RenderMode, Renderer};

/// Bytes of one texel of `format` (depth formats: their depth aspect; the 24-bit depth
/// formats, whose size the driver picks, count 4).
pub fn texel_bytes(format: wgpu::TextureFormat) -> u32 {
    format
        .block_copy_size(None)
        .or_else(|| format.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)))
        .unwrap_or(4)
}

/// Bytes per pixel of a screen-sized texture: texel × layers × samples (one mip level).
pub fn target_bytes_per_px(format: wgpu::TextureFormat, layers: u32, samples: u32) -> u32 {
    texel_bytes(format) * layers * samples
}

/// The bytes of `textures` (each counted once) per pixel of a `size` target.
pub fn bytes_per_px(textures: &[wgpu::Texture], (width, height): (u32, u32)) -> f64 {
    let mut seen: Vec<&wgpu::Texture> = Vec::new();
    let mut bytes = 0u64;
    for t in textures {
        if seen.contains(&t) {
            continue;
        }
        seen.push(t);
        let per_px = target_bytes_per_px(t.format(), t.depth_or_array_layers(), t.sample_count());
        bytes += per_px as u64 * t.width() as u64 * t.height() as u64;
    }
    bytes as f64 / (width.max(1) as u64 * height.max(1) as u64) as f64
}

impl Renderer {
    /// The driver workarounds the modes are built with (probed at creation, see
    /// `render::workarounds`).
    pub fn workarounds(&self) -> Workarounds {
        self.workarounds
    }

    /// What the f16 blend probe measured at creation (None if it could not run).
    pub fn blend_probe(&self) -> Option<BlendProbe> {
        self.blend_probe
    }

    /// Forces the workarounds (tests, benchmarks): every mode is rebuilt with them on the
    /// next frame.
    pub fn set_workarounds(&mut self, workarounds: Workarounds) {
        self.workarounds = workarounds;
        self.modes = super::modes::Modes::new(workarounds);
        // The other views' modes are rebuilt too (with their state, on their next frame).
        self.view_states.clear();
    }

    /// The screen-sized textures of the last frame: shared targets, then the mode's own.
    pub fn screen_textures(&self) -> Vec<wgpu::Texture> {
        let Some(t) = &self.targets else {
            return Vec::new();
        };
        let mut textures = vec![t.hdr.clone(), t.depth.clone()];
        if let Some(m) = &t.msaa {
            textures.push(m.hdr_view.texture().clone());
            textures.push(m.depth.clone());
        }
        for mode in RenderMode::ALL {
            textures.extend(self.modes.screen_textures(mode));
        }
        textures
    }

    /// GPU bytes per pixel of the last frame's screen-sized targets ([`Self::screen_textures`]).
    pub fn screen_bytes_per_px(&self) -> f64 {
        let size = self.targets.as_ref().map_or((1, 1), |t| t.size);
        bytes_per_px(&self.screen_textures(), size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::TextureFormat as F;

    #[test]
    fn target_bytes_count_texels_layers_and_samples() {
        assert_eq!(target_bytes_per_px(F::Rgba16Float, 1, 1), 8);
        assert_eq!(target_bytes_per_px(F::Rg16Float, 1, 1), 4);
        assert_eq!(target_bytes_per_px(F::Depth32Float, 1, 1), 4);
        assert_eq!(target_bytes_per_px(F::Depth24Plus, 1, 1), 4);
        assert_eq!(target_bytes_per_px(F::Rgba16Float, 4, 1), 32);
        assert_eq!(target_bytes_per_px(F::Rgba16Float, 1, 4), 32);
        assert_eq!(target_bytes_per_px(F::Rgba32Uint, 1, 1), 16);
    }

    /// Every mode's targets against the tables of their module docs (HDR 8 + depth 4 shared):
    /// with the workarounds, Deferred's remainder (8) and multi-pass's accumulators (4 × 8,
    /// with MSAA 4 × 4 × 8) come on top.
    #[test]
    fn each_mode_allocates_the_targets_its_docs_list() {
        use crate::render::workarounds::Workarounds;
        use RenderMode::*;
        let mut r = Renderer::headless().expect("adapter");
        let (mut world, _) =
            crate::render::clustered::tests::scene_world(Some(16), glam::UVec2::new(64, 32));
        // (mode, MSAA, bytes/px with the workarounds, without).
        let table = [
            (ForwardMultiPass, 1, 44, 12),
            (ForwardMultiPass, 4, 12 + 48 + 128, 12 + 48),
            (Forward, 1, 12, 12),
            (Forward, 4, 60, 60),
            (Deferred, 1, 36, 28),
            (DeferredLighting, 1, 32, 32),
            (TiledForward, 1, 12, 12),
            (TiledDeferred, 1, 36, 36),
            (Clustered, 1, 12, 12),
        ];
        for (mode, msaa, on, off) in table {
            for (w, want) in [(Workarounds::ALL, on), (Workarounds::NONE, off)] {
                r.set_workarounds(w);
                r.set_msaa(1).unwrap();
                r.set_mode(mode);
                r.set_msaa(msaa).unwrap();
                r.render_world_to_image(&mut world, 64, 32).unwrap();
                let got = r.screen_bytes_per_px();
                assert_eq!(got, want as f64, "{mode} msaa {msaa} {w:?}");
            }
        }
    }
}
