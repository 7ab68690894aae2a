// Shared by the build.rs of every package that makes binaries or tests
// linking MuJoCo (included with `include!`). It checks that
// launch_scripts/setup.sh has put MuJoCo where .cargo/config.toml says, and
// adds that folder as an rpath, since LD_LIBRARY_PATH from cargo's [env]
// does not reach test binaries.
fn mujoco_rpath() {
    const VERSION: &str = "3.17.0";
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") else {
        println!(
            "cargo::error=MUJOCO_DYNAMIC_LINK_DIR is not set: build from the checkout \
             (its .cargo/config.toml sets it) after `bash launch_scripts/setup.sh`"
        );
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let lib = dir.join(format!("libmujoco.so.{VERSION}"));
    println!("cargo::rerun-if-changed={}", lib.display());
    if !lib.is_file() || !dir.join("libmujoco.so").is_file() {
        println!(
            "cargo::error=MuJoCo {VERSION} is missing from {}: run `bash launch_scripts/setup.sh` \
             in the project root to fetch it",
            dir.display()
        );
        return;
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
}
