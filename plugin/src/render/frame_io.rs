//! What a frame takes and gives back: [`FrameInput`] (the plugin's plain-data frame
//! resources, borrowed), [`RenderReport`] (what the renderer did, merged into `FrameStats`),
//! [`HdrImage`] (linear radiance read back) and [`RenderError`]. Plain data only: no GPU
//! handles, so tests and tools can hold them past the frame.

use crate::camera::ExtractedView;
use crate::draws::FrameDraws;
use crate::light::FrameLights;
use crate::mesh::{MeshStore, TextureStore};
use crate::render::{ContextError, RenderMode};
use crate::shadow::FrameShadows;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Context(#[from] ContextError),
    #[error("readback failed: {0}")]
    Readback(String),
    #[error("the world has no {0} resource: call antumbra::add_plugin first")]
    MissingResource(&'static str),
    #[error(
        "the GPU device was lost ({0}); nothing more can be rendered with it: create a new Renderer"
    )]
    DeviceLost(String),
}

/// Everything one frame needs, as plain data.
pub struct FrameInput<'a> {
    pub view: &'a ExtractedView,
    pub lights: &'a FrameLights,
    pub draws: &'a FrameDraws,
    pub meshes: &'a MeshStore,
    pub textures: &'a TextureStore,
    /// False when `lights` is the same as last frame's (skips the upload).
    pub lights_changed: bool,
    pub draws_changed: bool,
    /// The frame's shadow views (None or no lights: no shadow pass, unshadowed permutations).
    /// The atlas is `atlas_size`² (from `ShadowConfig`).
    pub shadows: Option<&'a FrameShadows>,
}

/// What the renderer did this frame (merged into `FrameStats`).
#[derive(Clone, Debug, Default)]
pub struct RenderReport {
    /// Views rendered (see `FrameStats::views` for which fields are sums over them).
    pub views: u32,
    pub draw_calls: u32,
    pub passes: u32,
    /// The names of the frame's passes in recording order (`render::pass` counts them).
    pub pass_names: Vec<&'static str>,
    pub pipeline_key: String,
    pub lights_uploaded: bool,
    /// The concrete mode that drew the frame (`Auto` resolved).
    pub mode: RenderMode,
    /// Lights that did not fit a tile/cluster list (tiled and clustered modes).
    pub light_list_overflow: u32,
    /// Shadow views rendered into the atlas this frame (the rest were cached).
    pub shadow_views_rendered: u32,
    /// Stale shadow views the update budget left for a later frame.
    pub shadow_views_deferred: u32,
    /// MSAA samples the frame was drawn with (1 where the mode cannot, see `set_msaa`).
    pub msaa_samples: u32,
    /// Pipelines drawn this frame as a stand-in while the exact one compiles (a superset
    /// variant, or 1× while the MSAA pipelines compile; `render::pipeline_cache`).
    pub fallback_pipelines: u32,
}

/// Linear radiance read back from the HDR target.
#[derive(Clone, Debug)]
pub struct HdrImage {
    pub width: u32,
    pub height: u32,
    /// RGB radiance in nits (exposure removed), row-major, top row first.
    pub rgb: Vec<[f32; 3]>,
}

impl HdrImage {
    pub fn at(&self, x: u32, y: u32) -> [f32; 3] {
        self.rgb[(y * self.width + x) as usize]
    }
}
