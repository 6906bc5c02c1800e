//! The renderer's threads: a rayon pool whose thread `i` runs on the `i`-th CPU the process may
//! use (wrapping round).
//!
//! Why pinned: the camera's frames come 33 ms apart and the pool sleeps in between. Unpinned,
//! the thread woken second was put on the CPU of the thread waking it, beside it, rather than
//! on the idle one, and the frame took as long as with one thread (the frame bench with a 25 ms
//! pause before each frame, 2 threads: p50 7.2 ms unpinned, 4.1 ms pinned; back to back, both
//! 4.1 ms).

use std::io;

/// Why a pinned pool could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    /// rayon could not start its threads.
    #[error("starting the renderer's {threads} threads: {source}")]
    Build {
        /// Threads asked for.
        threads: usize,
        /// rayon's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// The process's CPU set could not be read.
    #[error("reading the CPUs this process may use: {0}")]
    Cpus(io::Error),
    /// A thread could not be pinned.
    #[error("pinning the renderer's thread {thread} to CPU {cpu}: {source}")]
    Pin {
        /// The pool's thread index.
        thread: usize,
        /// The CPU it was to run on.
        cpu: usize,
        /// The kernel's answer.
        source: io::Error,
    },
}

/// A pool of `threads` threads named `{name}-{i}`, thread `i` pinned to the `i`-th allowed CPU.
pub fn pinned_pool(threads: usize, name: &'static str) -> Result<rayon::ThreadPool, PoolError> {
    let cpus = bica_os::sched::allowed_cpus().map_err(PoolError::Cpus)?;
    if cpus.is_empty() {
        return Err(PoolError::Cpus(io::Error::other("the CPU set is empty")));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(move |i| format!("{name}-{i}"))
        .build()
        .map_err(|source| PoolError::Build { threads, source })?;
    // every thread of the pool runs this once, on itself
    let pinned = pool.broadcast(|ctx| {
        let cpu = cpus[ctx.index() % cpus.len()];
        bica_os::sched::set_affinity(&[cpu]).map_err(|source| PoolError::Pin {
            thread: ctx.index(),
            cpu,
            source,
        })
    });
    pinned.into_iter().collect::<Result<(), _>>()?;
    Ok(pool)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CPU list of the calling thread, as /proc writes it ("1", "0-1").
    fn own_cpus() -> String {
        let status = std::fs::read_to_string("/proc/thread-self/status").unwrap();
        let line = status
            .lines()
            .find(|l| l.starts_with("Cpus_allowed_list:"))
            .unwrap();
        line.split_whitespace().nth(1).unwrap().to_owned()
    }

    #[test]
    fn each_thread_runs_on_its_own_allowed_cpu() {
        let cpus = bica_os::sched::allowed_cpus().unwrap();
        let threads = cpus.len() + 1;
        let pool = pinned_pool(threads, "pool-test").unwrap();
        let seen = pool.broadcast(|ctx| {
            let name = std::thread::current().name().map(str::to_owned);
            (ctx.index(), name, own_cpus())
        });
        for (i, name, list) in seen {
            assert_eq!(name.as_deref(), Some(format!("pool-test-{i}").as_str()));
            assert_eq!(list, cpus[i % cpus.len()].to_string(), "thread {i}");
        }
    }
}
