//! `fuzz <ron|gltf|ies|image> [--count N] [--seed S]`: a seeded, structure-aware mutator over a
//! corpus of real files, fed to the plugin's loaders.
//!
//! Consumes the corpus (`assets/scenes/*.ron`, `assets/models/*.glb`, `assets/profiles/*.ies`,
//! `assets/textures/*` plus `tests/fuzz_corpus/`); produces one summary line per target:
//! `fuzz target=… inputs=… accepted=… rejected=… panics=… contained_panics=… slow=… unnamed_errors=…
//! max_alloc_mib=… over_cap=… rate_per_s=…`. A *panic* escaped the loader (caught here with
//! `catch_unwind`); a *contained panic* happened inside third-party code and was turned into an
//! error by the loader's own `catch_unwind` (counted by the panic hook). *slow*: inputs over 1 s.
//! *unnamed_errors*: rejections whose message does not name the file. Allocation sizes come from
//! the counting global allocator below (active only while a loader runs); the cap is
//! [`ALLOC_CAP`]. Inputs that panic, hang or exceed the cap are written to `target/fuzz-failures/`.
//!
//! Mutations (1–4 per input): truncation, bit flips, byte overwrites, numbers replaced by
//! NaN/Inf/negative/huge values, tokens replaced by wrong types, deep nesting, huge u32 counts in
//! binary headers, slice duplication. GLB files are mutated inside their JSON chunk and re-packed
//! with correct chunk lengths (so mutations reach the glTF validation, not just the header).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crate::args::FuzzArgs;

/// Largest single allocation a loader may make for one input (the image crate's own limit is
/// 512 MiB; ours are lower).
pub const ALLOC_CAP: u64 = 512 << 20;

/// Counts the largest allocation while `TRACKING` is set (the fuzz command only); otherwise a
/// plain pass-through to the system allocator.
pub struct CountingAlloc;

static TRACKING: AtomicBool = AtomicBool::new(false);
static MAX_ALLOC: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if TRACKING.load(Ordering::Relaxed) {
            MAX_ALLOC.fetch_max(layout.size() as u64, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if TRACKING.load(Ordering::Relaxed) {
            MAX_ALLOC.fetch_max(new_size as u64, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

static PANICS: AtomicU64 = AtomicU64::new(0);

/// xorshift64*: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "-1",
    "-0",
    "0",
    "1e-45",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999",
    "-2147483649",
    "1e308",
    "0x7fffffff",
    "",
];
const WRONG_TYPES: &[&str] = &[
    "\"str\"", "[]", "()", "{}", "true", "None", "Some(1)", ",", ":",
];

/// One mutation of `data` (text-aware where the bytes are text).
fn mutate_once(rng: &mut Rng, data: &mut Vec<u8>) {
    let len = data.len();
    match rng.below(9) {
        0 if len > 0 => data.truncate(rng.below(len)),
        1 if len > 0 => {
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(len);
                data[i] ^= 1 << rng.below(8);
            }
        }
        2 if len > 0 => {
            let i = rng.below(len);
            data[i] = [0u8, 0xff, 0x7f, 0x80, b'9', b'-', b'"'][rng.below(7)];
        }
        3 | 4 => {
            // Replace a number token.
            let starts: Vec<usize> = (0..len)
                .filter(|&i| {
                    data[i].is_ascii_digit() && (i == 0 || !data[i - 1].is_ascii_alphanumeric())
                })
                .collect();
            if let Some(&s) = starts.get(rng.below(starts.len())) {
                let mut e = s;
                while e < len && (data[e].is_ascii_digit() || b".eE-+".contains(&data[e])) {
                    e += 1;
                }
                let with = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
                data.splice(s..e, with.iter().copied());
            }
        }
        5 if len > 0 => {
            // A token of the wrong type at a random position.
            let i = rng.below(len);
            let with = WRONG_TYPES[rng.below(WRONG_TYPES.len())].as_bytes();
            let e = (i + 1 + rng.below(8)).min(len);
            data.splice(i..e, with.iter().copied());
        }
        6 => {
            // Deep nesting.
            let i = rng.below(len + 1);
            let depth = [64, 1000, 100_000][rng.below(3)];
            let open = [b'[', b'(', b'{'][rng.below(3)];
            data.splice(i..i, std::iter::repeat_n(open, depth));
        }
        7 if len >= 4 => {
            // A huge u32 count or length in a binary header.
            let i = rng.below(len / 4) * 4;
            let v: u32 = [u32::MAX, 0x7fff_ffff, 0x1000_0000, 0, 1 << 24][rng.below(5)];
            data[i..i + 4].copy_from_slice(&v.to_le_bytes());
        }
        _ if len > 0 => {
            // Duplicate a slice.
            let a = rng.below(len);
            let b = (a + rng.below(256)).min(len);
            let piece = data[a..b].to_vec();
            let at = rng.below(len);
            data.splice(at..at, piece);
        }
        _ => data.extend_from_slice(b"0"),
    }
}

/// GLB: (JSON chunk, BIN chunk) when `data` is a well-formed GLB container.
fn split_glb(data: &[u8]) -> Option<(Vec<u8>, Vec<u8>)> {
    let u32_at = |i: usize| {
        data.get(i..i + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if !data.starts_with(b"glTF") {
        return None;
    }
    let json_len = u32_at(12)?;
    let json = data.get(20..20 + json_len)?.to_vec();
    let bin_at = 20 + json_len;
    let bin = match u32_at(bin_at) {
        Some(n) => data.get(bin_at + 8..bin_at + 8 + n)?.to_vec(),
        None => Vec::new(),
    };
    Some((json, bin))
}

fn pack_glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |v: &[u8], with: u8| {
        let mut v = v.to_vec();
        while !v.len().is_multiple_of(4) {
            v.push(with);
        }
        v
    };
    let (json, bin) = (pad(json, b' '), pad(bin, 0));
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// 1–4 mutations of a corpus file.
pub fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let n = 1 + rng.below(4);
    if let Some((mut json, mut bin)) = split_glb(seed).filter(|_| rng.below(10) < 7) {
        for _ in 0..n {
            if rng.below(5) == 0 {
                mutate_once(rng, &mut bin);
            } else {
                mutate_once(rng, &mut json);
            }
        }
        return pack_glb(&json, &bin);
    }
    let mut data = seed.to_vec();
    for _ in 0..n {
        mutate_once(rng, &mut data);
    }
    data
}

/// What one loader said about one input.
pub enum Verdict {
    Accepted,
    /// The error message (must name the file).
    Rejected(String),
}

/// A loader under test: its corpus and how to feed it bytes (`scratch` is a private folder).
pub struct Target {
    pub name: &'static str,
    pub corpus: Vec<(String, Vec<u8>)>,
    /// The file name the loader sees (its errors must contain it).
    pub file_name: String,
    pub run: fn(&[u8], &Path, &str) -> Verdict,
}

fn read_dir_files(dir: &Path, exts: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| {
                    p.extension()
                        .is_some_and(|x| exts.iter().any(|e| x.eq_ignore_ascii_case(e)))
                })
                .filter_map(|p| Some((p.display().to_string(), std::fs::read(&p).ok()?)))
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run_ron(bytes: &[u8], scratch: &Path, file: &str) -> Verdict {
    let text = String::from_utf8_lossy(bytes);
    // The seeds are the shipped scenes, whose paths are relative to their folder.
    let root = repo_root().join("assets/scenes");
    match antumbra::scene::load_scene_str(&text, file, &root) {
        Ok(desc) => {
            // Accepted scenes are spawned too (meshes, glTF, textures decoded).
            let mut world = bevy_ecs::world::World::new();
            match antumbra::scene::spawn_scene(&mut world, &desc, &root) {
                Ok(_) => Verdict::Accepted,
                Err(e) => Verdict::Rejected(format!("{file}: {e}")),
            }
        }
        Err(e) => {
            let _ = scratch;
            Verdict::Rejected(e.to_string())
        }
    }
}

fn run_gltf(bytes: &[u8], scratch: &Path, file: &str) -> Verdict {
    let path = scratch.join(file);
    if std::fs::write(&path, bytes).is_err() {
        return Verdict::Rejected(format!("{file}: scratch write failed"));
    }
    match antumbra::scene::gltf::load_gltf(&path, None) {
        Ok(_) => Verdict::Accepted,
        Err(e) => Verdict::Rejected(e.to_string()),
    }
}

fn run_ies(bytes: &[u8], _scratch: &Path, file: &str) -> Verdict {
    match antumbra::photometry::ies::IesFile::parse(bytes, file) {
        Ok(_) => Verdict::Accepted,
        Err(e) => Verdict::Rejected(e.to_string()),
    }
}

/// Images: OpenEXR and Radiance .hdr environment maps (`EnvironmentMap::load`) and 8-bit
/// base-colour textures (decoded by `spawn_scene` for a one-object scene), chosen by the
/// input's magic bytes.
fn run_image(bytes: &[u8], scratch: &Path, file: &str) -> Verdict {
    let path = scratch.join(file);
    if std::fs::write(&path, bytes).is_err() {
        return Verdict::Rejected(format!("{file}: scratch write failed"));
    }
    if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01])
        || bytes.len() < 8
        || !bytes.starts_with(b"\x89PNG")
    {
        return match antumbra::environment::EnvironmentMap::load(&path) {
            Ok(_) => Verdict::Accepted,
            Err(e) => Verdict::Rejected(e.to_string()),
        };
    }
    let mut desc = antumbra::scene::many_lights_scene(0);
    desc.objects.truncate(1);
    desc.objects[0].material = Some(antumbra::scene::MaterialDesc {
        base_color_texture: Some(file.to_owned()),
        ..Default::default()
    });
    let mut world = bevy_ecs::world::World::new();
    match antumbra::scene::spawn_scene(&mut world, &desc, scratch) {
        Ok(_) => Verdict::Accepted,
        Err(e) => Verdict::Rejected(e.to_string()),
    }
}

pub fn targets() -> Vec<Target> {
    let root = repo_root();
    let extra = root.join("tests/fuzz_corpus");
    let mut ron = read_dir_files(&root.join("assets/scenes"), &["ron"]);
    ron.extend(read_dir_files(&extra, &["ron"]));
    let mut gltf = read_dir_files(&root.join("assets/models"), &["glb", "gltf"]);
    gltf.extend(read_dir_files(&extra, &["glb", "gltf"]));
    let mut ies = read_dir_files(&root.join("assets/profiles"), &["ies"]);
    ies.extend(read_dir_files(&extra, &["ies"]));
    let mut image = read_dir_files(&root.join("assets/textures"), &["exr", "hdr", "png"]);
    image.extend(read_dir_files(&extra, &["exr", "hdr", "png"]));
    // A tiny EXR written by the plugin itself (fast to decode, so most inputs go deep).
    let tiny = std::env::temp_dir().join(format!("antumbra-fuzz-seed-{}.exr", std::process::id()));
    let map = antumbra::environment::EnvironmentMap::from_fn(8, 4, |d| d.abs() * 10.0);
    if map.save_exr(&tiny).is_ok() {
        if let Ok(bytes) = std::fs::read(&tiny) {
            image.push(("generated 8x4.exr".into(), bytes));
        }
        let _ = std::fs::remove_file(&tiny);
    }
    // And a Radiance .hdr with RLE scanlines (the encoder compresses widths 8..32768).
    let rgb: Vec<image::Rgb<f32>> = (0..16 * 8)
        .map(|i| image::Rgb([i as f32 * 0.5, 1.0, 100.0]))
        .collect();
    let mut hdr = Vec::new();
    if image::codecs::hdr::HdrEncoder::new(&mut hdr)
        .encode(&rgb, 16, 8)
        .is_ok()
    {
        image.push(("generated 16x8.hdr".into(), hdr));
    }
    vec![
        Target {
            name: "ron",
            corpus: ron,
            file_name: "fuzz_input.ron".into(),
            run: run_ron,
        },
        Target {
            name: "gltf",
            corpus: gltf,
            file_name: "fuzz_input.glb".into(),
            run: run_gltf,
        },
        Target {
            name: "ies",
            corpus: ies,
            file_name: "fuzz_input.ies".into(),
            run: run_ies,
        },
        Target {
            name: "image",
            corpus: image,
            file_name: "fuzz_input.img".into(),
            run: run_image,
        },
    ]
}

/// Counts of one fuzz run.
#[derive(Default, Debug)]
pub struct Summary {
    pub inputs: u64,
    pub accepted: u64,
    pub rejected: u64,
    pub panics: u64,
    pub contained_panics: u64,
    pub slow: u64,
    pub unnamed_errors: u64,
    pub max_alloc: u64,
    pub over_cap: u64,
    pub seconds: f64,
}

/// Feeds one input to `target`; returns (verdict or None on panic, duration, largest allocation).
pub fn feed(target: &Target, input: &[u8], scratch: &Path) -> (Option<Verdict>, Duration, u64) {
    MAX_ALLOC.store(0, Ordering::Relaxed);
    TRACKING.store(true, Ordering::Relaxed);
    let start = Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        (target.run)(input, scratch, &target.file_name)
    }));
    let elapsed = start.elapsed();
    TRACKING.store(false, Ordering::Relaxed);
    (result.ok(), elapsed, MAX_ALLOC.load(Ordering::Relaxed))
}

/// Runs `count` mutated inputs through `target`, saving failures under `failures`.
pub fn fuzz(target: &Target, count: u64, seed: u64, scratch: &Path, failures: &Path) -> Summary {
    let mut rng = Rng::new(seed);
    let mut s = Summary::default();
    let start = Instant::now();
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {
        PANICS.fetch_add(1, Ordering::Relaxed);
    }));
    for i in 0..count {
        let (_, seed_bytes) = &target.corpus[rng.below(target.corpus.len())];
        let input = mutate(&mut rng, seed_bytes);
        let panics_before = PANICS.load(Ordering::Relaxed);
        let (verdict, elapsed, max_alloc) = feed(target, &input, scratch);
        let hook_panics = PANICS.load(Ordering::Relaxed) - panics_before;
        s.inputs += 1;
        s.max_alloc = s.max_alloc.max(max_alloc);
        let mut failed = None;
        match verdict {
            None => {
                s.panics += 1;
                failed = Some("panic");
            }
            Some(Verdict::Accepted) => s.accepted += 1,
            Some(Verdict::Rejected(msg)) => {
                s.rejected += 1;
                if !msg.contains(&target.file_name) {
                    s.unnamed_errors += 1;
                    if s.unnamed_errors <= 3 {
                        eprintln!("fuzz {}: error without the file name: {msg}", target.name);
                    }
                }
            }
        }
        if hook_panics > 0 && failed.is_none() {
            s.contained_panics += 1;
            failed = Some("contained-panic");
        }
        if elapsed > Duration::from_secs(1) {
            s.slow += 1;
            failed = Some("slow");
        }
        if max_alloc > ALLOC_CAP {
            s.over_cap += 1;
            failed = Some("alloc");
        }
        if let Some(kind) = failed {
            let _ = std::fs::create_dir_all(failures);
            let _ = std::fs::write(
                failures.join(format!("{}-{kind}-{seed}-{i}.bin", target.name)),
                &input,
            );
        }
        if (i + 1) % 100_000 == 0 {
            eprintln!(
                "fuzz {}: {} inputs, {:.0}/s",
                target.name,
                i + 1,
                (i + 1) as f64 / start.elapsed().as_secs_f64()
            );
        }
    }
    std::panic::set_hook(hook);
    s.seconds = start.elapsed().as_secs_f64();
    s
}

pub fn run(args: &FuzzArgs) -> Result<(), String> {
    let which = &args.target;
    let target = targets()
        .into_iter()
        .find(|t| t.name == which)
        .ok_or(format!(
            "unknown fuzz target {which:?}; expected ron, gltf, ies or image"
        ))?;
    if target.corpus.is_empty() {
        return Err(format!("fuzz {which}: empty corpus"));
    }
    let count = args.count;
    let scratch =
        std::env::temp_dir().join(format!("antumbra-fuzz-{}-{which}", std::process::id()));
    std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    let s = fuzz(
        &target,
        count,
        args.seed,
        &scratch,
        &repo_root().join("target/fuzz-failures"),
    );
    let _ = std::fs::remove_dir_all(&scratch);
    println!(
        "fuzz target={which} seed={} corpus={} inputs={} accepted={} rejected={} panics={} contained_panics={} slow={} unnamed_errors={} max_alloc_mib={:.1} over_cap={} seconds={:.1} rate_per_s={:.0}",
        args.seed,
        target.corpus.len(),
        s.inputs,
        s.accepted,
        s.rejected,
        s.panics,
        s.contained_panics,
        s.slow,
        s.unnamed_errors,
        s.max_alloc as f64 / (1 << 20) as f64,
        s.over_cap,
        s.seconds,
        s.inputs as f64 / s.seconds.max(1e-9)
    );
    if s.panics + s.contained_panics + s.slow + s.over_cap + s.unnamed_errors > 0 {
        return Err(format!(
            "fuzz {which}: failures written to target/fuzz-failures/"
        ));
    }
    Ok(())
}
