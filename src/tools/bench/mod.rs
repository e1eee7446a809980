//! `facebake bench --case DIR`: times the solve on a case in the Python peer's format
//! (`shared/peers`): `DIR/mesh.obj` (triangles, 1-based), `DIR/constraints.json`
//! (`{"indices": [...], "weights": [...]}`, 0-based vertices, a weight enters squared) and
//! `DIR/frames.npy` (float64 `(F, m, 3)`: the TARGET POSITIONS of the constrained vertices).
//!
//! The solve is the bake's: [`Deformer::new`] (Laplacian, `A = LᵀL + W²`, sparse Cholesky),
//! [`Deformer::response_basis`] (m solves), then [`ResponseBasis::apply_frames`] for every
//! frame, positions = V0 + U (and [`ResponseBasis::apply_frames_into`], the bake's
//! allocation-free product, into one reused `(F, n, 3)` buffer). The plain triangular-solve path ([`Deformer::solve_frame`]) is
//! timed on a subset of frames and checked against the basis path.
//!
//! Two per-frame products writing V0 + B d straight into one `(F, n, 3)` buffer are timed
//! beside `apply_frames`: `apply_frames_into` (what the bake uses: the fused AVX-512 kernel
//! where the CPU has it) and `apply_frames_into_faer` (faer's matmul on row blocks of B,
//! the path on any other CPU). A private refactorization
//! ([`Direct`]) reports what `Deformer` does not expose: fill, symbolic vs numeric time,
//! and the triangular solve with reused buffers, one and 32 frames per solve.
//! See docs/performance.md for the measurements against the peer.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

pub mod bake_case;
pub mod bound;
pub mod peer;

use crate::core::error::{Error, Result};
use crate::core::geom::V3;
use crate::io::mesh;
use crate::solve::basis::{FRAMES_PER_CHUNK, GEMM_ROWS, ResponseBasis};
use crate::solve::laplacian::{self, WeightScheme};
use crate::solve::{Constraint, Deformer, UnconstrainedPolicy};

/// What `facebake bench` was asked to do.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    pub case: PathBuf,
    pub weights: String,
    pub out: Option<PathBuf>,
    /// Run the Python peer on the same case after our measurements.
    pub peer: Option<peer::PeerOptions>,
}

/// Sizes of the case and of the system.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Sizes {
    /// Vertices of the OBJ (`v` lines).
    pub n: usize,
    /// Vertices after welding equal positions (what the solver sees).
    pub welded: usize,
    /// Constraints (markers).
    pub m: usize,
    pub frames: usize,
    /// Triangles (after fan triangulation).
    pub faces: usize,
    pub nnz_laplacian: usize,
    /// Stored entries of A's lower triangle (the diagonal included).
    pub nnz_normal_lower: usize,
    /// Entries of the bake's Cholesky factor, and the ordering it kept (src/solve/ordering.rs).
    pub nnz_factor: usize,
    pub ordering: crate::solve::ordering::Ordering,
}

/// Wall time, own CPU and the rest of the machine's CPU over one phase.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Phase {
    pub wall_s: f64,
    /// CPU seconds this process used.
    pub own_cpu_s: f64,
    /// Average number of cores busy with OTHER processes (contamination of the timing);
    /// only for phases of 0.25 s and more (/proc counts 10 ms ticks).
    pub foreign_cores: Option<f64>,
    /// Minor page faults of this process (first touch of fresh memory, see docs).
    pub minor_faults: u64,
}

/// Timings, seconds.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Timing {
    /// Reading mesh.obj, constraints.json, frames.npy and welding.
    pub load_s: f64,
    /// Laplacian build (inside `Deformer::new`).
    pub laplacian_s: f64,
    /// `A = LᵀL + W²` lower triangle.
    pub assemble_s: f64,
    /// Sparse Cholesky, symbolic + numeric.
    pub factor_s: f64,
    /// The whole `Deformer::new` (components, Laplacian, assemble, factor).
    pub setup_s: f64,
    /// `response_basis`: m solves and the n × m copy.
    pub basis_s: f64,
    /// Displacements d = c - V0[idx] for every frame.
    pub displacements_s: f64,
    /// First `apply_frames` over all frames (fresh memory, as the bake sees it).
    pub basis_apply_first: Phase,
    /// Best `apply_frames` over all frames (repeated while a run is < 1 s, and at least
    /// once more when the first run took < 30 s).
    pub basis_apply_best: Phase,
    pub basis_apply_runs: usize,
    /// `basis_apply_best.wall_s / frames`.
    pub per_frame_basis_s: f64,
    /// positions = V0 + U, scattered to OBJ vertex order, over all frames.
    pub positions: Phase,
    /// Frames solved by forward/backward substitution (`solve_frame`), one at a time.
    pub triangular_frames: usize,
    pub triangular: Phase,
    /// `triangular.wall_s / triangular_frames`.
    pub per_frame_triangular_s: f64,
    /// Median of the per-frame times (robust to other processes).
    pub per_frame_triangular_median_s: f64,
    /// The same frames with rayon over frames: wall / frames (throughput, all threads).
    pub per_frame_triangular_parallel_s: f64,
    /// Load + setup + basis + displacements + first apply + positions: the job, until the
    /// positions of every frame are in memory.
    pub end_to_end_s: f64,
    /// Writing `--out` (0 without it).
    pub write_s: f64,
}

/// The private prototype of a faster per-frame product (see [`BlockedBasis`]).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Prototype {
    pub description: String,
    /// Copying B into row blocks (once per character).
    pub prepare_s: f64,
    /// First run into a freshly allocated (F, n, 3) buffer (includes its page faults).
    pub first: Phase,
    /// Best run into the same, already touched buffer.
    pub best: Phase,
    pub runs: usize,
    /// `first.wall_s / frames` and `best.wall_s / frames`.
    pub per_frame_first_s: f64,
    pub per_frame_best_s: f64,
    /// max |prototype - (V0 + apply_frames)| over all frames and vertices.
    pub max_abs_diff_vs_apply_frames: f64,
}

/// The same factorization redone privately with faer's lower-level API, to see what
/// `Deformer` does not expose: fill, supernodes, symbolic vs numeric time, and the
/// triangular solve without per-call allocations, one frame or 32 frames per solve.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Direct {
    pub supernodal: bool,
    pub supernodes: usize,
    /// Stored values of the Cholesky factor (supernodal: dense panels included).
    pub nnz_factor: usize,
    pub factor_mib: f64,
    /// Ordering (the bake's, src/solve/ordering.rs) + symbolic analysis.
    pub symbolic_s: f64,
    pub numeric_s: f64,
    pub frames: usize,
    /// One frame (3 columns) per solve, right-hand side and scratch reused.
    pub per_frame_one_s: f64,
    /// 32 frames (96 columns) per solve.
    pub per_frame_chunk32_s: f64,
    /// max |this solve - Deformer::solve_frame| over the frames.
    pub max_abs_diff_vs_solve_frame: f64,
}

/// Correctness checks (outside the timed phases).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Checks {
    /// max |U_basis - U_triangular| over the triangular subset, mesh units.
    pub basis_vs_triangular_max_abs: f64,
    /// The same divided by max |V0|.
    pub basis_vs_triangular_max_rel: f64,
    /// Frame with targets = V0[idx] (d = 0): max |U| by the basis and by a solve.
    pub zero_displacement_basis_max_abs: f64,
    pub zero_displacement_triangular_max_abs: f64,
    /// max |V[idx_k] - c_k| over all frames (soft constraints: not zero).
    pub marker_fit_max_abs: f64,
    /// Normal-equation residual ||A U - W² S^T d|| / ||W² S^T d|| (max over checked frames).
    pub normal_eq_rel_residual_max: f64,
    pub normal_eq_checked_frames: usize,
    /// max |V0|, the scale of the relative numbers.
    pub max_abs_v0: f64,
}

/// The machine the run was on.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Machine {
    pub cpu: String,
    /// Logical CPUs available to this process.
    pub cores: usize,
    pub mem_total_mib: f64,
}

/// Timings and sizes of one run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BenchResult {
    pub case: String,
    pub weights: String,
    pub sizes: Sizes,
    pub timing: Timing,
    /// Prototypes of a faster `apply_frames` (see docs/performance.md).
    pub prototypes: Vec<Prototype>,
    /// The machine's bound on the per-frame product and the bake's kernel against it.
    pub bound: bound::Bound,
    pub direct: Direct,
    pub checks: Checks,
    /// The whole run (load to the last check): wall, CPU and other processes' load.
    pub whole_run: Phase,
    /// VmHWM of this process at the end, MiB.
    pub peak_memory_mib: f64,
    /// rayon threads.
    pub threads: usize,
    /// The dense kernel family that ran (`scalar`, `avx2`, `avx512`: `FACEBAKE_SIMD`,
    /// src/solve/simd.rs).
    pub kernel: &'static str,
    pub machine: Machine,
    pub out: Option<String>,
    /// The Python peer on the same case, when `--peer` was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peer: Option<peer::PeerComparison>,
}

impl BenchResult {
    pub fn table(&self) -> String {
        let mut o = Lines(String::new());
        self.setup_lines(&mut o);
        self.per_frame_lines(&mut o);
        self.direct_lines(&mut o);
        self.peer_lines(&mut o);
        self.machine_lines(&mut o);
        self.check_lines(&mut o);
        format!("facebake bench\n{}", o.0)
    }

    /// The case, the sizes of the system and the one-off setup times.
    fn setup_lines(&self, o: &mut Lines) {
        let s = &self.sizes;
        let t = &self.timing;
        o.line("case", self.case.clone());
        o.line("weights", self.weights.clone());
        o.line(
            "n / welded / m / frames / faces",
            format!(
                "{} / {} / {} / {} / {}",
                s.n, s.welded, s.m, s.frames, s.faces
            ),
        );
        o.line(
            "nnz(L) / nnz(A lower)",
            format!("{} / {}", s.nnz_laplacian, s.nnz_normal_lower),
        );
        o.line(
            "nnz(factor), ordering",
            format!("{} ({:?})", s.nnz_factor, s.ordering),
        );
        o.line("load", format!("{:.4} s", t.load_s));
        o.line("laplacian", format!("{:.4} s", t.laplacian_s));
        o.line("assemble", format!("{:.4} s", t.assemble_s));
        o.line(
            "factor (symbolic + numeric)",
            format!("{:.4} s", t.factor_s),
        );
        o.line("Deformer::new total", format!("{:.4} s", t.setup_s));
        o.line("response basis (m solves)", format!("{:.4} s", t.basis_s));
    }

    /// The per-frame paths: basis, positions, triangular solves and the prototypes.
    fn per_frame_lines(&self, o: &mut Lines) {
        let s = &self.sizes;
        let t = &self.timing;
        o.line(
            "basis path per frame (best)",
            format!(
                "{}  ({} runs; first run {} with {} page faults{})",
                ms(t.per_frame_basis_s),
                t.basis_apply_runs,
                ms(t.basis_apply_first.wall_s / s.frames.max(1) as f64),
                t.basis_apply_first.minor_faults,
                match t.basis_apply_first.foreign_cores {
                    Some(f) => format!(", foreign load {f:.2} cores"),
                    None => String::new(),
                }
            ),
        );
        o.line(
            "positions V0 + U (all frames)",
            format!(
                "{:.4} s ({} page faults)",
                t.positions.wall_s, t.positions.minor_faults
            ),
        );
        o.line(
            "triangular path per frame",
            format!(
                "{} mean, {} median ({} frames, one at a time; {} per frame with rayon)",
                ms(t.per_frame_triangular_s),
                ms(t.per_frame_triangular_median_s),
                t.triangular_frames,
                ms(t.per_frame_triangular_parallel_s)
            ),
        );
        for (k, p) in self.prototypes.iter().enumerate() {
            o.line(
                &format!(
                    "prototype {} per frame",
                    ["A (bake's path)", "B (faer)"].get(k).unwrap_or(&"?")
                ),
                format!(
                    "{} into touched memory, {} into fresh memory (diff {:.1e})",
                    ms(p.per_frame_best_s),
                    ms(p.per_frame_first_s),
                    p.max_abs_diff_vs_apply_frames
                ),
            );
        }
        let b = &self.bound;
        o.line(
            "machine's bound per frame",
            format!(
                "{} (dgemm {:.0} GFLOP/s, write {:.1} GB/s on one thread): prototype A at {:.2}x",
                ms(b.per_frame_s),
                b.dgemm_gflops,
                b.write_gbps,
                b.ratio
            ),
        );
    }

    /// The private faer re-run, the end-to-end time and the write.
    fn direct_lines(&self, o: &mut Lines) {
        let t = &self.timing;
        let d = &self.direct;
        o.line(
            "faer factor (private re-run)",
            format!(
                "{} {} supernodes, nnz {} ({:.1} MiB), symbolic {:.4} s + numeric {:.4} s",
                if d.supernodal {
                    "supernodal"
                } else {
                    "simplicial"
                },
                d.supernodes,
                d.nnz_factor,
                d.factor_mib,
                d.symbolic_s,
                d.numeric_s
            ),
        );
        o.line(
            "faer solve, buffers reused",
            format!(
                "{} per frame one at a time, {} in 32-frame solves",
                ms(d.per_frame_one_s),
                ms(d.per_frame_chunk32_s)
            ),
        );
        o.line(
            "end to end (until positions)",
            format!("{:.4} s", t.end_to_end_s),
        );
        if self.out.is_some() {
            o.line("write --out", format!("{:.4} s", t.write_s));
        }
    }

    /// The Python peer's numbers beside ours, when it ran.
    fn peer_lines(&self, o: &mut Lines) {
        let Some(p) = &self.peer else {
            return;
        };
        o.line(
            "peer CHOLMOD: factor, per frame",
            format!(
                "{:.4} s ({:.2}x ours), {} one at a time ({:.1}x ours)",
                p.cholmod.factor_s,
                p.factor_ratio,
                ms(p.cholmod.per_frame_seq_s),
                p.per_frame_vs_cholmod
            ),
        );
        o.line(
            "peer basis: per frame (best)",
            format!(
                "{} ({:.1}x ours; batched {}, 32-frame {}, one at a time {})",
                ms(p.basis.per_frame_best_s),
                p.per_frame_vs_basis,
                ms(p.basis.per_frame_batched_s),
                ms(p.basis.per_frame_chunked_s),
                ms(p.basis.per_frame_seq_s)
            ),
        );
        o.line(
            "peer vs ours, max relative diff",
            p.max_rel_diff
                .map_or("not compared (over 2 GiB)".into(), |d| format!("{d:.1e}")),
        );
    }

    /// The machine and how busy it was: whether the timings can be trusted.
    fn machine_lines(&self, o: &mut Lines) {
        if let Some(f) = self.whole_run.foreign_cores {
            o.line(
                "other processes during the run",
                format!("{f:.2} cores busy on average (timings are unreliable above ~0.1)"),
            );
        }
        o.line(
            "peak memory (VmHWM)",
            format!("{:.1} MiB", self.peak_memory_mib),
        );
        o.line("threads", self.threads.to_string());
        o.line("kernel family", self.kernel.to_string());
        o.line(
            "machine",
            format!(
                "{}, {} cores, {:.1} GiB",
                self.machine.cpu,
                self.machine.cores,
                self.machine.mem_total_mib / 1024.0
            ),
        );
    }

    /// The correctness checks.
    fn check_lines(&self, o: &mut Lines) {
        let c = &self.checks;
        o.line(
            "check: basis vs triangular",
            format!(
                "{:.2e} abs, {:.2e} rel to max|V0| ({})",
                c.basis_vs_triangular_max_abs,
                c.basis_vs_triangular_max_rel,
                if c.basis_vs_triangular_max_rel <= 1e-9 {
                    "ok"
                } else {
                    "TOO LARGE"
                }
            ),
        );
        o.line(
            "check: zero displacement max |U|",
            format!(
                "{:.1e} basis, {:.1e} triangular",
                c.zero_displacement_basis_max_abs, c.zero_displacement_triangular_max_abs
            ),
        );
        o.line(
            "check: marker fit max |V - c|",
            format!("{:.2e}", c.marker_fit_max_abs),
        );
        o.line(
            "check: normal-eq residual (rel)",
            format!(
                "{:.2e} over {} frames",
                c.normal_eq_rel_residual_max, c.normal_eq_checked_frames
            ),
        );
    }
}

/// The bench table being built, one `  key  value` line at a time.
struct Lines(String);

impl Lines {
    /// Appends one line, the key padded to 34 columns so that the values line up.
    fn line(&mut self, k: &str, v: String) {
        self.0.push_str(&format!("  {k:<34} {v}\n"));
    }
}

/// Seconds shown as milliseconds, 4 decimals.
fn ms(x: f64) -> String {
    format!("{:.4} ms", x * 1e3)
}

/// Maps the CLI's `--weights` to a scheme (the peer's `cotan` is accepted).
pub fn parse_scheme(name: &str) -> Option<WeightScheme> {
    match name.to_ascii_lowercase().as_str() {
        "convex" | "mean-value" | "mean_value" => Some(WeightScheme::Convex),
        "cotangent" | "cotan" => Some(WeightScheme::Cotangent),
        "uniform" => Some(WeightScheme::Uniform),
        _ => None,
    }
}

/// A case in the peer's format, loaded and welded.
struct Case {
    /// OBJ vertex positions (file order).
    v0: Vec<V3>,
    /// OBJ vertex → welded vertex.
    to_weld: Vec<u32>,
    welded: Vec<V3>,
    triangles: Vec<[u32; 3]>,
    /// Constrained OBJ vertices (0-based) and their weights.
    indices: Vec<u32>,
    weights: Vec<f64>,
    /// Target positions, frame-major: frames × m.
    targets: Vec<Vec<V3>>,
}

fn load_case(dir: &Path) -> Result<Case> {
    let mesh_path = dir.join("mesh.obj");
    let text = std::fs::read_to_string(&mesh_path).map_err(|e| Error::io(&mesh_path, e))?;
    let obj = mesh::obj::parse(&text).map_err(|e| Error::Mesh {
        path: mesh_path.clone(),
        line: Some(e.line),
        message: e.message,
    })?;
    drop(text);
    if obj.triangles.is_empty() {
        return Err(Error::Mesh {
            path: mesh_path,
            line: None,
            message: "no faces".into(),
        });
    }
    let (welded, to_weld) = mesh::weld_exact(&obj.positions);
    let triangles: Vec<[u32; 3]> = obj
        .triangles
        .iter()
        .map(|t| t.map(|c| to_weld[c.v as usize]))
        .collect();
    let n = obj.positions.len();

    let cpath = dir.join("constraints.json");
    let ctext = std::fs::read_to_string(&cpath).map_err(|e| Error::io(&cpath, e))?;
    let cerr = |line: Option<usize>, column: Option<usize>, message: String| Error::Mocap {
        path: cpath.clone(),
        line,
        column,
        message,
    };
    #[derive(serde::Deserialize)]
    struct ConstraintsFile {
        indices: Vec<i64>,
        weights: Vec<f64>,
    }
    let cf: ConstraintsFile = serde_json::from_str(&ctext)
        .map_err(|e| cerr(Some(e.line()), Some(e.column()), e.to_string()))?;
    if cf.indices.len() != cf.weights.len() {
        return Err(cerr(
            None,
            None,
            format!(
                "{} indices but {} weights",
                cf.indices.len(),
                cf.weights.len()
            ),
        ));
    }
    if cf.indices.is_empty() {
        return Err(cerr(None, None, "no constraints".into()));
    }
    let mut indices = Vec::with_capacity(cf.indices.len());
    for (k, &i) in cf.indices.iter().enumerate() {
        if i < 0 || i as usize >= n {
            return Err(cerr(
                None,
                None,
                format!("indices[{k}] = {i} is out of range: mesh.obj has {n} vertices (0-based)"),
            ));
        }
        indices.push(i as u32);
    }
    for (k, &w) in cf.weights.iter().enumerate() {
        if !(w.is_finite() && w > 0.0) {
            return Err(cerr(
                None,
                None,
                format!("weights[{k}] = {w} must be positive"),
            ));
        }
    }

    let fpath = dir.join("frames.npy");
    let arr = npy::read(&fpath)?;
    let m = indices.len();
    let shape = arr.shape.as_slice();
    let frames = match shape {
        [f, mm, 3] if *mm == m => *f,
        [mm, 3] if *mm == m => 1,
        _ => {
            return Err(Error::Mocap {
                path: fpath,
                line: None,
                column: None,
                message: format!(
                    "shape {shape:?} does not match {m} constraints: expected (frames, {m}, 3)"
                ),
            });
        }
    };
    if let Some(k) = arr.data.iter().position(|x| !x.is_finite()) {
        return Err(Error::Mocap {
            path: fpath,
            line: None,
            column: None,
            message: format!("value {} (flat index {k}) is not finite", arr.data[k]),
        });
    }
    let targets: Vec<Vec<V3>> = (0..frames)
        .map(|f| {
            (0..m)
                .map(|k| {
                    let o = (f * m + k) * 3;
                    [arr.data[o], arr.data[o + 1], arr.data[o + 2]]
                })
                .collect()
        })
        .collect();
    Ok(Case {
        v0: obj.positions,
        to_weld,
        welded,
        triangles,
        indices,
        weights: cf.weights,
        targets,
    })
}

pub fn run(opts: &BenchOptions) -> Result<BenchResult> {
    let scheme = scheme_of(opts)?;
    let case_name = opts.case.display().to_string();
    let solve_err = |message: String| Error::solve(&case_name, message);

    let whole = Probe::now();
    let t_start = Instant::now();
    let case = load_case(&opts.case)?;
    let load_s = t_start.elapsed().as_secs_f64();
    let (n, frames) = (case.v0.len(), case.targets.len());

    let setup = Setup::new(&case, scheme).map_err(solve_err)?;
    let BakePath {
        disp,
        u,
        positions,
        displacements_s,
        basis_apply_first,
        positions_phase,
    } = BakePath::run(&case, &setup.basis);
    let end_to_end_s = t_start.elapsed().as_secs_f64();

    let (check_frames, u_checks, u) = keep_for_checks(u);

    let mut tri = Triangular::run(&setup.deformer, &disp);
    let checks = checks(
        scheme,
        &case,
        &setup,
        &Checked {
            tri: &tri.frames,
            u: &u,
            positions: &positions,
            check_frames: &check_frames,
            u_checks: &u_checks,
            disp: &disp,
        },
    )
    .map_err(solve_err)?;
    let tri_frames = tri.frames.len();
    let direct = run_direct(
        scheme,
        &case,
        &setup.constraints,
        &disp[..tri_frames],
        &tri.frames,
    )
    .map_err(solve_err)?;
    tri.frames = Vec::new();
    drop(u);

    let write_s = write_out(opts, [frames, n, 3], &positions)?;

    let (basis_apply_best, runs) = best_apply(&setup.basis, &disp, &basis_apply_first);

    // The prototype, compared with V0 + apply_frames.
    let prototypes = run_prototypes(&setup.basis, &case, &disp, &positions);
    let bound = bound::measure(
        setup.basis.vertices(),
        setup.basis.constraints(),
        prototypes[0].per_frame_best_s,
    );

    let peak_memory_mib = crate::core::memory::peak_memory_mib();
    let st = &setup.deformer.stats;
    let whole_run = whole.phase();
    // The peer last, so that it does not share the machine with our measurements.
    let ours = peer::Ours {
        factor_s: st.factor_s,
        per_frame_s: prototypes[0].per_frame_best_s,
        positions: &positions,
    };
    let peer = run_peer(opts, scheme, &ours)?;
    Ok(BenchResult {
        case: case_name.clone(),
        weights: scheme.as_str().into(),
        sizes: sizes(&case, st),
        timing: Timing {
            displacements_s,
            per_frame_basis_s: basis_apply_best.wall_s / frames.max(1) as f64,
            basis_apply_first,
            basis_apply_best,
            basis_apply_runs: runs,
            positions: positions_phase,
            triangular_frames: tri_frames,
            per_frame_triangular_s: tri.phase.wall_s / tri_frames.max(1) as f64,
            per_frame_triangular_median_s: median(&mut tri.times),
            triangular: tri.phase,
            per_frame_triangular_parallel_s: tri.parallel_s,
            end_to_end_s,
            write_s,
            ..setup.timing(load_s)
        },
        prototypes,
        bound,
        direct,
        checks,
        whole_run,
        peak_memory_mib,
        threads: rayon::current_num_threads(),
        kernel: crate::solve::simd::family().name(),
        machine: machine(),
        out: opts.out.as_ref().map(|p| p.display().to_string()),
        peer,
    })
}

/// The CLI's `--weights` as a scheme, or the error naming the ones there are.
fn scheme_of(opts: &BenchOptions) -> Result<WeightScheme> {
    parse_scheme(&opts.weights).ok_or_else(|| Error::RecipeKey {
        path: opts.case.clone(),
        key: "--weights".into(),
        message: format!(
            "unknown weight scheme `{}`: use convex, cotangent (or cotan) or uniform",
            opts.weights
        ),
    })
}

/// Writes the positions to `--out` when given; returns the seconds it took (0 without).
fn write_out(opts: &BenchOptions, shape: [usize; 3], positions: &[f64]) -> Result<f64> {
    let mut write_s = 0.0;
    if let Some(path) = &opts.out {
        let t0 = Instant::now();
        npy::write(path, &shape, positions)?;
        write_s = t0.elapsed().as_secs_f64();
    }
    Ok(write_s)
}

/// Runs the Python peer on the same case when `--peer` was given, compared with ours.
fn run_peer(
    opts: &BenchOptions,
    scheme: WeightScheme,
    ours: &peer::Ours,
) -> Result<Option<peer::PeerComparison>> {
    Ok(match &opts.peer {
        Some(p) => Some(peer::compare(p, &opts.case, scheme.as_str(), ours)?),
        None => None,
    })
}

/// The bake's solve path on a case: one constraint per marker, the factored deformer and
/// its response basis, with the time each took.
struct Setup {
    constraints: Vec<Constraint>,
    deformer: Deformer,
    basis: ResponseBasis,
    setup_s: f64,
    basis_s: f64,
}

impl Setup {
    /// Builds and times `Deformer::new` and `response_basis` as the bake does.
    fn new(case: &Case, scheme: WeightScheme) -> std::result::Result<Setup, String> {
        let constraints: Vec<Constraint> = case
            .indices
            .iter()
            .zip(&case.weights)
            .map(|(&i, &w)| Constraint {
                stencil: vec![(case.to_weld[i as usize], 1.0)],
                weight: w,
            })
            .collect();
        let t0 = Instant::now();
        let deformer = Deformer::new(
            &case.welded,
            &case.triangles,
            scheme,
            &constraints,
            UnconstrainedPolicy::Fail,
        )
        .map_err(|e| e.to_string())?;
        let setup_s = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let basis = deformer.response_basis();
        let basis_s = t0.elapsed().as_secs_f64();
        Ok(Setup {
            constraints,
            deformer,
            basis,
            setup_s,
            basis_s,
        })
    }

    /// The setup's times: loading (given), then the deformer's phases and the basis.
    fn timing(&self, load_s: f64) -> Timing {
        let st = &self.deformer.stats;
        Timing {
            load_s,
            laplacian_s: st.laplacian_s,
            assemble_s: st.assemble_s,
            factor_s: st.factor_s,
            setup_s: self.setup_s,
            basis_s: self.basis_s,
            ..Timing::default()
        }
    }
}

/// The bake's per-frame path on every frame, timed: displacements, the first
/// `apply_frames` (what the bake sees) and positions = V0 + U.
struct BakePath {
    disp: Vec<Vec<V3>>,
    u: Vec<Vec<V3>>,
    positions: Vec<f64>,
    displacements_s: f64,
    basis_apply_first: Phase,
    positions_phase: Phase,
}

impl BakePath {
    /// Runs the three steps in order, each timed on its own.
    fn run(case: &Case, basis: &ResponseBasis) -> BakePath {
        let t0 = Instant::now();
        let disp = displacements(case);
        let displacements_s = t0.elapsed().as_secs_f64();
        let p = Probe::now();
        let u = basis.apply_frames(&disp);
        let basis_apply_first = p.phase();
        let p = Probe::now();
        let positions = positions_of(case, &u);
        let positions_phase = p.phase();
        BakePath {
            disp,
            u,
            positions,
            displacements_s,
            basis_apply_first,
            positions_phase,
        }
    }
}

/// Displacements d = c - V0[idx] for every frame: what the basis and the solves take.
fn displacements(case: &Case) -> Vec<Vec<V3>> {
    let rest: Vec<V3> = case.indices.iter().map(|&i| case.v0[i as usize]).collect();
    case.targets
        .iter()
        .map(|c| {
            c.iter()
                .zip(&rest)
                .map(|(c, r)| crate::core::geom::sub(*c, *r))
                .collect()
        })
        .collect()
}

/// positions = V0 + U in OBJ vertex order, frame-major (F, n, 3), as the bake writes them.
fn positions_of(case: &Case, u: &[Vec<V3>]) -> Vec<f64> {
    let n = case.v0.len();
    let mut positions = vec![0.0f64; case.targets.len() * n * 3];
    positions
        .par_chunks_mut(n * 3)
        .zip(u.par_iter())
        .for_each(|(out, uf)| {
            for (v, o) in out.chunks_exact_mut(3).enumerate() {
                let (x, du) = (case.v0[v], uf[case.to_weld[v] as usize]);
                o[0] = x[0] + du[0];
                o[1] = x[1] + du[1];
                o[2] = x[2] + du[2];
            }
        });
    positions
}

/// Keeps only the U frames the checks need (the first 100 and 10 spread over the clip),
/// so that big cases do not hold U and the positions at once for long. Returns the spread
/// frames, their U and the first frames of U.
fn keep_for_checks(u: Vec<Vec<V3>>) -> (Vec<usize>, Vec<Vec<V3>>, Vec<Vec<V3>>) {
    let frames = u.len();
    let check_frames = spread_frames(frames);
    let u_checks: Vec<Vec<V3>> = check_frames.iter().map(|&f| u[f].clone()).collect();
    let mut u = u;
    u.truncate(frames.min(100));
    u.shrink_to_fit();
    (check_frames, u_checks, u)
}

/// Up to 10 frames spread evenly over the clip (first and last included): the frames
/// whose normal-equation residual is checked.
fn spread_frames(frames: usize) -> Vec<usize> {
    let k = frames.min(10);
    let mut s: Vec<usize> = (0..k)
        .map(|j| if k > 1 { j * (frames - 1) / (k - 1) } else { 0 })
        .collect();
    s.dedup();
    s
}

/// The triangular path on a subset of frames, timed one at a time and with rayon.
struct Triangular {
    /// The solved frames (U), in order.
    frames: Vec<Vec<V3>>,
    /// Wall time of each solve.
    times: Vec<f64>,
    phase: Phase,
    /// Wall time per frame of the same frames solved in parallel.
    parallel_s: f64,
}

impl Triangular {
    /// Solves up to 100 frames or 2 s (at least 3 frames) by `solve_frame`, then the
    /// same frames again over rayon (checked to agree).
    fn run(deformer: &Deformer, disp: &[Vec<V3>]) -> Triangular {
        let max_tri = disp.len().min(100);
        let p = Probe::now();
        let mut tri: Vec<Vec<V3>> = Vec::new();
        let mut tri_times: Vec<f64> = Vec::new();
        for d in disp.iter().take(max_tri) {
            let t0 = Instant::now();
            tri.push(deformer.solve_frame(d));
            tri_times.push(t0.elapsed().as_secs_f64());
            if tri.len() >= 3 && p.t.elapsed().as_secs_f64() > 2.0 {
                break;
            }
        }
        let triangular = p.phase();
        let tri_frames = tri.len();
        let parallel_s = if tri_frames > 0 {
            let t0 = Instant::now();
            let par: Vec<Vec<V3>> = disp[..tri_frames]
                .par_iter()
                .map(|d| deformer.solve_frame(d))
                .collect();
            let s = t0.elapsed().as_secs_f64() / tri_frames as f64;
            assert_eq!(par, tri, "solve_frame is deterministic");
            s
        } else {
            0.0
        };
        Triangular {
            frames: tri,
            times: tri_times,
            phase: triangular,
            parallel_s,
        }
    }
}

/// The results the correctness checks compare.
struct Checked<'a> {
    /// Frames by the triangular path and the first frames of U by the basis path.
    tri: &'a [Vec<V3>],
    u: &'a [Vec<V3>],
    /// V0 + U, (F, n, 3).
    positions: &'a [f64],
    /// Frames whose residual is checked, their U and all displacements.
    check_frames: &'a [usize],
    u_checks: &'a [Vec<V3>],
    disp: &'a [Vec<V3>],
}

/// The correctness checks (outside the timed phases): basis vs triangular, zero
/// displacement, marker fit and the normal-equation residual.
fn checks(
    scheme: WeightScheme,
    case: &Case,
    setup: &Setup,
    r: &Checked,
) -> std::result::Result<Checks, String> {
    let (n, m) = (case.v0.len(), case.indices.len());
    let max_abs_v0 = case
        .v0
        .iter()
        .flatten()
        .fold(0.0f64, |a, &x| a.max(x.abs()));
    let basis_vs_tri = r
        .tri
        .iter()
        .zip(r.u)
        .flat_map(|(a, b)| {
            a.iter()
                .zip(b)
                .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).abs()))
        })
        .fold(0.0f64, f64::max);
    let zero = vec![[0.0; 3]; m];
    let zero_basis = setup
        .basis
        .apply(&zero)
        .iter()
        .flatten()
        .fold(0.0f64, |a, &x| a.max(x.abs()));
    let zero_tri = setup
        .deformer
        .solve_frame(&zero)
        .iter()
        .flatten()
        .fold(0.0f64, |a, &x| a.max(x.abs()));
    let mut marker_fit = 0.0f64;
    for (f, c) in case.targets.iter().enumerate() {
        for (k, &i) in case.indices.iter().enumerate() {
            for a in 0..3 {
                let v = r.positions[(f * n + i as usize) * 3 + a];
                marker_fit = marker_fit.max((v - c[k][a]).abs());
            }
        }
    }
    let residual = normal_eq_residual(
        scheme,
        &case.welded,
        &case.triangles,
        &setup.constraints,
        r.u_checks
            .iter()
            .zip(r.check_frames.iter().map(|&f| &r.disp[f])),
    )
    .map_err(|e| e.to_string())?;
    Ok(Checks {
        basis_vs_triangular_max_abs: basis_vs_tri,
        basis_vs_triangular_max_rel: basis_vs_tri / max_abs_v0.max(f64::MIN_POSITIVE),
        zero_displacement_basis_max_abs: zero_basis,
        zero_displacement_triangular_max_abs: zero_tri,
        marker_fit_max_abs: marker_fit,
        normal_eq_rel_residual_max: residual,
        normal_eq_checked_frames: r.check_frames.len(),
        max_abs_v0,
    })
}

/// Best of a few more runs of apply_frames while a run is short; always one warm rerun
/// (glibc then reuses the pages the first run faulted in) unless runs are long. Returns
/// the best phase and the number of runs, the first included.
fn best_apply(basis: &ResponseBasis, disp: &[Vec<V3>], first: &Phase) -> (Phase, usize) {
    let mut best = first.clone();
    let mut runs = 1;
    while runs < 4 && (best.wall_s < 1.0 || (runs == 1 && best.wall_s < 30.0)) {
        let p = Probe::now();
        let u = basis.apply_frames(disp);
        let ph = p.phase();
        drop(u);
        runs += 1;
        if ph.wall_s < best.wall_s {
            best = ph;
        }
    }
    (best, runs)
}

/// Sizes of the case and of the system the deformer built.
fn sizes(case: &Case, st: &crate::solve::deformer::DeformerStats) -> Sizes {
    Sizes {
        n: case.v0.len(),
        welded: case.welded.len(),
        m: case.indices.len(),
        frames: case.targets.len(),
        faces: case.triangles.len(),
        nnz_laplacian: st.nnz_laplacian,
        nnz_normal_lower: st.nnz_normal_matrix_lower,
        nnz_factor: st.factor_entries,
        ordering: st.ordering,
    }
}

/// max over frames of `||A U - W² Sᵀ d||_F / ||W² Sᵀ d||_F`, with `A = LᵀL + Sᵀ W² S`
/// applied matrix-free from a freshly built L (independent of the factored matrix).
fn normal_eq_residual<'a>(
    scheme: WeightScheme,
    positions: &[V3],
    triangles: &[[u32; 3]],
    constraints: &[Constraint],
    frames: impl Iterator<Item = (&'a Vec<V3>, &'a Vec<V3>)>,
) -> std::result::Result<f64, laplacian::LaplacianError> {
    let lap = laplacian::assemble(scheme, positions, triangles)?;
    let n = lap.n;
    let mut worst = 0.0f64;
    for (u, d) in frames {
        let lu = lap.apply(u);
        // r = Lᵀ (L U)
        let mut r = vec![[0.0; 3]; n];
        for i in 0..n {
            for k in lap.row_ptr[i]..lap.row_ptr[i + 1] {
                let j = lap.col[k] as usize;
                for c in 0..3 {
                    r[j][c] += lap.val[k] * lu[i][c];
                }
            }
        }
        let mut b = vec![[0.0; 3]; n];
        for (k, con) in constraints.iter().enumerate() {
            let w2 = con.weight * con.weight;
            let su: V3 = con.stencil.iter().fold([0.0; 3], |acc, &(v, s)| {
                crate::core::geom::add(acc, crate::core::geom::scale(u[v as usize], s))
            });
            for &(v, s) in &con.stencil {
                for c in 0..3 {
                    r[v as usize][c] += w2 * s * (su[c] - d[k][c]);
                    b[v as usize][c] += w2 * s * d[k][c];
                }
            }
        }
        let norm = |x: &[V3]| x.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        let bn = norm(&b);
        if bn > 0.0 {
            worst = worst.max(norm(&r) / bn);
        }
    }
    Ok(worst)
}

// ------------------------------------------------------------------ direct solver

/// Refactors A with faer's lower-level API and times the triangular solves with reused
/// buffers. `disp` and `reference` are the triangular subset and its `solve_frame` results.
fn run_direct(
    scheme: WeightScheme,
    case: &Case,
    constraints: &[Constraint],
    disp: &[Vec<V3>],
    reference: &[Vec<V3>],
) -> std::result::Result<Direct, String> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholeskyRaw};
    use faer::{Conj, Mat, Par, Side};

    let lap =
        laplacian::assemble(scheme, &case.welded, &case.triangles).map_err(|e| e.to_string())?;
    let a = crate::solve::normal_matrix_lower(&lap, constraints, &vec![0.0; lap.n], 0.0);
    let n = lap.n;
    let t0 = Instant::now();
    // The bake's ordering (src/solve/ordering.rs).
    let (sym, _) = crate::solve::ordering::symbolic_cholesky(a.symbolic(), &case.welded)
        .map_err(|e| format!("{e:?}"))?;
    let symbolic_s = t0.elapsed().as_secs_f64();
    let par = Par::Seq;
    let t0 = Instant::now();
    let mut values = vec![0.0f64; sym.len_val()];
    let mut buf = MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
    sym.factorize_numeric_llt::<f64>(
        &mut values,
        a.as_ref(),
        Side::Lower,
        Default::default(),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    let numeric_s = t0.elapsed().as_secs_f64();
    let llt = LltRef::new(&sym, &values);
    let (supernodal, supernodes) = match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(_) => (false, 0),
        SymbolicCholeskyRaw::Supernodal(s) => (true, s.n_supernodes()),
    };

    let fill_rhs = |b: &mut Mat<f64>, frames: &[Vec<V3>]| {
        b.fill(0.0);
        for (f, d) in frames.iter().enumerate() {
            for (k, c) in constraints.iter().enumerate() {
                let w2 = c.weight * c.weight;
                for &(v, s) in &c.stencil {
                    for a in 0..3 {
                        b[(v as usize, 3 * f + a)] += w2 * s * d[k][a];
                    }
                }
            }
        }
    };
    let mut diff = 0.0f64;
    let mut compare = |x: &Mat<f64>, refs: &[Vec<V3>]| {
        for (f, r) in refs.iter().enumerate() {
            for (i, ri) in r.iter().enumerate() {
                for a in 0..3 {
                    diff = diff.max((x[(i, 3 * f + a)] - ri[a]).abs());
                }
            }
        }
    };
    // One frame per solve.
    let mut b = Mat::<f64>::zeros(n, 3);
    let mut sbuf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(3, par));
    let mut one = 0.0;
    for (f, d) in disp.iter().enumerate() {
        fill_rhs(&mut b, std::slice::from_ref(d));
        let t0 = Instant::now();
        llt.solve_in_place_with_conj(Conj::No, b.as_mut(), par, MemStack::new(&mut sbuf));
        one += t0.elapsed().as_secs_f64();
        compare(&b, &reference[f..f + 1]);
    }
    // 32 frames per solve.
    let mut b = Mat::<f64>::zeros(n, 96);
    let mut sbuf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(96, par));
    let mut chunked = 0.0;
    for (q, ds) in disp.chunks(32).enumerate() {
        let mut bb = Mat::<f64>::zeros(n, 3 * ds.len());
        let bb = if ds.len() == 32 { &mut b } else { &mut bb };
        fill_rhs(bb, ds);
        let t0 = Instant::now();
        llt.solve_in_place_with_conj(Conj::No, bb.as_mut(), par, MemStack::new(&mut sbuf));
        chunked += t0.elapsed().as_secs_f64();
        compare(bb, &reference[q * 32..q * 32 + ds.len()]);
    }
    let k = disp.len().max(1) as f64;
    Ok(Direct {
        supernodal,
        supernodes,
        nnz_factor: sym.len_val(),
        factor_mib: sym.len_val() as f64 * 8.0 / (1u64 << 20) as f64,
        symbolic_s,
        numeric_s,
        frames: disp.len(),
        per_frame_one_s: one / k,
        per_frame_chunk32_s: chunked / k,
        max_abs_diff_vs_solve_frame: diff,
    })
}

// ------------------------------------------------------------------ the two products

/// Rest positions of the welded vertices (first OBJ copy of each).
fn welded_rest(case: &Case) -> Vec<V3> {
    let mut rest = vec![[0.0; 3]; case.welded.len()];
    for (v, &w) in case.to_weld.iter().enumerate().rev() {
        rest[w as usize] = case.v0[v];
    }
    rest
}

/// `apply(rest, frame-major displacements, out)`: writes V0 + U for every frame into `out`.
type ApplyInto<'a> = dyn Fn(&[V3], &[V3], &mut [f64]) + 'a;

/// Times `apply(rest, flat_disp, out)` into a fresh (F, n, 3) buffer, then again into the
/// same buffer, and compares with `positions` (V0 + apply_frames, OBJ order).
fn run_prototype(
    description: String,
    prepare_s: f64,
    apply: &ApplyInto,
    case: &Case,
    disp: &[Vec<V3>],
    positions: &[f64],
) -> Prototype {
    let (n, nw, frames) = (case.v0.len(), case.welded.len(), disp.len());
    let flat: Vec<V3> = disp.iter().flatten().copied().collect();
    let rest = welded_rest(case);
    let p = Probe::now();
    let mut out = vec![0.0f64; frames * nw * 3];
    apply(&rest, &flat, &mut out);
    let first = p.phase();
    let mut best = first.clone();
    let mut runs = 1;
    // Always one rerun: it writes into the pages the first run touched, so it is short
    // even when the first met the VM's slow first touch (33 s at 200k vertices once more
    // than ~10 GB were held; the rerun took 0.7 s).
    while runs < 4 && (runs == 1 || best.wall_s < 1.0) {
        let p = Probe::now();
        apply(&rest, &flat, &mut out);
        let ph = p.phase();
        runs += 1;
        if ph.wall_s < best.wall_s {
            best = ph;
        }
    }
    // Compare in OBJ order. V0 + U there uses each copy's own V0, which equals the welded
    // rest position for exact welds.
    let diff = (0..frames)
        .into_par_iter()
        .map(|f| {
            let mut d = 0.0f64;
            for v in 0..n {
                let w = case.to_weld[v] as usize;
                for c in 0..3 {
                    let a = out[(f * nw + w) * 3 + c];
                    let b = positions[(f * n + v) * 3 + c];
                    d = d.max((a - b).abs());
                }
            }
            d
        })
        .reduce(|| 0.0, f64::max);
    Prototype {
        description,
        prepare_s,
        per_frame_first_s: first.wall_s / frames.max(1) as f64,
        per_frame_best_s: best.wall_s / frames.max(1) as f64,
        first,
        best,
        runs,
        max_abs_diff_vs_apply_frames: diff,
    }
}

/// The bake's product and faer's, each writing V0 + B d into one (F, n, 3) buffer.
fn run_prototypes(
    basis: &ResponseBasis,
    case: &Case,
    disp: &[Vec<V3>],
    positions: &[f64],
) -> Vec<Prototype> {
    let a = run_prototype(
        format!(
            "ResponseBasis::apply_frames_into (the bake's path): {}; {FRAMES_PER_CHUNK} frames per rayon task",
            basis.kernel()
        ),
        0.0,
        &|r, d, o| basis.apply_frames_into(d, Some(r), o),
        case,
        disp,
        positions,
    );
    let b = run_prototype(
        format!(
            "ResponseBasis::apply_frames_into_faer (any CPU): faer matmul on {GEMM_ROWS}-row blocks of B into a reused scratch, then V0 + U interleaved into the buffer; {FRAMES_PER_CHUNK} frames per rayon task"
        ),
        0.0,
        &|r, d, o| basis.apply_frames_into_faer(d, Some(r), o),
        case,
        disp,
        positions,
    );
    vec![a, b]
}

// ------------------------------------------------------------------ measuring

/// A point in time, with this process's CPU and faults and the machine's busy CPU.
struct Probe {
    t: Instant,
    own: f64,
    busy: f64,
    minflt: u64,
}

impl Probe {
    fn now() -> Self {
        let (own, minflt) = self_stat().unwrap_or((0.0, 0));
        Probe {
            t: Instant::now(),
            own,
            busy: machine_busy().unwrap_or(0.0),
            minflt,
        }
    }

    fn phase(&self) -> Phase {
        let wall = self.t.elapsed().as_secs_f64();
        let (own, minflt) = self_stat().unwrap_or((self.own, self.minflt));
        let busy = machine_busy().unwrap_or(self.busy);
        let own_cpu = own - self.own;
        // /proc counts in clock ticks (10 ms): foreign load is meaningful for phases of
        // a few tenths of a second and more.
        let foreign = (busy - self.busy - own_cpu).max(0.0);
        Phase {
            wall_s: wall,
            own_cpu_s: own_cpu,
            foreign_cores: (wall >= 0.25).then(|| foreign / wall),
            minor_faults: minflt.saturating_sub(self.minflt),
        }
    }
}

fn median(x: &mut [f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.sort_by(f64::total_cmp);
    let k = x.len() / 2;
    if x.len() % 2 == 1 {
        x[k]
    } else {
        0.5 * (x[k - 1] + x[k])
    }
}

/// Linux's USER_HZ (the unit of /proc/stat and /proc/self/stat), 100 on every mainstream
/// architecture.
const TICKS_PER_S: f64 = 100.0;

/// (utime + stime seconds, minor faults) of this process.
fn self_stat() -> Option<(f64, u64)> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let minflt: u64 = f.get(7)?.parse().ok()?;
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some(((ut + st) / TICKS_PER_S, minflt))
}

/// Busy CPU seconds of the whole machine (user + nice + system + irq + softirq + steal).
fn machine_busy() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/stat").ok()?;
    let line = s.lines().next()?;
    let v: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    if v.len() < 8 {
        return None;
    }
    Some((v[0] + v[1] + v[2] + v[5] + v[6] + v[7]) / TICKS_PER_S)
}

fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let mem_total_mib = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|x| x.parse::<f64>().ok())
        })
        .map(|kib| kib / 1024.0)
        .unwrap_or(0.0);
    Machine {
        cpu,
        cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        mem_total_mib,
    }
}

// ------------------------------------------------------------------ .npy

/// A small, strict reader and writer of NumPy `.npy` files: float64 little-endian,
/// C order, format versions 1.0, 2.0 and 3.0.
pub mod npy {
    use super::*;

    const MAGIC: &[u8] = b"\x93NUMPY";

    /// An n-dimensional float64 array, C order.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Array {
        pub shape: Vec<usize>,
        pub data: Vec<f64>,
    }

    fn bad(path: &Path, message: String) -> Error {
        Error::Mocap {
            path: path.to_path_buf(),
            line: None,
            column: None,
            message,
        }
    }

    pub fn read(path: &Path) -> Result<Array> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        parse(&bytes).map_err(|m| bad(path, format!("not a float64 .npy array: {m}")))
    }

    /// Parses the bytes of a .npy file.
    pub fn parse(bytes: &[u8]) -> std::result::Result<Array, String> {
        if bytes.len() < 10 || &bytes[..6] != MAGIC {
            return Err("missing the \\x93NUMPY magic".into());
        }
        let (major, minor) = (bytes[6], bytes[7]);
        let (header_len, start): (usize, usize) = match (major, minor) {
            (1, 0) => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            (2, 0) | (3, 0) => {
                if bytes.len() < 12 {
                    return Err("truncated header".into());
                }
                (
                    u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                    12,
                )
            }
            _ => return Err(format!("unsupported format version {major}.{minor}")),
        };
        let end = start
            .checked_add(header_len)
            .filter(|&e| e <= bytes.len())
            .ok_or("truncated header")?;
        let header = &bytes[start..end];
        // Versions 1 and 2 are latin-1, 3 is UTF-8; the keys we read are ASCII either way.
        let header: String = if major == 3 {
            std::str::from_utf8(header)
                .map_err(|_| "header is not UTF-8")?
                .to_string()
        } else {
            header.iter().map(|&b| b as char).collect()
        };
        let h = parse_header(&header)?;
        if h.descr != "<f8" {
            return Err(format!(
                "dtype '{}' (only little-endian float64 '<f8' is read; convert with arr.astype('<f8'))",
                h.descr
            ));
        }
        if h.fortran_order {
            return Err(
                "fortran_order is True (save a C-ordered array: np.ascontiguousarray)".into(),
            );
        }
        let count = h
            .shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or("shape too large")?;
        let data = &bytes[end..];
        let want = count.checked_mul(8).ok_or("shape too large")?;
        if data.len() != want {
            return Err(format!(
                "shape {:?} needs {want} data bytes, the file has {}",
                h.shape,
                data.len()
            ));
        }
        Ok(Array {
            shape: h.shape,
            data: data
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect(),
        })
    }

    struct Header {
        descr: String,
        fortran_order: bool,
        shape: Vec<usize>,
    }

    /// The header dict: `{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }`,
    /// padded with spaces and a newline. Exactly these three keys.
    fn parse_header(text: &str) -> std::result::Result<Header, String> {
        let mut p = Cursor {
            s: text.as_bytes(),
            i: 0,
        };
        p.ws();
        p.expect(b'{')?;
        let (mut descr, mut fortran, mut shape) = (None, None, None);
        loop {
            p.ws();
            if p.eat(b'}') {
                break;
            }
            let key = p.string()?;
            p.ws();
            p.expect(b':')?;
            p.ws();
            match key.as_str() {
                "descr" if descr.is_none() => descr = Some(p.string()?),
                "fortran_order" if fortran.is_none() => fortran = Some(p.boolean()?),
                "shape" if shape.is_none() => shape = Some(p.tuple()?),
                "descr" | "fortran_order" | "shape" => {
                    return Err(format!("duplicate key '{key}'"));
                }
                _ => return Err(format!("unexpected header key '{key}'")),
            }
            p.ws();
            if !p.eat(b',') {
                p.ws();
                p.expect(b'}')?;
                break;
            }
        }
        p.ws();
        if p.i != p.s.len() {
            return Err("trailing characters after the header dict".into());
        }
        Ok(Header {
            descr: descr.ok_or("header has no 'descr'")?,
            fortran_order: fortran.ok_or("header has no 'fortran_order'")?,
            shape: shape.ok_or("header has no 'shape'")?,
        })
    }

    struct Cursor<'a> {
        s: &'a [u8],
        i: usize,
    }

    impl Cursor<'_> {
        fn ws(&mut self) {
            while self.i < self.s.len() && matches!(self.s[self.i], b' ' | b'\t' | b'\n' | b'\r') {
                self.i += 1;
            }
        }
        fn eat(&mut self, c: u8) -> bool {
            if self.s.get(self.i) == Some(&c) {
                self.i += 1;
                true
            } else {
                false
            }
        }
        fn expect(&mut self, c: u8) -> std::result::Result<(), String> {
            if self.eat(c) {
                Ok(())
            } else {
                Err(format!(
                    "header: expected '{}' at byte {}",
                    c as char, self.i
                ))
            }
        }
        fn string(&mut self) -> std::result::Result<String, String> {
            let q = match self.s.get(self.i) {
                Some(&q @ (b'\'' | b'"')) => q,
                _ => return Err(format!("header: expected a string at byte {}", self.i)),
            };
            self.i += 1;
            let start = self.i;
            while self.i < self.s.len() && self.s[self.i] != q {
                if self.s[self.i] == b'\\' {
                    return Err("header: escapes in strings are not supported".into());
                }
                self.i += 1;
            }
            if self.i == self.s.len() {
                return Err("header: unterminated string".into());
            }
            let v = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
            self.i += 1;
            Ok(v)
        }
        fn boolean(&mut self) -> std::result::Result<bool, String> {
            for (word, v) in [(&b"True"[..], true), (&b"False"[..], false)] {
                if self.s[self.i..].starts_with(word) {
                    self.i += word.len();
                    return Ok(v);
                }
            }
            Err(format!("header: expected True or False at byte {}", self.i))
        }
        fn tuple(&mut self) -> std::result::Result<Vec<usize>, String> {
            self.expect(b'(')?;
            let mut dims = Vec::new();
            loop {
                self.ws();
                if self.eat(b')') {
                    break;
                }
                let start = self.i;
                while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                    self.i += 1;
                }
                if start == self.i {
                    return Err(format!("header: expected a dimension at byte {}", self.i));
                }
                let d: usize = std::str::from_utf8(&self.s[start..self.i])
                    .expect("digits")
                    .parse()
                    .map_err(|_| "header: dimension too large".to_string())?;
                dims.push(d);
                self.ws();
                if !self.eat(b',') {
                    self.ws();
                    self.expect(b')')?;
                    break;
                }
            }
            Ok(dims)
        }
    }

    /// The header bytes (magic to newline) numpy writes for a `<f8` C-order array:
    /// version 1.0 when the header fits in 65535 bytes, else 2.0, padded so the data
    /// starts on a 64-byte boundary.
    pub fn header(shape: &[usize]) -> Vec<u8> {
        let dims = match shape {
            [] => "()".to_string(),
            [d] => format!("({d},)"),
            _ => format!(
                "({})",
                shape
                    .iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {dims}, }}");
        let (mut prefix_len, mut version) = (10usize, 1u8);
        if dict.len() + 1 + prefix_len > 65535 + 10 {
            prefix_len = 12;
            version = 2;
        }
        let total = (prefix_len + dict.len() + 1).div_ceil(64) * 64;
        let hlen = total - prefix_len;
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&[version, 0]);
        if version == 1 {
            out.extend_from_slice(&(hlen as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&(hlen as u32).to_le_bytes());
        }
        out.extend_from_slice(dict.as_bytes());
        out.resize(total - 1, b' ');
        out.push(b'\n');
        out
    }

    /// Writes `data` (C order, `shape`) as a float64 .npy file, atomically (a temporary
    /// file beside `path`, renamed over it).
    pub fn write(path: &Path, shape: &[usize], data: &[f64]) -> Result<()> {
        let count: usize = shape.iter().product();
        assert_eq!(count, data.len(), "shape {shape:?} and data length differ");
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("out.npy");
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let result = (|| -> std::io::Result<()> {
            let mut f = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(&tmp)?);
            f.write_all(&header(shape))?;
            let mut buf = Vec::with_capacity(8 << 16);
            for chunk in data.chunks(1 << 16) {
                buf.clear();
                for x in chunk {
                    buf.extend_from_slice(&x.to_le_bytes());
                }
                f.write_all(&buf)?;
            }
            f.into_inner().map_err(|e| e.into_error())?.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        if let Err(e) = result {
            let _ = std::fs::remove_file(&tmp);
            return Err(Error::io(path, e));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("facebake-bench-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn npy_round_trip() {
        let dir = temp_dir("npy");
        for shape in [vec![], vec![5], vec![2, 3], vec![4, 2, 3], vec![0, 7, 3]] {
            let count: usize = shape.iter().product();
            let data: Vec<f64> = (0..count).map(|i| (i as f64).sin() * 1e3 - 0.5).collect();
            let path = dir.join("a.npy");
            npy::write(&path, &shape, &data).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            let header_end = bytes.len() - 8 * count;
            assert_eq!(header_end % 64, 0, "data is 64-byte aligned");
            assert_eq!(bytes[header_end - 1], b'\n');
            let back = npy::read(&path).unwrap();
            assert_eq!(back.shape, shape);
            assert_eq!(
                back.data.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                data.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn npy_header_matches_numpy() {
        // np.save of np.zeros((2, 3)) writes exactly this header (numpy >= 1.x, version 1.0).
        let h = npy::header(&[2, 3]);
        let text = std::str::from_utf8(&h[10..]).unwrap();
        assert_eq!(
            text.trim_end(),
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"
        );
        assert_eq!(h.len(), 128);
        assert_eq!(&h[6..8], &[1, 0]);
    }

    fn with_header(version: u8, dict: &str, data: &[f64]) -> Vec<u8> {
        let mut b = b"\x93NUMPY".to_vec();
        b.extend_from_slice(&[version, 0]);
        let h = format!("{dict}\n");
        if version == 1 {
            b.extend_from_slice(&(h.len() as u16).to_le_bytes());
        } else {
            b.extend_from_slice(&(h.len() as u32).to_le_bytes());
        }
        b.extend_from_slice(h.as_bytes());
        for x in data {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b
    }

    #[test]
    fn npy_reads_versions_2_and_3_and_python_spellings() {
        let d = [1.0, 2.0, 3.0];
        for v in [2, 3] {
            let a = npy::parse(&with_header(
                v,
                "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }",
                &d,
            ))
            .unwrap();
            assert_eq!(a.shape, vec![3]);
            assert_eq!(a.data, d);
        }
        // key order and quotes are free, trailing comma optional
        let a = npy::parse(&with_header(
            1,
            "{\"shape\": (1,3), \"fortran_order\": False, \"descr\": \"<f8\"}",
            &d,
        ))
        .unwrap();
        assert_eq!(a.shape, vec![1, 3]);
    }

    #[test]
    fn npy_rejects_what_it_cannot_read() {
        let d = [1.0, 2.0];
        let cases = [
            (
                with_header(
                    1,
                    "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }",
                    &d,
                ),
                "'<f4'",
            ),
            (
                with_header(
                    1,
                    "{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }",
                    &d,
                ),
                "'>f8'",
            ),
            (
                with_header(
                    1,
                    "{'descr': '<f8', 'fortran_order': True, 'shape': (2,), }",
                    &d,
                ),
                "fortran_order",
            ),
            (
                with_header(
                    1,
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }",
                    &d,
                ),
                "needs 24 data bytes",
            ),
            (
                with_header(1, "{'descr': '<f8', 'fortran_order': False, }", &d),
                "no 'shape'",
            ),
            (
                with_header(
                    1,
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': 1}",
                    &d,
                ),
                "unexpected header key",
            ),
            (
                with_header(
                    4,
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }",
                    &d,
                ),
                "version 4.0",
            ),
            (b"not an npy file".to_vec(), "magic"),
        ];
        for (bytes, want) in cases {
            let err = npy::parse(&bytes).unwrap_err();
            assert!(err.contains(want), "{err:?} should mention {want:?}");
        }
        // a named file in the error
        let dir = temp_dir("npybad");
        let path = dir.join("frames.npy");
        std::fs::write(&path, b"junk").unwrap();
        let msg = npy::read(&path).unwrap_err().to_string();
        assert!(msg.contains("frames.npy"), "{msg}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A gently curved (k × k) grid, its constraints and smooth target frames.
    fn write_grid_case(dir: &Path, k: usize, frames: usize) -> (usize, Vec<usize>) {
        let mut obj = String::new();
        for j in 0..k {
            for i in 0..k {
                let (x, y) = (i as f64 / (k - 1) as f64, j as f64 / (k - 1) as f64);
                obj.push_str(&format!("v {x:?} {y:?} {:?}\n", 0.1 * (x * 3.0).sin() * y));
            }
        }
        for j in 0..k - 1 {
            for i in 0..k - 1 {
                let a = j * k + i + 1;
                // one quad (fan-triangulated by the reader) and two triangles alternately
                if (i + j) % 2 == 0 {
                    obj.push_str(&format!("f {} {} {} {}\n", a, a + 1, a + k + 1, a + k));
                } else {
                    obj.push_str(&format!(
                        "f {} {} {}\nf {} {} {}\n",
                        a,
                        a + 1,
                        a + k,
                        a + 1,
                        a + k + 1,
                        a + k
                    ));
                }
            }
        }
        std::fs::write(dir.join("mesh.obj"), obj).unwrap();
        let idx = vec![0, k - 1, k * k - 1, k * (k - 1), (k / 2) * k + k / 2];
        let w = [1.0, 0.5, 2.0, 1.5, 0.8];
        std::fs::write(
            dir.join("constraints.json"),
            serde_json::json!({"indices": idx, "weights": w, "shape": "grid"}).to_string(),
        )
        .unwrap();
        let pos = |v: usize| {
            let (i, j) = (v % k, v / k);
            let (x, y) = (i as f64 / (k - 1) as f64, j as f64 / (k - 1) as f64);
            [x, y, 0.1 * (x * 3.0).sin() * y]
        };
        let mut data = Vec::new();
        for f in 0..frames {
            for (q, &v) in idx.iter().enumerate() {
                let p = pos(v);
                let t = f as f64 * 0.3 + q as f64;
                data.extend_from_slice(&[
                    p[0] + 0.02 * t.sin(),
                    p[1] + 0.01 * t.cos(),
                    p[2] + 0.03 * (2.0 * t).sin(),
                ]);
            }
        }
        npy::write(&dir.join("frames.npy"), &[frames, idx.len(), 3], &data).unwrap();
        (k * k, idx)
    }

    #[test]
    fn tiny_case_runs_and_the_paths_agree() {
        let dir = temp_dir("case");
        let (n, idx) = write_grid_case(&dir, 9, 70);
        let out = dir.join("out.npy");
        let r = run(&BenchOptions {
            case: dir.clone(),
            weights: "cotan".into(),
            out: Some(out.clone()),
            peer: None,
        })
        .unwrap();
        assert_eq!(r.weights, "cotangent");
        assert_eq!(
            (r.sizes.n, r.sizes.welded, r.sizes.m, r.sizes.frames),
            (n, n, idx.len(), 70)
        );
        assert_eq!(r.sizes.faces, 2 * 8 * 8);
        assert!(
            r.checks.basis_vs_triangular_max_abs <= 1e-9,
            "{:?}",
            r.checks
        );
        assert!(
            r.checks.normal_eq_rel_residual_max <= 1e-10,
            "{:?}",
            r.checks
        );
        assert_eq!(r.checks.zero_displacement_basis_max_abs, 0.0);
        assert_eq!(r.checks.zero_displacement_triangular_max_abs, 0.0);
        assert!(
            r.prototypes
                .iter()
                .all(|p| p.max_abs_diff_vs_apply_frames <= 1e-12),
            "{:?}",
            r.prototypes
        );
        assert_eq!(r.timing.triangular_frames, 70);
        let a = npy::read(&out).unwrap();
        assert_eq!(a.shape, vec![70, n, 3]);
        // markers move by a few cm and the soft constraints hold them closely
        assert!(r.checks.marker_fit_max_abs < 0.05, "{:?}", r.checks);
        assert!(a.data.iter().all(|x| x.is_finite()));
        assert!(r.table().contains("triangular path per frame"));
        for scheme in ["convex", "uniform"] {
            let r = run(&BenchOptions {
                case: dir.clone(),
                weights: scheme.into(),
                out: None,
                peer: None,
            })
            .unwrap();
            assert!(
                r.checks.basis_vs_triangular_max_abs <= 1e-9,
                "{scheme}: {:?}",
                r.checks
            );
        }
        let err = run(&BenchOptions {
            case: dir.clone(),
            weights: "rbf".into(),
            out: None,
            peer: None,
        })
        .unwrap_err();
        assert!(
            err.is_usage() && err.to_string().contains("--weights"),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn split_vertices_are_welded_and_scattered_back() {
        let dir = temp_dir("seam");
        let (n, _) = write_grid_case(&dir, 6, 4);
        // Append a copy of vertex 8 (0-based 7) and let the last face use it: a UV seam.
        let mut obj = std::fs::read_to_string(dir.join("mesh.obj")).unwrap();
        let v8 = obj.lines().nth(7).unwrap().to_string();
        let mut lines: Vec<String> = obj.lines().map(String::from).collect();
        lines.insert(n, v8);
        let last = lines.len() - 1;
        let f: Vec<String> = lines[last]
            .split_whitespace()
            .map(|t| {
                if t == "8" {
                    format!("{}", n + 1)
                } else {
                    t.to_string()
                }
            })
            .collect();
        lines[last] = f.join(" ");
        obj = lines.join("\n") + "\n";
        std::fs::write(dir.join("mesh.obj"), obj).unwrap();
        let out = dir.join("out.npy");
        let r = run(&BenchOptions {
            case: dir.clone(),
            weights: "convex".into(),
            out: Some(out.clone()),
            peer: None,
        })
        .unwrap();
        assert_eq!((r.sizes.n, r.sizes.welded), (n + 1, n));
        let a = npy::read(&out).unwrap();
        assert_eq!(a.shape, vec![4, n + 1, 3]);
        for fr in 0..4 {
            let at = |v: usize| &a.data[(fr * (n + 1) + v) * 3..(fr * (n + 1) + v) * 3 + 3];
            assert_eq!(
                at(7),
                at(n),
                "both copies of the split vertex move together"
            );
        }
        assert!(r.checks.basis_vs_triangular_max_abs <= 1e-9);
        assert!(
            r.prototypes
                .iter()
                .all(|p| p.max_abs_diff_vs_apply_frames <= 1e-12)
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_constraints_name_the_file() {
        let dir = temp_dir("badcons");
        write_grid_case(&dir, 4, 2);
        std::fs::write(
            dir.join("constraints.json"),
            r#"{"indices": [0, 99], "weights": [1, 1]}"#,
        )
        .unwrap();
        let msg = run(&BenchOptions {
            case: dir.clone(),
            weights: "convex".into(),
            out: None,
            peer: None,
        })
        .unwrap_err()
        .to_string();
        assert!(
            msg.contains("constraints.json") && msg.contains("out of range"),
            "{msg}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_peer_runs_on_the_same_case_and_its_numbers_reach_the_ratios() {
        // A stand-in for laplacian_peer.py (sh, no scipy): it checks the case paths it is
        // given, writes the timing JSON the real peer writes, and for --out copies our
        // own solution, so the comparison must find a difference of 0.
        let dir = temp_dir("peer");
        write_grid_case(&dir, 6, 12);
        let ours = dir.join("ours.npy");
        let script = dir.join("peer.sh");
        std::fs::write(
            &script,
            format!(
                r#"set -e
while [ $# -gt 0 ]; do
  case "$1" in
    --mesh) test -f "$2"; shift 2 ;;
    --constraints) test -f "$2"; shift 2 ;;
    --frames) test -f "$2"; shift 2 ;;
    --solver) solver="$2"; shift 2 ;;
    --timing) timing="$2"; shift 2 ;;
    --out) cp "{ours}" "$2"; shift 2 ;;
    *) shift ;;
  esac
done
if [ "$solver" = cholmod ]; then f=0.5; else f=0.25; fi
echo "{{\"timing\": {{\"t_factor\": $f, \"per_frame_batched\": 0.004, \"per_frame_chunked\": 0.002, \"per_frame_seq_mean\": 0.008, \"setup_cpu\": {{\"foreign_cores\": 0.01}}}}}}" > "$timing"
"#,
                ours = ours.display()
            ),
        )
        .unwrap();
        // Our solution first, then the run with the stand-in.
        run(&BenchOptions {
            case: dir.clone(),
            weights: "convex".into(),
            out: Some(ours.clone()),
            peer: None,
        })
        .unwrap();
        let r = run(&BenchOptions {
            case: dir.clone(),
            weights: "convex".into(),
            out: None,
            peer: Some(peer::PeerOptions {
                script: script.clone(),
                python: "sh".into(),
            }),
        })
        .unwrap();
        let p = r.peer.as_ref().expect("peer ran");
        assert_eq!(p.cholmod.factor_s, 0.5);
        assert_eq!(p.basis.per_frame_best_s, 0.002);
        assert_eq!(p.factor_ratio, 0.5 / r.timing.factor_s);
        assert_eq!(
            p.per_frame_vs_basis,
            0.002 / r.prototypes[0].per_frame_best_s
        );
        assert_eq!(
            p.per_frame_vs_cholmod,
            0.008 / r.prototypes[0].per_frame_best_s
        );
        assert_eq!(p.max_rel_diff, Some(0.0));
        assert!(r.table().contains("peer basis: per frame"));
        // A peer that fails is an error that says which run and why.
        std::fs::write(&script, "echo 'no scipy here' >&2; exit 3\n").unwrap();
        let err = run(&BenchOptions {
            case: dir.clone(),
            weights: "convex".into(),
            out: None,
            peer: Some(peer::PeerOptions {
                script,
                python: "sh".into(),
            }),
        })
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("peer (cholmod) failed") && err.contains("no scipy here"),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
