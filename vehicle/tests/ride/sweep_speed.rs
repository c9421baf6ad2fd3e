//! The four-speed plateau sweep of the Volvo FL6 must take well under a second
//! (release builds; a debug build only reports the time).

use crate::common::{kmh, load, plateau_road};
use vehicle::ContactLaw;
use vehicle::road::TyreContact;
use vehicle::sim::{PassInput, simulate};

#[test]
fn four_speed_sweep_is_fast() {
    let v = load("volvo-fl6.toml");
    let road = plateau_road(10.0);
    let t0 = std::time::Instant::now();
    let mut peaks = Vec::new();
    for speed in [15.0, 30.0, 45.0, 60.0] {
        let s = kmh(speed);
        let input = PassInput {
            speed_m_s: s,
            lane_offset_m: 0.0,
            start_y_m: 0.0,
            duration_s: (10.0 + 1.9 + 1.49) / s + 3.0,
            dt_s: 0.5e-3,
            contact: ContactLaw::Unilateral,
            tyre: TyreContact::Point,
        };
        let r = simulate(&v, &road, &input).unwrap();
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
