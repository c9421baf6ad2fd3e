//! Records the git commit the binary was built from (for `summary.json`),
//! or "unknown" outside a git checkout.
fn main() {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let dirty = std::process::Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty());
    println!(
        "cargo:rustc-env=ROADVIB_GIT_COMMIT={commit}{}",
        if dirty { "-dirty" } else { "" }
    );
    // A commit moves HEAD's branch ref and rewrites the index; an edit of
    // any source file must rerun this too, or a modified tree would be
    // recorded as its last clean commit.
    for path in [
        "../.git/HEAD",
        "../.git/index",
        "../.git/refs/heads",
        "src",
        "../post/src",
        "../study/src",
        "../cli/src",
        "../soil/src",
        "../vehicle/src",
        "../protocol/src",
        "../Cargo.toml",
        "../Cargo.lock",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
}
