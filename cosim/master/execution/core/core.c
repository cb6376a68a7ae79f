/* The compiled stepping core of the master: fixed-step Gauss-Seidel or Jacobi over FMI 2.0
 * and FMI 3.0 co-simulation instances whose variables are all Real (FMI 3.0: scalar Float64), the connection plan (scale, offset,
 * first-order extrapolation), the scenario events (values per step, given per chunk) and the
 * recorder's rows. It computes exactly what cosim/master/execution/algorithm.py does, operation for
 * operation (built with -ffp-contract=off: y * scale + offset is two roundings, as in Python),
 * and hands control back to Python at the end of a chunk or at the first step that is not
 * plain (a status other than OK/Warning, a non-finite output): Python then finishes that step
 * with the master's own rules, so messages and FMI status semantics stay in one place. */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <string.h>

typedef int (*do_step_t)(void *, double, double, int);
typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
typedef int (*set_real_t)(void *, const unsigned *, size_t, const double *);
/* FMI 3.0: fmi3DoStep with its out flags, fmi3Get/SetFloat64 with nValues */
typedef int (*do_step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*get3_t)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*set3_t)(void *, const unsigned *, size_t, const double *, size_t);

typedef struct {
    void *comp;
    do_step_t do_step;
    get_real_t get_real;
    set_real_t set_real;
    int n_out, n_in;
    const unsigned *out_vr, *in_vr;
    double *out, *prev, *in, *scratch;  /* scratch: the outputs being read (n_out) */
    int version;                        /* 2 or 3 */
    bool *event, *terminate, *early;    /* FMI 3.0: fmi3DoStep's flags (the slave's own) */
    double *last_time;
} core_inst;

/* One FMI call of an instance in its version's signature. A step that returns OK or
 * Warning but asks to terminate (or returned early) is not plain: *flagged is set and
 * Python's rules finish it (the slave reads the same flags). */
static int call_step(core_inst *in, double t, double h, int *flagged) {
    *flagged = 0;
    if (in->version != 3) return in->do_step(in->comp, t, h, 1);
    int s = ((do_step3_t)(void *)in->do_step)(in->comp, t, h, true, in->event, in->terminate,
                                               in->early, in->last_time);
    if (s <= 1 && (*in->terminate || *in->early)) *flagged = 1;
    return s;
}

static int call_set(core_inst *in, const double *values) {
    if (in->version != 3) return in->set_real(in->comp, in->in_vr, (size_t)in->n_in, values);
    return ((set3_t)(void *)in->set_real)(in->comp, in->in_vr, (size_t)in->n_in, values,
                                          (size_t)in->n_in);
}

static int call_get(core_inst *in, double *values) {
    if (in->version != 3) return in->get_real(in->comp, in->out_vr, (size_t)in->n_out, values);
    return ((get3_t)(void *)in->get_real)(in->comp, in->out_vr, (size_t)in->n_out, values,
                                          (size_t)in->n_out);
}

typedef struct {
    int src, src_slot, dst, dst_slot, extrapolate;
    double scale, offset;
} core_link;

typedef struct {
    int n_inst;
    core_inst *inst;
    int n_links;
    const core_link *links;        /* sorted by target instance, in the plan's order */
    const int *link_start;         /* n_inst + 1: links into instance i: [start[i], start[i+1]) */
    const int *order;              /* stepping order (Gauss-Seidel) */
    int jacobi;
    int n_over;                    /* events: target instance, slot, linked, last value */
    const int *over_inst, *over_slot, *over_linked;
    double *over_last;
    const double *over_values;     /* chunk rows x n_over, NAN = no value (None) */
    int n_cols;                    /* recorded columns: instance, 1 = output / 0 = input, slot */
    const int *col_inst, *col_out, *col_slot;
    long decimation, n_steps;
    double t0, h;
    /* progress, read by another thread while an FMU call runs (the watchdog) */
    volatile long k;
    volatile int at;               /* instance being called, -1 between calls */
    volatile int call;             /* 0 none, 1 set, 2 step, 3 get */
    /* why the core stopped early: 0 chunk done, 1 set, 2 step, 3 get failed, 4 non-finite,
     * 5 an FMU call crashed (recovery on): fail_status is the signal, call the call */
    int why, fail_inst, fail_pos, fail_status, fail_slot;
    double h_last;                 /* the last step's size: t0 + (n-1) h + h_last == stop */
    int fail_call;                 /* why = 5: the call that crashed (1 set, 2 step, 3 get) */
} core_run;

static void set_inputs(core_run *r, int i, long k, long row, const int *stepped) {
    core_inst *in = &r->inst[i];
    for (int j = r->link_start[i]; j < r->link_start[i + 1]; j++) {
        const core_link *ln = &r->links[j];
        const core_inst *src = &r->inst[ln->src];
        double y = src->out[ln->src_slot];
        if (ln->extrapolate && k > 0) {            /* no history before the first step */
            double y_prev = src->prev[ln->src_slot];
            y = stepped[ln->src] ? 0.5 * (y + y_prev) : y + 0.5 * (y - y_prev);
        }
        in->in[ln->dst_slot] = y * ln->scale + ln->offset;
    }
    for (int j = 0; j < r->n_over; j++) {
        if (r->over_inst[j] != i) continue;
        double v = r->over_values[row * r->n_over + j];
        if (!isnan(v)) in->in[r->over_slot[j]] = v;
    }
}

static void update_overrides(core_run *r, long row) {
    /* the master's _overrides: a value equal to the last one on an unlinked input is not
     * passed on again (NAN marks it "not passed" for set_inputs) */
    double *vals = (double *)r->over_values + row * r->n_over;
    for (int j = 0; j < r->n_over; j++) {
        double v = vals[j];
        if (isnan(v) || (v == r->over_last[j] && !r->over_linked[j])) {
            vals[j] = NAN;
            continue;
        }
        r->over_last[j] = v;
    }
}

static int write_inputs(core_run *r, int i) {
    core_inst *in = &r->inst[i];
    if (!in->n_in) return 0;
    r->at = i; r->call = 1;
    int s = call_set(in, in->in);
    r->at = -1; r->call = 0;
    if (s > 1) { r->why = 1; r->fail_inst = i; r->fail_status = s; return 1; }
    return 0;
}

static int step_one(core_run *r, int i, double t) {
    core_inst *in = &r->inst[i];
    r->at = i; r->call = 2;
    int flagged;
    int s = call_step(in, t, r->k == r->n_steps - 1 ? r->h_last : r->h, &flagged);
    r->at = -1; r->call = 0;
    if (s > 1 || flagged) { r->why = 2; r->fail_inst = i; r->fail_status = s; return 1; }
    return 0;
}

static int read_outputs(core_run *r, int i) {
    core_inst *in = &r->inst[i];
    if (in->n_out) {
        r->at = i; r->call = 3;
        int s = call_get(in, in->scratch);
        r->at = -1; r->call = 0;
        if (s > 1) { r->why = 3; r->fail_inst = i; r->fail_status = s; return 1; }
        double sum = 0.0;                   /* Python's sum(): left to right */
        for (int j = 0; j < in->n_out; j++) sum += in->scratch[j];
        if (!isfinite(sum)) {
            for (int j = 0; j < in->n_out; j++) {
                if (!isfinite(in->scratch[j])) {
                    r->why = 4; r->fail_inst = i; r->fail_slot = j; return 1;
                }
            }
        }
    }
    double *old_prev = in->prev;            /* out_prev, out_values = out_values, values */
    in->prev = in->out;
    in->out = in->scratch;
    in->scratch = old_prev;
    return 0;
}

static void record(core_run *r, long k, double *rows, long *n_rows) {
    if (k % r->decimation && k != r->n_steps) return;
    double *row = rows + (*n_rows) * (r->n_cols + 1);
    row[0] = (double)k;
    for (int j = 0; j < r->n_cols; j++) {
        const core_inst *in = &r->inst[r->col_inst[j]];
        row[j + 1] = r->col_out[j] ? in->out[r->col_slot[j]] : in->in[r->col_slot[j]];
    }
    (*n_rows)++;
}

/* ---- crash recovery (core_recover_install): an FMU call's fatal signal ends the chunk ----
 * A run in the caller's own process (the Python API's isolate="never") need not take the
 * interpreter down with a crashing FMU: while this thread steps a chunk, a fatal signal of
 * its FMU calls jumps back to the chunk's start (siglongjmp), which returns why = 5 naming
 * the instance, the call and the signal (a signal in the core's own code between calls is
 * not taken: it is a bug of ours, not an FMU's). The instance is not called again (not even freed):
 * its memory, and possibly the process's, may be damaged, which the caller is told. A
 * signal in another thread, or outside a chunk, goes to the handler there was before (the
 * crash guard's finisher, Python's faulthandler, or the default: the process dies). */
/* not SIGABRT: glibc aborts from inside malloc on a heap the FMU corrupted, with the arena's
 * lock held; jumping out of that would leave the next allocation of this thread waiting for
 * ever. An abort goes to the crash guard, whose execve starts afresh. */
static const int CRASH_SIGNALS[] = {SIGSEGV, SIGBUS, SIGILL, SIGFPE};
#define N_CRASH_SIGNALS (int)(sizeof CRASH_SIGNALS / sizeof CRASH_SIGNALS[0])
static struct sigaction g_before[N_CRASH_SIGNALS];
static int g_recover;
static volatile long g_recovered;              /* crashes recovered (core_recovered) */
static __thread sigjmp_buf *t_jump;           /* armed while this thread steps a chunk */
static __thread core_run *t_run;              /* the run of that chunk */
static __thread volatile sig_atomic_t t_signal;

static void on_crash(int sig, siginfo_t *info, void *context) {
    if (t_jump && t_run->at >= 0) {           /* in an FMU call (not in the core's own code) */
        t_signal = sig;
        siglongjmp(*t_jump, 1);
    }
    for (int i = 0; i < N_CRASH_SIGNALS; i++) {
        if (CRASH_SIGNALS[i] != sig) continue;
        struct sigaction *before = &g_before[i];
        if (before->sa_flags & SA_SIGINFO) {
            before->sa_sigaction(sig, info, context);
            return;
        }
        if (before->sa_handler != SIG_DFL && before->sa_handler != SIG_IGN) {
            before->sa_handler(sig);
            return;
        }
    }
    signal(sig, SIG_DFL);                      /* as without recovery: die by the signal */
    raise(sig);
}

/* Crash recovery on (the handlers there were are kept, for signals it does not take); 0 on
 * success. core_recover_remove() puts them back. */
int core_recover_install(void) {
    if (g_recover) return 0;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = on_crash;
    sa.sa_flags = SA_SIGINFO | SA_NODEFER | SA_ONSTACK;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < N_CRASH_SIGNALS; i++)
        if (sigaction(CRASH_SIGNALS[i], &sa, &g_before[i])) return 1;
    g_recover = 1;
    return 0;
}

long core_recovered(void) { return g_recovered; }

void core_recover_remove(void) {
    if (!g_recover) return;
    for (int i = 0; i < N_CRASH_SIGNALS; i++) sigaction(CRASH_SIGNALS[i], &g_before[i], NULL);
    g_recover = 0;
}

static long steps_loop(core_run *r, long k0, long k1, double *rows, long *n_rows);

/* Steps k0 .. k1-1 (event values: row k - k0 of over_values); rows of the recorded samples
 * k + 1 go to ``rows``. Returns the number of steps completed; r->why says why it stopped
 * early (then r->fail_pos is the failing instance's position in the order). */
long core_steps(core_run *r, long k0, long k1, double *rows, long *n_rows) {
    if (!g_recover) return steps_loop(r, k0, k1, rows, n_rows);
    sigjmp_buf jump;
    if (sigsetjmp(jump, 1)) {                  /* an FMU call crashed: r->at, r->call say which */
        t_jump = NULL;
        g_recovered++;
        r->why = 5;
        r->fail_inst = r->at;
        r->fail_call = r->call;
        r->fail_status = (int)t_signal;
        r->fail_pos = 0;
        for (int n = 0; n < r->n_inst; n++)
            if (r->order[n] == r->at) r->fail_pos = n;
        return r->k - k0;
    }
    t_run = r;
    t_jump = &jump;
    long done = steps_loop(r, k0, k1, rows, n_rows);
    t_jump = NULL;
    return done;
}

static long steps_loop(core_run *r, long k0, long k1, double *rows, long *n_rows) {
    int stepped[64];
    r->why = 0;
    *n_rows = 0;
    for (long k = k0; k < k1; k++) {
        double t = r->t0 + (double)k * r->h;
        long row = k - k0;
        r->k = k;
        if (r->n_over) update_overrides(r, row);
        for (int i = 0; i < r->n_inst; i++) stepped[i] = 0;
        if (r->jacobi) {
            for (int n = 0; n < r->n_inst; n++) {
                int i = r->order[n];
                set_inputs(r, i, k, row, stepped);
                if (write_inputs(r, i)) { r->fail_pos = n; return k - k0; }
            }
            for (int n = 0; n < r->n_inst; n++) {
                if (step_one(r, r->order[n], t)) { r->fail_pos = n; return k - k0; }
            }
            for (int n = 0; n < r->n_inst; n++) {
                if (read_outputs(r, r->order[n])) { r->fail_pos = n; return k - k0; }
            }
        } else {
            for (int n = 0; n < r->n_inst; n++) {
                int i = r->order[n];
                set_inputs(r, i, k, row, stepped);
                if (write_inputs(r, i) || step_one(r, i, t) || read_outputs(r, i)) {
                    r->fail_pos = n;
                    return k - k0;
                }
                stepped[i] = 1;
            }
        }
        record(r, k + 1, rows, n_rows);
    }
    r->k = k1;
    return k1 - k0;
}

int core_max_instances(void) { return 64; }

/* ---- CSV rows: %.12g, byte for byte what Python's '%.12g' % v writes (numpy.savetxt) ----
 * The 12 significant digits come from one double product x = a * 10^(11 - e), the power
 * correctly rounded (strtod): for x in [1e11, 1e12) its error is below 2.3e-4 (two roundings
 * of 2^-53 relative). Where x lies within 1e-3 of a rounding tie, or the power would leave
 * the double range, the value goes to snprintf, which rounds exactly like Python. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double P10[601];               /* 10^(k - 300) */
static char DIGITS2[201];             /* "000102...99" */
static int p10_ready = 0;

static void p10_init(void) {
    char text[16];
    for (int k = 0; k <= 600; k++) {
        snprintf(text, sizeof text, "1e%d", k - 300);
        P10[k] = strtod(text, NULL);
    }
    for (int k = 0; k < 100; k++) { DIGITS2[2 * k] = (char)('0' + k / 10); DIGITS2[2 * k + 1] = (char)('0' + k % 10); }
    p10_ready = 1;
}

static char *put_g12(char *p, double v) {
    if (isnan(v)) { memcpy(p, "nan", 3); return p + 3; }
    if (isinf(v)) { if (v < 0) *p++ = '-'; memcpy(p, "inf", 3); return p + 3; }
    if (v == 0.0) { if (signbit(v)) *p++ = '-'; *p++ = '0'; return p; }
    double a = fabs(v);
    int e2;
    frexp(a, &e2);                            /* a in [2^(e2-1), 2^e2): e is within one */
    int e = (int)floor((e2 - 1) * 0.30102999566398120);
    unsigned long long m = 0;
    int ok = 0;
    for (int tries = 0; tries < 4 && !ok; tries++) {
        int q = 11 - e + 300;
        if (q < 0 || q > 600) break;
        double x = a * P10[q];
        if (x >= 1e12) { e++; continue; }
        if (x < 1e11) { e--; continue; }
        double fl = floor(x), frac = x - fl;
        if (fabs(frac - 0.5) < 1e-3) break;
        m = (unsigned long long)fl + (frac > 0.5);
        if (m == 1000000000000ULL) { m = 100000000000ULL; e++; }
        ok = 1;
    }
    if (!ok) return p + sprintf(p, "%.12g", v);
    char d[12];
    unsigned hi = (unsigned)(m / 1000000ULL), lo = (unsigned)(m % 1000000ULL);
    for (int i = 10; i >= 6; i -= 2) { memcpy(d + i, DIGITS2 + 2 * (lo % 100), 2); lo /= 100; }
    for (int i = 4; i >= 0; i -= 2) { memcpy(d + i, DIGITS2 + 2 * (hi % 100), 2); hi /= 100; }
    int n = 12;
    while (n > 1 && d[n - 1] == '0') n--;        /* %g drops trailing zeros */
    if (v < 0) *p++ = '-';
    if (e >= -4 && e < 12) {
        if (e >= 0) {
            int whole = e + 1;
            memcpy(p, d, (size_t)whole); p += whole;
            if (n > whole) { *p++ = '.'; memcpy(p, d + whole, (size_t)(n - whole)); p += n - whole; }
        } else {
            *p++ = '0'; *p++ = '.';
            for (int i = 0; i < -e - 1; i++) *p++ = '0';
            memcpy(p, d, (size_t)n); p += n;
        }
        return p;
    }
    *p++ = d[0];
    if (n > 1) { *p++ = '.'; memcpy(p, d + 1, (size_t)(n - 1)); p += n - 1; }
    *p++ = 'e'; *p++ = e < 0 ? '-' : '+';
    int x = e < 0 ? -e : e;
    if (x >= 100) { *p++ = (char)('0' + x / 100); x %= 100; *p++ = (char)('0' + x / 10); *p++ = (char)('0' + x % 10); }
    else { *p++ = (char)('0' + x / 10); *p++ = (char)('0' + x % 10); }
    return p;
}

/* Rows of a C-contiguous rows x cols array as CSV text; the length, or -1 if ``cap`` is short
 * (32 bytes a field are always enough). */
long core_format_rows(const double *a, long rows, long cols, char *out, long cap) {
    char *p = out;
    if (cap < rows * cols * 32) return -1;
    if (!p10_ready) p10_init();
    for (long i = 0; i < rows; i++) {
        for (long j = 0; j < cols; j++) {
            p = put_g12(p, a[i * cols + j]);
            *p++ = j + 1 < cols ? ',' : '\n';
        }
    }
    return (long)(p - out);
}

/* ---- one FMU driven alone (a joint's identification and trim): n steps of given inputs ----
 * Step k: set inputs[k], doStep(times[k], dt), get outputs[k]; stops at the first status other
 * than OK/Warning (*why: 1 set, 2 step, 3 get; *status) or non-finite output (*why = 4). */
long core_drive(core_inst *in, long n, const double *inputs, const double *times, double dt,
                double *outputs, int *why, int *status) {
    *why = 0;
    for (long k = 0; k < n; k++) {
        int s = in->n_in ? call_set(in, inputs + k * in->n_in) : 0;
        if (s > 1) { *why = 1; *status = s; return k; }
        int flagged;
        s = call_step(in, times[k], dt, &flagged);
        if (s > 1 || flagged) { *why = 2; *status = s; return k; }
        double *y = outputs + k * in->n_out;
        s = in->n_out ? call_get(in, y) : 0;
        if (s > 1) { *why = 3; *status = s; return k; }
        for (int j = 0; j < in->n_out; j++) {
            if (!isfinite(y[j])) { *why = 4; return k + 1; }
        }
    }
    return n;
}
