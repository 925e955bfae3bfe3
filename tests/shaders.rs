//! Every embedded SPIR-V module passes the SPIR-V validator; every GPU struct's Rust twin has
//! the same member names at the same offsets as the GLSL that the shaders were built from; every
//! module's descriptors reflect to types voxgi binds, each set and binding once; and a pipeline
//! layout that disagrees with its shader's descriptors is refused when the pipeline is made.

mod common;

use std::collections::HashMap;
use std::mem::offset_of;

use voxgi::gi::{FrameConstants, GpuLight, GpuLightView};
use voxgi::passes::bounce::BouncePush;
use voxgi::passes::cone_trace::{ConePush, GpuCone};
use voxgi::passes::dense_mips::{DenseMipPush, DenseOpacityPush};
use voxgi::passes::exposure::{ExposurePush, ExposureReading};
use voxgi::passes::gbuffer::DrawPush;
use voxgi::passes::inject::InjectStats;
use voxgi::passes::octree::{DispatchArgs, OctreeLevel, OctreePush, OctreeState};
use voxgi::passes::radiance::RadiancePush;
use voxgi::passes::raycast::{RaycastHit, RaycastPush, RaycastRay};
use voxgi::passes::temporal::TemporalPush;
use voxgi::passes::triangle_split::SplitUnit;
use voxgi::passes::voxelize::{VoxelFragment, VoxelizeParams, VoxelizePush, VoxelizeStats};
use voxgi::scene::GpuMaterial;
use voxgi::shaders;

#[test]
fn every_module_passes_spirv_val() {
    let dir = std::env::temp_dir().join(format!("voxgi-spirv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    assert!(!shaders::ALL.is_empty());
    for (name, spirv) in shaders::ALL {
        let path = dir.join(format!("{name}.spv"));
        std::fs::write(&path, spirv).expect("write module");
        let output = std::process::Command::new("spirv-val")
            .args(["--target-env", "vulkan1.3"])
            .arg(&path)
            .output()
            .expect("spirv-val runs (Debian package spirv-tools)");
        assert!(output.status.success(), "{name}: {}", String::from_utf8_lossy(&output.stderr));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Struct layouts declared in a SPIR-V module: name → (member names, member offsets), plus the
/// array strides of (sized or runtime) arrays of each struct.
#[derive(Default)]
struct Layouts {
    structs: HashMap<String, (Vec<String>, Vec<u32>)>,
    array_strides: HashMap<String, u32>,
}

fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).take_while(|&b| b != 0).collect();
    String::from_utf8(bytes).expect("UTF-8 name")
}

fn reflect(spirv: &[u8]) -> Layouts {
    const OP_NAME: u32 = 5;
    const OP_MEMBER_NAME: u32 = 6;
    const OP_TYPE_ARRAY: u32 = 28;
    const OP_TYPE_RUNTIME_ARRAY: u32 = 29;
    const OP_DECORATE: u32 = 71;
    const OP_MEMBER_DECORATE: u32 = 72;
    const DECORATION_ARRAY_STRIDE: u32 = 6;
    const DECORATION_OFFSET: u32 = 35;
    let words: Vec<u32> = spirv.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    let mut names = HashMap::new();
    let mut member_names: HashMap<u32, Vec<(u32, String)>> = HashMap::new();
    let mut offsets: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    let mut strides = HashMap::new();
    let mut arrays = Vec::new();
    let mut at = 5;
    while at < words.len() {
        let (count, opcode) = ((words[at] >> 16) as usize, words[at] & 0xffff);
        let operands = &words[at + 1..at + count];
        match opcode {
            OP_NAME => {
                names.insert(operands[0], literal_string(&operands[1..]));
            }
            OP_MEMBER_NAME => {
                member_names.entry(operands[0]).or_default().push((operands[1], literal_string(&operands[2..])))
            }
            OP_MEMBER_DECORATE if operands[2] == DECORATION_OFFSET => {
                offsets.entry(operands[0]).or_default().push((operands[1], operands[3]))
            }
            OP_DECORATE if operands[1] == DECORATION_ARRAY_STRIDE => {
                strides.insert(operands[0], operands[2]);
            }
            OP_TYPE_ARRAY | OP_TYPE_RUNTIME_ARRAY => arrays.push((operands[0], operands[1])),
            _ => {}
        }
        at += count.max(1);
    }
    let mut layouts = Layouts::default();
    for (id, mut members) in member_names {
        let (Some(name), Some(mut member_offsets)) = (names.get(&id), offsets.remove(&id)) else { continue };
        members.sort();
        member_offsets.sort();
        layouts.structs.insert(
            name.clone(),
            (members.into_iter().map(|(_, n)| n).collect(), member_offsets.into_iter().map(|(_, o)| o).collect()),
        );
    }
    for (array, element) in arrays {
        if let (Some(name), Some(&stride)) = (names.get(&element), strides.get(&array)) {
            layouts.array_strides.insert(name.clone(), stride);
        }
    }
    layouts
}

macro_rules! rust_layout {
    ($ty:ty, $($field:ident),+ $(,)?) => {
        (vec![$(stringify!($field).to_string()),+], vec![$(offset_of!($ty, $field) as u32),+])
    };
}

/// `ConePush`'s members as GLSL declares them.
fn cone_push_layout() -> (Vec<String>, Vec<u32>) {
    rust_layout!(
        ConePush,
        gather_radiance,
        faces,
        opacity_only,
        dynamic_faces,
        dynamic_opacity_only,
        dynamic_shift,
        packed_radiance,
        dynamic_levels_above,
        nodes,
        sky,
        pad3,
        dynamic_offset
    )
}

/// `BouncePush` as GLSL declares it: `ConePush`'s members, then the leaves' arrays.
fn bounce_push_layout() -> (Vec<String>, Vec<u32>) {
    let (mut names, mut offsets) = cone_push_layout();
    let cone = offset_of!(BouncePush, cone) as u32;
    offsets.iter_mut().for_each(|offset| *offset += cone);
    let (more_names, more_offsets) =
        rust_layout!(BouncePush, node_cells, leaf_surfaces, leaf_direct, lobe_direct, leaf_radiance, leaf_lobes);
    names.extend(more_names);
    offsets.extend(more_offsets);
    (names, offsets)
}

#[test]
fn rust_structs_match_their_glsl_twins() {
    let expected = [
        (
            "VoxelizeParams",
            rust_layout!(
                VoxelizeParams,
                resolution,
                emission_scale,
                fragment_capacity,
                pad0,
                fragments,
                surface_sums,
                emission_sums
            ),
        ),
        ("GpuMaterial", rust_layout!(GpuMaterial, base_color, emissive, alpha_cutoff, alpha_mode, metallic, roughness)),
        (
            "VoxelizeStats",
            rust_layout!(
                VoxelizeStats,
                zero_area_triangles,
                enlargement_fallbacks,
                column_overflows,
                cas_exhausted,
                count_saturated,
                fragment_count,
                pad1,
                pad2
            ),
        ),
        (
            "VoxelizePush",
            rust_layout!(
                VoxelizePush,
                model_to_grid,
                normal_to_world,
                material_index,
                first_index,
                triangle_count,
                vertex_offset,
                split_side,
                shared_side,
                split_unit
            ),
        ),
        (
            "SplitUnit",
            rust_layout!(
                SplitUnit,
                large_index_count,
                instance_count,
                large_first_index,
                vertex_offset,
                first_instance,
                shared_groups,
                shared_groups_y,
                shared_groups_z,
                small_count,
                shared_count,
                shared_triangles,
                large_indices
            ),
        ),
        ("VoxelFragment", rust_layout!(VoxelFragment, position, albedo, normal, emission)),
        ("OctreeLevel", rust_layout!(OctreeLevel, first_node, node_count, pad0, pad1)),
        ("DispatchArgs", rust_layout!(DispatchArgs, x, y, z, pad)),
        (
            "OctreeState",
            rust_layout!(
                OctreeState,
                tile_count,
                fragment_count,
                crowded_leaves,
                pad1,
                fragment_dispatch,
                crowded_dispatch,
                levels,
                level_dispatch
            ),
        ),
        (
            "OctreePush",
            rust_layout!(
                OctreePush,
                level,
                leaf_level,
                tile_capacity,
                fragment_capacity,
                leaf_capacity,
                brick_flags,
                attributes,
                keeps_surfaces,
                nodes,
                occupancy,
                node_values,
                leaf_count_albedo,
                leaf_normal,
                leaf_emission,
                leaf_crowded,
                crowded_fragments,
                node_cells,
                node_opacity,
                leaf_emitted,
                node_index
            ),
        ),
        ("RaycastRay", rust_layout!(RaycastRay, origin, level, direction, max_t)),
        ("RaycastHit", rust_layout!(RaycastHit, t, node, level, steps, cell_x, cell_y, cell_z, exhausted)),
        ("RaycastPush", rust_layout!(RaycastPush, ray_count, leaf_level, nodes)),
        ("DenseMipPush", rust_layout!(DenseMipPush, level, leaf_level, running_mean, sum_fields)),
        ("DenseOpacityPush", rust_layout!(DenseOpacityPush, level, leaf_level)),
        (
            "FrameConstants",
            rust_layout!(
                FrameConstants,
                view_proj,
                inverse_view_proj,
                camera_position,
                grid_origin,
                width,
                height,
                leaf_level,
                light_count,
                cone_offset,
                step_fraction,
                max_distance,
                ao_radius,
                cone_count,
                output_kind,
                exposure,
                emission_scale,
                terms,
                voxel_level,
                radiance_scale,
                cone_flags,
                specular_offset,
                sky_scale,
                orthographic,
                pad2
            ),
        ),
        (
            "GpuLight",
            rust_layout!(
                GpuLight,
                position,
                kind,
                direction,
                range,
                intensity,
                first_view,
                spot_scale,
                spot_offset,
                view_count,
                size
            ),
        ),
        (
            "GpuLightView",
            rust_layout!(
                GpuLightView,
                view_proj,
                inverse_view_proj,
                eye,
                forward,
                texel_scale,
                perspective,
                light,
                pad0
            ),
        ),
        ("DrawPush", rust_layout!(DrawPush, model, normal_to_world, view)),
        (
            "RadiancePush",
            rust_layout!(
                RadiancePush,
                grid_origin,
                view,
                light,
                map_size,
                leaf_level,
                level,
                emission_scale,
                faces,
                face,
                running_mean,
                radiance_scale,
                leaf_emitted,
                node_cells,
                leaf_radiance,
                interior_radiance,
                first_texel,
                sum_set,
                sum_sets,
                sum_stride,
                flags,
                sum_scale,
                changed_box
            ),
        ),
        ("InjectStats", rust_layout!(InjectStats, texels, outside_volume, missed_voxel, sums_clamped)),
        ("GpuCone", rust_layout!(GpuCone, direction, weight)),
        ("ConePush", cone_push_layout()),
        ("BouncePush", bounce_push_layout()),
        ("TemporalPush", rust_layout!(TemporalPush, history_view_proj, blend, flags, pad0, pad1)),
        ("ExposureReading", rust_layout!(ExposureReading, ev, multiplier, mean_log2_luminance, pixels)),
        ("ExposurePush", rust_layout!(ExposurePush, adaptation, has_last)),
    ];
    let mut seen = HashMap::new();
    for (module, spirv) in shaders::ALL {
        let layouts = reflect(spirv);
        for (name, rust) in &expected {
            if let Some(glsl) = layouts.structs.get(*name) {
                assert_eq!(glsl, rust, "{name} in {module}: GLSL (names, offsets) vs Rust");
                *seen.entry(*name).or_insert(0) += 1;
            }
        }
        for (name, size) in [("GpuLight", size_of::<GpuLight>()), ("GpuLightView", size_of::<GpuLightView>())] {
            if let Some(&stride) = layouts.array_strides.get(name) {
                assert_eq!(stride as usize, size, "{name} array stride in {module}");
                *seen.entry(name).or_insert(0) += 1;
            }
        }
    }
    for name in expected.iter().map(|(name, _)| *name).chain(["GpuLight", "GpuLightView"]) {
        assert!(seen.contains_key(name), "no shader declares {name}: the check would be vacuous");
    }
}

#[test]
fn every_shader_declares_descriptors_voxgi_binds_once_each() {
    let mut declared = 0;
    for (module, spirv) in shaders::ALL {
        let bindings = voxgi::vk::reflect::shader_bindings(spirv).unwrap_or_else(|e| panic!("{module}: {e}"));
        let mut places: Vec<(u32, u32)> = bindings.iter().map(|b| (b.set, b.binding)).collect();
        places.sort();
        let count = places.len();
        places.dedup();
        assert_eq!(places.len(), count, "{module} declares a set and binding twice: {bindings:?}");
        declared += count;
    }
    assert!(declared > 100, "only {declared} descriptors reflected: the reflection would be vacuous");
}

/// The pipeline helpers check a shader's descriptors against its layout when they make the
/// pipeline: the composite's own layout passes; the same layout with binding 1 a storage image
/// instead of a sampler (a binding renumbered on one side) is refused, naming the shader, the
/// binding and both types. Every pipeline voxgi makes goes through the same check, so every GPU
/// test that makes a pipeline fails on such drift.
#[test]
fn a_layout_that_disagrees_with_its_shader_is_refused_when_the_pipeline_is_made() {
    use ash::vk;
    use voxgi::vk::pipeline::{compute_bindings, compute_pipeline, descriptor_set_layout, pipeline_layout};
    let ctx = common::context();
    let gpu = ctx.gpu();
    let (uniform, sampled, storage) = (
        vk::DescriptorType::UNIFORM_BUFFER,
        vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        vk::DescriptorType::STORAGE_IMAGE,
    );
    let right = [uniform, sampled, sampled, sampled, sampled, storage, storage, storage, storage, storage, sampled];
    let mut wrong = right;
    wrong[1] = storage;
    let made = |kinds: &[vk::DescriptorType]| {
        let set = descriptor_set_layout(gpu, &compute_bindings(kinds)).expect("set layout");
        let layout = pipeline_layout(gpu, &[set], &[]).expect("pipeline layout");
        let pipeline = compute_pipeline(gpu, layout, shaders::COMPOSITE_COMP);
        // SAFETY: nothing uses these objects; the pipeline, if made, is destroyed first.
        unsafe {
            if let Ok(pipeline) = pipeline {
                gpu.device.destroy_pipeline(pipeline, None);
            }
            gpu.device.destroy_pipeline_layout(layout, None);
            gpu.device.destroy_descriptor_set_layout(set, None);
        }
        pipeline.map(|_| ())
    };
    made(&right).expect("the composite's own layout");
    let refused = made(&wrong).expect_err("a storage image where the shader samples").to_string();
    assert!(refused.contains("composite.comp") && refused.contains("binding 1"), "{refused}");
    assert!(refused.contains("COMBINED_IMAGE_SAMPLER") && refused.contains("STORAGE_IMAGE"), "{refused}");
    common::assert_no_validation_errors(&ctx);
}
