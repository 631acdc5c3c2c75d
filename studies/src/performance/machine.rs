//! The machine a performance report was measured on: CPU model and count, memory, load, date,
//! and the measured memory bandwidth (a STREAM-triad-like loop).

use serde::Serialize;
use std::time::Instant;

/// Description of this machine.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `model name` of the first CPU in `/proc/cpuinfo`.
    pub cpu_model: String,
    /// Logical CPUs in `/proc/cpuinfo`.
    pub logical_cpus: usize,
    /// Threads of rayon's global pool (the assembly's default).
    pub rayon_threads: usize,
    /// `MemTotal` of `/proc/meminfo` \[bytes\].
    pub memory_total_bytes: u64,
    /// 1-minute load average at the start of the report (a shared machine inflates wall times).
    pub load_average_1min: f64,
    /// UTC date and time at the start of the report (`verification::record::utc_date`).
    pub date_utc: String,
    /// Measured memory bandwidth, triad a = b + s c on 3 × 64 MiB arrays, one thread, best of
    /// 5 \[bytes/s\] (24 bytes moved per element: two reads, one write; write-allocate traffic
    /// not counted, as in STREAM).
    pub triad_bandwidth_bytes_per_s: f64,
}

fn meminfo_bytes(key: &str) -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .unwrap_or_default()
        .lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// Describe this machine and measure its memory bandwidth.
pub fn describe() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu_model = cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown CPU".into());
    let logical_cpus = cpuinfo
        .lines()
        .filter(|l| l.starts_with("processor"))
        .count();
    let load_average_1min = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(f64::NAN);
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    Machine {
        cpu_model,
        logical_cpus,
        rayon_threads: rayon::current_num_threads(),
        memory_total_bytes: meminfo_bytes("MemTotal:"),
        load_average_1min,
        date_utc: vertebrox::verification::record::utc_date(now),
        triad_bandwidth_bytes_per_s: triad_bandwidth(8 << 20, 5),
    }
}

/// STREAM-triad bandwidth: `a[i] = b[i] + s c[i]` over `n` doubles, best of `repeats` passes,
/// 24 n bytes per pass \[bytes/s\].
pub fn triad_bandwidth(n: usize, repeats: usize) -> f64 {
    let b = vec![1.0f64; n];
    let c = vec![2.0f64; n];
    let mut a = vec![0.0f64; n];
    let s = std::hint::black_box(3.0);
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        for ((ai, bi), ci) in a.iter_mut().zip(&b).zip(&c) {
            *ai = bi + s * ci;
        }
        std::hint::black_box(&mut a);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    24.0 * n as f64 / best
}

/// Peak resident set size of this process since the last [`reset_peak_rss`] (`VmHWM` of
/// `/proc/self/status`) \[bytes\]; 0 if unavailable.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .unwrap_or_default()
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// Reset the peak RSS to the current RSS (writing 5 to `/proc/self/clear_refs`, Linux ≥ 4.0),
/// after handing the allocator's free memory back to the kernel (`release_free_heap`).
/// Returns false if the kernel refused (then peaks are process-wide maxima so far).
pub fn reset_peak_rss() -> bool {
    release_free_heap();
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Give the allocator's free memory back to the kernel (glibc's `malloc_trim(0)`, all arenas),
/// so that a measurement's peak starts from the live memory. Freed blocks of earlier
/// measurements stay mapped otherwise, the more so in the per-thread arenas of the pool
/// workers the commands run on: without the trim a coupled level-1 row measured after the
/// rigid rows' 7 GiB monolithic LU reads twice its own peak. Elsewhere a no-op.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn release_free_heap() {
    extern "C" {
        fn malloc_trim(pad: usize) -> std::ffi::c_int;
    }
    // SAFETY: malloc_trim takes no pointer and only releases memory the allocator holds free.
    unsafe {
        malloc_trim(0);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn release_free_heap() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triad_bandwidth_is_positive_and_finite() {
        // Any real machine moves between 1e8 and 1e13 bytes/s.
        let bw = triad_bandwidth(1 << 16, 2);
        assert!(bw.is_finite() && bw > 1e8 && bw < 1e13, "{bw}");
    }
}
