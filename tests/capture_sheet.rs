//! `facebake eval` on a capture recipe: a capture cloned with every method as a contact
//! sheet (no ground truth). The demo fixtures run offline; the real capture on Lee
//! Perry-Smith and Suzanne needs ../shared/data.

use std::path::{Path, PathBuf};

use facebake::tools::eval::capture::{self, CaptureOutput};

use crate::util;

const METHODS: [&str; 5] = ["convex", "cotangent", "uniform", "rbf", "default"];

fn run(recipe: &Path, out: &Path) -> CaptureOutput {
    capture::run(recipe, Some(&out.join("report.json")), Some(out), false).unwrap()
}

/// The fraction of pixels in a rectangle that are not paper white.
fn inked(img: &image::RgbaImage, x0: u32, y0: u32, w: u32, h: u32) -> f64 {
    let mut n = 0;
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            if img.get_pixel(x, y).0[..3] != [255, 255, 255] {
                n += 1;
            }
        }
    }
    n as f64 / (w * h) as f64
}

/// Every render of the sheet (markers row and one row per method, two renders per
/// column) has the mesh in it, and the picture has the layout's size.
fn assert_every_cell_drawn(out: &CaptureOutput, columns: usize, rows: usize) {
    let layout = out.layout.as_ref().expect("a sheet was drawn");
    let png = out
        .written
        .iter()
        .find(|p| p.extension().is_some_and(|e| e == "png"))
        .unwrap();
    let img = image::open(png).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), (layout.width, layout.height));
    assert_eq!(layout.origins.len(), 1 + rows);
    for (r, row) in layout.origins.iter().enumerate() {
        assert_eq!(row.len(), columns);
        for (k, &(x, y)) in row.iter().enumerate() {
            for (half, dx) in [("render", 0), ("heat map", layout.cell_width + 2)] {
                let f = inked(&img, x + dx, y, layout.cell_width, layout.cell_height);
                assert!(
                    f > 0.2,
                    "row {r} column {k} {half}: only {:.0}% of it is drawn",
                    f * 100.0
                );
            }
        }
    }
}

#[test]
fn demo_capture_sheet_draws_every_method_and_clip() {
    let dir = util::temp_dir("capture-demo");
    let recipe = util::root().join("recipes/eval/capture_demo.yaml");
    let out = run(&recipe, &dir);
    let rep = &out.report;
    // The demo capture's clips are the fixture's expressions, in order.
    let clips = facebake::tools::fixtures::EXPRESSIONS;
    assert_eq!(
        rep.clips
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>(),
        clips
    );
    assert_eq!((rep.markers, rep.vertices), (41, 4801));
    assert_eq!(rep.rows.len(), METHODS.len() * clips.len());
    for (r, m) in rep.rows.iter().zip(METHODS.iter().flat_map(|m| [m; 6])) {
        assert_eq!(r.method, *m);
        assert!(r.error.is_none(), "{r:?}");
        // Every method reaches what the markers ask for (the soft constraints leave
        // ~0.1 mm), so its largest motion is at least the markers' largest.
        let clip = rep.clips.iter().find(|c| c.name == r.clip).unwrap();
        assert!(
            r.max_mm.unwrap() > 0.95 * clip.marker_max_mm,
            "{m} {}: max {:?} vs markers {}",
            r.clip,
            r.max_mm,
            clip.marker_max_mm
        );
    }
    // The default's anchors hold what no marker reaches (the back of the head): its RMS
    // over the whole head is below every plain Laplacian method's, clip by clip.
    let rms = |m: &str, c: &str| {
        rep.rows
            .iter()
            .find(|r| r.method == m && r.clip == c)
            .unwrap()
            .rms_mm
            .unwrap()
    };
    for c in clips {
        for m in ["convex", "cotangent", "uniform"] {
            assert!(rms("default", c) < rms(m, c), "{c}: default vs {m}");
        }
    }
    assert_every_cell_drawn(&out, clips.len(), METHODS.len());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 30);

    // Same inputs, same bytes.
    let again = util::temp_dir("capture-demo-again");
    run(&recipe, &again);
    for f in ["report.json", "capture_sheet_demo.png"] {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
}

/// A capture recipe in a temp folder that clones the demo recipe.
fn demo_recipe(name: &str, body: &str) -> PathBuf {
    let dir = util::temp_dir(name);
    let demo = util::root().join("recipes/demo.yaml");
    let text = body.replace("DEMO", &demo.display().to_string());
    let p = dir.join("capture.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn capture_recipe_mistakes_are_named() {
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "no-clip",
            "version: 1\ncapture: { bake: DEMO, clips: [anger, grin] }\n",
            &["capture.clips[1]", "grin"],
        ),
        (
            "no-character",
            "version: 1\ncapture: { bake: DEMO, character: bob }\n",
            &["capture.character", "bob"],
        ),
        (
            "bad-method",
            "version: 1\ncapture: { bake: DEMO }\nmethods: [convex, spline]\n",
            &["spline"],
        ),
        (
            "no-bake",
            "version: 1\ncapture: { bake: nowhere.yaml }\n",
            &["capture.bake", "nowhere.yaml"],
        ),
        (
            "twice",
            "version: 1\ncapture: { bake: DEMO }\nmethods: [rbf, rbf]\n",
            &["methods[1]", "twice"],
        ),
    ];
    for (name, body, needles) in cases {
        let p = demo_recipe(&format!("capture-err-{name}"), body);
        assert!(capture::is_capture_recipe(&p));
        let msg = capture::run(&p, None, None, true).unwrap_err().to_string();
        for n in needles {
            assert!(msg.contains(n), "{name}: `{n}` not in: {msg}");
        }
    }
}

#[test]
fn the_eval_command_takes_a_capture_recipe() {
    let p = demo_recipe(
        "capture-cli",
        "version: 1\ncapture: { bake: DEMO, clips: [surprise] }\nmethods: [rbf, default]\n",
    );
    let (code, stdout, stderr) =
        crate::util::facebake(&["eval", p.to_str().unwrap(), "--no-sheet"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("facebake eval (capture)"), "{stdout}");
    for m in ["rbf", "default"] {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(m) && l.contains("surprise")),
            "{m}: {stdout}"
        );
    }
    // `--place-markers` is for ground-truth eval recipes: a capture recipe is told so
    // (it used to fail with the eval parser's "unknown field `capture`").
    let (code, _, stderr) =
        crate::util::facebake(&["eval", p.to_str().unwrap(), "--place-markers"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("capture")
            && stderr.contains("--place-markers")
            && !stderr.contains("unknown field"),
        "{stderr}"
    );
}

/// The real capture on the two real targets (the pictures in docs/eval.md): every method
/// solves every clip, and the bake default never moves a vertex much farther than the
/// farthest marker (the plain Laplacian methods lift Lee Perry-Smith's eyelid to twice
/// the brow's motion).
#[test]
fn real_capture_sheets_on_lee_perry_smith_and_suzanne() {
    let Some(_) = util::shared_data("real_capture_sheets_on_lee_perry_smith_and_suzanne") else {
        return;
    };
    for t in ["lee_perry_smith", "suzanne"] {
        let dir = util::temp_dir(&format!("capture-{t}"));
        let recipe = util::root().join(format!("recipes/eval/capture_{t}.yaml"));
        let out = run(&recipe, &dir);
        let rep = &out.report;
        assert_eq!(rep.markers, 41, "{t}");
        assert_eq!(rep.clips.len(), 7, "{t}");
        assert_eq!(rep.rows.len(), 42, "{t}");
        for r in &rep.rows {
            assert!(r.error.is_none(), "{t}: {r:?}");
        }
        for c in &rep.clips {
            let d = rep
                .rows
                .iter()
                .find(|r| r.method == "default" && r.clip == c.name)
                .unwrap();
            assert!(
                d.max_mm.unwrap() < 1.15 * c.marker_max_mm,
                "{t} {}: default max {:?} mm, markers {} mm",
                c.name,
                d.max_mm,
                c.marker_max_mm
            );
        }
        let brows = |m: &str| {
            let c = rep.clips.iter().find(|c| c.name == "eyebrows").unwrap();
            let r = rep
                .rows
                .iter()
                .find(|r| r.method == m && r.clip == "eyebrows")
                .unwrap();
            r.max_mm.unwrap() / c.marker_max_mm
        };
        util::note(&format!(
            "{t}: eyebrows max |U| / markers max: convex {:.2}, default {:.2}",
            brows("convex"),
            brows("default")
        ));
        assert_every_cell_drawn(&out, 7, 6);
    }
}

/// The measures that need no ground truth, on every real target (docs/eval.md): every
/// cell measured, the default with fewer creases over the clips than plain convex, the
/// mouth opening measured where the mesh has a mouth (an opening or a closed mouth bag),
/// and the renders drawn full size.
#[test]
fn real_captures_are_measured_and_rendered_on_every_real_target() {
    let Some(_) = util::shared_data("real_captures_are_measured_and_rendered_on_every_real_target")
    else {
        return;
    };
    for (t, has_mouth) in [
        ("lee_perry_smith", true),
        ("suzanne", false),
        ("ict_facekit", true),
        ("mediapipe_canonical", true),
    ] {
        let dir = util::temp_dir(&format!("capture-measures-{t}"));
        let recipe = util::root().join(format!("recipes/eval/capture_{t}.yaml"));
        let out = run(&recipe, &dir);
        let rep = &out.report;
        for r in &rep.rows {
            assert!(r.creases.is_some() && r.far_max_mm.is_some(), "{t}: {r:?}");
            assert_eq!(r.mouth_opening_err_mm.is_some(), has_mouth, "{t}: {r:?}");
        }
        let totals = rep.totals();
        let of = |m: &str| totals.iter().find(|(n, _)| n == m).unwrap().1;
        assert!(of("default")[0] < of("convex")[0], "{t}: {totals:?}");
        let png = dir.join(format!("capture_renders_{t}.png"));
        let img = image::open(&png).unwrap();
        assert!(
            img.height() >= 600 * rep.clips.len() as u32,
            "{t}: {}",
            img.height()
        );
        util::note(&format!("{t}: creases over the clips: {totals:?}"));
    }
}

#[test]
fn a_capture_recipe_writes_its_table_into_markdown_between_its_markers() {
    let p = demo_recipe(
        "capture-markdown",
        "version: 1\nname: demo\ncapture: { bake: DEMO, clips: [surprise, anger] }\nmethods: [convex, default]\nmarkdown: doc.md\n",
    );
    let doc = p.with_file_name("doc.md");
    let (begin, end) = facebake::tools::eval::markdown_markers("capture demo");
    std::fs::write(
        &doc,
        format!("# Notes\n\nbefore\n\n{begin}\n| stale |\n{end}\n\nafter\n"),
    )
    .unwrap();
    let out = capture::run(&p, None, None, true).unwrap();
    assert!(out.written.contains(&doc), "{:?}", out.written);
    let text = std::fs::read_to_string(&doc).unwrap();
    // The block is replaced in place, the rest of the file kept.
    assert!(
        text.starts_with("# Notes\n\nbefore\n\n") && text.ends_with("\n\nafter\n"),
        "{text}"
    );
    assert!(!text.contains("| stale |"), "{text}");
    assert_eq!(text.matches(&begin).count(), 1);
    // A row per clip and method with its largest |U| and flipped count, as the report.
    for c in ["surprise", "anger"] {
        assert!(
            text.contains(&format!("| **{c}** (frame ")),
            "{c} in {text}"
        );
        for m in ["convex", "default"] {
            let r = out
                .report
                .rows
                .iter()
                .find(|r| r.method == m && r.clip == c)
                .unwrap();
            let row = format!(
                "| | {m} | {:.1} | {} |",
                r.max_mm.unwrap(),
                r.flipped.unwrap()
            );
            assert!(text.contains(&row), "{row} in {text}");
        }
    }
    // Run again: the same file (the block replaced, not appended).
    capture::run(&p, None, None, true).unwrap();
    assert_eq!(std::fs::read_to_string(&doc).unwrap(), text);
}
