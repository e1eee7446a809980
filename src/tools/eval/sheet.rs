//! The contact sheet (the seed paper's figure 4 as a measurement): one row for the ground
//! truth and one per method, one column per expression; each cell is a shaded render
//! beside a per-vertex heat map (error for the methods, true motion for the truth row),
//! on fixed colour scales printed on the sheet.

use image::RgbaImage;

use super::compute::Kept;
use crate::core::geom::{self, V3};
use crate::tools::preview::markers::Dot;
use crate::tools::preview::{self, Shading, View, font};

/// Layout and scales of a sheet.
#[derive(Debug, Clone, PartialEq)]
pub struct SheetOptions {
    pub title: String,
    pub cell_height: u32,
    pub error_scale_mm: f64,
    pub motion_scale_mm: f64,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
}

const INK: [u8; 4] = [40, 40, 40, 255];
const FAINT: [u8; 4] = [110, 110, 110, 255];
const PAPER: [u8; 4] = [255, 255, 255, 255];
const PAD: u32 = 6;

/// The rest positions moved by `u`.
pub(super) fn displaced(rest: &[V3], u: &[V3]) -> Vec<V3> {
    rest.iter().zip(u).map(|(&p, &d)| geom::add(p, d)).collect()
}

/// `text` centred in the `w` pixels from `x0`, at height `y`.
/// The light grey block that stands in for a cell whose solve failed (both sheets).
pub(super) fn failed_cell(img: &mut RgbaImage, x0: u32, y0: u32, w: u32, h: u32) {
    preview::fill_rect(img, x0 as i64, y0 as i64, w, h, [225, 225, 225, 255]);
}

pub(super) fn centred_text(
    img: &mut RgbaImage,
    x0: u32,
    w: u32,
    y: u32,
    text: &str,
    c: [u8; 4],
    s: u32,
) {
    let tw = font::text_width(text, s);
    let x = x0 as i64 + (w as i64 - tw as i64) / 2;
    preview::draw_text(img, x, y as i64, text, c, s);
}

fn rms_mm(a: &[V3], b: &[V3]) -> (f64, f64) {
    let mut s = 0.0;
    let mut m: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        let e = geom::dist(*x, *y);
        s += e * e;
        m = m.max(e);
    }
    ((s / a.len().max(1) as f64).sqrt() * 1e3, m * 1e3)
}

/// Draws the sheet. `names[k]` labels kept expression k; `rows` are indices into
/// `kept.solved` (the methods drawn, in order).
pub fn contact_sheet(
    kept: &Kept,
    names: &[String],
    rows: &[usize],
    opts: &SheetOptions,
) -> RgbaImage {
    let ch = opts.cell_height;
    let (cw, shaded, heat) = cameras(kept, opts);
    let row_labels: Vec<String> = std::iter::once("TRUTH".to_string())
        .chain(rows.iter().map(|&r| kept.solved[r].0.to_uppercase()))
        .collect();
    let label_w = row_labels
        .iter()
        .map(|l| font::text_width(l, 2))
        .max()
        .unwrap_or(0)
        + 2 * PAD;
    let block_w = 2 * cw + 2;
    let ncol = names.len() as u32;
    let width = label_w + ncol * (block_w + PAD) + PAD;
    let title_h = 7 * 2 + 2 * PAD;
    let head_h = 7 * 2 + PAD;
    let caption_h = 7 + 5;
    let row_h = ch + caption_h + PAD;
    let legend_h = 10 + 7 + 3 * PAD + 7;
    let height = title_h + head_h + row_labels.len() as u32 * row_h + legend_h;
    let mut img = preview::canvas(width, height, PAPER);

    preview::draw_text(
        &mut img,
        PAD as i64,
        PAD as i64,
        &opts.title.to_uppercase(),
        INK,
        2,
    );
    for (k, name) in names.iter().enumerate() {
        let x0 = label_w + k as u32 * (block_w + PAD);
        let up = name.to_uppercase();
        let tw = font::text_width(&up, 2);
        let x = x0 as i64 + (block_w as i64 - tw as i64) / 2;
        preview::draw_text(&mut img, x, title_h as i64, &up, INK, 2);
    }

    let cells = Cells {
        kept,
        rows,
        opts,
        ch,
        cw,
        block_w,
        shaded,
        heat,
    };
    for (r, label) in row_labels.iter().enumerate() {
        let y0 = title_h + head_h + r as u32 * row_h;
        preview::draw_text(
            &mut img,
            PAD as i64,
            (y0 + ch / 2 - 7) as i64,
            label,
            INK,
            2,
        );
        for k in 0..names.len() {
            let x0 = label_w + k as u32 * (block_w + PAD);
            cells.draw(&mut img, r, k, x0, y0);
        }
    }

    legend(
        &mut img,
        label_w as i64,
        (height - legend_h + PAD) as i64,
        opts,
    );
    img
}

/// One camera for every cell, framed on the rest mesh and every true expression: the
/// cell width that fits its aspect, the shaded view and the heat-map view.
fn cameras(kept: &Kept, opts: &SheetOptions) -> (u32, View, View) {
    let ch = opts.cell_height;
    let mut frame_pts = kept.rest.clone();
    for u in &kept.truth {
        frame_pts.extend(displaced(&kept.rest, u));
    }
    let probe = View::new(ch, ch).looking(opts.yaw_deg, opts.pitch_deg);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &p in &frame_pts {
        let q = geom::mat_vec(&probe.rotation, p);
        for c in 0..2 {
            lo[c] = lo[c].min(q[c]);
            hi[c] = hi[c].max(q[c]);
        }
    }
    let aspect = ((hi[0] - lo[0]) / (hi[1] - lo[1]).max(1e-300)).clamp(0.25, 4.0);
    let cw = ((ch as f64 * aspect).round() as u32).max(16);
    let shaded = View::new(cw, ch)
        .looking(opts.yaw_deg, opts.pitch_deg)
        .fit(&frame_pts, 3.0);
    let mut heat = shaded.clone().with_shading(Shading::Gouraud);
    heat.ambient = 0.6;
    (cw, shaded, heat)
}

/// What every cell is drawn from: the kept fields, the rows drawn, the scales, the cell
/// sizes and the two cameras.
struct Cells<'a> {
    kept: &'a Kept,
    rows: &'a [usize],
    opts: &'a SheetOptions,
    ch: u32,
    cw: u32,
    block_w: u32,
    shaded: View,
    heat: View,
}

impl Cells<'_> {
    /// Cell (row `r`, expression `k`) at `(x0, y0)`: the render and its heat map side by
    /// side (a grey block when the method failed), the caption below.
    fn draw(&self, img: &mut RgbaImage, r: usize, k: usize, x0: u32, y0: u32) {
        let (kept, rows) = (self.kept, self.rows);
        let truth_pos = displaced(&kept.rest, &kept.truth[k]);
        let (render, field, scale, caption) = self.content(r, k, &truth_pos);
        match (render, field) {
            (Some(im), Some(values)) => {
                preview::blit(img, &im, x0 as i64, y0 as i64);
                // The heat map is drawn on the deformed shape it describes.
                let shape = if r == 0 {
                    truth_pos.clone()
                } else {
                    let solved = kept.solved[rows[r - 1]].1.as_ref().unwrap();
                    displaced(&kept.rest, &solved[k])
                };
                let colours = preview::heat_colours(&values, scale);
                let hm = preview::render(&shape, &kept.triangles, Some(&colours), &self.heat);
                preview::blit(img, &hm, (x0 + self.cw + 2) as i64, y0 as i64);
            }
            _ => failed_cell(img, x0, y0, self.block_w, self.ch),
        }
        centred_text(img, x0, self.block_w, y0 + self.ch + 3, &caption, FAINT, 1);
    }

    /// What cell (r, k) shows: the render, the per-vertex values of its heat map, their
    /// scale and the caption. Row 0 is the truth (motion, markers drawn); the others a
    /// method's error against it, or nothing when the method failed.
    fn content(
        &self,
        r: usize,
        k: usize,
        truth_pos: &[V3],
    ) -> (Option<RgbaImage>, Option<Vec<f64>>, f64, String) {
        let (kept, opts, shaded) = (self.kept, self.opts, &self.shaded);
        let truth = &kept.truth[k];
        if r == 0 {
            let motion: Vec<f64> = truth.iter().map(|&u| geom::norm(u) * 1e3).collect();
            let (rms, max) = rms_mm(truth_pos, &kept.rest);
            let mut im = preview::render(truth_pos, &kept.triangles, None, shaded);
            for (m, d) in kept.markers.iter().zip(&kept.marker_motion[k]) {
                let p = shaded.project(geom::add(*m, *d));
                preview::fill_disc(&mut im, p[0], p[1], 1.6, [20, 20, 20, 255]);
            }
            (
                Some(im),
                Some(motion),
                opts.motion_scale_mm,
                format!("MOTION RMS {rms:.2} MAX {max:.1}"),
            )
        } else {
            match &kept.solved[self.rows[r - 1]].1 {
                None => (None, None, 0.0, "FAILED".to_string()),
                Some(solved) => {
                    let pos = displaced(&kept.rest, &solved[k]);
                    let err: Vec<f64> = pos
                        .iter()
                        .zip(truth_pos)
                        .map(|(a, b)| geom::dist(*a, *b) * 1e3)
                        .collect();
                    let (rms, max) = rms_mm(&pos, truth_pos);
                    (
                        Some(preview::render(&pos, &kept.triangles, None, shaded)),
                        Some(err),
                        opts.error_scale_mm,
                        format!("RMS {rms:.2} MAX {max:.1}"),
                    )
                }
            }
        }
    }
}

/// The legend at `(lx, ly)`: the colour bar with its ticks and what the two scales mean.
fn legend(img: &mut RgbaImage, lx: i64, ly: i64, opts: &SheetOptions) {
    let bar_w = 256u32;
    for x in 0..bar_w {
        let c = preview::viridis(x as f64 / (bar_w - 1) as f64);
        preview::fill_rect(img, lx + x as i64, ly, 1, 10, [c[0], c[1], c[2], 255]);
    }
    let ty = ly + 10 + 3;
    for f in [0.0, 0.5, 1.0] {
        let x = lx + (f * (bar_w - 1) as f64).round() as i64;
        preview::fill_rect(img, x, ly + 10, 1, 3, INK);
    }
    let e = opts.error_scale_mm;
    let m = opts.motion_scale_mm;
    preview::draw_text(img, lx, ty, "0", INK, 1);
    let mid = format!("{} / {}", trim(e / 2.0), trim(m / 2.0));
    preview::draw_text(
        img,
        lx + (bar_w / 2) as i64 - font::text_width(&mid, 1) as i64 / 2,
        ty,
        &mid,
        INK,
        1,
    );
    let top = format!("{} / {} MM", trim(e), trim(m));
    preview::draw_text(
        img,
        lx + bar_w as i64 - font::text_width(&top, 1) as i64,
        ty,
        &top,
        INK,
        1,
    );
    let text = format!(
        "LEFT: SHADED RENDER. RIGHT: PER-VERTEX ERROR |V - V_TRUE|, 0-{} MM (TRUTH ROW: MOTION |V_TRUE - V_REST|, 0-{} MM; DOTS: MARKERS). CLAMPED ABOVE.",
        trim(e),
        trim(m)
    );
    preview::draw_text(
        img,
        lx + bar_w as i64 + 2 * PAD as i64,
        ly + 1,
        &text,
        INK,
        1,
    );
}

/// `x` with at most two decimals and no trailing zeros.
pub(super) fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A picture of where the markers sit: a front view and a three-quarter view of the rest
/// mesh, markers as red dots labelled with their names; `colours` tint the surface (e.g.
/// the far region).
pub fn marker_preview(
    rest: &[V3],
    triangles: &[[u32; 3]],
    markers: &[(String, V3)],
    colours: Option<&[preview::Rgb]>,
    height: u32,
    title: &str,
) -> RgbaImage {
    let dots: Vec<Dot> = markers
        .iter()
        .map(|(name, p)| Dot {
            label: name.clone(),
            position: *p,
            colour: [200, 20, 20, 255],
            label_colour: [20, 20, 120, 255],
            radius: 2.5,
        })
        .collect();
    preview::markers::marker_sheet(
        rest,
        triangles,
        colours,
        &dots,
        None,
        None,
        &[0.0, 50.0],
        height,
        title,
    )
}
