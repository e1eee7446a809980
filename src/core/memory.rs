//! The process's memory as Linux reports it (for reports and benchmarks).

/// A field of /proc/self/status in KiB (`VmHWM`, `VmRSS`...), None off Linux.
pub fn proc_status_kib(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s
        .lines()
        .find(|l| l.starts_with(key) && l[key.len()..].starts_with(':'))?;
    line[key.len() + 1..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Peak resident memory of this process so far, MiB (0 where unknown).
pub fn peak_memory_mib() -> f64 {
    proc_status_kib("VmHWM").unwrap_or(0) as f64 / 1024.0
}
