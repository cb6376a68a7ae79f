/* The compiled stepping core of the master: fixed-step Gauss-Seidel or Jacobi over FMI 2.0
 * co-simulation instances whose variables are all Real, the connection plan (scale, offset,
 * first-order extrapolation), the scenario events (values per step, given per chunk) and the
 * recorder's rows. It computes exactly what cosim/master/algorithm.py does, operation for
 * operation (built with -ffp-contract=off: y * scale + offset is two roundings, as in Python),
 * and hands control back to Python at the end of a chunk or at the first step that is not
 * plain (a status other than OK/Warning, a non-finite output): Python then finishes that step
 * with the master's own rules, so messages and FMI status semantics stay in one place. */
#include <math.h>
#include <stddef.h>

typedef int (*do_step_t)(void *, double, double, int);
typedef int (*get_real_t)(void *, const unsigned *, size_t, double *);
typedef int (*set_real_t)(void *, const unsigned *, size_t, const double *);

typedef struct {
    void *comp;
    do_step_t do_step;
    get_real_t get_real;
    set_real_t set_real;
    int n_out, n_in;
    const unsigned *out_vr, *in_vr;
    double *out, *prev, *in, *scratch;  /* scratch: the outputs being read (n_out) */
} core_inst;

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
    /* why the core stopped early: 0 chunk done, 1 set, 2 step, 3 get failed, 4 non-finite */
    int why, fail_inst, fail_pos, fail_status, fail_slot;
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
    int s = in->set_real(in->comp, in->in_vr, (size_t)in->n_in, in->in);
    r->at = -1; r->call = 0;
    if (s > 1) { r->why = 1; r->fail_inst = i; r->fail_status = s; return 1; }
    return 0;
}

static int step_one(core_run *r, int i, double t) {
    core_inst *in = &r->inst[i];
    r->at = i; r->call = 2;
    int s = in->do_step(in->comp, t, r->h, 1);
    r->at = -1; r->call = 0;
    if (s > 1) { r->why = 2; r->fail_inst = i; r->fail_status = s; return 1; }
    return 0;
}

static int read_outputs(core_run *r, int i) {
    core_inst *in = &r->inst[i];
    if (in->n_out) {
        r->at = i; r->call = 3;
        int s = in->get_real(in->comp, in->out_vr, (size_t)in->n_out, in->scratch);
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

/* Steps k0 .. k1-1 (event values: row k - k0 of over_values); rows of the recorded samples
 * k + 1 go to ``rows``. Returns the number of steps completed; r->why says why it stopped
 * early (then r->fail_pos is the failing instance's position in the order). */
long core_steps(core_run *r, long k0, long k1, double *rows, long *n_rows) {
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
