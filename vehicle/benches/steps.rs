//! Vehicle-only throughput: Newmark steps per second (half-car, full car)
//! and a four-speed plateau sweep (15/30/45/60 km/h) of the Volvo FL6.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use vehicle::ContactLaw;
use vehicle::sim::{Stepper, simulate};

// The integration tests' vehicle files, road and sweep pass.
#[path = "../tests/ride/common.rs"]
mod common;
use common::{load, plateau_road, sweep_input};

const STEPS: usize = 10_000;

fn bench_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("stepper");
    g.throughput(Throughput::Elements(STEPS as u64));
    for (label, file) in [
        ("half-car", "volvo-fl6.toml"),
        ("full-car", "passenger-car.toml"),
    ] {
        let v = load(file);
        let nw = v.wheels().len();
        for contact in [ContactLaw::Linear, ContactLaw::Unilateral] {
            g.bench_function(format!("{label}/{contact:?}"), |b| {
                b.iter(|| {
                    let mut st = Stepper::new(&v, contact, 0.5e-3).unwrap();
                    let mut road = vec![0.0; nw];
                    for i in 0..STEPS {
                        // A 10 Hz, 3 cm road wave: enough to lift wheels under the unilateral law.
                        let z = 0.03 * (i as f64 * 0.5e-3 * 62.83).sin();
                        road.iter_mut().for_each(|r| *r = z);
                        black_box(st.step(&road));
                    }
                })
            });
        }
    }
    g.finish();
}

fn bench_sweep(c: &mut Criterion) {
    let v = load("volvo-fl6.toml");
    let road = plateau_road(10.0);
    c.bench_function("sweep/volvo-plateau-15-30-45-60-kmh", |b| {
        b.iter(|| {
            for kmh in [15.0, 30.0, 45.0, 60.0] {
                let input = sweep_input(kmh / 3.6);
                black_box(simulate(&v, &road, &input).unwrap());
            }
        })
    });
}

criterion_group!(benches, bench_steps, bench_sweep);
criterion_main!(benches);
