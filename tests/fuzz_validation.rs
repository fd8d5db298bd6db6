//! Property tests of the validation gate: arbitrary JSON never panics, and every rejection
//! names the field it is about.

use proptest::prelude::*;
use serde_json::{Value, json};
use tilth::sim::request::SimulateRequest;
use tilth::sim::validate::ValidationErrors;

fn arbitrary_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_filter("JSON numbers are finite", |f| f.is_finite())
            .prop_map(|f| json!(f)),
        any::<i64>().prop_map(|i| json!(i)),
        "[a-z_]{0,12}".prop_map(Value::String),
        prop_oneof![
            Just("rwd1"),
            Just("awd"),
            Just("sandy_loam"),
            Just("auto"),
            Just("paper")
        ]
        .prop_map(|s| json!(s)),
    ];
    leaf.prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    Just("scenario".to_owned()),
                    Just("robot".to_owned()),
                    Just("soil".to_owned()),
                    Just("preset".to_owned()),
                    Just("mass_kg".to_owned()),
                    Just("cycle".to_owned()),
                    Just("speed_kmh".to_owned()),
                    Just("p_gain".to_owned()),
                    Just("target_depth_m".to_owned()),
                    "[a-z_]{1,10}"
                ],
                inner,
                0..5
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

fn check(e: &ValidationErrors) -> Result<(), TestCaseError> {
    prop_assert!(!e.errors.is_empty());
    for f in &e.errors {
        prop_assert!(
            f.pointer.is_empty() || f.pointer.starts_with('/'),
            "{:?}",
            f
        );
        prop_assert!(!f.reason.is_empty());
    }
    Ok(())
}

/// Every leaf of a JSON value with its pointer.
fn leaves(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(o) if !o.is_empty() => {
            for (k, x) in o {
                leaves(x, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) if !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{at}/{i}"), out);
            }
        }
        _ => out.push(at),
    }
}

fn valid_request() -> Value {
    let r = SimulateRequest::from_json(&json!({
        "scenario": {"robot": "awd", "soil": "clayey_loam"},
        "target_depth_m": 0.1,
    }))
    .unwrap()
    .validate()
    .unwrap();
    serde_json::to_value(r.normalized()).unwrap()
}

proptest! {
    // A fixed seed: the same cases on every run (a failure is reproducible, CI is stable).
    #![proptest_config(ProptestConfig {
        cases: 3000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(8),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_json_is_parsed_or_rejected_with_a_pointer(v in arbitrary_json()) {
        for doc in [v.clone(), json!({"scenario": v})] {
            match SimulateRequest::from_json(&doc) {
                Err(e) => check(&e)?,
                Ok(r) => if let Err(e) = r.validate() { check(&e)? },
            }
        }
    }

    /// One leaf of a valid request replaced by anything: either still valid, or rejected with
    /// an error at that leaf (or naming it, for a cross-field check).
    #[test]
    fn a_bad_leaf_is_named(index in any::<prop::sample::Index>(), value in arbitrary_json()) {
        let mut doc = valid_request();
        let mut all = Vec::new();
        leaves(&doc, String::new(), &mut all);
        let pointer = index.get(&all).clone();
        *doc.pointer_mut(&pointer).unwrap() = value;
        let result = SimulateRequest::from_json(&doc).and_then(|r| r.validate());
        if let Err(e) = result {
            check(&e)?;
            let field = pointer.rsplit('/').next().unwrap();
            prop_assert!(
                e.errors.iter().any(|f| f.pointer.starts_with(&pointer) || f.reason.contains(field)),
                "{pointer}: {e:?}"
            );
        }
    }
}
