//! The solver's promises, on small generated meshes.

use facebake::solve::laplacian::WeightScheme;
use facebake::solve::rbf::{self, RbfKernel};
use facebake::solve::{Constraint, Deformer, UnconstrainedPolicy};

use crate::util::{self, V3, grid, max_abs_diff, noise};

const SCHEMES: [WeightScheme; 3] = [
    WeightScheme::Convex,
    WeightScheme::Cotangent,
    WeightScheme::Uniform,
];

fn vertex_constraints(vertices: &[u32], weight: f64) -> Vec<Constraint> {
    vertices
        .iter()
        .map(|&v| Constraint {
            stencil: vec![(v, 1.0)],
            weight,
        })
        .collect()
}

/// A 20 × 16 grid, 0.2 m wide, with markers scattered over it (one on a triangle).
fn setup() -> (Vec<V3>, Vec<[u32; 3]>, Vec<Constraint>) {
    let (p, t) = grid(20, 16, 0.2);
    let mut c = vertex_constraints(&[0, 19, 300, 319, 150, 95, 204, 67], 1.0);
    c.push(Constraint {
        stencil: vec![(t[100][0], 0.2), (t[100][1], 0.5), (t[100][2], 0.3)],
        weight: 1.0,
    });
    (p, t, c)
}

fn displacements(m: usize, seed: u64) -> Vec<V3> {
    let n = noise(seed, 3 * m);
    (0..m)
        .map(|k| [0.01 * n[3 * k], 0.01 * n[3 * k + 1], 0.01 * n[3 * k + 2]])
        .collect()
}

#[test]
fn zero_displacement_gives_the_rest_mesh_for_every_scheme() {
    let (p, t, c) = setup();
    for s in SCHEMES {
        let d = Deformer::new(&p, &t, s, &c, UnconstrainedPolicy::Fail).unwrap();
        let zero = vec![[0.0; 3]; c.len()];
        assert!(
            d.solve_frame(&zero).iter().all(|u| *u == [0.0; 3]),
            "{s:?} direct"
        );
        assert!(
            d.response_basis()
                .apply(&zero)
                .iter()
                .all(|u| *u == [0.0; 3]),
            "{s:?} basis"
        );
    }
    let centres: Vec<V3> = [0usize, 19, 300, 319, 150, 95]
        .iter()
        .map(|&v| p[v])
        .collect();
    let b = rbf::response_basis(&p, &centres, RbfKernel::Multiquadric).unwrap();
    assert!(
        b.apply(&[[0.0; 3]; 6]).iter().all(|u| *u == [0.0; 3]),
        "rbf"
    );
}

#[test]
fn direct_and_basis_paths_agree_to_a_nanometre() {
    let (p, t, c) = setup();
    for s in SCHEMES {
        let d = Deformer::new(&p, &t, s, &c, UnconstrainedPolicy::Fail).unwrap();
        let basis = d.response_basis();
        for seed in 0..3 {
            let disp = displacements(c.len(), seed);
            let direct = d.solve_frame(&disp);
            let fast = basis.apply(&disp);
            let diff = max_abs_diff(&direct, &fast);
            assert!(diff < 1e-9, "{s:?}: paths differ by {diff:e} m");
            assert!(direct.iter().flatten().all(|x| x.is_finite()));
        }
    }
}

/// Residual at the constrained points for constraint weight `w`.
fn residual(w: f64, scheme: WeightScheme) -> f64 {
    let (p, t, mut c) = setup();
    for k in &mut c {
        k.weight = w;
    }
    let d = Deformer::new(&p, &t, scheme, &c, UnconstrainedPolicy::Fail).unwrap();
    let disp = displacements(c.len(), 7);
    let u = d.solve_frame(&disp);
    c.iter()
        .zip(&disp)
        .map(|(k, goal)| {
            let got = k.stencil.iter().fold([0.0; 3], |acc, &(v, b)| {
                [
                    acc[0] + b * u[v as usize][0],
                    acc[1] + b * u[v as usize][1],
                    acc[2] + b * u[v as usize][2],
                ]
            });
            ((got[0] - goal[0]).powi(2) + (got[1] - goal[1]).powi(2) + (got[2] - goal[2]).powi(2))
                .sqrt()
        })
        .fold(0.0, f64::max)
}

#[test]
fn constraint_residual_falls_as_one_over_weight_squared() {
    // Soft constraints: the residual r(w) = O(1/w²). With displacements of ~1 cm, it
    // must shrink monotonically, by ~100x per 10x of weight once w is large.
    for s in SCHEMES {
        let r: Vec<f64> = [0.3, 1.0, 3.0, 10.0, 100.0]
            .iter()
            .map(|&w| residual(w, s))
            .collect();
        for k in 1..r.len() {
            assert!(r[k] < r[k - 1], "{s:?}: residual not decreasing: {r:?}");
        }
        let ratio = r[3] / r[4];
        assert!(
            (50.0..=150.0).contains(&ratio),
            "{s:?}: r(10)/r(100) = {ratio} (expected ~100): {r:?}"
        );
        assert!(r[4] < 1e-5, "{s:?}: w = 100 leaves {} m", r[4]);
    }
}

#[test]
fn unconstrained_piece_is_held_at_rest_or_rejected() {
    let (mut p, mut t) = grid(10, 10, 0.1);
    let (p2, t2) = grid(6, 6, 0.05);
    let off = p.len() as u32;
    p.extend(p2.iter().map(|q| [q[0] + 0.5, q[1], q[2]]));
    t.extend(t2.iter().map(|tri| tri.map(|v| v + off)));
    let c = vertex_constraints(&[0, 9, 90, 99, 45], 1.0);
    let d = Deformer::new(&p, &t, WeightScheme::Convex, &c, UnconstrainedPolicy::Rest).unwrap();
    assert_eq!(d.stats.held_vertices, 36);
    assert_eq!(d.stats.held_pieces, 1);
    let u = d.solve_frame(&displacements(5, 1));
    assert!(u.iter().flatten().all(|x| x.is_finite()));
    assert!(u[off as usize..].iter().all(|x| *x == [0.0; 3]));
    assert!(u[..off as usize].iter().any(|x| *x != [0.0; 3]));
    let err = Deformer::new(&p, &t, WeightScheme::Convex, &c, UnconstrainedPolicy::Fail)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("36 vertices") && err.contains("no marker"),
        "{err}"
    );
}

#[test]
fn rbf_interpolates_the_markers_exactly() {
    let (p, _) = grid(20, 16, 0.2);
    let ids = [0usize, 19, 300, 319, 150, 95, 204, 67];
    let centres: Vec<V3> = ids.iter().map(|&v| p[v]).collect();
    for kernel in [
        RbfKernel::Multiquadric,
        RbfKernel::Cubic,
        RbfKernel::ThinPlate,
        RbfKernel::Linear,
    ] {
        let b = rbf::response_basis(&p, &centres, kernel).unwrap();
        let disp = displacements(ids.len(), 3);
        let u = b.apply(&disp);
        for (k, &v) in ids.iter().enumerate() {
            let e = (0..3)
                .map(|c| (u[v][c] - disp[k][c]).abs())
                .fold(0.0, f64::max);
            assert!(e < 1e-12, "{kernel:?}: marker {k} off by {e:e} m");
        }
    }
    let err = rbf::response_basis(&p, &[p[0], p[0], p[5], p[300]], RbfKernel::Cubic).unwrap_err();
    assert!(err.to_string().contains("coincide"));
}

#[test]
fn cotangent_weights_go_negative_on_obtuse_triangles_and_are_counted() {
    // A strongly sheared grid: every cell's triangles have a ~127-degree angle.
    let (mut p, t) = grid(12, 12, 0.1);
    for q in &mut p {
        q[0] += 1.3 * q[1];
        q[2] = 0.0;
    }
    let mut c = vertex_constraints(&[0, 11, 132, 143, 66], 1.0);
    c.truncate(5);
    let result = Deformer::new(
        &p,
        &t,
        WeightScheme::Cotangent,
        &c,
        UnconstrainedPolicy::Fail,
    );
    match result {
        Ok(d) => {
            let s = &d.stats.weights;
            assert!(
                s.obtuse_triangles > 0 && s.negative_edge_weights > 0 && s.min_weight < 0.0,
                "{s:?}"
            );
        }
        Err(e) => assert!(e.to_string().contains("non-positive"), "{e}"),
    }
    // Mean-value weights on the same mesh stay positive.
    let d = Deformer::new(&p, &t, WeightScheme::Convex, &c, UnconstrainedPolicy::Fail).unwrap();
    assert!(d.stats.weights.min_weight > 0.0 && d.stats.weights.obtuse_triangles > 0);
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let (p, t, c) = setup();
    let d = Deformer::new(&p, &t, WeightScheme::Convex, &c, UnconstrainedPolicy::Fail).unwrap();
    let b = d.response_basis();
    let frames: Vec<Vec<V3>> = (0..300).map(|f| displacements(c.len(), f)).collect();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| b.apply_frames(&frames))
    };
    let one = run(1);
    let three = run(3);
    assert!(one == three, "frames differ between 1 and 3 threads");
    assert_eq!(one.len(), 300);
    assert_eq!(one[17], b.apply(&frames[17]));
}

#[test]
fn laplacian_of_rest_shape_is_reproduced() {
    // Rigid translation of every marker by the same vector moves the whole mesh by it
    // (L·1 = 0): a basic sanity check of the assembled system and the basis.
    let (p, t, c) = setup();
    for s in SCHEMES {
        let d = Deformer::new(&p, &t, s, &c, UnconstrainedPolicy::Fail).unwrap();
        let shift = vec![[0.01, -0.02, 0.005]; c.len()];
        let u = d.response_basis().apply(&shift);
        let e = u
            .iter()
            .map(|x| {
                ((x[0] - 0.01).abs())
                    .max((x[1] + 0.02).abs())
                    .max((x[2] - 0.005).abs())
            })
            .fold(0.0, f64::max);
        assert!(e < 1e-12, "{s:?}: translation reproduced to {e:e} m");
    }
    let _ = util::root();
}

#[test]
fn each_response_column_is_its_own_solve_bit_for_bit() {
    // The basis solves its columns in groups side by side; a column's bytes must not
    // depend on which group (or how many columns) it is solved with.
    let (p, t, c) = setup();
    for s in SCHEMES {
        let d = Deformer::new(&p, &t, s, &c, UnconstrainedPolicy::Fail).unwrap();
        let basis = d.response_basis();
        for k in 0..c.len() {
            let mut unit = vec![[0.0; 3]; c.len()];
            unit[k] = [1.0, 0.0, 0.0];
            let u = d.solve_frame(&unit);
            for (i, ui) in u.iter().enumerate() {
                assert_eq!(ui[0], basis.get(i, k), "{s:?}: column {k}, vertex {i}");
            }
        }
    }
}
