//! The outer surface of a face: triangles a camera in front of the face can see.
//!
//! Scanned and modelled heads carry surfaces a marker can never sit on: the mouth bag
//! behind the lips, the walls of the eye sockets, the inside of the head seen through the
//! neck. The nearest surface point of a marker that floats a few millimetres off the skin
//! can lie on one of them. A triangle counts as outer when it is the nearest surface at
//! some pixel of an orthographic view from a cone of directions around the face's forward
//! axis (so the inside of the head, seen only from below through the neck, does not
//! count); a triangle too small to own a pixel counts when all three of its corners lie on
//! visible triangles.

use crate::core::geom::{self, V3};
use crate::core::raster::{self, Ortho};
use crate::io::mesh::TargetMesh;

/// Directions of the views: forward, and rings at 20°, 40° and 60° around it.
fn directions(forward: V3, up: V3) -> Vec<V3> {
    let z = geom::normalize(forward);
    let x = geom::normalize(geom::cross(up, z));
    let y = geom::cross(z, x);
    let mut out = vec![z];
    for (tilt_deg, count) in [(20.0f64, 6), (40.0, 10), (60.0, 14)] {
        let (st, ct) = tilt_deg.to_radians().sin_cos();
        for k in 0..count {
            let a = 2.0 * std::f64::consts::PI * k as f64 / count as f64;
            let d = geom::add(
                geom::scale(z, ct),
                geom::add(geom::scale(x, st * a.cos()), geom::scale(y, st * a.sin())),
            );
            out.push(geom::normalize(d));
        }
    }
    out
}

/// Which triangles of `mesh` are outer (see the module docs); `pixels` is the size of
/// each square view.
pub fn outer_triangles(mesh: &TargetMesh, forward: V3, up: V3, pixels: u32) -> Vec<bool> {
    let mut seen = vec![false; mesh.triangles.len()];
    for d in directions(forward, up) {
        // Camera frame: toward the viewer = d.
        let helper = if geom::cross(up, d) == [0.0; 3] {
            [1.0, 0.0, 0.0]
        } else {
            up
        };
        let x = geom::normalize(geom::cross(helper, d));
        let y = geom::cross(d, x);
        let mut view = Ortho {
            width: pixels.max(1),
            height: pixels.max(1),
            rotation: [x, y, d],
            center: [0.0; 3],
            pixels_per_unit: pixels.max(1) as f64 / 2.0,
        };
        view.fit(&mesh.positions, 2.0);
        let (_, owner) = raster::nearest_surface(&mesh.positions, &mesh.triangles, &view);
        for t in owner {
            if t != u32::MAX {
                seen[t as usize] = true;
            }
        }
    }
    let mut vertex_seen = vec![false; mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if seen[t] {
            for &v in tri {
                vertex_seen[v as usize] = true;
            }
        }
    }
    mesh.triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| seen[t] || tri.iter().all(|&v| vertex_seen[v as usize]))
        .collect()
}
