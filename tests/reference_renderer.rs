//! The CPU reference renderer against closed forms, so that the golden tests measure the cone
//! tracer against something known to be right: AO under a parallel occluding plane (binary and
//! with distance falloff), direct light
//! from a point light, the indirect light from a square emitter (its form factor), the specular
//! light of a glossy metal under a large emitter and under half of one, alpha-masked holes, and
//! the noise estimate from two seeds; a uniform sky's irradiance πL on an open plane, and under a
//! roof with a hole ρL times the AO of an unbounded radius; bounces in a white furnace (a closed
//! box whose walls all emit Le with albedo ρ: every direction sees the same radiance, so B
//! bounces give exactly Le Σ_{k=1..B} ρ^k, and every bounce Le ρ/(1 − ρ)), with extra bounces
//! adding nothing on an open plane that sees only the sky; a sun with a size over an open plane,
//! high (the punctual light's irradiance) and half set (the share of its disk above the horizon,
//! by a one-dimensional quadrature of the cone).

use std::f64::consts::PI;

use glam::Vec3;
use voxgi::reference::{RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, render, render_with_noise};
use voxgi::scene::shapes::{closed_box, quad};
use voxgi::scene::{Camera, Light, Material, Scene, Sky};

/// A floor quad [-s, s]² at y = 0 facing up, seen straight down from y = 0.5 through a 10° view.
fn floor_scene(half_side: f32, mut extra: Vec<voxgi::scene::Primitive>, materials: Vec<Material>) -> Scene {
    let s = half_side;
    let v = Vec3::new;
    let mut primitives = vec![quad([v(-s, 0.0, s), v(s, 0.0, s), v(s, 0.0, -s), v(-s, 0.0, -s)], 0)];
    primitives.append(&mut extra);
    let mut all = vec![Material { base_color: Vec3::splat(0.5).extend(1.0), ..Default::default() }];
    all.extend(materials);
    Scene::from_primitives("floor", primitives, all)
}

fn down_camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 0.5, 0.0), Vec3::ZERO, Vec3::Z, 10f32.to_radians())
}

fn settings(output: ReferenceOutput, samples: u32, ao_radius: f32) -> ReferenceSettings {
    ReferenceSettings {
        width: 8,
        height: 8,
        output,
        samples,
        seed: 3,
        ao_radius,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    }
}

/// The centre (see `centre`) of `output` of `scene` seen by `camera` lit by its emitters alone,
/// at 16384 directions per pixel, and the noise RMSE its two seeds estimate.
fn centre_with_noise(scene: &Scene, camera: &Camera, output: ReferenceOutput) -> (f64, f64) {
    let settings = settings(output, 16384, 1.0);
    let (image, noise) = render_with_noise(&RayScene::new(scene), camera, &[], &settings, &|_| {});
    (f64::from(centre(&image.values, 3)), noise.rmse)
}

fn centre(values: &[f32], channels: usize) -> f32 {
    // The mean of the central 2x2 pixels' first channel.
    let at = |x: usize, y: usize| values[(y * 8 + x) * channels];
    (at(3, 3) + at(4, 3) + at(3, 4) + at(4, 4)) / 4.0
}

#[test]
fn ao_under_a_parallel_plane_is_the_squared_height_over_radius() {
    // Directions escape within r exactly when cos θ < h / r; under the cosine density that
    // happens with probability (h / r)².
    let (h, r) = (0.3f32, 0.5f32);
    let v = Vec3::new;
    let roof = quad([v(-5.0, h, -5.0), v(5.0, h, -5.0), v(5.0, h, 5.0), v(-5.0, h, 5.0)], 0);
    let scene = floor_scene(5.0, vec![roof], vec![]);
    // The camera sits under the roof, looking at the floor.
    let camera = Camera::look_at(Vec3::new(0.0, 0.2, 0.0), Vec3::ZERO, Vec3::Z, 10f32.to_radians());
    let image = render(&RayScene::new(&scene), &camera, &[], &settings(ReferenceOutput::Ao, 4096, r), &|_| {});
    let ao = centre(&image.values, 1);
    let expected = (h / r).powi(2);
    assert!((ao - expected).abs() < 0.01, "AO {ao}, closed form {expected}");
    // With the radius below the height nothing occludes.
    let open = render(&RayScene::new(&scene), &camera, &[], &settings(ReferenceOutput::Ao, 256, 0.29), &|_| {});
    assert_eq!(centre(&open.values, 1), 1.0);
    // With distance falloff f(d) = 1 − d/r the occlusion is ∫ 2c (1 − k/c) dc from c = k to 1,
    // k = h/r, that is (1 − k)².
    let falloff = render(&RayScene::new(&scene), &camera, &[], &settings(ReferenceOutput::AoFalloff, 4096, r), &|_| {});
    let ao = centre(&falloff.values, 1);
    let expected = 1.0 - (1.0 - h / r).powi(2);
    assert!((ao - expected).abs() < 0.01, "AO with falloff {ao}, closed form {expected}");
}

#[test]
fn a_uniform_sky_gives_a_plane_the_irradiance_pi_l_through_what_it_sees_open() {
    // An open plane under a sky of radiance L receives E = πL: its indirect light is ρ/π · πL.
    let sky = Sky::uniform(Vec3::new(0.4, 0.7, 1.0)).expect("sky").with_intensity(2.0);
    let with_sky = |output, samples, ao_radius| ReferenceSettings {
        sky: Some(sky.clone()),
        ..settings(output, samples, ao_radius)
    };
    let scene = floor_scene(1.0, vec![], vec![]);
    let image =
        render(&RayScene::new(&scene), &down_camera(), &[], &with_sky(ReferenceOutput::Indirect, 64, 1.0), &|_| {});
    let expected = 0.5 * Vec3::new(0.8, 1.4, 2.0);
    for pixel in image.values.chunks_exact(3) {
        assert!((Vec3::from_slice(pixel) - expected).abs().max_element() < 1e-5, "{pixel:?}, closed form {expected}");
    }
    // Under a roof with a hole, a direction brings L exactly where it escapes: the indirect
    // light is ρL times the AO of an unbounded radius, direction by direction (the same seed
    // draws the same directions).
    let v = Vec3::new;
    let roof = |x0: f32, x1: f32| quad([v(x0, 0.3, -5.0), v(x1, 0.3, -5.0), v(x1, 0.3, 5.0), v(x0, 0.3, 5.0)], 0);
    let scene = floor_scene(5.0, vec![roof(-5.0, -0.1), roof(0.2, 5.0)], vec![]);
    let camera = Camera::look_at(Vec3::new(0.0, 0.2, 0.0), Vec3::ZERO, Vec3::Z, 10f32.to_radians());
    let rays = RayScene::new(&scene);
    let indirect = render(&rays, &camera, &[], &with_sky(ReferenceOutput::Indirect, 256, 1e3), &|_| {});
    let ao = render(&rays, &camera, &[], &with_sky(ReferenceOutput::Ao, 256, 1e3), &|_| {});
    let albedo_times_sky = 0.5 * 2.0 * 0.7;
    for (pixel, open) in indirect.values.chunks_exact(3).zip(&ao.values) {
        assert!((pixel[1] - albedo_times_sky * open).abs() < 1e-5, "{} against {open}", pixel[1]);
        assert!((0.05..0.95).contains(open), "the hole shows: {open}");
    }
    // Without a sky, escaping directions bring nothing.
    let dark = render(&rays, &camera, &[], &settings(ReferenceOutput::Indirect, 64, 1.0), &|_| {});
    assert!(dark.values.iter().all(|&v| v == 0.0));
}

#[test]
fn direct_light_of_a_point_light_follows_the_inverse_square_law() {
    let scene = floor_scene(1.0, vec![], vec![]);
    let light = Light::point("bulb", Vec3::new(0.0, 2.0, 0.0), Vec3::ONE, 8.0);
    let image =
        render(&RayScene::new(&scene), &down_camera(), &[light], &settings(ReferenceOutput::Direct, 1, 1.0), &|_| {});
    // ρ/π · I cos θ / d² at the floor under the light, the pixels a few mm off centre.
    let expected = 0.5 / std::f32::consts::PI * 8.0 / 4.0;
    let value = centre(&image.values, 3);
    assert!((value - expected).abs() < 1e-3 * expected, "{value} vs {expected}");
    // A blocker between the light and the floor casts a hard shadow.
    let v = Vec3::new;
    let blocker = quad([v(-0.5, 1.0, -0.5), v(0.5, 1.0, -0.5), v(0.5, 1.0, 0.5), v(-0.5, 1.0, 0.5)], 0);
    let scene = floor_scene(1.0, vec![blocker], vec![]);
    let light = Light::point("bulb", Vec3::new(0.0, 2.0, 0.0), Vec3::ONE, 8.0);
    let camera = Camera::look_at(Vec3::new(0.0, 0.5, 0.0), Vec3::ZERO, Vec3::Z, 10f32.to_radians());
    let image = render(&RayScene::new(&scene), &camera, &[light], &settings(ReferenceOutput::Direct, 1, 1.0), &|_| {});
    assert_eq!(centre(&image.values, 3), 0.0);
}

/// The share of the solid angle of a cone of half-angle `half_angle`, its axis `elevation` above a
/// plane, that lies above the plane: for each angle α from the axis (its cosine uniform
/// over the cone), the share of azimuths φ with cos γ cos α + sin γ sin α cos φ > 0, γ the axis's
/// angle from the plane's normal.
fn cone_share_above_plane(half_angle: f64, elevation: f64) -> f64 {
    const STEPS: usize = 100_000;
    let gamma = PI / 2.0 - elevation;
    let lowest = half_angle.cos();
    let mut share = 0.0;
    for i in 0..STEPS {
        let cos_alpha = 1.0 - (i as f64 + 0.5) / STEPS as f64 * (1.0 - lowest);
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).sqrt();
        let bound = -gamma.cos() * cos_alpha / (gamma.sin() * sin_alpha).max(1e-300);
        share += bound.clamp(-1.0, 1.0).acos() / PI;
    }
    share / STEPS as f64
}

#[test]
fn a_sun_with_a_size_lights_an_open_plane_with_the_share_of_its_disk_above_the_horizon() {
    let scene = floor_scene(1.0, vec![], vec![]);
    let half_angle = 20f64.to_radians();
    for elevation_degrees in [60.0f64, 10.0] {
        let elevation = elevation_degrees.to_radians();
        let to_sun = Vec3::new(elevation.cos() as f32, elevation.sin() as f32, 0.0);
        let sun = Light { size: (2.0 * half_angle) as f32, ..Light::directional("sun", -to_sun, Vec3::ONE, 3.0) };
        let (image, noise) = render_with_noise(
            &RayScene::new(&scene),
            &down_camera(),
            &[sun],
            &settings(ReferenceOutput::Direct, 4096, 1.0),
            &|_| {},
        );
        let share = cone_share_above_plane(half_angle, elevation);
        let expected = 0.5 / PI * 3.0 * elevation.sin() * share;
        let value = f64::from(centre(&image.values, 3));
        println!(
            "elevation {elevation_degrees}°: {value:.5} against {expected:.5} (share {share:.4}), noise {:.1e}",
            noise.rmse
        );
        assert!((value - expected).abs() <= 0.01 * expected, "elevation {elevation_degrees}°: {value} vs {expected}");
        if elevation > half_angle {
            assert!((share - 1.0).abs() < 1e-9, "a sun wholly above the horizon: share {share}");
        } else {
            assert!(share < 0.9, "the control: half set, share {share}");
        }
    }
}

/// The form factor from a point to a parallel a × b rectangle at height h whose corner lies
/// straight above it.
fn corner_form_factor(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a / h, b / h);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

#[test]
fn indirect_light_from_a_square_emitter_matches_its_form_factor() {
    // The floor point under the centre of an emitting square (side 2a, height h, radiance Le)
    // has irradiance π Le F, F four corner form factors; its one-bounce outgoing radiance is
    // ρ/π · π Le F = ρ Le F.
    let (a, h, emission) = (0.4f32, 0.5f32, 2.0f32);
    let v = Vec3::new;
    let emitter = quad([v(-a, h, -a), v(a, h, -a), v(a, h, a), v(-a, h, a)], 1);
    let glow = Material { base_color: Vec3::ZERO.extend(1.0), emissive: Vec3::splat(emission), ..Default::default() };
    let scene = floor_scene(1.0, vec![emitter], vec![glow]);
    let camera = Camera::look_at(Vec3::new(0.0, 0.3, 0.0), Vec3::ZERO, Vec3::Z, 5f32.to_radians());
    let (value, noise) = centre_with_noise(&scene, &camera, ReferenceOutput::Indirect);
    let form_factor = 4.0 * corner_form_factor(f64::from(a), f64::from(a), f64::from(h));
    let expected = 0.5 * f64::from(emission) * form_factor;
    println!("indirect {value:.5}, closed form {expected:.5}, estimated noise RMSE {noise:.5}");
    assert!((value - expected).abs() < 0.01 * expected, "{value} vs {expected}");
    // The noise estimate is of the right size: a few times below the 1 % tolerance, not zero.
    assert!(noise > 0.0 && noise < 0.01 * expected, "noise {noise}");
}

#[test]
fn specular_light_of_a_glossy_metal_is_fresnel_times_what_its_cone_sees() {
    // Seen straight down, a metal floor (F0 = its base colour, n·v = 1) reflects along the
    // normal with a cone of half-angle α·90°, α = roughness²; directions are uniform in the
    // cone's solid angle. An emitter of radiance Le over the whole cone gives F0·Le; one that
    // covers only x > 0 takes exactly half the cone (the plane x = 0 holds its axis): F0·Le/2.
    let (base, roughness, height, emission) = (0.8f32, 0.6f32, 0.4f32, 3.0f32);
    let v = Vec3::new;
    let floor = quad([v(-1.0, 0.0, 1.0), v(1.0, 0.0, 1.0), v(1.0, 0.0, -1.0), v(-1.0, 0.0, -1.0)], 0);
    let metal = Material { base_color: Vec3::splat(base).extend(1.0), metallic: 1.0, roughness, ..Default::default() };
    let glow = Material { base_color: Vec3::ZERO.extend(1.0), emissive: Vec3::splat(emission), ..Default::default() };
    let half_angle = f64::from(roughness * roughness) * PI / 2.0;
    // Wide enough that the cone from every pixel's floor point stays inside it.
    let reach = 2.0 * height * half_angle.tan() as f32 + 0.1;
    for (x0, share) in [(-reach, 1.0), (0.0, 0.5)] {
        let emitter =
            quad([v(x0, height, -reach), v(reach, height, -reach), v(reach, height, reach), v(x0, height, reach)], 1);
        let scene =
            Scene::from_primitives("glossy floor", vec![floor.clone(), emitter], vec![metal.clone(), glow.clone()]);
        let camera = Camera::look_at(Vec3::new(0.0, 0.3, 0.0), Vec3::ZERO, Vec3::Z, 1f32.to_radians());
        let (value, noise) = centre_with_noise(&scene, &camera, ReferenceOutput::Specular);
        let expected = f64::from(base * emission) * share;
        println!("specular {value:.5} under {share} of the cone, closed form {expected:.5}, noise RMSE {noise:.5}");
        assert!((value - expected).abs() < 0.01 * expected, "{value} vs {expected}");
    }
}

#[test]
fn alpha_masked_texels_are_holes_for_every_ray() {
    use std::sync::Arc;
    use voxgi::scene::{AlphaMode, ColorSpace, Texture, Wrap};
    // A roof whose texture is transparent everywhere: AO under it is open.
    let v = Vec3::new;
    let roof = quad([v(-5.0, 0.3, -5.0), v(5.0, 0.3, -5.0), v(5.0, 0.3, 5.0), v(-5.0, 0.3, 5.0)], 1);
    let hole =
        Material { base_color_texture: Some(0), alpha_mode: AlphaMode::Mask, alpha_cutoff: 0.5, ..Default::default() };
    let mut scene = floor_scene(5.0, vec![roof], vec![hole]);
    scene.textures.push(Texture {
        name: "clear".into(),
        width: 2,
        height: 2,
        rgba8: Arc::new([255, 255, 255, 0].repeat(4)),
        color_space: ColorSpace::Srgb,
        wrap: [Wrap::Repeat; 2],
        linear_filter: true,
    });
    let camera = Camera::look_at(Vec3::new(0.0, 0.2, 0.0), Vec3::ZERO, Vec3::Z, 10f32.to_radians());
    let image = render(&RayScene::new(&scene), &camera, &[], &settings(ReferenceOutput::Ao, 256, 0.5), &|_| {});
    assert_eq!(centre(&image.values, 1), 1.0);
}

/// The indirect light seen from inside a closed box whose walls all emit `emission` with albedo
/// `albedo`, after `bounces`, at `samples` directions per pixel: the mean over the pixels and
/// the largest deviation from it.
fn furnace(albedo: f32, emission: f32, bounces: ReferenceBounces, samples: u32) -> (f64, f64) {
    let wall =
        Material { base_color: Vec3::splat(albedo).extend(1.0), emissive: Vec3::splat(emission), ..Default::default() };
    let scene = Scene::from_primitives("furnace", vec![closed_box(Vec3::ZERO, Vec3::ONE, 0)], vec![wall]);
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 0.3), Vec3::new(0.1, -0.2, -0.5), Vec3::Y, 60f32.to_radians());
    let settings = ReferenceSettings { bounces, ..settings(ReferenceOutput::Indirect, samples, 1.0) };
    let image = render(&RayScene::new(&scene), &camera, &[], &settings, &|_| {});
    let values: Vec<f64> = image.values.iter().map(|&v| f64::from(v)).collect();
    assert!(values.iter().all(|v| v.is_finite()), "the camera sees walls everywhere");
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    (mean, values.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max))
}

#[test]
fn a_white_furnace_sums_the_geometric_series_bounce_by_bounce() {
    let (albedo, emission) = (0.7f64, 2.0f64);
    for count in [1, 2, 3, 8] {
        let expected: f64 = (1..=count).map(|k| emission * albedo.powi(k)).sum();
        let (mean, spread) = furnace(albedo as f32, emission as f32, ReferenceBounces::Count(count as u32), 4);
        // Every path brings back the same value: no sampling noise, float rounding alone.
        assert!(
            (mean / expected - 1.0).abs() < 1e-5 && spread < 1e-5 * expected,
            "{count}: {mean} ± {spread} against {expected}"
        );
    }
    // Every bounce, by Russian roulette: unbiased, so the mean over 64 × 64 paths lies within a
    // few of its standard errors of the series' sum (the roulette's weights 1/ρ spread it).
    let expected = emission * albedo / (1.0 - albedo);
    let (mean, _) = furnace(albedo as f32, emission as f32, ReferenceBounces::All, 64);
    assert!((mean / expected - 1.0).abs() < 0.02, "every bounce: {mean} against {expected}");
    // A count short of it is measurably less: the control that the series' tail is there.
    let (eight, _) = furnace(albedo as f32, emission as f32, ReferenceBounces::Count(8), 4);
    assert!(eight < 0.95 * expected, "8 bounces {eight} against every bounce {expected}");
    // Albedo 1: every count stays finite and grows by Le per bounce; every bounce ends at the
    // path cap (MAX_PATH_REFLECTIONS), finite too. Over 64 reflections a path now and then
    // slips out between two of the box's triangles (measured: 0.6 % of the light).
    let (white, _) = furnace(1.0, 1.0, ReferenceBounces::Count(8), 4);
    assert!((white - 8.0).abs() < 1e-4, "albedo 1, 8 bounces: {white}");
    let (capped, _) = furnace(1.0, 1.0, ReferenceBounces::All, 4);
    let cap = f64::from(voxgi::reference::MAX_PATH_REFLECTIONS);
    assert!(capped.is_finite() && capped <= cap && capped > 0.98 * cap, "albedo 1, every bounce: {capped}");
}

#[test]
fn bounces_add_nothing_where_a_surface_sees_only_the_sky() {
    // An open plane's every direction escapes: ρL, whatever the count.
    let sky = Sky::uniform(Vec3::splat(0.8)).expect("sky");
    let scene = floor_scene(1.0, vec![], vec![]);
    for bounces in [ReferenceBounces::Count(1), ReferenceBounces::Count(4), ReferenceBounces::All] {
        let settings =
            ReferenceSettings { sky: Some(sky.clone()), bounces, ..settings(ReferenceOutput::Indirect, 64, 1.0) };
        let image = render(&RayScene::new(&scene), &down_camera(), &[], &settings, &|_| {});
        assert!(image.values.iter().all(|&v| (v - 0.4).abs() < 1e-5), "{bounces:?}");
    }
}
