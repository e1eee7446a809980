//! The recipe's `takes:` on one character: each take file read, its columns matched to the
//! character's targets, its weights (and head angles) as one more animation. Takes do not
//! change the solve: they play the targets it made.

use crate::core::error::{Error, Result};
use crate::core::geom;
use crate::io::take::{self, Take};
use crate::morph::WeightTrack;
use crate::morph::take::{match_columns, weight_track};
use crate::pipeline::recipe::plan::{CharacterPlan, Plan, TakePlan};
use crate::pipeline::report::TakeReport;
use crate::retarget::head::{self, HeadTrack};

use super::eyes::EyeNode;
use super::read::display;

/// A take of the character, read.
pub struct LoadedTake<'a> {
    pub plan: &'a TakePlan,
    pub take: Take,
}

/// Reads every take played on `ch` (before its solve, so that a bad file stops the bake
/// early). Errors name the file, line and column.
pub(super) fn load<'a>(plan: &'a Plan, ch: &CharacterPlan) -> Result<Vec<LoadedTake<'a>>> {
    plan.takes_of(ch)
        .map(|t| {
            Ok(LoadedTake {
                plan: t,
                take: take::load(&t.file, &t.options)?.take,
            })
        })
        .collect()
}

/// One take on one character: its animation, its head motion (empty when it writes
/// none), its eye nodes' motion, its report and the one warning about what it leaves
/// unmatched.
#[derive(Debug, Clone)]
pub struct PlayedTake {
    pub track: WeightTrack,
    pub head: HeadTrack,
    pub eyes: Vec<(usize, HeadTrack)>,
    /// Nodes whose look targets the take holds at 0 (`(node, targets)`): the eyes its
    /// angles turn, which would turn twice by those targets' weights too.
    pub held: Vec<(usize, Vec<usize>)>,
    pub report: TakeReport,
    pub warning: Option<String>,
}

/// Plays take `t` on a character whose targets are `targets` (in document order) and whose
/// eye nodes are `eyes` (left, right).
pub fn play(
    t: &TakePlan,
    take: &Take,
    character: &str,
    targets: &[String],
    eyes: &[Option<EyeNode>; 2],
) -> Result<PlayedTake> {
    let (driven, m) = match_columns(&take.names, targets);
    let track = weight_track(&t.name, take, &driven).map_err(|message| Error::Mocap {
        path: t.file.clone(),
        line: None,
        column: None,
        message,
    })?;
    let head = match (&take.head, t.head_motion) {
        (Some(angles), true) => HeadTrack {
            times: track.times.clone(),
            poses: head::poses_from_angles(angles),
        },
        _ => HeadTrack {
            times: Vec::new(),
            poses: Vec::new(),
        },
    };
    let mut eye_tracks = Vec::new();
    let mut held = Vec::new();
    for (eye, angles) in eyes.iter().zip([&take.left_eye, &take.right_eye]) {
        if let (Some(e), Some(angles)) = (eye, angles) {
            if !e.looks.is_empty() {
                held.push((e.node, e.looks.clone()));
            }
            let poses = head::poses_from_angles(angles)
                .into_iter()
                .map(|mut p| {
                    // About the pivot: c + R (x − c).
                    p.translation = geom::sub(e.pivot, geom::mat_vec(&p.rotation, e.pivot));
                    p
                })
                .collect();
            eye_tracks.push((
                e.node,
                HeadTrack {
                    times: track.times.clone(),
                    poses,
                },
            ));
        }
    }
    let dropped: usize = take
        .times
        .windows(2)
        .map(|w| (((w[1] - w[0]) * take.rate_hz).round() as usize).saturating_sub(1))
        .fold(0usize, usize::saturating_add);
    let mut warning = None;
    if m.pairs.is_empty() {
        warning = Some(format!(
            "take `{}` drives no target of `{character}`: none of its {} columns names one (ARKit names match in any spelling)",
            t.name,
            take.names.len()
        ));
    } else if !m.unmatched_columns.is_empty() || !m.unmatched_targets.is_empty() {
        let list = |v: &[String]| {
            let shown: Vec<&str> = v.iter().take(6).map(String::as_str).collect();
            format!(
                "{}{}",
                shown.join(", "),
                if v.len() > 6 { ", …" } else { "" }
            )
        };
        let mut parts = Vec::new();
        if !m.unmatched_columns.is_empty() {
            parts.push(format!(
                "{} of its {} columns drive no target ({})",
                m.unmatched_columns.len(),
                take.names.len(),
                list(&m.unmatched_columns)
            ));
        }
        if !m.unmatched_targets.is_empty() {
            parts.push(format!(
                "{} ARKit targets have no column ({})",
                m.unmatched_targets.len(),
                list(&m.unmatched_targets)
            ));
        }
        warning = Some(format!(
            "take `{}` on `{character}`: {}",
            t.name,
            parts.join("; ")
        ));
    }
    let report = TakeReport {
        name: t.name.clone(),
        file: display(&t.file),
        frames: take.frame_count(),
        duration_s: take.times.last().copied().unwrap_or(0.0),
        rate_hz: take.rate_hz,
        dropped_frames: dropped,
        driven: m.pairs,
        unmatched_columns: m.unmatched_columns,
        unmatched_targets: m.unmatched_targets,
        head_motion: !head.times.is_empty(),
        eye_nodes: eye_tracks.len(),
    };
    Ok(PlayedTake {
        track,
        head,
        eyes: eye_tracks,
        held,
        report,
        warning,
    })
}
