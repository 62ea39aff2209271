//! CPU geometry an upload derives from a primitive: triangle-list indices from any
//! triangle topology, and tangents where a normal-mapped material needs them and the file
//! has none.

use glam::{Vec2, Vec3, Vec4};
use puppetry_gltf::{Primitive, Topology};

/// Triangle-list indices of a primitive, or `None` for points and lines (not drawn).
pub(super) fn triangle_indices(p: &Primitive) -> Option<Vec<u32>> {
    let n = p.positions.len() as u32;
    let src: Vec<u32> = p.indices.clone().unwrap_or_else(|| (0..n).collect());
    match p.topology {
        Topology::Triangles => Some(src[..src.len() / 3 * 3].to_vec()),
        Topology::TriangleStrip => Some(
            (0..src.len().saturating_sub(2))
                .flat_map(|i| {
                    if i % 2 == 0 {
                        [src[i], src[i + 1], src[i + 2]]
                    } else {
                        [src[i + 1], src[i], src[i + 2]]
                    }
                })
                .collect(),
        ),
        Topology::TriangleFan => Some(
            (1..src.len().saturating_sub(1))
                .flat_map(|i| [src[0], src[i], src[i + 1]])
                .collect(),
        ),
        Topology::Points | Topology::Lines | Topology::LineLoop | Topology::LineStrip => None,
    }
}

/// Per-vertex tangents from positions, normals and UVs (Lengyel's method: accumulate
/// each triangle's UV-aligned tangent frame, then Gram–Schmidt against the normal).
#[must_use]
pub fn generate_tangents(
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: &[Vec2],
    triangles: &[u32],
) -> Vec<Vec4> {
    let n = positions.len();
    let mut tan = vec![Vec3::ZERO; n];
    let mut bit = vec![Vec3::ZERO; n];
    for t in triangles.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        if a >= n || b >= n || c >= n {
            continue;
        }
        let e1 = positions[b] - positions[a];
        let e2 = positions[c] - positions[a];
        let d1 = uvs[b] - uvs[a];
        let d2 = uvs[c] - uvs[a];
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-20 {
            continue;
        }
        let r = 1.0 / det;
        let sdir = (e1 * d2.y - e2 * d1.y) * r;
        let tdir = (e2 * d1.x - e1 * d2.x) * r;
        for &v in &[a, b, c] {
            tan[v] += sdir;
            bit[v] += tdir;
        }
    }
    (0..n)
        .map(|v| {
            let nrm = normals[v];
            let t = (tan[v] - nrm * nrm.dot(tan[v])).normalize_or_zero();
            let t = if t == Vec3::ZERO {
                nrm.any_orthonormal_vector()
            } else {
                t
            };
            // glTF's V axis points down the image while a normal map's green points up it,
            // so the bitangent (n × t · w) must run against increasing V.
            let w = if nrm.cross(t).dot(bit[v]) > 0.0 {
                -1.0
            } else {
                1.0
            };
            t.extend(w)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_triangulate() {
        let mut p = Primitive {
            topology: Topology::TriangleStrip,
            positions: vec![Vec3::ZERO; 5],
            normals: None,
            tangents: None,
            uvs: [None, None],
            colors: None,
            influences: None,
            indices: None,
            material: None,
            targets: vec![],
        };
        assert_eq!(
            triangle_indices(&p).unwrap(),
            vec![0, 1, 2, 2, 1, 3, 2, 3, 4]
        );
        p.topology = Topology::TriangleFan;
        assert_eq!(
            triangle_indices(&p).unwrap(),
            vec![0, 1, 2, 0, 2, 3, 0, 3, 4]
        );
        p.topology = Topology::Lines;
        assert!(triangle_indices(&p).is_none());
    }

    #[test]
    fn tangents_follow_u_direction() {
        // A quad in the XY plane, normal +Z, u along +X, v along -Y (glTF UVs).
        let pos = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let nrm = [Vec3::Z; 4];
        let uv = [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ];
        let t = generate_tangents(&pos, &nrm, &uv, &[0, 1, 2, 0, 2, 3]);
        for v in t {
            assert!((v.truncate() - Vec3::X).length() < 1e-6, "{v}");
            // bitangent = w * (n x t) = w * +Y must point up the image (+Y here, as V
            // grows downwards along -Y).
            assert_eq!(v.w, 1.0);
        }
    }
}
