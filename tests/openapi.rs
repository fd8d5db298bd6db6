//! `openapi/openapi.json` is the OpenAPI document the code generates: a change to the API
//! shows up in review as a change of that file.

#[test]
fn committed_openapi_document_matches_the_code() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");
    let generated = tilth::api::openapi_json();
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.json differs from the code; regenerate it with \
         `cargo run -- openapi > openapi/openapi.json` (or UPDATE_OPENAPI=1 cargo test --test openapi)"
    );
    let doc: serde_json::Value = serde_json::from_str(&generated).unwrap();
    assert_eq!(doc["openapi"], "3.0.3");
    for p in [
        "/api/v1",
        "/api/v1/conformance",
        "/api/v1/processes",
        "/api/v1/processes/{id}",
        "/api/v1/processes/{id}/execution",
        "/api/v1/jobs",
        "/api/v1/jobs/{id}",
        "/api/v1/jobs/{id}/results",
        "/api/v1/jobs/{id}/series",
        "/api/v1/presets",
        "/api/v1/limits",
        "/healthz",
        "/readyz",
        "/metrics",
    ] {
        assert!(doc["paths"].get(p).is_some(), "{p} missing");
    }
    // Nothing of OpenAPI 3.1 is left.
    assert!(!generated.contains("\"null\""), "3.1 null types remain");
}
