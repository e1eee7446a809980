//! CSV marker tables (spreadsheet exports, tracking tools, R/Python pipelines).
//!
//! Supported variants:
//! - **named columns**: one header row; a marker's columns are `<marker><sep><axis>` with
//!   `<sep>` one of `_ . : - /` or a space and `<axis>` `x`, `y` or `z` in either case
//!   (`LFHD_x`, `LFHD.X`, `LFHD X`...), in any column order. A marker needs all three
//!   axes; an incomplete one is ignored with a warning. A repeated marker becomes `A_2`.
//! - **triplets**: a row of marker names, each followed by two empty cells (or the name
//!   repeated), usually with an `X Y Z` row below (Vicon Nexus style), optionally a units
//!   row below that (`mm`, `cm`, `m`). A Vicon `Trajectories` section header, with the rate
//!   on the next line, is read too (the rows after the first blank line are not).
//! - **separator**: `,`, `;`, tab or `|`, detected from the header row unless set in
//!   [`CsvOptions::separator`]. Cells may be quoted (`"..."`, `""` for a quote). With a
//!   separator other than `,`, a decimal comma (`0,25`) is read as a decimal point.
//! - **missing samples**: an empty cell, `NA`, `N/A`, `NaN`, `NULL`, `None` (any case), or a
//!   row that ends early. A marker with any of its three cells missing is missing in that
//!   frame. Infinite values and other text are errors with line and column.
//! - **frame and time columns** (optional): `Frame`, `Frame#`, `Frame number`...;
//!   `Time`, `Time (s)`, `time_s`, `t`, `Timestamp`, or in milliseconds `Time (ms)`,
//!   `time_ms`. Frame numbers that do not count up by one are reported.
//! - **rate**: from the time column (a warning if the spacing is not uniform), else the
//!   Vicon rate line, else [`CsvOptions::rate_hz`], else an error asking for it. A given
//!   rate that disagrees with the file is reported; the file's is used.
//! - **units**: a units row in the file, else [`CsvOptions::units`], else unknown.
//! - **other columns** are ignored (listed in [`CsvClip::ignored_columns`]); the one
//!   named by [`CsvOptions::label_column`] (case-insensitive) gives one label per row,
//!   for example a stimulus column naming the expression segments.
//!
//! Lines and columns in errors and warnings are 1-based.

use std::collections::HashMap;

use super::{MarkerClip, ReadWarning, Units, unique_names};
use crate::core::geom::V3;

/// How to read a CSV file; every field is optional.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvOptions {
    /// Cell separator; detected from the header row when `None`.
    pub separator: Option<char>,
    /// Frame rate, used when the file has no time column (and no Vicon rate line).
    pub rate_hz: Option<f64>,
    /// Length unit, used when the file does not state one.
    pub units: Option<Units>,
    /// Header name of a column whose values label the rows (e.g. `Stimulustype`).
    pub label_column: Option<String>,
}

/// A CSV clip: the markers, and what only CSV files have.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvClip {
    pub clip: MarkerClip,
    /// One label per frame (the cell's text, empty where the cell is), when
    /// [`CsvOptions::label_column`] names a column.
    pub labels: Option<Vec<String>>,
    /// Header names of the columns that were not read.
    pub ignored_columns: Vec<String>,
    /// The separator used.
    pub separator: char,
}

/// A parse failure, located.
pub type CsvError = super::TextError;

use super::text_error as err;

/// Splits one line into cells: quotes group, `""` is a quote, unquoted cells are trimmed.
fn split(line: &str, sep: char) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut in_quotes = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if in_quotes {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    in_quotes = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == sep {
            cells.push(finish(&mut cur, quoted, sep));
            quoted = false;
        } else if c == '"' && !quoted && cur.trim().is_empty() {
            cur.clear();
            quoted = true;
            in_quotes = true;
        } else if !(quoted && c.is_whitespace()) {
            // Text after a closing quote is kept (lenient); spaces there are not.
            cur.push(c);
        }
    }
    cells.push(finish(&mut cur, quoted, sep));
    cells
}

fn finish(cur: &mut String, quoted: bool, sep: char) -> String {
    let s = std::mem::take(cur);
    if quoted || sep == ' ' {
        s
    } else {
        s.trim().to_string()
    }
}

/// The separator that occurs most often outside quotes (ties: tab, `;`, `,`, `|`).
fn detect_separator(line: &str) -> Option<char> {
    let cands = ['\t', ';', ',', '|'];
    let mut counts = [0usize; 4];
    let mut in_quotes = false;
    for c in line.chars() {
        if c == '"' {
            in_quotes = !in_quotes;
        } else if !in_quotes && let Some(i) = cands.iter().position(|&s| s == c) {
            counts[i] += 1;
        }
    }
    let (best, &n) = counts
        .iter()
        .enumerate()
        .max_by_key(|&(i, n)| (*n, 3 - i))?;
    (n > 0).then_some(cands[best])
}

fn is_missing(s: &str) -> bool {
    matches!(
        s.to_ascii_lowercase().as_str(),
        "" | "na" | "n/a" | "#n/a" | "nan" | "null" | "none"
    )
}

enum Value {
    Missing,
    Num(f64),
    Infinite,
    Text,
}

fn value(s: &str, sep: char) -> Value {
    if is_missing(s) {
        return Value::Missing;
    }
    let parsed = s.parse::<f64>().ok().or_else(|| {
        (sep != ',' && !s.contains('.') && s.matches(',').count() == 1)
            .then(|| s.replace(',', ".").parse::<f64>().ok())
            .flatten()
    });
    match parsed {
        Some(x) if x.is_finite() => Value::Num(x),
        Some(x) if x.is_nan() => Value::Missing,
        Some(_) => Value::Infinite,
        None => Value::Text,
    }
}

/// `LFHD_x` → (`LFHD`, 0).
fn axis_column(name: &str) -> Option<(String, usize)> {
    let name = name.trim();
    let mut it = name.chars().rev();
    let axis = match it.next()? {
        'x' | 'X' => 0,
        'y' | 'Y' => 1,
        'z' | 'Z' => 2,
        _ => return None,
    };
    let sep = it.next()?;
    if !matches!(sep, '_' | '.' | ' ' | ':' | '-' | '/') {
        return None;
    }
    let base = name[..name.len() - 2].trim();
    (!base.is_empty()).then(|| (base.to_string(), axis))
}

fn cell(row: &[String], c: usize) -> &str {
    row.get(c).map(String::as_str).unwrap_or("")
}

fn norm(name: &str) -> String {
    name.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .collect::<String>()
        .to_ascii_lowercase()
}

fn is_frame_column(name: &str) -> bool {
    matches!(
        norm(name).as_str(),
        "frame" | "frames" | "framenumber" | "frameno" | "framenr" | "frameindex" | "frameid"
    )
}

/// `Some(seconds per unit)` for a time column.
fn time_column(name: &str) -> Option<f64> {
    match norm(name).as_str() {
        "time" | "t" | "times" | "timesec" | "timeseconds" | "timestamp" | "timestamps" => {
            Some(1.0)
        }
        "timems" | "timemsec" | "timestampms" | "tms" => Some(1e-3),
        _ => None,
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Col {
    Frame,
    Time(f64),
    Axis(usize, usize),
    Other,
}

/// Parses a whole CSV file.
pub fn parse(text: &str, opts: &CsvOptions) -> Result<CsvClip, CsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.lines().collect();
    let first = first_row(&lines, opts)?;
    let mut warnings = Vec::new();
    let (hdr, vicon_rate) = vicon_preamble(&lines, first)?;
    let header_line = *lines
        .get(hdr)
        .ok_or_else(|| err(hdr + 1, None, "no marker-name row after the rate"))?;
    let sep = separator(header_line, hdr, opts)?;
    let header = split(header_line, sep);
    let ncols = header.len();
    let layout = layout(&lines, &header, hdr, sep, opts, &mut warnings)?;
    let columns = columns(&layout, hdr, opts)?;
    let Layout {
        cols,
        raw_names,
        data_start,
        ..
    } = layout;
    let m = raw_names.len();
    if m > super::MAX_MARKERS {
        return Err(err(
            hdr + 1,
            None,
            format!(
                "{m} markers, more than the {} a capture may have",
                super::MAX_MARKERS
            ),
        ));
    }
    let names = unique_names(raw_names, "marker", |msg| {
        warnings.push(ReadWarning {
            line: Some(hdr + 1),
            message: format!("marker names: {msg}"),
        })
    });
    let (file_units, data_start) =
        units_row(&lines, data_start, sep, &columns.marker_cols, &mut warnings);
    let units = pick_units(file_units, opts.units, data_start, &mut warnings);
    let needed = columns
        .marker_cols
        .iter()
        .flatten()
        .copied()
        .max()
        .unwrap_or(0)
        + 1;
    let rows = RowReader {
        sep,
        ncols,
        needed,
        short_budget: super::short_row_budget(text.len()),
        columns: &columns,
        names: &names,
        stop_at_blank: vicon_rate.is_some(),
    };
    let samples = rows.read(&lines, data_start)?;
    samples.warn(m, &names, needed, &mut warnings);
    let time_rate = columns.time_col.and_then(|c| {
        let unit = match cols[c] {
            Col::Time(s) => s,
            _ => 1.0,
        };
        time_rate(&samples.times, unit, samples.time_decimals, &mut warnings)
    });
    let rate_hz = pick_rate(time_rate, vicon_rate, opts, &mut warnings)?;
    let Samples {
        positions,
        present,
        labels,
        ..
    } = samples;
    if let Some(msg) = super::implausible_extent(&positions, &present, units) {
        warnings.push(ReadWarning {
            line: None,
            message: msg,
        });
    }
    Ok(CsvClip {
        clip: MarkerClip {
            names,
            rate_hz,
            units,
            positions,
            present,
            warnings,
        },
        labels,
        ignored_columns: columns.ignored_columns,
        separator: sep,
    })
}

/// The index of the first non-blank line; fails first on an empty file or an unusable
/// separator option, before anything is read.
fn first_row(lines: &[&str], opts: &CsvOptions) -> Result<usize, CsvError> {
    let Some(first) = lines.iter().position(|l| !l.trim().is_empty()) else {
        return Err(CsvError {
            line: None,
            column: None,
            message: "empty file: no header row".into(),
        });
    };
    if let Some(s) = opts.separator
        && (s == '"' || s.is_alphanumeric() || matches!(s, '.' | '-' | '+' | '\n' | '\r'))
    {
        return Err(CsvError {
            line: None,
            column: None,
            message: format!("`{}` cannot be a separator", s.escape_debug()),
        });
    }
    Ok(first)
}

/// The index of the marker-name row and the Vicon rate: a `Trajectories` section header
/// (perhaps after a `Devices` section) puts the rate on the next line and the names below.
fn vicon_preamble(lines: &[&str], first: usize) -> Result<(usize, Option<f64>), CsvError> {
    let first_cell = |l: &str| {
        l.split([',', ';', '\t', '|'])
            .next()
            .unwrap_or("")
            .trim()
            .trim_matches('"')
            .to_ascii_lowercase()
    };
    let Some(first) = lines.iter().position(|l| first_cell(l) == "trajectories") else {
        return Ok((first, None));
    };
    let line_no = first + 2;
    let cell = lines
        .get(first + 1)
        .and_then(|l| l.split([',', ';', '\t', '|']).next())
        .unwrap_or("")
        .trim();
    let r: f64 = cell.parse().map_err(|_| {
        err(
            line_no,
            Some(1),
            format!("expected the frame rate after `Trajectories`, found `{cell}`"),
        )
    })?;
    if !(r.is_finite() && r > 0.0) {
        return Err(err(
            line_no,
            Some(1),
            format!("frame rate {cell} must be a positive number"),
        ));
    }
    Ok((first + 2, Some(r)))
}

/// The separator: the option's, else the one the header row uses most.
fn separator(header_line: &str, hdr: usize, opts: &CsvOptions) -> Result<char, CsvError> {
    match opts.separator {
        Some(s) => Ok(s),
        None => detect_separator(header_line).ok_or_else(|| {
            err(
                hdr + 1,
                None,
                "cannot tell the separator from the header row (no `,`, `;`, tab or `|`): set it",
            )
        }),
    }
}

/// What the header rows say each column holds.
struct Layout {
    /// One per header cell.
    cols: Vec<Col>,
    /// Marker names as written, indexed by the `Col::Axis` marker number.
    raw_names: Vec<String>,
    /// Column names: the header's, or in triplet files the X/Y/Z row's where the header's
    /// is empty.
    names_row: Vec<String>,
    /// Index of the first line below the header rows.
    data_start: usize,
}

/// Reads the header rows into a [`Layout`] (named columns or triplets), then marks frame
/// and time columns; fails when no marker columns are found.
fn layout(
    lines: &[&str],
    header: &[String],
    hdr: usize,
    sep: char,
    opts: &CsvOptions,
    warnings: &mut Vec<ReadWarning>,
) -> Result<Layout, CsvError> {
    let named: Vec<(usize, String, usize)> = header
        .iter()
        .enumerate()
        .filter_map(|(c, h)| axis_column(h).map(|(b, a)| (c, b, a)))
        .collect();
    let mut layout = if !named.is_empty() {
        named_layout(header, &named, hdr, warnings)
    } else {
        triplet_layout(lines, header, hdr, sep, opts)
    };
    if layout.raw_names.is_empty() {
        let mut message = "no marker columns: expected `<marker>_x`, `<marker>_y`, `<marker>_z` columns, or marker names over X/Y/Z columns".to_string();
        if let Some(hint) = blendshape_hint(header) {
            message += &hint;
        }
        return Err(err(hdr + 1, None, &message));
    }
    for (c, n) in layout.names_row.iter().enumerate() {
        if layout.cols[c] == Col::Other {
            if is_frame_column(n) {
                layout.cols[c] = Col::Frame;
            } else if let Some(s) = time_column(n) {
                layout.cols[c] = Col::Time(s);
            }
        }
    }
    Ok(layout)
}

/// Named columns: groups the `<marker>_<axis>` columns into markers in order of first
/// appearance, warning about (and dropping) those without all three axes.
fn named_layout(
    header: &[String],
    named: &[(usize, String, usize)],
    hdr: usize,
    warnings: &mut Vec<ReadWarning>,
) -> Layout {
    let mut cols = vec![Col::Other; header.len()];
    let mut raw_names: Vec<String> = Vec::new();
    let mut groups: Vec<(String, [Option<usize>; 3])> = Vec::new();
    // A column joins the first group of its base without its axis. Per base and axis,
    // the groups that have the axis are always the first ones (a new group has one axis
    // only, and is made when every group of the base has it), so a count finds it.
    let mut by_base: HashMap<&str, (Vec<usize>, [usize; 3])> = HashMap::new();
    for (c, base, axis) in named {
        let (of_base, filled) = by_base.entry(base.as_str()).or_default();
        match of_base.get(filled[*axis]) {
            Some(&k) => groups[k].1[*axis] = Some(*c),
            None => {
                let mut g = [None; 3];
                g[*axis] = Some(*c);
                of_base.push(groups.len());
                groups.push((base.clone(), g));
            }
        }
        filled[*axis] += 1;
    }
    let mut incomplete = Vec::new();
    for (base, g) in groups {
        if let [Some(x), Some(y), Some(z)] = g {
            let k = raw_names.len();
            raw_names.push(base);
            cols[x] = Col::Axis(k, 0);
            cols[y] = Col::Axis(k, 1);
            cols[z] = Col::Axis(k, 2);
        } else {
            incomplete.push(base);
        }
    }
    if !incomplete.is_empty() {
        warnings.push(ReadWarning {
            line: Some(hdr + 1),
            message: format!(
                "columns of {} lack an x, y or z column; ignored",
                incomplete
                    .iter()
                    .map(|b| format!("`{b}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    Layout {
        cols,
        raw_names,
        names_row: header.to_vec(),
        data_start: hdr + 1,
    }
}

/// Triplets: a marker name over three columns, then (optionally) an X/Y/Z row, which also
/// may name the frame and time columns (Vicon: `Frame`, `Sub Frame`).
fn triplet_layout(
    lines: &[&str],
    header: &[String],
    hdr: usize,
    sep: char,
    opts: &CsvOptions,
) -> Layout {
    let ncols = header.len();
    let mut cols = vec![Col::Other; ncols];
    let mut raw_names: Vec<String> = Vec::new();
    let mut names_row: Vec<String> = header.to_vec();
    let mut data_start = hdr + 1;
    let comp = lines
        .get(hdr + 1)
        .map(|l| split(l, sep))
        .unwrap_or_default();
    let is_axis = |s: &str, a: &str| s.eq_ignore_ascii_case(a);
    let comp_count = comp
        .iter()
        .filter(|s| ["x", "y", "z"].iter().any(|a| is_axis(s, a)))
        .count();
    let has_comp = comp_count >= 3;
    let mut c = 0;
    while c < ncols {
        let h = cell(header, c);
        let special = is_frame_column(h)
            || time_column(h).is_some()
            || opts
                .label_column
                .as_deref()
                .is_some_and(|l| l.trim().eq_ignore_ascii_case(h));
        let triplet = if has_comp {
            c + 2 < ncols
                && is_axis(cell(&comp, c), "x")
                && is_axis(cell(&comp, c + 1), "y")
                && is_axis(cell(&comp, c + 2), "z")
        } else {
            c + 2 < ncols
                && [c + 1, c + 2]
                    .iter()
                    .all(|&j| cell(header, j).is_empty() || cell(header, j) == h)
        };
        if !h.is_empty() && !special && triplet {
            let k = raw_names.len();
            raw_names.push(h.to_string());
            for a in 0..3 {
                cols[c + a] = Col::Axis(k, a);
            }
            c += 3;
        } else {
            c += 1;
        }
    }
    if has_comp {
        for (c, n) in names_row.iter_mut().enumerate() {
            if n.is_empty() && cols[c] == Col::Other {
                *n = cell(&comp, c).to_string();
            }
        }
        data_start = hdr + 2;
    }
    Layout {
        cols,
        raw_names,
        names_row,
        data_start,
    }
}

/// The columns the data rows are read from, picked from a [`Layout`].
struct Columns {
    /// The first frame column.
    frame_col: Option<usize>,
    /// The first time column.
    time_col: Option<usize>,
    label_col: Option<usize>,
    ignored_columns: Vec<String>,
    /// The x, y, z columns of each marker.
    marker_cols: Vec<[usize; 3]>,
}

/// Picks the frame, time and label columns (only the first frame and time columns count)
/// and lists the others as ignored; fails when the label column option names none.
fn columns(layout: &Layout, hdr: usize, opts: &CsvOptions) -> Result<Columns, CsvError> {
    let Layout {
        cols,
        raw_names,
        names_row,
        ..
    } = layout;
    let frame_col = cols.iter().position(|c| *c == Col::Frame);
    let time_col = cols.iter().position(|c| matches!(c, Col::Time(_)));
    let label_col = match &opts.label_column {
        None => None,
        Some(l) => Some(
            names_row
                .iter()
                .position(|n| n.trim().eq_ignore_ascii_case(l.trim()))
                .ok_or_else(|| {
                    let others: Vec<String> = names_row
                        .iter()
                        .enumerate()
                        .filter(|(c, n)| !matches!(cols[*c], Col::Axis(..)) && !n.is_empty())
                        .map(|(_, n)| format!("`{n}`"))
                        .collect();
                    err(
                        hdr + 1,
                        None,
                        format!(
                            "no label column `{l}` (other columns: {})",
                            if others.is_empty() {
                                "none".to_string()
                            } else {
                                others.join(", ")
                            }
                        ),
                    )
                })?,
        ),
    };
    let ignored_columns: Vec<String> = names_row
        .iter()
        .enumerate()
        .filter(|(c, n)| {
            cols[*c] == Col::Other && Some(*c) != label_col && !n.is_empty()
                || (cols[*c] == Col::Frame && Some(*c) != frame_col)
                || (matches!(cols[*c], Col::Time(_)) && Some(*c) != time_col)
        })
        .map(|(_, n)| n.clone())
        .collect();
    let mut marker_cols = vec![[0usize; 3]; raw_names.len()];
    for (c, col) in cols.iter().enumerate() {
        if let Col::Axis(k, a) = *col {
            marker_cols[k][a] = c;
        }
    }
    Ok(Columns {
        frame_col,
        time_col,
        label_col,
        ignored_columns,
        marker_cols,
    })
}

/// The units of a units row right after the header rows, if there is one, and the index
/// of the first data line (below that row).
fn units_row(
    lines: &[&str],
    mut data_start: usize,
    sep: char,
    marker_cols: &[[usize; 3]],
    warnings: &mut Vec<ReadWarning>,
) -> (Option<Units>, usize) {
    let mut file_units = None;
    if let Some(l) = lines.get(data_start) {
        let cells = split(l, sep);
        let unit_cells: Vec<&str> = marker_cols
            .iter()
            .flatten()
            .filter_map(|&c| cells.get(c).map(String::as_str))
            .collect();
        let units_row = !unit_cells.is_empty()
            && unit_cells
                .iter()
                .all(|s| matches!(value(s, sep), Value::Text))
            && unit_cells.iter().any(|s| Units::parse(s).is_some());
        if units_row {
            let mut distinct: Vec<&str> = unit_cells.clone();
            distinct.sort_unstable();
            distinct.dedup();
            let parsed: Vec<Option<Units>> = distinct.iter().map(|s| Units::parse(s)).collect();
            if parsed.len() == 1 && parsed[0].is_some() {
                file_units = parsed[0];
            } else {
                warnings.push(ReadWarning {
                    line: Some(data_start + 1),
                    message: format!(
                        "units row names {}; units unknown",
                        distinct
                            .iter()
                            .map(|s| format!("`{s}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
            data_start += 1;
        }
    }
    (file_units, data_start)
}

/// The file's units, else the option's; a disagreement is reported and the file wins.
fn pick_units(
    file: Option<Units>,
    opt: Option<Units>,
    data_start: usize,
    warnings: &mut Vec<ReadWarning>,
) -> Option<Units> {
    match (file, opt) {
        (Some(f), Some(o)) if f != o => {
            warnings.push(ReadWarning {
                line: Some(data_start),
                message: format!(
                    "the file says {}, the options say {}; using the file's",
                    f.as_str(),
                    o.as_str()
                ),
            });
            Some(f)
        }
        (f, o) => f.or(o),
    }
}

/// How to read the data rows.
struct RowReader<'a> {
    sep: char,
    /// Header cells: a row with more non-empty cells is an error.
    ncols: usize,
    /// Cells up to the last marker column: a shorter row is reported.
    needed: usize,
    /// Samples the short rows may leave out together ([`super::short_row_budget`]).
    short_budget: usize,
    columns: &'a Columns,
    names: &'a [String],
    /// Vicon files: the rows end at the first blank line after data.
    stop_at_blank: bool,
}

/// What the data rows hold, and what was odd about them.
#[derive(Default)]
struct Samples {
    positions: Vec<V3>,
    present: Vec<bool>,
    labels: Option<Vec<String>>,
    /// (row, time, line) of each row with a time.
    times: Vec<(usize, f64, usize)>,
    /// Most decimals a time is printed with.
    time_decimals: usize,
    /// (frame, line) of the previous row.
    prev_frame: Option<(f64, usize)>,
    /// Rows whose frame number does not follow, and the first of them.
    frame_jumps: (usize, Option<String>),
    /// Rows shorter than needed, and the line of the first.
    short_rows: (usize, Option<usize>),
    /// Samples the short rows leave out.
    left_out: usize,
    rows: usize,
}

impl RowReader<'_> {
    /// Reads the data rows from `data_start` on; fails on a bad cell or when there is none.
    fn read(&self, lines: &[&str], data_start: usize) -> Result<Samples, CsvError> {
        let mut s = Samples {
            labels: self.columns.label_col.map(|_| Vec::new()),
            ..Samples::default()
        };
        let mut seen_data = false;
        for (k, line) in lines.iter().enumerate().skip(data_start) {
            let line_no = k + 1;
            if line.trim().is_empty() {
                if self.stop_at_blank && seen_data {
                    break;
                }
                continue;
            }
            seen_data = true;
            self.row(&mut s, &split(line, self.sep), line_no)?;
        }
        if s.rows == 0 {
            return Err(err(lines.len().max(1), None, "no data rows"));
        }
        Ok(s)
    }

    /// Reads one row's cells into `s`.
    fn row(&self, s: &mut Samples, cells: &[String], line_no: usize) -> Result<(), CsvError> {
        let (sep, ncols) = (self.sep, self.ncols);
        if cells.len() > ncols
            && let Some((j, _)) = cells
                .iter()
                .enumerate()
                .skip(ncols)
                .find(|(_, c)| !c.is_empty())
        {
            return Err(err(
                line_no,
                Some(j + 1),
                format!(
                    "row has {} cells, the header {ncols} (is the separator `{}` right?)",
                    cells.len(),
                    sep.escape_debug()
                ),
            ));
        }
        if cells.len() < self.needed {
            s.short_rows.0 += 1;
            s.short_rows.1.get_or_insert(line_no);
            let n = cells.len();
            s.left_out += self
                .columns
                .marker_cols
                .iter()
                .filter(|mc| mc.iter().any(|&c| c >= n))
                .count();
            if s.left_out > self.short_budget {
                return Err(err(
                    line_no,
                    None,
                    format!(
                        "short row ({n} of {} cells): the short rows up to here leave out {} samples, more than the {} a file of this size may (one per 3 bytes, at least {}); write missing samples as empty cells or NA",
                        self.needed,
                        s.left_out,
                        self.short_budget,
                        super::SHORT_ROW_SAMPLES
                    ),
                ));
            }
        }
        self.markers(s, cells, line_no)?;
        if let (Some(l), Some(c)) = (s.labels.as_mut(), self.columns.label_col) {
            l.push(cells.get(c).cloned().unwrap_or_default());
        }
        if let Some(c) = self.columns.frame_col {
            s.frame(cell(cells, c), line_no, sep);
        }
        if let Some(c) = self.columns.time_col {
            let v = cell(cells, c);
            match value(v, sep) {
                Value::Num(t) => {
                    let dec = v
                        .split_once(['.', ','])
                        .map(|(_, d)| d.chars().take_while(char::is_ascii_digit).count())
                        .unwrap_or(0);
                    s.time_decimals = s.time_decimals.max(dec);
                    s.times.push((s.rows, t, line_no));
                }
                Value::Missing => {}
                _ => {
                    return Err(err(
                        line_no,
                        Some(c + 1),
                        format!("time `{v}` is not a number"),
                    ));
                }
            }
        }
        s.rows += 1;
        Ok(())
    }

    /// Reads each marker's three cells: a missing one makes the marker missing in the row.
    fn markers(&self, s: &mut Samples, cells: &[String], line_no: usize) -> Result<(), CsvError> {
        for (j, mc) in self.columns.marker_cols.iter().enumerate() {
            let mut p = [0.0; 3];
            let mut ok = true;
            for (a, &c) in mc.iter().enumerate() {
                let v = cell(cells, c);
                match value(v, self.sep) {
                    Value::Missing => ok = false,
                    Value::Num(x) => p[a] = x,
                    Value::Infinite => {
                        return Err(err(
                            line_no,
                            Some(c + 1),
                            format!("marker `{}`: infinite value `{v}`", self.names[j]),
                        ));
                    }
                    Value::Text => {
                        return Err(err(
                            line_no,
                            Some(c + 1),
                            format!("marker `{}`: `{v}` is not a number", self.names[j]),
                        ));
                    }
                }
            }
            s.positions.push(if ok { p } else { [0.0; 3] });
            s.present.push(ok);
        }
        Ok(())
    }
}

impl Samples {
    /// Notes a frame number that does not follow the previous row's.
    fn frame(&mut self, v: &str, line_no: usize, sep: char) {
        match value(v, sep) {
            Value::Num(f) => {
                if let Some((pf, pl)) = self.prev_frame
                    && f != pf + 1.0
                {
                    self.frame_jumps.0 += 1;
                    self.frame_jumps
                        .1
                        .get_or_insert(format!("from {pf} (line {pl}) to {f} (line {line_no})"));
                }
                self.prev_frame = Some((f, line_no));
            }
            _ => {
                self.frame_jumps.0 += 1;
                self.frame_jumps
                    .1
                    .get_or_insert(format!("`{v}` at line {line_no} is not a frame number"));
                self.prev_frame = None;
            }
        }
    }

    /// Warns about short rows, frame-number jumps and markers never present.
    fn warn(&self, m: usize, names: &[String], needed: usize, warnings: &mut Vec<ReadWarning>) {
        if self.short_rows.0 > 0 {
            warnings.push(ReadWarning {
                line: self.short_rows.1,
                message: format!(
                    "{} rows end before the last marker column ({needed} cells); their missing cells are missing samples",
                    self.short_rows.0
                ),
            });
        }
        if self.frame_jumps.0 > 0 {
            warnings.push(ReadWarning {
                line: None,
                message: format!(
                    "frame numbers do not count up by one at {} rows (first: {}); rows are read as consecutive frames",
                    self.frame_jumps.0,
                    self.frame_jumps.1.clone().unwrap_or_default()
                ),
            });
        }
        let never: Vec<&str> = (0..m)
            .filter(|&j| (0..self.rows).all(|f| !self.present[f * m + j]))
            .map(|j| names[j].as_str())
            .collect();
        if !never.is_empty() {
            warnings.push(ReadWarning {
                line: None,
                message: format!(
                    "{} markers are never present: {}",
                    never.len(),
                    never.join(", ")
                ),
            });
        }
    }
}

/// The rate from the time column's times (`unit` seconds each): from the whole span when
/// the steps are uniform to print precision, else from the median step, with a warning;
/// `None` (with a warning) when the times do not increase.
fn time_rate(
    times: &[(usize, f64, usize)],
    unit: f64,
    time_decimals: usize,
    warnings: &mut Vec<ReadWarning>,
) -> Option<f64> {
    let (Some(&(r0, t0, l0)), Some(&(r1, t1, l1))) = (times.first(), times.last()) else {
        return None;
    };
    if times.len() < 2 {
        return None;
    }
    let span = (t1 - t0) / (r1 - r0) as f64;
    let mut steps: Vec<f64> = times
        .windows(2)
        .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0) as f64)
        .collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    if !(span > 0.0 && span.is_finite() && median > 0.0 && median.is_finite()) {
        warnings.push(ReadWarning {
            line: Some(l1),
            message: format!(
                "the time column does not increase (line {l0}: {t0}, line {l1}: {t1}); not used for the rate"
            ),
        });
        return None;
    }
    // Times printed with d decimals have steps off by up to 10^-d.
    let tol = (1e-3 * median).max(1.01 * 10f64.powi(-(time_decimals.min(15) as i32)));
    let mut bad = (0usize, None);
    for w in times.windows(2) {
        let step = (w[1].1 - w[0].1) / (w[1].0 - w[0].0) as f64;
        if (step - median).abs() > tol {
            bad.0 += 1;
            bad.1.get_or_insert((w[1].2, step));
        }
    }
    let dt = if let (n, Some((line, step))) = bad {
        warnings.push(ReadWarning {
            line: Some(line),
            message: format!(
                "time steps are not uniform ({n} of {} steps differ from the median {median}; this one is {step}); the rate is from the median step",
                times.len() - 1
            ),
        });
        median
    } else {
        span
    };
    let mut r = 1.0 / (dt * unit);
    if (r - r.round()).abs() <= 1e-4 * r {
        r = r.round();
    }
    Some(r)
}

/// The rate: the time column's, else the Vicon rate line's, else the option's (a
/// disagreeing option is reported); fails when there is none or the option is not positive.
fn pick_rate(
    time_rate: Option<f64>,
    vicon_rate: Option<f64>,
    opts: &CsvOptions,
    warnings: &mut Vec<ReadWarning>,
) -> Result<f64, CsvError> {
    let file_rate = time_rate.or(vicon_rate);
    if let Some(o) = opts.rate_hz
        && !(o.is_finite() && o > 0.0)
    {
        return Err(CsvError {
            line: None,
            column: None,
            message: format!("rate {o} Hz must be a positive number"),
        });
    }
    match (file_rate, opts.rate_hz) {
        (Some(f), Some(o)) => {
            if (f - o).abs() > 1e-3 * f {
                warnings.push(ReadWarning {
                    line: None,
                    message: format!(
                        "the options give {o} Hz, the file {f} Hz ({}); using the file's",
                        if time_rate.is_some() {
                            "time column"
                        } else {
                            "rate line"
                        }
                    ),
                });
            }
            Ok(f)
        }
        (Some(f), None) => Ok(f),
        (None, Some(o)) => Ok(o),
        (None, None) => Err(CsvError {
            line: None,
            column: None,
            message: "the file has no time column, so its frame rate is unknown: give it (`rate_hz` on the expression set in a recipe, `--rate HZ` for `inspect` and `init`)".into(),
        }),
    }
}

/// ARKit's blendshape names (Live Link Face and most face-tracking apps export one column
/// of weights per shape), a few of them: enough to tell such a file by its header.
const ARKIT_SHAPES: [&str; 12] = [
    "eyeBlinkLeft",
    "eyeBlinkRight",
    "jawOpen",
    "jawForward",
    "mouthClose",
    "mouthFunnel",
    "mouthPucker",
    "mouthSmileLeft",
    "mouthSmileRight",
    "browInnerUp",
    "cheekPuff",
    "noseSneerLeft",
];

/// When the header names ARKit blendshapes (at least 3 of [`ARKIT_SHAPES`], any case): what
/// the file is, for the "no marker columns" error.
fn blendshape_hint(header: &[String]) -> Option<String> {
    let found: Vec<&str> = header
        .iter()
        .map(|h| h.trim())
        .filter(|h| ARKIT_SHAPES.iter().any(|a| a.eq_ignore_ascii_case(h)))
        .collect();
    (found.len() >= 3).then(|| {
        format!(
            ". Its columns ({}, …) are ARKit blendshape weights (a Live Link Face or similar \
             export), not marker positions: give it as a recipe's `takes:` entry, which plays \
             its weights on a character's targets of the same ARKit names (docs/recipe.md)",
            found[..3]
                .iter()
                .map(|h| format!("`{h}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(rate: f64) -> CsvOptions {
        CsvOptions {
            rate_hz: Some(rate),
            ..CsvOptions::default()
        }
    }

    #[test]
    fn splits_quotes_and_detects_separators() {
        assert_eq!(split("a; \"b;c\" ;d", ';'), ["a", "b;c", "d"]);
        assert_eq!(split("\"x\"\"y\",", ','), ["x\"y", ""]);
        assert_eq!(detect_separator("a;b;c,d"), Some(';'));
        assert_eq!(detect_separator("a\tb\tc"), Some('\t'));
        assert_eq!(detect_separator("\"a,b\";c"), Some(';'));
        assert_eq!(detect_separator("abc"), None);
    }

    #[test]
    fn axis_columns_in_several_spellings() {
        assert_eq!(axis_column("LFHD_x"), Some(("LFHD".into(), 0)));
        assert_eq!(axis_column("LFHD.Y"), Some(("LFHD".into(), 1)));
        assert_eq!(axis_column("Left brow Z"), Some(("Left brow".into(), 2)));
        assert_eq!(axis_column("x"), None);
        assert_eq!(axis_column("Index"), None);
        assert_eq!(axis_column("_x"), None);
    }

    #[test]
    fn named_columns_any_order_with_gaps() {
        let t = "frame,B.x,A_x,A_y,A_z,B.y,B.z,note\n1,4,1,2,3,5,6,hi\n2,NA,1.5,2,3,,6,\n";
        let c = parse(t, &opts(50.0)).unwrap();
        assert_eq!(c.clip.names, ["B", "A"]);
        assert_eq!(c.clip.positions[..2], [[4.0, 5.0, 6.0], [1.0, 2.0, 3.0]]);
        assert_eq!(c.clip.present, [true, true, false, true]);
        assert_eq!(c.ignored_columns, ["note"]);
        assert!(c.clip.warnings.is_empty(), "{:?}", c.clip.warnings);
    }

    #[test]
    fn decimal_commas_with_semicolons() {
        let t = "A_x;A_y;A_z\n0,5;1;2\n";
        let c = parse(t, &opts(1.0)).unwrap();
        assert_eq!(c.clip.positions[0], [0.5, 1.0, 2.0]);
    }
}
