//! A weight take on a character's targets: each column drives the targets of the same
//! name, ARKit names matched in any spelling (`eyeBlinkLeft`, `EyeBlinkLeft`,
//! `eyeBlink_L`), other names exactly; a column of a shape a template splits in halves
//! (ICT-FaceKit's `browInnerUp_L`, `browInnerUp_R`) drives both halves. Targets no column
//! drives stay at 0 in the take's animation.

use crate::core::arkit::{Match, identify};
use crate::io::take::Take;

use super::WeightTrack;

/// Which column drives which target, and what is left over.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct TakeMatch {
    /// `(column, target)`, in target order.
    pub pairs: Vec<(String, String)>,
    /// Columns that drive no target, in file order.
    pub unmatched_columns: Vec<String>,
    /// Targets with an ARKit name that no column drives, in target order.
    pub unmatched_targets: Vec<String>,
}

/// What names are compared by: the ARKit shape `name` spells (or is a half of), else
/// `name`.
fn key(name: &str) -> &str {
    match identify(name) {
        Some(Match::Whole(a) | Match::Half(a, _)) => a,
        None => name,
    }
}

/// The column driving each target (`None`: held at 0), and the match as reported. A
/// target two columns could drive takes the first.
pub fn match_columns(columns: &[String], targets: &[String]) -> (Vec<Option<usize>>, TakeMatch) {
    let mut used = vec![false; columns.len()];
    let mut m = TakeMatch::default();
    let driven: Vec<Option<usize>> = targets
        .iter()
        .map(|t| {
            let c = columns.iter().position(|c| key(c) == key(t));
            match c {
                Some(c) => {
                    used[c] = true;
                    m.pairs.push((columns[c].clone(), t.clone()));
                }
                None if identify(t).is_some() => m.unmatched_targets.push(t.clone()),
                None => {}
            }
            c
        })
        .collect();
    m.unmatched_columns = columns
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(c, _)| c.clone())
        .collect();
    (driven, m)
}

/// The take as a weights track over `driven.len()` targets: a key at every row's time,
/// each driven weight the f32 nearest the file's value, the others 0. Fails when two rows
/// are closer in time than f32 seconds tell apart (glTF keys must increase).
pub fn weight_track(
    name: &str,
    take: &Take,
    driven: &[Option<usize>],
) -> Result<WeightTrack, String> {
    let times: Vec<f32> = take.times.iter().map(|&t| t as f32).collect();
    if let Some(i) = times.windows(2).position(|w| !(w[1] > w[0])) {
        return Err(format!(
            "frames {} and {} ({:.9} s and {:.9} s) fall on one f32 key time",
            i + 1,
            i + 2,
            take.times[i],
            take.times[i + 1]
        ));
    }
    let k = driven.len();
    let mut weights = vec![0.0f32; times.len() * k];
    for (t, row) in weights
        .chunks_exact_mut(k.max(1))
        .enumerate()
        .take(times.len())
    {
        for (j, c) in driven.iter().enumerate() {
            if let Some(c) = *c {
                row[j] = take.weight(t, c) as f32;
            }
        }
    }
    Ok(WeightTrack {
        name: name.to_string(),
        times,
        weights,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn columns_match_targets_in_any_spelling() {
        let columns = s(&["EyeBlinkLeft", "JawOpen", "Extra", "MouthSmileLeft"]);
        let targets = s(&["jawOpen", "happiness", "eyeBlink_L", "Extra", "browInnerUp"]);
        let (driven, m) = match_columns(&columns, &targets);
        assert_eq!(driven, [Some(1), None, Some(0), Some(2), None]);
        assert_eq!(m.unmatched_columns, ["MouthSmileLeft"]);
        assert_eq!(m.unmatched_targets, ["browInnerUp"]);
        // Both halves of a shape the template splits follow its column.
        let columns = s(&["BrowInnerUp", "CheekPuff"]);
        let targets = s(&["browInnerUp_L", "browInnerUp_R", "cheekPuff"]);
        assert_eq!(
            match_columns(&columns, &targets).0,
            [Some(0), Some(0), Some(1)]
        );
        assert_eq!(m.pairs[0], ("JawOpen".to_string(), "jawOpen".to_string()));
    }
}
