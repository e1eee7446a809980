//! Appending binary data to a glTF document held as JSON: buffer views and accessors,
//! 4-byte aligned, with min/max where glTF wants them. f64 → f32 happens here only.

use std::sync::Arc;

use serde_json::{Value, json};

pub use super::bin::Bin;

/// glTF `bufferView.target` for vertex attributes.
pub const ARRAY_BUFFER: u32 = 34962;
/// glTF `bufferView.target` for indices.
pub const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// glTF component type FLOAT.
pub const FLOAT: u32 = 5126;
/// glTF component type BYTE (KHR_mesh_quantization morph deltas).
pub const BYTE: u32 = 5120;
/// glTF component type SHORT (KHR_mesh_quantization morph deltas).
pub const SHORT: u32 = 5122;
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
    pub bin: &'a mut Bin,
}

/// Bytes to place in the buffer: copied, or shared with their maker ([`Bin::push_shared`]).
#[derive(Clone, Copy)]
enum Block<'b> {
    Copy(&'b [u8]),
    Share(&'b Arc<[u8]>),
}

impl Block<'_> {
    fn len(&self) -> usize {
        match self {
            Block::Copy(b) => b.len(),
            Block::Share(b) => b.len(),
        }
    }
}

impl BufferWriter<'_> {
    /// Appends `bytes` as a new buffer view of buffer 0; returns its index.
    pub fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.place(Block::Copy(bytes), target)
    }

    fn place(&mut self, bytes: Block, target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        match bytes {
            Block::Copy(b) => self.bin.extend_from_slice(b),
            Block::Share(b) => self.bin.push_shared(b),
        }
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
        self.push_encoded_delta(&encode_delta_vec3(data))
    }

    /// Places a delta accessor encoded by [`encode_delta_vec3`] (which can run in
    /// parallel, ahead of the writer), its bytes shared, not copied; the same bytes as
    /// [`Self::push_delta_vec3`].
    pub fn push_encoded_delta(&mut self, e: &EncodedDelta) -> usize {
        let mut accessor = json!({
            "componentType": FLOAT, "count": e.count, "type": "VEC3", "min": e.min, "max": e.max,
        });
        match &e.data {
            DeltaData::Zero => self.push_accessor(accessor),
            DeltaData::Dense(bytes) => {
                accessor["bufferView"] = json!(self.place(Block::Share(bytes), Some(ARRAY_BUFFER)));
                self.push_accessor(accessor)
            }
            DeltaData::Sparse { indices, values } => {
                self.push_sparse(accessor, Block::Share(indices), Block::Share(values))
            }
        }
    }

    /// `accessor` made sparse: the elements at `indices` ([`sparse_indices`] of the
    /// accessor's count) hold `values` (packed), the others zero.
    fn push_sparse(&mut self, mut accessor: Value, indices: Block, values: Block) -> usize {
        let short = is_short(accessor["count"].as_u64().unwrap_or(0) as usize);
        let n = indices.len() / if short { 2 } else { 4 };
        // Sparse views must not have a target.
        let iv = self.place(indices, None);
        let vv = self.place(values, None);
        accessor["sparse"] = json!({
            "count": n,
            "indices": { "bufferView": iv, "componentType": if short { UNSIGNED_SHORT } else { UNSIGNED_INT } },
            "values": { "bufferView": vv },
        });
        self.push_accessor(accessor)
    }

    /// A VEC3 accessor of integer-coded morph-target deltas (KHR_mesh_quantization):
    /// BYTE when every code fits in ±127, else SHORT; `normalized` as given. Vertex
    /// elements are padded to 4 bytes (a VEC3 SHORT has a stride of 8, a BYTE one of 4);
    /// sparse values are packed (they are not vertex attributes), and sparse is chosen
    /// when smaller, as for floats. min/max are the stored integers (glTF: `normalized`
    /// has no effect on min/max).
    pub fn push_delta_codes(&mut self, codes: &[[i16; 3]], normalized: bool) -> usize {
        let byte = codes.iter().flatten().all(|&c| (-127..=127).contains(&c));
        let (ctype, size, stride) = if byte { (BYTE, 1, 4) } else { (SHORT, 2, 8) };
        let as_f32: Vec<[f32; 3]> = codes.iter().map(|c| c.map(f32::from)).collect();
        let (min, max) = min_max(as_f32.iter().map(|v| &v[..]), 3);
        let (min, max) = (
            min.iter().map(|&x| x as i32).collect::<Vec<_>>(),
            max.iter().map(|&x| x as i32).collect::<Vec<_>>(),
        );
        let mut accessor = json!({
            "componentType": ctype, "count": codes.len(), "type": "VEC3", "min": min, "max": max,
        });
        if normalized {
            accessor["normalized"] = json!(true);
        }
        let put = |out: &mut Vec<u8>, c: &[i16; 3]| {
            for &x in c {
                if byte {
                    out.push(x as i8 as u8);
                } else {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            }
        };
        let nonzero: Vec<u32> = (0..codes.len() as u32)
            .filter(|&i| codes[i as usize] != [0; 3])
            .collect();
        if nonzero.is_empty() {
            // FLOAT without data, like every all-zero target (see `back_zero_accessors`).
            return self.push_delta_vec3(&vec![[0.0; 3]; codes.len()]);
        }
        let index_size = if is_short(codes.len()) { 2 } else { 4 };
        if nonzero.len() * (index_size + 3 * size) >= codes.len() * stride {
            let mut bytes = Vec::with_capacity(codes.len() * stride);
            for c in codes {
                put(&mut bytes, c);
                bytes.resize(bytes.len() + stride - 3 * size, 0);
            }
            let view = self.push_view(&bytes, Some(ARRAY_BUFFER));
            self.json["bufferViews"][view]["byteStride"] = json!(stride);
            accessor["bufferView"] = json!(view);
            return self.push_accessor(accessor);
        }
        let mut val_bytes = Vec::with_capacity(nonzero.len() * 3 * size);
        for &i in &nonzero {
            put(&mut val_bytes, &codes[i as usize]);
        }
        let indices = sparse_indices(&nonzero, codes.len());
        self.push_sparse(accessor, Block::Copy(&indices), Block::Copy(&val_bytes))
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

/// A VEC3 FLOAT accessor of morph-target deltas, encoded but not yet placed: sparse
/// (indices + values of the non-zero elements over an implicit zero base) when that is
/// smaller than dense, and without any data when every element is zero. min/max are
/// always written.
/// Its bytes are shared: a frames bake holds each frame this way until it is written, and
/// the file's buffer takes the same bytes ([`Bin::push_shared`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EncodedDelta {
    count: usize,
    min: Vec<f32>,
    max: Vec<f32>,
    data: DeltaData,
}

#[derive(Debug, Clone, PartialEq)]
enum DeltaData {
    Zero,
    /// Little-endian f32 xyz per element.
    Dense(Arc<[u8]>),
    /// [`sparse_indices`] of the non-zero elements, and their values as `Dense`.
    Sparse {
        indices: Arc<[u8]>,
        values: Arc<[u8]>,
    },
}

impl EncodedDelta {
    /// The deltas again, bit for bit, except that a `-0.0` element left out of a sparse
    /// accessor comes back as `0.0`.
    pub fn decode(&self) -> Vec<[f32; 3]> {
        let vec3 = |b: &[u8]| {
            let c = |k: usize| f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap());
            [c(0), c(1), c(2)]
        };
        match &self.data {
            DeltaData::Zero => vec![[0.0; 3]; self.count],
            DeltaData::Dense(b) => b.chunks_exact(12).map(vec3).collect(),
            DeltaData::Sparse { indices, values } => {
                let mut out = vec![[0.0; 3]; self.count];
                let at: Vec<usize> = if is_short(self.count) {
                    indices
                        .chunks_exact(2)
                        .map(|i| u16::from_le_bytes([i[0], i[1]]) as usize)
                        .collect()
                } else {
                    indices
                        .chunks_exact(4)
                        .map(|i| u32::from_le_bytes(i.try_into().unwrap()) as usize)
                        .collect()
                };
                for (i, v) in at.into_iter().zip(values.chunks_exact(12)) {
                    out[i] = vec3(v);
                }
                out
            }
        }
    }
}

/// Whether a sparse accessor of `count` elements stores its indices as UNSIGNED_SHORT.
fn is_short(count: usize) -> bool {
    count <= u16::MAX as usize + 1
}

/// The bytes of a sparse accessor's indices (`count` elements): UNSIGNED_SHORT when they
/// fit, else UNSIGNED_INT.
fn sparse_indices(nonzero: &[u32], count: usize) -> Vec<u8> {
    index_bytes(nonzero, is_short(count))
}

/// `indices` as little-endian UNSIGNED_SHORT (`short`, each below 65,536) or UNSIGNED_INT.
pub fn index_bytes(indices: &[u32], short: bool) -> Vec<u8> {
    if short {
        indices
            .iter()
            .flat_map(|&i| (i as u16).to_le_bytes())
            .collect()
    } else {
        indices.iter().flat_map(|&i| i.to_le_bytes()).collect()
    }
}

/// Encodes `data` for [`BufferWriter::push_encoded_delta`].
pub fn encode_delta_vec3(data: &[[f32; 3]]) -> EncodedDelta {
    let count = data.len();
    // Most elements of a morph target are zero: find the others, take min/max over them
    // (`min_max`), and let a zero element, if there is one, count as one.
    let nonzero: Vec<u32> = (0..data.len() as u32)
        .filter(|&i| data[i as usize] != [0.0; 3])
        .collect();
    let (mut min, mut max) = min_max(nonzero.iter().map(|&i| &data[i as usize][..]), 3);
    if nonzero.len() < data.len() {
        min.iter_mut().for_each(|x| *x = x.min(0.0));
        max.iter_mut().for_each(|x| *x = x.max(0.0));
    }
    let index_size = if is_short(data.len()) { 2 } else { 4 };
    let bytes = |items: &mut dyn ExactSizeIterator<Item = &[f32; 3]>| {
        let mut out = vec![0u8; items.len() * 12];
        for (o, v) in out.chunks_exact_mut(12).zip(items) {
            o[0..4].copy_from_slice(&v[0].to_le_bytes());
            o[4..8].copy_from_slice(&v[1].to_le_bytes());
            o[8..12].copy_from_slice(&v[2].to_le_bytes());
        }
        out
    };
    let data = if nonzero.is_empty() {
        DeltaData::Zero
    } else if nonzero.len() * (index_size + 12) >= data.len() * 12 {
        DeltaData::Dense(bytes(&mut data.iter()).into())
    } else {
        let values = bytes(&mut nonzero.iter().map(|&i| &data[i as usize]));
        DeltaData::Sparse {
            indices: sparse_indices(&nonzero, count).into(),
            values: values.into(),
        }
    };
    EncodedDelta {
        count,
        min,
        max,
        data,
    }
}

/// Component-wise min and max of `n`-component items (zeros for an empty list).
pub fn min_max<'a>(items: impl Iterator<Item = &'a [f32]>, n: usize) -> (Vec<f32>, Vec<f32>) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition: min/max over every element, the non-zero ones stored, sparse when
    /// smaller.
    fn plain(data: &[[f32; 3]]) -> (Vec<f32>, Vec<f32>, DeltaData) {
        let (min, max) = min_max(data.iter().map(|v| &v[..]), 3);
        let nonzero: Vec<u32> = (0..data.len() as u32)
            .filter(|&i| data[i as usize] != [0.0; 3])
            .collect();
        let le = |v: &[f32; 3]| v.iter().flat_map(|c| c.to_le_bytes()).collect::<Vec<u8>>();
        let index_size = if data.len() <= 65536 { 2 } else { 4 };
        let d = if nonzero.is_empty() {
            DeltaData::Zero
        } else if nonzero.len() * (index_size + 12) >= data.len() * 12 {
            DeltaData::Dense(data.iter().flat_map(le).collect())
        } else {
            let values = nonzero
                .iter()
                .flat_map(|&i| le(&data[i as usize]))
                .collect();
            let indices = nonzero
                .iter()
                .flat_map(|&i| {
                    if index_size == 2 {
                        (i as u16).to_le_bytes().to_vec()
                    } else {
                        i.to_le_bytes().to_vec()
                    }
                })
                .collect();
            DeltaData::Sparse { indices, values }
        };
        (min, max, d)
    }

    #[test]
    fn one_pass_encoding_is_the_definition() {
        let mut sparse = vec![[0.0f32; 3]; 50];
        sparse[3] = [1.5, -2.0, 0.25];
        sparse[40] = [-0.0, 3.0, -7.5];
        sparse[41] = [0.5, -0.0, 0.0];
        let dense: Vec<[f32; 3]> = (0..20)
            .map(|i| [i as f32 + 1.0, -(i as f32) - 0.5, 0.125 * i as f32 + 2.0])
            .collect();
        let negative = vec![[-1.0f32, -2.0, -3.0]; 4];
        // Zeros beside positive deltas: the min is 0, not the smallest stored delta.
        let positive = [[0.0f32; 3], [1.0, 2.0, 3.0], [0.0; 3]];
        // Past 65536 elements the sparse indices are UNSIGNED_INT.
        let mut wide = vec![[0.0f32; 3]; 70_000];
        wide[5] = [1.0, 2.0, 3.0];
        wide[69_999] = [-4.0, 0.5, 0.0];
        let cases: [&[[f32; 3]]; 7] = [
            &[],
            &[[0.0; 3]; 7],
            &sparse,
            &dense,
            &negative,
            &positive,
            &wide,
        ];
        for data in cases {
            let e = encode_delta_vec3(data);
            let (min, max, d) = plain(data);
            assert_eq!(e.count, data.len());
            assert_eq!((&e.min, &e.max), (&min, &max), "{data:?}");
            assert_eq!(e.data, d, "{data:?}");
            let back = e.decode();
            assert_eq!(back.len(), data.len());
            for (b, x) in back.iter().zip(data) {
                let bits = |v: &[f32; 3]| v.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
                assert_eq!(bits(b), bits(x), "{data:?}");
            }
        }
        assert!(matches!(
            encode_delta_vec3(&sparse).data,
            DeltaData::Sparse { .. }
        ));
        assert!(matches!(
            encode_delta_vec3(&dense).data,
            DeltaData::Dense(_)
        ));
        assert!(
            matches!(encode_delta_vec3(&wide).data, DeltaData::Sparse { ref indices, .. } if indices.len() == 8)
        );
        // All negative: the max is negative, not the 0 of an absent zero element.
        assert_eq!(encode_delta_vec3(&negative).max, vec![-1.0, -2.0, -3.0]);
        assert_eq!(encode_delta_vec3(&positive).min, vec![0.0, 0.0, 0.0]);
    }
}
