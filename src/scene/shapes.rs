//! Closed meshes built in code, for tests and examples.

use glam::Vec3;

use super::{Primitive, Vertex};

/// A unit icosphere (radius 1 at the origin) subdivided `subdivisions` times: 20 * 4^n
/// triangles, closed and consistently wound outward, with exact unit normals.
pub fn icosphere(subdivisions: u32, material: usize) -> Primitive {
    let t = (1.0 + 5.0f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoint_of = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            *midpoint_of.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        triangles = triangles
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = midpoint(a, b, &mut positions);
                let bc = midpoint(b, c, &mut positions);
                let ca = midpoint(c, a, &mut positions);
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    Primitive {
        vertices: positions
            .iter()
            .map(|p| Vertex { position: p.to_array(), normal: p.to_array(), uv: [0.0; 2] })
            .collect(),
        indices: triangles.into_iter().flatten().collect(),
        material,
    }
}

/// An axis-aligned quad as two triangles, wound so that `normal` faces out.
pub fn quad(corners: [Vec3; 4], material: usize) -> Primitive {
    let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or_zero();
    Primitive {
        vertices: corners
            .iter()
            .zip([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
            .map(|(p, uv)| Vertex { position: p.to_array(), normal: normal.to_array(), uv })
            .collect(),
        indices: vec![0, 1, 2, 0, 2, 3],
        material,
    }
}

/// A closed axis-aligned box centred at `centre` with edge lengths `size`, as one primitive of
/// six outward-facing quads with flat normals.
pub fn closed_box(centre: Vec3, size: Vec3, material: usize) -> Primitive {
    let c = |x: f32, y: f32, z: f32| centre + Vec3::new(x, y, z) * size * 0.5;
    let faces = [
        [c(-1., -1., 1.), c(1., -1., 1.), c(1., 1., 1.), c(-1., 1., 1.)],
        [c(1., -1., -1.), c(-1., -1., -1.), c(-1., 1., -1.), c(1., 1., -1.)],
        [c(1., -1., 1.), c(1., -1., -1.), c(1., 1., -1.), c(1., 1., 1.)],
        [c(-1., -1., -1.), c(-1., -1., 1.), c(-1., 1., 1.), c(-1., 1., -1.)],
        [c(-1., 1., 1.), c(1., 1., 1.), c(1., 1., -1.), c(-1., 1., -1.)],
        [c(-1., -1., -1.), c(1., -1., -1.), c(1., -1., 1.), c(-1., -1., 1.)],
    ];
    let mut primitive = Primitive { material, ..Default::default() };
    for corners in faces {
        let face = quad(corners, material);
        let base = primitive.vertices.len() as u32;
        primitive.indices.extend(face.indices.iter().map(|i| base + i));
        primitive.vertices.extend(face.vertices);
    }
    primitive
}
