//! An octree read back to the host.

use super::storage::Octree;
use super::types::*;
use crate::error::Result;
use crate::gpu_constants::NODE_FLAG;

/// An octree read back to the host.
#[derive(Clone, Debug)]
pub struct OctreeData {
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// The build's state as the GPU left it.
    pub state: OctreeState,
    /// Child word per node: an interior node's first child (0 for none), `LEAF_OCCUPIED` for a
    /// leaf that holds a fragment (0 for an empty one).
    pub nodes: Vec<u32>,
    /// Per node: premultiplied albedo + opacity, normal + opacity, premultiplied emission +
    /// opacity (each RGBA8), and the number of occupied leaves below.
    pub values: Vec<[u32; 4]>,
}

impl OctreeData {
    /// Nodes that cover at least one occupied leaf as tracing sees them (a nonzero child
    /// word), per level: (cell coordinates at that level, node index).
    pub fn occupied_nodes(&self) -> Vec<Vec<([u32; 3], usize)>> {
        let mut levels = vec![Vec::new(); self.leaf_level as usize + 1];
        let mut stack = vec![(0usize, [0u32; 3], 0u32)];
        while let Some((node, cell, level)) = stack.pop() {
            if self.nodes.get(node).is_none_or(|&word| word == 0) {
                continue;
            }
            levels[level as usize].push((cell, node));
            let child = self.nodes[node] as usize;
            if child == 0 || level == self.leaf_level {
                continue;
            }
            for octant in 0..8u32 {
                let sub =
                    [cell[0] * 2 + (octant & 1), cell[1] * 2 + (octant >> 1 & 1), cell[2] * 2 + (octant >> 2 & 1)];
                stack.push((child + octant as usize, sub, level + 1));
            }
        }
        levels
    }

    /// Nodes allocated at each level (occupied or not).
    pub fn level_sizes(&self) -> Vec<u32> {
        self.state.levels[..=self.leaf_level as usize].iter().map(|l| l.node_count).collect()
    }

    /// Unpacked value of a node: (premultiplied albedo rgb, opacity).
    pub fn albedo(&self, node: usize) -> [f32; 4] {
        unpack_unorm4x8(self.values[node][0])
    }

    /// The node's mean normal in offset binary, unpacked from RGBA8.
    pub fn normal(&self, node: usize) -> [f32; 4] {
        unpack_unorm4x8(self.values[node][1])
    }

    /// The node's mean emission relative to the scene's brightest emitter, unpacked from RGBA8.
    pub fn emission(&self, node: usize) -> [f32; 4] {
        unpack_unorm4x8(self.values[node][2])
    }
}

fn unpack_unorm4x8(packed: u32) -> [f32; 4] {
    [0, 1, 2, 3].map(|i| ((packed >> (8 * i)) & 0xff) as f32 / 255.0)
}

impl Octree {
    /// Reads the nodes in use and their values back (after the build completed, while the
    /// scratch is held).
    pub fn download(&self) -> Result<OctreeData> {
        let scratch = self.scratch()?;
        let state = self.read_state()?;
        let used = node_capacity(state.tile_count.min(self.tile_capacity)) as usize;
        let mut nodes: Vec<u32> = self.nodes.download()?;
        let mut values: Vec<[u32; 4]> = scratch.values.download()?;
        nodes.truncate(used);
        values.truncate(used);
        for word in &mut nodes {
            *word &= !NODE_FLAG;
        }
        Ok(OctreeData { leaf_level: self.leaf_level, state, nodes, values })
    }
}
