//! Helpers for system tests: real bica processes on a private iceoryx2 system per test.
//!
//! Every test gets its own iceoryx2 name prefix, so tests run in parallel without seeing each
//! other's services. Waiting is always on a condition with a timeout, never a bare sleep.

#![forbid(unsafe_code)]

pub mod session;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use bica_rt_config::SystemConfig;

/// Generous bound for anything that should happen "soon" on a loaded 2-core VM.
pub const SOON: Duration = Duration::from_secs(15);

/// A built binary of the workspace (the tests of the whole workspace build them all).
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    // target/<profile>/deps/<test> -> target/<profile>/<name>
    let dir = exe.parent().and_then(Path::parent).expect("target dir");
    let path = dir.join(name);
    assert!(
        path.is_file(),
        "{} is not built: run the tests of the whole workspace (`cargo nextest run --workspace`)",
        path.display()
    );
    path
}

/// A private bica system: a unique iceoryx2 prefix and a config file.
pub struct System {
    pub dir: PathBuf,
    pub config_file: PathBuf,
    pub config: SystemConfig,
}

impl System {
    /// A system whose configuration is the embedded default with `extra` TOML merged over it.
    pub fn new(test: &str, extra: &str) -> Self {
        Self::build(test, extra, false)
    }

    /// Like [`System::new`], with `ipc.root` in the test's own directory (`<dir>/ipc/`), so
    /// that the test sees exactly the files of this system.
    pub fn private(test: &str, extra: &str) -> Self {
        Self::build(test, extra, true)
    }

    /// This system's `ipc.root`.
    pub fn root(&self) -> PathBuf {
        PathBuf::from(&self.config.ipc.root)
    }

    fn build(test: &str, extra: &str, own_root: bool) -> Self {
        static N: AtomicU32 = AtomicU32::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let prefix = format!("t{}_{n}_", std::process::id());
        // an unpredictable name, created exclusively (no one can plant it first); 0755, not 0700,
        // because the second-user tests have nobody reach files in it
        let dir = {
            use std::os::unix::fs::PermissionsExt;
            tempfile::Builder::new()
                .prefix(&format!("bica-test-{prefix}{test}-"))
                .permissions(std::fs::Permissions::from_mode(0o755))
                .tempdir()
                .expect("a test directory")
                .keep()
        };
        let fixture = bin("bica-fixture");
        let root = if own_root {
            format!("root = \"{}/ipc/\"\n", dir.display())
        } else {
            String::new()
        };
        let text = format!(
            "[ipc]\nprefix = \"{prefix}\"\n{root}{}\n",
            extra.replace("@FIXTURE@", &fixture.display().to_string())
        );
        let config_file = dir.join("config.toml");
        std::fs::write(&config_file, &text).unwrap();
        let config = bica_rt_config::load(&config_file)
            .unwrap_or_else(|e| panic!("test config invalid: {e}"));
        Self {
            dir,
            config_file,
            config,
        }
    }

    /// `bica --config <file> <args>` with stdout and stderr captured; state (the limbic
    /// memories) kept in the test's own directory.
    pub fn bica(&self, args: &[&str]) -> Command {
        let mut c = Command::new(bin("bica"));
        c.arg("--config")
            .arg(&self.config_file)
            .args(args)
            .env("XDG_STATE_HOME", self.dir.join("state"))
            .stdin(Stdio::null());
        c
    }

    /// Starts `bica run --json`.
    pub fn supervisor(&self) -> Proc {
        Proc::spawn(self.bica(&["run", "--json"]))
    }

    /// Starts a daemon binary standalone on this system.
    pub fn daemon(&self, binary: &str, name: &str) -> Proc {
        let mut c = Command::new(bin(binary));
        c.arg("--config")
            .arg(&self.config_file)
            .arg("--name")
            .arg(name)
            .env("XDG_STATE_HOME", self.dir.join("state"))
            .stdin(Stdio::null());
        Proc::spawn(c)
    }

    /// A node of this system for the test itself.
    pub fn ipc(&self, name: &str) -> bica_runtime::Ipc {
        bica_runtime::Ipc::new(&self.config.ipc, name).expect("test node")
    }

    /// A subscriber of `T` on this system's `stream`, through the test's node `ipc`.
    pub fn subscriber<T: bica_shm_types::Frame>(
        &self,
        ipc: &bica_runtime::Ipc,
        stream: &str,
    ) -> bica_runtime::ipc::FrameSubscriber<T> {
        let config = self.config.stream(stream).expect("a configured stream");
        ipc.subscriber::<T>(config).expect("a subscriber")
    }

    /// Dead nodes of this system.
    pub fn dead_nodes(&self) -> Vec<String> {
        bica_runtime::ipc::list_nodes(&self.config.ipc)
            .expect("list nodes")
            .into_iter()
            .filter(|(_, alive)| !alive)
            .map(|(n, _)| n)
            .collect()
    }
}

impl Drop for System {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// One line a process printed, stdout or stderr.
#[derive(Debug, Clone)]
pub enum Line {
    Out(String),
    Err(String),
}

/// A child process whose output lines are collected as they come.
pub struct Proc {
    pub child: Child,
    lines: mpsc::Receiver<Line>,
    pub seen: Vec<Line>,
}

impl Proc {
    pub fn spawn(mut cmd: Command) -> Self {
        cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
        let mut child = cmd.spawn().expect("spawn");
        let (tx, rx) = mpsc::channel();
        let out = child.stdout.take().unwrap();
        let err = child.stderr.take().unwrap();
        let tx2 = tx.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                let _ = tx.send(Line::Out(l));
            }
        });
        std::thread::spawn(move || {
            for l in BufReader::new(err).lines().map_while(Result::ok) {
                let _ = tx2.send(Line::Err(l));
            }
        });
        Self {
            child,
            lines: rx,
            seen: Vec::new(),
        }
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Waits for a line on stdout that satisfies `pred`; returns it.
    pub fn wait_line(
        &mut self,
        what: &str,
        timeout: Duration,
        mut pred: impl FnMut(&str) -> bool,
    ) -> String {
        let until = Instant::now() + timeout;
        loop {
            let left = until.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if let Line::Out(text) = line
                        && pred(&text)
                    {
                        return text;
                    }
                }
                Err(_) => panic!(
                    "timed out after {timeout:?} waiting for {what}; output so far:\n{}",
                    self.transcript()
                ),
            }
        }
    }

    /// Waits for a JSON line on stdout that satisfies `pred`; returns it.
    pub fn wait_json(
        &mut self,
        what: &str,
        timeout: Duration,
        mut pred: impl FnMut(&serde_json::Value) -> bool,
    ) -> serde_json::Value {
        let line = self.wait_line(what, timeout, |text| {
            serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| pred(&v))
        });
        serde_json::from_str(&line).expect("parsed a moment ago")
    }

    /// Waits for the process to exit, collecting the rest of its output.
    pub fn wait_exit(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let until = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().expect("try_wait") {
                // drain what the reader threads still hold
                let drain_until = Instant::now() + Duration::from_secs(2);
                while let Ok(l) = self
                    .lines
                    .recv_timeout(drain_until.saturating_duration_since(Instant::now()))
                {
                    self.seen.push(l);
                }
                return status;
            }
            while let Ok(l) = self.lines.try_recv() {
                self.seen.push(l);
            }
            assert!(
                Instant::now() < until,
                "process did not exit within {timeout:?}; output:\n{}",
                self.transcript()
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends a signal.
    pub fn signal(&self, sig: i32) {
        signal(self.pid(), sig);
    }

    /// Every JSON object printed on stdout so far.
    pub fn json_lines(&self) -> Vec<serde_json::Value> {
        self.seen
            .iter()
            .filter_map(|l| match l {
                Line::Out(t) => serde_json::from_str(t).ok(),
                Line::Err(_) => None,
            })
            .collect()
    }

    /// Everything printed so far, for failure messages.
    pub fn transcript(&self) -> String {
        self.seen
            .iter()
            .map(|l| match l {
                Line::Out(t) => format!("out| {t}"),
                Line::Err(t) => format!("err| {t}"),
            })
            .collect::<Vec<_>>()
            .join("\n")
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Sends `sig` to `pid`.
pub fn signal(pid: i32, sig: i32) {
    // a stale pid only makes it fail, which a test then sees in what follows
    let _ = bica_os::process::kill(pid, sig);
}

/// True while a process with this pid exists and is not a zombie.
pub fn alive(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // the state follows the parenthesised command name
        Ok(stat) => stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| !rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// Waits until `cond` holds, polling every 10 ms, or panics after `timeout`.
pub fn wait_until(what: &str, timeout: Duration, mut cond: impl FnMut() -> bool) {
    let until = Instant::now() + timeout;
    while !cond() {
        assert!(
            Instant::now() < until,
            "timed out after {timeout:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Whether `name` is running in a supervisor status line.
pub fn running(status: &serde_json::Value, name: &str) -> bool {
    daemon_in(status, name).is_some_and(|d| d["state"] == "running")
}

/// Waits for a supervisor status with `name` running (status lines printed while it was still
/// starting may wait unread in the pipe), which must say it was never restarted. Then stops
/// the supervisor with SIGINT, which must exit cleanly.
pub fn stop_with_no_restart(mut sup: Proc, name: &str) {
    let status = sup.wait_json(&format!("a status with {name} running"), SOON, |v| {
        v["event"] == "status" && running(v, name)
    });
    assert_eq!(daemon_in(&status, name).unwrap()["restarts"], 0, "{status}");
    sup.signal(libc::SIGINT);
    assert!(sup.wait_exit(SOON).success(), "{}", sup.transcript());
}

/// The `daemons` array of a status event, as (name -> entry).
pub fn daemon_in<'a>(status: &'a serde_json::Value, name: &str) -> Option<&'a serde_json::Value> {
    status["daemons"]
        .as_array()?
        .iter()
        .find(|d| d["name"] == name)
}

/// The uid and gid of the second user the system tests act as (`nobody`).
pub const NOBODY: u32 = 65534;

/// `setpriv` arguments that make a command run as [`NOBODY`] with no supplementary groups.
pub const AS_NOBODY: [&str; 4] = ["--reuid=65534", "--regid=65534", "--clear-groups", "--"];

/// Copies the programs `names` into `dir/bin` (0755 in a 0755 directory) and returns that
/// directory: a test that runs bica as [`NOBODY`] must not depend on the build directory being
/// reachable by other users (a clone in a private directory is not).
pub fn bins_for_nobody(dir: &Path, names: &[&str]) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let bin_dir = dir.join("bin");
    std::fs::create_dir_all(&bin_dir).expect("a bin directory");
    std::fs::set_permissions(&bin_dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    for name in names {
        let to = bin_dir.join(name);
        std::fs::copy(bin(name), &to).expect("a copy of the program");
        std::fs::set_permissions(&to, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    bin_dir
}

/// Runs `script` with `sh -c` as [`NOBODY`]; `args` become `$1`, `$2`, ...
pub fn as_nobody(script: &str, args: &[&str]) -> std::process::Output {
    Command::new("setpriv")
        .args(AS_NOBODY)
        .args(["sh", "-c", script, "sh"])
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("setpriv (util-linux) runs")
}

/// The `--config` argument a running process was started with.
pub fn config_arg_of(pid: i32) -> Option<PathBuf> {
    let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
    let mut args = cmdline.split(|&b| b == 0);
    args.by_ref().find(|a| *a == b"--config")?;
    let path = args.next()?;
    Some(PathBuf::from(String::from_utf8_lossy(path).into_owned()))
}

/// Makes the calling thread `pid`'s tracer (`PTRACE_SEIZE`): once the process dies it stays
/// unreapable for its real parent until [`reap_traced`] runs. This is how a test holds a child
/// that "will not die" for its supervisor.
pub fn seize(pid: i32) {
    if let Err(e) = bica_os::process::seize(pid) {
        panic!("ptrace(PTRACE_SEIZE, {pid}): {e}");
    }
}

/// Collects a traced process's stops until it has died, from the tracer's thread; its real
/// parent can reap it afterwards.
pub fn reap_traced(pid: i32) {
    if let Err(e) = bica_os::process::reap_traced(pid) {
        panic!("waitpid({pid}): {e}");
    }
}
