/* A quarter-car (2 DOF) as an FMI 2.0 co-simulation FMU, for roadvib's
 * tests: one axle with two tyres (left, right) on one unsprung mass, body
 * bounce over axle hop, in absolute coordinates with gravity (z up, metres
 * from the unloaded geometry over a road at height 0), so that its static
 * tyre loads only appear by letting it settle.
 *
 * It integrates with classical Runge-Kutta (RK4), SUBSTEPS per communication
 * step: a different integrator from roadvib's own Newmark scheme, so the
 * comparison between the two is a real one. With canInterpolateInputs the
 * road heights ramp linearly over the step from their derivatives.
 *
 * Test hooks (parameters): with crash_above_m > 0 a step that starts with a
 * road input above that height (m) raises SIGSEGV; with error_above_m > 0
 * it returns fmi2Error instead. Both fire on the obstacle, in mid-pass,
 * whatever time the master spent settling the model before.
 */
#include "fmi2_minimal.h"

#include <signal.h>
#include <string.h>

#define SUBSTEPS 10
#define GUID "{5b1f2c8e-roadvib-quarter-car-fmi2}"

enum {
    VR_M_S, VR_M_U, VR_K_S, VR_C_S, VR_K_T, VR_G, VR_LIFT_OFF, VR_CRASH_ABOVE, VR_ERROR_ABOVE,
    VR_ROAD_L, VR_ROAD_R, VR_FORCE_L, VR_FORCE_R, VR_Z_S, VR_Z_U, N_VR
};

typedef struct {
    double v[N_VR];
    double dr[2];   /* road height derivatives, m/s */
    double x[4];    /* z_s, v_s, z_u, v_u */
    double time;
    const fmi2CallbackFunctions *cb;
} Model;

#include "../quarter_car_model.h"

static double tyre(const Model *m, double road, double z_u) {
    return tyre_force(m->v, road - z_u);
}

/* State derivative at road heights rl, rr. */
static void deriv(const Model *m, const double *x, double rl, double rr, double *dx) {
    rates(m->v, x, tyre(m, rl, x[2]) + tyre(m, rr, x[2]), dx);
}

static void outputs(Model *m) {
    m->v[VR_FORCE_L] = tyre(m, m->v[VR_ROAD_L], m->x[2]);
    m->v[VR_FORCE_R] = tyre(m, m->v[VR_ROAD_R], m->x[2]);
    m->v[VR_Z_S] = m->x[0];
    m->v[VR_Z_U] = m->x[2];
}

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resources, const fmi2CallbackFunctions *cb,
                                          fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) {
        if (cb && cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "error",
                                         "wrong FMU type or GUID");
        return NULL;
    }
    Model *m = cb->allocateMemory(1, sizeof(Model));
    if (!m) return NULL;
    m->cb = cb;
    start_values(m->v);
    m->v[VR_CRASH_ABOVE] = -1.0; /* the crash hook off too */
    return m;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Model *m = c;
    if (m) m->cb->freeMemory(m);
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                                           fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    ((Model *)c)->time = start;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = c;
    /* over the mean initial road */
    unloaded_state(m->x, 0.5 * (m->v[VR_ROAD_L] + m->v[VR_ROAD_R]));
    outputs(m);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Real value[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return fmi2Error;
        m->v[vr[i]] = value[i];
        /* A new input value starts a new ramp only with its derivative. */
        if (vr[i] == VR_ROAD_L) m->dr[0] = 0.0;
        if (vr[i] == VR_ROAD_R) m->dr[1] = 0.0;
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   fmi2Real value[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return fmi2Error;
        value[i] = m->v[vr[i]];
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t n, const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (order[i] != 1) return fmi2Error;
        if (vr[i] == VR_ROAD_L) m->dr[0] = value[i];
        else if (vr[i] == VR_ROAD_R) m->dr[1] = value[i];
        else return fmi2Error;
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior) {
    (void)noPrior;
    Model *m = c;
    double rl0 = m->v[VR_ROAD_L], rr0 = m->v[VR_ROAD_R];
    double top = rl0 > rr0 ? rl0 : rr0;
    if (m->v[VR_CRASH_ABOVE] > 0.0 && top > m->v[VR_CRASH_ABOVE]) raise(SIGSEGV);
    if (m->v[VR_ERROR_ABOVE] > 0.0 && top > m->v[VR_ERROR_ABOVE]) {
        m->cb->logger(m->cb->componentEnvironment, "quarter_car", fmi2Error, "error",
                      "error_above_m reached");
        return fmi2Error;
    }
    double dt = h / SUBSTEPS;
    for (int s = 0; s < SUBSTEPS; s++) {
        double ta = s * dt, tm = ta + 0.5 * dt, tb = ta + dt;
        double k1[4], k2[4], k3[4], k4[4], y[4];
        deriv(m, m->x, rl0 + m->dr[0] * ta, rr0 + m->dr[1] * ta, k1);
        for (int i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * dt * k1[i];
        deriv(m, y, rl0 + m->dr[0] * tm, rr0 + m->dr[1] * tm, k2);
        for (int i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * dt * k2[i];
        deriv(m, y, rl0 + m->dr[0] * tm, rr0 + m->dr[1] * tm, k3);
        for (int i = 0; i < 4; i++) y[i] = m->x[i] + dt * k3[i];
        deriv(m, y, rl0 + m->dr[0] * tb, rr0 + m->dr[1] * tb, k4);
        for (int i = 0; i < 4; i++)
            m->x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    /* The inputs as ramped to the step's end, so the outputs are those of
     * the end point. */
    m->v[VR_ROAD_L] = rl0 + m->dr[0] * h;
    m->v[VR_ROAD_R] = rr0 + m->dr[1] * h;
    m->time = t + h;
    outputs(m);
    return fmi2OK;
}
