//! Lift-off over the validation plateau at 30 km/h (physics.md section 3).
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use crate::common::{kmh, load, pass_input, plateau_road};
use vehicle::ContactLaw;
use vehicle::road::TyreContact;
use vehicle::sim::{PassInput, simulate};

fn input(contact: ContactLaw) -> PassInput {
    pass_input(kmh(30.0), 0.0, 4.0, contact, TyreContact::Point)
}

#[test]
fn linear_contact_goes_negative_with_paper_magnitudes() {
    let v = load("volvo-fl6.toml");
    let r = simulate(&v, &plateau_road(10.0), &input(ContactLaw::Linear)).unwrap();
    let f = &r.axles[0];
    println!(
        "linear front: min {:.1} kN, max {:.1} kN, negative for {:.3} s in {} events, dominant {:.2} Hz",
        f.min_n / 1e3,
        f.peak_n / 1e3,
        f.lift_off.negative_load_s,
        f.lift_off.events,
        f.dominant_freq_hz
    );
    assert!((-30e3..=-10e3).contains(&f.min_n), "min {}", f.min_n);
    assert!((55e3..=85e3).contains(&f.peak_n), "max {}", f.peak_n);
    assert!(f.lift_off.negative_load_s > 0.0 && f.lift_off.events > 0);
}

#[test]
fn unilateral_contact_lifts_front_wheels_and_never_pulls() {
    let v = load("volvo-fl6.toml");
    let r = simulate(&v, &plateau_road(10.0), &input(ContactLaw::Unilateral)).unwrap();
    assert_eq!(r.inconsistent_steps, 0);
    let f = &r.axles[0];
    println!(
        "unilateral front: min {:.1} kN, max {:.1} kN, airborne {:.3} s in {} events; rear min {:.1} kN",
        f.min_n / 1e3,
        f.peak_n / 1e3,
        f.lift_off.airborne_s,
        f.lift_off.events,
        r.axles[1].min_n / 1e3
    );
    assert!(f.lift_off.events > 0 && f.lift_off.airborne_s > 0.0);
    for w in &r.wheels {
        assert!(w.load_n.iter().all(|&p| p >= 0.0));
    }
    for a in &r.axles {
        assert!(a.load_n.iter().all(|&p| p >= 0.0));
    }
    // Before the first lift-off the two laws give the same history.
    let lin = simulate(&v, &plateau_road(10.0), &input(ContactLaw::Linear)).unwrap();
    let first_neg = lin.axles[0].load_n.iter().position(|&p| p < 0.0).unwrap();
    for i in 0..first_neg {
        let (a, b) = (lin.axles[0].load_n[i], f.load_n[i]);
        assert!(
            (a - b).abs() < 1e-6 * a.abs().max(1.0),
            "step {i}: {a} vs {b}"
        );
    }
}
