//! Live Link Face CSV: a header row, then one row per frame.
//!
//! Two layouts, told by their time columns:
//! - the app's export: `Timecode` (`hh:mm:ss:ff.mmm`, `ff.mmm` a frame number with its
//!   fraction) and `BlendShapeCount`, then the weights;
//! - a decoded Live Link stream: `frame_number`, `sub_frame` (fraction of a frame, may be
//!   absent), `fps_num`, `fps_den`, then the weights.
//!
//! Every other column is a weight, but the angle columns (`HeadYaw`, `HeadPitch`,
//! `HeadRoll`, `LeftEyeYaw` … `RightEyeRoll`; radians, see docs/mocap.md), which come in
//! threes. The 52 ARKit weights must all be there (in any spelling); more columns are kept
//! as weights of those names. Times are the rows' own: a dropped frame is a gap, never
//! filled.

use super::{Angles, Take, TakeFormat, TakeOptions};
use crate::core::arkit::{self, Convention, NAMES as ARKIT_NAMES, canonical};
use crate::io::mocap::{ReadWarning, TextError, text_error as err};

/// The angle columns, three per group: (group, yaw, pitch, roll).
const ANGLES: [[&str; 3]; 3] = [
    ["HeadYaw", "HeadPitch", "HeadRoll"],
    ["LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll"],
    ["RightEyeYaw", "RightEyePitch", "RightEyeRoll"],
];

/// Timecode rates the app's `ff` field may count, for a file whose rate is not given.
const TIMECODE_RATES: [f64; 8] = [24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 100.0, 120.0];

/// A day, seconds: a timecode that goes back by more than half of one crossed midnight.
const DAY_S: f64 = 86_400.0;

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Col {
    Timecode,
    Count,
    Frame,
    SubFrame,
    FpsNum,
    FpsDen,
    /// Angle group (0 head, 1 left eye, 2 right eye) and axis (0 yaw, 1 pitch, 2 roll).
    Angle(usize, usize),
    /// Index among the weights.
    Weight(usize),
}

fn classify(name: &str, weights: &mut usize) -> Col {
    let lower = name.to_ascii_lowercase();
    match lower.as_str() {
        "timecode" => return Col::Timecode,
        "blendshapecount" => return Col::Count,
        "frame_number" => return Col::Frame,
        "sub_frame" => return Col::SubFrame,
        "fps_num" => return Col::FpsNum,
        "fps_den" => return Col::FpsDen,
        _ => {}
    }
    for (g, group) in ANGLES.iter().enumerate() {
        if let Some(a) = group.iter().position(|n| n.eq_ignore_ascii_case(name)) {
            return Col::Angle(g, a);
        }
    }
    *weights += 1;
    Col::Weight(*weights - 1)
}

/// One row's cells, trimmed (a cell may be quoted).
fn cells(line: &str) -> impl Iterator<Item = &str> {
    line.split(',').map(|c| {
        let c = c.trim();
        c.strip_prefix('"')
            .and_then(|c| c.strip_suffix('"'))
            .unwrap_or(c)
    })
}

/// Parses a whole Live Link Face CSV.
pub fn parse(text: &str, opts: &TakeOptions) -> Result<Take, TextError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((hdr, header_line)) = lines.next() else {
        return Err(err(1, None, "empty file: no header row"));
    };
    let mut header: Vec<&str> = cells(header_line).collect();
    // A trailing separator names no column.
    while header.len() > 1 && header.last() == Some(&"") {
        header.pop();
    }
    let mut k = 0usize;
    let cols: Vec<Col> = header.iter().map(|h| classify(h, &mut k)).collect();
    let hline = hdr + 1;
    // Every column named once (case aside): a second `JawOpen` is not a second weight.
    {
        let mut seen: std::collections::HashMap<String, usize> = Default::default();
        for (c, h) in header.iter().enumerate() {
            if h.is_empty() {
                return Err(err(
                    hline,
                    Some(c + 1),
                    format!("column {} has no name", c + 1),
                ));
            }
            if let Some(first) = seen.insert(h.to_ascii_lowercase(), c) {
                return Err(err(
                    hline,
                    Some(c + 1),
                    format!(
                        "column `{h}` appears twice (columns {} and {})",
                        first + 1,
                        c + 1
                    ),
                ));
            }
        }
    }
    let col_of = |want: Col| cols.iter().position(|&c| c == want);
    let format = match (col_of(Col::Timecode), col_of(Col::Frame)) {
        (Some(_), None) => TakeFormat::LiveLinkTimecode,
        (None, Some(_)) => TakeFormat::LiveLinkFrames,
        (Some(_), Some(_)) => {
            return Err(err(
                hline,
                None,
                "both `Timecode` and `frame_number` columns: a take has one clock",
            ));
        }
        (None, None) => {
            return Err(err(
                hline,
                None,
                "no `Timecode` column (the Live Link Face app's export) and no `frame_number` column (a decoded Live Link stream): this is not a Live Link Face CSV",
            ));
        }
    };
    if format == TakeFormat::LiveLinkFrames {
        for (col, name) in [(Col::FpsNum, "fps_num"), (Col::FpsDen, "fps_den")] {
            if col_of(col).is_none() {
                return Err(err(
                    hline,
                    None,
                    format!(
                        "no `{name}` column: a `frame_number` take needs `fps_num` and `fps_den` to give its frames times"
                    ),
                ));
            }
        }
    }
    // The 52 ARKit weights, in any spelling.
    let weight_names: Vec<&str> = header
        .iter()
        .zip(&cols)
        .filter(|(_, c)| matches!(c, Col::Weight(_)))
        .map(|(h, _)| *h)
        .collect();
    let found: std::collections::HashSet<&str> =
        weight_names.iter().filter_map(|w| canonical(w)).collect();
    let missing: Vec<&str> = ARKIT_NAMES
        .iter()
        .copied()
        .filter(|a| !found.contains(a))
        .collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing
            .iter()
            .take(6)
            .map(|m| format!("`{}`", live_link_name(m)))
            .collect();
        return Err(err(
            hline,
            None,
            format!(
                "no {} column{}{}: a Live Link Face take has the 52 ARKit weights",
                shown.join(", "),
                if missing.len() > 6 {
                    format!(" (and {} more)", missing.len() - 6)
                } else {
                    String::new()
                },
                if missing.len() == 1 { "" } else { "s" }
            ),
        ));
    }
    // Angle groups are whole or absent.
    let mut groups = [false; 3];
    for (g, group) in ANGLES.iter().enumerate() {
        let have: Vec<bool> = (0..3).map(|a| col_of(Col::Angle(g, a)).is_some()).collect();
        if have.iter().any(|&h| h) {
            if let Some(a) = have.iter().position(|&h| !h) {
                let present = group[have.iter().position(|&h| h).expect("one is there")];
                return Err(err(
                    hline,
                    None,
                    format!(
                        "no `{}` column beside `{present}`: yaw, pitch and roll come together",
                        group[a]
                    ),
                ));
            }
            groups[g] = true;
        }
    }

    let ncols = header.len();
    let fps_col = col_of(Col::FpsNum).map_or(1, |c| c + 1);
    let mut rows = 0usize;
    let mut weights: Vec<f64> = Vec::new();
    let mut angles: [Vec<Angles>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let mut warnings = Vec::new();
    let mut rate: Option<(f64, usize)> = None; // fps and the line it was first read on
    let mut largest_ff = 0.0f64;
    let mut seconds_crossed = false;
    let mut timecodes: Vec<(f64, f64, usize)> = Vec::new(); // (whole seconds, frames, line)
    let mut frames: Vec<(f64, usize)> = Vec::new(); // (frame + sub frame, line)
    let mut row_w = vec![0.0; k];
    for (l, line) in lines {
        let line_no = l + 1;
        let mut row_a = [[0.0; 3]; 3];
        let (mut frame, mut sub, mut num, mut den) = (0.0, 0.0, 0.0, 0.0);
        let mut tc: Option<(f64, f64)> = None;
        let mut n = 0usize;
        for (c, cell) in cells(line).enumerate() {
            n = c + 1;
            let Some(&col) = cols.get(c) else {
                if cell.is_empty() {
                    continue;
                }
                return Err(err(
                    line_no,
                    Some(c + 1),
                    format!("more cells than the header's {ncols} columns"),
                ));
            };
            let at = |message: String| err(line_no, Some(c + 1), message);
            match col {
                Col::Timecode => tc = Some(timecode(cell).map_err(&at)?),
                Col::Count => {}
                _ => {
                    let v = number(cell).ok_or_else(|| {
                        at(format!(
                            "`{cell}` in column `{}` is not a number",
                            header[c]
                        ))
                    })?;
                    match col {
                        Col::Frame => frame = v,
                        Col::SubFrame => sub = v,
                        Col::FpsNum => num = v,
                        Col::FpsDen => den = v,
                        Col::Angle(g, a) => row_a[g][a] = v,
                        Col::Weight(w) => row_w[w] = v,
                        Col::Timecode | Col::Count => unreachable!("matched above"),
                    }
                }
            }
        }
        if n < ncols {
            return Err(err(
                line_no,
                Some(n + 1),
                format!(
                    "the row ends after {n} of the header's {ncols} columns (no `{}`)",
                    header[n]
                ),
            ));
        }
        match format {
            TakeFormat::LiveLinkTimecode => {
                let (secs, ff) = tc.expect("the timecode column is in every full row");
                largest_ff = largest_ff.max(ff);
                if let Some(&(prev, _, _)) = timecodes.last()
                    && secs != prev
                {
                    seconds_crossed = true;
                }
                timecodes.push((secs, ff, line_no));
            }
            TakeFormat::LiveLinkFrames => {
                let fc = fps_col;
                if !(num > 0.0 && den > 0.0) {
                    return Err(err(
                        line_no,
                        Some(fc),
                        format!("frame rate {num}/{den} is not positive"),
                    ));
                }
                let fps = num / den;
                match rate {
                    None => rate = Some((fps, line_no)),
                    Some((r, first)) if r != fps => {
                        return Err(err(
                            line_no,
                            Some(fc),
                            format!(
                                "frame rate {fps} fps, but {r} fps on line {first}: a take has one rate"
                            ),
                        ));
                    }
                    Some(_) => {}
                }
                frames.push((frame + sub, line_no));
            }
        }
        weights.extend_from_slice(&row_w);
        for g in 0..3 {
            if groups[g] {
                angles[g].push(row_a[g]);
            }
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(err(hline, None, "no frames below the header"));
    }

    // Times: relative to the first row, in frames first (frame numbers are large).
    let time_col = |c: Col| col_of(c).map(|c| c + 1);
    let (times, start_s, rate_hz) = match format {
        TakeFormat::LiveLinkTimecode => {
            let fps = match opts.timecode_rate {
                Some(r) => {
                    if largest_ff >= r {
                        let line = timecodes
                            .iter()
                            .find(|t| t.1 == largest_ff)
                            .map_or(hline, |t| t.2);
                        return Err(err(
                            line,
                            time_col(Col::Timecode),
                            format!(
                                "timecode frame {largest_ff} is not below the timecode rate {r}"
                            ),
                        ));
                    }
                    r
                }
                None => {
                    let Some(r) = TIMECODE_RATES.iter().copied().find(|&r| largest_ff < r) else {
                        return Err(err(
                            hline,
                            time_col(Col::Timecode),
                            format!(
                                "timecode frame {largest_ff} is beyond every common rate: give the take's `timecode_rate`"
                            ),
                        ));
                    };
                    if !seconds_crossed {
                        warnings.push(ReadWarning {
                            line: Some(hline),
                            message: format!(
                                "timecode rate taken as {r} fps from frames that never reach the next second: give the take's `timecode_rate` if it is another"
                            ),
                        });
                    }
                    r
                }
            };
            let (s0, f0, _) = timecodes[0];
            let mut day = 0.0;
            let mut prev_abs = s0 + f0 / fps;
            let mut times = Vec::with_capacity(timecodes.len());
            for &(s, f, line) in &timecodes {
                let mut abs = s + day + f / fps;
                if abs < prev_abs - DAY_S / 2.0 {
                    day += DAY_S;
                    abs += DAY_S;
                }
                let t = (s + day - s0) + (f - f0) / fps;
                if let Some(&last) = times.last()
                    && t <= last
                {
                    return Err(err(
                        line,
                        time_col(Col::Timecode),
                        "the timecode does not increase from the row above: a take's rows are in time order, one per frame".to_string(),
                    ));
                }
                prev_abs = abs;
                times.push(t);
            }
            (times, s0 + f0 / fps, fps)
        }
        TakeFormat::LiveLinkFrames => {
            let (fps, _) = rate.expect("a row was read");
            let f0 = frames[0].0;
            let mut times = Vec::with_capacity(frames.len());
            for &(f, line) in &frames {
                let t = (f - f0) / fps;
                if let Some(&last) = times.last()
                    && !(t > last)
                {
                    return Err(err(
                        line,
                        time_col(Col::Frame),
                        "the frame number does not increase from the row above: a take's rows are in time order, one per frame".to_string(),
                    ));
                }
                times.push(t);
            }
            (times, f0 / fps, fps)
        }
    };
    let [head, left_eye, right_eye] = angles.map(|a| (!a.is_empty()).then_some(a));
    Ok(Take {
        format,
        names: weight_names.iter().map(|s| s.to_string()).collect(),
        times,
        start_s,
        rate_hz,
        weights,
        head,
        left_eye,
        right_eye,
        warnings,
    })
}

/// A finite number, or None.
fn number(cell: &str) -> Option<f64> {
    cell.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// `hh:mm:ss:ff.mmm` (`;` before `ff` too, as drop-frame timecode writes it) → (seconds
/// of the day, frames with their fraction).
fn timecode(cell: &str) -> Result<(f64, f64), String> {
    let bad = || format!("`{cell}` is not a timecode (hh:mm:ss:ff.mmm)");
    let mut parts = cell.split([':', ';']);
    let mut field = |max: u32| -> Result<f64, String> {
        let p = parts.next().ok_or_else(bad)?;
        if p.is_empty() || p.len() > 2 || !p.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        let v: u32 = p.parse().map_err(|_| bad())?;
        if v >= max {
            return Err(bad());
        }
        Ok(f64::from(v))
    };
    let (h, m, s) = (field(24)?, field(60)?, field(60)?);
    let ff = parts.next().ok_or_else(bad)?;
    if parts.next().is_some() {
        return Err(bad());
    }
    let (whole, frac) = ff.split_once('.').unwrap_or((ff, ""));
    let digits = |d: &str| d.bytes().all(|b| b.is_ascii_digit());
    if whole.is_empty() || whole.len() > 3 || !digits(whole) || frac.len() > 9 || !digits(frac) {
        return Err(bad());
    }
    let f: f64 = ff.parse().map_err(|_| bad())?;
    Ok((h * 3600.0 + m * 60.0 + s, f))
}

/// Live Link's spelling of an ARKit name: `eyeBlinkLeft` → `EyeBlinkLeft`.
fn live_link_name(arkit: &str) -> String {
    arkit::spell(arkit, Convention::LiveLink)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(time: &str, angles: bool) -> String {
        let mut h = vec![time.to_string()];
        h.extend(ARKIT_NAMES.iter().map(|n| live_link_name(n)));
        if angles {
            h.extend(ANGLES.iter().flatten().map(|s| s.to_string()));
        }
        h.join(",")
    }

    fn row(time: &str, w: f64, angles: bool) -> String {
        let mut r = vec![time.to_string()];
        r.extend(std::iter::repeat_n(format!("{w}"), 52));
        if angles {
            r.extend(std::iter::repeat_n("0.25".to_string(), 9));
        }
        r.join(",")
    }

    #[test]
    fn timecodes_are_seconds_and_frames() {
        assert_eq!(timecode("01:02:03:04.500").unwrap(), (3723.0, 4.5));
        assert_eq!(timecode("00:00:00:59").unwrap(), (0.0, 59.0));
        for bad in [
            "",
            "1:2:3",
            "00:00:60:00",
            "00:00:00:0a",
            "00:00:00:01:02",
            "24:00:00:00",
        ] {
            assert!(timecode(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_app_layout_reads_with_its_timecode_rate() {
        let text = [
            header("Timecode,BlendShapeCount", true),
            row("10:00:00:58.000,61", 0.5, true),
            row("10:00:00:59.000,61", 0.25, true),
            row("10:00:01:02.500,61", 1.0, true),
        ]
        .join("\n");
        let t = parse(&text, &TakeOptions::default()).unwrap();
        assert_eq!(t.format, TakeFormat::LiveLinkTimecode);
        assert_eq!(t.rate_hz, 60.0);
        assert_eq!(t.names.len(), 52);
        let want = [0.0, 1.0 / 60.0, 4.5 / 60.0];
        for (a, b) in t.times.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        assert_eq!(t.weight(1, 3), 0.25);
        assert_eq!(t.head.as_ref().unwrap()[2], [0.25; 3]);
        assert!(t.warnings.is_empty());
    }

    #[test]
    fn trailing_separators_name_no_column() {
        let text = [
            header("frame_number,fps_num,fps_den", false) + ",",
            row("7,60,1", 0.5, false) + ",",
            row("9,60,1", 0.5, false),
        ]
        .join("\r\n");
        let t = parse(&text, &TakeOptions::default()).unwrap();
        assert_eq!((t.names.len(), t.times[1]), (52, 2.0 / 60.0));
    }

    #[test]
    fn a_timecode_across_midnight_goes_on() {
        let text = [
            header("Timecode,BlendShapeCount", false),
            row("23:59:59:59.000,61", 0.0, false),
            row("00:00:00:00.000,61", 0.0, false),
        ]
        .join("\n");
        let t = parse(
            &text,
            &TakeOptions {
                timecode_rate: Some(60.0),
            },
        )
        .unwrap();
        assert!((t.times[1] - 1.0 / 60.0).abs() < 1e-9, "{:?}", t.times);
    }

    #[test]
    fn a_partial_angle_group_or_a_missing_weight_is_named() {
        let h = header("frame_number,fps_num,fps_den", false) + ",HeadYaw,HeadPitch";
        let e = parse(&(h + "\n1,60,1"), &TakeOptions::default()).unwrap_err();
        assert!(e.message.contains("`HeadRoll`"), "{}", e.message);
        let h = header("frame_number,fps_num,fps_den", false).replace(",JawOpen", "");
        let e = parse(&h, &TakeOptions::default()).unwrap_err();
        assert!(e.message.contains("no `JawOpen` column"), "{}", e.message);
        assert_eq!(e.line, Some(1));
    }
}
