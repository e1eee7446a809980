//! Marker overlays: a mesh seen from several directions with named dots on it, hidden
//! dots left out (a marker behind the nose is not drawn over it).

use image::RgbaImage;

use super::{Rgb, View, canvas, depth_buffer, draw_text, fill_disc, render};
use crate::geom::{self, M3, V3};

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
            draw_text(&mut im, x + 4, y - 3, &d.label, d.label_colour, 1);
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
