//! Shared test helpers: paths, small meshes, the optional real data and clients.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Blender runs so far in this process (each gets its own TMPDIR).
static BPY_RUNS: AtomicUsize = AtomicUsize::new(0);

pub type V3 = [f64; 3];

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn fixtures() -> PathBuf {
    root().join("fixtures")
}

/// A fresh, empty temporary folder for one test. The test binary has no teardown, so the
/// first call removes the folders earlier runs left (those of processes no longer alive):
/// at most one run's folders stay behind.
pub fn temp_dir(name: &str) -> PathBuf {
    static SWEEP: std::sync::Once = std::sync::Once::new();
    SWEEP.call_once(remove_dead_runs);
    let d = std::env::temp_dir().join(format!("facebake-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Removes `facebake-test-<pid>-*` folders whose process is gone (Linux: no `/proc/<pid>`;
/// elsewhere nothing is removed).
fn remove_dead_runs() {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix("facebake-test-")) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// A bumpy `nx × ny` grid patch in the xy plane (metres), alternating diagonals.
pub fn grid(nx: usize, ny: usize, size: f64) -> (Vec<V3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (
                size * i as f64 / (nx - 1) as f64,
                size * j as f64 / (ny - 1) as f64,
            );
            let z = 0.05 * size * ((7.0 * x / size).sin() * (5.0 * y / size).cos());
            p.push([x, y, z]);
        }
    }
    let mut t = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = (j * nx + i) as u32;
            let (b, c, d) = (a + 1, a + nx as u32 + 1, a + nx as u32);
            if (i + j) % 2 == 0 {
                t.push([a, b, c]);
                t.push([a, c, d]);
            } else {
                t.push([a, b, d]);
                t.push([b, c, d]);
            }
        }
    }
    (p, t)
}

/// Deterministic pseudo-random numbers in [-1, 1).
pub fn noise(seed: u64, count: usize) -> Vec<f64> {
    let mut s = seed;
    (0..count)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
        .collect()
}

pub fn max_abs_diff(a: &[V3], b: &[V3]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0, f64::max)
}

/// Prints a note that the test harness does not capture (libtest captures `eprintln!`
/// but not direct writes), so a skipped check is visible in every `cargo test` run.
pub fn note(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// `../shared/data`, or `FACEBAKE_SHARED_DATA`; `None` (with a note on stderr) when absent.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let p = std::env::var_os("FACEBAKE_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/data"));
    if p.join("SOURCES.md").is_file() {
        Some(p)
    } else {
        note(&format!(
            "SKIPPED {test}: the real data folder {} is not here (set FACEBAKE_SHARED_DATA)",
            p.display()
        ));
        None
    }
}

/// The client scripts' cache (tests/clients/setup.sh installs it).
pub struct Clients {
    pub cache: PathBuf,
    pub node: bool,
    pub blender: bool,
}

pub fn clients(test: &str) -> Option<Clients> {
    let cache = std::env::var_os("FACEBAKE_CLIENTS_CACHE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(std::env::var_os("HOME").unwrap_or_default())
                .join(".cache/facebake-clients")
        });
    let node = cache.join("node/node_modules/gltf-validator").is_dir()
        && cache.join("node/node_modules/three").is_dir();
    let blender = cache.join("bpy-5.0.1/bin/python").is_file();
    let required = std::env::var("FACEBAKE_REQUIRE_CLIENTS").is_ok_and(|v| v == "1");
    if !node || !blender {
        if required {
            panic!(
                "{test}: FACEBAKE_REQUIRE_CLIENTS=1 but the clients are not installed in {} (run tests/clients/setup.sh)",
                cache.display()
            );
        }
        note(&format!(
            "SKIPPED {test}: glTF clients not installed in {} (bash tests/clients/setup.sh)",
            cache.display()
        ));
        return None;
    }
    Some(Clients {
        cache,
        node,
        blender,
    })
}

impl Clients {
    fn run(&self, program: &Path, args: &[&str]) -> (i32, String, String) {
        self.run_in(program, args, &std::env::temp_dir())
    }

    /// [`Self::run`] with `tmp` as the program's TMPDIR.
    fn run_in(&self, program: &Path, args: &[&str], tmp: &Path) -> (i32, String, String) {
        let out = std::process::Command::new(program)
            .args(args)
            .env("FACEBAKE_CLIENTS_CACHE", &self.cache)
            .env("TMPDIR", tmp)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {}: {e}", program.display()));
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    /// Khronos validator on each file: `(numErrors, numWarnings, messages)` per file.
    pub fn validate(&self, files: &[PathBuf]) -> Vec<serde_json::Value> {
        let script = root().join("tests/clients/validate.mjs");
        let mut args = vec![script.to_str().unwrap().to_string()];
        args.extend(files.iter().map(|f| f.to_str().unwrap().to_string()));
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let (_, out, err) = self.run(Path::new("node"), &argv);
        let lines: Vec<serde_json::Value> = out
            .lines()
            .map(|l| {
                serde_json::from_str(l)
                    .unwrap_or_else(|e| panic!("validator output {l}: {e}\n{err}"))
            })
            .collect();
        assert_eq!(lines.len(), files.len(), "one line per file; stderr: {err}");
        lines
    }

    pub fn three(&self, file: &Path, extra: &[&str]) -> serde_json::Value {
        let script = root().join("tests/clients/three_inspect.mjs");
        let mut argv = vec![script.to_str().unwrap(), file.to_str().unwrap()];
        argv.extend_from_slice(extra);
        let (code, out, err) = self.run(Path::new("node"), &argv);
        assert_eq!(code, 0, "three_inspect failed: {out}\n{err}");
        serde_json::from_str(&out).unwrap()
    }

    pub fn blender(&self, file: &Path, extra: &[&str]) -> serde_json::Value {
        let script = root().join("tests/clients/blender_inspect.py");
        let py = self.cache.join("bpy-5.0.1/bin/python");
        let mut argv = vec![script.to_str().unwrap(), file.to_str().unwrap()];
        argv.extend_from_slice(extra);
        // Blender leaves a `blender_*` folder in TMPDIR each time: keep it in ours.
        let tmp = temp_dir(&format!("bpy-{}", BPY_RUNS.fetch_add(1, Ordering::Relaxed)));
        let (code, out, err) = self.run_in(&py, &argv, &tmp);
        let _ = std::fs::remove_dir_all(&tmp);
        assert_eq!(code, 0, "blender_inspect failed: {out}\n{err}");
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("blender output: {e}\n{out}"))
    }
}

/// A baked file as the gltf crate reads it: the first primitive's positions, its morph
/// targets' POSITION deltas, and every animation's (name, key times, weights per key).
pub struct Morphs {
    pub base: Vec<[f32; 3]>,
    pub targets: Vec<Vec<[f32; 3]>>,
    pub animations: Vec<(String, Vec<f32>, Vec<f32>)>,
}

pub fn read_morphs(bytes: &[u8]) -> Morphs {
    let (doc, buffers, _) = gltf::import_slice(bytes).expect("the gltf crate reads our file");
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let base = reader.read_positions().unwrap().collect();
    let targets = reader
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    let animations = doc
        .animations()
        .map(|a| {
            let ch = a.channels().next().unwrap();
            let r = ch.reader(|b| Some(&buffers[b.index()]));
            let times = r.read_inputs().unwrap().collect();
            let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(w)) = r.read_outputs()
            else {
                panic!("animation {:?} has no weights output", a.name())
            };
            (
                a.name().unwrap_or("").to_string(),
                times,
                w.into_f32().collect(),
            )
        })
        .collect();
    Morphs {
        base,
        targets,
        animations,
    }
}

/// Weights a LINEAR sampler plays at `t` (held outside the keys), in f64.
pub fn sample_weights(times: &[f32], weights: &[f32], t: f32) -> Vec<f64> {
    let k = weights.len() / times.len();
    let key = |i: usize| -> Vec<f64> {
        weights[i * k..(i + 1) * k]
            .iter()
            .map(|&w| w as f64)
            .collect()
    };
    let b = times.partition_point(|&x| x <= t);
    if b == 0 {
        return key(0);
    }
    if b == times.len() {
        return key(b - 1);
    }
    let s = (t - times[b - 1]) as f64 / (times[b] - times[b - 1]) as f64;
    key(b - 1)
        .iter()
        .zip(key(b))
        .map(|(x, y)| x * (1.0 - s) + y * s)
        .collect()
}

/// A file that may use KHR_mesh_quantization, decoded with the gltf crate (which does
/// not validate that extension, so validation is skipped): the first mesh's first
/// primitive in mesh units of the input (positions and POSITION/NORMAL deltas times the
/// scale of the node holding the mesh, normalized codes divided by 32767 or 127).
pub struct Decoded {
    pub base: Vec<[f64; 3]>,
    pub targets: Vec<Vec<[f64; 3]>>,
    pub normals: Vec<Vec<[f64; 3]>>,
    /// The primitive's indices (none when it has none).
    pub indices: Vec<u32>,
    /// Component types of the target POSITION accessors.
    pub position_types: Vec<gltf::accessor::DataType>,
    /// The uniform scale of the node holding the mesh (1 when unquantized).
    pub scale: f64,
    /// Its translation (the offset of UNSIGNED_SHORT base positions, `output.compress`).
    pub offset: [f64; 3],
}

pub fn decode_morphs(bytes: &[u8]) -> Decoded {
    use gltf::accessor::{DataType, Iter};
    let g = gltf::Gltf::from_slice_without_validation(bytes).expect("a glTF file");
    let blob = g.blob.clone().unwrap_or_default();
    let get = |_: gltf::Buffer| Some(blob.as_slice());
    let node = g
        .document
        .nodes()
        .find(|n| n.mesh().is_some_and(|m| m.index() == 0))
        .expect("a node holds mesh 0");
    let (t, _, s) = node.transform().decomposed();
    assert!(s[0] == s[1] && s[1] == s[2], "uniform scale: {s:?}");
    let scale = s[0] as f64;
    let offset = t.map(|c| c as f64);
    let read = |a: gltf::Accessor| -> Vec<[f64; 3]> {
        let norm = a.normalized();
        let v: Vec<[f64; 3]> = match a.data_type() {
            DataType::F32 => Iter::<[f32; 3]>::new(a, get)
                .unwrap()
                .map(|x| x.map(|c| c as f64))
                .collect(),
            DataType::I16 => Iter::<[i16; 3]>::new(a, get)
                .unwrap()
                .map(|x| x.map(|c| if norm { c as f64 / 32767.0 } else { c as f64 }))
                .collect(),
            DataType::I8 => Iter::<[i8; 3]>::new(a, get)
                .unwrap()
                .map(|x| x.map(|c| if norm { c as f64 / 127.0 } else { c as f64 }))
                .collect(),
            DataType::U16 => Iter::<[u16; 3]>::new(a, get)
                .unwrap()
                .map(|x| x.map(|c| if norm { c as f64 / 65535.0 } else { c as f64 }))
                .collect(),
            t => panic!("unexpected component type {t:?}"),
        };
        v
    };
    let prim = g
        .document
        .meshes()
        .next()
        .unwrap()
        .primitives()
        .next()
        .unwrap();
    let times_scale = |v: Vec<[f64; 3]>| -> Vec<[f64; 3]> {
        v.into_iter().map(|x| x.map(|c| c * scale)).collect()
    };
    let base = times_scale(read(prim.get(&gltf::Semantic::Positions).unwrap()))
        .into_iter()
        .map(|p: [f64; 3]| [0, 1, 2].map(|c| p[c] + offset[c]))
        .collect();
    let mut targets = Vec::new();
    let mut normals = Vec::new();
    let mut position_types = Vec::new();
    for t in prim.morph_targets() {
        let p = t.positions().unwrap();
        position_types.push(p.data_type());
        targets.push(times_scale(read(p)));
        if let Some(n) = t.normals() {
            normals.push(read(n));
        }
    }
    let indices = prim
        .reader(|_| Some(blob.as_slice()))
        .read_indices()
        .map(|i| i.into_u32().collect())
        .unwrap_or_default();
    Decoded {
        base,
        targets,
        normals,
        indices,
        position_types,
        scale,
        offset,
    }
}

/// A .glb with EXT_meshopt_compression turned back into a plain (quantized) .glb: every
/// compressed buffer view decoded with meshoptimizer (the `meshopt` crate) and its filter
/// undone, the fallback buffer dropped, the extension unlisted.
pub fn unpack_meshopt(bytes: &[u8]) -> Vec<u8> {
    let (mut json, bin) = glb_parts(bytes);
    let mut out = Vec::new();
    for v in json["bufferViews"].as_array_mut().unwrap() {
        let ext = v["extensions"]["EXT_meshopt_compression"].clone();
        let data = if ext.is_null() {
            let o = v["byteOffset"].as_u64().unwrap_or(0) as usize;
            bin[o..o + v["byteLength"].as_u64().unwrap() as usize].to_vec()
        } else {
            let o = ext["byteOffset"].as_u64().unwrap_or(0) as usize;
            let enc = &bin[o..o + ext["byteLength"].as_u64().unwrap() as usize];
            let (n, stride) = (
                ext["count"].as_u64().unwrap() as usize,
                ext["byteStride"].as_u64().unwrap() as usize,
            );
            let mut d = match ext["mode"].as_str().unwrap() {
                "ATTRIBUTES" => {
                    let mut d = vec![0u8; n * stride];
                    let rc = unsafe {
                        meshopt::ffi::meshopt_decodeVertexBuffer(
                            d.as_mut_ptr().cast(),
                            n,
                            stride,
                            enc.as_ptr(),
                            enc.len(),
                        )
                    };
                    assert_eq!(rc, 0, "meshopt decodes {v}");
                    d
                }
                "TRIANGLES" => {
                    let i: Vec<u32> = meshopt::decode_index_buffer(enc, n).unwrap();
                    if stride == 2 {
                        i.iter().flat_map(|&x| (x as u16).to_le_bytes()).collect()
                    } else {
                        i.iter().flat_map(|&x| x.to_le_bytes()).collect()
                    }
                }
                m => panic!("mode {m}"),
            };
            match ext["filter"].as_str() {
                None | Some("NONE") => {}
                Some("OCTAHEDRAL") => unsafe {
                    meshopt::ffi::meshopt_decodeFilterOct(d.as_mut_ptr().cast(), n, stride)
                },
                Some("EXPONENTIAL") => unsafe {
                    meshopt::ffi::meshopt_decodeFilterExp(d.as_mut_ptr().cast(), n, stride)
                },
                Some(f) => panic!("filter {f}"),
            }
            d.truncate(v["byteLength"].as_u64().unwrap() as usize);
            d
        };
        while out.len() % 4 != 0 {
            out.push(0);
        }
        v["buffer"] = serde_json::json!(0);
        v["byteOffset"] = serde_json::json!(out.len());
        v["byteLength"] = serde_json::json!(data.len());
        v.as_object_mut().unwrap().remove("extensions");
        out.extend_from_slice(&data);
    }
    while out.len() % 4 != 0 {
        out.push(0);
    }
    json["buffers"] = serde_json::json!([{ "byteLength": out.len() }]);
    for key in ["extensionsUsed", "extensionsRequired"] {
        json[key]
            .as_array_mut()
            .unwrap()
            .retain(|e| e != "EXT_meshopt_compression");
    }
    let mut text = serde_json::to_vec(&json).unwrap();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((28 + text.len() + out.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(&(out.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&out);
    glb
}

/// A JSON array of strings (a Blender object's `shape_keys`, a mesh's `targetNames`).
pub fn strs(v: &serde_json::Value) -> Vec<&str> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|k| k.as_str().unwrap_or_else(|| panic!("not a string: {k}")))
        .collect()
}
/// The JSON and BIN chunks of a .glb.
pub fn glb_parts(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let u = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    let json_len = u(12);
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let rest = 20 + json_len;
    let bin = if rest + 8 <= bytes.len() {
        bytes[rest + 8..rest + 8 + u(rest)].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}

// Builders shared by the topics: the demo recipe and its variants, the command line,
// the real recipes, the rig and the combined cast.

/// The demo recipe with `edits` (plain text replacements) applied, written into `dir`,
/// fixture paths made absolute. Returns its path.
pub fn demo_recipe(dir: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("recipes/demo.yaml")).unwrap();
    text = text.replace("../fixtures", fixtures().to_str().unwrap());
    for (from, to) in edits {
        assert!(text.contains(from), "edit `{from}` does not apply");
        text = text.replace(from, to);
    }
    let p = dir.join("recipe.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A 1×1 RGB PNG.
const PNG_1X1: &str = "89504e470d0a1a0a0000000d4948445200000001000000010802000000907753de0000000c49444154789c633830a1010003e401d1ef12f3bc0000000049454e44ae426082";

/// The demo head as `head.gltf` + `head.bin` in `dir`, its material's base colour from an
/// image at `image_uri`; the demo recipe with it as the mesh.
pub fn textured_gltf_demo(dir: &Path, image_uri: &str) -> PathBuf {
    let glb = std::fs::read(fixtures().join("demo_head.glb")).unwrap();
    let (mut json, bin) = crate::util::glb_parts(&glb);
    std::fs::write(dir.join("head.bin"), &bin).unwrap();
    json["buffers"] = serde_json::json!([{ "byteLength": bin.len(), "uri": "head.bin" }]);
    json["images"] = serde_json::json!([{ "uri": image_uri }]);
    json["textures"] = serde_json::json!([{ "source": 0 }]);
    json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] =
        serde_json::json!({ "index": 0 });
    let gltf = dir.join("head.gltf");
    std::fs::write(&gltf, serde_json::to_vec(&json).unwrap()).unwrap();
    demo_recipe(
        dir,
        &[(
            format!("{}/demo_head.glb", fixtures().display()).as_str(),
            s(&gltf),
        )],
    )
}

/// The bytes of a 1×1 RGB PNG.
pub fn png_1x1() -> Vec<u8> {
    (0..PNG_1X1.len() / 2)
        .map(|i| u8::from_str_radix(&PNG_1X1[2 * i..2 * i + 2], 16).unwrap())
        .collect()
}

/// The demo baked with `targets: basis` at `tolerance_mm`, in `dir`. The basis is linear in
/// the markers, so the recipe turns the (non-linear) rotation-aware step and jaw bulge off.
pub fn basis_recipe(dir: &Path, tolerance_mm: f64) -> PathBuf {
    demo_recipe(
        dir,
        &[
            (
                "targets: keyshapes",
                &format!("targets: basis\n  basis_tolerance_mm: {tolerance_mm}"),
            ),
            LINEAR,
        ],
    )
}

/// [`basis_recipe`] at 0.1 mm with `compress: meshopt` and `vertex_order: order`.
pub fn meshopt_basis_recipe(dir: &Path, order: &str) -> PathBuf {
    let r = basis_recipe(dir, 0.1);
    let text = std::fs::read_to_string(&r).unwrap().replace(
        "animations: true ",
        &format!("animations: true\n  compress: meshopt\n  vertex_order: {order} "),
    );
    std::fs::write(&r, text).unwrap();
    r
}

/// The demo's solve without the rotation-aware step and the jaw bulge: linear in the
/// markers.
pub const LINEAR: (&str, &str) = (
    "constraint_weight: 5.0",
    "rotations: 0\n  jaw_bulge: 0\n  constraint_weight: 5.0",
);

/// The demo recipe with `output.quantize: true`.
/// [`demo_recipe`] edits for a `compress: meshopt` bake written as `.gltf` + `.bin`.
pub const MESHOPT_GLTF: &[(&str, &str)] = &[
    (
        "animations: true ",
        "animations: true\n  compress: meshopt ",
    ),
    ("format: glb", "format: gltf"),
];

pub const QUANTIZE: &[(&str, &str)] =
    &[("animations: true ", "animations: true\n  quantize: true ")];

/// Writes the demo head with tangents into `dir` and returns the demo recipe baking it
/// (with `edits`).
pub fn tangent_recipe(dir: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let mesh = dir.join("head_tangents.glb");
    let doc = facebake::tools::fixtures::head_document_with_tangents(
        facebake::tools::fixtures::HEAD_NU,
        facebake::tools::fixtures::HEAD_NV,
    );
    facebake::export::write::write_glb(&mesh, &doc).unwrap();
    let from = format!("{}/demo_head.glb", fixtures().display());
    let mut all = vec![(from.as_str(), mesh.to_str().unwrap())];
    all.extend_from_slice(edits);
    demo_recipe(dir, &all)
}

pub fn facebake(args: &[&str]) -> (i32, String, String) {
    facebake_in(&std::env::current_dir().unwrap(), args)
}

/// [`facebake`] run in the working folder `cwd`.
pub fn facebake_in(cwd: &Path, args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_facebake"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A copy of the demo fixtures and recipe in `dir`, so a test can edit the inputs.
pub fn private_demo(dir: &Path) -> std::path::PathBuf {
    let fx = dir.join("fixtures");
    std::fs::create_dir_all(&fx).unwrap();
    for f in [
        "demo_head.glb",
        "demo_head.markers.yaml",
        "demo_expressions.trc",
    ] {
        std::fs::copy(fixtures().join(f), fx.join(f)).unwrap();
    }
    let r = dir.join("recipes");
    std::fs::create_dir_all(&r).unwrap();
    let recipe = r.join("demo.yaml");
    std::fs::copy(root().join("recipes/demo.yaml"), &recipe).unwrap();
    recipe
}

/// Bakes `recipes/real/<name>.yaml` into `out`; returns the report.
pub fn bake_real(name: &str, out: &Path) -> facebake::pipeline::report::BakeReport {
    let recipe = root().join(format!("recipes/real/{name}.yaml"));
    let plan = facebake::pipeline::recipe::plan::load(&recipe, Some(out))
        .unwrap_or_else(|e| panic!("{e}"));
    facebake::pipeline::bake::bake(&plan).unwrap_or_else(|e| panic!("{e}"))
}

/// Writes the rig into `dir` and a three-character recipe with `output` lines; `combined`
/// adds `combined: cast`.
pub fn cast_recipe(dir: &Path, output: &str, combined: bool) -> PathBuf {
    write_rig(dir);
    let fix = fixtures();
    let fix = fix.display();
    let set = |name: &str, clips: &str| {
        format!(
            "  - name: {name}
    file: {fix}/demo_expressions.trc
    up_axis: y
    neutral_frame: 0
    stable_markers: {STABLE}
    clips:
{clips}"
        )
    };
    let text = format!(
        "version: 1
characters:
  - name: demo_head
    mesh: {fix}/demo_head.glb
    node: Head
    marker_file: {fix}/demo_head.markers.yaml
    expressions: [basic]
  - name: twin
    mesh: {fix}/demo_head.glb
    node: Head
    marker_file: {fix}/demo_head.markers.yaml
  - name: rig
    mesh: rig.glb
    marker_file: rig.markers.yaml
    expressions: [basic]
{}expressions:
{}{}output:
{output}{}",
        rig_character(),
        set(
            "basic",
            "      - { name: anger, frames: [30, 99] }\n      - { name: surprise, frames: [380, 449] }\n"
        ),
        set("extra", "      - { name: happiness, frames: [240, 309] }\n"),
        if combined { "  combined: cast\n" } else { "" },
    );
    let p = dir.join(if combined { "cast.yaml" } else { "apart.yaml" });
    std::fs::write(&p, text).unwrap();
    p
}

/// Writes the rig (`rig.glb`) and its marker map (`rig.markers.yaml`) into `dir`.
pub fn write_rig(dir: &Path) {
    facebake::export::write::write_glb(
        &dir.join("rig.glb"),
        &facebake::tools::fixtures_rig::rig_document(true),
    )
    .unwrap();
    std::fs::write(
        dir.join("rig.markers.yaml"),
        facebake::tools::fixtures_rig::rig_marker_map_yaml(),
    )
    .unwrap();
}

/// The variants every test runs: plain GLB; `.gltf` with quantized deltas and head motion.
pub const VARIANTS: [(&str, &str); 2] = [
    ("glb", "  format: glb\n"),
    (
        "gltf_quantized",
        "  format: gltf\n  quantize: true\n  head_motion: true\n",
    ),
];

pub const STABLE: &str = "[ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]";

pub const JAW: &str = "[Chin, Chin_L1, Chin_R1, Chin_L2, Chin_R2]";

/// The rig recipe's character part: every role.
pub fn rig_character() -> String {
    format!(
        "    marker_space: scene
    primitives:
      - {{ material: skin, role: deform }}
      - {{ material: scalp, role: deform }}
      - {{ material: teeth_upper, role: rigid, markers: {STABLE} }}
      - {{ material: teeth_lower, role: rigid, markers: {JAW} }}
      - {{ material: tongue, role: rigid, markers: {JAW} }}
      - {{ node: Eyes, role: rigid, markers: {STABLE} }}
      - {{ material: lashes, role: exclude }}
"
    )
}

/// Cleaning options for a capture already in metres and +Y up: `markers` kept, `stable`
/// for stabilization, neutral frame 0, gaps filled by default, no smoothing. Tests change
/// the fields they are about with `CleanOptions { frames: .., ..clean_options(..) }`.
pub fn clean_options<'a>(
    markers: &'a [String],
    stable: &'a [String],
) -> facebake::clean::CleanOptions<'a> {
    facebake::clean::CleanOptions {
        markers,
        stable_markers: stable,
        frames: None,
        neutral: facebake::clean::NeutralSpec::Frame(0),
        units: None,
        up_axis: facebake::clean::UpAxis::Y,
        gaps: Default::default(),
        smoothing: None,
    }
}

/// The GLB of `recipe` (a `targets: frames` bake) as the bake writes it, each frame
/// turned into its written deltas as soon as it is solved, and as formed from every
/// frame's f64 displacement held until export (what `solve_in_memory` keeps).
pub fn frames_written_and_held(recipe: &Path, out: &Path) -> (Vec<u8>, Vec<u8>) {
    use facebake::pipeline::bake;
    let plan = facebake::pipeline::recipe::plan::load(recipe, Some(out)).unwrap();
    assert_eq!(
        plan.output.targets,
        facebake::pipeline::recipe::TargetsMode::Frames
    );
    let glb = |mut b: Vec<bake::BakedCharacter>| {
        facebake::export::write::glb_bytes(&b.remove(0).document)
    };
    let written = bake::bake_in_memory(&plan).unwrap();
    assert!(written[0].solved.is_none());
    let held = bake::solve_in_memory(&plan).unwrap();
    assert!(held[0].solved.is_some());
    (glb(written), glb(held))
}
