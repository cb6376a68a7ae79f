/* A joint FMU as Modelica tools export it (FMI 2.0 CS): the standard names, units spelled
 * the Modelica way with BaseUnit definitions (N.m, N.m.s/rad, N.m/rad, rad/s, degC, K).
 * Kelvin-Voigt torque M = c s + k theta (resisting), inputs held over the step, torque at
 * the step end for theta_k + s_k h (buscosim's linear joint with input_order = 1).
 * Temperatures: parameter oil_temperature [degC] is output as oil_temperature_out [degC];
 * input ambient [K] is output as ambient_out [K] (to see unit offsets applied). */
#define HAVE_EXIT_INIT
#include "test_fmu.h"

enum { VR_THETA, VR_S, VR_M, VR_C, VR_K, VR_OIL, VR_OIL_OUT, VR_AMB, VR_AMB_OUT, NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; } Comp;

static void torque(Comp *c, double h) {
    c->r[VR_M] = c->r[VR_C] * c->r[VR_S] + c->r[VR_K] * (c->r[VR_THETA] + c->r[VR_S] * h);
    c->r[VR_OIL_OUT] = c->r[VR_OIL];
    c->r[VR_AMB_OUT] = c->r[VR_AMB];
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    ((Comp *)comp)->r[VR_OIL] = 20.0;
    ((Comp *)comp)->r[VR_AMB] = 293.15;
    return comp;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) { torque(comp, 0.0); return fmi2OK; }
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) { if (vr[k] >= NR) return fmi2Error; v[k] = ((Comp *)comp)->r[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NR || vr[k] == VR_M || vr[k] == VR_OIL_OUT || vr[k] == VR_AMB_OUT) return fmi2Error;
        ((Comp *)comp)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    torque(comp, h);
    return fmi2OK;
}
