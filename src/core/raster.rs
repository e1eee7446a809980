//! Orthographic visibility: which triangle is nearest a camera at each pixel. Shared by the
//! outer-surface test of the marker fit (`retarget::outer`) and the preview pictures
//! (`tools::preview`), so both see the same pixels. Plain `f64` in a fixed order.

use crate::core::geom::{self, M3, V3};

/// An orthographic camera: it looks along −z of its own frame; `rotation` maps world
/// vectors into that frame (rows: right, up, toward the viewer).
#[derive(Debug, Clone, PartialEq)]
pub struct Ortho {
    pub width: u32,
    pub height: u32,
    pub rotation: M3,
    /// World point drawn at the image centre.
    pub center: V3,
    /// Pixels per world unit.
    pub pixels_per_unit: f64,
}

impl Ortho {
    /// Centres `points` and scales them to fill the image, leaving `margin_px` pixels.
    pub fn fit(&mut self, points: &[V3], margin_px: f64) {
        if points.is_empty() {
            return;
        }
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for &p in points {
            let q = geom::mat_vec(&self.rotation, p);
            for c in 0..2 {
                lo[c] = lo[c].min(q[c]);
                hi[c] = hi[c].max(q[c]);
            }
        }
        let (w, h) = (self.width as f64, self.height as f64);
        let ext = [(hi[0] - lo[0]).max(1e-300), (hi[1] - lo[1]).max(1e-300)];
        let avail = [
            (w - 2.0 * margin_px).max(1.0),
            (h - 2.0 * margin_px).max(1.0),
        ];
        self.pixels_per_unit = (avail[0] / ext[0]).min(avail[1] / ext[1]);
        let mid_cam = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, 0.0];
        // Back to world: R is orthonormal, so R⁻¹ = Rᵀ.
        self.center = geom::mat_vec(&geom::transpose(&self.rotation), mid_cam);
    }

    /// Image coordinates of a world point: `(x, y)` in pixels (y down, pixel centres at
    /// +0.5) and depth (larger is nearer the viewer).
    pub fn project(&self, p: V3) -> V3 {
        let q = geom::mat_vec(&self.rotation, geom::sub(p, self.center));
        let s = self.pixels_per_unit;
        [
            self.width as f64 / 2.0 + q[0] * s,
            self.height as f64 / 2.0 - q[1] * s,
            q[2],
        ]
    }
}

/// Which triangle is nearest the viewer at each pixel (one sample per pixel, row-major;
/// `u32::MAX` where nothing is drawn), with the depth buffer. Ties go to the first
/// triangle in `triangles`.
pub fn nearest_surface(
    positions: &[V3],
    triangles: &[[u32; 3]],
    view: &Ortho,
) -> (Vec<f64>, Vec<u32>) {
    let (w, h) = (view.width as usize, view.height as usize);
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    let mut owner = vec![u32::MAX; w * h];
    let s: Vec<V3> = positions.iter().map(|&p| view.project(p)).collect();
    for (ti, t) in triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| s[i as usize]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if !(area.abs() > 1e-12) {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil().max(0.0) as usize).min(w - 1);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil().max(0.0) as usize).min(h - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let e = |p: V3, q: V3| (q[0] - p[0]) * (py - p[1]) - (q[1] - p[1]) * (px - p[0]);
                let (w0, w1, w2) = (e(b, c) / area, e(c, a) / area, e(a, b) / area);
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * a[2] + w1 * b[2] + w2 * c[2];
                let k = y * w + x;
                if z > depth[k] {
                    depth[k] = z;
                    owner[k] = ti as u32;
                }
            }
        }
    }
    (depth, owner)
}
