//! Field geometry in a local metric frame: the projection of WGS 84, the boundary checks, the
//! headland rings, and the swaths clipped to the field and its holes.

use geo::{
    Area, BooleanOps, BoundingRect, Buffer, Centroid, Coord, Euclidean, Length, LineString,
    MultiLineString, MultiPolygon, Polygon,
};

use super::request::{Boundary, Crs, caps, polygon_errors};
use crate::sim::validate::{Checker, Code};

/// WGS 84 semi-major axis [m].
const WGS84_A: f64 = 6_378_137.0;
/// WGS 84 flattening.
const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// A local sinusoidal (equal-area) projection of WGS 84 about an origin (the field's centroid):
/// `y = (φ − φ₀) · M(φ₀)` and `x = (λ − λ₀) · N(φ) · cos φ`, with `M` and `N` the meridional and
/// prime-vertical radii of curvature of the ellipsoid. Areas are kept (to the 1e-5 with which
/// `M` is constant over the field), east–west lengths are exact, north–south lengths within
/// 1e-5; a direction at a distance x east of the origin is sheared by about
/// `x · sin φ / N` rad, so within the 10 km extent cap a length is off by less than 0.1 %
/// below 60° of latitude. The inverse is exact: a point round-trips to round-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Origin longitude and latitude [deg].
    pub lon0_deg: f64,
    pub lat0_deg: f64,
    meridional_radius_m: f64,
}

impl LocalFrame {
    pub fn new(lon0_deg: f64, lat0_deg: f64) -> Self {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let s = lat0_deg.to_radians().sin();
        let w = 1.0 - e2 * s * s;
        LocalFrame {
            lon0_deg,
            lat0_deg,
            meridional_radius_m: WGS84_A * (1.0 - e2) / (w * w.sqrt()),
        }
    }

    /// Radius of the parallel at latitude `lat` [rad]: N(φ) cos φ.
    fn parallel_radius(lat: f64) -> f64 {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let s = lat.sin();
        WGS84_A * lat.cos() / (1.0 - e2 * s * s).sqrt()
    }

    /// (lon, lat) [deg] → (x east, y north) [m].
    pub fn to_local(&self, lon_deg: f64, lat_deg: f64) -> (f64, f64) {
        let lat = lat_deg.to_radians();
        let y = (lat_deg - self.lat0_deg).to_radians() * self.meridional_radius_m;
        let x = (lon_deg - self.lon0_deg).to_radians() * Self::parallel_radius(lat);
        (x, y)
    }

    /// (x, y) [m] → (lon, lat) [deg].
    pub fn to_wgs84(&self, x: f64, y: f64) -> (f64, f64) {
        let lat_deg = self.lat0_deg + (y / self.meridional_radius_m).to_degrees();
        let lon_deg =
            self.lon0_deg + (x / Self::parallel_radius(lat_deg.to_radians())).to_degrees();
        (lon_deg, lat_deg)
    }
}

/// Reads one position `[x, y]` (or `[x, y, z]`), checking its range for `crs`.
pub(crate) fn position(p: &[f64], at: &str, crs: Crs, c: &mut Checker) -> Option<(f64, f64)> {
    if p.len() < 2 || p.len() > 3 {
        c.fail(
            at,
            Code::WrongType,
            format!(
                "a position is [x, y] or [x, y, altitude], got {} numbers",
                p.len()
            ),
        );
        return None;
    }
    let ok = match crs {
        Crs::Wgs84 => {
            let lon = c.range(
                format!("{at}/0"),
                p[0],
                crate::sim::validate::Bound::closed(-180.0, 180.0),
            );
            let lat = c.range(
                format!("{at}/1"),
                p[1],
                crate::sim::validate::Bound::closed(-84.0, 84.0),
            );
            lon && lat
        }
        Crs::LocalM => {
            let bound = crate::sim::validate::Bound::closed(-1e7, 1e7);
            let x = c.range(format!("{at}/0"), p[0], bound);
            let y = c.range(format!("{at}/1"), p[1], bound);
            x && y
        }
    };
    ok.then_some((p[0], p[1]))
}

/// The boundary's polygons as given (pointer of each polygon's `coordinates`).
fn polygons_of(boundary: &Boundary) -> Vec<(String, &Vec<Vec<Vec<f64>>>)> {
    match boundary {
        Boundary::Polygon { coordinates } => vec![("/boundary/coordinates".into(), coordinates)],
        Boundary::MultiPolygon { coordinates } => coordinates
            .iter()
            .enumerate()
            .map(|(i, p)| (format!("/boundary/coordinates/{i}"), p))
            .collect(),
    }
}

/// Checks the boundary and projects it: the field in local metres and the projection used.
pub(crate) fn check_boundary(
    boundary: &Boundary,
    crs: Crs,
    c: &mut Checker,
) -> Option<(MultiPolygon<f64>, Option<LocalFrame>)> {
    let before = c.errors.len();
    let polygons = polygons_of(boundary);
    if polygons.is_empty() {
        c.fail("/boundary/coordinates", Code::OutOfRange, "has no polygon");
        return None;
    }
    let vertices: usize = polygons
        .iter()
        .map(|(_, p)| p.iter().map(Vec::len).sum::<usize>())
        .sum();
    if vertices > caps::MAX_VERTICES {
        c.fail(
            "/boundary/coordinates",
            Code::TooLarge,
            format!(
                "has {vertices} vertices; at most {} are allowed",
                caps::MAX_VERTICES
            ),
        );
        return None;
    }
    // Read every ring (positions checked one by one).
    // (pointer of the polygon, its rings of positions)
    type Rings = Vec<Vec<(f64, f64)>>;
    let mut rings: Vec<(String, Rings)> = Vec::new();
    for (at, p) in &polygons {
        if p.is_empty() {
            c.fail(
                at.clone(),
                Code::OutOfRange,
                "has no ring: give the boundary ring",
            );
            continue;
        }
        let mut poly = Vec::new();
        for (r, ring) in p.iter().enumerate() {
            let at_ring = format!("{at}/{r}");
            let points: Vec<(f64, f64)> = ring
                .iter()
                .enumerate()
                .filter_map(|(i, q)| position(q, &format!("{at_ring}/{i}"), crs, c))
                .collect();
            let mut distinct = points.clone();
            if distinct.len() > 1 && distinct.first() == distinct.last() {
                distinct.pop();
            }
            distinct.dedup();
            if distinct.len() < 3 {
                c.fail(
                    at_ring,
                    Code::OutOfRange,
                    format!(
                        "needs at least 3 distinct points to enclose an area, got {}",
                        distinct.len()
                    ),
                );
            }
            poly.push(points);
        }
        rings.push((at.clone(), poly));
    }
    if c.errors.len() > before {
        return None;
    }
    let frame = match crs {
        Crs::LocalM => None,
        Crs::Wgs84 => {
            // The centroid of the exterior vertices is close enough for an origin.
            let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
            for (_, poly) in &rings {
                for &(x, y) in &poly[0] {
                    sx += x;
                    sy += y;
                    n += 1.0;
                }
            }
            Some(LocalFrame::new(sx / n, sy / n))
        }
    };
    let project = |&(x, y): &(f64, f64)| match &frame {
        Some(f) => {
            let (u, v) = f.to_local(x, y);
            Coord { x: u, y: v }
        }
        None => Coord { x, y },
    };
    let mut out = Vec::new();
    for (at, poly) in &rings {
        let exterior = LineString::new(poly[0].iter().map(project).collect());
        let holes = poly[1..]
            .iter()
            .map(|r| LineString::new(r.iter().map(project).collect()))
            .collect();
        let polygon = Polygon::new(exterior, holes);
        polygon_errors(&polygon, at, c);
        if c.errors.len() == before && polygon.unsigned_area() < 1e-6 {
            c.fail(
                format!("{at}/0"),
                Code::OutOfRange,
                "encloses no area (its points are collinear)",
            );
        }
        out.push(polygon);
    }
    if c.errors.len() > before {
        return None;
    }
    let field = MultiPolygon::new(out);
    if field.0.len() > 1 {
        let total: f64 = field.0.iter().map(|p| p.unsigned_area()).sum();
        let union = field
            .0
            .iter()
            .skip(1)
            .fold(MultiPolygon::new(vec![field.0[0].clone()]), |u, p| {
                u.union(&MultiPolygon::new(vec![p.clone()]))
            })
            .unsigned_area();
        if union < total * (1.0 - 1e-9) {
            c.fail(
                "/boundary/coordinates",
                Code::Inconsistent,
                "has polygons that overlap: give each piece of the field once",
            );
            return None;
        }
    }
    Some((field, frame))
}

/// The boundary vertex nearest the field's centroid.
pub(crate) fn default_depot(field: &MultiPolygon<f64>) -> (f64, f64) {
    let centre = field
        .centroid()
        .map(|p| p.0)
        .unwrap_or(Coord { x: 0.0, y: 0.0 });
    let mut best = (f64::INFINITY, (0.0, 0.0));
    for p in &field.0 {
        for q in p.exterior().coords() {
            let d = (q.x - centre.x).hypot(q.y - centre.y);
            if d < best.0 {
                best = (d, (q.x, q.y));
            }
        }
    }
    best.1
}

/// The field shrunk by `inset_m` (its holes grown by it): what lies inside the headlands.
pub fn inset(field: &MultiPolygon<f64>, inset_m: f64) -> MultiPolygon<f64> {
    if inset_m <= 0.0 {
        return field.clone();
    }
    field.buffer(-inset_m)
}

/// Area inside the headlands [m²].
pub(crate) fn inner_area(field: &MultiPolygon<f64>, inset_m: f64) -> f64 {
    inset(field, inset_m).unsigned_area()
}

/// The headland passes: the centre line of each pass, every ring of the inset field (the
/// boundary's and each hole's), outermost pass first.
pub fn headland_rings(field: &MultiPolygon<f64>, passes: u32, width_m: f64) -> Vec<LineString> {
    let mut out = Vec::new();
    for p in 0..passes {
        let ring_field = inset(field, (p as f64 + 0.5) * width_m);
        for poly in &ring_field.0 {
            out.push(poly.exterior().clone());
            out.extend(poly.interiors().iter().cloned());
        }
    }
    out.retain(|r| Euclidean.length(r) > 0.0);
    out
}

/// One swath: a straight working pass, from `start` to `end` in the direction of the row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Swath {
    /// Row number across the field (0 at the smallest offset).
    pub row: usize,
    /// Offset of the row across the swath direction [m].
    pub offset_m: f64,
    /// Start and end along the swath direction [m] (start < end).
    pub from_m: f64,
    pub to_m: f64,
    /// The same ends in the local frame.
    pub start: (f64, f64),
    pub end: (f64, f64),
}

impl Swath {
    pub fn length_m(&self) -> f64 {
        self.to_m - self.from_m
    }
}

/// Pieces shorter than this are not worked (slivers in sharp corners) [m].
pub const MIN_SWATH_M: f64 = 0.5;

/// Unit vectors of a swath bearing (degrees clockwise from north): along and across.
pub fn axes(bearing_deg: f64) -> ((f64, f64), (f64, f64)) {
    let (s, c) = bearing_deg.to_radians().sin_cos();
    ((s, c), (c, -s))
}

/// The swaths covering `inner` (the field inside its headlands) at `bearing_deg`, `width_m`
/// apart: row centres at w/2, 3w/2, … across the area, the last row moved in to w/2 from the
/// far edge (its overlap with the row before is the field's overlap), each row clipped to the
/// area and its holes (a non-convex area gives a row in several pieces).
pub fn swaths(inner: &MultiPolygon<f64>, bearing_deg: f64, width_m: f64) -> Vec<Swath> {
    let (along, across) = axes(bearing_deg);
    let Some((offsets, alo, ahi)) = row_offsets(inner, bearing_deg, width_m) else {
        return Vec::new();
    };
    let point = |u: f64, v: f64| Coord {
        x: u * along.0 + v * across.0,
        y: u * along.1 + v * across.1,
    };
    let lines = MultiLineString::new(
        offsets
            .iter()
            .map(|&v| LineString::new(vec![point(alo - 1.0, v), point(ahi + 1.0, v)]))
            .collect(),
    );
    let clipped = inner.clip(&lines, false);
    let mut out = Vec::new();
    for piece in clipped.0 {
        let (Some(a), Some(b)) = (piece.0.first(), piece.0.last()) else {
            continue;
        };
        let (ua, ub) = (a.x * along.0 + a.y * along.1, b.x * along.0 + b.y * along.1);
        let v = (a.x * across.0 + a.y * across.1 + b.x * across.0 + b.y * across.1) / 2.0;
        let row = offsets
            .iter()
            .enumerate()
            .min_by(|x, y| (x.1 - v).abs().total_cmp(&(y.1 - v).abs()))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let (from, to) = (ua.min(ub), ua.max(ub));
        if to - from < MIN_SWATH_M {
            continue;
        }
        let v = offsets[row];
        let s = point(from, v);
        let e = point(to, v);
        out.push(Swath {
            row,
            offset_m: v,
            from_m: from,
            to_m: to,
            start: (s.x, s.y),
            end: (e.x, e.y),
        });
    }
    out.sort_by(|a, b| a.row.cmp(&b.row).then(a.from_m.total_cmp(&b.from_m)));
    out
}

/// The row offsets across the swath direction, and the extent along it, of `inner`.
fn row_offsets(
    inner: &MultiPolygon<f64>,
    bearing_deg: f64,
    width_m: f64,
) -> Option<(Vec<f64>, f64, f64)> {
    let (along, across) = axes(bearing_deg);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut alo, mut ahi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &inner.0 {
        for q in p.exterior().coords() {
            let v = q.x * across.0 + q.y * across.1;
            let u = q.x * along.0 + q.y * along.1;
            lo = lo.min(v);
            hi = hi.max(v);
            alo = alo.min(u);
            ahi = ahi.max(u);
        }
    }
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let span = hi - lo;
    let rows = ((span / width_m) - 1e-9).ceil().max(1.0) as usize;
    let offsets = (0..rows)
        .map(|i| {
            if rows == 1 {
                lo + span / 2.0
            } else if i + 1 == rows {
                hi - width_m / 2.0
            } else {
                lo + width_m / 2.0 + i as f64 * width_m
            }
        })
        .collect();
    Some((offsets, alo, ahi))
}

/// The number of swath pieces and their total length [m] at `bearing_deg`, by the even–odd
/// crossing rule on every ring (what [`swaths`] clips, without building the pieces; pieces
/// shorter than [`MIN_SWATH_M`] are left out the same way). Fast enough to try many bearings.
pub fn swath_count_and_length(
    inner: &MultiPolygon<f64>,
    bearing_deg: f64,
    width_m: f64,
) -> (usize, f64) {
    let (along, across) = axes(bearing_deg);
    let Some((offsets, _, _)) = row_offsets(inner, bearing_deg, width_m) else {
        return (0, 0.0);
    };
    // Every edge in (u, v): along and across the swaths.
    let mut edges = Vec::new();
    for p in &inner.0 {
        for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
            for l in ring.lines() {
                let uv = |c: Coord| {
                    (
                        c.x * along.0 + c.y * along.1,
                        c.x * across.0 + c.y * across.1,
                    )
                };
                edges.push((uv(l.start), uv(l.end)));
            }
        }
    }
    let (mut count, mut length) = (0, 0.0);
    let mut crossings = Vec::new();
    for &v in &offsets {
        crossings.clear();
        for &((u0, v0), (u1, v1)) in &edges {
            if (v0 <= v) != (v1 <= v) {
                crossings.push(u0 + (v - v0) / (v1 - v0) * (u1 - u0));
            }
        }
        crossings.sort_by(f64::total_cmp);
        for pair in crossings.chunks_exact(2) {
            let l = pair[1] - pair[0];
            if l >= MIN_SWATH_M {
                count += 1;
                length += l;
            }
        }
    }
    (count, length)
}

/// The bearings `"auto"` tries: every 5° and the direction of each of the ten longest edges of
/// the field, in [0, 180).
pub fn candidate_bearings(field: &MultiPolygon<f64>) -> Vec<f64> {
    let mut edges: Vec<(f64, f64)> = Vec::new();
    for p in &field.0 {
        for l in p.exterior().lines() {
            let (dx, dy) = (l.end.x - l.start.x, l.end.y - l.start.y);
            let len = dx.hypot(dy);
            if len > 0.0 {
                edges.push((len, dx.atan2(dy).to_degrees().rem_euclid(180.0)));
            }
        }
    }
    edges.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out: Vec<f64> = (0..36).map(|i| i as f64 * 5.0).collect();
    for (_, b) in edges.iter().take(10) {
        let b = (b * 1e6).round() / 1e6;
        let b = if b >= 180.0 { 0.0 } else { b };
        if !out.iter().any(|x| (x - b).abs() < 1e-6) {
            out.push(b);
        }
    }
    out
}

/// Total area of `field` [m²].
pub fn area_m2(field: &MultiPolygon<f64>) -> f64 {
    field.unsigned_area()
}

/// Whether `field` has a bounding box (is not empty).
pub fn is_empty(field: &MultiPolygon<f64>) -> bool {
    field.bounding_rect().is_none()
}
