//! Child processes of a run: started in their own process group, killed and
//! reaped when dropped, so that no child outlives a failed orchestrator step;
//! and the child's side: whether the orchestrator that started it still lives.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::OnceLock;

/// A running child process, killed and reaped when dropped.
#[derive(Debug)]
pub struct ChildGuard {
    /// What it is, for messages ("soil", "vehicle truck of pass 30kmh").
    pub what: String,
    child: Option<Child>,
}

impl ChildGuard {
    /// Starts `roadvib <args>` (this same executable) with its standard error
    /// going to `log`.
    pub fn spawn(what: &str, args: &[String], log: &Path) -> std::io::Result<ChildGuard> {
        let mut cmd = Command::new(std::env::current_exe()?);
        cmd.args(args)
            .arg("--parent")
            .arg(std::process::id().to_string());
        Self::start(what, &mut cmd, log)
    }

    /// Starts `roadvib <args>` under the MPI launcher `launcher` (its
    /// program and arguments, for example `mpirun -np 3`) with the extra
    /// environment `env`, its standard error going to `log`. The launcher
    /// is the child: killing it ends every rank of its job.
    pub fn spawn_launched(
        what: &str,
        launcher: &[String],
        env: &[(&str, &str)],
        args: &[String],
        log: &Path,
    ) -> std::io::Result<ChildGuard> {
        let (prog, largs) = launcher.split_first().ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "empty launcher")
        })?;
        let mut cmd = Command::new(prog);
        cmd.args(largs)
            .envs(env.iter().copied())
            .arg(std::env::current_exe()?)
            .args(args)
            .arg("--parent")
            .arg(std::process::id().to_string());
        Self::start(what, &mut cmd, log)
    }

    /// Starts an external program `argv[0]` with arguments `argv[1..]` and
    /// the extra environment `env` (an external vehicle), its standard error
    /// going to `log`. It gets the orchestrator's pid in `ROADVIB_PARENT_PID`.
    pub fn spawn_external(
        what: &str,
        argv: &[String],
        env: &[(String, String)],
        log: &Path,
    ) -> std::io::Result<ChildGuard> {
        let (prog, args) = argv.split_first().ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "empty command")
        })?;
        let mut cmd = Command::new(prog);
        cmd.args(args)
            .envs(env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
            .env("ROADVIB_PARENT_PID", std::process::id().to_string());
        Self::start(what, &mut cmd, log)
    }

    /// Starts `cmd` in a process group of its own, without standard input
    /// and output, its standard error going to `log`.
    fn start(what: &str, cmd: &mut Command, log: &Path) -> std::io::Result<ChildGuard> {
        use std::os::unix::process::CommandExt;
        let err = std::fs::File::create(log)?;
        let child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err)
            .process_group(0)
            .spawn()?;
        Ok(ChildGuard {
            what: what.to_string(),
            child: Some(child),
        })
    }

    /// The child's process id.
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(|c| c.id())
    }

    /// The exit status if the child has ended.
    pub fn try_wait(&mut self) -> Option<ExitStatus> {
        let c = self.child.as_mut()?;
        match c.try_wait() {
            Ok(Some(s)) => {
                self.child = None;
                Some(s)
            }
            _ => None,
        }
    }

    /// Waits for the child to end.
    pub fn wait(&mut self) -> Option<ExitStatus> {
        let mut c = self.child.take()?;
        c.wait().ok()
    }

    /// Kills and reaps the child (if it still runs).
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Describes an exit status for a message ("exit code 1", "killed by signal 9").
pub fn describe(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("killed by signal {s}"),
        _ => "ended".to_string(),
    }
}

/// The last `n` lines of a log file, for error messages.
pub fn log_tail(path: &Path, n: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// The orchestrator's process id, and whether a launcher (`mpirun`) stands
/// between it and this process.
static PARENT: OnceLock<(u32, bool)> = OnceLock::new();

/// Records the process id of the orchestrator that started this child.
pub fn set_parent(pid: u32) {
    let _ = PARENT.set((pid, false));
}

/// Records the process id of the orchestrator that started this child's
/// launcher (the orchestrator is this process's grandparent).
pub fn set_grandparent(pid: u32) {
    let _ = PARENT.set((pid, true));
}

/// Whether the orchestrator that started this process (or its launcher)
/// is still its parent (or its launcher's): a process whose parent dies is
/// given another, so this holds only while the orchestrator lives. Always
/// true for a process started by hand, without `--parent`.
pub fn parent_alive() -> bool {
    let parent = std::os::unix::process::parent_id();
    match PARENT.get() {
        Some(&(pid, false)) => parent == pid,
        Some(&(pid, true)) => parent_of(parent) == Some(pid),
        None => true,
    }
}

/// The parent of process `pid` (Linux: field 4 of `/proc/<pid>/stat`, read
/// after the command name, which may hold spaces and parentheses).
fn parent_of(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(1)?.parse().ok()
}
