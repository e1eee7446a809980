//! Marker overlays: a mesh seen from several directions with named dots on it, hidden
//! dots left out (a marker behind the nose is not drawn over it).

use image::RgbaImage;

use super::{Rgb, View, canvas, depth_buffer, draw_text, fill_disc, font, render};
use crate::core::geom::{self, M3, V3};

const INK: [u8; 4] = [40, 40, 40, 255];
const PAPER: [u8; 4] = [255, 255, 255, 255];
const PAD: u32 = 6;

/// One labelled dot.
#[derive(Debug, Clone, PartialEq)]
pub struct Dot {
    pub label: String,
    pub position: V3,
    /// Dot colour; the label is drawn in `label_colour`.
    pub colour: [u8; 4],
    pub label_colour: [u8; 4],
    /// Radius in pixels.
    pub radius: f64,
}

/// A sheet of views side by side under a title: each view turns the camera by `yaw_deg`
/// about the frame's up axis. `frame` is the world → camera rotation of the front view
/// (rows: image right, image up, toward the viewer); `None` looks down −z with +y up.
/// `colours` tint the surface per vertex. `focus`: frame these points (with a margin of a
/// sixth of the picture) instead of the whole mesh, e.g. the markers of a head with
/// shoulders.
#[allow(clippy::too_many_arguments)]
pub fn marker_sheet(
    positions: &[V3],
    triangles: &[[u32; 3]],
    colours: Option<&[Rgb]>,
    dots: &[Dot],
    frame: Option<&M3>,
    focus: Option<&[V3]>,
    yaws_deg: &[f64],
    height: u32,
    title: &str,
) -> RgbaImage {
    let frame = frame.copied().unwrap_or(geom::IDENTITY);
    let framed = focus.unwrap_or(positions);
    let margin = if focus.is_some() {
        height as f64 / 6.0
    } else {
        12.0
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &p in framed {
        let q = geom::mat_vec(&frame, p);
        for c in 0..2 {
            lo[c] = lo[c].min(q[c]);
            hi[c] = hi[c].max(q[c]);
        }
    }
    let aspect = ((hi[0] - lo[0]) / (hi[1] - lo[1]).max(1e-300)).clamp(0.25, 4.0);
    let w = ((height as f64 * aspect * 1.15).round() as u32).max(16);
    let title_h = 7 * 2 + 2 * PAD;
    let mut img = canvas(
        yaws_deg.len() as u32 * (w + PAD) + PAD,
        height + title_h + PAD,
        PAPER,
    );
    draw_text(
        &mut img,
        PAD as i64,
        PAD as i64,
        &title.to_uppercase(),
        INK,
        2,
    );
    for (k, &yaw) in yaws_deg.iter().enumerate() {
        let mut view = View::new(w, height).looking(yaw, 0.0);
        view.rotation = geom::mat_mul(&view.rotation, &frame);
        let view = view.fit(framed, margin);
        let mut im = render(positions, triangles, colours, &view);
        // Dots hidden behind the surface are not drawn: compare with a depth probe.
        let depth = depth_buffer(positions, triangles, &view);
        let mut shown = Vec::new();
        for d in dots {
            let q = view.project(d.position);
            let (x, y) = (q[0].floor() as i64, q[1].floor() as i64);
            if x < 0 || y < 0 || x >= w as i64 || y >= height as i64 {
                continue;
            }
            let z = depth[y as usize * w as usize + x as usize];
            if q[2] < z - 2.0 / view.pixels_per_unit {
                continue;
            }
            fill_disc(&mut im, q[0], q[1], d.radius, d.colour);
            shown.push((x, y, d));
        }
        let anchors: Vec<(i64, i64, u32)> = shown
            .iter()
            .map(|&(x, y, d)| (x, y, font::text_width(&d.label, 1)))
            .collect();
        let size = (w as i64, height as i64);
        for ((lx, ly), &(_, _, d)) in place_labels(&anchors, size).into_iter().zip(&shown) {
            draw_text(&mut im, lx, ly, &d.label, d.label_colour, 1);
        }
        super::blit(
            &mut img,
            &im,
            (PAD + k as u32 * (w + PAD)) as i64,
            title_h as i64,
        );
    }
    img
}

/// Text height of a label (the font's 7 rows at scale 1).
const LABEL_H: i64 = 7;

/// Where to draw the labels of dots at `(x, y)` whose text is `w` pixels wide, in a
/// `width` × `height` picture: for each, the first of a few places around its dot (right,
/// left, above, below, then one and two rows up and down on either side) that covers no
/// label placed before it, no dot and no edge; else the place that covers least (text cut
/// off by the edge counting a hundredfold). Placed top to bottom, then left to right, so
/// the result does not depend on the order of the dots.
fn place_labels(dots: &[(i64, i64, u32)], (width, height): (i64, i64)) -> Vec<(i64, i64)> {
    type Rect = (i64, i64, i64, i64); // x0, y0, x1, y1 (exclusive)
    let dot_boxes: Vec<Rect> = dots
        .iter()
        .map(|&(x, y, _)| (x - 2, y - 2, x + 3, y + 3))
        .collect();
    let mut order: Vec<usize> = (0..dots.len()).collect();
    order.sort_by_key(|&i| (dots[i].1, dots[i].0, i));
    let mut placed: Vec<Rect> = Vec::new();
    let mut at = vec![(0, 0); dots.len()];
    for i in order {
        let (x, y, w) = dots[i];
        let w = w as i64;
        let (right, left, row) = (x + 4, x - 4 - w, LABEL_H + 2);
        // The label's box with a pixel of margin.
        let rect =
            |(lx, ly): (i64, i64)| -> Rect { (lx - 1, ly - 1, lx + w + 1, ly + LABEL_H + 1) };
        let mut candidates = vec![
            (right, y - 3),
            (left, y - 3),
            (x - w / 2, y - 4 - LABEL_H),
            (x - w / 2, y + 5),
        ];
        for k in 1..=2 {
            for side in [right, left] {
                candidates.extend([(side, y - 3 - k * row), (side, y - 3 + k * row)]);
            }
        }
        let covered = |&place: &(i64, i64)| -> i64 {
            let r = rect(place);
            let area = |b: Rect| {
                (r.2.min(b.2) - r.0.max(b.0)).max(0) * (r.3.min(b.3) - r.1.max(b.1)).max(0)
            };
            let inside = area((0, 0, width, height));
            let off = (r.2 - r.0) * (r.3 - r.1) - inside;
            100 * off
                + placed
                    .iter()
                    .chain(&dot_boxes)
                    .map(|&b| area(b))
                    .sum::<i64>()
        };
        let (lx, ly) = candidates
            .iter()
            .copied()
            .min_by_key(|c| covered(c))
            .expect("candidates");
        placed.push(rect((lx, ly)));
        at[i] = (lx, ly);
    }
    at
}

#[cfg(test)]
mod tests {
    use super::place_labels;

    #[test]
    fn labels_of_close_dots_do_not_cover_each_other() {
        // Three dots in a row 10 px apart, labels 40 px wide: right of each would overlap.
        let dots = [(100, 100, 40), (110, 100, 40), (120, 100, 40)];
        let at = place_labels(&dots, (400, 300));
        for a in 0..3 {
            for b in a + 1..3 {
                let (pa, pb) = (at[a], at[b]);
                let apart = pa.0 + 40 <= pb.0 || pb.0 + 40 <= pa.0 || (pa.1 - pb.1).abs() >= 7;
                assert!(apart, "{a} at {pa:?}, {b} at {pb:?}");
            }
        }
        // A lone dot keeps its label on its right; at the right edge, on its left.
        assert_eq!(place_labels(&[(50, 60, 30)], (400, 300)), [(54, 57)]);
        assert_eq!(place_labels(&[(390, 60, 30)], (400, 300)), [(356, 57)]);
    }
}
