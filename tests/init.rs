//! `facebake init`: a starter recipe that `facebake check` accepts, with clips and stable
//! markers found in the capture.

use std::path::Path;

use crate::util::{facebake, s};
use crate::util::{fixtures, shared_data, temp_dir};

/// The `frames: [a, b]` of every `clip_NN` line of a recipe written by init.
fn suggested_clips(text: &str) -> Vec<(usize, usize)> {
    text.lines()
        .filter(|l| l.contains("name: clip_"))
        .map(|l| {
            let f = &l[l.find("frames: [").unwrap() + 9..];
            let (a, b) = f[..f.find(']').unwrap()].split_once(", ").unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect()
}

/// Every true clip overlaps exactly one suggestion by at least half its length.
fn assert_found(found: &[(usize, usize)], truth: &[(usize, usize)]) {
    for &(a, b) in truth {
        let hits: Vec<_> = found
            .iter()
            .filter(|&&(c, d)| {
                let overlap = (b.min(d) + 1).saturating_sub(a.max(c));
                2 * overlap > b - a
            })
            .collect();
        assert_eq!(hits.len(), 1, "clip [{a}, {b}]: suggestions {found:?}");
    }
}

fn init(
    mesh: &Path,
    mocap: &Path,
    markers: Option<&Path>,
    out: &Path,
    more: &[&str],
) -> (i32, String, String) {
    let mut args = vec!["init", "--mesh", s(mesh), "--mocap", s(mocap), "-o", s(out)];
    if let Some(m) = markers {
        args.extend(["--markers", s(m)]);
    }
    args.extend_from_slice(more);
    facebake(&args)
}

#[test]
fn init_writes_a_recipe_that_checks_and_finds_the_six_expressions() {
    let dir = temp_dir("init-demo");
    let recipe = dir.join("sub/recipe.yaml");
    std::fs::create_dir_all(recipe.parent().unwrap()).unwrap();
    let fx = fixtures();
    let (mesh, trc, map) = (
        fx.join("demo_head.glb"),
        fx.join("demo_expressions.trc"),
        fx.join("demo_head.markers.yaml"),
    );
    let (code, out, err) = init(&mesh, &trc, Some(&map), &recipe, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote"), "{out}");
    let text = std::fs::read_to_string(&recipe).unwrap();
    assert!(
        text.contains("stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]"),
        "{text}"
    );
    // The synthetic capture holds six 70-frame expressions from row 30 on.
    let truth: Vec<(usize, usize)> = (0..6).map(|i| (30 + 70 * i, 99 + 70 * i)).collect();
    assert_found(&suggested_clips(&text), &truth);
    let (code, out, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("41 markers mapped, 6 clips") && out.ends_with("ok\n"),
        "{out}"
    );

    // An existing file is kept unless --force.
    std::fs::write(&recipe, "mine\n").unwrap();
    let (code, _, err) = init(&mesh, &trc, Some(&map), &recipe, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&recipe).unwrap(), "mine\n");
    let (code, _, err) = init(&mesh, &trc, Some(&map), &recipe, &["--force"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(&recipe).unwrap(), text);

    // Without a marker map: every capture marker is listed to be mapped, and check says
    // which key is missing.
    let bare = dir.join("bare.yaml");
    let (code, _, err) = init(&mesh, &trc, None, &bare, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("characters[0].markers"), "{err}");
    let text = std::fs::read_to_string(&bare).unwrap();
    assert_eq!(text.matches(": VERTEX").count(), 41, "{text}");
    let (code, _, err) = facebake(&["check", s(&bare)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("characters[0].markers: no marker map"),
        "{err}"
    );
}

#[test]
fn init_on_the_real_jaw_take_finds_the_hand_picked_clips() {
    let Some(data) = shared_data("init_on_the_real_jaw_take") else {
        return;
    };
    let dir = temp_dir("init-real");
    let recipe = dir.join("jaw.yaml");
    let (code, _, err) = init(
        &data.join("lee_perry_smith/LeePerrySmith.obj"),
        &data.join("animface_mocap/JawMoCap.trc"),
        Some(&crate::util::root().join("recipes/maps/lee_perry_smith.markers.yaml")),
        &recipe,
        &[],
    );
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&recipe).unwrap();
    // recipes/real/jaw_lee_perry_smith.yaml: open, forward, right, left.
    assert_found(
        &suggested_clips(&text),
        &[(330, 500), (540, 700), (920, 1040), (1100, 1210)],
    );
    assert!(text.contains("# units: cm "), "{text}");
    // The OBJ is in no named unit (12.8 units across is no head's size in m, cm or mm): the
    // map and the capture give metres per unit, about 5.9 cm (the scan's own), and `check`
    // then has no size to warn about.
    let per_unit: f64 = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("units: "))
        .and_then(|v| v.split_whitespace().next())
        .map(|v| v.parse().unwrap())
        .unwrap_or_else(|| panic!("no units line:\n{text}"));
    assert!((0.055..0.065).contains(&per_unit), "units: {per_unit}");
    assert!(text.contains("suggested: the mapped markers at the size of the performer's"));
    let (code, out, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.ends_with("ok\n") && !out.contains("warning: the markers span"),
        "{out}"
    );

    // Without a map there is nothing to fit: the unit is unknown, said in the recipe and on
    // stderr, not silently `m` (it used to be).
    let (code, _, err) = init(
        &data.join("lee_perry_smith/LeePerrySmith.obj"),
        &data.join("animface_mocap/JawMoCap.trc"),
        None,
        &recipe,
        &["--force"],
    );
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&recipe).unwrap();
    assert!(
        text.contains("units: m ") && text.contains("UNKNOWN, set them"),
        "{text}"
    );
    assert!(err.contains("12.786 units across"), "{err}");
}

/// The demo capture as a CSV without a time column, its rows labelled by a `Stimulus`
/// column: `neutral` for the 30 rows before the expressions, `e1`..`e6` for each of them.
/// Its `Frame` column skips a number once (a warning of the reader's). Positions are the
/// capture's mm times `scale`.
fn labelled_csv(path: &Path, scale: f64) {
    let clip = facebake::io::mocap::load(&fixtures().join("demo_expressions.trc")).unwrap();
    let m = clip.names.len();
    let mut s: Vec<String> = clip
        .names
        .iter()
        .flat_map(|n| ["x", "y", "z"].map(|c| format!("{n}_{c}")))
        .collect();
    s.insert(0, "Frame".into());
    s.push("Stimulus".into());
    let mut text = s.join(";") + "\n";
    for f in 0..clip.frame_count() {
        let mut row: Vec<String> = (0..m)
            .flat_map(|k| clip.positions[f * m + k].map(|x| format!("{}", x * scale)))
            .collect();
        row.insert(0, (f + 1 + usize::from(f >= 200)).to_string());
        row.push(match f {
            0..30 => "neutral".into(),
            _ => format!("e{}", (f - 30) / 70 + 1),
        });
        text += &(row.join(";") + "\n");
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_csv_without_a_rate_is_inspected_and_started_with_rate_and_its_label_column() {
    let dir = temp_dir("init-csv");
    let csv = dir.join("take.csv");
    labelled_csv(&csv, 1.0);
    // Without a rate the reader cannot go on, and says how to give one.
    let (code, _, err) = facebake(&["inspect", s(&csv)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("take.csv") && err.contains("`rate_hz`") && err.contains("--rate HZ"),
        "{err}"
    );
    let (code, out, err) = facebake(&["inspect", s(&csv), "--rate", "60"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("41 markers, 450 frames at 60 Hz"), "{out}");
    let (code, _, err) = facebake(&["inspect", s(&csv), "--rate", "0"]);
    assert_eq!(code, 2, "{err}");

    let fx = fixtures();
    let (mesh, map) = (fx.join("demo_head.glb"), fx.join("demo_head.markers.yaml"));
    let recipe = dir.join("recipe.yaml");
    let (code, _, err) = init(&mesh, &csv, Some(&map), &recipe, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--rate HZ"), "{err}");
    let (code, _, err) = init(&mesh, &csv, Some(&map), &recipe, &["--rate", "60"]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&recipe).unwrap();
    for line in [
        "rate_hz: 60 ",
        "csv: { label_column: Stimulus }",
        "clips_from_labels: true",
        "neutral_clip: neutral ",
        "#   e6: rows 380-449 (1.17 s)",
        "units: mm                       # the file does not state its units; guessed: its markers span 144.",
    ] {
        assert!(text.contains(line), "`{line}` in\n{text}");
    }
    assert!(!text.contains("neutral_frame:"), "{text}");
    // The recipe as written is one a bake accepts: the six expressions and the neutral.
    let (code, out, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("41 markers mapped, 7 clips"), "{out}");
    // The file's warning once, not once for each of the seven clips that read it.
    assert_eq!(out.matches("take.csv:").count(), 1, "{out}");
    assert!(out.contains("do not count up by one"), "{out}");

    // The same take in cm: the unit is guessed, and the comments' mm are still mm.
    let spread = |text: &str| {
        text[text.find("distances vary <= ").unwrap()..]
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    let cm = dir.join("take_cm.csv");
    labelled_csv(&cm, 0.1);
    let recipe_cm = dir.join("recipe_cm.yaml");
    let (code, _, err) = init(&mesh, &cm, Some(&map), &recipe_cm, &["--rate", "60"]);
    assert_eq!(code, 0, "{err}");
    let text_cm = std::fs::read_to_string(&recipe_cm).unwrap();
    assert!(
        text_cm.contains("units: cm ") && text_cm.contains("span 14.4"),
        "{text_cm}"
    );
    assert_eq!(spread(&text_cm), spread(&text));
}
