//! The loader's deformations, applied at load: morph targets blended by their weights, and
//! skinned meshes posed by their joints at rest; both kept posable at a time where an animation
//! drives them ([`Morph`], [`Skin`]).

use glam::Mat4;

use super::{Loader, has_triangles};
use crate::error::Result;
use crate::scene::{Mesh, Morph, MorphTarget, Skin};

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

    /// The [`Morph`] of `node`'s copy of `mesh` (`copy` in the scene's meshes), whose weights an
    /// animation drives: the mesh without its targets, and each target's displacements, which
    /// number the vertices or none.
    pub(super) fn morph_binding(
        &self,
        node: &gltf::Node,
        mesh: &gltf::Mesh,
        buffers: &[Vec<u8>],
        (default_material, copy): (usize, usize),
    ) -> Result<Morph> {
        // The skipped primitives were warned about when the mesh itself was loaded.
        let unmorphed = self.mesh(mesh, buffers, default_material, &[], &mut Vec::new())?;
        let mut targets = Vec::new();
        let primitives = mesh.primitives().filter(|p| has_triangles(p.mode()));
        for (primitive, loaded) in primitives.zip(&unmorphed.primitives) {
            let element =
                format!("mesh {} '{}' primitive {}", mesh.index(), mesh.name().unwrap_or(""), primitive.index());
            for (index, target) in primitive.morph_targets().enumerate() {
                for accessor in [target.positions(), target.normals()].into_iter().flatten() {
                    self.check_accessor(&accessor, buffers, &format!("{element} morph target {index}"))?;
                }
            }
            let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
            let mut primitive_targets = Vec::new();
            for (index, (moved, turned, _)) in reader.read_morph_targets().enumerate() {
                let target = MorphTarget {
                    positions: moved.map(Iterator::collect).unwrap_or_default(),
                    normals: turned.map(Iterator::collect).unwrap_or_default(),
                };
                let count = loaded.vertices.len();
                if [&target.positions, &target.normals].iter().any(|d| !d.is_empty() && d.len() != count) {
                    let message = format!("displaces other than its primitive's {count} vertices");
                    return Err(self.error(format!("{element} morph target {index}"), message));
                }
                primitive_targets.push(target);
            }
            targets.push(primitive_targets);
        }
        let base = unmorphed.primitives.into_iter().map(|p| p.vertices).collect();
        Ok(Morph { mesh: copy, node: node.index(), base, targets })
    }

    /// The [`Skin`] of `posed` (a copy of `mesh`'s loaded primitives, `posed_index` in the
    /// scene's meshes), which it then poses at the joints' rest transforms (`rest`: every node's
    /// world transform). Each vertex's weights are normalised (a vertex without weight stays);
    /// a joint the skin lacks, a skinned primitive without JOINTS_0 / WEIGHTS_0 and non-finite
    /// matrices are refused.
    pub(super) fn pose_skin(
        &self,
        skin: &gltf::Skin,
        (mesh, posed_index): (&gltf::Mesh, usize),
        buffers: &[Vec<u8>],
        rest: &[Mat4],
        posed: &mut Mesh,
    ) -> Result<Skin> {
        let skin_element = format!("skin {} '{}'", skin.index(), skin.name().unwrap_or(""));
        if let Some(accessor) = skin.inverse_bind_matrices() {
            self.check_accessor(&accessor, buffers, &skin_element)?;
        }
        let reader = skin.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
        let joints: Vec<usize> = skin.joints().map(|joint| joint.index()).collect();
        let mut inverse_binds: Vec<Mat4> = match reader.read_inverse_bind_matrices() {
            Some(matrices) => matrices.map(|m| Mat4::from_cols_array_2d(&m)).collect(),
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if inverse_binds.len() < joints.len() {
            let message = format!("has {} joints but {} inverse bind matrices", joints.len(), inverse_binds.len());
            return Err(self.error(skin_element, message));
        }
        inverse_binds.truncate(joints.len());
        let at_rest = joints.iter().zip(&inverse_binds).map(|(&joint, bind)| rest.get(joint).map(|w| *w * *bind));
        if at_rest.into_iter().any(|m| !m.is_some_and(|m| m.is_finite())) {
            return Err(self.error(skin_element, "has a non-finite joint or inverse bind matrix"));
        }
        let mut influences = Vec::new();
        let primitives = mesh.primitives().filter(|p| has_triangles(p.mode()));
        for (primitive, posed) in primitives.zip(&posed.primitives) {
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
            let mut primitive_influences = Vec::with_capacity(count);
            for (index, (vertex_joints, weights)) in vertex_joints.into_iter().zip(vertex_weights).enumerate() {
                let total: f32 = weights.iter().sum();
                if !(total > 0.0 && total.is_finite()) {
                    primitive_influences.push(([0; 4], [0.0; 4]));
                    continue;
                }
                for (&joint, &weight) in vertex_joints.iter().zip(&weights) {
                    if weight != 0.0 && usize::from(joint) >= joints.len() {
                        let message = format!("vertex {index} names joint {joint} of its skin's {}", joints.len());
                        return Err(self.error(element, message));
                    }
                }
                primitive_influences.push((vertex_joints, weights.map(|w| w / total)));
            }
            influences.push(primitive_influences);
        }
        let bound = posed.primitives.iter().map(|p| p.vertices.clone()).collect();
        let name = skin.name().map_or_else(|| format!("skin {}", skin.index()), str::to_owned);
        let skin = Skin { name, mesh: posed_index, joints, inverse_binds, bound, influences };
        skin.pose_into(rest, posed);
        Ok(skin)
    }
}
