//! Hostile mocap files and recipes (issue 28, parts 2 and 3), generated here: short rows
//! that would leave out far more samples than the file holds are an error naming the
//! line; many names, columns, groups and deep nesting are read (or refused) in linear time.

use crate::util::{facebake, s, temp_dir};

const TRC_HEAD: &str = "PathFileType\t4\t(X/Y/Z)\th.trc\n\
DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
100\t100\t1\t1\tmm\n";

/// A TRC file with `n` marker names and then `rows`.
fn trc(n: usize, rows: &str) -> String {
    let names: Vec<String> = (0..n).map(|k| format!("M{k}")).collect();
    format!(
        "{TRC_HEAD}Frame#\tTime\t{}\n\t\tX1\tY1\tZ1\n\n{rows}",
        names.join("\t\t\t")
    )
}

#[test]
fn short_trc_rows_past_the_budget_are_an_error_naming_the_line() {
    let d = temp_dir("hostile-trc-short");
    let f = d.join("short.trc");
    // 2000 markers, 20,000 rows of `1\t0`: each leaves out 2000 samples, so the 525th
    // (line 7 + 524, below the blank line 6) is the first past 2^20.
    std::fs::write(&f, trc(2000, &"1\t0\n".repeat(20_000))).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("short.trc:531:"), "{err}");
    assert!(err.contains("short row (2 of 6002 cells)"), "{err}");
}

#[test]
fn a_few_short_trc_rows_are_still_missing_samples() {
    let d = temp_dir("hostile-trc-few-short");
    let f = d.join("few.trc");
    let mut rows = String::new();
    for r in 0..300 {
        rows += &if r % 2 == 0 {
            format!("{}\t{}\n", r + 1, r as f64 / 100.0)
        } else {
            format!("{}\t{}\t1\t2\t3\t4\t5\t6\n", r + 1, r as f64 / 100.0)
        };
    }
    std::fs::write(&f, trc(2, &rows)).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("2 markers, 300 frames"), "{out}");
    // 150 short rows: the first 100 one by one, the other 50 in one warning.
    assert_eq!(
        out.matches("short row (2 of 8 cells)").count(),
        100,
        "{out}"
    );
    assert!(out.contains("50 more short rows"), "{out}");
}

#[test]
fn short_csv_rows_past_the_budget_are_an_error_naming_the_line() {
    let d = temp_dir("hostile-csv-short");
    let f = d.join("short.csv");
    let cols: Vec<String> = (0..2000).map(|k| format!("M{k}_x,M{k}_y,M{k}_z")).collect();
    let text = format!("Frame,Time,{}\n{}", cols.join(","), "1,0\n".repeat(20_000));
    std::fs::write(&f, text).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    // Line 1 is the header, so the 525th row is line 526.
    assert!(err.contains("short.csv:526:"), "{err}");
    assert!(err.contains("short row (2 of 6002 cells)"), "{err}");
}

#[test]
fn many_trc_names_are_read_and_a_late_duplicate_is_found() {
    let d = temp_dir("hostile-trc-names");
    let n = 20_000;
    let mut row = String::from("1\t0");
    for k in 0..n {
        row += &format!("\t{k}\t1\t2");
    }
    let f = d.join("names.trc");
    std::fs::write(&f, trc(n, &(row + "\n"))).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("20000 markers, 1 frames"), "{out}");
    let dup = trc(n, "").replace(&format!("\tM{}\n", n - 1), "\tM7\n") + "1\t0\n";
    let f = d.join("dup.trc");
    std::fs::write(&f, dup).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("dup.trc:4: marker name `M7` appears twice"),
        "{err}"
    );
}

#[test]
fn more_markers_than_a_capture_may_have_are_refused_by_the_header() {
    let d = temp_dir("hostile-too-many-markers");
    let n = facebake::io::mocap::MAX_MARKERS + 1;
    let f = d.join("many.trc");
    std::fs::write(&f, trc(n, "1\t0\n")).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("many.trc:4: 65536 marker names, more than the 65535"),
        "{err}"
    );
    let f = d.join("many.csv");
    let cols: Vec<String> = (0..n).map(|k| format!("M{k}_x,M{k}_y,M{k}_z")).collect();
    std::fs::write(&f, format!("Time,{}\n0\n", cols.join(","))).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("many.csv:1: 65536 markers, more than the 65535"),
        "{err}"
    );
}

#[test]
fn many_csv_axis_columns_are_grouped() {
    let d = temp_dir("hostile-csv-columns");
    let n = 20_000;
    // Only x columns: every marker is incomplete.
    let f = d.join("xs.csv");
    let cols: Vec<String> = (0..n).map(|k| format!("M{k}_x")).collect();
    std::fs::write(&f, format!("Time,{}\n0\n0.01\n", cols.join(","))).unwrap();
    let (code, _, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("xs.csv:1: no marker columns"), "{err}");
    // All three axes, x columns first, and each marker twice: 2n markers, the repeats
    // named `_2`.
    let f = d.join("xyz.csv");
    let mut hdr = vec!["Time".to_string()];
    for a in ["x", "y", "z"] {
        for _ in 0..2 {
            hdr.extend((0..n).map(|k| format!("M{k}_{a}")));
        }
    }
    let row = format!("0{}\n", ",1".repeat(6 * n));
    let row2 = format!("0.01{}\n", ",1".repeat(6 * n));
    std::fs::write(&f, format!("{}\n{row}{row2}", hdr.join(","))).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("40000 markers, 2 frames"), "{out}");
}

/// A C3D file (Intel, float) of one point and one frame whose parameter section holds
/// `groups` records of group 1 and then `params` parameters of group 2, never defined.
fn c3d_with_groups(groups: usize, params: usize) -> Vec<u8> {
    let mut h = vec![0u8; 512];
    h[0] = 2;
    h[1] = 0x50;
    h[2..4].copy_from_slice(&1u16.to_le_bytes()); // points
    h[6..8].copy_from_slice(&1u16.to_le_bytes()); // first frame
    h[8..10].copy_from_slice(&1u16.to_le_bytes()); // last frame
    h[12..16].copy_from_slice(&(-1.0f32).to_le_bytes()); // scale: float
    h[20..24].copy_from_slice(&100f32.to_le_bytes()); // rate
    // Parameter section: block count 0 (to the end of the file), Intel.
    let mut p = vec![1u8, 0x50, 0, 84];
    for _ in 0..groups {
        p.extend([1, (-1i8) as u8, b'G', 3, 0, 0]);
    }
    for _ in 0..params {
        p.extend([1, 2, b'P', 6, 0, 1, 0, 0, 0]);
    }
    p.extend([0, 0]);
    let blocks = p.len().div_ceil(512);
    p.resize(blocks * 512, 0);
    h[16..18].copy_from_slice(&(2 + blocks as u16).to_le_bytes()); // data start
    let mut data = Vec::new();
    for v in [1f32, 2.0, 3.0, 0.0] {
        data.extend(v.to_le_bytes());
    }
    data.resize(512, 0);
    [h, p, data].concat()
}

#[test]
fn many_c3d_groups_and_parameters_are_read() {
    let d = temp_dir("hostile-c3d-groups");
    let f = d.join("groups.c3d");
    std::fs::write(&f, c3d_with_groups(20_000, 20_000)).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1 markers, 1 frames at 100 Hz"), "{out}");
    // One warning per ignored parameter up to the cap, then one that counts the rest.
    assert_eq!(
        out.matches("belongs to group 2, which is not defined; ignored")
            .count(),
        facebake::io::mocap::c3d::MAX_WARNINGS
    );
    let more = 20_000 - facebake::io::mocap::c3d::MAX_WARNINGS;
    assert!(
        out.contains(&format!(
            "{more} more warnings about the parameter section (warned about one by one: the first 100)"
        )),
        "{out}"
    );
}

#[test]
fn c3d_warnings_are_capped_for_140k_ignored_parameters() {
    let d = temp_dir("hostile-c3d-warnings");
    let f = d.join("params.c3d");
    std::fs::write(&f, c3d_with_groups(0, 140_000)).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.lines().count() < 200, "{} lines", out.lines().count());
    assert!(
        out.contains(
            "139900 more warnings about the parameter section (warned about one by one: the first 100)"
        ),
        "{out}"
    );
}

#[test]
fn a_recipe_nested_too_deep_is_refused_where_it_gets_too_deep() {
    let d = temp_dir("hostile-recipe-deep");
    for (name, text, at) in [
        (
            "flow.yaml",
            format!(
                "version: 1\nx: {}{}\n",
                "[".repeat(100_000),
                "]".repeat(100_000)
            ),
            "flow.yaml:2:131:",
        ),
        (
            "block.yaml",
            format!("version: 1\nx:\n  {}1\n", "- ".repeat(100_000)),
            "block.yaml:3:257:",
        ),
    ] {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        let (code, _, err) = facebake(&["check", s(&f)]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(&format!("{at} nested more than 128 levels deep")),
            "{err}"
        );
    }
    // Nesting within the limit is the YAML crate's to judge, as before.
    let f = d.join("shallow.yaml");
    std::fs::write(
        &f,
        format!("version: 1\nx: {}{}\n", "[".repeat(50), "]".repeat(50)),
    )
    .unwrap();
    let (code, _, err) = facebake(&["check", s(&f)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown field `x`"), "{err}");
}

#[test]
fn many_repeats_of_one_marker_name_are_made_unique_in_linear_time() {
    // 20k markers all named `A`: `A`, `A_2` … `A_20000` (was quadratic: each repeat tried
    // every suffix from 2 up).
    let n = 20_000;
    let d = temp_dir("hostile-csv-repeats");
    let f = d.join("repeats.csv");
    let hdr = "A_x,A_y,A_z,".repeat(n);
    let row = "1,2,3,".repeat(n);
    std::fs::write(
        &f,
        format!(
            "Time,{}\n0,{}\n0.01,{}\n",
            hdr.trim_end_matches(','),
            row.trim_end_matches(','),
            row.trim_end_matches(',')
        ),
    )
    .unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("20000 markers, 2 frames"), "{out}");
    assert!(
        out.contains("19999 repeated names made unique: `A` → `A_2`, `A` → `A_3`"),
        "{out}"
    );
}

#[test]
fn a_c3d_group_id_of_minus_128_is_ignored_with_a_warning() {
    // Found by the c3d fuzz target: `-gid` overflowed for the group id -128.
    let mut bytes = c3d_with_groups(1, 0);
    assert_eq!(bytes[512 + 5], (-1i8) as u8, "the group record's id byte");
    bytes[512 + 5] = 0x80;
    let d = temp_dir("hostile-c3d-gid");
    let f = d.join("gid.c3d");
    std::fs::write(&f, bytes).unwrap();
    let (code, out, err) = facebake(&["inspect", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("group `G` has id -128, which no parameter can belong to; ignored"),
        "{out}"
    );
}
