//! The example game's renderer keys: `M` MSAA 1× ↔ 4×, `F2` the next debug view, `C` the
//! cascade tint (`ShadowDebug::Cascades`).
//!
//! Consumes a key press and the `Renderer`; produces the renderer's new setting and a notice
//! (what changed, or the renderer's refusal, e.g. MSAA in a deferred mode) that the window
//! shows in its title for a few seconds and prints on the console.

use std::time::{Duration, Instant};

use antumbra::render::mode::DebugView;
use antumbra::render::shadow::ShadowDebug;
use antumbra::render::{RenderMode, Renderer};
use winit::keyboard::KeyCode;

/// Every key of the window, printed when it opens and in `example_game help`.
pub const HELP: &str = "\
keys: left-drag/wheel orbit+zoom; WASD Q/E Shift fly (F toggles fly/orbit); right-drag look;
      click a light or L (screen centre) / G (all) toggle lights; T torch; P pause / N skip
      day-night; 1-7 render mode, 0 auto; M MSAA 1x/4x; F2 next debug view; C cascade tint;
      F1 inspector; Esc quit";

/// How long a notice stays in the title.
const NOTICE_FOR: Duration = Duration::from_secs(4);

#[derive(Default)]
pub struct RenderKeys {
    cascades: bool,
    notice: Option<(String, Instant)>,
}

impl RenderKeys {
    /// Handles `code` if it is one of ours; returns the notice.
    pub fn key(&mut self, renderer: &mut Renderer, code: KeyCode) -> Option<String> {
        let msg = match code {
            KeyCode::KeyM => {
                let samples = if renderer.msaa() == 1 { 4 } else { 1 };
                match renderer.set_msaa(samples) {
                    Ok(()) => format!("MSAA {samples}×"),
                    Err(e) => format!("MSAA refused: {e}"),
                }
            }
            KeyCode::F2 => {
                let view = next_debug_view(renderer.debug_view(), renderer.mode());
                match renderer.set_debug_view(view) {
                    Ok(()) => format!("debug view: {view}"),
                    Err(e) => format!("debug view refused: {e}"),
                }
            }
            KeyCode::KeyC => {
                self.cascades = !self.cascades;
                renderer.set_shadow_debug(if self.cascades {
                    ShadowDebug::Cascades
                } else {
                    ShadowDebug::Off
                });
                format!(
                    "cascade debug view {}",
                    if self.cascades { "on" } else { "off" }
                )
            }
            _ => return None,
        };
        self.notice = Some((msg.clone(), Instant::now()));
        Some(msg)
    }

    /// The notice while it is fresh (for the title).
    pub fn notice(&self) -> Option<&str> {
        self.notice
            .as_ref()
            .filter(|(_, at)| at.elapsed() < NOTICE_FOR)
            .map(|(m, _)| m.as_str())
    }
}

/// The next view after `current` in `DebugView::ALL` order that `mode` shows, wrapping to
/// `None` (the lit image), which every mode shows.
pub fn next_debug_view(current: DebugView, mode: RenderMode) -> DebugView {
    let all = DebugView::ALL;
    let at = all.iter().position(|v| *v == current).unwrap_or(0);
    (1..=all.len())
        .map(|k| all[(at + k) % all.len()])
        .find(|v| v.available_in(mode))
        .unwrap_or(DebugView::None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f2_cycles_through_the_views_the_mode_shows() {
        let mut v = DebugView::None;
        let mut seen = Vec::new();
        for _ in 0..5 {
            v = next_debug_view(v, RenderMode::Deferred);
            seen.push(v);
        }
        use DebugView::*;
        assert_eq!(seen, [Depth, Normal, BaseColor, MetallicRoughness, None]);
        assert_eq!(next_debug_view(None, RenderMode::Forward), None);
        assert_eq!(
            next_debug_view(None, RenderMode::Clustered),
            ClusterLightCount
        );
    }
}
