//! The shared library's soname.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // C programs link against `librsa.so` and record `librsa.so.0`, the
    // ABI's major version (API.md).
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,librsa.so.0");
    }
}
