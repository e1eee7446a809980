//! Vertex and triangle order for `output.vertex_order: optimized` (meshoptimizer): the
//! triangles in the order its vertex-cache optimizer gives, the vertices numbered in the
//! order those triangles first use them. Both make the index and vertex codecs' streams
//! more predictable, and the GPU fetches fewer vertices twice.
//!
//! Both steps are integer or float additions and comparisons only (no products that a
//! compiler could fuse), so the order is the same on every CPU.

/// The triangles `indices` (of `vertices` vertices) in cache order and renumbered, and the
/// renumbering: old vertex `i` becomes `remap[i]`. Vertices no triangle uses keep their
/// data, numbered after the used ones in their old order.
pub fn plan(indices: &[u32], vertices: usize) -> (Vec<u32>, Vec<u32>) {
    let cache = meshopt::optimize_vertex_cache(indices, vertices);
    let mut remap = vec![u32::MAX; vertices];
    // SAFETY: `remap` holds `vertices` entries and every index is below `vertices`
    // (checked by the caller; meshopt_optimizeVertexCache keeps the indices it was given).
    let used = unsafe {
        meshopt::ffi::meshopt_optimizeVertexFetchRemap(
            remap.as_mut_ptr(),
            cache.as_ptr(),
            cache.len(),
            vertices,
        )
    };
    let unused = remap.iter_mut().filter(|r| **r == u32::MAX);
    for (next, r) in (used as u32..).zip(unused) {
        *r = next;
    }
    let renumbered = cache.iter().map(|&i| remap[i as usize]).collect();
    (renumbered, remap)
}

/// `bytes` of `stride`-byte elements with element `i` moved to `remap[i]`.
pub fn permute(bytes: &[u8], stride: usize, remap: &[u32]) -> Vec<u8> {
    let mut out = vec![0; bytes.len()];
    for (e, &j) in bytes.chunks_exact(stride).zip(remap) {
        let j = j as usize * stride;
        out[j..j + stride].copy_from_slice(e);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4×4 grid of quads, its triangles listed in a scattered order, plus one vertex no
    /// triangle uses.
    fn scattered_grid() -> (Vec<u32>, usize) {
        let n = 5u32;
        let mut tris = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let v = y * n + x;
                tris.push([v, v + 1, v + n]);
                tris.push([v + 1, v + n + 1, v + n]);
            }
        }
        let mut order: Vec<usize> = (0..tris.len()).collect();
        order.sort_by_key(|&t| (t * 7) % tris.len());
        let idx = order.iter().flat_map(|&t| tris[t]).collect();
        (idx, (n * n) as usize + 1)
    }

    #[test]
    fn the_plan_renumbers_every_vertex_once_and_keeps_every_triangle() {
        let (idx, n) = scattered_grid();
        let (new, remap) = plan(&idx, n);
        // A permutation of 0..n; the unused vertex goes last.
        let mut seen = remap.clone();
        seen.sort();
        assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
        assert_eq!(remap[n - 1], n as u32 - 1);
        // Vertices numbered in first use.
        let mut next = 0;
        for &v in &new {
            assert!(v <= next, "{v} used before {next}");
            if v == next {
                next += 1;
            }
        }
        // The same triangles with the same winding, as old vertex numbers.
        let mut inverse = vec![0u32; n];
        for (i, &r) in remap.iter().enumerate() {
            inverse[r as usize] = i as u32;
        }
        let canon = |t: &[u32]| {
            let r = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
        };
        let mut a: Vec<[u32; 3]> = idx.chunks_exact(3).map(canon).collect();
        let mut b: Vec<[u32; 3]> = new
            .chunks_exact(3)
            .map(|t| canon(&t.iter().map(|&v| inverse[v as usize]).collect::<Vec<_>>()))
            .collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
        assert_ne!(idx, new, "a scattered order is changed");
    }

    #[test]
    fn permute_moves_each_element_whole() {
        let bytes: Vec<u8> = (0..12).collect();
        assert_eq!(
            permute(&bytes, 4, &[2, 0, 1]),
            vec![4, 5, 6, 7, 8, 9, 10, 11, 0, 1, 2, 3]
        );
    }
}
