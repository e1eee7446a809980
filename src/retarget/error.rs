//! What can stop a capture from being brought onto a target: the alignment of its neutral
//! markers, and the per-region (FAPU) normalization. The pipeline wraps them with the clip
//! ([`crate::core::error::Error::Clean`]).

use crate::core::geom::FitError;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AlignError {
    #[error("aligning the neutral markers to the target: {0}")]
    Fit(#[source] FitError),
    #[error("the neutral markers all coincide")]
    Coincident,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FapuError {
    #[error(
        "`normalize: fapu` needs the landmark markers {}; missing: {}",
        landmarks.join(", "),
        missing.join(", ")
    )]
    MissingLandmarks {
        landmarks: Vec<String>,
        missing: Vec<String>,
    },
    #[error("the eye and mouth landmarks coincide: no face frame")]
    NoFaceFrame,
    #[error("FAPU {label} is zero on the {on} (landmarks coincide along the face's axes)")]
    ZeroFapu {
        label: &'static str,
        on: &'static str,
    },
}
