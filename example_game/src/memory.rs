//! `memory`: GPU bytes per pixel of every render mode's screen-sized targets, with the driver
//! workarounds on and off (`antumbra::render::workarounds`), and what the adapter's probe
//! chose.
//!
//! Consumes `--size`; renders one frame of the many-lights scene (N = 16) per mode, MSAA
//! setting and workaround setting, and prints `Renderer::screen_bytes_per_px` of the textures
//! that frame allocated: one line `memory mode=NAME msaa=N bytes_per_px=B workarounds=on|off`
//! each, after one `probe …` line. `docs/driver-workarounds.md` holds the table.

use antumbra::render::workarounds::Workarounds;
use antumbra::render::{RenderMode, Renderer};

use crate::args::MemoryArgs;
use crate::setup::Game;

pub fn run(args: &MemoryArgs) -> Result<(), String> {
    let size = args.size;
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    let info = renderer
        .context
        .as_ref()
        .map(|c| c.adapter.get_info())
        .ok_or("no adapter info")?;
    let on_off = |b: bool| if b { "on" } else { "off" };
    let chosen = renderer.workarounds();
    let probe = renderer.blend_probe();
    println!(
        "probe adapter={:?} driver={:?} driver_info={:?} device_type={:?} blend_bias_ulp_per_add={} blend_mean_rel={} truncates={} deferred_remainder={} multipass_accumulators={} debug_labels_crash={}",
        info.name,
        info.driver,
        info.driver_info,
        info.device_type,
        probe.map_or("n/a".into(), |p| format!("{:.4}", p.bias_ulp_per_add)),
        probe.map_or("n/a".into(), |p| format!("{:.6}", p.mean_rel)),
        probe.map_or("n/a", |p| on_off(p.truncates())),
        on_off(chosen.deferred_remainder),
        on_off(chosen.multipass_accumulators),
        on_off(antumbra::render::workarounds::debug_labels_crash(&info)),
    );
    let mut game = Game::many_lights(16, size)?;
    game.advance(0.0);
    for mode in RenderMode::ALL {
        let samples: &[u32] = if mode.supports_msaa() { &[1, 4] } else { &[1] };
        for &msaa in samples {
            for (name, w) in [("on", Workarounds::ALL), ("off", Workarounds::NONE)] {
                renderer.set_workarounds(w);
                renderer.set_msaa(1).map_err(|e| e.to_string())?;
                renderer.set_mode(mode);
                renderer.set_msaa(msaa).map_err(|e| e.to_string())?;
                renderer
                    .render_world_to_image(&mut game.world, size.x, size.y)
                    .map_err(|e| e.to_string())?;
                println!(
                    "memory mode={mode} msaa={msaa} bytes_per_px={} workarounds={name}",
                    renderer.screen_bytes_per_px()
                );
            }
        }
    }
    Ok(())
}
