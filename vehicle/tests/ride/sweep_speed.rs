//! The four-speed plateau sweep of the Volvo FL6 must take well under a second
//! (release builds; a debug build only reports the time).

use crate::common::{kmh, load, plateau_road, sweep_input};
use vehicle::sim::simulate;

#[test]
fn four_speed_sweep_is_fast() {
    let v = load("volvo-fl6.toml");
    let road = plateau_road(10.0);
    let t0 = std::time::Instant::now();
    let mut peaks = Vec::new();
    for speed in [15.0, 30.0, 45.0, 60.0] {
        let r = simulate(&v, &road, &sweep_input(kmh(speed))).unwrap();
        peaks.push((
            speed,
            r.axles[0].peak_n,
            r.axles[0].dominant_freq_hz,
            r.axles[0].lift_off.airborne_s,
        ));
    }
    let el = t0.elapsed().as_secs_f64();
    for (s, p, f, a) in &peaks {
        println!(
            "{s} km/h: front peak {:.1} kN, dominant {f:.2} Hz, airborne {a:.3} s",
            p / 1e3
        );
    }
    println!("four-speed sweep: {el:.3} s");
    if !cfg!(debug_assertions) {
        assert!(el < 1.0, "sweep took {el} s");
    }
}
