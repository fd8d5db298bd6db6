//! The seam between the job service and the simulation library: a [`Process`] validates and
//! normalizes its inputs, and executes a normalized request on a simulation thread.

use serde_json::{Map, Value, json};

use crate::sim::validate::FieldError;

/// A process as `GET /processes/{id}` describes it.
#[derive(Debug, Clone)]
pub struct ProcessDescription {
    pub title: &'static str,
    pub description: &'static str,
    pub version: String,
    /// Whether a client may ask to wait for the results (`sync-execute`).
    pub sync: bool,
    /// Input id → `{title, description, schema, minOccurs, maxOccurs}`.
    pub inputs: Value,
    /// Output id → `{title, description, schema}`.
    pub outputs: Value,
}

/// A validated request.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// Everything the execution depends on, explicit (presets resolved, defaults filled in).
    pub normalized: Value,
    /// Content hash of the normalized request, the process and the model version: equal keys
    /// give equal results, so a job with the same key is reused.
    pub key: String,
}

/// A sub-request of a composite process.
#[derive(Debug, Clone, PartialEq)]
pub struct SubRequest {
    pub process: &'static str,
    pub inputs: Value,
}

/// What a composite job does once every sub-request so far has its result.
#[derive(Debug, Clone, PartialEq)]
pub enum Next {
    /// Run these too (one job each, deduplicated), then ask again.
    More(Vec<SubRequest>),
    /// The job's results document.
    Done(Value),
}

/// What a leaf job produced.
#[derive(Debug, Clone, PartialEq)]
pub struct JobOutput {
    /// The results document: output id → value.
    pub results: Value,
    pub series: Option<super::series::Columns>,
    /// Simulated seconds this job ran (for the service's metrics).
    pub simulated_s: f64,
}

/// Why a job did not produce results.
#[derive(Debug, Clone, PartialEq)]
pub enum JobFailure {
    /// The job context asked to stop (dismissal or shutdown).
    Cancelled,
    Failed {
        code: String,
        detail: String,
    },
}

/// What a running job reports to, and asks of, the service.
pub trait JobContext {
    /// `fraction` of the work done (0–1) and the current phase.
    fn progress(&mut self, fraction: f64, message: &str);
    /// Whether the job should stop now.
    fn cancelled(&self) -> bool;
}

/// A process of the service (`simulate`, `wheel-curve`, `study`, `field-plan`).
pub trait Process: Send + Sync + 'static {
    fn id(&self) -> &'static str;
    fn description(&self) -> ProcessDescription;
    /// Validates and normalizes the `inputs` object of an execute request; every problem at once.
    fn prepare(&self, inputs: &Value) -> Result<Prepared, Vec<FieldError>>;
    /// Runs a normalized request (a leaf process). Called on a simulation thread, never on the
    /// async runtime.
    fn execute(
        &self,
        normalized: &Value,
        ctx: &mut dyn JobContext,
    ) -> Result<JobOutput, JobFailure>;
    /// A composite process's sub-requests known up front (one job each); `None` for a leaf
    /// process. A process whose later sub-requests depend on earlier results answers the rest
    /// from [`Process::next`].
    fn fan_out(&self, _normalized: &Value) -> Option<Vec<SubRequest>> {
        None
    }
    /// Once every sub-request so far (`parts`: in order, with their job ids) has succeeded:
    /// more sub-requests, or the results. Called on a simulation thread; a function of
    /// `parts`, so that a resumed job asks for the same ones again. The default is one round:
    /// [`Process::combine`].
    fn next(&self, normalized: &Value, parts: &[(String, Value)]) -> Result<Next, JobFailure> {
        self.combine(normalized, parts).map(Next::Done)
    }
    /// How many sub-requests the job will have in all, when more than those known so far (for
    /// its progress); `None`: those known.
    fn expected_parts(&self, _normalized: &Value) -> Option<usize> {
        None
    }
    /// The progress message of a composite job with `done` of its `known` sub-jobs done.
    fn progress_message(&self, done: usize, known: usize) -> String {
        format!("{done} of {known} cases done")
    }
    /// Combines the sub-requests' results (in order, with their job ids) into this job's results.
    fn combine(
        &self,
        _normalized: &Value,
        _parts: &[(String, Value)],
    ) -> Result<Value, JobFailure> {
        Err(JobFailure::Failed {
            code: "not_composite".into(),
            detail: format!("{} has no sub-requests", self.id()),
        })
    }
}

/// OGC input descriptions of the fields of a contract type (`SimulateRequest`,
/// `WheelCurveRequest`): each field's JSON Schema as the library generates it (its ranges
/// included), with the definitions it refers to; `minOccurs` 1 for the required fields.
pub fn inputs_of(root: &str) -> Value {
    let full = crate::sim::schema::json_schema(root);
    let defs = full["$defs"].clone();
    let required: Vec<&str> = defs[root]["required"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let mut inputs = Map::new();
    if let Some(props) = defs[root]["properties"].as_object() {
        for (name, schema) in props {
            let mut schema = schema.clone();
            let description = schema
                .get("description")
                .cloned()
                .unwrap_or_else(|| json!(""));
            if let Some(m) = schema.as_object_mut() {
                m.insert("$defs".into(), defs.clone());
            }
            inputs.insert(
                name.clone(),
                json!({
                    "title": name,
                    "description": description,
                    "schema": schema,
                    "minOccurs": i32::from(required.contains(&name.as_str())),
                    "maxOccurs": 1,
                }),
            );
        }
    }
    Value::Object(inputs)
}

/// Serializes `v` with object keys sorted at every level: the canonical text a key is hashed from
/// (whatever order a map keeps its keys in).
pub fn canonical_json(v: &Value) -> String {
    fn write(v: &Value, out: &mut String) {
        match v {
            Value::Object(m) => {
                let mut keys: Vec<&String> = m.keys().collect();
                keys.sort();
                out.push('{');
                for (i, k) in keys.into_iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(&Value::String(k.clone()).to_string());
                    out.push(':');
                    write(&m[k], out);
                }
                out.push('}');
            }
            Value::Array(a) => {
                out.push('[');
                for (i, x) in a.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write(x, out);
                }
                out.push(']');
            }
            other => out.push_str(&other.to_string()),
        }
    }
    let mut out = String::new();
    write(v, &mut out);
    out
}

/// The deduplication key of a normalized request: SHA-256 over the process id, the model version
/// and the canonical JSON.
pub fn request_key(process: &str, normalized: &Value) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(process.as_bytes());
    h.update([0]);
    h.update(crate::sim::request::MODEL_VERSION.as_bytes());
    h.update([0]);
    h.update(canonical_json(normalized).as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn canonical_json_sorts_keys_at_every_level() {
        let a = json!({"b": 1, "a": {"d": [1, {"z": 0, "y": 1}], "c": null}});
        assert_eq!(
            canonical_json(&a),
            r#"{"a":{"c":null,"d":[1,{"y":1,"z":0}]},"b":1}"#
        );
        assert_eq!(request_key("p", &a), request_key("p", &a.clone()));
        assert_ne!(request_key("p", &a), request_key("q", &a));
    }
}
