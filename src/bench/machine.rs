//! The machine a benchmark ran on, for the header of its output: absolute
//! times mean nothing without it (and little with it: ratios are what
//! compare across runs).

use serde::Serialize;

/// What is known of the machine.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo ("unknown" elsewhere).
    pub cpu: String,
    /// Logical processors listed in /proc/cpuinfo.
    pub logical_cpus: usize,
    /// What `std::thread::available_parallelism` says this process may use.
    pub available_threads: usize,
    /// Vector extensions the CPU reports (of avx512f, avx2, sse4.2).
    pub simd: Vec<String>,
    pub os: String,
}

impl Machine {
    pub fn detect() -> Machine {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let field = |name: &str| {
            info.lines()
                .find(|l| l.split(':').next().map(str::trim) == Some(name))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        };
        let logical = info
            .lines()
            .filter(|l| l.split(':').next().map(str::trim) == Some("processor"))
            .count();
        let flags = field("flags").unwrap_or_default();
        let simd = ["avx512f", "avx2", "sse4_2"]
            .iter()
            .filter(|f| flags.split_whitespace().any(|x| x == **f))
            .map(|f| f.to_string())
            .collect();
        let os = std::fs::read_to_string("/etc/os-release")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("PRETTY_NAME="))
                    .map(|v| v.trim_matches('"').to_string())
            })
            .unwrap_or_else(|| std::env::consts::OS.to_string());
        Machine {
            cpu: field("model name").unwrap_or_else(|| "unknown".into()),
            logical_cpus: logical,
            available_threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            simd,
            os,
        }
    }

    /// One line: "Intel(R) Xeon(R) Processor, 2 logical CPUs (2 available), avx512f avx2, Debian 12".
    pub fn summary(&self) -> String {
        format!(
            "{}, {} logical CPUs ({} available to this process), {}, {}",
            self.cpu,
            self.logical_cpus,
            self.available_threads,
            if self.simd.is_empty() {
                "no AVX".to_string()
            } else {
                self.simd.join(" ")
            },
            self.os
        )
    }
}
