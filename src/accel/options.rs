//! The RSA's own options of an accelerator string (`name:key=value,...`).

use crate::error::{Error, Result};

/// The RSA's own options, as `key=value` pairs in the order given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    pub(crate) pairs: Vec<(String, String)>,
}

impl Options {
    /// Check that every key is one of `known`, naming the first that is not.
    pub fn expect_only(&self, rsa: &str, known: &[&str]) -> Result<()> {
        for (k, _) in &self.pairs {
            if !known.contains(&k.as_str()) {
                let list = if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                };
                return Err(Error::invalid(format!(
                    "unknown option '{k}' for accelerator '{rsa}' (known: {list})"
                )));
            }
        }
        Ok(())
    }

    pub fn get(&self, key: &str) -> Option<&str> {
        self.pairs
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// A positive finite number, or `default` when absent.
    pub fn positive(&self, key: &str, default: f64) -> Result<f64> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
                _ => Err(Error::invalid(format!(
                    "option {key}={v}: expected a positive number"
                ))),
            },
        }
    }

    /// `on`/`off` (also true/false, 1/0, yes/no).
    pub fn flag(&self, key: &str, default: bool) -> Result<bool> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => parse_flag(v)
                .ok_or_else(|| Error::invalid(format!("option {key}={v}: expected on or off"))),
        }
    }

    pub fn pairs(&self) -> &[(String, String)] {
        &self.pairs
    }
}

pub(crate) fn parse_flag(v: &str) -> Option<bool> {
    match v.to_ascii_lowercase().as_str() {
        "on" | "true" | "1" | "yes" => Some(true),
        "off" | "false" | "0" | "no" => Some(false),
        _ => None,
    }
}

/// The most build threads an accelerator string may ask for
/// (`threads=`): a pool of N threads is started and stopped with every
/// build (1,024 took 11 s on four objects on a loaded 2-core machine),
/// and a build stops gaining from threads long before this.
pub const MAX_THREADS: u32 = 256;
