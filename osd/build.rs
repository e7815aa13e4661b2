//! Compiles the C++ shim over OpenSubdiv and links Debian's `libosd-dev` (`libosdCPU`).

fn main() {
    println!("cargo:rerun-if-changed=shim/osd_shim.cpp");
    println!("cargo:rerun-if-changed=shim/osd_shim.h");
    println!("cargo:rerun-if-env-changed=OSD_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=OSD_LIB_DIR");
    let include = std::env::var("OSD_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into());
    let header = std::path::Path::new(&include).join("opensubdiv/far/topologyRefiner.h");
    if !header.exists() {
        // A build script fails the build by panicking; say what to install rather than let the
        // C++ compiler report a missing header.
        panic!(
            "OpenSubdiv's headers are not at {}: install them with \
             `apt-get install -y --no-install-recommends libosd-dev g++` (Debian), or set \
             OSD_INCLUDE_DIR and OSD_LIB_DIR to an OpenSubdiv 3.5 installation",
            header.display()
        );
    }
    cc::Build::new()
        .cpp(true)
        .std("c++14")
        .include(&include)
        .file("shim/osd_shim.cpp")
        .warnings(true)
        .compile("reyes_osd_shim");
    if let Ok(dir) = std::env::var("OSD_LIB_DIR") {
        println!("cargo:rustc-link-search=native={dir}");
    }
    println!("cargo:rustc-link-lib=dylib=osdCPU");
}
