//! `facebake bench --bake-case DIR`: writes a bake case of any size, so that whole bakes
//! (reading, cleaning, solving, writing) can be timed against the mesh size and the clip
//! length: the demo head at about `vertices` vertices, its marker map, the demo capture
//! played again and again to `frames` rows, and a recipe that bakes the whole take as one
//! clip, by default in `targets: basis` (the mode whose cost should not grow with the clip;
//! `keyshapes` and `frames` on request).
//! Everything comes from [`crate::tools::fixtures`]; nothing is read.

use std::path::{Path, PathBuf};

use crate::core::error::{Error, Result};
use crate::export::write;
use crate::pipeline::recipe::TargetsMode;
use crate::tools::fixtures;

/// What [`write_case`] wrote.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct BakeCase {
    pub recipe: PathBuf,
    /// Vertices of the head as written (the nearest the grid allows to the request).
    pub vertices: usize,
    pub frames: usize,
    /// Head columns and rows ([`fixtures::head_mesh`]).
    pub nu: usize,
    pub nv: usize,
}

/// The head grid with about `vertices` vertices, at the demo head's 4 : 3 aspect (4940
/// gives the demo head's 80 × 60). A grid of `nu` × `nv` has `nv (nu + 1) + nu` vertices
/// ([`fixtures::head_vertices`]), so with `nu = 4 nv / 3`: `4/3 nv² + 7/3 nv = vertices`.
pub fn grid_for(vertices: usize) -> (usize, usize) {
    let n = vertices as f64;
    let nv = ((-7.0 / 3.0 + (49.0 / 9.0 + 16.0 * n / 3.0).sqrt()) / (8.0 / 3.0)).round();
    let nv = (nv as usize).max(4);
    let nu = ((nv as f64 * 4.0 / 3.0).round() as usize).max(8);
    (nu, nv)
}

/// Writes `DIR/head.glb`, `DIR/head.markers.yaml`, `DIR/take.trc` and `DIR/recipe.yaml`
/// (output in `targets` mode).
pub fn write_case(
    dir: &Path,
    vertices: usize,
    frames: usize,
    targets: TargetsMode,
) -> Result<BakeCase> {
    if frames < 2 {
        return Err(Error::Usage(format!(
            "--frames {frames}: a bake case needs at least 2 frames (a neutral and one more)"
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let (nu, nv) = grid_for(vertices);
    let head = dir.join("head.glb");
    write::write_glb(&head, &fixtures::head_document(nu, nv)).map_err(|e| Error::io(&head, e))?;
    let map = dir.join("head.markers.yaml");
    write::write_atomic(&map, fixtures::marker_map_yaml(nu, nv).as_bytes())
        .map_err(|e| Error::io(&map, e))?;
    let trc = dir.join("take.trc");
    write::write_atomic(&trc, fixtures::capture_trc_frames(frames).as_bytes())
        .map_err(|e| Error::io(&trc, e))?;
    let n = fixtures::head_vertices(nu, nv);
    let recipe = dir.join("recipe.yaml");
    write::write_atomic(&recipe, recipe_text(n, frames, targets).as_bytes())
        .map_err(|e| Error::io(&recipe, e))?;
    Ok(BakeCase {
        recipe,
        vertices: n,
        frames,
        nu,
        nv,
    })
}

fn recipe_text(vertices: usize, frames: usize, targets: TargetsMode) -> String {
    let mode = targets.as_str();
    let solve = match targets {
        TargetsMode::Basis => {
            "\nsolve:\n  rotations: 0                          # basis mode stores the linear solve\n"
        }
        TargetsMode::Frames | TargetsMode::Keyshapes => "",
    };
    format!(
        "# A bake case written by `facebake bench --bake-case`: the demo head at {vertices} vertices,
# the demo capture ({take} frames) played again and again to {frames} frames, baked as one clip
# in `targets: {mode}`. Time it with:
#   /usr/bin/time -v facebake bake recipe.yaml --out out --report out/report.json
version: 1

characters:
  - name: head
    mesh: head.glb
    node: Head
    marker_file: head.markers.yaml

expressions:
  - name: take
    file: take.trc                      # 60 Hz, mm, Y up
    up_axis: y
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
    clips:
      - {{ name: take, frames: [0, {last}] }}
{solve}
output:
  format: glb
  targets: {mode}
  animations: true
",
        last = frames - 1,
        take = fixtures::CAPTURE_FRAMES
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_comes_near_the_request_and_the_demo_size_is_the_demo_head() {
        assert_eq!(grid_for(4940), (fixtures::HEAD_NU, fixtures::HEAD_NV));
        for n in [300, 1000, 8000, 50_000, 200_000] {
            let (nu, nv) = grid_for(n);
            let got = fixtures::head_vertices(nu, nv);
            assert_eq!(got, fixtures::head_mesh(nu, nv).positions.len());
            let off = (got as f64 - n as f64).abs() / n as f64;
            assert!(off < 0.05, "{n}: {nu} x {nv} gives {got}");
        }
    }
}
