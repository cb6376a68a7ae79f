/* A saturating proportional controller (FMI 2.0 CS), as a controller block of a tool's
 * export: y = clamp(gain (r - u), lo, hi), computed whenever it is read (direct
 * feedthrough, no state). With me_integrator_fmu it closes a loop whose integrator is
 * Model Exchange (issue 43). */
#include "test_fmu.h"

enum { VR_R, VR_U, VR_Y, VR_GAIN, VR_LO, VR_HI, NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; } Comp;

static double y_of(const Comp *c) {
    double y = c->r[VR_GAIN] * (c->r[VR_R] - c->r[VR_U]);
    return y < c->r[VR_LO] ? c->r[VR_LO] : (y > c->r[VR_HI] ? c->r[VR_HI] : y);
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    Comp *c = comp;
    c->r[VR_GAIN] = 1.0; c->r[VR_LO] = -1e300; c->r[VR_HI] = 1e300;
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NR) return fmi2Error;
        v[k] = vr[k] == VR_Y ? y_of(c) : c->r[vr[k]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NR || vr[k] == VR_Y) return fmi2Error;
        ((Comp *)comp)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) { return fmi2OK; }
