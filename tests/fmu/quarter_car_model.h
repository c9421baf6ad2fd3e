/* The quarter-car's model, shared by the FMI 2.0 FMU (quarter_car/) and
 * the FMI 3.0 FMU (quarter_car_fmi3/) so that both integrate the same
 * equations: the start values of its parameters, the tyre law and the state
 * derivative. Each FMU includes it after its own enum of value references,
 * in which both name the model's parameters alike (VR_M_S, VR_K_T, ...).
 */
#ifndef ROADVIB_QUARTER_CAR_MODEL_H
#define ROADVIB_QUARTER_CAR_MODEL_H

/* Start values: the front axle of the Volvo FL6 (physics.md section 3)
 * with its body share, as scenarios/vehicles/quarter-car.toml; the error
 * hook off. */
static inline void start_values(double *v) {
    v[VR_M_S] = 2573.9;
    v[VR_M_U] = 400.0;
    v[VR_K_S] = 0.32e6;
    v[VR_C_S] = 10050.0;
    v[VR_K_T] = 1.5e6;
    v[VR_G] = 9.81;
    v[VR_ERROR_ABOVE] = -1.0;
}

/* One tyre's force (N; each tyre has half the axle's stiffness) at the
 * deflection d (m, positive compressed): none in tension with lift_off. */
static inline double tyre_force(const double *v, double d) {
    double p = 0.5 * v[VR_K_T] * d;
    if (v[VR_LIFT_OFF] != 0.0 && p < 0.0) p = 0.0;
    return p;
}

/* The derivative dx of the state x = (z_s, v_s, z_u, v_u) with the force p
 * (N) of both tyres on the axle. */
static inline void rates(const double *v, const double *x, double p, double *dx) {
    double fs = v[VR_K_S] * (x[0] - x[2]) + v[VR_C_S] * (x[1] - x[3]);
    dx[0] = x[1];
    dx[1] = (-fs - v[VR_M_S] * v[VR_G]) / v[VR_M_S];
    dx[2] = x[3];
    dx[3] = (fs + p - v[VR_M_U] * v[VR_G]) / v[VR_M_U];
}

/* Unloaded springs over the road height r (m): both masses at r, at rest
 * (not the static equilibrium, which the importer finds by letting the
 * model settle). */
static inline void unloaded_state(double *x, double r) {
    x[0] = r;
    x[1] = 0.0;
    x[2] = r;
    x[3] = 0.0;
}

#endif
