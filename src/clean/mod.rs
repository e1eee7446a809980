//! Cleaning a clip: pick its frames and markers, convert units to metres and axes to glTF
//! (+Y up), fill gaps, choose the neutral frame, remove rigid head motion against stable
//! markers, and optionally smooth jitter.
//!
//! Output positions are metres, glTF axes (+Y up, right-handed), stabilized so the skull
//! stays where it is in the neutral frame.
//!
//! Gap filling, in order:
//! 1. gaps of at most `max_interpolate` frames with recorded samples on both sides: cubic
//!    Hermite interpolation in time (Catmull-Rom tangents from the neighbouring samples);
//! 2. longer gaps, and gaps at the start or end of the file: from a rigid group of the 4
//!    markers nearest to the missing one in the neutral pose that are recorded in that frame
//!    (the seed paper's method): the group's rigid motion from the neutral frame carries the
//!    marker's neutral position along;
//! 3. what neither can fill is handled by `unfillable`: `fail` (an error naming the marker
//!    and frames), `hold` (the nearest recorded sample of that marker), or `drop` (the frame
//!    is left out of the clip). Never silently.

mod error;

pub use error::CleanError;

use crate::core::geom::{self, V3};
use crate::io::mocap::{MarkerClip, Units};

use rayon::prelude::*;

/// Up axis of a capture.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum UpAxis {
    Y,
    Z,
}

/// Which frame is the rest pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeutralSpec {
    /// A row of the file.
    Frame(usize),
    /// The low-motion frame nearest to the median pose of all low-motion frames.
    Auto,
    /// As `Auto`, among the rows `[first, last]` only (a clip that holds the neutral pose).
    Within(usize, usize),
}

/// How gaps longer than `max_interpolate` (or at the ends of the file) are filled.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum LongGaps {
    /// From the rigid motion of the 4 nearest recorded markers.
    Rigid,
    /// Not filled: handled as `unfillable`.
    None,
}

/// What happens to samples no method can fill.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Unfillable {
    /// Stop with an error naming the marker and frames.
    Fail,
    /// Use the marker's nearest recorded sample in time.
    Hold,
    /// Leave the frame out of the clip (its time is kept by the others).
    Drop,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapOptions {
    /// Longest gap filled by interpolation, frames.
    pub max_interpolate: usize,
    pub long: LongGaps,
    pub unfillable: Unfillable,
}

impl Default for GapOptions {
    fn default() -> Self {
        Self {
            max_interpolate: 30,
            long: LongGaps::Rigid,
            unfillable: Unfillable::Fail,
        }
    }
}

/// One Euro filter (Casiez et al. 2012): a low-pass whose cutoff rises with speed, so
/// slow jitter is removed and fast motion is not delayed.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(deny_unknown_fields)]
pub struct OneEuro {
    /// Cutoff at rest, Hz.
    #[serde(default = "default_min_cutoff")]
    pub min_cutoff_hz: f64,
    /// Cutoff increase per m/s of marker speed, Hz·s/m.
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Cutoff of the speed estimate, Hz.
    #[serde(default = "default_d_cutoff")]
    pub d_cutoff_hz: f64,
}

fn default_min_cutoff() -> f64 {
    2.0
}
fn default_beta() -> f64 {
    10.0
}
fn default_d_cutoff() -> f64 {
    1.0
}

/// What to clean and how.
#[derive(Debug, Clone, PartialEq)]
pub struct CleanOptions<'a> {
    /// Markers to keep, in this order.
    pub markers: &'a [String],
    /// Stable markers for head stabilization (empty: none).
    pub stable_markers: &'a [String],
    /// Inclusive row range (default all rows).
    pub frames: Option<(usize, usize)>,
    pub neutral: NeutralSpec,
    /// Units to use when the file does not state them.
    pub units: Option<Units>,
    pub up_axis: UpAxis,
    pub gaps: GapOptions,
    /// Jitter smoothing after stabilization (off when `None`).
    pub smoothing: Option<OneEuro>,
}

/// A cleaned clip: positions in metres, glTF axes, head motion removed.
#[derive(Debug, Clone, PartialEq)]
pub struct CleanClip {
    pub names: Vec<String>,
    pub rate_hz: f64,
    /// File row of the first frame of the range.
    pub first_frame: usize,
    /// File row of each kept frame (ascending; `drop` can leave holes).
    pub rows: Vec<usize>,
    /// Neutral positions: #M.
    pub neutral: Vec<V3>,
    /// Positions: #T frames × #M markers.
    pub frames: Vec<Vec<V3>>,
    /// The head motion stabilization removed, per kept frame: the rigid map from the
    /// stabilized (neutral-pose) skull to where the stable markers were in that frame
    /// (metres, glTF axes). Empty without stable markers.
    pub head: Vec<geom::Similarity>,
    pub report: CleanReport,
}

/// What cleaning did, for the report.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct CleanReport {
    pub units: String,
    pub units_from: String,
    pub frames: usize,
    pub first_frame: usize,
    pub neutral_frame: usize,
    /// `recipe` or `auto`.
    pub neutral_from: String,
    /// Samples filled by interpolation in time.
    pub interpolated_samples: usize,
    /// Samples filled from a rigid group of neighbours.
    pub rigid_filled_samples: usize,
    /// Samples given the nearest recorded value (`unfillable: hold`).
    pub held_samples: usize,
    /// Frames left out (`unfillable: drop`).
    pub dropped_frames: usize,
    /// Longest gap met in the clip's markers, frames.
    pub longest_gap: usize,
    /// Head stabilization: RMS residual of the rigid fit of the stable markers, mm.
    pub stabilization_rms_mm_max: f64,
    pub stabilization_rms_mm_mean: f64,
    /// Frame with the largest stabilization residual.
    pub stabilization_worst_frame: Option<usize>,
    /// The residual of every kept frame, mm (empty without stabilization).
    pub stabilization_rms_mm: Vec<f64>,
    pub smoothed: bool,
    pub warnings: Vec<String>,
}

/// Converts a point from capture axes to glTF axes. Z-up captures are rotated -90 degrees
/// about X: (x, y, z) → (x, z, -y), which keeps the frame right-handed.
pub fn to_gltf_axes(p: V3, up: UpAxis) -> V3 {
    match up {
        UpAxis::Y => p,
        UpAxis::Z => [p[0], p[2], -p[1]],
    }
}

/// Cleans `clip`. Errors are plain messages; the caller adds the clip and file.
pub fn clean(clip: &MarkerClip, opts: &CleanOptions) -> Result<CleanClip, CleanError> {
    let total = clip.frame_count();
    let (first, last) = check_frames(total, opts)?;
    let (units, mut report) = units(clip, opts)?;
    report.first_frame = first;
    let (cols, mut data) = marker_data(clip, opts, units)?;
    interpolate_short_gaps(
        &mut data,
        first,
        last,
        opts.gaps.max_interpolate,
        &mut report,
    );
    let neutral_row = neutral_row(&data, opts.neutral, &mut report)?;
    let neutral: Vec<V3> = (0..cols.len())
        .map(|k| {
            data[neutral_row][k].ok_or_else(|| CleanError::MissingInNeutral {
                marker: opts.markers[k].clone(),
                frame: neutral_row,
            })
        })
        .collect::<Result<_, _>>()?;
    if opts.gaps.long == LongGaps::Rigid {
        fill_long_gaps(&mut data, &neutral, first, last, &mut report);
    }
    let to_m = units.to_m();
    let (rows, mut frames) =
        kept_frames(clip, opts, &cols, to_m, &data, (first, last), &mut report)?;
    fill_warnings(&mut report);
    let head = if opts.stable_markers.is_empty() {
        Vec::new()
    } else {
        stabilize(opts, &neutral, &rows, &mut frames, &mut report)?
    };
    if let Some(filter) = opts.smoothing {
        one_euro(&mut frames, clip.rate_hz, &filter);
        report.smoothed = true;
    }
    Ok(CleanClip {
        names: opts.markers.to_vec(),
        rate_hz: clip.rate_hz,
        first_frame: first,
        rows,
        neutral,
        frames,
        head,
        report,
    })
}

/// The clip's inclusive row range; fails when it or the neutral frame is outside the
/// file, or the range has fewer than 2 frames.
fn check_frames(total: usize, opts: &CleanOptions) -> Result<(usize, usize), CleanError> {
    let (first, last) = opts.frames.unwrap_or((0, total.saturating_sub(1)));
    if last >= total {
        return Err(CleanError::FramesOutside { first, last, total });
    }
    if last < first + 1 {
        return Err(CleanError::TooFewFrames { first, last });
    }
    if let NeutralSpec::Frame(n) | NeutralSpec::Within(_, n) = opts.neutral
        && n >= total
    {
        return Err(CleanError::NeutralOutside { frame: n, total });
    }
    Ok((first, last))
}

/// The units (the file's, else the recipe's) and a report that says which; a recipe
/// that disagrees with the file is a warning.
fn units(clip: &MarkerClip, opts: &CleanOptions) -> Result<(Units, CleanReport), CleanError> {
    let (units, units_from) = match (clip.units, opts.units) {
        (Some(u), _) => (u, "file"),
        (None, Some(u)) => (u, "recipe"),
        (None, None) => {
            return Err(CleanError::NoUnits);
        }
    };
    let mut report = CleanReport {
        units: units.as_str().into(),
        units_from: units_from.into(),
        ..Default::default()
    };
    if let (Some(file_units), Some(recipe_units)) = (clip.units, opts.units)
        && file_units != recipe_units
    {
        report.warnings.push(format!(
            "the recipe says units {}, the file says {}: using the file's",
            recipe_units.as_str(),
            file_units.as_str()
        ));
    }
    Ok((units, report))
}

/// Samples of the needed markers: rows × markers, `None` where missing.
type MarkerData = Vec<Vec<Option<V3>>>;

/// Sample `c` of file row `f` in metres and glTF axes.
fn sample(clip: &MarkerClip, c: usize, f: usize, to_m: f64, up: UpAxis) -> V3 {
    to_gltf_axes(
        geom::scale(clip.positions[f * clip.names.len() + c], to_m),
        up,
    )
}

/// The file columns of the needed markers, and their samples for the whole file (rows ×
/// markers, `None` where missing) in metres and glTF axes.
fn marker_data(
    clip: &MarkerClip,
    opts: &CleanOptions,
    units: Units,
) -> Result<(Vec<usize>, MarkerData), CleanError> {
    let mut cols = Vec::with_capacity(opts.markers.len());
    for name in opts.markers {
        cols.push(
            clip.marker_index(name)
                .ok_or_else(|| CleanError::NotInFile {
                    marker: name.clone(),
                    file_markers: clip.names.clone(),
                })?,
        );
    }
    let m_file = clip.names.len();
    let to_m = units.to_m();
    let data = (0..clip.frame_count())
        .map(|f| {
            cols.iter()
                .map(|&c| {
                    clip.present[f * m_file + c].then(|| sample(clip, c, f, to_m, opts.up_axis))
                })
                .collect()
        })
        .collect();
    Ok((cols, data))
}

/// Step 1: fills interior gaps up to `max_interpolate` frames by cubic Hermite in time,
/// and records the longest gap met in rows `first..=last`.
fn interpolate_short_gaps(
    data: &mut [Vec<Option<V3>>],
    first: usize,
    last: usize,
    max_interpolate: usize,
    report: &mut CleanReport,
) {
    let total = data.len();
    let m = data.first().map_or(0, Vec::len);
    for k in 0..m {
        let mut f = 0;
        while f < total {
            if data[f][k].is_some() {
                f += 1;
                continue;
            }
            let a = f;
            while f < total && data[f][k].is_none() {
                f += 1;
            }
            let b = f; // missing rows a..b
            let len = b - a;
            let overlaps = a <= last && b > first;
            if overlaps {
                report.longest_gap = report.longest_gap.max(len);
            }
            if a == 0 || b == total || len > max_interpolate {
                continue;
            }
            let p0 = data[a - 1][k].expect("recorded before the gap");
            let p1 = data[b][k].expect("recorded after the gap");
            let span = (len + 1) as f64;
            // Catmull-Rom tangents (per frame), one-sided where a neighbour is missing.
            let before = if a >= 2 { data[a - 2][k] } else { None };
            let after = data.get(b + 1).and_then(|r| r[k]);
            let m0 = before.map_or(geom::scale(geom::sub(p1, p0), 1.0 / span), |q| {
                geom::scale(geom::sub(p0, q), 1.0)
            });
            let m1 = after.map_or(geom::scale(geom::sub(p1, p0), 1.0 / span), |q| {
                geom::scale(geom::sub(q, p1), 1.0)
            });
            for (g, row) in data.iter_mut().enumerate().take(b).skip(a) {
                let t = (g - a + 1) as f64 / span;
                let (t2, t3) = (t * t, t * t * t);
                let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
                let h10 = t3 - 2.0 * t2 + t;
                let h01 = -2.0 * t3 + 3.0 * t2;
                let h11 = t3 - t2;
                let mut p = geom::add(geom::scale(p0, h00), geom::scale(p1, h01));
                p = geom::add(p, geom::scale(m0, h10 * span));
                p = geom::add(p, geom::scale(m1, h11 * span));
                row[k] = Some(p);
                if g >= first && g <= last {
                    report.interpolated_samples += 1;
                }
            }
        }
    }
}

/// The neutral row: the recipe's, or the stillest complete frame (of the file, or of the
/// neutral clip's rows); the report says which.
fn neutral_row(
    data: &[Vec<Option<V3>>],
    spec: NeutralSpec,
    report: &mut CleanReport,
) -> Result<usize, CleanError> {
    let neutral_row = match spec {
        NeutralSpec::Frame(n) => {
            report.neutral_from = "recipe".into();
            n
        }
        NeutralSpec::Auto => {
            report.neutral_from = "auto".into();
            auto_neutral(data).ok_or(CleanError::NoNeutral)?
        }
        NeutralSpec::Within(a, b) => {
            report.neutral_from = format!("auto within rows {a}..={b}");
            a + auto_neutral(&data[a..=b])
                .ok_or(CleanError::NoNeutralWithin { first: a, last: b })?
        }
    };
    report.neutral_frame = neutral_row;
    Ok(neutral_row)
}

/// Step 2: long gaps (and gaps at the ends of the file) in the clip's range: the rigid
/// motion of the nearest recorded neighbours, corrected by a linear blend of its offsets
/// from the recorded samples at both ends of the gap, so the fill joins them continuously.
fn fill_long_gaps(
    data: &mut [Vec<Option<V3>>],
    neutral: &[V3],
    first: usize,
    last: usize,
    report: &mut CleanReport,
) {
    let total = data.len();
    for k in 0..neutral.len() {
        let mut f = first;
        while f <= last {
            if data[f][k].is_some() {
                f += 1;
                continue;
            }
            let mut a = f;
            while a > 0 && data[a - 1][k].is_none() {
                a -= 1;
            }
            let mut b = f;
            while b < total && data[b][k].is_none() {
                b += 1;
            }
            // Missing rows a..b; fill those in the range.
            let offset_at = |row: usize| -> Option<V3> {
                let actual = data[row][k]?;
                Some(geom::sub(actual, rigid_fill(&data[row], neutral, k)?))
            };
            let off_a = if a > 0 { offset_at(a - 1) } else { None };
            let off_b = if b < total { offset_at(b) } else { None };
            let fills: Vec<(usize, Option<V3>)> = (f..b.min(last + 1))
                .map(|g| {
                    let t = (g + 1 - a) as f64 / (b - a + 1) as f64;
                    let off = match (off_a, off_b) {
                        (Some(x), Some(y)) => geom::add(geom::scale(x, 1.0 - t), geom::scale(y, t)),
                        (Some(x), None) => x,
                        (None, Some(y)) => y,
                        (None, None) => [0.0; 3],
                    };
                    (
                        g,
                        rigid_fill(&data[g], neutral, k).map(|p| geom::add(p, off)),
                    )
                })
                .collect();
            for (g, p) in fills {
                if let Some(p) = p {
                    data[g][k] = Some(p);
                    report.rigid_filled_samples += 1;
                }
            }
            f = b.max(f + 1);
        }
    }
}

/// Step 3: the rows `first..=last` kept and their complete frames, after applying
/// `unfillable` to what is still missing; fails on samples left unfilled (`fail`) or
/// fewer than 2 frames left.
fn kept_frames(
    clip: &MarkerClip,
    opts: &CleanOptions,
    cols: &[usize],
    to_m: f64,
    data: &[Vec<Option<V3>>],
    (first, last): (usize, usize),
    report: &mut CleanReport,
) -> Result<(Vec<usize>, Vec<Vec<V3>>), CleanError> {
    let mut rows = Vec::with_capacity(last - first + 1);
    let mut frames = Vec::with_capacity(last - first + 1);
    let mut unfilled: Vec<(usize, usize)> = Vec::new(); // (marker, row)
    for f in first..=last {
        let mut row = data[f].clone();
        let mut keep = true;
        for k in 0..cols.len() {
            if row[k].is_some() {
                continue;
            }
            match opts.gaps.unfillable {
                Unfillable::Fail => unfilled.push((k, f)),
                Unfillable::Hold => {
                    row[k] = nearest_recorded(clip, cols[k], f)
                        .map(|g| sample(clip, cols[k], g, to_m, opts.up_axis));
                    report.held_samples += 1;
                    if row[k].is_none() {
                        return Err(CleanError::NeverRecorded {
                            marker: opts.markers[k].clone(),
                        });
                    }
                }
                Unfillable::Drop => keep = false,
            }
        }
        if !unfilled.is_empty() {
            continue;
        }
        if keep {
            rows.push(f);
            frames.push(
                row.into_iter()
                    .map(|p| p.expect("filled or dropped"))
                    .collect::<Vec<V3>>(),
            );
        } else {
            report.dropped_frames += 1;
        }
    }
    if let Some(&(k, f0)) = unfilled.first() {
        let name = &opts.markers[k];
        let rows_of_k: Vec<usize> = unfilled.iter().filter(|u| u.0 == k).map(|u| u.1).collect();
        return Err(CleanError::Unfillable {
            marker: name.clone(),
            frames: rows_of_k.len(),
            from: f0,
            to: *rows_of_k.last().expect("non-empty"),
            max_interpolate: opts.gaps.max_interpolate,
        });
    }
    if frames.len() < 2 {
        return Err(CleanError::TooFewLeft {
            frames: frames.len(),
        });
    }
    report.frames = frames.len();
    Ok((rows, frames))
}

/// Warns about the samples filled and the frames dropped, if any.
fn fill_warnings(report: &mut CleanReport) {
    let filled = report.interpolated_samples + report.rigid_filled_samples + report.held_samples;
    if filled > 0 {
        report.warnings.push(format!(
            "filled {filled} missing samples ({} interpolated, {} from rigid neighbours, {} held; longest gap {} frames)",
            report.interpolated_samples, report.rigid_filled_samples, report.held_samples, report.longest_gap
        ));
    }
    if report.dropped_frames > 0 {
        report.warnings.push(format!(
            "dropped {} frames with unfillable samples",
            report.dropped_frames
        ));
    }
}

/// Head stabilization: fits the stable markers of each frame rigidly to the neutral frame
/// and applies the fit, reporting the residuals; returns the head motion removed.
fn stabilize(
    opts: &CleanOptions,
    neutral: &[V3],
    rows: &[usize],
    frames: &mut [Vec<V3>],
    report: &mut CleanReport,
) -> Result<Vec<geom::Similarity>, CleanError> {
    let mut head = Vec::new();
    let idx: Vec<usize> = opts
        .stable_markers
        .iter()
        .map(|s| {
            opts.markers
                .iter()
                .position(|n| n == s)
                .ok_or_else(|| CleanError::StableNotKept { marker: s.clone() })
        })
        .collect::<Result<_, _>>()?;
    let target: Vec<V3> = idx.iter().map(|&k| neutral[k]).collect();
    // The fits are independent: computed in parallel, used in frame order (the first
    // failing frame is the error).
    let fits: Vec<Result<(geom::Similarity, f64), CleanError>> = frames
        .par_iter()
        .zip(rows)
        .map(|(frame, &row)| {
            let from: Vec<V3> = idx.iter().map(|&k| frame[k]).collect();
            let fit = geom::fit_transform(&from, &target, false)
                .map_err(|source| CleanError::Stabilization { row, source })?;
            let rms_mm = fit.rms_residual(&from, &target) * 1e3;
            Ok((fit, rms_mm))
        })
        .collect();
    let mut sum = 0.0;
    for ((frame, &row), fit) in frames.iter_mut().zip(rows).zip(fits) {
        let (fit, rms_mm) = fit?;
        sum += rms_mm;
        report.stabilization_rms_mm.push(rms_mm);
        if rms_mm > report.stabilization_rms_mm_max || report.stabilization_worst_frame.is_none() {
            report.stabilization_rms_mm_max = rms_mm;
            report.stabilization_worst_frame = Some(row);
        }
        for p in frame.iter_mut() {
            *p = fit.apply(*p);
        }
        head.push(fit.inverse());
    }
    report.stabilization_rms_mm_mean = sum / frames.len() as f64;
    let mut sorted = report.stabilization_rms_mm.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    if report.stabilization_rms_mm_max > 1.0 && report.stabilization_rms_mm_max > 3.0 * median {
        report.warnings.push(format!(
            "stable markers fit worst at frame {} ({:.2} mm RMS against a median of {:.2} mm): a `stable` marker may have slid",
            report.stabilization_worst_frame.expect("set with max"),
            report.stabilization_rms_mm_max,
            median
        ));
    }
    Ok(head)
}

/// Fills marker `k` of one frame from the 4 markers nearest to it in the neutral pose that
/// are recorded in that frame (at least 3 needed): their rigid motion carries `k` along.
fn rigid_fill(frame: &[Option<V3>], neutral: &[V3], k: usize) -> Option<V3> {
    let mut near: Vec<(f64, usize)> = (0..neutral.len())
        .filter(|&j| j != k && frame[j].is_some())
        .map(|j| (geom::dist(neutral[j], neutral[k]), j))
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    near.truncate(4);
    if near.len() < 3 {
        return None;
    }
    let from: Vec<V3> = near.iter().map(|&(_, j)| neutral[j]).collect();
    let to: Vec<V3> = near
        .iter()
        .map(|&(_, j)| frame[j].expect("filtered"))
        .collect();
    let fit = geom::fit_transform(&from, &to, false).ok()?;
    Some(fit.apply(neutral[k]))
}

/// Row of the recorded sample of column `col` nearest to `row` (earlier wins a tie).
fn nearest_recorded(clip: &MarkerClip, col: usize, row: usize) -> Option<usize> {
    let m = clip.names.len();
    let total = clip.frame_count();
    (0..total)
        .filter(|&g| clip.present[g * m + col])
        .min_by_key(|&g| (g.abs_diff(row), g))
}

/// The frame nearest to the median pose among the low-motion frames (speed at or below
/// the 25th percentile), using only frames where every marker is present. Positions are
/// taken relative to each frame's centroid, so head translation does not count as motion.
pub(crate) fn auto_neutral(data: &[Vec<Option<V3>>]) -> Option<usize> {
    let complete: Vec<usize> = (0..data.len())
        .filter(|&f| data[f].iter().all(Option::is_some))
        .collect();
    if complete.is_empty() {
        return None;
    }
    let centred = |f: usize| -> Vec<V3> {
        let p: Vec<V3> = data[f].iter().map(|x| x.expect("complete")).collect();
        let c = geom::centroid(&p);
        p.iter().map(|&q| geom::sub(q, c)).collect()
    };
    let speed = |f: usize| -> f64 {
        let (a, b) = (f.saturating_sub(1), (f + 1).min(data.len() - 1));
        if a == b || !data[a].iter().all(Option::is_some) || !data[b].iter().all(Option::is_some) {
            return f64::INFINITY;
        }
        let (pa, pb) = (centred(a), centred(b));
        pa.iter()
            .zip(&pb)
            .map(|(&x, &y)| geom::dist(x, y))
            .sum::<f64>()
            / pa.len() as f64
    };
    let speeds: Vec<(f64, usize)> = complete.iter().map(|&f| (speed(f), f)).collect();
    let mut sorted: Vec<f64> = speeds
        .iter()
        .map(|s| s.0)
        .filter(|s| s.is_finite())
        .collect();
    if sorted.is_empty() {
        return complete.first().copied();
    }
    sorted.sort_by(f64::total_cmp);
    let threshold = sorted[(sorted.len() - 1) / 4];
    let calm: Vec<usize> = speeds
        .iter()
        .filter(|s| s.0 <= threshold)
        .map(|s| s.1)
        .collect();
    let poses: Vec<Vec<V3>> = calm.iter().map(|&f| centred(f)).collect();
    let m = poses[0].len();
    let median: Vec<V3> = (0..m)
        .map(|k| {
            let mut out = [0.0; 3];
            for (c, o) in out.iter_mut().enumerate() {
                let mut v: Vec<f64> = poses.iter().map(|p| p[k][c]).collect();
                v.sort_by(f64::total_cmp);
                *o = v[v.len() / 2];
            }
            out
        })
        .collect();
    calm.iter()
        .zip(&poses)
        .map(|(&f, p)| {
            (
                p.iter()
                    .zip(&median)
                    .map(|(&a, &b)| geom::dot(geom::sub(a, b), geom::sub(a, b)))
                    .sum::<f64>(),
                f,
            )
        })
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map(|x| x.1)
}

/// One Euro filter over each marker coordinate, in frame order.
fn one_euro(frames: &mut [Vec<V3>], rate_hz: f64, f: &OneEuro) {
    let te = 1.0 / rate_hz;
    let alpha = |cutoff: f64| {
        let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff);
        1.0 / (1.0 + tau / te)
    };
    let m = frames.first().map_or(0, Vec::len);
    for k in 0..m {
        let mut x_hat = frames[0][k];
        let mut dx_hat = [0.0; 3];
        for frame in frames.iter_mut().skip(1) {
            let x = frame[k];
            let dx = geom::scale(geom::sub(x, x_hat), rate_hz);
            let ad = alpha(f.d_cutoff_hz);
            dx_hat = geom::add(geom::scale(dx, ad), geom::scale(dx_hat, 1.0 - ad));
            let cutoff = f.min_cutoff_hz + f.beta * geom::norm(dx_hat);
            let a = alpha(cutoff);
            x_hat = geom::add(geom::scale(x, a), geom::scale(x_hat, 1.0 - a));
            frame[k] = x_hat;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clip of 4 markers on a rigid square that rotates and translates, plus one marker
    /// on the square's plane that moves with it; `present` filtered by `drop`.
    fn rigid_clip(frames: usize, drop: impl Fn(usize, usize) -> bool) -> MarkerClip {
        let base = [
            [0.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [0.0, 10.0, 0.0],
            [10.0, 10.0, 2.0],
            [5.0, 5.0, 1.0],
        ];
        let mut positions = Vec::new();
        let mut present = Vec::new();
        for f in 0..frames {
            let a = 0.02 * f as f64;
            for (k, b) in base.iter().enumerate() {
                let p = [
                    a.cos() * b[0] - a.sin() * b[1] + f as f64,
                    a.sin() * b[0] + a.cos() * b[1],
                    b[2] + 0.1 * f as f64,
                ];
                positions.push(p);
                present.push(!drop(f, k));
            }
        }
        MarkerClip {
            names: ["a", "b", "c", "d", "e"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            rate_hz: 100.0,
            units: Some(Units::Mm),
            positions,
            present,
            warnings: vec![],
        }
    }

    fn opts<'a>(names: &'a [String], gaps: GapOptions) -> CleanOptions<'a> {
        CleanOptions {
            markers: names,
            stable_markers: &[],
            frames: None,
            neutral: NeutralSpec::Frame(0),
            units: None,
            up_axis: UpAxis::Y,
            gaps,
            smoothing: None,
        }
    }

    #[test]
    fn short_gaps_interpolate_and_long_gaps_use_the_rigid_group() {
        let names: Vec<String> = ["a", "b", "c", "d", "e"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let truth = rigid_clip(100, |_, _| false);
        // e misses 5 frames (interpolated) and 50 frames (rigid); d misses the last 3 (rigid).
        let clip = rigid_clip(100, |f, k| {
            (k == 4 && ((10..15).contains(&f) || (30..80).contains(&f))) || (k == 3 && f >= 97)
        });
        let c = clean(&clip, &opts(&names, GapOptions::default())).unwrap();
        assert_eq!(c.report.interpolated_samples, 5);
        assert_eq!(c.report.rigid_filled_samples, 53);
        for f in 0..100 {
            for k in 0..5 {
                let want = geom::scale(truth.positions[f * 5 + k], 1e-3);
                let e = geom::dist(c.frames[f][k], want);
                // Rigid fills are exact for rigid motion; the cubic fill of this path (1 mm and
                // 0.02 rad per frame) is within 10 um over its 5 frames.
                let tol = if k == 4 && (10..15).contains(&f) {
                    1e-5
                } else {
                    1e-9
                };
                assert!(e < tol, "frame {f} marker {k}: off by {e} m");
            }
        }
    }

    #[test]
    fn unfillable_samples_fail_hold_or_drop() {
        let names: Vec<String> = ["a", "b", "c", "d", "e"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        // Frames 40..50: three markers missing, so no rigid group of 3 is left.
        let clip = rigid_clip(100, |f, k| (40..50).contains(&f) && k >= 2);
        let strict = GapOptions {
            max_interpolate: 5,
            long: LongGaps::Rigid,
            unfillable: Unfillable::Fail,
        };
        let e = clean(&clip, &opts(&names, strict)).unwrap_err();
        assert!(
            matches!(&e, CleanError::Unfillable { marker, from: 40, to: 49, .. } if marker == "c"),
            "{e:?}"
        );
        let text = e.to_string();
        assert!(
            text.contains("marker `c`") && text.contains("row 40 to 49"),
            "{text}"
        );
        let drop = GapOptions {
            unfillable: Unfillable::Drop,
            ..strict
        };
        let c = clean(&clip, &opts(&names, drop)).unwrap();
        assert_eq!(c.report.dropped_frames, 10);
        assert_eq!(c.rows.len(), 90);
        assert!(!c.rows.contains(&45));
        let hold = GapOptions {
            unfillable: Unfillable::Hold,
            ..strict
        };
        let c = clean(&clip, &opts(&names, hold)).unwrap();
        assert_eq!(c.report.held_samples, 30);
        assert_eq!(
            c.frames[44][2], c.frames[39][2],
            "held at the nearest recorded sample (row 39)"
        );
    }

    #[test]
    fn auto_neutral_picks_a_still_frame() {
        let names: Vec<String> = ["a", "b", "c", "d", "e"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut clip = rigid_clip(60, |_, _| false);
        // Marker e wiggles except in frames 20..30, where the face is at rest.
        for f in 0..60 {
            if !(20..30).contains(&f) {
                clip.positions[f * 5 + 4][2] += 3.0 * ((f as f64) * 0.7).sin();
            }
        }
        let o = CleanOptions {
            neutral: NeutralSpec::Auto,
            ..opts(&names, GapOptions::default())
        };
        let c = clean(&clip, &o).unwrap();
        assert!(
            (20..30).contains(&c.report.neutral_frame),
            "picked {}",
            c.report.neutral_frame
        );
        assert_eq!(c.report.neutral_from, "auto");
    }

    #[test]
    fn one_euro_removes_jitter_of_a_still_marker() {
        let mut frames: Vec<Vec<V3>> = (0..200)
            .map(|f| vec![[if f % 2 == 0 { 1e-4 } else { -1e-4 }, 0.0, 0.0]])
            .collect();
        one_euro(
            &mut frames,
            60.0,
            &OneEuro {
                min_cutoff_hz: 1.0,
                beta: 0.0,
                d_cutoff_hz: 1.0,
            },
        );
        let late = frames[150..]
            .iter()
            .map(|f| f[0][0].abs())
            .fold(0.0, f64::max);
        assert!(late < 2e-5, "jitter left: {late}");
    }
}
