//! The example host engine (examples/host_engine) run headless: its own instance, device,
//! allocator and G-buffer pass, with voxgi recording voxelization, injection and cone tracing
//! into the engine's command buffer. Its image equals voxgi's own frame of the same view, and its
//! own validation messenger counts no error.

mod common;
#[path = "../examples/host_engine/engine.rs"]
#[allow(dead_code)]
mod engine;

use common::gi::render;
use common::*;
use voxgi::gi::{RenderSettings, VoxelSettings};
use voxgi::scene::{Camera, cornell};

#[test]
fn the_host_engine_renders_voxgi_s_frame_with_its_own_gbuffer() {
    let (width, height) = (96, 72);
    let options = engine::HostOptions { width, height, frames: 2, revoxelize_every_frame: true };
    let frame = engine::run(&options).expect("the host engine runs");
    assert_eq!(frame.validation_errors, 0, "the engine's own messenger counted validation errors");
    for pass in [
        "voxelize: rasterize large",
        "voxelize: split, compute small",
        "octree: leaf write",
        "inject light 0 view 0",
        "cones: AO + indirect diffuse",
        "composite",
    ] {
        assert!(frame.recorded.iter().any(|p| p == pass), "{pass} not in the engine's buffer: {:?}", frame.recorded);
    }
    assert!(!frame.recorded.iter().any(|p| p == "g-buffer"), "voxgi rendered a G-buffer of its own");

    // voxgi's own frame of the same scene, camera and settings, with its own G-buffer.
    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), width as f32 / height as f32);
    let settings = RenderSettings { width, height, ..Default::default() };
    let own = render(&ctx, &scene, &VoxelSettings::default(), &camera, &settings);
    let mut off = 0;
    let mut lit = 0;
    for (host, voxgi) in frame.rgba.chunks_exact(4).zip(&own.report.display) {
        off += (0..3).filter(|&c| host[c].abs_diff(voxgi[c]) > 2).count();
        lit += usize::from(host[..3].iter().any(|&v| v > 20));
    }
    assert!(lit * 2 > (width * height) as usize, "the engine's image is mostly dark: {lit} lit pixels");
    assert!(off * 1000 <= frame.rgba.len(), "{off} channel values differ from voxgi's own frame by more than 2");
}
