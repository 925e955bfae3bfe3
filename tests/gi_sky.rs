//! Sky light: cones that leave the volume gather the sky through what they have left.
//!
//! - Closed form: an open plane of albedo ρ under a uniform sky of radiance L receives the
//!   irradiance πL, so its indirect light is ρL (both structures); its glossy metal twin
//!   reflects F(n·v)·L (Schlick's F with F0 the base colour). Twice the intensity gives twice
//!   the light, intensity 0 and 1e6 stay finite and in proportion, and without a sky the plane
//!   gets nothing.
//! - Against the ray-traced reference with the same sky: a plane with a block on it under a
//!   uniform sky (indirect), where the negative control is the unoccluded ρL the block would
//!   leave if cones ignored it; and a glossy plane and block under a sky whose colour is its
//!   direction (r, g, b = ½ + ½·d), where a map mirrored or rotated from the reference's
//!   (`sky_uv` in Rust and in glsl/sky.glsl) would put the wrong colour in every reflection.
//!   Lights are off in both: the sky is the only light.
//! - The final image shows the sky (tone-mapped) where it sees no geometry, black without one.
//! - Defaults: a scene without punctual lights, emissive or not, is lit by the default sun and
//!   sky, and a box seen face-on by the default camera is lit on the face it shows.

mod common;

use common::gi::{Frame, render};
use common::*;
use glam::{Vec2, Vec3, Vec4};
use voxgi::gi::{LightSource, Output, RenderSettings, SkySource, StructureKind, VoxelSettings};
use voxgi::reference::{
    Display, RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, compare, render_with_noise,
};
use voxgi::scene::{Camera, Material, Primitive, Scene, Sky, Vertex, shapes, sky_direction};

const WIDTH: u32 = 64;
const HEIGHT: u32 = 48;
const ALBEDO: f32 = 0.6;
const SKY: Vec3 = Vec3::new(0.5, 0.8, 1.2);
/// The glossy plane's roughness: a 3.6° specular cone (α = roughness², half-angle α · 90°), so
/// that from this camera every reflected cone lies wholly above the plane.
const GLOSSY_ROUGHNESS: f32 = 0.2;
const GLOSSY_BASE: f32 = 0.9;

/// On the open plane, the light must match the closed form this closely (relative). Measured
/// (lavapipe): 0.67 % indirect, 0.52 % specular, the opacity the cones still see of the plane
/// itself (an open plane's AO is at least 0.995, `tests/gi_analytic.rs`); the sky map's half
/// floats hold a constant to 1e-4.
const CLOSED_FORM_TOLERANCE: f32 = 0.01;

/// A square of side 2 in the plane y = 0, facing up, with one material.
fn plane_primitive(material: usize) -> Primitive {
    let corners =
        [Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, -1.0)];
    let vertices =
        corners.iter().map(|p| Vertex { position: p.to_array(), normal: [0.0, 1.0, 0.0], uv: [0.0; 2] }).collect();
    Primitive { vertices, indices: vec![0, 1, 2, 0, 2, 3], material }
}

fn matte() -> Material {
    Material { base_color: Vec4::new(ALBEDO, ALBEDO, ALBEDO, 1.0), ..Default::default() }
}

fn glossy() -> Material {
    Material {
        name: "glossy metal".into(),
        base_color: Vec4::new(GLOSSY_BASE, GLOSSY_BASE, GLOSSY_BASE, 1.0),
        metallic: 1.0,
        roughness: GLOSSY_ROUGHNESS,
        ..Default::default()
    }
}

/// The plane alone, of `material`.
fn plane(material: Material) -> Scene {
    Scene::from_primitives("plane", vec![plane_primitive(0)], vec![material])
}

/// The plane with a block 0.6 wide and 0.5 tall on it (both of `material`).
fn plane_and_block(material: Material) -> Scene {
    let block = shapes::closed_box(Vec3::new(-0.1, 0.25, -0.2), Vec3::new(0.6, 0.5, 0.6), 0);
    Scene::from_primitives("plane and block", vec![plane_primitive(0), block], vec![material])
}

fn camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 1.6, 1.9), Vec3::new(0.0, 0.0, -0.1), Vec3::Y, 50f32.to_radians())
}

fn settings(output: Output, sky: Option<Sky>) -> RenderSettings {
    RenderSettings {
        width: WIDTH,
        height: HEIGHT,
        output,
        lights: LightSource::Custom(Vec::new()),
        sky: sky.map_or(SkySource::None, SkySource::Custom),
        ..Default::default()
    }
}

fn voxels(structure: StructureKind) -> VoxelSettings {
    VoxelSettings { resolution: 64, structure, ..Default::default() }
}

fn uniform(intensity: f32) -> Sky {
    Sky::uniform(SKY).expect("sky").with_intensity(intensity)
}

/// A sky whose colour is its direction: (½ + ½·d) at every texel.
fn direction_sky() -> Sky {
    let (width, height) = (128u32, 64u32);
    let texels: Vec<[f32; 3]> = (0..width * height)
        .map(|i| {
            let uv = Vec2::new(((i % width) as f32 + 0.5) / width as f32, ((i / width) as f32 + 0.5) / height as f32);
            (Vec3::splat(0.5) + 0.5 * sky_direction(uv)).to_array()
        })
        .collect();
    Sky::from_equirect("direction sky", width, height, &texels).expect("sky")
}

/// Where pixel (x, y)'s centre ray meets the plane y = 0, if it does farther than `margin` from
/// the plane's edges.
fn plane_point(frame: &Frame, x: usize, y: usize, margin: f32) -> Option<Vec3> {
    let direction = frame.ray(x, y);
    let t = -frame.camera.position.y / direction.y;
    let p = frame.camera.position + direction * t;
    (t > 0.0 && p.x.abs() < 1.0 - margin && p.z.abs() < 1.0 - margin).then_some(p)
}

/// The largest relative error of the plane pixels' rgb against `expected(x, y)`, and how many
/// pixels were checked.
fn worst_error(frame: &Frame, expected: impl Fn(usize, usize) -> Vec3) -> (f32, usize) {
    let (mut worst, mut checked) = (0.0f32, 0);
    for y in 0..frame.height() {
        for x in 0..frame.width() {
            if plane_point(frame, x, y, 0.05).is_none() {
                continue;
            }
            let got = Vec4::from(frame.at(x, y)).truncate();
            let want = expected(x, y);
            worst = worst.max(((got - want).abs() / want).max_element());
            checked += 1;
        }
    }
    (worst, checked)
}

#[test]
fn an_open_plane_under_a_uniform_sky_gathers_albedo_times_its_radiance() {
    let ctx = context();
    let scene = plane(matte());
    for structure in [StructureKind::Octree, StructureKind::Dense] {
        let frame =
            render(&ctx, &scene, &voxels(structure), &camera(), &settings(Output::Indirect, Some(uniform(1.0))));
        let (worst, checked) = worst_error(&frame, |_, _| ALBEDO * SKY);
        println!("{structure:?}: indirect within {:.3} % of rho L over {checked} pixels", 100.0 * worst);
        assert!(checked > 1000 && worst <= CLOSED_FORM_TOLERANCE, "{structure:?}: {worst}");
    }
    // Linear in the intensity, down to 0 and up to 1e6; nothing without a sky.
    let voxels = voxels(StructureKind::Octree);
    for intensity in [0.0, 2.0, 1e6] {
        let frame = render(&ctx, &scene, &voxels, &camera(), &settings(Output::Indirect, Some(uniform(intensity))));
        assert!(frame.report.linear.iter().all(|p| !p[0].is_finite() || p[..3].iter().all(|c| c.is_finite())));
        let (worst, checked) = worst_error(&frame, |_, _| ALBEDO * SKY * intensity.max(f32::MIN_POSITIVE));
        let largest = frame.report.linear.iter().filter(|p| p[0].is_finite()).map(|p| p[2]).fold(0.0, f32::max);
        println!("intensity {intensity}: within {:.3} % ({checked} pixels), largest blue {largest}", 100.0 * worst);
        if intensity > 0.0 {
            assert!(worst <= CLOSED_FORM_TOLERANCE, "intensity {intensity}: {worst}");
        } else {
            assert_eq!(largest, 0.0, "a sky of intensity 0 gives no light");
        }
    }
    let dark = render(&ctx, &scene, &voxels, &camera(), &settings(Output::Indirect, None));
    assert!(dark.report.linear.iter().filter(|p| p[0].is_finite()).all(|p| p[..3] == [0.0; 3]), "no sky, no light");
}

#[test]
fn a_glossy_plane_reflects_fresnel_times_the_uniform_sky() {
    let ctx = context();
    let scene = plane(glossy());
    let frame = render(
        &ctx,
        &scene,
        &voxels(StructureKind::Octree),
        &camera(),
        &settings(Output::Specular, Some(uniform(1.0))),
    );
    let (worst, checked) = worst_error(&frame, |x, y| {
        let n_dot_v = -frame.ray(x, y).y;
        let fresnel = GLOSSY_BASE + (1.0 - GLOSSY_BASE) * (1.0 - n_dot_v).powi(5);
        fresnel * SKY
    });
    println!("specular within {:.3} % of F L over {checked} pixels", 100.0 * worst);
    assert!(checked > 1000 && worst <= CLOSED_FORM_TOLERANCE, "{worst}");
}

/// The GPU frame of `output` and the reference's (rendered here, same camera, no lights, the same
/// sky), as 3 values per pixel.
fn frame_and_reference(scene: &Scene, output: Output, sky: &Sky, samples: u32) -> (Vec<f32>, Vec<f32>, f64) {
    let ctx = context();
    let frame = render(&ctx, scene, &VoxelSettings::default(), &camera(), &settings(output, Some(sky.clone())));
    let gpu: Vec<f32> = frame.report.linear.iter().flat_map(|p| p[..3].to_vec()).collect();
    let reference_output =
        if output == Output::Specular { ReferenceOutput::Specular } else { ReferenceOutput::Indirect };
    let reference = ReferenceSettings {
        width: WIDTH,
        height: HEIGHT,
        output: reference_output,
        samples,
        seed: 5,
        ao_radius: 1.0,
        sky: Some(sky.clone()),
        bounces: ReferenceBounces::Count(1),
    };
    let (image, noise) = render_with_noise(&RayScene::new(scene), &camera(), &[], &reference, &|_| {});
    (gpu, image.values, noise.mae)
}

/// Measured (lavapipe, 128³ octree): relative MAE 0.016, mean −0.95 %, correlation 0.998; the
/// unoccluded negative control scores relative MAE 0.105.
const BLOCK_MAX_RELATIVE_MAE: f64 = 0.05;
const BLOCK_MAX_MEAN_ERROR: f64 = 0.03;

#[test]
fn a_block_shades_the_sky_light_as_the_reference_does() {
    let scene = plane_and_block(matte());
    let sky = uniform(1.0);
    let (gpu, truth, noise) = frame_and_reference(&scene, Output::Indirect, &sky, 256);
    let display = Display::Tonemapped { exposure: 0.0 };
    let measured = compare(&gpu, &truth, 3, (WIDTH, HEIGHT), display);
    let relative = measured.relative_mae.expect("lit");
    let mean = measured.relative_mean_error.expect("lit");
    println!(
        "sky light on the plane and block: relative MAE {relative:.4}, mean {:+.2} %, correlation {:.3} (reference noise MAE {noise:.5})",
        100.0 * mean,
        measured.correlation.unwrap_or(0.0)
    );
    // Cones that ignored the block would leave every pixel rho L: the block's shade is what is
    // measured here.
    let unoccluded: Vec<f32> = gpu
        .chunks_exact(3)
        .flat_map(|p| if p[0].is_finite() { (ALBEDO * SKY).to_array() } else { [f32::NAN; 3] })
        .collect();
    let control = compare(&unoccluded, &truth, 3, (WIDTH, HEIGHT), display);
    println!("unoccluded negative control: relative MAE {:.4}", control.relative_mae.expect("lit"));
    assert!(relative <= BLOCK_MAX_RELATIVE_MAE && mean.abs() <= BLOCK_MAX_MEAN_ERROR, "{relative} {mean}");
    assert!(control.relative_mae.expect("lit") > BLOCK_MAX_RELATIVE_MAE, "the control must fail");
}

/// Measured (lavapipe, 128³ octree): relative MAE 0.019, correlation 0.993; the sky turned half
/// a turn scores 0.58.
const REFLECTION_MAX_RELATIVE_MAE: f64 = 0.06;

#[test]
fn reflections_of_a_direction_coloured_sky_match_the_reference() {
    let scene = plane_and_block(glossy());
    let (gpu, truth, noise) = frame_and_reference(&scene, Output::Specular, &direction_sky(), 64);
    let display = Display::Tonemapped { exposure: 0.0 };
    let measured = compare(&gpu, &truth, 3, (WIDTH, HEIGHT), display);
    let relative = measured.relative_mae.expect("lit");
    println!(
        "reflected direction sky: relative MAE {relative:.4}, mean {:+.2} %, correlation {:.3} (reference noise MAE {noise:.5})",
        100.0 * measured.relative_mean_error.unwrap_or(f64::NAN),
        measured.correlation.unwrap_or(0.0)
    );
    assert!(relative <= REFLECTION_MAX_RELATIVE_MAE, "{relative}");
    // Negative control: the same sky turned half a turn about the vertical (d.x, d.z negated).
    let turned: Vec<[f32; 3]> = {
        let (width, height) = (128u32, 64u32);
        (0..width * height)
            .map(|i| {
                let uv =
                    Vec2::new(((i % width) as f32 + 0.5) / width as f32, ((i / width) as f32 + 0.5) / height as f32);
                let d = sky_direction(uv) * Vec3::new(-1.0, 1.0, -1.0);
                (Vec3::splat(0.5) + 0.5 * d).to_array()
            })
            .collect()
    };
    let turned = Sky::from_equirect("turned direction sky", 128, 64, &turned).expect("sky");
    let (gpu_turned, _, _) = frame_and_reference(&scene, Output::Specular, &turned, 1);
    let control = compare(&gpu_turned, &truth, 3, (WIDTH, HEIGHT), display);
    println!("turned sky negative control: relative MAE {:.4}", control.relative_mae.expect("lit"));
    assert!(control.relative_mae.expect("lit") > REFLECTION_MAX_RELATIVE_MAE, "the control must fail");
}

#[test]
fn a_glowing_box_without_lights_seen_face_on_is_lit_by_the_default_sun_and_sky() {
    let ctx = context();
    let mut glowing = matte();
    glowing.emissive = Vec3::new(0.0, 0.0, 0.2);
    let block = shapes::closed_box(Vec3::ZERO, Vec3::splat(1.0), 0);
    let scene = Scene::from_primitives("glowing box", vec![block], vec![glowing]);
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), WIDTH as f32 / HEIGHT as f32);
    let at_default = |output| RenderSettings { width: WIDTH, height: HEIGHT, output, ..Default::default() };
    let voxels = voxels(StructureKind::Octree);
    let direct = render(&ctx, &scene, &voxels, &camera, &at_default(Output::Direct));
    // The default camera looks along -Z at the box's +Z face, which fills the image's centre.
    let front = direct.seen_at(&scene, Vec3::new(0.0, 0.0, 0.5), 0.05);
    let sun = voxgi::gi::default_sun();
    let expected = ALBEDO / std::f32::consts::PI * sun.intensity * (-sun.direction.z) * sun.color;
    println!("direct light on the front face: {front:?}, closed form {expected}");
    assert!((Vec3::from_slice(&front[..3]) - expected).abs().max_element() < 0.01 * expected.max_element());
    // The sky lights the face the sun lights and the faces it does not.
    let indirect = render(&ctx, &scene, &voxels, &camera, &at_default(Output::Indirect));
    let front = indirect.seen_at(&scene, Vec3::new(0.0, 0.0, 0.5), 0.05);
    println!("indirect light on the front face: {front:?}");
    assert!(front[..3].iter().all(|&c| c > 0.01), "{front:?}");
    let unlit = RenderSettings { lights: LightSource::Custom(Vec::new()), ..at_default(Output::Indirect) };
    let dark = render(&ctx, &scene, &voxels, &camera, &unlit);
    let front = dark.seen_at(&scene, Vec3::new(0.0, 0.0, 0.5), 0.05);
    assert!(front[..3].iter().all(|&c| c == 0.0), "no lights, no default sky: {front:?}");
}

/// Narkowicz's ACES fit and the sRGB transfer function, as the display image encodes light.
fn displayed(linear: f32) -> f32 {
    let x = linear;
    let toned = (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0);
    if toned <= 0.0031308 { 12.92 * toned } else { 1.055 * toned.powf(1.0 / 2.4) - 0.055 }
}

#[test]
fn the_final_image_shows_the_sky_where_it_sees_no_geometry() {
    let ctx = context();
    let scene = plane(matte());
    let voxels = voxels(StructureKind::Octree);
    let frame = render(&ctx, &scene, &voxels, &camera(), &settings(Output::Final, Some(uniform(1.0))));
    // The camera looks down at the plane: its top row sees past the plane's far edge.
    let background: Vec<usize> = (0..WIDTH as usize).filter(|&x| !frame.at(x, 0)[0].is_finite()).collect();
    assert!(background.len() == WIDTH as usize, "the top row sees no geometry");
    let expected = SKY.to_array().map(|c| (displayed(c) * 255.0).round());
    for &x in &background {
        let shown = frame.report.display[x];
        assert!((0..3).all(|c| (f32::from(shown[c]) - expected[c]).abs() <= 1.0), "{shown:?} against {expected:?}");
    }
    // Without a sky the background is black.
    let dark = render(&ctx, &scene, &voxels, &camera(), &settings(Output::Final, None));
    assert!(background.iter().all(|&x| dark.report.display[x][..3] == [0, 0, 0]));
}
