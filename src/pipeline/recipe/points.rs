//! A YAML file of named 3D points: a source's neutral marker positions when there is no
//! mocap file (`facebake markers fit --source points.yaml`).
//!
//! ```yaml
//! units: cm        # mm, cm or m (default m)
//! up_axis: y       # y (default) or z
//! points:
//!   NoseHead: [0.1, -0.2, 12.9]
//!   Mouth_Lend: [3.2, -3.5, 10.0]
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::UpAxis;
use crate::core::error::Result;
use crate::io::mocap::Units;

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsFile {
    #[serde(default)]
    pub units: Option<Units>,
    #[serde(default)]
    pub up_axis: Option<UpAxis>,
    pub points: BTreeMap<String, [f64; 3]>,
}

/// Parses a points file; `path` is for error messages.
pub fn parse(text: &str, path: &Path) -> Result<PointsFile> {
    super::from_yaml(text, path)
}
