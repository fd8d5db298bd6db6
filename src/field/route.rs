//! The route through the field: the order of the swaths, the turns between them, and the
//! headland passes after them.
//!
//! Turns are Dubins-style: between two rows `d` apart travelled in opposite directions, a
//! U-turn of two quarter circles and a straight, `π r + (d − 2r)`, when `d ≥ 2r`; otherwise
//! an Ω (bulb) turn `r (π + 4β)`, `cos β = (d + 2r) / 4r` (7π r/3 for `d` = 0); plus the
//! stagger of the two row ends along the rows. Entering a row in the same direction costs the
//! straight distance plus a full circle, `2π r`. The order is greedy — from each row end the
//! row whose turn is shortest — which, when `2r` exceeds the working width, skips rows as
//! coverage planners do instead of making three-point turns.

use super::geometry::Swath;

/// One piece of work: a swath or a headland pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Work {
    pub kind: WorkKind,
    /// Its path in the local frame, in the direction it is worked.
    pub path: Vec<(f64, f64)>,
    pub length_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkKind {
    Swath,
    Headland,
}

impl Work {
    pub fn start(&self) -> (f64, f64) {
        self.path[0]
    }
    pub fn end(&self) -> (f64, f64) {
        *self.path.last().expect("a path has points")
    }
}

/// How the robot gets from one piece of work to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Link {
    /// A headland turn of this length [m].
    Turn(f64),
    /// A straight transfer (implement raised) of this length [m].
    Transfer(f64),
}

/// Length [m] of the Dubins-style U-turn between opposite rows `d` apart.
pub fn u_turn_m(d: f64, r: f64) -> f64 {
    if d >= 2.0 * r {
        std::f64::consts::PI * r + (d - 2.0 * r)
    } else {
        let beta = ((d + 2.0 * r) / (4.0 * r)).clamp(-1.0, 1.0).acos();
        r * (std::f64::consts::PI + 4.0 * beta)
    }
}

/// The route: the swaths in greedy turn order (starting at the first row's lower end), then
/// the headland passes; `links[i]` joins `work[i]` to `work[i + 1]`.
pub fn route(
    swaths: &[Swath],
    headlands: &[Vec<(f64, f64)>],
    radius_m: f64,
) -> (Vec<Work>, Vec<Link>) {
    let mut work = Vec::with_capacity(swaths.len() + headlands.len());
    let mut links = Vec::new();
    let mut done = vec![false; swaths.len()];
    // (index, forward): forward = worked from `from_m` to `to_m`.
    let mut current: Option<(usize, bool)> = (!swaths.is_empty()).then_some((0, true));
    while let Some((i, forward)) = current {
        done[i] = true;
        let s = &swaths[i];
        let path = if forward {
            vec![s.start, s.end]
        } else {
            vec![s.end, s.start]
        };
        work.push(Work {
            kind: WorkKind::Swath,
            path,
            length_m: s.length_m(),
        });
        let exit_u = if forward { s.to_m } else { s.from_m };
        let mut best: Option<(f64, usize, bool)> = None;
        for (j, t) in swaths.iter().enumerate() {
            if done[j] {
                continue;
            }
            for fwd in [true, false] {
                let entry_u = if fwd { t.from_m } else { t.to_m };
                let d = (t.offset_m - s.offset_m).abs();
                let stagger = (entry_u - exit_u).abs();
                let cost = if fwd != forward {
                    u_turn_m(d, radius_m) + stagger
                } else {
                    d.hypot(stagger) + 2.0 * std::f64::consts::PI * radius_m
                };
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, j, fwd));
                }
            }
        }
        current = best.map(|(cost, j, fwd)| {
            links.push(Link::Turn(cost));
            (j, fwd)
        });
    }
    for ring in headlands {
        if let Some(prev) = work.last() {
            let (a, b) = (prev.end(), ring[0]);
            links.push(Link::Transfer((a.0 - b.0).hypot(a.1 - b.1)));
        }
        let length_m = ring
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        work.push(Work {
            kind: WorkKind::Headland,
            path: ring.clone(),
            length_m,
        });
    }
    (work, links)
}
