/* A Model Exchange only joint FMU (FMI 2.0 ME) with a state event, as hydraulic tools
 * export them: the joint's internal angle q follows the articulation angle with a lag,
 * der(q) = (theta - q) / tau, and the torque is M = c s + k q (resisting). Beyond
 * |q| = q_lock the end stop engages: mode = +-1 (a discrete state, changed only at the
 * state events z = q -+ q_lock) adds k_lock (q -+ q_lock), so M stays continuous.
 * Outputs torque_nm, q_rad (a state) and mode; events counted in n_events. The FMU state
 * (get/set, for the master's sessions) is a copy of the instance. */
#define HAVE_INTEGER
#define HAVE_EXIT_INIT
#define HAVE_FMU_STATE
#include "test_fmu.h"

enum { VR_THETA, VR_S, VR_M, VR_Q, VR_C, VR_K, VR_TAU, VR_QLOCK, VR_KLOCK, VR_DQ, NR };
enum { VI_MODE, VI_EVENTS, NI };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; int i[NI]; double t; } Comp;

static void eval(Comp *c) {
    double q = c->r[VR_Q], ql = c->r[VR_QLOCK];
    int mode = c->i[VI_MODE];
    c->r[VR_DQ] = (c->r[VR_THETA] - q) / c->r[VR_TAU];
    c->r[VR_M] = c->r[VR_C] * c->r[VR_S] + c->r[VR_K] * q + mode * c->r[VR_KLOCK] * (q - mode * ql);
}
static int mode_of(double q, double ql) { return q > ql ? 1 : (q < -ql ? -1 : 0); }
/* at a state event q sits on +-q_lock (to the solver's tolerance): the direction decides */
static int mode_at_event(Comp *c) {
    eval(c);
    double q = c->r[VR_Q], ql = c->r[VR_QLOCK], dq = c->r[VR_DQ], eps = 1e-9 * (fabs(ql) + 1e-12);
    if (q > ql - (dq > 0 ? eps : -eps)) return 1;
    if (q < -ql + (dq < 0 ? eps : -eps)) return -1;
    return 0;
}

static void defaults(Comp *c) {
    c->r[VR_TAU] = 0.01; c->r[VR_QLOCK] = 1e9;
}
ME_INSTANTIATE
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = comp;
    c->i[VI_MODE] = mode_of(c->r[VR_Q], c->r[VR_QLOCK]);
    eval(c);
    return fmi2OK;
}
GET_REAL_EVAL
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NR || vr[k] == VR_M || vr[k] == VR_Q || vr[k] == VR_DQ) return fmi2Error;
        ((Comp *)comp)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] >= NI) return fmi2Error; v[k] = ((Comp *)comp)->i[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
ME_ONE_STATE(Comp, c->r[VR_Q])
fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Comp *c = comp; eval(c); dx[0] = c->r[VR_DQ]; return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) {
    Comp *c = comp;
    z[0] = c->r[VR_Q] - c->r[VR_QLOCK];
    z[1] = c->r[VR_Q] + c->r[VR_QLOCK];
    return fmi2OK;
}
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    Comp *c = comp;
    int mode = mode_at_event(c);
    if (mode != c->i[VI_MODE]) { c->i[VI_MODE] = mode; c->i[VI_EVENTS]++; }
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSet, fmi2Boolean *enterEvent,
                                       fmi2Boolean *terminate) {
    *enterEvent = fmi2False; *terminate = fmi2False; return fmi2OK;
}
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    if (!*state) *state = malloc(sizeof(Comp));
    if (!*state) return fmi2Error;
    memcpy(*state, comp, sizeof(Comp));
    return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    if (!state) return fmi2Error;
    memcpy(comp, state, sizeof(Comp));
    return fmi2OK;
}
fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    if (state && *state) { free(*state); *state = NULL; }
    return fmi2OK;
}
