//! The loader's deformations, applied at load: morph targets blended by their weights, and
//! skinned meshes posed by their joints at rest.

use glam::{Mat4, Vec3};

use super::{Loader, has_triangles};
use crate::error::Result;
use crate::scene::Mesh;

impl Loader {
    /// Adds each morph target's displacements of the positions and normals, times its weight.
    /// A primitive has as many targets as its mesh has weights (when it has weights at all);
    /// a target's displacements number the vertices.
    pub(super) fn morph(
        &self,
        primitive: &gltf::Primitive,
        buffers: &[Vec<u8>],
        weights: &[f32],
        element: &str,
        (positions, normals): (&mut [[f32; 3]], &mut [[f32; 3]]),
    ) -> Result<()> {
        let targets = primitive.morph_targets().len();
        if weights.is_empty() || targets == 0 {
            return Ok(());
        }
        if weights.len() != targets {
            return Err(self.error(
                element,
                format!("has {targets} morph targets, but {} morph weights apply to it", weights.len()),
            ));
        }
        if let Some(bad) = weights.iter().find(|w| !w.is_finite()) {
            return Err(self.error(element, format!("has a non-finite morph weight {bad}")));
        }
        for (index, target) in primitive.morph_targets().enumerate() {
            let element = format!("{element} morph target {index}");
            for accessor in [target.positions(), target.normals()].into_iter().flatten() {
                self.check_accessor(&accessor, buffers, &element)?;
            }
        }
        let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
        for (index, (&weight, (moved, turned, _))) in weights.iter().zip(reader.read_morph_targets()).enumerate() {
            if weight == 0.0 {
                continue;
            }
            let element = format!("{element} morph target {index}");
            let displaced =
                [(moved.map(|d| d.collect::<Vec<_>>()), &mut *positions), (turned.map(|d| d.collect()), &mut *normals)];
            for (displacements, values) in displaced {
                let Some(displacements) = displacements else { continue };
                if displacements.len() != values.len() && !values.is_empty() {
                    return Err(
                        self.error(&element, format!("displaces {} vertices of {}", displacements.len(), values.len()))
                    );
                }
                for (value, displacement) in values.iter_mut().zip(&displacements) {
                    for c in 0..3 {
                        value[c] += weight * displacement[c];
                    }
                }
            }
        }
        Ok(())
    }

    /// Moves `posed` (a copy of `mesh`'s loaded primitives) to where `skin`'s joints put it at
    /// their rest transforms (`rest`: every node's world transform): each vertex by the blend of
    /// its joints' world transform × inverse bind matrix, weighted by its weights (normalised;
    /// a vertex without weight stays), normals by the blend's inverse transpose.
    pub(super) fn pose_skin(
        &self,
        skin: &gltf::Skin,
        mesh: &gltf::Mesh,
        buffers: &[Vec<u8>],
        rest: &[Mat4],
        posed: &mut Mesh,
    ) -> Result<()> {
        let skin_element = format!("skin {} '{}'", skin.index(), skin.name().unwrap_or(""));
        if let Some(accessor) = skin.inverse_bind_matrices() {
            self.check_accessor(&accessor, buffers, &skin_element)?;
        }
        let reader = skin.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
        let inverse_binds: Vec<Mat4> = match reader.read_inverse_bind_matrices() {
            Some(matrices) => matrices.map(|m| Mat4::from_cols_array_2d(&m)).collect(),
            None => vec![Mat4::IDENTITY; skin.joints().len()],
        };
        if inverse_binds.len() < skin.joints().len() {
            let message =
                format!("has {} joints but {} inverse bind matrices", skin.joints().len(), inverse_binds.len());
            return Err(self.error(skin_element, message));
        }
        let joints: Vec<Mat4> =
            skin.joints().zip(&inverse_binds).map(|(joint, bind)| rest[joint.index()] * *bind).collect();
        if joints.iter().any(|m| !m.is_finite()) {
            return Err(self.error(skin_element, "has a non-finite joint or inverse bind matrix"));
        }
        let primitives = mesh.primitives().filter(|p| has_triangles(p.mode()));
        for (primitive, posed) in primitives.zip(&mut posed.primitives) {
            let element =
                format!("mesh {} '{}' primitive {}", mesh.index(), mesh.name().unwrap_or(""), primitive.index());
            for (semantic, accessor) in primitive.attributes() {
                if matches!(semantic, gltf::Semantic::Joints(0) | gltf::Semantic::Weights(0)) {
                    self.check_accessor(&accessor, buffers, &element)?;
                }
            }
            let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
            let (Some(vertex_joints), Some(vertex_weights)) = (reader.read_joints(0), reader.read_weights(0)) else {
                return Err(
                    self.error(element, format!("is skinned by {skin_element} but has no JOINTS_0 and WEIGHTS_0"))
                );
            };
            let vertex_joints: Vec<[u16; 4]> = vertex_joints.into_u16().collect();
            let vertex_weights: Vec<[f32; 4]> = vertex_weights.into_f32().collect();
            let count = posed.vertices.len();
            if vertex_joints.len() != count || vertex_weights.len() != count {
                let message = format!(
                    "has {count} vertices but {} joints and {} weights",
                    vertex_joints.len(),
                    vertex_weights.len()
                );
                return Err(self.error(element, message));
            }
            for (index, vertex) in posed.vertices.iter_mut().enumerate() {
                let mut blend = Mat4::ZERO;
                let total: f32 = vertex_weights[index].iter().sum();
                if !(total > 0.0 && total.is_finite()) {
                    continue;
                }
                for (&joint, &weight) in vertex_joints[index].iter().zip(&vertex_weights[index]) {
                    if weight == 0.0 {
                        continue;
                    }
                    let Some(matrix) = joints.get(usize::from(joint)) else {
                        let message = format!("vertex {index} names joint {joint} of its skin's {}", joints.len());
                        return Err(self.error(element, message));
                    };
                    blend += *matrix * (weight / total);
                }
                vertex.position = blend.transform_point3(Vec3::from(vertex.position)).to_array();
                let normal = blend.inverse().transpose().transform_vector3(Vec3::from(vertex.normal));
                vertex.normal = normal.normalize_or_zero().to_array();
            }
        }
        Ok(())
    }
}
