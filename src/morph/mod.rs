//! Solved motion into morph targets: apex frames and keyshape weights fitted through the
//! response basis's Gram matrix, key reduction (`keys`); the compact basis of
//! `targets: basis` (`compact`); a target's displacements held dense or sparse (`deltas`);
//! the welded motion scattered onto every primitive of the input document (`scatter`).

pub mod compact;
pub mod deltas;
pub mod keys;
pub mod scatter;
pub mod take;

pub use keys::*;
