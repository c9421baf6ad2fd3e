//! The text report of `roadvib check`, from its derived numbers.

use super::CheckReport;
use super::derived::{FdDerived, LayeredDerived, SoilDerived, js};
use serde_json::Value;

/// Prints the report of `check` as text: the vehicles, the passes, the
/// ground and its cost, then the warnings and errors.
pub(super) fn report(r: &CheckReport) {
    let d = &r.derived;
    println!("scenario {}", d.scenario);
    for v in &d.vehicles {
        println!(
            "  vehicle {} ({}, {:.0} kg): modes {} Hz; static axle loads {} N",
            v.name,
            v.model,
            v.total_mass_kg,
            fmt_list(&v.undamped_hz, 2),
            fmt_list(&v.static_axle_loads_n, 0)
        );
    }
    for v in &d.fmu_vehicles {
        print_fmu_vehicle(v);
    }
    for p in &d.passes {
        println!("  pass {}: {:.2} s simulated", p.name, p.duration_s);
        for v in &p.vehicles {
            println!(
                "    {} at {} km/h crosses the obstacle from {:.2} s to {:.2} s",
                v.name,
                js(v.speed_kmh),
                v.front_axle_reaches_obstacle_s,
                v.rear_axle_leaves_obstacle_s
            );
        }
    }
    match &d.soil {
        Some(SoilDerived::Fd(s)) => print_fd_ground(s),
        Some(SoilDerived::Layered(s)) => print_layered_ground(s),
        Some(SoilDerived::LayeredFailed { .. }) | None => {}
    }
    print_verdict(r);
}

/// One FMU vehicle: its FMU, static axle loads (N), inputs, outputs and
/// wheels.
fn print_fmu_vehicle(v: &Value) {
    println!(
        "  FMU vehicle {} ({}, model {:?}, FMI {}): static axle loads {} N (settled in {:.2} s on a flat road)",
        v["name"].as_str().unwrap_or(""),
        v["fmu"].as_str().unwrap_or(""),
        v["model_name"].as_str().unwrap_or(""),
        v["fmi_version"].as_str().unwrap_or(""),
        fmt_values(&v["static_axle_loads_n"], 0),
        v["settle_s"].as_f64().unwrap_or(f64::NAN)
    );
    println!("    inputs: {}", variable_names(&v["inputs"]));
    println!("    outputs: {}", variable_names(&v["outputs"]));
    print_fmu_wheels(v);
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

/// The layered engine's ground and cost.
fn print_layered_ground(s: &LayeredDerived) {
    println!(
        "  ground: layered engine (thin-layer Green's functions), {} layers (the last a half-space){}, constant-Q damping ratio {}",
        s.layers,
        if s.pavement_spread_over_whole_surface {
            ", the pavement spread over the whole surface"
        } else {
            ""
        },
        js(s.damping_ratio_constant_q)
    );
    println!(
        "  cost: {} sublayers at f_max = {} Hz, about {} frequencies per pass (one eigenproblem each), {} load samples per wheel",
        s.sublayers_at_f_max,
        js(s.f_max_hz),
        s.frequencies,
        s.samples_per_wheel
    );
    if let Some(w) = s.cost.estimated_soil_wall_s {
        println!(
            "  estimated ground wall time {:.2} s per pass for the eigenproblems ({:.4} s each at f_max here)",
            w,
            s.cost.eigen_s_at_f_max.unwrap_or(0.0)
        );
    }
}

/// The FD ground: grid, memory, time step, blocks, pavement region, cell
/// updates, resolution, cost and decomposition.
fn print_fd_ground(s: &FdDerived) {
    println!(
        "  ground: {} nodes = {} cells (absorbing layers {}), {:.1} MB ({:.0} B per cell)",
        fmt_counts(&s.grid_nodes),
        s.cells,
        fmt_counts(&s.absorbing_cells),
        s.memory_bytes as f64 / 1e6,
        s.memory_bytes_per_cell
    );
    println!(
        "  time step {:.3e} s (limited by {:?}, damping factor {:.3}), {} substeps per window, {} steps in all",
        s.dt_s,
        s.dt_limiting_layer,
        s.damping_dt_factor,
        s.substeps_per_window,
        js(s.total_steps)
    );
    if s.blocks.len() > 1 {
        for b in &s.blocks {
            println!(
                "    block {:5.2}-{:5.2} m: h {} m, {} nodes = {} cells ({} absorbing), dt {:.3e} s (alone {:.3e} s, {:?})",
                b.top_m,
                b.bottom_m,
                js(b.h_m),
                fmt_counts(&b.nodes),
                b.cells,
                b.absorbing_cells,
                b.dt_s,
                b.dt_max_s,
                b.dt_limiting_layer
            );
        }
    }
    if let Some(pr) = &s.pavement_region {
        println!(
            "    pavement region x {:.2} to {:.2} m, 0-{:.2} m deep: {} cells at dt {:.3e} s, {} substeps per step (alone {:.3e} s, {:?})",
            pr.x_range_m[0],
            pr.x_range_m[1],
            pr.depth_m,
            pr.cells,
            pr.dt_s,
            pr.substeps,
            pr.dt_max_s,
            pr.dt_limiting_layer
        );
    }
    let (cu, uu) = (s.cell_updates, s.uniform_cell_updates);
    println!(
        "  cell updates {cu:.3e} ({:.1} times fewer than the uniform grid's {uu:.3e})",
        uu / cu
    );
    for l in &s.points_per_wavelength {
        println!(
            "    {:<22} vs {:7.1} m/s: {:5.1} points per shear wavelength at {} Hz",
            l.layer,
            l.vs_m_s,
            l.points_per_wavelength,
            js(s.f_max_hz)
        );
    }
    if let Some(c) = &s.cost {
        println!(
            "  estimated ground wall time {:.0} s (kernel calibrated at {:.1} Mcell/s here)",
            c.estimated_soil_wall_s, c.calibration_mcells_per_s
        );
    }
    if let Some(d) = &s.decomposition {
        super::super::decomposition::print(d);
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

/// `values` with `digits` decimals, as a bracketed list.
fn fmt_list(values: &[f64], digits: usize) -> String {
    let items: Vec<String> = values.iter().map(|x| format!("{x:.digits$}")).collect();
    format!("[{}]", items.join(", "))
}

/// Counts, as a bracketed list.
fn fmt_counts(values: &[usize]) -> String {
    let items: Vec<String> = values.iter().map(usize::to_string).collect();
    format!("[{}]", items.join(", "))
}

/// The numbers of a JSON list with `digits` decimals, as a bracketed list.
fn fmt_values(v: &Value, digits: usize) -> String {
    let items: Vec<String> = v
        .as_array()
        .into_iter()
        .flatten()
        .map(|x| format!("{:.*}", digits, x.as_f64().unwrap_or(0.0)))
        .collect();
    format!("[{}]", items.join(", "))
}
