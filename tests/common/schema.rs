//! Validation against `docs/schema/output.schema.json`, the JSON Schema of
//! every JSON that rayshoot and librsa write.

use serde_json::Value;

/// The schema file as it is checked in.
pub fn schema() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/schema/output.schema.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("the schema file"))
        .expect("the schema file is JSON")
}

/// The errors of `v` as a `def` of the schema (`report`, `table`,
/// `profile_output`, ...).
pub fn errors(def: &str, v: &Value) -> Vec<String> {
    let mut s = schema();
    // The whole file, with its definitions, checking this one.
    s["$ref"] = Value::String(format!("#/$defs/{def}"));
    let validator = jsonschema::validator_for(&s).expect("the schema compiles");
    validator.iter_errors(v).map(|e| e.to_string()).collect()
}

/// Panic with every error unless `v` is a valid `def` of the schema.
#[allow(dead_code)]
pub fn validate(def: &str, v: &Value) {
    let errors = errors(def, v);
    assert!(
        errors.is_empty(),
        "not a valid {def}:\n{}\nin\n{}",
        errors.join("\n"),
        serde_json::to_string_pretty(v).unwrap()
    );
}
