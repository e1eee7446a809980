//! `facebake eval`: the seed paper's comparison as numbers and pictures.
//!
//! Ground truth is a face with artist-made expression shapes on one topology (the ICT
//! FaceKit in recipes/eval/ict.yaml). Expressions are composed from the shapes; the 41
//! markers of the real capture's layout are sampled on each, cloned back with every
//! method onto the same mesh and onto re-meshed copies whose truth is known exactly, and
//! every vertex is compared with the truth. See docs/eval.md.
//!
//! ```text
//! eval recipe ─recipe::load─▶ EvalPlan ─load::load─▶ Source (mesh, markers, expressions)
//!   ─compute::evaluate─▶ EvalReport (+ kept fields) ─▶ table / JSON / Markdown / contact sheet
//! ```
//!
//! Only [`run`] and [`place_markers`] touch files; [`compute::evaluate`] is a function of
//! plain data (tests call it on generated meshes).

pub mod capture;
pub mod capture_renders;
pub mod capture_sheet;
pub mod compute;
pub mod curve;
pub mod load;
pub mod place;
pub mod quality;
pub mod recipe;
pub mod regions;
pub mod remesh;
pub mod report;
pub mod sheet;
pub mod warp;

use std::path::{Path, PathBuf};

pub use compute::{EvalInput, Evaluation, Expression, evaluate};
pub use recipe::{EvalPlan, Method, TargetKind};
pub use report::EvalReport;

use crate::core::error::{Error, Result};
use crate::export::write::write_atomic;

/// Options of [`run`] that come from the command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Write the JSON report here (overrides the recipe's `outputs.report`).
    pub report: Option<PathBuf>,
    /// Write the recipe's outputs (report, Markdown, contact sheet) into this folder,
    /// under their file names, instead of where the recipe says.
    pub out_dir: Option<PathBuf>,
    /// Skip the contact sheet (numbers only).
    pub no_sheet: bool,
}

/// What [`run`] produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub report: EvalReport,
    /// Files written, in order.
    pub written: Vec<PathBuf>,
}

fn redirect(p: &Path, out_dir: Option<&Path>) -> PathBuf {
    match (out_dir, p.file_name()) {
        (Some(d), Some(f)) => d.join(f),
        _ => p.to_path_buf(),
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    write_atomic(path, bytes).map_err(|e| Error::io(path, e))
}

/// The Markdown block markers; the recipe name keeps several evals apart in one file.
pub fn markdown_markers(name: &str) -> (String, String) {
    (
        format!("<!-- facebake eval {name}: begin (generated; do not edit by hand) -->"),
        format!("<!-- facebake eval {name}: end -->"),
    )
}

/// `existing` with the block for `name` replaced by `table` (appended when absent).
pub fn splice_markdown(existing: Option<&str>, name: &str, table: &str) -> String {
    let (begin, end) = markdown_markers(name);
    let block = format!("{begin}\n\n{}\n{end}", table.trim_end());
    match existing {
        None => format!("{block}\n"),
        Some(text) => match (text.find(&begin), text.find(&end)) {
            (Some(b), Some(e)) if e > b => {
                format!("{}{block}{}", &text[..b], &text[e + end.len()..])
            }
            _ => {
                let sep = if text.ends_with('\n') { "\n" } else { "\n\n" };
                format!("{text}{sep}{block}\n")
            }
        },
    }
}

/// Replaces the block for `name` in the Markdown file `path` by `table` (the file is
/// created, or the block appended, when absent), atomically.
fn write_markdown_block(path: &Path, name: &str, table: &str) -> Result<()> {
    let existing = match std::fs::read_to_string(path) {
        Ok(t) => Some(t),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(Error::io(path, e)),
    };
    write_file(
        path,
        splice_markdown(existing.as_deref(), name, table).as_bytes(),
    )
}

/// Runs an eval recipe: loads, measures, writes the outputs it names.
pub fn run(recipe_path: &Path, opts: &RunOptions) -> Result<RunOutput> {
    let plan = recipe::load(recipe_path)?;
    let source = load::load(&plan)?;
    let keep_idx: Vec<usize> = plan
        .sheet
        .as_ref()
        .map(|s| s.expressions.clone())
        .unwrap_or_default();
    let keep = match (&plan.sheet, opts.no_sheet) {
        (Some(s), false) => Some((s.target, keep_idx.as_slice())),
        _ => None,
    };
    let input = EvalInput {
        name: &plan.name,
        units: plan.units.as_str(),
        mesh: &source.mesh,
        markers: &source.markers,
        expressions: &source.expressions,
        methods: &plan.methods,
        targets: &plan.targets,
        far_mm: plan.far_mm,
        keep,
        multipie: source.multipie.as_deref(),
        correspondence: plan.correspondence.as_ref(),
    };
    let ev = evaluate(&input).map_err(|message| Error::solve(&plan.name, message))?;
    let mut written = Vec::new();
    let out_dir = opts.out_dir.as_deref();

    let report_path = opts
        .report
        .clone()
        .or_else(|| plan.report.as_deref().map(|p| redirect(p, out_dir)));
    if let Some(p) = report_path {
        let text = serde_json::to_string_pretty(&ev.report).expect("the report serializes");
        write_file(&p, format!("{text}\n").as_bytes())?;
        written.push(p);
    }
    if let Some(md) = &plan.markdown {
        let p = redirect(md, out_dir);
        write_markdown_block(&p, &plan.name, &ev.report.markdown())?;
        written.push(p);
    }
    if let (Some(s), Some(kept)) = (&plan.sheet, &ev.kept) {
        let names: Vec<String> = s
            .expressions
            .iter()
            .map(|&i| plan.expressions[i].name.clone())
            .collect();
        let opts_s = sheet::SheetOptions {
            title: format!(
                "facebake eval {}: {} markers, target {} ({} vertices)",
                plan.name,
                source.markers.len(),
                s.target.as_str(),
                kept.rest.len()
            ),
            cell_height: s.cell_height,
            error_scale_mm: s.error_scale_mm,
            motion_scale_mm: s.motion_scale_mm,
            yaw_deg: s.yaw_deg,
            pitch_deg: s.pitch_deg,
        };
        let img = sheet::contact_sheet(kept, &names, &s.methods, &opts_s);
        let p = redirect(&s.path, out_dir);
        crate::tools::preview::write_png(&p, &img)?;
        written.push(p);
    }
    if let (Some(mp), false) = (&plan.marker_preview, opts.no_sheet) {
        let pts: Vec<(String, crate::core::geom::V3)> = source
            .markers
            .iter()
            .map(|m| (m.marker.clone(), m.position))
            .collect();
        let far_m = plan.far_mm * 1e-3;
        let colours: Vec<crate::tools::preview::Rgb> = source
            .mesh
            .positions
            .iter()
            .map(|&p| {
                let far = pts
                    .iter()
                    .all(|(_, m)| crate::core::geom::dist(p, *m) > far_m);
                if far {
                    [140, 175, 225]
                } else {
                    crate::tools::preview::SKIN
                }
            })
            .collect();
        let title = format!(
            "{}: {} markers; blue: far region (> {} mm from every marker)",
            plan.name,
            pts.len(),
            plan.far_mm
        );
        let img = sheet::marker_preview(
            &source.mesh.positions,
            &source.mesh.triangles,
            &pts,
            Some(&colours),
            640,
            &title,
        );
        let p = redirect(mp, out_dir);
        crate::tools::preview::write_png(&p, &img)?;
        written.push(p);
    }
    Ok(RunOutput {
        report: ev.report,
        written,
    })
}

/// `facebake eval --place-markers`: builds the marker map from the recipe's `placement`
/// (landmarks + the capture's neutral frame) and writes it to `source.markers` (or into
/// `out_dir`). Returns the path and a one-paragraph summary.
pub fn place_markers(recipe_path: &Path, out_dir: Option<&Path>) -> Result<(PathBuf, String)> {
    if capture::is_capture_recipe(recipe_path) {
        return Err(Error::RecipeKey {
            path: recipe_path.into(),
            key: "capture".into(),
            message: "`--place-markers` places markers on a ground-truth face (an eval recipe's `placement` section); a capture recipe uses its bake recipe's marker maps (see `facebake markers fit`)".into(),
        });
    }
    let plan = recipe::load(recipe_path)?;
    let Some(pl) = &plan.placement else {
        return Err(Error::RecipeKey {
            path: recipe_path.into(),
            key: "placement".into(),
            message: "the recipe has no `placement` section to place markers from".into(),
        });
    };
    let to_m = plan.units.to_m();
    let mesh = load::obj_mesh(&plan.neutral, to_m)?;

    // Landmarks.
    let landmarks = load::multipie_ids(&pl.landmarks)?;

    // The capture's neutral frame, in metres, for the 41 markers of the layout.
    let clip = crate::io::mocap::load(&pl.capture)?;
    let units = clip.units.ok_or_else(|| Error::Mocap {
        path: pl.capture.clone(),
        line: None,
        column: None,
        message: "the capture does not state its units".into(),
    })?;
    let nm = clip.names.len();
    if pl.frame >= clip.frame_count() {
        return Err(Error::RecipeKey {
            path: recipe_path.into(),
            key: "placement.frame".into(),
            message: format!(
                "frame {} is past the end of the capture ({} frames)",
                pl.frame,
                clip.frame_count()
            ),
        });
    }
    let mut capture = Vec::new();
    for (name, _, _) in crate::tools::fixtures::MARKERS {
        let k = clip.marker_index(name).ok_or_else(|| Error::Marker {
            character: plan.name.clone(),
            marker: name.into(),
            message: format!("not in the capture {}", pl.capture.display()),
        })?;
        let idx = pl.frame * nm + k;
        if !clip.present[idx] {
            return Err(Error::Marker {
                character: plan.name.clone(),
                marker: name.into(),
                message: format!("missing in frame {} of {}", pl.frame, pl.capture.display()),
            });
        }
        capture.push((
            name.to_string(),
            crate::core::geom::scale(clip.positions[idx], units.to_m()),
        ));
    }
    let placement = place::place(&mesh, &landmarks, &capture, pl.sigma_mm * 1e-3)
        .map_err(|message| Error::solve(&plan.name, format!("placing markers: {message}")))?;
    let file_name = |p: &Path| {
        p.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let header = vec![
        format!(
            "facebake eval marker map: the {} markers of {} (frame {}) on {} ({} vertices).",
            capture.len(),
            file_name(&pl.capture),
            pl.frame,
            file_name(&plan.neutral),
            mesh.vertex_count()
        ),
        format!(
            "Written by `facebake eval {} --place-markers`; re-run it rather than editing by hand.",
            file_name(recipe_path)
        ),
        format!(
            "Anchors: Multi-PIE 68 landmark vertices from {} (iBUG numbering, 0-based); see src/tools/eval/place.rs.",
            file_name(&pl.landmarks)
        ),
        "triangle: index after fan-triangulating the OBJ's faces in file order; bary: barycentric in it.".into(),
    ];
    let per_unit = 1.0 / to_m;
    let yaml = place::marker_map_yaml(&placement, &header, plan.units.as_str(), per_unit);
    let path = redirect(&plan.markers, out_dir);
    write_file(&path, yaml.as_bytes())?;
    let summary = format!(
        "placed {} markers ({} in feature groups) on {}: fit scale {:.4}, rotation {:.2} deg, group centroid residual RMS {:.2} mm (max {:.2} mm); largest projection {:.2} mm\n",
        placement.markers.len(),
        placement
            .markers
            .iter()
            .filter(|m| m.how != "spread")
            .count(),
        file_name(&plan.neutral),
        placement.scale,
        placement.rotation_deg,
        placement.anchor_rms * 1e3,
        placement.anchor_max * 1e3,
        placement
            .markers
            .iter()
            .map(|m| m.projected_by)
            .fold(0.0, f64::max)
            * 1e3
    );
    Ok((path, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_block_is_replaced_in_place_or_appended() {
        let (b, e) = markdown_markers("x");
        let doc = format!("# Title\n\nprose\n\n{b}\nold\n{e}\n\nmore prose\n");
        let out = splice_markdown(Some(&doc), "x", "| new |");
        assert_eq!(
            out,
            format!("# Title\n\nprose\n\n{b}\n\n| new |\n{e}\n\nmore prose\n")
        );
        assert_eq!(
            splice_markdown(Some(&out), "x", "| new |"),
            out,
            "idempotent"
        );
        let appended = splice_markdown(Some("# T\n"), "x", "t");
        assert!(appended.starts_with("# T\n\n<!--") && appended.ends_with("-->\n"));
        assert!(splice_markdown(None, "x", "t").starts_with(&b));
    }
}
