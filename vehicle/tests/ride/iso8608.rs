//! ISO 8608 roughness: PSD level, reproducibility, track independence.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use std::path::Path;

use vehicle::Side;
use vehicle::road::{IsoClass, Road, RoadSpec, RoughnessSpec, iso_psd_m3};
use vehicle::signal::welch_psd;

fn spec(seed: u64, length_m: f64, same: bool) -> RoadSpec {
    RoadSpec {
        obstacles: vec![],
        roughness: Some(RoughnessSpec {
            class: Some(IsoClass::C),
            gd_n0_m3: None,
            seed,
            length_m,
            n_min_cycles_m: 0.011,
            n_max_cycles_m: 2.83,
            same_seed_both_tracks: same,
        }),
    }
}

fn sample(road: &Road, side: Side, ds: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| road.height_m(i as f64 * ds, 0.0, side))
        .collect()
}

#[test]
fn class_values_follow_geometric_mean_convention() {
    assert_eq!(IsoClass::A.gd_n0_m3(), 16e-6);
    assert!((IsoClass::C.gd_n0_m3() - 256e-6).abs() < 1e-18);
    assert!((IsoClass::E.gd_n0_m3() - 4096e-6).abs() < 1e-18);
    assert!((IsoClass::H.gd_n0_m3() - 16e-6 * 4f64.powi(7)).abs() < 1e-15);
}

#[test]
fn class_c_welch_psd_within_25_percent_of_iso() {
    let l = 8192.0;
    let road = Road::build(&spec(7, l, false), Path::new(".")).unwrap();
    let ds = 0.05;
    let n = (l / ds) as usize;
    let z = sample(&road, Side::Left, ds, n);
    let (f, p) = welch_psd(&z, ds, 8192); // 409.6 m segments
    let gd = IsoClass::C.gd_n0_m3();
    // One-third-octave bands from 0.05 to 2 cycles/m.
    let mut lo = 0.05f64;
    let mut worst = 0.0f64;
    while lo < 2.0 {
        let hi = (lo * 2f64.powf(1.0 / 3.0)).min(2.0);
        let bins: Vec<usize> = (0..f.len()).filter(|&k| f[k] >= lo && f[k] < hi).collect();
        let meas: f64 = bins.iter().map(|&k| p[k]).sum::<f64>() / bins.len() as f64;
        let iso: f64 = bins.iter().map(|&k| iso_psd_m3(gd, f[k])).sum::<f64>() / bins.len() as f64;
        let err = meas / iso - 1.0;
        println!(
            "band {lo:.3}-{hi:.3} cycles/m: {} bins, measured/ISO - 1 = {err:+.3}",
            bins.len()
        );
        worst = worst.max(err.abs());
        assert!(err.abs() < 0.25, "band {lo}-{hi}: {err}");
        lo = hi;
    }
    println!("worst band error {worst:.3}");
}

#[test]
fn same_seed_same_profile_bit_for_bit_and_seeds_differ() {
    let a = Road::build(&spec(42, 512.0, false), Path::new(".")).unwrap();
    let b = Road::build(&spec(42, 512.0, false), Path::new(".")).unwrap();
    let c = Road::build(&spec(43, 512.0, false), Path::new(".")).unwrap();
    let ta = a.roughness_track(Side::Left).unwrap().samples_m();
    let tb = b.roughness_track(Side::Left).unwrap().samples_m();
    let tc = c.roughness_track(Side::Left).unwrap().samples_m();
    assert!(ta.iter().zip(tb).all(|(x, y)| x.to_bits() == y.to_bits()));
    let diff = ta.iter().zip(tc).filter(|(x, y)| x != y).count();
    assert!(diff > ta.len() * 9 / 10);
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn left_and_right_tracks_independent_unless_requested() {
    let l = 4096.0;
    let ind = Road::build(&spec(5, l, false), Path::new(".")).unwrap();
    let n = (l / 0.1) as usize;
    // Correlation of the slopes (the heights are dominated by a few long waves).
    let slope = |z: Vec<f64>| z.windows(2).map(|w| w[1] - w[0]).collect::<Vec<f64>>();
    let left = slope(sample(&ind, Side::Left, 0.1, n));
    let right = slope(sample(&ind, Side::Right, 0.1, n));
    let r = correlation(&left, &right);
    println!("left/right slope correlation, independent tracks: {r:.4}");
    assert!(r.abs() < 0.05);
    let same = Road::build(&spec(5, l, true), Path::new(".")).unwrap();
    let ls = sample(&same, Side::Left, 0.1, 1000);
    let rs = sample(&same, Side::Right, 0.1, 1000);
    assert_eq!(ls, rs);
    // The left track does not depend on the flag.
    assert_eq!(ls, sample(&ind, Side::Left, 0.1, 1000));
}
