//! Small glTF documents built in code, with embedded buffers, for the loader's tests.

use base64::Engine as _;
use serde_json::{Value, json};

/// A right triangle in the z = 0 plane.
pub const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// `bytes` as a base64 data URI.
pub fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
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
    let keys: Vec<u8> = bytemuck::cast_slice(&times).to_vec();
    let values: Vec<u8> = bytemuck::cast_slice(&[[0.0f32, 0.0, 0.0], [4.0, 0.0, 0.0]]).to_vec();
    let bytes = [keys.clone(), values.clone()].concat();
    let uri = data_uri(&bytes);
    document["buffers"].as_array_mut().expect("buffers").push(json!({"byteLength": bytes.len(), "uri": uri}));
    document["bufferViews"].as_array_mut().expect("views").extend([
        json!({"buffer": 1, "byteOffset": 0, "byteLength": keys.len()}),
        json!({"buffer": 1, "byteOffset": keys.len(), "byteLength": values.len()}),
    ]);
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
    let bytes = [bytemuck::cast_slice::<_, u8>(&set0), bytemuck::cast_slice(&set1)].concat();
    document["buffers"]
        .as_array_mut()
        .expect("buffers")
        .push(json!({"byteLength": bytes.len(), "uri": data_uri(&bytes)}));
    document["bufferViews"].as_array_mut().expect("views").extend([
        json!({"buffer": 1, "byteOffset": 0, "byteLength": 24}),
        json!({"buffer": 1, "byteOffset": 24, "byteLength": 24}),
    ]);
    document["accessors"].as_array_mut().expect("accessors").extend([
        json!({"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"}),
        json!({"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC2"}),
    ]);
    let primitive = &mut document["meshes"][0]["primitives"][0];
    primitive["attributes"]["TEXCOORD_0"] = json!(2);
    primitive["attributes"]["TEXCOORD_1"] = json!(3);
    primitive["material"] = json!(0);
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([200, 100, 50, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("PNG");
    document["images"] = json!([{"uri": format!("data:image/png;base64,{}", base64_of(&png))}]);
    document["textures"] = json!([{"source": 0}]);
    document["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {
        "index": 0, "texCoord": 0, "extensions": {"KHR_texture_transform": transform}}}}]);
    document["extensionsUsed"] = json!(["KHR_texture_transform"]);
    document
}

fn base64_of(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// The triangle whose positions accessor (with its bufferView, or without: zeros) has sparse
/// `indices` (u32) replaced by `values`.
pub fn sparse_triangle_gltf(with_base: bool, indices: &[u32], values: &[[f32; 3]], count: usize) -> Value {
    let mut document = triangle_gltf(&TRIANGLE, &[0, 1, 2]);
    let bytes = [bytemuck::cast_slice::<_, u8>(indices), bytemuck::cast_slice(values)].concat();
    let uri = data_uri(&bytes);
    document["buffers"].as_array_mut().expect("buffers").push(json!({"byteLength": bytes.len(), "uri": uri}));
    document["bufferViews"].as_array_mut().expect("views").extend([
        json!({"buffer": 1, "byteOffset": 0, "byteLength": indices.len() * 4}),
        json!({"buffer": 1, "byteOffset": indices.len() * 4, "byteLength": values.len() * 12}),
    ]);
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
