//! Gives the double the soname and the symbol versions of the real library, so that a directory
//! holding it as `libcomedi.so.0` on `LD_LIBRARY_PATH` replaces libcomedi for an unmodified,
//! dynamically linked program (such as `rtd --features comedi`).
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=libcomedi.map");
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libcomedi.so.0");
    println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={dir}/libcomedi.map");
}
