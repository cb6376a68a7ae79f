/* One half of a stiff dual-mass oscillator split in two Model Exchange FMUs (issue 43):
 * mass 1 on a spring to ground, pushed by the coupling force F of the other half:
 *   m x'' = -k x + F,  outputs x, v and the acceleration a = (-k x + F) / m.
 * a depends on the input F at once (direct feedthrough): with coupling_me_fmu, whose F
 * depends on a, the pair is an algebraic loop the master breaks by holding an input. */
#define HAVE_EXIT_INIT
#include "test_fmu.h"

enum { VR_F, VR_X, VR_V, VR_A, VR_M, VR_K, VR_X0, NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; double s[2], t; } Comp;

static void defaults(Comp *c) {
    c->r[VR_M] = 1.0; c->r[VR_K] = 100.0;
}
ME_INSTANTIATE
static void eval(Comp *c) {
    c->r[VR_X] = c->s[0]; c->r[VR_V] = c->s[1];
    c->r[VR_A] = (-c->r[VR_K] * c->s[0] + c->r[VR_F]) / c->r[VR_M];
}
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = comp; c->s[0] = c->r[VR_X0]; c->s[1] = 0.0; eval(c); return fmi2OK;
}
GET_REAL_EVAL
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == VR_F || vr[k] >= VR_M) ((Comp *)comp)->r[vr[k]] = v[k];
        else return fmi2Error;
    }
    return fmi2OK;
}
ME_STATES(Comp, c->s, 2)
ME_NO_EVENTS
fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Comp *c = comp; eval(c); dx[0] = c->s[1]; dx[1] = c->r[VR_A]; return fmi2OK;
}
