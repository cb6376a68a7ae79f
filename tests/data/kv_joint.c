/* A small third-party-style joint FMU (FMI 2.0 CS) with other variable names and units:
 * inputs phi [deg], phidot [deg/s]; output Mz [N m] = torque acting ON the trailer
 * (= minus the resisting torque); parameters c [N m s/rad], k [N m/rad].
 * Convention of buscosim's linear joint with input_order = 1: inputs held, the torque
 * reported at the step end belongs to theta_k + s_k h and s_k.
 * Test hooks: fail_at_s (doStep returns fmi2Error from then on), nan_at_s (Mz = NaN),
 * crash_at_s (doStep dereferences NULL: the process dies with SIGSEGV), abort_at_s (doStep
 * calls abort(): SIGABRT, as glibc does on a corrupted heap), hang_at_s (doStep
 * never returns), hang_in_terminate (> 0: fmi2Terminate never returns), print_per_step (that
 * many lines to stdout in every doStep, as chatty tools' FMUs do) and the environment variable
 * KV_JOINT_HANG_IN_INSTANTIATE (set: fmi2Instantiate never returns). A hang in doStep says so
 * on stderr first (a test waits for that line before it sends a signal). */
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define DEG (3.14159265358979323846 / 180.0)
enum { VR_PHI, VR_PHIDOT, VR_MZ, VR_C, VR_K, VR_FAIL, VR_NAN, VR_CRASH, VR_HANG, VR_HANG_TERM, VR_PRINT, VR_ABORT, NVR };

typedef struct {
    double v[NVR];
    double t;
    fmi2CallbackFunctions cb;
    char name[64];
} Comp;

static void out(Comp *c, double theta, double s) {
    double m = c->v[VR_C] * s + c->v[VR_K] * theta;
    c->v[VR_MZ] = (c->t >= c->v[VR_NAN]) ? NAN : -m;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean l, size_t n, const fmi2String x[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    if (getenv("KV_JOINT_HANG_IN_INSTANTIATE")) for (volatile int spin = 1; spin;) {}
    Comp *c = calloc(1, sizeof(Comp));
    if (!c) return NULL;
    c->cb = *cb;
    strncpy(c->name, name ? name : "", 63);
    c->v[VR_FAIL] = 1e300;
    c->v[VR_NAN] = 1e300;
    c->v[VR_CRASH] = 1e300;
    c->v[VR_HANG] = 1e300;
    c->v[VR_ABORT] = 1e300;
    return c;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real t0, fmi2Boolean d, fmi2Real e) {
    ((Comp *)c)->t = t0; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Comp *p = c; out(p, p->v[VR_PHI] * DEG, p->v[VR_PHIDOT] * DEG); return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) {
    if (((Comp *)c)->v[VR_HANG_TERM] > 0) for (volatile int spin = 1; spin;) {}
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] >= NVR) return fmi2Error; v[i] = ((Comp *)c)->v[vr[i]]; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] >= NVR || vr[i] == VR_MZ) return fmi2Error; ((Comp *)c)->v[vr[i]] = v[i]; }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
    const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real r[]) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    Comp *p = c;
    if (t >= p->v[VR_CRASH]) *(volatile int *)0 = 1;
    if (t >= p->v[VR_ABORT]) abort();
    if (t >= p->v[VR_HANG]) {
        fprintf(stderr, "kv_joint: hanging in fmi2DoStep at t = %g s\n", t);   /* readiness */
        fflush(stderr);
        for (volatile int spin = 1; spin;) {}
    }
    if (t >= p->v[VR_FAIL]) {
        p->cb.logger(p->cb.componentEnvironment, p->name, fmi2Error, "logStatusError",
                     "kv_joint: failure requested by fail_at_s");
        return fmi2Error;
    }
    for (int i = 0; i < (int)p->v[VR_PRINT]; i++)
        printf("kv_joint: step at t = %g, line %d of a chatty FMU's log\n", t, i);
    if (p->v[VR_PRINT] > 0) fflush(stdout);
    double theta = p->v[VR_PHI] * DEG, s = p->v[VR_PHIDOT] * DEG;
    p->t = t + h;
    out(p, theta + s * h, s);
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { return fmi2Error; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Error; }
