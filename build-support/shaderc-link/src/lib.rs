//! Nothing to call: depending on this crate (and naming it with `use voxgi_shaderc_link as _;`)
//! makes its build script's link directives apply to the dependent's final link, so voxgi's build
//! script, which compiles the GLSL with shaderc, links without any `.cargo/config.toml`.
