/* A Model Exchange FMU (FMI 2.0 ME) that asks for a step event every n_every-th call of
 * fmi2CompletedIntegratorStep (issue 46: no test FMU ever asked for one; the Reference FMUs'
 * answer is always "no"). Its state x decays, der(x) = (u - x) / tau; each step event halves x
 * (valuesOfContinuousStatesChanged) and counts itself in n_events, so a master that ignores
 * the request writes another x(t) and another count. Outputs x, n_events, completed (the
 * calls of fmi2CompletedIntegratorStep). */
#define HAVE_INTEGER
#define HAVE_EXIT_INIT
#include "test_fmu.h"

enum { VR_U, VR_X, VR_TAU, VR_DX, NR };
enum { VI_EVERY, VI_EVENTS, VI_CALLS, NI };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; int i[NI]; double t;
                 int pending; } Comp;

static void defaults(Comp *c) {
    c->r[VR_X] = 1.0; c->r[VR_TAU] = 0.5; c->i[VI_EVERY] = 10;
}
ME_INSTANTIATE
static void eval(Comp *c) { c->r[VR_DX] = (c->r[VR_U] - c->r[VR_X]) / c->r[VR_TAU]; }
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) { eval(comp); return fmi2OK; }
GET_REAL_EVAL
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NR || vr[k] == VR_DX) return fmi2Error;
        ((Comp *)comp)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] >= NI) return fmi2Error; v[k] = ((Comp *)comp)->i[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VI_EVERY || v[k] < 1) return fmi2Error;
        ((Comp *)comp)->i[VI_EVERY] = v[k];
    }
    return fmi2OK;
}
ME_ONE_STATE(Comp, c->r[VR_X])
fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Comp *c = comp; eval(c); dx[0] = c->r[VR_DX]; return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) { return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    Comp *c = comp;
    int halve = c->pending;
    if (halve) { c->pending = 0; c->r[VR_X] *= 0.5; c->i[VI_EVENTS]++; }
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = halve ? fmi2True : fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSet, fmi2Boolean *enterEvent,
                                       fmi2Boolean *terminate) {
    Comp *c = comp;
    c->i[VI_CALLS]++;
    c->pending = c->i[VI_CALLS] % c->i[VI_EVERY] == 0;
    *enterEvent = c->pending ? fmi2True : fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}
