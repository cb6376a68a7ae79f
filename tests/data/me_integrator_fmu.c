/* An integrator block exported as Model Exchange (FMI 2.0 ME): der(x) = ki u, y = x (no
 * direct feedthrough). Its input is held by the master over each communication step, so
 * the exact result is x(t_k+1) = x(t_k) + ki u_k h: a BDF method integrates a constant
 * right-hand side exactly, if it restarts where u jumps (issue 43: with the history of the
 * previous slope kept across the jump, x drifted by 3e-3 relative in a controller loop). */
#define HAVE_EXIT_INIT
#include "test_fmu.h"

enum { VR_U, VR_Y, VR_KI, VR_DX, VR_X, NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; double x, t; } Comp;

static void defaults(Comp *c) {
    c->r[VR_KI] = 1.0;
}
ME_INSTANTIATE
static void eval(Comp *c) { c->r[VR_DX] = c->r[VR_KI] * c->r[VR_U]; c->r[VR_Y] = c->r[VR_X] = c->x; }
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) { eval(comp); return fmi2OK; }
GET_REAL_EVAL
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == VR_U || vr[k] == VR_KI) ((Comp *)comp)->r[vr[k]] = v[k];
        else return fmi2Error;
    }
    return fmi2OK;
}
ME_ONE_STATE(Comp, c->x)
fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Comp *c = comp; eval(c); dx[0] = c->r[VR_DX]; return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) { return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    memset(info, 0, sizeof(*info));
    return fmi2OK;
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSet, fmi2Boolean *enterEvent,
                                       fmi2Boolean *terminate) {
    *enterEvent = fmi2False; *terminate = fmi2False; return fmi2OK;
}
