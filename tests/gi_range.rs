//! The numerical range of light: lights and emitters from 1e-6 to 1e6 times the Cornell box's,
//! with the exposure that compensates, and the box scaled by 1e-3 and 1e4 (its point light's
//! intensity by the square, so the irradiance stays), give finite buffers everywhere and the same
//! displayed image as the box itself. Voxel radiance and G-buffer emission are half floats stored
//! relative to the brightest light (`gi::radiance_scale`), so neither overflows nor underflows.
//! Auto exposure measures what the CPU rule (`passes::exposure::measure_exposure`) measures on
//! the frame's linear output read back, shows the output at that exposure, and absorbs the same
//! range of light with no compensation; it records its passes only for outputs that are light;
//! adapting, each frame takes its set share of the step toward the measure (a closed form).

mod common;

use common::gi::{Frame, assert_finite_buffers, render};
use common::*;
use glam::Mat4;
use voxgi::gi::{
    FrameTargets, GiRenderer, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings,
};
use voxgi::passes::exposure::measure_exposure;
use voxgi::reference::Display;
use voxgi::scene::{Camera, Scene, cornell};

fn settings(exposure: f32) -> RenderSettings {
    RenderSettings { width: 64, height: 48, exposure, shadow_map_size: 256, ..Default::default() }
}

fn frame_of(ctx: &voxgi::vk::Context, scene: &Scene, exposure: f32) -> Frame {
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 64.0 / 48.0);
    let voxels = VoxelSettings { resolution: 64, ..Default::default() };
    let frame = render(ctx, scene, &voxels, &camera, &settings(exposure));
    assert_finite_buffers(&frame);
    frame
}

/// Channel values of the two displayed images that differ by more than 2 of 255.
fn differing(a: &Frame, b: &Frame) -> usize {
    a.report
        .display
        .iter()
        .zip(&b.report.display)
        .map(|(p, q)| (0..3).filter(|&c| p[c].abs_diff(q[c]) > 2).count())
        .sum()
}

#[test]
fn lights_from_a_millionth_to_a_million_give_the_same_exposed_image() {
    let ctx = context();
    let reference = frame_of(&ctx, &cornell::cornell_box(), 0.0);
    for factor in [1e-6f32, 1e-3, 1e3, 1e6] {
        let mut scene = cornell::cornell_box();
        for light in &mut scene.lights {
            light.intensity *= factor;
        }
        for material in &mut scene.materials {
            material.emissive *= factor;
        }
        let frame = frame_of(&ctx, &scene, -factor.log2());
        let off = differing(&frame, &reference);
        println!(
            "lights x {factor:e}: {off} of {} channel values differ by more than 2",
            reference.report.display.len() * 3
        );
        assert!(off * 1000 <= reference.report.display.len() * 3, "lights x {factor:e}: {off} values differ");
    }
}

#[test]
fn a_box_scaled_by_a_thousandth_and_by_ten_thousand_looks_the_same() {
    let ctx = context();
    let reference = frame_of(&ctx, &cornell::cornell_box(), 0.0);
    for scale in [1e-3f32, 1e4] {
        let mut scene = cornell::cornell_box();
        for instance in &mut scene.instances {
            instance.transform = Mat4::from_scale(glam::Vec3::splat(scale)) * instance.transform;
        }
        for light in &mut scene.lights {
            light.position *= scale;
            light.intensity *= scale * scale;
        }
        let frame = frame_of(&ctx, &scene, 0.0);
        let off = differing(&frame, &reference);
        println!(
            "box x {scale:e}: {off} of {} channel values differ by more than 2",
            reference.report.display.len() * 3
        );
        assert!(off * 1000 <= reference.report.display.len() * 3, "box x {scale:e}: {off} values differ");
    }
}

fn auto_exposed(ctx: &voxgi::vk::Context, scene: &Scene, output: Output) -> Frame {
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 64.0 / 48.0);
    let voxels = VoxelSettings { resolution: 64, ..Default::default() };
    let settings = RenderSettings { auto_exposure: true, output, ..settings(0.0) };
    let frame = render(ctx, scene, &voxels, &camera, &settings);
    assert_finite_buffers(&frame);
    frame
}

#[test]
fn auto_exposure_measures_as_its_cpu_twin_and_absorbs_a_million_times_the_light() {
    let ctx = context();
    let base = auto_exposed(&ctx, &cornell::cornell_box(), Output::Final);
    let reading = base.report.exposure.expect("auto exposure reads back");
    let linear = &base.report.linear;
    let cpu = measure_exposure(linear.iter().map(|p| [p[0], p[1], p[2]]), 0.0);
    println!("GPU reading {reading:?}, CPU {cpu:?}");
    assert_eq!(reading.pixels, cpu.pixels, "the pixels that see geometry");
    assert!(cpu.pixels > 0 && (reading.ev - cpu.ev).abs() < 0.01, "GPU {reading:?} against CPU {cpu:?}");
    // The display is the linear output at the measured exposure.
    let shown = Display::Tonemapped { exposure: reading.ev };
    for (value, pixel) in linear.iter().zip(&base.report.display).filter(|(v, _)| !v[0].is_nan()) {
        for c in 0..3 {
            assert!(shown.encode(value[c]).abs_diff(pixel[c]) <= 1, "{value:?} shown as {pixel:?} at {reading:?}");
        }
    }
    let passes = base.recorded();
    let composite = passes.iter().position(|&p| p == "composite").expect("composite");
    assert_eq!(passes[composite..], ["composite", "exposure: histogram", "exposure: key", "display"], "{passes:?}");
    for factor in [1e-6f32, 1e6] {
        let mut scene = cornell::cornell_box();
        for light in &mut scene.lights {
            light.intensity *= factor;
        }
        for material in &mut scene.materials {
            material.emissive *= factor;
        }
        let frame = auto_exposed(&ctx, &scene, Output::Final);
        let ev = frame.report.exposure.expect("read back").ev;
        let off = differing(&frame, &base);
        println!(
            "lights x {factor:e}: {ev:+.3} EV (base {:+.3}), {off} channel values differ by more than 2",
            reading.ev
        );
        assert!((ev - (reading.ev - factor.log2())).abs() < 0.05, "lights x {factor:e}: {ev} EV");
        assert!(off * 1000 <= base.report.display.len() * 3, "lights x {factor:e}: {off} values differ");
    }
    // A frame that sees only black is not brightened: the compensation alone.
    let mut dark = cornell::cornell_box();
    dark.lights.iter_mut().for_each(|light| light.intensity = 0.0);
    dark.materials.iter_mut().for_each(|material| material.emissive = glam::Vec3::ZERO);
    let black = auto_exposed(&ctx, &dark, Output::Final).report.exposure.expect("read back");
    assert_eq!((black.ev, black.pixels), (0.0, reading.pixels), "{black:?}");
    // AO is shown as its value: nothing is measured.
    let ao = auto_exposed(&ctx, &cornell::cornell_box(), Output::Ao);
    assert!(ao.report.exposure.is_none());
    assert!(!ao.recorded().iter().any(|p| p.starts_with("exposure") || *p == "display"), "{:?}", ao.recorded());
}

#[test]
fn adapting_exposure_takes_its_share_of_the_step_each_frame() {
    let ctx = context();
    let gpu = ctx.gpu();
    let scene = cornell::cornell_box();
    let builders = VoxelBuilders::new(gpu).expect("builders");
    let voxels = VoxelSettings { resolution: 32, ..Default::default() };
    let voxel_scene = VoxelScene::build(gpu, &builders, &scene, &voxels).expect("voxel scene");
    let renderer = GiRenderer::new(gpu).expect("renderer");
    let mut lighting = SceneLighting::default();
    let mut targets = FrameTargets::new(gpu).expect("targets");
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 64.0 / 48.0);
    let rate = 0.25;
    let mut ev = |targets: &mut FrameTargets, compensation: f32| {
        let settings = RenderSettings {
            auto_exposure: true,
            exposure_adaptation: Some(rate),
            exposure: compensation,
            ..settings(0.0)
        };
        common::gi::record_frame(&ctx, &renderer, (&voxel_scene, &mut lighting, targets), &camera, &settings);
        targets.exposure_reading().expect("read back").expect("auto exposure").ev
    };
    // The first frame takes its own measure.
    let first = ev(&mut targets, 0.0);
    // Two stops of compensation move the target by exactly 2 (the light is the same): each frame
    // takes a quarter of what is left of the step.
    for k in 1..=4 {
        let expected = first + 2.0 * (1.0 - (1.0 - rate).powi(k));
        let got = ev(&mut targets, 2.0);
        println!("frame {k}: {got:+.4} EV, closed form {expected:+.4}");
        assert!((got - expected).abs() < 1e-4, "frame {k}: {got} EV, expected {expected}");
    }
    // A cut starts anew.
    targets.reset_history();
    let cut = ev(&mut targets, 2.0);
    assert!((cut - (first + 2.0)).abs() < 1e-4, "after a reset: {cut} EV, expected {}", first + 2.0);
    common::assert_no_validation_errors(&ctx);
}
