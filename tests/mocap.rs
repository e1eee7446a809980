//! The mocap readers: C3D and CSV on the real samples in ../shared/data (skipped, with a
//! note, when absent) and on files written here (a small C3D writer for every processor
//! and storage format), plus corrupted, truncated and mutated inputs that must give an
//! error or a warning, never a panic or a hang.

use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::{Duration, Instant};

use facebake::io::mocap::c3d::{self, Processor, Storage};
use facebake::io::mocap::csv::{self, CsvOptions};
use facebake::io::mocap::{self, LoadOptions, MarkerClip, Units};

use crate::util::{noise, shared_data, temp_dir};

// ---------------------------------------------------------------------------------------
// A minimal C3D writer (the spec's layout), for round trips and corruptions.

#[derive(Clone)]
struct C3dSpec {
    /// 84 Intel, 85 DEC, 86 MIPS.
    proc: u8,
    /// POINT:SCALE; negative for float storage.
    scale: f32,
    rate: f32,
    labels: Vec<String>,
    /// Per frame, per point: coordinates and the residual word (as a float; written as
    /// int16 in int16 storage).
    frames: Vec<Vec<([f32; 3], f32)>>,
    analog_channels: u16,
    analog_spf: u16,
    units: Option<String>,
    /// Header first/last frame (default 1..=#frames).
    header_range: Option<(u16, u16)>,
    /// POINT:FRAMES (default #frames, saturated at 65535).
    point_frames: Option<u16>,
    /// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD.
    trial: Option<(u32, u32)>,
    /// Header data start block (default: right after the parameters).
    header_data_start: Option<u16>,
    /// POINT:DATA_START (default: the same block).
    param_data_start: Option<u16>,
    /// Header and POINT:USED point count (default #labels).
    used: Option<u16>,
    /// Pad the file to whole blocks.
    pad: bool,
}

/// A parameter record: group id, name, type, dims, data.
type Record = (i8, String, i8, Vec<u8>, Vec<u8>);

impl C3dSpec {
    fn new(proc: u8, scale: f32, points: usize, frames: usize) -> C3dSpec {
        let labels = (0..points).map(|k| format!("M{k:03}")).collect();
        let frames = (0..frames)
            .map(|f| {
                (0..points)
                    .map(|k| {
                        // A face-sized cloud (about 300 × 200 mm) with a few mm of motion.
                        let t = f as f32 * 0.1;
                        let p = [
                            100.0 + 40.0 * (k % 8) as f32 + 5.0 * t.sin(),
                            -50.0 + 30.0 * (k / 8 % 8) as f32 + 3.0 * (0.7 * t).cos(),
                            1000.0 - 20.0 * (k % 5) as f32 + 2.0 * (1.3 * t).sin(),
                        ];
                        (p, 3.0)
                    })
                    .collect()
            })
            .collect();
        C3dSpec {
            proc,
            scale,
            rate: 120.0,
            labels,
            frames,
            analog_channels: 0,
            analog_spf: 0,
            units: Some("mm".into()),
            header_range: None,
            point_frames: None,
            trial: None,
            header_data_start: None,
            param_data_start: None,
            used: None,
            pad: true,
        }
    }

    fn u16b(&self, v: u16) -> [u8; 2] {
        if self.proc == 86 {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    }

    fn f32b(&self, v: f32) -> [u8; 4] {
        match self.proc {
            86 => v.to_be_bytes(),
            85 => {
                if v == 0.0 {
                    return [0; 4];
                }
                // VAX F: the IEEE bits of 4v with the 16-bit words swapped.
                let bits = (v * 4.0).to_bits();
                let a = ((bits >> 16) as u16).to_le_bytes();
                let b = (bits as u16).to_le_bytes();
                [a[0], a[1], b[0], b[1]]
            }
            _ => v.to_le_bytes(),
        }
    }

    fn write(&self) -> Vec<u8> {
        let points = self.labels.len();
        let nframes = self.frames.len();
        let used = self.used.unwrap_or(points as u16);
        // Parameter records: (group id, name, type, dims, data).
        let mut recs: Vec<Record> = Vec::new();
        let int = |v: u16| self.u16b(v).to_vec();
        let flt = |v: f32| self.f32b(v).to_vec();
        recs.push((1, "USED".into(), 2, vec![], int(used)));
        recs.push((1, "SCALE".into(), 4, vec![], flt(self.scale)));
        recs.push((1, "RATE".into(), 4, vec![], flt(self.rate)));
        let pf = self.point_frames.unwrap_or(nframes.min(65535) as u16);
        recs.push((1, "FRAMES".into(), 2, vec![], int(pf)));
        for (i, chunk) in self.labels.chunks(255).enumerate() {
            let width = chunk.iter().map(|l| l.len()).max().unwrap_or(0).max(1);
            let mut data = Vec::new();
            for l in chunk {
                let mut b = l.as_bytes().to_vec();
                b.resize(width, b' ');
                data.extend(b);
            }
            let name = if i == 0 {
                "LABELS".to_string()
            } else {
                format!("LABELS{}", i + 1)
            };
            recs.push((1, name, -1, vec![width as u8, chunk.len() as u8], data));
        }
        if let Some(u) = &self.units {
            recs.push((
                1,
                "UNITS".into(),
                -1,
                vec![u.len() as u8],
                u.as_bytes().to_vec(),
            ));
        }
        recs.push((2, "USED".into(), 2, vec![], int(self.analog_channels)));
        recs.push((
            2,
            "RATE".into(),
            4,
            vec![],
            flt(self.rate * self.analog_spf as f32),
        ));
        if let Some((s, e)) = self.trial {
            let two = |v: u32| {
                let mut d = int(v as u16);
                d.extend(int((v >> 16) as u16));
                d
            };
            recs.push((3, "ACTUAL_START_FIELD".into(), 2, vec![2], two(s)));
            recs.push((3, "ACTUAL_END_FIELD".into(), 2, vec![2], two(e)));
        }
        // Size the section with a placeholder DATA_START, then write it for real.
        let build = |data_start: u16| -> Vec<u8> {
            let mut recs = recs.clone();
            recs.insert(3, (1, "DATA_START".into(), 2, vec![], int(data_start)));
            let mut out = vec![1u8, 0x50, 0, self.proc];
            let groups: &[(i8, &str)] = &[(1, "POINT"), (2, "ANALOG"), (3, "TRIAL")];
            let mut items: Vec<Vec<u8>> = Vec::new();
            for (gid, gname) in groups {
                let mut r = vec![gname.len() as u8, (-gid) as u8];
                r.extend(gname.as_bytes());
                r.extend([0, 0]); // next, patched below
                r.push(0); // description length
                items.push(r);
                for (g, name, kind, dims, data) in recs.iter().filter(|r| r.0 == *gid) {
                    let _ = g;
                    let mut r = vec![name.len() as u8, *gid as u8];
                    r.extend(name.as_bytes());
                    r.extend([0, 0]);
                    r.push(*kind as u8);
                    r.push(dims.len() as u8);
                    r.extend(dims);
                    r.extend(data);
                    r.push(0);
                    items.push(r);
                }
            }
            let n = items.len();
            for (i, mut r) in items.into_iter().enumerate() {
                let name_len = r[0] as usize;
                let next = if i + 1 == n {
                    0
                } else {
                    (r.len() - 2 - name_len) as u16
                };
                let b = self.u16b(next);
                r[2 + name_len] = b[0];
                r[3 + name_len] = b[1];
                out.extend(r);
            }
            out.extend([0, 0]);
            let blocks = out.len().div_ceil(512);
            out[2] = blocks as u8;
            out.resize(blocks * 512, 0);
            out
        };
        let blocks = build(0).len() / 512;
        let data_block = 2 + blocks as u16;
        let params = build(self.param_data_start.unwrap_or(data_block));
        let mut h = vec![0u8; 512];
        h[0] = 2;
        h[1] = 0x50;
        let put16 = |h: &mut Vec<u8>, word: usize, v: u16| {
            let b = self.u16b(v);
            h[2 * (word - 1)] = b[0];
            h[2 * (word - 1) + 1] = b[1];
        };
        put16(&mut h, 2, used);
        put16(&mut h, 3, self.analog_channels * self.analog_spf);
        let (first, last) = self
            .header_range
            .unwrap_or((1, nframes.clamp(1, 65535) as u16));
        put16(&mut h, 4, first);
        put16(&mut h, 5, last);
        put16(&mut h, 6, 10);
        put16(&mut h, 9, self.header_data_start.unwrap_or(data_block));
        put16(&mut h, 10, self.analog_spf);
        h[12..16].copy_from_slice(&self.f32b(self.scale));
        h[20..24].copy_from_slice(&self.f32b(self.rate));
        let mut out = h;
        out.extend(params);
        let float = self.scale < 0.0;
        for (f, frame) in self.frames.iter().enumerate() {
            for (p, w) in frame {
                if float {
                    for c in p {
                        out.extend(self.f32b(*c));
                    }
                    out.extend(self.f32b(*w));
                } else {
                    for c in p {
                        out.extend(self.u16b((c / self.scale).round() as i16 as u16));
                    }
                    out.extend(self.u16b(*w as i16 as u16));
                }
            }
            // Analog values that would be absurd coordinates if misread.
            for a in 0..(self.analog_channels as usize * self.analog_spf as usize) {
                let v = 30000.0 - (f + a) as f32;
                if float {
                    out.extend(self.f32b(v));
                } else {
                    out.extend(self.u16b(v as i16 as u16));
                }
            }
        }
        if self.pad {
            let n = out.len().div_ceil(512) * 512;
            out.resize(n, 0);
        }
        out
    }
}

fn check_invariants(clip: &MarkerClip) {
    let m = clip.names.len();
    assert!(m > 0);
    assert_eq!(
        clip.names.iter().collect::<HashSet<_>>().len(),
        m,
        "names unique"
    );
    assert!(clip.names.iter().all(|n| !n.is_empty()));
    assert!(clip.frame_count() > 0);
    assert_eq!(clip.positions.len(), clip.frame_count() * m);
    assert_eq!(clip.present.len(), clip.positions.len());
    assert!(clip.rate_hz.is_finite() && clip.rate_hz > 0.0);
    assert!(
        clip.positions.iter().flatten().all(|x| x.is_finite()),
        "no NaN even where absent"
    );
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|c| (a[c] - b[c]).abs() <= tol)
}

// ---------------------------------------------------------------------------------------
// C3D: the real samples. Expected values were read with ezc3d 1.7.2 (PyPI) and checked
// against the `c3d` 0.6.0 package (PyPI); both agree on every number below.

struct Expect {
    file: &'static str,
    markers: usize,
    frames: usize,
    rate: f64,
    processor: Processor,
    storage: Storage,
    analog_channels: usize,
    analog_per_frame: usize,
    first_labels: [&'static str; 2],
    last_label: &'static str,
    /// (frame, marker, position) samples.
    samples: [(usize, usize, [f64; 3]); 4],
    valid: usize,
    /// Sum of x + y + z over the valid samples.
    sum: f64,
}

const EXPECT: [Expect; 4] = [
    Expect {
        file: "Optotrak.c3d",
        markers: 54,
        frames: 29,
        rate: 30.0,
        processor: Processor::Intel,
        storage: Storage::Float,
        analog_channels: 0,
        analog_per_frame: 0,
        first_labels: ["Marker_1", "Marker_2"],
        last_label: "Marker_54",
        samples: [
            (0, 0, [326.31375122, 328.63113403, -366.17062378]),
            (0, 1, [320.91714478, 314.20819092, -424.70199585]),
            (14, 27, [155.14047241, 187.78649902, -138.80557251]),
            (28, 53, [1223.37255859, 343.35897827, -285.60281372]),
        ],
        valid: 1507,
        sum: 415916.302423,
    },
    Expect {
        file: "FP_Type3.c3d",
        markers: 34,
        frames: 2,
        rate: 250.0,
        processor: Processor::Intel,
        storage: Storage::Float,
        analog_channels: 16,
        analog_per_frame: 64,
        first_labels: ["LPSIS", "RPSIS"],
        last_label: "RH",
        samples: [
            (0, 0, [397.64654541, 177.69586182, 1175.88293457]),
            (0, 1, [493.9480896, 183.77180481, 1179.51672363]),
            (1, 17, [230.97868347, 250.08653259, 496.35995483]),
            (1, 33, [578.54980469, 186.53315735, 49.59113693]),
        ],
        valid: 68,
        sum: 83464.264215,
    },
    Expect {
        file: "read_NOTworking2.c3d",
        markers: 23,
        frames: 670,
        rate: 25.0,
        processor: Processor::Dec,
        storage: Storage::Int16,
        analog_channels: 0,
        analog_per_frame: 0,
        first_labels: ["LFHD", "RFHD"],
        last_label: "C7",
        samples: [
            (0, 0, [-52.16410518, 68.3929379, 1763.00185469]),
            (0, 1, [58.68461832, 87.66467676, 1766.4794617]),
            (335, 11, [-71.58074433, 275.02075452, 1179.77817875]),
            (669, 22, [12.02672425, -63.61122826, 1516.38155743]),
        ],
        valid: 15410,
        sum: 22063999.509883,
    },
    Expect {
        file: "Qualisys.c3d",
        markers: 55,
        frames: 340,
        rate: 200.0,
        processor: Processor::Intel,
        storage: Storage::Float,
        analog_channels: 69,
        analog_per_frame: 690,
        first_labels: ["L_IAS", "L_IPS"],
        last_label: "R_SAJ",
        samples: [
            (0, 0, [-220.12261963, 306.42480469, 846.33612061]),
            (0, 1, [-398.1730957, 237.06877136, 872.85736084]),
            (170, 27, [919.15222168, 64.61675262, 447.52752686]),
            (339, 54, [2198.34741211, 12.1504097, 1302.31555176]),
        ],
        valid: 18700,
        sum: 35694479.006539,
    },
];

#[test]
fn mocap_c3d_real_samples_match_ezc3d() {
    let Some(data) = shared_data("mocap_c3d_real_samples_match_ezc3d") else {
        return;
    };
    for e in &EXPECT {
        let path = data.join("c3d_samples").join(e.file);
        let bytes = std::fs::read(&path).unwrap();
        let r = c3d::parse_full(&bytes).unwrap_or_else(|err| panic!("{}: {err}", e.file));
        let clip = &r.clip;
        check_invariants(clip);
        assert_eq!(clip.names.len(), e.markers, "{}", e.file);
        assert_eq!(clip.frame_count(), e.frames, "{}", e.file);
        assert_eq!(clip.rate_hz, e.rate, "{}", e.file);
        assert_eq!(clip.units, Some(Units::Mm), "{}", e.file);
        assert_eq!(r.info.processor, e.processor, "{}", e.file);
        assert_eq!(r.info.storage, e.storage, "{}", e.file);
        assert_eq!(r.info.analog_channels, e.analog_channels, "{}", e.file);
        assert_eq!(r.info.analog_per_frame, e.analog_per_frame, "{}", e.file);
        assert_eq!(&clip.names[..2], &e.first_labels, "{}", e.file);
        assert_eq!(clip.names.last().unwrap(), e.last_label, "{}", e.file);
        let m = clip.names.len();
        for &(f, k, p) in &e.samples {
            assert!(clip.present[f * m + k], "{} frame {f} marker {k}", e.file);
            let got = clip.positions[f * m + k];
            assert!(
                close(got, p, 1e-4),
                "{} frame {f} marker {k}: {got:?} vs {p:?}",
                e.file
            );
        }
        let valid = clip.present.iter().filter(|&&p| p).count();
        assert_eq!(valid, e.valid, "{}", e.file);
        let sum: f64 = clip
            .positions
            .iter()
            .zip(&clip.present)
            .filter(|(_, p)| **p)
            .map(|(q, _)| q[0] + q[1] + q[2])
            .sum();
        assert!(
            (sum - e.sum).abs() < 1e-6 * e.sum.abs(),
            "{}: sum {sum}",
            e.file
        );
    }
}

#[test]
fn mocap_c3d_real_sample_warnings() {
    let Some(data) = shared_data("mocap_c3d_real_sample_warnings") else {
        return;
    };
    let load = |f: &str| mocap::load(&data.join("c3d_samples").join(f)).unwrap();
    // Optotrak: truncated, 29 of 1149 frames; markers 52, 53 never seen, 54 lost at frame 1.
    let opto = load("Optotrak.c3d");
    let w: Vec<&str> = opto.warnings.iter().map(|w| w.message.as_str()).collect();
    assert!(
        w.iter().any(
            |m| m.contains("header and POINT:FRAMES say 1149 frames, the file holds 29")
                && m.starts_with("data (byte 3584)")
        ),
        "{w:?}"
    );
    assert_eq!(w.len(), 1, "{w:?}");
    let m = opto.names.len();
    assert!(!opto.present[51] && !opto.present[52] && !opto.present[53]);
    assert!(opto.present[28 * m + 53]);
    // The DEC file's POINT:DATA_START is 0; the header's block 5 is right.
    let dec =
        c3d::parse_full(&std::fs::read(data.join("c3d_samples/read_NOTworking2.c3d")).unwrap())
            .unwrap();
    assert_eq!(dec.info.first_frame, 0);
    assert!((dec.info.scale - 0.1449).abs() < 1e-4, "{}", dec.info.scale);
    assert_eq!(dec.info.data_offset, 2048);
    let w: Vec<&str> = dec
        .clip
        .warnings
        .iter()
        .map(|w| w.message.as_str())
        .collect();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("POINT:DATA_START"), "{w:?}");
    for f in ["FP_Type3.c3d", "Qualisys.c3d"] {
        assert!(load(f).warnings.is_empty(), "{f}: {:?}", load(f).warnings);
    }
}

// ---------------------------------------------------------------------------------------
// C3D: files written here.

fn assert_round_trip(spec: &C3dSpec) -> MarkerClip {
    let bytes = spec.write();
    let clip = c3d::parse(&bytes).unwrap_or_else(|e| panic!("proc {}: {e}", spec.proc));
    check_invariants(&clip);
    assert_eq!(clip.names, spec.labels);
    assert_eq!(clip.frame_count(), spec.frames.len());
    assert_eq!(clip.rate_hz, spec.rate as f64);
    let m = spec.labels.len();
    let tol = if spec.scale > 0.0 {
        spec.scale as f64 * 0.5 + 1e-4
    } else {
        0.0
    };
    for (f, frame) in spec.frames.iter().enumerate() {
        for (k, (p, _)) in frame.iter().enumerate() {
            if clip.present[f * m + k] {
                let want = p.map(|c| c as f64);
                let got = clip.positions[f * m + k];
                assert!(
                    close(got, want, tol),
                    "proc {} f{f} m{k}: {got:?} vs {want:?}",
                    spec.proc
                );
            }
        }
    }
    clip
}

#[test]
fn mocap_c3d_round_trips_every_processor_and_storage() {
    for proc in [84u8, 85, 86] {
        for scale in [-0.25f32, 0.1, 0.05] {
            let mut s = C3dSpec::new(proc, scale, 5, 12);
            s.analog_channels = 3;
            s.analog_spf = 4;
            let clip = assert_round_trip(&s);
            assert!(clip.present.iter().all(|&p| p));
            assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);
            assert_eq!(clip.units, Some(Units::Mm));
            let info = c3d::parse_full(&s.write()).unwrap().info;
            assert_eq!(info.analog_per_frame, 12);
            assert_eq!(
                info.processor,
                [Processor::Intel, Processor::Dec, Processor::Mips][(proc - 84) as usize]
            );
        }
    }
}

#[test]
fn mocap_c3d_residual_word_decides_presence() {
    // int16: negative words are invalid (not only -1); zero is valid.
    let mut s = C3dSpec::new(84, 0.1, 6, 1);
    for (k, w) in [-1.0f32, 0.0, 5.0, -2.0, -32768.0, 32767.0]
        .iter()
        .enumerate()
    {
        s.frames[0][k].1 = *w;
    }
    let clip = assert_round_trip(&s);
    assert_eq!(clip.present, [false, true, true, false, false, true]);
    // float: the word's value (camera mask × 256 + residual byte) may exceed 127 or 255.
    for proc in [84u8, 85, 86] {
        let mut s = C3dSpec::new(proc, -1.0, 6, 1);
        for (k, w) in [383.0f32, 255.0, 0.0, -1.0, -0.5, -300.0]
            .iter()
            .enumerate()
        {
            s.frames[0][k].1 = *w;
        }
        let clip = assert_round_trip(&s);
        assert_eq!(
            clip.present,
            [true, true, true, false, false, false],
            "proc {proc}"
        );
    }
    // A NaN residual, and NaN coordinates with a valid residual, are missing (reported).
    let mut s = C3dSpec::new(84, -1.0, 3, 2);
    s.frames[0][0].1 = f32::NAN;
    s.frames[1][2].0[1] = f32::INFINITY;
    let clip = c3d::parse(&s.write()).unwrap();
    check_invariants(&clip);
    assert_eq!(clip.present, [false, true, true, true, true, false]);
    assert!(
        clip.warnings
            .iter()
            .any(|w| w.message.contains("NaN or infinite") && w.message.contains("frame 2")),
        "{:?}",
        clip.warnings
    );
}

#[test]
fn mocap_c3d_labels_units_and_more_than_255_points() {
    let mut s = C3dSpec::new(84, -1.0, 300, 2);
    s.units = Some("cm".into());
    let clip = assert_round_trip(&s);
    assert_eq!(clip.names[299], "M299");
    assert_eq!(clip.units, Some(Units::Cm));
    assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);

    let mut s = C3dSpec::new(85, 0.5, 4, 2);
    s.labels = ["LFHD", "LFHD", "", "RFHD"].map(String::from).to_vec();
    s.units = Some("inch".into());
    let clip = c3d::parse(&s.write()).unwrap();
    check_invariants(&clip);
    assert_eq!(clip.names, ["LFHD", "LFHD_2", "unlabeled_3", "RFHD"]);
    assert_eq!(clip.units, None);
    let w: Vec<&str> = clip.warnings.iter().map(|w| w.message.as_str()).collect();
    assert!(w.iter().any(|m| m.contains("`LFHD` → `LFHD_2`")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("empty names")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("`inch`")), "{w:?}");

    // Units that make a face-sized cloud 300 m wide are reported.
    let mut t = C3dSpec::new(84, -1.0, 8, 2);
    t.units = Some("m".into());
    let clip = c3d::parse(&t.write()).unwrap();
    assert_eq!(clip.units, Some(Units::M));
    assert!(
        clip.warnings
            .iter()
            .any(|w| w.message.contains("are the units right")),
        "{:?}",
        clip.warnings
    );

    s.units = None;
    s.labels.truncate(2);
    s.used = Some(4);
    let clip = c3d::parse(&s.write()).unwrap();
    assert_eq!(clip.names, ["LFHD", "LFHD_2", "unlabeled_3", "unlabeled_4"]);
    assert!(
        clip.warnings
            .iter()
            .any(|w| w.message.contains("POINT:UNITS: missing"))
    );
}

#[test]
fn mocap_c3d_frame_counts_beyond_int16() {
    // POINT:FRAMES is an int16 holding 40000: read as unsigned.
    let mut s = C3dSpec::new(84, 0.1, 1, 40000);
    s.pad = false;
    let clip = c3d::parse(&s.write()).unwrap();
    assert_eq!(clip.frame_count(), 40000);
    assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);
    // 70000 frames: POINT:FRAMES and the header saturate; TRIAL gives the count.
    let mut s = C3dSpec::new(86, 0.1, 1, 70000);
    s.header_range = Some((1, 65535));
    s.point_frames = Some(65535);
    s.trial = Some((1, 70000));
    let clip = c3d::parse(&s.write()).unwrap();
    assert_eq!(clip.frame_count(), 70000);
    assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);
}

#[test]
fn mocap_c3d_truncated_files_load_what_is_there_or_fail_clearly() {
    let s = C3dSpec::new(84, -1.0, 4, 100);
    let full = s.write();
    let data_offset = c3d::parse_full(&full).unwrap().info.data_offset as usize;
    let frame = 4 * 16;
    // 7 complete frames and part of the 8th.
    let cut = &full[..data_offset + 7 * frame + 20];
    let clip = c3d::parse(cut).unwrap();
    assert_eq!(clip.frame_count(), 7);
    let w = &clip.warnings[0].message;
    assert!(
        w.contains("header and POINT:FRAMES say 100 frames, the file holds 7"),
        "{w}"
    );
    assert!(w.contains("20 bytes of an incomplete one"), "{w}");
    // Not one complete frame: an error at the data offset.
    let e = c3d::parse(&full[..data_offset + frame - 1]).unwrap_err();
    assert_eq!(e.offset, Some(data_offset as u64));
    assert!(e.message.contains("not one complete frame"), "{e}");
    // Through the loader, the error names the file and the place.
    let dir = temp_dir("mocap_c3d_truncated");
    let p = dir.join("cut.c3d");
    std::fs::write(&p, &full[..data_offset + 10]).unwrap();
    let msg = mocap::load(&p).unwrap_err().to_string();
    assert!(
        msg.contains("cut.c3d") && msg.contains(&format!("byte {data_offset}")),
        "{msg}"
    );
    // Cut inside the header or the parameters.
    assert!(
        c3d::parse(&full[..300])
            .unwrap_err()
            .message
            .contains("too short")
    );
    assert!(c3d::parse(&full[..515]).is_err());
}

#[test]
fn mocap_c3d_malformed_headers_are_errors_or_warnings() {
    let s = C3dSpec::new(84, 0.1, 3, 5);
    // Data start 0 or 1 in both places: an error at the header's word.
    for b in [0u16, 1] {
        let mut t = s.clone();
        t.header_data_start = Some(b);
        t.param_data_start = Some(b);
        let e = c3d::parse(&t.write()).unwrap_err();
        assert_eq!(e.offset, Some(16), "{e}");
        assert!(e.message.contains("data start block"), "{e}");
        // Only the header wrong: the parameter is used, with a warning.
        t.param_data_start = None;
        let clip = c3d::parse(&t.write()).unwrap();
        assert_eq!(clip.frame_count(), 5);
        assert!(
            clip.warnings
                .iter()
                .any(|w| w.message.contains("data start"))
        );
    }
    // 65535 markers: no frame fits in the file.
    let mut t = s.clone();
    t.used = Some(65535);
    let e = c3d::parse(&t.write()).unwrap_err();
    assert!(e.message.contains("not one complete frame"), "{e}");
    // Parameter block 0, a missing key, an unknown processor.
    let mut b = s.write();
    b[0] = 0;
    assert_eq!(c3d::parse(&b).unwrap_err().offset, Some(0));
    let mut b = s.write();
    b[0] = 200;
    assert!(c3d::parse(&b).unwrap_err().message.contains("past the end"));
    let mut b = s.write();
    b[515] = 83;
    assert!(
        c3d::parse(&b)
            .unwrap_err()
            .message
            .contains("processor type 83")
    );
    // A DEC file whose processor byte says Intel: the floats decode to nonsense.
    let mut b = C3dSpec::new(85, 0.1, 3, 5).write();
    b[515] = 84;
    let e = c3d::parse(&b).unwrap_err();
    assert!(e.message.contains("processor type byte at byte 515"), "{e}");
    // A parameter whose sizes disagree with its record's pointer is ignored, reported.
    let mut b = s.write();
    let at = b.windows(5).position(|w| w == b"UNITS").unwrap();
    b[at + 5 + 4] = 1; // dims[0]: 2 → 1 ("m" instead of "mm")
    let clip = c3d::parse(&b).unwrap();
    assert_eq!(clip.units, None);
    assert!(
        clip.warnings
            .iter()
            .any(|w| w.message.contains("`UNITS`") && w.message.contains("corrupt")),
        "{:?}",
        clip.warnings
    );
    // Zero rate everywhere; zero points.
    let mut t = s.clone();
    t.rate = 0.0;
    assert!(
        c3d::parse(&t.write())
            .unwrap_err()
            .message
            .contains("frame rate")
    );
    let mut t = s.clone();
    t.used = Some(0);
    let e = c3d::parse(&t.write()).unwrap_err();
    assert_eq!(e.parameter.as_deref(), Some("POINT:USED"));
    // A header frame range that disagrees with POINT:FRAMES is reported.
    let mut t = s.clone();
    t.header_range = Some((1, 9));
    let clip = c3d::parse(&t.write()).unwrap();
    assert_eq!(clip.frame_count(), 5);
    assert!(
        clip.warnings[0]
            .message
            .contains("(9 frames) disagree with POINT:FRAMES 5")
    );
}

// ---------------------------------------------------------------------------------------
// Mutations: no input may panic or hang a reader.

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 17
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One random corruption: bit flips, byte or word overwrites (header fields included),
/// truncation, insertion or deletion.
fn mutate(rng: &mut Rng, src: &[u8]) -> Vec<u8> {
    let mut b = src.to_vec();
    let n = b.len().max(1);
    match rng.below(7) {
        0 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(n);
                if let Some(x) = b.get_mut(i) {
                    *x ^= 1 << rng.below(8);
                }
            }
        }
        1 => {
            let i = rng.below(n);
            let v = [0u8, 1, 0x7f, 0x80, 0xff][rng.below(5)];
            if let Some(x) = b.get_mut(i) {
                *x = v;
            }
        }
        2 => {
            // A header word or the parameter preamble.
            let i = if rng.below(2) == 0 {
                2 * rng.below(12)
            } else {
                512 + rng.below(4)
            };
            let v: [u8; 2] = [[0, 0], [1, 0], [0xff, 0xff], [0xff, 0x7f], [0, 0x80]][rng.below(5)];
            for (k, x) in v.iter().enumerate() {
                if let Some(y) = b.get_mut(i + k) {
                    *y = *x;
                }
            }
        }
        3 => b.truncate(rng.below(n)),
        4 => {
            let i = rng.below(n);
            let extra: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
            b.splice(i.min(b.len())..i.min(b.len()), extra);
        }
        5 => {
            let i = rng.below(n).min(b.len());
            let j = (i + 1 + rng.below(64)).min(b.len());
            b.drain(i..j);
        }
        _ => {
            // A flip inside the parameter section, where the structure is.
            let lo = 512.min(b.len());
            let hi = 4096.min(b.len());
            if hi > lo {
                let i = lo + rng.below(hi - lo);
                b[i] ^= 1 << rng.below(8);
            }
        }
    }
    b
}

/// Runs `f` on each input, asserting it neither panics nor takes long.
fn no_panic<T>(what: &str, inputs: impl Iterator<Item = Vec<u8>>, f: impl Fn(&[u8]) -> T) -> usize {
    let start = Instant::now();
    let mut count = 0;
    let mut slowest = Duration::ZERO;
    for (i, input) in inputs.enumerate() {
        let t = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| f(&input)));
        if r.is_err() {
            let path = std::env::temp_dir().join(format!("facebake-{what}-panic-{i}.bin"));
            let _ = std::fs::write(&path, &input);
            panic!("{what}: input {i} panicked (saved to {})", path.display());
        }
        slowest = slowest.max(t.elapsed());
        count += 1;
    }
    assert!(
        slowest < Duration::from_secs(2),
        "{what}: slowest input took {slowest:?}"
    );
    assert!(
        start.elapsed() < Duration::from_secs(120),
        "{what}: {count} inputs took {:?}",
        start.elapsed()
    );
    count
}

fn c3d_check(b: &[u8]) {
    if let Ok(clip) = c3d::parse(b) {
        check_invariants(&clip);
    }
}

#[test]
fn mocap_c3d_mutated_inputs_never_panic() {
    let mut seeds: Vec<Vec<u8>> = Vec::new();
    for (proc, scale) in [(84u8, -1.0f32), (85, 0.1), (86, -0.5), (85, -2.0)] {
        let mut s = C3dSpec::new(proc, scale, 7, 6);
        s.analog_channels = 2;
        s.analog_spf = 2;
        seeds.push(s.write());
    }
    let mut big: Vec<Vec<u8>> = Vec::new();
    if let Some(data) = shared_data("mocap_c3d_mutated_inputs_never_panic (real files)") {
        for f in ["Optotrak.c3d", "FP_Type3.c3d", "read_NOTworking2.c3d"] {
            seeds.push(std::fs::read(data.join("c3d_samples").join(f)).unwrap());
        }
        let q = std::fs::read(data.join("c3d_samples/Qualisys.c3d")).unwrap();
        seeds.push(q[..40_000].to_vec());
        big.push(q);
    }
    let mut rng = Rng(0x5eed);
    let per_seed = 500;
    let mut inputs = Vec::new();
    for s in &seeds {
        for _ in 0..per_seed {
            let mut m = mutate(&mut rng, s);
            if rng.below(3) == 0 {
                m = mutate(&mut rng, &m);
            }
            inputs.push(m);
        }
    }
    let mut n = no_panic("c3d", inputs.into_iter(), c3d_check);
    let mut rng2 = Rng(7);
    for q in &big {
        let inputs = (0..60).map(|_| mutate(&mut rng2, q));
        n += no_panic("c3d-big", inputs, c3d_check);
    }
    // Every truncation length of a small file.
    let small = C3dSpec::new(84, -1.0, 2, 3).write();
    n += no_panic(
        "c3d-cut",
        (0..small.len()).map(|k| small[..k].to_vec()),
        c3d_check,
    );
    assert!(n >= 3000, "{n} inputs");
}

/// Overwrites every 16-bit word of the header and parameter section with a few values,
/// and flips single bits there: each result is an error, the clean clip, or a clip whose
/// difference comes with a warning the clean read does not have. Label text is not
/// compared: a flipped letter in a name cannot be told from a real name.
fn assert_no_silent_change(what: &str, src: &[u8], rng: &mut Rng) -> usize {
    let good = c3d::parse_full(src).unwrap();
    let end = good.info.data_offset as usize;
    let mut variants: Vec<(usize, Vec<u8>)> = Vec::new();
    for i in (0..end).step_by(2) {
        for v in [
            [0u8, 0],
            [1, 0],
            [0xff, 0xff],
            [0xff, 0x7f],
            [0, 0x80],
            [0x10, 0],
        ] {
            let mut b = src.to_vec();
            b[i] = v[0];
            b[i + 1] = v[1];
            variants.push((i, b));
        }
    }
    for _ in 0..2000 {
        let i = rng.below(end);
        let mut b = src.to_vec();
        b[i] ^= 1 << rng.below(8);
        variants.push((i, b));
    }
    let n = variants.len();
    let g = &good.clip;
    let mut silent = Vec::new();
    for (i, b) in variants {
        if let Ok(c) = c3d::parse(&b) {
            check_invariants(&c);
            let differs = c.positions != g.positions
                || c.present != g.present
                || c.rate_hz != g.rate_hz
                || c.units != g.units;
            let new_warning = c.warnings.iter().any(|w| !g.warnings.contains(w));
            if differs && !new_warning {
                silent.push(i);
            }
        }
    }
    assert!(
        silent.is_empty(),
        "{what}: silent changes from corruptions at bytes {silent:?}"
    );
    n
}

#[test]
fn mocap_c3d_header_and_parameter_corruption_is_never_silent() {
    let mut rng = Rng(42);
    let mut n = 0;
    for (proc, scale) in [(84u8, -1.0f32), (85, 0.1), (86, 0.5)] {
        let mut s = C3dSpec::new(proc, scale, 4, 3);
        s.analog_channels = 2;
        s.analog_spf = 3;
        n += assert_no_silent_change(&format!("own proc {proc}"), &s.write(), &mut rng);
    }
    if let Some(data) = shared_data("mocap_c3d_header_and_parameter_corruption (real files)") {
        for f in ["Optotrak.c3d", "FP_Type3.c3d", "read_NOTworking2.c3d"] {
            let src = std::fs::read(data.join("c3d_samples").join(f)).unwrap();
            n += assert_no_silent_change(f, &src, &mut rng);
        }
    }
    assert!(n > 5000, "{n}");
}

// ---------------------------------------------------------------------------------------
// CSV: the real blenderFace tracks.

const BLENDERFACE_MARKERS: [&str; 16] = [
    "CL7", "BL7", "CR7", "BR7", "A8", "A7", "BL5", "BR5", "CL4", "BL4", "CR4", "BR4", "DL2", "BL2",
    "DR2", "BR2",
];

#[test]
fn mocap_csv_blenderface_subject_01() {
    let Some(data) = shared_data("mocap_csv_blenderface_subject_01") else {
        return;
    };
    let path = data.join("blenderface_markers/Subject_01.csv");
    // No time column and no rate in the file: an error that says to set it.
    let msg = mocap::load(&path).unwrap_err().to_string();
    assert!(
        msg.contains("Subject_01.csv") && msg.contains("`rate_hz`") && msg.contains("--rate HZ"),
        "{msg}"
    );

    let opts = LoadOptions {
        csv: CsvOptions {
            rate_hz: Some(25.0),
            label_column: Some("stimulustype".into()),
            ..CsvOptions::default()
        },
    };
    let l = mocap::load_with(&path, &opts).unwrap();
    let clip = &l.clip;
    check_invariants(clip);
    assert_eq!(l.format, mocap::Format::Csv);
    assert_eq!(clip.names, BLENDERFACE_MARKERS);
    assert_eq!(clip.frame_count(), 1714);
    assert_eq!(clip.rate_hz, 25.0);
    assert_eq!(clip.units, None);
    assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);
    let m = 16;
    let tracked: Vec<usize> = (0..1714)
        .filter(|&f| clip.present[f * m..(f + 1) * m].iter().all(|&p| p))
        .collect();
    let untracked = (0..1714)
        .filter(|&f| clip.present[f * m..(f + 1) * m].iter().all(|&p| !p))
        .count();
    assert_eq!(tracked.len(), 851);
    assert_eq!(untracked, 1714 - 851, "NA rows are missing samples");
    // Frame 800 (line 801) is the first tracked row.
    assert_eq!(tracked[0], 799);
    assert_eq!(
        clip.positions[799 * m],
        [
            -0.18874520063400269,
            -0.2221827507019043,
            -0.11583328247070312
        ]
    );
    let labels = l.frame_labels.as_ref().unwrap();
    assert_eq!(labels.len(), 1714);
    let count = |s: &str| labels.iter().filter(|l| *l == s).count();
    assert_eq!(count("posed_happy"), 215);
    assert_eq!(count("posed_disgust"), 215);
    assert_eq!(count("posed_fear"), 235);
    assert_eq!(count("posed_neutral"), 186);
    assert!(tracked.iter().all(|&f| !labels[f].is_empty()));

    // Without a label column, the column is listed as ignored.
    let text = std::fs::read_to_string(&path).unwrap();
    let c = csv::parse(
        &text,
        &CsvOptions {
            rate_hz: Some(25.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(c.separator, ';');
    assert_eq!(c.ignored_columns, ["Stimulustype"]);
    assert!(c.labels.is_none());

    let text2 = std::fs::read_to_string(data.join("blenderface_markers/Subject_02.csv")).unwrap();
    let c2 = csv::parse(
        &text2,
        &CsvOptions {
            rate_hz: Some(25.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(c2.clip.frame_count(), 1692);
    let tracked2 = (0..1692)
        .filter(|&f| c2.clip.present[f * m..(f + 1) * m].iter().all(|&p| p))
        .count();
    assert_eq!(tracked2, 901);
}

// ---------------------------------------------------------------------------------------
// CSV: small files written here.

fn csv_opts(rate: Option<f64>) -> CsvOptions {
    CsvOptions {
        rate_hz: rate,
        ..CsvOptions::default()
    }
}

#[test]
fn mocap_csv_column_spellings_and_separators() {
    for (header, sep) in [
        ("A_x,A_y,A_z,B_x,B_y,B_z", ','),
        ("A.x;A.y;A.z;B.x;B.y;B.z", ';'),
        ("A X\tA Y\tA Z\tB X\tB Y\tB Z", '\t'),
        ("A:X|A:Y|A:Z|B:X|B:Y|B:Z", '|'),
    ] {
        let s = sep.to_string();
        let text = format!(
            "{header}\n{}\n{}\n",
            ["1", "2", "3", "4", "5", "6"].join(&s),
            ["NA", "2", "3", "", "NaN", "6"].join(&s)
        );
        for opt in [None, Some(sep)] {
            let o = CsvOptions {
                separator: opt,
                rate_hz: Some(10.0),
                ..Default::default()
            };
            let c = csv::parse(&text, &o).unwrap_or_else(|e| panic!("{header}: {e:?}"));
            assert_eq!(c.clip.names, ["A", "B"], "{header}");
            assert_eq!(c.clip.positions[1], [4.0, 5.0, 6.0]);
            assert_eq!(c.clip.present, [true, true, false, false], "{header}");
            assert_eq!(c.separator, sep);
        }
    }
}

#[test]
fn mocap_csv_triplets_vicon_style() {
    let text = "Devices\n1000\n,,Plate,,\n\nTrajectories\n100\n,,Sub:LFHD,,,Sub:RFHD,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n1,0,1,2,3,4,5,6\n2,0,1.5,2,3,,,\n\nModel Outputs\n100\nwhatever\n";
    let c = csv::parse(text, &CsvOptions::default()).unwrap();
    assert_eq!(c.clip.names, ["Sub:LFHD", "Sub:RFHD"]);
    assert_eq!(c.clip.rate_hz, 100.0);
    assert_eq!(c.clip.units, Some(Units::Mm));
    assert_eq!(c.clip.frame_count(), 2);
    assert_eq!(c.clip.present, [true, true, true, false]);
    assert_eq!(c.ignored_columns, ["Sub Frame"]);
    assert!(c.clip.warnings.is_empty(), "{:?}", c.clip.warnings);
    // Names over empty cells, no X/Y/Z row; a time column gives the rate.
    let text = "Time;A;;;B;;\n0,00;1;2;3;4;5;6\n0,02;1;2;3;4;5;6\n0,04;1;2;3;4;5;6\n";
    let c = csv::parse(text, &CsvOptions::default()).unwrap();
    assert_eq!(c.clip.names, ["A", "B"]);
    assert_eq!(c.clip.rate_hz, 50.0);
    // A units row the options disagree with: the file wins, with a warning.
    let text = "A,,,\nX,Y,Z,\ncm,cm,cm,\n1,2,3,\n";
    let o = CsvOptions {
        rate_hz: Some(30.0),
        units: Some(Units::M),
        ..Default::default()
    };
    let c = csv::parse(text, &o).unwrap();
    assert_eq!(c.clip.units, Some(Units::Cm));
    assert!(c.clip.warnings[0].message.contains("using the file's"));
}

#[test]
fn mocap_csv_rate_from_time_options_or_error() {
    let rows = |times: &[&str]| {
        let mut t = String::from("frame,time (s),A_x,A_y,A_z\n");
        for (i, s) in times.iter().enumerate() {
            t += &format!("{},{s},1,2,3\n", i + 1);
        }
        t
    };
    let t = rows(&[
        "0.000", "0.017", "0.033", "0.050", "0.067", "0.083", "0.100",
    ]);
    let c = csv::parse(&t, &csv_opts(None)).unwrap();
    assert_eq!(c.clip.rate_hz, 60.0, "rounded times still give 60 Hz");
    assert!(c.clip.warnings.is_empty(), "{:?}", c.clip.warnings);
    // A dropped row: a warning at its line.
    let t = rows(&["0.000", "0.010", "0.020", "0.040", "0.050"]);
    let c = csv::parse(&t, &csv_opts(None)).unwrap();
    assert_eq!(c.clip.rate_hz, 100.0, "from the median step");
    assert!(
        c.clip
            .warnings
            .iter()
            .any(|w| w.message.contains("not uniform") && w.line == Some(5)),
        "{:?}",
        c.clip.warnings
    );
    // Milliseconds; a disagreeing option is reported.
    let t = "t_ms,A_x,A_y,A_z\n0,1,2,3\n5,1,2,3\n10,1,2,3\n";
    let c = csv::parse(t, &csv_opts(Some(100.0))).unwrap();
    assert_eq!(c.clip.rate_hz, 200.0);
    assert!(c.clip.warnings.iter().any(|w| w.message.contains("100 Hz")));
    // No time column: the option, else an error.
    let t = "A_x,A_y,A_z\n1,2,3\n";
    assert_eq!(
        csv::parse(t, &csv_opts(Some(24.0))).unwrap().clip.rate_hz,
        24.0
    );
    let e = csv::parse(t, &csv_opts(None)).unwrap_err();
    assert!(e.message.contains("`rate_hz`"), "{e:?}");
    assert!(csv::parse(t, &csv_opts(Some(0.0))).is_err());
    assert!(csv::parse(t, &csv_opts(Some(f64::NAN))).is_err());
}

#[test]
fn mocap_csv_errors_and_warnings_are_located() {
    let o = csv_opts(Some(10.0));
    let e = csv::parse("A_x,A_y,A_z\n1,2,3\n1,zz,3\n", &o).unwrap_err();
    assert_eq!((e.line, e.column), (Some(3), Some(2)));
    assert!(e.message.contains("marker `A`"), "{e:?}");
    let e = csv::parse("A_x,A_y,A_z\n1,inf,3\n", &o).unwrap_err();
    assert!(e.message.contains("infinite"));
    let e = csv::parse("A_x,A_y,A_z\n1,2,3,4,5\n", &o).unwrap_err();
    assert_eq!((e.line, e.column), (Some(2), Some(4)));
    assert!(e.message.contains("separator"), "{e:?}");
    assert!(csv::parse("", &o).is_err());
    assert!(csv::parse("\n\n", &o).is_err());
    assert!(
        csv::parse("A_x,A_y,A_z\n", &o)
            .unwrap_err()
            .message
            .contains("no data rows")
    );
    let e = csv::parse("foo,bar\n1,2\n", &o).unwrap_err();
    assert!(e.message.contains("no marker columns"), "{e:?}");
    assert!(!e.message.contains("ARKit"), "{e:?}");
    // A face tracker's blendshape weights (the Live Link Face CSV's header) are told as such.
    let e = csv::parse(
        "frame_number,EyeBlinkLeft,JawOpen,MouthSmileLeft,HeadYaw\n1,0.1,0.2,0.3,0\n",
        &o,
    )
    .unwrap_err();
    assert!(
        e.message.contains("no marker columns")
            && e.message.contains("ARKit blendshape weights")
            && e.message
                .contains("(`EyeBlinkLeft`, `JawOpen`, `MouthSmileLeft`, …)")
            && e.message.contains("`takes:`"),
        "{e:?}"
    );
    let lo = CsvOptions {
        label_column: Some("emotion".into()),
        ..o.clone()
    };
    let e = csv::parse("frame,A_x,A_y,A_z,stim\n1,1,2,3,x\n", &lo).unwrap_err();
    assert!(
        e.message.contains("`emotion`") && e.message.contains("`stim`"),
        "{e:?}"
    );
    assert!(
        csv::parse(
            "A_x,A_y,A_z\n1,2,3\n",
            &CsvOptions {
                separator: Some('x'),
                ..o.clone()
            }
        )
        .is_err()
    );

    // Recoverable: a duplicate marker, an incomplete one, a short row, frame jumps.
    let t = "Frame,A_x,A_y,A_z,A_x,A_y,A_z,B_x,B_y\n1,1,2,3,4,5,6,7,8\n2,1,2\n5,1,2,3,4,5,6,7,8\n";
    let c = csv::parse(t, &o).unwrap();
    check_invariants(&c.clip);
    assert_eq!(c.clip.names, ["A", "A_2"]);
    assert_eq!(c.clip.present, [true, true, false, false, true, true]);
    let w: Vec<String> = c
        .clip
        .warnings
        .iter()
        .map(|w| format!("{:?}: {}", w.line, w.message))
        .collect();
    assert!(
        w.iter()
            .any(|m| m.contains("`B`") && m.starts_with("Some(1)")),
        "{w:?}"
    );
    assert!(w.iter().any(|m| m.contains("`A` → `A_2`")), "{w:?}");
    assert!(
        w.iter()
            .any(|m| m.contains("1 rows end before") && m.starts_with("Some(3)")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|m| m.contains("from 2 (line 3) to 5 (line 4)")),
        "{w:?}"
    );
    // A marker never present is reported.
    let c = csv::parse("A_x,A_y,A_z,B_x,B_y,B_z\n1,2,3,NA,NA,NA\n", &o).unwrap();
    assert!(c.clip.warnings[0].message.contains("never present: B"));
}

#[test]
fn mocap_csv_mutated_inputs_never_panic() {
    let mut seeds: Vec<Vec<u8>> = vec![
        b"Frame;Time;A_x;A_y;A_z;B.x;B.y;B.z;label\n1;0.0;1;2;3;4;5;6;a\n2;0.1;NA;;3;4;5;6;b\n3;0.2;1,5;2;3;4;5;6;\n".to_vec(),
        b"Trajectories\n100\n,,A,,,B,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n1,0,1,2,3,4,5,6\n".to_vec(),
        b"\"A x\"\t\"A y\"\t\"A z\"\n1\t2\t3\n".to_vec(),
    ];
    if let Some(data) = shared_data("mocap_csv_mutated_inputs_never_panic (real file)") {
        let t = std::fs::read(data.join("blenderface_markers/Subject_01.csv")).unwrap();
        // The header and a few NA and tracked rows.
        let lines: Vec<&[u8]> = t.split(|&b| b == b'\n').collect();
        let mut s = Vec::new();
        for l in lines[..3].iter().chain(&lines[798..806]) {
            s.extend_from_slice(l);
            s.push(b'\n');
        }
        seeds.push(s);
    }
    let opts = [
        CsvOptions::default(),
        CsvOptions {
            rate_hz: Some(30.0),
            label_column: Some("label".into()),
            ..Default::default()
        },
    ];
    let mut rng = Rng(99);
    let alphabet = b";,\t|\"\n .-+eENAxyz0123456789";
    let mut inputs = Vec::new();
    for s in &seeds {
        for _ in 0..700 {
            let mut m = s.clone();
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(m.len().max(1));
                match rng.below(4) {
                    0 => {
                        if i < m.len() {
                            m[i] = alphabet[rng.below(alphabet.len())];
                        }
                    }
                    1 => m.insert(i.min(m.len()), alphabet[rng.below(alphabet.len())]),
                    2 => {
                        if i < m.len() {
                            m.remove(i);
                        }
                    }
                    _ => m.truncate(i),
                }
            }
            inputs.push(m);
        }
    }
    let n = no_panic("csv", inputs.into_iter(), |b| {
        let text = String::from_utf8_lossy(b);
        for o in &opts {
            if let Ok(c) = csv::parse(&text, o) {
                check_invariants(&c.clip);
                if let Some(l) = &c.labels {
                    assert_eq!(l.len(), c.clip.frame_count());
                }
            }
        }
    });
    assert!(n >= 2000);
}

#[test]
fn mocap_trc_mutated_inputs_never_panic() {
    let mut text = String::from(
        "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t60\t3\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n",
    );
    let v = noise(3, 18);
    for f in 0..3 {
        text += &format!("{}\t{:.3}", f + 1, f as f64 / 60.0);
        for k in 0..6 {
            text += &format!("\t{:.4}", v[f * 6 + k] * 100.0);
        }
        text += "\n";
    }
    let seed = text.into_bytes();
    let mut rng = Rng(1234);
    let alphabet = b"\t\n .-eNa0123456789";
    let inputs = (0..1000).map(|_| {
        let mut m = seed.clone();
        for _ in 0..1 + rng.below(3) {
            let i = rng.below(m.len());
            match rng.below(3) {
                0 => m[i] = alphabet[rng.below(alphabet.len())],
                1 => m.insert(i, alphabet[rng.below(alphabet.len())]),
                _ => m.truncate(i.max(1)),
            }
        }
        m
    });
    no_panic("trc", inputs, |b| {
        let _ = mocap::trc::parse(&String::from_utf8_lossy(b));
    });
}

// ---------------------------------------------------------------------------------------
// The loader's dispatch.

#[test]
fn mocap_load_dispatches_by_extension() {
    let dir = temp_dir("mocap_load_dispatch");
    let c3d_path = dir.join("take.C3D");
    std::fs::write(&c3d_path, C3dSpec::new(85, 0.1, 3, 4).write()).unwrap();
    let l = mocap::load_with(&c3d_path, &LoadOptions::default()).unwrap();
    assert_eq!(l.format, mocap::Format::C3d);
    assert_eq!(l.c3d.as_ref().unwrap().processor, Processor::Dec);
    assert_eq!(l.clip.frame_count(), 4);

    let tsv = dir.join("take.tsv");
    std::fs::write(&tsv, "time\tA_x\tA_y\tA_z\n0\t1\t2\t3\n0.5\t1\t2\t3\n").unwrap();
    let clip = mocap::load(&tsv).unwrap();
    assert_eq!(clip.rate_hz, 2.0);

    let trc = dir.join("take.trc");
    std::fs::write(
        &trc,
        "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n30\t30\t1\t1\tm\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n1\t0\t1\t2\t3\n",
    )
    .unwrap();
    assert_eq!(mocap::load(&trc).unwrap().units, Some(Units::M));

    let other = dir.join("take.bvh");
    std::fs::write(&other, "HIERARCHY").unwrap();
    let msg = mocap::load(&other).unwrap_err().to_string();
    assert!(msg.contains(".c3d") && msg.contains(".csv"), "{msg}");
    assert!(mocap::load(Path::new("/nonexistent/x.c3d")).is_err());
}
