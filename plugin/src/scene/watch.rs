//! Hot reload of a RON scene file: a watcher ([`SceneWatcher`], on the `notify` crate) and a
//! reloader ([`HotReload`]) that swaps the spawned scene only when the new text loads and spawns.
//!
//! Consumes a scene file path, file-system events (inotify, FSEvents, ReadDirectoryChanges
//! through `notify`) and the game's `World`; produces [`ReloadEvent`]s: either the new scene,
//! spawned in place of the old one, or the error with `file:line:column` while the last good
//! scene keeps running (nothing is despawned before the new scene has spawned).
//!
//! ```text
//! editor saves ─▶ notify event ─▶ SceneWatcher::poll (debounced, re-read) ─▶ text
//!   text ─▶ load_scene_str ─err─▶ ReloadEvent::Failed("scene.ron:12:5: …"), world untouched
//!        └─ok─▶ spawn_scene ─ok─▶ despawn the old entities ─▶ ReloadEvent::Reloaded
//! ```
//!
//! The watcher watches the file's *directory*: editors that save by writing a temporary file
//! and renaming it over the original (vim, most IDEs) replace the inode a file watch would
//! follow. Lights and objects added by other code (e.g. the inspector's "Add") are not part of
//! the [`SpawnedScene`] and survive a reload; the camera entity survives too while the file's
//! `camera` did not change, so a game's view and camera handle stay put.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use notify::{EventKind, RecursiveMode, Watcher};

use super::{SceneDesc, SpawnedScene, despawn_scene, load_scene_str, spawn_scene, with_position};

/// How long the file must be quiet before it is read: an editor's save is often several
/// events (truncate, write, close, rename) and reading after the first may see half a file.
/// Well under the one second a reload may take.
pub const DEBOUNCE: Duration = Duration::from_millis(60);
/// A save by rename leaves the path missing for a moment; only a file still missing after
/// this long is reported.
const MISSING_GRACE: Duration = Duration::from_millis(1500);

/// Reports when one file's contents changed.
pub struct SceneWatcher {
    path: PathBuf,
    file_name: OsString,
    rx: Receiver<notify::Result<notify::Event>>,
    // Kept alive: dropping it stops the watch.
    _watcher: notify::RecommendedWatcher,
    /// The time of the latest event not yet answered by a read.
    last_event: Option<Instant>,
    /// The text last returned (or present at start): an event that leaves the text as it was
    /// (a `touch`, a save without changes) is not a change.
    last_text: Option<String>,
}

impl SceneWatcher {
    /// Starts watching `path` (which should exist; its directory must).
    pub fn new(path: &Path) -> Result<Self, String> {
        let file_name = path
            .file_name()
            .ok_or_else(|| format!("{}: not a file path", path.display()))?
            .to_owned();
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let (tx, rx) = channel();
        let mut watcher = notify::recommended_watcher(tx)
            .map_err(|e| format!("{}: cannot watch: {e}", path.display()))?;
        watcher
            .watch(&dir, RecursiveMode::NonRecursive)
            .map_err(|e| format!("{}: cannot watch: {e}", dir.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            file_name,
            rx,
            _watcher: watcher,
            last_event: None,
            last_text: std::fs::read_to_string(path).ok(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Non-blocking: the file's new text once its events have settled for [`DEBOUNCE`],
    /// `Err` when it cannot be read (or the watch failed), `None` when nothing changed.
    pub fn poll(&mut self) -> Option<Result<String, String>> {
        while let Ok(event) = self.rx.try_recv() {
            match event {
                Ok(e) if self.concerns_file(&e) => self.last_event = Some(Instant::now()),
                Ok(_) => {}
                Err(e) => return Some(Err(format!("{}: watch error: {e}", self.path.display()))),
            }
        }
        let since = self.last_event?.elapsed();
        if since < DEBOUNCE {
            return None;
        }
        match std::fs::read_to_string(&self.path) {
            Ok(text) => {
                self.last_event = None;
                if self.last_text.as_ref() == Some(&text) {
                    return None;
                }
                self.last_text = Some(text.clone());
                Some(Ok(text))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && since < MISSING_GRACE => None,
            Err(e) => {
                self.last_event = None;
                Some(Err(format!(
                    "{}: cannot read scene: {e}",
                    self.path.display()
                )))
            }
        }
    }

    /// Records `text` as the file's contents (after the game itself wrote the file), so the
    /// events of that write are not reported as a change.
    pub fn note_written(&mut self, text: String) {
        self.last_text = Some(text);
    }

    fn concerns_file(&self, e: &notify::Event) -> bool {
        // Opening or reading the file (our own read included) is not a change.
        !matches!(e.kind, EventKind::Access(_))
            && e.paths
                .iter()
                .any(|p| p.file_name() == Some(self.file_name.as_os_str()))
    }
}

/// What one [`HotReload::poll`] did.
#[derive(Clone, Debug, PartialEq)]
pub enum ReloadEvent {
    /// The file changed and its scene now runs in place of the old one. `camera_changed`: the
    /// file's camera changed, so [`HotReload::spawned`]`.camera` is a new entity.
    Reloaded {
        camera_changed: bool,
        /// From the last file event to the new scene spawned.
        took: Duration,
    },
    /// The file changed but does not load; the last good scene keeps running. The message
    /// starts with `file:line:column` wherever the position is known.
    Failed(String),
    /// The file changed back to the scene that is running (e.g. a broken edit was undone):
    /// the error is cleared, nothing respawned.
    Recovered,
}

/// A scene spawned from a file, reloaded when the file changes.
pub struct HotReload {
    watcher: SceneWatcher,
    assets_root: PathBuf,
    /// The scene running now (the last one that loaded and spawned).
    pub desc: SceneDesc,
    pub spawned: SpawnedScene,
    error: Option<String>,
}

impl HotReload {
    /// Loads and spawns the scene at `path` (assets under `assets_root`), then watches it.
    pub fn load(world: &mut World, path: &Path, assets_root: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read scene: {e}", path.display()))?;
        let origin = path.display().to_string();
        let desc = load_scene_str(&text, &origin, assets_root)
            .map_err(|e| with_position(&text, &origin, &e))?;
        let spawned = spawn_scene(world, &desc, assets_root)
            .map_err(|e| with_position(&text, &origin, &e))?;
        Self::adopt(path, assets_root, desc, spawned)
    }

    /// Watches `path` for a scene the caller already loaded (`desc`) and spawned (`spawned`).
    pub fn adopt(
        path: &Path,
        assets_root: &Path,
        desc: SceneDesc,
        spawned: SpawnedScene,
    ) -> Result<Self, String> {
        Ok(Self {
            watcher: SceneWatcher::new(path)?,
            assets_root: assets_root.to_path_buf(),
            desc,
            spawned,
            error: None,
        })
    }

    pub fn path(&self) -> &Path {
        self.watcher.path()
    }

    /// Why the file's current text is not running (with `file:line:column`), if it is not.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Records that the game wrote `desc` (as `text`) to the file, e.g. the inspector's Save:
    /// it is the running scene and its file events are not a change.
    pub fn note_saved(&mut self, desc: SceneDesc, text: String) {
        self.desc = desc;
        self.watcher.note_written(text);
        self.error = None;
    }

    /// Call once a frame: applies a settled change of the file to `world`.
    pub fn poll(&mut self, world: &mut World) -> Option<ReloadEvent> {
        let started = Instant::now();
        let text = match self.watcher.poll()? {
            Ok(text) => text,
            Err(e) => return Some(self.fail(e)),
        };
        let origin = self.watcher.path().display().to_string();
        let desc = match load_scene_str(&text, &origin, &self.assets_root) {
            Ok(d) => d,
            Err(e) => return Some(self.fail(with_position(&text, &origin, &e))),
        };
        if desc == self.desc {
            return self.error.take().map(|_| {
                log::info!("{origin}: back to the running scene");
                ReloadEvent::Recovered
            });
        }
        // Spawning is all-or-nothing: on error the world is exactly as it was.
        let mut spawned = match spawn_scene(world, &desc, &self.assets_root) {
            Ok(s) => s,
            Err(e) => return Some(self.fail(with_position(&text, &origin, &e))),
        };
        let camera_changed = desc.camera != self.desc.camera;
        let mut old = std::mem::replace(&mut self.spawned, spawned.clone());
        if !camera_changed {
            // Keep the running camera (the player may have moved it); drop the new one.
            world.despawn(spawned.camera);
            spawned.camera = old.camera;
            self.spawned.camera = old.camera;
            old.camera = Entity::PLACEHOLDER;
        }
        despawn_scene(world, &old);
        self.desc = desc;
        self.error = None;
        log::info!("{origin}: reloaded");
        Some(ReloadEvent::Reloaded {
            camera_changed,
            took: started.elapsed(),
        })
    }

    fn fail(&mut self, message: String) -> ReloadEvent {
        log::error!("{message} (the last good scene keeps running)");
        self.error = Some(message.clone());
        ReloadEvent::Failed(message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{LuminousIntensity, PointLight};
    use crate::scene::tests::{count, temp_dir};

    const SCENE: &str = "(
    camera: (position: (0, 2, 8), look_at: (0, 0, 0)),
    lights: [
        Point(name: \"lamp\", position: (0, 2, 0), intensity: Lumens(INTENSITY), range_m: 6),
    ],
    objects: [(name: \"floor\", mesh: Plane(4, 4))],
)
";

    fn scene(lumens: &str) -> String {
        SCENE.replace("INTENSITY", lumens)
    }

    /// Writes like an editor that saves in place.
    fn write(path: &Path, text: &str) -> Instant {
        std::fs::write(path, text).unwrap();
        Instant::now()
    }

    /// Polls until an event arrives (5 s at most); the event and the time since `since`.
    fn wait(reload: &mut HotReload, world: &mut World, since: Instant) -> (ReloadEvent, Duration) {
        while since.elapsed() < Duration::from_secs(5) {
            if let Some(e) = reload.poll(world) {
                return (e, since.elapsed());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        panic!("no reload within 5 s of the write");
    }

    fn lamp_lumens(world: &mut World) -> Vec<LuminousIntensity> {
        let mut q = world.query::<(&PointLight, &Name)>();
        q.iter(world)
            .filter(|(_, n)| n.as_str() == "lamp")
            .map(|(l, _)| l.intensity)
            .collect()
    }

    #[test]
    fn change_reloads_and_a_broken_edit_keeps_the_last_good_scene() {
        let dir = temp_dir("hot-reload");
        let path = dir.join("scene.ron");
        std::fs::write(&path, scene("800")).unwrap();
        let mut world = World::new();
        let mut reload = HotReload::load(&mut world, &path, &dir).unwrap();
        let camera = reload.spawned.camera;
        assert_eq!(lamp_lumens(&mut world), [LuminousIntensity::Lumens(800.0)]);

        // A changed scene arrives, replaces the old lamp (not adding a second) and keeps the
        // camera entity, whose description did not change.
        let t = write(&path, &scene("2500"));
        let (event, latency) = wait(&mut reload, &mut world, t);
        assert!(
            matches!(
                event,
                ReloadEvent::Reloaded {
                    camera_changed: false,
                    ..
                }
            ),
            "{event:?}"
        );
        // The issue asks for a reload within a second; measured ~70 ms (60 ms debounce).
        assert!(latency < Duration::from_secs(1), "{latency:?}");
        println!("reload latency after the write: {latency:?}");
        assert_eq!(lamp_lumens(&mut world), [LuminousIntensity::Lumens(2500.0)]);
        assert_eq!(reload.spawned.camera, camera);
        assert!(world.get_entity(camera).is_ok());
        assert_eq!(count::<crate::mesh::Mesh3d>(&mut world), 1);

        // A syntax error: reported with file:line:column, nothing in the world changes.
        let broken = scene("2500").replace("range_m: 6", "range_m: 6 oops");
        let t = write(&path, &broken);
        let (event, _) = wait(&mut reload, &mut world, t);
        let ReloadEvent::Failed(msg) = event else {
            panic!("{event:?}")
        };
        assert!(msg.starts_with(&format!("{}:4:", path.display())), "{msg}");
        let col: usize = msg.split(':').nth(2).unwrap().parse().unwrap();
        assert!(col > 60, "column of `oops`: {msg}");
        assert_eq!(reload.error(), Some(msg.as_str()));
        assert_eq!(lamp_lumens(&mut world), [LuminousIntensity::Lumens(2500.0)]);
        assert_eq!(count::<crate::mesh::Mesh3d>(&mut world), 1);
        assert_eq!(count::<crate::camera::Camera>(&mut world), 1);

        // A bad value (negative intensity) is located too, at the field in the lamp's entry.
        let t = write(&path, &scene("-5"));
        let (event, _) = wait(&mut reload, &mut world, t);
        let ReloadEvent::Failed(msg) = event else {
            panic!("{event:?}")
        };
        let col = SCENE.lines().nth(3).unwrap().find("intensity").unwrap() + 1;
        assert!(
            msg.starts_with(&format!(
                "{}:4:{col}: lights[0].intensity (light \"lamp\"): ",
                path.display()
            )),
            "{msg}"
        );
        assert_eq!(lamp_lumens(&mut world), [LuminousIntensity::Lumens(2500.0)]);

        // Undoing the edit clears the error without respawning.
        let lamp = reload.spawned.lights[0];
        let t = write(&path, &scene("2500"));
        let (event, _) = wait(&mut reload, &mut world, t);
        assert_eq!(event, ReloadEvent::Recovered);
        assert_eq!(reload.error(), None);
        assert_eq!(reload.spawned.lights[0], lamp);
    }

    #[test]
    fn save_by_rename_is_seen_and_a_camera_change_respawns_it() {
        let dir = temp_dir("hot-reload-rename");
        let path = dir.join("scene.ron");
        std::fs::write(&path, scene("800")).unwrap();
        let mut world = World::new();
        let mut reload = HotReload::load(&mut world, &path, &dir).unwrap();
        let camera = reload.spawned.camera;
        let tmp = dir.join(".scene.ron.swp");
        std::fs::write(&tmp, scene("900").replace("(0, 2, 8)", "(1, 2, 8)")).unwrap();
        let t = Instant::now();
        std::fs::rename(&tmp, &path).unwrap();
        let (event, _) = wait(&mut reload, &mut world, t);
        assert!(
            matches!(
                event,
                ReloadEvent::Reloaded {
                    camera_changed: true,
                    ..
                }
            ),
            "{event:?}"
        );
        assert_ne!(reload.spawned.camera, camera);
        assert!(world.get_entity(camera).is_err());
        assert_eq!(count::<crate::camera::Camera>(&mut world), 1);
        assert_eq!(lamp_lumens(&mut world), [LuminousIntensity::Lumens(900.0)]);
    }
}
