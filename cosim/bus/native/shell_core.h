/* The version-neutral core of buscosim's FMI shells (fmi2_shell.c, fmi3_shell.c): an
 * instance's values and phase, the state machine's checks, logging, checked get/set loops,
 * the step body and the FMU state copy. Each shell keeps only its signatures, its status
 * type and what its version alone has (FMI 2.0's fmi2Terminated, FMI 3.0's time variable
 * and nValues). Status codes are the numbers both versions share: OK 0, Warning 1,
 * Discard 2, Error 3. Included once by each shell (static functions). */
#ifndef BUSCOSIM_SHELL_CORE_H
#define BUSCOSIM_SHELL_CORE_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

enum { SH_OK = 0, SH_DISCARD = 2, SH_ERROR = 3 };

/* ST_STEP: stepping (co-simulation) or continuous-time mode (Model Exchange); ST_EVENT:
 * Model Exchange's event mode */
typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR, ST_EVENT } Phase;

#define M(x) (1u << (x))
#define ANY (M(ST_INSTANTIATED) | M(ST_INIT) | M(ST_STEP) | M(ST_TERMINATED) | M(ST_ERROR) | \
             M(ST_EVENT))
#define GETTERS (M(ST_INIT) | M(ST_STEP) | M(ST_TERMINATED) | M(ST_ERROR) | M(ST_EVENT))
#define SETTERS (M(ST_INSTANTIATED) | M(ST_INIT) | M(ST_STEP) | M(ST_EVENT))

typedef struct Shell Shell;
/* the version's logger call: (instance, status, category, message) */
typedef void (*shell_emit_t)(Shell *s, int status, const char *category, const char *message);

struct Shell {               /* the first member of each version's Instance */
    Values v;
    Values start;            /* start values, for Reset */
    Phase phase;
    char name[128];
    int logging;
    int dirty;               /* inputs or parameters set since the outputs were computed */
    int terminated;          /* the model asked to end the simulation */
    double time;
    shell_emit_t emit;
    const char *rules;       /* the standard's section of the state machine, for messages */
};

static void shell_log(Shell *c, int st, const char *cat, const char *fmt, ...) {
    char buf[MSG_LEN + 128];
    va_list ap;
    if (!c->emit || (st == SH_OK && !c->logging)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->emit(c, st, cat, buf);
}

static int shell_fail(Shell *c, const char *fn, const char *why) {
    shell_log(c, SH_ERROR, "logStatusError", "%s: %s", fn, why);
    c->phase = ST_ERROR;
    return SH_ERROR;
}

static int shell_allowed(Shell *c, const char *fn, unsigned mask) {
    if (!c) return 0;
    if (mask & (1u << c->phase)) return 1;
    shell_log(c, SH_ERROR, "logStatusError", "%s: illegal call in state %d (%s)", fn,
              (int)c->phase, c->rules);
    c->phase = ST_ERROR;
    return 0;
}

static void set_start(Values *v) {
    memset(v, 0, sizeof *v);
    for (int k = 0; k < N_REAL; k++) v->r[k] = REAL_START[k];
    for (int k = 0; k < N_INT; k++) v->i[k] = INT_START[k];
    for (int k = 0; k < N_STRING; k++) snprintf(v->s[k], STRING_LEN, "%s", STRING_START[k]);
}

static void shell_init(Shell *c, const char *name, int logging, shell_emit_t emit,
                       const char *rules) {
    c->emit = emit;
    c->rules = rules;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "?");
    c->logging = logging ? 1 : 0;
    set_start(&c->v);
    c->start = c->v;
    c->phase = ST_INSTANTIATED;
    c->dirty = 1;
}

/* ------------------------------------------------------------------ life cycle */
static int shell_exit_init(Shell *c, const char *fn) {
    char msg[MSG_LEN] = "";
    if (!shell_allowed(c, fn, M(ST_INIT))) return SH_ERROR;
    if (model_initialize(&c->v, msg)) return shell_fail(c, "initialization failed", msg);
#ifdef BUSCOSIM_MODEL_EXCHANGE
    model_me_start(&c->v);
    c->dirty = 0;
    c->phase = ST_EVENT;              /* FMI 2.0.2 3.2.3: initialization ends in event mode */
#else
    c->phase = ST_STEP;
#endif
    return SH_OK;
}

static int shell_terminate(Shell *c, const char *fn) {
    if (!shell_allowed(c, fn, M(ST_STEP) | M(ST_EVENT) | M(ST_ERROR))) return SH_ERROR;
    c->phase = ST_TERMINATED;
    return SH_OK;
}

static int shell_reset(Shell *c, const char *fn) {
    if (!shell_allowed(c, fn, ANY)) return SH_ERROR;
    c->v = c->start;
    c->phase = ST_INSTANTIATED;
    c->dirty = 1;
    c->terminated = 0;
    return SH_OK;
}

/* ------------------------------------------------------------------ get / set */
/* in initialization mode the outputs follow the inputs and parameters set so far (a master
 * propagates connected inputs before exiting); invalid parameters are reported by
 * ExitInitializationMode, until then the outputs keep their previous values */
static void shell_refresh(Shell *c) {
    char msg[MSG_LEN] = "";
#ifdef BUSCOSIM_MODEL_EXCHANGE
    /* Model Exchange: the outputs follow the states and inputs set (a failure keeps the
     * previous outputs; fmi2GetDerivatives reports it) */
    if ((c->phase == ST_STEP || c->phase == ST_EVENT) && c->dirty) {
        if (model_me_outputs(&c->v, msg) == 0) c->dirty = 0;
        return;
    }
#endif
    if (c->phase != ST_INIT || !c->dirty) return;
    if (model_initialize(&c->v, msg) == 0) c->dirty = 0;
}

/* the slot of vr in a table of n variables that starts at value reference base, or -1 */
static int shell_slot(Shell *c, const char *fn, unsigned vr, int base, int n) {
    if ((int)vr >= base && (int)vr < base + n) return (int)vr - base;
    shell_log(c, SH_ERROR, "logStatusError", "%s: unknown value reference %u", fn, vr);
    c->phase = ST_ERROR;
    return -1;
}

/* causality codes: 'i' input, 'o' output, 'p' fixed parameter, 't' tunable, 'l' local */
static int shell_settable(Shell *c, const char *fn, char causality, unsigned vr) {
    const char *why = NULL;
    if (causality == 'p' && !(c->phase == ST_INSTANTIATED || c->phase == ST_INIT))
        why = "a fixed parameter after initialization";
    else if (causality != 'i' && causality != 't' && causality != 'p')
        why = "not an input";
    if (!why) return 1;
    shell_log(c, SH_ERROR, "logStatusError", "%s: value reference %u (%s) cannot be set now",
              fn, vr, why);
    c->phase = ST_ERROR;
    return 0;
}

/* Reals: value references base .. base + N_REAL_VARS; time_vr (>= 0) reads the time */
static int shell_get_reals(Shell *c, const char *fn, const unsigned vr[], size_t n,
                           double out[], int base, long time_vr) {
    if (!shell_allowed(c, fn, GETTERS)) return SH_ERROR;
    shell_refresh(c);
    for (size_t k = 0; k < n; k++) {
        if (time_vr >= 0 && (long)vr[k] == time_vr) { out[k] = c->time; continue; }
        int s = shell_slot(c, fn, vr[k], base, N_REAL_VARS);
        if (s < 0) return SH_ERROR;
        out[k] = c->v.r[s];
    }
    return SH_OK;
}

static int shell_set_reals(Shell *c, const char *fn, const unsigned vr[], size_t n,
                           const double in[], int base) {
    if (!shell_allowed(c, fn, SETTERS)) return SH_ERROR;
    c->dirty = 1;
    for (size_t k = 0; k < n; k++) {
        int s = shell_slot(c, fn, vr[k], base, N_REAL_VARS);
        if (s < 0 || !shell_settable(c, fn, REAL_CAUSALITY[s], vr[k])) return SH_ERROR;
        c->v.r[s] = in[k];
    }
    return SH_OK;
}

static int shell_get_ints(Shell *c, const char *fn, const unsigned vr[], size_t n, int out[],
                          int base) {
    if (!shell_allowed(c, fn, GETTERS)) return SH_ERROR;
    shell_refresh(c);
    for (size_t k = 0; k < n; k++) {
        int s = shell_slot(c, fn, vr[k], base, N_INT_VARS);
        if (s < 0) return SH_ERROR;
        out[k] = c->v.i[s];
    }
    return SH_OK;
}

static int shell_set_ints(Shell *c, const char *fn, const unsigned vr[], size_t n,
                          const int in[], int base) {
    if (!shell_allowed(c, fn, SETTERS)) return SH_ERROR;
    c->dirty = 1;
    for (size_t k = 0; k < n; k++) {
        int s = shell_slot(c, fn, vr[k], base, N_INT_VARS);
        if (s < 0 || !shell_settable(c, fn, INT_CAUSALITY[s], vr[k])) return SH_ERROR;
        c->v.i[s] = in[k];
    }
    return SH_OK;
}

static int shell_get_strings(Shell *c, const char *fn, const unsigned vr[], size_t n,
                             const char *out[], int base) {
    if (!shell_allowed(c, fn, GETTERS)) return SH_ERROR;
    shell_refresh(c);
    for (size_t k = 0; k < n; k++) {
        int s = shell_slot(c, fn, vr[k], base, N_STRING_VARS);
        if (s < 0) return SH_ERROR;
        out[k] = c->v.s[s];
    }
    return SH_OK;
}

static int shell_set_strings(Shell *c, const char *fn, const unsigned vr[], size_t n,
                             const char *const in[], int base) {
    if (!shell_allowed(c, fn, SETTERS)) return SH_ERROR;
    c->dirty = 1;
    for (size_t k = 0; k < n; k++) {
        int s = shell_slot(c, fn, vr[k], base, N_STRING_VARS);
        if (s < 0 || !shell_settable(c, fn, STRING_CAUSALITY[s], vr[k])) return SH_ERROR;
        if (!in[k] || strlen(in[k]) >= STRING_LEN)
            return shell_fail(c, fn, "string missing or too long");
        snprintf(c->v.s[s], STRING_LEN, "%s", in[k]);
    }
    return SH_OK;
}

/* a type this FMU has no variables of: any value reference is unknown */
static int shell_none(Shell *c, const char *fn, size_t n) {
    return n ? shell_fail(c, fn, "this FMU has no variables of this type") : SH_OK;
}

/* ------------------------------------------------------------------ step */
/* Advance from t by h. Discard (the step was not completed, the last successful time stays
 * at t; the reason is logged) when the model fails; rc 2 of the model: it asks to end the
 * simulation (c->terminated). */
static int shell_step(Shell *c, const char *fn, double t, double h) {
    char msg[MSG_LEN] = "";
    if (!shell_allowed(c, fn, M(ST_STEP))) return SH_ERROR;
    if (!(h > 0) || !isfinite(t)) return shell_fail(c, fn, "step size must be > 0");
    int rc = model_step(&c->v, t, h, msg);
    if (rc) {
        c->terminated = rc == 2;
        shell_log(c, SH_DISCARD, "logStatusDiscard", "%s: %s at t = %.6g s: %s", fn,
                  rc == 2 ? "end of the simulation requested" : "doStep failed", t, msg);
        return SH_DISCARD;
    }
    c->time = t + h;
    return SH_OK;
}

/* ------------------------------------------------------------------ FMU state */
/* a state is a copy of the whole instance (``size`` bytes: the version's Instance);
 * restoring takes its values, phase and time */
static int shell_get_state(Shell *c, const char *fn, void **state, size_t size) {
    if (!shell_allowed(c, fn, ANY & ~M(ST_ERROR))) return SH_ERROR;
    if (!*state) *state = malloc(size);
    if (!*state) return shell_fail(c, fn, "out of memory");
    memcpy(*state, c, size);
    return SH_OK;
}

static int shell_set_state(Shell *c, const char *fn, const void *state) {
    const Shell *s = state;
    if (!shell_allowed(c, fn, ANY & ~M(ST_ERROR))) return SH_ERROR;
    if (!s) return shell_fail(c, fn, "no state given");
    c->v = s->v;
    c->phase = s->phase;
    c->time = s->time;
    return SH_OK;
}

static void shell_free_state(void **state) {
    if (state && *state) { free(*state); *state = NULL; }
}

static int shell_serialize(Shell *c, const char *fn, const void *state, unsigned tag,
                           unsigned char out[], size_t cap, size_t size) {
    if (!state || cap < sizeof tag + size) return shell_fail(c, fn, "buffer too small");
    memcpy(out, &tag, sizeof tag);
    memcpy(out + sizeof tag, state, size);
    return SH_OK;
}

static int shell_deserialize(Shell *c, const char *fn, const unsigned char in[], size_t len,
                             unsigned want, void **state, size_t size) {
    unsigned tag;
    if (len != sizeof tag + size) return shell_fail(c, fn, "size does not match this FMU");
    memcpy(&tag, in, sizeof tag);
    if (tag != want) return shell_fail(c, fn, "not a state of this FMU");
    if (!*state) *state = malloc(size);
    if (!*state) return shell_fail(c, fn, "out of memory");
    memcpy(*state, in + sizeof tag, size);
    return SH_OK;
}

#endif
