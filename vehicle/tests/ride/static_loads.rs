//! Static loads: closed-form axle shares, total weight, and a flat-road run
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
//! that must stay at the static loads.

use crate::common::load;
use vehicle::road::{Road, TyreContact};
use vehicle::sim::{PassInput, simulate};
use vehicle::{ContactLaw, G_M_S2};

#[test]
fn volvo_static_shares_match_statics() {
    let v = load("volvo-fl6.toml");
    let (ms, mu1, mu2, l1, l2) = (9000.0, 400.0, 600.0, 3.72, 1.49);
    let l = l1 + l2;
    let p1 = (ms * l2 / l + mu1) * G_M_S2;
    let p2 = (ms * l1 / l + mu2) * G_M_S2;
    let s = v.static_axle_loads_n();
    println!("static axle loads {s:?} vs {p1} {p2}");
    assert!((s[0] - p1).abs() < 1e-9 * p1);
    assert!((s[1] - p2).abs() < 1e-9 * p2);
    // physics.md: static front share 29.2 kN.
    assert!((s[0] - 29.2e3).abs() < 0.1e3);
    // Each axle load shared equally by its two wheels.
    let w = v.static_wheel_loads_n();
    assert!((w[0] - w[1]).abs() < 1e-9 * w[0] && (w[0] + w[1] - s[0]).abs() < 1e-9 * s[0]);
}

#[test]
fn flat_road_keeps_static_loads_for_all_models() {
    for file in ["quarter-car.toml", "volvo-fl6.toml", "passenger-car.toml"] {
        let v = load(file);
        let weight = v.total_mass_kg() * G_M_S2;
        let statics = v.static_axle_loads_n();
        let sum: f64 = statics.iter().sum();
        assert!(
            (sum - weight).abs() <= 1e-9 * weight,
            "{file}: {sum} vs {weight}"
        );
        for contact in [ContactLaw::Linear, ContactLaw::Unilateral] {
            let r = simulate(
                &v,
                &Road::flat(),
                &PassInput {
                    speed_m_s: 10.0,
                    lane_offset_m: 0.3,
                    start_y_m: 0.0,
                    duration_s: 2.0,
                    dt_s: 1e-3,
                    contact,
                    tyre: TyreContact::Footprint { length_m: 0.25 },
                },
            )
            .unwrap();
            for (a, s) in r.axles.iter().zip(&statics) {
                for &p in &a.load_n {
                    assert!((p - s).abs() <= 1e-9 * s, "{file} {}: {p} vs {s}", a.name);
                }
                assert_eq!(a.lift_off.events, 0);
            }
            for i in 0..r.time_s.len() {
                let total: f64 = r.axles.iter().map(|a| a.load_n[i]).sum();
                assert!((total - weight).abs() <= 1e-9 * weight);
            }
        }
    }
}
