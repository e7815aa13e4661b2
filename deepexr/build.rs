//! Compiles the C++ shim over OpenEXR and links Debian's `libopenexr-dev` (found with
//! pkg-config, as OpenEXR installs an `OpenEXR.pc`).

fn main() {
    println!("cargo:rerun-if-changed=shim/deep_exr_shim.cpp");
    println!("cargo:rerun-if-changed=shim/deep_exr_shim.h");
    let library = match pkg_config::Config::new()
        .atleast_version("3.0")
        .probe("OpenEXR")
    {
        Ok(library) => library,
        // A build script fails the build by panicking; say what to install rather than let the
        // C++ compiler report a missing header.
        Err(e) => panic!(
            "OpenEXR 3's development files were not found ({e}): install them with \
             `apt-get install -y --no-install-recommends libopenexr-dev pkg-config g++` \
             (Debian), or set PKG_CONFIG_PATH to an OpenEXR 3 installation's pkgconfig folder"
        ),
    };
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .std("c++14")
        .file("shim/deep_exr_shim.cpp")
        .warnings(true);
    for dir in &library.include_paths {
        build.include(dir);
    }
    build.compile("reyes_deep_exr_shim");
}
