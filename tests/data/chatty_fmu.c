/* An FMU that prints to stdout (as many tools' FMUs log): a banner at instantiation and a
 * line at every doStep, some of it bytes that look like our pipe protocol. Output n counts
 * the steps; y = 2 u. Isolated, it must not disturb the master (its stdout is not the
 * worker's reply channel). */
#include <stdio.h>
#include "test_fmu.h"

typedef struct { fmi2CallbackFunctions cb; char name[64]; double u, n; } Comp;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    printf("chatty_fmu: hello from %s\n", name ? name : "?");
    fflush(stdout);
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) v[k] = vr[k] == 0 ? c->u : vr[k] == 1 ? 2.0 * c->u : c->n;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] != 0) return fmi2Error; ((Comp *)comp)->u = v[k]; }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    Comp *c = comp;
    c->n += 1.0;
    fwrite("\x10\x00\x00\x00junk", 1, 8, stdout);   /* a length header, as the protocol's */
    printf(" step %g\n", c->n);
    fflush(stdout);
    return fmi2OK;
}
