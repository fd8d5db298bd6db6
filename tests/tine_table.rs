//! MODEL §8.5: per-tine Söhne forces, to 0.1 %.

use tilth::sim::tine::{TineSoil, draft_force};

fn soil(sandy: bool) -> TineSoil {
    let (c, gamma, phi) = if sandy {
        (3300.0, 15196.0, 33.7f64)
    } else {
        (6100.0, 16324.0, 26.6f64)
    };
    TineSoil {
        cohesion_pa: c,
        density_kg_m3: gamma / 9.81,
        friction_angle_rad: phi.to_radians(),
        tine_friction: 0.35,
    }
}

fn close(got: f64, want: f64) -> bool {
    (got - want).abs() / want.abs() < 1e-3
}

#[test]
fn sohne_reference_values() {
    // δ = arcsin(tan 25°) as the reference computes it (MODEL §3.4).
    let delta = 25f64.to_radians().tan().asin();
    assert!((delta - 0.485112).abs() < 1e-6);
    let rows = [
        (true, 0.05, 1.111, 10.716, 9.963),
        (true, 0.10, 2.222, 27.515, 25.582),
        (true, 0.15, 2.778, 48.842, 45.411),
        (false, 0.05, 1.111, 13.755, 12.789),
        (false, 0.10, 2.222, 33.624, 31.261),
        (false, 0.15, 2.778, 57.911, 53.843),
    ];
    for (sandy, t, v, fx, fz) in rows {
        let f = draft_force(t, v, delta, 0.02, 0.25, &soil(sandy), 9.81);
        assert!(
            close(f.x, fx) && close(f.z, fz),
            "sandy={sandy} t={t}: {f:?} vs {fx}/{fz}"
        );
    }
    // With δ = 25° exactly (the corrected angle, D5).
    let d25 = 25f64.to_radians();
    let s = draft_force(0.10, 2.222, d25, 0.02, 0.25, &soil(true), 9.81);
    let c = draft_force(0.10, 2.222, d25, 0.02, 0.25, &soil(false), 9.81);
    assert!(close(s.x, 25.013) && close(s.z, 25.641), "{s:?}");
    assert!(close(c.x, 30.896) && close(c.z, 31.671), "{c:?}");
}

#[test]
fn out_of_the_soil_no_force_and_force_grows_with_depth_and_speed() {
    let delta = 0.485112;
    assert_eq!(
        draft_force(-0.001, 2.0, delta, 0.02, 0.25, &soil(true), 9.81).x,
        0.0
    );
    let a = draft_force(0.05, 1.0, delta, 0.02, 0.25, &soil(true), 9.81);
    let b = draft_force(0.10, 1.0, delta, 0.02, 0.25, &soil(true), 9.81);
    let c = draft_force(0.10, 3.0, delta, 0.02, 0.25, &soil(true), 9.81);
    assert!(b.x > a.x && c.x > b.x);
}
