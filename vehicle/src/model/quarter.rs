//! Quarter-car (2 DOF): body bounce `z_s` over one axle hop `z_u`.
//!
//! The quarter-car here is one axle of a planar vehicle: its sprung mass is
//! the body share carried by that axle. With `track_m > 0` its load is shared
//! by two wheels at `+-track/2` (each with half the tyre stiffness, for the
//! soil); with `track_m = 0` it is a single wheel on the vehicle centre line
//! that rolls on the left roughness track.

use super::planar::{PlanarAxle, PlanarDof, planar_assembly};
use super::{Assembly, AxleParams, BodyParams, ModelKind, RideModel};

/// Quarter-car parameters. DOFs: `[z_s, z_u]` (m, from static equilibrium).
#[derive(Debug, Clone)]
pub struct QuarterCar {
    /// Sprung mass.
    pub body: BodyParams,
    /// The single axle.
    pub axle: AxleParams,
}

impl RideModel for QuarterCar {
    fn kind(&self) -> ModelKind {
        ModelKind::QuarterCar
    }

    fn assemble(&self) -> Assembly {
        let dofs = [
            PlanarDof::translation("z_s", self.body.mass_kg),
            PlanarDof::translation("z_u", self.axle.unsprung_mass_kg),
        ];
        let axle = PlanarAxle {
            params: &self.axle,
            element: &[(0, 1.0), (1, -1.0)],
            unsprung_dof: 1,
        };
        planar_assembly(&dofs, &[axle])
    }
}
