//! One Python worker process: spawning `worker.py` with the bridge's Python,
//! one request/reply at a time over its stdin/stdout (see `wire.rs`), its
//! stderr kept as a short tail for error messages, Python exceptions turned
//! into named [`EnvError`]s, and shutdown on drop.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, BufWriter};
use std::os::unix::io::AsRawFd;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde::Deserialize;

use super::wire::{read_frame, write_frame, OP_QUIT, STATUS_OK};
use crate::env::EnvError;

/// The worker script, shipped inside the crate.
pub(crate) const WORKER_PY: &str = include_str!("worker.py");

const STDERR_LINES: usize = 40;

/// A Python exception as the worker reports it.
#[derive(Debug, Deserialize)]
struct PyError {
    #[serde(rename = "type")]
    kind: String,
    message: String,
    #[serde(default)]
    traceback: String,
    #[serde(default)]
    phase: String,
    #[serde(default)]
    module: Option<String>,
}

/// A running worker.
pub(crate) struct Worker {
    child: Child,
    stdin: Option<BufWriter<ChildStdin>>,
    stdout: BufReader<ChildStdout>,
    stderr_tail: Arc<Mutex<VecDeque<String>>>,
    /// Env id for messages.
    env: String,
    /// kwargs JSON for messages.
    kwargs: String,
    python: String,
    /// Set once the process is known dead: later calls fail fast.
    dead: Option<String>,
    /// The last reply's payload.
    buf: Vec<u8>,
    /// How long a reply may take ([`reply_timeout`]; `None`: forever).
    timeout: Option<Duration>,
}

/// Seconds a worker may take to answer one request before it counts as
/// hung (stopped, deadlocked) and is killed with a named error.
pub const REPLY_TIMEOUT_VAR: &str = "HIRL_WORKER_TIMEOUT_S";

/// Its default: generous for the slowest first reset (MetaDrive's maps).
const DEFAULT_REPLY_TIMEOUT_S: u64 = 600;

/// The reply timeout from [`REPLY_TIMEOUT_VAR`] (whole seconds, `0`: none).
fn reply_timeout() -> Result<Option<Duration>, EnvError> {
    let secs = match std::env::var(REPLY_TIMEOUT_VAR) {
        Err(_) => DEFAULT_REPLY_TIMEOUT_S,
        Ok(v) => v
            .trim()
            .parse::<u64>()
            .map_err(|_| EnvError::InvalidConfig {
                field: REPLY_TIMEOUT_VAR,
                value: v,
                allowed: "whole seconds (0: wait forever)",
            })?,
    };
    Ok((secs > 0).then(|| Duration::from_secs(secs)))
}

impl Worker {
    /// Starts `python -u -c WORKER_PY`, pinned to `core` if given.
    pub(crate) fn spawn(
        python: &Path,
        env: &str,
        kwargs: &str,
        core: Option<usize>,
    ) -> Result<Self, EnvError> {
        let timeout = reply_timeout()?;
        let mut command = Command::new(python);
        command
            .arg("-u")
            .arg("-c")
            .arg(WORKER_PY)
            .env("PYTHONUNBUFFERED", "1")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        // Signals to the whole process group (Ctrl-C; Slurm's SIGTERM on
        // scancel, a time limit or preemption; `kill -TERM -PGID`) are the
        // parent's to act on: it checkpoints at its next safe step, which
        // needs its workers. The worker ignores them from before Python
        // starts and exits when its stdin closes (the parent ended, however).
        // SAFETY: between fork and exec only signal(2), async-signal-safe,
        // is called.
        unsafe {
            command.pre_exec(|| {
                for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGUSR1] {
                    if libc::signal(sig, libc::SIG_IGN) == libc::SIG_ERR {
                        return Err(std::io::Error::last_os_error());
                    }
                }
                Ok(())
            });
        }
        let mut child = command.spawn().map_err(|e| EnvError::PythonNotFound {
            python: python.display().to_string(),
            reason: e.to_string(),
        })?;
        if let Some(core) = core {
            super::pin::pin(child.id() as i32, core);
        }
        let (Some(stdin), Some(stdout), Some(stderr)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            return Err(EnvError::PythonNotFound {
                python: python.display().to_string(),
                reason: "could not open pipes to the worker".into(),
            });
        };
        let tail = Arc::new(Mutex::new(VecDeque::new()));
        let sink = Arc::clone(&tail);
        std::thread::Builder::new()
            .name("gym-worker-stderr".into())
            .spawn(move || {
                for line in BufReader::new(stderr).lines() {
                    let Ok(line) = line else { break };
                    if std::env::var_os("HIRL_GYM_STDERR").is_some() {
                        eprintln!("[gym worker] {line}");
                    }
                    if let Ok(mut t) = sink.lock() {
                        if t.len() == STDERR_LINES {
                            t.pop_front();
                        }
                        t.push_back(line);
                    }
                }
            })
            .map_err(|e| EnvError::PythonNotFound {
                python: python.display().to_string(),
                reason: format!("could not start the stderr reader: {e}"),
            })?;
        Ok(Self {
            child,
            stdin: Some(BufWriter::with_capacity(1 << 16, stdin)),
            stdout: BufReader::with_capacity(1 << 16, stdout),
            stderr_tail: tail,
            env: env.to_string(),
            kwargs: kwargs.to_string(),
            python: python.display().to_string(),
            dead: None,
            buf: Vec::new(),
            timeout,
        })
    }

    /// OS process id.
    pub(crate) fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends one request.
    pub(crate) fn send(&mut self, op: u8, payload: &[u8]) -> Result<(), EnvError> {
        if let Some(d) = &self.dead {
            return Err(self.died_error(d.clone()));
        }
        let Some(w) = self.stdin.as_mut() else {
            return Err(self.died("stdin closed".into()));
        };
        if let Err(e) = write_frame(w, op, payload) {
            return Err(self.died(format!("writing request: {e}")));
        }
        Ok(())
    }

    /// Receives the reply to the last request; its payload is [`Worker::reply`].
    pub(crate) fn recv(&mut self) -> Result<(), EnvError> {
        if let Some(d) = &self.dead {
            return Err(self.died_error(d.clone()));
        }
        if let Some(t) = self.timeout.filter(|_| self.stdout.buffer().is_empty()) {
            if !self.readable_within(t) {
                return Err(self.broken(&format!(
                    "no reply within {} s ({REPLY_TIMEOUT_VAR}): the worker is stopped or hung",
                    t.as_secs()
                )));
            }
        }
        match read_frame(&mut self.stdout, &mut self.buf) {
            Ok(STATUS_OK) => Ok(()),
            Ok(_) => Err(self.python_error()),
            Err(e) => Err(self.died(format!("reading reply: {e}"))),
        }
    }

    /// Whether the worker's stdout has bytes (or its end) within `t`.
    fn readable_within(&self, t: Duration) -> bool {
        let deadline = Instant::now() + t;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let mut fd = libc::pollfd {
                fd: self.stdout.get_ref().as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            let ms = left.as_millis().min(i32::MAX as u128) as i32;
            // SAFETY: poll(2) on one valid pollfd this function owns.
            match unsafe { libc::poll(&mut fd, 1, ms) } {
                0 => return false,
                n if n > 0 => return true,
                // EINTR (a signal to this process): wait out the rest.
                _ if std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted => {}
                // Any other poll error: let the read report it.
                _ => return true,
            }
        }
    }

    /// The last reply's payload.
    pub(crate) fn reply(&self) -> &[u8] {
        &self.buf
    }

    /// A protocol violation: the worker is killed and reported dead.
    pub(crate) fn broken(&mut self, what: &str) -> EnvError {
        let _ = self.child.kill();
        self.died(format!("protocol error: {what}"))
    }

    fn python_error(&mut self) -> EnvError {
        let e: PyError = match serde_json::from_slice(&self.buf) {
            Ok(e) => e,
            Err(err) => return self.broken(&format!("unreadable error reply: {err}")),
        };
        match e.kind.as_str() {
            "InvalidKwargs" => EnvError::GymInvalidKwargs {
                env: self.env.clone(),
                kwargs: self.kwargs.clone(),
                message: e.message,
            },
            "UnknownId" => EnvError::GymUnknownId {
                id: self.env.clone(),
                message: e.message,
            },
            "ModuleNotFoundError" if e.phase == "init" => EnvError::PythonPackageMissing {
                env: self.env.clone(),
                package: e.module.unwrap_or(e.message),
                python: self.python.clone(),
            },
            _ => EnvError::GymPython {
                env: self.env.clone(),
                exception: e.kind,
                message: e.message,
                phase: e.phase,
                traceback: e.traceback,
            },
        }
    }

    /// Marks the worker dead, reaps it (killing it if it lingers) and builds the error.
    fn died(&mut self, detail: String) -> EnvError {
        let deadline = Instant::now() + Duration::from_secs(2);
        let status = loop {
            match self.child.try_wait() {
                Ok(Some(s)) => break s.to_string(),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10));
                }
                Ok(None) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    break "killed after it stopped answering".to_string();
                }
                Err(e) => break e.to_string(),
            }
        };
        // Let the stderr reader drain what the process wrote before dying.
        std::thread::sleep(Duration::from_millis(50));
        let d = format!("{detail}; {status}");
        self.dead = Some(d.clone());
        self.stdin = None;
        self.died_error(d)
    }

    fn died_error(&self, detail: String) -> EnvError {
        let stderr = self
            .stderr_tail
            .lock()
            .map(|t| t.iter().cloned().collect::<Vec<_>>().join("\n"))
            .unwrap_or_default();
        EnvError::GymWorkerDied {
            env: self.env.clone(),
            detail,
            stderr,
        }
    }
}

impl Worker {
    /// Asks the worker to close its envs and exit, without waiting (so that
    /// several workers shut down in parallel before their drops wait).
    pub(crate) fn begin_quit(&mut self) {
        if let Some(mut w) = self.stdin.take() {
            let _ = write_frame(&mut w, OP_QUIT, &[]);
        }
    }
}

impl Drop for Worker {
    /// Asks the worker to close its envs and exit; kills it after 3 s.
    fn drop(&mut self) {
        self.begin_quit();
        let deadline = Instant::now() + Duration::from_secs(3);
        loop {
            match self.child.try_wait() {
                Ok(Some(_)) | Err(_) => return,
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                Ok(None) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    return;
                }
            }
        }
    }
}
