//! Whether a finished run still stands for the code: has anything that makes
//! a run (the physics crates, the co-simulation, the vehicle files, the
//! locked dependencies) changed between the commit that ran it and the
//! commit of this `roadvib`?
//!
//! Asked of git, in the working directory's repository. The study code
//! itself (this crate: plan, report) is left out: it derives the scenario,
//! whose text the stamp holds, and reads the results, which it does afresh
//! every time. So are the benchmarks, which no run calls; the products a
//! run derives from its files after writing them, which the archive does
//! not keep (it keeps `summary.json` and the axle loads, [`crate::archive`];
//! the products are the `roadvib-post` crate and `orchestrator/src/results`
//! but for `summary.json`'s types); and a Rust file whose code is the same
//! once its comments are left out ([`rust_code`]): comments and doc
//! comments compile to nothing a run does.

use std::process::Command;

/// The paths whose history decides (git pathspecs, from the repository's
/// top level).
pub const RUN_CODE: &[&str] = &[
    "soil",
    "vehicle",
    "protocol",
    "orchestrator",
    // the command line: parses and dispatches `run`, `soil` and `vehicle`
    "cli",
    // the PPV's definition, which the summary's peaks use too
    "post/src/analysis/peak.rs",
    "Cargo.toml",
    "Cargo.lock",
    "scenarios/vehicles",
    // not `study` (this crate) nor the rest of `post` (the analysis and the
    // plots, products derived after a run, see below), nor their paths
    // before they were crates of their own:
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
    // benchmarks: no run calls them
    ":(exclude)soil/src/bench.rs",
    ":(exclude)soil/examples",
    ":(exclude)orchestrator/src/cmd/bench.rs",
    // what a run derives from its own files once they are written (ppv.csv,
    // the plots, report.md), and the commands that only read runs: the
    // archive keeps none of it (the report derives it afresh), so it
    // cannot change an archived run; `summary.json`'s own types stay
    ":(exclude)orchestrator/src/results/mod.rs",
    ":(exclude)orchestrator/src/results/pass.rs",
    ":(exclude)orchestrator/src/results/pass",
    ":(exclude)orchestrator/src/results/markdown.rs",
    ":(exclude)orchestrator/src/results/config.rs",
    ":(exclude)orchestrator/src/results/compare.rs",
    // (and `post/`, the plot and analysis modules since they moved there,
    // with the plots' font)
    ":(exclude)orchestrator/src/plot",
    ":(exclude)orchestrator/src/analysis",
    ":(exclude)orchestrator/assets",
    ":(exclude)orchestrator/src/cmd/report.rs",
    ":(exclude)orchestrator/src/cmd/compare.rs",
    ":(exclude)orchestrator/src/cmd/dispersion.rs",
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
    // a dirty build is compared with the working tree
    let (build, dirty) = match build.strip_suffix("-dirty") {
        Some(b) => (b, true),
        None => (build, false),
    };
    let mut cmd = Command::new("git");
    cmd.args(["diff", "--name-only", ran]);
    if !dirty {
        cmd.arg(build);
    }
    cmd.arg("--").args(RUN_CODE);
    // run from the repository's top level, where the pathspecs are rooted
    let top = match Command::new("git")
        .args(["rev-parse", "--show-toplevel"])
        .output()
    {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_string(),
        _ => return Freshness::Unknown("not in a git repository".into()),
    };
    cmd.current_dir(&top);
    match cmd.output() {
        Ok(o) if o.status.success() => {
            let files: Vec<String> = String::from_utf8_lossy(&o.stdout)
                .lines()
                .filter(|f| !same_rust_code(&top, f, ran, build, dirty))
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

/// Whether Rust file `path` (from the repository's top level `top`) has
/// the same code, comments left out, at commit `ran` and at `build` (in
/// the working tree if `dirty`). Anything else, or a file missing on one
/// side, is not the same.
fn same_rust_code(top: &str, path: &str, ran: &str, build: &str, dirty: bool) -> bool {
    if !path.ends_with(".rs") {
        return false;
    }
    let show = |commit: &str| {
        let o = Command::new("git")
            .current_dir(top)
            .args(["show", &format!("{commit}:{path}")])
            .output()
            .ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let now = if dirty {
        std::fs::read_to_string(std::path::Path::new(top).join(path)).ok()
    } else {
        show(build)
    };
    match (show(ran), now) {
        (Some(a), Some(b)) => rust_code(&a) == rust_code(&b),
        _ => false,
    }
}

/// The code of Rust source `text`: its tokens without comments (line,
/// doc and nested block comments), whitespace left only where it
/// separates two word characters (where it could join two tokens).
/// String, raw string and character literals are kept verbatim;
/// a lifetime is not a character literal.
pub fn rust_code(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let word = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = String::with_capacity(text.len());
    // whitespace (or a comment) since the last character kept
    let mut gap = false;
    let mut i = 0;
    let keep = |out: &mut String, gap: &mut bool, ch: char| {
        if *gap && out.chars().next_back().is_some_and(word) && word(ch) {
            out.push(' ');
        }
        *gap = false;
        out.push(ch);
    };
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch.is_whitespace() {
            gap = true;
            i += 1;
        } else if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            gap = true;
        } else if ch == '/' && next == Some('*') {
            let mut depth = 0usize;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            gap = true;
        } else if let Some(end) = raw_string_end(&c, i) {
            for &k in &c[i..end] {
                keep(&mut out, &mut gap, k);
            }
            i = end;
        } else if ch == '"' {
            let mut j = i + 1;
            while j < c.len() && c[j] != '"' {
                j += if c[j] == '\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(c.len());
            for &k in &c[i..end] {
                keep(&mut out, &mut gap, k);
            }
            i = end;
        } else if ch == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // a character literal ('x', '\n', '\'', '\u{..}'); else a
            // lifetime
            let mut j = if next == Some('\\') { i + 3 } else { i + 2 };
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            let end = (j + 1).min(c.len());
            for &k in &c[i..end] {
                keep(&mut out, &mut gap, k);
            }
            i = end;
        } else {
            keep(&mut out, &mut gap, ch);
            i += 1;
        }
    }
    out
}

/// Where the raw string literal (`r"…"`, `r#"…"#`, `br"…"`) starting at
/// `i` ends (one past its last character), if one starts there.
fn raw_string_end(c: &[char], i: usize) -> Option<usize> {
    if i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_') {
        return None;
    }
    let mut j = i;
    if c.get(j) == Some(&'b') {
        j += 1;
    }
    if c.get(j) != Some(&'r') {
        return None;
    }
    j += 1;
    let hashes = c[j..].iter().take_while(|&&h| h == '#').count();
    j += hashes;
    if c.get(j) != Some(&'"') {
        return None;
    }
    j += 1;
    while j < c.len() {
        if c[j] == '"'
            && c[j + 1..]
                .iter()
                .take(hashes)
                .filter(|&&h| h == '#')
                .count()
                == hashes
        {
            return Some(j + 1 + hashes);
        }
        j += 1;
    }
    Some(c.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_layout_are_not_code() {
        let a = "/// Doc.\n//! Inner.\nfn f(x: u32) -> u32 { // why\n    x + 1 /* a /* nested */ one */\n}\n";
        let b = "fn f(x: u32) -> u32 {\n    x + 1\n}";
        assert_eq!(rust_code(a), rust_code(b));
        assert_eq!(rust_code(b), "fn f(x:u32)->u32{x+1}");
        // words stay apart, and a changed token is a change
        assert_eq!(rust_code("pub  fn\n g"), "pub fn g");
        assert_ne!(rust_code(b), rust_code(&b.replace("+ 1", "+ 2")));
    }

    #[test]
    fn literals_are_kept_verbatim() {
        // comment markers and spaces inside literals are code
        let s = r##"let u = "http://a  b"; let r = r#"/* "x" */"#; let c = '/'; let q = '\'';"##;
        assert_eq!(
            rust_code(s),
            r##"let u="http://a  b";let r=r#"/* "x" */"#;let c='/';let q='\'';"##
        );
        assert_ne!(rust_code(r#"f("a b")"#), rust_code(r#"f("a  b")"#));
        // an escaped quote does not end a string
        assert_eq!(rust_code(r#"f("a\" // b")"#), r#"f("a\" // b")"#);
        // a lifetime is not a character literal
        assert_eq!(
            rust_code("fn f<'a>(x: &'a str) -> &'a str { x } // c"),
            "fn f<'a>(x:&'a str)->&'a str{x}"
        );
        assert_eq!(rust_code("let b = br\"x  y\"; // c"), "let b=br\"x  y\";");
    }

    #[test]
    fn comment_only_changes_of_this_history_keep_a_run_fresh() {
        // f2e0ed9 changed the layered engine's default grading (code);
        // 2158123 only doc comments in soil/src (and tests, documents), and
        // f87b66e this module (fixed commits of main's history)
        if git(&["rev-parse", "--verify", "-q", "e501a6d^{commit}"]).is_none()
            || git(&["rev-parse", "--verify", "-q", "2158123^{commit}"]).is_none()
        {
            return; // a shallow clone or a packaged source tree
        }
        assert_eq!(
            freshness("e501a6d", "f2e0ed9"),
            Freshness::Changed(vec!["soil/src/layered/mod.rs".into()])
        );
        assert_eq!(freshness("f2e0ed9", "2158123"), Freshness::Fresh);
        // the diff really held Rust files of the run code
        let files = git(&[
            "diff",
            "--name-only",
            "f2e0ed9",
            "2158123",
            "--",
            ":/soil/src",
        ])
        .unwrap();
        assert!(
            files.lines().any(|f| f == "soil/src/layered/mod.rs"),
            "{files}"
        );
        assert!(matches!(
            freshness("e501a6d", "2158123"),
            Freshness::Changed(_)
        ));
        // 915fd30 rewrote results/pass.rs, which only derives products
        if git(&["rev-parse", "--verify", "-q", "915fd30^{commit}"]).is_some() {
            assert_eq!(freshness("f2e0ed9", "915fd30"), Freshness::Fresh);
        }
    }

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
