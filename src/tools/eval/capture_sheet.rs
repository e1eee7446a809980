//! The capture contact sheet: a real capture cloned with every method, no ground truth.
//! Columns are clips at their apex; the first row is the rest mesh with the markers (left:
//! each marker's path from rest to apex; right: the markers coloured by how far they
//! move), then one row per method (left: the shaded clone; right: its displacement |U|
//! per vertex on the clone). Colour scale in mm of the performer's face, fixed, printed.

use image::RgbaImage;

use super::sheet::{centred_text, displaced, failed_cell, trim};
use crate::core::geom::{self, V3};
use crate::retarget::regions;
use crate::tools::preview::{self, Shading, View, font};

/// Everything drawn, in scene space (metres).
#[derive(Debug, Clone)]
pub struct CaptureSheet {
    pub rest: Vec<V3>,
    pub triangles: Vec<[u32; 3]>,
    /// Markers on the rest mesh.
    pub markers: Vec<(String, V3)>,
    pub columns: Vec<SheetColumn>,
    pub rows: Vec<SheetRow>,
}

#[derive(Debug, Clone)]
pub struct SheetColumn {
    pub title: String,
    pub name: String,
    pub apex_frame: usize,
    /// Scene metres per metre of the performer's face.
    pub align_scale: f64,
    /// Each marker's displacement at the apex (as `CaptureSheet::markers`).
    pub marker_motion: Vec<V3>,
}

impl SheetColumn {
    /// A scene length in mm of the performer's face.
    pub fn mm(&self, scene_m: f64) -> f64 {
        scene_m / self.align_scale * 1e3
    }

    pub fn marker_max_mm(&self) -> f64 {
        self.mm(self
            .marker_motion
            .iter()
            .map(|&d| geom::norm(d))
            .fold(0.0, f64::max))
    }
}

/// One method: per column, the displacement of every vertex (or why it failed).
#[derive(Debug, Clone)]
pub struct SheetRow {
    pub label: String,
    pub result: Result<Vec<Vec<V3>>, String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub title: String,
    pub cell_height: u32,
    pub motion_scale_mm: f64,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
}

/// Where everything sits on the sheet, pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    /// One render (half a cell).
    pub cell_width: u32,
    pub cell_height: u32,
    /// Top-left corner of the left render of (row, column); row 0 is the markers row,
    /// the right render is `cell_width + 2` to the right.
    pub origins: Vec<Vec<(u32, u32)>>,
    label_w: u32,
    title_h: u32,
    legend_h: u32,
}

const INK: [u8; 4] = [40, 40, 40, 255];
const FAINT: [u8; 4] = [110, 110, 110, 255];
const PAPER: [u8; 4] = [255, 255, 255, 255];
const PAD: u32 = 6;
const MARKERS_ROW: &str = "MARKERS";
/// Vertices of flipped triangles on the heat maps.
const FLIP: preview::Rgb = [255, 0, 200];

/// The camera (rotation and framing) shared by every render: the face's front from the
/// marker map's own face frame, framed on the markers at rest and at every apex with a
/// border for what lies beyond them (jaw, cheeks, forehead).
pub(super) fn camera(sheet: &CaptureSheet, opts: &Options) -> Result<(View, u32), String> {
    let frame = regions::face_frame(&sheet.markers)
        .map_err(|e| format!("the sheet's camera faces the markers' face frame: {e}"))?;
    let turn = View::new(1, 1)
        .looking(opts.yaw_deg, opts.pitch_deg)
        .rotation;
    let rotation = geom::mat_mul(&turn, &frame.view_rotation());
    let mut pts: Vec<V3> = sheet.markers.iter().map(|(_, p)| *p).collect();
    for c in &sheet.columns {
        pts.extend(
            sheet
                .markers
                .iter()
                .zip(&c.marker_motion)
                .map(|((_, p), d)| geom::add(*p, *d)),
        );
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &p in &pts {
        let q = geom::mat_vec(&rotation, p);
        for c in 0..2 {
            lo[c] = lo[c].min(q[c]);
            hi[c] = hi[c].max(q[c]);
        }
    }
    // Markers sit inside the face: a quarter of their extent more on each side.
    let ext = [hi[0] - lo[0], hi[1] - lo[1]];
    if !(ext[0] > 0.0 && ext[1] > 0.0) {
        return Err("the markers do not span an area on the screen".into());
    }
    let (lo, hi) = (
        [lo[0] - 0.25 * ext[0], lo[1] - 0.25 * ext[1]],
        [hi[0] + 0.25 * ext[0], hi[1] + 0.25 * ext[1]],
    );
    let ch = opts.cell_height;
    let aspect = ((hi[0] - lo[0]) / (hi[1] - lo[1])).clamp(0.25, 4.0);
    let cw = ((ch as f64 * aspect).round() as u32).max(16);
    let back = geom::transpose(&rotation);
    let corners: Vec<V3> = [[lo[0], lo[1]], [hi[0], hi[1]]]
        .iter()
        .map(|q| geom::mat_vec(&back, [q[0], q[1], 0.0]))
        .collect();
    let mut view = View::new(cw, ch);
    view.rotation = rotation;
    Ok((view.fit(&corners, 0.0), cw))
}

/// The sheet's geometry for a cell of `cell_width` × `opts.cell_height`.
pub fn layout(sheet: &CaptureSheet, opts: &Options, cell_width: u32) -> Layout {
    let ch = opts.cell_height;
    let label_w = std::iter::once(MARKERS_ROW.to_string())
        .chain(sheet.rows.iter().map(|r| r.label.to_uppercase()))
        .map(|l| font::text_width(&l, 2))
        .max()
        .unwrap_or(0)
        + 2 * PAD;
    let block_w = 2 * cell_width + 2;
    let ncol = sheet.columns.len() as u32;
    let title_h = 7 * 2 + 2 * PAD;
    let head_h = 7 + 2 * PAD;
    let caption_h = 7 + 5;
    let row_h = ch + caption_h + PAD;
    let legend_h = 10 + 3 * 9 + 3 * PAD;
    let nrow = 1 + sheet.rows.len() as u32;
    let origins = (0..nrow)
        .map(|r| {
            (0..ncol)
                .map(|k| (label_w + k * (block_w + PAD), title_h + head_h + r * row_h))
                .collect()
        })
        .collect();
    Layout {
        width: label_w + ncol * (block_w + PAD) + PAD,
        height: title_h + head_h + nrow * row_h + legend_h,
        cell_width,
        cell_height: ch,
        origins,
        label_w,
        title_h,
        legend_h,
    }
}

/// The layout [`draw`] uses (the camera decides the cell width).
pub fn sheet_layout(sheet: &CaptureSheet, opts: &Options) -> Result<Layout, String> {
    let (_, cw) = camera(sheet, opts)?;
    Ok(layout(sheet, opts, cw))
}

/// Draws the sheet.
pub fn draw(sheet: &CaptureSheet, opts: &Options) -> Result<RgbaImage, String> {
    let (shaded, cw) = camera(sheet, opts)?;
    let lay = layout(sheet, opts, cw);
    let mut heat = shaded.clone().with_shading(Shading::Gouraud);
    heat.ambient = 0.6;
    let mut grey = heat.clone();
    grey.base_colour = [225, 225, 225];
    let d = Drawing {
        sheet,
        ch: lay.cell_height,
        cw,
        block_w: 2 * cw + 2,
        scale: opts.motion_scale_mm,
        lay,
        shaded,
        heat,
        grey,
    };
    let mut img = preview::canvas(d.lay.width, d.lay.height, PAPER);
    preview::draw_text(
        &mut img,
        PAD as i64,
        PAD as i64,
        &opts.title.to_uppercase(),
        INK,
        2,
    );
    for (k, c) in sheet.columns.iter().enumerate() {
        let (x0, _) = d.lay.origins[0][k];
        centred_text(
            &mut img,
            x0,
            d.block_w,
            d.lay.title_h,
            &c.title.to_uppercase(),
            INK,
            1,
        );
    }
    d.markers_row(&mut img);
    // One row per method.
    for (r, row) in sheet.rows.iter().enumerate() {
        let y_row = d.lay.origins[r + 1][0].1;
        d.row_label(&mut img, y_row, &row.label.to_uppercase());
        for (k, c) in sheet.columns.iter().enumerate() {
            let (x0, y0) = d.lay.origins[r + 1][k];
            let caption = d.method_cell(&mut img, row, k, c, (x0, y0));
            centred_text(&mut img, x0, d.block_w, y0 + d.ch + 3, &caption, FAINT, 1);
        }
    }
    d.legend(&mut img);
    Ok(img)
}

/// What every part of the sheet is drawn with: the data, the layout, the cell sizes, the
/// colour scale (mm) and the three views (shaded, heat map, grey rest).
struct Drawing<'a> {
    sheet: &'a CaptureSheet,
    lay: Layout,
    ch: u32,
    cw: u32,
    block_w: u32,
    scale: f64,
    shaded: View,
    heat: View,
    grey: View,
}

impl Drawing<'_> {
    /// A row's label, left of its cells, at the height of the renders' middle.
    fn row_label(&self, img: &mut RgbaImage, y0: u32, label: &str) {
        preview::draw_text(
            img,
            PAD as i64,
            (y0 + self.ch / 2 - 7) as i64,
            label,
            INK,
            2,
        );
    }

    /// Row 0: the markers on the rest mesh, per clip each visible marker's path from rest
    /// to apex (left) and the markers coloured by their motion (right).
    fn markers_row(&self, img: &mut RgbaImage) {
        let (sheet, shaded, cw, ch) = (self.sheet, &self.shaded, self.cw, self.ch);
        let rest_img = preview::render(&sheet.rest, &sheet.triangles, None, shaded);
        let grey_img = preview::render(&sheet.rest, &sheet.triangles, None, &self.grey);
        let depth = preview::depth_buffer(&sheet.rest, &sheet.triangles, shaded);
        let visible = |p: V3| -> bool {
            let q = shaded.project(p);
            let (x, y) = (q[0].floor() as i64, q[1].floor() as i64);
            if x < 0 || y < 0 || x >= cw as i64 || y >= ch as i64 {
                return false;
            }
            q[2] >= depth[y as usize * cw as usize + x as usize] - 2.0 / shaded.pixels_per_unit
        };
        self.row_label(img, self.lay.origins[0][0].1, MARKERS_ROW);
        for (k, c) in sheet.columns.iter().enumerate() {
            let (x0, y0) = self.lay.origins[0][k];
            let mut left = rest_img.clone();
            let mut right = grey_img.clone();
            for ((_, p), &d) in sheet.markers.iter().zip(&c.marker_motion) {
                if !visible(*p) {
                    continue;
                }
                let a = shaded.project(*p);
                let b = shaded.project(geom::add(*p, d));
                let steps = ((b[0] - a[0]).hypot(b[1] - a[1]).ceil() as usize).max(1);
                for s in 0..=steps {
                    let t = s as f64 / steps as f64;
                    let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
                    preview::fill_disc(&mut left, x, y, 0.7, [190, 20, 20, 255]);
                }
                preview::fill_disc(&mut left, a[0], a[1], 1.4, [20, 20, 20, 255]);
                preview::fill_disc(&mut left, b[0], b[1], 1.6, [190, 20, 20, 255]);
                let col = preview::viridis(c.mm(geom::norm(d)) / self.scale);
                preview::fill_disc(&mut right, a[0], a[1], 3.2, [20, 20, 20, 255]);
                preview::fill_disc(&mut right, a[0], a[1], 2.4, [col[0], col[1], col[2], 255]);
            }
            preview::blit(img, &left, x0 as i64, y0 as i64);
            preview::blit(img, &right, (x0 + cw + 2) as i64, y0 as i64);
            let caption = format!("MARKERS MAX {:.1} MM", c.marker_max_mm());
            centred_text(img, x0, self.block_w, y0 + ch + 3, &caption, FAINT, 1);
        }
    }

    /// One method's cell for clip `k` at `(x0, y0)`: the shaded clone and its |U| heat
    /// map with flipped triangles in magenta (a grey block when it failed); returns the
    /// caption.
    fn method_cell(
        &self,
        img: &mut RgbaImage,
        row: &SheetRow,
        k: usize,
        c: &SheetColumn,
        (x0, y0): (u32, u32),
    ) -> String {
        let sheet = self.sheet;
        match &row.result {
            Err(_) => {
                failed_cell(img, x0, y0, self.block_w, self.ch);
                "FAILED (SEE THE TABLE)".to_string()
            }
            Ok(fields) => {
                let u = &fields[k];
                let pos = displaced(&sheet.rest, u);
                let im = preview::render(&pos, &sheet.triangles, None, &self.shaded);
                preview::blit(img, &im, x0 as i64, y0 as i64);
                let values: Vec<f64> = u.iter().map(|&d| c.mm(geom::norm(d))).collect();
                let mut colours = preview::heat_colours(&values, self.scale);
                let flips = geom::flipped_triangles(&sheet.rest, &sheet.triangles, u);
                for (t, _) in sheet.triangles.iter().zip(&flips).filter(|(_, f)| **f) {
                    for &i in t {
                        colours[i as usize] = FLIP;
                    }
                }
                let hm = preview::render(&pos, &sheet.triangles, Some(&colours), &self.heat);
                preview::blit(img, &hm, (x0 + self.cw + 2) as i64, y0 as i64);
                let max = u.iter().map(|&d| geom::norm(d)).fold(0.0, f64::max);
                let flipped = flips.iter().filter(|&&f| f).count();
                format!("MAX {:.1} MM, {flipped} FLIPPED", c.mm(max))
            }
        }
    }

    /// The legend: the colour bar with its ticks and what the sheet shows.
    fn legend(&self, img: &mut RgbaImage) {
        let scale = self.scale;
        let ly = (self.lay.height - self.lay.legend_h + PAD) as i64;
        let lx = self.lay.label_w as i64;
        let bar_w = 256u32;
        for x in 0..bar_w {
            let c = preview::viridis(x as f64 / (bar_w - 1) as f64);
            preview::fill_rect(img, lx + x as i64, ly, 1, 10, [c[0], c[1], c[2], 255]);
        }
        for f in [0.0, 0.5, 1.0] {
            let x = lx + (f * (bar_w - 1) as f64).round() as i64;
            preview::fill_rect(img, x, ly + 10, 1, 3, INK);
        }
        let ty = ly + 13;
        preview::draw_text(img, lx, ty, "0", INK, 1);
        let mid = trim(scale / 2.0);
        preview::draw_text(
            img,
            lx + (bar_w / 2) as i64 - font::text_width(&mid, 1) as i64 / 2,
            ty,
            &mid,
            INK,
            1,
        );
        let top = format!("{} MM", trim(scale));
        preview::draw_text(
            img,
            lx + bar_w as i64 - font::text_width(&top, 1) as i64,
            ty,
            &top,
            INK,
            1,
        );
        let lines = [
            format!(
                "NO GROUND TRUTH: A PICTURE TO LOOK AT. LEFT: SHADED CLONE AT THE CLIP'S APEX. RIGHT: DISPLACEMENT |U| PER VERTEX, 0-{} MM (CLAMPED ABOVE),",
                trim(scale)
            ),
            "IN MM OF THE PERFORMER'S FACE (SCENE LENGTH / THE CLIP'S ALIGNMENT SCALE). FLIPPED: TRIANGLES TURNED OVER AGAINST THE REST MESH (MAGENTA).".to_string(),
            "MARKERS ROW: REST MESH; BLACK DOT AT REST, RED LINE TO ITS APEX POSITION; RIGHT: EACH MARKER COLOURED BY ITS OWN MOTION.".to_string(),
        ];
        for (i, l) in lines.iter().enumerate() {
            preview::draw_text(
                img,
                lx + bar_w as i64 + 2 * PAD as i64,
                ly + i as i64 * 9,
                l,
                INK,
                1,
            );
        }
    }
}
