//! Processes and signals.

use std::io;

/// The signals bica sends or names, as the kernel numbers them.
pub use libc::{
    SIGABRT, SIGBUS, SIGCONT, SIGFPE, SIGHUP, SIGILL, SIGINT, SIGKILL, SIGPIPE, SIGQUIT, SIGSEGV,
    SIGSTOP, SIGSYS, SIGTERM, SIGTRAP, SIGXCPU, SIGXFSZ,
};

/// A signal's name ("SIGBUS"), for reports of how a process ended; `None` for one bica does not
/// name (a real-time signal, say).
pub fn signal_name(sig: i32) -> Option<&'static str> {
    Some(match sig {
        SIGABRT => "SIGABRT",
        SIGBUS => "SIGBUS",
        SIGCONT => "SIGCONT",
        SIGFPE => "SIGFPE",
        SIGHUP => "SIGHUP",
        SIGILL => "SIGILL",
        SIGINT => "SIGINT",
        SIGKILL => "SIGKILL",
        SIGPIPE => "SIGPIPE",
        SIGQUIT => "SIGQUIT",
        SIGSEGV => "SIGSEGV",
        SIGSTOP => "SIGSTOP",
        SIGSYS => "SIGSYS",
        SIGTERM => "SIGTERM",
        SIGTRAP => "SIGTRAP",
        SIGXCPU => "SIGXCPU",
        SIGXFSZ => "SIGXFSZ",
        _ => return None,
    })
}

/// Sends `signal` to process `pid`. A pid of 0 or below (a process group, or every process)
/// is refused: bica only ever signals one process it knows.
pub fn kill(pid: i32, signal: i32) -> io::Result<()> {
    if pid <= 0 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("refusing to signal pid {pid}: not a single process"),
        ));
    }
    // SAFETY: kill takes plain integers and touches no memory of ours.
    let rc = unsafe { libc::kill(pid, signal) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Sends `signal` to every process of the group `pgid` (a supervised daemon's own group).
pub fn kill_group(pgid: i32, signal: i32) -> io::Result<()> {
    if pgid <= 1 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("refusing to signal process group {pgid}"),
        ));
    }
    // SAFETY: kill takes plain integers and touches no memory of ours.
    let rc = unsafe { libc::kill(-pgid, signal) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Asks the kernel to send `signal` to this process when its parent exits.
pub fn set_parent_death_signal(signal: i32) -> io::Result<()> {
    // SAFETY: prctl(PR_SET_PDEATHSIG) takes plain integers and touches no memory of ours.
    let rc = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, signal as libc::c_ulong, 0, 0, 0) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// This process's parent (1 once the parent has gone and init adopted it).
pub fn parent_pid() -> i32 {
    // SAFETY: getppid has no preconditions.
    unsafe { libc::getppid() }
}

/// The effective user id.
pub fn effective_uid() -> u32 {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() }
}

/// Gives SIGPIPE back its default action, so that a command writing into a closed pipe ends
/// quietly as Unix tools do, rather than failing every later write with EPIPE.
pub fn default_sigpipe() -> io::Result<()> {
    // SAFETY: SIG_DFL is a valid disposition; no handler of ours is involved.
    let old = unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    if old == libc::SIG_ERR {
        Err(io::Error::last_os_error())
    } else {
        Ok(())
    }
}

/// Makes the calling thread `pid`'s tracer (`PTRACE_SEIZE`, which does not stop it). Once the
/// process dies it stays unreapable for its real parent until [`reap_traced`] has collected it:
/// the system tests' way of holding a child that "will not die" for its supervisor.
pub fn seize(pid: i32) -> io::Result<()> {
    // SAFETY: PTRACE_SEIZE takes a pid and no pointers (addr and data are null).
    let r = unsafe {
        libc::ptrace(
            libc::PTRACE_SEIZE,
            pid,
            std::ptr::null_mut::<libc::c_void>(),
            std::ptr::null_mut::<libc::c_void>(),
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// From the tracer's thread, collects a traced process's stops until it has died; its real
/// parent can reap it afterwards.
pub fn reap_traced(pid: i32) -> io::Result<()> {
    loop {
        let mut status = 0;
        // SAFETY: waitpid writes only to `status`, a valid local.
        let r = unsafe { libc::waitpid(pid, &mut status, libc::__WALL) };
        if r != pid {
            return Err(io::Error::last_os_error());
        }
        if libc::WIFEXITED(status) || libc::WIFSIGNALED(status) {
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_can_be_signalled_and_no_group_by_accident() {
        let mut child = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .unwrap();
        kill(child.id() as i32, SIGTERM).unwrap();
        let status = child.wait().unwrap();
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(status.signal(), Some(SIGTERM));
        assert!(kill(0, SIGTERM).is_err());
        assert!(kill(-1, SIGTERM).is_err());
        assert!(kill_group(1, SIGTERM).is_err());
    }

    #[test]
    fn ids_match_proc() {
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let field = |name: &str| {
            status
                .lines()
                .find(|l| l.starts_with(name))
                .and_then(|l| l.split_whitespace().nth(1).map(str::to_owned))
                .unwrap()
        };
        assert_eq!(parent_pid().to_string(), field("PPid:"));
        // Uid: real effective saved fs
        let uid_line = status.lines().find(|l| l.starts_with("Uid:")).unwrap();
        let euid = uid_line.split_whitespace().nth(2).unwrap();
        assert_eq!(effective_uid().to_string(), euid);
    }
}
