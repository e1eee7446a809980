//! `output.compress: meshopt` and `output.viewer`: what the compressed file holds once
//! decoded (meshoptimizer, independently of the writer), against the uncompressed bake
//! and the bounds the report states; the viewer page; bad settings.

use std::path::PathBuf;

use facebake::pipeline::{bake, recipe::plan};
use facebake::tools::fixtures;

use crate::util::{self, basis_recipe, demo_recipe, temp_dir};

/// The demo recipe with `output.compress: meshopt`.
const MESHOPT: (&str, &str) = (
    "animations: true ",
    "animations: true\n  compress: meshopt ",
);

fn bake_at(dir: &std::path::Path, recipe: PathBuf) -> facebake::BakeReport {
    let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    bake::bake(&plan).unwrap()
}

fn largest(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (0..3).map(|c| (x[c] - y[c]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

/// Bakes `edits` of the demo twice, plain and with meshopt; checks the compressed file
/// against the plain one within the report's bounds and returns the report.
fn compare(name: &str, edits: &[(&str, &str)], basis: bool) -> facebake::CharacterReport {
    let make = |sub: &str, extra: &[(&str, &str)]| {
        let dir = temp_dir(&format!("{name}-{sub}"));
        let mut all: Vec<(&str, &str)> = edits.to_vec();
        all.extend_from_slice(extra);
        let recipe = if basis {
            let r = basis_recipe(&dir, 0.1);
            let mut text = std::fs::read_to_string(&r).unwrap();
            for (a, b) in &all {
                text = text.replace(a, b);
            }
            std::fs::write(&r, text).unwrap();
            r
        } else {
            demo_recipe(&dir, &all)
        };
        let rep = bake_at(&dir, recipe);
        rep.characters[0].clone()
    };
    let plain = make("plain", &[]);
    let packed = make("meshopt", &[MESHOPT]);
    let q = packed
        .quantization
        .as_ref()
        .expect("the deltas are quantized");
    let z = packed.compression.as_ref().expect("a compression report");
    let pbytes = std::fs::read(&plain.output).unwrap();
    let cbytes = std::fs::read(&packed.output).unwrap();
    assert!(
        cbytes.len() * 3 < pbytes.len(),
        "{name}: {} bytes compressed against {} plain",
        cbytes.len(),
        pbytes.len()
    );
    // Declared as the specs ask.
    let (json, _) = util::glb_parts(&cbytes);
    for key in ["extensionsUsed", "extensionsRequired"] {
        for ext in ["EXT_meshopt_compression", "KHR_mesh_quantization"] {
            assert!(
                json[key].as_array().unwrap().iter().any(|e| e == ext),
                "{key} lacks {ext}"
            );
        }
    }
    assert_eq!(
        json["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"],
        true
    );
    // Names survive.
    let (pjson, _) = util::glb_parts(&pbytes);
    assert_eq!(
        json["meshes"][0]["extras"]["targetNames"],
        pjson["meshes"][0]["extras"]["targetNames"]
    );
    let names = |j: &serde_json::Value| -> Vec<serde_json::Value> {
        j["animations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["name"].clone())
            .collect()
    };
    assert_eq!(names(&json), names(&pjson));
    // Decoded by meshoptimizer: rest positions and every delta of every target within the
    // stated bounds, and the report's measured maxima are what is in the file.
    let f = util::decode_morphs(&pbytes);
    let c = util::decode_morphs(&util::unpack_meshopt(&cbytes));
    let rest = largest(&c.base, &f.base);
    assert!(
        rest <= z.rest_bound_mm * 1e-3 + 1e-9,
        "{name}: rest error {rest} m beyond the bound {} mm",
        z.rest_bound_mm
    );
    assert!(
        (rest * 1e3 - z.rest_max_error_mm).abs() < 1e-4,
        "{name}: rest error {rest} m, reported {} mm",
        z.rest_max_error_mm
    );
    assert_eq!(c.targets.len(), f.targets.len());
    let delta = c
        .targets
        .iter()
        .zip(&f.targets)
        .map(|(a, b)| largest(a, b))
        .fold(0.0, f64::max);
    assert!(
        delta <= q.bound_mm * 1e-3 + 1e-9,
        "{name}: delta error {delta} m beyond the bound {} mm",
        q.bound_mm
    );
    assert!(
        (delta * 1e3 - q.max_error_mm).abs() < 1e-4,
        "{name}: delta error {delta} m, reported {} mm",
        q.max_error_mm
    );
    assert!(q.bound_mm <= 0.03 + 1e-12, "the default tolerance holds");
    // The weights, key by key, within the reported weight error.
    let wf = util::read_morphs(&pbytes).animations;
    let mut motion = 0.0f64;
    let (cjson, cbin) = util::glb_parts(&util::unpack_meshopt(&cbytes));
    for (a, (_, times, weights)) in cjson["animations"].as_array().unwrap().iter().zip(&wf) {
        let s = &a["samplers"][0];
        let acc = &cjson["accessors"][s["output"].as_u64().unwrap() as usize];
        assert_eq!(acc["count"].as_u64().unwrap() as usize, weights.len());
        let view = &cjson["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let at = view["byteOffset"].as_u64().unwrap() as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        let got: Vec<f64> = match acc["componentType"].as_u64().unwrap() {
            5122 => cbin[at..at + 2 * weights.len()]
                .chunks_exact(2)
                .map(|b| (i16::from_le_bytes([b[0], b[1]]) as f64 / 32767.0).max(-1.0))
                .collect(),
            5126 => cbin[at..at + 4 * weights.len()]
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64)
                .collect(),
            t => panic!("weights of component type {t}"),
        };
        let worst = got
            .iter()
            .zip(weights)
            .map(|(g, w)| (g - *w as f64).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= z.max_weight_error + 1e-9,
            "{name}: a weight is {worst} off (reported {}), {} keys",
            z.max_weight_error,
            times.len()
        );
        // What the weights' errors move a vertex, key by key, on the file's deltas: within
        // the reported motion.
        let k = c.targets.len();
        for (key, w) in got.chunks(k).zip(weights.chunks(k)) {
            for v in 0..c.base.len() {
                let mut q = [0.0f64; 3];
                for t in 0..k {
                    for (j, qj) in q.iter_mut().enumerate() {
                        *qj += (key[t] - w[t] as f64) * c.targets[t][v][j];
                    }
                }
                let m = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                motion = motion.max(m);
            }
        }
    }
    assert!(
        motion <= z.weight_bound_mm * 1e-3 + 1e-9,
        "{name}: the weights move a vertex {motion} m, reported {} mm",
        z.weight_bound_mm
    );
    assert!(
        motion > 0.0 && z.weight_bound_mm <= 0.03 + 1e-12,
        "{name}: {motion}"
    );
    assert!(
        packed.warnings.iter().all(|w| !w.contains("clamped")) || z.clamped_normal_components > 0
    );
    packed
}

#[test]
fn a_meshopt_bake_decodes_within_its_stated_bounds() {
    let r = compare("meshopt-keyshapes", &[], false);
    let z = r.compression.unwrap();
    assert!(z.note.contains("Blender"), "{}", z.note);
    assert_eq!(r.target_names, fixtures::EXPRESSIONS);
}

#[test]
fn a_meshopt_basis_bake_decodes_within_its_stated_bounds() {
    // 110 targets: the weights of every clip within their bound too.
    let r = compare("meshopt-basis", &[], true);
    let z = r.compression.unwrap();
    assert!(z.weight_bound_mm <= 0.03 + 1e-12, "{}", z.weight_bound_mm);
}

/// Each vertex of mesh 0 as its rest position and every target's POSITION and NORMAL
/// delta (decoded values), and the triangles as the rows of their corners (the lowest
/// row first, winding kept); both sorted.
fn vertex_rows_and_triangles(glb: &[u8]) -> (Vec<Vec<f64>>, Vec<[Vec<f64>; 3]>) {
    let d = util::decode_morphs(glb);
    let rows: Vec<Vec<f64>> = (0..d.base.len())
        .map(|v| {
            let mut r = d.base[v].to_vec();
            for t in d.targets.iter().chain(&d.normals) {
                r.extend_from_slice(&t[v]);
            }
            r
        })
        .collect();
    let idx = &d.indices;
    assert!(!idx.is_empty());
    let cmp = |a: &Vec<f64>, b: &Vec<f64>| a.partial_cmp(b).unwrap();
    let mut tris: Vec<[Vec<f64>; 3]> = idx
        .chunks_exact(3)
        .map(|t| {
            let c = [0, 1, 2].map(|k| rows[t[k] as usize].clone());
            let r = (0..3).min_by(|&a, &b| cmp(&c[a], &c[b])).unwrap();
            [0, 1, 2].map(|k| c[(r + k) % 3].clone())
        })
        .collect();
    tris.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut rows = rows;
    rows.sort_by(cmp);
    (rows, tris)
}

#[test]
fn optimized_vertex_order_keeps_every_vertex_and_triangle_and_makes_the_file_smaller() {
    // The basis bake: 110 targets, whose streams gain from meshoptimizer's order.
    let bake_with = |sub: &str, order: &str| {
        let dir = temp_dir(&format!("meshopt-order-{sub}"));
        let r = util::meshopt_basis_recipe(&dir, order);
        bake_at(&dir, r).characters[0].clone()
    };
    let input = bake_with("input", "input");
    let optimized = bake_with("optimized", "optimized");
    let z = |c: &facebake::CharacterReport| c.compression.clone().unwrap();
    assert_eq!(z(&input).reordered_primitives, 0);
    assert_eq!(z(&optimized).reordered_primitives, 1);
    let a = std::fs::read(&input.output).unwrap();
    let b = std::fs::read(&optimized.output).unwrap();
    assert!(b.len() < a.len(), "{} bytes against {}", b.len(), a.len());
    let (ua, ub) = (util::unpack_meshopt(&a), util::unpack_meshopt(&b));
    assert_ne!(
        util::decode_morphs(&ua).base,
        util::decode_morphs(&ub).base,
        "the vertices are renumbered"
    );
    // The same vertices (positions and every delta, decoded) and the same triangles.
    let (ra, ta) = vertex_rows_and_triangles(&ua);
    let (rb, tb) = vertex_rows_and_triangles(&ub);
    assert_eq!(ra, rb);
    assert_eq!(ta.len(), tb.len());
    assert!(ta == tb, "the triangles differ");
    // The errors are those of the input order's file.
    assert_eq!(z(&input).rest_max_error_mm, z(&optimized).rest_max_error_mm);
    assert_eq!(
        input.quantization.unwrap().max_error_mm,
        optimized.quantization.unwrap().max_error_mm
    );
}

#[test]
fn the_default_bake_is_not_compressed() {
    let dir = temp_dir("meshopt-default");
    let rep = bake_at(&dir, demo_recipe(&dir, &[]));
    let c = &rep.characters[0];
    assert!(c.compression.is_none() && c.viewer.is_none());
    let (json, _) = util::glb_parts(&std::fs::read(&c.output).unwrap());
    assert!(
        json.get("extensionsUsed").is_none(),
        "{}",
        json["extensionsUsed"]
    );
    assert!(!dir.join("out/demo_head.html").exists());
}

#[test]
fn the_viewer_page_embeds_the_file_and_fetches_nothing() {
    for (format, edits) in [
        (
            "glb",
            vec![("animations: true ", "animations: true\n  viewer: true ")],
        ),
        (
            "gltf",
            vec![
                ("animations: true ", "animations: true\n  viewer: true "),
                ("format: glb", "format: gltf"),
            ],
        ),
    ] {
        let dir = temp_dir(&format!("viewer-{format}"));
        let rep = bake_at(&dir, demo_recipe(&dir, &edits));
        let c = &rep.characters[0];
        let page = dir.join("out/demo_head.html");
        assert_eq!(c.viewer.as_deref(), Some(page.to_str().unwrap()));
        let html = std::fs::read_to_string(&page).unwrap();
        let start = html.find("id=\"facebake-glb\">").unwrap() + "id=\"facebake-glb\">".len();
        let b64 = &html[start..start + html[start..].find("</script>").unwrap()];
        let glb = facebake::export::write::base64_decode(b64).unwrap();
        // The page's file is the bake: for a .glb its bytes, for a .gltf the same document
        // with its .bin inside.
        if format == "glb" {
            assert_eq!(glb, std::fs::read(&c.output).unwrap());
        } else {
            let (json, bin) = util::glb_parts(&glb);
            assert_eq!(bin, std::fs::read(dir.join("out/demo_head.bin")).unwrap());
            assert_eq!(
                json["meshes"][0]["extras"]["targetNames"]
                    .as_array()
                    .unwrap()
                    .len(),
                6
            );
        }
        assert!(html.contains("FACEBAKE_THREE") && html.contains("MIT License"));
        // (three.js itself can fetch; what the page asks for is checked in Chromium,
        // tests/clients.rs.)
        for external in ["<script src", "<link", "<img"] {
            assert!(!html.contains(external), "the page has `{external}`");
        }
        // The lock covers the page: removing it makes the character stale.
        let plan = plan::load(&dir.join("recipe.yaml"), Some(&dir.join("out"))).unwrap();
        let again = bake::bake_with(&plan, &Default::default()).unwrap();
        assert_eq!(again.characters[0].status, "up to date");
        std::fs::remove_file(&page).unwrap();
        let again = bake::bake_with(&plan, &Default::default()).unwrap();
        assert_eq!(again.characters[0].status, "baked");
        assert!(page.exists());
    }
}

#[test]
fn a_frames_bake_writes_its_viewer_page_and_says_its_size() {
    // Every frame of the demo as a target: a 16 MB page, under the size that is warned
    // about (64 MiB); the page holds the file.
    let dir = temp_dir("viewer-frames");
    let recipe = demo_recipe(
        &dir,
        &[
            ("targets: keyshapes", "targets: frames"),
            ("animations: true ", "animations: true\n  viewer: true "),
        ],
    );
    let c = bake_at(&dir, recipe).characters[0].clone();
    let page = std::fs::metadata(c.viewer.as_ref().unwrap()).unwrap().len() as usize;
    assert!(
        page > c.output_bytes * 4 / 3,
        "{page} bytes for {}",
        c.output_bytes
    );
    assert!(page < 64 << 20);
    assert!(
        c.warnings.iter().all(|w| !w.starts_with("output.viewer")),
        "{:?}",
        c.warnings
    );
}

#[test]
fn bad_compress_and_viewer_settings_name_their_key() {
    let dir = temp_dir("meshopt-bad");
    let cases: [(&[(&str, &str)], &str); 5] = [
        (
            &[(
                "animations: true ",
                "animations: true\n  vertex_order: optimized ",
            )],
            "output.vertex_order",
        ),
        (
            &[("animations: true ", "animations: true\n  compress: zstd ")],
            "compress",
        ),
        (
            &[(
                "animations: true ",
                "animations: true\n  compress: meshopt\n  compress_tolerance_mm: 0 ",
            )],
            "output.compress_tolerance_mm",
        ),
        (
            &[(
                "animations: true ",
                "animations: true\n  compress: meshopt\n  combined: cast ",
            )],
            "output.compress",
        ),
        (
            &[(
                "animations: true ",
                "animations: true\n  viewer: true\n  combined: cast ",
            )],
            "output.viewer",
        ),
    ];
    for (edits, key) in cases {
        let recipe = demo_recipe(&dir, edits);
        let err = plan::load(&recipe, Some(&dir.join("out")))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{key}: {err}");
    }
    let recipe = demo_recipe(
        &dir,
        &[("animations: true ", "animations: true\n  compress: zstd ")],
    );
    let err = plan::load(&recipe, None)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(err.contains("meshopt") && err.contains("none"), "{err}");
}

#[test]
fn a_compressed_bake_and_its_page_are_the_same_bytes_for_any_jobs() {
    let dir = temp_dir("meshopt-jobs");
    let recipe = demo_recipe(
        &dir,
        &[(
            "animations: true ",
            "animations: true\n  compress: meshopt\n  viewer: true ",
        )],
    );
    let mut files = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.join(format!("out{jobs}"));
        let (code, summary, err) = util::facebake(&[
            "bake",
            util::s(&recipe),
            "--out",
            util::s(&out),
            "--jobs",
            jobs,
        ]);
        assert_eq!(code, 0, "{err}");
        // The summary states the bounds and who cannot load the file, and that the demo
        // head's TEXCOORD_0, sampled by no material, could go.
        assert!(
            summary.contains("meshopt:")
                && summary.contains("Blender")
                && summary.contains("viewer:")
                && summary.contains("hint: 1 TEXCOORD set no material samples kept; output.texcoords: used leaves it out"),
            "{summary}"
        );
        files.push((
            std::fs::read(out.join("demo_head.glb")).unwrap(),
            std::fs::read(out.join("demo_head.html")).unwrap(),
        ));
    }
    assert!(files[0] == files[1], "--jobs 1 and 2 wrote different bytes");
}

#[test]
fn texcoords_used_says_what_it_left_out_in_the_summary_and_the_report() {
    let dir = temp_dir("meshopt-texcoords-report");
    let recipe = demo_recipe(
        &dir,
        &[(
            "animations: true ",
            "animations: true\n  compress: meshopt\n  texcoords: used ",
        )],
    );
    let (out, report) = (dir.join("out"), dir.join("report.json"));
    let (code, summary, err) = util::facebake(&[
        "bake",
        util::s(&recipe),
        "--out",
        util::s(&out),
        "--report",
        util::s(&report),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        summary.contains("texcoords: 1 TEXCOORD set no material samples left out")
            && !summary.contains("hint:"),
        "{summary}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let t = &r["characters"][0]["texcoords"];
    assert_eq!(t["unsampled"], 1, "{t}");
    assert_eq!(t["left_out"], true, "{t}");
}
