//! `cargo run --example host_engine [-- --size WxH --frames N --revoxelize --out FILE.png]`: voxgi
//! inside a minimal host engine (see engine.rs), rendering the built-in Cornell box offscreen
//! with the engine's own G-buffer and writing voxgi's output to a PNG.

mod engine;

use engine::{Failure, HostOptions, run};

fn main() -> Result<(), Failure> {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // SAFETY: single-threaded at this point; the Vulkan loader reads it later.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
    let mut options = HostOptions { width: 320, height: 240, frames: 2, revoxelize_every_frame: false };
    let mut out = String::from("host_engine.png");
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{arg} needs a value"));
        match arg.as_str() {
            "--size" => {
                let text = value()?;
                let (w, h) = text.split_once('x').ok_or_else(|| format!("--size {text}: not WIDTHxHEIGHT"))?;
                options.width = w.parse().map_err(|e| format!("--size {text}: {e}"))?;
                options.height = h.parse().map_err(|e| format!("--size {text}: {e}"))?;
            }
            "--frames" => options.frames = value()?.parse().map_err(|e| format!("--frames: {e}"))?,
            "--out" => out = value()?,
            "--revoxelize" => options.revoxelize_every_frame = true,
            other => {
                return Err(
                    format!("unknown argument {other} (--size WxH, --frames N, --revoxelize, --out FILE.png)").into()
                );
            }
        }
    }
    if options.frames == 0 {
        return Err("--frames must be at least 1".into());
    }
    let frame = run(&options)?;
    println!("device      {}", frame.device);
    println!("voxgi recorded into the engine's last command buffer: {}", frame.recorded.join(", "));
    let picture = image::RgbaImage::from_raw(frame.width, frame.height, frame.rgba).ok_or("output size")?;
    picture.save(&out)?;
    println!("wrote       {out}");
    if frame.validation_errors > 0 {
        return Err(format!("the engine's validation messenger counted {} errors", frame.validation_errors).into());
    }
    println!("validation  0 errors");
    Ok(())
}
