/* A small FMI 3.0 co-simulation shell shared by buscosim's native FMUs, over the same model
 * files as fmi2_shell.c (model.h): the bus runs with either build and gives the same traces.
 *
 * FMI 3.0 needs value references unique over all variables: Float64 variables keep their
 * index, Int32 ones are offset by N_REAL_VARS and Strings by N_REAL_VARS + N_INT_VARS
 * (config.h, written by `buscosim build --fmi-version 3`). No event mode, no early return,
 * no clocks (FMI 3.0 §4); the state machine of §4.2 for every call; get/set/serialize FMU
 * state (a copy of the instance's Values); the instantiation token is checked.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"
#include "shell_common.h"

#define INT_VR0 N_REAL_VARS
#define STRING_VR0 (N_REAL_VARS + N_INT_VARS)
#define TIME_VR (N_REAL_VARS + N_INT_VARS + N_STRING_VARS)   /* the independent variable */

typedef struct {
    Values v;
    Values start;            /* start values, for fmi3Reset */
    Phase phase;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    char name[128];
    int logging;
    int dirty;               /* inputs or parameters set since the outputs were computed */
    double time;
} Instance;

static void logf_(Instance *c, fmi3Status st, const char *cat, const char *fmt, ...) {
    char buf[MSG_LEN + 128];
    va_list ap;
    if (!c->log) return;
    if (st == fmi3OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->log(c->env, st, cat, buf);
}

static fmi3Status fail(Instance *c, const char *fn, const char *why) {
    logf_(c, fmi3Error, "logStatusError", "%s: %s", fn, why);
    c->phase = ST_ERROR;
    return fmi3Error;
}

static int allowed(Instance *c, const char *fn, unsigned mask) {
    if (!c) return 0;
    if (mask & (1u << c->phase)) return 1;
    logf_(c, fmi3Error, "logStatusError", "%s: illegal call in state %d (FMI 3.0 4.2)",
          fn, (int)c->phase);
    c->phase = ST_ERROR;
    return 0;
}

#define UNUSED(x) (void)(x)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean on, size_t n,
                               const fmi3String cats[]) {
    Instance *c = inst;
    UNUSED(n); UNUSED(cats);
    if (!allowed(c, "fmi3SetDebugLogging", ANY)) return fmi3Error;
    c->logging = on ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                          fmi3Boolean visible, fmi3Boolean logging,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    UNUSED(token); UNUSED(res); UNUSED(visible); UNUSED(logging);
    if (log) log(env, fmi3Error, "logStatusError", "only co-simulation is supported");
    UNUSED(name);
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
                                         fmi3Boolean visible, fmi3Boolean logging,
                                         fmi3Boolean event_mode, fmi3Boolean early_return,
                                         const fmi3ValueReference required[], size_t n_required,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    Instance *c;
    UNUSED(res); UNUSED(visible); UNUSED(early_return); UNUSED(required); UNUSED(n_required);
    UNUSED(update);
    if (!log) return NULL;
    if (event_mode) {
        log(env, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: this FMU has no "
            "event mode (hasEventMode = false)");
        return NULL;
    }
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        log(env, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: instantiation "
            "token does not match this binary (model description of another build?)");
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->log = log;
    c->env = env;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "?");
    c->logging = logging ? 1 : 0;
    set_start(&c->v);
    c->start = c->v;
    c->phase = ST_INSTANTIATED;
    c->dirty = 1;
    return c;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token,
    fmi3String res, fmi3Boolean visible, fmi3Boolean logging, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3ClockUpdateCallback clock,
    fmi3LockPreemptionCallback lock, fmi3UnlockPreemptionCallback unlock) {
    UNUSED(name); UNUSED(token); UNUSED(res); UNUSED(visible); UNUSED(logging);
    UNUSED(clock); UNUSED(lock); UNUSED(unlock);
    if (log) log(env, fmi3Error, "logStatusError", "only co-simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance inst) { free(inst); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean tol_on, fmi3Float64 tol,
                                       fmi3Float64 t0, fmi3Boolean stop_on, fmi3Float64 stop) {
    Instance *c = inst;
    UNUSED(tol_on); UNUSED(tol); UNUSED(stop_on); UNUSED(stop);
    if (!allowed(c, "fmi3EnterInitializationMode", M(ST_INSTANTIATED))) return fmi3Error;
    c->time = t0;
    c->phase = ST_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
    Instance *c = inst;
    char msg[MSG_LEN] = "";
    if (!allowed(c, "fmi3ExitInitializationMode", M(ST_INIT))) return fmi3Error;
    if (model_initialize(&c->v, msg)) return fail(c, "initialization failed", msg);
    c->phase = ST_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance inst) {
    return fail(inst, "fmi3EnterEventMode", "this FMU has no event mode");
}

fmi3Status fmi3Terminate(fmi3Instance inst) {
    Instance *c = inst;
    if (!allowed(c, "fmi3Terminate", M(ST_STEP) | M(ST_ERROR))) return fmi3Error;
    c->phase = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance inst) {
    Instance *c = inst;
    if (!allowed(c, "fmi3Reset", ANY)) return fmi3Error;
    c->v = c->start;
    c->phase = ST_INSTANTIATED;
    c->dirty = 1;
    return fmi3OK;
}

/* ------------------------------------------------------------------ get / set */
/* in initialization mode the outputs follow the inputs and parameters set so far */
static void refresh(Instance *c) {
    char msg[MSG_LEN] = "";
    if (c->phase != ST_INIT || !c->dirty) return;
    if (model_initialize(&c->v, msg) == 0) c->dirty = 0;
}

/* the slot of vr in a table of n variables that starts at value reference base, or -1 */
static int slot(Instance *c, const char *fn, fmi3ValueReference vr, int base, int n) {
    if ((int)vr >= base && (int)vr < base + n) return (int)vr - base;
    logf_(c, fmi3Error, "logStatusError", "%s: unknown value reference %u", fn, vr);
    c->phase = ST_ERROR;
    return -1;
}

static int settable(Instance *c, const char *fn, char causality, fmi3ValueReference vr) {
    const char *why = not_settable(causality, c->phase);
    if (!why) return 1;
    logf_(c, fmi3Error, "logStatusError", "%s: value reference %u (%s) cannot be set now",
          fn, vr, why);
    c->phase = ST_ERROR;
    return 0;
}

static int counts(Instance *c, const char *fn, size_t nvr, size_t nvalues) {
    if (nvr == nvalues) return 1;
    fail(c, fn, "nValues differs from nValueReferences (this FMU has no arrays)");
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nvalues) {
    Instance *c = inst;
    if (!allowed(c, "fmi3GetFloat64", GETTERS) || !counts(c, "fmi3GetFloat64", nvr, nvalues))
        return fmi3Error;
    refresh(c);
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] == TIME_VR) { values[k] = c->time; continue; }
        int s = slot(c, "fmi3GetFloat64", vr[k], 0, N_REAL_VARS);
        if (s < 0) return fmi3Error;
        values[k] = c->v.r[s];
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nvalues) {
    Instance *c = inst;
    if (!allowed(c, "fmi3SetFloat64", SETTERS) || !counts(c, "fmi3SetFloat64", nvr, nvalues))
        return fmi3Error;
    c->dirty = 1;
    for (size_t k = 0; k < nvr; k++) {
        int s = slot(c, "fmi3SetFloat64", vr[k], 0, N_REAL_VARS);
        if (s < 0 || !settable(c, "fmi3SetFloat64", REAL_CAUSALITY[s], vr[k])) return fmi3Error;
        c->v.r[s] = values[k];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nvalues) {
    Instance *c = inst;
    if (!allowed(c, "fmi3GetInt32", GETTERS) || !counts(c, "fmi3GetInt32", nvr, nvalues))
        return fmi3Error;
    refresh(c);
    for (size_t k = 0; k < nvr; k++) {
        int s = slot(c, "fmi3GetInt32", vr[k], INT_VR0, N_INT_VARS);
        if (s < 0) return fmi3Error;
        values[k] = c->v.i[s];
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nvalues) {
    Instance *c = inst;
    if (!allowed(c, "fmi3SetInt32", SETTERS) || !counts(c, "fmi3SetInt32", nvr, nvalues))
        return fmi3Error;
    c->dirty = 1;
    for (size_t k = 0; k < nvr; k++) {
        int s = slot(c, "fmi3SetInt32", vr[k], INT_VR0, N_INT_VARS);
        if (s < 0 || !settable(c, "fmi3SetInt32", INT_CAUSALITY[s], vr[k])) return fmi3Error;
        c->v.i[s] = values[k];
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nvalues) {
    Instance *c = inst;
    if (!allowed(c, "fmi3GetString", GETTERS) || !counts(c, "fmi3GetString", nvr, nvalues))
        return fmi3Error;
    refresh(c);
    for (size_t k = 0; k < nvr; k++) {
        int s = slot(c, "fmi3GetString", vr[k], STRING_VR0, N_STRING_VARS);
        if (s < 0) return fmi3Error;
        values[k] = c->v.s[s];
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nvalues) {
    Instance *c = inst;
    if (!allowed(c, "fmi3SetString", SETTERS) || !counts(c, "fmi3SetString", nvr, nvalues))
        return fmi3Error;
    c->dirty = 1;
    for (size_t k = 0; k < nvr; k++) {
        int s = slot(c, "fmi3SetString", vr[k], STRING_VR0, N_STRING_VARS);
        if (s < 0 || !settable(c, "fmi3SetString", STRING_CAUSALITY[s], vr[k])) return fmi3Error;
        if (!values[k] || strlen(values[k]) >= STRING_LEN)
            return fail(c, "fmi3SetString", "string missing or too long");
        snprintf(c->v.s[s], STRING_LEN, "%s", values[k]);
    }
    return fmi3OK;
}

/* the types this FMU has no variables of: any value reference is unknown */
#define NO_VARIABLES(fn, T, CONST)                                                     \
    fmi3Status fn(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,        \
                  CONST T values[], size_t nvalues) {                                  \
        UNUSED(vr); UNUSED(values); UNUSED(nvalues);                                   \
        return nvr ? fail(inst, #fn, "this FMU has no variables of this type") : fmi3OK; \
    }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32, )
NO_VARIABLES(fmi3GetInt8, fmi3Int8, )
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, )
NO_VARIABLES(fmi3GetInt16, fmi3Int16, )
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, )
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, )
NO_VARIABLES(fmi3GetInt64, fmi3Int64, )
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, )
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean, )
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES(fmi3SetBoolean, fmi3Boolean, const)

fmi3Status fmi3GetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                         size_t sizes[], fmi3Binary values[], size_t nvalues) {
    UNUSED(vr); UNUSED(sizes); UNUSED(values); UNUSED(nvalues);
    return nvr ? fail(inst, "fmi3GetBinary", "this FMU has no Binary variables") : fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                         const size_t sizes[], const fmi3Binary values[], size_t nvalues) {
    UNUSED(vr); UNUSED(sizes); UNUSED(values); UNUSED(nvalues);
    return nvr ? fail(inst, "fmi3SetBinary", "this FMU has no Binary variables") : fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    UNUSED(vr); UNUSED(values);
    return nvr ? fail(inst, "fmi3GetClock", "this FMU has no clocks") : fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    UNUSED(vr); UNUSED(values);
    return nvr ? fail(inst, "fmi3SetClock", "this FMU has no clocks") : fmi3OK;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance inst, fmi3ValueReference vr,
                                               size_t *n) {
    UNUSED(vr); UNUSED(n);
    return fail(inst, "fmi3GetNumberOfVariableDependencies", "see the model structure");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance inst, fmi3ValueReference dep,
                                       size_t ei_dep[], fmi3ValueReference ind[],
                                       size_t ei_ind[], fmi3DependencyKind kinds[], size_t n) {
    UNUSED(dep); UNUSED(ei_dep); UNUSED(ind); UNUSED(ei_ind); UNUSED(kinds); UNUSED(n);
    return fail(inst, "fmi3GetVariableDependencies", "see the model structure");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState *state) {
    Instance *c = inst;
    if (!allowed(c, "fmi3GetFMUState", ANY & ~M(ST_ERROR))) return fmi3Error;
    if (!*state) *state = malloc(sizeof(Instance));
    if (!*state) return fail(c, "fmi3GetFMUState", "out of memory");
    memcpy(*state, c, sizeof(Instance));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState state) {
    Instance *c = inst;
    const Instance *s = state;
    if (!allowed(c, "fmi3SetFMUState", ANY & ~M(ST_ERROR))) return fmi3Error;
    if (!s) return fail(c, "fmi3SetFMUState", "no state given");
    c->v = s->v;
    c->phase = s->phase;
    c->time = s->time;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState *state) {
    UNUSED(inst);
    if (state && *state) { free(*state); *state = NULL; }
    return fmi3OK;
}

#define SERIAL_TAG 0x42555333u   /* "BUS3" */

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState state, size_t *size) {
    UNUSED(inst); UNUSED(state);
    *size = sizeof(unsigned) + sizeof(Instance);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState state, fmi3Byte out[],
                                 size_t size) {
    unsigned tag = SERIAL_TAG;
    if (!state || size < sizeof tag + sizeof(Instance))
        return fail(inst, "fmi3SerializeFMUState", "buffer too small");
    memcpy(out, &tag, sizeof tag);
    memcpy(out + sizeof tag, state, sizeof(Instance));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte in[], size_t size,
                                   fmi3FMUState *state) {
    unsigned tag;
    if (size != sizeof tag + sizeof(Instance))
        return fail(inst, "fmi3DeserializeFMUState", "size does not match this FMU");
    memcpy(&tag, in, sizeof tag);
    if (tag != SERIAL_TAG) return fail(inst, "fmi3DeserializeFMUState", "not a state of this FMU");
    if (!*state) *state = malloc(sizeof(Instance));
    if (!*state) return fail(inst, "fmi3DeserializeFMUState", "out of memory");
    memcpy(*state, in + sizeof tag, sizeof(Instance));
    return fmi3OK;
}

/* ------------------------------------------------------------------ not provided */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance inst, const fmi3ValueReference u[],
    size_t nu, const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[], size_t ns,
    fmi3Float64 sens[], size_t nsens) {
    UNUSED(u); UNUSED(nu); UNUSED(k); UNUSED(nk); UNUSED(seed); UNUSED(ns); UNUSED(sens);
    UNUSED(nsens);
    return fail(inst, "fmi3GetDirectionalDerivative", "not provided by this FMU");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance inst, const fmi3ValueReference u[],
    size_t nu, const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[], size_t ns,
    fmi3Float64 sens[], size_t nsens) {
    UNUSED(u); UNUSED(nu); UNUSED(k); UNUSED(nk); UNUSED(seed); UNUSED(ns); UNUSED(sens);
    UNUSED(nsens);
    return fail(inst, "fmi3GetAdjointDerivative", "not provided by this FMU");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance inst) {
    return fail(inst, "fmi3EnterConfigurationMode", "no structural parameters");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance inst) {
    return fail(inst, "fmi3ExitConfigurationMode", "no structural parameters");
}

#define NO_CLOCKS(fn, ...) \
    fmi3Status fn(fmi3Instance inst, __VA_ARGS__) { return fail(inst, #fn, "this FMU has no clocks"); }
NO_CLOCKS(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 i[],
          fmi3IntervalQualifier q[])
NO_CLOCKS(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[],
          fmi3UInt64 r[], fmi3IntervalQualifier q[])
NO_CLOCKS(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[])
NO_CLOCKS(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[],
          fmi3UInt64 r[])
NO_CLOCKS(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t n, const fmi3Float64 i[])
NO_CLOCKS(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t n,
          const fmi3UInt64 c[], const fmi3UInt64 r[])
NO_CLOCKS(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[])
NO_CLOCKS(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[],
          const fmi3UInt64 r[])
NO_CLOCKS(fmi3ActivateModelPartition, fmi3ValueReference clock, fmi3Float64 t)

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance inst) {
    return fail(inst, "fmi3EvaluateDiscreteStates", "this FMU has no event mode");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst, fmi3Boolean *need, fmi3Boolean *term,
                                    fmi3Boolean *nominals, fmi3Boolean *values,
                                    fmi3Boolean *next_defined, fmi3Float64 *next) {
    UNUSED(need); UNUSED(term); UNUSED(nominals); UNUSED(values); UNUSED(next_defined);
    UNUSED(next);
    return fail(inst, "fmi3UpdateDiscreteStates", "this FMU has no event mode");
}

#define ME_ONLY(fn, ...) \
    fmi3Status fn(fmi3Instance inst, __VA_ARGS__) { return fail(inst, #fn, "Model Exchange is not supported"); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst) {
    return fail(inst, "fmi3EnterContinuousTimeMode", "Model Exchange is not supported");
}
ME_ONLY(fmi3CompletedIntegratorStep, fmi3Boolean no_prior, fmi3Boolean *event,
        fmi3Boolean *term)
ME_ONLY(fmi3SetTime, fmi3Float64 t)
ME_ONLY(fmi3SetContinuousStates, const fmi3Float64 x[], size_t n)
ME_ONLY(fmi3GetContinuousStateDerivatives, fmi3Float64 dx[], size_t n)
ME_ONLY(fmi3GetEventIndicators, fmi3Float64 z[], size_t n)
ME_ONLY(fmi3GetContinuousStates, fmi3Float64 x[], size_t n)
ME_ONLY(fmi3GetNominalsOfContinuousStates, fmi3Float64 x[], size_t n)
ME_ONLY(fmi3GetNumberOfEventIndicators, size_t *n)
ME_ONLY(fmi3GetNumberOfContinuousStates, size_t *n)

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance inst) {
    return fail(inst, "fmi3EnterStepMode", "this FMU has no event mode");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance inst, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nv) {
    UNUSED(vr); UNUSED(n); UNUSED(orders); UNUSED(values); UNUSED(nv);
    return fail(inst, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_prior,
                      fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early,
                      fmi3Float64 *last) {
    Instance *c = inst;
    char msg[MSG_LEN] = "";
    UNUSED(no_prior);
    if (!allowed(c, "fmi3DoStep", M(ST_STEP))) return fmi3Error;
    *event = fmi3False;
    *early = fmi3False;
    *terminate = fmi3False;
    *last = c->time;
    if (!(h > 0) || !isfinite(t)) return fail(c, "fmi3DoStep", "step size must be > 0");
    int rc = model_step(&c->v, t, h, msg);
    if (rc) {
        /* discard (FMI 3.0 4.2.1): the step was not completed, lastSuccessfulTime stays at
         * t; rc 2: the model asks to end the simulation (terminateSimulation) */
        *terminate = rc == 2 ? fmi3True : fmi3False;
        logf_(c, fmi3Discard, "logStatusDiscard", "fmi3DoStep: %s at t = %.6g s: %s",
              rc == 2 ? "end of the simulation requested" : "doStep failed", t, msg);
        return fmi3Discard;
    }
    c->time = t + h;
    *last = c->time;
    return fmi3OK;
}
