/* The other half of the stiff dual-mass oscillator (issue 43; see mass_me_fmu.c): mass 2
 * tied to mass 1 by a stiff spring-damper, with an added mass mc that moves with mass 1:
 *   m2 x2'' = -kc (x2 - x1) - dc (v2 - v1)
 *   F = kc (x2 - x1) + dc (v2 - v1) - mc a1        (the force on mass 1)
 * inputs x1, v1, a1 (the acceleration: F depends on it at once). The coupled system is
 *   (m1 + mc) a1 = -k1 x1 + kc (x2 - x1) + dc (v2 - v1),  m2 a2 = -kc (x2 - x1) - dc (v2 - v1). */
#define HAVE_EXIT_INIT
#include "test_fmu.h"

enum { VR_X1, VR_V1, VR_A1, VR_F, VR_X2, VR_V2, VR_A2, VR_M2, VR_KC, VR_DC, VR_MC, VR_X20, NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; double s[2], t; } Comp;

static void defaults(Comp *c) {
    c->r[VR_M2] = 1.0; c->r[VR_KC] = 1e5; c->r[VR_DC] = 100.0; c->r[VR_MC] = 0.5;
}
ME_INSTANTIATE
static double spring(Comp *c) {
    return c->r[VR_KC] * (c->s[0] - c->r[VR_X1]) + c->r[VR_DC] * (c->s[1] - c->r[VR_V1]);
}
static void eval(Comp *c) {
    c->r[VR_X2] = c->s[0]; c->r[VR_V2] = c->s[1]; c->r[VR_A2] = -spring(c) / c->r[VR_M2];
    c->r[VR_F] = spring(c) - c->r[VR_MC] * c->r[VR_A1];
}
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = comp; c->s[0] = c->r[VR_X20]; c->s[1] = 0.0; eval(c); return fmi2OK;
}
GET_REAL_EVAL
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] <= VR_A1 || vr[k] >= VR_M2) ((Comp *)comp)->r[vr[k]] = v[k];
        else return fmi2Error;
    }
    return fmi2OK;
}
ME_STATES(Comp, c->s, 2)
ME_NO_EVENTS
fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Comp *c = comp; eval(c); dx[0] = c->s[1]; dx[1] = c->r[VR_A2]; return fmi2OK;
}
