//! `docs/schema/output.schema.json` against the list of fields it
//! describes (`rsa::report::schema`), and a run's report in every mode
//! against it. The saved outputs of `rayshoot table` and `rayshoot
//! profile` are validated where the tests make them (tests/profile.rs,
//! tests/compare.rs), the C report where tests/c_abi.rs reads it.

#[path = "common/schema.rs"]
mod schema;

use rsa::report::schema::{fields, Group, Kind, Unknowable, DIAGNOSTICS, PARAMS};
use rsa::run::Accel;
use rsa::spd::{load, tracer};
use serde_json::Value;

fn def(name: &str) -> Value {
    schema::schema()["$defs"][name].clone()
}

fn required(d: &Value) -> Vec<String> {
    d["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap().to_string())
        .collect()
}

/// The definition a field's value has in a table row or a run's report.
fn type_ref(kind: Kind, unknown: Option<Unknowable>, nullable_count: bool) -> &'static str {
    match kind {
        Kind::Count if nullable_count && unknown.is_some() => "#/$defs/count_or_null",
        Kind::Count => "#/$defs/count",
        Kind::Ratio | Kind::Time => "#/$defs/real",
        Kind::Code => "",
    }
}

#[test]
fn the_schema_has_every_field_of_the_list() {
    let report = def("report");
    let req = required(&report);
    for f in fields() {
        assert!(
            req.iter().any(|k| k == f.key),
            "report: {} not required",
            f.key
        );
        let p = &report["properties"][f.key];
        match f.kind {
            // Restricted further (K >= 1, the four modes).
            Kind::Code => assert!(p["enum"].is_array(), "report: {}", f.key),
            _ if p["type"] == "integer" => assert_eq!(f.kind, Kind::Count, "report: {}", f.key),
            _ => assert_eq!(
                p["$ref"],
                type_ref(f.kind, f.unknown, false),
                "report: {}",
                f.key
            ),
        }
    }
    let row = def("row");
    let req = required(&row);
    for f in PARAMS.iter() {
        assert!(
            req.iter().any(|k| k == f.key),
            "row: {} not required",
            f.key
        );
        let want = type_ref(f.kind, f.unknown, true);
        assert_eq!(row["properties"][f.key]["$ref"], want, "row: {}", f.key);
    }
    let run = def("run_report");
    let req = required(&run);
    for f in fields().filter(|f| !(f.group == Group::Theta && f.kind == Kind::Ratio)) {
        assert!(req.iter().any(|k| k == f.key), "run_report: {}", f.key);
    }
    let partial = def("partial");
    let keys: Vec<&str> = partial["items"]["properties"]["keys"]["items"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect();
    let params: Vec<&str> = PARAMS.iter().map(|f| f.key).collect();
    assert_eq!(keys, params);
    assert!(!DIAGNOSTICS.is_empty());
}

#[test]
fn a_report_in_every_mode_is_valid() {
    let nff = load::load("balls1").unwrap();
    let scene = load::to_scene(&nff).unwrap();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("schema");
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("balls1.rsat");
    let t = trace.display();
    let opts = tracer::Options {
        size: 8,
        threads: 1,
        ..Default::default()
    };
    for accel in [
        "kdtree".to_string(),
        "grid;count=off".to_string(),
        format!("bvh;mode=record;trace={t}"),
        format!("bvh;mode=replay;trace={t};k=2"),
        format!("bvh;mode=verify;trace={t}"),
        "naive".to_string(),
    ] {
        let a = Accel::build(&scene, Some(&accel)).unwrap();
        tracer::render(&nff, &a, &opts).unwrap();
        a.close_trace().unwrap();
        let v: Value = serde_json::from_str(&a.report_json()).unwrap();
        schema::validate("report", &v);
        // And the schema refuses what is not a report.
        let mut bad = v.clone();
        bad["n_g"] = Value::from(-1);
        bad.as_object_mut().unwrap().remove("t_r");
        let errors = schema::errors("report", &bad).join("\n");
        assert!(
            errors.contains("-1") && errors.contains("\"t_r\""),
            "{accel}: {errors}"
        );
    }
}
