//! One result on every CPU: the demo, the multi-primitive rig and a basis-mode bake give
//! the same bytes with every kernel family this CPU has (`FACEBAKE_SIMD`), and a family
//! it lacks is an error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use facebake::solve::simd::Family;

use crate::meshes::rig_recipe;
use crate::util::{self, basis_recipe, demo_recipe, rig_character, s, temp_dir};

/// Every output file of a bake of `recipe` into `out` under `FACEBAKE_SIMD=family`, by
/// name (the report is left out: it holds timings).
fn bake_as(recipe: &Path, out: &Path, family: &str) -> BTreeMap<String, Vec<u8>> {
    let res = std::process::Command::new(env!("CARGO_BIN_EXE_facebake"))
        .args(["bake", s(recipe), "--out", s(out), "--force"])
        .env("FACEBAKE_SIMD", family)
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "{family}: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(out).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_file() && !name.contains("report") {
            files.insert(name, std::fs::read(&p).unwrap());
        }
    }
    assert!(
        files.keys().any(|k| k.ends_with(".glb")),
        "{family}: no .glb"
    );
    files
}

#[test]
fn every_kernel_family_bakes_the_same_bytes() {
    let dir = temp_dir("simd-families");
    let rig_dir = dir.join("rig");
    std::fs::create_dir_all(&rig_dir).unwrap();
    let recipes: Vec<(&str, PathBuf)> = vec![
        ("demo", demo_recipe(&dir, &[])),
        ("rig", rig_recipe(&rig_dir, false, &rig_character(), "")),
        ("basis", {
            let b = dir.join("basis");
            std::fs::create_dir_all(&b).unwrap();
            basis_recipe(&b, 0.1)
        }),
    ];
    let families = Family::supported();
    util::note(&format!(
        "kernel families on this CPU: {:?}",
        families.iter().map(|f| f.name()).collect::<Vec<_>>()
    ));
    for (name, recipe) in &recipes {
        let want = bake_as(recipe, &dir.join(format!("{name}-native")), "native");
        for f in &families {
            let got = bake_as(recipe, &dir.join(format!("{name}-{}", f.name())), f.name());
            assert_eq!(
                got.keys().collect::<Vec<_>>(),
                want.keys().collect::<Vec<_>>(),
                "{name}"
            );
            for (file, bytes) in &got {
                assert!(
                    bytes == &want[file],
                    "{name}: {file} differs between {} and native",
                    f.name()
                );
            }
        }
    }
}

#[test]
fn a_family_the_cpu_lacks_or_an_unknown_one_is_an_error() {
    let dir = temp_dir("simd-missing");
    let recipe = demo_recipe(&dir, &[]);
    let mut asks = vec!["sse9".to_string()];
    asks.extend(
        [Family::Avx2, Family::Avx512]
            .into_iter()
            .filter(|f| !f.available())
            .map(|f| f.name().to_string()),
    );
    for ask in asks {
        let res = std::process::Command::new(env!("CARGO_BIN_EXE_facebake"))
            .args(["check", s(&recipe)])
            .env("FACEBAKE_SIMD", &ask)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert!(!res.status.success(), "{ask}");
        assert!(err.contains("FACEBAKE_SIMD"), "{ask}: {err}");
    }
}

/// `solve.fast_math: true` bakes (on faer's kernels) and says so in the lock; a default
/// bake's lock does not mention it.
#[test]
fn fast_math_is_written_in_the_lock_and_off_by_default() {
    let dir = temp_dir("simd-fast-math");
    let lock_of = |out: &Path| -> String {
        let files = std::fs::read_dir(out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().ends_with(".lock"))
            .collect::<Vec<_>>();
        assert_eq!(files.len(), 1, "{files:?}");
        std::fs::read_to_string(&files[0]).unwrap()
    };
    let fixed = dir.join("fixed");
    std::fs::create_dir_all(&fixed).unwrap();
    bake_as(&demo_recipe(&fixed, &[]), &fixed.join("out"), "native");
    assert!(!lock_of(&fixed.join("out")).contains("fast_math"));
    let fast = dir.join("fast");
    std::fs::create_dir_all(&fast).unwrap();
    let recipe = demo_recipe(
        &fast,
        &[(
            "  method: laplacian",
            "  fast_math: true\n  method: laplacian",
        )],
    );
    bake_as(&recipe, &fast.join("out"), "native");
    assert!(lock_of(&fast.join("out")).contains("\"fast_math\": true"));
}
