/* Direct feedthrough y = 2 u + bias (degrees), computed whenever it is read, also in
 * initialization mode: the order of initialization matters (FMI 2.0.2 §3.2.3). */
#include "test_fmu.h"

typedef struct { fmi2CallbackFunctions cb; char name[64]; double u, bias; int steps; } Comp;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++)
        v[k] = vr[k] == 0 ? c->u : vr[k] == 1 ? 2.0 * c->u + c->bias : c->bias;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 0) c->u = v[k]; else if (vr[k] == 2) c->bias = v[k]; else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) { return fmi2OK; }
