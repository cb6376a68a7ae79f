/* A joint with cubic damping: torque_nm = c s + k theta + c3 s^3 (resisting, standard names),
 * computed in doStep from the inputs held over the step. Without state get/set (a supplier's
 * FMU may have none): the post-critical analysis then restarts it for every kick. With
 * c3 > 0 the damping grows with the amplitude: a supercritical Hopf point (stable cycles). */
#define HAVE_EXIT_INIT
#include "test_fmu.h"

typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[6]; } Comp;
enum { THETA, RATE, TORQUE, C, K, C3 };

static void update(Comp *c) {
    double s = c->r[RATE];
    c->r[TORQUE] = c->r[C] * s + c->r[K] * c->r[THETA] + c->r[C3] * s * s * s;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    Comp *c = comp;
    c->r[C] = 5000.0; c->r[K] = 20000.0; c->r[C3] = 0.0;
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > C3) return fmi2Error;
        v[k] = c->r[vr[k]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > C3 || vr[k] == TORQUE) return fmi2Error;
        c->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) { update(comp); return fmi2OK; }
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    update(comp);
    return fmi2OK;
}
