//! Whether a finished run still stands for the code: has anything that makes
//! a run (the physics crates, the co-simulation, the vehicle files, the
//! locked dependencies) changed between the commit that ran it and the
//! commit of this `roadvib`?
//!
//! Asked of git, in the working directory's repository. The validate code
//! itself (plan, report) is left out: it derives the scenario, whose text
//! the stamp holds, and reads the results, which it does afresh every time.

use std::process::Command;

/// The paths whose history decides (git pathspecs, from the repository's
/// top level).
pub const RUN_CODE: &[&str] = &[
    "soil",
    "vehicle",
    "protocol",
    "orchestrator",
    "Cargo.toml",
    "Cargo.lock",
    "scenarios/vehicles",
    ":(exclude)orchestrator/src/validate",
    ":(exclude)orchestrator/src/cmd/validate.rs",
    // tests, benchmarks and documents make no run
    ":(exclude)soil/src/tests",
    ":(exclude)soil/tests",
    ":(exclude)vehicle/tests",
    ":(exclude)vehicle/benches",
    ":(exclude)protocol/tests",
    ":(exclude)orchestrator/tests",
    ":(exclude,glob)**/*.md",
];

/// What git says about a run's commit against this build's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Freshness {
    /// No file of [`RUN_CODE`] differs.
    Fresh,
    /// These files differ.
    Changed(Vec<String>),
    /// Git cannot tell (no repository, an unknown or modified commit).
    Unknown(String),
}

/// Compares the code of commit `ran` (12 digits, maybe `-dirty`) with that
/// of `build` (this binary's; `-dirty` compares with the working tree).
pub fn freshness(ran: &str, build: &str) -> Freshness {
    if ran.ends_with("-dirty") {
        return Freshness::Unknown(format!(
            "it ran from a modified tree ({ran}), whose code git does not hold"
        ));
    }
    if ran == "unknown" || build == "unknown" {
        return Freshness::Unknown("the commit is not known".into());
    }
    let build_clean = build.strip_suffix("-dirty");
    let mut cmd = Command::new("git");
    cmd.args(["diff", "--name-only", ran]);
    if build_clean.is_none() {
        cmd.arg(build);
    }
    cmd.arg("--").args(RUN_CODE);
    // run from the repository's top level, where the pathspecs are rooted
    let top = Command::new("git")
        .args(["rev-parse", "--show-toplevel"])
        .output();
    match top {
        Ok(o) if o.status.success() => {
            cmd.current_dir(String::from_utf8_lossy(&o.stdout).trim());
        }
        _ => return Freshness::Unknown("not in a git repository".into()),
    }
    match cmd.output() {
        Ok(o) if o.status.success() => {
            let files: Vec<String> = String::from_utf8_lossy(&o.stdout)
                .lines()
                .map(str::to_string)
                .collect();
            if files.is_empty() {
                Freshness::Fresh
            } else {
                Freshness::Changed(files)
            }
        }
        Ok(o) => Freshness::Unknown(format!(
            "git diff {ran}: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Freshness::Unknown(format!("git: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn git(args: &[&str]) -> Option<String> {
        let o = Command::new("git").args(args).output().ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
    }

    #[test]
    fn a_commit_is_fresh_against_itself_and_unknown_when_dirty() {
        let Some(head) = git(&["rev-parse", "--short=12", "HEAD"]) else {
            return; // not a git checkout (a packaged source tree)
        };
        assert_eq!(freshness(&head, &head), Freshness::Fresh);
        assert!(matches!(
            freshness(&format!("{head}-dirty"), &head),
            Freshness::Unknown(_)
        ));
        assert!(matches!(
            freshness("0000000000ff", &head),
            Freshness::Unknown(_)
        ));
    }

    #[test]
    fn commits_of_this_history_are_judged_by_what_they_touched() {
        // a355a39 changed the soil kernel's CPML; cb9b87c only the validate
        // plan and report (fixed commits of main's history)
        if git(&["rev-parse", "--verify", "-q", "a355a39~1^{commit}"]).is_none()
            || git(&["rev-parse", "--verify", "-q", "cb9b87c~1^{commit}"]).is_none()
        {
            return; // a shallow clone or a packaged source tree
        }
        match freshness("a355a39~1", "a355a39") {
            Freshness::Changed(files) => {
                assert!(
                    files.iter().any(|f| f.starts_with("soil/src/")),
                    "{files:?}"
                )
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(freshness("cb9b87c~1", "cb9b87c"), Freshness::Fresh);
        // and the validate change seen from before the CPML change is the
        // CPML change
        assert!(matches!(
            freshness("a355a39~1", "cb9b87c"),
            Freshness::Changed(_)
        ));
        // 21097c9 and 044150b changed only tests, the README, validate code
        // and soil/PERFORMANCE.md after f040008 changed the soil kernel
        if git(&["rev-parse", "--verify", "-q", "f040008~1^{commit}"]).is_some()
            && git(&["rev-parse", "--verify", "-q", "044150b^{commit}"]).is_some()
        {
            assert_eq!(freshness("f040008", "044150b"), Freshness::Fresh);
            assert!(matches!(
                freshness("f040008~1", "044150b"),
                Freshness::Changed(_)
            ));
        }
    }
}
