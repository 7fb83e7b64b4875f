//! No input may panic the IES parser or the profile built from it.
//!
//! Consumes the test files (every truncated prefix, and copies with random bytes replaced by
//! format-relevant characters) and random byte strings from a fixed-seed xorshift generator;
//! produces nothing but a failure naming the input that panicked.

use super::tests::FILES;
use super::*;

/// Parses `bytes` and, when that succeeds, exercises everything the profile offers.
fn exercise(bytes: &[u8]) {
    let Ok(f) = IesFile::parse(bytes, "fuzz") else {
        return;
    };
    let _ = f.lumens_relative_difference();
    for norm in [
        IesNormalization::None,
        IesNormalization::Peak,
        IesNormalization::Flux,
    ] {
        // Only normalising a degenerate spike may be refused; plain candela always work.
        let Ok(p) = IesProfile::new(&f, norm) else {
            assert_ne!(
                norm,
                IesNormalization::None,
                "a parsed file always makes a profile"
            );
            continue;
        };
        let _ = p.bake_table(5, 7);
        let _ = p.bake_table(1, 3);
        for (t, ph) in [
            (0.0, 0.0),
            (1.0, -7.0),
            (3.2, 9.0),
            (f32::NAN, 0.0),
            (-1.0, 1e9),
        ] {
            let v = p.candela(t, ph);
            assert!(v.is_finite() && v >= 0.0, "{v}");
        }
        let _ = p.candela_toward(glam::Vec3::new(0.3, -0.2, 0.9));
    }
}

fn run_guarded(bytes: &[u8], what: &str) {
    let r = std::panic::catch_unwind(|| exercise(bytes));
    assert!(
        r.is_ok(),
        "{what} panicked on {:?}",
        String::from_utf8_lossy(bytes)
    );
}

struct XorShift(u64);
impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

#[test]
fn truncated_prefixes_never_panic() {
    for (name, bytes) in FILES {
        for len in 0..=bytes.len() {
            run_guarded(&bytes[..len], name);
        }
    }
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    for _ in 0..3000 {
        let len = (rng.next() % 400) as usize;
        let bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        run_guarded(&bytes, "random bytes");
    }
    // Random strings over the format's own alphabet reach deeper into the parser.
    const ALPHABET: &[u8] = b"0123456789 .-+,e\n\r[]TILT=NONEINCLUDEIESNA:LM-63-2002\t";
    for _ in 0..3000 {
        let len = (rng.next() % 300) as usize;
        let mut bytes = b"IESNA:LM-63-2002\nTILT=NONE\n".to_vec();
        bytes.extend((0..len).map(|_| ALPHABET[(rng.next() as usize) % ALPHABET.len()]));
        run_guarded(&bytes, "random alphabet");
    }
}

#[test]
fn mutated_files_never_panic() {
    const SUBST: &[u8] = b"0123456789 .-,\n\r9e9\xff";
    let mut rng = XorShift(0x2545_f491_4f6c_dd1d);
    for (name, bytes) in FILES {
        for _ in 0..400 {
            let mut m = bytes.to_vec();
            for _ in 0..1 + rng.next() % 4 {
                let i = (rng.next() as usize) % m.len();
                m[i] = SUBST[(rng.next() as usize) % SUBST.len()];
            }
            run_guarded(&m, name);
        }
    }
}
