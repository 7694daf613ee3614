//! With the `torch` feature, lets binaries and tests find libtorch's shared libraries at run time
//! (an rpath to ./libtorch/lib), so nobody has to export LD_LIBRARY_PATH.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_TORCH").is_some() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("libtorch")
            .join("lib");
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
    }
}
