/* A joint whose own dynamics need a finer step than 1 ms: the torque follows the linear
 * joint's c*s + k*theta through a first-order lag of time constant tau_s, integrated by ONE
 * explicit Euler step per fmi2DoStep (its internal step is the communication step, as some
 * tools export fixed-step FMUs). With h/tau above 2 (1 ms, tau = 0.45 ms) the Euler factor
 * 1 - h/tau = -1.22 makes the torque oscillate from step to step, growing, until the run
 * fails; at 0.5 ms (factor -0.11) it is well behaved: a step check must call 1 ms too coarse
 * and --step auto must choose 0.5 ms. */
#include "test_fmu.h"

enum { THETA, THETA_DOT, TORQUE, C, K, TAU, NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; } Comp;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    ((Comp *)comp)->r[C] = 5000.0;
    ((Comp *)comp)->r[K] = 20000.0;
    ((Comp *)comp)->r[TAU] = 0.45e-3;
    return comp;
}
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] >= NR) return fmi2Error; v[k] = ((Comp *)comp)->r[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NR || vr[k] == TORQUE) return fmi2Error;
        ((Comp *)comp)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    double *r = ((Comp *)comp)->r;
    double target = r[C] * r[THETA_DOT] + r[K] * r[THETA];
    r[TORQUE] += h / r[TAU] * (target - r[TORQUE]);      /* one explicit Euler step */
    return fmi2OK;
}
