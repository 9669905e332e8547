//! The minimum testing output and everything published from it: its
//! fields, defined once ([`schema`]); a run's report made from its counters
//! ([`output`]) and read back ([`run_report`]); the published results of a
//! profile ([`profile`], with the model's quantities of [`model`] and the
//! settings of [`estimator`]) and the rows of Table 1 ([`row`], beside the
//! paper's own, [`paper`]); every format of them: the text and JSON of
//! `rayshoot profile`, the Markdown, CSV, LaTeX and JSON of `rayshoot
//! table` ([`table`]) and its chart ([`chart`]); the test conditions of a
//! saved output ([`conditions`]); and writing any of them whole or not at
//! all. The data types live here, below the profile that fills them, so
//! that the formats read them without depending on how they are measured.

#[cfg(feature = "cli")]
pub mod chart;
pub mod conditions;
pub mod digits;
pub mod estimator;
pub mod model;
pub mod output;
pub mod paper;
pub mod profile;
pub mod row;
pub mod run_report;
pub mod schema;
pub mod table;

pub use schema::{Output, Params};

use std::path::Path;

use serde::Serialize;

use self::schema::{unknown_keys, Unknowable};

use crate::error::{Error, Result, Status};
use crate::stats::KindTotals;

/// The smallest and largest of a figure: over the rounds of a profile, or
/// the ends of an interval.
pub type Range = (f64, f64);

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

/// How much of the intersection tests an RSA's counts cover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tests {
    /// Every test goes through the library: counted and repeated K times.
    #[default]
    All,
    /// Only some are (Embree's user geometries, not its own triangles).
    Partial,
    /// None are (Embree through the shim's passthrough).
    None,
}

/// Which counts an RSA's report knows. An RSA that does not expose its
/// structure or its traversal reports 0 in the C struct, which has no
/// other way to say so; this reads what the report says beside, so that
/// the saved outputs and the tables show an unknown as unknown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Known {
    /// Sigma: N_G, N_E, N_EE, N_ER.
    pub sigma: bool,
    /// The traversal steps: N_TS, N_ETS, N_EETS.
    pub steps: bool,
    pub tests: Tests,
}

impl Default for Known {
    fn default() -> Self {
        Known {
            sigma: true,
            steps: true,
            tests: Tests::All,
        }
    }
}

/// One group of counts that an output leaves unknown, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Partial {
    pub keys: Vec<String>,
    pub why: String,
}

impl Known {
    /// What the JSON report `v` (librsa's, or the Embree shim's) says it
    /// knows: `details.sigma` beginning "unknown"; `details.traversal_steps`
    /// beginning "not counted", an `n_ts_note` or a `null` N_TS;
    /// `tests_repeatable: false` or `null` test counts, and
    /// `details.tests_counted` naming only some primitives; or its `known`,
    /// where a report read and written again carries it.
    pub fn of_report(v: &serde_json::Value) -> Known {
        // A report written by this library says it outright.
        if let Ok(k) = serde_json::from_value::<Known>(v["known"].clone()) {
            return k;
        }
        let says = |key: &str, prefix: &str| {
            v["details"][key]
                .as_str()
                .is_some_and(|s| s.starts_with(prefix))
        };
        let tests = if v["tests_repeatable"] == serde_json::Value::Bool(false)
            || (v.get("n_it_succ").is_some() && v["n_it_succ"].is_null())
        {
            Tests::None
        } else if says("tests_counted", "user-geometry primitives only") {
            Tests::Partial
        } else {
            Tests::All
        };
        Known {
            sigma: !says("sigma", "unknown"),
            steps: !says("traversal_steps", "not counted")
                && v.get("n_ts_note").is_none()
                && !(v.get("n_ts").is_some() && v["n_ts"].is_null()),
            tests,
        }
    }

    /// The unknown counts, by the JSON keys of [`Output`], and why.
    pub fn partial(&self) -> Vec<Partial> {
        let group = |what: Unknowable, why: &str| Partial {
            keys: unknown_keys(what).into_iter().map(String::from).collect(),
            why: why.to_string(),
        };
        let mut v = Vec::new();
        if !self.sigma {
            v.push(group(
                Unknowable::Sigma,
                "the RSA does not expose its data structure",
            ));
        }
        if !self.steps {
            v.push(group(
                Unknowable::Steps,
                "the RSA does not expose its traversal",
            ));
        }
        match self.tests {
            Tests::All => {}
            Tests::Partial => v.push(group(
                Unknowable::Tests,
                "only the tests of user-geometry primitives are counted and repeated, not the RSA's own triangle tests: r_ITM would count part of them",
            )),
            Tests::None => v.push(group(
                Unknowable::Tests,
                "the RSA's intersection tests are its own: neither counted nor repeated",
            )),
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_embree_report_knows_neither_sigma_nor_steps() {
        let native = serde_json::json!({
            "n_g": 0, "n_ts": 0.0,
            "details": {
                "sigma": "unknown: Embree does not expose its data structure",
                "traversal_steps": "not counted: Embree does not expose its traversal",
                "tests_counted": "user-geometry primitives only (spheres)",
            }
        });
        let k = Known::of_report(&native);
        assert_eq!(
            k,
            Known {
                sigma: false,
                steps: false,
                tests: Tests::Partial
            }
        );
        let keys: Vec<String> = k.partial().into_iter().flat_map(|p| p.keys).collect();
        assert!(keys.contains(&"n_g".to_string()) && keys.contains(&"r_itm".to_string()));
        let shim = serde_json::json!({
            "tests_repeatable": false, "n_ts_note": "unknown", "n_it_succ": null,
            "details": { "sigma": "unknown: Embree does not expose its data structure" }
        });
        assert_eq!(Known::of_report(&shim).tests, Tests::None);
        assert!(!Known::of_report(&shim).steps);
        let grid = serde_json::json!({ "n_g": 10, "n_ts": 3.5, "details": { "cells": 10 } });
        assert_eq!(Known::of_report(&grid), Known::default());
        assert!(Known::default().partial().is_empty());
    }
}
