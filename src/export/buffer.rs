//! Appending binary data to a glTF document held as JSON: buffer views and accessors,
//! 4-byte aligned, with min/max where glTF wants them. f64 → f32 happens here only.

use serde_json::{Value, json};

/// glTF `bufferView.target` for vertex attributes.
pub const ARRAY_BUFFER: u32 = 34962;
/// glTF `bufferView.target` for indices.
pub const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// glTF component type FLOAT.
pub const FLOAT: u32 = 5126;
/// glTF component type UNSIGNED_SHORT.
pub const UNSIGNED_SHORT: u32 = 5123;
/// glTF component type UNSIGNED_INT.
pub const UNSIGNED_INT: u32 = 5125;

/// Returns `json[key]` as a mutable array, creating an empty one if absent.
pub fn array_mut<'a>(json: &'a mut Value, key: &str) -> &'a mut Vec<Value> {
    let obj = json
        .as_object_mut()
        .expect("a glTF document is a JSON object");
    let slot = obj
        .entry(key.to_string())
        .or_insert_with(|| Value::Array(Vec::new()));
    if !slot.is_array() {
        *slot = Value::Array(Vec::new());
    }
    slot.as_array_mut().expect("just made an array")
}

/// Writes into one binary buffer (buffer 0 of the document) and its JSON.
pub struct BufferWriter<'a> {
    pub json: &'a mut Value,
    pub bin: &'a mut Vec<u8>,
}

impl BufferWriter<'_> {
    /// Appends `bytes` as a new buffer view of buffer 0; returns its index.
    pub fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        let views = array_mut(self.json, "bufferViews");
        views.push(view);
        views.len() - 1
    }

    fn push_accessor(&mut self, accessor: Value) -> usize {
        let accessors = array_mut(self.json, "accessors");
        accessors.push(accessor);
        accessors.len() - 1
    }

    /// A VEC3 FLOAT accessor with min/max; `target` is the buffer view target.
    pub fn push_vec3(&mut self, data: &[[f32; 3]], target: Option<u32>) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        let (min, max) = min_max(data.iter().map(|v| &v[..]), 3);
        let view = self.push_view(&bytes, target);
        self.push_accessor(json!({
            "bufferView": view, "componentType": FLOAT, "count": data.len(), "type": "VEC3",
            "min": min, "max": max,
        }))
    }

    /// A VEC3 FLOAT accessor for morph-target deltas: sparse (indices + values of the
    /// non-zero elements over an implicit zero base) when that is smaller than dense, and
    /// without any data when every element is zero. min/max are always written.
    pub fn push_delta_vec3(&mut self, data: &[[f32; 3]]) -> usize {
        let (min, max) = min_max(data.iter().map(|v| &v[..]), 3);
        let nonzero: Vec<u32> = (0..data.len() as u32)
            .filter(|&i| data[i as usize] != [0.0; 3])
            .collect();
        if nonzero.is_empty() {
            return self.push_accessor(json!({
                "componentType": FLOAT, "count": data.len(), "type": "VEC3", "min": min, "max": max,
            }));
        }
        let short = data.len() <= u16::MAX as usize + 1;
        let index_size = if short { 2 } else { 4 };
        if nonzero.len() * (index_size + 12) >= data.len() * 12 {
            return self.push_vec3(data, Some(ARRAY_BUFFER));
        }
        let idx_bytes: Vec<u8> = if short {
            nonzero
                .iter()
                .flat_map(|&i| (i as u16).to_le_bytes())
                .collect()
        } else {
            nonzero.iter().flat_map(|&i| i.to_le_bytes()).collect()
        };
        let val_bytes: Vec<u8> = nonzero
            .iter()
            .flat_map(|&i| data[i as usize].iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        // Sparse views must not have a target.
        let iv = self.push_view(&idx_bytes, None);
        let vv = self.push_view(&val_bytes, None);
        self.push_accessor(json!({
            "componentType": FLOAT, "count": data.len(), "type": "VEC3", "min": min, "max": max,
            "sparse": {
                "count": nonzero.len(),
                "indices": { "bufferView": iv, "componentType": if short { UNSIGNED_SHORT } else { UNSIGNED_INT } },
                "values": { "bufferView": vv },
            },
        }))
    }

    /// A VEC2 FLOAT accessor (texture coordinates).
    pub fn push_vec2(&mut self, data: &[[f32; 2]], target: Option<u32>) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        let view = self.push_view(&bytes, target);
        self.push_accessor(json!({
            "bufferView": view, "componentType": FLOAT, "count": data.len(), "type": "VEC2",
        }))
    }

    /// A VEC3 or VEC4 FLOAT accessor for animation outputs (translations, rotations).
    pub fn push_output<const N: usize>(&mut self, data: &[[f32; N]]) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        let view = self.push_view(&bytes, None);
        self.push_accessor(json!({
            "bufferView": view, "componentType": FLOAT, "count": data.len(),
            "type": format!("VEC{N}"),
        }))
    }

    /// A SCALAR FLOAT accessor with min/max (animation times and weights).
    pub fn push_scalars(&mut self, data: &[f32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|c| c.to_le_bytes()).collect();
        let (min, max) = min_max(data.chunks(1), 1);
        let view = self.push_view(&bytes, None);
        self.push_accessor(json!({
            "bufferView": view, "componentType": FLOAT, "count": data.len(), "type": "SCALAR",
            "min": min, "max": max,
        }))
    }

    /// Triangle indices: UNSIGNED_SHORT when every index fits, else UNSIGNED_INT.
    pub fn push_indices(&mut self, indices: &[u32], vertex_count: usize) -> usize {
        let (bytes, ctype): (Vec<u8>, u32) = if vertex_count <= u16::MAX as usize {
            (
                indices
                    .iter()
                    .flat_map(|&i| (i as u16).to_le_bytes())
                    .collect(),
                UNSIGNED_SHORT,
            )
        } else {
            (
                indices.iter().flat_map(|&i| i.to_le_bytes()).collect(),
                UNSIGNED_INT,
            )
        };
        let view = self.push_view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.push_accessor(json!({
            "bufferView": view, "componentType": ctype, "count": indices.len(), "type": "SCALAR",
        }))
    }
}

/// Component-wise min and max of `n`-component items (zeros for an empty list).
fn min_max<'a>(items: impl Iterator<Item = &'a [f32]>, n: usize) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; n];
    let mut hi = vec![f32::NEG_INFINITY; n];
    let mut any = false;
    for it in items {
        any = true;
        for c in 0..n {
            lo[c] = lo[c].min(it[c]);
            hi[c] = hi[c].max(it[c]);
        }
    }
    if !any {
        return (vec![0.0; n], vec![0.0; n]);
    }
    // -0.0 prints as "-0.0"; keep the JSON tidy and deterministic.
    let tidy = |v: Vec<f32>| {
        v.into_iter()
            .map(|x| if x == 0.0 { 0.0 } else { x })
            .collect()
    };
    (tidy(lo), tidy(hi))
}
