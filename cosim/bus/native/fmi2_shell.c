/* The FMI 2.0 co-simulation shell of buscosim's native FMUs: the signatures, the status type
 * and what FMI 2.0 alone has (callbacks, fmi2Terminated, fmi2Reset's rules) over the
 * version-neutral core (shell_core.h): many instances per process (no global state), the
 * FMI 2.0.2 state machine of section 4.2.4 for every call, get/set/serialize FMU state (a copy
 * of the instance), a GUID check at instantiation. The model equations live in one C file
 * per FMU (model.h). A Model Exchange build (config.h defines BUSCOSIM_MODEL_EXCHANGE) adds
 * the functions of fmi2_me.h and instantiates as Model Exchange only.
 */
#include "fmi2Functions.h"
#include "shell_core.h"

typedef struct {
    Shell s;                 /* first: the core works on &Instance */
    fmi2CallbackFunctions cb;
} Instance;

static void emit(Shell *s, int status, const char *cat, const char *message) {
    Instance *c = (Instance *)s;
    char buf[MSG_LEN + 128];
    snprintf(buf, sizeof buf, "%s", message);
    for (char *p = buf; *p; p++) if (*p == '%') *p = ' ';   /* the message is a format */
    c->cb.logger(c->cb.componentEnvironment, s->name, (fmi2Status)status, cat, buf);
}

#define S(comp) ((Shell *)(comp))
#ifdef BUSCOSIM_MODEL_EXCHANGE
#define SHELL_TYPE fmi2ModelExchange
#define SHELL_TYPE_NAME "model exchange"
#else
#define SHELL_TYPE fmi2CoSimulation
#define SHELL_TYPE_NAME "co-simulation"
#endif

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String cats[]) {
    (void)n; (void)cats;
    if (!shell_allowed(S(comp), "fmi2SetDebugLogging", ANY)) return fmi2Error;
    S(comp)->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Instance *c;
    (void)resources; (void)visible;
    if (!cb || !cb->logger) return NULL;
    if (type != SHELL_TYPE) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmi2Instantiate: only " SHELL_TYPE_NAME " is supported");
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
    shell_init(&c->s, name, logging, emit, "FMI 2.0.2 4.2.4");
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { free(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_on, fmi2Real tol,
                               fmi2Real t0, fmi2Boolean stop_on, fmi2Real stop) {
    (void)tol_on; (void)tol; (void)stop_on; (void)stop;
    if (!shell_allowed(S(comp), "fmi2SetupExperiment", M(ST_INSTANTIATED))) return fmi2Error;
    S(comp)->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    if (!shell_allowed(S(comp), "fmi2EnterInitializationMode", M(ST_INSTANTIATED)))
        return fmi2Error;
    S(comp)->phase = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    return (fmi2Status)shell_exit_init(S(comp), "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    return (fmi2Status)shell_terminate(S(comp), "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component comp) {
    return (fmi2Status)shell_reset(S(comp), "fmi2Reset");
}

/* ------------------------------------------------------------------ get / set */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    return (fmi2Status)shell_get_reals(S(comp), "fmi2GetReal", vr, n, value, 0, -1);
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    return (fmi2Status)shell_get_ints(S(comp), "fmi2GetInteger", vr, n, value, 0);
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    (void)vr; (void)value;
    if (!shell_allowed(S(comp), "fmi2GetBoolean", GETTERS)) return fmi2Error;
    return (fmi2Status)shell_none(S(comp), "fmi2GetBoolean", n);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    return (fmi2Status)shell_get_strings(S(comp), "fmi2GetString", vr, n, value, 0);
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    return (fmi2Status)shell_set_reals(S(comp), "fmi2SetReal", vr, n, value, 0);
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    return (fmi2Status)shell_set_ints(S(comp), "fmi2SetInteger", vr, n, value, 0);
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    (void)vr; (void)value;
    if (!shell_allowed(S(comp), "fmi2SetBoolean", SETTERS)) return fmi2Error;
    return (fmi2Status)shell_none(S(comp), "fmi2SetBoolean", n);
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    return (fmi2Status)shell_set_strings(S(comp), "fmi2SetString", vr, n, value, 0);
}

/* ------------------------------------------------------------------ FMU state */
#define SERIAL_TAG 0x42555331u   /* "BUS1" */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    return (fmi2Status)shell_get_state(S(comp), "fmi2GetFMUstate", state, sizeof(Instance));
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    return (fmi2Status)shell_set_state(S(comp), "fmi2SetFMUstate", state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    (void)comp;
    shell_free_state(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)comp; (void)state;
    *size = sizeof(unsigned) + sizeof(Instance);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte out[],
                                 size_t size) {
    return (fmi2Status)shell_serialize(S(comp), "fmi2SerializeFMUstate", state, SERIAL_TAG,
                                       (unsigned char *)out, size, sizeof(Instance));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte in[], size_t size,
                                   fmi2FMUstate *state) {
    return (fmi2Status)shell_deserialize(S(comp), "fmi2DeSerializeFMUstate",
                                         (const unsigned char *)in, size, SERIAL_TAG, state,
                                         sizeof(Instance));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return (fmi2Status)shell_fail(S(comp), "fmi2GetDirectionalDerivative",
                                  "not provided by this FMU");
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return (fmi2Status)shell_fail(S(comp), "fmi2SetRealInputDerivatives",
                                  "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return (fmi2Status)shell_fail(S(comp), "fmi2GetRealOutputDerivatives",
                                  "maxOutputDerivativeOrder is 0");
}

/* discard (FMI 2.0.2 4.2.2): fmi2LastSuccessfulTime stays at t; an end of the simulation
 * the model asks for is fmi2Terminated */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    return (fmi2Status)shell_step(S(comp), "fmi2DoStep", t, h);
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return (fmi2Status)shell_fail(S(comp), "fmi2CancelStep", "doStep never returns pending");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return (fmi2Status)shell_fail(S(comp), "fmi2GetStatus", "no asynchronous steps");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    if (s == fmi2LastSuccessfulTime) { *value = S(comp)->time; return fmi2OK; }
    return (fmi2Status)shell_fail(S(comp), "fmi2GetRealStatus", "only fmi2LastSuccessfulTime");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v;
    return (fmi2Status)shell_fail(S(comp), "fmi2GetIntegerStatus", "not provided");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s == fmi2Terminated) { *v = S(comp)->terminated ? fmi2True : fmi2False; return fmi2OK; }
    return (fmi2Status)shell_fail(S(comp), "fmi2GetBooleanStatus", "only fmi2Terminated");
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v;
    return (fmi2Status)shell_fail(S(comp), "fmi2GetStringStatus", "not provided");
}

#ifdef BUSCOSIM_MODEL_EXCHANGE
#include "fmi2_me.h"
#endif
