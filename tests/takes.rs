//! Weight takes (Live Link Face CSV, `takes:`): the reader on the project's fixture and
//! the real decoded stream, its errors, and takes played on a character whose targets
//! have ARKit names.

use std::path::{Path, PathBuf};

use facebake::io::take::{self, TakeFormat, TakeOptions};
use facebake::pipeline::bake;
use facebake::pipeline::recipe::plan;

use crate::util::{self, demo_recipe, fixtures as fixture_dir, temp_dir};

fn fixture() -> PathBuf {
    fixture_dir().join("livelink_take.csv")
}

/// The cells of a CSV as text, header first.
fn cells(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn column(rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let c = rows[0].iter().position(|h| h == name).unwrap();
    rows[1..].iter().map(|r| r[c].parse().unwrap()).collect()
}

#[test]
fn the_app_layout_is_read_at_its_timecode() {
    let t = take::load(&fixture(), &TakeOptions::default())
        .unwrap()
        .take;
    assert_eq!(t.format, TakeFormat::LiveLinkTimecode);
    assert_eq!(t.frame_count(), 8);
    assert_eq!(t.names.len(), 52);
    assert_eq!(t.rate_hz, 60.0);
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    // 14:23:05:55.500 … 14:23:06:03.570: frame 06:00 was dropped and stays a gap.
    let frames = [55.5, 56.51, 57.52, 58.53, 59.54, 61.55, 62.56, 63.57];
    for (got, f) in t.times.iter().zip(frames) {
        assert!(
            (got - (f - 55.5) / 60.0).abs() < 1e-12,
            "{got} vs frame {f}"
        );
    }
    assert!((t.start_s - (14.0 * 3600.0 + 23.0 * 60.0 + 5.0 + 55.5 / 60.0)).abs() < 1e-9);
    let rows = cells(&fixture());
    let jaw = t.names.iter().position(|n| n == "JawOpen").unwrap();
    for (f, want) in column(&rows, "JawOpen").iter().enumerate() {
        assert_eq!(t.weight(f, jaw), *want);
    }
    let head = t.head.as_ref().unwrap();
    assert_eq!(head[3][0], column(&rows, "HeadYaw")[3]);
    assert_eq!(t.left_eye.as_ref().unwrap()[0][1], 0.09);
    assert_eq!(t.right_eye.as_ref().unwrap()[0][0], -0.031);
}

#[test]
fn the_decoded_stream_keeps_its_dropped_frames_at_their_times() {
    let Some(data) =
        util::shared_data("the_decoded_stream_keeps_its_dropped_frames_at_their_times")
    else {
        return;
    };
    let file = data.join("arkit_livelink/dao_blendshapes.csv");
    let t = take::load(&file, &TakeOptions::default()).unwrap().take;
    assert_eq!(t.format, TakeFormat::LiveLinkFrames);
    assert_eq!(t.frame_count(), 180);
    assert_eq!(t.rate_hz, 60.0);
    assert_eq!(t.names.len(), 52);
    assert!(t.head.is_some() && t.left_eye.is_some() && t.right_eye.is_some());
    let rows = cells(&file);
    let frame = column(&rows, "frame_number");
    let sub = column(&rows, "sub_frame");
    // Every row at (frame + sub_frame) / fps from the first: the jump of 8 frame numbers
    // after the sixth row is 8 frames of time, not one.
    for (i, got) in t.times.iter().enumerate() {
        let want = ((frame[i] - frame[0]) + (sub[i] - sub[0])) / 60.0;
        assert!((got - want).abs() < 1e-12, "row {i}: {got} vs {want}");
    }
    let gap = t.times[6] - t.times[5];
    assert!((gap * 60.0 - 8.0).abs() < 0.01, "{gap}");
    assert_eq!(frame[6] - frame[5], 8.0);
    for name in ["EyeBlinkLeft", "JawOpen", "TongueOut"] {
        let k = t.names.iter().position(|n| n == name).unwrap();
        for (f, want) in column(&rows, name).iter().enumerate() {
            assert_eq!(t.weight(f, k), *want, "{name} row {f}");
        }
    }
    assert_eq!(
        t.head.as_ref().unwrap()[179][2],
        column(&rows, "HeadRoll")[179]
    );
}

/// The fixture with `edit` applied to its text, written into `dir`.
fn edited(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(fixture()).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, edit(&text)).unwrap();
    p
}

/// The one character `recipe` bakes, in memory (`out` its output folder).
fn baked(recipe: &Path, out: &Path) -> bake::BakedCharacter {
    let plan = plan::load(recipe, Some(out)).unwrap();
    bake::bake_in_memory(&plan).unwrap().remove(0)
}

/// The Khronos validator finds no error and no warning in `glb`.
fn assert_valid(c: &util::Clients, glb: &Path) {
    let v = c.validate(&[glb.to_path_buf()]);
    assert_eq!(
        (v[0]["numErrors"].as_u64(), v[0]["numWarnings"].as_u64()),
        (Some(0), Some(0)),
        "{}",
        v[0]
    );
}

/// The fixture edited by `edit` fails to load with a message holding every one of `wants`.
fn refused(dir: &Path, name: &str, edit: impl Fn(&str) -> String, wants: &[&str]) {
    let p = edited(dir, name, edit);
    let e = take::load(&p, &TakeOptions::default())
        .unwrap_err()
        .to_string();
    for w in wants {
        assert!(e.contains(w), "{name}: `{w}` not in: {e}");
    }
}

#[test]
fn bad_takes_are_errors_naming_the_file_line_and_column() {
    let dir = temp_dir("take_errors");
    // A missing weight column: the header's line and the column's name.
    let without_tongue = |t: &str| {
        let mut rows: Vec<Vec<&str>> = t.lines().map(|l| l.split(',').collect()).collect();
        let c = rows[0].iter().position(|h| *h == "TongueOut").unwrap();
        for r in &mut rows {
            r.remove(c);
        }
        rows.iter()
            .map(|r| r.join(","))
            .collect::<Vec<_>>()
            .join("\n")
    };
    refused(
        &dir,
        "missing.csv",
        without_tongue,
        &["missing.csv:1:", "no `TongueOut` column"],
    );
    // A cell that is not a number: its line and column.
    refused(
        &dir,
        "text.csv",
        |t| t.replacen("61,0,0.15,", "61,0,zero,", 3),
        &["text.csv:2:4:", "`zero`", "EyeLookDownLeft"],
    );
    // A timecode that goes back: the row's line, the Timecode column.
    refused(
        &dir,
        "back.csv",
        |t| t.replace("14:23:05:58.530", "14:23:05:56.000"),
        &["back.csv:5:1:", "does not increase"],
    );
    // A head group without its roll.
    refused(
        &dir,
        "roll.csv",
        |t| t.replacen(",HeadRoll,", ",HeadTilt,", 1),
        &["no `HeadRoll` column beside `HeadYaw`"],
    );
    // A short row names the first column it lacks.
    let short = |t: &str| {
        let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
        let cut = lines[3].rfind(',').unwrap();
        lines[3].truncate(cut);
        lines.join("\n")
    };
    refused(&dir, "short.csv", short, &["short.csv:4:", "RightEyeRoll"]);
    // Not a take at all.
    refused(
        &dir,
        "markers.csv",
        |_| "Frame,A_x,A_y,A_z\n0,1,2,3\n".into(),
        &["no `Timecode` column"],
    );
    // The marker reader, given a take, points at `takes:`.
    let e = facebake::io::mocap::load(&fixture())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`takes:`"), "{e}");
}

/// Hostile variations of the fixture: never a panic, always a value or an error.
#[test]
fn mutated_takes_never_panic() {
    let text = std::fs::read_to_string(fixture()).unwrap();
    let bytes = text.as_bytes();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for _ in 0..3000 {
        let mut b = bytes.to_vec();
        for _ in 0..1 + next() % 8 {
            let i = (next() as usize) % b.len();
            match next() % 4 {
                0 => b[i] = (next() % 256) as u8,
                1 => {
                    b.remove(i);
                }
                2 => b.insert(i, b",:.\n-9e"[(next() % 7) as usize]),
                _ => b.truncate(i),
            }
            if b.is_empty() {
                break;
            }
        }
        let _ = take::livelink::parse(&String::from_utf8_lossy(&b), &TakeOptions::default());
    }
}

/// The demo recipe with three clips named as ARKit shapes (in three spellings) and the
/// fixture take, written into `dir`.
fn arkit_recipe(dir: &Path, take_file: &Path, take_extra: &str) -> PathBuf {
    demo_recipe(
        dir,
        &[
            ("{ name: anger,", "{ name: jawOpen,"),
            ("{ name: disgust,", "{ name: MouthSmileLeft,"),
            ("{ name: fear,", "{ name: eyeBlink_L,"),
            (
                "solve:\n",
                &format!(
                    "takes:\n  - name: talk\n    file: {}\n{take_extra}\nsolve:\n",
                    take_file.display()
                ),
            ),
        ],
    )
}

const NAMES: [&str; 6] = [
    "jawOpen",
    "MouthSmileLeft",
    "eyeBlink_L",
    "happiness",
    "sadness",
    "surprise",
];

#[test]
fn a_take_plays_on_the_targets_of_its_arkit_names() {
    let dir = temp_dir("take_bake");
    let recipe = arkit_recipe(&dir, &fixture(), "");
    let b = baked(&recipe, &dir);
    assert_eq!(b.report.target_names, NAMES);
    let bytes = facebake::export::write::glb_bytes(&b.document);
    let m = util::read_morphs(&bytes);
    let names: Vec<&str> = m.animations.iter().map(|a| a.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "jawOpen",
            "MouthSmileLeft",
            "eyeBlink_L",
            "happiness",
            "sadness",
            "surprise",
            "talk"
        ]
    );
    let (_, times, weights) = &m.animations[6];
    let t = take::load(&fixture(), &TakeOptions::default())
        .unwrap()
        .take;
    assert_eq!(times.len(), 8);
    for (a, b) in times.iter().zip(&t.times) {
        assert_eq!(*a, *b as f32);
    }
    let rows = cells(&fixture());
    let want = [
        column(&rows, "JawOpen"),
        column(&rows, "MouthSmileLeft"),
        column(&rows, "EyeBlinkLeft"),
    ];
    for f in 0..8 {
        for (k, w) in want.iter().enumerate() {
            let got = weights[f * 6 + k] as f64;
            assert!(
                (got - w[f]).abs() < 1e-6,
                "frame {f} target {k}: {got} vs {}",
                w[f]
            );
        }
        // Targets of no ARKit name stay at rest in the take.
        assert_eq!(&weights[f * 6 + 3..f * 6 + 6], &[0.0; 3]);
    }
    let r = &b.report.takes[0];
    assert_eq!(
        (r.name.as_str(), r.frames, r.dropped_frames),
        ("talk", 8, 1)
    );
    assert_eq!(
        r.driven,
        [
            ("JawOpen".to_string(), "jawOpen".to_string()),
            ("MouthSmileLeft".to_string(), "MouthSmileLeft".to_string()),
            ("EyeBlinkLeft".to_string(), "eyeBlink_L".to_string()),
        ]
    );
    assert_eq!(r.unmatched_columns.len(), 49);
    assert!(r.unmatched_columns.contains(&"BrowInnerUp".to_string()));
    assert!(r.unmatched_targets.is_empty());
    assert!(r.head_motion);
    let warned: Vec<&String> = b
        .report
        .warnings
        .iter()
        .filter(|w| w.contains("take `talk`"))
        .collect();
    assert_eq!(warned.len(), 1, "{:?}", b.report.warnings);
    assert!(
        warned[0].contains("49 of its 52 columns drive no target"),
        "{}",
        warned[0]
    );
}

/// `[x, y, z, w]` product `a b`.
fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn axis(a: usize, angle: f64) -> [f64; 4] {
    let mut q = [0.0, 0.0, 0.0, (angle / 2.0).cos()];
    q[a] = (angle / 2.0).sin();
    q
}

#[test]
fn head_angles_turn_the_node_composed_with_its_own_rotation() {
    let dir = temp_dir("take_head");
    let recipe = arkit_recipe(&dir, &fixture(), "");
    let b = baked(&recipe, &dir);
    let json = &b.document.json;
    let anim = json["animations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == "talk")
        .unwrap();
    let channels = anim["channels"].as_array().unwrap();
    let rot = channels
        .iter()
        .find(|c| c["target"]["path"] == "rotation")
        .expect("a rotation channel");
    let node = rot["target"]["node"].as_u64().unwrap() as usize;
    assert_eq!(json["nodes"][node]["name"], "Head");
    let own: [f64; 4] = match json["nodes"][node]["rotation"].as_array() {
        Some(r) => std::array::from_fn(|i| r[i].as_f64().unwrap()),
        None => [0.0, 0.0, 0.0, 1.0],
    };
    // The clips write no head motion (output.head_motion is off).
    for a in json["animations"].as_array().unwrap() {
        let paths: Vec<&str> = a["channels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["target"]["path"].as_str().unwrap())
            .collect();
        assert_eq!(
            paths.contains(&"rotation"),
            a["name"] == "talk",
            "{paths:?}"
        );
    }
    let bytes = facebake::export::write::glb_bytes(&b.document);
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let a = doc.animations().find(|a| a.name() == Some("talk")).unwrap();
    let ch = a
        .channels()
        .find(|c| c.target().property() == gltf::animation::Property::Rotation)
        .unwrap();
    let r = ch.reader(|b| Some(&buffers[b.index()]));
    let Some(gltf::animation::util::ReadOutputs::Rotations(q)) = r.read_outputs() else {
        panic!()
    };
    let got: Vec<[f32; 4]> = q.into_f32().collect();
    let t = take::load(&fixture(), &TakeOptions::default())
        .unwrap()
        .take;
    for (f, &[yaw, pitch, roll]) in t.head.as_ref().unwrap().iter().enumerate() {
        let pose = qmul(axis(1, -yaw), qmul(axis(0, pitch), axis(2, -roll)));
        let want = qmul(own, pose);
        let sign = if want
            .iter()
            .zip(&got[f])
            .map(|(a, b)| a * *b as f64)
            .sum::<f64>()
            < 0.0
        {
            -1.0
        } else {
            1.0
        };
        for c in 0..4 {
            assert!(
                (got[f][c] as f64 - sign * want[c]).abs() < 1e-6,
                "frame {f}: {:?} vs {want:?}",
                got[f]
            );
        }
    }
    // Positive yaw turns the face (+Z) to its right (−X).
    let q = axis(1, -0.3);
    let fwd = [
        2.0 * (q[0] * q[2] + q[1] * q[3]),
        2.0 * (q[1] * q[2] - q[0] * q[3]),
        1.0 - 2.0 * (q[0] * q[0] + q[1] * q[1]),
    ];
    assert!(fwd[0] < 0.0 && fwd[2] > 0.9, "{fwd:?}");

    // `head_motion: false` writes none.
    let recipe = arkit_recipe(&dir, &fixture(), "    head_motion: false");
    let b = baked(&recipe, &dir);
    assert!(!b.report.takes[0].head_motion);
    let text = b.document.json["animations"].to_string();
    assert!(!text.contains("\"rotation\""), "{text}");
}

#[test]
fn takes_bake_the_same_bytes_on_any_thread_count() {
    let dir = temp_dir("take_threads");
    let recipe = arkit_recipe(&dir, &fixture(), "");
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let b = baked(&recipe, &dir);
                facebake::export::write::glb_bytes(&b.document)
            })
    };
    assert!(run(1) == run(2), "1 vs 2 threads differ");
}

#[test]
fn take_keys_in_a_recipe_are_checked() {
    let dir = temp_dir("take_recipe");
    let load_err = |extra: &str, file: &Path| {
        let recipe = arkit_recipe(&dir, file, extra);
        plan::load(&recipe, Some(&dir)).unwrap_err().to_string()
    };
    let e = load_err("    characters: [nobody]", &fixture());
    assert!(
        e.contains("takes[0].characters[0]") && e.contains("`nobody`"),
        "{e}"
    );
    let e = load_err("", &dir.join("absent.csv"));
    assert!(
        e.contains("takes[0].file") && e.contains("not found"),
        "{e}"
    );
    let e = load_err("    timecode_rate: 0", &fixture());
    assert!(e.contains("takes[0].timecode_rate"), "{e}");
    let e = load_err("    frames: [0, 3]", &fixture());
    assert!(e.contains("frames"), "{e}");
    // A take named as a clip of its character.
    let recipe = arkit_recipe(&dir, &fixture(), "").to_path_buf();
    let text = std::fs::read_to_string(&recipe)
        .unwrap()
        .replace("- name: talk", "- name: sadness");
    std::fs::write(&recipe, text).unwrap();
    let e = plan::load(&recipe, Some(&dir)).unwrap_err().to_string();
    assert!(e.contains("takes[0].name") && e.contains("sadness"), "{e}");
    // The take is an input of the character: listed, and hashed in its lock.
    let recipe = arkit_recipe(&dir, &fixture(), "");
    let plan = plan::load(&recipe, Some(&dir)).unwrap();
    let inputs = plan::character_inputs(&plan, &plan.characters[0]);
    assert!(inputs.contains(&fixture()), "{inputs:?}");
}

#[test]
fn the_real_take_plays_in_three_js_as_its_csv() {
    let Some(data) = util::shared_data("the_real_take_plays_in_three_js_as_its_csv") else {
        return;
    };
    let Some(c) = util::clients("the_real_take_plays_in_three_js_as_its_csv") else {
        return;
    };
    let dir = temp_dir("take_three");
    let file = data.join("arkit_livelink/dao_blendshapes.csv");
    let recipe = arkit_recipe(&dir, &file, "");
    let (code, out, err) =
        util::facebake(&["bake", util::s(&recipe), "--out", util::s(&dir), "--quiet"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let glb = dir.join("demo_head.glb");
    assert_valid(&c, &glb);
    let t = take::load(&file, &TakeOptions::default()).unwrap().take;
    let rows = cells(&file);
    let want = [
        column(&rows, "JawOpen"),
        column(&rows, "MouthSmileLeft"),
        column(&rows, "EyeBlinkLeft"),
    ];
    // Before, at and after the drop, and the last frame.
    for f in [0usize, 5, 6, 90, 179] {
        let time = t.times[f] as f32;
        let s = c.three(&glb, &["--time", &format!("{time}"), "--clip", "talk"]);
        let w: Vec<f64> = s["meshes"][0]["sample"]["weights"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(w.len(), 6);
        for (k, col) in want.iter().enumerate() {
            assert!(
                (w[k] - col[f]).abs() < 1e-6,
                "frame {f} ({time} s) target {}: three {} vs CSV {}",
                NAMES[k],
                w[k],
                col[f]
            );
        }
        assert_eq!(&w[3..], &[0.0; 3]);
    }
}

/// `[x, y, z, w]` rotation of `v`.
fn qrot(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let p = qmul(
        qmul(q, [v[0], v[1], v[2], 0.0]),
        [-q[0], -q[1], -q[2], q[3]],
    );
    [p[0], p[1], p[2]]
}

#[test]
fn eye_angles_turn_the_eye_node_about_its_centre() {
    let dir = temp_dir("take_eyes");
    let character = format!("{}    eyes: {{ left: Eyes }}\n", util::rig_character());
    let takes = format!(
        "takes:\n  - {{ name: look, file: {} }}\n",
        fixture().display()
    );
    let recipe = crate::meshes::rig_recipe(&dir, true, &character, &takes);
    let b = baked(&recipe, &dir.join("out"));
    assert_eq!(b.report.takes[0].eye_nodes, 1);
    let json = &b.document.json;
    let eyes = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .position(|n| n["name"] == "Eyes")
        .unwrap();
    let node = &json["nodes"][eyes];
    let get = |key: &str, default: &[f64]| -> Vec<f64> {
        node[key]
            .as_array()
            .map(|a| a.iter().map(|x| x.as_f64().unwrap()).collect())
            .unwrap_or_else(|| default.to_vec())
    };
    let (t0, r0, s0) = (
        get("translation", &[0.0; 3]),
        get("rotation", &[0.0, 0.0, 0.0, 1.0]),
        get("scale", &[1.0; 3]),
    );
    let r0: [f64; 4] = std::array::from_fn(|i| r0[i]);
    // The centre of the eyes' mesh bounds.
    let mesh = node["mesh"].as_u64().unwrap() as usize;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in json["meshes"][mesh]["primitives"].as_array().unwrap() {
        let acc = &json["accessors"][p["attributes"]["POSITION"].as_u64().unwrap() as usize];
        for c in 0..3 {
            lo[c] = lo[c].min(acc["min"][c].as_f64().unwrap());
            hi[c] = hi[c].max(acc["max"][c].as_f64().unwrap());
        }
    }
    let centre: [f64; 3] = std::array::from_fn(|c| (lo[c] + hi[c]) / 2.0 * s0[c]);
    let at_rest = {
        let r = qrot(r0, centre);
        [r[0] + t0[0], r[1] + t0[1], r[2] + t0[2]]
    };
    let bytes = facebake::export::write::glb_bytes(&b.document);
    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let a = doc.animations().find(|a| a.name() == Some("look")).unwrap();
    let mut rot: Vec<[f32; 4]> = Vec::new();
    let mut tra: Vec<[f32; 3]> = Vec::new();
    for ch in a.channels().filter(|c| c.target().node().index() == eyes) {
        let r = ch.reader(|b| Some(&buffers[b.index()]));
        match r.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Rotations(q) => rot = q.into_f32().collect(),
            gltf::animation::util::ReadOutputs::Translations(t) => tra = t.collect(),
            _ => {}
        }
    }
    let t = take::load(&fixture(), &TakeOptions::default())
        .unwrap()
        .take;
    let angles = t.left_eye.as_ref().unwrap();
    assert_eq!((rot.len(), tra.len()), (8, 8));
    for f in 0..8 {
        let [yaw, pitch, roll] = angles[f];
        let want = qmul(
            r0,
            qmul(axis(1, -yaw), qmul(axis(0, pitch), axis(2, -roll))),
        );
        let q: [f64; 4] = std::array::from_fn(|i| rot[f][i] as f64);
        let dot: f64 = q.iter().zip(&want).map(|(a, b)| a * b).sum();
        assert!(dot.abs() > 1.0 - 1e-6, "frame {f}: {q:?} vs {want:?}");
        // The centre stays where it is: only the eye turns.
        let moved = qrot(q, centre);
        for c in 0..3 {
            let p = moved[c] + tra[f][c] as f64;
            assert!(
                (p - at_rest[c]).abs() < 1e-6,
                "frame {f}: centre moved to {p} from {}",
                at_rest[c]
            );
        }
    }
    // The file with head and eye channels is valid glTF.
    if let Some(c) = util::clients("eye_angles_turn_the_eye_node_about_its_centre") {
        let glb = dir.join("eyes.glb");
        std::fs::write(&glb, &bytes).unwrap();
        assert_valid(&c, &glb);
    }
    // A node that is not there is a recipe error at the key.
    let character = format!(
        "{}    eyes: {{ right: Eyeball_R }}\n",
        util::rig_character()
    );
    let recipe = crate::meshes::rig_recipe(&dir, true, &character, &takes);
    let plan = plan::load(&recipe, Some(&dir.join("out"))).unwrap();
    let e = bake::bake_in_memory(&plan).err().unwrap().to_string();
    assert!(
        e.contains("characters[0].eyes.right") && e.contains("`Eyeball_R`"),
        "{e}"
    );
}

#[test]
fn an_edited_take_makes_its_character_stale() {
    let dir = temp_dir("take_lock");
    let take_file = dir.join("talk.csv");
    std::fs::copy(fixture(), &take_file).unwrap();
    let recipe = arkit_recipe(&dir, &take_file, "");
    let out = dir.join("out");
    let run = |args: &[&str]| {
        let mut all = args.to_vec();
        all.extend(["--out", util::s(&out)]);
        util::facebake(&all)
    };
    let (code, stdout, err) = run(&["bake", util::s(&recipe)]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(stdout.contains("take talk"), "{stdout}");
    let (code, stdout, _) = run(&["inputs", util::s(&recipe)]);
    assert_eq!(code, 0);
    assert!(stdout.contains("talk.csv"), "{stdout}");
    let (code, _, err) = run(&["verify", util::s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&take_file)
        .unwrap()
        .replace("14:23:06:03.570,61,0,", "14:23:06:03.570,61,0.5,");
    std::fs::write(&take_file, text).unwrap();
    let (code, stdout, err) = run(&["verify", util::s(&recipe)]);
    assert_eq!(code, 1, "{stdout}\n{err}");
    assert!(
        format!("{stdout}{err}").contains("talk.csv"),
        "{stdout}\n{err}"
    );
    // `check` reads the take too.
    let (code, stdout, err) = util::facebake(&["check", util::s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("take talk: 8 frames @ 60 Hz, 52 weight columns, head angles"),
        "{stdout}"
    );
}
