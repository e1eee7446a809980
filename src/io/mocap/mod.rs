//! Motion-capture clips as read from files: marker names, samples, presence, rate, units.
//!
//! Readers, picked by extension in [`load`] / [`load_with`]:
//! - `.trc`: [`trc`] (Motion Analysis / OpenSim text);
//! - `.c3d`: [`c3d`] (binary; Intel, DEC and MIPS processor formats, int16 and float);
//! - `.csv`, `.tsv`: [`csv`] (named `<marker>_x` columns or X/Y/Z triplets, options in
//!   [`csv::CsvOptions`]).
//!
//! Each returns a [`MarkerClip`] in the file's units and axes, with located warnings for
//! what it could read but that looks wrong; what it cannot read is an error that says where.

pub mod c3d;
pub mod csv;
pub mod trc;

use std::collections::{HashMap, HashSet};
use std::path::Path;

use crate::core::error::{Error, Result};
use crate::core::geom::V3;
use crate::core::read;

/// Length unit of a mocap file.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    Mm,
    Cm,
    M,
}

impl Units {
    pub const ALL: [Units; 3] = [Units::Mm, Units::Cm, Units::M];

    /// Metres per unit.
    pub fn to_m(self) -> f64 {
        match self {
            Units::Mm => 1e-3,
            Units::Cm => 1e-2,
            Units::M => 1.0,
        }
    }

    /// The unit within a factor of 2 of `per_unit` metres, if any (they are 10 times
    /// apart, so at most one is).
    pub fn near(per_unit: f64) -> Option<Units> {
        Units::ALL
            .into_iter()
            .find(|u| (u.to_m() / per_unit).ln().abs() < 2f64.ln())
    }

    /// Parses the spellings found in TRC/C3D headers (`mm`, `millimeters`, `cm`, `m`...).
    pub fn parse(s: &str) -> Option<Units> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => Some(Units::Mm),
            "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => Some(Units::Cm),
            "m" | "meter" | "meters" | "metre" | "metres" => Some(Units::M),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Units::Mm => "mm",
            Units::Cm => "cm",
            Units::M => "m",
        }
    }
}

/// A parse failure of a text format (TRC, CSV), located by 1-based line and column.
#[derive(Debug, Clone, PartialEq)]
pub struct TextError {
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub message: String,
}

/// A [`TextError`] at `line` (and `column`).
pub(crate) fn text_error(
    line: usize,
    column: Option<usize>,
    message: impl Into<String>,
) -> TextError {
    TextError {
        line: Some(line),
        column,
        message: message.into(),
    }
}

/// Samples that short rows (text rows that end before the last marker's cells) may leave
/// out in a file of any size: past [`short_row_budget`], reading stops with an error.
pub(crate) const SHORT_ROW_SAMPLES: usize = 1 << 20;

/// The most markers a TRC or CSV capture may name (C3D's `POINT:USED` holds no more):
/// far beyond any facial or body capture, and a bound on what a header alone can make
/// the readers hold.
pub const MAX_MARKERS: usize = 65_535;

/// Samples that the short rows of a text file of `bytes` bytes may leave out: one per 3
/// bytes (what the empty cells of a missing sample take), at least [`SHORT_ROW_SAMPLES`].
/// A missing sample costs as much memory as a present one, so this keeps memory in step
/// with the file's size.
pub(crate) fn short_row_budget(bytes: usize) -> usize {
    SHORT_ROW_SAMPLES.max(bytes / 3)
}

/// A located, recoverable problem found while reading.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReadWarning {
    /// 1-based line (text formats) where the problem is.
    pub line: Option<usize>,
    pub message: String,
}

/// Marker trajectories as stored in a file, in the file's units and axes.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerClip {
    /// Marker names: #M, unique.
    pub names: Vec<String>,
    /// Samples per second, > 0.
    pub rate_hz: f64,
    /// Length unit stated by the file, if it states one.
    pub units: Option<Units>,
    /// Positions: #T × #M, frame-major (`positions[f * M + k]`), file units.
    /// Meaningless where `present` is false.
    pub positions: Vec<V3>,
    /// Whether each sample was recorded: #T × #M.
    pub present: Vec<bool>,
    /// Recoverable problems, with their location.
    pub warnings: Vec<ReadWarning>,
}

impl MarkerClip {
    pub fn frame_count(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.positions.len() / self.names.len()
        }
    }

    pub fn marker_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// A warning when the stated units make the marker cloud implausibly large (over 100 m)
/// or small (under 1 mm): usually units that are wrong in the file.
pub(crate) fn implausible_extent(
    positions: &[V3],
    present: &[bool],
    units: Option<Units>,
) -> Option<String> {
    let u = units?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut n = 0usize;
    for (p, _) in positions.iter().zip(present).filter(|(_, ok)| **ok) {
        n += 1;
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    if n < 3 {
        return None;
    }
    let d = (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt() * u.to_m();
    if !d.is_finite() || (1e-3..=100.0).contains(&d) || d == 0.0 {
        return None;
    }
    Some(format!(
        "read in {}, the markers span {}: are the units right?",
        u.as_str(),
        if d > 1.0 {
            format!("{d:.0} m")
        } else {
            format!("{:.3} mm", d * 1e3)
        }
    ))
}

/// Makes names non-empty and unique: an empty name `k` becomes `<empty>_<k+1>`, a repeat
/// of `A` becomes `A_2` (or the next free suffix). Reports each change through `warn`.
pub(crate) fn unique_names(
    raw: Vec<String>,
    empty: &str,
    mut warn: impl FnMut(String),
) -> Vec<String> {
    // Most files: every name given and unique, kept as they are (no copies of a million
    // names in sets).
    {
        let mut seen: HashSet<&str> = HashSet::with_capacity(raw.len());
        if raw.iter().all(|n| !n.is_empty() && seen.insert(n.as_str())) {
            return raw;
        }
    }
    let originals: HashSet<String> = raw.iter().filter(|s| !s.is_empty()).cloned().collect();
    let mut used: HashSet<String> = HashSet::new();
    let mut out = Vec::with_capacity(raw.len());
    let mut empties = Vec::new();
    let mut dups: Vec<(String, String)> = Vec::new();
    // The next suffix to try for each repeated name, so that n repeats of one name take
    // n tries, not n²/2.
    let mut next_suffix: HashMap<String, usize> = HashMap::new();
    for (k, name) in raw.into_iter().enumerate() {
        if !name.is_empty() && !used.contains(&name) {
            used.insert(name.clone());
            out.push(name);
            continue;
        }
        let taken = |c: &String| used.contains(c) || originals.contains(c);
        let cand = if name.is_empty() {
            let base = format!("{empty}_{}", k + 1);
            let mut cand = base.clone();
            let mut i = 1;
            while taken(&cand) {
                i += 1;
                cand = format!("{base}_{i}");
            }
            empties.push(cand.clone());
            cand
        } else {
            let mut i = next_suffix.get(&name).copied().unwrap_or(2);
            let mut cand = format!("{name}_{i}");
            while taken(&cand) {
                i += 1;
                cand = format!("{name}_{i}");
            }
            next_suffix.insert(name.clone(), i + 1);
            dups.push((name, cand.clone()));
            cand
        };
        used.insert(cand.clone());
        out.push(cand);
    }
    if !empties.is_empty() {
        let shown: Vec<&str> = empties.iter().take(5).map(String::as_str).collect();
        warn(format!(
            "{} empty names, renamed {}{}",
            empties.len(),
            shown.join(", "),
            if empties.len() > 5 { ", ..." } else { "" }
        ));
    }
    if !dups.is_empty() {
        let shown: Vec<String> = dups
            .iter()
            .take(5)
            .map(|(a, b)| format!("`{a}` → `{b}`"))
            .collect();
        warn(format!(
            "{} repeated names made unique: {}{}",
            dups.len(),
            shown.join(", "),
            if dups.len() > 5 { ", ..." } else { "" }
        ));
    }
    out
}

/// Options for [`load_with`]. Only CSV has options today.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadOptions {
    pub csv: csv::CsvOptions,
}

impl LoadOptions {
    /// The defaults, with the frame rate for a file that does not state one.
    pub fn with_rate(rate_hz: Option<f64>) -> Self {
        let mut o = Self::default();
        o.csv.rate_hz = rate_hz;
        o
    }
}

/// The file formats [`load_with`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Trc,
    C3d,
    Csv,
}

/// A clip and what only some formats give.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    pub clip: MarkerClip,
    pub format: Format,
    /// One label per frame, from the CSV label column when one is named.
    pub frame_labels: Option<Vec<String>>,
    /// Processor type, storage and sizes of a C3D file.
    pub c3d: Option<c3d::C3dInfo>,
    /// Header names of the CSV columns that were not read (not a marker, the frame, the
    /// time or the label column); empty for the other formats.
    pub ignored_columns: Vec<String>,
    /// SHA-256 (hex) of the bytes parsed: what a lock records of this file.
    pub sha256: String,
}

/// A labelled segment of a take: `(label, first row, last row)`, rows 0-based, inclusive.
pub type LabelRun = (String, usize, usize);

/// Runs of equal, non-empty labels: `(name, first row, last row)`, in file order. A label
/// that comes back later gets `_2`, `_3`... so clip names stay unique.
pub fn label_runs(labels: &[String]) -> Vec<LabelRun> {
    let mut runs: Vec<LabelRun> = Vec::new();
    let mut seen: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    let mut r = 0;
    while r < labels.len() {
        let label = labels[r].trim();
        let start = r;
        while r + 1 < labels.len() && labels[r + 1].trim() == label {
            r += 1;
        }
        if !label.is_empty() {
            let n = seen.entry(label).or_insert(0);
            *n += 1;
            let name = if *n == 1 {
                label.to_string()
            } else {
                format!("{label}_{n}")
            };
            runs.push((name, start, r));
        }
        r += 1;
    }
    runs
}

/// Reads a mocap file, picking the reader by extension (`.trc`, `.c3d`, `.csv`/`.tsv`),
/// with default options.
pub fn load(path: &Path) -> Result<MarkerClip> {
    load_with(path, &LoadOptions::default()).map(|l| l.clip)
}

/// Reads a mocap file, picking the reader by extension, with options. The SHA-256 of the
/// bytes read is taken beside the parse (`Loaded::sha256`).
pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Loaded> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !matches!(ext.as_str(), "trc" | "c3d" | "csv" | "tsv") {
        return Err(Error::Mocap {
            path: path.to_path_buf(),
            line: None,
            column: None,
            message: if ext.is_empty() {
                "no file extension to tell the mocap format by (this version reads .trc, .c3d, .csv and .tsv)".into()
            } else {
                format!(
                    "unsupported mocap format `.{ext}` (this version reads .trc, .c3d, .csv and .tsv)"
                )
            },
        });
    }
    let bytes = read_checked(path, &ext)?;
    let (sha256, loaded) = hashed_beside(&bytes, || parse_bytes(path, &ext, &bytes, opts));
    Ok(Loaded { sha256, ..loaded? })
}

/// Bytes of a file's start its header is checked by before the rest is read.
const HEAD: usize = 4096;

/// The bytes of `path`, a regular file within [`read::MOCAP`]; a file longer than its
/// head whose head already tells it is not a TRC or C3D file is refused before the rest is
/// read (a 2 GB file named `.c3d` is not read whole to say "not a C3D file"). A shorter
/// file is left to the reader, whose message is the same.
fn read_checked(path: &Path, ext: &str) -> Result<Vec<u8>> {
    let io = |e| Error::io(path, e);
    let mut input = read::open(path, read::MOCAP).map_err(io)?;
    let long = input.len() > HEAD as u64;
    let head = input.head(HEAD).map_err(io)?;
    let fault = match ext {
        "c3d" if long => c3d::check_head(head).err().map(|e| e.to_string()),
        "trc" if long => trc::check_head(head).err().map(|e| e.message),
        _ => None,
    };
    if let Some(message) = fault {
        return Err(Error::Mocap {
            path: path.to_path_buf(),
            line: (ext == "trc").then_some(1),
            column: None,
            message,
        });
    }
    input.read_all().map_err(io)
}

/// Files from this size on are hashed on a thread of their own while they are parsed.
const HASH_BESIDE_FROM: usize = 1 << 20;

/// The SHA-256 of `bytes` (hex) and `parse()`: for a large file with more than one
/// worker thread (not `--jobs 1`), the hash on a thread of its own beside the parse.
fn hashed_beside<R>(bytes: &[u8], parse: impl FnOnce() -> R) -> (String, R) {
    if bytes.len() < HASH_BESIDE_FROM || rayon::current_num_threads() < 2 {
        return (crate::core::hash::hash_bytes(bytes), parse());
    }
    std::thread::scope(|scope| {
        let hash = scope.spawn(|| crate::core::hash::hash_bytes(bytes));
        let parsed = parse();
        let hash = hash
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (hash, parsed)
    })
}

/// The reader for `ext` (one [`load_with`] takes) on the bytes of `path`.
fn parse_bytes(path: &Path, ext: &str, bytes: &[u8], opts: &LoadOptions) -> Result<Loaded> {
    let mocap_err = |line, column, message| Error::Mocap {
        path: path.to_path_buf(),
        line,
        column,
        message,
    };
    match ext {
        "trc" => {
            let text = String::from_utf8_lossy(bytes);
            let clip = trc::parse(&text).map_err(|e| mocap_err(e.line, e.column, e.message))?;
            Ok(Loaded {
                clip,
                format: Format::Trc,
                frame_labels: None,
                c3d: None,
                ignored_columns: Vec::new(),
                sha256: String::new(),
            })
        }
        "c3d" => {
            let r = c3d::parse_full(bytes).map_err(|e| mocap_err(None, None, e.to_string()))?;
            Ok(Loaded {
                clip: r.clip,
                format: Format::C3d,
                frame_labels: None,
                c3d: Some(r.info),
                ignored_columns: Vec::new(),
                sha256: String::new(),
            })
        }
        "csv" | "tsv" => {
            let text = String::from_utf8_lossy(bytes);
            let mut o = opts.csv.clone();
            if ext == "tsv" && o.separator.is_none() {
                o.separator = Some('\t');
            }
            let r = csv::parse(&text, &o).map_err(|e| mocap_err(e.line, e.column, e.message))?;
            Ok(Loaded {
                clip: r.clip,
                format: Format::Csv,
                frame_labels: r.labels,
                c3d: None,
                ignored_columns: r.ignored_columns,
                sha256: String::new(),
            })
        }
        _ => unreachable!("load_with takes only the extensions read here"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_of_a_large_file_taken_beside_its_parse_is_the_hash_of_its_bytes() {
        let bytes: Vec<u8> = (0..3 * HASH_BESIDE_FROM)
            .map(|k| (k * 7 % 251) as u8)
            .collect();
        let want = crate::core::hash::hash_bytes(&bytes);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (hash, len) = pool.install(|| hashed_beside(&bytes, || bytes.len()));
            assert_eq!(
                (hash.as_str(), len),
                (want.as_str(), bytes.len()),
                "{threads}"
            );
        }
    }

    #[test]
    fn label_runs_name_each_segment_once() {
        let l: Vec<String> = [
            "", "", "neutral", "neutral", "happy", "", "happy", "happy", "",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        assert_eq!(
            label_runs(&l),
            vec![
                ("neutral".to_string(), 2, 3),
                ("happy".to_string(), 4, 4),
                ("happy_2".to_string(), 6, 7)
            ]
        );
        assert!(label_runs(&[]).is_empty());
    }

    #[test]
    fn names_are_made_unique() {
        let mut w = Vec::new();
        let raw = ["A", "", "A", "B", "A_2", "A"].map(String::from).to_vec();
        let out = unique_names(raw, "unlabeled", |m| w.push(m));
        assert_eq!(out, ["A", "unlabeled_2", "A_3", "B", "A_2", "A_4"]);
        assert_eq!(w.len(), 2, "{w:?}");
        let out = unique_names(vec!["X".into(), "X".into()], "u", |_| {});
        assert_eq!(out, ["X", "X_2"]);
    }
}
