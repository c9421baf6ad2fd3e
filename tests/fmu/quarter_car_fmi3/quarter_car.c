/* A quarter-car (2 DOF) as an FMI 3.0 co-simulation FMU, for roadvib's
 * tests: the same model as ../quarter_car (FMI 2.0), one axle with two
 * tyres (left, right) on one unsprung mass, body bounce over axle hop, in
 * absolute coordinates with gravity (z up, metres from the unloaded
 * geometry over a road at height 0), so that its static tyre loads only
 * appear by letting it settle.
 *
 * It integrates with classical Runge-Kutta (RK4), SUBSTEPS per communication
 * step. FMI 3.0 has no input derivatives: with providesIntermediateUpdate it
 * asks the importer for its inputs at every Runge-Kutta stage time through
 * the intermediate update callback (without the callback it holds them).
 *
 * Two ways to take the road (parameter deflection_input):
 *   0: the inputs road_left_m, road_right_m are the road heights under the
 *      tyres, m, z up; the tyre deflection is road - axle_z_m;
 *   1: the inputs tyre_deflection_left_m, tyre_deflection_right_m are the
 *      deflections themselves, m, positive compressing the tyre, which the
 *      importer makes from the road and the output axle_z_m.
 *
 * Test hook (parameter): with error_above_m > 0 a step that starts with a
 * road input above that height (m) returns fmi3Error.
 */
#include "fmi3_minimal.h"

#include <stdlib.h>
#include <string.h>

#define SUBSTEPS 10
#define TOKEN "{9d3c0a41-roadvib-quarter-car-fmi3}"

enum {
    VR_TIME, VR_M_S, VR_M_U, VR_K_S, VR_C_S, VR_K_T, VR_G, VR_LIFT_OFF, VR_DEFLECTION_INPUT,
    VR_ERROR_ABOVE, VR_ROAD_L, VR_ROAD_R, VR_DEFL_L, VR_DEFL_R, VR_FORCE_L, VR_FORCE_R, VR_Z_S,
    VR_Z_U, N_VR
};

typedef struct {
    double v[N_VR];
    double x[4]; /* z_s, v_s, z_u, v_u */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    fmi3IntermediateUpdateCallback update;
} Model;

#include "../quarter_car_model.h"

/* Tyre deflection (m, positive compressed) of wheel w (0 left, 1 right)
 * with the axle at z_u. */
static double deflection(const Model *m, int w, double z_u) {
    if (m->v[VR_DEFLECTION_INPUT] != 0.0) return m->v[VR_DEFL_L + w];
    return m->v[VR_ROAD_L + w] - z_u;
}

static double tyre(const Model *m, int w, double z_u) {
    return tyre_force(m->v, deflection(m, w, z_u));
}

/* State derivative at the inputs now in m->v. */
static void deriv(const Model *m, const double *x, double *dx) {
    rates(m->v, x, tyre(m, 0, x[2]) + tyre(m, 1, x[2]), dx);
}

static void outputs(Model *m) {
    m->v[VR_FORCE_L] = tyre(m, 0, m->x[2]);
    m->v[VR_FORCE_R] = tyre(m, 1, m->x[2]);
    m->v[VR_Z_S] = m->x[0];
    m->v[VR_Z_U] = m->x[2];
}

/* Asks the importer for the inputs at time t (an intermediate update). */
static void inputs_at(Model *m, double t) {
    if (!m->update) return;
    fmi3Boolean early = fmi3False;
    fmi3Float64 early_time = t;
    m->update(m->env, t, fmi3True, fmi3False, fmi3False, fmi3False, &early, &early_time);
}

FMI3_EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

FMI3_EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)earlyReturnAllowed;
    (void)required; (void)nRequired;
    if (token == NULL || strcmp(token, TOKEN) != 0 || eventModeUsed) {
        if (log) log(env, fmi3Error, "error", "wrong instantiation token, or event mode asked for");
        return NULL;
    }
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->env = env;
    m->log = log;
    m->update = update;
    start_values(m->v);
    return m;
}

FMI3_EXPORT void fmi3FreeInstance(fmi3Instance c) { free(c); }

FMI3_EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDefined,
                                                   fmi3Float64 tol, fmi3Float64 start,
                                                   fmi3Boolean stopDefined, fmi3Float64 stop) {
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    ((Model *)c)->v[VR_TIME] = start;
    return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Model *m = c;
    /* over the mean initial road, or over height 0 when the road is not
     * known (deflection inputs) */
    double r = m->v[VR_DEFLECTION_INPUT] != 0.0 ? 0.0 : 0.5 * (m->v[VR_ROAD_L] + m->v[VR_ROAD_R]);
    unloaded_state(m->x, r);
    outputs(m);
    return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
FMI3_EXPORT fmi3Status fmi3Reset(fmi3Instance c) { (void)c; return fmi3Error; }

FMI3_EXPORT fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                      const fmi3Float64 value[], size_t nValues) {
    Model *m = c;
    if (nValues != n) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_TIME || vr[i] >= N_VR) return fmi3Error;
        m->v[vr[i]] = value[i];
    }
    return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                      fmi3Float64 value[], size_t nValues) {
    Model *m = c;
    if (nValues != n) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return fmi3Error;
        value[i] = m->v[vr[i]];
    }
    return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h,
                                  fmi3Boolean noPrior, fmi3Boolean *eventHandlingNeeded,
                                  fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                                  fmi3Float64 *lastSuccessfulTime) {
    (void)noPrior;
    Model *m = c;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = t;
    double top = m->v[VR_ROAD_L] > m->v[VR_ROAD_R] ? m->v[VR_ROAD_L] : m->v[VR_ROAD_R];
    if (m->v[VR_ERROR_ABOVE] > 0.0 && top > m->v[VR_ERROR_ABOVE]) {
        if (m->log) m->log(m->env, fmi3Error, "error", "error_above_m reached");
        return fmi3Error;
    }
    double dt = h / SUBSTEPS;
    for (int s = 0; s < SUBSTEPS; s++) {
        double ta = t + s * dt, tm = ta + 0.5 * dt, tb = ta + dt;
        double k1[4], k2[4], k3[4], k4[4], y[4];
        inputs_at(m, ta);
        deriv(m, m->x, k1);
        inputs_at(m, tm);
        for (int i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * dt * k1[i];
        deriv(m, y, k2);
        for (int i = 0; i < 4; i++) y[i] = m->x[i] + 0.5 * dt * k2[i];
        deriv(m, y, k3);
        inputs_at(m, tb);
        for (int i = 0; i < 4; i++) y[i] = m->x[i] + dt * k3[i];
        deriv(m, y, k4);
        for (int i = 0; i < 4; i++)
            m->x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    /* The inputs now are those at the step's end (the last update), so the
     * outputs are those of the end point. */
    m->v[VR_TIME] = t + h;
    *lastSuccessfulTime = t + h;
    outputs(m);
    return fmi3OK;
}
