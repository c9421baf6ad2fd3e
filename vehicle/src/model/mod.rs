//! The assembled vehicle: parameters, wheel geometry, the M, C, K matrices of
//! its ride model and its static wheel loads.
//!
//! Every model shares one description: a set of degrees of freedom (DOFs),
//! suspension elements (spring + damper acting along a DOF combination
//! `a^T X`), and wheels, each a linear tyre spring between one unsprung DOF
//! and the road under that wheel. Half-car and quarter-car axles have two
//! wheels (left and right, at `-track/2` and `+track/2`), each carrying half
//! the axle's tyre stiffness on the axle's single unsprung DOF, so the axle
//! load is shared equally by its two wheels on a flat road and each wheel
//! can still see its own wheel track.

mod full;
mod half;
mod planar;
mod quarter;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{ValidationError, finite, non_negative, positive};

pub use full::FullCar;
pub use half::HalfCar;
pub use quarter::QuarterCar;

/// Which ride model a vehicle uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// 2 DOF: body bounce over one axle hop (one axle; see [`QuarterCar`]).
    QuarterCar,
    /// 4 DOF: body bounce, pitch, front and rear axle hop (physics.md section 3).
    HalfCar,
    /// 7 DOF: body bounce, pitch, roll and four wheel hops.
    FullCar,
}

impl ModelKind {
    /// The name used in vehicle files (`quarter-car`, `half-car`, `full-car`).
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::QuarterCar => "quarter-car",
            ModelKind::HalfCar => "half-car",
            ModelKind::FullCar => "full-car",
        }
    }
}

/// The tyre-road contact law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactLaw {
    /// Linear tyre spring: the tyre may pull on the road (negative load), as in
    /// the seed's model and the FRF solution.
    Linear,
    /// No tension: a wheel whose load would become negative leaves the road and
    /// carries zero load until it lands again.
    #[default]
    Unilateral,
}

/// The side of the vehicle a wheel is on. It selects the wheel track of the
/// road roughness (left or right profile) the wheel rolls on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Left-hand side, lateral offset `x_offset_m <= 0`.
    Left,
    /// Right-hand side, lateral offset `x_offset_m > 0`.
    Right,
}

/// Where a wheel is on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WheelGeometry {
    /// Index of the axle the wheel belongs to (0-based, 0 = front axle).
    pub axle: usize,
    /// Lateral offset from the vehicle centre line, m (positive to the right,
    /// i.e. towards +x when the vehicle drives in +y).
    pub x_offset_m: f64,
    /// Longitudinal offset from the centre of gravity, m (positive ahead).
    pub y_offset_m: f64,
    /// Side of the vehicle, which selects the roughness wheel track.
    pub side: Side,
}

/// Body (sprung mass) parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyParams {
    /// Sprung mass, kg.
    pub mass_kg: f64,
    /// Pitch moment of inertia about the centre of gravity, kg m^2
    /// (half-car and full car).
    pub pitch_inertia_kg_m2: Option<f64>,
    /// Roll moment of inertia about the centre of gravity, kg m^2 (full car).
    pub roll_inertia_kg_m2: Option<f64>,
}

/// Axle parameters. All values are for the whole axle (both wheels together);
/// the full car gives each of its two corners half of each.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxleParams {
    /// Axle name, e.g. `front`.
    pub name: String,
    /// Longitudinal offset of the axle from the centre of gravity, m (positive ahead).
    pub cg_offset_m: f64,
    /// Track width, m: wheels at `-track/2` (left) and `+track/2` (right).
    pub track_m: f64,
    /// Unsprung mass of the axle, kg.
    pub unsprung_mass_kg: f64,
    /// Suspension stiffness of the axle, N/m.
    pub suspension_stiffness_n_m: f64,
    /// Suspension (viscous) damping of the axle, N s/m.
    pub suspension_damping_n_s_m: f64,
    /// Tyre stiffness of the axle (both tyres together), N/m.
    pub tyre_stiffness_n_m: f64,
}

/// The matrices and wheel map of a ride model, in deviation from static
/// equilibrium: `M X'' + C X' + K_s X = sum_w e_u(w) (P_w - P_w,static)`.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// Names of the DOFs, in order (e.g. `z_s`, `theta`, `z_u1`, `z_u2`).
    pub dof_names: Vec<String>,
    /// Whether each DOF is a vertical translation (m) rather than a rotation (rad).
    pub translational: Vec<bool>,
    /// Mass matrix (kg, kg m^2).
    pub mass: DMatrix<f64>,
    /// Suspension damping matrix.
    pub damping: DMatrix<f64>,
    /// Suspension stiffness matrix, tyres excluded.
    pub suspension_stiffness: DMatrix<f64>,
    /// Wheel geometry, one entry per wheel.
    pub wheels: Vec<WheelGeometry>,
    /// Unsprung DOF index each wheel's tyre acts on.
    pub wheel_dof: Vec<usize>,
    /// Tyre stiffness of each wheel, N/m.
    pub wheel_tyre_stiffness_n_m: Vec<f64>,
}

/// A ride model: anything that can assemble its [`Assembly`] (M, C, K and the
/// wheel map). Implemented by [`QuarterCar`], [`HalfCar`] and [`FullCar`].
pub trait RideModel {
    /// Which model this is.
    fn kind(&self) -> ModelKind;
    /// Assembles matrices and the wheel map. Parameters are assumed valid.
    fn assemble(&self) -> Assembly;
}

/// Adds a spring-like element of coefficient `k` acting on `a^T X` to `m`:
/// `m += k a a^T`, with `a` given sparsely as (DOF, coefficient) pairs.
pub(crate) fn add_element(m: &mut DMatrix<f64>, a: &[(usize, f64)], k: f64) {
    for &(i, ai) in a {
        for &(j, aj) in a {
            m[(i, j)] += k * ai * aj;
        }
    }
}

/// An assembled, validated vehicle.
#[derive(Debug, Clone)]
pub struct Vehicle {
    name: String,
    kind: ModelKind,
    default_contact: ContactLaw,
    body: BodyParams,
    axles: Vec<AxleParams>,
    asm: Assembly,
    /// K including every tyre (linear contact).
    stiffness: DMatrix<f64>,
    static_wheel_n: Vec<f64>,
}

impl Vehicle {
    /// Validates the parameters and assembles the vehicle. Key paths in errors
    /// are those of the vehicle file (`body.mass_kg`, `axle[1].track_m`, ...).
    pub fn new(
        name: &str,
        kind: ModelKind,
        default_contact: ContactLaw,
        body: BodyParams,
        axles: Vec<AxleParams>,
    ) -> Result<Vehicle, ValidationError> {
        validate(kind, &body, &axles)?;
        let asm = match kind {
            ModelKind::QuarterCar => QuarterCar {
                body: body.clone(),
                axle: axles[0].clone(),
            }
            .assemble(),
            ModelKind::HalfCar => HalfCar {
                body: body.clone(),
                front: axles[0].clone(),
                rear: axles[1].clone(),
            }
            .assemble(),
            ModelKind::FullCar => FullCar {
                body: body.clone(),
                front: axles[0].clone(),
                rear: axles[1].clone(),
            }
            .assemble(),
        };
        let mut stiffness = asm.suspension_stiffness.clone();
        for (w, &d) in asm.wheel_dof.iter().enumerate() {
            stiffness[(d, d)] += asm.wheel_tyre_stiffness_n_m[w];
        }
        // Static equilibrium: K x0 = gravity loads (down) on translational DOFs;
        // the body DOFs are at the centre of gravity, so gravity has no moment.
        let n = asm.dof_names.len();
        let gravity = DVector::from_fn(n, |i, _| {
            if asm.translational[i] {
                -asm.mass[(i, i)] * crate::G_M_S2
            } else {
                0.0
            }
        });
        let x0 = stiffness.clone().lu().solve(&gravity).ok_or_else(|| {
            ValidationError::new(
                "axle",
                "a singular stiffness matrix",
                "a statically stable vehicle",
            )
        })?;
        let static_wheel_n = asm
            .wheel_dof
            .iter()
            .zip(&asm.wheel_tyre_stiffness_n_m)
            .map(|(&d, &kt)| -kt * x0[d])
            .collect();
        Ok(Vehicle {
            name: name.to_string(),
            kind,
            default_contact,
            body,
            axles,
            asm,
            stiffness,
            static_wheel_n,
        })
    }

    /// Parses and validates a vehicle file (see [`crate::file`]).
    pub fn from_toml_str(text: &str) -> Result<Vehicle, crate::VehicleFileError> {
        crate::file::VehicleFile::parse(text)?.build()
    }

    /// Vehicle name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Ride model kind.
    pub fn model_kind(&self) -> ModelKind {
        self.kind
    }
    /// Contact law given in the vehicle file (unilateral when not given).
    pub fn default_contact(&self) -> ContactLaw {
        self.default_contact
    }
    /// Number of axles.
    pub fn axle_count(&self) -> usize {
        self.axles.len()
    }
    /// Axle names, front first.
    pub fn axle_names(&self) -> Vec<&str> {
        self.axles.iter().map(|a| a.name.as_str()).collect()
    }
    /// Axle parameters, front first.
    pub fn axles(&self) -> &[AxleParams] {
        &self.axles
    }
    /// Body parameters.
    pub fn body(&self) -> &BodyParams {
        &self.body
    }
    /// Static wheel loads, N (>= 0, pushing down on the road), one per wheel.
    pub fn static_wheel_loads_n(&self) -> &[f64] {
        &self.static_wheel_n
    }
    /// Static axle loads, N, front first (sum of the axle's static wheel loads).
    pub fn static_axle_loads_n(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.axles.len()];
        for (w, g) in self.asm.wheels.iter().enumerate() {
            out[g.axle] += self.static_wheel_n[w];
        }
        out
    }
    /// Total mass (sprung plus all unsprung), kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.body.mass_kg + self.axles.iter().map(|a| a.unsprung_mass_kg).sum::<f64>()
    }
    /// Wheel geometry, one entry per wheel (axle by axle, left before right).
    pub fn wheels(&self) -> &[WheelGeometry] {
        &self.asm.wheels
    }
    /// DOF names in matrix order.
    pub fn dof_names(&self) -> &[String] {
        &self.asm.dof_names
    }
    /// Whether each DOF is a translation (m); otherwise a rotation (rad).
    pub fn dof_translational(&self) -> &[bool] {
        &self.asm.translational
    }
    /// Mass matrix M.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.asm.mass
    }
    /// Damping matrix C.
    pub fn damping_matrix(&self) -> &DMatrix<f64> {
        &self.asm.damping
    }
    /// Stiffness matrix K with every tyre in contact (linear model).
    pub fn stiffness_matrix(&self) -> &DMatrix<f64> {
        &self.stiffness
    }
    /// Suspension stiffness matrix, tyres excluded.
    pub fn suspension_stiffness_matrix(&self) -> &DMatrix<f64> {
        &self.asm.suspension_stiffness
    }
    /// Unsprung DOF index each wheel's tyre acts on.
    pub fn wheel_dof(&self) -> &[usize] {
        &self.asm.wheel_dof
    }
    /// Tyre stiffness of each wheel, N/m.
    pub fn wheel_tyre_stiffness_n_m(&self) -> &[f64] {
        &self.asm.wheel_tyre_stiffness_n_m
    }
    /// Undamped modes and damped poles (see [`crate::modes`]).
    pub fn modes(&self) -> crate::Modes {
        crate::modes::compute(self)
    }
}

fn validate(
    kind: ModelKind,
    body: &BodyParams,
    axles: &[AxleParams],
) -> Result<(), ValidationError> {
    positive("body.mass_kg", body.mass_kg)?;
    let needs_pitch = kind != ModelKind::QuarterCar;
    let needs_roll = kind == ModelKind::FullCar;
    match (needs_pitch, body.pitch_inertia_kg_m2) {
        (true, Some(v)) => {
            positive("body.pitch_inertia_kg_m2", v)?;
        }
        (true, None) => {
            return Err(ValidationError::new(
                "body.pitch_inertia_kg_m2",
                "missing",
                format!("required for model {}", kind.as_str()),
            ));
        }
        (false, Some(v)) => {
            return Err(ValidationError::new(
                "body.pitch_inertia_kg_m2",
                v,
                format!("not used by model {}: remove it", kind.as_str()),
            ));
        }
        (false, None) => {}
    }
    match (needs_roll, body.roll_inertia_kg_m2) {
        (true, Some(v)) => {
            positive("body.roll_inertia_kg_m2", v)?;
        }
        (true, None) => {
            return Err(ValidationError::new(
                "body.roll_inertia_kg_m2",
                "missing",
                "required for model full-car",
            ));
        }
        (false, Some(v)) => {
            return Err(ValidationError::new(
                "body.roll_inertia_kg_m2",
                v,
                format!("not used by model {}: remove it", kind.as_str()),
            ));
        }
        (false, None) => {}
    }
    let want = if kind == ModelKind::QuarterCar { 1 } else { 2 };
    if axles.len() != want {
        return Err(ValidationError::new(
            "axle",
            format!("{} axle(s)", axles.len()),
            format!(
                "exactly {want} [[axle]] table(s) for model {}",
                kind.as_str()
            ),
        ));
    }
    for (i, a) in axles.iter().enumerate() {
        let k = |f: &str| format!("axle[{i}].{f}");
        if a.name.trim().is_empty() {
            return Err(ValidationError::new(k("name"), "\"\"", "a non-empty name"));
        }
        finite(&k("cg_offset_m"), a.cg_offset_m)?;
        if kind == ModelKind::QuarterCar {
            non_negative(&k("track_m"), a.track_m)?;
        } else {
            positive(&k("track_m"), a.track_m)?;
        }
        positive(&k("unsprung_mass_kg"), a.unsprung_mass_kg)?;
        positive(&k("suspension_stiffness_n_m"), a.suspension_stiffness_n_m)?;
        non_negative(&k("suspension_damping_n_s_m"), a.suspension_damping_n_s_m)?;
        positive(&k("tyre_stiffness_n_m"), a.tyre_stiffness_n_m)?;
    }
    if want == 2 {
        // The centre of gravity must lie between the axles (front listed first).
        if axles[0].cg_offset_m <= 0.0 {
            return Err(ValidationError::new(
                "axle[0].cg_offset_m",
                axles[0].cg_offset_m,
                "> 0 (front axle, ahead of the centre of gravity)",
            ));
        }
        if axles[1].cg_offset_m >= 0.0 {
            return Err(ValidationError::new(
                "axle[1].cg_offset_m",
                axles[1].cg_offset_m,
                "< 0 (rear axle, behind the centre of gravity)",
            ));
        }
    }
    Ok(())
}
