//! What can stop a clip from being cleaned. The pipeline wraps it with the clip, its file
//! and its recipe key ([`crate::core::error::Error::Clean`]).

use crate::core::geom::FitError;
use crate::core::text::count;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CleanError {
    #[error("frames [{first}, {last}] are outside the file, which has {total} frames (rows 0..={})", total.saturating_sub(1))]
    FramesOutside {
        first: usize,
        last: usize,
        total: usize,
    },
    #[error("frames [{first}, {last}]: a clip needs at least 2 frames")]
    TooFewFrames { first: usize, last: usize },
    #[error("neutral frame {frame} is outside the file, which has {total} frames")]
    NeutralOutside { frame: usize, total: usize },
    #[error("the file does not state its units; set `units` (mm, cm or m) on the expression set")]
    NoUnits,
    #[error("marker `{marker}` is not in the file (it has: {})", file_markers.join(", "))]
    NotInFile {
        marker: String,
        file_markers: Vec<String>,
    },
    #[error("`neutral_frame: auto` found no frame where every marker is recorded")]
    NoNeutral,
    #[error("the neutral clip (rows {first}..={last}) has no frame where every marker is recorded")]
    NoNeutralWithin { first: usize, last: usize },
    #[error("marker `{marker}` is missing in the neutral frame {frame}")]
    MissingInNeutral { marker: String, frame: usize },
    #[error("marker `{marker}` is never recorded in the file")]
    NeverRecorded { marker: String },
    #[error(
        "marker `{marker}` is missing at {} from row {from} to {to} that neither interpolation (gaps up to {max_interpolate} frames) nor the rigid group of its neighbours can fill; set `gaps: {{ unfillable: hold }}` or `drop`, or choose other frames",
        count(*frames, "frame")
    )]
    Unfillable {
        marker: String,
        frames: usize,
        from: usize,
        to: usize,
        max_interpolate: usize,
    },
    #[error("only {} left after dropping unfillable ones; a clip needs at least 2", count(*frames, "frame"))]
    TooFewLeft { frames: usize },
    #[error("stable marker `{marker}` is not among the clip's markers")]
    StableNotKept { marker: String },
    #[error("head stabilization at frame {row}: stable markers: {source}")]
    Stabilization {
        row: usize,
        #[source]
        source: FitError,
    },
}
