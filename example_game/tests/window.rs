//! The example game in a real window: an Xvfb X server (started here), the built
//! `example_game` binary with `--inspector --screenshot-after N --out FILE`, and checks that
//! its screenshot of its own window shows both the lit scene and the inspector panel.
//!
//! Consumes `Xvfb` from `PATH` (`.ci/run` installs it; without it the test fails and says
//! how to install it) and a Vulkan driver (lavapipe here); produces `window.png` in the
//! target directory's `tmp/` (kept for looking at) and test results.
//!
//! This lives in `example_game/tests/` rather than the `tests/` crate because only a test of
//! the binary's own package gets `CARGO_BIN_EXE_example_game` (cargo builds the binary for it).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const WIDTH: u32 = 640;
const HEIGHT: u32 = 360;
const FRAMES: u32 = 5;

/// The X server, killed when dropped (also when an assertion fails).
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn find_in_path(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(name))
            .find(|p| p.is_file())
    })
}

/// Starts Xvfb on the first free display from :90 and waits for its socket.
fn start_xvfb() -> Xvfb {
    let xvfb = find_in_path("Xvfb").unwrap_or_else(|| {
        panic!(
            "Xvfb is not installed, so the real-window test cannot run: \
             `apt-get install -y xvfb xauth` (.ci/run does this)"
        )
    });
    for n in 90..190 {
        if Path::new(&format!("/tmp/.X{n}-lock")).exists() {
            continue;
        }
        let mut child = Command::new(&xvfb)
            .args([
                format!(":{n}"),
                "-screen".into(),
                "0".into(),
                "1024x768x24".into(),
                "-nolisten".into(),
                "tcp".into(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn Xvfb");
        let socket = format!("/tmp/.X11-unix/X{n}");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = child.try_wait() {
                break; // lost a race for this display: try the next
            }
            if Path::new(&socket).exists() {
                return Xvfb {
                    child,
                    display: format!(":{n}"),
                };
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
    panic!("Xvfb did not start on any display :90–:189");
}

/// Fractions of the pixels in columns `x0..x1`: (lit: some channel > 60, panel: within ±3 of
/// egui's dark panel grey 27, text: every channel > 150).
fn region_stats(img: &image::RgbaImage, x0: u32, x1: u32) -> (f64, f64, f64) {
    let (mut lit, mut panel, mut text, mut n) = (0u32, 0u32, 0u32, 0u32);
    for y in 0..img.height() {
        for x in x0..x1 {
            let [r, g, b, _] = img.get_pixel(x, y).0;
            n += 1;
            lit += (r.max(g).max(b) > 60) as u32;
            panel += [r, g, b].iter().all(|&c| c.abs_diff(27) <= 3) as u32;
            text += (r.min(g).min(b) > 150) as u32;
        }
    }
    let f = |c: u32| c as f64 / n as f64;
    (f(lit), f(panel), f(text))
}

/// Runs the game in the X server for `FRAMES` frames and returns its window screenshot.
fn screenshot(xvfb: &Xvfb, inspector: bool) -> image::RgbaImage {
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let name = if inspector {
        "window.png"
    } else {
        "window-no-inspector.png"
    };
    let out = out_dir.join(name);
    let _ = std::fs::remove_file(&out);
    let runtime = out_dir.join("xdg-runtime");
    std::fs::create_dir_all(&runtime).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_example_game"));
    if inspector {
        cmd.arg("--inspector");
    }
    let mut game = cmd
        .args(["--screenshot-after", &FRAMES.to_string()])
        .arg("--out")
        .arg(&out)
        .args(["--size", &format!("{WIDTH}x{HEIGHT}")])
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", &runtime)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn example_game");
    // A few frames of the showcase take ~1 s on lavapipe; allow for a loaded machine.
    let start = Instant::now();
    let status = loop {
        if let Some(s) = game.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(180) {
            let _ = game.kill();
            panic!("example_game did not exit within 180 s of starting");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let output = game.wait_with_output().unwrap();
    let log = format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(status.success(), "example_game failed: {status}\n{log}");
    println!(
        "example_game (inspector: {inspector}) ran {FRAMES} frames in {:.2?}",
        start.elapsed()
    );
    let img = image::open(&out)
        .unwrap_or_else(|e| panic!("no screenshot at {}: {e}\n{log}", out.display()))
        .to_rgba8();
    assert_eq!(img.dimensions(), (WIDTH, HEIGHT), "{log}");
    img
}

#[test]
fn window_screenshot_shows_the_scene_and_the_inspector() {
    let xvfb = start_xvfb();
    // The inspector is a right side panel 340 pt wide (1 px = 1 pt under Xvfb); the scene
    // fills the rest. Measured on lavapipe (2 cores), (lit, panel grey, text): scene region
    // (0.350, 0.000, 0.000); panel region (0.055, 0.862, 0.011) with the inspector open and
    // (0.304, 0.000, 0.024) without it. Thresholds sit between.
    let with = screenshot(&xvfb, true);
    let scene = region_stats(&with, 0, 240);
    let panel = region_stats(&with, WIDTH - 280, WIDTH);
    println!("inspector open: scene region (lit, panel grey, text) = {scene:.3?}");
    println!("inspector open: panel region (lit, panel grey, text) = {panel:.3?}");
    assert!(
        scene.0 > 0.15 && scene.1 < 0.2,
        "the scene region is not lit: (lit, panel grey, text) = {scene:?}; see target/tmp/window.png"
    );
    assert!(
        panel.1 > 0.5 && panel.2 > 0.004,
        "no inspector panel: (lit, panel grey, text) = {panel:?}; see target/tmp/window.png"
    );
    // Without --inspector the same region shows the scene: the check above can tell them apart.
    let without = screenshot(&xvfb, false);
    let bare = region_stats(&without, WIDTH - 280, WIDTH);
    println!("inspector closed: panel region (lit, panel grey, text) = {bare:.3?}");
    assert!(bare.1 < 0.2, "panel grey without the inspector: {bare:?}");
}
