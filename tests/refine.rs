//! The refinements on top of the plain Laplacian solve (src/solve/deform.rs, and
//! `Deformer::refine_rotations`): what each promises, on a small curved sheet.

use facebake::core::geom;
use facebake::solve::UnconstrainedPolicy;
use facebake::solve::deform::{self, LaplacianSetup};
use facebake::solve::laplacian::WeightScheme;
use facebake::solve::rbf::{self, RbfKernel};

use crate::util::{V3, grid, note};

/// A 21 × 21 grid, 0.2 m wide, bent into a paraboloid cap (so the Laplacian coordinates
/// are not zero), with 13 markers on vertices spread over it.
fn cap() -> (Vec<V3>, Vec<[u32; 3]>, Vec<u32>) {
    let (mut p, t) = grid(21, 21, 0.2);
    for q in &mut p {
        let (x, y) = (q[0] - 0.1, q[1] - 0.1);
        q[2] = 4.0 * (x * x + y * y);
    }
    let markers = vec![0, 10, 20, 210, 220, 430, 440, 420, 115, 125, 305, 325, 52];
    (p, t, markers)
}

fn setup(rbf_prior: f64) -> LaplacianSetup {
    LaplacianSetup {
        weights: WeightScheme::Convex,
        constraint_weight: 5.0,
        anchor_beyond: 0.0,
        anchor_weight: 1.0,
        rbf_prior,
        rbf_kernel: RbfKernel::Multiquadric,
        tension: 0.0,
        far_pull: 0.0,
        far_pull_beyond: 1.0,
        lip_pull: 0.0,
        lip_line_tension: 1.0,
        incompressible: 0.0,
        fast_math: false,
    }
}

/// The deformer of mesh `(p, t)` with one unit-weight marker on each vertex of `m`.
fn build_on(p: &[V3], t: &[[u32; 3]], m: &[u32], setup: &LaplacianSetup) -> deform::Built {
    let stencils: Vec<Vec<(u32, f64)>> = m.iter().map(|&v| vec![(v, 1.0)]).collect();
    let points: Vec<V3> = m.iter().map(|&v| p[v as usize]).collect();
    deform::build(
        p,
        t,
        &stencils,
        &vec![1.0; m.len()],
        &points,
        &[],
        setup,
        UnconstrainedPolicy::Fail,
    )
    .unwrap()
}

fn build(rbf_prior: f64) -> (deform::Built, Vec<V3>, Vec<[u32; 3]>, Vec<u32>) {
    let (p, t, m) = cap();
    let b = build_on(&p, &t, &m, &setup(rbf_prior));
    (b, p, t, m)
}

fn rms(a: &[V3], b: &[V3]) -> f64 {
    (a.iter()
        .zip(b)
        .map(|(x, y)| geom::dist(*x, *y).powi(2))
        .sum::<f64>()
        / a.len() as f64)
        .sqrt()
}

#[test]
fn zero_motion_stays_at_rest_with_every_refinement() {
    for prior in [0.0, 0.3, 10.0] {
        let (b, _, _, m) = build(prior);
        let zero = vec![[0.0; 3]; m.len()];
        let u = b.basis.apply(&zero);
        assert!(u.iter().all(|x| *x == [0.0; 3]), "prior {prior}: basis");
        for it in [1, 3] {
            let r = b.deformer.refine_rotations(&u, it);
            assert!(
                r.iter().all(|x| *x == [0.0; 3]),
                "prior {prior}: {it} rotations"
            );
        }
    }
}

#[test]
fn a_rigid_rotation_is_reproduced_better_with_the_rotation_aware_step() {
    let (b, p, _, m) = build(0.0);
    // 30° about the y axis through the cap's centre.
    let (s, c) = 30f64.to_radians().sin_cos();
    let rot = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]];
    let centre = [0.1, 0.1, 0.0];
    let truth: Vec<V3> = p
        .iter()
        .map(|&q| {
            let r = geom::sub(q, centre);
            geom::sub(geom::add(geom::mat_vec(&rot, r), centre), q)
        })
        .collect();
    let d: Vec<V3> = m.iter().map(|&v| truth[v as usize]).collect();
    let plain = b.basis.apply(&d);
    let e0 = rms(&plain, &truth);
    let e1 = rms(&b.deformer.refine_rotations(&plain, 1), &truth);
    let e3 = rms(&b.deformer.refine_rotations(&plain, 3), &truth);
    note(&format!(
        "rigid 30°: RMS error plain {:.3} mm, 1 rotation step {:.3} mm, 3 steps {:.3} mm",
        e0 * 1e3,
        e1 * 1e3,
        e3 * 1e3
    ));
    assert!(
        e0 > 1e-4,
        "the plain solve should not be exact here ({e0:e})"
    );
    // Measured: 7.83 mm plain, 7.14 after one step, 5.67 after three. Each step only
    // turns the one-ring coordinates by the rotation the previous solve shows, so a large
    // rotation is recovered over several steps (ARAP-style convergence), not in one.
    assert!(e1 < 0.95 * e0, "one step: {e1:e} against plain {e0:e}");
    assert!(
        e3 < 0.8 * e0 && e3 < e1,
        "three steps: {e3:e} against one {e1:e}"
    );
}

#[test]
fn the_rbf_prior_moves_the_solve_toward_the_rbf_clone() {
    let (_, p, _, m) = build(0.0);
    let points: Vec<V3> = m.iter().map(|&v| p[v as usize]).collect();
    let rb = rbf::response_basis(&p, &points, RbfKernel::Multiquadric).unwrap();
    // A smooth, non-affine field.
    let field = |q: V3| {
        [
            0.01 * (20.0 * q[0]).sin(),
            0.005 * q[1],
            0.01 * (15.0 * q[1]).cos(),
        ]
    };
    let d: Vec<V3> = m.iter().map(|&v| field(p[v as usize])).collect();
    let target = rb.apply(&d);
    let mut last = f64::INFINITY;
    for prior in [0.0, 1.0, 30.0, 1e4] {
        let (b, ..) = build(prior);
        let dist = rms(&b.basis.apply(&d), &target);
        assert!(dist < last, "prior {prior}: {dist:e} not below {last:e}");
        last = dist;
    }
    // β = 1e4 is λ ≈ 250 here: the RBF term dominates.
    assert!(last < 1e-5, "β 1e4 still {last:e} m from the rbf clone");
}

#[test]
fn prior_lambda_and_tension_mu_follow_the_mesh_resolution() {
    let (p, t, m) = cap();
    let points: Vec<V3> = m.iter().map(|&v| p[v as usize]).collect();
    let h = deform::mean_edge_length(&p, &t);
    let s = facebake::retarget::median_spacing(&points);
    let l = deform::prior_lambda(&p, &t, &points, 0.3);
    assert!((l - 0.3 * (h / s).powi(2)).abs() < 1e-15);
    assert_eq!(deform::prior_lambda(&p, &t, &points, 0.0), 0.0);
    // The tension's μ scales the same way (a membrane sum against a bending sum).
    let mu = deform::tension_mu(&p, &t, &points, 0.2);
    assert!((mu - 0.2 * (h / s).powi(2)).abs() < 1e-15);
    assert_eq!(deform::tension_mu(&p, &t, &points, 0.0), 0.0);
}

/// A flat 21 × 21 grid, 0.2 m wide, with 9 markers in its middle third only: the outer
/// ring of the sheet lies past every marker, as the border of a face does.
fn sheet_with_central_markers(tension: f64) -> (deform::Built, Vec<V3>, Vec<u32>) {
    sheet_with(LaplacianSetup {
        tension,
        ..setup(0.0)
    })
}

/// [`sheet_with_central_markers`] with any setup.
fn sheet_with(setup: LaplacianSetup) -> (deform::Built, Vec<V3>, Vec<u32>) {
    let (p, t) = grid(21, 21, 0.2);
    let m: Vec<u32> = [7u32, 10, 13]
        .iter()
        .flat_map(|&r| [7u32, 10, 13].map(|c| r * 21 + c))
        .collect();
    let b = build_on(&p, &t, &m, &setup);
    (b, p, m)
}

#[test]
fn tension_keeps_a_translation_exact() {
    // Neither the bending nor the membrane energy sees a constant displacement.
    for gamma in [0.0, 0.2, 5.0] {
        let (b, p, m) = sheet_with_central_markers(gamma);
        let t = [0.003, -0.002, 0.005];
        let u = b.basis.apply(&vec![t; m.len()]);
        let worst = u.iter().map(|&x| geom::dist(x, t)).fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "tension {gamma}: {worst:e} m off a translation"
        );
        assert_eq!(u.len(), p.len());
    }
}

#[test]
fn tension_levels_the_motion_off_past_the_last_marker() {
    // A ramp over the markers (z = 0.2 x, x about the sheet's centre): without tension the
    // bending energy carries the slope on past the markers to the sheet's edge; each
    // step up in tension must flatten it there, and the markers must still be met.
    let ramp = |q: V3| [0.0, 0.0, 0.2 * (q[0] - 0.1)];
    let mut last = f64::INFINITY;
    let mut edge_at = Vec::new();
    for gamma in [0.0, 0.2, 1.0, 5.0] {
        let (b, p, m) = sheet_with_central_markers(gamma);
        let d: Vec<V3> = m.iter().map(|&v| ramp(p[v as usize])).collect();
        let u = b.basis.apply(&d);
        // The right-hand edge column (x = 0.2), 7 grid steps past the last marker column.
        let edge = (0..21).map(|r| u[r * 21 + 20][2]).fold(0.0, f64::max);
        let miss = m
            .iter()
            .zip(&d)
            .map(|(&v, want)| geom::dist(u[v as usize], *want))
            .fold(0.0, f64::max);
        assert!(
            edge < last,
            "tension {gamma}: edge {edge:e} not below {last:e}"
        );
        assert!(
            edge > 0.0,
            "tension {gamma}: the edge must still follow the ramp's sign"
        );
        assert!(
            miss < 0.05 * 0.006,
            "tension {gamma}: markers missed by {miss:e} m"
        );
        last = edge;
        edge_at.push(edge);
    }
    note(&format!(
        "ramp past the markers: edge z {:.2} / {:.2} / {:.2} / {:.2} mm at tension 0 / 0.2 / 1 / 5 (the ramp's own value there: 20 mm; at the last marker: 6 mm)",
        edge_at[0] * 1e3,
        edge_at[1] * 1e3,
        edge_at[2] * 1e3,
        edge_at[3] * 1e3
    ));
}

#[test]
fn the_far_pull_holds_back_only_what_lies_past_its_radius() {
    // All 9 markers move by one translation. Without the pull the whole sheet follows
    // exactly; with it the vertices more than 1.2 marker spacings (3.6 grid steps, 0.036 m:
    // no grid distance lies within 0.5 mm of it) from every marker are pulled toward rest, the more the larger κ, while the markers
    // are still met and the middle of the sheet still follows.
    let t = [0.0, 0.0, 0.006];
    let mut last = f64::INFINITY;
    let mut far_rms = Vec::new();
    for kappa in [0.0, 0.4, 4.0] {
        let (b, p, m) = sheet_with(LaplacianSetup {
            far_pull: kappa,
            far_pull_beyond: 1.2,
            ..setup(0.0)
        });
        let points: Vec<V3> = m.iter().map(|&v| p[v as usize]).collect();
        let beyond: Vec<usize> = (0..p.len())
            .filter(|&i| points.iter().all(|&k| geom::dist(p[i], k) > 0.036))
            .collect();
        assert_eq!(b.far_pulled, if kappa > 0.0 { beyond.len() } else { 0 });
        let u = b.basis.apply(&vec![t; m.len()]);
        let rms =
            (beyond.iter().map(|&i| u[i][2] * u[i][2]).sum::<f64>() / beyond.len() as f64).sqrt();
        // On the centre row, 4 grid steps past the first marker column: just past the radius.
        let past = u[10 * 21 + 3][2];
        let centre = u[10 * 21 + 10][2];
        let miss = m
            .iter()
            .map(|&v| geom::dist(u[v as usize], t))
            .fold(0.0, f64::max);
        if kappa == 0.0 {
            assert!((rms - t[2]).abs() < 1e-9, "no pull: far RMS {rms:e}");
        } else {
            assert!(rms < last, "κ {kappa}: far RMS {rms:e} not below {last:e}");
            assert!(
                past > 0.0 && past < t[2],
                "κ {kappa}: just past the radius {past:e}: the pull is soft, not an anchor"
            );
        }
        assert!(
            (centre - t[2]).abs() < 0.02 * t[2],
            "κ {kappa}: centre {centre:e}"
        );
        assert!(
            miss < 0.05 * t[2],
            "κ {kappa}: markers missed by {miss:e} m"
        );
        last = rms;
        far_rms.push(rms);
    }
    note(&format!(
        "far pull on a translated sheet: RMS z past the radius {:.2} / {:.2} / {:.2} mm at kappa 0 / 0.4 / 4 (the markers: 6 mm)",
        far_rms[0] * 1e3,
        far_rms[1] * 1e3,
        far_rms[2] * 1e3
    ));
}

#[test]
fn squeezed_skin_past_the_markers_bulges_out_and_stretched_skin_sinks() {
    // The sheet's middle markers move toward its centre (or away from it): past them the
    // sheet is squeezed (stretched) along itself. With the incompressible skin it then
    // moves out along its normal (in), against the plain solve.
    let (b, p, m) = sheet_with(LaplacianSetup {
        tension: 0.2,
        incompressible: 0.05,
        ..setup(0.0)
    });
    assert!(
        b.deformer.incompressible_rows() > 0,
        "the outer ring has rows"
    );
    let (_, t) = grid(21, 21, 0.2);
    let n = geom::area_normal(t[0].map(|i| p[i as usize]));
    let up = n[2].signum();
    let centre = [0.1, 0.1, 0.0];
    let far: Vec<usize> = (0..p.len())
        .filter(|&i| {
            let (x, y) = ((i % 21) as i32, (i / 21) as i32);
            x <= 1 || x >= 19 || y <= 1 || y >= 19
        })
        .collect();
    let mut lifts = Vec::new();
    for squeeze in [0.1, -0.1] {
        let d: Vec<V3> = m
            .iter()
            .map(|&v| geom::scale(geom::sub(p[v as usize], centre), -squeeze))
            .collect();
        let u0 = b.basis.apply(&d);
        let u = b.deformer.refine_incompressible(&u0);
        let lift = far.iter().map(|&i| (u[i][2] - u0[i][2]) * up).sum::<f64>() / far.len() as f64;
        lifts.push(lift);
    }
    note(&format!(
        "incompressible sheet: far ring lifts {:.3e} m squeezed, {:.3e} m stretched",
        lifts[0], lifts[1]
    ));
    assert!(lifts[0] > 1e-5 && lifts[1] < -1e-5, "{lifts:?}");
    // Linear in the motion: the stretch is the squeeze's mirror image.
    assert!(
        (lifts[0] + lifts[1]).abs() < 1e-9 * lifts[0].abs().max(1.0),
        "{lifts:?}"
    );
}

/// Refines `shapes` (the first of them no motion) all together and one by one with 0–2
/// rotation steps: the same within 1e-10 relative, and the refinement did something.
fn refined_together_as_one_by_one(b: &deform::Built, shapes: &[Vec<V3>], label: &str) {
    for it in [0, 1, 2] {
        let together = b.deformer.refine_all(shapes.to_vec(), it);
        assert_eq!(together.len(), shapes.len());
        assert!(
            together[0].iter().all(|x| *x == [0.0; 3]),
            "{label}: no motion stays"
        );
        let mut worst = 0.0f64;
        for (u, t) in shapes.iter().zip(&together) {
            let alone = b.deformer.refine(u, it);
            let moved = rms(&alone, u);
            worst = worst.max(rms(&alone, t) / moved.max(1e-300));
            if moved > 0.0 {
                assert!(rms(t, u) > 0.5 * moved, "{label}");
            }
        }
        assert!(
            worst < 1e-10,
            "{label}, {it} steps: worst relative difference {worst:e}"
        );
    }
}

#[test]
fn shapes_refined_together_are_refined_as_one_by_one() {
    // 40 shapes each: more than one batch on any mesh of this size (32 a batch), the last
    // one short.
    // The cap turned by 0°, 1.5°, 3°, …: the rotation step.
    let (b, p, _, m) = build(0.3);
    let centre = [0.1, 0.1, 0.0];
    let turns: Vec<Vec<V3>> = (0..40)
        .map(|k| {
            if k == 0 {
                return vec![[0.0; 3]; p.len()];
            }
            let (s, c) = (k as f64 * 1.5).to_radians().sin_cos();
            let rot = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]];
            let d: Vec<V3> = m
                .iter()
                .map(|&v| {
                    let r = geom::sub(p[v as usize], centre);
                    geom::sub(geom::add(geom::mat_vec(&rot, r), centre), p[v as usize])
                })
                .collect();
            b.basis.apply(&d)
        })
        .collect();
    refined_together_as_one_by_one(&b, &turns, "turned cap");
    // A sheet squeezed and stretched by its middle markers: the incompressible skin (and
    // the rotation step after it).
    let (b, p, m) = sheet_with(LaplacianSetup {
        tension: 0.2,
        incompressible: 0.05,
        ..setup(0.0)
    });
    assert!(b.deformer.incompressible_rows() > 0);
    let squeezes: Vec<Vec<V3>> = (0..40)
        .map(|k| {
            let squeeze = 0.005 * k as f64 * if k % 2 == 0 { 1.0 } else { -1.0 };
            let d: Vec<V3> = m
                .iter()
                .map(|&v| geom::scale(geom::sub(p[v as usize], centre), -squeeze))
                .collect();
            b.basis.apply(&d)
        })
        .collect();
    refined_together_as_one_by_one(&b, &squeezes, "squeezed sheet");
}

#[test]
fn shapes_solved_per_frame_without_a_basis_match_the_basis() {
    // The same clone, with and without the RBF prior and the far pull: `U = B d` from the
    // response basis against `build_per_shape`'s batched solves (and the RBF clone against
    // its per-frame interpolation), to rounding.
    let (p, t, m) = cap();
    let stencils: Vec<Vec<(u32, f64)>> = m.iter().map(|&v| vec![(v, 1.0)]).collect();
    let points: Vec<V3> = m.iter().map(|&v| p[v as usize]).collect();
    let frames: Vec<Vec<V3>> = (0..3)
        .map(|f| {
            points
                .iter()
                .map(|q| {
                    [
                        0.01 * (f as f64 + 1.0) * q[1],
                        0.003 * q[0],
                        -0.002 * f as f64,
                    ]
                })
                .collect()
        })
        .collect();
    for (prior, far_pull) in [(0.0, 0.0), (0.2, 0.4)] {
        let s = LaplacianSetup {
            far_pull,
            ..setup(prior)
        };
        let b = build_on(&p, &t, &m, &s);
        let per = deform::build_per_shape(
            &p,
            &t,
            &stencils,
            &vec![1.0; m.len()],
            &points,
            &[],
            &s,
            UnconstrainedPolicy::Fail,
        )
        .unwrap();
        let solved = per.solve(&p, &points, &frames).unwrap();
        for (f, d) in frames.iter().enumerate() {
            let u = b.basis.apply(d);
            let scale = u.iter().map(|x| geom::norm(*x)).fold(0.0, f64::max);
            assert!(
                rms(&u, &solved[f]) < 1e-9 * scale,
                "prior {prior}, frame {f}: {}",
                rms(&u, &solved[f])
            );
        }
    }
    let r = rbf::response_basis(&p, &points, RbfKernel::Multiquadric).unwrap();
    let per = rbf::interpolate_frames(&p, &points, RbfKernel::Multiquadric, &frames).unwrap();
    for (f, d) in frames.iter().enumerate() {
        assert!(rms(&r.apply(d), &per[f]) < 1e-12, "rbf frame {f}");
    }
}

#[test]
fn fast_math_refines_to_the_fixed_order_shapes_within_rounding() {
    // `solve.fast_math`: the refinements' solves on faer's kernels, the right-hand sides
    // already in the factor's order (faer's own permutation left out): the same shapes to
    // rounding, for a batch of several shapes.
    let make = |fast_math| {
        sheet_with(LaplacianSetup {
            tension: 0.2,
            incompressible: 0.05,
            fast_math,
            ..setup(0.0)
        })
    };
    let ((fixed, p, m), (fast, _, _)) = (make(false), make(true));
    let centre = [0.1, 0.1, 0.0];
    let shapes: Vec<Vec<V3>> = (1..8)
        .map(|k| {
            let squeeze = 0.01 * k as f64 * if k % 2 == 0 { 1.0 } else { -1.0 };
            let d: Vec<V3> = m
                .iter()
                .map(|&v| geom::scale(geom::sub(p[v as usize], centre), -squeeze))
                .collect();
            fixed.basis.apply(&d)
        })
        .collect();
    let want = fixed.deformer.refine_all(shapes.clone(), 1);
    let got = fast.deformer.refine_all(shapes.clone(), 1);
    for ((w, g), u) in want.iter().zip(&got).zip(&shapes) {
        let moved = rms(w, u);
        assert!(moved > 0.0);
        assert!(rms(w, g) < 1e-10 * moved, "{:e} of {moved:e}", rms(w, g));
    }
}
