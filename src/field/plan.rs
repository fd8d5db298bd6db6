//! The plan: the route split among the robots, each robot's timeline with its state of charge
//! and charging stops, and the output ([`FieldPlan`]).
//!
//! Battery: the state of charge falls by the leg's battery energy over the pack energy
//! (capacity × nominal voltage, as `area_per_charge_ha`). Before each piece of work the robot
//! checks that it can do the link to it, the work, and the trip from its end to the depot
//! without going below the reserve; if not, it leaves from where it stands (the end of the last
//! swath, at the headland) for the depot, charges to full and drives to the start of that
//! piece. Depot trips are straight lines (driven over the field, obstacles not avoided).
//! Fleet: the route is cut into contiguous blocks of about equal work-and-turn time, one per
//! robot; every robot starts and ends at the depot.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::energy::ModeCost;
use super::request::{Fleet, Recharge};
use super::route::{Link, Work, WorkKind};

/// The three measured modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Costs {
    /// Working passes (tines at the target depth).
    pub working: ModeCost,
    /// Headland turns (implement raised, at the turning speed).
    pub turning: ModeCost,
    /// Depot trips and transfers (implement raised, at the transport speed).
    pub transport: ModeCost,
}

/// What a leg of a timeline is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LegKind {
    Swath,
    Headland,
    Turn,
    Transfer,
    DepotTrip,
    Charge,
}

/// One leg of a robot's timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub kind: LegKind,
    pub robot: u32,
    /// Position in the robot's timeline (0-based).
    pub order: u32,
    pub path: Vec<(f64, f64)>,
    pub length_m: f64,
    /// Battery energy drawn [Wh] (for a charge: the energy put back).
    pub energy_wh: f64,
    /// Of the energy, the swath ends' stop and restart [Wh] (work legs only).
    pub stop_energy_wh: f64,
    pub start_s: f64,
    pub end_s: f64,
    pub soc_start: f64,
    pub soc_end: f64,
}

/// Why a route cannot be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    #[error(
        "a {kind} of {length_m:.0} m needs {needed_wh:.0} Wh with the trips to and from the depot, more than a charge gives between full and the reserve ({usable_wh:.0} Wh)"
    )]
    ExceedsCharge {
        kind: &'static str,
        length_m: f64,
        needed_wh: f64,
        usable_wh: f64,
    },
    #[error("{robots} robots for {items} pieces of work: use fewer robots")]
    TooManyRobots { robots: u32, items: usize },
}

/// The battery and charging rules of a timeline.
#[derive(Debug, Clone, Copy)]
pub struct Battery {
    pub pack_wh: f64,
    pub start_soc: f64,
    pub reserve_soc: f64,
    pub recharge: Recharge,
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// The timeline of one robot over `work[range]` with the links between them.
#[allow(clippy::too_many_arguments)]
fn timeline(
    robot: u32,
    work: &[Work],
    links: &[Link],
    range: std::ops::Range<usize>,
    depot: (f64, f64),
    costs: &Costs,
    battery: &Battery,
    legs: &mut Vec<Leg>,
) -> Result<(), RouteError> {
    let usable = (1.0 - battery.reserve_soc) * battery.pack_wh;
    let mut soc = battery.start_soc;
    let mut t = 0.0;
    let mut order = 0u32;
    let mut at = depot;
    let mut push = |legs: &mut Vec<Leg>,
                    kind: LegKind,
                    path: Vec<(f64, f64)>,
                    length_m: f64,
                    energy_wh: f64,
                    stop_energy_wh: f64,
                    duration_s: f64,
                    soc: &mut f64,
                    t: &mut f64| {
        let soc_end = if kind == LegKind::Charge {
            1.0
        } else {
            *soc - energy_wh / battery.pack_wh
        };
        legs.push(Leg {
            kind,
            robot,
            order,
            path,
            length_m,
            energy_wh,
            stop_energy_wh,
            start_s: *t,
            end_s: *t + duration_s,
            soc_start: *soc,
            soc_end,
        });
        order += 1;
        *soc = soc_end;
        *t += duration_s;
    };
    let trip = |from: (f64, f64), to: (f64, f64)| {
        let l = dist(from, to);
        (l, costs.transport.energy_wh(l), costs.transport.time_s(l))
    };
    for i in range.clone() {
        let w = &work[i];
        let (kind, work_kind) = match w.kind {
            WorkKind::Swath => ("swath", LegKind::Swath),
            WorkKind::Headland => ("headland pass", LegKind::Headland),
        };
        let work_e = costs.working.energy_wh(w.length_m);
        let work_t = costs.working.time_s(w.length_m);
        let home = trip(w.end(), depot);
        // The link to this work: from the depot (first piece) or from the previous piece.
        let link = if i == range.start {
            let (l, e, d) = trip(at, w.start());
            (LegKind::DepotTrip, l, e, d)
        } else {
            match links[i - 1] {
                Link::Turn(l) => (
                    LegKind::Turn,
                    l,
                    costs.turning.energy_wh(l),
                    costs.turning.time_s(l),
                ),
                Link::Transfer(l) => (
                    LegKind::Transfer,
                    l,
                    costs.transport.energy_wh(l),
                    costs.transport.time_s(l),
                ),
            }
        };
        let needed = link.2 + work_e + home.1;
        if (soc - battery.reserve_soc) * battery.pack_wh < needed {
            // Go and charge first (from where the robot stands), then come straight here.
            let to_depot = trip(at, depot);
            let back = trip(depot, w.start());
            if back.1 + work_e + home.1 > usable {
                return Err(RouteError::ExceedsCharge {
                    kind,
                    length_m: w.length_m,
                    needed_wh: back.1 + work_e + home.1,
                    usable_wh: usable,
                });
            }
            if at != depot {
                push(
                    legs,
                    LegKind::DepotTrip,
                    vec![at, depot],
                    to_depot.0,
                    to_depot.1,
                    0.0,
                    to_depot.2,
                    &mut soc,
                    &mut t,
                );
            }
            let put_back = (1.0 - soc) * battery.pack_wh;
            let duration = match battery.recharge {
                Recharge::Charger { power_w } => put_back / power_w * 3600.0,
                Recharge::Swap { time_s } => time_s,
            };
            push(
                legs,
                LegKind::Charge,
                vec![depot],
                0.0,
                put_back,
                0.0,
                duration,
                &mut soc,
                &mut t,
            );
            push(
                legs,
                LegKind::DepotTrip,
                vec![depot, w.start()],
                back.0,
                back.1,
                0.0,
                back.2,
                &mut soc,
                &mut t,
            );
        } else {
            let path = match link.0 {
                LegKind::DepotTrip => vec![at, w.start()],
                _ => vec![at, w.start()],
            };
            push(
                legs, link.0, path, link.1, link.2, 0.0, link.3, &mut soc, &mut t,
            );
        }
        push(
            legs,
            work_kind,
            w.path.clone(),
            w.length_m,
            work_e,
            costs.working.stop_energy_wh,
            work_t,
            &mut soc,
            &mut t,
        );
        at = w.end();
    }
    let home = trip(at, depot);
    push(
        legs,
        LegKind::DepotTrip,
        vec![at, depot],
        home.0,
        home.1,
        0.0,
        home.2,
        &mut soc,
        &mut t,
    );
    Ok(())
}

/// Cuts the route into `robots` contiguous blocks of about equal work-and-turn time.
pub fn blocks(
    work: &[Work],
    links: &[Link],
    costs: &Costs,
    robots: u32,
) -> Result<Vec<std::ops::Range<usize>>, RouteError> {
    let n = robots as usize;
    if n > work.len() {
        return Err(RouteError::TooManyRobots {
            robots,
            items: work.len(),
        });
    }
    let times: Vec<f64> = (0..work.len())
        .map(|i| {
            let link = match links.get(i) {
                Some(Link::Turn(l)) => costs.turning.time_s(*l),
                Some(Link::Transfer(l)) => costs.transport.time_s(*l),
                None => 0.0,
            };
            costs.working.time_s(work[i].length_m) + link
        })
        .collect();
    let total: f64 = times.iter().sum();
    let mut out = Vec::with_capacity(n);
    let mut start = 0;
    let mut acc = 0.0;
    for (i, t) in times.iter().enumerate() {
        acc += t;
        let k = out.len() + 1;
        let remaining_items = work.len() - (i + 1);
        let remaining_blocks = n - k;
        if k < n && (acc >= total * k as f64 / n as f64 || remaining_items == remaining_blocks) {
            out.push(start..i + 1);
            start = i + 1;
        }
    }
    out.push(start..work.len());
    Ok(out)
}

/// Every robot's timeline.
pub fn fleet_timelines(
    work: &[Work],
    links: &[Link],
    depot: (f64, f64),
    costs: &Costs,
    battery: &Battery,
    robots: u32,
) -> Result<Vec<Leg>, RouteError> {
    let mut legs = Vec::new();
    for (r, range) in blocks(work, links, costs, robots)?.into_iter().enumerate() {
        timeline(
            r as u32, work, links, range, depot, costs, battery, &mut legs,
        )?;
    }
    Ok(legs)
}

/// The time until the last robot is back [s].
pub fn makespan_s(legs: &[Leg]) -> f64 {
    legs.iter().map(|l| l.end_s).fold(0.0, f64::max)
}

/// The smallest fleet that finishes within the deadline, or `None` up to its `max_robots`.
pub fn fleet_size(
    fleet: Fleet,
    mut attempt: impl FnMut(u32) -> Result<Vec<Leg>, RouteError>,
) -> Result<(u32, Vec<Leg>, Option<bool>), RouteError> {
    match fleet {
        Fleet::Fixed(n) => Ok((n, attempt(n)?, None)),
        Fleet::Deadline(d) => {
            let limit_s = d.days * d.working_hours_per_day * 3600.0;
            let mut last = None;
            for n in 1..=d.max_robots {
                match attempt(n) {
                    Ok(legs) => {
                        if makespan_s(&legs) <= limit_s {
                            return Ok((n, legs, Some(true)));
                        }
                        last = Some((n, legs));
                    }
                    Err(RouteError::TooManyRobots { .. }) if last.is_some() => break,
                    Err(e) => return Err(e),
                }
            }
            let (n, legs) = last.expect("at least one robot was tried");
            Ok((n, legs, Some(false)))
        }
    }
}
