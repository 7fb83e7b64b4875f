//! `RenderMode`: which lighting pipeline draws the frame, switchable at runtime.
//!
//! | mode | passes | cost |
//! | --- | --- | --- |
//! | `ForwardMultiPass` | base pass, then one additive draw per (mesh, light touching it) | O(m·n) draws |
//! | `Forward` | one pass, every fragment loops over every visible light | O(pixels·n) |
//! | `Deferred` | G-buffer, then one light volume per light, additive | O(m + n), G-buffer traffic |
//! | `DeferredLighting` | depth+normal, per-light accumulation into a light buffer, material pass | O(m + n), thin G-buffer |
//! | `TiledForward` | depth pre-pass, light lists per 8×8 list tile (compute, culled per 16×16 tile then per list tile), forward with the list tile's list | O(pixels·lights per list tile) |
//! | `TiledDeferred` | G-buffer, one compute pass: cull per 16×16 tile and 8×8 list tile, shade its pixels | O(pixels·lights per list tile) |
//! | `Clustered` | froxel light lists (16×16-px tiles × 96 depth slices, CPU), forward with the cluster's list | O(pixels·lights per cluster) |
//! | `Auto` | `Forward` with no visible lights, `Clustered` up to 3000, `TiledForward` beyond (the measured crossovers) | |

use std::fmt;
use std::str::FromStr;

/// The lighting pipeline. Set it on the renderer (`Renderer::set_mode`) or in a RON scene.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum RenderMode {
    ForwardMultiPass,
    #[default]
    Forward,
    Deferred,
    DeferredLighting,
    TiledForward,
    TiledDeferred,
    Clustered,
    Auto,
}

impl RenderMode {
    /// Every concrete mode (not `Auto`).
    pub const ALL: [RenderMode; 7] = [
        RenderMode::ForwardMultiPass,
        RenderMode::Forward,
        RenderMode::Deferred,
        RenderMode::DeferredLighting,
        RenderMode::TiledForward,
        RenderMode::TiledDeferred,
        RenderMode::Clustered,
    ];

    /// The CLI name (`forward-multi-pass`, `tiled-deferred`, …).
    pub fn name(&self) -> &'static str {
        match self {
            RenderMode::ForwardMultiPass => "forward-multi-pass",
            RenderMode::Forward => "forward",
            RenderMode::Deferred => "deferred",
            RenderMode::DeferredLighting => "deferred-lighting",
            RenderMode::TiledForward => "tiled-forward",
            RenderMode::TiledDeferred => "tiled-deferred",
            RenderMode::Clustered => "clustered",
            RenderMode::Auto => "auto",
        }
    }

    /// Visible-light count from which `Auto` leaves `Forward`: `bench modes --lights 0,1,2,4,8`
    /// found clustered never slower than forward once a light is visible (`docs/performance.md`).
    pub const AUTO_CROSSOVER_LIGHTS: usize = 1;

    /// Visible-light count from which `Auto` takes `TiledForward` instead of `Clustered`: the
    /// wall-time crossover of `bench modes` (GPU plus clustered's CPU light assignment, which
    /// grows with the list entries) lies between 2048 and 4096 lights; this is their geometric
    /// mean, rounded (`docs/performance.md`). Both thresholds are lavapipe's crossovers, used
    /// for every adapter until measured on others (`docs/driver-workarounds.md`).
    pub const AUTO_TILED_LIGHTS: usize = 3000;

    /// The concrete mode `Auto` stands for with `visible_lights` lights.
    pub fn resolve(self, visible_lights: usize) -> RenderMode {
        match self {
            RenderMode::Auto if visible_lights < Self::AUTO_CROSSOVER_LIGHTS => RenderMode::Forward,
            RenderMode::Auto if visible_lights >= Self::AUTO_TILED_LIGHTS => {
                RenderMode::TiledForward
            }
            RenderMode::Auto => RenderMode::Clustered,
            m => m,
        }
    }

    /// Whether the mode renders with MSAA when `Renderer::set_msaa(4)` is on: the forward
    /// family (`Auto` resolves to one of them). The deferred modes shade per G-buffer texel
    /// (one sample per pixel).
    pub fn supports_msaa(&self) -> bool {
        matches!(
            self,
            RenderMode::Forward
                | RenderMode::ForwardMultiPass
                | RenderMode::TiledForward
                | RenderMode::Clustered
                | RenderMode::Auto
        )
    }
}

/// What the frame shows instead of the lit image (`Renderer::set_debug_view`), for the modes
/// that have the data: light-count heatmaps of the culled modes' lists (luminance grows with
/// the count, saturating at 64 lights: dark blue = 0, yellow = 64+), and the deferred modes'
/// G-buffer channels (sky black).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DebugView {
    /// The lit image.
    #[default]
    None,
    /// Lights in each 16×16 tile's list (`TiledForward`, `TiledDeferred`).
    TileLightCount,
    /// Lights in each fragment's cluster list (`Clustered`).
    ClusterLightCount,
    /// Reverse-Z depth, as depth^¼ (near = bright).
    Depth,
    /// World normal, n·0.5 + 0.5.
    Normal,
    /// Base colour (`Deferred`, `TiledDeferred`; DeferredLighting stores none).
    BaseColor,
    /// (metallic, roughness, 0); in `DeferredLighting` (0, roughness, Y(F0)).
    MetallicRoughness,
}

impl DebugView {
    pub const ALL: [DebugView; 7] = [
        DebugView::None,
        DebugView::TileLightCount,
        DebugView::ClusterLightCount,
        DebugView::Depth,
        DebugView::Normal,
        DebugView::BaseColor,
        DebugView::MetallicRoughness,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            DebugView::None => "none",
            DebugView::TileLightCount => "tile-light-count",
            DebugView::ClusterLightCount => "cluster-light-count",
            DebugView::Depth => "depth",
            DebugView::Normal => "normal",
            DebugView::BaseColor => "base-color",
            DebugView::MetallicRoughness => "metallic-roughness",
        }
    }

    /// The modes that show it.
    pub fn modes(&self) -> &'static [RenderMode] {
        use RenderMode::*;
        match self {
            DebugView::None => &RenderMode::ALL,
            DebugView::TileLightCount => &[TiledForward, TiledDeferred],
            DebugView::ClusterLightCount => &[Clustered],
            DebugView::Depth | DebugView::Normal | DebugView::MetallicRoughness => {
                &[Deferred, DeferredLighting, TiledDeferred]
            }
            DebugView::BaseColor => &[Deferred, TiledDeferred],
        }
    }

    pub fn available_in(&self, mode: RenderMode) -> bool {
        *self == DebugView::None || self.modes().contains(&mode)
    }
}

impl fmt::Display for DebugView {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why `Renderer::set_debug_view` refused a view.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("debug view {view} is not available in {mode} mode; it is shown by: {modes}")]
pub struct DebugViewError {
    pub view: DebugView,
    pub mode: RenderMode,
    /// The modes that show it, comma-separated.
    pub modes: String,
}

/// Why `Renderer::set_msaa` refused a sample count.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MsaaError {
    #[error("MSAA sample count {0} is not supported: use 1 (off) or 4")]
    SampleCount(u32),
    #[error(
        "MSAA is not available in {mode} mode ({reason}); switch to forward, forward-multi-pass, tiled-forward, clustered or auto first"
    )]
    Mode {
        mode: RenderMode,
        reason: &'static str,
    },
}

impl RenderMode {
    /// Why the mode renders without MSAA (`None`: it supports it).
    pub fn msaa_refusal(&self) -> Option<&'static str> {
        match self {
            RenderMode::Deferred | RenderMode::DeferredLighting | RenderMode::TiledDeferred => {
                Some("its lighting reads a single-sample G-buffer, one surface per pixel")
            }
            _ => None,
        }
    }
}

impl fmt::Display for RenderMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RenderMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        RenderMode::ALL
            .iter()
            .chain(std::iter::once(&RenderMode::Auto))
            .find(|m| m.name() == s)
            .copied()
            .ok_or_else(|| {
                let names: Vec<_> = RenderMode::ALL.iter().map(|m| m.name()).collect();
                format!(
                    "unknown render mode {s:?}; expected one of {}, auto",
                    names.join(", ")
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in RenderMode::ALL.iter().chain([RenderMode::Auto].iter()) {
            assert_eq!(m.name().parse::<RenderMode>().unwrap(), *m);
        }
        assert!("tiled".parse::<RenderMode>().is_err());
    }

    #[test]
    fn auto_switches_at_the_crossover() {
        assert_eq!(RenderMode::Auto.resolve(0), RenderMode::Forward);
        assert_eq!(RenderMode::Auto.resolve(1000), RenderMode::Clustered);
        assert_eq!(RenderMode::Auto.resolve(2999), RenderMode::Clustered);
        assert_eq!(RenderMode::Auto.resolve(4096), RenderMode::TiledForward);
        assert_eq!(RenderMode::Deferred.resolve(1), RenderMode::Deferred);
    }
}
