//! Seeded fuzzing of the glTF loader, the upload and the voxelizer: real documents (built in
//! code, one of them textured through a `KHR_texture_transform`, one with a sparse accessor,
//! one with morph targets and node weights, one whose weights are animated, one skinned, and the shared Cornell box when
//! present), as .gltf text and as .glb, mutated — JSON
//! values swapped for extremes or other types, fields dropped, nodes made their own children,
//! deep hierarchies, accessor counts and offsets near `u32::MAX`, NaN / Inf / huge floats written
//! into the buffers, text and binary truncated, random bytes. Each case must load or be refused
//! with an error naming the file; never panic, take seconds, or allocate beyond what the file's
//! own size justifies (a counting allocator measures each load). Every case that loads is
//! uploaded and voxelized at 16³, which must succeed or be refused, with validation on.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::gltf_docs::{
    TRIANGLE, animated_morph_gltf, animated_triangle_gltf, bent_strip_gltf, data_uri, morphed_triangle_gltf,
    sparse_triangle_gltf, textured_triangle_gltf, triangle_gltf,
};
use serde_json::{Value, json};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, Voxelizer};
use voxgi::scene::{GpuScene, load_gltf_slice};
use voxgi::vk::{Profiler, record_and_wait};

/// Counts the bytes the process holds and the most it held since the last reset.
struct CountingAllocator;

static HELD: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged; the counters only observe.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as the caller's contract for GlobalAlloc::alloc.
        let pointer = unsafe { System.alloc(layout) };
        if !pointer.is_null() {
            let held = HELD.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(held, Ordering::Relaxed);
        }
        pointer
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        // SAFETY: as the caller's contract for GlobalAlloc::dealloc.
        unsafe { System.dealloc(pointer, layout) };
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Cases per run: a few thousand, in well under a minute on two cores.
const CASES: u64 = 3000;
/// The fixed seed: a failure names its case, which reruns alone with `VOXGI_FUZZ_CASE`.
const SEED: u64 = 0x766f_7867_6920_667a;
/// No case may take longer (a hang shows as a case far beyond it).
const CASE_TIME_LIMIT: Duration = Duration::from_secs(5);
/// A load may hold this much more than the document's size times `ALLOCATION_FACTOR`: decoded
/// vertices are a small multiple of their encoded bytes, plus fixed costs.
const ALLOCATION_SLACK: usize = 16 << 20;
const ALLOCATION_FACTOR: usize = 64;

/// SplitMix64: small, seedable, and the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// A document to mutate: its JSON and its one binary buffer (embedded when serialised).
#[derive(Clone)]
struct Seed {
    json: Value,
    bin: Vec<u8>,
}

fn seeds() -> Vec<Seed> {
    let transform = json!({"offset": [0.25, -0.5], "rotation": 0.7, "scale": [2.0, 3.0], "texCoord": 1});
    // The generated documents embed their buffers already; take them out to mutate as bytes.
    let sparse = sparse_triangle_gltf(true, &[0, 2], &[[1.0, 1.0, 0.0], [-1.0, 0.5, 0.0]], 2);
    let mut seeds: Vec<Seed> = [
        triangle_gltf(&TRIANGLE, &[0, 1, 2]),
        animated_triangle_gltf([0.0, 2.0]),
        textured_triangle_gltf(transform),
        sparse,
        morphed_triangle_gltf(Some(&[0.5]), Some(&[1.0])),
        animated_morph_gltf(),
        bent_strip_gltf(),
    ]
    .into_iter()
    .map(separate)
    .collect();
    if let Some(dir) = common::shared_assets("cornell_box") {
        let text = std::fs::read_to_string(dir.join("CornellBox-Original.gltf")).expect("the shared Cornell box");
        let json: Value = serde_json::from_str(&text).expect("valid JSON");
        let bin = std::fs::read(dir.join("CornellBox-Original.bin")).expect("its buffer");
        seeds.push(Seed { json, bin });
    }
    seeds
}

/// A generated document's buffers joined into one binary buffer, views rebased.
fn separate(mut json: Value) -> Seed {
    use base64::Engine as _;
    let mut bin = Vec::new();
    let mut starts = Vec::new();
    for buffer in json["buffers"].as_array().expect("buffers") {
        let uri = buffer["uri"].as_str().expect("uri");
        let payload = uri.split_once("base64,").expect("a data URI").1;
        starts.push(bin.len());
        bin.extend(base64::engine::general_purpose::STANDARD.decode(payload).expect("base64"));
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
    }
    for view in json["bufferViews"].as_array_mut().expect("views") {
        let buffer = view["buffer"].as_u64().expect("index") as usize;
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize + starts[buffer];
        view["buffer"] = json!(0);
        view["byteOffset"] = json!(offset);
    }
    json["buffers"] = json!([{"byteLength": bin.len()}]);
    Seed { json, bin }
}

const EXTREMES: [f64; 14] = [
    0.0,
    -1.0,
    1.0,
    2147483647.0,
    4294967295.0,
    4294967296.0,
    4294967294.0,
    9007199254740992.0,
    -2147483648.0,
    1e39,
    -1e39,
    3.4e38,
    1e-45,
    1e308,
];

/// Every path (object keys and array indices) to a value inside `json`.
fn paths(json: &Value, prefix: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    // The document itself stays an object, so that later mutations can address its fields.
    if !prefix.is_empty() {
        out.push(prefix.clone());
    }
    match json {
        Value::Object(map) => {
            for (key, value) in map {
                prefix.push(json!(key));
                paths(value, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(items) => {
            for (index, value) in items.iter().enumerate() {
                prefix.push(json!(index));
                paths(value, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(json: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(json, |value, step| match step {
        Value::String(key) => &mut value[key.as_str()],
        Value::Number(index) => &mut value[index.as_u64().expect("index") as usize],
        _ => value,
    })
}

/// One structural mutation of the JSON or the binary buffer.
fn mutate(seed: &mut Seed, rng: &mut Rng) -> String {
    let mut all = Vec::new();
    paths(&seed.json, &mut Vec::new(), &mut all);
    let Some(path) = all.get(rng.below(all.len())).cloned() else { return "an empty document".into() };
    match rng.below(9) {
        0 => {
            let value = EXTREMES[rng.below(EXTREMES.len())];
            *at(&mut seed.json, &path) = json!(value);
            format!("{path:?} = {value}")
        }
        1 => {
            let value =
                [json!(null), json!("x"), json!([]), json!({}), json!(true), json!([1, 2, 3])][rng.below(6)].clone();
            *at(&mut seed.json, &path) = value.clone();
            format!("{path:?} = {value}")
        }
        2 => {
            let Some((last, parent)) = path.split_last() else { return "nothing".into() };
            if let (Value::String(key), Value::Object(map)) = (last, at(&mut seed.json, parent)) {
                map.remove(key);
            }
            format!("{path:?} removed")
        }
        3 => {
            let nodes = seed.json["nodes"].as_array().map_or(0, Vec::len);
            if nodes == 0 {
                return "no nodes".into();
            }
            let node = rng.below(nodes);
            match seed.json["nodes"][node].as_object_mut() {
                Some(object) => object.insert("children".into(), json!([node])),
                None => return "node is not an object".into(),
            };
            format!("node {node} is its own child")
        }
        4 => {
            let depth = 600 + rng.below(2000);
            if !seed.json["nodes"].is_array() {
                seed.json["nodes"] = json!([]);
            }
            let nodes = seed.json["nodes"].as_array_mut().expect("made an array above");
            let first = nodes.len();
            for i in 0..depth {
                let mut node = json!({"children": [first + i + 1]});
                if i + 1 == depth {
                    node = json!({"mesh": 0});
                }
                nodes.push(node);
            }
            if let Some(scene) = seed.json.pointer_mut("/scenes/0/nodes").and_then(Value::as_array_mut) {
                scene.push(json!(first));
            }
            format!("a chain of {depth} nodes")
        }
        5 => {
            let accessors = seed.json["accessors"].as_array().map_or(0, Vec::len);
            let index = rng.below(accessors);
            let field = ["count", "byteOffset"][rng.below(2)];
            let value = u64::from(u32::MAX) - rng.below(16) as u64;
            match seed.json["accessors"].get_mut(index).and_then(Value::as_object_mut) {
                Some(accessor) => accessor.insert(field.into(), json!(value)),
                None => return "no accessor to change".into(),
            };
            format!("accessor {index} {field} = {value}")
        }
        6 if seed.bin.len() >= 4 => {
            let at = rng.below(seed.bin.len() / 4) * 4;
            let value = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 3.0e38, -3.0e38, f32::MIN_POSITIVE][rng.below(6)];
            seed.bin[at..at + 4].copy_from_slice(&value.to_le_bytes());
            format!("bin[{at}] = {value}")
        }
        7 => {
            let keep = rng.below(seed.bin.len() + 1);
            seed.bin.truncate(keep);
            format!("bin truncated to {keep} bytes")
        }
        _ => {
            let count = 1 + rng.below(8);
            for _ in 0..count {
                let at = rng.below(seed.bin.len().max(1));
                if let Some(byte) = seed.bin.get_mut(at) {
                    *byte = rng.next() as u8;
                }
            }
            format!("{count} random bin bytes")
        }
    }
}

/// The document as .gltf text (buffer embedded) or as .glb, with a last mutation of the bytes.
fn serialise(seed: &Seed, rng: &mut Rng) -> (Vec<u8>, &'static str, String) {
    let glb = rng.below(2) == 0;
    let mut json = seed.json.clone();
    let mut bytes = if glb {
        if json["buffers"][0].is_object() {
            json["buffers"][0].as_object_mut().expect("object").remove("uri");
        }
        let mut text = json.to_string().into_bytes();
        while text.len() % 4 != 0 {
            text.push(b' ');
        }
        let mut bin = seed.bin.clone();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let total = 12 + 8 + text.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((text.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(text);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    } else {
        if json["buffers"][0].is_object() {
            json["buffers"][0]["uri"] = json!(data_uri(&seed.bin));
        }
        json.to_string().into_bytes()
    };
    let last = match rng.below(8) {
        0 => {
            let keep = rng.below(bytes.len() + 1);
            bytes.truncate(keep);
            format!("; truncated to {keep} bytes")
        }
        1 => {
            let count = 1 + rng.below(16);
            for _ in 0..count {
                let at = rng.below(bytes.len());
                bytes[at] = rng.next() as u8;
            }
            format!("; {count} random bytes")
        }
        _ => String::new(),
    };
    (bytes, if glb { "fuzz.glb" } else { "fuzz.gltf" }, last)
}

#[test]
fn mutated_gltf_documents_load_or_are_refused_clearly() {
    // A panic caught inside the loader still runs the hook: print it without a backtrace, whose
    // symbolisation would be counted as the load's memory.
    std::panic::set_hook(Box::new(|info| eprintln!("{info}")));
    let ctx = common::context();
    let gpu = ctx.gpu();
    let voxelizer = Voxelizer::new(gpu).expect("voxelizer");
    let mut profiler = Profiler::new(gpu).expect("profiler");
    let seeds = seeds();
    let only: Option<u64> = std::env::var("VOXGI_FUZZ_CASE").ok().and_then(|v| v.parse().ok());
    let (mut loaded, mut voxelized, mut refused) = (0, 0, 0);
    let mut slowest = (Duration::ZERO, 0);
    let started = Instant::now();
    for case in 0..CASES {
        if only.is_some_and(|only| only != case) {
            continue;
        }
        let mut rng = Rng(SEED ^ case.wrapping_mul(0x2545_f491_4f6c_dd1d));
        let mut seed = seeds[rng.below(seeds.len())].clone();
        let mutations: Vec<String> = (0..1 + rng.below(2)).map(|_| mutate(&mut seed, &mut rng)).collect();
        let (bytes, name, last) = serialise(&seed, &mut rng);
        let what = format!("case {case} ({name}, {} bytes): {}{last}", bytes.len(), mutations.join("; "));

        let case_started = Instant::now();
        PEAK.store(HELD.load(Ordering::Relaxed), Ordering::Relaxed);
        let before = HELD.load(Ordering::Relaxed);
        let result = std::panic::catch_unwind(|| load_gltf_slice(&bytes, Path::new(name)));
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(before);
        let scene = match result {
            Err(_) => panic!("{what}: the loader panicked"),
            Ok(Err(error)) => {
                let message = error.to_string();
                assert!(message.contains(name), "{what}: the refusal does not name the file: {message}");
                refused += 1;
                None
            }
            Ok(Ok(scene)) => {
                loaded += 1;
                Some(scene)
            }
        };
        let budget = ALLOCATION_SLACK + ALLOCATION_FACTOR * bytes.len();
        assert!(peak <= budget, "{what}: the load held {peak} bytes at its peak, beyond {budget}");
        if let Some(scene) = scene {
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> voxgi::Result<bool> {
                let gpu_scene = GpuScene::upload(gpu, &scene)?;
                let bounds = scene.bounds();
                if bounds.is_empty() {
                    return Ok(false);
                }
                let grid = Grid::fit(&bounds, 16)?;
                let voxels =
                    VoxelGrid::new(gpu, &voxelizer, &gpu_scene, grid, VoxelMode::Conservative, Attributes::ALL)?;
                record_and_wait(gpu, &mut profiler, |list| voxelizer.record(list, &gpu_scene, &voxels))?;
                voxels.read_stats()?;
                Ok(true)
            }));
            match outcome {
                Err(_) => panic!("{what}: upload or voxelization panicked"),
                Ok(Ok(true)) => voxelized += 1,
                Ok(Ok(false)) => {}
                Ok(Err(error)) => assert!(!error.to_string().is_empty(), "{what}: an empty error"),
            }
        }
        let took = case_started.elapsed();
        assert!(took < CASE_TIME_LIMIT, "{what}: took {took:?}");
        if took > slowest.0 {
            slowest = (took, case);
        }
        assert_eq!(ctx.validation().errors(), 0, "{what}: validation errors");
    }
    println!(
        "{CASES} cases from {} seed documents in {:.1} s: {loaded} loaded ({voxelized} voxelized), {refused} refused; slowest case {} ({:?})",
        seeds.len(),
        started.elapsed().as_secs_f64(),
        slowest.1,
        slowest.0
    );
    if only.is_none() {
        assert!(
            loaded > CASES as usize / 20 && refused > CASES as usize / 20,
            "the mutations are too mild or too harsh"
        );
    }
}
