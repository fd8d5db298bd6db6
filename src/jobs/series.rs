//! A job's time series: columns chosen by the request, stored compactly and read back by
//! channel and decimation.
//!
//! Storage encoding `f32-shuffle-deflate`: `time_s` as little-endian f64, every other column as
//! little-endian f32 (7 significant digits, plenty for plotting), each column's bytes
//! byte-plane shuffled (all first bytes, then all second bytes, …: the slowly varying sign and
//! exponent bytes line up and compress well) and the whole deflated.

use std::io::{Read, Write};

use serde_json::{Map, Value, json};

use crate::sim::outcome::Series;
use crate::store::SeriesBlob;

pub const ENCODING: &str = "f32-shuffle-deflate";
pub const TIME: &str = "time_s";

/// Columns of a series, by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    pub interval_s: f64,
    pub names: Vec<String>,
    pub data: Vec<Vec<f64>>,
}

impl Columns {
    /// The recorded channels of a run's series, in its column order (`time_s` first).
    pub fn from_series(s: &Series) -> Columns {
        Columns {
            interval_s: s.interval_s,
            names: s.columns.iter().map(|c| c.name.clone()).collect(),
            data: s.columns.iter().map(|c| c.values.clone()).collect(),
        }
    }

    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    pub fn encode(&self) -> SeriesBlob {
        let mut raw = Vec::new();
        for (name, col) in self.names.iter().zip(&self.data) {
            let bytes: Vec<u8> = if name == TIME {
                col.iter().flat_map(|v| v.to_le_bytes()).collect()
            } else {
                col.iter().flat_map(|v| (*v as f32).to_le_bytes()).collect()
            };
            let width = if name == TIME { 8 } else { 4 };
            for plane in 0..width {
                raw.extend(bytes.iter().skip(plane).step_by(width));
            }
        }
        let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&raw).expect("writing to memory");
        SeriesBlob {
            interval_s: self.interval_s,
            rows: self.rows() as i64,
            columns: self.names.clone(),
            encoding: ENCODING.to_owned(),
            data: z.finish().expect("writing to memory"),
        }
    }

    pub fn decode(blob: &SeriesBlob) -> Result<Columns, String> {
        if blob.encoding != ENCODING {
            return Err(format!("unknown series encoding {:?}", blob.encoding));
        }
        let mut raw = Vec::new();
        flate2::read::DeflateDecoder::new(&blob.data[..])
            .read_to_end(&mut raw)
            .map_err(|e| format!("series data: {e}"))?;
        let rows = blob.rows as usize;
        let mut at = 0;
        let mut data = Vec::with_capacity(blob.columns.len());
        for name in &blob.columns {
            let width = if name == TIME { 8 } else { 4 };
            let planes = raw
                .get(at..at + width * rows)
                .ok_or("series data is shorter than its columns")?;
            at += width * rows;
            let col = (0..rows)
                .map(|r| {
                    let mut b = [0u8; 8];
                    for (p, byte) in b.iter_mut().take(width).enumerate() {
                        *byte = planes[p * rows + r];
                    }
                    if width == 8 {
                        f64::from_le_bytes(b)
                    } else {
                        f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
                    }
                })
                .collect();
            data.push(col);
        }
        Ok(Columns {
            interval_s: blob.interval_s,
            names: blob.columns.clone(),
            data,
        })
    }

    /// `time_s` and `channels` (all stored ones when `None`), every `every`-th row.
    pub fn select(&self, channels: Option<&[String]>, every: usize) -> Result<Columns, String> {
        let mut idx = vec![self.names.iter().position(|n| n == TIME).unwrap_or(0)];
        match channels {
            None => idx.extend((0..self.names.len()).filter(|&i| self.names[i] != TIME)),
            Some(ch) => {
                for c in ch {
                    if c == TIME {
                        continue;
                    }
                    match self.names.iter().position(|n| n == c) {
                        Some(i) => idx.push(i),
                        None => {
                            return Err(format!(
                                "unknown channel \"{c}\"; this job stored: {}",
                                self.names.join(", ")
                            ));
                        }
                    }
                }
            }
        }
        let every = every.max(1);
        Ok(Columns {
            interval_s: self.interval_s * every as f64,
            names: idx.iter().map(|&i| self.names[i].clone()).collect(),
            data: idx
                .iter()
                .map(|&i| self.data[i].iter().step_by(every).copied().collect())
                .collect(),
        })
    }

    /// Columnar JSON: `{"interval_s", "rows", "units", "columns": {name: [values]}}`.
    pub fn to_json(&self) -> Value {
        let mut cols = Map::new();
        let mut units = Map::new();
        for (n, c) in self.names.iter().zip(&self.data) {
            cols.insert(n.clone(), json!(c));
            units.insert(n.clone(), json!(unit(n)));
        }
        json!({"interval_s": self.interval_s, "rows": self.rows(), "units": units, "columns": cols})
    }

    /// CSV with a header row `name [unit]`.
    pub fn to_csv(&self) -> String {
        let mut out = self
            .names
            .iter()
            .map(|n| format!("{n} [{}]", unit(n)))
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        for r in 0..self.rows() {
            let row: Vec<String> = self.data.iter().map(|c| format!("{}", c[r])).collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }
}

/// A channel's unit, as the library documents it ("1" = dimensionless).
pub fn unit(name: &str) -> &'static str {
    crate::sim::outcome::channel_info(name).map_or("", |c| c.unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_time_exact_and_the_rest_to_f32() {
        let c = Columns {
            interval_s: 0.05,
            names: vec!["time_s".into(), "speed_kmh".into(), "soc".into()],
            data: vec![
                (0..100).map(|i| i as f64 * 0.05).collect(),
                (0..100).map(|i| (i as f64 * 0.1).sin() * 8.0).collect(),
                (0..100).map(|i| 0.9 - i as f64 * 1e-5).collect(),
            ],
        };
        let back = Columns::decode(&c.encode()).unwrap();
        assert_eq!(back.names, c.names);
        assert_eq!(back.data[0], c.data[0]);
        for (a, b) in back.data[1].iter().zip(&c.data[1]) {
            assert_eq!(*a, *b as f32 as f64);
        }
        let s = back.select(Some(&["soc".into()]), 10).unwrap();
        assert_eq!(s.names, ["time_s", "soc"]);
        assert_eq!(s.rows(), 10);
        assert_eq!(
            s.to_csv().lines().next(),
            Some(format!("time_s [s],soc [{}]", unit("soc")).as_str())
        );
        assert_eq!(unit("time_s"), "s");
    }
}
