//! The planar (quarter-car and half-car) models' shared assembly: a diagonal
//! mass matrix over the listed DOFs, one suspension element per axle and the
//! axle's wheels on its single unsprung DOF.

use nalgebra::{DMatrix, DVector};

use super::{Assembly, AxleParams, Side, WheelGeometry, add_element};

/// One degree of freedom of a planar model.
pub(crate) struct PlanarDof {
    /// DOF name (e.g. `z_s`, `theta`).
    name: &'static str,
    /// Whether the DOF is a vertical translation (m) rather than a rotation (rad).
    translational: bool,
    /// Its diagonal mass entry, kg (translation) or kg m^2 (rotation).
    mass: f64,
}

impl PlanarDof {
    /// A vertical translation (m) of mass `mass_kg` (kg).
    pub fn translation(name: &'static str, mass_kg: f64) -> PlanarDof {
        PlanarDof {
            name,
            translational: true,
            mass: mass_kg,
        }
    }

    /// A rotation (rad) of moment of inertia `inertia_kg_m2` (kg m^2).
    pub fn rotation(name: &'static str, inertia_kg_m2: f64) -> PlanarDof {
        PlanarDof {
            name,
            translational: false,
            mass: inertia_kg_m2,
        }
    }
}

/// One axle of a planar model.
pub(crate) struct PlanarAxle<'a> {
    /// The axle's parameters (whole axle).
    pub params: &'a AxleParams,
    /// The DOF combination `a^T X` its suspension spring and damper act on,
    /// as (DOF, coefficient) pairs.
    pub element: &'a [(usize, f64)],
    /// The unsprung DOF its tyres act on.
    pub unsprung_dof: usize,
}

/// Assembles a planar model from its DOFs and its axles (front first): the
/// suspension stiffness (N/m) and damping (N s/m) of each axle added in
/// axle order, the mass matrix diagonal in DOF order, and the wheels of each
/// axle (see [`planar_axle_wheels`]).
pub(crate) fn planar_assembly(dofs: &[PlanarDof], axles: &[PlanarAxle]) -> Assembly {
    let n = dofs.len();
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    for axle in axles {
        add_element(&mut k, axle.element, axle.params.suspension_stiffness_n_m);
        add_element(&mut c, axle.element, axle.params.suspension_damping_n_s_m);
    }
    let mass = DMatrix::from_diagonal(&DVector::from_vec(dofs.iter().map(|d| d.mass).collect()));
    let mut asm = Assembly {
        dof_names: dofs.iter().map(|d| d.name.to_string()).collect(),
        translational: dofs.iter().map(|d| d.translational).collect(),
        mass,
        damping: c,
        suspension_stiffness: k,
        wheels: vec![],
        wheel_dof: vec![],
        wheel_tyre_stiffness_n_m: vec![],
    };
    for (i, axle) in axles.iter().enumerate() {
        planar_axle_wheels(&mut asm, i, axle.params, axle.unsprung_dof);
    }
    asm
}

/// Pushes the wheels of one axle of a planar (quarter/half) model: two wheels
/// with half the tyre stiffness (N/m) each, or one wheel when the track is
/// zero.
fn planar_axle_wheels(asm: &mut Assembly, axle: usize, p: &AxleParams, dof: usize) {
    if p.track_m > 0.0 {
        for (side, x) in [
            (Side::Left, -0.5 * p.track_m),
            (Side::Right, 0.5 * p.track_m),
        ] {
            asm.wheels.push(WheelGeometry {
                axle,
                x_offset_m: x,
                y_offset_m: p.cg_offset_m,
                side,
            });
            asm.wheel_dof.push(dof);
            asm.wheel_tyre_stiffness_n_m
                .push(0.5 * p.tyre_stiffness_n_m);
        }
    } else {
        asm.wheels.push(WheelGeometry {
            axle,
            x_offset_m: 0.0,
            y_offset_m: p.cg_offset_m,
            side: Side::Left,
        });
        asm.wheel_dof.push(dof);
        asm.wheel_tyre_stiffness_n_m.push(p.tyre_stiffness_n_m);
    }
}
