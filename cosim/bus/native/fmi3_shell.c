/* A small FMI 3.0 co-simulation shell shared by buscosim's native FMUs, over the same model
 * files as fmi2_shell.c (model.h): the bus runs with either build and gives the same traces.
 *
 * FMI 3.0 needs value references unique over all variables: Float64 variables keep their
 * index, Int32 ones are offset by N_REAL_VARS and Strings by N_REAL_VARS + N_INT_VARS
 * (config.h, written by `buscosim build --fmi-version 3`). No event mode, no early return,
 * no clocks (FMI 3.0 §4); the state machine of §4.2 for every call; get/set/serialize FMU
 * state (a copy of the instance's Values); the instantiation token is checked.
 */
#include "fmi3Functions.h"
#include "shell_core.h"

#define INT_VR0 N_REAL_VARS
#define STRING_VR0 (N_REAL_VARS + N_INT_VARS)
#define TIME_VR (N_REAL_VARS + N_INT_VARS + N_STRING_VARS)   /* the independent variable */

typedef struct {
    Shell s;                 /* first: the core works on &Instance */
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Instance;

static void emit(Shell *s, int status, const char *cat, const char *message) {
    Instance *c = (Instance *)s;
    c->log(c->env, (fmi3Status)status, cat, message);
}

#define S(inst) ((Shell *)(inst))
#define UNUSED(x) (void)(x)

static fmi3Status fail(fmi3Instance inst, const char *fn, const char *why) {
    return (fmi3Status)shell_fail(S(inst), fn, why);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean on, size_t n,
                               const fmi3String cats[]) {
    UNUSED(n); UNUSED(cats);
    if (!shell_allowed(S(inst), "fmi3SetDebugLogging", ANY)) return fmi3Error;
    S(inst)->logging = on ? 1 : 0;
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
    shell_init(&c->s, name, logging, emit, "FMI 3.0 4.2");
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
    UNUSED(tol_on); UNUSED(tol); UNUSED(stop_on); UNUSED(stop);
    if (!shell_allowed(S(inst), "fmi3EnterInitializationMode", M(ST_INSTANTIATED)))
        return fmi3Error;
    S(inst)->time = t0;
    S(inst)->phase = ST_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
    return (fmi3Status)shell_exit_init(S(inst), "fmi3ExitInitializationMode");
}

fmi3Status fmi3EnterEventMode(fmi3Instance inst) {
    return fail(inst, "fmi3EnterEventMode", "this FMU has no event mode");
}

fmi3Status fmi3Terminate(fmi3Instance inst) {
    return (fmi3Status)shell_terminate(S(inst), "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance inst) {
    return (fmi3Status)shell_reset(S(inst), "fmi3Reset");
}

/* ------------------------------------------------------------------ get / set */
/* this FMU has no arrays: one value per value reference */
static int counts(fmi3Instance inst, const char *fn, size_t nvr, size_t nvalues) {
    if (nvr == nvalues) return 1;
    fail(inst, fn, "nValues differs from nValueReferences (this FMU has no arrays)");
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nvalues) {
    if (!counts(inst, "fmi3GetFloat64", nvr, nvalues)) return fmi3Error;
    return (fmi3Status)shell_get_reals(S(inst), "fmi3GetFloat64", vr, nvr, values, 0, TIME_VR);
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nvalues) {
    if (!counts(inst, "fmi3SetFloat64", nvr, nvalues)) return fmi3Error;
    return (fmi3Status)shell_set_reals(S(inst), "fmi3SetFloat64", vr, nvr, values, 0);
}

fmi3Status fmi3GetInt32(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nvalues) {
    if (!counts(inst, "fmi3GetInt32", nvr, nvalues)) return fmi3Error;
    return (fmi3Status)shell_get_ints(S(inst), "fmi3GetInt32", vr, nvr, values, INT_VR0);
}

fmi3Status fmi3SetInt32(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nvalues) {
    if (!counts(inst, "fmi3SetInt32", nvr, nvalues)) return fmi3Error;
    return (fmi3Status)shell_set_ints(S(inst), "fmi3SetInt32", vr, nvr, values, INT_VR0);
}

fmi3Status fmi3GetString(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nvalues) {
    if (!counts(inst, "fmi3GetString", nvr, nvalues)) return fmi3Error;
    return (fmi3Status)shell_get_strings(S(inst), "fmi3GetString", vr, nvr, values,
                                         STRING_VR0);
}

fmi3Status fmi3SetString(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nvalues) {
    if (!counts(inst, "fmi3SetString", nvr, nvalues)) return fmi3Error;
    return (fmi3Status)shell_set_strings(S(inst), "fmi3SetString", vr, nvr, values,
                                         STRING_VR0);
}

/* the types this FMU has no variables of: any value reference is unknown */
#define NO_VARIABLES(fn, T, CONST)                                                     \
    fmi3Status fn(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,        \
                  CONST T values[], size_t nvalues) {                                  \
        UNUSED(vr); UNUSED(values); UNUSED(nvalues);                                   \
        return (fmi3Status)shell_none(S(inst), #fn, nvr);                              \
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
#define SERIAL_TAG 0x42555333u   /* "BUS3" */

fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState *state) {
    return (fmi3Status)shell_get_state(S(inst), "fmi3GetFMUState", state, sizeof(Instance));
}

fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState state) {
    return (fmi3Status)shell_set_state(S(inst), "fmi3SetFMUState", state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState *state) {
    UNUSED(inst);
    shell_free_state(state);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState state, size_t *size) {
    UNUSED(inst); UNUSED(state);
    *size = sizeof(unsigned) + sizeof(Instance);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState state, fmi3Byte out[],
                                 size_t size) {
    return (fmi3Status)shell_serialize(S(inst), "fmi3SerializeFMUState", state, SERIAL_TAG,
                                       out, size, sizeof(Instance));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte in[], size_t size,
                                   fmi3FMUState *state) {
    return (fmi3Status)shell_deserialize(S(inst), "fmi3DeserializeFMUState", in, size,
                                         SERIAL_TAG, state, sizeof(Instance));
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

/* discard (FMI 3.0 4.2.1): lastSuccessfulTime stays at t; an end of the simulation the
 * model asks for is terminateSimulation */
fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_prior,
                      fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early,
                      fmi3Float64 *last) {
    UNUSED(no_prior);
    *event = fmi3False;
    *early = fmi3False;
    *terminate = fmi3False;
    if (inst) *last = S(inst)->time;
    int st = shell_step(S(inst), "fmi3DoStep", t, h);
    if (st == SH_DISCARD) *terminate = S(inst)->terminated ? fmi3True : fmi3False;
    if (st == SH_OK) *last = S(inst)->time;
    return (fmi3Status)st;
}
