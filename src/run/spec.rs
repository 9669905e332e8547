//! The accelerator string of API.md: `name[:key=value,...][;runopt=value;...]`,
//! and the run options that come from it or from the environment.

use crate::accel::options::{parse_flag, Options};
use crate::error::{Error, Result, Status};

/// The mode of a run (`rsa_output.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    #[default]
    Normal = 0,
    Record = 1,
    Replay = 2,
    Verify = 3,
}

impl Mode {
    fn parse(v: &str) -> Result<Mode> {
        match v {
            "normal" => Ok(Mode::Normal),
            "record" => Ok(Mode::Record),
            "replay" => Ok(Mode::Replay),
            "verify" => Ok(Mode::Verify),
            _ => Err(Error::invalid(format!(
                "unknown mode '{v}' (known: normal, record, replay, verify)"
            ))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Mode::Normal => "normal",
            Mode::Record => "record",
            Mode::Replay => "replay",
            Mode::Verify => "verify",
        }
    }
}

/// Replay by query order or by the query's fingerprint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Replay {
    #[default]
    Sequence,
    Keyed,
}

/// How a run is made, whatever the RSA.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunOptions {
    pub mode: Mode,
    pub trace: Option<String>,
    /// Whether `trace` came from the accel string (used as given) or from
    /// `RSA_TRACE` (numbered for the second and later accels).
    pub trace_from_option: bool,
    pub replay: Replay,
    pub k: u32,
    pub count: bool,
    /// Whether the in-library clock times the calls (`t_inside`).
    pub clock: bool,
    pub report: Option<String>,
    /// As `trace_from_option`, for `report`.
    pub report_from_option: bool,
}

/// A parsed accelerator string.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    pub name: String,
    pub options: Options,
    pub run: RunOptions,
}

const RUN_KEYS: [&str; 7] = ["mode", "trace", "k", "replay", "count", "clock", "report"];

/// The largest K (`k=`, `RSA_K`): every intersection test is performed K
/// times, so a run takes about K times as long as its tests; METHOD.md's
/// profiling needs K = 2 and a check K' of 3 or so, and a K of billions
/// is a run that never ends rather than a measurement.
pub const MAX_K: u32 = 1000;

/// Parse `text` (NULL or "" means `RSA_ACCEL`, else `default_name`), with
/// run options from `env` (a lookup such as `std::env::var`) under those of
/// the string.
pub fn parse(
    text: Option<&str>,
    default_name: &str,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Spec> {
    let env_accel = env("RSA_ACCEL").filter(|s| !s.trim().is_empty());
    let text = match text.map(str::trim) {
        Some(t) if !t.is_empty() => t.to_string(),
        _ => env_accel.unwrap_or_else(|| default_name.to_string()),
    };
    let mut parts = text.split(';');
    let head = parts.next().unwrap_or("").trim();
    let (name, opts) = match head.split_once(':') {
        Some((n, o)) => (n.trim(), o),
        None => (head, ""),
    };
    let name = if name.is_empty() { default_name } else { name };
    let mut options = Options::default();
    for item in opts.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (k, v) = item.split_once('=').ok_or_else(|| {
            Error::invalid(format!(
                "option '{item}' of accelerator '{name}' is not key=value"
            ))
        })?;
        options
            .pairs
            .push((k.trim().to_string(), v.trim().to_string()));
    }

    let mut run = RunOptions {
        k: 1,
        count: true,
        clock: true,
        ..Default::default()
    };
    let set = |key: &str, v: &str, from_option: bool, run: &mut RunOptions| -> Result<()> {
        let bad = |what: &str| {
            Error::new(
                Status::ErrInvalidArgument,
                format!("run option {key}={v}: expected {what}"),
            )
        };
        match key {
            "mode" => run.mode = Mode::parse(v)?,
            "trace" => {
                run.trace = Some(v.to_string());
                run.trace_from_option = from_option;
            }
            "k" => {
                run.k = v
                    .parse::<u32>()
                    .ok()
                    .filter(|k| (1..=MAX_K).contains(k))
                    .ok_or_else(|| bad(&format!("an integer from 1 to {MAX_K}")))?
            }
            "replay" => {
                run.replay = match v {
                    "sequence" => Replay::Sequence,
                    "keyed" => Replay::Keyed,
                    _ => return Err(bad("sequence or keyed")),
                }
            }
            "count" => run.count = parse_flag(v).ok_or_else(|| bad("on or off"))?,
            "clock" => run.clock = parse_flag(v).ok_or_else(|| bad("on or off"))?,
            "report" => {
                run.report = Some(v.to_string());
                run.report_from_option = from_option;
            }
            _ => {
                return Err(Error::invalid(format!(
                    "unknown run option '{key}' (known: {})",
                    RUN_KEYS.join(", ")
                )))
            }
        }
        Ok(())
    };
    for key in RUN_KEYS {
        let var = format!("RSA_{}", key.to_ascii_uppercase());
        if let Some(v) = env(&var).filter(|s| !s.trim().is_empty()) {
            set(key, v.trim(), false, &mut run).map_err(|e| e.context(&var))?;
        }
    }
    for item in parts.map(str::trim).filter(|s| !s.is_empty()) {
        let (k, v) = item
            .split_once('=')
            .ok_or_else(|| Error::invalid(format!("run option '{item}' is not key=value")))?;
        set(k.trim(), v.trim(), true, &mut run)?;
    }
    Ok(Spec {
        name: name.to_string(),
        options,
        run,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_env(_: &str) -> Option<String> {
        None
    }

    #[test]
    fn parses_name_options_and_run_options() {
        let s = parse(
            Some("grid:resolution=2.0,mailbox=off;k=3;count=off"),
            "bvh",
            &no_env,
        )
        .unwrap();
        assert_eq!(s.name, "grid");
        assert_eq!(s.options.get("resolution"), Some("2.0"));
        assert_eq!(s.options.get("mailbox"), Some("off"));
        assert_eq!(s.run.k, 3);
        assert!(!s.run.count);
    }

    #[test]
    fn the_clock_is_on_unless_turned_off() {
        assert!(parse(Some("bvh"), "bvh", &no_env).unwrap().run.clock);
        assert!(
            !parse(Some("bvh;clock=off"), "bvh", &no_env)
                .unwrap()
                .run
                .clock
        );
        let env = |k: &str| (k == "RSA_CLOCK").then(|| "off".to_string());
        assert!(!parse(Some("bvh"), "bvh", &env).unwrap().run.clock);
        assert!(parse(Some("bvh;clock=on"), "bvh", &env).unwrap().run.clock);
        assert!(parse(Some("bvh;clock=maybe"), "bvh", &no_env).is_err());
    }

    #[test]
    fn empty_means_environment_then_default() {
        let env = |k: &str| (k == "RSA_ACCEL").then(|| "naive".to_string());
        assert_eq!(parse(None, "grid", &env).unwrap().name, "naive");
        assert_eq!(parse(Some(""), "grid", &no_env).unwrap().name, "grid");
    }

    #[test]
    fn string_wins_over_environment() {
        let env = |k: &str| (k == "RSA_K").then(|| "2".to_string());
        assert_eq!(parse(Some("naive"), "grid", &env).unwrap().run.k, 2);
        assert_eq!(parse(Some("naive;k=4"), "grid", &env).unwrap().run.k, 4);
    }

    #[test]
    fn bad_run_options_are_errors() {
        assert!(parse(Some("naive;k=0"), "grid", &no_env).is_err());
        assert!(parse(Some("naive;mode=fast"), "grid", &no_env).is_err());
        assert!(parse(Some("naive;bogus=1"), "grid", &no_env).is_err());
        assert!(parse(Some("grid:resolution"), "grid", &no_env).is_err());
    }
}
