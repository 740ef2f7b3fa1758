// Embeds an rpath to the libtorch that torch-sys linked against, so the binaries
// run without LD_LIBRARY_PATH. torch-sys (links = "tch") publishes its lib dir
// to direct dependents as DEP_TCH_LIBTORCH_LIB.
fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
