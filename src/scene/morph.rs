//! Morph targets kept posable: a [`Morph`] holds a node's mesh as it is without its targets and
//! each target's displacements, so that [`Scene::posed`] can blend the mesh by the weights an
//! animation gives its node at a time (the loader blends the default weights at load).

use super::{Mesh, Vertex};

/// One morph target's displacements of a primitive's vertices (empty where it displaces none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    /// Position displacements, one per vertex.
    pub positions: Vec<[f32; 3]>,
    /// Normal displacements, one per vertex.
    pub normals: Vec<[f32; 3]>,
}

/// A node's morphed mesh: its vertices without the targets, and the targets.
#[derive(Clone, Debug, PartialEq)]
pub struct Morph {
    /// The mesh in [`super::Scene::meshes`] that holds the blended vertices.
    pub mesh: usize,
    /// The node whose animated weights blend it.
    pub node: usize,
    /// Per primitive, its vertices without any target.
    pub base: Vec<Vec<Vertex>>,
    /// Per primitive, its targets, as many as the mesh has weights.
    pub targets: Vec<Vec<MorphTarget>>,
}

impl Morph {
    /// Blends `mesh`'s vertices: the base plus each target's displacements times its weight.
    pub fn blend_into(&self, weights: &[f32], mesh: &mut Mesh) {
        for ((base, targets), primitive) in self.base.iter().zip(&self.targets).zip(&mut mesh.primitives) {
            primitive.vertices.clone_from(base);
            for (target, &weight) in targets.iter().zip(weights).filter(|(_, w)| **w != 0.0) {
                for (vertex, moved) in primitive.vertices.iter_mut().zip(&target.positions) {
                    (0..3).for_each(|c| vertex.position[c] += weight * moved[c]);
                }
                for (vertex, turned) in primitive.vertices.iter_mut().zip(&target.normals) {
                    (0..3).for_each(|c| vertex.normal[c] += weight * turned[c]);
                }
            }
        }
    }
}
