//! Small glTF documents built in code, with embedded buffers, for the loader's tests.

use base64::Engine as _;
use serde_json::{Value, json};

/// A right triangle in the z = 0 plane.
pub const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// `bytes` as a base64 data URI.
pub fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

/// Appends one embedded buffer holding `parts` one after another, each as its own bufferView
/// (every part a multiple of 4 bytes long, so each view stays aligned); returns the index of
/// the first new view.
pub fn append_buffer(document: &mut Value, parts: &[&[u8]]) -> usize {
    let bytes = parts.concat();
    let buffer = document["buffers"].as_array().map_or(0, Vec::len);
    document["buffers"]
        .as_array_mut()
        .expect("buffers")
        .push(json!({"byteLength": bytes.len(), "uri": data_uri(&bytes)}));
    let first = document["bufferViews"].as_array().map_or(0, Vec::len);
    let mut offset = 0;
    for part in parts {
        assert!(part.len() % 4 == 0, "a part of {} bytes would misalign the next view", part.len());
        let view = json!({"buffer": buffer, "byteOffset": offset, "byteLength": part.len()});
        document["bufferViews"].as_array_mut().expect("views").push(view);
        offset += part.len();
    }
    first
}

/// A one-triangle glTF with an embedded buffer: positions then u32 indices.
pub fn triangle_gltf(positions: &[[f32; 3]], indices: &[u32]) -> Value {
    let mut bytes: Vec<u8> = bytemuck::cast_slice(positions).to_vec();
    let positions_len = bytes.len();
    bytes.extend_from_slice(bytemuck::cast_slice(indices));
    let uri = data_uri(&bytes);
    json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bytes.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": positions_len},
            {"buffer": 0, "byteOffset": positions_len, "byteLength": indices.len() * 4}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 1, "componentType": 5125, "count": indices.len(), "type": "SCALAR"}
        ],
        "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0
    })
}

/// The triangle under a node "mover" (child of a node "root" moved by +2 in y), with one
/// animation translating "mover" from x = 0 to x = 4 over 2 s, keyframes `times`.
pub fn animated_triangle_gltf(times: [f32; 2]) -> Value {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    let values = [[0.0f32, 0.0, 0.0], [4.0, 0.0, 0.0]];
    append_buffer(&mut document, &[bytemuck::cast_slice(&times), bytemuck::cast_slice(&values)]);
    document["accessors"].as_array_mut().expect("accessors").extend([
        json!({"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [times[0]], "max": [times[1]]}),
        json!({"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}),
    ]);
    document["nodes"] = json!([
        {"name": "root", "translation": [0.0, 2.0, 0.0], "children": [1]},
        {"name": "mover", "mesh": 0}
    ]);
    document["animations"] = json!([{
        "name": "slide",
        "samplers": [{"input": 2, "output": 3, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}]
    }]);
    document
}

/// The triangle with two sets of texture coordinates and a 2 × 2 base colour texture whose
/// reference carries `transform` as its KHR_texture_transform.
pub fn textured_triangle_gltf(transform: Value) -> Value {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    let (set0, set1) = ([[0.0f32, 0.0], [1.0, 0.0], [0.0, 1.0]], [[0.5f32, 0.5], [0.75, 0.5], [0.5, 1.0]]);
    append_buffer(&mut document, &[bytemuck::cast_slice(&set0), bytemuck::cast_slice(&set1)]);
    document["accessors"].as_array_mut().expect("accessors").extend([
        json!({"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"}),
        json!({"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC2"}),
    ]);
    let primitive = &mut document["meshes"][0]["primitives"][0];
    primitive["attributes"]["TEXCOORD_0"] = json!(2);
    primitive["attributes"]["TEXCOORD_1"] = json!(3);
    primitive["material"] = json!(0);
    document["images"] = json!([{"uri": png_data_uri([200, 100, 50, 255])}]);
    document["textures"] = json!([{"source": 0}]);
    document["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {
        "index": 0, "texCoord": 0, "extensions": {"KHR_texture_transform": transform}}}}]);
    document["extensionsUsed"] = json!(["KHR_texture_transform"]);
    document
}

/// A data URI of a 2x2 PNG of one colour.
pub fn png_data_uri(rgba: [u8; 4]) -> String {
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(2, 2, image::Rgba(rgba))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("PNG");
    format!("data:image/png;base64,{}", base64_of(&png))
}

fn base64_of(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// The triangle whose positions accessor (with its bufferView, or without: zeros) has sparse
/// `indices` (u32) replaced by `values`.
pub fn sparse_triangle_gltf(with_base: bool, indices: &[u32], values: &[[f32; 3]], count: usize) -> Value {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    append_buffer(&mut document, &[bytemuck::cast_slice(indices), bytemuck::cast_slice(values)]);
    let positions = &mut document["accessors"][0];
    positions["sparse"] = json!({"count": count, "indices": {"bufferView": 2, "componentType": 5125},
                                 "values": {"bufferView": 3}});
    positions["max"] = json!([2.0, 2.0, 2.0]);
    positions["min"] = json!([-2.0, -2.0, -2.0]);
    if !with_base {
        positions.as_object_mut().expect("accessor").remove("bufferView");
    }
    document
}

/// The triangle with one morph target that raises vertex 2 by 1 in z and turns its normal,
/// the mesh's weights `mesh_weights`; a second node instances the mesh with `node_weights`.
pub fn morphed_triangle_gltf(mesh_weights: Option<&[f32]>, node_weights: Option<&[f32]>) -> Value {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    let normals = [[0.0f32, 0.0, 1.0]; 3];
    let moved = [[0.0f32, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let turned = [[0.0f32, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let first = append_buffer(
        &mut document,
        &[bytemuck::cast_slice(&normals), bytemuck::cast_slice(&moved), bytemuck::cast_slice(&turned)],
    );
    for (i, max) in [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]].iter().enumerate() {
        document["accessors"].as_array_mut().expect("accessors").push(json!({
            "bufferView": first + i, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": max
        }));
    }
    let mesh = &mut document["meshes"][0];
    mesh["primitives"][0]["attributes"]["NORMAL"] = json!(2);
    mesh["primitives"][0]["targets"] = json!([{"POSITION": 3, "NORMAL": 4}]);
    if let Some(weights) = mesh_weights {
        mesh["weights"] = json!(weights);
    }
    let mut node = json!({"mesh": 0, "translation": [5.0, 0.0, 0.0]});
    if let Some(weights) = node_weights {
        node["weights"] = json!(weights);
    }
    document["nodes"].as_array_mut().expect("nodes").push(node);
    document["scenes"][0]["nodes"] = json!([0, 1]);
    document
}

/// A strip 0.2 wide along +y from 0 to 2, skinned by two joints: "hip" at the origin and
/// "knee" at y = 1, turned 90° about +z at rest; the vertices at y = 0 follow the hip, those
/// at y = 2 the knee, those at y = 1 both by half. The inverse bind matrices are those of the
/// straight strip. The mesh's own node is moved by +100 in x (which skinning ignores). Its one
/// animation turns the knee linearly from straight (0 s) to 90° (1 s).
pub fn bent_strip_gltf() -> Value {
    let positions: Vec<[f32; 3]> = [0.0f32, 1.0, 2.0].iter().flat_map(|&y| [[-0.1, y, 0.0], [0.1, y, 0.0]]).collect();
    let indices: Vec<u32> = vec![0, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4];
    let mut document = triangle_gltf(&positions, &indices);
    let joints: Vec<[u16; 4]> = vec![[0, 1, 0, 0]; 6];
    let weights: Vec<[f32; 4]> =
        [[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]].iter().flat_map(|&w| [w, w]).collect();
    let inverse_binds: [[f32; 16]; 2] = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 1.0],
    ];
    let parts: [&[u8]; 3] =
        [bytemuck::cast_slice(&joints), bytemuck::cast_slice(&weights), bytemuck::cast_slice(&inverse_binds)];
    append_buffer(&mut document, &parts);
    document["accessors"].as_array_mut().expect("accessors").extend([
        json!({"bufferView": 2, "componentType": 5123, "count": 6, "type": "VEC4"}),
        json!({"bufferView": 3, "componentType": 5126, "count": 6, "type": "VEC4"}),
        json!({"bufferView": 4, "componentType": 5126, "count": 2, "type": "MAT4"}),
    ]);
    document["accessors"][0]["max"] = json!([0.1, 2.0, 0.0]);
    document["accessors"][0]["min"] = json!([-0.1, 0.0, 0.0]);
    document["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(2);
    document["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(3);
    let turned = std::f32::consts::FRAC_1_SQRT_2;
    document["nodes"] = json!([
        {"mesh": 0, "skin": 0, "translation": [100.0, 0.0, 0.0]},
        {"name": "hip", "children": [2]},
        {"name": "knee", "translation": [0.0, 1.0, 0.0], "rotation": [0.0, 0.0, turned, turned]}
    ]);
    document["skins"] = json!([{"joints": [1, 2], "inverseBindMatrices": 4, "skeleton": 1}]);
    let rotations = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, turned, turned];
    append_buffer(&mut document, &[bytemuck::cast_slice(&[0.0f32, 1.0]), bytemuck::cast_slice(&rotations)]);
    document["accessors"].as_array_mut().expect("accessors").extend([
        json!({"bufferView": 5, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]}),
        json!({"bufferView": 6, "componentType": 5126, "count": 2, "type": "VEC4"}),
    ]);
    document["animations"] = json!([{"name": "bend", "samplers": [{"input": 5, "output": 6}],
        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}]);
    document["scenes"][0]["nodes"] = json!([0, 1]);
    document
}

/// [`morphed_triangle_gltf`] with the mesh's weight 0.5 and an animation that drives the
/// second node's weight linearly from 0 (0 s) to 1 (2 s).
pub fn animated_morph_gltf() -> Value {
    let mut document = morphed_triangle_gltf(Some(&[0.5]), None);
    let views =
        append_buffer(&mut document, &[bytemuck::cast_slice(&[0.0f32, 2.0]), bytemuck::cast_slice(&[0.0f32, 1.0])]);
    let accessors = document["accessors"].as_array().expect("accessors").len();
    document["accessors"].as_array_mut().expect("accessors").extend([
        json!({"bufferView": views, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [2.0]}),
        json!({"bufferView": views + 1, "componentType": 5126, "count": 2, "type": "SCALAR"}),
    ]);
    document["animations"] = json!([{"samplers": [{"input": accessors, "output": accessors + 1}],
        "channels": [{"sampler": 0, "target": {"node": 1, "path": "weights"}}]}]);
    document
}
