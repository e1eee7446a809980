//! Weight takes as read from files: per frame a time, one weight per named blendshape, and
//! the head and eye angles when the file has them. Today one format: Live Link Face CSV
//! ([`livelink`], both the app's `Timecode` layout and the `frame_number`/`fps_num`
//! layout of decoded Live Link streams); docs/mocap.md.
//!
//! Unlike a [`crate::io::mocap::MarkerClip`] a take is not solved: its weights drive
//! morph targets that the character already has (`takes:` in a recipe).

pub mod livelink;

use std::path::Path;

use crate::core::error::{Error, Result};
use crate::core::read;
use crate::io::mocap::ReadWarning;

/// How a take file gave its times.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TakeFormat {
    /// The Live Link Face app's CSV: `Timecode` (hh:mm:ss:ff.mmm) and `BlendShapeCount`.
    LiveLinkTimecode,
    /// A decoded Live Link stream: `frame_number`, `sub_frame`, `fps_num`, `fps_den`.
    LiveLinkFrames,
}

/// Yaw, pitch and roll of one frame, radians, as the file has them (docs/mocap.md says
/// which way each turns).
pub type Angles = [f64; 3];

/// One take as stored in its file.
#[derive(Debug, Clone, PartialEq)]
pub struct Take {
    pub format: TakeFormat,
    /// Weight columns as the file names them (Live Link spelling, `EyeBlinkLeft`): #K,
    /// unique, in file order.
    pub names: Vec<String>,
    /// Seconds from the first row's time: #T, strictly increasing, `times[0] == 0`.
    /// Frames the capture dropped are gaps in these times, not rows.
    pub times: Vec<f64>,
    /// The first row's time, seconds: from midnight for a timecode, `frame / rate` for
    /// frame numbers.
    pub start_s: f64,
    /// Frames per second: the file's `fps_num / fps_den`, or the timecode's rate.
    pub rate_hz: f64,
    /// Weights, frame-major: `weights[t * K + k]`, #T × #K, the file's values.
    pub weights: Vec<f64>,
    /// `HeadYaw`, `HeadPitch`, `HeadRoll` per frame (#T), when the file has them.
    pub head: Option<Vec<Angles>>,
    /// `LeftEyeYaw`, `LeftEyePitch`, `LeftEyeRoll` per frame, when the file has them.
    pub left_eye: Option<Vec<Angles>>,
    /// `RightEyeYaw`, `RightEyePitch`, `RightEyeRoll` per frame, when the file has them.
    pub right_eye: Option<Vec<Angles>>,
    /// Recoverable problems, with their line.
    pub warnings: Vec<ReadWarning>,
}

impl Take {
    pub fn frame_count(&self) -> usize {
        self.times.len()
    }

    /// Weight `k` at frame `t`.
    pub fn weight(&self, t: usize, k: usize) -> f64 {
        self.weights[t * self.names.len() + k]
    }
}

/// Options for [`load`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TakeOptions {
    /// Frames per second of the app's timecode (`ff` counts frames of this rate). `None`:
    /// the smallest common rate (24, 25, 30, 48, 50, 60, 100, 120) above the largest `ff`.
    pub timecode_rate: Option<f64>,
}

/// A take and the SHA-256 (hex) of the bytes parsed.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedTake {
    pub take: Take,
    pub sha256: String,
}

/// Reads a take file (`.csv`), bounded as every mocap file is ([`read::MOCAP`]). Errors
/// name the file, line and column.
pub fn load(path: &Path, opts: &TakeOptions) -> Result<LoadedTake> {
    let bytes = read::read(path, read::MOCAP).map_err(|e| Error::io(path, e))?;
    let sha256 = crate::core::hash::hash_bytes(&bytes);
    let text = String::from_utf8_lossy(&bytes);
    let take = livelink::parse(&text, opts).map_err(|e| Error::Mocap {
        path: path.to_path_buf(),
        line: e.line,
        column: e.column,
        message: e.message,
    })?;
    Ok(LoadedTake { take, sha256 })
}
