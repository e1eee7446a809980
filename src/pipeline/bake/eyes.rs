//! A character's eyes (`characters[].eyes`): the nodes a take's eye angles turn, and the
//! eyeballs' own turn in the eyeLook targets. An eyeLook target at weight 1 turns its
//! side's eyeball about its centre by `eyes.look_degrees`, the same rotation a Live Link
//! Face take's eye angles of that size give, instead of leaving it where the skin around
//! it moves; the skin's part of the target is the solve's as for every target.

use serde_json::Value;

use crate::core::arkit;
use crate::core::error::{Error, Result};
use crate::core::geom::{self, M3, V3};
use crate::io::mesh::gltf_load::{Role, TargetAsset};
use crate::morph::scatter::Turn;
use crate::pipeline::recipe::plan::{CharacterPlan, Plan};
use crate::retarget::head;

/// A node a take's eye angles turn, and the point it turns about (its mesh space).
#[derive(Debug, Clone, PartialEq)]
pub struct EyeNode {
    pub node: usize,
    pub pivot: V3,
    /// The targets that turn it (its side's eyeLook targets, see [`turns`]); a take that
    /// turns the node by its angles holds these at 0 on it.
    pub looks: Vec<usize>,
}

/// The character's eye nodes (`eyes:`, left then right) in its document: each by name,
/// turning about the centre of its mesh's POSITION bounds ([`fit_pivots`] moves it to
/// the eyeball's centre where it can), or its origin without a mesh.
/// Errors are `(which, message)`, `which` 0 for left, 1 for right.
pub fn eye_nodes(
    json: &Value,
    names: &[Option<String>; 2],
) -> std::result::Result<[Option<EyeNode>; 2], (usize, String)> {
    let mut out = [None, None];
    for (side, name) in names.iter().enumerate() {
        let Some(name) = name else { continue };
        let nodes = json["nodes"].as_array().map(Vec::as_slice).unwrap_or(&[]);
        let found: Vec<usize> = (0..nodes.len())
            .filter(|&i| nodes[i]["name"].as_str() == Some(name.as_str()))
            .collect();
        let node = match found.as_slice() {
            [n] => *n,
            [] => return Err((side, format!("no node named `{name}` in the mesh file"))),
            _ => {
                return Err((side, format!("{} nodes are named `{name}`", found.len())));
            }
        };
        if nodes[node].get("matrix").is_some() {
            return Err((
                side,
                format!(
                    "node `{name}` has a `matrix`, and glTF animates only nodes given by translation, rotation and scale"
                ),
            ));
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        if let Some(m) = nodes[node]["mesh"].as_u64() {
            for p in json["meshes"][m as usize]["primitives"]
                .as_array()
                .into_iter()
                .flatten()
            {
                let Some(a) = p["attributes"]["POSITION"].as_u64() else {
                    continue;
                };
                let acc = &json["accessors"][a as usize];
                for c in 0..3 {
                    if let (Some(a), Some(b)) = (acc["min"][c].as_f64(), acc["max"][c].as_f64()) {
                        lo[c] = lo[c].min(a);
                        hi[c] = hi[c].max(b);
                    }
                }
            }
        }
        let pivot = if lo.iter().zip(&hi).all(|(a, b)| a <= b) {
            std::array::from_fn(|c| (lo[c] + hi[c]) / 2.0)
        } else {
            [0.0; 3]
        };
        out[side] = Some(EyeNode {
            node,
            pivot,
            looks: Vec::new(),
        });
    }
    Ok(out)
}

/// [`eye_nodes`] of character `ch` in its loaded target, their pivots fitted
/// ([`fit_pivots`]); errors at the recipe's key (`characters[i].eyes.left`).
pub fn resolve(
    plan: &Plan,
    ch: &CharacterPlan,
    asset: &TargetAsset,
) -> Result<[Option<EyeNode>; 2]> {
    let mut eyes = eye_nodes(&asset.json, &ch.eyes).map_err(|(side, message)| {
        let i = plan
            .characters
            .iter()
            .position(|c| c.name == ch.name)
            .unwrap_or(0);
        Error::RecipeKey {
            path: plan.recipe_path.clone(),
            key: format!("characters[{i}].eyes.{}", ["left", "right"][side]),
            message,
        }
    })?;
    fit_pivots(asset, &mut eyes);
    Ok(eyes)
}

/// The `rigid` parts placed by eye node `node`: what turns.
fn eye_parts(asset: &TargetAsset, node: usize) -> impl Iterator<Item = usize> + '_ {
    (0..asset.parts.len()).filter(move |&p| {
        asset.parts[p].node == Some(node) && matches!(asset.parts[p].role, Role::Rigid(_))
    })
}

/// Moves each eye's pivot to the centre of the sphere fitted to the vertices of its
/// node's `rigid` primitives, when they lie on one ([`geom::fit_sphere`]): an eyeball's
/// centre even when its mesh is a front half or has a cornea. Otherwise the pivot stays
/// the centre of the mesh's bounds.
fn fit_pivots(asset: &TargetAsset, eyes: &mut [Option<EyeNode>; 2]) {
    for eye in eyes.iter_mut().flatten() {
        let points: Vec<V3> = eye_parts(asset, eye.node)
            .flat_map(|p| asset.parts[p].positions.iter().copied())
            .collect();
        if let Some((c, _)) = geom::fit_sphere(&points) {
            eye.pivot = c;
        }
    }
}

/// The eye (0 left, 1 right) an ARKit eyeLook target turns (its name in any spelling) and
/// its angles `[yaw, pitch, roll]` at weight 1 for a turn of `angle` radians, in Live Link
/// Face's convention: pitch down, yaw toward the face's right (so the left eye looks in
/// and the right one out).
pub fn look_angles(name: &str, angle: f64) -> Option<(usize, [f64; 3])> {
    let n = arkit::canonical(name)?;
    let rest = n.strip_prefix("eyeLook")?;
    let (dir, side) = if let Some(d) = rest.strip_suffix("Left") {
        (d, 0)
    } else {
        (rest.strip_suffix("Right")?, 1)
    };
    // In and out are toward and away from the nose: mirrored between the eyes.
    let toward_right = if side == 0 { angle } else { -angle };
    let angles = match dir {
        "Up" => [0.0, -angle, 0.0],
        "Down" => [0.0, angle, 0.0],
        "In" => [toward_right, 0.0, 0.0],
        "Out" => [-toward_right, 0.0, 0.0],
        _ => return None,
    };
    Some((side, angles))
}

/// The eyeballs' turns in the targets `names` (in order) by `angle` radians: one [`Turn`]
/// per rigid part on each eye node, and each eye's look targets recorded in `eyes`.
/// Returns the turns and a warning per eye that has look targets but no rigid part to
/// turn (its primitives are excluded, or deformed with the skin).
pub fn turns(
    asset: &TargetAsset,
    eyes: &mut [Option<EyeNode>; 2],
    names: &[String],
    angle: f64,
) -> (Vec<Turn>, Vec<String>) {
    let mut out = Vec::new();
    let mut warnings = Vec::new();
    if angle == 0.0 {
        return (out, warnings);
    }
    let looks: Vec<Option<(usize, M3)>> = names
        .iter()
        .map(|n| {
            let (side, angles) = look_angles(n, angle)?;
            Some((side, head::poses_from_angles(&[angles])[0].rotation))
        })
        .collect();
    for (side, eye) in eyes.iter_mut().enumerate() {
        let Some(eye) = eye else { continue };
        eye.looks = (0..names.len())
            .filter(|&t| looks[t].is_some_and(|l| l.0 == side))
            .collect();
        if eye.looks.is_empty() {
            continue;
        }
        let rotations: Vec<Option<M3>> = looks
            .iter()
            .map(|l| l.filter(|l| l.0 == side).map(|l| l.1))
            .collect();
        let parts: Vec<usize> = eye_parts(asset, eye.node).collect();
        if parts.is_empty() {
            let name = asset.json["nodes"][eye.node]["name"]
                .as_str()
                .unwrap_or("?");
            warnings.push(format!(
                "the eyeLook targets do not turn node `{name}`: none of its primitives is a `rigid` part (add `{{ node: {name}, role: rigid, markers: [...] }}` to `primitives:`, with markers that follow the skull)"
            ));
            eye.looks.clear();
            continue;
        }
        out.extend(parts.into_iter().map(|part| Turn {
            part,
            pivot: eye.pivot,
            rotations: rotations.clone(),
        }));
    }
    (out, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the eye's forward axis (+Z) points after the turn.
    fn gaze(name: &str) -> (usize, V3) {
        let (side, a) = look_angles(name, 30f64.to_radians()).unwrap();
        let r = head::poses_from_angles(&[a])[0].rotation;
        (side, geom::mat_vec(&r, [0.0, 0.0, 1.0]))
    }

    #[test]
    fn look_targets_turn_their_own_eye_the_way_they_say() {
        // +X is the face's left, +Y up, +Z forward.
        let (s, g) = gaze("eyeLookUpLeft");
        assert!(s == 0 && g[1] > 0.4 && g[0].abs() < 1e-12, "{g:?}");
        let (s, g) = gaze("EyeLookDownRight");
        assert!(s == 1 && g[1] < -0.4, "{g:?}");
        // In: toward the nose, which is to the left eye's right (−X) and the right eye's left.
        let (s, g) = gaze("eyeLookIn_L");
        assert!(s == 0 && g[0] < -0.4 && g[1].abs() < 1e-12, "{g:?}");
        let (s, g) = gaze("eyeLookInRight");
        assert!(s == 1 && g[0] > 0.4, "{g:?}");
        let (s, g) = gaze("eyeLookOutLeft");
        assert!(s == 0 && g[0] > 0.4, "{g:?}");
        let (_, g) = gaze("eyeLookOutRight");
        assert!(g[0] < -0.4, "{g:?}");
        // The turn is the angle asked for.
        assert!((geom::dot(g, [0.0, 0.0, 1.0]) - 30f64.to_radians().cos()).abs() < 1e-12);
        assert_eq!(look_angles("eyeBlinkLeft", 0.5), None);
        assert_eq!(look_angles("jawOpen", 0.5), None);
    }
}
