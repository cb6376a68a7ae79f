/* FMI 2.0 Model Exchange functions of the native shell (fmi2_shell.c includes this file
 * when config.h defines BUSCOSIM_MODEL_EXCHANGE): the continuous states and derivatives of
 * the model's ME entry points (model.h), the FMI 2.0.2 3.2.3 modes (event mode after
 * initialization and after fmi2EnterEventMode, continuous-time mode after
 * fmi2EnterContinuousTimeMode). The models have no events: no event indicators, no time
 * events, no discrete states. */

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real t) {
    if (!shell_allowed(S(comp), "fmi2SetTime", M(ST_EVENT) | M(ST_STEP))) return fmi2Error;
    S(comp)->time = t;
    return fmi2OK;
}

static int me_count(Shell *c, const char *fn, size_t n, size_t want) {
    if (n == want) return 1;
    shell_log(c, SH_ERROR, "logStatusError", "%s: %zu values, the model has %zu", fn, n, want);
    c->phase = ST_ERROR;
    return 0;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    Shell *c = S(comp);
    if (!shell_allowed(c, "fmi2SetContinuousStates", M(ST_STEP))) return fmi2Error;
    if (!me_count(c, "fmi2SetContinuousStates", nx, N_STATES)) return fmi2Error;
    model_set_states(&c->v, x);
    c->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Shell *c = S(comp);
    if (!shell_allowed(c, "fmi2GetContinuousStates", GETTERS)) return fmi2Error;
    if (!me_count(c, "fmi2GetContinuousStates", nx, N_STATES)) return fmi2Error;
    for (size_t i = 0; i < nx; i++) x[i] = c->v.r[VR_STATE0 + i];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Shell *c = S(comp);
    char msg[MSG_LEN] = "";
    if (!shell_allowed(c, "fmi2GetDerivatives", GETTERS)) return fmi2Error;
    if (!me_count(c, "fmi2GetDerivatives", nx, N_STATES)) return fmi2Error;
    if (model_derivatives(&c->v, dx, msg)) return (fmi2Status)shell_fail(c, "fmi2GetDerivatives", msg);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Shell *c = S(comp);
    if (!shell_allowed(c, "fmi2GetNominalsOfContinuousStates", ANY & ~M(ST_ERROR)))
        return fmi2Error;
    if (!me_count(c, "fmi2GetNominalsOfContinuousStates", nx, N_STATES)) return fmi2Error;
    model_nominals(x);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t ni) {
    (void)z;
    if (!shell_allowed(S(comp), "fmi2GetEventIndicators", GETTERS)) return fmi2Error;
    return me_count(S(comp), "fmi2GetEventIndicators", ni, 0) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    if (!shell_allowed(S(comp), "fmi2EnterEventMode", M(ST_EVENT) | M(ST_STEP))) return fmi2Error;
    S(comp)->phase = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    if (!shell_allowed(S(comp), "fmi2NewDiscreteStates", M(ST_EVENT))) return fmi2Error;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    if (!shell_allowed(S(comp), "fmi2EnterContinuousTimeMode", M(ST_EVENT))) return fmi2Error;
    S(comp)->phase = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean no_prior,
                                       fmi2Boolean *enter_event, fmi2Boolean *terminate) {
    (void)no_prior;
    if (!shell_allowed(S(comp), "fmi2CompletedIntegratorStep", M(ST_STEP))) return fmi2Error;
    *enter_event = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}
