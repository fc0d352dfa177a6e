//! Taubin λ|μ smoothing: a shrinking Laplacian step then an inflating one, repeated, which
//! removes the staircase of a voxel surface without shrinking it.

use morphoseg_mesh::Mesh;
use rayon::prelude::*;

/// Taubin's pass-band parameters (MeshLab's defaults): λ = 0.5, μ = −0.53.
pub const LAMBDA: f64 = 0.5;
/// See [`LAMBDA`].
pub const MU: f64 = -0.53;

/// `passes` λ|μ steps with the uniform (umbrella) Laplacian, in place. Vertices without a
/// neighbour stay where they are. Deterministic for any thread count.
pub fn taubin(mesh: &mut Mesh, passes: u32) {
    if passes == 0 || mesh.positions.is_empty() {
        return;
    }
    let (offsets, neighbours) = vertex_neighbours(mesh);
    let mut next = mesh.positions.clone();
    for _ in 0..passes {
        for factor in [LAMBDA, MU] {
            let current = &mesh.positions;
            next.par_iter_mut()
                .with_min_len(4096)
                .enumerate()
                .for_each(|(v, out)| {
                    let ring = &neighbours[offsets[v] as usize..offsets[v + 1] as usize];
                    let p = current[v];
                    if ring.is_empty() {
                        *out = p;
                        return;
                    }
                    let mut mean = [0.0; 3];
                    for &w in ring {
                        let q = current[w as usize];
                        for i in 0..3 {
                            mean[i] += q[i];
                        }
                    }
                    let n = ring.len() as f64;
                    *out = std::array::from_fn(|i| p[i] + factor * (mean[i] / n - p[i]));
                });
            std::mem::swap(&mut mesh.positions, &mut next);
        }
    }
}

/// The distinct neighbours of every vertex (CSR, ascending).
fn vertex_neighbours(mesh: &Mesh) -> (Vec<u32>, Vec<u32>) {
    let n = mesh.positions.len();
    let mut counts = vec![0u32; n + 1];
    for f in &mesh.faces {
        for &v in f {
            counts[v as usize + 1] += 2;
        }
    }
    for v in 0..n {
        counts[v + 1] += counts[v];
    }
    let mut cursor = counts.clone();
    let mut all = vec![0u32; counts[n] as usize];
    for f in &mesh.faces {
        for k in 0..3 {
            let v = f[k] as usize;
            all[cursor[v] as usize] = f[(k + 1) % 3];
            all[cursor[v] as usize + 1] = f[(k + 2) % 3];
            cursor[v] += 2;
        }
    }
    let mut offsets = Vec::with_capacity(n + 1);
    let mut neighbours = Vec::with_capacity(all.len() / 2);
    offsets.push(0);
    for v in 0..n {
        let ring = &mut all[counts[v] as usize..counts[v + 1] as usize];
        ring.sort_unstable();
        let mut last = u32::MAX;
        for &w in ring.iter() {
            if w != last {
                neighbours.push(w);
                last = w;
            }
        }
        offsets.push(neighbours.len() as u32);
    }
    (offsets, neighbours)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manifold::component_volumes;
    use morphoseg_test_support::shapes;

    #[test]
    fn taubin_smooths_noise_without_shrinking() {
        let mut sphere = shapes::icosphere(4);
        let clean: f64 = component_volumes(&sphere).iter().sum();
        for (v, p) in sphere.positions.iter_mut().enumerate() {
            let bump = 1.0 + 0.03 * ((v * 7919 % 13) as f64 / 13.0 - 0.5);
            *p = p.map(|c| c * bump);
        }
        let roughness = |m: &Mesh| -> f64 {
            m.positions
                .iter()
                .map(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs())
                .sum::<f64>()
        };
        let before = roughness(&sphere);
        taubin(&mut sphere, 10);
        assert!(roughness(&sphere) < 0.5 * before);
        let volume: f64 = component_volumes(&sphere).iter().sum();
        assert!((volume / clean - 1.0).abs() < 0.02, "{volume} vs {clean}");
    }
}
