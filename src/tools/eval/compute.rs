//! The measurement itself, on plain data: markers sampled on the ground truth, cloned
//! back by every method onto every target, every vertex compared with the truth.

use rayon::prelude::*;

use super::curve::{Found, found};
use super::recipe::{CorrespondencePlan, ExpressionKind, Method, MethodPlan, TargetKind};
use super::regions;
use super::remesh;
use super::report::{
    EvalReport, ExpressionInfo, MethodInfo, Note, ResultRow, SourceInfo, SummaryRow, TargetInfo,
    TruthQuality,
};
use super::warp::Warp;
use crate::core::geom::{self, V3};
use crate::io::mesh::TargetMesh;
use crate::retarget::{self, FeaturePoint};
use crate::solve::basis::ResponseBasis;
use crate::solve::deform;
use crate::solve::jaw_bulge::JawBulge;
use crate::solve::rbf;
use crate::solve::{Deformer, UnconstrainedPolicy};

/// A ground-truth expression on the source: the displacement of every welded vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Expression {
    pub name: String,
    pub kind: ExpressionKind,
    pub facs: Option<String>,
    /// What it is made of: shape → weight.
    pub shapes: Vec<(String, f64)>,
    /// `V_true − V_rest`, mesh units (metres), one per welded vertex of the source.
    pub displacement: Vec<V3>,
}

/// Everything [`evaluate`] needs, in memory. Lengths are in metres.
pub struct EvalInput<'a> {
    pub name: &'a str,
    /// Units of the source files (for the report).
    pub units: &'a str,
    pub mesh: &'a TargetMesh,
    pub markers: &'a [FeaturePoint],
    pub expressions: &'a [Expression],
    pub methods: &'a [MethodPlan],
    pub targets: &'a [TargetKind],
    pub far_mm: f64,
    /// Keep the solved fields of these expressions (indices) on this target, for pictures.
    pub keep: Option<(TargetKind, &'a [usize])>,
    /// The 68 Multi-PIE landmarks on the source and the correspondence section (needed by
    /// the `warped` target and the curve).
    pub multipie: Option<&'a [V3]>,
    pub correspondence: Option<&'a CorrespondencePlan>,
}

/// Solved fields kept for the contact sheet.
#[derive(Debug, Clone)]
pub struct Kept {
    pub target: TargetKind,
    pub rest: Vec<V3>,
    pub triangles: Vec<[u32; 3]>,
    /// Marker points on the target's rest surface.
    pub markers: Vec<V3>,
    /// Indices into the input expressions.
    pub expressions: Vec<usize>,
    /// Per kept expression: the marker displacements that drove the clone.
    pub marker_motion: Vec<Vec<V3>>,
    /// Per kept expression: the true displacement of every target vertex.
    pub truth: Vec<Vec<V3>>,
    /// Per method (label, in input order): per kept expression, the solved displacement;
    /// `None` when the method failed on this target.
    pub solved: Vec<(String, Option<Vec<Vec<V3>>>)>,
}

pub struct Evaluation {
    pub report: EvalReport,
    pub kept: Option<Kept>,
}

/// One target mesh with its markers, truth and far region.
struct Target {
    kind: TargetKind,
    positions: Vec<V3>,
    triangles: Vec<[u32; 3]>,
    stencils: Vec<Vec<(u32, f64)>>,
    marker_pos: Vec<V3>,
    /// Per expression.
    truth: Vec<Vec<V3>>,
    far: Vec<bool>,
    far_tri: Vec<bool>,
    /// Far vertices below every marker (under the chin; None without a face frame).
    far_below: Option<Vec<bool>>,
    /// The lip and eyelid bands (see `regions`).
    regions: regions::Regions,
    /// Creases and crossings, as the capture eval counts them.
    quality: super::quality::QualityMesh,
    /// The warp, the landmarks on this target and how well its marker map was found
    /// (`warped` only; the landmarks are the source's on the others).
    warp: Option<Warp>,
    landmarks: Vec<(String, V3)>,
    found: Option<Found>,
}

/// The correspondence landmarks on the source, named `mp<i>` (i in iBUG order).
fn source_landmarks(input: &EvalInput) -> Vec<(String, V3)> {
    match (input.multipie, input.correspondence) {
        (Some(mp), Some(c)) => c
            .landmarks
            .iter()
            .map(|&i| (format!("mp{i}"), mp[i]))
            .collect(),
        _ => Vec::new(),
    }
}

fn correspond_options(input: &EvalInput, points: usize) -> retarget::correspond::CorrespondOptions {
    let d = retarget::correspond::CorrespondOptions::default();
    retarget::correspond::CorrespondOptions {
        points,
        refine: input.correspondence.map_or(d.refine, |c| c.refine),
        ..d
    }
}

fn describe(kind: TargetKind) -> &'static str {
    match kind {
        TargetKind::Same => "the source mesh itself",
        TargetKind::Subdivided => {
            "1-to-4 midpoint subdivision, one inner edge per original triangle flipped to a median"
        }
        TargetKind::SubdividedRegular => "1-to-4 midpoint subdivision (regular split)",
        TargetKind::Warped => {
            "the source and its shapes through a smooth warp (wider jaw, longer nose, closer eyes); markers found from landmarks"
        }
    }
}

/// Stencil of the surface point closest to `p`.
fn surface_stencil(mesh: &TargetMesh, p: V3) -> Option<Vec<(u32, f64)>> {
    let (t, b, _) = retarget::closest_point(mesh, p)?;
    Some(retarget::surface_stencil(mesh, t, b))
}

fn sample(stencil: &[(u32, f64)], field: &[V3]) -> V3 {
    stencil.iter().fold([0.0; 3], |acc, &(v, b)| {
        geom::add(acc, geom::scale(field[v as usize], b))
    })
}

fn build_target(kind: TargetKind, input: &EvalInput) -> Result<Target, String> {
    let mesh = input.mesh;
    let mut marker_pos: Vec<V3> = input.markers.iter().map(|m| m.position).collect();
    let mut landmarks = source_landmarks(input);
    let (mut warp, mut found_map) = (None, None);
    let (positions, triangles, stencils, truth) = match kind {
        TargetKind::Same => (
            mesh.positions.clone(),
            mesh.triangles.clone(),
            input.markers.iter().map(|m| m.stencil.clone()).collect(),
            input
                .expressions
                .iter()
                .map(|e| e.displacement.clone())
                .collect::<Vec<_>>(),
        ),
        TargetKind::Subdivided | TargetKind::SubdividedRegular => {
            let r = remesh::subdivide(
                &mesh.positions,
                &mesh.triangles,
                kind == TargetKind::Subdivided,
            );
            let sub = TargetMesh {
                name: format!("{}_{}", mesh.name, kind.as_str()),
                positions: r.positions.clone(),
                triangles: r.triangles.clone(),
                vertex_to_weld: (0..r.positions.len() as u32).collect(),
                render_to_weld: (0..r.positions.len() as u32).collect(),
            };
            let stencils = marker_pos
                .iter()
                .zip(input.markers)
                .map(|(&p, m)| {
                    surface_stencil(&sub, p)
                        .ok_or_else(|| format!("marker `{}` has no surface to sit on", m.marker))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let truth = input
                .expressions
                .par_iter()
                .map(|e| r.interpolate(&e.displacement))
                .collect();
            (r.positions, r.triangles, stencils, truth)
        }
        TargetKind::Warped => {
            let mp = input
                .multipie
                .ok_or("the warped target needs the correspondence landmarks")?;
            let w = Warp::from_landmarks(mp)?;
            let positions = w.positions(&mesh.positions);
            let warped = TargetMesh {
                name: format!("{}_warped", mesh.name),
                positions: positions.clone(),
                triangles: mesh.triangles.clone(),
                vertex_to_weld: mesh.vertex_to_weld.clone(),
                render_to_weld: mesh.render_to_weld.clone(),
            };
            let on_target: Vec<(String, V3)> = landmarks
                .iter()
                .map(|(n, p)| (n.clone(), w.apply(*p)))
                .collect();
            let named: Vec<(String, V3)> = input
                .markers
                .iter()
                .map(|m| (m.marker.clone(), m.position))
                .collect();
            let (placed, _) = retarget::correspond::carry(
                &named,
                &landmarks,
                &warped,
                &on_target,
                &correspond_options(input, named.len()),
            )?;
            let exact: Vec<V3> = marker_pos.iter().map(|&p| w.apply(p)).collect();
            found_map = Some(found(&placed, &exact));
            marker_pos = placed.iter().map(|f| f.position).collect();
            let truth = input
                .expressions
                .par_iter()
                .map(|e| w.displacement(&mesh.positions, &positions, &e.displacement))
                .collect();
            landmarks = on_target;
            warp = Some(w);
            (
                positions,
                mesh.triangles.clone(),
                placed.into_iter().map(|f| f.stencil).collect(),
                truth,
            )
        }
    };
    let far_m = input.far_mm * 1e-3;
    let far: Vec<bool> = retarget::nearest_distances(&positions, &marker_pos)
        .into_iter()
        .map(|d| d > far_m)
        .collect();
    let far_tri = triangles
        .iter()
        .map(|t| t.iter().all(|&v| far[v as usize]))
        .collect();
    let named: Vec<(&str, V3)> = input
        .markers
        .iter()
        .zip(&marker_pos)
        .map(|(m, &p)| (m.marker.as_str(), p))
        .collect();
    let regions = regions::regions(&positions, &triangles, &named);
    let far_below = below_every_marker(&positions, &named)
        .map(|below| below.into_iter().zip(&far).map(|(b, &f)| b && f).collect());
    let quality = super::quality::QualityMesh::new(
        &positions,
        &triangles,
        &regions.lips,
        &regions.eyelids,
        &marker_pos,
    );
    Ok(Target {
        kind,
        positions,
        triangles,
        stencils,
        marker_pos,
        truth,
        far,
        far_tri,
        far_below,
        regions,
        quality,
        warp,
        landmarks,
        found: found_map,
    })
}

/// Per vertex: lower than every marker along the markers' face frame's up axis. None when
/// the marker names give no face frame (markers::regions::face_frame).
fn below_every_marker(positions: &[V3], markers: &[(&str, V3)]) -> Option<Vec<bool>> {
    let named: Vec<(String, V3)> = markers.iter().map(|(n, p)| (n.to_string(), *p)).collect();
    let frame = crate::retarget::regions::face_frame(&named).ok()?;
    let lowest = markers
        .iter()
        .map(|(_, p)| frame.local(*p)[1])
        .fold(f64::INFINITY, f64::min);
    Some(
        positions
            .iter()
            .map(|&p| frame.local(p)[1] < lowest)
            .collect(),
    )
}

/// One method on one target: its response basis, the deformer when shapes are refined,
/// the jaw bulge added after, and notes about them.
struct MethodSolver {
    basis: ResponseBasis,
    refiner: Option<Deformer>,
    bulge: Option<JawBulge>,
    notes: Vec<String>,
}

fn basis(m: &MethodPlan, t: &Target, markers: &[FeaturePoint]) -> Result<MethodSolver, String> {
    let Some(setup) = m.laplacian_setup() else {
        let b = rbf::response_basis(&t.positions, &t.marker_pos, m.kernel)
            .map_err(|e| e.to_string())?;
        return Ok(MethodSolver {
            basis: b,
            refiner: None,
            bulge: None,
            notes: Vec::new(),
        });
    };
    let weights: Vec<f64> = markers.iter().map(|f| f.weight).collect();
    let lip = retarget::lip_kinds(markers);
    let built = deform::build(
        &t.positions,
        &t.triangles,
        &t.stencils,
        &weights,
        &t.marker_pos,
        &lip,
        &setup,
        UnconstrainedPolicy::Rest,
    )
    .map_err(|e| e.to_string())?;
    let d = built.deformer;
    let mut notes = Vec::new();
    if m.anchor_beyond > 0.0 {
        notes.push(format!(
            "{} vertices anchored at rest (beyond {} marker spacings = {:.1} mm, weight {})",
            built.anchored,
            m.anchor_beyond,
            built.anchor_radius * 1e3,
            m.anchor_weight
        ));
    }
    if let Some(l) = built.prior_lambda {
        notes.push(format!(
            "rbf prior: beta {} -> lambda {l:.5} (mean edge {:.2} mm, marker spacing {:.1} mm)",
            m.rbf_prior,
            deform::mean_edge_length(&t.positions, &t.triangles) * 1e3,
            retarget::median_spacing(&t.marker_pos) * 1e3
        ));
    }
    if m.tension > 0.0 {
        notes.push(format!(
            "tension: gamma {} -> mu {:.6}",
            m.tension,
            deform::tension_mu(&t.positions, &t.triangles, &t.marker_pos, m.tension)
        ));
    }
    if built.far_pulled > 0 {
        notes.push(format!(
            "far pull: kappa {} -> weight {:.6} on {} vertices (beyond {} marker spacings = {:.1} mm)",
            m.far_pull,
            built.far_pull_weight,
            built.far_pulled,
            m.far_pull_beyond,
            built.far_pull_radius * 1e3
        ));
    }
    if d.incompressible_rows() > 0 {
        notes.push(format!(
            "incompressible skin: nu {} on {} triangles (beyond {} marker spacings, depth {} spacing)",
            m.incompressible,
            d.incompressible_rows(),
            crate::solve::incompressible::BEYOND_SPACINGS,
            crate::solve::incompressible::DEPTH_SPACINGS
        ));
    }
    let w = &d.stats.weights;
    if w.negative_edge_weights > 0 {
        notes.push(format!(
            "{} negative cotangent edge weights (of {} directed weights; {} obtuse triangles)",
            w.negative_edge_weights, w.weights, w.obtuse_triangles
        ));
    }
    if d.stats.held_vertices > 0 {
        notes.push(format!(
            "{} vertices in {} pieces without a marker held at rest",
            d.stats.held_vertices, d.stats.held_pieces
        ));
    }
    let mut bulge = None;
    if m.jaw_bulge > 0.0 {
        let named: Vec<(String, V3)> = markers
            .iter()
            .zip(&t.marker_pos)
            .map(|(f, &p)| (f.marker.clone(), p))
            .collect();
        match JawBulge::new(&t.positions, &t.triangles, &named, m.jaw_bulge) {
            Ok(b) => {
                notes.push(format!(
                    "jaw bulge: g {} on {} vertices (below every marker, and lower than the mouth corners beyond {} marker spacing)",
                    m.jaw_bulge,
                    b.vertices,
                    crate::solve::jaw_bulge::FAR_SPACINGS
                ));
                bulge = Some(b);
            }
            Err(why) => notes.push(format!("jaw bulge: not applied: {why}")),
        }
    }
    let refines = m.rotations > 0 || d.incompressible_rows() > 0;
    Ok(MethodSolver {
        basis: built.basis,
        refiner: refines.then_some(d),
        bulge,
        notes,
    })
}

/// The sum of the values that are there (None when none is).
fn sum_some(v: impl Iterator<Item = Option<usize>>) -> Option<usize> {
    v.fold(None, |acc, x| match (acc, x) {
        (a, None) => a,
        (a, Some(x)) => Some(a.unwrap_or(0) + x),
    })
}

fn mm(x: f64) -> f64 {
    x * 1e3
}

/// Error sums over a vertex subset.
#[derive(Default, Clone, Copy)]
struct Acc {
    n: usize,
    err2: f64,
    max: f64,
    truth2: f64,
}

impl Acc {
    fn add(&mut self, err: f64, truth: f64) {
        self.n += 1;
        self.err2 += err * err;
        self.max = self.max.max(err);
        self.truth2 += truth * truth;
    }
    fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.err2 / self.n as f64).sqrt())
    }
    fn rel(&self) -> Option<f64> {
        (self.truth2 > 0.0).then(|| (self.err2 / self.truth2).sqrt())
    }
}

/// The mouth's opening on `V_rest + u`, metres (None without a measured opening; see
/// [`regions`]).
fn mouth_opening(t: &Target, u: &[V3]) -> Option<f64> {
    let [a, b] = t.regions.mouth_gap?;
    let at = |v: u32| geom::add(t.positions[v as usize], u[v as usize]);
    Some(geom::dist(at(a), at(b)))
}

fn tri_normal(p: &[V3], u: &[V3], t: &[u32; 3]) -> V3 {
    geom::area_normal(t.map(|i| geom::add(p[i as usize], u[i as usize])))
}

fn measure(
    t: &Target,
    e: usize,
    solved: &[V3],
    d: &[V3],
    method: &str,
    expr: &Expression,
) -> ResultRow {
    let truth = &t.truth[e];
    let (mut all, mut far) = (Acc::default(), Acc::default());
    let (mut lips, mut eyelids) = (Acc::default(), Acc::default());
    let (mut below, mut border) = (Acc::default(), Acc::default());
    for i in 0..truth.len() {
        let err = geom::dist(solved[i], truth[i]);
        let mag = geom::norm(truth[i]);
        all.add(err, mag);
        if t.far[i] {
            far.add(err, mag);
            if let Some(b) = &t.far_below {
                if b[i] { &mut below } else { &mut border }.add(err, mag);
            }
        }
        if t.regions.lips[i] {
            lips.add(err, mag);
        }
        if t.regions.eyelids[i] {
            eyelids.add(err, mag);
        }
    }
    let (mut flipped, mut far_flipped) = (0, 0);
    for (k, tri) in t.triangles.iter().enumerate() {
        let nt = tri_normal(&t.positions, truth, tri);
        if geom::dot(nt, nt) == 0.0 {
            continue;
        }
        if geom::dot(nt, tri_normal(&t.positions, solved, tri)) < 0.0 {
            flipped += 1;
            if t.far_tri[k] {
                far_flipped += 1;
            }
        }
    }
    let marker_max = t
        .stencils
        .iter()
        .zip(d)
        .map(|(s, &dk)| geom::dist(sample(s, solved), dk))
        .fold(0.0, f64::max);
    let opening = mouth_opening(t, solved);
    let q = t.quality.measure(&t.positions, solved);
    ResultRow {
        target: t.kind.as_str().into(),
        method: method.into(),
        expression: expr.name.clone(),
        kind: expr.kind,
        rms_mm: mm(all.rms().unwrap_or(0.0)),
        max_mm: mm(all.max),
        rel: all.rel(),
        flipped,
        marker_max_mm: mm(marker_max),
        far_rms_mm: far.rms().map(mm),
        far_max_mm: (far.n > 0).then(|| mm(far.max)),
        far_rel: far.rel(),
        far_flipped,
        far_below_rms_mm: below.rms().map(mm),
        far_border_rms_mm: border.rms().map(mm),
        motion_rms_mm: mm((all.truth2 / all.n.max(1) as f64).sqrt()),
        far_motion_rms_mm: (far.n > 0).then(|| mm((far.truth2 / far.n as f64).sqrt())),
        lips_rms_mm: lips.rms().map(mm),
        eyelids_rms_mm: eyelids.rms().map(mm),
        mouth_opening_mm: opening.map(mm),
        mouth_opening_err_mm: opening
            .zip(mouth_opening(t, truth))
            .map(|(c, tr)| mm(c - tr)),
        creases: q.creases,
        deep_creases: q.deep_creases,
        creases_not_in_truth: t.quality.creases_not_in(solved, truth),
        lip_crossings: q.lip_crossings,
        lid_crossings: q.lid_crossings,
    }
}

/// Runs the whole comparison.
pub fn evaluate(input: &EvalInput) -> Result<Evaluation, String> {
    // Marker displacements, sampled on the source's ground truth: the same for every target.
    let motion: Vec<Vec<V3>> = input
        .expressions
        .iter()
        .map(|e| {
            input
                .markers
                .iter()
                .map(|m| sample(&m.stencil, &e.displacement))
                .collect()
        })
        .collect();

    let mut targets_info = Vec::new();
    let mut results: Vec<ResultRow> = Vec::new();
    let mut notes: Vec<Note> = Vec::new();
    let mut kept = None;
    let mut expressions_info: Vec<ExpressionInfo> = Vec::new();
    let mut curve = Vec::new();

    let kinds: Vec<ExpressionKind> = input.expressions.iter().map(|e| e.kind).collect();
    for &kind in input.targets {
        let t = build_target(kind, input)?;
        targets_info.push(target_info(kind, &t, &kinds));
        if kind == TargetKind::Same || expressions_info.is_empty() {
            expressions_info = expression_infos(input, &t);
        }
        let keep_here: Option<&[usize]> =
            input.keep.and_then(|(k, idx)| (k == kind).then_some(idx));
        let jobs: Vec<Job> = input
            .methods
            .par_iter()
            .map(|m| solve_method(input, m, &t, &motion, keep_here))
            .collect();
        let mut solved_kept = Vec::new();
        for (m, (rows, method_notes, res)) in input.methods.iter().zip(jobs) {
            results.extend(rows);
            for n in method_notes {
                notes.push(Note {
                    target: kind.as_str().into(),
                    method: m.label.clone(),
                    failed: false,
                    message: n,
                });
            }
            match res {
                Ok(k) => solved_kept.push((m.label.clone(), k)),
                Err(e) => {
                    notes.push(Note {
                        target: kind.as_str().into(),
                        method: m.label.clone(),
                        failed: true,
                        message: e,
                    });
                    solved_kept.push((m.label.clone(), None));
                }
            }
        }
        if let Some(c) = input.correspondence
            && !c.points.is_empty()
        {
            let methods: Vec<&MethodPlan> = c.methods.iter().map(|&i| &input.methods[i]).collect();
            let ct = super::curve::CurveTarget {
                kind,
                positions: &t.positions,
                triangles: &t.triangles,
                truth: &t.truth,
                landmarks: &t.landmarks,
                warp: t.warp.as_ref(),
            };
            let shapes: Vec<(usize, &[V3])> = input
                .expressions
                .iter()
                .enumerate()
                .filter(|(_, e)| e.kind == ExpressionKind::Shape)
                .map(|(i, e)| (i, e.displacement.as_slice()))
                .collect();
            curve.extend(super::curve::run(
                input.mesh,
                &source_landmarks(input),
                &shapes,
                &ct,
                &c.points,
                &methods,
                c.refine,
            )?);
        }
        if let Some(idx) = keep_here {
            kept = Some(Kept {
                target: kind,
                rest: t.positions.clone(),
                triangles: t.triangles.clone(),
                markers: t.marker_pos.clone(),
                expressions: idx.to_vec(),
                marker_motion: idx.iter().map(|&e| motion[e].clone()).collect(),
                truth: idx.iter().map(|&e| t.truth[e].clone()).collect(),
                solved: solved_kept,
            });
        }
    }

    let summary = summarize(input, &results);
    let report = EvalReport {
        name: input.name.into(),
        definitions: super::report::definitions(input.far_mm),
        source: SourceInfo {
            vertices: input.mesh.vertex_count(),
            triangles: input.mesh.triangles.len(),
            markers: input.markers.len(),
            units: input.units.into(),
        },
        far_from_markers_mm: input.far_mm,
        targets: targets_info,
        methods: input.methods.iter().map(method_info).collect(),
        expressions: expressions_info,
        notes,
        results,
        summary,
        curve,
    };
    Ok(Evaluation { report, kept })
}

/// What one method produced on one target: a row per expression, its notes, and the
/// solved fields kept for the sheet (or why it failed).
type Job = (
    Vec<ResultRow>,
    Vec<String>,
    Result<Option<Vec<Vec<V3>>>, String>,
);

/// One method on one target: its basis, every expression cloned (refined and bulged as
/// the method says) and measured against the truth.
fn solve_method(
    input: &EvalInput,
    m: &MethodPlan,
    t: &Target,
    motion: &[Vec<V3>],
    keep_here: Option<&[usize]>,
) -> Job {
    let ms = match basis(m, t, input.markers) {
        Ok(x) => x,
        Err(e) => return (Vec::new(), Vec::new(), Err(e)),
    };
    let mut solved = ms.basis.apply_frames(motion);
    if let Some(d) = &ms.refiner {
        solved = d.refine_all(solved, m.rotations);
    }
    if let Some(b) = &ms.bulge {
        for (u, d) in solved.iter_mut().zip(motion) {
            b.apply(d, u);
        }
    }
    let method_notes = ms.notes;
    let rows = (0..input.expressions.len())
        .map(|e| {
            measure(
                t,
                e,
                &solved[e],
                &motion[e],
                &m.label,
                &input.expressions[e],
            )
        })
        .collect();
    let keep = keep_here.map(|idx| idx.iter().map(|&e| solved[e].clone()).collect());
    (rows, method_notes, Ok(keep))
}

/// The report's line on one target: sizes, far region and bands.
fn target_info(kind: TargetKind, t: &Target, kinds: &[ExpressionKind]) -> TargetInfo {
    let truth_quality = [ExpressionKind::Basic, ExpressionKind::Shape]
        .into_iter()
        .filter_map(|set| {
            let q: Vec<_> = (0..t.truth.len())
                .filter(|&e| kinds.get(e) == Some(&set))
                .map(|e| t.quality.measure(&t.positions, &t.truth[e]))
                .collect();
            (!q.is_empty()).then(|| TruthQuality {
                set,
                creases: q.iter().map(|q| q.creases).sum(),
                lip_crossings: sum_some(q.iter().map(|q| q.lip_crossings)),
                lid_crossings: sum_some(q.iter().map(|q| q.lid_crossings)),
            })
        })
        .collect();
    TargetInfo {
        truth_quality,
        name: kind.as_str().into(),
        description: describe(kind).into(),
        vertices: t.positions.len(),
        triangles: t.triangles.len(),
        far_vertices: t.far.iter().filter(|&&f| f).count(),
        far_triangles: t.far_tri.iter().filter(|&&f| f).count(),
        far_below_vertices: t
            .far_below
            .as_ref()
            .map(|b| b.iter().filter(|&&f| f).count()),
        lip_vertices: t.regions.lips.iter().filter(|&&f| f).count(),
        eyelid_vertices: t.regions.eyelids.iter().filter(|&&f| f).count(),
        rest_mouth_opening_mm: mouth_opening(t, &vec![[0.0; 3]; t.positions.len()]).map(mm),
        found_markers_mm: t
            .found
            .map(|f| [f.mean, f.max, f.off_mean, f.off_max].map(mm)),
    }
}

/// The true motion of every expression on a target: RMS and max overall and per region,
/// and the mouth opening.
fn expression_infos(input: &EvalInput, t: &Target) -> Vec<ExpressionInfo> {
    input
        .expressions
        .iter()
        .zip(&t.truth)
        .map(|(e, u)| {
            let mut all = Acc::default();
            let (mut far, mut lips, mut eyelids) = (Acc::default(), Acc::default(), Acc::default());
            for (i, &ui) in u.iter().enumerate() {
                let m = geom::norm(ui);
                all.add(m, m);
                for (inside, acc) in [
                    (t.far[i], &mut far),
                    (t.regions.lips[i], &mut lips),
                    (t.regions.eyelids[i], &mut eyelids),
                ] {
                    if inside {
                        acc.add(m, m);
                    }
                }
            }
            ExpressionInfo {
                name: e.name.clone(),
                kind: e.kind,
                facs: e.facs.clone(),
                shapes: e.shapes.iter().cloned().collect(),
                motion_rms_mm: mm(all.rms().unwrap_or(0.0)),
                motion_max_mm: mm(all.max),
                far_motion_rms_mm: far.rms().map(mm),
                lips_motion_rms_mm: lips.rms().map(mm),
                eyelids_motion_rms_mm: eyelids.rms().map(mm),
                mouth_opening_mm: mouth_opening(t, u).map(mm),
            }
        })
        .collect()
}

/// The report's line on one method: the settings that apply to it (the rest left out).
fn method_info(m: &MethodPlan) -> MethodInfo {
    MethodInfo {
        label: m.label.clone(),
        method: m.method,
        is_default: m.is_default,
        constraint_weight: (m.method != Method::Rbf).then_some(m.constraint_weight),
        kernel: (m.method == Method::Rbf).then_some(m.kernel),
        anchor_beyond: (m.method != Method::Rbf && m.anchor_beyond > 0.0)
            .then_some(m.anchor_beyond),
        anchor_weight: (m.method != Method::Rbf && m.anchor_beyond > 0.0)
            .then_some(m.anchor_weight),
        rotations: (m.rotations > 0).then_some(m.rotations),
        rbf_prior: (m.rbf_prior > 0.0).then_some(m.rbf_prior),
        tension: (m.tension > 0.0).then_some(m.tension),
        far_pull: (m.far_pull > 0.0).then_some(m.far_pull),
        far_pull_beyond: (m.far_pull > 0.0).then_some(m.far_pull_beyond),
        incompressible: (m.incompressible > 0.0).then_some(m.incompressible),
        jaw_bulge: (m.jaw_bulge > 0.0).then_some(m.jaw_bulge),
        lip_pull: (m.lip_pull > 0.0).then_some(m.lip_pull),
        lip_line_tension: (m.tension > 0.0 && m.lip_line_tension < 1.0)
            .then_some(m.lip_line_tension),
    }
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in xs {
        s += x;
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

/// sqrt(Σ err² / Σ motion²) over (error RMS, motion RMS) pairs on one vertex set.
fn pooled(pairs: impl Iterator<Item = (Option<f64>, Option<f64>)>) -> Option<f64> {
    let (mut e, mut m) = (0.0, 0.0);
    for (a, b) in pairs {
        if let (Some(a), Some(b)) = (a, b) {
            e += a * a;
            m += b * b;
        }
    }
    (m > 0.0).then(|| (e / m).sqrt())
}

fn summarize(input: &EvalInput, results: &[ResultRow]) -> Vec<SummaryRow> {
    let mut out = Vec::new();
    for &kind in input.targets {
        for m in input.methods {
            for set in [ExpressionKind::Basic, ExpressionKind::Shape] {
                let rows: Vec<&ResultRow> = results
                    .iter()
                    .filter(|r| r.target == kind.as_str() && r.method == m.label && r.kind == set)
                    .collect();
                if rows.is_empty() {
                    continue;
                }
                out.push(SummaryRow {
                    target: kind.as_str().into(),
                    method: m.label.clone(),
                    set,
                    expressions: rows.len(),
                    mean_rms_mm: mean(rows.iter().map(|r| r.rms_mm)).unwrap_or(0.0),
                    mean_max_mm: mean(rows.iter().map(|r| r.max_mm)).unwrap_or(0.0),
                    rel: pooled(rows.iter().map(|r| (Some(r.rms_mm), Some(r.motion_rms_mm)))),
                    flipped: rows.iter().map(|r| r.flipped).sum(),
                    far_mean_rms_mm: mean(rows.iter().filter_map(|r| r.far_rms_mm)),
                    far_rel: pooled(rows.iter().map(|r| (r.far_rms_mm, r.far_motion_rms_mm))),
                    far_flipped: rows.iter().map(|r| r.far_flipped).sum(),
                    far_below_mean_rms_mm: mean(rows.iter().filter_map(|r| r.far_below_rms_mm)),
                    far_border_mean_rms_mm: mean(rows.iter().filter_map(|r| r.far_border_rms_mm)),
                    lips_mean_rms_mm: mean(rows.iter().filter_map(|r| r.lips_rms_mm)),
                    eyelids_mean_rms_mm: mean(rows.iter().filter_map(|r| r.eyelids_rms_mm)),
                    mouth_opening_mean_abs_err_mm: mean(
                        rows.iter()
                            .filter_map(|r| r.mouth_opening_err_mm.map(f64::abs)),
                    ),
                    creases: rows.iter().map(|r| r.creases).sum(),
                    creases_not_in_truth: rows.iter().map(|r| r.creases_not_in_truth).sum(),
                    lip_crossings: sum_some(rows.iter().map(|r| r.lip_crossings)),
                    lid_crossings: sum_some(rows.iter().map(|r| r.lid_crossings)),
                });
            }
        }
    }
    out
}
