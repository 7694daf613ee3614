//! With the `torch` feature, lets binaries and tests find libtorch's shared libraries at run time
//! (an rpath to ./libtorch/lib, and to libtorch/lib beside the binary), so nobody has to export
//! LD_LIBRARY_PATH.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=CARGO_MANIFEST_DIR");
    if std::env::var_os("CARGO_FEATURE_TORCH").is_some() {
        // Where the checkout is now, read when the script runs: `env!` would keep the place
        // the script was first compiled in, which a moved or copied checkout no longer is.
        let root = std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
        let dir = std::path::Path::new(&root).join("libtorch").join("lib");
        // Beside the checkout's copy, a `libtorch` folder beside the binary, for installs that
        // take it along.
        println!(
            "cargo:rustc-link-arg=-Wl,-rpath,{}:$ORIGIN/libtorch/lib",
            dir.display()
        );
        println!("cargo:rustc-env=BTC_LIBTORCH_LIB={}", dir.display());
    }
}
