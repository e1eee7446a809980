//! A morph target's displacement of every welded vertex, as the bake holds it: dense, or
//! only the vertices it moves.
//!
//! A compact-basis target moves a tenth of a face (the rest is zeroed within the error
//! budget, [`crate::morph::compact`]); held densely, the 108 targets of the 200k-vertex bake case
//! were 523 MB of f64, most of it zeros. Keyshapes stay dense; a frames bake holds each frame
//! as written instead ([`crate::morph::scatter::Written`]). Whoever needs
//! every vertex (NORMAL deltas, the scatter to primitives) asks for [`Deltas::dense`] one
//! target at a time.

use std::borrow::Cow;

use crate::core::geom::V3;

/// Displacements (solve space, metres) of `len` welded vertices.
#[derive(Debug, Clone, PartialEq)]
pub enum Deltas {
    Dense(Vec<V3>),
    /// Vertex `index[k]` moves by `value[k]` (ascending, no repeats); the others stay.
    Sparse {
        len: usize,
        index: Vec<u32>,
        value: Vec<V3>,
    },
}

impl Deltas {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        match self {
            Deltas::Dense(d) => d.len(),
            Deltas::Sparse { len, .. } => *len,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The stored displacements (every vertex's when dense; the moved ones' when sparse).
    pub fn stored(&self) -> &[V3] {
        match self {
            Deltas::Dense(d) => d,
            Deltas::Sparse { value, .. } => value,
        }
    }

    /// Every vertex's displacement (borrowed when dense).
    pub fn dense(&self) -> Cow<'_, [V3]> {
        match self {
            Deltas::Dense(d) => Cow::Borrowed(d),
            Deltas::Sparse { len, index, value } => Cow::Owned(scatter(*len, index, value)),
        }
    }

    /// Every vertex's displacement, by value.
    pub fn into_dense(self) -> Vec<V3> {
        match self {
            Deltas::Dense(d) => d,
            Deltas::Sparse { len, index, value } => scatter(len, &index, &value),
        }
    }
}

/// `len` vertices, `index[k]` moved by `value[k]`, the others at zero.
fn scatter(len: usize, index: &[u32], value: &[V3]) -> Vec<V3> {
    let mut out = vec![[0.0; 3]; len];
    for (&i, &v) in index.iter().zip(value) {
        out[i as usize] = v;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_and_dense_give_the_same_vertices() {
        let dense = vec![[0.0; 3], [1.0, 2.0, 3.0], [0.0; 3], [0.0, -4.0, 0.0]];
        let sparse = Deltas::Sparse {
            len: 4,
            index: vec![1, 3],
            value: vec![[1.0, 2.0, 3.0], [0.0, -4.0, 0.0]],
        };
        assert_eq!(sparse.len(), 4);
        assert_eq!(&*sparse.dense(), &dense[..]);
        assert_eq!(sparse.stored().len(), 2);
        assert_eq!(sparse.clone().into_dense(), dense);
        let d = Deltas::Dense(dense.clone());
        assert!(matches!(d.dense(), Cow::Borrowed(_)));
        assert_eq!(d.stored().len(), 4);
        assert_eq!(d.into_dense(), dense);
        let empty = Deltas::Sparse {
            len: 0,
            index: vec![],
            value: vec![],
        };
        assert!(empty.is_empty() && empty.dense().is_empty());
    }
}
