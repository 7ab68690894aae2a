// Shared by the build.rs of the packages whose binaries write run records
// (included with `include!`): it sets SPATIAL_EE_GIT_COMMIT (the commit
// checked out) and SPATIAL_EE_GIT_DIRTY (whether tracked files differ from
// it) for `record::build_info!`, which puts them in a run's provenance.
// Outside a git checkout (a source archive) neither is set. The script runs
// again when HEAD, the branch it names, the index or a compiled source
// changes, so a commit or an edit reaches the next build.
fn git_build_info() {
    let git = |args: &[&str]| -> Option<String> {
        let out = std::process::Command::new("git")
            .args(["--no-optional-locks"])
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()?;
        out.status
            .success()
            .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    let (Some(top), Some(git_dir)) = (
        git(&["rev-parse", "--show-toplevel"]),
        git(&["rev-parse", "--absolute-git-dir"]),
    ) else {
        return;
    };
    let git_dir = std::path::PathBuf::from(git_dir);
    for f in ["HEAD", "index", "packed-refs"] {
        println!("cargo::rerun-if-changed={}", git_dir.join(f).display());
    }
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        println!("cargo::rerun-if-changed={}", git_dir.join(branch).display());
    }
    let top = std::path::PathBuf::from(top);
    for p in [
        "Cargo.toml",
        "Cargo.lock",
        "src",
        "crates",
        "msgs",
        "nodes",
        "third_party_patches",
    ] {
        println!("cargo::rerun-if-changed={}", top.join(p).display());
    }
    let Some(commit) = git(&["rev-parse", "HEAD"]) else {
        return;
    };
    println!("cargo::rustc-env=SPATIAL_EE_GIT_COMMIT={commit}");
    if let Some(status) = git(&["status", "--porcelain", "--untracked-files=no"]) {
        println!("cargo::rustc-env=SPATIAL_EE_GIT_DIRTY={}", !status.is_empty());
    }
}
