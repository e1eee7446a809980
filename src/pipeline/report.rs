//! The bake report: what was baked, how big, how long, how well. Printed as a summary on
//! stdout and written as JSON with `--report`.

use serde::Serialize;

use crate::core::text::count;

use crate::clean::CleanReport;
use crate::io::mesh::check::MeshCheck;
use crate::retarget::AlignReport;
use crate::solve::DeformerStats;

/// What a bake did: printed by `summary`, written as JSON with `--report`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct BakeReport {
    /// Version of facebake that baked.
    pub facebake: String,
    /// The recipe file, as given.
    pub recipe: String,
    /// Threads of the rayon pool the bake ran on.
    pub threads: usize,
    /// One per character baked or found up to date (the shard's), in recipe order.
    pub characters: Vec<CharacterReport>,
    /// `output.combined`: the one file every character was written into (absent
    /// otherwise; each character's `output` names it too).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub combined: Option<CombinedReport>,
    /// Seconds for the whole bake, until the last file was written.
    pub total_s: f64,
    /// Peak resident memory of the process (Linux VmHWM), MiB; 0 where unknown.
    pub peak_memory_mib: f64,
}

/// The combined file of `output.combined`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CombinedReport {
    /// The combined file: `<out>/<combined>.glb`, or its `.gltf`.
    pub output: String,
    /// Bytes written (the .gltf's .bin included).
    pub output_bytes: usize,
    /// The characters it holds, in recipe order.
    pub characters: Vec<String>,
    /// Seconds to combine the characters' documents and write the file.
    pub write_s: f64,
}

/// One character: its mesh, solve, targets, timings and clips (only `name`, `status`, `mesh`
/// and `output` when it is up to date).
#[derive(Debug, Clone, Default, Serialize)]
pub struct CharacterReport {
    /// Character name (the recipe's `name`).
    pub name: String,
    /// `baked`, `up to date` (skipped: its lock matched the inputs and outputs), or
    /// `failed` (`error` says why; its old outputs and lock, if any, are as they were).
    pub status: String,
    /// Why the character failed (`status: failed`); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Target mesh file, as resolved from the recipe.
    pub mesh: String,
    /// Its file (`<out>/<name>.glb` or `.gltf`), or the combined file with `output.combined`.
    pub output: String,
    /// Bytes written to `output` (a `.gltf` with its `.bin`). In memory (no file) and in a
    /// combined file: the size of the character's binary buffer.
    pub output_bytes: usize,
    /// Vertices of the primitive as stored (split at seams).
    pub vertices: usize,
    /// Vertices after welding by position: what the solve sees.
    pub welded_vertices: usize,
    /// Triangles of the welded deform mesh.
    pub triangles: usize,
    /// Defects of the deformed primitives, and how they were handled.
    pub mesh_check: Option<MeshCheck>,
    /// The primitives that got targets (deformed or rigid).
    pub parts: Vec<PartReport>,
    /// Markers mapped onto the target: the solve's feature points.
    pub constraints: usize,
    /// `laplacian` or `rbf` (`solve.method`).
    pub method: String,
    /// Laplacian edge weights (`convex`, `cotangent`, `uniform`); absent for RBF.
    pub weights: Option<String>,
    /// Morph targets written.
    pub targets: usize,
    /// Their names, in the document's order.
    pub target_names: Vec<String>,
    /// Laplacian setup (absent for RBF).
    pub solver: Option<DeformerStats>,
    /// Vertices the jaw bulge moves (`solve.jaw_bulge`; absent when it is off or the
    /// marker names give no chin and face frame).
    pub jaw_bulge_vertices: Option<usize>,
    /// Vertices the lip pull holds (`solve.lip_pull`; absent when it is off; 0 when no
    /// marker is known as a lip or mouth corner, by its name or its `as:`).
    pub lip_pull_vertices: Option<usize>,
    /// Seconds: loading the target (reading the mesh, welding and checking it, resolving
    /// the marker map; the clips are read beside it).
    pub load_s: f64,
    /// Seconds: Laplacian, normal matrix and factorization (or the RBF solve).
    pub factor_s: f64,
    /// Seconds: the response basis after the factorization (0 for RBF).
    pub basis_s: f64,
    /// Seconds: placing the apexes and forming the targets and weight tracks (dense frames).
    pub solve_s: f64,
    /// Seconds: scattering the targets and building the document, then writing its files (a
    /// combined file's write is `CombinedReport::write_s`).
    pub export_s: f64,
    /// Largest distance between a constrained feature point and its goal, over all clips
    /// and frames, mm.
    pub max_constraint_residual_mm: f64,
    /// `targets: basis`: how the compact basis was chosen and how well it plays.
    pub basis: Option<BasisReport>,
    /// `output.quantize`: how the deltas were stored and what that cost.
    pub quantization: Option<QuantizationReport>,
    /// `output.compress: meshopt`: what the compressed storage costs beyond `quantization`.
    pub compression: Option<CompressionReport>,
    /// Texture coordinate sets of the mesh file that no material samples (absent when
    /// there are none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texcoords: Option<TexcoordsReport>,
    /// `output.viewer`: the page written beside the output.
    pub viewer: Option<String>,
    /// A template set's `points`: how its correspondence points were found on the target.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub correspondence: Option<CorrespondenceReport>,
    /// One per clip baked onto the character, in recipe order.
    pub clips: Vec<ClipReport>,
    /// One per take played on the character (`takes:`), in recipe order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub takes: Vec<TakeReport>,
    /// (eye, eyeLook target) pairs in which an eyeball turns (`characters[].eyes`): 8 with
    /// two eyes and the four looks of each; absent when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub eye_look_targets: usize,
    /// Problems that did not stop the bake (mesh, markers, files, clips, engine limits).
    pub warnings: Vec<String>,
}

/// One weight take played on a character: its frames and which targets it drives.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TakeReport {
    /// The take's `name`: its animation's name.
    pub name: String,
    /// Its file, as resolved from the recipe.
    pub file: String,
    /// Rows read: the animation's keys.
    pub frames: usize,
    /// Seconds from the first row to the last.
    pub duration_s: f64,
    /// Frames per second the file states (or its timecode's rate).
    pub rate_hz: f64,
    /// Frames missing between rows (time gaps of more than one frame), kept as gaps.
    pub dropped_frames: usize,
    /// `(column, target)`: each target the take drives, and the column driving it.
    pub driven: Vec<(String, String)>,
    /// Columns that drive no target of the character.
    pub unmatched_columns: Vec<String>,
    /// Targets with an ARKit name that no column drives.
    pub unmatched_targets: Vec<String>,
    /// Whether the head angles were written as node rotation.
    pub head_motion: bool,
    /// Eye nodes (`characters[].eyes`) the eye angles turn: 0, 1 or 2.
    pub eye_nodes: usize,
}

/// One primitive that got targets.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PartReport {
    /// `mesh `Head` primitive 1 (material `teeth`)`.
    pub part: String,
    /// `deform` or `rigid`.
    pub role: String,
    /// Vertices the primitive stores.
    pub vertices: usize,
    /// Rigid: the markers it follows.
    pub markers: Vec<String>,
    /// Rigid: worst RMS distance, over the targets, between its markers' goals and the
    /// rigid motion fitted to them (how far they moved from rigid), mm.
    pub marker_rms_mm_max: Option<f64>,
}

/// TEXCOORD_n attributes no material samples (`output.texcoords`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct TexcoordsReport {
    /// Such attributes on the mesh file's primitives.
    pub unsampled: usize,
    /// Whether they were left out of the file (`used`) or kept (`all`).
    pub left_out: bool,
}

/// `output.compress: meshopt` (EXT_meshopt_compression): sizes and the errors of the
/// lossy steps, measured on what a decoder gets back (the position deltas' are in
/// `quantization`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct CompressionReport {
    /// `meshopt`.
    pub method: String,
    /// Binary buffer before compression (quantized, uncompressed) and after, bytes.
    pub bytes_before: usize,
    pub bytes_after: usize,
    /// Guaranteed bound and measured maximum of a rest position's error, mm.
    pub rest_bound_mm: f64,
    pub rest_max_error_mm: f64,
    /// Largest error of a base NORMAL/TANGENT component (8-bit octahedral).
    pub max_normal_error: f64,
    /// Largest error of a NORMAL/TANGENT delta component (normalized BYTE), including the
    /// 16-bit step before it.
    pub max_normal_delta_error: f64,
    /// NORMAL/TANGENT delta components beyond ±1, clamped to ±1.
    pub clamped_normal_components: usize,
    /// Largest error of a TEXCOORD component (normalized 16-bit).
    pub max_texcoord_error: f64,
    /// Largest error of an animated weight (each target on its own power-of-two step),
    /// and the most the errors move a vertex at any time (measured at every key and
    /// vertex, or for a mesh of more than 8M delta values bounded by Σ over targets of
    /// the error times the target's largest delta), mm.
    pub max_weight_error: f64,
    pub weight_bound_mm: f64,
    /// Triangle primitives written in meshoptimizer's vertex and triangle order
    /// (`output.vertex_order: optimized`); the others keep the input's.
    pub reordered_primitives: usize,
    /// Who can load the file: the extension is required (no uncompressed fallback).
    pub note: String,
}

/// A template set's correspondence points on one character (`template.points`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct CorrespondenceReport {
    /// Points found on the target and kept, beside the map's.
    pub points: usize,
    /// Points left out: found across the mouth or a lid from their template point (on
    /// the other lip or lid, by the seam through the map's corner and middle points).
    pub across_seams: usize,
    /// The map's points they were carried by (the landmarks).
    pub landmarks: usize,
    /// Scale of the similarity from the template to the target, and its RMS residual at
    /// the landmarks, mm.
    pub scale: f64,
    pub landmark_rms_mm: f64,
    /// How far the carried points were from the target's outer surface before they were
    /// projected onto it, mm: mean and max.
    pub off_surface_mean_mm: f64,
    pub off_surface_max_mm: f64,
    /// Points the non-rigid refinement moved.
    pub refined: usize,
    /// Seconds to find them.
    pub seconds: f64,
}

/// `output.quantize: true` (KHR_mesh_quantization), worst over the meshes.
#[derive(Debug, Clone, Default, Serialize)]
pub struct QuantizationReport {
    /// Grid step of the position deltas (one code), mm of scene space.
    pub step_mm: f64,
    /// Guaranteed bound on a position delta's error at weight 1 (half a step per
    /// component), mm; a blend of targets at weights w_k is within Σ|w_k| times this.
    pub bound_mm: f64,
    /// Largest measured error of a written position delta, mm.
    pub max_error_mm: f64,
    /// Largest measured error of a NORMAL or TANGENT delta component (unitless, ≤ 1/65534).
    pub max_normal_error: f64,
    /// Delta accessors written as SHORT/BYTE.
    pub quantized_accessors: usize,
    /// Delta accessors left FLOAT (all-zero targets; NORMAL deltas beyond ±1).
    pub float_accessors: usize,
}

/// `targets: basis`: the compact basis chosen and the error it plays with.
#[derive(Debug, Clone, Default, Serialize)]
pub struct BasisReport {
    /// `output.basis_tolerance_mm`.
    pub tolerance_mm: f64,
    /// Principal components kept (targets, without the offset).
    pub components: usize,
    /// Whether one more target holds the components' negative range (weight 1 throughout).
    pub offset_target: bool,
    /// Frames the basis reproduces (all clips).
    pub frames: usize,
    /// Share of the frames' (uncentered) energy the kept components hold.
    pub energy_kept: f64,
    /// Largest share of a frame's L2 residual one vertex can carry (≤ 1).
    pub leverage: f64,
    /// Worst frame's truncation residual over all vertices (L2), mm.
    pub max_l2_residual_mm: f64,
    /// Guaranteed bound on any vertex's error in any played frame, mm.
    pub bound_mm: f64,
    /// Largest per-vertex distance between a played frame (keys and weights as written)
    /// and its solve, over every frame, mm: measured exactly for the truncation, the key
    /// reduction and the f32 weights, plus `storage_bound_mm`. Never above `tolerance_mm`.
    pub max_error_mm: f64,
    /// Bound on what storing the targets (f32, deltas zeroed below `zero_below_mm`) adds to
    /// any vertex, mm (included in `max_error_mm`).
    pub storage_bound_mm: f64,
    /// Frames evaluated at every vertex to establish `max_error_mm`.
    pub dense_frames: usize,
    /// Share of all (frame, vertex) pairs evaluated; the others are bounded below the
    /// maximum.
    pub evaluated_share: f64,
}

/// One clip baked onto a character.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ClipReport {
    /// Clip name: its animation's name (and its keyshape's, in `targets: keyshapes`).
    pub name: String,
    /// Name of its expression set.
    pub set: String,
    /// Mocap file read, as resolved from the recipe.
    pub file: String,
    /// Frames kept after cleaning (the clip's rows, less those `drop` left out).
    pub frames: usize,
    /// Frame rate, Hz: the file's, or the set's `rate_hz` where the file has none.
    pub rate_hz: f64,
    /// File row of the apex frame (keyshape source).
    pub apex_frame: usize,
    /// What cleaning did: units, neutral, gaps, smoothing, head stabilization.
    pub clean: CleanReport,
    /// How the clip's neutral markers were fitted to the target (`solve.align`).
    pub align: Option<AlignReport>,
    /// Per-region normalization (`solve.normalize: fapu`).
    pub fapu: Option<crate::retarget::normalize::FapuReport>,
    /// Largest distance between a constrained feature point and its goal, over the clip's
    /// frames, mm.
    pub max_constraint_residual_mm: f64,
    /// Keyshape mode: RMS per-vertex distance between the blend of keyshapes and the
    /// solved frame, worst frame, mm.
    pub fit_rms_mm_max: Option<f64>,
    /// Animation keys written (after reduction with `output.key_tolerance_mm`).
    pub keys: usize,
    /// Largest marker displacement in the clip (target space), mm.
    pub max_marker_motion_mm: f64,
    /// A template set's shape (its neutral and the shape: two frames, no animation).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub template_shape: bool,
}

/// Clip lines and warning lines shown per character, so the summary of a bake fits a
/// screen; the report (`--report`, `--json`) has everything.
const SUMMARY_CLIPS: usize = 8;
const SUMMARY_WARNINGS: usize = 4;

impl BakeReport {
    /// A short human-readable summary.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for c in &self.characters {
            if c.status == "up to date" {
                s += &format!("{}: up to date ({})\n", c.name, c.output);
                continue;
            }
            if let Some(e) = &c.error {
                s += &format!("{}: failed: {e}\n", c.name);
                continue;
            }
            s += &format!(
                "{}: {} -> {} ({} KiB)\n  {} vertices ({} welded), {} triangles, {} constraints, {} {}\n  {} targets; load {:.3} s, factor {:.3} s, basis {:.3} s, frames {:.3} s, write {:.3} s; max constraint residual {:.3} mm\n",
                c.name,
                c.mesh,
                c.output,
                c.output_bytes.div_ceil(1024),
                c.vertices,
                c.welded_vertices,
                c.triangles,
                c.constraints,
                c.method,
                c.weights.as_deref().unwrap_or(""),
                c.targets,
                c.load_s,
                c.factor_s,
                c.basis_s,
                c.solve_s,
                c.export_s,
                c.max_constraint_residual_mm
            );
            if let Some(k) = &c.correspondence {
                s += &format!(
                    "  correspondence: {} points found from {} map points in {:.2} s (landmark RMS {:.1} mm, {:.1} mm from the surface on average){}\n",
                    k.points,
                    k.landmarks,
                    k.seconds,
                    k.landmark_rms_mm,
                    k.off_surface_mean_mm,
                    if k.across_seams > 0 {
                        format!(
                            "; {} left out, found across the mouth or a lid",
                            k.across_seams
                        )
                    } else {
                        String::new()
                    }
                );
            }
            if let Some(b) = &c.basis {
                s += &format!(
                    "  basis: {} components{} for {} frames, max error {:.4} mm (tolerance {:.3} mm, bound {:.4} mm, {:.1}% of vertex-frames evaluated)\n",
                    b.components,
                    if b.offset_target { " + offset" } else { "" },
                    b.frames,
                    b.max_error_mm,
                    b.tolerance_mm,
                    b.bound_mm,
                    b.evaluated_share * 100.0
                );
            }
            if let (Some(q), Some(z)) = (&c.quantization, &c.compression) {
                s += &format!(
                    "  meshopt: {} -> {} bytes; position deltas within {:.4} mm (measured {:.4} mm), rest positions within {:.4} mm (measured {:.4} mm), weights within {:.1e}\n  note: {}\n",
                    z.bytes_before,
                    z.bytes_after,
                    q.bound_mm,
                    q.max_error_mm,
                    z.rest_bound_mm,
                    z.rest_max_error_mm,
                    z.max_weight_error,
                    z.note
                );
            }
            if let Some(t) = &c.texcoords {
                s += &texcoords_line(t, c.compression.is_some());
            }
            if let Some(v) = &c.viewer {
                s += &format!("  viewer: {v}\n");
            }
            for clip in c.clips.iter().take(SUMMARY_CLIPS) {
                if clip.template_shape {
                    s += &format!(
                        "  shape {:<19} from the template, largest point motion {:.1} mm, residual {:.3} mm\n",
                        clip.name, clip.max_marker_motion_mm, clip.max_constraint_residual_mm
                    );
                    continue;
                }
                s += &format!(
                    "  clip {:<14} {:>5} frames @ {:.0} Hz, apex {:>5}, residual {:.3} mm{}\n",
                    clip.name,
                    clip.frames,
                    clip.rate_hz,
                    clip.apex_frame,
                    clip.max_constraint_residual_mm,
                    clip.fit_rms_mm_max
                        .map(|f| format!(", fit rms {f:.3} mm"))
                        .unwrap_or_default()
                );
            }
            for t in c.takes.iter().take(SUMMARY_CLIPS) {
                let eyes = match t.eye_nodes {
                    0 => String::new(),
                    n => format!(", eye angles turn {}", count(n, "eye node")),
                };
                s += &format!(
                    "  take {:<14} {:>5} frames @ {:.0} Hz, {} dropped, drives {}{}{eyes}\n",
                    t.name,
                    t.frames,
                    t.rate_hz,
                    t.dropped_frames,
                    count(t.driven.len(), "target"),
                    if t.head_motion { ", head motion" } else { "" }
                );
            }
            if c.eye_look_targets > 0 {
                s += &format!(
                    "  eyes: {} turn their eyeball\n",
                    count(c.eye_look_targets, "eyeLook target")
                );
            }
            if c.clips.len() > SUMMARY_CLIPS {
                s += &format!(
                    "  ... {} (all in --report FILE or --json)\n",
                    count(c.clips.len() - SUMMARY_CLIPS, "more clip")
                );
            }
            for w in c.warnings.iter().take(SUMMARY_WARNINGS) {
                s += &format!("  warning: {w}\n");
            }
            if c.warnings.len() > SUMMARY_WARNINGS {
                s += &format!(
                    "  ... {} (all in --report FILE or --json)\n",
                    count(c.warnings.len() - SUMMARY_WARNINGS, "more warning")
                );
            }
        }
        if let Some(c) = &self.combined {
            s += &format!(
                "combined: {} ({} KiB): {}\n",
                c.output,
                c.output_bytes.div_ceil(1024),
                c.characters.join(", ")
            );
        }
        let with = |status: &str| {
            self.characters
                .iter()
                .filter(|c| c.status == status)
                .count()
        };
        let warnings: usize = self.characters.iter().map(|c| c.warnings.len()).sum();
        s += &format!(
            "{} baked, {} up to date, {}{}; ",
            with("baked"),
            with("up to date"),
            match with("failed") {
                0 => String::new(),
                n => format!("{n} failed, "),
            },
            count(warnings, "warning")
        );
        s += &format!(
            "done in {:.2} s ({}, peak memory {:.0} MiB)\n",
            self.total_s,
            count(self.threads, "thread"),
            self.peak_memory_mib
        );
        s
    }
}

/// The summary's line on unsampled texture coordinates: what was left out, or, in a
/// compressed bake that kept them, how to leave them out.
fn texcoords_line(t: &TexcoordsReport, compressed: bool) -> String {
    let (sets, them) = if t.unsampled == 1 {
        ("1 TEXCOORD set".to_string(), "it")
    } else {
        (format!("{} TEXCOORD sets", t.unsampled), "them")
    };
    if t.left_out {
        format!("  texcoords: {sets} no material samples left out (output.texcoords: used)\n")
    } else if compressed {
        format!(
            "  hint: {sets} no material samples kept; output.texcoords: used leaves {them} out for a smaller file (keep all if textured at run time)\n"
        )
    } else {
        String::new()
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_counts_what_it_leaves_out() {
        let summary = |warnings: usize| {
            let character = CharacterReport {
                name: "head".into(),
                status: "baked".into(),
                warnings: (0..warnings).map(|k| format!("warning {k}")).collect(),
                ..Default::default()
            };
            BakeReport {
                characters: vec![character],
                ..Default::default()
            }
            .summary()
        };
        assert!(!summary(SUMMARY_WARNINGS).contains("more"));
        let one = summary(SUMMARY_WARNINGS + 1);
        assert!(one.contains("  ... 1 more warning (all in"), "{one}");
        let two = summary(SUMMARY_WARNINGS + 2);
        assert!(two.contains("  ... 2 more warnings (all in"), "{two}");
        assert!(summary(1).contains("1 baked, 0 up to date, 1 warning; "));
        assert!(two.contains(&format!("{} warnings; ", SUMMARY_WARNINGS + 2)));
        let threads = |threads: usize| {
            BakeReport {
                threads,
                ..Default::default()
            }
            .summary()
        };
        assert!(threads(1).contains("(1 thread, peak"), "{}", threads(1));
        assert!(threads(2).contains("(2 threads, peak"), "{}", threads(2));
    }
}
