//! Scheduling and memory: what a real-time loop thread asks of the kernel.

use std::io;

/// Pins the calling thread to `cpus` (indices beyond the kernel's set size are ignored).
pub fn set_affinity(cpus: &[usize]) -> io::Result<()> {
    // SAFETY: cpu_set_t is plain data; an all-zero value is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &cpu in cpus {
        // SAFETY: `set` is a valid cpu_set_t; CPU_SET ignores indices beyond its capacity.
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    // SAFETY: `set` lives across the call; pid 0 = the calling thread.
    let rc = unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) };
    ok_or_errno(rc)
}

/// Puts the calling thread under SCHED_FIFO at `priority`.
pub fn set_fifo(priority: u8) -> io::Result<()> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: `param` lives across the call; pid 0 = the calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    ok_or_errno(rc)
}

/// Puts the calling thread back under SCHED_OTHER (nice 0): for threads a real-time thread
/// spawns that must not inherit its class.
pub fn set_other() -> io::Result<()> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `param` lives across the call; pid 0 = the calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    ok_or_errno(rc)
}

/// Gives the calling thread the CPU set of the process's main thread (whose id is the
/// process id): for a thread spawned by a pinned loop thread, which inherits its pinning.
pub fn use_main_thread_cpus() -> io::Result<()> {
    // SAFETY: cpu_set_t is plain bits, valid zeroed; both calls get its true size and a set
    // that outlives them; getpid has no preconditions.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        let size = std::mem::size_of::<libc::cpu_set_t>();
        if libc::sched_getaffinity(libc::getpid(), size, &mut set) != 0
            || libc::sched_setaffinity(0, size, &set) != 0
        {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The CPUs the process's main thread may run on (whose id is the process id), in order: the
/// set a daemon started under `taskset` or a cgroup keeps to.
pub fn allowed_cpus() -> io::Result<Vec<usize>> {
    // SAFETY: cpu_set_t is plain bits, valid zeroed; the call gets its true size and a set
    // that outlives it; getpid has no preconditions.
    let set = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        let size = std::mem::size_of::<libc::cpu_set_t>();
        if libc::sched_getaffinity(libc::getpid(), size, &mut set) != 0 {
            return Err(io::Error::last_os_error());
        }
        set
    };
    let capacity = 8 * std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: CPU_ISSET reads the valid set `set` at an index below its capacity.
    Ok((0..capacity)
        .filter(|&cpu| unsafe { libc::CPU_ISSET(cpu, &set) })
        .collect())
}

/// The calling thread's scheduling class.
pub fn is_fifo() -> io::Result<bool> {
    // SAFETY: sched_getscheduler takes a pid (0 = the calling thread) and touches no memory.
    let rc = unsafe { libc::sched_getscheduler(0) };
    if rc < 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(rc == libc::SCHED_FIFO)
}

/// A resource limit bica cares about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// RLIMIT_RTPRIO: the highest SCHED_FIFO priority an unprivileged process may take.
    RtPrio,
    /// RLIMIT_MEMLOCK: how many bytes it may lock.
    MemLock,
}

/// The soft value of a resource limit; `u64::MAX` for unlimited, 0 when it cannot be read.
pub fn soft_limit(limit: Limit) -> u64 {
    let resource = match limit {
        Limit::RtPrio => libc::RLIMIT_RTPRIO,
        Limit::MemLock => libc::RLIMIT_MEMLOCK,
    };
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `lim` is a valid, writable rlimit for the duration of the call.
    if unsafe { libc::getrlimit(resource, &mut lim) } != 0 {
        return 0;
    }
    if lim.rlim_cur == libc::RLIM_INFINITY {
        u64::MAX
    } else {
        lim.rlim_cur
    }
}

/// Locks every page the process has and will have (`mlockall(MCL_CURRENT | MCL_FUTURE)`).
pub fn lock_all_memory() -> io::Result<()> {
    // SAFETY: mlockall takes only flags and has no memory-safety preconditions.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    ok_or_errno(rc)
}

/// How many CPUs are online (at least 1).
pub fn online_cpus() -> usize {
    // SAFETY: sysconf takes a constant and touches no memory.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    n.max(1) as usize
}

fn ok_or_errno(rc: libc::c_int) -> io::Result<()> {
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_can_be_pinned_to_a_cpu_it_has() {
        let got = std::thread::spawn(|| {
            set_affinity(&[0])?;
            std::fs::read_to_string("/proc/thread-self/status")
        })
        .join()
        .unwrap()
        .unwrap();
        let line = got.lines().find(|l| l.starts_with("Cpus_allowed_list:"));
        assert_eq!(line.map(|l| l.split_whitespace().nth(1)), Some(Some("0")));
    }

    #[test]
    fn a_thread_can_take_the_main_threads_cpus_back() {
        let main = cpus_allowed(&format!("/proc/{}/status", std::process::id()));
        let got = std::thread::spawn(|| {
            set_affinity(&[0]).unwrap();
            use_main_thread_cpus().unwrap();
            cpus_allowed("/proc/thread-self/status")
        })
        .join()
        .unwrap();
        assert_eq!(got, main);
    }

    fn cpus_allowed(status: &str) -> String {
        let text = std::fs::read_to_string(status).unwrap();
        let line = text.lines().find(|l| l.starts_with("Cpus_allowed_list:"));
        line.unwrap().split_whitespace().nth(1).unwrap().to_owned()
    }

    #[test]
    fn the_allowed_cpus_are_the_main_threads_list() {
        let cpus = allowed_cpus().unwrap();
        assert!(!cpus.is_empty() && cpus.len() <= online_cpus());
        // /proc writes the list as ranges ("0-1", "0,2-3"); expand it
        let listed: Vec<usize> = cpus_allowed(&format!("/proc/{}/status", std::process::id()))
            .split(',')
            .flat_map(|part| {
                let (a, b) = part.split_once('-').unwrap_or((part, part));
                a.parse::<usize>().unwrap()..=b.parse::<usize>().unwrap()
            })
            .collect();
        assert_eq!(cpus, listed);
    }

    #[test]
    fn the_class_reads_back_as_it_was_set() {
        std::thread::spawn(|| {
            assert!(!is_fifo().unwrap(), "a plain test thread runs SCHED_OTHER");
            if set_fifo(1).is_ok() {
                assert!(is_fifo().unwrap());
                set_other().unwrap();
                assert!(!is_fifo().unwrap());
            }
        })
        .join()
        .unwrap();
    }

    #[test]
    fn limits_and_cpus_are_read() {
        assert!(online_cpus() >= 1);
        // whatever the limit is, it reads the same as /proc says for this process
        let text = std::fs::read_to_string("/proc/self/limits").unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with("Max locked memory"))
            .unwrap();
        let soft = line.split_whitespace().nth(3).unwrap();
        let ours = soft_limit(Limit::MemLock);
        if soft == "unlimited" {
            assert_eq!(ours, u64::MAX);
        } else {
            assert_eq!(ours, soft.parse::<u64>().unwrap());
        }
    }
}
