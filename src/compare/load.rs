//! Reading the saved outputs: `rayshoot table --json` (rows, one per scene
//! and RSA) and `rayshoot profile --json` (one profile per RSA, of the
//! program on its command line), both with their test conditions.

use std::path::Path;

use serde_json::Value;

use crate::error::{Error, Result, Status};
use crate::report::conditions::{Conditions, SCHEMA_VERSION};
use crate::report::schema::{Group, PARAMS, PARAM_KEYS};

/// The parameters of the minimum testing output an entry carries, by
/// their JSON keys.
pub const KEYS: [&str; PARAMS.len()] = PARAM_KEYS;

/// Sigma and Delta (with N_OBJ): what the RSA and the scene fix, whatever
/// the machine.
pub const SIGMA_DELTA: [&str; N_SIGMA_DELTA] = {
    let mut keys = [""; N_SIGMA_DELTA];
    let (mut i, mut n) = (0, 0);
    while i < PARAMS.len() {
        if !matches!(PARAMS[i].group, Group::Theta) {
            keys[n] = PARAMS[i].key;
            n += 1;
        }
        i += 1;
    }
    keys
};

const N_SIGMA_DELTA: usize = {
    let (mut i, mut n) = (0, 0);
    while i < PARAMS.len() {
        if !matches!(PARAMS[i].group, Group::Theta) {
            n += 1;
        }
        i += 1;
    }
    n
};

/// One RSA measured on one scene.
#[derive(Debug, Clone)]
pub struct Entry {
    pub scene: String,
    /// The RSA as it was asked for (`kdtree`).
    pub rsa: String,
    /// With every option in effect, as its report names it.
    pub rsa_full: String,
    /// The values of [`KEYS`], in order: `None` where the output has
    /// `null` (unknown, or not solved).
    pub values: [Option<f64>; KEYS.len()],
    /// T_app by eq. 10.
    pub t_app: Option<f64>,
    /// The 90 % interval of Theta_IT + Theta_TS.
    pub theta_rsa_ci: Option<[f64; 2]>,
}

impl Entry {
    pub fn get(&self, key: &str) -> Option<f64> {
        KEYS.iter()
            .position(|k| *k == key)
            .and_then(|i| self.values[i])
    }
}

/// One saved output.
#[derive(Debug, Clone)]
pub struct Input {
    pub path: String,
    /// `None` for an output that records none (written before they were).
    pub conditions: Option<Conditions>,
    pub entries: Vec<Entry>,
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64().filter(|x| x.is_finite())
}

fn values(get: impl Fn(&str) -> Option<f64>) -> [Option<f64>; KEYS.len()] {
    KEYS.map(get)
}

fn interval(v: &Value) -> Option<[f64; 2]> {
    match (num(&v[0]), num(&v[1])) {
        (Some(lo), Some(hi)) => Some([lo, hi]),
        _ => None,
    }
}

fn row_entry(r: &Value) -> Option<Entry> {
    Some(Entry {
        scene: r["scene"].as_str()?.to_string(),
        rsa: r["accel"].as_str()?.to_string(),
        rsa_full: r["rsa"].as_str().unwrap_or_default().to_string(),
        values: values(|k| num(&r[k])),
        t_app: num(&r["t_app"]),
        theta_rsa_ci: interval(&r["theta_rsa_ci"]),
    })
}

/// A profile's program stands for its scene: the command after `--`.
fn profile_entry(p: &Value, program: &str) -> Option<Entry> {
    let rec = &p["record"];
    let sol = &p["solution"];
    let accel = p["accel"].as_str()?.to_string();
    Some(Entry {
        scene: program.to_string(),
        rsa: accel.clone(),
        rsa_full: accel,
        values: values(|k| match k {
            "theta_a" | "theta_it" | "theta_ts" => num(&sol[k]),
            "t_b" => num(&p["t_b"]),
            "t_r" => num(&p["times"]["t_r"]),
            _ => num(&rec[k]),
        }),
        t_app: num(&sol["t_app"]),
        theta_rsa_ci: interval(&p["theta_rsa_ci"]),
    })
}

/// The output of `text`, read from `path`.
pub fn parse(path: &str, text: &str) -> Result<Input> {
    let bad = |what: String| Error::new(Status::ErrParse, format!("{path}: {what}"));
    let v: Value = serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let (conditions, list, from_profile) = match &v {
        // Before the conditions were recorded, `table --json` wrote its rows
        // bare.
        Value::Array(rows) => (None, rows.clone(), false),
        Value::Object(m) => {
            let version = m.get("schema_version").and_then(Value::as_u64);
            if version != Some(u64::from(SCHEMA_VERSION)) {
                return Err(bad(format!(
                    "schema_version {version:?}: this rayshoot reads version {SCHEMA_VERSION}"
                )));
            }
            let c: Conditions = serde_json::from_value(m["conditions"].clone())
                .map_err(|e| bad(format!("the conditions do not read: {e}")))?;
            match (m.get("rows"), m.get("profiles")) {
                (Some(Value::Array(r)), _) => (Some(c), r.clone(), false),
                (_, Some(Value::Array(p))) => (Some(c), p.clone(), true),
                _ => return Err(bad("neither rows (table) nor profiles (profile)".into())),
            }
        }
        _ => return Err(bad("not an output of rayshoot table or profile".into())),
    };
    let program = conditions
        .as_ref()
        .map(|c| {
            let cl = &c.command_line;
            let at = cl
                .iter()
                .position(|a| a == "--")
                .map_or(cl.len(), |i| i + 1);
            cl[at..].join(" ")
        })
        .unwrap_or_default();
    let entries = list
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let e = if from_profile {
                profile_entry(x, &program)
            } else {
                row_entry(x)
            };
            e.ok_or_else(|| bad(format!("entry {i} names no scene or RSA")))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Input {
        path: path.to_string(),
        conditions,
        entries,
    })
}

/// The output saved in `path`.
pub fn load(path: &Path) -> Result<Input> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::new(
            Status::ErrIo,
            format!("cannot read '{}': {e}", path.display()),
        )
    })?;
    parse(&path.display().to_string(), &text)
}
