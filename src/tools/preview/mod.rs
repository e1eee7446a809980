//! A small deterministic CPU software rasterizer for preview pictures: orthographic
//! projection, z-buffer, flat or Gouraud shading, optional per-vertex colours (heat maps),
//! supersampled edges, a 5 × 7 bitmap font for labels, and PNG encoding.
//!
//! Everything is plain `f64` arithmetic in a fixed order over triangles and pixels, so the
//! same inputs give the same pixels on every machine and thread count. Nothing here reads
//! files; [`write_png`] is the only writer.
//!
//! ```no_run
//! use facebake::tools::preview::{self, View};
//! # let (positions, triangles): (Vec<[f64; 3]>, Vec<[u32; 3]>) = (vec![], vec![]);
//! let view = View::new(256, 256).looking(20.0, 0.0).fit(&positions, 8.0);
//! let img = preview::render(&positions, &triangles, None, &view);
//! preview::write_png(std::path::Path::new("face.png"), &img).unwrap();
//! ```

pub mod font;
pub mod markers;

use std::path::Path;

use image::{Rgba, RgbaImage};

use crate::core::error::{Error, Result};
use crate::core::geom::{self, M3, V3};
use crate::core::raster::{self, Ortho};

/// 8-bit sRGB colour.
pub type Rgb = [u8; 3];

/// How triangles are lit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    /// One intensity per triangle, from its face normal: facets visible.
    Flat,
    /// Intensity per vertex from area-weighted vertex normals, interpolated.
    Gouraud,
}

/// Camera and lighting of a render. Orthographic: the camera looks along −z of its own
/// frame; `rotation` maps world vectors into that frame (rows: the camera's right, up and
/// toward-the-viewer axes in world coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub width: u32,
    pub height: u32,
    pub rotation: M3,
    /// World point drawn at the image centre.
    pub center: V3,
    /// Pixels per world unit.
    pub pixels_per_unit: f64,
    pub shading: Shading,
    /// Direction toward the light, camera frame (normalized when used).
    pub light: V3,
    /// Intensity = ambient + (1 − ambient) |n · l| (two-sided: open meshes show their back).
    pub ambient: f64,
    /// Colour of every vertex when no per-vertex colours are given.
    pub base_colour: Rgb,
    pub background: [u8; 4],
    /// Samples per pixel along each axis (1: none; 2 or 3: smooth edges).
    pub supersample: u32,
}

/// Skin-like default colour (the demo head's material).
pub const SKIN: Rgb = [204, 158, 135];

impl View {
    /// A front view (camera on +z looking toward −z, +y up) of the unit box around the
    /// origin; use [`View::fit`] to frame a mesh.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width: width.max(1),
            height: height.max(1),
            rotation: geom::IDENTITY,
            center: [0.0; 3],
            pixels_per_unit: width.min(height).max(1) as f64 / 2.0,
            shading: Shading::Gouraud,
            light: [-0.35, 0.45, 1.0],
            ambient: 0.3,
            base_colour: SKIN,
            background: [255, 255, 255, 255],
            supersample: 2,
        }
    }

    /// Turns the camera: `yaw_deg` about the world's +y axis (positive shows more of the
    /// model's +x side), then `pitch_deg` about the camera's x axis (positive looks from
    /// above).
    pub fn looking(mut self, yaw_deg: f64, pitch_deg: f64) -> Self {
        let (sy, cy) = yaw_deg.to_radians().sin_cos();
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        // World → camera: R = Rx(pitch) · Ry(−yaw), so the model turns by −yaw and the
        // camera seems to orbit toward +x.
        let ry: M3 = [[cy, 0.0, -sy], [0.0, 1.0, 0.0], [sy, 0.0, cy]];
        let rx: M3 = [[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]];
        self.rotation = geom::mat_mul(&rx, &ry);
        self
    }

    pub fn with_shading(mut self, shading: Shading) -> Self {
        self.shading = shading;
        self
    }

    /// Centres `points` and scales them to fill the image, leaving `margin_px` pixels.
    pub fn fit(mut self, points: &[V3], margin_px: f64) -> Self {
        let mut o = self.ortho();
        o.fit(points, margin_px);
        self.center = o.center;
        self.pixels_per_unit = o.pixels_per_unit;
        self
    }

    /// Image coordinates of a world point: `(x, y)` in pixels (y down, pixel centres at
    /// +0.5) and depth (larger is nearer the viewer).
    pub fn project(&self, p: V3) -> V3 {
        self.ortho().project(p)
    }

    /// The camera alone.
    pub fn ortho(&self) -> Ortho {
        Ortho {
            width: self.width,
            height: self.height,
            rotation: self.rotation,
            center: self.center,
            pixels_per_unit: self.pixels_per_unit,
        }
    }
}

/// Renders a triangle mesh. `colours`, if given, has one colour per position (heat maps);
/// otherwise every vertex has `view.base_colour`. Triangles with (near) zero area on
/// screen are skipped; both windings are drawn. Nearer surfaces win; of two equally near
/// ones, the first in `triangles` wins, so the picture is deterministic.
pub fn render(
    positions: &[V3],
    triangles: &[[u32; 3]],
    colours: Option<&[Rgb]>,
    view: &View,
) -> RgbaImage {
    if let Some(c) = colours {
        assert_eq!(c.len(), positions.len(), "one colour per vertex");
    }
    let ss = view.supersample.max(1);
    let (w, h) = (view.width * ss, view.height * ss);
    let mut hi = view.clone();
    hi.width = w;
    hi.height = h;
    hi.pixels_per_unit *= ss as f64;

    let light = geom::normalize(view.light);
    let ambient = view.ambient.clamp(0.0, 1.0);
    let shade = |n_world: V3| -> f64 {
        let n = geom::mat_vec(&view.rotation, n_world);
        ambient + (1.0 - ambient) * geom::dot(n, light).abs()
    };
    let vertex_light: Vec<f64> = match view.shading {
        Shading::Gouraud => crate::io::mesh::vertex_normals(positions, triangles)
            .into_iter()
            .map(shade)
            .collect(),
        Shading::Flat => Vec::new(),
    };
    let colour_of = |i: usize| -> [f64; 3] {
        let c = colours.map_or(view.base_colour, |c| c[i]);
        c.map(|x| x as f64)
    };
    let screen: Vec<V3> = positions.iter().map(|&p| hi.project(p)).collect();

    let n = (w as usize) * (h as usize);
    let bg = view.background.map(|x| x as f64);
    let mut depth = vec![f64::NEG_INFINITY; n];
    let mut rgb = vec![[bg[0], bg[1], bg[2]]; n];
    let mut covered = vec![false; n];

    for t in triangles {
        let [i0, i1, i2] = t.map(|i| i as usize);
        let (p0, p1, p2) = (screen[i0], screen[i1], screen[i2]);
        let area = edge(p0, p1, p2);
        if !(area.abs() > 1e-12) {
            continue;
        }
        // Lit colour at each corner.
        let lit: [[f64; 3]; 3] = match view.shading {
            Shading::Gouraud => [i0, i1, i2].map(|i| colour_of(i).map(|c| c * vertex_light[i])),
            Shading::Flat => {
                let k = shade(geom::normalize(geom::area_normal(
                    t.map(|i| positions[i as usize]),
                )));
                [i0, i1, i2].map(|i| colour_of(i).map(|c| c * k))
            }
        };
        let xmin = p0[0].min(p1[0]).min(p2[0]).floor().max(0.0) as i64;
        let xmax = (p0[0].max(p1[0]).max(p2[0]).ceil() as i64).min(w as i64 - 1);
        let ymin = p0[1].min(p1[1]).min(p2[1]).floor().max(0.0) as i64;
        let ymax = (p0[1].max(p1[1]).max(p2[1]).ceil() as i64).min(h as i64 - 1);
        if xmin > xmax || ymin > ymax {
            continue;
        }
        let inv = 1.0 / area;
        for y in ymin..=ymax {
            for x in xmin..=xmax {
                let p = [x as f64 + 0.5, y as f64 + 0.5, 0.0];
                let b0 = edge(p1, p2, p) * inv;
                let b1 = edge(p2, p0, p) * inv;
                let b2 = edge(p0, p1, p) * inv;
                if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                    continue;
                }
                let z = b0 * p0[2] + b1 * p1[2] + b2 * p2[2];
                let k = y as usize * w as usize + x as usize;
                if z > depth[k] {
                    depth[k] = z;
                    covered[k] = true;
                    rgb[k] = [0, 1, 2].map(|c| b0 * lit[0][c] + b1 * lit[1][c] + b2 * lit[2][c]);
                }
            }
        }
    }

    // Box-filter the samples down to the output size.
    let mut img = RgbaImage::new(view.width, view.height);
    let inv_s = 1.0 / (ss * ss) as f64;
    for y in 0..view.height {
        for x in 0..view.width {
            let mut acc = [0.0; 4];
            for sy in 0..ss {
                for sx in 0..ss {
                    let k = ((y * ss + sy) * w + x * ss + sx) as usize;
                    let a = if covered[k] { 255.0 } else { bg[3] };
                    for c in 0..3 {
                        acc[c] += rgb[k][c];
                    }
                    acc[3] += a;
                }
            }
            let px = acc.map(|v| (v * inv_s).round().clamp(0.0, 255.0) as u8);
            img.put_pixel(x, y, Rgba(px));
        }
    }
    img
}

/// The z-buffer of a render without colours (one sample per pixel, row-major): camera
/// depth of the nearest surface, larger is nearer, −∞ where nothing is drawn. For
/// visibility tests of overlays (is a marker in front of the surface?).
pub fn depth_buffer(positions: &[V3], triangles: &[[u32; 3]], view: &View) -> Vec<f64> {
    nearest_surface(positions, triangles, view).0
}

/// Which triangle is nearest the viewer at each pixel (one sample per pixel, row-major;
/// `u32::MAX` where nothing is drawn), with the depth buffer. Ties go to the first
/// triangle in `triangles`.
pub fn nearest_surface(
    positions: &[V3],
    triangles: &[[u32; 3]],
    view: &View,
) -> (Vec<f64>, Vec<u32>) {
    raster::nearest_surface(positions, triangles, &view.ortho())
}

/// Twice the signed area of (a, b, c) in the image plane.
#[inline]
fn edge(a: V3, b: V3, c: V3) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Viridis colour map, piecewise linear through 9 stops: `t` in [0, 1] (clamped; NaN is
/// drawn as magenta so it cannot pass for a value).
pub fn viridis(t: f64) -> Rgb {
    const STOPS: [Rgb; 9] = [
        [68, 1, 84],
        [72, 40, 120],
        [62, 73, 137],
        [49, 104, 142],
        [38, 130, 142],
        [31, 158, 137],
        [53, 183, 121],
        [110, 206, 88],
        [253, 231, 37],
    ];
    if t.is_nan() {
        return [255, 0, 255];
    }
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    [0, 1, 2].map(|c| (a[c] as f64 + f * (b[c] as f64 - a[c] as f64)).round() as u8)
}

/// Per-vertex heat-map colours for `values` on the fixed scale `[0, max]`.
pub fn heat_colours(values: &[f64], max: f64) -> Vec<Rgb> {
    values.iter().map(|&v| viridis(v / max)).collect()
}

/// A blank image of one colour.
pub fn canvas(width: u32, height: u32, colour: [u8; 4]) -> RgbaImage {
    RgbaImage::from_pixel(width, height, Rgba(colour))
}

/// Copies `src` into `dst` with its top-left corner at (x, y), clipped; `src` pixels are
/// alpha-blended over `dst`.
pub fn blit(dst: &mut RgbaImage, src: &RgbaImage, x: i64, y: i64) {
    for sy in 0..src.height() {
        let dy = y + sy as i64;
        if dy < 0 || dy >= dst.height() as i64 {
            continue;
        }
        for sx in 0..src.width() {
            let dx = x + sx as i64;
            if dx < 0 || dx >= dst.width() as i64 {
                continue;
            }
            let s = src.get_pixel(sx, sy).0;
            let d = dst.get_pixel_mut(dx as u32, dy as u32);
            let a = s[3] as u32;
            for c in 0..3 {
                d.0[c] = ((s[c] as u32 * a + d.0[c] as u32 * (255 - a) + 127) / 255) as u8;
            }
            d.0[3] = (a + d.0[3] as u32 * (255 - a) / 255).min(255) as u8;
        }
    }
}

/// Fills a rectangle (clipped).
pub fn fill_rect(img: &mut RgbaImage, x: i64, y: i64, w: u32, h: u32, colour: [u8; 4]) {
    for yy in y.max(0)..(y + h as i64).min(img.height() as i64) {
        for xx in x.max(0)..(x + w as i64).min(img.width() as i64) {
            img.put_pixel(xx as u32, yy as u32, Rgba(colour));
        }
    }
}

/// A filled disc of radius `r` pixels centred at (cx, cy) (clipped).
pub fn fill_disc(img: &mut RgbaImage, cx: f64, cy: f64, r: f64, colour: [u8; 4]) {
    let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
    let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
    for y in y0.max(0)..=y1.min(img.height() as i64 - 1) {
        for x in x0.max(0)..=x1.min(img.width() as i64 - 1) {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            if dx * dx + dy * dy <= r * r {
                img.put_pixel(x as u32, y as u32, Rgba(colour));
            }
        }
    }
}

/// Draws `text` with the built-in 5 × 7 font, each font pixel a `scale` × `scale` block,
/// top-left corner at (x, y). Returns the drawn width in pixels.
pub fn draw_text(
    img: &mut RgbaImage,
    x: i64,
    y: i64,
    text: &str,
    colour: [u8; 4],
    scale: u32,
) -> u32 {
    let s = scale.max(1);
    for (k, ch) in text.chars().enumerate() {
        let g = font::glyph(ch);
        let gx = x + (k as u32 * font::ADVANCE * s) as i64;
        for (r, bits) in g.iter().enumerate() {
            for col in 0..font::GLYPH_W {
                if bits & (1 << (4 - col)) != 0 {
                    fill_rect(
                        img,
                        gx + (col * s) as i64,
                        y + (r as u32 * s) as i64,
                        s,
                        s,
                        colour,
                    );
                }
            }
        }
    }
    font::text_width(text, s)
}

/// PNG bytes of `img`: 8-bit RGB when every pixel is opaque (smaller), else RGBA; best
/// compression, adaptive filters (deterministic output).
pub fn encode_png(img: &RgbaImage) -> Vec<u8> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut out = Vec::new();
    let enc = PngEncoder::new_with_quality(&mut out, CompressionType::Best, FilterType::Adaptive);
    let opaque = img.pixels().all(|p| p.0[3] == 255);
    let res = if opaque {
        let rgb: Vec<u8> = img
            .pixels()
            .flat_map(|p| [p.0[0], p.0[1], p.0[2]])
            .collect();
        enc.write_image(
            &rgb,
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
    } else {
        enc.write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgba8,
        )
    };
    res.expect("encoding a PNG into memory cannot fail");
    out
}

/// Writes `img` as a PNG, atomically (temporary file + rename).
pub fn write_png(path: &Path, img: &RgbaImage) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    crate::export::write::write_atomic(path, &encode_png(img)).map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> (Vec<V3>, Vec<[u32; 3]>) {
        (
            vec![
                [-1.0, -1.0, 0.0],
                [1.0, -1.0, 0.0],
                [1.0, 1.0, 0.0],
                [-1.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn fitted_quad_fills_the_image_inside_the_margin() {
        let (p, t) = quad();
        let mut view = View::new(40, 20).fit(&p, 2.0);
        view.supersample = 1;
        let img = render(&p, &t, None, &view);
        // 16 px tall square (20 - 2 * 2), centred: columns 12..28 covered.
        assert_eq!(img.get_pixel(20, 10).0[3], 255);
        assert_ne!(img.get_pixel(20, 10).0, [255, 255, 255, 255]);
        assert_eq!(img.get_pixel(5, 10).0, [255, 255, 255, 255]);
        assert_eq!(img.get_pixel(20, 1).0, [255, 255, 255, 255]);
        // Facing the light straight on after the fit: no seam between the two triangles.
        assert_eq!(img.get_pixel(15, 10), img.get_pixel(25, 10));
    }

    #[test]
    fn nearer_triangle_wins_and_colours_interpolate() {
        let p = vec![
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, -1.0, 0.5],
            [1.0, -1.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        let red = [255, 0, 0];
        let blue = [0, 0, 255];
        let colours = vec![red, red, red, blue, blue, blue];
        let mut view = View::new(32, 32).fit(&p, 1.0);
        view.ambient = 1.0;
        view.supersample = 1;
        // The far (red) triangle is listed last: the z-buffer still keeps blue in front.
        let img = render(&p, &[[3, 4, 5], [0, 1, 2]], Some(&colours), &view);
        assert_eq!(img.get_pixel(16, 20).0, [0, 0, 255, 255]);
    }

    #[test]
    fn viridis_ends_and_nan() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(7.0), [253, 231, 37]);
        assert_eq!(viridis(f64::NAN), [255, 0, 255]);
    }

    #[test]
    fn png_round_trips_and_is_deterministic() {
        let (p, t) = quad();
        let view = View::new(24, 24).looking(30.0, 10.0).fit(&p, 2.0);
        let mut img = render(&p, &t, None, &view);
        draw_text(&mut img, 1, 1, "OK 1.5", [0, 0, 0, 255], 1);
        let a = encode_png(&img);
        assert_eq!(a, encode_png(&img));
        let back = image::load_from_memory(&a).unwrap().to_rgba8();
        assert_eq!(back, img);
    }
}
