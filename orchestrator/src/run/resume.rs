//! `roadvib run --resume`: which passes of an interrupted attempt at a run
//! are finished, so that only the unfinished ones run again.
//!
//! A pass is finished when its folder holds [`MARKER`], written last (to a
//! temporary name, then renamed, so a kill leaves either no marker or a
//! whole one). The marker names the pass, the SHA-256 of the run's inputs
//! (the scenario text and every vehicle file it names) and the size and
//! SHA-256 of every file the pass wrote; a pass whose files do not match
//! its marker is not finished. An attempt is the folder an interrupted run
//! left: `<DIR>.incomplete` (a run stopped by Ctrl-C, SIGTERM or a failure)
//! or `.<name>.partial-<pid>` beside `DIR` (a run killed outright, whose
//! process is gone).

use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// File name of a finished pass's completion marker.
pub const MARKER: &str = "PASS_COMPLETE.json";

/// A finished pass's [`MARKER`]. The fields are the file's keys, in the
/// file's (alphabetical) order; a marker that does not read as one marks
/// no finished pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PassMarker {
    /// Every file the pass wrote, in path order.
    files: Vec<FileDigest>,
    /// Commit of the `roadvib` that ran the pass (informative: not checked).
    #[serde(default)]
    git_commit: String,
    /// SHA-256 (hex) of the run's inputs ([`inputs_sha256`]); a marker
    /// without it was made from other inputs than any run's.
    #[serde(default)]
    inputs_sha256: String,
    /// Pass name.
    pass: String,
    /// Index of the pass in the scenario, from 0.
    pass_index: usize,
    /// Version of the `roadvib` that ran the pass (informative).
    #[serde(default)]
    roadvib_version: String,
    /// Wall time of the pass, s (null or absent: not recorded, taken as 0).
    #[serde(default)]
    wall_s: Option<f64>,
}

/// One file of a [`PassMarker`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct FileDigest {
    /// Size, bytes.
    bytes: u64,
    /// Path relative to the pass folder.
    path: String,
    /// SHA-256 (hex) of its bytes.
    sha256: String,
}

/// Why an interrupted run cannot be resumed.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// The inputs changed since the attempt: its passes would not be the
    /// passes of this scenario.
    #[error(
        "{}: cannot resume: the scenario, a vehicle file or a road profile changed since the interrupted run (pass {pass:?} was computed from inputs with SHA-256 {was}, they now have {now}); run again without --resume (the interrupted results stay in {})",
        scenario.display(),
        attempt.display()
    )]
    Changed {
        /// The scenario file given now.
        scenario: PathBuf,
        /// The interrupted run's folder.
        attempt: PathBuf,
        /// The first kept pass whose inputs differ.
        pass: String,
        /// Inputs hash recorded by that pass.
        was: String,
        /// Inputs hash now.
        now: String,
    },
    /// A file system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// SHA-256 (hex) of the inputs that decide a run's results: the scenario
/// file's bytes, each vehicle file's path and bytes and each measured road
/// profile's path and bytes (of `[road]` and of every `[pass.road]`), in a
/// fixed order.
pub fn inputs_sha256(scn: &Scenario) -> String {
    use sha2::Digest;
    let mut h = sha2::Sha256::new();
    h.update(b"scenario\0");
    h.update(std::fs::read(&scn.path).unwrap_or_default());
    let base = scn.path.parent().unwrap_or(Path::new("."));
    let roads = std::iter::once(&scn.file.road)
        .chain(scn.file.passes.iter().filter_map(|p| p.road.as_ref()));
    let profiles = roads
        .flat_map(|r| r.obstacles.iter())
        .filter_map(|o| match o {
            vehicle::road::ObstacleSpec::Measured { file, .. } => Some(file),
            _ => None,
        });
    let files = scn
        .vehicles
        .keys()
        .map(|f| ("vehicle", f))
        .chain(profiles.map(|f| ("profile", f)));
    for (kind, rel) in files {
        h.update(format!("\0{kind}\0").as_bytes());
        h.update(rel.to_string_lossy().as_bytes());
        h.update(b"\0");
        h.update(std::fs::read(base.join(rel)).unwrap_or_default());
    }
    hex(&h.finalize())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResumeError + '_ {
    move |source| ResumeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Every regular file under `dir` (relative paths, sorted), the marker
/// and its temporary file excluded.
fn files_under(dir: &Path) -> Result<Vec<PathBuf>, ResumeError> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let here = dir.join(&rel);
        for e in std::fs::read_dir(&here).map_err(io(&here))? {
            let e = e.map_err(io(&here))?;
            let name = rel.join(e.file_name());
            let kind = e.file_type().map_err(io(&here))?;
            if kind.is_dir() {
                stack.push(name);
            } else if kind.is_file() && !name.to_string_lossy().starts_with(MARKER) {
                out.push(name);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Size (bytes) and SHA-256 of a file.
fn file_digest(path: &Path) -> Result<(u64, String), ResumeError> {
    use sha2::Digest;
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(io(path))?;
    let mut h = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut n = 0u64;
    loop {
        let k = f.read(&mut buf).map_err(io(path))?;
        if k == 0 {
            break;
        }
        n += k as u64;
        h.update(&buf[..k]);
    }
    Ok((n, hex(&h.finalize())))
}

/// Marks the pass `index` (`name`) in `pdir` finished: lists every file in
/// the folder with its size and hash, and the run's `inputs` hash, then
/// renames the marker into place. Call it after the pass's last file is
/// written; `wall_s` is the pass's wall time (s).
pub fn write_marker(
    pdir: &Path,
    index: usize,
    name: &str,
    inputs: &str,
    wall_s: f64,
) -> Result<(), ResumeError> {
    let mut files = Vec::new();
    for rel in files_under(pdir)? {
        let (bytes, sha256) = file_digest(&pdir.join(&rel))?;
        files.push(FileDigest {
            path: rel.to_string_lossy().into_owned(),
            bytes,
            sha256,
        });
    }
    let marker = PassMarker {
        files,
        git_commit: env!("ROADVIB_GIT_COMMIT").into(),
        inputs_sha256: inputs.into(),
        pass: name.into(),
        pass_index: index,
        roadvib_version: env!("CARGO_PKG_VERSION").into(),
        wall_s: Some(wall_s),
    };
    let text = serde_json::to_string_pretty(&marker).expect("strings and numbers serialise");
    let tmp = pdir.join(format!("{MARKER}.tmp"));
    std::fs::write(&tmp, text + "\n").map_err(io(&tmp))?;
    let dest = pdir.join(MARKER);
    std::fs::rename(&tmp, &dest).map_err(io(&dest))
}

/// A pass folder whose marker says it was finished from other inputs than
/// the run's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the pass was computed from inputs with SHA-256 {was}")]
pub struct OtherInputs {
    /// The inputs hash its marker records.
    pub was: String,
}

/// What a pass folder's marker says: `Ok(Some(wall_s))` when the pass
/// `index` (`name`) is finished with the inputs `inputs`, `Ok(None)` when it
/// is not (no marker, another pass's, or a file missing or changed), an
/// error when it was finished from other inputs.
pub fn finished_pass(
    pdir: &Path,
    index: usize,
    name: &str,
    inputs: &str,
) -> Result<Option<(f64, String)>, OtherInputs> {
    let Some(m) = std::fs::read_to_string(pdir.join(MARKER))
        .ok()
        .and_then(|t| serde_json::from_str::<PassMarker>(&t).ok())
    else {
        return Ok(None);
    };
    if m.pass != name || m.pass_index != index {
        return Ok(None);
    }
    if m.inputs_sha256 != inputs {
        return Err(OtherInputs {
            was: m.inputs_sha256,
        });
    }
    for f in &m.files {
        match file_digest(&pdir.join(&f.path)) {
            Ok((n, h)) if n == f.bytes && h == f.sha256 => {}
            _ => return Ok(None),
        }
    }
    Ok(Some((m.wall_s.unwrap_or(0.0), m.inputs_sha256)))
}

/// The passes of an attempt that a resumed run keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct Kept {
    /// The interrupted run's folder.
    pub attempt: PathBuf,
    /// Wall time (s) of each kept pass: passes `0..wall_s.len()` are kept,
    /// the rest run again.
    pub wall_s: Vec<f64>,
}

impl Kept {
    /// Index of the first pass to compute.
    pub fn first(&self) -> usize {
        self.wall_s.len()
    }
}

/// The finished passes of `attempt` for `scn` (inputs hash `inputs`): the
/// leading run of finished passes, less any pass at its end that the next
/// pass continues (`continue = true` needs the ground as that pass left
/// it, which was not kept). Refuses an attempt made from other inputs.
pub fn kept_passes(scn: &Scenario, attempt: &Path, inputs: &str) -> Result<Kept, ResumeError> {
    let passes = &scn.file.passes;
    let mut wall_s = Vec::new();
    for (p, pass) in passes.iter().enumerate() {
        match finished_pass(&attempt.join(&pass.name), p, &pass.name, inputs) {
            Ok(Some((w, _))) => wall_s.push(w),
            Ok(None) => break,
            Err(OtherInputs { was }) => {
                return Err(ResumeError::Changed {
                    scenario: scn.path.clone(),
                    attempt: attempt.to_path_buf(),
                    pass: pass.name.clone(),
                    was,
                    now: inputs.to_string(),
                });
            }
        }
    }
    while let Some(next) = passes.get(wall_s.len())
        && next.continue_previous
        && !wall_s.is_empty()
    {
        wall_s.pop();
    }
    Ok(Kept {
        attempt: attempt.to_path_buf(),
        wall_s,
    })
}

/// The folder an interrupted run into `target` left, the newest if there
/// are several: `<target>.incomplete`, or `.<name>.partial-<pid>` beside
/// `target` whose process `pid` is gone (a live one is another run's).
pub fn find_attempt(target: &Path) -> Option<PathBuf> {
    let mut candidates = Vec::new();
    let mut marked = target.as_os_str().to_owned();
    marked.push(".incomplete");
    let marked = PathBuf::from(marked);
    if marked.is_dir() {
        candidates.push(marked);
    }
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let stem = target.file_name()?.to_string_lossy().into_owned();
    let prefix = format!(".{stem}.partial-");
    if let Ok(entries) = std::fs::read_dir(&parent) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Some(pid) = name
                .strip_prefix(&prefix)
                .and_then(|p| p.parse::<u32>().ok())
            else {
                continue;
            };
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                candidates.push(e.path());
            }
        }
    }
    candidates
        .into_iter()
        .filter_map(|p| {
            let t = std::fs::metadata(&p).and_then(|m| m.modified()).ok()?;
            Some((t, p))
        })
        .max_by_key(|(t, _)| *t)
        .map(|(_, p)| p)
}

/// Removes from the adopted folder `work` what the resumed run writes
/// again: the folders of the passes from `first` on, the old summary and
/// the run-level report files (rebuilt at the end).
pub fn prune(work: &Path, scn: &Scenario, first: usize) -> Result<(), ResumeError> {
    for pass in scn.file.passes.iter().skip(first) {
        let d = work.join(&pass.name);
        if d.exists() {
            std::fs::remove_dir_all(&d).map_err(io(&d))?;
        }
    }
    let keep: std::collections::HashSet<&str> = scn
        .file
        .passes
        .iter()
        .take(first)
        .map(|p| p.name.as_str())
        .collect();
    for e in std::fs::read_dir(work).map_err(io(work))?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        if keep.contains(name.as_str()) || name == "INCOMPLETE" {
            continue;
        }
        if path.is_dir() {
            std::fs::remove_dir_all(&path).map_err(io(&path))?;
        } else {
            std::fs::remove_file(&path).map_err(io(&path))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A marker names every file with its size and hash (sha256 of "a" is
    /// FIPS 180-2's test vector), keys in alphabetical order; it marks the
    /// pass finished until a file changes, and other inputs are refused.
    #[test]
    fn a_marker_vouches_for_its_files_and_inputs_only() {
        let dir = std::env::temp_dir().join(format!("roadvib-marker-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("receivers.csv"), "a").unwrap();
        std::fs::write(dir.join("sub/b.csv"), "bc").unwrap();
        write_marker(&dir, 1, "second", "cafe", 2.5).unwrap();
        let text = std::fs::read_to_string(dir.join(MARKER)).unwrap();
        let keys: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("  \""))
            .map(|l| l.trim().split('"').nth(1).unwrap())
            .collect();
        let order = [
            "files",
            "git_commit",
            "inputs_sha256",
            "pass",
            "pass_index",
            "roadvib_version",
            "wall_s",
        ];
        assert_eq!(keys, order);
        assert!(text.contains(
            "\"bytes\": 1,\n      \"path\": \"receivers.csv\",\n      \"sha256\": \
             \"ca978112ca1bbdcafac231b39a23dc4da786eff8147c4e72b9807785afee48bb\""
        ));
        assert!(text.ends_with("}\n"));
        let finished = finished_pass(&dir, 1, "second", "cafe");
        assert_eq!(finished, Ok(Some((2.5, "cafe".to_string()))));
        assert_eq!(finished_pass(&dir, 0, "second", "cafe"), Ok(None));
        assert_eq!(finished_pass(&dir, 1, "first", "cafe"), Ok(None));
        assert_eq!(
            finished_pass(&dir, 1, "second", "beef"),
            Err(OtherInputs { was: "cafe".into() })
        );
        std::fs::write(dir.join("sub/b.csv"), "bd").unwrap();
        assert_eq!(finished_pass(&dir, 1, "second", "cafe"), Ok(None));
        std::fs::write(dir.join(MARKER), "{\"pass\": \"second\"}").unwrap();
        assert_eq!(finished_pass(&dir, 1, "second", "cafe"), Ok(None));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
