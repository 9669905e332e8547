//! The minimum testing output, defined once: N_OBJ and the thirteen
//! parameters of the paper's Table 1, then the diagnostic fields that
//! METHOD.md says to report beside them. Everything that names these
//! fields follows from the list at the foot of this file: the Rust
//! [`Output`] (and so the JSON keys of a run's report), its copy into the
//! C struct `rsa_output`, the [`Params`] of a table row, the table
//! headers in every format, the keys `rayshoot compare` reads back, and
//! which counts an RSA may leave unknown. The C struct itself is written
//! out in `src/ffi/types.rs`, since cbindgen reads it there; the C skin
//! makes its copy into that struct, and the assertions of its layout that
//! fail to build when the two part, from the same list
//! ([`with_minimum_output`]), so that the report needs nothing of the C
//! skin above it.

use serde::Serialize;

use crate::report::Queries;

/// What a value measures, which decides how a table writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// An integer count.
    Count,
    /// A per-query average or a dimensionless ratio.
    Ratio,
    /// Seconds.
    Time,
    /// A number standing for a name (the mode).
    Code,
}

/// Where the paper puts a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// N_OBJ: the scene's, beside Sigma in the paper's table.
    Scene,
    /// Static properties of the data structure.
    Sigma,
    /// Its dynamic use, per query.
    Delta,
    /// Hardware dependent: the Thetas, T_B and T_R.
    Theta,
    /// Reported alongside the parameters, not one of them.
    Diagnostic,
}

/// What an RSA may not expose, leaving the fields that depend on it
/// unknown rather than 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unknowable {
    /// Its data structure (Embree): Sigma.
    Sigma,
    /// Its traversal: the steps of Delta.
    Steps,
    /// Its intersection tests, counted and repeated K times: r_ITM and
    /// the split of Theta_IT + Theta_TS.
    Tests,
}

/// One field of the minimum testing output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// The JSON key and the name of the field in `rsa_output`.
    pub key: &'static str,
    /// The column head of the Markdown and text tables.
    pub symbol: &'static str,
    /// The column head of the LaTeX table, in math mode.
    pub latex: &'static str,
    pub description: &'static str,
    pub kind: Kind,
    pub group: Group,
    /// `Some` when an RSA may leave the field unknown.
    pub unknown: Option<Unknowable>,
}

/// A parameter's value as a table cell sees it: a count (`None` when
/// unknown) or a real (NaN when unknown).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    Count(Option<u64>),
    Real(f64),
}

impl From<u64> for Cell {
    fn from(x: u64) -> Cell {
        Cell::Count(Some(x))
    }
}

impl From<Option<u64>> for Cell {
    fn from(x: Option<u64>) -> Cell {
        Cell::Count(x)
    }
}

impl From<f64> for Cell {
    fn from(x: f64) -> Cell {
        Cell::Real(x)
    }
}

/// The number of identifiers given.
macro_rules! count {
    () => { 0usize };
    ($x:ident $($rest:ident)*) => { 1usize + count!($($rest)*) };
}

/// From the list: the field descriptors, [`Params`] and [`Output`].
macro_rules! minimum_output {
    (
        params {
            $( $pk:ident: $pc:ty => $pt:ty, $pg:ident, $pkind:ident, $pu:expr,
               $psym:literal, $ptex:literal, $pdesc:literal; )*
        }
        diagnostics {
            $( $dk:ident: $dc:ty, $dkind:ident, $dsym:literal, $dtex:literal, $ddesc:literal; )*
        }
        output {
            $( $(#[$om:meta])* $ok:ident: $ot:ty, )*
        }
    ) => {
        /// N_OBJ and the thirteen parameters, in the order of the paper's
        /// Table 1.
        pub const PARAMS: [Field; count!($($pk)*)] = [$(Field {
            key: stringify!($pk),
            symbol: $psym,
            latex: $ptex,
            description: $pdesc,
            kind: Kind::$pkind,
            group: Group::$pg,
            unknown: $pu,
        }),*];

        /// What is reported alongside them, in the order of `rsa_output`.
        pub const DIAGNOSTICS: [Field; count!($($dk)*)] = [$(Field {
            key: stringify!($dk),
            symbol: $dsym,
            latex: $dtex,
            description: $ddesc,
            kind: Kind::$dkind,
            group: Group::Diagnostic,
            unknown: None,
        }),*];

        /// The parameters of one RSA on one scene, as the rows of a table
        /// (ours and the paper's) hold them. A count the RSA does not know
        /// is `None` or NaN: `null` in the JSON, "—" in the tables.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize)]
        pub struct Params {
            $( #[doc = $pdesc] pub $pk: $pt, )*
        }

        impl Params {
            /// The values in the order of [`PARAMS`].
            pub fn values(&self) -> [Cell; count!($($pk)*)] {
                [$( Cell::from(self.$pk) ),*]
            }
        }

        /// Everything `rsa_report` and `rsa_report_json` say: the fields
        /// of `rsa_output` under its names, so that the JSON keys are the
        /// C struct's, then what the report says beside them.
        #[derive(Debug, Clone, Serialize)]
        pub struct Output {
            /// Name and options of the RSA.
            pub accel: String,
            $( #[doc = $pdesc] pub $pk: $pc, )*
            $( #[doc = $ddesc] pub $dk: $dc, )*
            $( $(#[$om])* pub $ok: $ot, )*
        }
    };
}

use Unknowable::{Sigma as SIGMA, Steps as STEPS, Tests as TESTS};

/// The list, handed to the macro `$then` (a callback): [`minimum_output`]
/// makes the Rust side of it here, and the C skin its copy into
/// `rsa_output` and the assertions of that struct's layout, so that the
/// list is written once and both follow from it.
macro_rules! with_minimum_output {
    ($then:ident) => { $then! {
    params {
        // key: C type => type in a table row, group, kind, may be unknown,
        // symbol, LaTeX symbol, description;
        n_obj: u64 => u64, Scene, Count, None,
            "N_OBJ", "N_{OBJ}", "Objects of the scene.";
        n_g: u64 => Option<u64>, Sigma, Count, Some(SIGMA),
            "N_G", "N_G", "Sigma: generic nodes.";
        n_e: u64 => Option<u64>, Sigma, Count, Some(SIGMA),
            "N_E", "N_E", "Sigma: elementary nodes.";
        n_ee: u64 => Option<u64>, Sigma, Count, Some(SIGMA),
            "N_EE", "N_{EE}", "Sigma: empty elementary nodes.";
        n_er: u64 => Option<u64>, Sigma, Count, Some(SIGMA),
            "N_ER", "N_{ER}", "Sigma: object references in elementary nodes.";
        r_itm: f64 => f64, Delta, Ratio, Some(TESTS),
            "r_ITM", "r_{ITM}", "Delta: intersection tests over the minimum, one per query that hits.";
        n_ts: f64 => f64, Delta, Ratio, Some(STEPS),
            "N_TS", "\\tilde N_{TS}", "Delta: nodes of any kind visited per query.";
        n_ets: f64 => f64, Delta, Ratio, Some(STEPS),
            "N_ETS", "\\tilde N_{ETS}", "Delta: elementary nodes visited per query.";
        n_eets: f64 => f64, Delta, Ratio, Some(STEPS),
            "N_EETS", "\\tilde N_{EETS}", "Delta: empty elementary nodes visited per query.";
        theta_a: f64 => f64, Theta, Ratio, None,
            "Θ_A", "\\Theta_A", "Theta: T_app over T_RSA_MIN (NaN from a single run).";
        theta_it: f64 => f64, Theta, Ratio, Some(TESTS),
            "Θ_IT", "\\Theta_{IT}", "Theta: the intersection tests' time over T_RSA_MIN (NaN from a single run).";
        theta_ts: f64 => f64, Theta, Ratio, Some(TESTS),
            "Θ_TS", "\\Theta_{TS}", "Theta: the traversal steps' time over T_RSA_MIN (NaN from a single run).";
        t_b: f64 => f64, Theta, Time, None,
            "T_B", "T_B", "Seconds building the data structure.";
        t_r: f64 => f64, Theta, Time, None,
            "T_R", "T_R", "Seconds of the testing procedure.";
    }
    diagnostics {
        n_rays: u64, Count, "N_rays", "N_{rays}", "Valid queries.";
        n_hits: u64, Count, "N_hits", "N_{hits}", "Queries that hit.";
        n_it_succ: u64, Count, "IT_succ", "IT_{succ}", "Successful intersection tests, in all.";
        n_it_fail: u64, Count, "IT_fail", "IT_{fail}", "Failed intersection tests, in all.";
        n_invalid: u64, Count, "N_invalid", "N_{invalid}", "Invalid queries, left out of every other count.";
        r_si: f64, Ratio, "r_SI", "r_{SI}", "The share of queries that hit.";
        mode: u32, Code, "mode", "mode", "One of RSA_MODE_NORMAL .. RSA_MODE_VERIFY.";
        k: u32, Count, "K", "K", "How many times every intersection test is performed.";
        n_degenerate: u64, Count, "N_degenerate", "N_{degenerate}",
            "Zero-area triangles and polygons of the scene: kept for their ids, never hit.";
    }
    output {
        /// Name of the mode.
        mode_name: String,
        /// Whether the counting traversal ran (Delta is NaN when not).
        counting: bool,
        /// Seconds spent inside the library answering queries.
        t_inside: f64,
        /// Successful and failed tests per query.
        it_succ_per_query: f64,
        it_fail_per_query: f64,
        /// The split by query kind.
        queries: Queries,
        /// Whether the run is valid (a replay that diverged is not).
        valid: bool,
        /// Facts of the data structure (grid dimensions, mailboxing, ...).
        details: serde_json::Value,
    }
    } };
}

pub(crate) use with_minimum_output;

with_minimum_output!(minimum_output);

/// The keys of [`PARAMS`], in order.
pub const PARAM_KEYS: [&str; PARAMS.len()] = {
    let mut keys = [""; PARAMS.len()];
    let mut i = 0;
    while i < PARAMS.len() {
        keys[i] = PARAMS[i].key;
        i += 1;
    }
    keys
};

/// Every field of the minimum testing output, parameters first.
pub fn fields() -> impl Iterator<Item = &'static Field> {
    PARAMS.iter().chain(DIAGNOSTICS.iter())
}

/// The parameter of `key`.
pub fn param(key: &str) -> Option<&'static Field> {
    PARAMS.iter().find(|f| f.key == key)
}

/// The keys of the parameters that `what` leaves unknown when the RSA does
/// not expose it.
pub fn unknown_keys(what: Unknowable) -> Vec<&'static str> {
    PARAMS
        .iter()
        .filter(|f| f.unknown == Some(what))
        .map(|f| f.key)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fields of `rsa_output` as the checked-in header declares them.
    fn header_fields() -> Vec<String> {
        let h = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/include/rsa.h"))
            .expect("include/rsa.h");
        let end = h.find("} rsa_output;").expect("rsa_output in rsa.h");
        let body = &h[h[..end].rfind("typedef struct").unwrap()..end];
        body.lines()
            .map(str::trim)
            .filter(|l| l.ends_with(';') && !l.starts_with('*'))
            .map(|l| {
                let decl = l.trim_end_matches(';');
                let name = decl.rsplit(' ').next().unwrap();
                name.split('[').next().unwrap().to_string()
            })
            .collect()
    }

    #[test]
    fn the_header_declares_the_fields_of_the_list_in_its_order() {
        let want: Vec<String> = ["size", "accel"]
            .into_iter()
            .chain(fields().map(|f| f.key))
            .map(String::from)
            .collect();
        assert_eq!(header_fields(), want);
    }

    #[test]
    fn the_json_of_an_output_has_the_keys_of_the_list_after_accel() {
        let o = Output {
            accel: String::new(),
            n_obj: 0,
            n_g: 0,
            n_e: 0,
            n_ee: 0,
            n_er: 0,
            r_itm: 0.0,
            n_ts: 0.0,
            n_ets: 0.0,
            n_eets: 0.0,
            theta_a: 0.0,
            theta_it: 0.0,
            theta_ts: 0.0,
            t_b: 0.0,
            t_r: 0.0,
            n_rays: 0,
            n_hits: 0,
            n_it_succ: 0,
            n_it_fail: 0,
            n_invalid: 0,
            r_si: 0.0,
            mode: 0,
            k: 1,
            n_degenerate: 0,
            mode_name: String::new(),
            counting: true,
            t_inside: 0.0,
            it_succ_per_query: 0.0,
            it_fail_per_query: 0.0,
            queries: Queries {
                closest: Default::default(),
                any: Default::default(),
            },
            valid: true,
            details: serde_json::Value::Null,
        };
        // serde_json's maps sort their keys: the order is the text's.
        let text = serde_json::to_string(&o).unwrap();
        let at = |k: &str| text.find(&format!("\"{k}\":")).unwrap_or(usize::MAX);
        let mut last = at("accel");
        assert_eq!(last, 1);
        for f in fields() {
            let here = at(f.key);
            assert!(here != usize::MAX && here > last, "{} out of order", f.key);
            last = here;
        }
    }

    #[test]
    fn the_parameters_are_grouped_as_the_paper_groups_them() {
        let groups: Vec<Group> = PARAMS.iter().map(|f| f.group).collect();
        let mut sorted = groups.clone();
        sorted.sort_by_key(|g| *g as u8);
        assert_eq!(groups, sorted, "in the order Scene, Sigma, Delta, Theta");
        assert_eq!(PARAMS.len(), 14, "N_OBJ and the thirteen");
        assert_eq!(
            unknown_keys(Unknowable::Sigma),
            ["n_g", "n_e", "n_ee", "n_er"]
        );
        assert_eq!(unknown_keys(Unknowable::Steps), ["n_ts", "n_ets", "n_eets"]);
        assert_eq!(
            unknown_keys(Unknowable::Tests),
            ["r_itm", "theta_it", "theta_ts"]
        );
    }
}
