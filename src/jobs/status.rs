//! A job as OGC API – Processes represents it (`statusInfo`), and the clock it is stamped with.

use serde::{Deserialize, Serialize};

use super::API_ROOT;
use crate::store::{JobRow, Status};

pub const REL_RESULTS: &str = "http://www.opengis.net/def/rel/ogc/1.0/results";
/// tilth's relation of a job to its time series.
pub const REL_SERIES: &str = "series";
pub const REL_CASES: &str = "http://www.opengis.net/def/rel/ogc/1.0/job-list";

/// A web link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Link {
    pub href: String,
    pub rel: String,
    #[serde(rename = "type", skip_serializing_if = "Option::is_none")]
    pub media_type: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
}

impl Link {
    pub fn new(href: impl Into<String>, rel: &str, media_type: &str, title: &str) -> Link {
        Link {
            href: href.into(),
            rel: rel.to_owned(),
            media_type: Some(media_type.to_owned()),
            title: Some(title.to_owned()),
        }
    }
}

/// The status of a job (OGC `statusInfo`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct StatusInfo {
    #[serde(rename = "jobID")]
    pub job_id: String,
    #[serde(rename = "processID")]
    pub process_id: String,
    /// Always `process`.
    #[serde(rename = "type")]
    pub kind: String,
    pub status: Status,
    /// The current phase, or why the job ended.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// 0–100.
    pub progress: i64,
    pub created: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub started: Option<String>,
    pub updated: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finished: Option<String>,
    pub links: Vec<Link>,
}

pub fn status_info(row: &JobRow, has_series: bool) -> StatusInfo {
    let base = format!("{API_ROOT}/jobs/{}", row.id);
    let mut links = vec![Link::new(
        &base,
        "self",
        "application/json",
        "this job's status",
    )];
    match row.status {
        Status::Successful => {
            links.push(Link::new(
                format!("{base}/results"),
                REL_RESULTS,
                "application/json",
                "results",
            ));
            if has_series {
                links.push(Link::new(
                    format!("{base}/series"),
                    REL_SERIES,
                    "application/json",
                    "time series (JSON; ?format=csv for CSV)",
                ));
            }
        }
        Status::Failed => links.push(Link::new(
            format!("{base}/results"),
            REL_RESULTS,
            "application/problem+json",
            "why the job failed",
        )),
        _ => {}
    }
    StatusInfo {
        job_id: row.id.clone(),
        process_id: row.process_id.clone(),
        kind: "process".into(),
        status: row.status,
        message: row.message.clone(),
        progress: row.progress.clamp(0, 100),
        created: rfc3339(row.created_ms),
        started: row.started_ms.map(rfc3339),
        updated: rfc3339(row.updated_ms),
        finished: row.finished_ms.map(rfc3339),
        links,
    }
}

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

/// RFC 3339 in UTC with milliseconds, e.g. `2026-12-14T23:34:20.123Z`.
pub fn rfc3339(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let millis = ms.rem_euclid(1000);
    let days = secs.div_euclid(86_400);
    let tod = secs.rem_euclid(86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{millis:03}Z",
        tod / 3600,
        tod % 3600 / 60,
        tod % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_dates() {
        assert_eq!(rfc3339(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(rfc3339(951_782_400_000), "2000-02-29T00:00:00.000Z");
        assert_eq!(rfc3339(1_797_291_260_123), "2026-12-14T23:34:20.123Z");
    }
}
