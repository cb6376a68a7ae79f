/* A CS FMU as some Modelica tools export it, for the stop-time rules: x' = 1 from x(0) = 0,
 * so x(t) = t. Told a stop time (stopTimeDefined), its first fmi2DoStep integrates straight
 * to it (the output freezes at x = stopTime, status OK: OpenModelica 1.13's default solver),
 * and it refuses, as a strict FMU does, any step whose t + h exceeds stopTime, even by one
 * rounding ("Exceeded model finish time"). Not told, it steps as asked. Output steps = the
 * number of fmi2DoStep calls. */
#define HAVE_SETUP
#include "test_fmu.h"

typedef struct { fmi2CallbackFunctions cb; char name[64]; double x, stop, steps; int told; } Comp;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    return comp;
}
fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real t0, fmi2Boolean stop_defined, fmi2Real stop) {
    Comp *c = comp;
    c->told = stop_defined;
    c->stop = stop;
    return fmi2OK;
}
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > 1) return fmi2Error;
        v[k] = vr[k] == 0 ? c->x : c->steps;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    Comp *c = comp;
    if (c->told && t + h > c->stop) {
        LOG(c, fmi2Error, "Exceeded model finish time");
        return fmi2Error;
    }
    c->steps += 1;
    if (c->told && c->steps == 1) c->x = c->stop;       /* integrated to the stop time */
    else if (!c->told) c->x = t + h;
    return fmi2OK;
}
