//! C3D reader (the biomechanics binary standard), POINT data only, bounds-checked.
//!
//! Layout read here:
//!
//! ```text
//! block 1 (512 bytes)   header: parameter start block, 0x50 key, point count, analog
//!                       measurements per frame, first/last frame, scale, data start block,
//!                       analog samples per frame, frame rate
//! block P ...           parameter section: 4-byte preamble (byte 3 = processor type), then
//!                       group and parameter records, each with a pointer to the next
//! block D ...           data: per frame, #points × (X, Y, Z, residual word), then the
//!                       frame's analog samples
//! ```
//!
//! Supported variants:
//! - processor types 84 (Intel: little-endian, IEEE floats), 85 (DEC: little-endian
//!   integers, VAX F_floating floats, converted exactly) and 86 (MIPS/SGI: big-endian,
//!   IEEE floats); any other processor byte is an error;
//! - int16 storage (POINT:SCALE > 0: coordinates are `int16 × scale`) and float storage
//!   (POINT:SCALE < 0: coordinates are stored as floats in file units);
//! - the residual word (4th word of each sample): negative marks an invalid sample
//!   (`present = false`); zero (an interpolated or computed sample) and positive are valid.
//!   In float storage the word is a float whose value is the camera mask × 256 + residual
//!   byte; only its sign (and NaN) decides validity, so a residual byte above 127 is valid;
//! - POINT:USED, POINT:LABELS with LABELS2, LABELS3... when more labels are needed,
//!   POINT:UNITS (`mm`, `cm`, `m` and their long spellings; one entry or one per point),
//!   POINT:SCALE, POINT:RATE, POINT:DATA_START and POINT:FRAMES (int16 read as unsigned, or
//!   float), TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two unsigned words each, for
//!   clips longer than 65535 frames);
//! - analog data (ANALOG:USED channels × samples per frame; int16 with int16 points, float
//!   with float points) is skipped, its bytes accounted for;
//! - the header's copies of the point count, scale, rate, data start, analog size and frame
//!   range are fallbacks when a parameter is missing or invalid, and a located warning is
//!   given wherever header and parameters disagree;
//! - a data section shorter than the stated frame count (a truncated file) loads the
//!   frames that are completely present, with a warning; none at all is an error;
//! - empty or duplicate labels are made unique (`unlabeled_7`, `LFHD_2`) with a warning;
//! - a valid sample whose float coordinates are NaN or infinite is reported (one warning
//!   with the count and the first place) and read as missing.
//! - corruption checks: a parameter whose type, dimensions and description do not end
//!   where its record's pointer says is ignored with a warning (its header copy, if any,
//!   is used); a scale outside 1e-12..1e12 or a rate outside 1e-3..1e6 Hz is rejected
//!   (the usual sign of a wrong processor byte); units that make the marker cloud wider
//!   than 100 m or narrower than 1 mm are reported.
//!
//! Not read: events, force plates, analog values, the residual values themselves, camera
//! masks. Every read is bounds-checked; no input can make the reader panic or loop, and it
//! allocates at most a small multiple of the file size.
//!
//! Locations: errors carry the byte offset, the parameter (`GROUP:NAME`) and/or the frame
//! (1-based position in the data section). Warnings put the same location at the start of
//! their message (`ReadWarning::line` is `None`).

use std::collections::{HashMap, HashSet};
use std::fmt;

use super::{MarkerClip, ReadWarning, Units, unique_names};
use crate::core::geom::V3;

/// A C3D read failure, located.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dError {
    /// Byte offset in the file where the problem is, if it is at one place.
    pub offset: Option<u64>,
    /// The parameter involved, as `GROUP:NAME`.
    pub parameter: Option<String>,
    /// 1-based frame (position in the data section).
    pub frame: Option<usize>,
    pub message: String,
}

impl C3dError {
    fn at(offset: u64, message: impl Into<String>) -> C3dError {
        C3dError {
            offset: Some(offset),
            parameter: None,
            frame: None,
            message: message.into(),
        }
    }

    fn param(parameter: &str, offset: Option<u64>, message: impl Into<String>) -> C3dError {
        C3dError {
            offset,
            parameter: Some(parameter.to_string()),
            frame: None,
            message: message.into(),
        }
    }

    /// `POINT:SCALE, frame 3, byte 2048` (the parts that are known), or empty.
    pub fn location(&self) -> String {
        let mut parts = Vec::new();
        if let Some(p) = &self.parameter {
            parts.push(p.clone());
        }
        if let Some(f) = self.frame {
            parts.push(format!("frame {f}"));
        }
        if let Some(o) = self.offset {
            parts.push(format!("byte {o}"));
        }
        parts.join(", ")
    }
}

impl fmt::Display for C3dError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let loc = self.location();
        if loc.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{loc}: {}", self.message)
        }
    }
}

impl std::error::Error for C3dError {}

/// The processor type byte of the parameter section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// 84: little-endian integers, IEEE floats.
    Intel,
    /// 85: little-endian integers, VAX F_floating floats.
    Dec,
    /// 86: big-endian integers and IEEE floats (MIPS/SGI).
    Mips,
}

impl Processor {
    pub fn as_str(self) -> &'static str {
        match self {
            Processor::Intel => "Intel",
            Processor::Dec => "DEC",
            Processor::Mips => "MIPS",
        }
    }
}

/// How point coordinates are stored (the sign of POINT:SCALE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    Int16,
    Float,
}

/// What the file says about itself beyond the clip (for `inspect` and tests).
#[derive(Debug, Clone, PartialEq)]
pub struct C3dInfo {
    pub processor: Processor,
    pub storage: Storage,
    /// POINT:SCALE (negative for float storage).
    pub scale: f64,
    /// Header first frame number (the spec counts from 1; some writers from 0).
    pub first_frame: u16,
    /// Frame count stated by the file (TRIAL, POINT:FRAMES or the header, in that order).
    pub declared_frames: Option<u64>,
    /// Analog channels (ANALOG:USED), 0 when there is no analog data.
    pub analog_channels: usize,
    /// Analog values per 3D frame (channels × samples per frame).
    pub analog_per_frame: usize,
    /// Byte offset of the data section.
    pub data_offset: u64,
    /// Bytes of one frame (points and analog).
    pub frame_bytes: u64,
}

/// A clip and the file's description of itself.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dRead {
    pub clip: MarkerClip,
    pub info: C3dInfo,
}

/// Parses a whole C3D file into a clip.
pub fn parse(bytes: &[u8]) -> Result<MarkerClip, C3dError> {
    parse_full(bytes).map(|r| r.clip)
}

/// Converts the 4 bytes of a DEC (VAX F_floating) float, as stored in the file, exactly.
///
/// VAX F: two little-endian 16-bit words, the first holding sign, 8-bit exponent (bias 128)
/// and the top 7 mantissa bits; the value is `0.1m × 2^(e-128)`, a quarter of the IEEE
/// value of the word-swapped bits. Exponent 0 is zero (sign 0) or a reserved operand
/// (sign 1, read as NaN).
pub fn vax_f32(b: [u8; 4]) -> f64 {
    let w0 = u16::from_le_bytes([b[0], b[1]]) as u32;
    let w1 = u16::from_le_bytes([b[2], b[3]]) as u32;
    let bits = (w0 << 16) | w1;
    let sign = bits >> 31;
    let exp = ((bits >> 23) & 0xff) as i32;
    let man = (bits & 0x7f_ffff) as f64;
    if exp == 0 {
        return if sign == 0 { 0.0 } else { f64::NAN };
    }
    let v = (1.0 + man / 8_388_608.0) * 2f64.powi(exp - 129);
    if sign == 1 { -v } else { v }
}

/// Bounds-checked reads in the file's byte order and float format.
struct Rd<'a> {
    b: &'a [u8],
    proc: Processor,
}

impl<'a> Rd<'a> {
    fn slice(&self, off: u64, n: u64) -> Option<&'a [u8]> {
        let start = usize::try_from(off).ok()?;
        let end = start.checked_add(usize::try_from(n).ok()?)?;
        self.b.get(start..end)
    }
    fn u8(&self, off: u64) -> Option<u8> {
        self.slice(off, 1).map(|s| s[0])
    }
    fn u16(&self, off: u64) -> Option<u16> {
        self.slice(off, 2).map(|s| self.dec_u16([s[0], s[1]]))
    }
    fn f32(&self, off: u64) -> Option<f64> {
        self.slice(off, 4)
            .map(|s| self.dec_f32([s[0], s[1], s[2], s[3]]))
    }
    fn dec_u16(&self, b: [u8; 2]) -> u16 {
        match self.proc {
            Processor::Mips => u16::from_be_bytes(b),
            _ => u16::from_le_bytes(b),
        }
    }
    fn dec_f32(&self, b: [u8; 4]) -> f64 {
        match self.proc {
            Processor::Intel => f32::from_le_bytes(b) as f64,
            Processor::Mips => f32::from_be_bytes(b) as f64,
            Processor::Dec => vax_f32(b),
        }
    }
}

/// One parameter record.
struct Param<'a> {
    group: String,
    name: String,
    /// -1 char, 1 byte, 2 int16, 4 float.
    kind: i8,
    dims: Vec<usize>,
    data: &'a [u8],
    /// Offset of the record in the file.
    offset: u64,
}

impl Param<'_> {
    fn key(&self) -> String {
        format!("{}:{}", self.group, self.name)
    }
    fn kind_name(&self) -> &'static str {
        match self.kind {
            -1 => "char",
            1 => "byte",
            2 => "int16",
            _ => "float",
        }
    }
}

/// The parameter section, parsed.
struct Params<'a> {
    list: Vec<Param<'a>>,
    /// `GROUP:NAME` (as [`Param::key`] gives it) → index in `list`.
    index: HashMap<String, usize>,
}

impl<'a> Params<'a> {
    /// The parameter `group:name`, either in any ASCII case (the file's names are kept in
    /// upper case).
    fn get(&self, group: &str, name: &str) -> Option<&Param<'a>> {
        let key = format!(
            "{}:{}",
            group.to_ascii_uppercase(),
            name.to_ascii_uppercase()
        );
        self.index.get(&key).map(|&k| &self.list[k])
    }
}

/// Most warnings a C3D file gets one by one about its parameter section, and about the
/// rest (labels, scale, rate, samples); the rest of each are counted in one summary (a
/// parameter section of 140,000 bad records is not 140,000 lines).
pub const MAX_WARNINGS: usize = 100;

/// The warnings about one part of a file: the first [`MAX_WARNINGS`], and how many more
/// there were.
struct Warnings {
    about: &'static str,
    listed: Vec<ReadWarning>,
    more: usize,
}

impl Warnings {
    fn new(about: &'static str) -> Self {
        Warnings {
            about,
            listed: Vec::new(),
            more: 0,
        }
    }

    fn push(&mut self, message: String) {
        if self.listed.len() < MAX_WARNINGS {
            self.listed.push(ReadWarning {
                line: None,
                message,
            });
        } else {
            self.more += 1;
        }
    }

    /// The listed warnings, then one that counts the rest.
    fn into_list(mut self) -> Vec<ReadWarning> {
        if self.more > 0 {
            self.listed.push(ReadWarning {
                line: None,
                message: format!(
                    "{} about {} (warned about one by one: the first {MAX_WARNINGS})",
                    crate::core::text::count(self.more, "more warning"),
                    self.about
                ),
            });
        }
        self.listed
    }
}

struct Ctx<'a> {
    rd: Rd<'a>,
    params: Params<'a>,
    warnings: Warnings,
}

impl Ctx<'_> {
    fn warn(&mut self, message: impl Into<String>) {
        self.warnings.push(message.into());
    }

    /// Numbers of a numeric parameter (int16 as signed), or None with a warning when the
    /// parameter exists but is not numeric or is empty.
    fn numbers(&mut self, group: &str, name: &str, unsigned: bool) -> Option<Vec<f64>> {
        let p = self.params.get(group, name)?;
        let (key, offset) = (p.key(), p.offset);
        let vals: Vec<f64> = match p.kind {
            1 => p.data.iter().map(|&b| b as f64).collect(),
            2 => p
                .data
                .chunks_exact(2)
                .map(|c| {
                    let u = self.rd.dec_u16([c[0], c[1]]);
                    if unsigned { u as f64 } else { u as i16 as f64 }
                })
                .collect(),
            4 => p
                .data
                .chunks_exact(4)
                .map(|c| self.rd.dec_f32([c[0], c[1], c[2], c[3]]))
                .collect(),
            _ => {
                let kind = p.kind_name();
                self.warn(format!(
                    "{key}, byte {offset}: is {kind}, expected a number; ignored"
                ));
                return None;
            }
        };
        if vals.is_empty() {
            self.warn(format!("{key}, byte {offset}: has no value; ignored"));
            return None;
        }
        Some(vals)
    }

    /// A non-negative integer parameter (int16 read as unsigned; an integral float is
    /// accepted, as some writers store counts as floats).
    fn count(&mut self, group: &str, name: &str) -> Option<u64> {
        let v = self.numbers(group, name, true)?[0];
        if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64 {
            Some(v as u64)
        } else {
            self.warn(format!("{group}:{name}: value {v} is not a count; ignored"));
            None
        }
    }

    fn float(&mut self, group: &str, name: &str) -> Option<f64> {
        self.numbers(group, name, false).map(|v| v[0])
    }

    /// Strings of a char parameter: dims `[len, n...]`, each trimmed of spaces and NULs.
    fn strings(&mut self, group: &str, name: &str) -> Option<Vec<String>> {
        let p = self.params.get(group, name)?;
        if p.kind != -1 {
            let (key, offset, kind) = (p.key(), p.offset, p.kind_name());
            self.warn(format!(
                "{key}, byte {offset}: is {kind}, expected char; ignored"
            ));
            return None;
        }
        let len = match p.dims.first() {
            None => p.data.len(),
            Some(&l) => l,
        };
        let clean = |s: &[u8]| {
            String::from_utf8_lossy(s)
                .trim_matches(|c: char| c == ' ' || c == '\0')
                .to_string()
        };
        if len == 0 {
            // Zero-width strings: no text (and the count may be any product of dims).
            return Some(Vec::new());
        }
        Some(p.data.chunks(len).map(clean).collect())
    }
}

/// Parses a whole C3D file: the clip and what the file says about itself.
pub fn parse_full(bytes: &[u8]) -> Result<C3dRead, C3dError> {
    let len = bytes.len() as u64;
    let (proc, param_block, pstart) = preamble(bytes)?;
    let param_blocks = bytes[pstart as usize + 2] as u64;
    let rd = Rd { b: bytes, proc };
    let mut param_warnings = Warnings::new("the parameter section");
    let params = parse_params(&rd, pstart, param_blocks, &mut param_warnings);
    let mut cx = Ctx {
        rd,
        params,
        warnings: Warnings::new("the points"),
    };
    let h = Header::read(&cx.rd);
    let points = cx.point_count(&h)?;
    let hint = format!(
        "decoded as {} floats; is the processor type byte at byte {} right?",
        proc.as_str(),
        pstart + 3
    );
    let scale = cx.scale(&h, &hint)?;
    let storage = if scale < 0.0 {
        Storage::Float
    } else {
        Storage::Int16
    };
    let elem: u64 = match storage {
        Storage::Int16 => 2,
        Storage::Float => 4,
    };
    let rate_hz = cx.rate(&h, &hint)?;
    let (analog_channels, analog_per_frame) = cx.analog(&h, rate_hz);
    let data_block = cx.data_block(&h, param_block, len)?;
    let data_offset = (data_block - 1) * 512;
    let counts = cx.frame_counts(&h);

    // What the data section holds.
    let frame_bytes = points
        .checked_mul(4 * elem)
        .and_then(|p| p.checked_add(analog_per_frame.checked_mul(elem)?))
        .ok_or_else(|| C3dError::at(2, "frame size overflows"))?;
    let data_len = len - data_offset;
    let layout = DataLayout {
        points,
        storage,
        elem,
        scale,
        analog_per_frame,
        data_offset,
        data_len,
        frame_bytes,
    };
    let frames = cx.frames(&counts, &layout)?;

    let names = labels(&mut cx, points as usize);
    let units = units(&mut cx);
    let (positions, present) = cx.samples(&layout, frames, &names)?;
    if let Some(m) = super::implausible_extent(&positions, &present, units) {
        cx.warn(format!("POINT:UNITS: {m}"));
    }
    let info = C3dInfo {
        processor: proc,
        storage,
        scale,
        first_frame: h.first,
        declared_frames: counts.declared,
        analog_channels: analog_channels as usize,
        analog_per_frame: analog_per_frame as usize,
        data_offset,
        frame_bytes,
    };
    Ok(C3dRead {
        clip: MarkerClip {
            names,
            rate_hz,
            units,
            positions,
            present,
            warnings: [param_warnings.into_list(), cx.warnings.into_list()].concat(),
        },
        info,
    })
}

/// Checks what the first bytes of a file say (the key at byte 1), so that a file that is
/// not C3D is refused before the rest of it is read. `head` is the file's start, at
/// least 2 bytes of it; the same check [`parse_full`] makes first.
pub fn check_head(head: &[u8]) -> Result<(), C3dError> {
    match head.get(1) {
        Some(&k) if k != 0x50 => Err(C3dError::at(
            1,
            format!("not a C3D file: byte 1 is 0x{k:02x}, expected the key 0x50"),
        )),
        _ => Ok(()),
    }
}

/// Checks the size, key and parameter-section pointer, and reads the processor type:
/// `(processor, parameter start block, parameter section byte offset)`.
fn preamble(bytes: &[u8]) -> Result<(Processor, u64, u64), C3dError> {
    let len = bytes.len() as u64;
    if len < 512 {
        return Err(C3dError::at(
            0,
            format!("too short for a C3D file ({len} bytes; the header alone has 512)"),
        ));
    }
    check_head(bytes)?;
    let param_block = bytes[0] as u64;
    if param_block < 2 {
        return Err(C3dError::at(
            0,
            format!(
                "parameter section start block is {param_block}: it must come after the header (block 2 or later)"
            ),
        ));
    }
    let pstart = (param_block - 1) * 512;
    if pstart + 4 > len {
        return Err(C3dError::at(
            0,
            format!(
                "parameter section starts at block {param_block} (byte {pstart}), past the end of the {len}-byte file"
            ),
        ));
    }
    let proc_byte = bytes[pstart as usize + 3];
    let proc = match proc_byte {
        84 => Processor::Intel,
        85 => Processor::Dec,
        86 => Processor::Mips,
        other => {
            return Err(C3dError::at(
                pstart + 3,
                format!("unknown processor type {other} (expected 84 Intel, 85 DEC or 86 MIPS)"),
            ));
        }
    };
    Ok((proc, param_block, pstart))
}

/// The header's copies of what the parameters say: fallbacks, and checked against them.
struct Header {
    points: u64,
    analog: u64,
    first: u16,
    last: u16,
    scale: f64,
    data_start: u64,
    analog_spf: u64,
    rate: f64,
}

impl Header {
    /// Reads the header words (all present: the file has at least 512 bytes).
    fn read(rd: &Rd) -> Header {
        let hword = |word: u64| rd.u16(2 * (word - 1)).unwrap_or(0);
        Header {
            points: hword(2) as u64,
            analog: hword(3) as u64,
            first: hword(4),
            last: hword(5),
            scale: rd.f32(12).unwrap_or(f64::NAN),
            data_start: hword(9) as u64,
            analog_spf: hword(10) as u64,
            rate: rd.f32(20).unwrap_or(f64::NAN),
        }
    }
}

/// The frame counts the file states, and which one is used.
struct FrameCounts {
    /// From the header's first and last frame.
    header: Option<u64>,
    /// POINT:FRAMES.
    point: Option<u64>,
    /// From TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD.
    trial: Option<u64>,
    /// The one used: TRIAL, POINT:FRAMES, header, in that order.
    declared: Option<u64>,
    /// What states `declared`, for messages.
    declared_by: &'static str,
}

/// How the data section is laid out.
struct DataLayout {
    points: u64,
    storage: Storage,
    /// Bytes per stored number.
    elem: u64,
    scale: f64,
    analog_per_frame: u64,
    data_offset: u64,
    data_len: u64,
    frame_bytes: u64,
}

impl Ctx<'_> {
    /// The point count: POINT:USED, else the header's; fails on 0.
    fn point_count(&mut self, h: &Header) -> Result<u64, C3dError> {
        let h_points = h.points;
        let points = match self.count("POINT", "USED") {
            Some(n) => {
                if n != h_points {
                    self.warn(format!(
                        "header (byte 2): point count {h_points} disagrees with POINT:USED {n}; using POINT:USED"
                    ));
                }
                n
            }
            None => {
                self.warn(format!(
                    "POINT:USED: missing or unusable; using the header's point count {h_points}"
                ));
                h_points
            }
        };
        if points == 0 {
            return Err(C3dError::param(
                "POINT:USED",
                None,
                "the file has no 3D points (count 0)",
            ));
        }
        Ok(points)
    }

    /// The scale (its sign picks the storage): POINT:SCALE, else the header's; fails when
    /// neither is plausible.
    fn scale(&mut self, h: &Header, hint: &str) -> Result<f64, C3dError> {
        let h_scale = h.scale;
        let p_scale = self.float("POINT", "SCALE");
        // Bounds far outside any real file: a value beyond them is a wrong processor type or a
        // corrupt word (a DEC file read as Intel has a rate near 1e-41).
        let usable = |s: f64| s.is_finite() && (1e-12..=1e12).contains(&s.abs());
        match p_scale {
            Some(s) if usable(s) => {
                if usable(h_scale) && h_scale != s {
                    self.warn(format!(
                        "header (byte 12): scale {h_scale} disagrees with POINT:SCALE {s}; using POINT:SCALE"
                    ));
                }
                Ok(s)
            }
            other => {
                if let Some(s) = other {
                    self.warn(format!("POINT:SCALE: {s} is not a plausible scale"));
                } else {
                    self.warn("POINT:SCALE: missing");
                }
                if usable(h_scale) {
                    self.warn(format!(
                        "header (byte 12): using the header's scale {h_scale}"
                    ));
                    Ok(h_scale)
                } else {
                    Err(C3dError::param(
                        "POINT:SCALE",
                        Some(12),
                        format!(
                            "no plausible scale (POINT:SCALE {}, header {h_scale}; {hint}): cannot tell int16 from float storage",
                            other
                                .map(|s| s.to_string())
                                .unwrap_or_else(|| "missing".into())
                        ),
                    ))
                }
            }
        }
    }

    /// The frame rate: POINT:RATE, else the header's; fails when neither is plausible.
    fn rate(&mut self, h: &Header, hint: &str) -> Result<f64, C3dError> {
        let h_rate = h.rate;
        let rate_ok = |r: f64| (1e-3..=1e6).contains(&r);
        let p_rate = self.float("POINT", "RATE");
        match p_rate {
            Some(r) if rate_ok(r) => {
                if rate_ok(h_rate) && h_rate != r {
                    self.warn(format!(
                        "header (byte 20): frame rate {h_rate} disagrees with POINT:RATE {r}; using POINT:RATE"
                    ));
                }
                Ok(r)
            }
            other => {
                match other {
                    Some(r) => self.warn(format!(
                        "POINT:RATE: {r} Hz is not a plausible rate (1e-3 to 1e6 Hz)"
                    )),
                    None => self.warn("POINT:RATE: missing"),
                }
                if rate_ok(h_rate) {
                    self.warn(format!(
                        "header (byte 20): using the header's frame rate {h_rate}"
                    ));
                    Ok(h_rate)
                } else {
                    Err(C3dError::param(
                        "POINT:RATE",
                        Some(20),
                        format!(
                            "no plausible frame rate (POINT:RATE {}, header {h_rate}; {hint})",
                            p_rate
                                .map(|r| r.to_string())
                                .unwrap_or_else(|| "missing".into())
                        ),
                    ))
                }
            }
        }
    }

    /// `(analog channels, analog values per frame)`, from ANALOG:USED and ANALOG:RATE or
    /// the header's samples per frame, else the header's count.
    fn analog(&mut self, h: &Header, rate_hz: f64) -> (u64, u64) {
        let (h_analog, h_analog_spf) = (h.analog, h.analog_spf);
        let analog_channels = self.count("ANALOG", "USED");
        let analog_rate = self.float("ANALOG", "RATE");
        let spf_from_rate = analog_rate.and_then(|ar| {
            let q = ar / rate_hz;
            (ar.is_finite() && q >= 0.0 && (q - q.round()).abs() < 1e-6 && q <= 65535.0)
                .then(|| q.round() as u64)
        });
        let analog_per_frame = match analog_channels {
            Some(0) => {
                if h_analog != 0 {
                    self.warn(format!(
                        "header (byte 4): {h_analog} analog values per frame, but ANALOG:USED is 0; using 0"
                    ));
                }
                0
            }
            Some(ch) => {
                let spf = spf_from_rate.or((h_analog_spf > 0).then_some(h_analog_spf));
                match spf {
                    Some(spf) => {
                        let n = ch * spf;
                        if n != h_analog {
                            self.warn(format!(
                                "header (byte 4): {h_analog} analog values per frame disagrees with ANALOG:USED {ch} × {spf} samples per frame; using {n}"
                            ));
                        }
                        n
                    }
                    None => {
                        if !h_analog.is_multiple_of(ch) {
                            self.warn(format!(
                                "header (byte 4): {h_analog} analog values per frame is not a multiple of ANALOG:USED {ch}"
                            ));
                        }
                        h_analog
                    }
                }
            }
            None => h_analog,
        };
        let analog_channels =
            analog_channels.unwrap_or_else(|| h_analog.checked_div(h_analog_spf).unwrap_or(0));
        (analog_channels, analog_per_frame)
    }

    /// The data start block: POINT:DATA_START, else the header's; fails when neither lies
    /// after the parameters and inside the file.
    fn data_block(&mut self, h: &Header, param_block: u64, len: u64) -> Result<u64, C3dError> {
        let h_data_start = h.data_start;
        let block_ok = |b: u64| b > param_block && (b - 1) * 512 < len;
        match self.count("POINT", "DATA_START") {
            Some(b) if block_ok(b) => {
                if b != h_data_start {
                    self.warn(format!(
                        "header (byte 16): data start block {h_data_start} disagrees with POINT:DATA_START {b}; using POINT:DATA_START"
                    ));
                }
                Ok(b)
            }
            other => {
                if let Some(b) = other {
                    self.warn(format!(
                        "POINT:DATA_START: block {b} is not a valid data block (the parameters start at block {param_block}); using the header's {h_data_start}"
                    ));
                }
                if block_ok(h_data_start) {
                    Ok(h_data_start)
                } else {
                    Err(C3dError::at(
                        16,
                        format!(
                            "data start block {h_data_start} is invalid: it must be after the parameter section (block {param_block}) and inside the {len}-byte file"
                        ),
                    ))
                }
            }
        }
    }

    /// The stated frame counts (TRIAL, POINT:FRAMES, header) and the one used, warning
    /// where the header disagrees.
    fn frame_counts(&mut self, h: &Header) -> FrameCounts {
        let (h_first, h_last) = (h.first, h.last);
        let header_frames = if h_last >= h_first {
            Some(h_last as u64 - h_first as u64 + 1)
        } else {
            self.warn(format!(
                "header (byte 6): last frame {h_last} is before first frame {h_first}"
            ));
            None
        };
        let field32 = |cx: &mut Ctx, name: &str| -> Option<u64> {
            let v = cx.numbers("TRIAL", name, true)?;
            if v.len() < 2 {
                return None;
            }
            Some(v[0] as u64 + 65536 * v[1] as u64)
        };
        let trial = match (
            field32(self, "ACTUAL_START_FIELD"),
            field32(self, "ACTUAL_END_FIELD"),
        ) {
            (Some(s), Some(e)) if e >= s => Some(e - s + 1),
            (Some(s), Some(e)) => {
                self.warn(format!(
                    "TRIAL:ACTUAL_END_FIELD {e} is before ACTUAL_START_FIELD {s}; ignored"
                ));
                None
            }
            _ => None,
        };
        let point_frames = self.count("POINT", "FRAMES");
        let (declared, declared_by) = if let Some(t) = trial.filter(|&t| t > 0) {
            (Some(t), "TRIAL:ACTUAL_START/END_FIELD")
        } else if let Some(p) = point_frames.filter(|&p| p > 0) {
            (Some(p), "POINT:FRAMES")
        } else if let Some(h) = header_frames {
            (Some(h), "the header")
        } else {
            (None, "")
        };
        if let (Some(d), Some(h)) = (declared, header_frames) {
            // The header's 16-bit frame numbers cannot state more than 65535 frames.
            if d != h && !(d > 65535 && declared_by.starts_with("TRIAL")) {
                self.warn(format!(
                    "header (byte 6): frames {h_first}..{h_last} ({h} frames) disagree with {declared_by} {d}; using {d}"
                ));
            }
        }
        FrameCounts {
            header: header_frames,
            point: point_frames,
            trial,
            declared,
            declared_by,
        }
    }

    /// The frames to read: the stated count, or the complete frames present when fewer
    /// (a truncated file, with a warning) or none is stated; fails when that is 0.
    fn frames(&mut self, counts: &FrameCounts, l: &DataLayout) -> Result<u64, C3dError> {
        let (data_offset, data_len, frame_bytes) = (l.data_offset, l.data_len, l.frame_bytes);
        let (points, analog_per_frame) = (l.points, l.analog_per_frame);
        let declared_by = counts.declared_by;
        let avail = data_len / frame_bytes;
        let frames = match counts.declared {
            Some(d) if d <= avail => d,
            Some(d) => {
                if avail == 0 {
                    return Err(C3dError::at(
                        data_offset,
                        format!(
                            "{declared_by} says {d} frames, but the data section holds {data_len} bytes and one frame takes {frame_bytes} ({points} points, {analog_per_frame} analog values, {}): not one complete frame",
                            storage_name(l.storage)
                        ),
                    ));
                }
                let partial = data_len % frame_bytes;
                let plus = if partial > 0 {
                    format!(" and {partial} bytes of an incomplete one")
                } else {
                    String::new()
                };
                let mut sources: Vec<&str> = Vec::new();
                if counts.header == Some(d) {
                    sources.push("header");
                }
                if counts.point == Some(d) {
                    sources.push("POINT:FRAMES");
                }
                if counts.trial == Some(d) {
                    sources.push("TRIAL");
                }
                let who = match sources.as_slice() {
                    [one] => format!("{one} says"),
                    many => format!("{} say", many.join(" and ")),
                };
                self.warn(format!(
                    "data (byte {data_offset}): {who} {d} frames, the file holds {avail}{plus} (truncated?); reading {avail}"
                ));
                avail
            }
            None => {
                if avail == 0 {
                    return Err(C3dError::at(
                        data_offset,
                        "the frame count is not stated and the data section holds no complete frame",
                    ));
                }
                self.warn(format!(
                    "data (byte {data_offset}): the frame count is not stated; reading the {avail} complete frames present"
                ));
                avail
            }
        };
        if frames == 0 {
            return Err(C3dError::at(data_offset, "the file holds 0 frames"));
        }
        Ok(frames)
    }

    /// Reads the samples of `frames` frames: positions and presence (a negative residual
    /// word is missing; NaN or infinite coordinates are too, with one warning).
    fn samples(
        &mut self,
        l: &DataLayout,
        frames: u64,
        names: &[String],
    ) -> Result<(Vec<V3>, Vec<bool>), C3dError> {
        let (points, elem, scale) = (l.points, l.elem, l.scale);
        let m = points as usize;
        let n = frames as usize * m;
        let mut positions = Vec::with_capacity(n);
        let mut present = Vec::with_capacity(n);
        let mut nonfinite = 0usize;
        let mut first_nonfinite = None;
        let rd = &self.rd;
        for f in 0..frames {
            let base = l.data_offset + f * l.frame_bytes;
            let row = rd.slice(base, points * 4 * elem).ok_or(C3dError {
                offset: Some(base),
                parameter: None,
                frame: Some(f as usize + 1),
                message: "frame is past the end of the file".into(),
            })?;
            for (k, s) in row.chunks_exact((4 * elem) as usize).enumerate() {
                let (p, valid) = match l.storage {
                    Storage::Int16 => {
                        let w = |i: usize| rd.dec_u16([s[2 * i], s[2 * i + 1]]) as i16;
                        (
                            [
                                w(0) as f64 * scale,
                                w(1) as f64 * scale,
                                w(2) as f64 * scale,
                            ],
                            w(3) >= 0,
                        )
                    }
                    Storage::Float => {
                        let w = |i: usize| {
                            rd.dec_f32([s[4 * i], s[4 * i + 1], s[4 * i + 2], s[4 * i + 3]])
                        };
                        ([w(0), w(1), w(2)], w(3) >= 0.0)
                    }
                };
                if valid && !p.iter().all(|x| x.is_finite()) {
                    nonfinite += 1;
                    first_nonfinite.get_or_insert((f + 1, k));
                    positions.push([0.0; 3]);
                    present.push(false);
                } else {
                    positions.push(if valid { p } else { [0.0; 3] });
                    present.push(valid);
                }
            }
        }
        if let Some((f, k)) = first_nonfinite {
            self.warn(format!(
                "data: {nonfinite} valid samples have NaN or infinite coordinates, read as missing (first: frame {f}, point `{}`)",
                names[k]
            ));
        }
        Ok((positions, present))
    }
}

fn storage_name(s: Storage) -> &'static str {
    match s {
        Storage::Int16 => "int16",
        Storage::Float => "float",
    }
}

/// Reads the group and parameter records. Navigation follows each record's pointer to
/// the next, which must move forward, so the walk ends; a record cut by the end of the
/// section or file ends it with a warning.
fn parse_params<'a>(rd: &Rd<'a>, pstart: u64, blocks: u64, warnings: &mut Warnings) -> Params<'a> {
    let len = rd.b.len() as u64;
    let end = if blocks > 0 {
        (pstart + 512 * blocks).min(len)
    } else {
        len
    };
    let mut groups: Vec<(i8, String)> = Vec::new();
    let mut raw: Vec<(i8, Param<'a>)> = Vec::new();
    let mut pos = pstart + 4;
    let mut warn = |m: String| warnings.push(m);
    loop {
        if pos + 2 > end {
            break;
        }
        let name_len = rd.u8(pos).unwrap_or(0) as i8;
        let gid = rd.u8(pos + 1).unwrap_or(0) as i8;
        if name_len == 0 || gid == 0 {
            break;
        }
        let nl = name_len.unsigned_abs() as u64;
        let cut = |what: &str| {
            format!(
                "parameter section (byte {pos}): a record is cut off by the end of the section ({what}); the rest is ignored"
            )
        };
        let Some(name_bytes) = rd.slice(pos + 2, nl).filter(|_| pos + 2 + nl + 2 <= end) else {
            warn(cut("name"));
            break;
        };
        let name = String::from_utf8_lossy(name_bytes)
            .trim()
            .to_ascii_uppercase();
        let off_pos = pos + 2 + nl;
        let next = rd.u16(off_pos).unwrap_or(0) as u64;
        let next_pos = if next == 0 {
            None
        } else {
            Some(off_pos + next)
        };
        if gid < 0 {
            // Group -128 would be id 128, which no parameter (ids 1 to 127) can name.
            match gid.checked_neg() {
                Some(g) => groups.push((g, name)),
                None => warn(format!(
                    "parameter section (byte {pos}): group `{name}` has id -128, which no parameter can belong to; ignored"
                )),
            }
        } else {
            // Parameter: type, dims, data. `Err((true, _))` skips this record, `Err((false,
            // _))` ends the section (the record is cut off).
            let body = (|| -> Result<Param<'a>, (bool, String)> {
                let cut = |what: &str| (false, what.to_string());
                let kind = rd.u8(off_pos + 2).ok_or_else(|| cut("type"))? as i8;
                let ndims = rd.u8(off_pos + 3).ok_or_else(|| cut("dimensions"))? as u64;
                if off_pos + 4 + ndims > end {
                    return Err(cut("dimensions"));
                }
                let dims_bytes = rd
                    .slice(off_pos + 4, ndims)
                    .ok_or_else(|| cut("dimensions"))?;
                let dims: Vec<usize> = dims_bytes.iter().map(|&d| d as usize).collect();
                let esize: u64 = match kind {
                    -1 | 1 => 1,
                    2 => 2,
                    4 => 4,
                    _ => {
                        return Err((
                            true,
                            format!("has an unknown type {kind} (expected -1, 1, 2 or 4)"),
                        ));
                    }
                };
                let size = dims
                    .iter()
                    .try_fold(esize, |a, &d| a.checked_mul(d as u64))
                    .ok_or_else(|| cut("size"))?;
                let dpos = off_pos + 4 + ndims;
                if dpos.checked_add(size).is_none_or(|e| e > end) {
                    return Err(cut(&format!("data of {size} bytes")));
                }
                let data = rd.slice(dpos, size).ok_or_else(|| cut("data"))?;
                // The pointer to the next record must land right after the description:
                // a record whose sizes disagree with it is corrupt.
                if let Some(np) = next_pos {
                    let desc = rd.u8(dpos + size).unwrap_or(0) as u64;
                    let rec_end = dpos + size + 1 + desc;
                    if rec_end != np {
                        return Err((
                            true,
                            format!(
                                "(type {kind}, dimensions {dims:?}) ends at byte {rec_end}, but its pointer gives {np}: corrupt"
                            ),
                        ));
                    }
                }
                Ok(Param {
                    group: String::new(),
                    name: name.clone(),
                    kind,
                    dims,
                    data,
                    offset: pos,
                })
            })();
            match body {
                Ok(p) => raw.push((gid, p)),
                Err((true, what)) => warn(format!(
                    "parameter section (byte {pos}): parameter `{name}` {what}; ignored"
                )),
                Err((false, what)) => {
                    warn(cut(&what));
                    break;
                }
            }
        }
        match next_pos {
            Some(np) => pos = np,
            None => break,
        }
    }
    // The first group of each id counts.
    let mut group_names: HashMap<i8, String> = HashMap::new();
    for (g, name) in groups {
        group_names.entry(g).or_insert(name);
    }
    let mut list = Vec::with_capacity(raw.len());
    let mut index = HashMap::with_capacity(raw.len());
    for (gid, mut p) in raw {
        match group_names.get(&gid) {
            Some(gname) => p.group = gname.clone(),
            None => {
                warn(format!(
                    "parameter section (byte {}): parameter `{}` belongs to group {gid}, which is not defined; ignored",
                    p.offset, p.name
                ));
                continue;
            }
        }
        if index.contains_key(&p.key()) {
            warn(format!(
                "{}, byte {}: defined twice; the first definition is used",
                p.key(),
                p.offset
            ));
            continue;
        }
        index.insert(p.key(), list.len());
        list.push(p);
    }
    Params { list, index }
}

/// POINT:LABELS, LABELS2, ... up to `m` names, unique and non-empty.
fn labels(cx: &mut Ctx, m: usize) -> Vec<String> {
    let mut raw: Vec<String> = Vec::with_capacity(m);
    for k in 1.. {
        if raw.len() >= m {
            break;
        }
        let name = if k == 1 {
            "LABELS".to_string()
        } else {
            format!("LABELS{k}")
        };
        match cx.strings("POINT", &name) {
            Some(v) => raw.extend(v),
            None => break,
        }
    }
    if raw.len() < m {
        cx.warn(format!(
            "POINT:LABELS: {} labels for {m} points; the others are named `unlabeled_<n>`",
            raw.len()
        ));
    }
    raw.truncate(m);
    raw.resize(m, String::new());
    unique_names(raw, "unlabeled", |msg| {
        cx.warn(format!("POINT:LABELS: {msg}"))
    })
}

fn units(cx: &mut Ctx) -> Option<Units> {
    let Some(v) = cx.strings("POINT", "UNITS") else {
        cx.warn("POINT:UNITS: missing; units unknown");
        return None;
    };
    let mut distinct: Vec<String> = Vec::new();
    let mut seen = HashSet::new();
    for s in v {
        if !s.is_empty() && seen.insert(s.clone()) {
            distinct.push(s);
        }
    }
    match distinct.as_slice() {
        [] => {
            cx.warn("POINT:UNITS: empty; units unknown");
            None
        }
        [one] => match Units::parse(one) {
            Some(u) => Some(u),
            None => {
                cx.warn(format!(
                    "POINT:UNITS: `{one}` is not mm, cm or m; units unknown"
                ));
                None
            }
        },
        many => {
            cx.warn(format!(
                "POINT:UNITS: several units ({}); units unknown",
                many.join(", ")
            ));
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// IEEE f32 → VAX F bytes (for values whose quadruple is a normal f32).
    fn to_vax(v: f32) -> [u8; 4] {
        if v == 0.0 {
            return [0; 4];
        }
        let bits = (v * 4.0).to_bits();
        let w0 = (bits >> 16) as u16;
        let w1 = bits as u16;
        let a = w0.to_le_bytes();
        let b = w1.to_le_bytes();
        [a[0], a[1], b[0], b[1]]
    }

    #[test]
    fn vax_floats_convert_exactly() {
        // Bytes from read_NOTworking2.c3d's header: rate 25 and scale 0.1449.
        assert_eq!(vax_f32([0xc8, 0x42, 0x00, 0x00]), 25.0);
        assert!((vax_f32([0x14, 0x3f, 0xbe, 0x60]) - 0.144_900_29).abs() < 1e-8);
        assert_eq!(vax_f32([0x80, 0x40, 0, 0]), 1.0);
        assert_eq!(vax_f32([0x80, 0xc0, 0, 0]), -1.0);
        assert_eq!(vax_f32([0, 0, 0, 0]), 0.0);
        assert!(vax_f32([0, 0x80, 0, 0]).is_nan(), "reserved operand");
        // Exponent 255 is an ordinary (large) VAX number, not inf.
        assert!(vax_f32([0xff, 0x7f, 0xff, 0xff]).is_finite());
        for v in [1.5f32, -1234.5678, 1e-30, 3.0e37, 0.1449, -7.866_142] {
            assert_eq!(vax_f32(to_vax(v)), v as f64, "{v}");
        }
    }

    #[test]
    fn short_and_foreign_files_are_errors() {
        assert!(parse(&[]).unwrap_err().message.contains("too short"));
        let mut b = vec![0u8; 1024];
        b[0] = 2;
        assert!(parse(&b).unwrap_err().message.contains("not a C3D"));
        b[1] = 0x50;
        b[512 + 3] = 99;
        let e = parse(&b).unwrap_err();
        assert_eq!(e.offset, Some(515));
        assert!(e.message.contains("processor type 99"), "{e}");
    }
}
