/* One-time failure of fmi2DoStep at t >= at_s (FMI 2.0.2 §4.2.2/§4.2.3): mode 1 discard,
 * 2 error, 3 fatal, 4 discard with a termination request (fmi2Terminated). Once only: a
 * second call at the same time would succeed, so a master that retries is caught. */
#define HAVE_INTEGER
#define HAVE_STATUS
#include "test_fmu.h"

typedef struct {
    fmi2CallbackFunctions cb; char name[64];
    double y, at_s, last_ok;
    int mode, failed, terminated;
} Comp;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    ((Comp *)comp)->at_s = 2.0;
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) v[k] = vr[k] == 0 ? ((Comp *)c)->y : ((Comp *)c)->at_s;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] != 1) return fmi2Error; ((Comp *)c)->at_s = v[k]; }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) v[k] = ((Comp *)c)->mode;
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) ((Comp *)c)->mode = v[k];
    return fmi2OK;
}
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Error;
    *v = ((Comp *)comp)->last_ok;
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Error;
    *v = ((Comp *)comp)->terminated;
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    Comp *c = comp;
    static const fmi2Status st[5] = {fmi2OK, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Discard};
    if (!c->failed && c->mode > 0 && c->mode <= 4 && t >= c->at_s - 1e-12) {
        c->failed = 1;
        c->terminated = c->mode == 4;
        LOG(c, st[c->mode], c->mode == 4 ? "status_fmu: end of the scenario reached"
                                         : "status_fmu: one-time failure requested");
        return st[c->mode];
    }
    c->y = t + h;
    c->last_ok = t + h;
    return fmi2OK;
}
