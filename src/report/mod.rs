//! The minimum testing output of one run, as the C struct's fields and as
//! JSON, and writing it whole-or-nothing.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result, Status};
use crate::stats::KindTotals;

/// Everything `rsa_report` and `rsa_report_json` say. Field names are those
/// of `rsa_output`, so the JSON keys match the C struct.
#[derive(Debug, Clone, Serialize)]
pub struct Output {
    pub accel: String,
    pub n_obj: u64,
    pub n_g: u64,
    pub n_e: u64,
    pub n_ee: u64,
    pub n_er: u64,
    pub r_itm: f64,
    pub n_ts: f64,
    pub n_ets: f64,
    pub n_eets: f64,
    pub theta_a: f64,
    pub theta_it: f64,
    pub theta_ts: f64,
    pub t_b: f64,
    pub t_r: f64,
    pub n_rays: u64,
    pub n_hits: u64,
    pub n_it_succ: u64,
    pub n_it_fail: u64,
    pub n_invalid: u64,
    pub r_si: f64,
    pub mode: u32,
    pub k: u32,
    /// Zero-area triangles and polygons of the scene: kept for their ids,
    /// never hit.
    pub n_degenerate: u64,
    /// Name of the mode.
    pub mode_name: String,
    /// Whether the counting traversal ran (Delta is NaN when not).
    pub counting: bool,
    /// Seconds spent inside the library answering queries.
    pub t_inside: f64,
    /// Successful and failed tests per query.
    pub it_succ_per_query: f64,
    pub it_fail_per_query: f64,
    /// The split by query kind.
    pub queries: Queries,
    /// Whether the run is valid (a replay that diverged is not).
    pub valid: bool,
    /// Facts of the data structure (grid dimensions, mailboxing, ...).
    pub details: serde_json::Value,
}

#[derive(Debug, Clone, Serialize)]
pub struct Queries {
    pub closest: KindTotals,
    pub any: KindTotals,
}

impl Output {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("an Output always serialises")
    }
}

/// Write `text` to `path` completely or not at all: into a temporary file
/// beside it, renamed over `path` when complete ([`crate::files`]: a
/// failure leaves neither a partial file nor the temporary one, and
/// anything but a regular file is never replaced).
pub fn write_whole(path: &Path, text: &[u8]) -> Result<()> {
    crate::files::write_whole(path, text).map_err(|e| {
        Error::new(
            Status::ErrIo,
            format!("cannot write '{}': {e}", path.display()),
        )
    })
}
