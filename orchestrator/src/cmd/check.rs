//! `roadvib check <scenario.toml> [--json] [--ranks N]`: validates a scenario and every
//! file it names without running anything heavy, prints the derived numbers
//! (grid, memory, time step, resolution, cost) and warns about what is legal
//! but unwise. `roadvib run` runs the same checks first.

use crate::cli::CliError;
use crate::run::passes::{
    axle_offsets_m, duration_of, obstacle_crossing_s, obstacle_span, start_y_m,
};
use crate::scenario::input::InputError;
use crate::scenario::{Coupling, PassSpec, PassVehicleSpec, Scenario};
use serde_json::{Value, json};
use std::path::Path;

/// Everything `check` found.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    /// Problems that forbid a run.
    pub errors: Vec<String>,
    /// Legal but unwise choices.
    pub warnings: Vec<String>,
    /// Derived numbers (JSON).
    pub derived: Value,
}

/// Rayleigh speed over shear speed, a lower bound over Poisson ratios
/// 0..0.5 (0.874 at nu = 0): used to bound the slowest surface wave.
const RAYLEIGH_OVER_SHEAR_MIN: f64 = 0.874;

/// Checks a loaded scenario; `calibrate` runs a short kernel benchmark to
/// estimate the wall time.
pub fn check(scn: &Scenario, calibrate: bool) -> CheckReport {
    let mut r = CheckReport::default();
    let f = &scn.file;
    let vehicles = vehicles_derived(scn);
    let (passes, total_steps) = passes_derived(scn, &mut r);
    road_checks(scn, &mut r);
    let mut derived_soil = Value::Null;
    if let (Some(s), Some(p)) = (&f.soil, &scn.soil_plan) {
        derived_soil = fd_derived(scn, s, p, total_steps, calibrate, &mut r);
    }
    if let Some(s) = f
        .soil
        .as_ref()
        .filter(|s| s.engine == soil::Engine::Layered)
    {
        derived_soil = layered_derived(scn, s, calibrate, &mut r);
    }
    r.derived = json!({"scenario": scn.name, "vehicles": vehicles, "passes": passes, "soil": derived_soil,
                       "errors": r.errors, "warnings": r.warnings});
    r
}

/// The built-in vehicles' modes (Hz), static axle loads (N) and masses (kg).
fn vehicles_derived(scn: &Scenario) -> Vec<Value> {
    let mut vehicles = Vec::new();
    for (path, v) in &scn.vehicles {
        let m = v.modes();
        vehicles.push(json!({
            "file": path.display().to_string(), "name": v.name(), "model": v.model_kind().as_str(),
            "undamped_hz": m.undamped_hz, "static_axle_loads_n": v.static_axle_loads_n(),
            "total_mass_kg": v.total_mass_kg(),
        }));
    }
    vehicles
}

/// Every pass's duration (s) and its vehicles' crossing times, with the
/// FD steps of all passes together (0 without an FD plan).
fn passes_derived(scn: &Scenario, r: &mut CheckReport) -> (Vec<Value>, f64) {
    let f = &scn.file;
    let mut passes = Vec::new();
    let mut total_steps = 0.0;
    for (p, pass) in f.passes.iter().enumerate() {
        let duration = duration_of(scn, pass);
        let mut pv_info = Vec::new();
        for (v, pv) in pass.vehicles.iter().enumerate() {
            pv_info.push(vehicle_crossing(scn, pass, pv, duration, r));
            if let Some(s) = &f.soil {
                vehicle_in_ground_errors(scn, s, (p, pass), (v, pv), &mut r.errors);
            }
        }
        if let Some(p) = &scn.soil_plan {
            total_steps += duration / p.dt_s;
        }
        passes.push(json!({"name": pass.name, "duration_s": duration, "vehicles": pv_info}));
    }
    (passes, total_steps)
}

/// When a pass vehicle's axles reach and leave the obstacle (s), with a
/// warning when the pass of `duration` s ends before it has crossed.
fn vehicle_crossing(
    scn: &Scenario,
    pass: &PassSpec,
    pv: &PassVehicleSpec,
    duration: f64,
    r: &mut CheckReport,
) -> Value {
    let f = &scn.file;
    let (t_front_on, t_rear_off) = obstacle_crossing_s(scn, pass, pv);
    if t_rear_off > duration {
        r.warnings.push(format!(
            "pass {:?}: vehicle {:?} has not crossed the obstacle when the pass ends ({t_rear_off:.2} s > {duration:.2} s){}",
            pass.name,
            scn.vehicle_name(pv),
            if pass.duration_s.or(f.simulation.duration_s).is_some() {
                ": raise duration_s"
            } else if f.soil.is_some() {
                ": the ground model ends before (raise soil.y_max_m)"
            } else {
                ""
            }
        ));
    }
    json!({
        "name": scn.vehicle_name(pv), "speed_kmh": pv.speed_kmh,
        "front_axle_reaches_obstacle_s": t_front_on, "rear_axle_leaves_obstacle_s": t_rear_off,
        "crossing_s": t_rear_off - t_front_on,
    })
}

/// A pass vehicle the ground model cannot hold: off the centre line of a
/// half domain, or starting with its rear axle behind the model.
fn vehicle_in_ground_errors(
    scn: &Scenario,
    s: &soil::SoilSpec,
    (p, pass): (usize, &PassSpec),
    (v, pv): (usize, &PassVehicleSpec),
    errors: &mut Vec<String>,
) {
    if s.domain == soil::Domain::Half && pv.lane_offset_m != 0.0 {
        errors.push(format!(
            "pass {:?}: vehicle {:?} has `pass[{p}].vehicle[{v}].lane_offset_m` = {} but soil.domain = \"half\" assumes loads symmetric about the road centre x = 0 (use domain = \"full\")",
            pass.name, scn.vehicle_name(pv), pv.lane_offset_m
        ));
    }
    let rear = axle_offsets_m(&scn.wheels(pv)).1;
    let y_back = start_y_m(scn, pass, pv) + rear - 0.5 * s.footprint_y_m;
    if y_back < s.y_min_m {
        errors.push(format!(
            "pass {:?}: vehicle {:?} starts with its rear axle at y = {y_back:.2} m, outside the ground model (soil.y_min_m = {}): move it forward with `pass[{p}].vehicle[{v}].start_y_m` (its centre of gravity at `entry_time_s`) or lower soil.y_min_m",
            pass.name, scn.vehicle_name(pv), s.y_min_m
        ));
    }
}

/// Road: asymmetric obstacles and roughness on a half domain, short
/// obstacles under point contact.
fn road_checks(scn: &Scenario, r: &mut CheckReport) {
    let f = &scn.file;
    let tyre_len = f.soil.as_ref().map(|s| s.footprint_y_m).unwrap_or(0.25);
    let point = f
        .passes
        .iter()
        .flat_map(|p| &p.vehicles)
        .any(|pv| pv.tyre.unwrap_or_default() == vehicle::road::TyreContact::Point);
    let half = f
        .soil
        .as_ref()
        .is_some_and(|s| s.domain == soil::Domain::Half);
    for (key, spec, road) in scn.roads() {
        for (i, o) in road.obstacles().iter().enumerate() {
            let (u0, u1) = o.shape.extent();
            if point && u1 - u0 < tyre_len {
                r.warnings.push(format!(
                "{key}.obstacle[{i}] is {:.2} m long, shorter than the tyre footprint ({tyre_len} m), and a vehicle uses point contact: a real tyre envelopes it (consider tyre = {{ footprint_m = {tyre_len} }})",
                u1 - u0
            ));
            }
            if let Some(b) = o.band
                && half
                && (b.x_min_m + b.x_max_m).abs() > 1e-9
            {
                r.errors.push(format!(
                "{key}.obstacle[{i}] lies on the band x = {}..{} m only, but soil.domain = \"half\" assumes a road symmetric about x = 0 (use domain = \"full\")",
                b.x_min_m, b.x_max_m
            ));
            }
        }
        if let Some(rough) = &spec.roughness
            && half
            && !rough.same_seed_both_tracks
        {
            r.errors.push(format!(
                "{key}.roughness has independent left and right tracks, but soil.domain = \"half\" assumes a road symmetric about x = 0 (use domain = \"full\" or same_seed_both_tracks = true)"
            ));
        }
    }
}

/// The FD ground's derived numbers (grid, blocks, time step, resolution,
/// cost) and its warnings and errors: resolution, receivers near
/// boundaries, wave travel time, memory.
fn fd_derived(
    scn: &Scenario,
    s: &soil::SoilSpec,
    p: &soil::Plan,
    total_steps: f64,
    calibrate: bool,
    r: &mut CheckReport,
) -> Value {
    let f = &scn.file;
    resolution_warnings(s, p, &mut r.warnings);
    let vs_min = p
        .layers
        .iter()
        .map(|l| l.vs_m_s)
        .fold(f64::INFINITY, f64::min);
    boundary_warnings(s, p, &f.receivers, vs_min, &mut r.warnings);
    if let Some(w) = &p.region_not_carried {
        r.warnings.push(w.clone());
    }
    late_wave_warning(scn, RAYLEIGH_OVER_SHEAR_MIN * vs_min, &mut r.warnings);
    if let Err(e) = crate::memory::ensure_fits(
        &format!("[soil]: the grid ({})", crate::memory::grid_text(p)),
        p.memory_bytes as f64,
        "; use a larger soil.h_m or a smaller domain",
    ) {
        r.errors.push(e.to_string());
    }
    let estimate = if calibrate && r.errors.is_empty() {
        calibrated_estimate(scn, p, total_steps)
    } else {
        Value::Null
    };
    let uniform_updates = uniform_cell_updates(scn, s, p, total_steps);
    fd_soil_json(s, p, total_steps, uniform_updates, estimate)
}

/// Warns when the grid resolves the shear wavelength at `f_max_hz` with
/// fewer points than the scheme needs, or than Rayleigh waves want at 4th
/// order.
fn resolution_warnings(s: &soil::SoilSpec, p: &soil::Plan, warnings: &mut Vec<String>) {
    if p.min_points_per_wavelength < p.required_points_per_wavelength {
        warnings.push(format!(
            "{:.1} points per shear wavelength in layer {:?} at {} Hz, below the {} the order-{} scheme needs (allowed by allow_under_resolved)",
            p.min_points_per_wavelength, p.ppw_limiting_layer, s.f_max_hz, p.required_points_per_wavelength, p.order
        ));
    } else if p.order == 4 && p.min_points_per_wavelength < 10.0 {
        warnings.push(format!(
            "{:.1} points per shear wavelength in layer {:?}: enough for body waves, but Rayleigh waves want 10-15 at 4th order",
            p.min_points_per_wavelength, p.ppw_limiting_layer
        ));
    }
}

/// One warning for all the (pass, receiver) pairs that the slowest surface
/// wave (`c_slow` m/s) from the last axle's crossing reaches after the
/// pass ends.
fn late_wave_warning(scn: &Scenario, c_slow: f64, warnings: &mut Vec<String>) {
    let f = &scn.file;
    let mut late = Vec::new();
    for pass in &f.passes {
        let duration = duration_of(scn, pass);
        let (obs_start, obs_end) = obstacle_span(scn, pass);
        let t_event = pass
            .vehicles
            .iter()
            .map(|pv| obstacle_crossing_s(scn, pass, pv).1)
            .fold(0.0, f64::max);
        for rc in &f.receivers {
            let y_obs = 0.5 * (obs_start + obs_end);
            let d = (rc.x_m.powi(2) + (rc.y_m - y_obs).powi(2) + rc.depth_m.powi(2)).sqrt();
            if t_event + d / c_slow > duration {
                late.push(format!(
                    "{:?} in pass {:?} ({d:.1} m away; last crossing at {t_event:.2} s, pass ends at {duration:.2} s)",
                    rc.name, pass.name
                ));
            }
        }
    }
    if !late.is_empty() {
        warnings.push(format!(
            "the slowest surface wave ({c_slow:.0} m/s) from the last axle's crossing arrives after the pass ends at receiver(s) {}",
            late.join(", ")
        ));
    }
}

/// The threads a run uses: `simulation.threads`, else every core.
fn run_threads(scn: &Scenario) -> usize {
    scn.file.simulation.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

/// The kernel's speed here (Mcell/s, from a short benchmark) and the
/// ground's wall time (s) it gives for `total_steps` steps.
fn calibrated_estimate(scn: &Scenario, p: &soil::Plan, total_steps: f64) -> Value {
    let b = soil::bench::run(&soil::bench::BenchConfig {
        nx: 40,
        ny: 40,
        nz: 30,
        steps: 20,
        threads: run_threads(scn),
        order: p.order,
        tuning: soil::Tuning::default(),
    });
    let wall = total_steps * p.cell_updates_per_step / (b.mcells_per_s * 1e6);
    json!({"calibration_mcells_per_s": b.mcells_per_s, "estimated_soil_wall_s": wall})
}

/// The cell updates of the same scenario on the uniform grid, for the
/// saving (NaN where the uniform grid has no plan).
fn uniform_cell_updates(
    scn: &Scenario,
    s: &soil::SoilSpec,
    p: &soil::Plan,
    total_steps: f64,
) -> f64 {
    let f = &scn.file;
    let mut su = s.clone();
    su.grid = soil::GridSpec::uniform();
    soil::plan(&su, &f.receivers, f.simulation.window_s)
        .map(|u| (total_steps * p.dt_s / u.dt_s).round() * u.cells as f64)
        .unwrap_or(f64::NAN)
}

/// The `soil` object of `check --json` for the FD engine.
fn fd_soil_json(
    s: &soil::SoilSpec,
    p: &soil::Plan,
    total_steps: f64,
    uniform_updates: f64,
    estimate: Value,
) -> Value {
    json!({
        "grid_nodes": [p.nx, p.ny, p.nz], "cells": p.cells, "memory_bytes": p.memory_bytes,
        "grid": s.grid.kind, "blocks": blocks_json(p),
        "cell_updates": total_steps.round() * p.cell_updates_per_step,
        "time_stepping": p.time_stepping(),
        "pavement_region": p.lts.as_ref().map(|l| json!({
            "substeps": l.substeps, "dt_s": l.dt_s, "dt_max_s": l.dt_max_s,
            "dt_limiting_layer": l.dt_limiting_layer, "x_range_m": [l.x_range_m.0, l.x_range_m.1],
            "depth_m": l.depth_m, "cells": l.cells})),
        "pavement_region_not_carried": p.region_not_carried,
        "uniform_cell_updates": uniform_updates,
        "memory_bytes_per_cell": p.memory_bytes as f64 / p.cells as f64,
        "h_m": p.h_m, "order": p.order, "dt_s": p.dt_s, "dt_limiting_layer": p.dt_limiting_layer,
        "damping_dt_factor": p.damping_dt_factor, "substeps_per_window": p.substeps_per_window,
        "total_steps": total_steps.round(),
        "points_per_wavelength": p.layers.iter().map(|l| json!({"layer": l.name, "vs_m_s": l.vs_m_s, "points_per_wavelength": l.points_per_wavelength})).collect::<Vec<_>>(),
        "f_max_hz": s.f_max_hz, "absorbing_cells": p.pml_cells, "cost": estimate,
        "engine": "fd",
    })
}

/// Each grid block's extent (m), spacing (m), cells, step (s) and memory
/// (bytes).
fn blocks_json(p: &soil::Plan) -> Vec<Value> {
    p.blocks
        .iter()
        .map(|b| {
            json!({"top_m": b.top_m, "bottom_m": b.bottom_m, "h_m": b.h_m, "nodes": b.nodes,
                   "cells": b.cells, "absorbing_cells": b.absorbing_cells, "dt_s": b.dt_s,
                   "dt_max_s": b.dt_max_s, "dt_limiting_layer": b.dt_limiting_layer,
                   "min_points_per_wavelength": b.min_points_per_wavelength,
                   "memory_bytes": b.memory_bytes})
        })
        .collect()
}

/// Warns about receivers too close to a boundary: one line for the
/// boundaries that reflect, one for the PML, each listing the receivers
/// with their distances.
///
/// A boundary that reflects (Lysmer-Kuhlemeyer dashpots, which are exact
/// only at normal incidence, or a rigid face) sends back a wave that a
/// receiver can tell from the direct one only by its later arrival, so it
/// wants at least one shear wavelength between them (at half `f_max_hz`,
/// the middle of the band, in the slowest layer). The PML needs no such
/// clearance: `soil/src/tests/boundaries.rs` puts a receiver 2 m, a tenth
/// of a shear wavelength, from two PML faces and finds it within 0.22% of
/// the same receiver in a domain three times as large. It only wants the
/// receiver off the layer's edge, where the stencil already reaches into
/// it: two cells.
fn boundary_warnings(
    s: &soil::SoilSpec,
    p: &soil::Plan,
    receivers: &[soil::ReceiverSpec],
    vs_min: f64,
    warnings: &mut Vec<String>,
) {
    let f_mid = 0.5 * s.f_max_hz;
    let lambda = vs_min / f_mid;
    let pml_clearance = 2.0 * p.h_m;
    let kind_of = |rigid: bool| match (rigid, s.absorbing) {
        (true, _) => "rigid",
        (_, soil::Absorbing::Pml) => "pml",
        (_, soil::Absorbing::Dashpot) => "dashpot",
    };
    let lateral = kind_of(s.lateral == soil::Lateral::Rigid);
    let bottom = kind_of(s.bottom == soil::Bottom::Rigid);
    let faces = [
        ("lateral", lateral),
        ("start", lateral),
        ("end", lateral),
        ("bottom", bottom),
    ];
    // (receiver list, kinds met) for the reflecting faces and for the PML.
    let mut reflecting: (Vec<String>, Vec<&str>) = (Vec::new(), Vec::new());
    let mut pml = Vec::new();
    for rc in receivers {
        let gaps = [
            p.x_range_m.1 - rc.x_m,
            rc.y_m - p.y_range_m.0,
            p.y_range_m.1 - rc.y_m,
            p.depth_m - rc.depth_m,
        ];
        let (mut near_reflecting, mut near_pml) = (Vec::new(), Vec::new());
        for ((face, kind), gap) in faces.iter().zip(gaps) {
            if *kind == "pml" {
                if gap < pml_clearance {
                    near_pml.push(format!("{face} {gap:.2} m"));
                }
            } else if gap < lambda {
                near_reflecting.push(format!("{face} {gap:.2} m"));
                if !reflecting.1.contains(kind) {
                    reflecting.1.push(kind);
                }
            }
        }
        if !near_reflecting.is_empty() {
            reflecting
                .0
                .push(format!("{:?} ({})", rc.name, near_reflecting.join(", ")));
        }
        if !near_pml.is_empty() {
            pml.push(format!("{:?} ({})", rc.name, near_pml.join(", ")));
        }
    }
    if !reflecting.0.is_empty() {
        warnings.push(format!(
            "receiver(s) closer than one shear wavelength ({lambda:.2} m at {f_mid} Hz in the slowest layer) to a boundary that reflects ({}): {}",
            reflecting.1.join(", "),
            reflecting.0.join(", ")
        ));
    }
    if !pml.is_empty() {
        warnings.push(format!(
            "receiver(s) closer than two cells ({pml_clearance:.2} m) to the PML: {}",
            pml.join(", ")
        ));
    }
}

/// The derived numbers of the layered engine (and its errors: two-way
/// coupling).
fn layered_derived(
    scn: &Scenario,
    s: &soil::SoilSpec,
    calibrate: bool,
    r: &mut CheckReport,
) -> Value {
    let f = &scn.file;
    for pass in f.passes.iter().filter(|p| p.coupling == Coupling::TwoWay) {
        r.errors.push(format!(
            "pass {:?}: coupling = \"two-way\" needs soil.engine = \"fd\" (the layered engine is one-way only)",
            pass.name
        ));
    }
    let duration = f
        .passes
        .iter()
        .map(|p| duration_of(scn, p))
        .fold(0.0, f64::max);
    let threads = run_threads(scn);
    match soil::layered::layered_cost(
        s,
        &f.receivers,
        f.simulation.window_s,
        duration,
        calibrate.then_some(threads),
    ) {
        Ok(c) => json!({
            "engine": "layered", "layers": c.layers, "sublayers_at_f_max": c.sublayers_at_f_max,
            "frequencies": c.frequencies,
            "samples_per_wheel": c.samples, "f_max_hz": s.f_max_hz,
            "pavement_spread_over_whole_surface": s.pavement.is_some(),
            "damping_ratio_constant_q": soil::layered::damping_ratio(s),
            "cost": {"eigen_s_at_f_max": c.eigen_s_at_f_max, "estimated_soil_wall_s": c.estimated_wall_s},
        }),
        Err(e) => {
            r.errors.push(format!("[soil] (layered engine): {e}"));
            json!({"engine": "layered"})
        }
    }
}

/// Runs `roadvib check`; with `ranks`, also the FD grid's split into that
/// many slabs ([`super::decomposition`]).
pub fn run(scenario: &Path, json_out: bool, ranks: Option<usize>) -> Result<(), CliError> {
    let scn = Scenario::load(scenario)?;
    let mut report = check(&scn, true);
    if let Some(n) = ranks {
        let plan = scn.soil_plan.as_ref();
        let d = super::decomposition::derive(plan, n, super::decomposition::calibrate_per_core)
            .map_err(|e| CliError::Usage(e.to_string()))?;
        report.derived["soil"]["decomposition"] = d;
    }
    // FMU vehicles are stepped here (not in `check`, which `run` calls
    // before its vehicle processes exist): their static loads come from
    // settling them.
    let (fmus, fmu_errors) = crate::fmu_vehicle::report::fmu_vehicles(&scn);
    if !fmus.is_empty() {
        report.derived["fmu_vehicles"] = json!(fmus);
    }
    report.errors.extend(fmu_errors);
    if json_out {
        println!("{}", report.derived);
    } else {
        print_report(&report);
    }
    if let Some(first) = report.errors.first() {
        return Err(InputError::invalid(
            scenario,
            format!("{first} ({} error(s) in all)", report.errors.len()),
        )
        .into());
    }
    Ok(())
}

/// Prints the report of `check` as text: the vehicles, the passes, the
/// ground and its cost, then the warnings and errors.
fn print_report(r: &CheckReport) {
    let d = &r.derived;
    println!("scenario {}", d["scenario"].as_str().unwrap_or(""));
    print_vehicles(d);
    print_fmu_vehicles(d);
    print_passes(d);
    let s = &d["soil"];
    if s["engine"] == "layered" {
        print_layered_ground(s);
    } else if !s.is_null() {
        print_fd_ground(s);
    }
    print_verdict(r);
}

/// One line per built-in vehicle: model, mass (kg), modes (Hz), static
/// axle loads (N).
fn print_vehicles(d: &Value) {
    for v in d["vehicles"].as_array().into_iter().flatten() {
        println!(
            "  vehicle {} ({}, {:.0} kg): modes {} Hz; static axle loads {} N",
            v["name"].as_str().unwrap_or(""),
            v["model"].as_str().unwrap_or(""),
            v["total_mass_kg"].as_f64().unwrap_or(0.0),
            fmt_list(&v["undamped_hz"], 2),
            fmt_list(&v["static_axle_loads_n"], 0)
        );
    }
}

/// Each FMU vehicle: its FMU, static axle loads (N), inputs, outputs and
/// wheels.
fn print_fmu_vehicles(d: &Value) {
    for v in d["fmu_vehicles"].as_array().into_iter().flatten() {
        println!(
            "  FMU vehicle {} ({}, model {:?}, FMI {}): static axle loads {} N (settled in {:.2} s on a flat road)",
            v["name"].as_str().unwrap_or(""),
            v["fmu"].as_str().unwrap_or(""),
            v["model_name"].as_str().unwrap_or(""),
            v["fmi_version"].as_str().unwrap_or(""),
            fmt_list(&v["static_axle_loads_n"], 0),
            v["settle_s"].as_f64().unwrap_or(f64::NAN)
        );
        println!("    inputs: {}", variable_names(&v["inputs"]));
        println!("    outputs: {}", variable_names(&v["outputs"]));
        print_fmu_wheels(v);
    }
}

/// The names (with their units) of a list of FMU variables, or `none`.
fn variable_names(vars: &Value) -> String {
    let items: Vec<String> = vars
        .as_array()
        .into_iter()
        .flatten()
        .map(|x| match x["unit"].as_str() {
            Some(u) => format!("{} [{u}]", x["name"].as_str().unwrap_or("")),
            None => x["name"].as_str().unwrap_or("").to_string(),
        })
        .collect();
    if items.is_empty() {
        "none".into()
    } else {
        items.join(", ")
    }
}

/// One line per wheel of an FMU vehicle: its place (m) and the FMU
/// variables it takes and gives.
fn print_fmu_wheels(v: &Value) {
    for w in v["wheels"].as_array().into_iter().flatten() {
        let takes = match w["wheel_z_output"].as_str() {
            Some(z) => format!("tyre deflection (road height - {z})"),
            None => "road height".into(),
        };
        println!(
            "    wheel {} {} at x {:+.2} m, y {:+.2} m: {takes} -> {}, tyre force <- {}",
            w["axle"].as_str().unwrap_or(""),
            w["side"].as_str().unwrap_or(""),
            w["x_offset_m"].as_f64().unwrap_or(0.0),
            w["y_offset_m"].as_f64().unwrap_or(0.0),
            w["input"].as_str().unwrap_or(""),
            w["force_output"].as_str().unwrap_or("")
        );
    }
}

/// Each pass's simulated time (s) and its vehicles' obstacle crossings (s).
fn print_passes(d: &Value) {
    for p in d["passes"].as_array().into_iter().flatten() {
        println!(
            "  pass {}: {:.2} s simulated",
            p["name"].as_str().unwrap_or(""),
            p["duration_s"].as_f64().unwrap_or(0.0)
        );
        for v in p["vehicles"].as_array().into_iter().flatten() {
            println!(
                "    {} at {} km/h crosses the obstacle from {:.2} s to {:.2} s",
                v["name"].as_str().unwrap_or(""),
                v["speed_kmh"],
                v["front_axle_reaches_obstacle_s"].as_f64().unwrap_or(0.0),
                v["rear_axle_leaves_obstacle_s"].as_f64().unwrap_or(0.0)
            );
        }
    }
}

/// The layered engine's ground and cost.
fn print_layered_ground(s: &Value) {
    println!(
        "  ground: layered engine (thin-layer Green's functions), {} layers (the last a half-space){}, constant-Q damping ratio {}",
        s["layers"],
        if s["pavement_spread_over_whole_surface"] == true {
            ", the pavement spread over the whole surface"
        } else {
            ""
        },
        s["damping_ratio_constant_q"]
    );
    println!(
        "  cost: {} sublayers at f_max = {} Hz, about {} frequencies per pass (one eigenproblem each), {} load samples per wheel",
        s["sublayers_at_f_max"], s["f_max_hz"], s["frequencies"], s["samples_per_wheel"]
    );
    if let Some(w) = s["cost"]["estimated_soil_wall_s"].as_f64() {
        println!(
            "  estimated ground wall time {:.2} s per pass for the eigenproblems ({:.4} s each at f_max here)",
            w,
            s["cost"]["eigen_s_at_f_max"].as_f64().unwrap_or(0.0)
        );
    }
}

/// The FD ground: grid, memory, time step, blocks, pavement region, cell
/// updates, resolution, cost and decomposition.
fn print_fd_ground(s: &Value) {
    println!(
        "  ground: {} nodes = {} cells (absorbing layers {}), {:.1} MB ({:.0} B per cell)",
        fmt_list(&s["grid_nodes"], 0),
        s["cells"],
        fmt_list(&s["absorbing_cells"], 0),
        s["memory_bytes"].as_f64().unwrap_or(0.0) / 1e6,
        s["memory_bytes_per_cell"].as_f64().unwrap_or(0.0)
    );
    println!(
        "  time step {:.3e} s (limited by {:?}, damping factor {:.3}), {} substeps per window, {} steps in all",
        s["dt_s"].as_f64().unwrap_or(0.0),
        s["dt_limiting_layer"].as_str().unwrap_or(""),
        s["damping_dt_factor"].as_f64().unwrap_or(1.0),
        s["substeps_per_window"],
        s["total_steps"]
    );
    print_blocks(s);
    print_pavement_region(&s["pavement_region"]);
    let (cu, uu) = (
        s["cell_updates"].as_f64().unwrap_or(0.0),
        s["uniform_cell_updates"].as_f64().unwrap_or(f64::NAN),
    );
    println!(
        "  cell updates {cu:.3e} ({:.1} times fewer than the uniform grid's {uu:.3e})",
        uu / cu
    );
    print_resolution(s);
    if let Some(w) = s["cost"]["estimated_soil_wall_s"].as_f64() {
        println!(
            "  estimated ground wall time {:.0} s (kernel calibrated at {:.1} Mcell/s here)",
            w,
            s["cost"]["calibration_mcells_per_s"]
                .as_f64()
                .unwrap_or(0.0)
        );
    }
    if !s["decomposition"].is_null() {
        super::decomposition::print(&s["decomposition"]);
    }
}

/// One line per grid block (m, cells, s) when there is more than one.
fn print_blocks(s: &Value) {
    let blocks = s["blocks"].as_array().map_or(&[][..], |v| v.as_slice());
    if blocks.len() > 1 {
        for b in blocks {
            println!(
                "    block {:5.2}-{:5.2} m: h {} m, {} nodes = {} cells ({} absorbing), dt {:.3e} s (alone {:.3e} s, {:?})",
                b["top_m"].as_f64().unwrap_or(0.0),
                b["bottom_m"].as_f64().unwrap_or(0.0),
                b["h_m"],
                fmt_list(&b["nodes"], 0),
                b["cells"],
                b["absorbing_cells"],
                b["dt_s"].as_f64().unwrap_or(0.0),
                b["dt_max_s"].as_f64().unwrap_or(0.0),
                b["dt_limiting_layer"].as_str().unwrap_or("")
            );
        }
    }
}

/// The pavement region of local time stepping (m, cells, s), if any.
fn print_pavement_region(pr: &Value) {
    if !pr.is_null() {
        println!(
            "    pavement region x {:.2} to {:.2} m, 0-{:.2} m deep: {} cells at dt {:.3e} s, {} substeps per step (alone {:.3e} s, {:?})",
            pr["x_range_m"][0].as_f64().unwrap_or(0.0),
            pr["x_range_m"][1].as_f64().unwrap_or(0.0),
            pr["depth_m"].as_f64().unwrap_or(0.0),
            pr["cells"],
            pr["dt_s"].as_f64().unwrap_or(0.0),
            pr["substeps"],
            pr["dt_max_s"].as_f64().unwrap_or(0.0),
            pr["dt_limiting_layer"].as_str().unwrap_or("")
        );
    }
}

/// One line per layer: shear speed (m/s) and points per shear wavelength
/// at `f_max_hz`.
fn print_resolution(s: &Value) {
    for l in s["points_per_wavelength"].as_array().into_iter().flatten() {
        println!(
            "    {:<22} vs {:7.1} m/s: {:5.1} points per shear wavelength at {} Hz",
            l["layer"].as_str().unwrap_or(""),
            l["vs_m_s"].as_f64().unwrap_or(0.0),
            l["points_per_wavelength"].as_f64().unwrap_or(0.0),
            s["f_max_hz"]
        );
    }
}

/// The warnings, the errors, and `ok` when there are no errors.
fn print_verdict(r: &CheckReport) {
    for w in &r.warnings {
        println!("warning: {w}");
    }
    for e in &r.errors {
        println!("error: {e}");
    }
    if r.errors.is_empty() {
        println!("ok: {} warning(s)", r.warnings.len());
    }
}

fn fmt_list(v: &Value, digits: usize) -> String {
    let items: Vec<String> = v
        .as_array()
        .into_iter()
        .flatten()
        .map(|x| format!("{:.*}", digits, x.as_f64().unwrap_or(0.0)))
        .collect();
    format!("[{}]", items.join(", "))
}
