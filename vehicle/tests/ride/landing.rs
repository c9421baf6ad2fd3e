//! Unilateral contact: free flight after the road drops away, landing, and
//! settling at the static equilibrium of the lowered road.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use vehicle::sim::Stepper;
use vehicle::{ContactLaw, G_M_S2};

#[test]
fn quarter_car_drop_free_flight_landing_and_settling() {
    let v = common::load("quarter-car.toml");
    let dt = 0.25e-3;
    let mut st = Stepper::new(&v, ContactLaw::Unilateral, dt).unwrap();
    let nw = v.wheels().len();
    let drop = -0.05; // road falls 5 cm at t = 0+
    let road = vec![drop; nw];
    // Flight: the road is gone, so the wheel (deviation z) obeys
    // mu z'' + cs z' + ks z = -P_s with P_s = (ms + mu) g its lost static
    // load, the body being ~7 times heavier and nearly still over 2 ms (its
    // acceleration stays below 1% of the wheel's). Step response of that
    // damped oscillator, parameters of quarter-car.toml typed in again:
    let (ms, mu, ks, cs) = (2573.9f64, 400.0f64, 0.32e6f64, 10050.0f64);
    let p_s = (ms + mu) * G_M_S2;
    let w = (ks / mu).sqrt();
    let zeta = cs / (2.0 * (ks * mu).sqrt());
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let flight = |tau: f64| {
        -(p_s / ks)
            * (1.0
                - (-zeta * w * tau).exp()
                    * ((wd * tau).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * tau).sin()))
    };
    // The stepper samples the road at step ends only, so the drop happens
    // during the first step; take it at the step's midpoint, t0 = dt/2.
    // After 8 steps (2 ms) the suspension force has changed by ~0.2%.
    let n = 8;
    for _ in 0..n {
        st.step(&road);
    }
    let t = n as f64 * dt - 0.5 * dt;
    let zu = st.displacement()[1];
    let free = flight(t);
    println!("z_u after {n} steps: {zu:e} m, free flight {free:e} m");
    assert!(st.in_contact().iter().all(|&c| !c));
    assert!((zu - free).abs() < 0.01 * free.abs());
    // Run on: the wheel lands, may bounce, and the vehicle settles on the lowered road.
    let mut landed_at = None;
    for i in n..(20.0 / dt) as usize {
        let f = st.step(&road);
        assert!(f.iter().all(|&p| p >= 0.0));
        if landed_at.is_none() && st.in_contact().iter().any(|&c| c) {
            landed_at = Some(i as f64 * dt);
        }
    }
    println!("landed at {:?} s", landed_at);
    let landed = landed_at.unwrap();
    // Falling 5 cm at about g-ish accelerations takes tens of milliseconds.
    assert!(landed > 0.01 && landed < 0.2, "landed at {landed}");
    let x = st.displacement();
    assert!(
        (x[0] - drop).abs() < 1e-6 && (x[1] - drop).abs() < 1e-6,
        "{x}"
    );
    let total: f64 = st.forces_n().iter().sum();
    assert!((total - v.total_mass_kg() * G_M_S2).abs() < 1e-3);
    assert_eq!(st.inconsistent_steps(), 0);
}
