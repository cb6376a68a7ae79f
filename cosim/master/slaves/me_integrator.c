/* The integration of a Model Exchange FMU between communication points, in C: what
 * model_exchange.py's Python integration does, call for call (the same FMI and CVODE calls
 * in the same order, so the same numbers to the last bit), without the interpreter in
 * CVODE's right-hand side and root callbacks.
 *
 * CVODE (SUNDIALS 7, the libraries fmpy ships) is created and configured by the binding
 * (me_native.py) with fmpy's settings and these callbacks; its functions used here arrive as
 * addresses in the context. me_step has the signature of fmi2DoStep and me_set_real/
 * me_get_real those of fmi2SetReal/GetReal on the context, so the stepping core calls a
 * Model Exchange FMU as it calls a co-simulation one. Events follow FMI 2.0.2 3.2.2 /
 * FMI 3.0 3.2.3: time events end an interval, state events are CVODE's roots, step events
 * come from completedIntegratorStep; each is handled in event mode with event iteration,
 * then CVODE restarts. Continuous inputs: once the master has written one, CVODE stops at
 * every communication point (CVodeSetStopTime) instead of integrating past it and
 * interpolating back, so that the inputs written there hold from there on. A held input that
 * changes value at a point is a jump of the right-hand side: the BDF history from before it
 * is not valid after it (kept, it moved a controller loop's result by 3e-3 relative and made
 * CVODE fail on a stiff pair, issue 43), so CVODE restarts there, as fmpy and OMSimulator
 * treat input discontinuities; cheaply: no re-allocation, and the last accepted internal
 * step as the first one (CVODE's initial-step estimate skipped). An unchanged input keeps
 * the history, and so does an input declared smooth (the samples of a smooth signal: an
 * extrapolated connection, the linearization's sine). */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <string.h>

typedef void *N_Vector;
typedef int (*cvode_t)(void *, double, N_Vector, double *, int);
typedef int (*reinit_t)(void *, double, N_Vector);
typedef int (*count_t)(void *, long *);
typedef int (*stop_t)(void *, double);
typedef int (*last_step_t)(void *, double *);
typedef double *(*data_t)(N_Vector);

typedef int (*set_time_t)(void *, double);
typedef int (*vec_t)(void *, double *, size_t);
typedef int (*mode_fn_t)(void *);
typedef int (*completed2_t)(void *, int, int *, int *);
typedef int (*completed3_t)(void *, bool, bool *, bool *);
typedef struct { int need, terminate, nominals, values, defined; double next; } event_info2;
typedef int (*new_discrete2_t)(void *, event_info2 *);
typedef int (*update3_t)(void *, bool *, bool *, bool *, bool *, bool *, double *);
typedef int (*set2_t)(void *, const unsigned *, size_t, const double *);
typedef int (*get2_t)(void *, const unsigned *, size_t, double *);
typedef int (*set3_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*get3_t)(void *, const unsigned *, size_t, double *, size_t);

#define CV_NORMAL 1
#define CV_ROOT_RETURN 2
#define MAX_KNOWN 64

/* the FMU functions, by index (me_native.FUNCTIONS names them for messages) */
enum { F_SET_TIME, F_SET_X, F_GET_X, F_GET_DX, F_GET_Z, F_NOMINALS, F_COMPLETED,
       F_ENTER_EVENT, F_UPDATE, F_ENTER_CT, F_SET_REAL, F_GET_REAL, N_FUNCS };
/* the CVODE functions */
enum { S_CVODE, S_REINIT, S_DATA, S_NSTEPS, S_NRHS, S_NERR, S_NROOT, S_STOP, S_LAST_STEP,
       S_INIT_STEP, N_SUN };

typedef struct {
    void *comp;
    void *fn[N_FUNCS];
    void *sun[N_SUN];
    void *cvode_mem;
    N_Vector x;
    double *px, *pabstol;
    double reltol;
    int version, nx, nz, discrete, needs_completed;
    /* the integration's state (the Python integration reads and writes the same fields) */
    double time, next_event, last_time;
    int has_next_event, terminate;
    long counts[6];        /* events: time, state, step, input; restarts, at input jumps */
    long totals[4];        /* CVODE's steps, rhs, error test failures, root evaluations */
    /* the first failed FMU call (index, status) and CVODE's error */
    int failed_fn, failed_status, cvode_flag;
    /* the last value written to each continuous input (an unchanged one is not passed on) */
    int n_known;
    unsigned known_vr[MAX_KNOWN];
    double known_value[MAX_KNOWN];
    /* a continuous input changed value since the last step: restart before the next */
    int jumped;
    /* the inputs that carry a smooth signal (their changes are no jumps) */
    int n_smooth;
    unsigned smooth_vr[MAX_KNOWN];
} me_ctx;

static int is_smooth(const me_ctx *c, unsigned vr) {
    for (int j = 0; j < c->n_smooth; j++)
        if (c->smooth_vr[j] == vr) return 1;
    return 0;
}

/* the binding checks its record against this before using the library */
size_t me_ctx_size(void) { return sizeof(me_ctx); }

static int note(me_ctx *c, int fn, int status) {
    if (status > 1 && c->failed_fn < 0) { c->failed_fn = fn; c->failed_status = status; }
    return status;
}

static int vec(me_ctx *c, int fn, double *v, size_t n) {
    return note(c, fn, ((vec_t)c->fn[fn])(c->comp, v, n));
}

static int set_time(me_ctx *c, double t) {
    return note(c, F_SET_TIME, ((set_time_t)c->fn[F_SET_TIME])(c->comp, t));
}

/* CVODE's callbacks: fmpy's CVodeSolver.f and .g (their statuses ignored, as there:
 * a failure is remembered and raised after CVode returns) */
int me_rhs(double t, N_Vector y, N_Vector ydot, void *user) {
    me_ctx *c = user;
    data_t data = (data_t)c->sun[S_DATA];
    set_time(c, t);
    if (c->discrete) {
        data(ydot)[0] = 0.0;
    } else {
        vec(c, F_SET_X, data(y), (size_t)c->nx);
        vec(c, F_GET_DX, data(ydot), (size_t)c->nx);
    }
    return 0;
}

int me_roots(double t, N_Vector y, double *gout, void *user) {
    me_ctx *c = user;
    set_time(c, t);
    if (!c->discrete) vec(c, F_SET_X, ((data_t)c->sun[S_DATA])(y), (size_t)c->nx);
    vec(c, F_GET_Z, gout, (size_t)c->nz);
    return 0;
}

static int close_to(double a, double b) {     /* model_exchange._close */
    double scale = fabs(b) > 1.0 ? fabs(b) : 1.0;
    return fabs(a - b) <= 1e-12 * scale;
}

/* CVodeReInit at the current time, the first step hin (0: CVODE estimates it); CVODE's
 * counters (which it zeroes) kept in totals */
static void reinit(me_ctx *c, double hin) {
    for (int k = 0; k < 4; k++) {
        long n = 0;
        ((count_t)c->sun[S_NSTEPS + k])(c->cvode_mem, &n);
        c->totals[k] += n;
    }
    if (!c->discrete) {
        vec(c, F_GET_X, c->px, (size_t)c->nx);
        vec(c, F_NOMINALS, c->pabstol, (size_t)c->nx);
        for (int i = 0; i < c->nx; i++) c->pabstol[i] *= c->reltol;
    }
    ((reinit_t)c->sun[S_REINIT])(c->cvode_mem, c->time, c->x);
    ((stop_t)c->sun[S_INIT_STEP])(c->cvode_mem, hin);
    c->counts[4]++;
}

/* the restart after an event: CVODE estimates its first step */
void me_reset(me_ctx *c) { reinit(c, 0.0); }

/* the restart at an input's jump: the last accepted step as the first (the solution's scale
 * has not changed, only its slope); counted apart too */
void me_restart_at_jump(me_ctx *c) {
    double h_last = 0.0;
    ((last_step_t)c->sun[S_LAST_STEP])(c->cvode_mem, &h_last);
    c->jumped = 0;
    c->counts[5]++;
    reinit(c, h_last > 0.0 ? h_last : 0.0);
}

/* discrete states updated until none changes; 1 on a failed call */
static int event_iteration(me_ctx *c) {
    for (;;) {
        int need, terminate, defined, s;
        double next;
        if (c->version == 2) {
            event_info2 e = {0, 0, 0, 0, 0, 0.0};
            s = ((new_discrete2_t)c->fn[F_UPDATE])(c->comp, &e);
            need = e.need; terminate = e.terminate; defined = e.defined; next = e.next;
        } else {
            bool b[5] = {false, false, false, false, false};
            next = 0.0;
            s = ((update3_t)c->fn[F_UPDATE])(c->comp, &b[0], &b[1], &b[2], &b[3], &b[4], &next);
            need = b[0]; terminate = b[1]; defined = b[4];
        }
        if (note(c, F_UPDATE, s) > 1) return 1;
        if (terminate) { c->terminate = 1; c->last_time = c->time; return 0; }
        if (!need) { c->has_next_event = defined; c->next_event = defined ? next : 0.0; return 0; }
    }
}

static int mode(me_ctx *c, int fn) { return note(c, fn, ((mode_fn_t)c->fn[fn])(c->comp)) > 1; }

/* after enterEventMode (and the inputs an event applies): iterate, back to continuous time,
 * restart CVODE; 1 on a failed call */
int me_finish_event(me_ctx *c) {
    if (event_iteration(c)) return 1;
    if (c->terminate) return 0;
    if (mode(c, F_ENTER_CT)) return 1;
    me_reset(c);
    return 0;
}

/* exitInitializationMode done: the initial event iteration and continuous-time mode */
int me_initial_event(me_ctx *c) {
    if (event_iteration(c)) return 1;
    return mode(c, F_ENTER_CT);
}

/* one CVode call towards t_end and what follows it; 1 on a failure */
static int integrate_to(me_ctx *c, double t_end) {
    double t_next = t_end, tret = 0.0;
    if (c->has_next_event && c->next_event < t_end && !close_to(c->next_event, t_end))
        t_next = c->next_event > c->time ? c->next_event : c->time;
    if (c->n_known) ((stop_t)c->sun[S_STOP])(c->cvode_mem, t_end);
    int flag = ((cvode_t)c->sun[S_CVODE])(c->cvode_mem, t_next, c->x, &tret, CV_NORMAL);
    if (!c->discrete) vec(c, F_SET_X, c->px, (size_t)c->nx);
    if (flag < 0) { c->cvode_flag = flag; return 1; }
    int state_event = flag == CV_ROOT_RETURN, step_event = 0;
    set_time(c, tret);
    c->time = tret;
    if (c->failed_fn >= 0) return 1;
    if (c->needs_completed) {
        int s, event, terminate;
        if (c->version == 2) {
            int e = 0, t = 0;
            s = ((completed2_t)c->fn[F_COMPLETED])(c->comp, 1, &e, &t);
            event = e; terminate = t;
        } else {
            bool e = false, t = false;
            s = ((completed3_t)c->fn[F_COMPLETED])(c->comp, true, &e, &t);
            event = e; terminate = t;
        }
        if (note(c, F_COMPLETED, s) > 1) return 1;
        step_event = event != 0;
        if (terminate) { c->terminate = 1; c->last_time = tret; return 0; }
    }
    int time_event = c->has_next_event && close_to(tret, c->next_event);
    if (state_event || time_event || step_event) {
        c->counts[0] += time_event;
        c->counts[1] += state_event;
        c->counts[2] += step_event;
        if (mode(c, F_ENTER_EVENT)) return 1;
        return me_finish_event(c);
    }
    return 0;
}

/* fmi2DoStep's signature: 0 (fmi2OK) integrated to t + h; 2 (fmi2Discard) the FMU asked to
 * terminate (terminate is set); 3 (fmi2Error) a call failed (failed_fn, failed_status) or
 * CVODE did (cvode_flag). The caller applies queued discrete inputs before. */
int me_step(me_ctx *c, double t, double h, int no_prior) {
    (void)no_prior;
    if (c->terminate) return 2;
    if (c->jumped) me_restart_at_jump(c);
    double t_end = t + h;
    while (!c->terminate && !close_to(c->time, t_end))
        if (integrate_to(c, t_end)) return 3;
    return c->terminate ? 2 : 0;
}

/* fmi2SetReal's signature on continuous inputs: passed on when a value differs from the
 * last one written to that input (or none was) */
int me_set_real(me_ctx *c, const unsigned *vr, size_t n, const double *v) {
    int changed = 0, jump = 0;
    for (size_t k = 0; k < n; k++) {
        int j = 0;
        while (j < c->n_known && c->known_vr[j] != vr[k]) j++;
        if (j == c->n_known) {
            changed = 1;
            jump |= !is_smooth(c, vr[k]);
            if (j < MAX_KNOWN) { c->known_vr[j] = vr[k]; c->n_known++; } else continue;
        } else if (c->known_value[j] != v[k]) {
            changed = 1;
            jump |= !is_smooth(c, vr[k]);
        }
        c->known_value[j] = v[k];
    }
    if (!changed) return 0;
    if (jump) c->jumped = 1;
    int s = c->version == 2 ? ((set2_t)c->fn[F_SET_REAL])(c->comp, vr, n, v)
                            : ((set3_t)c->fn[F_SET_REAL])(c->comp, vr, n, v, n);
    return note(c, F_SET_REAL, s);
}

int me_get_real(me_ctx *c, const unsigned *vr, size_t n, double *v) {
    int s = c->version == 2 ? ((get2_t)c->fn[F_GET_REAL])(c->comp, vr, n, v)
                            : ((get3_t)c->fn[F_GET_REAL])(c->comp, vr, n, v, n);
    return note(c, F_GET_REAL, s);
}
