//! Every error the API answers: `application/problem+json` (RFC 9457) with `type`, `title`,
//! `status`, `detail`, `instance`, and tilth's `errors` naming each offending field. The
//! extractors here reject with it too, so malformed JSON, wrong types and unknown fields never
//! reach a handler and never become a 500.

use axum::extract::{FromRequest, Request};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::sim::validate::{self, Code, FieldError};

const OGC: &str = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/";
const TILTH: &str = "https://tilth.dev/problems/";

/// A problem document.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
pub struct Problem {
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// Each offending input: JSON pointer into the request, code, reason and limit.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

/// An error response: a problem document and extra headers.
#[derive(Debug)]
pub struct ApiError {
    pub problem: Problem,
    pub retry_after_s: Option<u64>,
    /// A stored problem document (a failed job's), answered as it is.
    pub raw: Option<Value>,
}

impl ApiError {
    pub fn new(status: StatusCode, kind: &str, title: &str, detail: impl Into<String>) -> ApiError {
        ApiError {
            problem: Problem {
                kind: kind.to_owned(),
                title: title.to_owned(),
                status: status.as_u16(),
                detail: detail.into(),
                instance: None,
                errors: Vec::new(),
            },
            retry_after_s: None,
            raw: None,
        }
    }

    pub fn at(mut self, instance: impl Into<String>) -> ApiError {
        self.problem.instance = Some(instance.into());
        self
    }

    /// `400`, or `422` when every error is a cap the request exceeds (`too_large`: well-formed
    /// and meaningful, but more than this server computes; `GET /api/v1/limits` lists the caps).
    pub fn invalid(errors: Vec<FieldError>) -> ApiError {
        let detail = errors
            .iter()
            .map(|e| format!("{}: {}", e.pointer, e.reason))
            .collect::<Vec<_>>()
            .join("; ");
        let too_large = !errors.is_empty() && errors.iter().all(|e| e.code == Code::TooLarge);
        let mut e = if too_large {
            ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                &format!("{TILTH}limit-exceeded"),
                "The request exceeds a limit",
                detail,
            )
        } else {
            ApiError::new(
                StatusCode::BAD_REQUEST,
                &format!("{TILTH}invalid-input"),
                "The request is invalid",
                detail,
            )
        };
        e.problem.errors = errors;
        e
    }

    pub fn input(pointer: &str, code: Code, reason: impl Into<String>) -> ApiError {
        ApiError::invalid(vec![FieldError::new(pointer, code, reason)])
    }

    pub fn no_such_process(id: &str) -> ApiError {
        ApiError::new(
            StatusCode::NOT_FOUND,
            &format!("{OGC}no-such-process"),
            "No such process",
            format!("there is no process \"{id}\"; GET /api/v1/processes lists them"),
        )
    }

    pub fn no_such_job(id: &str) -> ApiError {
        ApiError::new(
            StatusCode::NOT_FOUND,
            &format!("{OGC}no-such-job"),
            "No such job",
            format!("there is no job \"{id}\""),
        )
    }

    pub fn not_ready(id: &str, status: &str) -> ApiError {
        ApiError::new(
            StatusCode::NOT_FOUND,
            &format!("{OGC}result-not-ready"),
            "The results are not ready",
            format!("job {id} is {status}; poll it until it is successful"),
        )
    }

    pub fn not_found(detail: impl Into<String>) -> ApiError {
        ApiError::new(
            StatusCode::NOT_FOUND,
            &format!("{TILTH}not-found"),
            "Not found",
            detail,
        )
    }

    pub fn unavailable(detail: impl Into<String>, retry_after_s: u64) -> ApiError {
        let mut e = ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            &format!("{TILTH}unavailable"),
            "Service unavailable",
            detail,
        );
        e.retry_after_s = Some(retry_after_s);
        e
    }

    /// `413`: the body is larger than [`super::BODY_LIMIT`].
    pub fn body_too_large() -> ApiError {
        let limit = super::BODY_LIMIT;
        let mut e = ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            &format!("{TILTH}body-too-large"),
            "The request body is too large",
            format!("the body exceeds the limit of {limit} bytes (body_limit_bytes)"),
        );
        let mut f = FieldError::new(
            "",
            Code::TooLarge,
            format!("is larger than {limit} bytes (body_limit_bytes)"),
        );
        f.limit = Some(validate::Bound::closed(0.0, limit as f64));
        e.problem.errors = vec![f];
        e
    }

    /// `429`: the client already has `limit` jobs waiting.
    pub fn client_queue_full(limit: i64, retry_after_s: u64) -> ApiError {
        let mut e = ApiError::new(
            StatusCode::TOO_MANY_REQUESTS,
            &format!("{TILTH}client-queue-full"),
            "Too many queued jobs",
            format!(
                "this client already has {limit} jobs waiting (queue_per_client); retry when some have started"
            ),
        );
        e.retry_after_s = Some(retry_after_s);
        e
    }

    pub fn internal(detail: impl std::fmt::Display) -> ApiError {
        tracing::error!("internal error: {detail}");
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            &format!("{TILTH}internal"),
            "Internal error",
            "the server failed to answer; see its log",
        )
    }

    /// A failed job's stored problem document, with its own status.
    pub fn stored(document: Value) -> ApiError {
        let status = document["status"]
            .as_u64()
            .and_then(|s| StatusCode::from_u16(s as u16).ok())
            .unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let mut e = ApiError::new(status, "", "", "");
        e.raw = Some(document);
        e
    }
}

impl From<crate::store::StoreError> for ApiError {
    /// A store that cannot be written (a read-only file or directory, a full disk) is the
    /// operator's to fix, not a bug: `503` and a log line that says what to fix. SQLite refuses
    /// the write whole, so nothing is half written and no accepted job is lost.
    fn from(e: crate::store::StoreError) -> Self {
        let m = e.0.to_ascii_lowercase();
        if m.contains("readonly") || m.contains("read-only") || m.contains("disk is full") {
            tracing::error!(
                "the database cannot be written ({e}): check the permissions of the database file and its directory, and the free space"
            );
            return ApiError::unavailable(
                "the server cannot write its database; the operator has been told",
                30,
            );
        }
        ApiError::internal(e)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status =
            StatusCode::from_u16(self.problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = match self.raw {
            Some(v) => v,
            None => serde_json::to_value(&self.problem).expect("problems serialize"),
        };
        let mut r = (
            status,
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/problem+json"),
            )],
            body.to_string(),
        )
            .into_response();
        if let Some(s) = self.retry_after_s {
            r.headers_mut().insert(header::RETRY_AFTER, s.into());
        }
        r
    }
}

/// A JSON body whose every rejection is a problem document naming the offending field.
pub struct AppJson<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for AppJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let json = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.split(';').next())
            .map(|m| {
                let m = m.trim().to_ascii_lowercase();
                m == "application/json" || m.ends_with("+json")
            })
            .unwrap_or(false);
        if !json {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                &format!("{TILTH}unsupported-media-type"),
                "Unsupported media type",
                "send the body as JSON with Content-Type: application/json",
            ));
        }
        let bytes = axum::body::Bytes::from_request(req, state)
            .await
            .map_err(|e| {
                if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    return ApiError::body_too_large();
                }
                ApiError::new(
                    e.status(),
                    &format!("{TILTH}unreadable-body"),
                    "The body could not be read",
                    e.body_text(),
                )
            })?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|e| ApiError::input("", Code::InvalidJson, format!("not UTF-8: {e}")))?;
        // The library's parser: the same pointers and codes as its validation gate.
        let value: T = validate::parse_str(text).map_err(|e| ApiError::invalid(vec![e]))?;
        Ok(AppJson(value))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::StoreError;

    #[test]
    fn a_store_that_cannot_be_written_is_503_not_500() {
        for m in [
            "error returned from database: (code: 8) attempt to write a readonly database",
            "error returned from database: (code: 13) database or disk is full",
        ] {
            let e = ApiError::from(StoreError(m.into()));
            assert_eq!(e.problem.status, 503, "{m}");
            assert!(e.retry_after_s.is_some());
        }
        let e = ApiError::from(StoreError("no such table: jobs".into()));
        assert_eq!(e.problem.status, 500);
    }
}
