//! Wavefront OBJ reader: `v`, `vt`, `vn` and `f` (polygons fan-triangulated, 1-based or
//! negative indices, `v`, `v/vt`, `v//vn`, `v/vt/vn`). Everything else (`o`, `g`, `s`,
//! `usemtl`, `mtllib`, comments) is ignored.

use crate::core::geom::V3;

/// One triangle corner: indices into `positions`, `uvs` and `normals` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Corner {
    pub v: u32,
    pub vt: Option<u32>,
    pub vn: Option<u32>,
}

/// The parsed contents of an OBJ file, in file units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjData {
    pub positions: Vec<V3>,
    pub uvs: Vec<[f64; 2]>,
    pub normals: Vec<V3>,
    /// Triangles, three corners each, in file order (polygons fanned from their first corner).
    pub triangles: Vec<[Corner; 3]>,
}

/// A parse failure at a 1-based line.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjError {
    pub line: usize,
    pub message: String,
}

pub fn parse(text: &str) -> Result<ObjData, ObjError> {
    let mut out = ObjData::default();
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let err = |message: String| ObjError {
            line: line_no,
            message,
        };
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_whitespace();
        let Some(tag) = it.next() else { continue };
        match tag {
            "v" | "vn" => {
                let vals = parse_floats(&mut it, 3).map_err(err)?;
                let p = [vals[0], vals[1], vals[2]];
                if tag == "v" {
                    out.positions.push(p)
                } else {
                    out.normals.push(p)
                }
            }
            "vt" => {
                let vals = parse_floats(&mut it, 2).map_err(err)?;
                out.uvs.push([vals[0], vals[1]]);
            }
            "f" => {
                let mut corners = Vec::new();
                for tok in it {
                    corners.push(parse_corner(tok, &out).map_err(err)?);
                }
                if corners.len() < 3 {
                    return Err(err(format!(
                        "face with {} corners (at least 3 needed)",
                        corners.len()
                    )));
                }
                for q in 1..corners.len() - 1 {
                    out.triangles.push([corners[0], corners[q], corners[q + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

fn parse_floats<'a>(it: &mut impl Iterator<Item = &'a str>, n: usize) -> Result<Vec<f64>, String> {
    let mut vals = Vec::with_capacity(n);
    for tok in it.by_ref().take(n) {
        let x: f64 = tok
            .parse()
            .map_err(|_| format!("`{tok}` is not a number"))?;
        if !x.is_finite() {
            return Err(format!("`{tok}` is not a finite number"));
        }
        vals.push(x);
    }
    if vals.len() < n {
        return Err(format!("expected {n} numbers, found {}", vals.len()));
    }
    Ok(vals)
}

fn parse_corner(tok: &str, data: &ObjData) -> Result<Corner, String> {
    let mut parts = tok.split('/');
    let resolve = |s: &str, len: usize, what: &str| -> Result<u32, String> {
        let k: i64 = s
            .parse()
            .map_err(|_| format!("bad {what} index `{s}` in `{tok}`"))?;
        let idx = if k > 0 { k - 1 } else { len as i64 + k };
        if k == 0 || idx < 0 || idx >= len as i64 {
            return Err(format!(
                "{what} index {k} out of range (1..={len}) in `{tok}`"
            ));
        }
        Ok(idx as u32)
    };
    let v = resolve(parts.next().unwrap_or(""), data.positions.len(), "vertex")?;
    let vt = match parts.next() {
        Some(s) if !s.is_empty() => Some(resolve(s, data.uvs.len(), "uv")?),
        _ => None,
    };
    let vn = match parts.next() {
        Some(s) if !s.is_empty() => Some(resolve(s, data.normals.len(), "normal")?),
        _ => None,
    };
    Ok(Corner { v, vt, vn })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_quads_and_negative_indices() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 -1/1\n";
        let obj = parse(text).unwrap();
        assert_eq!(obj.positions.len(), 4);
        assert_eq!(obj.triangles.len(), 2);
        assert_eq!(obj.triangles[1][2].v, 3);
        assert_eq!(obj.triangles[0][0].vt, Some(0));
    }

    #[test]
    fn reports_the_line_of_a_bad_index() {
        let err = parse("v 0 0 0\nv 1 0 0\n\nf 1 2 7\n").unwrap_err();
        assert_eq!(err.line, 4);
        assert!(err.message.contains("out of range"), "{}", err.message);
    }
}
