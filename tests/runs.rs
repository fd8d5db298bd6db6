//! Whole runs of the model: equilibrium, energy conservation, determinism and the study's
//! qualitative outcomes.

use serde_json::json;
use tilth::sim::control::CycleReference;
use tilth::sim::engine::{self, ix};
use tilth::sim::kinematics::Rotation;
use tilth::sim::model::{G, Model};
use tilth::sim::outcome::ChannelSet;
use tilth::sim::presets::{RobotPreset, SoilPreset};
use tilth::sim::terrain::Terrain;
use tilth::sim::validate::ValidScenario;
use tilth::sim::{FailureReason, Outcome, Unobserved, simulate, spec};

fn scenario(robot: &str, soil: &str, set_depth_m: f64, speed_kmh: f64) -> ValidScenario {
    spec::resolve(&json!({
        "robot": robot,
        "soil": soil,
        "implement": {"set_depth_m": set_depth_m},
        "cycle": {"speed_kmh": speed_kmh},
    }))
    .unwrap()
}

fn run(robot: &str, soil: &str, set_depth_m: f64, speed_kmh: f64) -> Outcome {
    simulate(
        &scenario(robot, soil, set_depth_m, speed_kmh),
        &mut Unobserved,
    )
    .unwrap()
}

/// After the settling phase robot and harrow stand still on the soil. The loads must then be
/// those of the statically determinate system worked out by hand: the harrow rests on its
/// wheel and the hook (lever 1.3 of 1.5 m), the robot on its two axles and carries the hook load.
#[test]
fn settled_loads_balance_the_weights_and_the_moments() {
    for robot in ["rwd2", "awd"] {
        let s = scenario(robot, "clayey_loam", 0.074, 8.0);
        let m = Model::new(&s);
        let mut y = engine::initial_state(&m);
        let front_x = m.initial_exit_index(m.front_wheel.x);
        let mut terrain = Terrain::new(
            m.grid_points,
            m.grid_resolution,
            m.virgin,
            m.multipass,
            front_x,
            front_x,
        );
        let mut cycle = CycleReference::default();
        let steps = (4.9 / m.h) as u64;
        let mut last = None;
        for k in 0..=steps {
            let t = k as f64 * m.h;
            let d = engine::discrete_step(&m, t, &y, &mut terrain, &mut cycle).unwrap();
            if k == steps {
                last = Some(d);
                break;
            }
            y = engine::ode3(&m, t, &y, &d.held);
        }
        let d = last.unwrap();
        assert!(
            y[ix::VX].abs() < 1e-3 && y[ix::VZ].abs() < 1e-4,
            "still moving: {} {}",
            y[ix::VX],
            y[ix::VZ]
        );

        let robot_w = s.robot.mass_kg * G;
        let harrow_w = s.implement.mass_kg * G;
        let tines_z: f64 = d.tine_fz.iter().sum();
        let total = d.front.vertical() + d.rear.vertical() + d.harrow.vertical() + tines_z;
        assert!(
            (total - robot_w - harrow_w).abs() < 1e-3 * (robot_w + harrow_w),
            "{robot}: {total} vs {}",
            robot_w + harrow_w
        );

        // By hand, with the lever arms of the settled pose (robot pitch ≈ −1°, so the arms
        // differ from the drawing by a few mm): the harrow is a beam on its wheel and the hook,
        // the robot a beam on its two axles loaded by its weight and the hook.
        let rot = Rotation::new(y[ix::PITCH]);
        let rot_t = Rotation::new(y[ix::HARROW_PITCH]);
        let hook = rot.apply(m.hook);
        let harrow_cog_x = rot_t.apply(m.harrow_cog).x;
        let harrow_wheel_x = rot_t.apply(m.harrow_wheel).x;
        let wheel_load = harrow_w * harrow_cog_x / harrow_wheel_x;
        let hook_load = harrow_w - wheel_load;
        assert!(
            (d.harrow.vertical() - wheel_load).abs() < 2e-3 * wheel_load,
            "{robot}: harrow wheel {} vs {wheel_load}",
            d.harrow.vertical()
        );
        assert!(
            (d.hook_z - hook_load).abs() < 1e-2 * hook_load,
            "{robot}: hook {} vs {hook_load}",
            d.hook_z
        );
        let x_front = rot.apply(m.front_wheel).x;
        let x_rear = rot.apply(m.rear_wheel).x;
        // F_f + F_r = W + H and F_f·x_f + F_r·x_r − H·x_hook... about the CoG: Σ x·F = 0.
        let front = ((robot_w + hook_load) * -x_rear + hook_load * hook.x) / (x_front - x_rear);
        let rear = robot_w + hook_load - front;
        assert!(
            (d.front.vertical() - front).abs() < 2e-3 * front,
            "{robot}: front {} vs {front}",
            d.front.vertical()
        );
        assert!(
            (d.rear.vertical() - rear).abs() < 2e-3 * rear,
            "{robot}: rear {} vs {rear}",
            d.rear.vertical()
        );
        // No pitch moment is left: both bodies are at rest in pitch.
        assert!(
            d.held.alpha.abs() * m.pitch_inertia < 1.0,
            "{robot}: robot pitch moment {}",
            d.held.alpha * m.pitch_inertia
        );
        assert!(
            d.held.alpha_harrow.abs() * m.harrow_inertia < 1.0,
            "{robot}: harrow pitch moment {}",
            d.held.alpha_harrow * m.harrow_inertia
        );
    }
}

/// MODEL §11.4: battery energy = losses + change of mechanical energy, for every preset robot
/// on both soils.
#[test]
fn energy_balance_closes_for_every_robot_and_soil() {
    for robot in RobotPreset::ALL.iter().map(|r| r.name()) {
        for soil in SoilPreset::ALL.iter().map(|s| s.name()) {
            // The FWD robots cannot pull the 7.4 cm set depth: a shallower one for them.
            let depth = if robot.starts_with("fwd") {
                0.02
            } else {
                0.074
            };
            let o = run(robot, soil, depth, 8.0);
            let Some(c) = o.main_cycle else {
                // FWD1 cannot move on clayey loam: no energy metrics.
                assert_eq!((robot, soil), ("fwd1", "clayey_loam"), "{:?}", o.failure);
                continue;
            };
            let r = c.energy_balance_residual;
            assert!(r.abs() < 1e-3, "{robot} on {soil}: residual {r}");
            let total = c.losses.total_wh() + c.mechanical_energy_change_wh;
            assert!(
                (total - c.battery_energy_wh).abs() <= 1e-3 * c.battery_energy_wh,
                "{robot} on {soil}: losses + ΔE_mech {total} Wh vs battery {} Wh",
                c.battery_energy_wh
            );
            // Per km is per main-cycle distance, and the consumption is the battery energy per km.
            let l = c.losses_per_km;
            assert!(
                (l.total_wh_per_km() - 1000.0 * c.losses.total_wh() / c.distance_m).abs() < 1e-9
            );
            assert!(
                (c.energy_consumption_wh_per_km - 1000.0 * c.battery_energy_wh / c.distance_m)
                    .abs()
                    < 1e-9
            );
            for (name, v) in l.items() {
                if name != "harrow_tires" && name != "brakes" {
                    assert!(v > 0.0, "{robot} on {soil}: {name} = {v}");
                }
            }
        }
    }
}

#[test]
fn the_same_scenario_gives_the_same_numbers() {
    let r = tilth::sim::request::SimulateRequest::from_json(&json!({
        "scenario": {"robot": "rwd1", "soil": "sandy_loam", "implement": {"set_depth_m": 0.1}, "cycle": {"speed_kmh": 6}},
        "p_gain": 10,
    }))
    .and_then(|r| r.validate())
    .unwrap();
    let a = tilth::sim::request::execute(&r, &mut Unobserved).unwrap();
    let b = tilth::sim::request::execute(&r, &mut Unobserved).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert!(a.outcome.series.as_ref().is_some_and(|s| s.len() > 1000));
}

#[test]
fn fwd1_cannot_move_on_clayey_loam() {
    for depth in [0.03, 0.074] {
        let o = run("fwd1", "clayey_loam", depth, 8.0);
        assert!(!o.success);
        assert_eq!(
            o.failure_reason(),
            Some(FailureReason::DidNotMove),
            "set depth {depth}: {:?}",
            o.failure
        );
        assert!(
            o.main_cycle.is_none(),
            "a failed run reports no energy metrics"
        );
    }
}

#[test]
fn awd_does_the_heaviest_job_on_clayey_loam() {
    let o = run("awd", "clayey_loam", 0.114, 10.0);
    assert!(o.success, "{:?}", o.failure);
    // Actual depth ≈ 15 cm (the study's deepest case) and a plausible consumption.
    let c = o.constant_speed.unwrap();
    assert!((0.14..0.16).contains(&c.tine_depth_m), "{}", c.tine_depth_m);
    assert!(c.hook_draft_force_n > 0.0 && c.tine_draft_force_n > 0.0);
    // Two rows; the mean depth is their mean, the totals their sums.
    assert_eq!(c.tine_rows.len(), 2);
    let rows = &c.tine_rows;
    assert_eq!(c.tine_depth_m, (rows[0].depth_m + rows[1].depth_m) / 2.0);
    assert_eq!(
        c.tine_draft_force_n,
        rows[0].draft_force_n + rows[1].draft_force_n
    );
}

#[test]
fn lighter_rear_axle_slips_more_on_sandy_loam() {
    // RWD1 has 60 % of its weight on the driven rear axle, RWD2 70 %.
    let rwd1 = run("rwd1", "sandy_loam", 0.114, 10.0)
        .constant_speed
        .unwrap();
    let rwd2 = run("rwd2", "sandy_loam", 0.114, 10.0)
        .constant_speed
        .unwrap();
    assert!(
        rwd1.rear_axle_slip > rwd2.rear_axle_slip,
        "rwd1 {} vs rwd2 {}",
        rwd1.rear_axle_slip,
        rwd2.rear_axle_slip
    );
}

#[test]
fn cancellation_stops_a_run() {
    let s = scenario("awd", "sandy_loam", 0.074, 8.0);
    let mut calls = 0;
    let mut observer = |p: tilth::sim::Progress| {
        calls += 1;
        assert!(p.expected_s > 60.0);
        if p.simulated_s >= 2.0 {
            tilth::sim::Flow::Cancel
        } else {
            tilth::sim::Flow::Continue
        }
    };
    assert_eq!(
        simulate(&s, &mut observer),
        Err(tilth::sim::SimError::Cancelled)
    );
    assert_eq!(calls, 9, "reports every 0.25 simulated s");
}

/// A run resumed from a settled state gives the numbers of a fresh run, for any gain when the
/// settling commanded nothing.
#[test]
fn resuming_a_settled_state_changes_nothing() {
    use tilth::sim::run::{Settled, run_model, run_settled};
    let s = scenario("rwd1", "clayey_loam", 0.074, 6.0);
    let mut m = Model::new(&s);
    let settled = Settled::new(&m, &ChannelSet::all(), &mut Unobserved)
        .unwrap()
        .expect("settles");
    for gain in [3.0, 20.0] {
        m.p_gain = gain;
        assert!(
            settled.fits(&m),
            "the settling commanded nothing, so it fits every gain"
        );
        let fresh = run_model(&m, &mut Unobserved).unwrap();
        let resumed = run_settled(&m, settled.clone(), &mut Unobserved).unwrap();
        assert_eq!(
            serde_json::to_string(&fresh).unwrap(),
            serde_json::to_string(&resumed).unwrap(),
            "gain {gain}"
        );
    }
}

/// The implement in transport (`mode: "raised"`): no tine forces, so no tine work and a tine
/// depth of 0, and the energy balance still closes. Two independent checks of the number:
/// pulling the tines costs at least their own work (so the working run uses at least its
/// tine Wh/km more), and raising them is the limit of ever narrower tines (Söhne's forces scale
/// with the tine width: 1 µm tines are 20 000 times weaker than the harrow's 2 cm ones).
#[test]
fn a_raised_implement_has_no_tine_forces_and_is_the_limit_of_vanishing_tines() {
    let with = |implement: serde_json::Value| {
        let s = spec::resolve(&json!({
            "robot": "rwd2", "soil": "sandy_loam", "implement": implement,
            "cycle": {"speed_kmh": 6, "distance_m": 30},
        }))
        .unwrap();
        let o = simulate(&s, &mut Unobserved).unwrap();
        assert!(o.success, "{implement}: {:?}", o.failure);
        o
    };
    let working = with(json!({"set_depth_m": 0.074}));
    let raised = with(json!({"set_depth_m": 0.074, "mode": "raised"}));
    let narrow = with(json!({"set_depth_m": 0.074, "tine_width_m": 1e-6}));
    let (w, r, n) = (
        working.main_cycle.unwrap(),
        raised.main_cycle.unwrap(),
        narrow.main_cycle.unwrap(),
    );
    assert_eq!(r.losses.tines_wh, 0.0);
    let cs = raised.constant_speed.as_ref().unwrap();
    assert_eq!((cs.tine_depth_m, cs.tine_draft_force_n), (0.0, 0.0));
    assert!(
        cs.tine_rows.iter().all(|t| t.depth_m == 0.0),
        "{:?}",
        cs.tine_rows
    );
    assert!(
        r.energy_balance_residual.abs() < 1e-3,
        "{}",
        r.energy_balance_residual
    );
    assert!(w.losses.tines_wh > 0.0);
    let saved = w.energy_consumption_wh_per_km - r.energy_consumption_wh_per_km;
    assert!(
        saved >= w.losses_per_km.tines_wh_per_km,
        "raising saves {saved} Wh/km, the tines' own work is {} Wh/km",
        w.losses_per_km.tines_wh_per_km
    );
    let gap = (n.energy_consumption_wh_per_km - r.energy_consumption_wh_per_km).abs()
        / r.energy_consumption_wh_per_km;
    assert!(gap < 5e-4, "1 µm tines vs raised: {gap:e}");
}
