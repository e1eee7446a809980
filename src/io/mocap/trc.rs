//! TRC reader (Motion Analysis; the OpenSim flavour is the same layout).
//!
//! ```text
//! PathFileType  4  (X/Y/Z)  name.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate ...
//! 60        60          1590       41          cm     60 ...
//! Frame#  Time  Marker1  <tab>  <tab>  Marker2 ...
//!               X1  Y1  Z1  X2  Y2  Z2 ...
//! (optional blank line)
//! 1  0.000  x  y  z  x  y  z ...
//! ```
//!
//! Tabs separate cells; if the marker-name row has no tab, runs of spaces do. Missing
//! samples are empty cells, `NaN`, or a short row (only with tabs can an empty cell be
//! told apart). A marker whose three cells are not all present is missing for that frame.

use std::collections::HashSet;

use rayon::prelude::*;

use super::{MarkerClip, ReadWarning, Units};

/// A parse failure, located.
pub type TrcError = super::TextError;

use super::text_error as err;

/// What the first line says, from a file's first bytes: an error when it cannot start
/// with `PathFileType` (the same one [`parse`] gives), so that a file that is not TRC is
/// refused before the rest of it is read.
pub fn check_head(head: &[u8]) -> Result<(), TrcError> {
    let text = String::from_utf8_lossy(head);
    let (first, whole) = match text.split_once('\n') {
        Some((line, _)) => (line, true),
        None => (text.as_ref(), false),
    };
    let first = first.trim_start();
    let key = "PathFileType";
    if first.starts_with(key) || (!whole && key.starts_with(first)) {
        return Ok(());
    }
    Err(err(
        1,
        None,
        "not a TRC file: the first line should start with `PathFileType`",
    ))
}

/// Parses a whole TRC file.
pub fn parse(text: &str) -> Result<MarkerClip, TrcError> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < 5 {
        return Err(TrcError {
            line: None,
            column: None,
            message: format!(
                "too short for a TRC file ({} lines; the header alone has 5)",
                lines.len()
            ),
        });
    }
    if !lines[0].trim_start().starts_with("PathFileType") {
        return Err(err(
            1,
            None,
            "not a TRC file: the first line should start with `PathFileType`",
        ));
    }
    let tabbed = lines[3].contains('\t');
    // Header keys (line 2) and values (line 3).
    let keys = split_cells(lines[1], tabbed);
    let vals = split_cells(lines[2], tabbed);
    let header = |name: &str| -> Option<(usize, String)> {
        keys.iter()
            .position(|k| k.eq_ignore_ascii_case(name))
            .and_then(|i| vals.get(i).map(|v| (i, v.to_string())))
    };
    let rate_hz = match header("DataRate").or_else(|| header("CameraRate")) {
        Some((i, v)) => {
            let r: f64 = v
                .parse()
                .map_err(|_| err(3, Some(i + 1), format!("DataRate `{v}` is not a number")))?;
            if !(r.is_finite() && r > 0.0) {
                return Err(err(
                    3,
                    Some(i + 1),
                    format!("DataRate {v} must be a positive number"),
                ));
            }
            r
        }
        None => return Err(err(2, None, "no DataRate in the header")),
    };
    let mut warnings = Vec::new();
    let units = match header("Units") {
        Some((i, v)) => match Units::parse(&v) {
            Some(u) => Some(u),
            None => {
                return Err(err(
                    3,
                    Some(i + 1),
                    format!("unknown Units `{v}` (expected mm, cm or m)"),
                ));
            }
        },
        None => None,
    };
    let declared_frames: Option<usize> = header("NumFrames").and_then(|(_, v)| v.parse().ok());
    let declared_markers: Option<usize> = header("NumMarkers").and_then(|(_, v)| v.parse().ok());

    // Marker names: line 4, after `Frame#` and `Time`.
    let name_cells = split_cells(lines[3], tabbed);
    if name_cells.len() < 2 || !name_cells[0].to_ascii_lowercase().starts_with("frame") {
        return Err(err(
            4,
            Some(1),
            "expected the marker-name row to start with `Frame#`",
        ));
    }
    let names: Vec<String> = name_cells[2..]
        .iter()
        .filter(|c| !c.is_empty())
        .map(|c| c.to_string())
        .collect();
    if names.is_empty() {
        return Err(err(4, None, "no marker names"));
    }
    if names.len() > super::MAX_MARKERS {
        return Err(err(
            4,
            None,
            format!(
                "{} marker names, more than the {} a capture may have",
                names.len(),
                super::MAX_MARKERS
            ),
        ));
    }
    let mut seen = HashSet::with_capacity(names.len());
    for n in &names {
        if !seen.insert(n.as_str()) {
            return Err(err(4, None, format!("marker name `{n}` appears twice")));
        }
    }
    if let Some(d) = declared_markers
        && d != names.len()
    {
        warnings.push(ReadWarning {
            line: Some(3),
            message: format!(
                "header says NumMarkers {d}, the name row has {}",
                names.len()
            ),
        });
    }
    let m = names.len();

    // Data rows in parallel chunks, merged in file order: the first bad row (by line)
    // is the error, the warnings keep their order. Short rows are counted first, so that
    // the rows read stay within what they may leave out.
    let expected = 2 + 3 * m;
    let data = lines.get(5..).unwrap_or(&[]);
    let short = ShortRows::count(data, m, tabbed, text.len());
    let chunks: Vec<Result<Rows, TrcError>> = data[..short.read_rows]
        .par_chunks(ROWS_PER_TASK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut rows = Rows::default();
            for (k, line) in chunk.iter().enumerate() {
                let line_no = 6 + c * ROWS_PER_TASK + k;
                let warn = line_no <= short.warn_through;
                parse_row(line, line_no, &names, expected, tabbed, warn, &mut rows)?;
            }
            Ok(rows)
        })
        .collect();
    let mut positions = Vec::new();
    let mut present = Vec::new();
    for chunk in chunks {
        let rows = chunk?;
        positions.extend(rows.positions);
        present.extend(rows.present);
        warnings.extend(rows.warnings);
    }
    if let Some((line, message)) = short.over {
        return Err(err(line, None, message));
    }
    if let (n @ 1.., Some(line)) = short.more {
        warnings.push(ReadWarning {
            line: Some(line),
            message: format!(
                "{n} more short rows from here on (warned about one by one: the first {SHORT_ROW_WARNINGS}); their missing cells are missing samples"
            ),
        });
    }
    let frames = positions.len() / m;
    if frames == 0 {
        return Err(err(lines.len(), None, "no data rows"));
    }
    if let Some(d) = declared_frames
        && d != frames
    {
        warnings.push(ReadWarning {
            line: Some(3),
            message: format!("header says NumFrames {d}, the file has {frames} data rows"),
        });
    }
    Ok(MarkerClip {
        names,
        rate_hz,
        units,
        positions,
        present,
        warnings,
    })
}

/// Short rows warned about one by one; the others are counted in one warning.
const SHORT_ROW_WARNINGS: usize = 100;

/// The short data rows, counted before any row is read: a short row leaves out the
/// samples of the markers whose cells it lacks, and together they may leave out at most
/// [`super::short_row_budget`] samples, so that memory follows what the file holds.
struct ShortRows {
    /// Data rows to read: those before the one past the budget (all when none is).
    read_rows: usize,
    /// Line of the last short row warned about one by one (0 when none is).
    warn_through: usize,
    /// Short rows after those, among the rows read, and the line of the first.
    more: (usize, Option<usize>),
    /// The line of the row past the budget, and what to say.
    over: Option<(usize, String)>,
}

impl ShortRows {
    /// Counts over `data` (the lines from line 6 on) for `m` markers.
    fn count(data: &[&str], m: usize, tabbed: bool, bytes: usize) -> ShortRows {
        let expected = 2 + 3 * m;
        let budget = super::short_row_budget(bytes);
        let mut short = ShortRows {
            read_rows: data.len(),
            warn_through: 0,
            more: (0, None),
            over: None,
        };
        let (mut rows, mut left_out) = (0usize, 0usize);
        for (k, line) in data.iter().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let cells = cell_count(line, tabbed);
            // Fewer than 2 cells is an error of its own, when the row is read.
            if cells < 2 || cells >= expected {
                continue;
            }
            let line_no = 6 + k;
            left_out += m - ((cells - 2) / 3).min(m);
            if left_out > budget {
                short.read_rows = k;
                short.over = Some((
                    line_no,
                    format!(
                        "short row ({cells} of {expected} cells): the short rows up to here leave out {left_out} samples, more than the {budget} a file of {bytes} bytes may (one per 3 bytes, at least {}); write missing samples as empty cells or NaN",
                        super::SHORT_ROW_SAMPLES
                    ),
                ));
                break;
            }
            rows += 1;
            if rows <= SHORT_ROW_WARNINGS {
                short.warn_through = line_no;
            } else {
                short.more.0 += 1;
                short.more.1.get_or_insert(line_no);
            }
        }
        short
    }
}

/// Data rows per parallel task.
const ROWS_PER_TASK: usize = 2048;

/// What a run of data rows holds.
#[derive(Default)]
struct Rows {
    positions: Vec<[f64; 3]>,
    present: Vec<bool>,
    warnings: Vec<ReadWarning>,
}

/// The cells of a row: tab-separated (trimmed) or whitespace-separated.
fn split_cells(s: &str, tabbed: bool) -> Vec<&str> {
    if tabbed {
        s.trim_end_matches(['\r', '\n'])
            .split('\t')
            .map(str::trim)
            .collect()
    } else {
        s.split_whitespace().collect()
    }
}

/// How many cells [`split_cells`] makes of `s`, without making them.
fn cell_count(s: &str, tabbed: bool) -> usize {
    if tabbed {
        s.bytes().filter(|&b| b == b'\t').count() + 1
    } else {
        s.split_whitespace().count()
    }
}

/// Parses data row `line_no` (1-based) into `rows`: one position and flag per marker;
/// a short row is warned about when `warn_short`.
fn parse_row(
    line: &str,
    line_no: usize,
    names: &[String],
    expected: usize,
    tabbed: bool,
    warn_short: bool,
    rows: &mut Rows,
) -> Result<(), TrcError> {
    if line.trim().is_empty() {
        return Ok(());
    }
    let cells = split_cells(line, tabbed);
    if cells.len() < 2 {
        return Err(err(line_no, None, "data row has no Frame# and Time cells"));
    }
    if cells.len() > expected && cells[expected..].iter().any(|c| !c.is_empty()) {
        return Err(err(
            line_no,
            Some(expected + 1),
            format!(
                "row has {} cells, expected at most {expected} for {} markers",
                cells.len(),
                names.len()
            ),
        ));
    }
    if cells.len() < expected && warn_short {
        rows.warnings.push(ReadWarning {
            line: Some(line_no),
            message: format!(
                "short row ({} of {expected} cells): the rest is missing",
                cells.len()
            ),
        });
    }
    for (j, name) in names.iter().enumerate() {
        let mut p = [0.0; 3];
        let mut ok = true;
        for (c, pc) in p.iter_mut().enumerate() {
            let col = 2 + 3 * j + c;
            match cells.get(col).copied() {
                None | Some("") => ok = false,
                Some(s) => match s.parse::<f64>() {
                    Ok(x) if x.is_nan() => ok = false,
                    Ok(x) if x.is_finite() => *pc = x,
                    Ok(_) => {
                        return Err(err(
                            line_no,
                            Some(col + 1),
                            format!("marker `{name}`: infinite value `{s}`"),
                        ));
                    }
                    Err(_) => {
                        return Err(err(
                            line_no,
                            Some(col + 1),
                            format!("marker `{name}`: `{s}` is not a number"),
                        ));
                    }
                },
            }
        }
        rows.positions.push(if ok { p } else { [0.0; 3] });
        rows.present.push(ok);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n\
DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
100\t100\t3\t2\tmm\n\
Frame#\tTime\tA\t\t\tB\t\t\n\
\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\
\n\
1\t0.00\t1\t2\t3\t4\t5\t6\n\
2\t0.01\t1.5\t2\t3\t\t\t\n\
3\t0.02\t1\tNaN\t3\t4\t5\t6\n";

    #[test]
    fn reads_header_names_and_gaps() {
        let clip = parse(SMALL).unwrap();
        assert_eq!(clip.names, vec!["A", "B"]);
        assert_eq!(clip.rate_hz, 100.0);
        assert_eq!(clip.units, Some(Units::Mm));
        assert_eq!(clip.frame_count(), 3);
        assert_eq!(clip.present, vec![true, true, true, false, false, true]);
        assert_eq!(clip.positions[2], [1.5, 2.0, 3.0]);
        assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);
    }

    #[test]
    fn bad_number_is_located() {
        let bad = SMALL.replace("1.5", "1.5x");
        let e = parse(&bad).unwrap_err();
        assert_eq!(e.line, Some(8));
        assert_eq!(e.column, Some(3));
        assert!(e.message.contains("marker `A`"), "{}", e.message);
    }

    /// A long file: rows span several parallel tasks.
    fn long(rows: usize, row: impl Fn(usize) -> String) -> String {
        let mut s = String::from(
            "PathFileType\t4\t(X/Y/Z)\tlong.trc\n\
DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n",
        );
        s += &format!("100\t100\t{rows}\t1\tmm\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n");
        for r in 0..rows {
            s += &row(r);
        }
        s
    }

    #[test]
    fn rows_across_tasks_keep_file_order_and_the_first_error() {
        let rows = 3 * ROWS_PER_TASK + 5;
        let plain = |r: usize| format!("{}\t{}\t{r}\t1\t2\n", r + 1, r as f64 * 0.01);
        // Rows are on line r + 6 (5 header lines, 1-based).
        let short = [7, ROWS_PER_TASK + 3, 3 * ROWS_PER_TASK + 1];
        let text = long(rows, |r| {
            if short.contains(&r) {
                format!("{}\t0\t{r}\n", r + 1)
            } else {
                plain(r)
            }
        });
        let clip = parse(&text).unwrap();
        assert_eq!(clip.frame_count(), rows);
        assert_eq!(clip.positions[rows - 1], [(rows - 1) as f64, 1.0, 2.0]);
        let warned: Vec<Option<usize>> = clip.warnings.iter().map(|w| w.line).collect();
        assert_eq!(warned, short.map(|r| Some(r + 6)).to_vec());
        assert!(!clip.present[short[1]] && clip.present[short[1] + 1]);
        // Two bad rows in different tasks: the earlier line is the one reported.
        let bad = [2 * ROWS_PER_TASK + 9, ROWS_PER_TASK + 40];
        let text = long(rows, |r| {
            if bad.contains(&r) {
                format!("{}\t0\tx{r}\t1\t2\n", r + 1)
            } else {
                plain(r)
            }
        });
        let e = parse(&text).unwrap_err();
        assert_eq!(
            (e.line, e.column),
            (Some(bad[1] + 6), Some(3)),
            "{}",
            e.message
        );
    }

    #[test]
    fn zero_rate_and_duplicate_names_are_errors() {
        assert!(
            parse(&SMALL.replace("100\t100", "0\t0"))
                .unwrap_err()
                .message
                .contains("positive")
        );
        assert!(
            parse(&SMALL.replace("\tB\t", "\tA\t"))
                .unwrap_err()
                .message
                .contains("twice")
        );
    }
}
