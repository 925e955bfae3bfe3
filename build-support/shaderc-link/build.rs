//! Debian's `libshaderc_combined.a` holds only shaderc's own objects, and its `libshaderc.so`
//! leaves about 36 glslang and SPIRV-Tools symbols undefined: whatever links shaderc from the
//! system must also link these static archives. `cargo:rustc-link-lib` (unlike
//! `cargo:rustc-link-arg`) reaches every crate that depends on this one, so the libraries follow
//! voxgi's build script into any workspace.

use std::path::{Path, PathBuf};

/// The archives shaderc needs, dependents before their dependencies (for order-sensitive
/// linkers).
const LIBRARIES: [&str; 8] = [
    "glslang",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "OGLCompiler",
    "SPIRV",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let candidates: Vec<PathBuf> = std::env::var_os("SHADERC_LIB_DIR")
        .map(PathBuf::from)
        .into_iter()
        .chain([format!("/usr/lib/{arch}-linux-gnu"), "/usr/lib64".into(), "/usr/lib".into()].map(PathBuf::from))
        .collect();
    let found =
        candidates.iter().find(|dir| dir.join("libglslang.a").exists() && dir.join("libSPIRV-Tools.a").exists());
    let Some(dir) = found else {
        // Not a Debian-style system install (a Vulkan SDK or shaderc built from source carries
        // these symbols itself): nothing to add.
        println!(
            "cargo:warning=voxgi-shaderc-link: no libglslang.a and libSPIRV-Tools.a in {}; linking shaderc as it is",
            candidates.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
        );
        return;
    };
    link(dir);
}

fn link(dir: &Path) {
    println!("cargo:rustc-link-search=native={}", dir.display());
    for library in LIBRARIES {
        println!("cargo:rustc-link-lib=static={library}");
    }
    // glslang and SPIRV-Tools are C++.
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
