/* An FMU that needs a tolerance: fmi2ExitInitializationMode fails unless fmi2SetupExperiment
 * defined one (FMI 2.0.2 §2.1.6); output tol = the tolerance it got. */
#define HAVE_SETUP
#define HAVE_EXIT_INIT
#include "test_fmu.h"

typedef struct { fmi2CallbackFunctions cb; char name[64]; double tol; int defined; } Comp;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    return comp;
}
fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean defined, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean d, fmi2Real e) {
    Comp *c = comp;
    c->defined = defined;
    c->tol = defined ? tol : 0.0;
    return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = comp;
    if (!c->defined) { LOG(c, fmi2Error, "tolerance_fmu: no tolerance given"); return fmi2Error; }
    return fmi2OK;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) v[k] = ((Comp *)c)->tol;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) { return fmi2OK; }
