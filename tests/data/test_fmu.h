/* Boilerplate of the small test FMUs of tests/data (FMI 2.0 CS): one C file per feature
 * defines the model (struct Comp, do_step, ...) and includes this header, which provides
 * every FMI function the feature does not override (#define HAVE_<name> before including). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define LOG(c, st, msg) (c)->cb.logger((c)->cb.componentEnvironment, (c)->name, st, "log", msg)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean l, size_t n, const fmi2String x[]) { return fmi2OK; }
void fmi2FreeInstance(fmi2Component c) { free(c); }
#ifndef HAVE_SETUP
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real t0, fmi2Boolean d, fmi2Real e) { return fmi2OK; }
#endif
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
#ifndef HAVE_EXIT_INIT
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
#endif
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }
#ifndef HAVE_INTEGER
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
#endif
#ifndef HAVE_BOOLEAN
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
#endif
#ifndef HAVE_STRING
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
#endif
#ifndef HAVE_FMU_STATE
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
#endif
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
#ifndef OMIT_DESERIALIZE        /* missing_fn_fmu: an exporter that forgot a function */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
#endif
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
    const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real r[]) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Error; }
#ifndef HAVE_STATUS
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Error; }
#endif
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Error; }

/* Real variables in r[], created zeroed; the feature file defines NR, Comp and the rest */
#define NEW_COMP(T, cb_, name_) do { \
    T *c_ = calloc(1, sizeof(T)); if (!c_) return NULL; c_->cb = *(cb_); \
    strncpy(c_->name, (name_) ? (name_) : "", 63); comp = c_; } while (0)

/* Model Exchange with N continuous states (the ME test FMUs): ME_STATES(T, X, N) defines the
 * states' get/set (X: an array expression of the instance `c`, of type T *, e.g. c->x), a
 * nominal of 1 each, fmi2SetTime into c->t and the event-mode transitions that have nothing
 * to do; ME_ONE_STATE(T, STATE) the same for one state (STATE: an lvalue such as c->x) */
#define ME_STATES(T, X, N) \
fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real t) { ((T *)comp)->t = t; return fmi2OK; } \
fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) { \
    T *c = comp; for (size_t i_ = 0; i_ < (N); i_++) { (X)[i_] = x[i_]; } return fmi2OK; } \
fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) { \
    T *c = comp; for (size_t i_ = 0; i_ < (N); i_++) { x[i_] = (X)[i_]; } return fmi2OK; } \
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) { \
    for (size_t i_ = 0; i_ < (N); i_++) { x[i_] = 1.0; } return fmi2OK; } \
fmi2Status fmi2EnterEventMode(fmi2Component comp) { return fmi2OK; } \
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) { return fmi2OK; }
#define ME_ONE_STATE(T, STATE) ME_STATES(T, (&(STATE)), 1)

/* Model Exchange without events: no indicators, no discrete states, no step events */
#define ME_NO_EVENTS \
fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) { return fmi2OK; } \
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) { \
    memset(info, 0, sizeof(*info)); return fmi2OK; } \
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSet, \
                                       fmi2Boolean *enterEvent, fmi2Boolean *terminate) { \
    *enterEvent = fmi2False; *terminate = fmi2False; return fmi2OK; }

/* fmi2GetReal of a model whose Real variables are c->r[0..NR) after eval(c) (the ME test
 * FMUs): every requested value reference below NR, evaluated first */
#define GET_REAL_EVAL \
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) { \
    Comp *c = comp; eval(c); \
    for (size_t k = 0; k < n; k++) { if (vr[k] >= NR) return fmi2Error; v[k] = c->r[vr[k]]; } \
    return fmi2OK; }

/* fmi2Instantiate of a Model Exchange test FMU: refuses any other type, a zeroed Comp with
 * the callbacks and name, then the file's `static void defaults(Comp *c)` */
#define ME_INSTANTIATE \
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res, \
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) { \
    fmi2Component comp; \
    if (type != fmi2ModelExchange) return NULL; \
    NEW_COMP(Comp, cb, name); \
    defaults(comp); \
    return comp; }
