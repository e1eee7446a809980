//! The readers: target meshes (glTF, OBJ) into a welded [`mesh::TargetMesh`] with the
//! input document kept as it is, and motion-capture files (TRC, C3D, CSV) into a
//! [`mocap::MarkerClip`] in the file's own units and axes, and weight takes (Live Link
//! Face CSV) into a [`take::Take`]. Only this layer, the lock
//! files and the writers touch files.

pub mod mesh;
pub mod mocap;
pub mod take;
