//! Fuzzing of every reader of outside files, as property tests over mutated seed files: the BVH and glTF
//! rig importers (with the automatic bone mapping that follows them), `capture.json` (with the rig built
//! from it, as `gaitcap export` does) and the bone-map TOML. Each reader must return `Ok` or an error for
//! every input: never panic, never hang.
//!
//! The seeds are the real files of `samples/rigs/` and `tests/golden/`; a case applies 1-4 mutations to one:
//! byte flips, inserted and deleted runs, duplicated runs, a truncation, a number swapped for a hostile
//! one (`1e308`, `nan`, `4294967296`, ...) and format keywords spliced in. GLB seeds are mutated in their
//! JSON chunk and re-packed with correct chunk lengths, so mutations reach the importer, not just the
//! container check.
//!
//! - CI runs a smoke run of `SMOKE_CASES` cases per reader with a fixed seed (a few seconds in all).
//! - A long run: `GAITCAP_FUZZ_CASES=50000 PROPTEST_RNG_SEED=$RANDOM cargo test --release --test
//!   fuzz_readers -- --nocapture`.
//! - A failing input is saved under `target/tmp/fuzz-failures/`; copy it into
//!   `tests/fuzz_regressions/<reader>/` (reader = `bvh`, `gltf`, `capture`, `bone_map`), where
//!   `regressions_replay` runs it on every test run.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use gaitcap::capture::Capture;
use gaitcap::exporters::bvh::{self, BvhOptions, BvhUnits};
use gaitcap::exporters::gltf;
use gaitcap::retarget::bone_map::resolve;
use gaitcap::retarget::MapFile;
use gaitcap::rig::{self, RigConfig};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Cases per reader in the default (CI) run.
const SMOKE_CASES: u32 = 5000;
/// Seed of the default run, so CI sees the same cases every time (`PROPTEST_RNG_SEED` overrides it).
const SMOKE_SEED: u64 = 0x06a1_7ca9;
/// One input may take at most this long; more is taken as a hang. Generous: a debug build on a loaded
/// 2-core machine reads the largest seed (the 109 KB capture) and rigs it in well under a second.
const DEADLINE: Duration = Duration::from_secs(20);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The readers, by the folder name of their regression inputs.
#[derive(Clone, Copy, Debug)]
enum Reader {
    Bvh,
    Gltf,
    Capture,
    BoneMap,
}

impl Reader {
    fn name(self) -> &'static str {
        match self {
            Reader::Bvh => "bvh",
            Reader::Gltf => "gltf",
            Reader::Capture => "capture",
            Reader::BoneMap => "bone_map",
        }
    }

    /// Runs the reader, and what follows it in gaitcap, on `bytes`; errors are fine, panics are not.
    /// Returns whether the reader accepted the input (for the run's statistics).
    fn run(self, bytes: &[u8]) -> bool {
        match self {
            Reader::Bvh => {
                let mut accepted = false;
                for units in [BvhUnits::Centimetres, BvhUnits::Metres] {
                    if let Ok((skeleton, _)) = bvh::read_with(bytes, &BvhOptions { units }) {
                        let _ = resolve(&skeleton, None, None);
                        accepted = true;
                    }
                }
                accepted
            }
            Reader::Gltf => {
                // Beside the rigify seed, so its external `rigify.bin` resolves.
                let base = root().join("samples/rigs/fuzz.gltf");
                let import = gltf::from_slice(bytes, &base);
                if let Ok(import) = &import {
                    let _ = resolve(&import.skeleton, None, None);
                }
                import.is_ok()
            }
            Reader::Capture => {
                let text = String::from_utf8_lossy(bytes);
                let capture = Capture::from_json(&text, "fuzz.json");
                if let Ok(capture) = &capture {
                    let _ = rig::build(capture, &RigConfig::default());
                }
                capture.is_ok()
            }
            Reader::BoneMap => {
                let text = String::from_utf8_lossy(bytes);
                let map = MapFile::parse(&text, Path::new("fuzz.toml"));
                if let Ok(map) = &map {
                    let _ = resolve(&mixamo_skeleton(), map.preset, Some(map));
                }
                map.is_ok()
            }
        }
    }
}

fn mixamo_skeleton() -> gaitcap::exporters::Skeleton {
    gltf::read(root().join("samples/rigs/mixamo.glb"))
        .unwrap()
        .skeleton
}

/// Runs `reader` on `bytes` in a worker thread: a panic or a run past [`DEADLINE`] saves the input under
/// `target/tmp/fuzz-failures/` and is returned as an error naming it.
fn check(reader: Reader, bytes: &[u8]) -> Result<bool, String> {
    let (tx, rx) = mpsc::channel();
    let input = bytes.to_vec();
    std::thread::spawn(move || {
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| reader.run(&input)));
        let _ = tx.send(outcome.ok());
    });
    let problem = match rx.recv_timeout(DEADLINE) {
        Ok(Some(accepted)) => return Ok(accepted),
        Ok(None) | Err(mpsc::RecvTimeoutError::Disconnected) => "panicked",
        Err(mpsc::RecvTimeoutError::Timeout) => "took longer than the deadline (a hang?)",
    };
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz-failures");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{}-{:08x}", reader.name(), crc32fast::hash(bytes)));
    std::fs::write(&file, bytes).unwrap();
    Err(format!(
        "the {} reader {problem} on {} ({} bytes); copy it to tests/fuzz_regressions/{}/",
        reader.name(),
        file.display(),
        bytes.len(),
        reader.name()
    ))
}

/// One edit of a seed. Positions are taken modulo the input's length when applied.
#[derive(Clone, Debug)]
enum Mutation {
    Flip {
        at: usize,
        xor: u8,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    Delete {
        at: usize,
        len: usize,
    },
    Duplicate {
        at: usize,
        len: usize,
    },
    Truncate {
        at: usize,
    },
    /// Replaces the number at or after `at` with a hostile one.
    Number {
        at: usize,
        with: &'static str,
    },
    /// Splices in a keyword of the formats.
    Splice {
        at: usize,
        with: &'static str,
    },
}

const HOSTILE_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "65535",
    "65536",
    "2147483648",
    "4294967296",
    "18446744073709551616",
    "999999999",
    "0.000001",
    "3.5",
];

const KEYWORDS: &[&str] = &[
    // BVH
    "JOINT j\n{\nOFFSET 0 0 0\n",
    "}\n",
    "End Site\n{\nOFFSET 0 1 0\n}\n",
    "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
    "MOTION\nFrames: 99999999\nFrame Time: 0.01\n",
    "ROOT r\n{\n",
    // JSON / glTF
    "{",
    "[",
    "null",
    "\"children\":[0],",
    "\"nodes\":[{\"children\":[1]},{\"children\":[0]}],",
    "\"count\":4294967295,",
    "\"byteOffset\":18446744073709551615,",
    "\"version\":2,",
    "\"per_frame\":[],",
    // TOML
    "[bones]\n",
    "thigh_l = \"",
    "= ",
    "preset = \"mixamo\"\n",
    "\u{e9}\u{1F600}",
    "\0",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<usize>();
    // Number swaps keep a text file well-formed, so they are weighted up: they reach past the parsers
    // into the importers' checks, where hostile sizes and non-finite values do their damage.
    prop_oneof![
        1 => (at, 1u8..).prop_map(|(at, xor)| Mutation::Flip { at, xor }),
        1 => (at, proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        1 => (at, 1usize..64).prop_map(|(at, len)| Mutation::Delete { at, len }),
        1 => (at, 1usize..256).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        1 => at.prop_map(|at| Mutation::Truncate { at }),
        8 => (at, proptest::sample::select(HOSTILE_NUMBERS))
            .prop_map(|(at, with)| Mutation::Number { at, with }),
        2 => (at, proptest::sample::select(KEYWORDS)).prop_map(|(at, with)| Mutation::Splice { at, with }),
    ]
}

fn is_number_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e' | b'E')
}

fn apply(data: &mut Vec<u8>, m: &Mutation) {
    let n = data.len();
    let pos = |at: usize| if n == 0 { 0 } else { at % n };
    match m {
        Mutation::Flip { at, xor } => {
            if n > 0 {
                data[pos(*at)] ^= xor;
            }
        }
        Mutation::Insert { at, bytes } => {
            let p = pos(*at);
            data.splice(p..p, bytes.iter().copied());
        }
        Mutation::Delete { at, len } => {
            let p = pos(*at);
            data.drain(p..(p + len).min(n));
        }
        Mutation::Duplicate { at, len } => {
            let p = pos(*at);
            let run: Vec<u8> = data[p..(p + len).min(n)].to_vec();
            data.splice(p..p, run);
        }
        Mutation::Truncate { at } => data.truncate(pos(*at)),
        Mutation::Number { at, with } => {
            let Some(start) = (pos(*at)..n).find(|&k| data[k].is_ascii_digit()) else {
                return;
            };
            let start = (0..start)
                .rev()
                .take_while(|&k| is_number_byte(data[k]))
                .last()
                .unwrap_or(start);
            let end = (start..n).find(|&k| !is_number_byte(data[k])).unwrap_or(n);
            data.splice(start..end, with.bytes());
        }
        Mutation::Splice { at, with } => {
            let p = pos(*at);
            data.splice(p..p, with.bytes());
        }
    }
}

/// A GLB's JSON and BIN chunks (`None` if it is not a well-formed GLB).
fn glb_chunks(glb: &[u8]) -> Option<(Vec<u8>, Vec<u8>)> {
    let u32_at = |k: usize| Some(u32::from_le_bytes(glb.get(k..k + 4)?.try_into().ok()?) as usize);
    let json_len = u32_at(12)?;
    let json = glb.get(20..20 + json_len)?.to_vec();
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at)?;
    let bin = glb.get(bin_at + 8..bin_at + 8 + bin_len)?.to_vec();
    Some((json, bin))
}

/// Packs JSON and BIN chunks into a GLB with correct lengths and padding.
fn glb_pack(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |v: &mut Vec<u8>, with: u8| {
        while !v.len().is_multiple_of(4) {
            v.push(with);
        }
    };
    let (mut json, mut bin) = (json.to_vec(), bin.to_vec());
    pad(&mut json, b' ');
    pad(&mut bin, 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

fn seeds(reader: Reader) -> Vec<(String, Vec<u8>)> {
    let files: &[&str] = match reader {
        Reader::Bvh => &[
            "samples/rigs/mixamo.bvh",
            "samples/rigs/cmu.bvh",
            "tests/golden/normative/walk.bvh",
        ],
        Reader::Gltf => &[
            "samples/rigs/mixamo.glb",
            "samples/rigs/smpl.glb",
            "samples/rigs/rigify.gltf",
            "tests/golden/normative/walk.glb",
        ],
        Reader::Capture => &["tests/golden/normative/capture.json"],
        Reader::BoneMap => &[],
    };
    let mut out: Vec<(String, Vec<u8>)> = files
        .iter()
        .map(|f| (f.to_string(), std::fs::read(root().join(f)).unwrap()))
        .collect();
    if matches!(reader, Reader::BoneMap) {
        out.push((
            "ue5 map".into(),
            b"preset = \"ue5\"\n[bones]\nthigh_l = \"thigh_l\"\nshin_l = \"calf_l\"\nfoot_l = \"foot_l\"\n\
              thigh_r = \"thigh_r\"\nshin_r = \"calf_r\"\nfoot_r = \"foot_r\"\n"
                .to_vec(),
        ));
        out.push((
            "mixamo map".into(),
            b"[bones]\npelvis = \"mixamorig:Hips\"\nthigh_l = \"mixamorig:LeftUpLeg\"\n\
              shin_l = \"mixamorig:LeftLeg\" # knee\nfoot_l = \"mixamorig:LeftFoot\"\n"
                .to_vec(),
        ));
    }
    out
}

/// Applies `mutations` to seed `which`; GLB seeds are mutated in their JSON chunk and re-packed, except
/// when the first mutation is a byte flip, which then hits the raw container.
fn mutated(seeds: &[(String, Vec<u8>)], which: usize, mutations: &[Mutation]) -> Vec<u8> {
    let seed = &seeds[which % seeds.len()].1;
    let raw = matches!(mutations.first(), Some(Mutation::Flip { .. }));
    match glb_chunks(seed).filter(|_| seed.starts_with(b"glTF") && !raw) {
        Some((mut json, bin)) => {
            mutations.iter().for_each(|m| apply(&mut json, m));
            glb_pack(&json, &bin)
        }
        None => {
            let mut data = seed.clone();
            mutations.iter().for_each(|m| apply(&mut data, m));
            data
        }
    }
}

fn config() -> Config {
    let mut c = Config {
        cases: std::env::var("GAITCAP_FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(SMOKE_CASES),
        // Failures are kept as input files (see `check`), not as proptest seed files in the source tree.
        failure_persistence: None,
        ..Config::default()
    };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(SMOKE_SEED);
    }
    c
}

fn fuzz(reader: Reader) {
    let seeds = seeds(reader);
    let started = std::time::Instant::now();
    let mut runner = proptest::test_runner::TestRunner::new(config());
    let cases = runner.config().cases;
    let strategy = (any::<usize>(), proptest::collection::vec(mutation(), 1..5));
    let accepted = std::cell::Cell::new(0u32);
    let result = runner.run(&strategy, |(which, mutations)| {
        let input = mutated(&seeds, which, &mutations);
        let ok = check(reader, &input).map_err(TestCaseError::fail)?;
        accepted.set(accepted.get() + u32::from(ok));
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // The seeds themselves must still read (the mutations start from working files).
    for (name, bytes) in &seeds {
        let ok = check(reader, bytes).unwrap_or_else(|e| panic!("seed {name}: {e}"));
        assert!(ok, "seed {name} must read");
    }
    println!(
        "{}: {cases} mutated inputs from {} seeds in {:.1} s ({} accepted, the rest refused with an error), no panic, no hang",
        reader.name(),
        seeds.len(),
        started.elapsed().as_secs_f64(),
        accepted.get()
    );
}

#[test]
fn fuzz_bvh_rig_reader() {
    fuzz(Reader::Bvh);
}

#[test]
fn fuzz_gltf_rig_reader() {
    fuzz(Reader::Gltf);
}

#[test]
fn fuzz_capture_json_reader() {
    fuzz(Reader::Capture);
}

#[test]
fn fuzz_bone_map_reader() {
    fuzz(Reader::BoneMap);
}

#[test]
fn the_mutations_reach_the_readers() {
    // A GLB with a mutated JSON chunk is still a GLB (the importer, not the container check, sees it).
    let seeds = seeds(Reader::Gltf);
    let m = [Mutation::Number {
        at: 100,
        with: "4294967296",
    }];
    let glb = mutated(&seeds, 0, &m);
    let (json, _) = glb_chunks(&glb).unwrap();
    assert!(String::from_utf8_lossy(&json).contains("4294967296"));
    assert_eq!(glb.len() % 4, 0);
    let mut text = b"Frames: 12\nx".to_vec();
    apply(
        &mut text,
        &Mutation::Number {
            at: 3,
            with: "-1e308",
        },
    );
    assert_eq!(text, b"Frames: -1e308\nx");
}

/// Every saved failing input of an earlier fuzz run must now be read without a panic or a hang.
#[test]
fn regressions_replay() {
    let mut replayed = 0;
    for reader in [Reader::Bvh, Reader::Gltf, Reader::Capture, Reader::BoneMap] {
        let dir = root().join("tests/fuzz_regressions").join(reader.name());
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries {
            let path = e.unwrap().path();
            check(reader, &std::fs::read(&path).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            replayed += 1;
        }
    }
    println!("replayed {replayed} regression inputs");
}
