// Records the git revision the binary was built from (for the output metadata), when
// the source is a git checkout and git is installed; otherwise nothing.
use std::process::Command;

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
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
    println!("cargo:rerun-if-changed=build.rs");
}
