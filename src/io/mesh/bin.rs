//! A glTF binary buffer held as pieces: bytes written into it, and large blocks shared
//! with whoever made them (a frames bake's held frames, already in their file encoding)
//! instead of copied. The file is written piece by piece, so a buffer is never held twice.

use std::borrow::Cow;
use std::ops::Range;
use std::sync::Arc;

/// Shared blocks shorter than this are copied: a piece per small accessor would cost more
/// in bookkeeping than the copy.
const SHARE_FROM: usize = 4096;

/// The bytes of one glTF buffer, in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Bin {
    pieces: Vec<Piece>,
    len: usize,
}

#[derive(Debug, Clone, PartialEq)]
enum Piece {
    Own(Vec<u8>),
    Shared(Arc<[u8]>),
}

impl Piece {
    fn bytes(&self) -> &[u8] {
        match self {
            Piece::Own(v) => v,
            Piece::Shared(s) => s,
        }
    }
}

impl Bin {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The last piece, when it is ours to grow; a new one otherwise.
    fn tail(&mut self) -> &mut Vec<u8> {
        if !matches!(self.pieces.last(), Some(Piece::Own(_))) {
            self.pieces.push(Piece::Own(Vec::new()));
        }
        match self.pieces.last_mut() {
            Some(Piece::Own(v)) => v,
            _ => unreachable!("just pushed"),
        }
    }

    pub fn push(&mut self, byte: u8) {
        self.tail().push(byte);
        self.len += 1;
    }

    pub fn extend_from_slice(&mut self, bytes: &[u8]) {
        self.tail().extend_from_slice(bytes);
        self.len += bytes.len();
    }

    /// Appends `bytes` without copying them (unless they are short).
    pub fn push_shared(&mut self, bytes: &Arc<[u8]>) {
        if bytes.len() < SHARE_FROM {
            self.extend_from_slice(bytes);
            return;
        }
        self.len += bytes.len();
        self.pieces.push(Piece::Shared(Arc::clone(bytes)));
    }

    /// Appends every piece of `other` (shared ones stay shared).
    pub fn append(&mut self, other: &Bin) {
        for p in &other.pieces {
            match p {
                Piece::Own(v) => self.extend_from_slice(v),
                Piece::Shared(s) => self.push_shared(s),
            }
        }
    }

    /// The pieces in order; together they are the buffer.
    pub fn pieces(&self) -> impl Iterator<Item = &[u8]> {
        self.pieces
            .iter()
            .map(Piece::bytes)
            .filter(|p| !p.is_empty())
    }

    /// The buffer in one slice: borrowed when it is one piece, copied otherwise.
    pub fn contiguous(&self) -> Cow<'_, [u8]> {
        let mut pieces = self.pieces();
        match (pieces.next(), pieces.next()) {
            (None, _) => Cow::Borrowed(&[]),
            (Some(p), None) => Cow::Borrowed(p),
            _ => Cow::Owned(self.to_vec()),
        }
    }

    pub fn to_vec(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.len);
        self.pieces().for_each(|p| out.extend_from_slice(p));
        out
    }

    /// Bytes `range` to write into: `None` unless they lie within one piece written here
    /// (shared pieces are not ours to change).
    pub fn get_mut(&mut self, range: Range<usize>) -> Option<&mut [u8]> {
        let mut at = 0;
        for p in &mut self.pieces {
            let n = p.bytes().len();
            if at <= range.start && range.end <= at + n {
                return match p {
                    Piece::Own(v) => v.get_mut(range.start - at..range.end - at),
                    Piece::Shared(_) => None,
                };
            }
            at += n;
        }
        None
    }
}

impl From<Vec<u8>> for Bin {
    fn from(bytes: Vec<u8>) -> Self {
        Self {
            len: bytes.len(),
            pieces: vec![Piece::Own(bytes)],
        }
    }
}

impl From<&[u8]> for Bin {
    fn from(bytes: &[u8]) -> Self {
        Self::from(bytes.to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Bin, Vec<u8>) {
        let big: Arc<[u8]> = (0..SHARE_FROM + 7).map(|i| (i % 251) as u8).collect();
        let small: Arc<[u8]> = vec![9u8; 5].into();
        let mut bin = Bin::new();
        bin.extend_from_slice(&[1, 2, 3]);
        bin.push_shared(&big);
        bin.push(4);
        bin.push_shared(&small);
        bin.push_shared(&big);
        let mut flat = vec![1, 2, 3];
        flat.extend_from_slice(&big);
        flat.push(4);
        flat.extend_from_slice(&small);
        flat.extend_from_slice(&big);
        (bin, flat)
    }

    #[test]
    fn pieces_read_as_the_bytes_written() {
        let (bin, flat) = sample();
        assert_eq!(bin.len(), flat.len());
        assert_eq!(bin.to_vec(), flat);
        assert_eq!(bin.contiguous().as_ref(), &flat[..]);
        // The two large blocks are shared, not copied: four pieces.
        assert_eq!(bin.pieces().count(), 4);
        let mut both = Bin::from(vec![7u8]);
        both.append(&bin);
        assert_eq!(both.to_vec()[1..], flat[..]);
    }

    #[test]
    fn only_bytes_written_here_can_change() {
        let (mut bin, _) = sample();
        bin.get_mut(1..3).unwrap().copy_from_slice(&[8, 8]);
        assert_eq!(bin.to_vec()[..3], [1, 8, 8]);
        assert!(bin.get_mut(3..5).is_none(), "a shared block");
        assert!(bin.get_mut(2..4).is_none(), "across two pieces");
    }
}
