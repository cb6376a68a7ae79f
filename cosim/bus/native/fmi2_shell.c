/* A small FMI 2.0 co-simulation shell shared by buscosim's native FMUs.
 *
 * Many instances per process (no global state), the FMI 2.0.2 state machine of
 * section 4.2.4 for every call, fmi2Reset, get/set/serialize FMU state (a copy of
 * the instance's Values), log messages through the callback, a GUID check at
 * instantiation. The model equations live in one C file per FMU (model.h).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"
#include "shell_common.h"

typedef struct {
    Values v;
    Values start;            /* start values, for fmi2Reset */
    Phase phase;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
    int dirty;               /* inputs or parameters set since the outputs were computed */
    int terminated;          /* the model asked to end the simulation (fmi2Terminated) */
    double time;
} Instance;

static void logf_(Instance *c, fmi2Status st, const char *cat, const char *fmt, ...) {
    char buf[MSG_LEN + 128];
    va_list ap;
    if (!c->cb.logger) return;
    if (st == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    for (char *p = buf; *p; p++) if (*p == '%') *p = ' ';   /* the message is a format */
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, buf);
}

static fmi2Status fail(Instance *c, const char *fn, const char *why) {
    logf_(c, fmi2Error, "logStatusError", "%s: %s", fn, why);
    c->phase = ST_ERROR;
    return fmi2Error;
}

static int allowed(Instance *c, const char *fn, unsigned mask) {
    if (!c) return 0;
    if (mask & (1u << c->phase)) return 1;
    logf_(c, fmi2Error, "logStatusError", "%s: illegal call in state %d (FMI 2.0.2 4.2.4)",
          fn, (int)c->phase);
    c->phase = ST_ERROR;
    return 0;
}


const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String cats[]) {
    Instance *c = comp;
    (void)n; (void)cats;
    if (!allowed(c, "fmi2SetDebugLogging", ANY)) return fmi2Error;
    c->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Instance *c;
    (void)resources; (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (type != fmi2CoSimulation) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmi2Instantiate: only co-simulation is supported");
        return NULL;
    }
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmi2Instantiate: GUID does not match this binary (model description of "
                   "another build?)");
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "?");
    c->logging = logging ? 1 : 0;
    set_start(&c->v);
    c->start = c->v;
    c->phase = ST_INSTANTIATED;
    c->dirty = 1;
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { free(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_on, fmi2Real tol,
                               fmi2Real t0, fmi2Boolean stop_on, fmi2Real stop) {
    Instance *c = comp;
    (void)tol_on; (void)tol; (void)stop_on; (void)stop;
    if (!allowed(c, "fmi2SetupExperiment", M(ST_INSTANTIATED))) return fmi2Error;
    c->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    if (!allowed(c, "fmi2EnterInitializationMode", M(ST_INSTANTIATED))) return fmi2Error;
    c->phase = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    char msg[MSG_LEN] = "";
    if (!allowed(c, "fmi2ExitInitializationMode", M(ST_INIT))) return fmi2Error;
    if (model_initialize(&c->v, msg)) return fail(c, "initialization failed", msg);
    c->phase = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = comp;
    if (!allowed(c, "fmi2Terminate", M(ST_STEP) | M(ST_ERROR))) return fmi2Error;
    c->phase = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = comp;
    if (!allowed(c, "fmi2Reset", ANY)) return fmi2Error;
    c->v = c->start;
    c->phase = ST_INSTANTIATED;
    c->dirty = 1;
    c->terminated = 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ get / set */

/* in initialization mode the outputs follow the inputs and parameters set so far
 * (FMI 2.0.2 §3.2.3: a master propagates connected inputs before exiting) */
static int refresh(Instance *c, const char *fn) {
    char msg[MSG_LEN] = "";
    (void)fn;
    if (c->phase != ST_INIT || !c->dirty) return 1;
    /* invalid parameters are reported by fmi2ExitInitializationMode; until then the
     * outputs keep their previous values */
    if (model_initialize(&c->v, msg) == 0) c->dirty = 0;
    return 1;
}

static int check_vr(Instance *c, const char *fn, fmi2ValueReference vr, int n) {
    if ((int)vr < n) return 1;
    logf_(c, fmi2Error, "logStatusError", "%s: unknown value reference %u", fn, vr);
    return 0;
}

static int settable(Instance *c, const char *fn, char causality, fmi2ValueReference vr) {
    const char *why = not_settable(causality, c->phase);
    if (!why) return 1;
    logf_(c, fmi2Error, "logStatusError", "%s: value reference %u (%s) cannot be set now",
          fn, vr, why);
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2GetReal", GETTERS)) return fmi2Error;
    if (!refresh(c, "fmi2GetReal")) return fmi2Error;
    for (size_t k = 0; k < n; k++) {
        if (!check_vr(c, "fmi2GetReal", vr[k], N_REAL)) return fmi2Error;
        value[k] = c->v.r[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2GetInteger", GETTERS)) return fmi2Error;
    if (!refresh(c, "fmi2GetInteger")) return fmi2Error;
    for (size_t k = 0; k < n; k++) {
        if (!check_vr(c, "fmi2GetInteger", vr[k], N_INT_VARS)) return fmi2Error;
        value[k] = c->v.i[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    Instance *c = comp;
    (void)vr; (void)value;
    if (!allowed(c, "fmi2GetBoolean", GETTERS)) return fmi2Error;
    if (n) return fail(c, "fmi2GetBoolean", "this FMU has no Boolean variables");
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2GetString", GETTERS)) return fmi2Error;
    if (!refresh(c, "fmi2GetString")) return fmi2Error;
    for (size_t k = 0; k < n; k++) {
        if (!check_vr(c, "fmi2GetString", vr[k], N_STRING_VARS)) return fmi2Error;
        value[k] = c->v.s[vr[k]];
    }
    return fmi2OK;
}


fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2SetReal", SETTERS)) return fmi2Error;
    c->dirty = 1;
    for (size_t k = 0; k < n; k++) {
        if (!check_vr(c, "fmi2SetReal", vr[k], N_REAL)) return fmi2Error;
        if (!settable(c, "fmi2SetReal", REAL_CAUSALITY[vr[k]], vr[k])) return fmi2Error;
        c->v.r[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2SetInteger", SETTERS)) return fmi2Error;
    c->dirty = 1;
    for (size_t k = 0; k < n; k++) {
        if (!check_vr(c, "fmi2SetInteger", vr[k], N_INT_VARS)) return fmi2Error;
        if (!settable(c, "fmi2SetInteger", INT_CAUSALITY[vr[k]], vr[k])) return fmi2Error;
        c->v.i[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    Instance *c = comp;
    (void)vr; (void)value;
    if (!allowed(c, "fmi2SetBoolean", SETTERS)) return fmi2Error;
    if (n) return fail(c, "fmi2SetBoolean", "this FMU has no Boolean variables");
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2SetString", SETTERS)) return fmi2Error;
    c->dirty = 1;
    for (size_t k = 0; k < n; k++) {
        if (!check_vr(c, "fmi2SetString", vr[k], N_STRING_VARS)) return fmi2Error;
        if (!settable(c, "fmi2SetString", STRING_CAUSALITY[vr[k]], vr[k])) return fmi2Error;
        if (!value[k] || strlen(value[k]) >= STRING_LEN)
            return fail(c, "fmi2SetString", "string missing or too long");
        snprintf(c->v.s[vr[k]], STRING_LEN, "%s", value[k]);
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Instance *c = comp;
    if (!allowed(c, "fmi2GetFMUstate", ANY & ~M(ST_ERROR))) return fmi2Error;
    if (!*state) *state = malloc(sizeof(Instance));
    if (!*state) return fail(c, "fmi2GetFMUstate", "out of memory");
    memcpy(*state, c, sizeof(Instance));
    return fmi2OK;
}

static fmi2Status restore(Instance *c, const Instance *s) {
    Values v = s->v;
    c->v = v;
    c->phase = s->phase;
    c->time = s->time;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Instance *c = comp;
    if (!allowed(c, "fmi2SetFMUstate", ANY & ~M(ST_ERROR))) return fmi2Error;
    if (!state) return fail(c, "fmi2SetFMUstate", "no state given");
    return restore(c, state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    (void)comp;
    if (state && *state) { free(*state); *state = NULL; }
    return fmi2OK;
}

#define SERIAL_TAG 0x42555331u   /* "BUS1" */

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)comp; (void)state;
    *size = sizeof(unsigned) + sizeof(Instance);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte out[],
                                 size_t size) {
    Instance *c = comp;
    unsigned tag = SERIAL_TAG;
    if (!state || size < sizeof tag + sizeof(Instance))
        return fail(c, "fmi2SerializeFMUstate", "buffer too small");
    memcpy(out, &tag, sizeof tag);
    memcpy(out + sizeof tag, state, sizeof(Instance));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte in[], size_t size,
                                   fmi2FMUstate *state) {
    Instance *c = comp;
    unsigned tag;
    if (size != sizeof tag + sizeof(Instance))
        return fail(c, "fmi2DeSerializeFMUstate", "size does not match this FMU");
    memcpy(&tag, in, sizeof tag);
    if (tag != SERIAL_TAG) return fail(c, "fmi2DeSerializeFMUstate", "not a state of this FMU");
    if (!*state) *state = malloc(sizeof(Instance));
    if (!*state) return fail(c, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(*state, in + sizeof tag, sizeof(Instance));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return fail(comp, "fmi2GetDirectionalDerivative", "not provided by this FMU");
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return fail(comp, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return fail(comp, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Instance *c = comp;
    char msg[MSG_LEN] = "";
    (void)no_prior;
    if (!allowed(c, "fmi2DoStep", M(ST_STEP))) return fmi2Error;
    if (!(h > 0) || !isfinite(t)) return fail(c, "fmi2DoStep", "step size must be > 0");
    int rc = model_step(&c->v, t, h, msg);
    if (rc) {
        /* discard (FMI 2.0.2 4.2.2): the step was not completed; the reason is logged and
         * fmi2LastSuccessfulTime stays at t. rc 2: the model asks to end the simulation. */
        c->terminated = rc == 2;
        logf_(c, fmi2Discard, "logStatusDiscard", "fmi2DoStep: %s at t = %.6g s: %s",
              rc == 2 ? "end of the simulation requested" : "doStep failed", t, msg);
        return fmi2Discard;
    }
    c->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return fail(comp, "fmi2CancelStep", "doStep never returns pending");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return fail(comp, "fmi2GetStatus", "no asynchronous steps");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = comp;
    if (s == fmi2LastSuccessfulTime) { *value = c->time; return fmi2OK; }
    return fail(c, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v;
    return fail(comp, "fmi2GetIntegerStatus", "not provided");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    Instance *c = comp;
    if (s == fmi2Terminated) { *v = c->terminated ? fmi2True : fmi2False; return fmi2OK; }
    return fail(c, "fmi2GetBooleanStatus", "only fmi2Terminated");
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v;
    return fail(comp, "fmi2GetStringStatus", "not provided");
}
