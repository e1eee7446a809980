//! Full-size renders of a capture eval: every clip at its apex, two rows of the eval
//! (the plain method and the default) side by side, from the front and from three
//! quarters, shaded grey under a raking light so that folds and lumps show.

use image::RgbaImage;

use super::capture_sheet::{self, CaptureSheet, Options};
use super::sheet::{centred_text, displaced, failed_cell};
use crate::tools::preview::{self, Shading, font};

const INK: [u8; 4] = [40, 40, 40, 255];
const PAPER: [u8; 4] = [255, 255, 255, 255];
const PAD: u32 = 8;

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    pub title: String,
    /// Height of one render, pixels.
    pub height: u32,
    /// Row labels to compare (in this order, left to right in each view).
    pub rows: Vec<String>,
    /// The second view's yaw from the face front, degrees.
    pub three_quarter_deg: f64,
}

/// One picture: a band per clip; in each band the compared rows from the front, then
/// the same from three quarters. Err when a row is not in the sheet or the camera
/// cannot be set.
pub fn draw(sheet: &CaptureSheet, opts: &RenderOptions) -> Result<RgbaImage, String> {
    let rows: Vec<usize> = opts
        .rows
        .iter()
        .map(|l| {
            sheet
                .rows
                .iter()
                .position(|r| &r.label == l)
                .ok_or_else(|| format!("no row `{l}` to render"))
        })
        .collect::<Result<_, _>>()?;
    let views = [0.0, opts.three_quarter_deg]
        .iter()
        .map(|&yaw| {
            let o = Options {
                title: String::new(),
                cell_height: opts.height,
                motion_scale_mm: 1.0,
                yaw_deg: yaw,
                pitch_deg: 0.0,
            };
            capture_sheet::camera(sheet, &o).map(|(mut v, w)| {
                v.shading = Shading::Gouraud;
                v.base_colour = [200, 200, 200];
                v.ambient = 0.15;
                v.light = [-0.55, 0.65, 0.55];
                (v, w)
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let head_h = 7 * 2 + 2 * PAD;
    let title_h = 7 * 3 + 2 * PAD;
    let band_h = head_h + opts.height + PAD;
    let width: u32 = PAD
        + views
            .iter()
            .map(|(_, w)| rows.len() as u32 * (w + PAD) + PAD)
            .sum::<u32>();
    let height = title_h + sheet.columns.len() as u32 * band_h;
    let mut img = preview::canvas(width, height, PAPER);
    preview::draw_text(
        &mut img,
        PAD as i64,
        PAD as i64,
        &opts.title.to_uppercase(),
        INK,
        3,
    );
    for (k, c) in sheet.columns.iter().enumerate() {
        let y0 = title_h + k as u32 * band_h;
        let mut x = PAD;
        for (vi, (view, w)) in views.iter().enumerate() {
            for &r in &rows {
                let row = &sheet.rows[r];
                let side = if vi == 0 { "front" } else { "3/4" };
                let label = format!("{} {} {}", c.name, row.label, side).to_uppercase();
                let lw = font::text_width(&label, 2);
                let s = if lw > *w { 1 } else { 2 };
                centred_text(&mut img, x, *w, y0 + PAD, &label, INK, s);
                let y = y0 + head_h;
                match &row.result {
                    Ok(fields) => {
                        let pos = displaced(&sheet.rest, &fields[k]);
                        let im = preview::render(&pos, &sheet.triangles, None, view);
                        preview::blit(&mut img, &im, x as i64, y as i64);
                    }
                    Err(_) => failed_cell(&mut img, x, y, *w, opts.height),
                }
                x += w + PAD;
            }
            x += PAD;
        }
    }
    Ok(img)
}
