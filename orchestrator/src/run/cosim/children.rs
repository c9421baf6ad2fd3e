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
    /// A launcher (`mpirun`): asked to stop first (SIGTERM), which it
    /// passes to its ranks, and reaps them before it exits.
    launcher: bool,
}

/// How long a launcher is given to stop its ranks before it is killed.
const LAUNCHER_GRACE: std::time::Duration = std::time::Duration::from_secs(5);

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
    /// is the child: [`Self::kill`] asks it to stop its ranks first.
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
        let mut child = Self::start(what, &mut cmd, log)?;
        child.launcher = true;
        Ok(child)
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
            launcher: false,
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

    /// Kills and reaps the child (if it still runs). A launcher is asked
    /// to stop first and given [`LAUNCHER_GRACE`] to stop and reap its
    /// ranks (whose shared memory is then free to clean).
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            if self.launcher && terminate(&mut c) {
                return;
            }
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

/// Sends SIGTERM to `c` and waits up to [`LAUNCHER_GRACE`] for it to exit;
/// whether it has (and is reaped).
fn terminate(c: &mut Child) -> bool {
    let Ok(pid) = libc::pid_t::try_from(c.id()) else {
        return false;
    };
    // SAFETY: kill(2) with a pid this process started and has not reaped
    // (so it cannot name another process); it touches no memory.
    if unsafe { libc::kill(pid, libc::SIGTERM) } != 0 {
        return false;
    }
    let t0 = std::time::Instant::now();
    while t0.elapsed() < LAUNCHER_GRACE {
        if let Ok(Some(_)) = c.try_wait() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    false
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

/// The orchestrator's process id, and whether a launcher (`mpirun`,
/// `srun`) stands between it and this process.
static PARENT: OnceLock<(u32, bool)> = OnceLock::new();

/// Records the process id of the orchestrator that started this child.
pub fn set_parent(pid: u32) {
    let _ = PARENT.set((pid, false));
}

/// Records the process id of the orchestrator that started this child's
/// launcher, on this machine (rank 0 of the soil's MPI job: it serves the
/// vehicles over shared memory, so it runs where they do).
pub fn set_launched_by(pid: u32) {
    let _ = PARENT.set((pid, true));
    let launcher = std::os::unix::process::parent_id();
    if parent_of(launcher) == Some(pid) {
        let _ = LAUNCHER.set(launcher);
    }
}

/// The launcher between the orchestrator and this process when it is the
/// orchestrator's own child on this machine (`mpirun` started by `roadvib
/// run`; not `srun`, under its step daemon).
static LAUNCHER: OnceLock<u32> = OnceLock::new();

/// Asks the launcher that the dead orchestrator started to stop this job,
/// as the orchestrator's guard would have: SIGTERM, then up to
/// [`LAUNCHER_GRACE`] for it to stop this process with the others. It
/// returns (for the caller to end the job another way) if there is no such
/// launcher or it did not. (After an abort by a rank, with no one left to
/// stop it, Open MPI 4.1's `mpirun` has been seen to hang with its ranks
/// ended but unreaped; its SIGTERM path stops them and exits.)
pub fn stop_launcher() {
    let Some(&pid) = LAUNCHER.get() else { return };
    let Ok(p) = libc::pid_t::try_from(pid) else {
        return;
    };
    // only while it is still this process's parent: a launcher that has
    // ended may be reaped and its pid given to another process
    if std::os::unix::process::parent_id() != pid || !running(pid) {
        return;
    }
    // SAFETY: kill(2) on this process's parent, checked just above; it
    // touches no memory.
    if unsafe { libc::kill(p, libc::SIGTERM) } != 0 {
        return;
    }
    std::thread::sleep(LAUNCHER_GRACE);
}

/// The parent of process `pid` (Linux: `/proc/<pid>/stat`), if it exists.
fn parent_of(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(1)?.parse().ok()
}

/// Whether the orchestrator that started this process is still alive:
/// still its parent (a process whose parent dies is given another), or,
/// under a launcher, still running on this machine. Always true for a
/// process started by hand, without `--parent`.
pub fn parent_alive() -> bool {
    match PARENT.get() {
        Some(&(pid, false)) => std::os::unix::process::parent_id() == pid,
        Some(&(pid, true)) => running(pid),
        None => true,
    }
}

/// Whether process `pid` exists and has not ended (a zombie has; Linux:
/// the state in `/proc/<pid>/stat`, read after the command name, which may
/// hold spaces and parentheses).
fn running(pid: u32) -> bool {
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return false;
    };
    let state = stat
        .rfind(')')
        .and_then(|i| stat[i + 1..].split_whitespace().next());
    !matches!(state, Some("Z" | "X") | None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A process's parent is read from /proc: this test's is its
    /// parent's, and a process that does not exist has none.
    #[test]
    fn a_process_parent_is_read() {
        assert_eq!(
            parent_of(std::process::id()),
            Some(std::os::unix::process::parent_id())
        );
        assert_eq!(parent_of(u32::MAX), None);
    }

    #[test]
    fn this_process_runs_and_an_unused_pid_does_not() {
        assert!(running(std::process::id()));
        // above Linux's largest pid (2^22)
        assert!(!running(5_000_000));
    }

    #[test]
    fn a_reaped_child_has_ended_and_a_live_one_runs() {
        let mut c = Command::new("sleep").arg("5").spawn().expect("sleep");
        assert!(running(c.id()));
        assert!(terminate(&mut c), "sleep stops at SIGTERM");
        assert!(!running(c.id()));
    }
}
