// Records the git revision the library was built from (for the output metadata):
// `DRILLSWEEP_GIT_REV` from the environment when set (so that two builds of different
// commits can be compared byte for byte), else `git rev-parse HEAD` when the source is
// a git checkout and git is installed, else nothing.
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-env-changed=DRILLSWEEP_GIT_REV");
    println!("cargo:rerun-if-changed=build.rs");
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    if let Ok(rev) = std::env::var("DRILLSWEEP_GIT_REV") {
        println!("cargo:rustc-env=DRILLSWEEP_GIT_REV={}", rev.trim());
        return;
    }
    let rev = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(&dir)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    println!("cargo:rustc-env=DRILLSWEEP_GIT_REV={rev}");
    if let Ok(top) = Command::new("git")
        .args(["rev-parse", "--git-dir"])
        .current_dir(&dir)
        .output()
    {
        let git_dir = String::from_utf8_lossy(&top.stdout).trim().to_string();
        if !git_dir.is_empty() {
            let g = std::path::Path::new(&dir).join(git_dir);
            println!("cargo:rerun-if-changed={}", g.join("HEAD").display());
            println!("cargo:rerun-if-changed={}", g.join("refs").display());
        }
    }
}
