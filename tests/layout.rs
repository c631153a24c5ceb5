//! The engine's layout contracts (`docs/layout.md`), read from the source itself: no engine
//! file over 900 lines, and the layers of the `march` and `simd` folders going one way, as
//! their `mod.rs` states (`dynamics` < `observe` < `metrics` < `integrator`; `lanes` < `path`).
//!
//! Compares with: the stated order. A file that names a module above its own in code (not in
//! a comment) fails, so an import circle between the folder's modules cannot come back.

use std::fs;
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The file's code, comments dropped (`//` to the end of a line; the engine has no block
/// comments).
fn code(p: &Path) -> String {
    fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn no_engine_file_is_over_900_lines() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    assert!(files.len() > 30, "found only {} files", files.len());
    let long: Vec<_> = files
        .iter()
        .map(|p| (p, fs::read_to_string(p).unwrap().lines().count()))
        .filter(|&(_, n)| n > 900)
        .collect();
    assert!(long.is_empty(), "engine files over 900 lines: {long:?}");
}

/// Each module of `folder`, lowest layer first, may name only the ones before it.
fn layered(folder: &str, order: &[(&str, &str)]) {
    for (i, &(module, file)) in order.iter().enumerate() {
        let text = code(&src().join(folder).join(file));
        for &(above, _) in &order[i + 1..] {
            for needle in [
                format!("crate::{folder}::{above}"),
                format!("super::{above}"),
            ] {
                assert!(
                    !text.contains(&needle),
                    "{folder}/{file} ({module}) names {needle}, a layer above it"
                );
            }
        }
    }
}

#[test]
fn the_march_layers_go_one_way() {
    layered(
        "march",
        &[
            ("dynamics", "dynamics/mod.rs"),
            ("observe", "observe.rs"),
            ("metrics", "metrics.rs"),
            ("integrator", "integrator.rs"),
        ],
    );
    for f in ["hardware.rs", "lti_lanes.rs"] {
        let text = code(&src().join("march/dynamics").join(f));
        for above in ["observe", "metrics", "integrator"] {
            assert!(
                !text.contains(&format!("crate::march::{above}")),
                "{f} names {above}"
            );
        }
    }
}

#[test]
fn the_simd_layers_go_one_way() {
    layered("simd", &[("lanes", "lanes.rs"), ("path", "path.rs")]);
    // and nothing in simd/ builds on what is above it
    for f in ["lanes.rs", "path.rs"] {
        let text = code(&src().join("simd").join(f));
        for above in ["march", "comfort", "road", "ensemble", "stationary"] {
            assert!(
                !text.contains(&format!("crate::{above}")),
                "simd/{f} names {above}"
            );
        }
    }
}
