//! A process-wide allocator setting for binaries that train: call
//! [`tune_allocator`] once at the top of `main` (the `hirl` binary and the
//! throughput bench do). Library code never calls it, since it changes the
//! whole process.

/// Keeps glibc's malloc from returning and re-mapping the per-update tensor
/// buffers: with its default dynamic thresholds, buffers above the mmap
/// threshold are mapped and unmapped on every allocation, and a freed heap
/// top is trimmed, so each update pays page faults. Fixed thresholds (mmap
/// above 4 MiB, trim above 64 MiB) measured +11% PPO and +34% DQN env steps/s
/// (CLI, CartPole). Pixel minibatches allocate tens of megabytes per layer
/// (an Atari batch of 256 frames is 29 MB as f32), so the thresholds are
/// 512 MiB and 1 GiB: XuanCe's first Atari conv layer forward and backward
/// at batch 256 took 73.0 ms with 4 MiB / 64 MiB (a fifth of it in page
/// faults) and 47.2 ms with these (`cargo bench --bench nn -- conv`). Peak
/// memory is unchanged; up to 1 GiB freed after the peak stays mapped.
/// Idempotent; other platforms and allocators are left alone.
pub fn tune_allocator() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        // SAFETY: mallopt only sets allocator parameters; it is called once,
        // at the start of a binary's main, before training allocates.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 512 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
        }
    });
}
