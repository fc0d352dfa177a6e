//! glTF 2.0 binary (`.glb`) output, what Blender, three.js and web viewers read: one mesh whose
//! primitives are the regions, each with its own material colour and per-vertex normals.
//!
//! A region's primitive has its own vertices (a vertex on a boundary is written once per region
//! that uses it), so each region shades smoothly and keeps its colour up to its border. Every
//! primitive's `extras` names its region (`region`, −1 for unassigned faces) and face count;
//! the scene's `extras.morphoseg.regions` is the label table (id, colour as sRGB bytes, faces).
//! Positions and normals are single precision, as glTF has them.

use std::io::Write;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{cross, normalize, sub};
use serde_json::json;

use crate::FaceLabels;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Whether a file's first bytes are a binary glTF's.
#[must_use]
pub fn looks_like_glb(bytes: &[u8]) -> bool {
    bytes.starts_with(GLB_MAGIC)
}

/// One region's faces, in mesh order.
struct Region {
    label: u32,
    faces: Vec<u32>,
}

/// The faces grouped by label, regions in ascending label order (unassigned last); one region
/// of every face without labels.
fn regions(faces: usize, labels: Option<&[u32]>) -> Vec<Region> {
    let Some(labels) = labels else {
        return vec![Region {
            label: 0,
            faces: (0..faces as u32).collect(),
        }];
    };
    let mut by_label: std::collections::BTreeMap<u32, Vec<u32>> = std::collections::BTreeMap::new();
    for (f, &label) in labels.iter().enumerate() {
        by_label.entry(label).or_default().push(f as u32);
    }
    by_label
        .into_iter()
        .map(|(label, faces)| Region { label, faces })
        .collect()
}

/// sRGB byte to the linear value glTF's `baseColorFactor` holds.
fn linear(c: u8) -> f64 {
    let s = f64::from(c) / 255.0;
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// Where one region's arrays lie in the binary chunk, with what its accessors state.
struct Placed {
    positions: usize,
    normals: usize,
    indices: usize,
    vertices: usize,
    index_count: usize,
    lo: [f32; 3],
    hi: [f32; 3],
}

/// Appends a region's positions, normals (area-weighted over its own faces) and indices to
/// `bin`. `stamp` and `local` (one entry per mesh vertex) number its vertices; `tag` differs
/// from every earlier region's, so no reset is needed (O(F) over all regions).
fn append_region(
    bin: &mut Vec<u8>,
    mesh: &Mesh,
    faces: &[u32],
    tag: u32,
    stamp: &mut [u32],
    local: &mut [u32],
) -> Placed {
    let mut used: Vec<u32> = Vec::new();
    let mut indices: Vec<u32> = Vec::with_capacity(faces.len() * 3);
    for &f in faces {
        for v in mesh.faces[f as usize] {
            let v = v as usize;
            if stamp[v] != tag {
                stamp[v] = tag;
                local[v] = used.len() as u32;
                used.push(v as u32);
            }
            indices.push(local[v]);
        }
    }
    let mut normals = vec![[0.0f64; 3]; used.len()];
    for (t, &f) in faces.iter().enumerate() {
        let [a, b, c] = mesh.triangle(f as usize);
        let n = cross(sub(b, a), sub(c, a));
        for &i in &indices[3 * t..3 * t + 3] {
            let s = &mut normals[i as usize];
            *s = [s[0] + n[0], s[1] + n[1], s[2] + n[2]];
        }
    }
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let positions = bin.len();
    for &v in &used {
        let p = mesh.positions[v as usize].map(|c| c as f32);
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
            bin.extend_from_slice(&p[k].to_le_bytes());
        }
    }
    let normals_at = bin.len();
    for n in &normals {
        let n = normalize(*n);
        // A vertex of degenerate faces only: any unit normal will do.
        let n = if n == [0.0; 3] { [0.0, 0.0, 1.0] } else { n };
        for c in n {
            bin.extend_from_slice(&(c as f32).to_le_bytes());
        }
    }
    let indices_at = bin.len();
    for i in &indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    Placed {
        positions,
        normals: normals_at,
        indices: indices_at,
        vertices: used.len(),
        index_count: indices.len(),
        lo,
        hi,
    }
}

/// Writes `mesh` as a binary glTF, one primitive per label of `labels` (one in all without).
pub fn write(
    w: &mut dyn Write,
    mesh: &Mesh,
    labels: Option<FaceLabels<'_>>,
    generator: &str,
) -> std::io::Result<()> {
    let regions = regions(mesh.faces.len(), labels.map(|l| l.labels));
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut materials) = (Vec::new(), Vec::new(), Vec::new());
    let (mut primitives, mut table) = (Vec::new(), Vec::new());
    let mut stamp = vec![u32::MAX; mesh.positions.len()];
    let mut local = vec![0u32; mesh.positions.len()];
    for (r, region) in regions.iter().enumerate() {
        let placed = append_region(
            &mut bin,
            mesh,
            &region.faces,
            r as u32,
            &mut stamp,
            &mut local,
        );
        let (v, a) = (views.len(), accessors.len());
        let count = placed.vertices;
        views.push(json!({"buffer": 0, "byteOffset": placed.positions, "byteLength": 12 * count, "target": ARRAY_BUFFER}));
        views.push(json!({"buffer": 0, "byteOffset": placed.normals, "byteLength": 12 * count, "target": ARRAY_BUFFER}));
        views.push(json!({"buffer": 0, "byteOffset": placed.indices, "byteLength": 4 * placed.index_count, "target": ELEMENT_ARRAY_BUFFER}));
        accessors.push(json!({"bufferView": v, "componentType": FLOAT, "count": count, "type": "VEC3", "min": placed.lo, "max": placed.hi}));
        accessors.push(
            json!({"bufferView": v + 1, "componentType": FLOAT, "count": count, "type": "VEC3"}),
        );
        accessors.push(json!({"bufferView": v + 2, "componentType": UNSIGNED_INT, "count": placed.index_count, "type": "SCALAR"}));
        let id: i64 = if region.label == u32::MAX {
            -1
        } else {
            i64::from(region.label)
        };
        let colour = labels.map_or([200, 200, 200], |l| (l.colour)(region.label));
        let name = match (labels, id) {
            (None, _) => "mesh".to_owned(),
            (Some(_), -1) => "unassigned".to_owned(),
            (Some(_), id) => format!("region {id}"),
        };
        materials.push(json!({
            "name": name,
            "pbrMetallicRoughness": {
                "baseColorFactor": [linear(colour[0]), linear(colour[1]), linear(colour[2]), 1.0],
                "metallicFactor": 0.0,
                "roughnessFactor": 0.8,
            },
            "doubleSided": true,
        }));
        primitives.push(json!({
            "attributes": {"POSITION": a, "NORMAL": a + 1},
            "indices": a + 2,
            "material": r,
            "mode": 4,
            "extras": {"region": id, "faces": region.faces.len()},
        }));
        table.push(json!({"id": id, "colour": colour, "faces": region.faces.len()}));
    }
    let document = json!({
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0,
        "scenes": [{"nodes": [0], "extras": {"morphoseg": {"regions": table}}}],
        "nodes": [{"mesh": 0, "name": "morphoseg regions"}],
        "meshes": [{"primitives": primitives, "name": "regions"}],
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    let text = serde_json::to_vec(&document).map_err(std::io::Error::other)?;
    write_container(w, text, bin)
}

/// The GLB container: header, the JSON chunk (padded with spaces), the binary chunk (with
/// zeros), each to four bytes.
fn write_container(w: &mut dyn Write, mut text: Vec<u8>, mut bin: Vec<u8>) -> std::io::Result<()> {
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let length = |n: usize| {
        u32::try_from(n).map_err(|_| {
            std::io::Error::other(format!(
                "{n} bytes: past the 4 GiB a binary glTF can hold (write .ply instead)"
            ))
        })
    };
    let mut header = Vec::with_capacity(28);
    header.extend_from_slice(GLB_MAGIC);
    header.extend_from_slice(&2u32.to_le_bytes());
    header.extend_from_slice(&length(total)?.to_le_bytes());
    header.extend_from_slice(&length(text.len())?.to_le_bytes());
    header.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    w.write_all(&header)?;
    w.write_all(&text)?;
    w.write_all(&length(bin.len())?.to_le_bytes())?;
    w.write_all(&CHUNK_BIN.to_le_bytes())?;
    w.write_all(&bin)?;
    Ok(())
}
