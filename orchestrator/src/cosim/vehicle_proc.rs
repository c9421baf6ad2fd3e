//! `roadvib vehicle run`: one vehicle of one pass as its own process.
//!
//! It steps its ride model window by window, sends the wheel loads at each
//! window's start and end to the soil, and (two-way coupling) adds the
//! surface displacement the soil returns under each wheel to the road height
//! in the next window. At the end it writes its axle loads.

use crate::cli::CliError;
use crate::cosim::driver::VehicleDriver;
use crate::cosim::parent_alive;
use crate::passes::{duration_of, pass_input};
use crate::scenario::{Coupling, Scenario};
use protocol::transport::{RunConfig, VehicleEndpoint, VehicleOptions};
use protocol::wire::{MAX_WHEELS, WheelForce};
use serde_json::json;
use std::path::Path;
use std::time::Duration;

/// Runs vehicle `vehicle` (index in the pass) of pass `pass` (index) of
/// `scenario` against the soil of run `token` as vehicle id `id`; writes
/// `out/<pass>/axle_loads.<vehicle name>.csv` and `vehicle.<name>.json`.
pub fn run(
    scenario: &Path,
    token: &str,
    pass: usize,
    vehicle: usize,
    id: u32,
    out: &Path,
) -> Result<(), CliError> {
    let scn = Scenario::load(scenario)?;
    let p = scn.file.passes.get(pass).ok_or_else(|| {
        CliError::Usage(format!(
            "vehicle run: --pass {pass}: the scenario has {} passes",
            scn.file.passes.len()
        ))
    })?;
    let pv = p.vehicles.get(vehicle).ok_or_else(|| {
        CliError::Usage(format!(
            "vehicle run: --vehicle {vehicle}: pass {:?} has {} vehicles",
            p.name,
            p.vehicles.len()
        ))
    })?;
    let model = scn.vehicle(pv);
    let name = scn.vehicle_name(pv);
    let input = pass_input(&scn, p, pv);
    let fail = |what: &str, e: &dyn std::fmt::Display| {
        CliError::Failed(format!("vehicle {name} (pass {}): {what}: {e}", p.name))
    };
    let road = scn.road_of(p);
    let mut driver = VehicleDriver::new(model, road, &input).map_err(|e| fail("model", &e))?;
    let n_wheels = driver.wheel_count();
    if n_wheels > MAX_WHEELS {
        return Err(CliError::Usage(format!(
            "vehicle {name}: {n_wheels} wheels, at most {MAX_WHEELS}"
        )));
    }
    let run = RunConfig::new(token)
        .map_err(|e| CliError::Usage(format!("vehicle run: --run {token}: {e}")))?;
    let options = VehicleOptions {
        connect_timeout: Duration::from_secs(10),
        // A window of a large model takes long; a dead soil is still seen
        // within the liveness interval.
        reply_timeout: Duration::from_secs(600),
        ..VehicleOptions::default()
    };
    let mut ep = VehicleEndpoint::connect(&run, id, options).map_err(|e| fail("connect", &e))?;
    ep.attach(pass as u32, n_wheels as u32)
        .map_err(|e| fail("attach", &e))?;

    let dt = scn.file.simulation.window_s;
    let steps = (duration_of(&scn, p) / dt).round() as usize;
    let sim_spec = &scn.file.simulation;
    let statics = driver.static_loads_n().to_vec();
    let force = |d: &VehicleDriver, w: usize, t: f64| WheelForce {
        x_m: d.wheel_x_m(w),
        y_m: d.wheel_y_m(w, t),
        force_n: sim_spec
            .soil_load
            .force_n(d.forces_n()[w], statics[w], t, sim_spec.static_ramp_s),
        in_contact: u32::from(d.in_contact()[w]),
        reserved: 0,
    };
    let two_way = p.coupling == Coupling::TwoWay;
    let mut uz = vec![0.0; n_wheels];
    let mut history: Vec<Vec<f64>> = vec![Vec::with_capacity(steps + 1); n_wheels];
    let mut time = Vec::with_capacity(steps + 1);
    let mut record = |d: &VehicleDriver, time: &mut Vec<f64>| {
        time.push(d.time_s());
        for (w, h) in history.iter_mut().enumerate() {
            h.push(d.forces_n()[w]);
        }
    };
    record(&driver, &mut time);
    for k in 0..steps {
        if k % 200 == 0 && !parent_alive() {
            return Err(fail("orchestrator", &"died; stopping"));
        }
        let t0 = driver.time_s();
        let mut req = ep.window_request(k as u64, t0, dt);
        for w in 0..n_wheels {
            req.wheels_start[w] = force(&driver, w, t0);
        }
        driver.step(road, two_way.then_some(uz.as_slice()));
        let t1 = driver.time_s();
        for w in 0..n_wheels {
            req.wheels_end[w] = force(&driver, w, t1);
        }
        let reply = ep
            .exchange(&req)
            .map_err(|e| fail(&format!("window {k}"), &e))?;
        for (w, m) in reply.motions().iter().enumerate().take(n_wheels) {
            uz[w] = m.uz_m;
        }
        record(&driver, &mut time);
    }
    ep.detach().map_err(|e| fail("detach", &e))?;

    // Axle loads: the sum of the axle's wheels, as in `roadvib axle-loads`.
    let dir = out.join(&p.name);
    std::fs::create_dir_all(&dir).map_err(|e| fail(&dir.display().to_string(), &e))?;
    let axle_of: Vec<usize> = model.wheels().iter().map(|w| w.axle).collect();
    let mut axles = vec![vec![0.0; time.len()]; model.axle_count()];
    for (w, h) in history.iter().enumerate() {
        for (i, f) in h.iter().enumerate() {
            axles[axle_of[w]][i] += f;
        }
    }
    let path = dir.join(format!("axle_loads.{name}.csv"));
    let mut wr =
        csv::Writer::from_path(&path).map_err(|e| fail(&path.display().to_string(), &e))?;
    let mut header = vec!["time_s".to_string()];
    header.extend((0..axles.len()).map(|k| format!("{name}_axle{}_n", k + 1)));
    wr.write_record(&header).map_err(|e| fail("csv", &e))?;
    for (i, t) in time.iter().enumerate() {
        let mut row = vec![format!("{t:.6}")];
        row.extend(axles.iter().map(|a| format!("{:.3}", a[i])));
        wr.write_record(&row).map_err(|e| fail("csv", &e))?;
    }
    wr.flush().map_err(|e| fail("csv", &e))?;
    let meta = json!({
        "name": name, "model": model.model_kind().as_str(), "speed_kmh": pv.speed_kmh,
        "contact": input.contact, "coupling": p.coupling.as_str(), "windows": steps,
        "static_axle_loads_n": model.static_axle_loads_n(),
    });
    let mpath = dir.join(format!("vehicle.{name}.json"));
    std::fs::write(&mpath, meta.to_string()).map_err(|e| fail(&mpath.display().to_string(), &e))?;
    Ok(())
}
