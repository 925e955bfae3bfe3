//! Skinned meshes, kept posable: a [`Skin`] holds its mesh's vertices as bound and each vertex's
//! joints and weights, so that the mesh can be posed by its joints' world transforms at rest
//! (the loader does so) or at any time of an animation ([`super::Scene::posed`]).

use glam::{Mat4, Vec3};

use super::{Mesh, Vertex};

/// A skinned mesh: the joints that move it and how each of its vertices follows them.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// A name for messages (the glTF skin's).
    pub name: String,
    /// The mesh in [`super::Scene::meshes`] that holds the posed vertices, in world space.
    pub mesh: usize,
    /// The joints, as node indices.
    pub joints: Vec<usize>,
    /// Each joint's inverse bind matrix (model space to the joint's space at bind time).
    pub inverse_binds: Vec<Mat4>,
    /// Per primitive of the mesh, its vertices as bound (model space).
    pub bound: Vec<Vec<Vertex>>,
    /// Per primitive, per vertex: up to four joints (indices into `joints`) and their weights,
    /// normalised to sum to 1 (all 0: the vertex stays as bound).
    pub influences: Vec<Vec<([u16; 4], [f32; 4])>>,
}

impl Skin {
    /// Poses the vertices into `mesh` for the nodes' world transforms `world`: each vertex by the
    /// blend of its joints' world transform × inverse bind matrix, weighted, normals by the
    /// blend's inverse transpose. Joints outside `world` or `joints` (never, for a skin the loader
    /// made) count as the identity.
    pub fn pose_into(&self, world: &[Mat4], mesh: &mut Mesh) {
        let matrices: Vec<Mat4> = self
            .joints
            .iter()
            .zip(&self.inverse_binds)
            .map(|(&joint, bind)| world.get(joint).map_or(Mat4::IDENTITY, |w| *w * *bind))
            .collect();
        for ((bound, influences), posed) in self.bound.iter().zip(&self.influences).zip(&mut mesh.primitives) {
            for ((vertex, &(joints, weights)), out) in bound.iter().zip(influences).zip(&mut posed.vertices) {
                let mut blend = Mat4::ZERO;
                for (&joint, &weight) in joints.iter().zip(&weights) {
                    if weight != 0.0 {
                        blend += matrices.get(usize::from(joint)).copied().unwrap_or(Mat4::IDENTITY) * weight;
                    }
                }
                if weights.iter().all(|&w| w == 0.0) {
                    *out = *vertex;
                    continue;
                }
                out.position = blend.transform_point3(Vec3::from(vertex.position)).to_array();
                let normal = blend.inverse().transpose().transform_vector3(Vec3::from(vertex.normal));
                out.normal = normal.normalize_or_zero().to_array();
            }
        }
    }
}
