//! The node hierarchy and glTF node animations (translation, rotation and scale channels with
//! step, linear and cubic-spline interpolation), and the dynamic part of a scene: the instances
//! under nodes named dynamic or animated, and the skinned and morphed meshes the animation
//! deforms, which voxgi re-voxelizes after every move.

use glam::{Mat4, Quat, Vec3, Vec4};

use super::{Aabb, Instance, Morph, Scene, Skin};
use crate::error::{Error, Result};

/// A glTF node, for posing: its name, its parent and its rest transform.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneNode {
    /// The glTF name (empty if it has none).
    pub name: String,
    /// Index of the parent node; `None` for a root.
    pub parent: Option<usize>,
    /// Rest translation.
    pub translation: Vec3,
    /// Rest rotation (unit quaternion).
    pub rotation: Quat,
    /// Rest scale.
    pub scale: Vec3,
}

/// The node property a channel drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimatedProperty {
    /// Values are translations (xyz).
    Translation,
    /// Values are unit quaternions (xyzw).
    Rotation,
    /// Values are scales (xyz).
    Scale,
}

/// How a channel interpolates between keyframes (glTF `sampler.interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The earlier keyframe's value until the next one.
    Step,
    /// Linear (spherical linear for rotations).
    Linear,
    /// Cubic Hermite spline; every keyframe has an in-tangent, a value and an out-tangent.
    CubicSpline,
}

/// One animated property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The node it drives.
    pub node: usize,
    /// What it drives.
    pub property: AnimatedProperty,
    /// How it interpolates.
    pub interpolation: Interpolation,
    /// Keyframe times, seconds, strictly increasing.
    pub times: Vec<f32>,
    /// One value per keyframe (three for cubic splines: in-tangent, value, out-tangent);
    /// translations and scales in xyz.
    pub values: Vec<Vec4>,
}

/// Where `time` falls among strictly increasing keyframe `times`: the key before it, the key
/// after, how far between them (0 to 1) and the span in seconds; `None` before the first or from
/// the last key on (the value is then the end key's).
fn keyframe_step(times: &[f32], time: f32) -> Option<(usize, usize, f32, f32)> {
    let (&first, &last) = times.first().zip(times.last())?;
    if time <= first || time >= last {
        return None;
    }
    let next = times.partition_point(|&t| t <= time);
    let key = next - 1;
    let span = times[next] - times[key];
    Some((key, next, (time - times[key]) / span, span))
}

/// The cubic Hermite basis at `s`: the weights of p0, m0, p1, m1 (tangents scaled by the span).
fn hermite(s: f32) -> [f32; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2]
}

/// The morph-target weights of one node's mesh, animated (glTF path `weights`).
#[derive(Clone, Debug, PartialEq)]
pub struct WeightsChannel {
    /// The node whose mesh's weights it drives.
    pub node: usize,
    /// How it interpolates (linearly per weight for `Linear`).
    pub interpolation: Interpolation,
    /// Keyframe times, seconds, strictly increasing.
    pub times: Vec<f32>,
    /// `targets` weights per keyframe (three sets for cubic splines: in-tangents, values,
    /// out-tangents).
    pub weights: Vec<f32>,
    /// Morph targets of the mesh: weights per set.
    pub targets: usize,
}

impl WeightsChannel {
    /// The weights at `time` (clamped to the keyframes).
    pub fn sample(&self, time: f32) -> Vec<f32> {
        let n = self.targets;
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let set = |key: usize, part: usize| -> &[f32] {
            let start = if cubic { (3 * key + part) * n } else { key * n };
            self.weights.get(start..start + n).unwrap_or(&[])
        };
        if self.times.is_empty() {
            return vec![0.0; n];
        }
        let Some((key, next, s, span)) = keyframe_step(&self.times, time) else {
            let end = if time <= self.times[0] { 0 } else { self.times.len() - 1 };
            return set(end, 1).to_vec();
        };
        match self.interpolation {
            Interpolation::Step => set(key, 1).to_vec(),
            Interpolation::Linear => set(key, 1).iter().zip(set(next, 1)).map(|(a, b)| a + s * (b - a)).collect(),
            Interpolation::CubicSpline => {
                let [h0, h1, h2, h3] = hermite(s);
                let (p0, m0, p1, m1) = (set(key, 1), set(key, 2), set(next, 1), set(next, 0));
                (0..n).map(|i| p0[i] * h0 + m0[i] * span * h1 + p1[i] * h2 + m1[i] * span * h3).collect()
            }
        }
    }

    /// Why the channel cannot be played, if it cannot (as [`Channel::validate`]).
    pub fn validate(&self, node_count: usize) -> std::result::Result<(), String> {
        if self.node >= node_count {
            return Err(format!("targets node {}, of {node_count}", self.node));
        }
        if self.times.is_empty() || self.targets == 0 {
            return Err("has no keyframes or no weights".into());
        }
        if self.times.iter().any(|t| !t.is_finite()) || self.times.windows(2).any(|w| w[0] >= w[1]) {
            return Err("keyframe times are not finite and strictly increasing".into());
        }
        let per_key = if self.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        if self.weights.len() != per_key * self.targets * self.times.len() {
            return Err(format!("has {} weights for {} keyframes", self.weights.len(), self.times.len()));
        }
        if self.weights.iter().any(|w| !w.is_finite()) {
            return Err("has a non-finite weight".into());
        }
        Ok(())
    }
}

/// A glTF animation: channels played together.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// A name for messages.
    pub name: String,
    /// What it drives.
    pub channels: Vec<Channel>,
    /// The morph-target weights it drives (blended by [`Scene::posed`]).
    pub weights: Vec<WeightsChannel>,
}

impl Animation {
    /// `time` looped over the animation's duration (0 for an animation of one instant).
    pub fn looped(&self, time: f32) -> f32 {
        let duration = self.duration();
        if duration > 0.0 { time.rem_euclid(duration) } else { 0.0 }
    }

    /// The time of its last keyframe.
    pub fn duration(&self) -> f32 {
        let times = self.channels.iter().map(|c| &c.times).chain(self.weights.iter().map(|c| &c.times));
        times.filter_map(|times| times.last().copied()).fold(0.0, f32::max)
    }
}

impl Channel {
    /// The channel's value at `time` (clamped to its keyframes).
    pub fn sample(&self, time: f32) -> Vec4 {
        let times = &self.times;
        let value = |key: usize| match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * key + 1],
            _ => self.values[key],
        };
        if times.is_empty() {
            return Vec4::ZERO;
        }
        let Some((key, next, s, span)) = keyframe_step(times, time) else {
            return value(if time <= times[0] { 0 } else { times.len() - 1 });
        };
        let rotation = self.property == AnimatedProperty::Rotation;
        let mixed = match self.interpolation {
            Interpolation::Step => value(key),
            Interpolation::Linear if rotation => {
                let (a, b) = (Quat::from_vec4(value(key)), Quat::from_vec4(value(next)));
                Vec4::from(a.normalize().slerp(b.normalize(), s))
            }
            Interpolation::Linear => value(key).lerp(value(next), s),
            Interpolation::CubicSpline => {
                let [h0, h1, h2, h3] = hermite(s);
                let (m0, m1) = (self.values[3 * key + 2] * span, self.values[3 * next] * span);
                value(key) * h0 + m0 * h1 + value(next) * h2 + m1 * h3
            }
        };
        if rotation { Vec4::from(Quat::from_vec4(mixed).normalize()) } else { mixed }
    }

    /// Why the channel cannot be played, if it cannot: keyframe times that are not finite and
    /// strictly increasing, values that do not match them or are not finite.
    pub fn validate(&self, node_count: usize) -> std::result::Result<(), String> {
        if self.node >= node_count {
            return Err(format!("targets node {}, of {node_count}", self.node));
        }
        if self.times.is_empty() {
            return Err("has no keyframes".into());
        }
        if self.times.iter().any(|t| !t.is_finite()) || self.times.windows(2).any(|w| w[0] >= w[1]) {
            return Err("keyframe times are not finite and strictly increasing".into());
        }
        let per_key = if self.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        if self.values.len() != per_key * self.times.len() {
            return Err(format!("has {} values for {} keyframes", self.values.len(), self.times.len()));
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            return Err("has a non-finite value".into());
        }
        Ok(())
    }
}

/// World transform of every node at its rest transform.
pub(crate) fn rest_world_transforms(nodes: &[SceneNode]) -> Vec<Mat4> {
    let local: Vec<Mat4> =
        nodes.iter().map(|n| Mat4::from_scale_rotation_translation(n.scale, n.rotation, n.translation)).collect();
    world_transforms(nodes, &local)
}

/// World transform of every node with the nodes' local transforms given.
fn world_transforms(nodes: &[SceneNode], local: &[Mat4]) -> Vec<Mat4> {
    let mut world: Vec<Option<Mat4>> = vec![None; nodes.len()];
    fn resolve(index: usize, nodes: &[SceneNode], local: &[Mat4], world: &mut [Option<Mat4>], depth: usize) -> Mat4 {
        if let Some(done) = world[index] {
            return done;
        }
        // The loader refuses hierarchies deeper than its node-depth limit, so this ends.
        let parent = match nodes[index].parent {
            Some(parent) if depth < nodes.len() => resolve(parent, nodes, local, world, depth + 1),
            _ => Mat4::IDENTITY,
        };
        let transform = parent * local[index];
        world[index] = Some(transform);
        transform
    }
    (0..nodes.len()).map(|i| resolve(i, nodes, local, &mut world, 0)).collect()
}

impl Scene {
    /// The instances' model-to-world transforms at `time` seconds into `animation` (looped over
    /// its duration); instances without a node keep their transform.
    pub fn pose(&self, animation: Option<&Animation>, time: f32) -> Vec<Mat4> {
        let world = self.node_world_transforms(animation, time);
        self.instances.iter().map(|instance| instance.node.map_or(instance.transform, |node| world[node])).collect()
    }

    /// Every node's world transform at `time` seconds into `animation` (looped over its
    /// duration), at rest without one.
    pub fn node_world_transforms(&self, animation: Option<&Animation>, time: f32) -> Vec<Mat4> {
        let mut translation: Vec<Vec3> = self.nodes.iter().map(|n| n.translation).collect();
        let mut rotation: Vec<Quat> = self.nodes.iter().map(|n| n.rotation).collect();
        let mut scale: Vec<Vec3> = self.nodes.iter().map(|n| n.scale).collect();
        if let Some(animation) = animation {
            let t = animation.looped(time);
            for channel in &animation.channels {
                let value = channel.sample(t);
                match channel.property {
                    AnimatedProperty::Translation => translation[channel.node] = value.truncate(),
                    AnimatedProperty::Rotation => rotation[channel.node] = Quat::from_vec4(value),
                    AnimatedProperty::Scale => scale[channel.node] = value.truncate(),
                }
            }
        }
        let local: Vec<Mat4> = (0..self.nodes.len())
            .map(|i| Mat4::from_scale_rotation_translation(scale[i], rotation[i], translation[i]))
            .collect();
        world_transforms(&self.nodes, &local)
    }

    /// Whether posing the scene moves vertices, not only instances: it has skinned meshes or
    /// morph weights an animation drives.
    pub fn deforms(&self) -> bool {
        !self.skins.is_empty() || !self.morphs.is_empty()
    }

    /// Calls `visit` with the scene at `time` into `animation` and its instances' transforms
    /// there: the scene itself where only instances move, else the scene [`Scene::posed`].
    fn at_time<R>(&self, animation: Option<&Animation>, time: f32, visit: impl FnOnce(&Scene, Vec<Mat4>) -> R) -> R {
        if self.deforms() {
            let posed = self.posed(animation, time);
            let transforms = posed.instances.iter().map(|instance| instance.transform).collect();
            visit(&posed, transforms)
        } else {
            visit(self, self.pose(animation, time))
        }
    }

    /// The bounds of the scene over `animation`, sampled at `samples` evenly spaced times of its
    /// duration (and at rest without one): where a grid must reach for the objects it moves.
    pub fn swept_bounds(&self, animation: Option<&Animation>, samples: u32) -> Aabb {
        let duration = animation.map_or(0.0, Animation::duration);
        let mut bounds = Aabb::EMPTY;
        for step in 0..samples.max(1) {
            let time = duration * step as f32 / samples.max(1) as f32;
            self.at_time(animation, time, |scene, transforms| {
                bounds.include(&scene.bounds_placed(transforms.into_iter()));
            });
        }
        bounds
    }

    /// The width of the smallest sphere around its bounds' centre that holds the scene, the
    /// largest over `animation` sampled at `samples` evenly spaced times (at rest without one):
    /// however the scene is then turned and moved as a whole, its bounds are no wider than this
    /// along any axis. Sizes the dynamic objects' grid ([`crate::gi::VoxelScene::build_with_dynamic`]).
    pub fn placed_width(&self, animation: Option<&Animation>, samples: u32) -> f32 {
        let duration = animation.map_or(0.0, Animation::duration);
        let mut width = 0.0f32;
        for step in 0..samples.max(1) {
            let time = duration * step as f32 / samples.max(1) as f32;
            self.at_time(animation, time, |scene, transforms| {
                let centre = scene.bounds_placed(transforms.iter().copied()).center();
                let mut radius = 0.0f32;
                scene.for_each_placed_vertex(transforms.into_iter(), |p| radius = radius.max(p.distance(centre)));
                width = width.max(2.0 * radius);
            });
        }
        width
    }

    /// Splits the scene into its static part and its dynamic part: the instances under (or at) a
    /// node named in `names` or driven by `animation` (its transforms or its morph weights), and
    /// the skinned meshes with a joint among them. Each part keeps only the materials, textures,
    /// skins and morphs it uses; both keep the nodes, for [`Scene::pose`] and [`Scene::posed`].
    /// A name that matches no node is an error naming it.
    pub fn split_dynamic(&self, names: &[String], animation: Option<&Animation>) -> Result<(Scene, Scene)> {
        let mut marked = vec![false; self.nodes.len()];
        for name in names {
            let mut found = false;
            for (i, node) in self.nodes.iter().enumerate() {
                if &node.name == name {
                    marked[i] = true;
                    found = true;
                }
            }
            if !found {
                let known: Vec<&str> = self.nodes.iter().map(|n| n.name.as_str()).filter(|n| !n.is_empty()).collect();
                return Err(Error::InvalidArgument(format!(
                    "scene '{}': no node is named '{name}' (named nodes: {})",
                    self.name,
                    if known.is_empty() { "none".to_owned() } else { known.join(", ") }
                )));
            }
        }
        for channel in animation.iter().flat_map(|a| &a.channels) {
            marked[channel.node] = true;
        }
        for channel in animation.iter().flat_map(|a| &a.weights) {
            marked[channel.node] = true;
        }
        let under_marked = |node: usize| {
            let mut at = Some(node);
            for _ in 0..=self.nodes.len() {
                match at {
                    Some(i) if marked[i] => return true,
                    Some(i) => at = self.nodes[i].parent,
                    None => return false,
                }
            }
            false
        };
        // A skinned mesh's instance has no node: its joints place it.
        let moving_skins: Vec<usize> = self
            .skins
            .iter()
            .filter(|skin| skin.joints.iter().any(|&joint| under_marked(joint)))
            .map(|s| s.mesh)
            .collect();
        let (dynamic, fixed): (Vec<Instance>, Vec<Instance>) = self
            .instances
            .iter()
            .partition(|instance| instance.node.is_some_and(under_marked) || moving_skins.contains(&instance.mesh));
        Ok((self.with_instances("static", fixed), self.with_instances("dynamic", dynamic)))
    }

    /// A copy holding only `instances` and what they use (meshes, materials, textures, skins and
    /// morphs renumbered), with the nodes, lights and cameras of the whole scene.
    fn with_instances(&self, part: &str, instances: Vec<Instance>) -> Scene {
        let mut mesh_map = vec![None; self.meshes.len()];
        let mut material_map = vec![None; self.materials.len()];
        let mut texture_map = vec![None; self.textures.len()];
        let mut part_scene = Scene {
            name: format!("{} ({part})", self.name),
            nodes: self.nodes.clone(),
            lights: self.lights.clone(),
            cameras: self.cameras.clone(),
            ..Default::default()
        };
        for instance in instances {
            let mesh = *mesh_map[instance.mesh].get_or_insert_with(|| {
                let mut mesh = self.meshes[instance.mesh].clone();
                for primitive in &mut mesh.primitives {
                    let old = primitive.material;
                    primitive.material = *material_map[old].get_or_insert_with(|| {
                        let mut material = self.materials[old].clone();
                        for texture in [
                            &mut material.base_color_texture,
                            &mut material.emissive_texture,
                            &mut material.metallic_roughness_texture,
                        ] {
                            if let Some(old_texture) = *texture {
                                *texture = Some(*texture_map[old_texture].get_or_insert_with(|| {
                                    part_scene.textures.push(self.textures[old_texture].clone());
                                    part_scene.textures.len() - 1
                                }));
                            }
                        }
                        part_scene.materials.push(material);
                        part_scene.materials.len() - 1
                    });
                }
                part_scene.meshes.push(mesh);
                part_scene.meshes.len() - 1
            });
            part_scene.instances.push(Instance { mesh, ..instance });
        }
        part_scene.skins =
            self.skins.iter().filter_map(|skin| Some(Skin { mesh: mesh_map[skin.mesh]?, ..skin.clone() })).collect();
        part_scene.morphs = self
            .morphs
            .iter()
            .filter_map(|morph| Some(Morph { mesh: mesh_map[morph.mesh]?, ..morph.clone() }))
            .collect();
        part_scene
    }

    /// The scene at `time` seconds into `animation` (looped over its duration), standing still:
    /// its instances where the animation puts their nodes, its skinned meshes posed by their
    /// joints there. `None`: at rest.
    pub fn posed(&self, animation: Option<&Animation>, time: f32) -> Scene {
        let mut posed = self.clone();
        for (instance, transform) in posed.instances.iter_mut().zip(self.pose(animation, time)) {
            instance.transform = transform;
        }
        let mut morphed = Vec::new();
        for morph in &self.morphs {
            let Some(animation) = animation else { continue };
            let channel = animation.weights.iter().find(|channel| channel.node == morph.node);
            if let (Some(channel), Some(mesh)) = (channel, posed.meshes.get_mut(morph.mesh)) {
                morph.blend_into(&channel.sample(animation.looped(time)), mesh);
                morphed.push(morph.mesh);
            }
        }
        let world = self.node_world_transforms(animation, time);
        for skin in &self.skins {
            let Some(mesh) = posed.meshes.get_mut(skin.mesh) else { continue };
            if morphed.contains(&skin.mesh) {
                // Skinned from the blend of this time (model space) rather than the bound pose.
                let bound = mesh.primitives.iter().map(|p| p.vertices.clone()).collect();
                Skin { bound, ..skin.clone() }.pose_into(&world, mesh);
            } else {
                skin.pose_into(&world, mesh);
            }
        }
        posed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(property: AnimatedProperty, interpolation: Interpolation, values: Vec<Vec4>) -> Channel {
        Channel { node: 0, property, interpolation, times: vec![0.0, 2.0], values }
    }

    #[test]
    fn linear_step_and_cubic_channels_interpolate_as_gltf_says() {
        let linear = channel(
            AnimatedProperty::Translation,
            Interpolation::Linear,
            vec![Vec4::ZERO, Vec4::new(4.0, 0.0, 0.0, 0.0)],
        );
        assert_eq!(linear.sample(0.5).x, 1.0);
        assert_eq!(linear.sample(-1.0).x, 0.0);
        assert_eq!(linear.sample(9.0).x, 4.0);
        let step = Channel { interpolation: Interpolation::Step, ..linear.clone() };
        assert_eq!(step.sample(1.9).x, 0.0);
        // Zero tangents: the Hermite curve is smoothstep between the values.
        let cubic = channel(
            AnimatedProperty::Translation,
            Interpolation::CubicSpline,
            vec![Vec4::ZERO, Vec4::ZERO, Vec4::ZERO, Vec4::ZERO, Vec4::new(4.0, 0.0, 0.0, 0.0), Vec4::ZERO],
        );
        let s: f32 = 0.25;
        assert!((cubic.sample(0.5).x - 4.0 * (3.0 * s * s - 2.0 * s * s * s)).abs() < 1e-6);
        let half_turn = Quat::from_rotation_y(std::f32::consts::PI * 0.999);
        let rotation = channel(
            AnimatedProperty::Rotation,
            Interpolation::Linear,
            vec![Vec4::from(Quat::IDENTITY), Vec4::from(half_turn)],
        );
        let halfway = Quat::from_vec4(rotation.sample(1.0));
        let expected = Quat::from_rotation_y(std::f32::consts::PI * 0.4995);
        assert!(halfway.angle_between(expected) < 1e-3, "slerp, not a normalised lerp");
    }

    #[test]
    fn bad_channels_are_refused_with_the_reason() {
        let mut c = channel(AnimatedProperty::Scale, Interpolation::Linear, vec![Vec4::ONE, Vec4::ONE]);
        assert!(c.validate(1).is_ok());
        assert!(c.validate(0).unwrap_err().contains("node 0"));
        c.times = vec![1.0, 1.0];
        assert!(c.validate(1).unwrap_err().contains("increasing"));
        c.times = vec![0.0, 1.0];
        c.values.pop();
        assert!(c.validate(1).unwrap_err().contains("1 values for 2"));
    }

    #[test]
    fn posing_follows_the_hierarchy_and_splitting_keeps_what_each_part_uses() {
        let mut scene = crate::scene::cornell::cornell_box();
        let node = |name: &str, parent, translation| SceneNode {
            name: name.into(),
            parent,
            translation,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        };
        scene.nodes = vec![node("arm", None, Vec3::X), node("hand", Some(0), Vec3::Y)];
        scene.instances[1].node = Some(1);
        let animation = Animation {
            name: "wave".into(),
            channels: vec![channel(
                AnimatedProperty::Translation,
                Interpolation::Linear,
                vec![Vec4::new(1.0, 0.0, 0.0, 0.0), Vec4::new(3.0, 0.0, 0.0, 0.0)],
            )],
            weights: Vec::new(),
        };
        let pose = scene.pose(Some(&animation), 1.0);
        assert_eq!(pose[1].transform_point3(Vec3::ZERO), Vec3::new(2.0, 1.0, 0.0), "parent moved, child follows");
        assert_eq!(pose[0], scene.instances[0].transform, "instances without a node stay put");
        let (fixed, dynamic) = scene.split_dynamic(&[], Some(&animation)).expect("split");
        assert_eq!((fixed.instances.len(), dynamic.instances.len()), (scene.instances.len() - 1, 1));
        assert_eq!(dynamic.meshes.len(), 1);
        assert!(dynamic.materials.len() <= dynamic.meshes[0].primitives.len());
        let (_, named) = scene.split_dynamic(&["arm".into()], None).expect("split by name");
        assert_eq!(named.instances.len(), 1, "a child of a named node is dynamic");
        let error = scene.split_dynamic(&["leg".into()], None).unwrap_err().to_string();
        assert!(error.contains("'leg'") && error.contains("arm, hand"), "{error}");
    }
}
