//! CPU pinning for the bridge: the calling thread and its workers on one
//! core, so that a round trip through the pipe does not cross cores (on this
//! VM a cross-core wake-up costs about 65 us, a same-core one about 3 us).

/// Where the bridge's processes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pinning {
    /// Leave placement to the scheduler.
    #[default]
    Off,
    /// Pin the calling thread and the workers to the core the thread is on now.
    CurrentCore,
    /// Pin the calling thread and the workers to this core.
    Core(usize),
    /// [`Pinning::CurrentCore`] when all copies live in one worker (the
    /// parent and that worker then alternate on one core), else
    /// [`Pinning::Off`] (several workers, e.g. MetaDrive's one per copy,
    /// step in parallel on free cores).
    Auto,
}

impl Pinning {
    /// From `HIRL_GYM_PIN`: `0`/`off` -> [`Pinning::Off`], `1`/`on` ->
    /// [`Pinning::CurrentCore`], `auto` -> [`Pinning::Auto`], a number `k`
    /// prefixed by `core` (e.g. `core1`) -> [`Pinning::Core`]; unset or
    /// unreadable -> `default`.
    #[must_use]
    pub fn from_env(default: Pinning) -> Pinning {
        match std::env::var("HIRL_GYM_PIN").as_deref() {
            Ok("0") | Ok("off") => Pinning::Off,
            Ok("1") | Ok("on") => Pinning::CurrentCore,
            Ok("auto") => Pinning::Auto,
            Ok(s) => s
                .strip_prefix("core")
                .and_then(|k| k.parse().ok())
                .map_or(default, Pinning::Core),
            Err(_) => default,
        }
    }

    /// The core to use, if any, for a bridge of `workers` processes.
    pub(crate) fn core(self, workers: usize) -> Option<usize> {
        match self {
            Pinning::Off => None,
            Pinning::Auto if workers > 1 => None,
            Pinning::Auto => Pinning::CurrentCore.core(1),
            // SAFETY: sched_getcpu has no preconditions.
            Pinning::CurrentCore => usize::try_from(unsafe { libc::sched_getcpu() }).ok(),
            Pinning::Core(k) => Some(k),
        }
    }
}

/// Pins process/thread `pid` (0: the calling thread) to `core`; errors are
/// ignored (pinning is a speed hint, not a correctness matter).
pub(crate) fn pin(pid: i32, core: usize) {
    // SAFETY: cpu_set_t is plain data; CPU_SET stays within its bounds for
    // core < CPU_SETSIZE, which is checked.
    unsafe {
        if core >= libc::CPU_SETSIZE as usize {
            return;
        }
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(core, &mut set);
        let _ = libc::sched_setaffinity(pid, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}
