"""The compiled stepping core on the default bus against its floor, a plain C loop (issue 20).

The default bus (vehicle + joint_A, 1 ms steps, the 1000 N gust at 5 s, 30 s): CPU time per
step of our master with ``engine = "python"`` and ``engine = "core"`` (recording every step
included), and of a plain C program built here that makes the same FMI calls on the same two
FMUs in the same order (set inputs with the same scale and offset, doStep, get outputs, the
gust as an input value) and records nothing: the floor. Rounds alternate (a shared, noisy
machine); the fastest of each counts. Prints ``us_per_step_core:``, ``us_per_step_python:``,
``us_per_step_c_loop:``, ``ratio_to_c_loop:`` (goal <= 2) and ``speedup_vs_python_loop:``.
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import size

STOP_S, ROUNDS = size(30.0, 0.5), size(5, 1)

_C = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
typedef void *C;
typedef struct { void *l, *a, *f, *s, *e; } Cb;
static void logger(void *e, const char *n, int s, const char *c, const char *m, ...) {}
static void *alloc(size_t n, size_t s) { return calloc(n, s); }
typedef C (*inst_t)(const char *, int, const char *, const char *, const Cb *, int, int);
typedef int (*setup_t)(C, int, double, double, int, double);
typedef int (*initmode_fn)(C);
typedef int (*real_t)(C, const unsigned *, size_t, double *);
typedef int (*step_t)(C, double, double, int);
#define N_INST %(n_inst)d
static const char *LIB[] = {%(libs)s}, *GUID[] = {%(guids)s}, *RES[] = {%(res)s}, *NAME[] = {%(names)s};
%(tables)s
int main(void) {
    Cb cb = {(void *)logger, (void *)alloc, (void *)free, 0, 0};
    C comp[N_INST]; real_t get[N_INST], set[N_INST]; step_t stp[N_INST];
    for (int i = 0; i < N_INST; i++) {
        void *h = dlopen(LIB[i], RTLD_NOW | RTLD_LOCAL);
        if (!h) { fprintf(stderr, "%%s\n", dlerror()); return 1; }
        comp[i] = ((inst_t)dlsym(h, "fmi2Instantiate"))(NAME[i], 1, GUID[i], RES[i], &cb, 0, 0);
        get[i] = (real_t)dlsym(h, "fmi2GetReal"); set[i] = (real_t)dlsym(h, "fmi2SetReal");
        stp[i] = (step_t)dlsym(h, "fmi2DoStep");
        ((setup_t)dlsym(h, "fmi2SetupExperiment"))(comp[i], 0, 0.0, 0.0, 1, %(stop)r);
        if (N_START[i]) set[i](comp[i], START_VR[i], N_START[i], START_V[i]);
        ((initmode_fn)dlsym(h, "fmi2EnterInitializationMode"))(comp[i]);
        ((initmode_fn)dlsym(h, "fmi2ExitInitializationMode"))(comp[i]);
        if (N_OUT[i]) get[i](comp[i], OUT_VR[i], N_OUT[i], OUT[i]);
    }
    long n = %(n)d; double h = %(h)r;
    clock_t c0 = clock();
    for (long k = 0; k < n; k++) {
        double t = k * h;
        for (int m = 0; m < N_INST; m++) {
            int i = ORDER[m];
            for (int j = 0; j < N_LINK; j++) if (L_DST[j] == i)
                IN[i][L_DSLOT[j]] = OUT[L_SRC[j]][L_SSLOT[j]] * L_SCALE[j] + L_OFF[j];
            if (i == EV_INST) IN[i][EV_SLOT] = (k >= EV_K0 && k < EV_K1) ? EV_VALUE : EV_BASE;
            if (N_IN[i]) set[i](comp[i], IN_VR[i], N_IN[i], IN[i]);
            if (stp[i](comp[i], t, h, 1) > 1) { fprintf(stderr, "doStep failed\n"); return 1; }
            if (N_OUT[i]) get[i](comp[i], OUT_VR[i], N_OUT[i], OUT[i]);
        }
    }
    printf("%%.6f %%.17g\n", (double)(clock() - c0) / CLOCKS_PER_SEC / n * 1e6, OUT[0][0]);
    return 0;
}
"""


def _arr(ctype: str, name: str, rows) -> str:
    """C tables ``name`` (per instance) of ``rows``."""
    lines = []
    for i, row in enumerate(rows):
        lines.append(f"static {ctype} {name}_{i}[] = {{{', '.join(map(repr, row)) or '0'}}};")
    lines.append(f"static {ctype} *{name}[] = {{{', '.join(f'{name}_{i}' for i in range(len(rows)))}}};")
    return "\n".join(lines)


def c_loop_source(ex, instances, n: int) -> str:
    """The plain C loop of an execution's plan (its instances started, for the vrs)."""
    from cosim.master.model.archive import extracted
    from cosim.master.execution.manipulators import step_window
    algo, infos = ex.algorithm, [inst.info for inst in instances]
    outs = [inst._out.groups.get("Real", ([], []))[1] for inst in instances]
    ins = [inst._in.groups.get("Real", ([], []))[1] for inst in instances]
    starts = [{v.ref: float(val) for var, val in ex.system.spec.components[inst.name][1].items()
               if (v := inst.info.variables[var]).type == "Real"} for inst in instances]
    links = [(src, s, i, d, sc, off) for i in range(len(instances))
             for _, s, d, sc, off, _, src in algo.plan[i]]
    (m,), ((ev_inst, ev_slot),) = ex.manipulators, ex.event_slots
    k0, k1 = step_window(m.start_s, m.duration_s, ex.t0, ex.h)
    tables = [_arr("unsigned", "OUT_VR", outs), _arr("unsigned", "IN_VR", ins),
              _arr("double", "OUT", [[0.0] * len(o) for o in outs]),
              _arr("double", "IN", [list(inst.in_values) for inst in instances]),
              _arr("unsigned", "START_VR", [list(s) for s in starts]),
              _arr("double", "START_V", [list(s.values()) for s in starts]),
              f"static const size_t N_OUT[] = {{{', '.join(str(len(o)) for o in outs)}}};",
              f"static const size_t N_IN[] = {{{', '.join(str(len(x)) for x in ins)}}};",
              f"static const size_t N_START[] = {{{', '.join(str(len(s)) for s in starts)}}};",
              f"static const int ORDER[] = {{{', '.join(map(str, algo.order))}}};",
              f"#define N_LINK {len(links)}"]
    for j, name in enumerate(("L_SRC", "L_SSLOT", "L_DST", "L_DSLOT")):
        tables.append(f"static const int {name}[] = {{{', '.join(str(x[j]) for x in links)}}};")
    for j, name in ((4, "L_SCALE"), (5, "L_OFF")):
        tables.append(f"static const double {name}[] = {{{', '.join(repr(x[j]) for x in links)}}};")
    tables += [f"#define EV_INST {ev_inst}", f"#define EV_SLOT {ev_slot}",
               f"#define EV_K0 {k0}", f"#define EV_K1 {k1}", f"#define EV_VALUE {m.value!r}",
               f"#define EV_BASE {m.base!r}"]
    q = lambda xs: ", ".join(f'"{x}"' for x in xs)   # noqa: E731
    dirs = [extracted(info) for info in infos]
    return _C % dict(n_inst=len(instances), n=n, h=ex.h, stop=ex.t0 + n * ex.h,
                     libs=q(f"{d}/binaries/linux64/{i.model_identifier}.so"
                            for d, i in zip(dirs, infos)),
                     guids=q(i.guid for i in infos), res=q(f"file://{d}/resources" for d in dirs),
                     names=q(inst.name for inst in instances), tables="\n".join(tables))


def _timed_loops() -> list:
    """CPU seconds of each step loop of our master (core or Python), start-up excluded."""
    from cosim.master.execution.execution import Execution
    spent: list = []
    for name in ("_core_steps", "_python_steps"):
        inner = getattr(Execution, name)

        def timed(self, *args, _inner=inner):
            t = time.process_time()
            try:
                return _inner(self, *args)
            finally:
                spent.append(time.process_time() - t)
        setattr(Execution, name, timed)
    return spent


def main():
    from cosim.bus.build import build_joint, build_vehicle
    from cosim.bus.run import BUS_EVENTS
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.clib import compiler
    from cosim.master.execution.execution import Execution
    from cosim.master.system.spec import System
    cc = compiler()
    if cc is None:
        sys.exit("core_vs_c_loop: needs a C compiler")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        joint, vehicle = build_joint("A", tmp), build_vehicle(tmp)

        def system(engine):
            spec, _ = default_system(RunOptions(joint_fmu=str(joint), vehicle_fmu=str(vehicle),
                                                stop_s=STOP_S, engine=engine))
            return System(spec)
        ex = Execution(system("python"), event_kinds=BUS_EVENTS)
        instances: list = []
        ex.start(instances)
        n = ex.n
        (tmp / "loop.c").write_text(c_loop_source(ex, instances, n))
        for inst in instances:
            inst.slave.close()
        subprocess.run([cc, "-O2", "-o", str(tmp / "loop"), str(tmp / "loop.c"), "-ldl"],
                       check=True)
        best = {"core": float("inf"), "python": float("inf"), "c_loop": float("inf")}
        loop_s = _timed_loops()
        for _ in range(ROUNDS):
            for engine in ("core", "python"):
                loop_s.clear()
                res = Execution(system(engine), event_kinds=BUS_EVENTS).run()
                assert res.status == "ok" and res.engine == engine, (res.reason, res.notices)
                best[engine] = min(best[engine], sum(loop_s) / n * 1e6)
            out = subprocess.run([str(tmp / "loop")], capture_output=True, text=True, check=True)
            best["c_loop"] = min(best["c_loop"], float(out.stdout.split()[0]))
        print(f"default bus, {STOP_S:g} s at 1 ms ({n} steps), CPU time per step of the step "
              f"loops (start-up excluded in all three; our master records every step), fastest "
              f"of {ROUNDS} alternating rounds")
        for k in ("core", "python", "c_loop"):
            print(f"us_per_step_{k}: {best[k]:.3f}")
        print(f"ratio_to_c_loop: {best['core'] / best['c_loop']:.2f}")
        print(f"speedup_vs_python_loop: {best['python'] / best['core']:.2f}")


if __name__ == "__main__":
    main()
