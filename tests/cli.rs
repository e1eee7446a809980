//! The command line: exit codes (0 done, 1 bake failed, 2 bad usage or recipe), messages
//! that name the file, line or key, and outputs that survive a failed bake.

use std::path::Path;
use std::process::Command;

use crate::util::temp_dir;
use crate::util::{demo_recipe, facebake, private_demo, s};

#[test]
fn bake_writes_the_file_and_a_json_report() {
    let dir = temp_dir("cli-bake");
    let recipe = demo_recipe(&dir, &[]);
    let report = dir.join("report.json");
    let (code, out, err) = facebake(&[
        "bake",
        s(&recipe),
        "--out",
        s(&dir.join("out")),
        "--jobs",
        "2",
        "--report",
        s(&report),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("demo_head") && out.contains("6 targets"),
        "{out}"
    );
    assert!(dir.join("out/demo_head.glb").is_file());
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let c = &r["characters"][0];
    assert_eq!(c["constraints"], 41);
    assert_eq!(c["clips"].as_array().unwrap().len(), 6);
    // The size the report (and the summary's KiB) gives is the file's (it was the binary
    // buffer's, 1-2% less for the demo).
    let on_disk = std::fs::metadata(dir.join("out/demo_head.glb"))
        .unwrap()
        .len();
    assert_eq!(c["output_bytes"].as_u64(), Some(on_disk));
    for key in [
        "vertices",
        "welded_vertices",
        "load_s",
        "factor_s",
        "solve_s",
        "max_constraint_residual_mm",
        "warnings",
    ] {
        assert!(!c[key].is_null(), "report lacks {key}");
    }
    assert_eq!(r["threads"], 2);
    let load = c["load_s"].as_f64().unwrap();
    assert!(
        load > 0.0 && load < r["total_s"].as_f64().unwrap(),
        "load_s {load}"
    );
}

#[test]
fn unknown_key_is_exit_2_with_line_and_column() {
    let dir = temp_dir("cli-unknown");
    let recipe = demo_recipe(&dir, &[("  constraint_weight:", "  constriant_weight:")]);
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&dir)]);
    assert_eq!(code, 2, "{err}");
    let line = std::fs::read_to_string(&recipe)
        .unwrap()
        .lines()
        .position(|l| l.contains("constriant_weight"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("recipe.yaml:{line}:")), "{err}");
    assert!(err.contains("constriant_weight"), "{err}");
}

#[test]
fn wrong_type_and_missing_file_name_the_key() {
    let dir = temp_dir("cli-missing");
    let recipe = demo_recipe(&dir, &[("demo_head.glb", "no_such_head.glb")]);
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&dir)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("characters[0].mesh") && err.contains("no_such_head.glb"),
        "{err}"
    );

    let recipe = demo_recipe(&dir, &[("weights: convex", "weights: convexx")]);
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&dir)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("convexx") && err.contains("recipe.yaml:"),
        "{err}"
    );
}

#[test]
fn failed_bake_is_exit_1_and_keeps_the_old_output() {
    let dir = temp_dir("cli-keep");
    let out = dir.join("out");
    let good = demo_recipe(&dir, &[]);
    assert_eq!(facebake(&["bake", s(&good), "--out", s(&out), "-q"]).0, 0);
    let before = std::fs::read(out.join("demo_head.glb")).unwrap();
    // A marker the capture does not have.
    let map = std::fs::read_to_string(crate::util::fixtures().join("demo_head.markers.yaml"))
        .unwrap()
        .replace("  Chin:", "  Chinn:");
    std::fs::write(dir.join("map.yaml"), map).unwrap();
    let bad = demo_recipe(
        &dir,
        &[(
            "marker_file: ",
            &format!("marker_file: {}  #", s(&dir.join("map.yaml"))),
        )],
    );
    let (code, _, err) = facebake(&["bake", s(&bad), "--out", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("`Chinn`") && err.contains("demo_expressions.trc"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(out.join("demo_head.glb")).unwrap(),
        before,
        "the old output was touched"
    );
    // A frame range outside the file.
    let bad = demo_recipe(&dir, &[("[380, 449]", "[380, 4490]")]);
    let (code, _, err) = facebake(&["bake", s(&bad), "--out", s(&out)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("surprise") && err.contains("outside the file"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("demo_head.glb")).unwrap(), before);
}

#[test]
fn check_validates_without_solving() {
    let dir = temp_dir("cli-check");
    let (code, out, err) = facebake(&["check", s(&demo_recipe(&dir, &[]))]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("41 markers mapped") && out.ends_with("ok\n"),
        "{out}"
    );
    assert!(!dir.join("out").exists(), "check wrote output");
}

#[test]
fn usage_errors_are_exit_2() {
    assert_eq!(facebake(&["bake"]).0, 2);
    assert_eq!(facebake(&["frobnicate"]).0, 2);
    assert_eq!(facebake(&["--help"]).0, 0);
    // `--jobs 0` ran on one thread and said "1 threads"; it is refused before any work.
    let recipe = crate::util::root().join("recipes/demo.yaml");
    for args in [
        &["bake", s(&recipe)][..],
        &["eval", s(&recipe)],
        &["bench", "--case", s(&recipe)],
    ] {
        let (code, _, err) = facebake(&[args, &["--jobs", "0"]].concat());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("0 threads cannot do the work"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn inspect_summarises_mocap_and_gltf_and_fails_on_garbage() {
    let trc = crate::util::fixtures().join("demo_expressions.trc");
    let (code, out, err) = facebake(&["inspect", s(&trc)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("41 markers, 450 frames at 60 Hz")
            && out.contains("gap: Lcheek_Outside misses 4 samples in 1 gap, longest 4 frames"),
        "{out}"
    );
    let (code, out, _) = facebake(&[
        "inspect",
        "--json",
        s(&crate::util::fixtures().join("demo_head.glb")),
    ]);
    assert_eq!(code, 0);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["kind"], "gltf");
    assert_eq!(j["meshes"][0]["primitives"][0]["vertices"], 4940);
    let dir = temp_dir("cli-inspect");
    let bad = dir.join("bad.trc");
    std::fs::write(&bad, "PathFileType\t4\nnonsense\n").unwrap();
    let (code, _, err) = facebake(&["inspect", s(&bad)]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.trc"), "{err}");
    // An OBJ saved as .glb: the file is named and said to be no glTF, by inspect, by view
    // and as a bake's target.
    let obj_as_glb = dir.join("head.glb");
    std::fs::write(&obj_as_glb, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    for args in [
        vec!["inspect", s(&obj_as_glb)],
        vec!["view", s(&obj_as_glb), "-o", s(&dir.join("head.html"))],
    ] {
        let (code, _, err) = facebake(&args);
        assert_eq!(code, 1, "{args:?}");
        assert!(
            err.contains("head.glb")
                && err.contains(r#"not a glTF file: a .glb starts with "glTF""#),
            "{err}"
        );
    }
    assert!(!dir.join("head.html").exists());
    let fixture = crate::util::fixtures().join("demo_head.glb");
    let recipe = crate::util::demo_recipe(&dir, &[(s(&fixture), s(&obj_as_glb))]);
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("head.glb") && err.contains("not a glTF file"),
        "{err}"
    );
}

#[test]
fn second_bake_skips_and_verify_names_what_is_stale() {
    let dir = temp_dir("cli-lock");
    let recipe = private_demo(&dir);
    let out = dir.join("out");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let glb = out.join("demo_head.glb");
    let first = std::fs::read(&glb).unwrap();
    assert!(out.join("demo_head.lock").is_file());
    let (code, stdout, _) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 0);
    assert!(stdout.contains("demo_head: up to date"), "{stdout}");
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!((code, stdout.as_str()), (0, "ok demo_head\n"));

    // An edited input is named.
    let trc = dir.join("fixtures/demo_expressions.trc");
    let text = std::fs::read_to_string(&trc).unwrap();
    std::fs::write(&trc, text.clone() + "\n").unwrap();
    let (code, stdout, err) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 1);
    assert!(err.contains("1 output does not match"), "{err}");
    assert!(
        stdout.contains("stale demo_head: input changed")
            && stdout.contains("demo_expressions.trc"),
        "{stdout}"
    );
    std::fs::write(&trc, text).unwrap();
    assert_eq!(facebake(&["verify", s(&recipe), "--out", s(&out)]).0, 0);

    // A lock written by another facebake (whose defaults may bake other bytes) is stale,
    // and bake does not skip it.
    let lock = out.join("demo_head.lock");
    let ltext = std::fs::read_to_string(&lock).unwrap();
    let ours = format!("\"facebake\": \"{}\"", env!("CARGO_PKG_VERSION"));
    assert!(ltext.contains(&ours), "{ltext}");
    std::fs::write(&lock, ltext.replace(&ours, "\"facebake\": \"0.1.0\"")).unwrap();
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 1);
    assert!(
        stdout.contains("stale demo_head: not baked (baked by facebake 0.1.0)"),
        "{stdout}"
    );
    let (code, stdout, _) = facebake(&["bake", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 0);
    assert!(stdout.contains("1 baked, 0 up to date"), "{stdout}");
    assert_eq!(std::fs::read(&glb).unwrap(), first);
    assert_eq!(std::fs::read_to_string(&lock).unwrap(), ltext);

    // An edited option (the recipe) and an edited output are named.
    let rtext = std::fs::read_to_string(&recipe).unwrap();
    std::fs::write(
        &recipe,
        rtext.replace("constraint_weight: 5.0", "constraint_weight: 6.0"),
    )
    .unwrap();
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 1);
    assert!(stdout.contains("the recipe changed"), "{stdout}");
    std::fs::write(&recipe, &rtext).unwrap();
    std::fs::write(&glb, b"not a glb").unwrap();
    let (code, stdout, _) = facebake(&["verify", s(&recipe), "--out", s(&out)]);
    assert_eq!(code, 1);
    assert!(
        stdout.contains("output missing or edited") && stdout.contains("demo_head.glb"),
        "{stdout}"
    );
    // bake repairs it (the lock no longer matches), with the same bytes as before.
    assert_eq!(facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]).0, 0);
    assert_eq!(std::fs::read(&glb).unwrap(), first);
    // --force bakes even when up to date.
    let (_, stdout, _) = facebake(&["bake", s(&recipe), "--out", s(&out), "--force"]);
    assert!(stdout.contains("6 targets"), "{stdout}");

    // An output folder that is a file is refused before anything is solved, and kept.
    let file = dir.join("a_file");
    std::fs::write(&file, "mine").unwrap();
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&file)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("a_file: the output folder is a file"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
}

#[test]
fn shards_write_the_same_files_as_one_machine() {
    let dir = temp_dir("cli-shard");
    let recipe = private_demo(&dir);
    // Three characters: the demo head under three names.
    let text = std::fs::read_to_string(&recipe).unwrap();
    let start = text.find("  - name: demo_head").unwrap();
    let end = text.find("\nexpressions:").unwrap();
    let block = &text[start..end];
    let more = format!(
        "{block}{}{}",
        block.replace("demo_head\n", "head_b\n"),
        block.replace("demo_head\n", "head_c\n")
    );
    std::fs::write(&recipe, text.replace(block, &more)).unwrap();
    let one = dir.join("one");
    let many = dir.join("many");
    assert_eq!(
        facebake(&[
            "bake",
            s(&recipe),
            "--out",
            s(&one),
            "-q",
            "--depfile",
            s(&dir.join("all.d"))
        ])
        .0,
        0
    );
    for k in 1..=2 {
        let (code, _, err) = facebake(&[
            "bake",
            s(&recipe),
            "--out",
            s(&many),
            "-q",
            "--shard",
            &format!("{k}/2"),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    for name in ["demo_head", "head_b", "head_c"] {
        let a = std::fs::read(one.join(format!("{name}.glb"))).unwrap();
        let b = std::fs::read(many.join(format!("{name}.glb"))).unwrap();
        assert!(a == b, "{name}: shard output differs");
        assert_eq!(
            std::fs::read(one.join(format!("{name}.lock"))).unwrap(),
            std::fs::read(many.join(format!("{name}.lock"))).unwrap()
        );
    }
    assert_eq!(facebake(&["verify", s(&recipe), "--out", s(&many)]).0, 0);
    let dep = std::fs::read_to_string(dir.join("all.d")).unwrap();
    assert_eq!(dep.lines().count(), 3, "{dep}");
    assert!(
        dep.lines().all(|l| l.contains(".glb: ")
            && l.contains("demo.yaml")
            && l.contains("demo_expressions.trc")),
        "{dep}"
    );
    assert_eq!(facebake(&["bake", s(&recipe), "--shard", "3/2"]).0, 2);
}

#[test]
fn check_lists_every_problem_at_once() {
    let dir = temp_dir("cli-check-all");
    let map = std::fs::read_to_string(crate::util::fixtures().join("demo_head.markers.yaml"))
        .unwrap()
        .replace("  Chin:", "  Chinn:")
        .replace("  NoseTop: { vertex: ", "  NoseTop: { vertex: 99999");
    std::fs::write(dir.join("map.yaml"), map).unwrap();
    let recipe = demo_recipe(
        &dir,
        &[("[380, 449]", "[380, 4490]"), ("[30, 99]", "[30, 9999]")],
    );
    let (code, _, err) = facebake(&["check", s(&recipe)]);
    // frames out of range in two clips: both listed
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("clip `anger`") && err.contains("clip `surprise`"),
        "{err}"
    );
    let bad = demo_recipe(
        &dir,
        &[(
            "marker_file: ",
            &format!("marker_file: {}  #", s(&dir.join("map.yaml"))),
        )],
    );
    let (code, _, err) = facebake(&["check", s(&bad)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("`NoseTop`") && err.contains("out of range"),
        "{err}"
    );
}

#[test]
fn progress_bars_show_on_a_terminal_only_and_never_change_the_output() {
    let dir = temp_dir("cli-progress");
    let recipe = private_demo(&dir);
    let text = std::fs::read_to_string(&recipe).unwrap();
    // Every frame a target: a bake long enough to draw.
    std::fs::write(
        &recipe,
        text.replace("targets: keyshapes", "targets: frames"),
    )
    .unwrap();
    let (piped, tty) = (dir.join("piped"), dir.join("tty"));
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&piped)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err, "", "stderr is not a terminal: no bars");
    // `script` runs the bake on a pseudo-terminal and copies what it draws.
    let on_tty = |extra: &str, out: &Path| {
        let cmd = format!(
            "'{}' bake '{}' --out '{}' {extra}",
            env!("CARGO_BIN_EXE_facebake"),
            s(&recipe),
            s(out)
        );
        let res = Command::new("script")
            .args(["-qec", &cmd, "/dev/null"])
            .output()
            .expect("script(1) from util-linux");
        assert!(res.status.success(), "{res:?}");
        String::from_utf8_lossy(&res.stdout).into_owned()
    };
    let drawn = on_tty("--force", &tty);
    for stage in ["solve frames", "build glTF", "write", "demo_head"] {
        assert!(
            drawn.contains(stage),
            "no `{stage}` bar on a terminal: {drawn}"
        );
    }
    assert!(drawn.contains("1 baked, 0 up to date"), "{drawn}");
    assert!(
        std::fs::read(piped.join("demo_head.glb")).unwrap()
            == std::fs::read(tty.join("demo_head.glb")).unwrap(),
        "drawing bars changed the output"
    );
    assert_eq!(on_tty("--force --quiet", &tty), "", "--quiet draws nothing");
    let json = on_tty("--force --json", &tty);
    assert!(
        !json.contains("solve frames") && json.contains("\"characters\""),
        "{json}"
    );
}

#[test]
fn a_quantized_bake_can_be_inspected_and_is_refused_as_a_target_with_a_reason() {
    // The gltf crate rejects KHR_mesh_quantization: `inspect` of our own quantized output
    // used to fail with "Unsupported extension".
    let dir = temp_dir("cli-inspect-quantized");
    let recipe = demo_recipe(&dir, crate::util::QUANTIZE);
    let out = dir.join("out");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let glb = out.join("demo_head.glb");
    let (code, text, err) = facebake(&["inspect", "--json", s(&glb)]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(j["meshes"][0]["primitives"][0]["targets"], 6);
    assert_eq!(j["meshes"][0]["target_names"][5], "surprise");
    assert!(
        j["extensions_used"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x == "KHR_mesh_quantization"),
        "{j}"
    );
    // As a target it is refused, and the message says why.
    let input = dir.join("quantized.glb");
    std::fs::copy(&glb, &input).unwrap();
    let fixture = crate::util::fixtures().join("demo_head.glb");
    let again = demo_recipe(&dir, &[(s(&fixture), s(&input))]);
    let (code, _, err) = facebake(&["check", s(&again)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("KHR_mesh_quantization") && err.contains("quantized.glb"),
        "{err}"
    );
}

#[test]
fn a_compressed_bake_can_be_inspected_and_is_refused_as_a_target_with_a_reason() {
    // `inspect` of a `compress: meshopt` bake used to fail ("Unsupported extension"), and
    // its animations cannot be read from their compressed views: keys and durations come
    // from the accessors and must match the uncompressed bake's.
    let dir = temp_dir("cli-inspect-meshopt");
    let inspect = |glb: &std::path::Path| -> serde_json::Value {
        let (code, text, err) = facebake(&["inspect", "--json", s(glb)]);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&text).unwrap()
    };
    let plain = demo_recipe(&dir, &[]);
    let (code, _, err) = facebake(&["bake", s(&plain), "--out", s(&dir.join("plain")), "-q"]);
    assert_eq!(code, 0, "{err}");
    let want = inspect(&dir.join("plain").join("demo_head.glb"));
    for format in ["glb", "gltf"] {
        let recipe = demo_recipe(
            &dir,
            &[
                (
                    "animations: true ",
                    "animations: true\n  compress: meshopt ",
                ),
                ("format: glb", &format!("format: {format}")),
            ],
        );
        let out = dir.join(format!("out-{format}"));
        let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
        assert_eq!(code, 0, "{err}");
        let file = out.join(format!("demo_head.{format}"));
        let j = inspect(&file);
        assert_eq!(j["meshes"][0]["primitives"][0]["targets"], 6, "{j}");
        assert_eq!(
            j["meshes"][0]["target_names"],
            want["meshes"][0]["target_names"]
        );
        assert_eq!(j["animations"], want["animations"], "{format}");
        assert!(
            j["extensions_used"]
                .as_array()
                .unwrap()
                .iter()
                .any(|x| x == "EXT_meshopt_compression"),
            "{j}"
        );
        let (_, text, _) = facebake(&["inspect", s(&file)]);
        assert!(
            text.contains("extensions: ") && text.contains("EXT_meshopt_compression"),
            "{text}"
        );
    }
    // As a target it is refused, and the message says why.
    let input = dir.join("compressed.glb");
    std::fs::copy(dir.join("out-glb").join("demo_head.glb"), &input).unwrap();
    let fixture = crate::util::fixtures().join("demo_head.glb");
    let again = demo_recipe(&dir, &[(s(&fixture), s(&input))]);
    let (code, _, err) = facebake(&["check", s(&again)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("EXT_meshopt_compression") && err.contains("compressed.glb"),
        "{err}"
    );
}

/// The file a viewer page holds (its `facebake-glb` script, base64).
fn page_payload(page: &str) -> Vec<u8> {
    let start = page
        .find("id=\"facebake-glb\">")
        .expect("the page holds the file")
        + 18;
    let len = page[start..].find("</script>").unwrap();
    facebake::export::write::base64_decode(page[start..start + len].trim()).unwrap()
}

#[test]
fn view_writes_a_self_contained_page_for_a_glb_or_a_gltf_and_keeps_an_existing_one() {
    let dir = temp_dir("cli-view");
    let plain = demo_recipe(&dir, &[]);
    let (code, _, err) = facebake(&["bake", s(&plain), "--out", s(&dir.join("plain")), "-q"]);
    assert_eq!(code, 0, "{err}");
    let glb = dir.join("plain").join("demo_head.glb");
    let (code, text, err) = facebake(&["view", s(&glb)]);
    assert_eq!(code, 0, "{err}");
    let page_path = dir.join("plain").join("demo_head.html");
    assert!(text.contains("demo_head.html"), "{text}");
    let page = std::fs::read_to_string(&page_path).unwrap();
    assert_eq!(page_payload(&page), std::fs::read(&glb).unwrap());
    assert!(page.contains("[\"targets\",\"6\"]") && page.contains("[\"clips\",\"6\"]"));
    // An existing page is kept unless --force.
    std::fs::write(&page_path, "mine").unwrap();
    let (code, _, err) = facebake(&["view", s(&glb)]);
    assert_ne!(code, 0);
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&page_path).unwrap(), "mine");
    let (code, _, err) = facebake(&["view", s(&glb), "--force"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(&page_path).unwrap(), page);
    // A compressed .gltf with its .bin: the page holds the JSON with the buffer inside it.
    let recipe = demo_recipe(&dir, crate::util::MESHOPT_GLTF);
    let out = dir.join("gltf");
    let (code, _, err) = facebake(&["bake", s(&recipe), "--out", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let elsewhere = dir.join("pages").join("compressed.html");
    std::fs::create_dir_all(elsewhere.parent().unwrap()).unwrap();
    let (code, _, err) = facebake(&["view", s(&out.join("demo_head.gltf")), "-o", s(&elsewhere)]);
    assert_eq!(code, 0, "{err}");
    let page = std::fs::read_to_string(&elsewhere).unwrap();
    let json: serde_json::Value = serde_json::from_slice(&page_payload(&page)).unwrap();
    let uri = json["buffers"][0]["uri"].as_str().unwrap();
    let data = uri
        .strip_prefix("data:application/octet-stream;base64,")
        .expect("a data: URI");
    assert_eq!(
        facebake::export::write::base64_decode(data).unwrap(),
        std::fs::read(out.join("demo_head.bin")).unwrap()
    );
    assert!(
        json["buffers"][1].get("uri").is_none(),
        "the fallback buffer stays without bytes"
    );
    assert!(page.contains("EXT_meshopt_compression"));
    // Not a glTF file: an error naming it, and no page.
    let bad = dir.join("notes.gltf");
    std::fs::write(&bad, "not json").unwrap();
    let (code, _, err) = facebake(&["view", s(&bad)]);
    assert_ne!(code, 0);
    assert!(err.contains("notes.gltf"), "{err}");
    assert!(!dir.join("notes.html").exists());
}

#[test]
fn check_names_a_bad_far_pull_or_jaw_bulge() {
    let dir = temp_dir("cli-far-pull");
    for (edit, key, says) in [
        (
            "  far_pull: -1\n",
            "solve.far_pull",
            "must be 0 (off) or a positive number",
        ),
        (
            "  jaw_bulge: -0.3\n",
            "solve.jaw_bulge",
            "must be 0 (off) or a positive number",
        ),
        (
            "  far_pull_beyond: 0\n",
            "solve.far_pull_beyond",
            "positive number of marker spacings",
        ),
    ] {
        let recipe = demo_recipe(
            &dir,
            &[(
                "  constraint_weight: 5.0",
                &format!("{edit}  constraint_weight: 5.0"),
            )],
        );
        let (code, _, err) = facebake(&["check", s(&recipe)]);
        assert_eq!(code, 2, "{key}: {err}");
        assert!(err.contains(key) && err.contains(says), "{key}: {err}");
    }
    let ok = demo_recipe(
        &dir,
        &[(
            "  constraint_weight: 5.0",
            "  far_pull: 0\n  far_pull_beyond: 1.5\n  jaw_bulge: 0\n  constraint_weight: 5.0",
        )],
    );
    let (code, _, err) = facebake(&["check", s(&ok)]);
    assert_eq!(code, 0, "{err}");
}

/// Writes a 600-vertex bake case of `frames` frames into `case` (`extra`: more
/// `bench --bake-case` flags) and returns the command's stdout.
fn write_bake_case(case: &Path, frames: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "bench",
        "--bake-case",
        s(case),
        "--vertices",
        "600",
        "--frames",
        frames,
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = facebake(&args);
    assert_eq!(code, 0, "{err}");
    out
}

/// Bakes the bake case in `case` into `out` and returns its report.
fn bake_case_report(case: &Path, out: &Path) -> serde_json::Value {
    let report = out.with_extension("report.json");
    let (code, _, err) = facebake(&[
        "bake",
        s(&case.join("recipe.yaml")),
        "--out",
        s(out),
        "--report",
        s(&report),
    ]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

#[test]
fn a_generated_bake_case_bakes_in_basis_mode_within_its_tolerance() {
    let dir = temp_dir("cli-bake-case");
    let case = dir.join("case");
    let out = write_bake_case(&case, "500", &["--json"]);
    let c: serde_json::Value = serde_json::from_str(&out).unwrap();
    let n = c["vertices"].as_u64().unwrap();
    assert!((570..=630).contains(&n), "{c}");
    // The take is the demo capture played again: row 450 is row 0 with its own time.
    let trc = std::fs::read_to_string(case.join("take.trc")).unwrap();
    let rows: Vec<&str> = trc.lines().skip(6).collect();
    assert_eq!(rows.len(), 500);
    let cells = |r: &str| r.split('\t').skip(2).map(str::to_owned).collect::<Vec<_>>();
    assert_eq!(cells(rows[450]), cells(rows[0]));
    assert!(rows[450].starts_with("451\t7.500000\t"), "{}", rows[450]);
    let r = bake_case_report(&case, &dir.join("out"));
    let b = &r["characters"][0]["basis"];
    assert_eq!(b["frames"], 500, "{b}");
    assert!(b["components"].as_u64().unwrap() > 0, "{b}");
    assert!(b["max_error_mm"].as_f64().unwrap() <= b["tolerance_mm"].as_f64().unwrap());
    let (code, _, err) = facebake(&["bench", "--bake-case", s(&dir.join("one")), "--frames", "1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--frames 1"), "{err}");
}

#[test]
fn a_bake_case_can_be_written_for_frames_and_keyshapes_too() {
    let dir = temp_dir("cli-bake-case-targets");
    for (mode, targets) in [("frames", 30), ("keyshapes", 1)] {
        let case = dir.join(mode);
        write_bake_case(&case, "30", &["--targets", mode]);
        let recipe = std::fs::read_to_string(case.join("recipe.yaml")).unwrap();
        assert!(recipe.contains(&format!("  targets: {mode}\n")), "{recipe}");
        // The solve defaults (the rotation step on): no `rotations: 0` as in basis.
        assert!(!recipe.contains("rotations"), "{recipe}");
        let r = bake_case_report(&case, &case.join("out"));
        assert_eq!(r["characters"][0]["targets"], targets, "{mode}");
    }
    let (code, _, err) = facebake(&[
        "bench",
        "--bake-case",
        s(&dir.join("x")),
        "--targets",
        "all",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("keyshapes, frames, basis"), "{err}");
}

#[test]
fn a_mirrored_marker_map_is_told_and_a_turned_capture_is_not() {
    let dir = temp_dir("cli-mirror");
    let recipe = private_demo(&dir);
    let map = dir.join("fixtures/demo_head.markers.yaml");
    let (code, out, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("mirror"), "{out}");
    // A capture read with the wrong up axis is turned 90 degrees: the alignment takes the
    // rotation out, and nothing is said.
    let rtext = std::fs::read_to_string(&recipe).unwrap();
    std::fs::write(&recipe, rtext.replace("up_axis: y", "up_axis: z")).unwrap();
    let (code, out, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("mirror") && !out.contains("rotated"), "{out}");
    std::fs::write(&recipe, rtext).unwrap();
    // Left and right swapped: each `L` marker takes its `R` twin's place and back.
    let text = std::fs::read_to_string(&map).unwrap();
    let twin = |name: &str| -> String {
        name.chars()
            .map(|c| match c {
                'L' => 'R',
                'R' => 'L',
                c => c,
            })
            .collect()
    };
    let names: Vec<String> = text
        .lines()
        .filter_map(|l| {
            l.strip_prefix("  ")?
                .split_once(':')
                .map(|(n, _)| n.to_string())
        })
        .collect();
    let mirrored: String = text
        .lines()
        .map(
            |l| match l.strip_prefix("  ").and_then(|r| r.split_once(':')) {
                Some((name, place)) if names.contains(&twin(name)) => {
                    let other = text
                        .lines()
                        .find_map(|m| m.strip_prefix(&format!("  {}:", twin(name))))
                        .unwrap();
                    assert_ne!(place, "", "{l}");
                    format!("  {name}:{other}\n")
                }
                _ => format!("{l}\n"),
            },
        )
        .collect();
    assert_ne!(mirrored, text);
    std::fs::write(&map, mirrored).unwrap();
    let (code, out, err) = facebake(&["check", s(&recipe)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.matches("looks like the capture's mirror image").count(),
        1,
        "{out}"
    );
    assert!(
        out.contains("clips `anger`, `disgust`, `fear` and 3 more: the marker map looks like the capture's mirror image"),
        "{out}"
    );
}
