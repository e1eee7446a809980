//! `facebake eval` on a generated fixture with known analytic deformations, the errors of
//! a bad eval recipe, and (when ../shared/data is here) the ICT FaceKit eval itself.
//!
//! The fixture is the demo head (`fixtures::head_mesh`, coarse) written as OBJ in metres,
//! with four analytic shapes (p ↦ p + U(p)) and the demo marker map. Bounds, and why:
//!
//! - `shift` (a constant U): every row-normalized Laplacian has L·1 = 0, so a constant U
//!   has zero energy and meets every constraint: it is the unique minimizer (A is positive
//!   definite). RBF reproduces affine fields through its polynomial part and its
//!   interpolation is unique. So every method is exact on every target: rel ≤ 1e-9.
//! - `linear` (U = G p + t): RBF is exact (rel ≤ 1e-9). The Laplacian methods are not (L p
//!   is the mean-curvature normal, not 0), but the true field is feasible with zero
//!   constraint residual, so the solution's energy is at most the truth's:
//!   ‖L U*‖² + w² Σ_k |s_k U* − d_k|² ≤ ‖L U_true‖², hence every marker misses by at most
//!   ‖L U_true‖_F / w. Checked with L assembled here, for every scheme.
//! - `linear2` = 2 × `linear`: every method is linear in the marker displacements, so the
//!   errors double exactly and rel is unchanged.
//! - `hidden` (a bump at the back of the head that is exactly zero at every marker): the
//!   markers see no motion, every method returns U = 0, so the error is the true motion:
//!   rel = 1 and far_rel = 1 exactly (to rounding).

use std::path::{Path, PathBuf};

use facebake::core::geom::{self, V3};
use facebake::solve::laplacian::{self, WeightScheme};
use facebake::tools::eval::{self, RunOptions};
use facebake::tools::fixtures;

use crate::util::{root, shared_data, temp_dir};

const NU: usize = 28;
const NV: usize = 22;

fn shift(_p: V3) -> V3 {
    [0.002, -0.001, 0.003]
}

const G: [[f64; 3]; 3] = [[0.02, 0.01, 0.0], [0.0, 0.03, 0.01], [0.01, 0.0, -0.02]];

fn linear(p: V3) -> V3 {
    geom::add(geom::mat_vec(&G, p), [0.0005, 0.0, -0.0005])
}

/// Centre of the hidden bump: the back of the head, far from every (front) marker.
fn bump_centre() -> V3 {
    fixtures::surface(std::f64::consts::PI, 0.2, 1.0)
}

const BUMP_R: f64 = 0.04;

fn hidden(p: V3) -> V3 {
    let r2 =
        geom::dot(geom::sub(p, bump_centre()), geom::sub(p, bump_centre())) / (BUMP_R * BUMP_R);
    let f = if r2 < 1.0 {
        (1.0 - r2) * (1.0 - r2)
    } else {
        0.0
    };
    [0.0, 0.0, -0.004 * f]
}

/// A smooth "jaw" field below the mouth: no exact answer, used for the marker bound.
fn smooth(p: V3) -> V3 {
    let s = ((-0.02 - p[1]) / 0.06).clamp(0.0, 1.0);
    let s = s * s * (3.0 - 2.0 * s);
    [0.0005 * p[0] / 0.08, -0.006 * s, 0.002 * s]
}

type Field = fn(V3) -> V3;

fn obj_text(positions: &[V3], triangles: &[[u32; 3]]) -> String {
    let mut s = String::from("# facebake eval test fixture (metres)\n");
    for p in positions {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for t in triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// Writes the fixture (neutral, shapes, marker map) into `dir/data`.
fn write_fixture(dir: &Path) {
    let head = fixtures::head_mesh(NU, NV);
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(
        data.join("neutral.obj"),
        obj_text(&head.positions, &head.triangles),
    )
    .unwrap();
    let fields: [(&str, Field); 4] = [
        ("shift", shift),
        ("linear", linear),
        ("hidden", hidden),
        ("smooth", smooth),
    ];
    for (name, f) in fields {
        let moved: Vec<V3> = head.positions.iter().map(|&p| geom::add(p, f(p))).collect();
        std::fs::write(
            data.join(format!("{name}.obj")),
            obj_text(&moved, &head.triangles),
        )
        .unwrap();
    }
    std::fs::write(data.join("markers.yaml"), fixtures::marker_map_yaml(NU, NV)).unwrap();
}

const RECIPE: &str = "version: 1
name: analytic
source: { neutral: data/neutral.obj, shapes: data, units: m, markers: data/markers.yaml }
methods: [convex, cotangent, uniform, rbf]
targets: [same, subdivided, subdivided_regular]
far_from_markers_mm: 30
expressions:
  - { name: shift_only, shapes: { shift: 1.0 } }
  - { name: mixed, shapes: { shift: 0.5, linear: 1.0 } }
  - { name: linear2, shapes: { linear: 2.0 } }
  - { name: unseen, shapes: { hidden: 1.0 } }
single_shapes: all
outputs:
  report: out/report.json
  markdown: out/eval.md
  contact_sheet: { path: out/sheet.png, cell_height: 40, target: subdivided }
  marker_preview: out/markers.png
";

fn setup(name: &str, recipe: &str) -> (PathBuf, PathBuf) {
    let dir = temp_dir(name);
    write_fixture(&dir);
    let path = dir.join("eval.yaml");
    std::fs::write(&path, recipe).unwrap();
    (dir, path)
}

fn row<'a>(
    rep: &'a eval::EvalReport,
    target: &str,
    method: &str,
    expression: &str,
) -> &'a eval::report::ResultRow {
    rep.results
        .iter()
        .find(|r| r.target == target && r.method == method && r.expression == expression)
        .unwrap_or_else(|| panic!("no row {target} {method} {expression}"))
}

const METHODS: [&str; 4] = ["convex", "cotangent", "uniform", "rbf"];
const TARGETS: [&str; 3] = ["same", "subdivided", "subdivided_regular"];

/// The far region is split into the vertices below every marker and the rest: on every
/// row with a split, the two parts' squared errors add up to the far region's.
fn far_split_adds_up(rep: &eval::EvalReport) -> usize {
    let mut checked = 0;
    for t in &rep.targets {
        let Some(below) = t.far_below_vertices else {
            continue;
        };
        assert!(below <= t.far_vertices, "{}", t.name);
        let border = t.far_vertices - below;
        for r in rep.results.iter().filter(|r| r.target == t.name) {
            let sq = |x: Option<f64>, n: usize| x.map_or(0.0, |x| x * x * n as f64);
            let whole = sq(r.far_rms_mm, t.far_vertices);
            let parts = sq(r.far_below_rms_mm, below) + sq(r.far_border_rms_mm, border);
            assert!(
                (whole - parts).abs() <= 1e-9 * whole.max(1e-12),
                "{} {} {}: far {whole} against below + border {parts}",
                t.name,
                r.method,
                r.expression
            );
            assert_eq!(r.far_below_rms_mm.is_some(), below > 0);
            assert_eq!(r.far_border_rms_mm.is_some(), border > 0);
            checked += 1;
        }
    }
    checked
}

#[test]
fn analytic_fixture_meets_the_derived_bounds() {
    let (dir, path) = setup("eval-analytic", RECIPE);
    let out = eval::run(&path, &RunOptions::default()).unwrap();
    let rep = &out.report;

    // Every method × target × expression has its row, and the means.
    let expressions = [
        "shift_only",
        "mixed",
        "linear2",
        "unseen",
        "hidden",
        "linear",
        "shift",
        "smooth",
    ];
    assert_eq!(
        rep.results.len(),
        TARGETS.len() * METHODS.len() * expressions.len()
    );
    assert_eq!(rep.summary.len(), TARGETS.len() * METHODS.len() * 2);
    assert!(rep.notes.iter().all(|n| !n.failed), "{:?}", rep.notes);
    let table = rep.table();
    for m in METHODS {
        assert!(table.contains(m), "{m} missing from the table:\n{table}");
    }
    assert!(!rep.markdown().contains("Mouth opening per expression"));

    // The re-meshed copies: one new vertex per edge, four triangles per triangle.
    let mesh = eval::load::obj_mesh(&dir.join("data/neutral.obj"), 1.0).unwrap();
    let mut edges: Vec<(u32, u32)> = mesh
        .triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.sort();
    edges.dedup();
    for t in &rep.targets[1..] {
        assert_eq!(t.vertices, mesh.vertex_count() + edges.len(), "{}", t.name);
        assert_eq!(t.triangles, 4 * mesh.triangles.len());
    }
    assert!(
        rep.targets[0].far_vertices > 0,
        "the back of the head is far from the markers"
    );
    far_split_adds_up(rep);

    for t in TARGETS {
        for m in METHODS {
            // Constant field: exact everywhere.
            for e in ["shift", "shift_only"] {
                let r = row(rep, t, m, e);
                assert!(r.rel.unwrap() < 1e-9, "{t} {m} {e}: rel {:?}", r.rel);
                assert!(r.max_mm < 1e-6, "{t} {m} {e}: max {} mm", r.max_mm);
                assert_eq!(r.flipped, 0);
                // The demo head's mouth is closed: there is no opening to measure.
                assert_eq!(r.mouth_opening_err_mm, None, "{t} {m} {e}");
                // A rigid shift folds nothing.
                assert_eq!((r.creases, r.deep_creases), (0, 0), "{t} {m} {e}");
            }
            // The means' creases are the sums of their rows'.
            for s in rep
                .summary
                .iter()
                .filter(|s| s.target == t && s.method == m)
            {
                let rows = || {
                    rep.results
                        .iter()
                        .filter(|r| r.target == t && r.method == m && r.kind == s.set)
                };
                let creases: usize = rows().map(|r| r.creases).sum();
                assert_eq!(s.creases, creases, "{t} {m}");
                let not_in_truth: usize = rows().map(|r| r.creases_not_in_truth).sum();
                assert_eq!(s.creases_not_in_truth, not_in_truth, "{t} {m}");
            }
            // The folds the truth does not make are among the clone's.
            for r in rep
                .results
                .iter()
                .filter(|r| r.target == t && r.method == m)
            {
                assert!(
                    r.creases_not_in_truth <= r.creases,
                    "{t} {m} {}",
                    r.expression
                );
            }
            // Linearity: twice the field, twice the error, the same rel.
            let (a, b) = (row(rep, t, m, "linear"), row(rep, t, m, "linear2"));
            assert!(
                (b.rms_mm - 2.0 * a.rms_mm).abs() <= 1e-9 * b.rms_mm.max(1e-12),
                "{t} {m}"
            );
            assert!((b.rel.unwrap() - a.rel.unwrap()).abs() < 1e-9, "{t} {m}");
            // The unseen bump: nothing moves, the error is the motion.
            for e in ["hidden", "unseen"] {
                let r = row(rep, t, m, e);
                assert!(
                    (r.rel.unwrap() - 1.0).abs() < 1e-12,
                    "{t} {m} {e}: rel {:?}",
                    r.rel
                );
                assert!((r.far_rel.unwrap() - 1.0).abs() < 1e-12, "{t} {m} {e}");
                assert!((r.rms_mm - r.motion_rms_mm).abs() < 1e-12);
                assert_eq!(r.flipped, 0);
                assert_eq!(r.marker_max_mm, 0.0);
            }
        }
        // RBF reproduces affine fields exactly.
        for e in ["linear", "linear2", "mixed"] {
            let r = row(rep, t, "rbf", e);
            assert!(r.rel.unwrap() < 1e-9, "{t} rbf {e}: rel {:?}", r.rel);
            assert!(r.marker_max_mm < 1e-9);
        }
    }

    // Laplacian markers miss by at most ‖L U_true‖ / w (same mesh).
    let w = facebake::pipeline::recipe::DEFAULT_CONSTRAINT_WEIGHT;
    for (m, scheme) in [
        ("convex", WeightScheme::Convex),
        ("cotangent", WeightScheme::Cotangent),
        ("uniform", WeightScheme::Uniform),
    ] {
        let lap = laplacian::assemble(scheme, &mesh.positions, &mesh.triangles).unwrap();
        for (e, f) in [("linear", linear as Field), ("smooth", smooth)] {
            let u: Vec<V3> = mesh.positions.iter().map(|&p| f(p)).collect();
            let lu = lap.apply(&u);
            let norm = lu.iter().map(|x| geom::dot(*x, *x)).sum::<f64>().sqrt();
            let bound_mm = norm / w * 1e3;
            let r = row(rep, "same", m, e);
            assert!(
                r.marker_max_mm <= bound_mm * (1.0 + 1e-6),
                "{m} {e}: marker miss {} mm > bound {bound_mm} mm",
                r.marker_max_mm
            );
            // The field moves and the clone is not trivially exact: the bound has content.
            assert!(r.rel.unwrap() > 1e-6 && r.rms_mm > 0.0, "{m} {e}");
        }
    }

    // Outputs: JSON, Markdown block, contact sheet and marker preview.
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/report.json")).unwrap()).unwrap();
    assert_eq!(json["results"].as_array().unwrap().len(), rep.results.len());
    let md = std::fs::read_to_string(dir.join("out/eval.md")).unwrap();
    let (begin, end) = eval::markdown_markers("analytic");
    assert!(md.contains(&begin) && md.contains(&end));
    for m in METHODS {
        assert!(
            md.contains(&format!("| {m} |")),
            "{m} missing from the Markdown"
        );
    }
    let sheet = std::fs::read(dir.join("out/sheet.png")).unwrap();
    let img = image::load_from_memory(&sheet).unwrap();
    assert!(
        img.width() > 200 && img.height() > 5 * 40,
        "{}x{}",
        img.width(),
        img.height()
    );
    assert!(dir.join("out/markers.png").is_file());
    assert_eq!(out.written.len(), 4);

    // Same inputs, same bytes.
    let again = dir.join("again");
    let opts = RunOptions {
        out_dir: Some(again.clone()),
        ..Default::default()
    };
    eval::run(&path, &opts).unwrap();
    assert_eq!(
        std::fs::read(again.join("report.json")).unwrap(),
        std::fs::read(dir.join("out/report.json")).unwrap()
    );
    assert_eq!(std::fs::read(again.join("sheet.png")).unwrap(), sheet);
}

fn expect_usage_error(name: &str, recipe: &str, needles: &[&str]) -> String {
    let (_dir, path) = setup(name, recipe);
    let err = eval::run(&path, &RunOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(err.is_usage(), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
    msg
}

#[test]
fn bad_recipes_name_the_problem() {
    // A shape that is not in the folder: the key and the file.
    expect_usage_error(
        "eval-missing-shape",
        &RECIPE.replace("{ shift: 0.5, linear: 1.0 }", "{ shift: 0.5, grin: 1.0 }"),
        &["expressions[1].shapes.grin", "grin.obj", "not found"],
    );
    // An unknown method: file, line and column, and the accepted names.
    let msg = expect_usage_error(
        "eval-unknown-method",
        &RECIPE.replace("methods: [convex, cotangent,", "methods: [convex, cotan,"),
        &["cotan", "cotangent", "rbf"],
    );
    assert!(msg.contains("eval.yaml:4:"), "{msg}");
    // An unknown key.
    let msg = expect_usage_error(
        "eval-unknown-key",
        &RECIPE.replace("far_from_markers_mm: 30", "far_mm: 30"),
        &["far_mm"],
    );
    assert!(msg.contains("eval.yaml:6:"), "{msg}");
    // A kernel on a Laplacian method.
    expect_usage_error(
        "eval-kernel-on-convex",
        &RECIPE.replace(
            "methods: [convex,",
            "methods: [{ method: convex, kernel: cubic },",
        ),
        &["methods[0].kernel"],
    );
    // The jaw bulge is a Laplacian refinement, and not negative.
    expect_usage_error(
        "eval-bulge-on-rbf",
        &RECIPE.replace(
            "methods: [convex,",
            "methods: [{ method: rbf, jaw_bulge: 0.3 }, convex,",
        ),
        &["methods[0].jaw_bulge", "Laplacian"],
    );
    expect_usage_error(
        "eval-bulge-negative",
        &RECIPE.replace(
            "methods: [convex,",
            "methods: [{ method: convex, jaw_bulge: -1 }, convex,",
        ),
        &["methods[0].jaw_bulge", ">= 0"],
    );
    // `default` is the bake's settings and takes no options.
    expect_usage_error(
        "eval-default-options",
        &RECIPE.replace(
            "methods: [convex,",
            "methods: [{ method: default, constraint_weight: 2 }, convex,",
        ),
        &["methods[0]", "default"],
    );
    // The warped target needs landmarks to find its map from.
    expect_usage_error(
        "eval-warped-without-landmarks",
        &RECIPE.replace("targets: [same,", "targets: [warped, same,"),
        &["targets[0]", "warped", "correspondence"],
    );
    // A landmark that is not one of the 68, and a curve method the recipe does not list.
    let with_corr = |body: &str| {
        RECIPE.replace(
            "far_from_markers_mm: 30\n",
            &format!("far_from_markers_mm: 30\ncorrespondence: {{ landmark_file: data/lm.json, {body} }}\n"),
        )
    };
    expect_usage_error(
        "eval-landmark-out-of-range",
        &with_corr("landmarks: [36, 39, 42, 70]"),
        &["correspondence.landmarks[3]", "70"],
    );
    expect_usage_error(
        "eval-curve-method",
        &with_corr("landmarks: [36, 39, 42, 45], methods: [default]"),
        &["correspondence.methods[0]", "default"],
    );
    // A sheet column that is not an expression.
    expect_usage_error(
        "eval-sheet-column",
        &RECIPE.replace("cell_height: 40,", "cell_height: 40, expressions: [grin],"),
        &["outputs.contact_sheet.expressions[0]", "grin"],
    );
}

#[test]
fn a_shape_with_another_topology_is_a_mesh_error() {
    let (dir, path) = setup("eval-topology", RECIPE);
    let other = fixtures::head_mesh(NU + 1, NV);
    std::fs::write(
        dir.join("data/smooth.obj"),
        obj_text(&other.positions, &other.triangles),
    )
    .unwrap();
    let err = eval::run(&path, &RunOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(!err.is_usage());
    assert!(
        msg.contains("smooth.obj") && msg.contains("vertices"),
        "{msg}"
    );
}

#[test]
fn ict_facekit_eval_has_every_row() {
    let Some(_data) = shared_data("ict_facekit_eval_has_every_row") else {
        return;
    };
    let recipe = root().join("recipes/eval/ict.yaml");
    let out_dir = temp_dir("eval-ict");

    // The committed marker map is what --place-markers writes.
    let (placed, _) = eval::place_markers(&recipe, Some(&out_dir)).unwrap();
    assert_eq!(
        std::fs::read_to_string(&placed).unwrap(),
        std::fs::read_to_string(root().join("recipes/eval/ict_facekit.markers.yaml")).unwrap(),
        "recipes/eval/ict_facekit.markers.yaml is stale: re-run `facebake eval recipes/eval/ict.yaml --place-markers`"
    );

    let opts = RunOptions {
        report: Some(out_dir.join("ict.json")),
        out_dir: Some(out_dir.clone()),
        no_sheet: true,
    };
    // The committed recipe with a shorter curve (N = 2000 takes minutes in a debug build).
    let text = std::fs::read_to_string(&recipe).unwrap();
    let short = out_dir.join("ict_short.yaml");
    let dir = recipe.parent().unwrap().display().to_string();
    let text = text
        .replace("../../../shared/", &format!("{dir}/../../../shared/"))
        .replace(
            "markers: ict_facekit",
            &format!("markers: {dir}/ict_facekit"),
        )
        .replace("points: [41, 150, 500, 2000]", "points: [150, 500]");
    assert!(
        text.contains("points: [150, 500]"),
        "the recipe's curve changed"
    );
    std::fs::write(&short, text).unwrap();
    let rep = eval::run(&short, &opts).unwrap().report;
    let basic = [
        "anger",
        "disgust",
        "fear",
        "happiness",
        "sadness",
        "surprise",
    ];
    let shapes = rep
        .expressions
        .iter()
        .filter(|e| e.kind == eval::recipe::ExpressionKind::Shape)
        .count();
    assert_eq!(shapes, 53);
    assert_eq!(rep.source.vertices, 6706);
    assert_eq!(rep.source.markers, 41);
    assert_eq!(rep.results.len(), 3 * 5 * (6 + 53), "{:?}", rep.notes);
    // The warped target: its 41 markers found from 8 landmarks within a few mm of their
    // exact (warped) places (measured 1.5 mm mean, 4.3 max).
    let warped = rep.targets.iter().find(|t| t.name == "warped").unwrap();
    let [mean, max, _, _] = warped.found_markers_mm.unwrap();
    assert!(mean < 2.5 && max < 8.0, "found markers {mean} / {max} mm");
    // The curve: N = 150 and 500 on every target, convex and default; on `warped` also
    // through the exact correspondence and with the true motion. Measured mean RMS at
    // N = 500, convex: same 0.28, subdivided 0.27, warped 0.34 (exact 0.33).
    let curve = |t: &str, n: usize, m: &str, c: &str| {
        rep.curve
            .iter()
            .find(|r| r.target == t && r.points == n && r.method == m && r.correspondence == c)
            .unwrap_or_else(|| panic!("no curve row {t} {n} {m} {c}"))
            .mean_rms_mm
    };
    assert_eq!(rep.curve.len(), 2 * 2 * (1 + 1 + 3));
    for t in ["same", "subdivided", "warped"] {
        assert!(curve(t, 500, "convex", "found") < curve(t, 150, "convex", "found"));
        assert!(curve(t, 500, "convex", "found") < 0.4, "{t}");
    }
    let (found, exact) = (
        curve("warped", 500, "convex", "found"),
        curve("warped", 500, "convex", "exact"),
    );
    assert!(
        found - exact < 0.05,
        "correspondence share {found} - {exact}"
    );
    for t in &rep.targets {
        // Both eyes' rims and the lip line, a few hundred vertices each on 6.7k (more on
        // the subdivided copy), never the outer border.
        assert!(
            t.lip_vertices > 100 && t.eyelid_vertices > 100,
            "{}: {} lip, {} eyelid vertices",
            t.name,
            t.lip_vertices,
            t.eyelid_vertices
        );
        assert!(t.lip_vertices + t.eyelid_vertices < t.vertices / 2);
        // The mouth is open at rest, 11.1 mm between the middles of the lip edges.
        let rest = t
            .rest_mouth_opening_mm
            .expect("the mouth opening is measured");
        assert!(
            (10.0..12.5).contains(&rest),
            "{}: rest opening {rest}",
            t.name
        );
    }
    // Under the chin: a third of the far region lies below every marker (124 of 326
    // vertices on the ICT mesh), and its error adds up with the border's.
    for t in &rep.targets {
        let below = t
            .far_below_vertices
            .expect("the 41 markers give a face frame");
        assert!(
            below > t.far_vertices / 5 && below < t.far_vertices / 2,
            "{}: {below} of {} far vertices below every marker",
            t.name,
            t.far_vertices
        );
    }
    assert_eq!(far_split_adds_up(&rep), rep.results.len());
    // Surprise opens the jaw: the mouth opening grows by more than 15 mm.
    let info = |name: &str| rep.expressions.iter().find(|e| e.name == name).unwrap();
    let rest = rep.targets[0].rest_mouth_opening_mm.unwrap();
    let opened = info("surprise").mouth_opening_mm.unwrap() - rest;
    assert!(opened > 15.0, "surprise opens the mouth by {opened} mm");
    // The ICT face has a mouth opening: its lip band's crossings are counted, for the
    // clones and for the true shapes themselves.
    assert!(rep.summary.iter().all(|s| s.lip_crossings.is_some()));
    assert!(
        rep.targets[0]
            .truth_quality
            .iter()
            .all(|q| q.lip_crossings.is_some() && q.creases > 0)
    );
    let default = rep.methods.iter().find(|m| m.label == "default").unwrap();
    assert!(default.is_default);
    let table = rep.table();
    for t in ["same", "subdivided"] {
        for m in ["convex", "cotangent", "uniform", "rbf", "default"] {
            for e in basic {
                let r = row(&rep, t, m, e);
                assert!(
                    r.rms_mm.is_finite() && r.rms_mm > 0.0 && r.rel.unwrap() < 1.0,
                    "{t} {m} {e}"
                );
                // Soft constraints at w = 5 and interpolating RBF both hit the markers to
                // well under a tenth of a millimetre.
                assert!(r.marker_max_mm < 0.1, "{t} {m} {e}: {}", r.marker_max_mm);
            }
            // The ICT mesh's mouth and eyes are open: both bands are measured.
            let r = row(&rep, t, m, "surprise");
            assert!(
                r.lips_rms_mm.is_some_and(|x| x > 0.0) && r.eyelids_rms_mm.is_some_and(|x| x > 0.0),
                "{t} {m}: lips {:?}, eyelids {:?}",
                r.lips_rms_mm,
                r.eyelids_rms_mm
            );
            // Every method opens the mouth, neither shut nor twice as far: its error is
            // less than the opening's change.
            let err = r.mouth_opening_err_mm.expect("mouth opening error");
            assert!(err.abs() < opened, "{t} {m}: surprise mouth error {err} mm");
            let line = format!("{t:<10} {m}");
            assert!(
                table.lines().any(|l| l.starts_with(&line)),
                "no `{line}` row:\n{table}"
            );
        }
    }
}
