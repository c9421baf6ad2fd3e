//! Half-car (4 DOF), exactly as physics.md section 3: `X = [z_s, theta, z_u1,
//! z_u2]` with `theta` positive nose up, K and C assembled from
//! `a1 = [1, l1, -1, 0]` and `a2 = [1, -l2, 0, -1]`.

use super::planar::{PlanarAxle, PlanarDof, planar_assembly};
use super::{Assembly, AxleParams, BodyParams, ModelKind, RideModel};

/// Half-car parameters (front axle ahead of, rear behind the centre of gravity).
#[derive(Debug, Clone)]
pub struct HalfCar {
    /// Body: mass and pitch inertia.
    pub body: BodyParams,
    /// Front axle (`cg_offset_m = l1 > 0`).
    pub front: AxleParams,
    /// Rear axle (`cg_offset_m = -l2 < 0`).
    pub rear: AxleParams,
}

impl RideModel for HalfCar {
    fn kind(&self) -> ModelKind {
        ModelKind::HalfCar
    }

    fn assemble(&self) -> Assembly {
        let l1 = self.front.cg_offset_m;
        let l2 = -self.rear.cg_offset_m;
        let dofs = [
            PlanarDof::translation("z_s", self.body.mass_kg),
            PlanarDof::rotation("theta", self.body.pitch_inertia_kg_m2.unwrap_or(0.0)),
            PlanarDof::translation("z_u1", self.front.unsprung_mass_kg),
            PlanarDof::translation("z_u2", self.rear.unsprung_mass_kg),
        ];
        let axles = [
            PlanarAxle {
                params: &self.front,
                element: &[(0, 1.0), (1, l1), (2, -1.0)],
                unsprung_dof: 2,
            },
            PlanarAxle {
                params: &self.rear,
                element: &[(0, 1.0), (1, -l2), (3, -1.0)],
                unsprung_dof: 3,
            },
        ];
        planar_assembly(&dofs, &axles)
    }
}
