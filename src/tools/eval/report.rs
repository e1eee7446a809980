//! The eval report: plain data (serialized as the JSON report), a text table for stdout
//! and Markdown tables for docs/eval.md.

use std::collections::BTreeMap;
use std::fmt::Write;

use serde::Serialize;

use super::recipe::{ExpressionKind, Method};
use crate::solve::rbf::RbfKernel;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalReport {
    pub name: String,
    /// What every number means.
    pub definitions: BTreeMap<&'static str, String>,
    pub source: SourceInfo,
    pub far_from_markers_mm: f64,
    pub targets: Vec<TargetInfo>,
    pub methods: Vec<MethodInfo>,
    pub expressions: Vec<ExpressionInfo>,
    /// Warnings and failures per target and method.
    pub notes: Vec<Note>,
    /// One row per target × method × expression.
    pub results: Vec<ResultRow>,
    /// Means per target × method × expression set.
    pub summary: Vec<SummaryRow>,
    /// The correspondence curve (`correspondence.points`; empty without it).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub curve: Vec<CurveRow>,
}

/// One point of the correspondence curve: the single shapes cloned through N points.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurveRow {
    pub target: String,
    pub points: usize,
    pub method: String,
    /// `found` (from the landmarks) or `exact` (the warped template points, `warped` only).
    pub correspondence: String,
    pub shapes: usize,
    pub mean_rms_mm: f64,
    pub mean_max_mm: f64,
    /// Distance of the found points from the exact ones (`warped` only).
    pub found_mean_mm: Option<f64>,
    pub found_max_mm: Option<f64>,
    /// Distance of the carried points from the surface before the projection.
    pub off_surface_mean_mm: f64,
    /// Wall times (not in the tables): finding the correspondence, and the factorization
    /// with every shape's solve.
    pub correspond_s: f64,
    pub solve_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceInfo {
    pub vertices: usize,
    pub triangles: usize,
    pub markers: usize,
    pub units: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetInfo {
    pub name: String,
    pub description: String,
    pub vertices: usize,
    pub triangles: usize,
    pub far_vertices: usize,
    pub far_triangles: usize,
    /// Far vertices below every marker (under the chin); the others are the border.
    /// None when the markers give no face frame.
    pub far_below_vertices: Option<usize>,
    /// Vertices in the lip band and in the eyelid bands (0 without such openings).
    pub lip_vertices: usize,
    pub eyelid_vertices: usize,
    /// The mouth's opening at rest (see `definitions`: mouth_opening).
    pub rest_mouth_opening_mm: Option<f64>,
    /// `warped`: how far the found markers are from the exact (warped) ones, and from
    /// the surface before the projection: mean and max, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub found_markers_mm: Option<[f64; 4]>,
    /// The true shapes' own creases and crossings, per expression set.
    pub truth_quality: Vec<TruthQuality>,
}

/// Creases and crossings of the true shapes over one expression set (sums).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthQuality {
    pub set: ExpressionKind,
    pub creases: usize,
    pub lip_crossings: Option<usize>,
    pub lid_crossings: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodInfo {
    pub label: String,
    pub method: Method,
    /// The bake's default settings (`default` in the recipe).
    pub is_default: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraint_weight: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kernel: Option<RbfKernel>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub anchor_beyond: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub anchor_weight: Option<f64>,
    /// Rotation-aware refinement iterations, when there are any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotations: Option<usize>,
    /// β of the RBF prior, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rbf_prior: Option<f64>,
    /// γ of the tension, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tension: Option<f64>,
    /// κ of the far pull and where it starts (marker spacings), when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub far_pull: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub far_pull_beyond: Option<f64>,
    /// ν of the incompressible skin, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub incompressible: Option<f64>,
    /// g of the jaw bulge, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jaw_bulge: Option<f64>,
    /// b of the lip pull, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lip_pull: Option<f64>,
    /// The tension's share along the lip line, when it is not all of it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lip_line_tension: Option<f64>,
}

impl MethodInfo {
    /// `convex, w 5, anchors beyond 3 spacings (w 1)`, `rbf, multiquadric`.
    pub fn describe(&self) -> String {
        let mut s = self.method.as_str().to_string();
        if let Some(w) = self.constraint_weight {
            s += &format!(", w {w}");
        }
        if let Some(k) = self.kernel {
            s += &format!(", {k:?}").to_lowercase();
        }
        if let (Some(b), Some(w)) = (self.anchor_beyond, self.anchor_weight) {
            s += &format!(", anchors beyond {b} marker spacings (w {w})");
        }
        if let Some(g) = self.tension {
            s += &format!(", tension {g}");
        }
        if let Some(b) = self.rbf_prior {
            s += &format!(", rbf prior {b}");
        }
        if let (Some(k), Some(b)) = (self.far_pull, self.far_pull_beyond) {
            s += &format!(", far pull {k} beyond {b} spacings");
        }
        if let Some(n) = self.incompressible {
            s += &format!(", incompressible skin {n}");
        }
        if let Some(g) = self.jaw_bulge {
            s += &format!(", jaw bulge {g}");
        }
        if let Some(b) = self.lip_pull {
            s += &format!(", lip pull {b}");
        }
        if let Some(t) = self.lip_line_tension {
            s += &format!(", lip line tension {t}");
        }
        if let Some(r) = self.rotations {
            s += &format!(", {r} rotation-aware iterations");
        }
        if self.is_default {
            s += " = the bake's default";
        }
        s
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExpressionInfo {
    pub name: String,
    pub kind: ExpressionKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facs: Option<String>,
    pub shapes: BTreeMap<String, f64>,
    /// RMS and max of |V_true − V_rest| over the source vertices.
    pub motion_rms_mm: f64,
    pub motion_max_mm: f64,
    /// The same over the far region (none if it is empty).
    pub far_motion_rms_mm: Option<f64>,
    /// RMS true motion over the lip band and the eyelid bands of the source.
    pub lips_motion_rms_mm: Option<f64>,
    pub eyelids_motion_rms_mm: Option<f64>,
    /// The mouth's true opening in this expression, on the source.
    pub mouth_opening_mm: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Note {
    pub target: String,
    pub method: String,
    /// True when the method could not run on this target (no rows for it).
    pub failed: bool,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResultRow {
    pub target: String,
    pub method: String,
    pub expression: String,
    pub kind: ExpressionKind,
    pub rms_mm: f64,
    pub max_mm: f64,
    /// None when the expression does not move.
    pub rel: Option<f64>,
    pub flipped: usize,
    /// Largest distance between a marker's solved and given displacement.
    pub marker_max_mm: f64,
    pub far_rms_mm: Option<f64>,
    pub far_max_mm: Option<f64>,
    pub far_rel: Option<f64>,
    pub far_flipped: usize,
    /// RMS error over the far vertices below every marker (under the chin) and over the
    /// rest of the far region (the face's outer border); see `definitions`: far_below.
    pub far_below_rms_mm: Option<f64>,
    pub far_border_rms_mm: Option<f64>,
    /// RMS of the true motion |U_true| on this target, all vertices and far region.
    pub motion_rms_mm: f64,
    pub far_motion_rms_mm: Option<f64>,
    /// RMS error over the lip band and the eyelid bands (None without them).
    pub lips_rms_mm: Option<f64>,
    pub eyelids_rms_mm: Option<f64>,
    /// The clone's mouth opening and its error (clone − truth; negative: opened too
    /// little). None without a measured opening.
    pub mouth_opening_mm: Option<f64>,
    pub mouth_opening_err_mm: Option<f64>,
    /// Edges whose fold angle changed by more than 15° / 30° from rest, and crossing
    /// triangles in the lip band and in the eyelid bands (see `definitions`).
    pub creases: usize,
    pub deep_creases: usize,
    /// Of `creases`, those at edges the true shape does not fold by more than 15°.
    pub creases_not_in_truth: usize,
    pub lip_crossings: Option<usize>,
    pub lid_crossings: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    pub target: String,
    pub method: String,
    pub set: ExpressionKind,
    pub expressions: usize,
    pub mean_rms_mm: f64,
    pub mean_max_mm: f64,
    pub rel: Option<f64>,
    pub flipped: usize,
    pub far_mean_rms_mm: Option<f64>,
    pub far_rel: Option<f64>,
    pub far_flipped: usize,
    pub far_below_mean_rms_mm: Option<f64>,
    pub far_border_mean_rms_mm: Option<f64>,
    pub lips_mean_rms_mm: Option<f64>,
    pub eyelids_mean_rms_mm: Option<f64>,
    /// Mean over the set of |mouth_opening_err_mm|.
    pub mouth_opening_mean_abs_err_mm: Option<f64>,
    /// Sums over the set.
    pub creases: usize,
    pub creases_not_in_truth: usize,
    pub lip_crossings: Option<usize>,
    pub lid_crossings: Option<usize>,
}

/// The definitions written into every report.
pub fn definitions(far_mm: f64) -> BTreeMap<&'static str, String> {
    let mut d = BTreeMap::new();
    d.insert("error", "e_i = |U_i - U_true_i|: distance between the cloned and the true position of vertex i (U = V - V_rest), mm".to_string());
    d.insert(
        "rms_mm",
        "sqrt(mean_i e_i^2) over every vertex of the target (unweighted)".to_string(),
    );
    d.insert("max_mm", "max_i e_i".to_string());
    d.insert("rel", "sqrt(sum_i e_i^2 / sum_i |U_true_i|^2): the RMS error over the RMS true motion; 1 = no better than leaving the mesh at rest".to_string());
    d.insert("flipped", "triangles whose normal in the cloned mesh points against (dot < 0) its normal in the true deformed mesh".to_string());
    d.insert(
        "marker_max_mm",
        "max over markers of |s_k . U - d_k|: how far the clone misses its own constraints"
            .to_string(),
    );
    d.insert("far", format!("vertices farther than {far_mm} mm (straight line, rest mesh) from every marker point, and triangles whose three vertices are all far; far_* are the numbers above restricted to them"));
    d.insert("far_below", "the far vertices lower than every marker point along the markers' face frame's up axis (markers::regions::face_frame; under the chin), and far_border the rest of the far region (temples, forehead, the jaw line and the cut edges above the lowest marker); far_below_rms_mm and far_border_rms_mm are the RMS errors over them; none when the markers give no face frame".to_string());
    d.insert("lips", format!("vertices within {} mm (straight line, rest mesh) of the mouth opening: the boundary loop whose centroid is within {} mm of the `Mouth*` markers' centroid and nearer to it than to either eye's; lips_rms_mm is the RMS error over them (none when the mesh has no mouth opening)", super::regions::LIP_BAND_M * 1e3, super::regions::OPENING_RADIUS_M * 1e3));
    d.insert("eyelids", format!("vertices within {} mm of an eye opening (the boundary loop nearest the `Leye*` or `Reye*` markers' centroid, within {} mm of it); eyelids_rms_mm is the RMS error over them", super::regions::EYELID_BAND_M * 1e3, super::regions::OPENING_RADIUS_M * 1e3));
    d.insert("creases", "edges of the position-welded mesh whose signed fold (dihedral) angle changes by more than 15 degrees (creases) or 30 (deep_creases) from rest; summary rows: the sum over the set. The true shapes fold too: compare against the truth's row".to_string());
    d.insert("creases_not_in_truth", "of the creases over 15 degrees, those at edges whose fold angle the true shape changes by 15 degrees or less: folds the truth does not make".to_string());
    d.insert("crossings", "lip_crossings / lid_crossings: triangles of the lip band (within 8 mm of the mouth opening) and of the eyelid bands that pass through another triangle of the same band sharing no vertex with it and did not at rest; None without such a band; summary rows: the sum over the set".to_string());
    d.insert("mouth_opening", "distance between the mouth-opening rim vertex nearest the `Mouth_Up` marker and the one nearest `Mouth_Down` (rest mesh), in the deformed mesh, mm; mouth_opening_err_mm = the clone's minus the truth's (negative: the mouth opens too little); summary rows: the mean of its absolute value".to_string());
    d.insert("mean", "summary rows: rms and max are arithmetic means over the expressions of the set (basic: the composed expressions; shape: every single shape); flipped counts are sums; rel and far_rel are pooled over the set, sqrt(sum_e sum_i e_i^2 / sum_e sum_i |U_true_i|^2), so an expression that hardly moves cannot blow them up".to_string());
    d
}

fn count(x: Option<usize>) -> String {
    x.map_or_else(|| "-".into(), |v| v.to_string())
}

fn opt(x: Option<f64>, prec: usize) -> String {
    match x {
        Some(v) => format!("{v:.prec$}"),
        None => "-".into(),
    }
}

impl EvalReport {
    fn summary_rows(&self, set: ExpressionKind) -> Vec<&SummaryRow> {
        self.summary.iter().filter(|s| s.set == set).collect()
    }

    fn basic_names(&self) -> Vec<&str> {
        self.expressions
            .iter()
            .filter(|e| e.kind == ExpressionKind::Basic)
            .map(|e| e.name.as_str())
            .collect()
    }

    fn row(&self, target: &str, method: &str, expression: &str) -> Option<&ResultRow> {
        self.results
            .iter()
            .find(|r| r.target == target && r.method == method && r.expression == expression)
    }

    /// Widths of the target and method columns.
    fn widths(&self) -> (usize, usize) {
        let tw = self
            .targets
            .iter()
            .map(|t| t.name.len())
            .max()
            .unwrap_or(0)
            .max(6);
        let mw = self
            .methods
            .iter()
            .map(|m| m.label.len())
            .max()
            .unwrap_or(0)
            .max(6);
        (tw, mw)
    }

    fn header(&self) -> String {
        let mut s = self.header_targets();
        let _ = writeln!(
            s,
            "methods: {}",
            self.methods
                .iter()
                .map(|m| format!("{} ({})", m.label, m.describe()))
                .collect::<Vec<_>>()
                .join("; ")
        );
        s
    }

    fn header_targets(&self) -> String {
        let mut s = format!(
            "facebake eval `{}`: source {} vertices, {} triangles ({}), {} markers; far region: vertices > {} mm from every marker\n",
            self.name,
            self.source.vertices,
            self.source.triangles,
            self.source.units,
            self.source.markers,
            self.far_from_markers_mm
        );
        for t in &self.targets {
            let _ = writeln!(
                s,
                "target {:<19} {:>6} vertices {:>6} triangles, far {:>5} vertices ({:.0}%): {}",
                t.name,
                t.vertices,
                t.triangles,
                t.far_vertices,
                100.0 * t.far_vertices as f64 / t.vertices.max(1) as f64,
                t.description
            );
        }
        s
    }

    /// The text table printed on stdout: every basic expression, then the means.
    pub fn table(&self) -> String {
        let mut s = self.header();
        let basic = self.basic_names();
        let (tw, mw) = self.widths();
        let ew = basic.iter().map(|b| b.len()).max().unwrap_or(0).max(10);
        let line = |s: &mut String, r: &ResultRow| {
            let _ = writeln!(
                s,
                "{:<tw$} {:<mw$} {:<ew$} {:>7.3} {:>7.3} {:>6.3} {:>5} {:>7.3} {:>8} {:>8} {:>7} {:>5} {:>7} {:>7} {:>7}",
                r.target,
                r.method,
                r.expression,
                r.rms_mm,
                r.max_mm,
                r.rel.unwrap_or(f64::NAN),
                r.flipped,
                r.marker_max_mm,
                opt(r.far_rms_mm, 3),
                opt(r.far_max_mm, 3),
                opt(r.far_rel, 3),
                r.far_flipped,
                opt(r.lips_rms_mm, 3),
                opt(r.eyelids_rms_mm, 3),
                opt(r.mouth_opening_err_mm, 2)
            );
        };
        let head = format!(
            "{:<tw$} {:<mw$} {:<ew$} {:>7} {:>7} {:>6} {:>5} {:>7} {:>8} {:>8} {:>7} {:>5} {:>7} {:>7} {:>7}\n",
            "target",
            "method",
            "expression",
            "rms_mm",
            "max_mm",
            "rel",
            "flip",
            "mark_mm",
            "far_rms",
            "far_max",
            "far_rel",
            "far_f",
            "lips",
            "eyelids",
            "mouth"
        );
        if !basic.is_empty() {
            s += "\nper expression (mm; rel = RMS error / RMS true motion; flip = flipped triangles; mark = worst marker miss; mouth = the mouth opening's error, clone − truth)\n";
            s += &head;
            for r in self
                .results
                .iter()
                .filter(|r| r.kind == ExpressionKind::Basic)
            {
                line(&mut s, r);
            }
        }
        for (set, title) in [
            (ExpressionKind::Basic, "mean over the composed expressions"),
            (ExpressionKind::Shape, "mean over the single shapes"),
        ] {
            let rows = self.summary_rows(set);
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(s, "\n{title} ({})", rows[0].expressions);
            let _ = writeln!(
                s,
                "{:<tw$} {:<mw$} {:>7} {:>7} {:>6} {:>6} {:>8} {:>7} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7}",
                "target",
                "method",
                "rms_mm",
                "max_mm",
                "rel",
                "flip",
                "far_rms",
                "far_rel",
                "far_f",
                "below",
                "border",
                "lips",
                "eyelids",
                "|mouth|"
            );
            for r in rows {
                let _ = writeln!(
                    s,
                    "{:<tw$} {:<mw$} {:>7.3} {:>7.3} {:>6} {:>6} {:>8} {:>7} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7}",
                    r.target,
                    r.method,
                    r.mean_rms_mm,
                    r.mean_max_mm,
                    opt(r.rel, 3),
                    r.flipped,
                    opt(r.far_mean_rms_mm, 3),
                    opt(r.far_rel, 3),
                    r.far_flipped,
                    opt(r.far_below_mean_rms_mm, 3),
                    opt(r.far_border_mean_rms_mm, 3),
                    opt(r.lips_mean_rms_mm, 3),
                    opt(r.eyelids_mean_rms_mm, 3),
                    opt(r.mouth_opening_mean_abs_err_mm, 2)
                );
            }
        }
        if !self.notes.is_empty() {
            s += "\nnotes\n";
            for n in &self.notes {
                let _ = writeln!(
                    s,
                    "{} {} {}: {}",
                    if n.failed { "FAILED" } else { "note" },
                    n.target,
                    n.method,
                    n.message
                );
            }
        }
        s
    }

    /// Markdown tables (for docs/eval.md, between the eval markers).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        self.md_intro(&mut s);
        self.md_means(&mut s);
        let basic = self.basic_names();
        if !basic.is_empty() {
            for (title, pick) in [
                ("RMS error per expression, mm (rel in brackets)", 0),
                (
                    "Far-region RMS error per expression, mm (far rel in brackets)",
                    1,
                ),
                (
                    "Max error per expression, mm (flipped triangles in brackets)",
                    2,
                ),
                ("Lip-band RMS error per expression, mm", 3),
                ("Eyelid-band RMS error per expression, mm", 4),
                (
                    "Mouth opening per expression, mm: the clone's opening minus the truth's (negative: opened too little)",
                    5,
                ),
            ] {
                self.md_per_expression(&mut s, title, pick, &basic);
            }
        }
        self.md_worst_shapes(&mut s);
        self.md_curve(&mut s);
        self.md_notes(&mut s);
        s
    }

    /// The correspondence curve: mean RMS over the single shapes per target, N and
    /// method; on `warped` also through the exact correspondence and the found points'
    /// distance from the exact ones.
    fn md_curve(&self, s: &mut String) {
        if self.curve.is_empty() {
            return;
        }
        let mut ns: Vec<usize> = self.curve.iter().map(|r| r.points).collect();
        ns.sort_unstable();
        ns.dedup();
        let _ = writeln!(
            s,
            "\n### Correspondence curve: mean RMS error over the {} single shapes, mm, against the number of points found from the landmarks\n",
            self.curve[0].shapes
        );
        *s += "| target | method | correspondence |";
        for n in &ns {
            let _ = write!(s, " N = {n} |");
        }
        *s += "\n|---|---|---|";
        for _ in &ns {
            *s += "---:|";
        }
        *s += "\n";
        let mut keys: Vec<(&str, &str, &str)> = Vec::new();
        for r in &self.curve {
            let k = (
                r.target.as_str(),
                r.method.as_str(),
                r.correspondence.as_str(),
            );
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
        for (t, m, c) in &keys {
            let _ = write!(s, "| {t} | {m} | {c} |");
            for n in &ns {
                match self.curve.iter().find(|r| {
                    r.target == *t && r.method == *m && r.correspondence == *c && r.points == *n
                }) {
                    Some(r) => {
                        let _ = write!(s, " {:.3} |", r.mean_rms_mm);
                    }
                    None => *s += " — |",
                }
            }
            *s += "\n";
        }
        let found: Vec<&CurveRow> = self
            .curve
            .iter()
            .filter(|r| r.found_mean_mm.is_some())
            .collect();
        if !found.is_empty() {
            *s += "\nFound points against the exact ones on `warped`, mean / max mm:";
            for n in &ns {
                if let Some(r) = found.iter().find(|r| r.points == *n) {
                    let _ = write!(
                        s,
                        " N = {n}: {:.2} / {:.2};",
                        r.found_mean_mm.unwrap_or(0.0),
                        r.found_max_mm.unwrap_or(0.0)
                    );
                }
            }
            s.pop();
            *s += ".\n";
        }
    }

    /// The preamble and the tables of the targets and of the methods' settings.
    fn md_intro(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "Generated by `facebake eval` from the recipe `{}`. Source: {} vertices, {} markers. \
             Errors in mm; rel = RMS error / RMS true motion; far = vertices more than {} mm from every marker.\n",
            self.name, self.source.vertices, self.source.markers, self.far_from_markers_mm
        );
        *s += "| target | vertices | triangles | far vertices | of them below every marker | lip band | eyelid bands |\n|---|---:|---:|---:|---:|---:|---:|\n";
        for t in &self.targets {
            let _ = writeln!(
                s,
                "| {} ({}) | {} | {} | {} ({:.0}%) | {} | {} | {} |",
                t.name,
                t.description,
                t.vertices,
                t.triangles,
                t.far_vertices,
                100.0 * t.far_vertices as f64 / t.vertices.max(1) as f64,
                t.far_below_vertices
                    .map_or_else(|| "—".to_string(), |n| n.to_string()),
                t.lip_vertices,
                t.eyelid_vertices
            );
        }
        *s += "\n| method | settings |\n|---|---|\n";
        for m in &self.methods {
            let _ = writeln!(s, "| {} | {} |", m.label, m.describe());
        }
    }

    /// The means per target and method, over the composed expressions and over the single shapes.
    fn md_means(&self, s: &mut String) {
        for (set, title) in [
            (ExpressionKind::Basic, "Mean over the composed expressions"),
            (ExpressionKind::Shape, "Mean over the single shapes"),
        ] {
            let rows = self.summary_rows(set);
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(s, "\n**{title}** ({} expressions)\n", rows[0].expressions);
            *s += "| target | method | RMS | max | rel | flipped | far RMS | far rel | far flipped | far below RMS | far border RMS | lips RMS | eyelids RMS | mouth opening \\|err\\| | creases >15° | not in the truth | lip / lid crossings |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
            for r in rows {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.3} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} |",
                    r.target,
                    r.method,
                    r.mean_rms_mm,
                    r.mean_max_mm,
                    opt(r.rel, 3),
                    r.flipped,
                    opt(r.far_mean_rms_mm, 3),
                    opt(r.far_rel, 3),
                    r.far_flipped,
                    opt(r.far_below_mean_rms_mm, 3),
                    opt(r.far_border_mean_rms_mm, 3),
                    opt(r.lips_mean_rms_mm, 3),
                    opt(r.eyelids_mean_rms_mm, 3),
                    opt(r.mouth_opening_mean_abs_err_mm, 2),
                    r.creases,
                    r.creases_not_in_truth,
                    count(r.lip_crossings),
                    count(r.lid_crossings)
                );
            }
            for t in &self.targets {
                if let Some(q) = t.truth_quality.iter().find(|q| q.set == set) {
                    let _ = writeln!(
                        s,
                        "\nThe true shapes themselves on `{}`: {} creases >15°, lip / lid crossings {} / {}.",
                        t.name,
                        q.creases,
                        count(q.lip_crossings),
                        count(q.lid_crossings)
                    );
                }
            }
        }
    }

    /// One table of a number per basic expression (`pick`: 0 RMS, 1 far RMS, 2 max, 3 lips, 4 eyelids, 5 mouth opening), the truth's row first.
    fn md_per_expression(&self, s: &mut String, title: &str, pick: usize, basic: &[&str]) {
        if pick == 5
            && self
                .expressions
                .iter()
                .all(|e| e.mouth_opening_mm.is_none())
        {
            return; // no mouth opening measured (a closed mouth, other marker names)
        }
        let _ = writeln!(s, "\n**{title}**\n");
        *s += "| target | method |";
        for b in basic {
            let _ = write!(s, " {b} |");
        }
        *s += "\n|---|---|";
        *s += &"---:|".repeat(basic.len());
        *s += "\n";
        let motion: Vec<String> = basic
            .iter()
            .map(|b| {
                let e = self.expressions.iter().find(|e| &e.name == b).unwrap();
                match pick {
                    0 => format!("{:.3}", e.motion_rms_mm),
                    1 => opt(e.far_motion_rms_mm, 3),
                    2 => format!("{:.2}", e.motion_max_mm),
                    3 => opt(e.lips_motion_rms_mm, 3),
                    4 => opt(e.eyelids_motion_rms_mm, 3),
                    _ => opt(e.mouth_opening_mm, 2),
                }
            })
            .collect();
        let first = if pick == 5 {
            match self.targets.first().and_then(|t| t.rest_mouth_opening_mm) {
                Some(rest) => format!("(true opening; {rest:.2} at rest)"),
                None => "(true opening)".into(),
            }
        } else {
            "(true motion)".into()
        };
        let _ = writeln!(
            s,
            "| {first} | |{}",
            motion.iter().map(|m| format!(" {m} |")).collect::<String>()
        );
        for t in &self.targets {
            for m in &self.methods {
                let _ = write!(s, "| {} | {} |", t.name, m.label);
                for b in basic {
                    let cell = match self.row(&t.name, &m.label, b) {
                        None => "failed".to_string(),
                        Some(r) => match pick {
                            0 => format!("{:.3} ({})", r.rms_mm, opt(r.rel, 2)),
                            1 => {
                                format!("{} ({})", opt(r.far_rms_mm, 3), opt(r.far_rel, 2))
                            }
                            2 => format!("{:.2} ({})", r.max_mm, r.flipped),
                            3 => opt(r.lips_rms_mm, 3),
                            4 => opt(r.eyelids_rms_mm, 3),
                            _ => opt(r.mouth_opening_err_mm, 2),
                        },
                    };
                    let _ = write!(s, " {cell} |");
                }
                *s += "\n";
            }
        }
    }

    /// Where the methods fail most: the single shapes with the largest mean RMS.
    fn md_worst_shapes(&self, s: &mut String) {
        let shapes: Vec<&ExpressionInfo> = self
            .expressions
            .iter()
            .filter(|e| e.kind == ExpressionKind::Shape)
            .collect();
        if let (Some(t), false) = (self.targets.first(), shapes.is_empty()) {
            let mut worst: Vec<(f64, &str)> = shapes
                .iter()
                .map(|e| {
                    let rs: Vec<f64> = self
                        .results
                        .iter()
                        .filter(|r| r.target == t.name && r.expression == e.name)
                        .map(|r| r.rms_mm)
                        .collect();
                    (
                        rs.iter().sum::<f64>() / rs.len().max(1) as f64,
                        e.name.as_str(),
                    )
                })
                .collect();
            worst.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
            let _ = writeln!(
                s,
                "\n**Single shapes with the largest error** (target `{}`, RMS mm; rel in brackets)\n",
                t.name
            );
            *s += "| shape | true motion RMS / max |";
            for m in &self.methods {
                let _ = write!(s, " {} |", m.label);
            }
            *s += "\n|---|---:|";
            *s += &"---:|".repeat(self.methods.len());
            *s += "\n";
            for (_, name) in worst.iter().take(8) {
                let e = shapes.iter().find(|e| e.name == *name).unwrap();
                let _ = write!(
                    s,
                    "| {name} | {:.2} / {:.1} |",
                    e.motion_rms_mm, e.motion_max_mm
                );
                for m in &self.methods {
                    let cell = self
                        .row(&t.name, &m.label, name)
                        .map(|r| format!("{:.3} ({})", r.rms_mm, opt(r.rel, 2)))
                        .unwrap_or_else(|| "failed".into());
                    let _ = write!(s, " {cell} |");
                }
                *s += "\n";
            }
        }
    }

    /// The warnings and failures, one bullet each.
    fn md_notes(&self, s: &mut String) {
        if !self.notes.is_empty() {
            *s += "\nNotes:\n\n";
            for n in &self.notes {
                let _ = writeln!(
                    s,
                    "- {}{} on `{}`: {}",
                    if n.failed { "**failed** " } else { "" },
                    n.method,
                    n.target,
                    n.message
                );
            }
        }
    }
}
