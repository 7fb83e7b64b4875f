//! Headless mode: render the scene offscreen for `--frames` frames and write the last as PNG.

use crate::args::RunArgs;
use crate::setup::Game;

pub fn run(args: &RunArgs) -> Result<(), String> {
    let size = args.size;
    let mut game = Game::load(&args.scene, size, true)?;
    let mut renderer = antumbra::render::Renderer::headless().map_err(|e| e.to_string())?;
    renderer.set_mode(args.render_mode(game.scene_mode));
    println!(
        "adapter: {} mode: {}",
        renderer.adapter_name(),
        renderer.mode()
    );
    let mut image = None;
    for _ in 0..args.frames.max(1) {
        game.advance(1.0 / 60.0);
        image = Some(
            renderer
                .render_world_to_image(&mut game.world, size.x, size.y)
                .map_err(|e| e.to_string())?,
        );
        renderer.wait_idle();
        println!(
            "{}",
            game.world
                .resource::<antumbra::stats::FrameStats>()
                .summary()
        );
    }
    let image = image.expect("at least one frame");
    image
        .save(&args.out)
        .map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("wrote {} ({}x{})", args.out.display(), size.x, size.y);
    Ok(())
}
