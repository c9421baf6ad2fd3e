//! The derived numbers of `roadvib check`, as `check --json` prints them.
//! The fields are the JSON keys, in alphabetical order (the order the
//! object has always had); the text report reads the same values.

use serde::Serialize;
use serde_json::Value;

/// The whole `check --json` object.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Derived {
    /// Problems that forbid a run.
    pub errors: Vec<String>,
    /// The FMU vehicles as their report gives them (only when there are).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fmu_vehicles: Vec<Value>,
    /// Every pass.
    pub passes: Vec<PassDerived>,
    /// Scenario name.
    pub scenario: String,
    /// The ground model (null without `[soil]`).
    pub soil: Option<SoilDerived>,
    /// The built-in vehicles.
    pub vehicles: Vec<VehicleDerived>,
    /// Legal but unwise choices.
    pub warnings: Vec<String>,
}

/// A built-in vehicle.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleDerived {
    /// Its file, as the scenario names it.
    pub file: String,
    /// `quarter-car`, `half-car` or `full-car`.
    pub model: &'static str,
    /// Its name.
    pub name: String,
    /// Static load of each axle, front first, N.
    pub static_axle_loads_n: Vec<f64>,
    /// Total mass, kg.
    pub total_mass_kg: f64,
    /// Undamped eigenfrequencies, Hz.
    pub undamped_hz: Vec<f64>,
}

/// A pass.
#[derive(Debug, Clone, Serialize)]
pub struct PassDerived {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Pass name.
    pub name: String,
    /// When each of its vehicles crosses the obstacle.
    pub vehicles: Vec<CrossingDerived>,
}

/// When one vehicle of a pass crosses the obstacle, s.
#[derive(Debug, Clone, Serialize)]
pub struct CrossingDerived {
    /// From the front axle reaching it to the rear axle leaving it, s.
    pub crossing_s: f64,
    /// The front axle reaches the obstacle, s.
    pub front_axle_reaches_obstacle_s: f64,
    /// The vehicle's name.
    pub name: String,
    /// The rear axle leaves the obstacle, s.
    pub rear_axle_leaves_obstacle_s: f64,
    /// Its speed, km/h.
    pub speed_kmh: f64,
}

/// The ground model's derived numbers, by engine.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum SoilDerived {
    /// The finite-difference grid.
    Fd(Box<FdDerived>),
    /// The layered engine.
    Layered(LayeredDerived),
    /// The layered engine, whose cost could not be derived (an error says
    /// why).
    LayeredFailed {
        /// `layered`.
        engine: &'static str,
    },
}

/// The FD grid: nodes, memory, time step, blocks, resolution, cost.
#[derive(Debug, Clone, Serialize)]
pub struct FdDerived {
    /// Absorbing cells at x-low, x-high, y-low, y-high, bottom.
    pub absorbing_cells: [usize; 5],
    /// The grid blocks, top down.
    pub blocks: Vec<BlockDerived>,
    /// Cell updates of all passes together.
    pub cell_updates: f64,
    /// Grid cells.
    pub cells: usize,
    /// The calibrated estimate (null without calibration).
    pub cost: Option<FdCost>,
    /// Reduction factor of the stable step from damping.
    pub damping_dt_factor: f64,
    /// The split into slabs (`--ranks`), as `cmd::decomposition` gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<Value>,
    /// Layer setting the time step.
    pub dt_limiting_layer: String,
    /// Time step, s.
    pub dt_s: f64,
    /// `fd`.
    pub engine: &'static str,
    /// Highest frequency resolved, Hz.
    pub f_max_hz: f64,
    /// `[soil.grid] kind`.
    pub grid: soil::GridKind,
    /// Nodes along x, y, depth.
    pub grid_nodes: [usize; 3],
    /// Grid spacing, m.
    pub h_m: f64,
    /// Estimated memory, bytes.
    pub memory_bytes: usize,
    /// Estimated memory per cell, bytes.
    pub memory_bytes_per_cell: f64,
    /// Spatial order.
    pub order: u32,
    /// The pavement region of local time stepping, if any.
    pub pavement_region: Option<RegionDerived>,
    /// Why the pavement region is not carried, if it is not.
    pub pavement_region_not_carried: Option<String>,
    /// Each layer's resolution.
    pub points_per_wavelength: Vec<LayerDerived>,
    /// Substeps per coupling window.
    pub substeps_per_window: usize,
    /// Global or local.
    pub time_stepping: soil::TimeStepping,
    /// Time steps of all passes together.
    pub total_steps: f64,
    /// Cell updates of the same scenario on the uniform grid (NaN, written
    /// null, where it has no plan).
    pub uniform_cell_updates: f64,
}

/// One grid block.
#[derive(Debug, Clone, Serialize)]
pub struct BlockDerived {
    /// Absorbing cells in the block.
    pub absorbing_cells: usize,
    /// Bottom depth, m.
    pub bottom_m: f64,
    /// Cells.
    pub cells: usize,
    /// Layer setting the block's own stable step.
    pub dt_limiting_layer: String,
    /// The block's own stable step, s.
    pub dt_max_s: f64,
    /// The block's step, s.
    pub dt_s: f64,
    /// Spacing, m.
    pub h_m: f64,
    /// Memory, bytes.
    pub memory_bytes: usize,
    /// Smallest points per shear wavelength in the block.
    pub min_points_per_wavelength: f64,
    /// Nodes along x, y, depth.
    pub nodes: [usize; 3],
    /// Top depth, m.
    pub top_m: f64,
}

/// The pavement region of local time stepping.
#[derive(Debug, Clone, Serialize)]
pub struct RegionDerived {
    /// Cells.
    pub cells: usize,
    /// Depth, m.
    pub depth_m: f64,
    /// Layer setting its step.
    pub dt_limiting_layer: String,
    /// Its own stable step, s.
    pub dt_max_s: f64,
    /// Its step, s.
    pub dt_s: f64,
    /// Substeps per step of the top block.
    pub substeps: usize,
    /// x range, m.
    pub x_range_m: [f64; 2],
}

/// One layer's resolution.
#[derive(Debug, Clone, Serialize)]
pub struct LayerDerived {
    /// Layer name.
    pub layer: String,
    /// Points per shear wavelength at f_max.
    pub points_per_wavelength: f64,
    /// Shear speed, m/s.
    pub vs_m_s: f64,
}

/// The FD ground's calibrated wall time.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FdCost {
    /// The kernel's speed here, Mcell/s.
    pub calibration_mcells_per_s: f64,
    /// The ground's wall time of all passes, s.
    pub estimated_soil_wall_s: f64,
}

/// The layered engine's derived numbers.
#[derive(Debug, Clone, Serialize)]
pub struct LayeredDerived {
    /// Its cost per pass.
    pub cost: LayeredCostDerived,
    /// The constant-Q damping ratio of every layer.
    pub damping_ratio_constant_q: f64,
    /// `layered`.
    pub engine: &'static str,
    /// Highest frequency, Hz.
    pub f_max_hz: f64,
    /// Frequencies per pass (one eigenproblem each).
    pub frequencies: usize,
    /// Layers (the last a half-space).
    pub layers: usize,
    /// Whether the pavement is spread over the whole surface.
    pub pavement_spread_over_whole_surface: bool,
    /// Load samples per wheel.
    pub samples_per_wheel: usize,
    /// Sublayers at f_max.
    pub sublayers_at_f_max: usize,
}

/// The layered engine's timed cost (null without calibration).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LayeredCostDerived {
    /// One eigenproblem at f_max, s.
    pub eigen_s_at_f_max: Option<f64>,
    /// The eigenproblems of a pass, s.
    pub estimated_soil_wall_s: Option<f64>,
}

/// `v` as serde_json writes it (`30.0` for 30 km/h, where `{}` writes
/// `30`): the text report's numbers as the JSON has them.
pub fn js<T: Serialize>(v: T) -> String {
    serde_json::to_string(&v).unwrap_or_default()
}
