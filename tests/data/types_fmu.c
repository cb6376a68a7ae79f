/* Every FMI 2.0 type as input and output, with value references that overlap across types
 * (vr 0 is a Real, an Integer and a Boolean): FMI 2.0.2 §2.2.7. */
#define HAVE_INTEGER
#define HAVE_BOOLEAN
#define HAVE_STRING
#include "test_fmu.h"

typedef struct {
    fmi2CallbackFunctions cb; char name[64];
    double r[2];          /* 0: x (output) = t + u, 1: u (input) */
    int i[3];             /* 0: count (output), 1: phase (Enumeration output), 2: n_in (input) */
    int b[2];             /* 0: odd (output), 1: b_in (input) */
    char label[64];       /* String 0: label (parameter), String 1: label_out (output) */
    int steps;
} Comp;

static void outputs(Comp *c, double t) {
    c->i[0] = c->steps + c->i[2];
    c->i[1] = 1 + c->i[0] % 3;
    c->b[0] = (c->i[0] % 2) ^ c->b[1];
    c->r[0] = t + c->r[1];
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    strcpy(((Comp *)comp)->label, "a,\"b\"");
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] > 1) return fmi2Error; v[k] = ((Comp *)c)->r[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] != 1) return fmi2Error; ((Comp *)c)->r[1] = v[k]; }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] > 2) return fmi2Error; v[k] = ((Comp *)c)->i[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] != 2) return fmi2Error; ((Comp *)c)->i[2] = v[k]; }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] > 1) return fmi2Error; v[k] = ((Comp *)c)->b[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] != 1) return fmi2Error; ((Comp *)c)->b[1] = v[k] != 0; }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] > 1) return fmi2Error; v[k] = ((Comp *)c)->label; }
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] != 0) return fmi2Error; strncpy(((Comp *)c)->label, v[k], 63); }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    Comp *c = comp;
    c->steps++;
    outputs(c, t + h);
    return fmi2OK;
}
