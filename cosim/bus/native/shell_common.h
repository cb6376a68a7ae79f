/* What the FMI 2.0 and FMI 3.0 shells (fmi2_shell.c, fmi3_shell.c) share: the phases of an
 * instance, the masks of the phases a call is allowed in, the start values, and the rule
 * of which variables may be set when. Included once by each shell (static functions). */
#ifndef BUSCOSIM_SHELL_COMMON_H
#define BUSCOSIM_SHELL_COMMON_H

#include <stdio.h>
#include <string.h>
#include "model.h"

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } Phase;

#define M(x) (1u << (x))
#define ANY (M(ST_INSTANTIATED) | M(ST_INIT) | M(ST_STEP) | M(ST_TERMINATED) | M(ST_ERROR))
#define GETTERS (M(ST_INIT) | M(ST_STEP) | M(ST_TERMINATED) | M(ST_ERROR))
#define SETTERS (M(ST_INSTANTIATED) | M(ST_INIT) | M(ST_STEP))

static void set_start(Values *v) {
    memset(v, 0, sizeof *v);
    for (int k = 0; k < N_REAL; k++) v->r[k] = REAL_START[k];
    for (int k = 0; k < N_INT; k++) v->i[k] = INT_START[k];
    for (int k = 0; k < N_STRING; k++) snprintf(v->s[k], STRING_LEN, "%s", STRING_START[k]);
}

/* causality codes: 'i' input, 'o' output, 'p' fixed parameter, 't' tunable, 'l' local.
 * NULL if a variable of this causality may be set in this phase, else why not. */
static const char *not_settable(char causality, Phase phase) {
    if (causality == 'i' || causality == 't') return NULL;
    if (causality == 'p' && (phase == ST_INSTANTIATED || phase == ST_INIT)) return NULL;
    return causality == 'p' ? "a fixed parameter after initialization" : "not an input";
}

#endif
