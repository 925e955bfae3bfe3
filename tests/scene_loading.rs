//! glTF loading: the real assets load with the expected counts, and bad input gives a clear
//! error naming the file and the element, never a panic; a file that is not glTF 2.0 (text, an
//! HTML page, an image, glTF 1.0, a truncated or version-1 binary) is named for what it is in
//! one line.

mod common;

use std::path::Path;

use common::gltf_docs::{
    TRIANGLE, animated_morph_gltf, animated_triangle_gltf, bent_strip_gltf, morphed_triangle_gltf, png_data_uri,
    sparse_triangle_gltf, textured_triangle_gltf, triangle_gltf,
};
use glam::{Mat3, Vec3};
use serde_json::{Value, json};
use voxgi::scene::{AlphaMode, load_gltf, load_gltf_slice};

fn load(document: &Value) -> voxgi::Result<voxgi::scene::Scene> {
    load_gltf_slice(document.to_string().as_bytes(), Path::new("test.gltf"))
}

fn expect_error(document: &Value, needles: &[&str]) {
    let message = load(document).expect_err("the document is rejected").to_string();
    for needle in needles {
        assert!(message.contains(needle), "'{message}' should mention '{needle}'");
    }
}

#[test]
fn a_valid_triangle_loads() {
    let scene = load(&triangle_gltf(&TRIANGLE, &[0, 1, 2])).expect("valid document");
    assert_eq!(scene.triangle_count(), 1);
    assert!(scene.warnings.is_empty());
}

#[test]
fn out_of_range_index_is_an_error() {
    expect_error(
        &triangle_gltf(&TRIANGLE, &[0, 1, 7]),
        &["test.gltf", "mesh 0 'tri' primitive 0", "index 7", "3 vertices"],
    );
}

#[test]
fn nan_and_infinite_positions_are_errors() {
    let nan = [[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
    expect_error(&triangle_gltf(&nan, &[0, 1, 2]), &["test.gltf", "primitive 0", "vertex 1", "non-finite"]);
    let inf = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, f32::INFINITY, 0.0]];
    expect_error(&triangle_gltf(&inf, &[0, 1, 2]), &["vertex 2", "non-finite"]);
}

#[test]
fn points_and_lines_are_skipped_with_a_warning() {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    let points = json!({"attributes": {"POSITION": 0}, "mode": 0});
    document["meshes"][0]["primitives"].as_array_mut().expect("array").push(points);
    let scene = load(&document).expect("points are skipped, not fatal");
    assert_eq!(scene.triangle_count(), 1);
    assert_eq!(scene.warnings.len(), 1);
    assert!(scene.warnings[0].contains("primitive 1") && scene.warnings[0].contains("Points"), "{:?}", scene.warnings);
}

#[test]
fn missing_buffer_file_is_an_error() {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    document["buffers"][0]["uri"] = json!("does-not-exist.bin");
    expect_error(&document, &["test.gltf", "buffer 0", "does-not-exist.bin"]);
}

#[test]
fn short_buffer_and_overlong_accessor_are_errors() {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    document["buffers"][0]["byteLength"] = json!(4096);
    expect_error(&document, &["buffer 0", "byteLength 4096"]);
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    document["accessors"][0]["count"] = json!(50);
    expect_error(&document, &["accessor 0", "50 elements"]);
}

#[test]
fn a_missing_image_is_a_warning_and_its_material_keeps_its_factor() {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    document["images"] = json!([{"uri": "missing.png"}]);
    document["textures"] = json!([{"source": 0}]);
    document["materials"] =
        json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [0.2, 0.4, 0.6, 1.0]}}]);
    document["meshes"][0]["primitives"][0]["material"] = json!(0);
    let scene = load(&document).expect("loads without the texture");
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    for needle in ["test.gltf", "image 0", "missing.png", "factors alone"] {
        assert!(scene.warnings[0].contains(needle), "'{}' should mention '{needle}'", scene.warnings[0]);
    }
    assert!(scene.textures.is_empty());
    let material = &scene.materials[0];
    assert_eq!((material.base_color_texture, material.base_color.to_array()), (None, [0.2, 0.4, 0.6, 1.0]));
}

#[test]
fn malformed_json_is_an_error() {
    let message = load_gltf_slice(b"{ not json", Path::new("broken.gltf")).expect_err("rejected").to_string();
    assert!(message.contains("broken.gltf") && message.contains("document"), "{message}");
    let message = load_gltf(Path::new("/nonexistent/scene.gltf")).expect_err("rejected").to_string();
    assert!(message.contains("/nonexistent/scene.gltf"), "{message}");
}

#[test]
fn texture_transforms_move_the_texture_coordinates_as_the_extension_says() {
    // The extension's matrix, translation · rotation · scale, written as its GLSL does
    // (column-major: mat3(cos, -sin, 0, sin, cos, 0, 0, 0, 1)).
    let expected = |uv: [f32; 2], offset: [f32; 2], rotation: f32, scale: [f32; 2]| {
        let (sin, cos) = rotation.sin_cos();
        let translation = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(offset[0], offset[1], 1.0));
        let turn = Mat3::from_cols(Vec3::new(cos, -sin, 0.0), Vec3::new(sin, cos, 0.0), Vec3::Z);
        let scaling = Mat3::from_diagonal(Vec3::new(scale[0], scale[1], 1.0));
        (translation * turn * scaling * Vec3::new(uv[0], uv[1], 1.0)).truncate()
    };
    let (set0, set1) = ([[0.0f32, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0.5f32, 0.5], [0.75, 0.5], [0.5, 1.0]]);
    let (offset, rotation, scale) = ([0.25f32, -0.5], 0.7f32, [2.0f32, 3.0]);
    for (override_set, set) in [(None, set0), (Some(1), set1)] {
        let mut transform = json!({"offset": offset, "rotation": rotation, "scale": scale});
        if let Some(tex_coord) = override_set {
            transform["texCoord"] = json!(tex_coord);
        }
        let scene = load(&textured_triangle_gltf(transform)).expect("loads");
        let vertices = &scene.meshes[0].primitives[0].vertices;
        for (vertex, uv) in vertices.iter().zip(set) {
            let want = expected(uv, offset, rotation, scale);
            let got = glam::Vec2::from(vertex.uv);
            assert!((got - want).length() < 1e-5, "set {override_set:?}: {uv:?} -> {got}, expected {want}");
        }
    }
    // Without the extension the coordinates are the file's.
    let mut plain = textured_triangle_gltf(json!({}));
    plain["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = json!({});
    let scene = load(&plain).expect("loads");
    let uvs: Vec<[f32; 2]> = scene.meshes[0].primitives[0].vertices.iter().map(|v| v.uv).collect();
    assert_eq!(uvs, set0);
}

#[test]
fn sparse_accessors_replace_the_elements_they_name() {
    let positions = |document: &Value| -> Vec<[f32; 3]> {
        load(document).expect("loads").meshes[0].primitives[0].vertices.iter().map(|v| v.position).collect()
    };
    let raised = [0.0, 2.0, 0.0];
    let mut expected = TRIANGLE;
    expected[2] = raised;
    assert_eq!(positions(&sparse_triangle_gltf(true, &[2], &[raised], 1)), expected);
    // Without a bufferView the elements start from zero.
    assert_eq!(positions(&sparse_triangle_gltf(false, &[1], &[raised], 1)), [[0.0; 3], raised, [0.0; 3]]);
    let moved = [[1.0, 1.0, 0.0], [-1.0, 0.5, 0.0]];
    assert_eq!(positions(&sparse_triangle_gltf(true, &[0, 2], &moved, 2)), [moved[0], TRIANGLE[1], moved[1]]);
    // Indices that fall back or run past the elements, and more values than elements, are refused.
    expect_error(&sparse_triangle_gltf(true, &[2, 1], &moved, 2), &["test.gltf", "sparse indices", "must increase"]);
    expect_error(&sparse_triangle_gltf(true, &[3], &[raised], 1), &["sparse indices", "index 0 is 3", "below 3"]);
    let too_many = sparse_triangle_gltf(true, &[0, 1, 2, 3], &[raised; 4], 4);
    expect_error(&too_many, &["sparse", "replaces 4 of the accessor's 3 elements"]);
    // The shared sample, where present.
    if let Some(dir) = common::shared_assets("gltf-samples") {
        let scene =
            load_gltf(&dir.join("SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf")).expect("loads");
        let heights: Vec<f32> = scene.meshes[0].primitives[0].vertices.iter().map(|v| v.position[1]).collect();
        println!("SimpleSparseAccessor: {} triangles, heights {heights:?}", scene.triangle_count());
        assert!(heights.iter().any(|&y| y > 1.0), "the sparse values raise some vertices: {heights:?}");
    }
}

#[test]
fn files_that_are_not_gltf_2_are_named_for_what_they_are() {
    let refused = |bytes: &[u8], name: &str, needles: &[&str]| {
        let message = load_gltf_slice(bytes, Path::new(name)).expect_err("rejected").to_string();
        assert!(message.contains(name) && !message.contains('\n'), "one line naming the file: {message}");
        for needle in needles {
            assert!(message.contains(needle), "'{message}' should mention '{needle}'");
        }
    };
    refused(b"hello world\n", "notes.gltf", &["not a glTF file", "starts with \"hello world\\n\""]);
    refused(b"<!DOCTYPE html><html><body>Not Found", "model.glb", &["an HTML page", "<!DOCTYPE html>"]);
    refused(b"\x89PNG\r\n\x1a\n", "picture.gltf", &["not a glTF file", "\\x89PNG"]);
    refused(b"  ", "blank.gltf", &["is empty"]);
    let version_1 = json!({"asset": {"version": "1.0"}, "scenes": {"defaultScene": {"nodes": []}}});
    refused(version_1.to_string().as_bytes(), "old.gltf", &["asset.version", "glTF 1.0 is not supported"]);
    // One that the 2.0 parser accepts by chance still says which version it is.
    let lenient = json!({"asset": {"version": "1.0"}});
    refused(lenient.to_string().as_bytes(), "old.gltf", &["glTF 1.0 is not supported"]);
    let mut glb = b"glTF".to_vec();
    glb.extend(1u32.to_le_bytes());
    glb.extend(20u32.to_le_bytes());
    glb.extend([0u8; 8]);
    refused(&glb, "old.glb", &["binary glTF version 1"]);
    glb[4..8].copy_from_slice(&2u32.to_le_bytes());
    glb[8..12].copy_from_slice(&4000u32.to_le_bytes());
    refused(&glb, "cut.glb", &["truncated .glb", "4000 bytes", "the file has 20"]);
    refused(b"glTF\x02\x00", "stub.glb", &["truncated .glb", "12-byte header"]);
    // A byte-order mark before the JSON is fine.
    let valid = triangle_gltf(&TRIANGLE, &[0, 1, 2]).to_string();
    let with_bom = [&b"\xef\xbb\xbf"[..], valid.as_bytes()].concat();
    assert_eq!(load_gltf_slice(&with_bom, Path::new("bom.gltf")).expect("loads").triangle_count(), 1);
    // The sample glTF 1.0 file, where present.
    if let Some(dir) = common::shared_assets("gltf-samples") {
        let file = dir.join("CesiumMilkTruck-glTF1/CesiumMilkTruck.gltf");
        let message = load_gltf(&file).expect_err("glTF 1.0").to_string();
        assert!(message.contains("CesiumMilkTruck.gltf") && message.contains("glTF 1.0 is not supported"), "{message}");
    }
}

#[test]
fn a_required_extension_the_loader_does_not_read_is_named_in_one_line() {
    // A Draco-compressed triangle: its position accessor keeps the extension's data, no bufferView.
    let mut draco = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    draco["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    draco["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    draco["accessors"][0].as_object_mut().expect("an accessor").remove("bufferView");
    let check = |message: String| {
        assert!(!message.contains('\n') && !message.contains("Missing data"), "one line: {message}");
        for needle in ["extensionsRequired", "KHR_draco_mesh_compression", "does not read"] {
            assert!(message.contains(needle), "'{message}' should mention '{needle}'");
        }
    };
    check(load(&draco).expect_err("refused").to_string());
    // The same in a .glb's JSON chunk.
    let mut json = draco.to_string().into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend((20 + json.len() as u32).to_le_bytes());
    glb.extend((json.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(&json);
    let message = load_gltf_slice(&glb, Path::new("draco.glb")).expect_err("refused").to_string();
    assert!(message.contains("draco.glb"), "{message}");
    check(message);
    // Required extensions the loader reads still load.
    let mut lights = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    lights["extensionsRequired"] = json!(["KHR_texture_transform"]);
    lights["extensionsUsed"] = json!(["KHR_texture_transform"]);
    assert_eq!(load(&lights).expect("loads").triangle_count(), 1);
    // The Draco samples, where present.
    if let Some(dir) = common::shared_assets("gltf-samples") {
        for file in
            ["Box/Box.glb", "BoxTextured-aleph/BoxTextured.glb", "2CylinderEngine/glTF-Draco/2CylinderEngine.gltf"]
        {
            check(load_gltf(&dir.join(file)).expect_err("Draco").to_string());
        }
    }
}

#[test]
fn morph_targets_are_blended_by_the_mesh_weights_or_the_nodes_own() {
    // Each instance's vertex 2, in world space, and its normal.
    let apex = |document: &Value| -> Vec<([f32; 3], [f32; 3])> {
        let scene = load(document).expect("loads");
        scene
            .instances
            .iter()
            .map(|instance| {
                let vertex = scene.meshes[instance.mesh].primitives[0].vertices[2];
                (instance.transform.transform_point3(Vec3::from(vertex.position)).to_array(), vertex.normal)
            })
            .collect()
    };
    // The mesh's weight 0.5 raises the apex by half the target's 1 on both instances.
    let half = apex(&morphed_triangle_gltf(Some(&[0.5]), None));
    assert_eq!(half, [([0.0, 1.0, 0.5], [0.0, 0.5, 1.0]), ([5.0, 1.0, 0.5], [0.0, 0.5, 1.0])]);
    // The second node's own weight 1 raises its copy by 1, the first keeps the mesh's.
    let own = apex(&morphed_triangle_gltf(Some(&[0.5]), Some(&[1.0])));
    assert_eq!(own, [([0.0, 1.0, 0.5], [0.0, 0.5, 1.0]), ([5.0, 1.0, 1.0], [0.0, 1.0, 1.0])]);
    // Without weights every target is at 0.
    assert_eq!(apex(&morphed_triangle_gltf(None, None))[0], ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]));
    // Weights that do not match the targets, or are not finite, are refused by name.
    expect_error(
        &morphed_triangle_gltf(Some(&[0.5, 0.5]), None),
        &["primitive 0", "1 morph targets", "2 morph weights"],
    );
    let mut infinite = morphed_triangle_gltf(Some(&[0.5]), None);
    infinite["meshes"][0]["weights"] = json!([1e39]);
    expect_error(&infinite, &["primitive 0", "non-finite morph weight"]);
    // Weights an animation drives blend the node's own copy at a time: the second node's
    // weight runs from 0 to 1 over 2 s, so its apex stands at 0.25 after 0.5 s; the first
    // node keeps the mesh's 0.5.
    let scene = load(&animated_morph_gltf()).expect("loads");
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let animation = scene.animations.first().expect("the animation");
    assert_eq!(animation.duration(), 2.0);
    for (time, z) in [(0.0, 0.0), (0.5, 0.25), (1.5, 0.75)] {
        let posed = scene.posed(Some(animation), time);
        let apexes: Vec<f32> =
            posed.instances.iter().map(|i| posed.meshes[i.mesh].primitives[0].vertices[2].position[2]).collect();
        assert_eq!(apexes, [0.5, z], "at {time} s");
    }
    // The shared sample: its default weights of 0.5 move the vertices that its targets move.
    if let Some(dir) = common::shared_assets("gltf-samples") {
        let file = dir.join("MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf");
        let scene = load_gltf(&file).expect("loads");
        let json: Value = serde_json::from_slice(&std::fs::read(&file).expect("readable")).expect("JSON");
        let mut unweighted = json.clone();
        for mesh in unweighted["meshes"].as_array_mut().expect("meshes") {
            mesh.as_object_mut().expect("a mesh").remove("weights");
        }
        let base = load_gltf_slice(unweighted.to_string().as_bytes(), &file).expect("loads without weights");
        let moved = scene.meshes.iter().zip(&base.meshes).flat_map(|(m, b)| m.primitives.iter().zip(&b.primitives));
        let moved =
            moved.flat_map(|(p, q)| p.vertices.iter().zip(&q.vertices)).filter(|(v, w)| v.position != w.position);
        let count = moved.count();
        println!("MorphPrimitivesTest: {count} vertices moved by the default weights {}", json["meshes"][0]["weights"]);
        assert!(count > 0, "the default weights move vertices");
        // AnimatedMorphCube's animation drives its weights: posed halfway, its vertices move.
        let cube = load_gltf(&dir.join("AnimatedMorphCube/glTF/AnimatedMorphCube.gltf")).expect("loads");
        let animation = cube.animations.first().expect("its animation");
        let posed = cube.posed(Some(animation), 0.5 * animation.duration());
        let vertices = |scene: &voxgi::scene::Scene| -> Vec<[f32; 3]> {
            scene
                .meshes
                .iter()
                .flat_map(|m| &m.primitives)
                .flat_map(|p| p.vertices.iter().map(|v| v.position))
                .collect()
        };
        let moved = vertices(&posed).iter().zip(vertices(&cube)).filter(|(a, b)| **a != *b).count();
        println!("AnimatedMorphCube: {moved} vertices moved halfway through its animation");
        assert!(moved > 0 && cube.warnings.is_empty(), "{moved} moved; {:?}", cube.warnings);
    }
}

#[test]
fn a_skinned_strip_is_bent_by_its_joints_at_rest_and_at_a_time() {
    let scene = load(&bent_strip_gltf()).expect("loads");
    assert_eq!(scene.instances.len(), 1);
    let instance = &scene.instances[0];
    assert_eq!(instance.transform, glam::Mat4::IDENTITY, "placed by its joints alone, not its node's +100");
    assert_eq!(instance.node, None, "not moved with its node");
    // Closed form: the hip's vertices stay; the knee's, (x, 2), turn 90° about (0, 1) to
    // (-1, 1 + x); those at the knee, (x, 1), go halfway to (0, 1 + x).
    let expected = [[-0.1, 0.0], [0.1, 0.0], [-0.05, 0.95], [0.05, 1.05], [-1.0, 0.9], [-1.0, 1.1]];
    let vertices = &scene.meshes[instance.mesh].primitives[0].vertices;
    for (vertex, [x, y]) in vertices.iter().zip(expected) {
        let [px, py, pz] = vertex.position;
        assert!(
            (px - x).abs() < 1e-5 && (py - y).abs() < 1e-5 && pz.abs() < 1e-6,
            "{:?} should be ({x}, {y}, 0)",
            vertex.position
        );
    }
    // Posed at a time of its animation: straight at 0 s; at 0.5 s the knee at 45°, so the knee's
    // vertices (x, 2) turn about (0, 1) to (x c − s, 1 + x s + c) and those at the knee go
    // halfway, to ((x + x c) / 2, 1 + x s / 2), with c = s = cos 45°; without one, the rest pose.
    let (c, s) = (std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2);
    let straight = [[-0.1, 0.0], [0.1, 0.0], [-0.1, 1.0], [0.1, 1.0], [-0.1, 2.0], [0.1, 2.0]];
    let half: Vec<[f32; 2]> = [-0.1f32, 0.1, -0.1, 0.1, -0.1, 0.1]
        .iter()
        .enumerate()
        .map(|(i, &x)| match i / 2 {
            0 => [x, 0.0],
            1 => [0.5 * (x + x * c), 1.0 + 0.5 * x * s],
            _ => [x * c - s, 1.0 + x * s + c],
        })
        .collect();
    let animation = scene.animations.first().expect("the bend");
    for (animation, time, expected) in
        [(Some(animation), 0.0, straight.to_vec()), (Some(animation), 0.5, half), (None, 0.0, expected.to_vec())]
    {
        let posed = scene.posed(animation, time);
        let vertices = &posed.meshes[instance.mesh].primitives[0].vertices;
        for (vertex, [x, y]) in vertices.iter().zip(expected) {
            let [px, py, _] = vertex.position;
            assert!(
                (px - x).abs() < 1e-5 && (py - y).abs() < 1e-5,
                "at {time} s: {:?} should be ({x}, {y})",
                vertex.position
            );
        }
    }
    assert!(scene.warnings.is_empty(), "an animated skin loads without a warning: {:?}", scene.warnings);
    // A joint that the skin does not have, and missing weights, are refused by name.
    let mut stray = bent_strip_gltf();
    stray["skins"][0]["joints"] = json!([1]);
    stray["accessors"][4]["count"] = json!(1);
    expect_error(&stray, &["primitive 0", "names joint 1 of its skin's 1"]);
    let mut unweighted = bent_strip_gltf();
    unweighted["meshes"][0]["primitives"][0]["attributes"].as_object_mut().expect("attributes").remove("WEIGHTS_0");
    expect_error(&unweighted, &["primitive 0", "no JOINTS_0 and WEIGHTS_0"]);
    // The shared skinned samples, where present: each is posed where its joints put it.
    if let Some(dir) = common::shared_assets("gltf-samples") {
        for file in ["RiggedSimple/RiggedSimple.glb", "CesiumMan/CesiumMan.glb", "Fox/Fox.glb"] {
            let scene = load_gltf(&dir.join(file)).expect("loads");
            let bounds = scene.bounds();
            println!("{file}: {} triangles, posed bounds {:?} to {:?}", scene.triangle_count(), bounds.min, bounds.max);
            assert!(bounds.size().min_element() > 0.0 && bounds.size().is_finite(), "{file}: {bounds:?}");
        }
    }
}

#[test]
fn the_ktx2_sample_textures_decode() {
    let Some(dir) = common::shared_assets("gltf-samples") else { return };
    // Its metallic-roughness texture is a Zstandard-supercompressed R8G8B8 KTX2 (the base colour
    // a JPEG; its normal and anisotropy KTX2 maps voxgi does not use).
    let scene = load_gltf(&dir.join("AnisotropyBarnLamp/AnisotropyBarnLamp.gltf")).expect("loads");
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let sizes: Vec<(u32, u32)> = scene.textures.iter().map(|t| (t.width, t.height)).collect();
    println!("AnisotropyBarnLamp: textures {sizes:?}");
    // The metallic-roughness texture is one of them, and not flat.
    let material =
        scene.materials.iter().find(|m| m.metallic_roughness_texture.is_some()).expect("a textured material");
    let texture = &scene.textures[material.metallic_roughness_texture.expect("checked")];
    assert_eq!((texture.width, texture.height), (512, 512));
    let greens: std::collections::HashSet<u8> = texture.rgba8.chunks_exact(4).map(|t| t[1]).collect();
    assert!(greens.len() > 16, "the roughness channel varies: {} values", greens.len());
}

/// `KHR_texture_basisu`: the image it names replaces the texture's `source` (the image format
/// is told by its bytes, so a PNG stands in for the KTX2 file here; Basis Universal decoding
/// itself is tested in the loader's KTX2 unit tests).
#[test]
fn a_texture_shows_the_image_its_basis_universal_extension_names() {
    let (fallback, named) = ([200, 100, 50, 255], [10, 20, 30, 255]);
    let mut document = textured_triangle_gltf(json!({}));
    document["images"] = json!([{"uri": png_data_uri(fallback)}, {"uri": png_data_uri(named)}]);
    document["textures"] = json!([{"source": 0, "extensions": {"KHR_texture_basisu": {"source": 1}}}]);
    document["extensionsUsed"] = json!(["KHR_texture_transform", "KHR_texture_basisu"]);
    let first_texel = |scene: &voxgi::scene::Scene| scene.textures.first().map(|t| t.rgba8[..4].to_vec());
    let scene = load(&document).expect("loads");
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(first_texel(&scene), Some(named.to_vec()), "the extension's image, not the fallback");
    // Without a fallback, the extension required: the file loads the same.
    document["textures"] = json!([{"extensions": {"KHR_texture_basisu": {"source": 1}}}]);
    document["extensionsRequired"] = json!(["KHR_texture_basisu"]);
    let scene = load(&document).expect("loads with the extension required");
    assert_eq!(first_texel(&scene), Some(named.to_vec()));
    // An image index beyond the file's: a warning naming the texture, the factor alone.
    document["textures"] = json!([{"extensions": {"KHR_texture_basisu": {"source": 7}}}]);
    let scene = load(&document).expect("loads");
    assert_eq!(first_texel(&scene), None);
    assert!(
        scene.warnings.iter().any(|w| w.contains("texture 0") && w.contains("image 7 of the file's 2")),
        "{:?}",
        scene.warnings
    );
    // A texture whose only image is WebP: required, the file is refused by name; used only, the
    // texture is left out with a warning that names what it has.
    document["textures"] = json!([{"extensions": {"EXT_texture_webp": {"source": 1}}}]);
    document["extensionsUsed"] = json!(["KHR_texture_transform", "EXT_texture_webp"]);
    document["extensionsRequired"] = json!(["EXT_texture_webp"]);
    expect_error(&document, &["test.gltf", "extensionsRequired", "EXT_texture_webp", "which voxgi does not read"]);
    document.as_object_mut().expect("document").remove("extensionsRequired");
    let scene = load(&document).expect("loads");
    assert_eq!(first_texel(&scene), None);
    assert!(
        scene.warnings.iter().any(|w| w.contains("no image voxgi reads (its images: EXT_texture_webp)")),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn sponza_loads_with_its_materials() {
    let Some(dir) = common::shared_assets("sponza") else { return };
    let scene = load_gltf(&dir.join("Sponza.gltf")).expect("Sponza loads");
    println!(
        "Sponza: {} triangles, {} materials, {} textures",
        scene.triangle_count(),
        scene.materials.len(),
        scene.textures.len()
    );
    assert_eq!(scene.triangle_count(), 262_087);
    assert!(scene.materials.iter().any(|m| m.alpha_mode == AlphaMode::Mask), "plants and chains are alpha-masked");
    assert!(scene.textures.iter().all(|t| t.rgba8.len() == 4 * (t.width * t.height) as usize));
    assert!(scene.bounds().size().min_element() > 0.0);
}

#[test]
fn shared_cornell_boxes_load_with_emission() {
    let Some(dir) = common::shared_assets("cornell_box") else { return };
    for file in ["CornellBox-Original.gltf", "CornellBox-Sphere.gltf"] {
        let scene = load_gltf(&dir.join(file)).expect("Cornell box loads");
        assert!(scene.triangle_count() > 0);
        assert!(scene.max_emission() > 1.0, "{file}: the light uses KHR_materials_emissive_strength");
    }
}

#[test]
fn scenes_built_in_code_are_validated_before_upload() {
    use glam::Vec3;
    use voxgi::scene::{Instance, Material, Scene};
    let triangle = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let mut bad_index = Scene::from_triangles("coded", &[triangle], Material::default());
    bad_index.meshes[0].primitives[0].indices[2] = 9;
    let message = bad_index.validate().expect_err("index 9 of 3 vertices").to_string();
    assert!(message.contains("coded") && message.contains("primitive 0") && message.contains("index 9"), "{message}");
    // The CPU helpers skip what validation rejects instead of panicking.
    assert!(bad_index.world_triangles().is_empty());

    let mut bad_material = Scene::from_triangles("coded", &[triangle], Material::default());
    bad_material.meshes[0].primitives[0].material = 4;
    assert!(bad_material.validate().expect_err("material 4 of 1").to_string().contains("material 4 of 1"));

    let mut bad_instance = Scene::from_triangles("coded", &[triangle], Material::default());
    bad_instance.instances.push(Instance { mesh: 3, transform: glam::Mat4::IDENTITY, node: None });
    assert!(bad_instance.validate().expect_err("mesh 3 of 1").to_string().contains("instance 1"));
    assert_eq!(bad_instance.triangle_count(), 1);

    let ctx = common::context();
    let error = voxgi::scene::GpuScene::upload(ctx.gpu(), &bad_index).err().expect("upload validates");
    assert!(error.to_string().contains("index 9"), "{error}");
    common::assert_no_validation_errors(&ctx);
}

#[test]
fn node_animations_load_and_pose_the_instances_they_drive() {
    let scene = load(&animated_triangle_gltf([0.0, 2.0])).expect("valid document");
    assert_eq!(scene.nodes.len(), 2);
    assert_eq!((scene.nodes[1].name.as_str(), scene.nodes[1].parent), ("mover", Some(0)));
    assert_eq!(scene.animations.len(), 1);
    let animation = &scene.animations[0];
    assert_eq!((animation.name.as_str(), animation.duration()), ("slide", 2.0));
    let at = |time: f32| scene.pose(Some(animation), time)[0].transform_point3(glam::Vec3::ZERO);
    assert_eq!(at(0.0), glam::Vec3::new(0.0, 2.0, 0.0), "the parent's offset holds");
    assert_eq!(at(0.5), glam::Vec3::new(1.0, 2.0, 0.0));
    assert_eq!(at(2.5), glam::Vec3::new(1.0, 2.0, 0.0), "the animation loops");
    let (fixed, moving) = scene.split_dynamic(&[], Some(animation)).expect("split");
    assert_eq!((fixed.instances.len(), moving.instances.len()), (0, 1));
    let swept = moving.swept_bounds(Some(animation), 16);
    assert!(swept.min.x <= 0.0 && swept.max.x >= 4.0, "the grid must reach everywhere it goes: {swept:?}");
    // Sliding keeps it as wide as the triangle (0,0,0), (1,0,0), (0,1,0): all three corners lie
    // √½ from its bounds' centre (½, ½, 0), so the sphere around it is √2 wide.
    let width = moving.placed_width(Some(animation), 16);
    assert!((width - 2f32.sqrt()).abs() < 1e-6, "{width}");
}

#[test]
fn unplayable_animations_are_errors_naming_the_channel() {
    expect_error(&animated_triangle_gltf([1.0, 1.0]), &["test.gltf", "animation 0 'slide' channel 0", "increasing"]);
    expect_error(&animated_triangle_gltf([0.0, f32::NAN]), &["animation 0 'slide' channel 0"]);
}
