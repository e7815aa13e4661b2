//! Compiles the C++ shim over OpenSubdiv and links Debian's `libosd-dev` (`libosdCPU`).

fn main() {
    println!("cargo:rerun-if-changed=shim/osd_shim.cpp");
    println!("cargo:rerun-if-changed=shim/osd_shim.h");
    let include = std::env::var("OSD_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into());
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
