//! A frame records only the passes its output and its scene need, allocates nothing else, says
//! why it skipped the rest, and redoes only what changed: counted from the pass list. A sky map
//! is uploaded only for frames that gather light from it.

mod common;

use common::gi::{Frame, recorded, render};
use common::*;
use glam::{Vec3, Vec4};
use voxgi::gi::{
    FinalTerms, FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, SkySource, StructureKind,
    VoxelBuilders, VoxelScene, VoxelSettings,
};
use voxgi::scene::{Camera, Light, Material, Scene, Sky, cornell};
use voxgi::vk::record_and_wait;

fn voxels() -> VoxelSettings {
    VoxelSettings { resolution: 32, ..Default::default() }
}

fn settings(output: Output) -> RenderSettings {
    RenderSettings { width: 32, height: 32, output, shadow_map_size: 64, ..Default::default() }
}

fn frame_of(ctx: &voxgi::vk::Context, scene: &Scene, output: Output) -> Frame {
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    render(ctx, scene, &voxels(), &camera, &settings(output))
}

/// Asserts two frames are the same to the bit (every injection sum is fixed point).
fn assert_same_frame(a: &Frame, b: &Frame) {
    let peak = a.report.linear.iter().flatten().fold(0f32, |m, v| m.max(v.abs()));
    let difference = a
        .report
        .linear
        .iter()
        .zip(&b.report.linear)
        .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
        .fold(0f32, f32::max);
    assert!(peak > 0.0 && difference == 0.0, "frames differ by {difference} (peak {peak})");
}

#[test]
fn ao_alone_records_no_light_and_allocates_no_radiance() {
    let ctx = context();
    let frame = frame_of(&ctx, &cornell::cornell_box(), Output::Ao);
    assert_eq!(frame.recorded(), ["g-buffer", "cones: AO", "diffuse filter", "composite"], "{:?}", frame.report.passes);
    for skipped in ["light views", "direct light", "light injection and radiance filter", "cones: specular"] {
        let reason = frame.skip_reason(skipped).unwrap_or_else(|| panic!("{skipped} is not noted as skipped"));
        assert!(reason.contains("Ao needs"), "{skipped}: {reason}");
    }
    let lighting = &frame.report.lighting;
    assert!(!lighting.has_radiance() && lighting.maps().is_none(), "AO allocates no radiance and no light maps");
    assert_eq!(lighting.bytes(), 0);
    let targets = &frame.report.frame;
    assert!(targets.direct.is_none() && targets.specular.is_none(), "no direct or specular images for AO");
}

#[test]
fn a_scene_without_emitters_records_no_emission_injection() {
    let ctx = context();
    let with = frame_of(&ctx, &cornell::cornell_box(), Output::Final);
    assert!(with.recorded().contains(&"radiance: emission"));
    let mut dark = cornell::cornell_box();
    for material in &mut dark.materials {
        material.emissive = Vec3::ZERO;
    }
    let without = frame_of(&ctx, &dark, Output::Final);
    assert!(!without.recorded().contains(&"radiance: emission"));
    assert_eq!(without.skip_reason("radiance: emission").as_deref(), Some("no emissive material"));
    assert!(without.report.frame.gbuffer.as_ref().is_some_and(|g| g.emission.is_none()), "no emission target either");
    assert_eq!(with.recorded().len(), without.recorded().len() + 1, "the emission pass is the only difference");
}

#[test]
fn rough_scenes_skip_the_specular_cone_and_smooth_ones_record_it() {
    let ctx = context();
    let rough = frame_of(&ctx, &cornell::cornell_box(), Output::Final);
    let reason = rough.skip_reason("cones: specular").expect("specular noted as skipped");
    assert!(reason.contains("rough") && reason.contains("0.9"), "{reason}");
    assert!(rough.report.frame.specular.is_none(), "no specular image is allocated");
    let mut smooth = cornell::cornell_box();
    smooth.materials.push(Material { base_color: Vec4::ONE, roughness: 0.3, ..Default::default() });
    smooth.meshes[0].primitives[0].material = smooth.materials.len() - 1;
    let frame = frame_of(&ctx, &smooth, Output::Final);
    assert!(frame.recorded().contains(&"cones: specular"), "{:?}", frame.report.passes);
}

/// What a test that records its frames itself holds: the Cornell box, its voxel scene at
/// [`voxels`], the builders (for more scenes), a renderer, frame targets and a profiler.
struct FrameRig {
    scene: Scene,
    builders: VoxelBuilders,
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
    renderer: GiRenderer,
    targets: FrameTargets,
    profiler: voxgi::vk::Profiler,
}

fn frame_rig(gpu: &std::sync::Arc<voxgi::vk::Gpu>) -> FrameRig {
    let scene = cornell::cornell_box();
    let builders = VoxelBuilders::new(gpu).expect("builders");
    let voxel_scene = VoxelScene::build(gpu, &builders, &scene, &voxels()).expect("voxel scene");
    FrameRig {
        scene,
        builders,
        voxel_scene,
        lighting: SceneLighting::default(),
        renderer: GiRenderer::new(gpu).expect("renderer"),
        targets: FrameTargets::new(gpu).expect("frame"),
        profiler: voxgi::vk::Profiler::new(gpu).expect("profiler"),
    }
}

#[test]
fn a_moving_light_reinjects_and_a_moving_camera_reruns_only_the_per_pixel_passes() {
    let ctx = context();
    let gpu = ctx.gpu();
    let FrameRig { scene, voxel_scene, mut lighting, renderer, mut targets, mut profiler, .. } = frame_rig(gpu);
    let mut frame_with_stride = |camera: &Camera, lights: &[Light], injection_stride: u32| {
        let settings = RenderSettings {
            lights: LightSource::Custom(lights.to_vec()),
            injection_stride,
            ..settings(Output::Final)
        };
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, &mut lighting, &mut targets, camera, &settings)
        })
        .expect("frame")
        .1
    };
    let mut frame = |camera: &Camera, lights: &[Light]| frame_with_stride(camera, lights, 1);
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let lamp = scene.lights.clone();
    let per_pixel = ["g-buffer", "direct light", "cones: AO + indirect diffuse", "diffuse filter", "composite"];

    let first = frame(&camera, &lamp);
    let light_dependent =
        ["light views (6 x 64^2)", "radiance: leaves", "radiance: emission", "radiance: resolve light 0 ('lamp')"];
    for pass in light_dependent {
        assert!(recorded(&first).contains(&pass), "first frame lacks {pass}: {first:?}");
    }
    let steady = frame(&camera, &lamp);
    assert_eq!(recorded(&steady), per_pixel, "nothing changed: {steady:?}");

    let moved = Camera { position: camera.position + Vec3::new(0.3, 0.1, 0.0), ..camera.clone() };
    assert_eq!(recorded(&frame(&moved, &lamp)), per_pixel, "the camera moved");

    let mut shifted = lamp.clone();
    shifted[0].position += Vec3::new(0.2, -0.1, 0.1);
    let relit = frame(&moved, &shifted);
    for pass in light_dependent {
        assert!(recorded(&relit).contains(&pass), "a moved light redoes {pass}: {relit:?}");
    }
    assert_eq!(recorded(&relit).len(), recorded(&first).len(), "the same passes as the first frame");

    // Another injection stride renders smaller injection maps apart from the shadow maps and
    // re-injects from them; after that, nothing changed.
    let restrided = frame_with_stride(&moved, &shifted, 2);
    for pass in ["light views (6 x 64^2, injection 32^2)", "radiance: resolve light 0 ('lamp')"] {
        assert!(recorded(&restrided).contains(&pass), "a new stride redoes {pass}: {restrided:?}");
    }
    assert_eq!(recorded(&frame_with_stride(&moved, &shifted, 2)), per_pixel, "nothing changed");
    assert_no_validation_errors(&ctx);
}

#[test]
fn a_sky_is_uploaded_only_for_frames_that_gather_light_and_redoes_no_light_pass() {
    let ctx = context();
    let gpu = ctx.gpu();
    let FrameRig { scene, voxel_scene, mut lighting, renderer, mut targets, mut profiler, .. } = frame_rig(gpu);
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let sky = Sky::uniform(Vec3::new(0.2, 0.3, 0.5)).expect("sky");
    let mut frame = |lighting: &mut SceneLighting, output: Output, sky: Option<&Sky>| {
        let sky = sky.cloned().map_or(SkySource::None, SkySource::Custom);
        let settings = RenderSettings { sky, ..settings(output) };
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, lighting, &mut targets, &camera, &settings)
        })
        .expect("frame")
        .1
    };
    frame(&mut lighting, Output::Ao, Some(&sky));
    assert!(!lighting.has_sky() && lighting.bytes() == 0, "AO gathers no sky");
    frame(&mut lighting, Output::Final, None);
    let without = lighting.bytes();
    assert!(!lighting.has_sky());
    frame(&mut lighting, Output::Final, Some(&sky));
    assert!(lighting.has_sky() && lighting.bytes() > without, "the final frame gathers the sky");
    // The sky is not in the voxels: another intensity or another sky reruns the per-pixel
    // passes alone.
    let per_pixel = ["g-buffer", "direct light", "cones: AO + indirect diffuse", "diffuse filter", "composite"];
    let brighter = sky.clone().with_intensity(3.0);
    assert_eq!(recorded(&frame(&mut lighting, Output::Final, Some(&brighter))), per_pixel);
    let other = Sky::uniform(Vec3::ONE).expect("sky");
    assert_eq!(recorded(&frame(&mut lighting, Output::Final, Some(&other))), per_pixel);
    frame(&mut lighting, Output::Final, None);
    assert!(!lighting.has_sky() && lighting.bytes() == without, "a frame without a sky keeps none");
    assert_no_validation_errors(&ctx);
}

#[test]
fn packed_radiance_halves_the_radiance_bricks_and_refilters() {
    let ctx = context();
    let gpu = ctx.gpu();
    let FrameRig { scene, builders, voxel_scene, mut lighting, renderer, mut targets, mut profiler } = frame_rig(gpu);
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let mut frame = |lighting: &mut SceneLighting, packed_radiance: bool| {
        // Packed radiance keeps no lit-side lobes (its format holds no signed lobe): both
        // frames go without, so that the bricks' format is all that changes.
        let settings = RenderSettings { packed_radiance, lit_side_lobes: false, ..settings(Output::Final) };
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, lighting, &mut targets, &camera, &settings)
        })
        .expect("frame")
        .1
    };
    // (all radiance storage, its bricks) in bytes
    let storage = |lighting: &SceneLighting| {
        let radiance = lighting.radiance().expect("the final image gathers radiance");
        (radiance.bytes(), radiance.traced_image().bytes())
    };
    frame(&mut lighting, false);
    let (rgba16f_total, rgba16f_bricks) = storage(&lighting);
    let packed = frame(&mut lighting, true);
    for pass in ["radiance: resolve light 0 ('lamp')", "radiance L0: bricks", "cones: AO + indirect diffuse"] {
        assert!(recorded(&packed).contains(&pass), "packing the bricks redoes {pass}: {packed:?}");
    }
    let (packed_total, packed_bricks) = storage(&lighting);
    // 4 bytes a texel instead of 8; nothing else of the storage changes.
    assert_eq!((packed_bricks * 2, rgba16f_total - packed_total), (rgba16f_bricks, rgba16f_bricks / 2));
    let per_pixel = ["g-buffer", "direct light", "cones: AO + indirect diffuse", "diffuse filter", "composite"];
    assert_eq!(recorded(&frame(&mut lighting, true)), per_pixel, "nothing changed");
    assert_no_validation_errors(&ctx);

    // The dense grid's lattice has no packed form: refused by name, not ignored.
    let dense = VoxelSettings { structure: StructureKind::Dense, ..voxels() };
    let dense_scene = VoxelScene::build(gpu, &builders, &scene, &dense).expect("dense voxel scene");
    let settings = RenderSettings { packed_radiance: true, ..settings(Output::Final) };
    let refused = record_and_wait(gpu, &mut voxgi::vk::Profiler::new(gpu).expect("profiler"), |list| {
        renderer.record_frame(list, &dense_scene, &mut SceneLighting::default(), &mut targets, &camera, &settings)
    })
    .expect_err("packed radiance on a dense grid")
    .to_string();
    assert!(refused.contains("packed radiance") && refused.contains("octree"), "{refused}");
    assert_no_validation_errors(&ctx);
}

#[test]
fn lit_side_lobes_are_allocated_only_where_kept() {
    use voxgi::passes::radiance::RadianceStorage;
    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    for lit_side_lobes in [true, false] {
        let settings = RenderSettings { lit_side_lobes, ..settings(Output::Indirect) };
        let frame = render(&ctx, &scene, &voxels(), &camera, &settings);
        let Some(RadianceStorage::Octree(radiance)) = frame.report.lighting.radiance() else {
            panic!("octree radiance")
        };
        let leaves = radiance.leaf_radiance.size / 16;
        let lobe_sums = radiance.accumulators.lobe.size;
        let sums = radiance.accumulators.weight.size;
        // With lobes: a seventh value per node, a lobe per leaf and three sums per sum; without,
        // six values and one placeholder value each (one 64-bit fixed-point sum).
        assert_eq!(sums, radiance.accumulators.slots * 8, "a 64-bit sum per slot");
        let expected = if lit_side_lobes { (7, leaves * 16, 3 * sums) } else { (6, 16, 8) };
        assert_eq!((radiance.faces, radiance.leaf_lobes.size, lobe_sums), expected, "lobes {lit_side_lobes}");
    }
    assert_no_validation_errors(&ctx);
}

#[test]
fn final_terms_that_are_off_are_not_computed_and_add_nothing() {
    let ctx = context();
    let mut dark = cornell::cornell_box();
    for material in &mut dark.materials {
        material.emissive = Vec3::ZERO;
    }
    let camera = Camera::framing(&dark.bounds(), 45f32.to_radians(), 1.0);
    let direct = render(&ctx, &dark, &voxels(), &camera, &settings(Output::Direct));
    let terms = FinalTerms { ao: true, indirect: false, specular: false };
    let bare = render(&ctx, &dark, &voxels(), &camera, &RenderSettings { terms, ..settings(Output::Final) });
    let recorded = bare.recorded();
    assert!(!recorded.iter().any(|p| p.starts_with("cones") || p.starts_with("radiance")), "{recorded:?}");
    assert!(recorded.contains(&"direct light") && recorded.contains(&"composite"), "{recorded:?}");
    let reason = bare.skip_reason("cones: AO + indirect diffuse").expect("the cones are noted as skipped");
    assert!(reason.contains("Final without indirect, specular"), "{reason}");
    assert!(bare.report.frame.diffuse.is_none() && !bare.report.lighting.has_radiance());
    // Without emission, indirect and specular light the final image is the direct light.
    let differing = (0..direct.report.linear.len())
        .filter(|&i| {
            let (a, b) = (direct.report.linear[i], bare.report.linear[i]);
            (0..3).any(|c| !(a[c] == b[c] || (a[c].is_nan() && b[c].is_nan())))
        })
        .count();
    assert_eq!(differing, 0, "pixels where final-without-indirect differs from direct");

    // AO off with indirect on: the cones run, and the image is direct + unoccluded indirect, the
    // albedo times the light the cones gathered.
    let no_ao = FinalTerms { ao: false, indirect: true, specular: false };
    let open = render(&ctx, &dark, &voxels(), &camera, &RenderSettings { terms: no_ao, ..settings(Output::Final) });
    let full = render(&ctx, &dark, &voxels(), &camera, &settings(Output::Final));
    let albedo = render(&ctx, &dark, &voxels(), &camera, &settings(Output::Albedo));
    let diffuse: Vec<[f32; 4]> = open.report.frame.diffuse.as_ref().expect("cones ran").download().expect("read");
    let mut brighter = 0;
    for (i, d) in diffuse.iter().enumerate() {
        let (o, f, direct) = (open.report.linear[i], full.report.linear[i], direct.report.linear[i]);
        if o[0].is_nan() {
            continue;
        }
        let rho = albedo.report.linear[i];
        for c in 0..3 {
            assert!(
                (o[c] - (direct[c] + rho[c] * d[c])).abs() <= 1e-5 * (1.0 + o[c].abs()),
                "pixel {i}: {o:?} vs {direct:?} + {rho:?} x {d:?}"
            );
        }
        brighter += usize::from(o[0] > f[0] + 1e-6);
    }
    assert!(brighter > 0, "leaving AO out brightens occluded pixels");
}

#[test]
fn the_octree_build_scratch_is_given_back_and_frames_never_read_it() {
    use voxgi::gi::VoxelStructure;
    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let kept_settings = VoxelSettings { keep_build_scratch: true, ..voxels() };
    let kept = render(&ctx, &scene, &kept_settings, &camera, &settings(Output::Final));
    let released = frame_of(&ctx, &scene, Output::Final);
    let scratch = |voxel_scene: &VoxelScene| match &voxel_scene.structure {
        VoxelStructure::Octree { octree, voxels, .. } => {
            (octree.has_scratch(), voxels.fragment_buffer().is_some(), voxel_scene.build_scratch_bytes())
        }
        VoxelStructure::Dense { .. } => panic!("the default structure is the octree"),
    };
    let (kept_has, kept_fragments, kept_bytes) = scratch(&kept.report.voxel_scene);
    assert!(kept_has && kept_fragments && kept_bytes > 0, "kept on request");
    assert_eq!(scratch(&released.report.voxel_scene), (false, false, 0), "given back by default");
    assert_eq!(kept.report.structure_bytes, released.report.structure_bytes + kept_bytes);

    // Tracing, injection and the radiance filter read nothing the scratch held.
    assert_same_frame(&kept, &released);

    // Recording the build again needs the scratch back, and says so.
    let gpu = ctx.gpu();
    let builders = VoxelBuilders::new(gpu).expect("builders");
    let mut voxel_scene = released.report.voxel_scene;
    let mut profiler = voxgi::vk::Profiler::new(gpu).expect("profiler");
    let refused = record_and_wait(gpu, &mut profiler, |list| voxel_scene.record_build(list, &builders));
    let message = refused.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("keep_build_scratch"), "{message}");
    voxel_scene.restore_build_scratch().expect("scratch again");
    record_and_wait(gpu, &mut profiler, |list| voxel_scene.record_build(list, &builders)).expect("rebuilt");
    // Through the newly allocated fragment list, the same octree as the kept scene's.
    let levels = |voxel_scene: &VoxelScene| match &voxel_scene.structure {
        VoxelStructure::Octree { octree, .. } => octree.read_state().expect("octree state").levels,
        VoxelStructure::Dense { .. } => panic!("the default structure is the octree"),
    };
    assert_eq!(levels(&voxel_scene), levels(&kept.report.voxel_scene), "the rebuilt octree's levels");
    assert_eq!(
        voxel_scene.voxels().read_stats().expect("stats").fragment_count,
        kept.report.voxel_scene.stats.fragment_count
    );
    voxel_scene.rebuild(gpu, &builders, &mut profiler).expect("rebuild");
    assert_eq!(
        scratch(&voxel_scene),
        (false, false, 0),
        "a rebuild allocates the scratch for itself and gives it back"
    );
    assert_no_validation_errors(&ctx);
}

#[test]
fn the_gi_octree_averages_no_albedo_or_normals_it_has_no_bricks_for() {
    use voxgi::gi::VoxelStructure;
    use voxgi::passes::octree::LEAF_ACCUMULATOR_BYTES;
    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let gi_settings = VoxelSettings { keep_build_scratch: true, ..voxels() };
    let with_bricks = VoxelSettings { attribute_bricks: true, normals: true, ..gi_settings };
    let gi = render(&ctx, &scene, &gi_settings, &camera, &settings(Output::Final));
    let full = render(&ctx, &scene, &with_bricks, &camera, &settings(Output::Final));
    let octree = |frame: &Frame| match &frame.report.voxel_scene.structure {
        VoxelStructure::Octree { octree, .. } => (
            octree.download().expect("octree readback"),
            octree.leaf_capacity,
            frame.report.voxel_scene.build_scratch_bytes(),
        ),
        VoxelStructure::Dense { .. } => panic!("the default structure is the octree"),
    };
    let (gi_tree, gi_leaves, gi_scratch) = octree(&gi);
    let (full_tree, full_leaves, full_scratch) = octree(&full);
    assert_eq!(gi_leaves, full_leaves);
    // The normal sums shrink to their placeholder word; the count-and-albedo word stays (the
    // count is the leaf's), and the Cornell box emits, so both keep the emission sums.
    let normal_sums = u64::from(full_leaves) * LEAF_ACCUMULATOR_BYTES;
    assert_eq!(full_scratch - gi_scratch, normal_sums - 8, "scratch {full_scratch} vs {gi_scratch}");
    // The same cells with the same emission (node numbers differ between builds: tiles are
    // handed out by an atomic counter); albedo only where it was asked for.
    type Cells = Vec<Vec<([u32; 3], [f32; 4], [f32; 4])>>;
    let cells = |tree: &voxgi::passes::octree::OctreeData| -> Cells {
        let mut levels = tree.occupied_nodes();
        levels.iter_mut().for_each(|level| level.sort_unstable_by_key(|&(cell, _)| cell));
        levels.iter().map(|level| level.iter().map(|&(c, n)| (c, tree.emission(n), tree.albedo(n))).collect()).collect()
    };
    let (gi_cells, full_cells) = (cells(&gi_tree), cells(&full_tree));
    let without_albedo = |levels: &Cells| -> Vec<Vec<([u32; 3], [f32; 4])>> {
        levels.iter().map(|level| level.iter().map(|&(c, e, _)| (c, e)).collect()).collect()
    };
    assert_eq!(without_albedo(&gi_cells), without_albedo(&full_cells), "the same cells and emission");
    let coloured = |levels: &Cells| levels.iter().flatten().filter(|(_, _, a)| a[..3].iter().any(|&c| c > 0.0)).count();
    assert!(coloured(&full_cells) > 0, "albedo averaged with bricks asked for");
    assert_eq!(coloured(&gi_cells), 0, "no albedo sums in the GI build");
    // Nothing the frame reads came from them.
    assert_same_frame(&full, &gi);
    assert_no_validation_errors(&ctx);
}
