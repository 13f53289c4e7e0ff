//! Child processes (validation cases, `run`, `study`): flexcut children end with their parent;
//! a stop request is passed on to the running child.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};

/// A command for a child flexcut process that ends with its parent: on Linux the kernel sends
/// it SIGTERM when the parent dies (PR_SET_PDEATHSIG), so a `run` stopped by SIGINT or SIGKILL
/// no longer leaves its `reduce` or `simulate` running and writing files.
pub fn child(exe: &Path) -> Command {
    let mut cmd = Command::new(exe);
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::process::CommandExt;
        let parent = std::process::id() as libc::pid_t;
        // SAFETY: only async-signal-safe calls between fork and exec (prctl, getppid, _exit)
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // the parent died before prctl took effect: do not start at all
                if libc::getppid() != parent {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
    }
    cmd
}

/// Runs a child to its end and collects its output; when `interrupt` is set, `signal` is sent
/// to the child once (it closes its files and marks them incomplete) and its end awaited.
pub fn output_forwarding(cmd: &mut Command, interrupt: Option<&AtomicBool>, signal: i32) -> std::io::Result<Output> {
    let mut ch = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn()?;
    // both pipes drained while the child runs, so that a full pipe cannot stall it
    let out = drain(ch.stdout.take());
    let err = drain(ch.stderr.take());
    let mut forwarded = false;
    let status = loop {
        if let Some(s) = ch.try_wait()? {
            break s;
        }
        if !forwarded && interrupt.is_some_and(|f| f.load(Ordering::SeqCst)) {
            // SAFETY: kill with a pid this process spawned
            unsafe {
                libc::kill(ch.id() as libc::pid_t, signal);
            }
            forwarded = true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Ok(Output { status, stdout: out.join().unwrap_or_default(), stderr: err.join().unwrap_or_default() })
}

/// Reads a child's pipe to its end on a thread of its own.
fn drain<R: std::io::Read + Send + 'static>(pipe: Option<R>) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut v = Vec::new();
        if let Some(mut p) = pipe {
            let _ = p.read_to_end(&mut v);
        }
        v
    })
}
