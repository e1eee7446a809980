//! `facebake bench --case DIR --peer SCRIPT`: runs the Python peer (`shared/peers/
//! laplacian_peer.py`) on the very same case in the same run, after facebake's own
//! measurements, once with CHOLMOD (a sparse solve per frame) and once with its response
//! basis (CHOLMOD, then a dense product per frame), and puts its timings beside ours with
//! the ratios. The basis run also writes its solution, which is compared with ours.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::core::error::{Error, Result};

/// How to run the peer.
#[derive(Debug, Clone)]
pub struct PeerOptions {
    /// `laplacian_peer.py`.
    pub script: PathBuf,
    /// The Python with its dependencies (`shared/peers/setup.sh` makes /tmp/peer-venv).
    pub python: PathBuf,
}

/// One run of the peer, from its `--timing` JSON.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PeerRun {
    pub solver: String,
    /// Ordering, symbolic and numeric factorization (`t_factor`; for `basis` it includes
    /// the n × (m + 3) solves that make the basis).
    pub factor_s: f64,
    /// All frames in one block (`per_frame_batched`).
    pub per_frame_batched_s: f64,
    /// 32-frame blocks (`per_frame_chunked`).
    pub per_frame_chunked_s: f64,
    /// One frame at a time (`per_frame_seq_mean`, capped by `--seq-budget`).
    pub per_frame_seq_s: f64,
    /// The best of the three: what a user of this path gets.
    pub per_frame_best_s: f64,
    /// Other processes' load during the peer's setup (its `setup_cpu.foreign_cores`).
    pub foreign_cores: Option<f64>,
    /// The peer process, wall clock (Python start-up and its pre-warming included).
    pub wall_s: f64,
}

/// The peer beside facebake.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PeerComparison {
    pub cholmod: PeerRun,
    pub basis: PeerRun,
    /// CHOLMOD's factorization over ours (> 1: ours is faster).
    pub factor_ratio: f64,
    /// CHOLMOD's one-frame-at-a-time solve over our per-frame product.
    pub per_frame_vs_cholmod: f64,
    /// The peer's best response-basis frame over ours.
    pub per_frame_vs_basis: f64,
    /// max |ours − peer| / max |peer| over every frame and vertex (the peer's basis run);
    /// none when the solutions were too large to hold twice (over 2 GiB each).
    pub max_rel_diff: Option<f64>,
}

/// What of ours is compared.
pub struct Ours<'a> {
    pub factor_s: f64,
    pub per_frame_s: f64,
    /// V0 + U, (F, n, 3) in OBJ vertex order.
    pub positions: &'a [f64],
}

/// Runs both peer solvers on `case` and compares.
pub fn compare(
    peer: &PeerOptions,
    case: &Path,
    weights: &str,
    ours: &Ours<'_>,
) -> Result<PeerComparison> {
    let tmp = std::env::temp_dir().join(format!("facebake-peer-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    let weights = if weights.starts_with("cot") {
        "cotan"
    } else {
        weights
    };
    let keep = ours.positions.len() * 8 <= 2 << 30;
    let result = (|| {
        let cholmod = run_one(peer, case, weights, "cholmod", &tmp, None)?;
        let out = tmp.join("basis.npy");
        let basis = run_one(peer, case, weights, "basis", &tmp, keep.then_some(&out))?;
        let max_rel_diff = if keep {
            let a = super::npy::read(&out)?;
            if a.data.len() != ours.positions.len() {
                return Err(Error::Usage(format!(
                    "the peer's solution has {} values, ours {}",
                    a.data.len(),
                    ours.positions.len()
                )));
            }
            let scale = a.data.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let diff = a
                .data
                .iter()
                .zip(ours.positions)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            Some(diff / scale.max(f64::MIN_POSITIVE))
        } else {
            None
        };
        Ok(PeerComparison {
            factor_ratio: cholmod.factor_s / ours.factor_s,
            per_frame_vs_cholmod: cholmod.per_frame_seq_s / ours.per_frame_s,
            per_frame_vs_basis: basis.per_frame_best_s / ours.per_frame_s,
            cholmod,
            basis,
            max_rel_diff,
        })
    })();
    let _ = std::fs::remove_dir_all(&tmp);
    result
}

fn run_one(
    peer: &PeerOptions,
    case: &Path,
    weights: &str,
    solver: &str,
    tmp: &Path,
    out: Option<&PathBuf>,
) -> Result<PeerRun> {
    let timing = tmp.join(format!("{solver}.json"));
    let mut cmd = Command::new(&peer.python);
    cmd.arg(&peer.script)
        .arg("--mesh")
        .arg(case.join("mesh.obj"))
        .arg("--constraints")
        .arg(case.join("constraints.json"))
        .arg("--frames")
        .arg(case.join("frames.npy"))
        .args([
            "--weights",
            weights,
            "--solver",
            solver,
            "--seq-budget",
            "10",
        ])
        .arg("--timing")
        .arg(&timing);
    if let Some(o) = out {
        cmd.arg("--out").arg(o);
    }
    let t0 = std::time::Instant::now();
    let done = cmd.output().map_err(|e| {
        Error::Usage(format!(
            "could not run the peer `{} {}`: {e}",
            peer.python.display(),
            peer.script.display()
        ))
    })?;
    let wall_s = t0.elapsed().as_secs_f64();
    if !done.status.success() {
        let err = String::from_utf8_lossy(&done.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        return Err(Error::Usage(format!(
            "the peer ({solver}) failed ({}): {}",
            done.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        )));
    }
    let text = std::fs::read_to_string(&timing).map_err(|e| Error::io(&timing, e))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::Usage(format!("{}: {e}", timing.display())))?;
    let t = &v["timing"];
    let num = |k: &str| -> Result<f64> {
        t[k].as_f64().ok_or_else(|| {
            Error::Usage(format!(
                "the peer's timing JSON has no number `timing.{k}` ({})",
                timing.display()
            ))
        })
    };
    let (batched, chunked, seq) = (
        num("per_frame_batched")?,
        num("per_frame_chunked")?,
        num("per_frame_seq_mean")?,
    );
    Ok(PeerRun {
        solver: solver.into(),
        factor_s: num("t_factor")?,
        per_frame_batched_s: batched,
        per_frame_chunked_s: chunked,
        per_frame_seq_s: seq,
        per_frame_best_s: batched.min(chunked).min(seq),
        foreign_cores: t["setup_cpu"]["foreign_cores"].as_f64(),
        wall_s,
    })
}
