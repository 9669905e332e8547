//! The instruction sets the SIMD kernels may use: every kernel this CPU
//! has, or at most the one `RSA_ISA` names (`avx512`, `avx2`, `sse2`,
//! `scalar`), so that one machine runs each kernel in turn and the tests
//! check them all wherever they run. A kernel is chosen by the best
//! level that both the CPU and the cap allow.

use std::sync::OnceLock;

/// Instruction set levels, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Scalar,
    Sse2,
    Avx2,
    Avx512,
}

impl Level {
    pub const ALL: [Level; 4] = [Level::Avx512, Level::Avx2, Level::Sse2, Level::Scalar];

    pub fn name(self) -> &'static str {
        match self {
            Level::Avx512 => "avx512",
            Level::Avx2 => "avx2",
            Level::Sse2 => "sse2",
            Level::Scalar => "scalar",
        }
    }

    pub fn parse(s: &str) -> Option<Level> {
        Level::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// The highest level a kernel may use: `RSA_ISA`, read once, or no cap.
/// A value that names no level is ignored, with one warning on stderr
/// (an environment variable has no call to fail).
pub fn cap() -> Level {
    static CAP: OnceLock<Level> = OnceLock::new();
    *CAP.get_or_init(|| match std::env::var("RSA_ISA") {
        Ok(v) if !v.trim().is_empty() => Level::parse(v.trim()).unwrap_or_else(|| {
            eprintln!("librsa: RSA_ISA={v}: expected avx512, avx2, sse2 or scalar; ignored");
            Level::Avx512
        }),
        _ => Level::Avx512,
    })
}

/// Whether kernels of `level` may run: at or below the cap (the CPU is
/// asked separately).
pub fn allows(level: Level) -> bool {
    level <= cap()
}
