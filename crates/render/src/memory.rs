//! How much memory this process may still take (Linux: `/proc` and cgroup v2;
//! elsewhere unknown), so that an image too large for the machine is refused
//! before anything is allocated: an allocation that fails later aborts the
//! process, which no caller can handle.

/// Bytes this process can still allocate: the least of the memory the system
/// has available, the address space left under `ulimit -v`, and the cgroup's
/// memory left. `None` where none of these can be read.
pub(crate) fn available_bytes() -> Option<u64> {
    let read = |path: &str| std::fs::read_to_string(path).ok();
    let mut limits: Vec<u64> = Vec::new();
    if let Some(meminfo) = read("/proc/meminfo") {
        limits.extend(kib_field(&meminfo, "MemAvailable:").map(|k| k * 1024));
    }
    if let (Some(l), Some(status)) = (read("/proc/self/limits"), read("/proc/self/status")) {
        let max_as = l
            .lines()
            .find(|line| line.starts_with("Max address space"))
            .and_then(|line| line.split_whitespace().nth(3))
            .and_then(|soft| soft.parse::<u64>().ok());
        let used = kib_field(&status, "VmSize:").map(|k| k * 1024);
        if let (Some(max), Some(used)) = (max_as, used) {
            limits.push(max.saturating_sub(used));
        }
    }
    if let (Some(max), Some(current)) = (
        read("/sys/fs/cgroup/memory.max"),
        read("/sys/fs/cgroup/memory.current"),
    ) && let (Ok(max), Ok(current)) = (max.trim().parse::<u64>(), current.trim().parse::<u64>())
    {
        limits.push(max.saturating_sub(current));
    }
    limits.into_iter().min()
}

/// The number of kB after `key` in a `/proc` status file.
fn kib_field(text: &str, key: &str) -> Option<u64> {
    text.lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
}

/// Bytes a renderer of `width` × `height` with `samples` a pixel needs,
/// about: its colour and depth targets (`samples` frames each: MSAA
/// samples, or the 2 × 2 supersampled frame of
/// [`supersamples`](crate::gpu::supersamples)), their cleared copies where
/// the targets have one sample a pixel (made on CPU adapters, which start
/// each frame from them: see `gpu::clears_by_copy`), the resolve target
/// (MSAA only), the readback buffers
/// ([`READBACK_SLOTS`](crate::gpu::READBACK_SLOTS), `samples` frames each
/// when supersampled), the frame read back, a copy being annotated or
/// encoded, and one frame per encoding thread (up to four) — in frames of 4
/// bytes a pixel.
pub(crate) fn renderer_bytes(width: u32, height: u32, samples: u32) -> u64 {
    let s = u64::from(samples);
    let slots = crate::gpu::READBACK_SLOTS as u64;
    let targets = if crate::gpu::supersamples(width, height, samples) {
        4 * s + slots * s
    } else if samples == 1 {
        4 + 1 + slots
    } else {
        2 * s + 1 + slots
    };
    u64::from(width) * u64::from(height) * 4 * targets + working_bytes(width, height)
}

/// Of [`renderer_bytes`], what is allocated on the CPU as frames are drawn
/// and written (the frame read back, a copy being annotated or encoded, one
/// frame per encoding thread, the GIF palette's middle and last frames,
/// kept from the start until they are written, and the three it learns
/// from, kept until it has learnt): 11 frames of 4 bytes a pixel, and 64
/// MiB for the encoders' own buffers and the threads' stacks.
pub(crate) fn working_bytes(width: u32, height: u32) -> u64 {
    u64::from(width) * u64::from(height) * 4 * 11 + (64 << 20)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_machine_reports_its_memory() {
        let a = available_bytes();
        if cfg!(target_os = "linux") {
            assert!(a.is_some_and(|b| b > 1 << 20), "{a:?}");
        }
        assert_eq!(renderer_bytes(640, 480, 4), 640 * 480 * 4 * 35 + (64 << 20));
        assert_eq!(
            renderer_bytes(4096, 2048, 4),
            4096 * 2048 * 4 * 22 + (64 << 20)
        );
        assert_eq!(renderer_bytes(640, 480, 1), 640 * 480 * 4 * 18 + (64 << 20));
    }
}
