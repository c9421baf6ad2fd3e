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
use std::path::Path;

mod derived;
mod print;

pub use derived::{
    BlockDerived, CrossingDerived, Derived, FdCost, FdDerived, LayerDerived, LayeredCostDerived,
    LayeredDerived, PassDerived, RegionDerived, SoilDerived, VehicleDerived,
};

/// Everything `check` found.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    /// Problems that forbid a run.
    pub errors: Vec<String>,
    /// Legal but unwise choices.
    pub warnings: Vec<String>,
    /// Derived numbers (`check --json`'s object; its errors and warnings
    /// are these fields', filled in by [`CheckReport::derived`]).
    pub derived: Derived,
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
    let mut derived_soil = None;
    if let (Some(s), Some(p)) = (&f.soil, &scn.soil_plan) {
        derived_soil = Some(fd_derived(scn, s, p, total_steps, calibrate, &mut r));
    }
    if let Some(s) = f
        .soil
        .as_ref()
        .filter(|s| s.engine == soil::Engine::Layered)
    {
        derived_soil = Some(layered_derived(scn, s, calibrate, &mut r));
    }
    r.derived = Derived {
        scenario: scn.name.clone(),
        vehicles,
        passes,
        soil: derived_soil,
        ..Derived::default()
    };
    r
}

impl CheckReport {
    /// The `check --json` object: the derived numbers with the errors and
    /// warnings.
    pub fn derived(&self) -> Derived {
        Derived {
            errors: self.errors.clone(),
            warnings: self.warnings.clone(),
            ..self.derived.clone()
        }
    }
}

/// The built-in vehicles' modes (Hz), static axle loads (N) and masses (kg).
fn vehicles_derived(scn: &Scenario) -> Vec<VehicleDerived> {
    scn.vehicles
        .iter()
        .map(|(path, v)| VehicleDerived {
            file: path.display().to_string(),
            model: v.model_kind().as_str(),
            name: v.name().to_string(),
            static_axle_loads_n: v.static_axle_loads_n(),
            total_mass_kg: v.total_mass_kg(),
            undamped_hz: v.modes().undamped_hz,
        })
        .collect()
}

/// Every pass's duration (s) and its vehicles' crossing times, with the
/// FD steps of all passes together (0 without an FD plan).
fn passes_derived(scn: &Scenario, r: &mut CheckReport) -> (Vec<PassDerived>, f64) {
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
        passes.push(PassDerived {
            duration_s: duration,
            name: pass.name.clone(),
            vehicles: pv_info,
        });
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
) -> CrossingDerived {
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
    CrossingDerived {
        crossing_s: t_rear_off - t_front_on,
        front_axle_reaches_obstacle_s: t_front_on,
        name: scn.vehicle_name(pv).to_string(),
        rear_axle_leaves_obstacle_s: t_rear_off,
        speed_kmh: pv.speed_kmh,
    }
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
) -> SoilDerived {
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
    r.warnings.extend(p.block_warnings.iter().cloned());
    late_wave_warning(scn, RAYLEIGH_OVER_SHEAR_MIN * vs_min, &mut r.warnings);
    if let Err(e) = crate::run::memory::ensure_fits(
        &format!("[soil]: the grid ({})", crate::run::memory::grid_text(p)),
        p.memory_bytes as f64,
        "; use a larger soil.h_m or a smaller domain",
    ) {
        r.errors.push(e.to_string());
    }
    let estimate =
        (calibrate && r.errors.is_empty()).then(|| calibrated_estimate(scn, p, total_steps));
    let uniform_updates = uniform_cell_updates(scn, s, p, total_steps);
    SoilDerived::Fd(Box::new(fd_soil(
        s,
        p,
        total_steps,
        uniform_updates,
        estimate,
    )))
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
fn calibrated_estimate(scn: &Scenario, p: &soil::Plan, total_steps: f64) -> FdCost {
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
    FdCost {
        calibration_mcells_per_s: b.mcells_per_s,
        estimated_soil_wall_s: wall,
    }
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
fn fd_soil(
    s: &soil::SoilSpec,
    p: &soil::Plan,
    total_steps: f64,
    uniform_updates: f64,
    estimate: Option<FdCost>,
) -> FdDerived {
    FdDerived {
        absorbing_cells: p.pml_cells,
        blocks: p.blocks.iter().map(block_derived).collect(),
        cell_updates: total_steps.round() * p.cell_updates_per_step,
        cells: p.cells,
        cost: estimate,
        damping_dt_factor: p.damping_dt_factor,
        decomposition: None,
        dt_limiting_layer: p.dt_limiting_layer.clone(),
        dt_s: p.dt_s,
        engine: "fd",
        f_max_hz: s.f_max_hz,
        grid: s.grid.kind,
        grid_nodes: [p.nx, p.ny, p.nz],
        h_m: p.h_m,
        memory_bytes: p.memory_bytes,
        memory_bytes_per_cell: p.memory_bytes as f64 / p.cells as f64,
        order: p.order,
        pavement_region: p.lts.as_ref().map(|l| RegionDerived {
            cells: l.cells,
            depth_m: l.depth_m,
            dt_limiting_layer: l.dt_limiting_layer.clone(),
            dt_max_s: l.dt_max_s,
            dt_s: l.dt_s,
            substeps: l.substeps,
            x_range_m: [l.x_range_m.0, l.x_range_m.1],
        }),
        pavement_region_not_carried: p.region_not_carried.clone(),
        points_per_wavelength: p
            .layers
            .iter()
            .map(|l| LayerDerived {
                layer: l.name.clone(),
                points_per_wavelength: l.points_per_wavelength,
                vs_m_s: l.vs_m_s,
            })
            .collect(),
        substeps_per_window: p.substeps_per_window,
        time_stepping: p.time_stepping(),
        total_steps: total_steps.round(),
        uniform_cell_updates: uniform_updates,
    }
}

/// A grid block's extent (m), spacing (m), cells, step (s) and memory
/// (bytes).
fn block_derived(b: &soil::BlockReport) -> BlockDerived {
    BlockDerived {
        absorbing_cells: b.absorbing_cells,
        bottom_m: b.bottom_m,
        cells: b.cells,
        dt_limiting_layer: b.dt_limiting_layer.clone(),
        dt_max_s: b.dt_max_s,
        dt_s: b.dt_s,
        h_m: b.h_m,
        memory_bytes: b.memory_bytes,
        min_points_per_wavelength: b.min_points_per_wavelength,
        nodes: b.nodes,
        top_m: b.top_m,
    }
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
) -> SoilDerived {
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
        Ok(c) => SoilDerived::Layered(LayeredDerived {
            cost: LayeredCostDerived {
                eigen_s_at_f_max: c.eigen_s_at_f_max,
                estimated_soil_wall_s: c.estimated_wall_s,
            },
            damping_ratio_constant_q: soil::layered::damping_ratio(s),
            engine: "layered",
            f_max_hz: s.f_max_hz,
            frequencies: c.frequencies,
            layers: c.layers,
            pavement_spread_over_whole_surface: s.pavement.is_some(),
            samples_per_wheel: c.samples,
            sublayers_at_f_max: c.sublayers_at_f_max,
        }),
        Err(e) => {
            r.errors.push(format!("[soil] (layered engine): {e}"));
            SoilDerived::LayeredFailed { engine: "layered" }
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
        let f = &scn.file;
        // each rank's arrays: its own y planes and its halo
        let memory = |ranks| match &f.soil {
            Some(spec) => {
                soil::split::memory_per_rank(spec, &f.receivers, f.simulation.window_s, ranks)
                    .unwrap_or_default()
            }
            None => vec![],
        };
        let d =
            super::decomposition::derive(plan, n, super::decomposition::calibrate_per_core, memory)
                .map_err(|e| CliError::Usage(e.to_string()))?;
        if let Some(SoilDerived::Fd(fd)) = &mut report.derived.soil {
            fd.decomposition = Some(d);
        }
    }
    // FMU vehicles are stepped here (not in `check`, which `run` calls
    // before its vehicle processes exist): their static loads come from
    // settling them.
    let (fmus, fmu_errors) = crate::fmu_vehicle::report::fmu_vehicles(&scn);
    report.derived.fmu_vehicles = fmus;
    report.errors.extend(fmu_errors);
    if json_out {
        println!("{}", derived::js(report.derived()));
    } else {
        print::report(&report);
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
