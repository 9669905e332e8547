//! The test conditions of a saved measurement: what section 7 of the paper
//! says a comparison must state (the hardware, the compiler, the
//! implementation: HW, COMP, IMPL) and what else changes a time (the
//! kernel chosen, the load, the testing procedure, the estimator of
//! Theta), so that a reader or `rayshoot compare` can tell whether two
//! measurements may be set side by side.

use serde::{Deserialize, Serialize};

/// The version of the saved outputs' layout (`table --json`, `profile
/// --json`): a reader refuses what it does not know.
pub const SCHEMA_VERSION: u32 = 1;

/// The machine's load average over 1, 5 and 15 minutes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LoadAverage {
    pub start: Option<[f64; 3]>,
    pub end: Option<[f64; 3]>,
}

/// A scene of the testing procedure and the hash of its NFF text.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneId {
    pub name: String,
    /// xxh3-64 of the file's bytes, or of a built-in scene's NFF text.
    pub nff_xxh3: String,
}

/// The testing procedure: the SPD's in this process (scenes, image size,
/// depth), or a profiled program (its command line says the rest).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Procedure {
    pub kind: String,
    pub scenes: Vec<SceneId>,
    /// Image side N: (N + 1) x (N + 1) eye rays.
    pub image_size: Option<u32>,
    /// Maximum depth of the ray tree, the eye ray being 1.
    pub max_depth: Option<u32>,
    pub threads: Option<usize>,
    /// What T_R is: CPU time of the tracing thread, the program's, or
    /// wall-clock time.
    pub t_r: String,
}

/// Everything a saved output says of how it was measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Conditions {
    /// HW: `model name` of /proc/cpuinfo.
    pub cpu_model: Option<String>,
    /// The SIMD kernel the BVH chose on this CPU (within `RSA_ISA`).
    pub kernel_isa: String,
    pub cores: usize,
    /// uname: system, release, version, machine.
    pub os: String,
    pub kernel: String,
    pub machine: String,
    /// COMP: `rustc -V`, the profile and opt-level, the target features.
    pub rustc: String,
    pub build: String,
    pub target_features: String,
    /// IMPL: the crate's version and the commit it was built from (empty
    /// outside a checkout).
    pub librsa_version: String,
    pub git_commit: Option<String>,
    /// Embree's version, from the reports of the RSAs that ran it.
    pub embree_versions: Vec<String>,
    pub command_line: Vec<String>,
    pub procedure: Procedure,
    /// Every RSA with every option in effect, as its report names it.
    pub rsa_options: Vec<String>,
    /// How Theta was estimated from the runs.
    pub estimator: String,
    /// When the measurement began, UTC, ISO 8601.
    pub date_utc: String,
    pub load_average: LoadAverage,
}

/// The facts of this machine and build, the command line, the date and
/// the load now, with `kernel_isa` the SIMD kernel the BVH chose (the
/// caller asks the BVH: the report does not depend on it); the caller
/// fills in the procedure, the RSAs, the estimator, and the load at the
/// end ([`load_average`]).
pub fn here(kernel_isa: &str) -> Conditions {
    let (os, kernel, machine) = uname();
    let commit = env!("RSA_GIT_COMMIT");
    Conditions {
        cpu_model: cpu_model(),
        kernel_isa: kernel_isa.to_string(),
        cores: std::thread::available_parallelism().map_or(0, |n| n.get()),
        os,
        kernel,
        machine,
        rustc: env!("RSA_RUSTC_VERSION").to_string(),
        build: env!("RSA_BUILD_PROFILE").to_string(),
        target_features: env!("RSA_TARGET_FEATURES").to_string(),
        librsa_version: env!("CARGO_PKG_VERSION").to_string(),
        git_commit: (!commit.is_empty()).then(|| commit.to_string()),
        embree_versions: Vec::new(),
        command_line: std::env::args().collect(),
        procedure: Procedure::default(),
        rsa_options: Vec::new(),
        estimator: String::new(),
        date_utc: date_utc(std::time::SystemTime::now()),
        load_average: LoadAverage {
            start: load_average(),
            end: None,
        },
    }
}

/// The first `model name` of /proc/cpuinfo.
pub fn cpu_model() -> Option<String> {
    let text = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    text.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
}

/// /proc/loadavg's three averages.
pub fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = text
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

/// uname(2): (system, release and version, machine).
fn uname() -> (String, String, String) {
    // SAFETY: `utsname` is plain bytes, filled in by the call.
    let mut u: libc::utsname = unsafe { std::mem::zeroed() };
    // SAFETY: a valid pointer to a `utsname`.
    if unsafe { libc::uname(&mut u) } != 0 {
        return Default::default();
    }
    let s = |f: &[libc::c_char]| {
        let bytes: Vec<u8> = f
            .iter()
            .take_while(|&&c| c != 0)
            .map(|&c| c as u8)
            .collect();
        String::from_utf8_lossy(&bytes).into_owned()
    };
    (
        s(&u.sysname),
        format!("{} {}", s(&u.release), s(&u.version)),
        s(&u.machine),
    )
}

/// `t` as `YYYY-MM-DDTHH:MM:SSZ` (the civil calendar from days since
/// 1970, after Howard Hinnant's `civil_from_days`).
pub fn date_utc(t: std::time::SystemTime) -> String {
    let secs = t
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// xxh3-64 of `bytes`, as hex.
pub fn hash(bytes: &[u8]) -> String {
    format!("{:016x}", xxhash_rust::xxh3::xxh3_64(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    #[test]
    fn dates_are_the_civil_calendar() {
        assert_eq!(date_utc(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        // 2000-02-29 12:34:56 UTC, a leap day of a century year.
        let t = UNIX_EPOCH + Duration::from_secs(951_827_696);
        assert_eq!(date_utc(t), "2000-02-29T12:34:56Z");
        let t = UNIX_EPOCH + Duration::from_secs(1_735_689_599);
        assert_eq!(date_utc(t), "2024-12-31T23:59:59Z");
    }

    #[test]
    fn this_machine_is_described() {
        let c = here("scalar");
        assert!(c.cores >= 1);
        assert!(c.rustc.starts_with("rustc "), "{}", c.rustc);
        assert!(!c.os.is_empty() && c.kernel_isa == "scalar");
        assert!(c.date_utc.ends_with('Z'));
    }
}
