//! The C++ trampoline through which the shim calls an application's
//! callbacks (`src/callback.cpp`): an exception they throw is caught
//! there, as Embree catches it, and never unwinds into Rust.

fn main() {
    println!("cargo:rerun-if-changed=src/callback.cpp");
    cc::Build::new()
        .cpp(true)
        .file("src/callback.cpp")
        .flag_if_supported("-std=c++17")
        .compile("rsa_embree3_callback");
}
