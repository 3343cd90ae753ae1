/*
 * fmu_glue.c -- the FMI 2.0 co-simulation API on top of one ModelInfo.
 *
 * Logging policy: messages with status fmi2Error or fmi2Fatal (why a call
 * failed) always reach the logger, whatever fmi2SetDebugLogging said; every
 * other message is debug logging and is passed on only when logging is on
 * and its category (or logAll) is enabled.
 *
 * Errors that leave the instance untouched (an illegal call for the current
 * state, a rejected value, a bad argument) return fmi2Error and keep the
 * state; a failing model initialize/doStep moves the instance to the error
 * (or fatal) state, from which only Get*, FMU-state, Reset and Free work.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_glue.h"

/* ---- logging --------------------------------------------------------- */

void fmu_log(ModelInstance *inst, LogCategory cat, ModelStatus status, const char *fmt, ...)
{
    if (!inst || !inst->logger) return;
    if (cat < 0 || cat >= LOG_NCATEGORIES) cat = LOG_ALL;
    int pass = status >= MS_ERROR ||
               (inst->loggingOn && (inst->categoryOn[cat] || inst->categoryOn[LOG_ALL]));
    if (!pass) return;
    char msg[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    inst->logger(inst->env, inst->instanceName ? inst->instanceName : "?", (fmi2Status)status,
                 fmu_category_name(cat), "%s", msg);
}

void fmu_request_terminate(ModelInstance *inst)
{
    if (inst) inst->terminateRequested = 1;
}

#define ERR(inst, ...) fmu_log((inst), LOG_ERROR, MS_ERROR, __VA_ARGS__)

/* ---- call-sequence table --------------------------------------------- */

typedef enum {
    C_SET_DEBUG_LOGGING = 0, C_FREE, C_SETUP, C_ENTER_INIT, C_EXIT_INIT, C_TERMINATE, C_RESET,
    C_GET, C_SET, C_FMU_STATE, C_DIR_DER, C_SET_IN_DER, C_GET_OUT_DER, C_DO_STEP, C_CANCEL,
    C_STATUS, C_NCALLS
} Call;

#define S(x) (1u << (x))
#define ANY_BUT_FATAL                                                                      \
    (S(ST_INSTANTIATED) | S(ST_INIT_MODE) | S(ST_STEP_COMPLETE) | S(ST_STEP_FAILED) |      \
     S(ST_TERMINATED) | S(ST_ERROR))
#define AFTER_INIT_MODE                                                                    \
    (S(ST_INIT_MODE) | S(ST_STEP_COMPLETE) | S(ST_STEP_FAILED) | S(ST_TERMINATED) | S(ST_ERROR))

/* Allowed states per call, after the FMI 2.0 co-simulation state table
 * (no asynchronous steps, so stepInProgress/stepCanceled never occur).
 * FreeInstance is also allowed in fatal so memory can always be released;
 * the status queries also in error, to read lastSuccessfulTime. */
static const unsigned ALLOWED[C_NCALLS] = {
    [C_SET_DEBUG_LOGGING] = ANY_BUT_FATAL,
    [C_FREE] = ANY_BUT_FATAL | S(ST_FATAL),
    [C_SETUP] = S(ST_INSTANTIATED),
    [C_ENTER_INIT] = S(ST_INSTANTIATED),
    [C_EXIT_INIT] = S(ST_INIT_MODE),
    [C_TERMINATE] = S(ST_STEP_COMPLETE) | S(ST_STEP_FAILED),
    [C_RESET] = ANY_BUT_FATAL,
    [C_GET] = AFTER_INIT_MODE,
    [C_SET] = S(ST_INSTANTIATED) | S(ST_INIT_MODE) | S(ST_STEP_COMPLETE),
    [C_FMU_STATE] = ANY_BUT_FATAL,
    [C_DIR_DER] = AFTER_INIT_MODE,
    [C_SET_IN_DER] = S(ST_INSTANTIATED) | S(ST_INIT_MODE) | S(ST_STEP_COMPLETE),
    [C_GET_OUT_DER] = S(ST_STEP_COMPLETE) | S(ST_STEP_FAILED) | S(ST_TERMINATED) | S(ST_ERROR),
    [C_DO_STEP] = S(ST_STEP_COMPLETE),
    [C_CANCEL] = 0,
    [C_STATUS] = S(ST_STEP_COMPLETE) | S(ST_STEP_FAILED) | S(ST_TERMINATED) | S(ST_ERROR),
};

static int allowed(ModelInstance *inst, Call call, const char *fname)
{
    if (!inst) return 0;
    if (ALLOWED[call] & S(inst->state)) return 1;
    ERR(inst, "%s: illegal call in state %s", fname, fmu_state_name(inst->state));
    return 0;
}

#define ENTER(call, fname)                                                                 \
    ModelInstance *inst = (ModelInstance *)c;                                              \
    if (!allowed(inst, call, fname)) return fmi2Error

/* ---- inquiry, instantiation ------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    ENTER(C_SET_DEBUG_LOGGING, "fmi2SetDebugLogging");
    if (nCategories > 0 && !categories) {
        ERR(inst, "fmi2SetDebugLogging: categories is NULL but nCategories = %zu", nCategories);
        return fmi2Error;
    }
    for (size_t i = 0; i < nCategories; i++) {
        int found = 0;
        for (int k = 0; k < LOG_NCATEGORIES; k++)
            if (categories[i] && strcmp(categories[i], fmu_category_name((LogCategory)k)) == 0)
                found = 1;
        if (!found) {
            ERR(inst, "fmi2SetDebugLogging: unknown log category \"%s\"",
                categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
    }
    inst->loggingOn = loggingOn ? 1 : 0;
    if (nCategories == 0) {
        for (int k = 0; k < LOG_NCATEGORIES; k++) inst->categoryOn[k] = (unsigned char)inst->loggingOn;
    } else {
        for (size_t i = 0; i < nCategories; i++)
            for (int k = 0; k < LOG_NCATEGORIES; k++)
                if (strcmp(categories[i], fmu_category_name((LogCategory)k)) == 0)
                    inst->categoryOn[k] = loggingOn ? 1 : 0;
        /* logging stays on while any category is enabled */
        inst->loggingOn = 0;
        for (int k = 0; k < LOG_NCATEGORIES; k++)
            if (inst->categoryOn[k]) inst->loggingOn = 1;
    }
    return fmi2OK;
}

static void free_instance(ModelInstance *inst)
{
    if (!inst) return;
    fmu_free_states(inst);
    free(inst->instanceName);
    free(inst->resourceDir);
    free(inst->data);
    free(inst);
}

static void reset_glue(ModelInstance *inst)
{
    fmu_apply_defaults(inst->info, inst->data);
    inst->state = ST_INSTANTIATED;
    inst->time = inst->startTime = inst->lastSuccessfulTime = 0.0;
    inst->stopTime = 0.0;
    inst->stopTimeDefined = 0;
    inst->terminateRequested = 0;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)visible;
    const ModelInfo *mi = &MODEL_INFO;
    ModelInstance *inst = (ModelInstance *)calloc(1, sizeof *inst);
    if (!inst) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", "fmi2Instantiate: out of memory");
        return NULL;
    }
    inst->info = mi;
    if (functions) {
        inst->logger = functions->logger;
        inst->env = functions->componentEnvironment;
    }
    inst->loggingOn = loggingOn ? 1 : 0;
    for (int k = 0; k < LOG_NCATEGORIES; k++) inst->categoryOn[k] = (unsigned char)inst->loggingOn;
    if (!instanceName || !*instanceName) {
        ERR(inst, "fmi2Instantiate: instanceName must be a non-empty string");
        free_instance(inst);
        return NULL;
    }
    size_t nlen = strlen(instanceName);
    inst->instanceName = (char *)calloc(nlen + 1, 1);
    if (inst->instanceName) memcpy(inst->instanceName, instanceName, nlen);
    if (fmuType != fmi2CoSimulation) {
        ERR(inst, "fmi2Instantiate: %s supports only fmi2CoSimulation (got fmuType %d)",
            mi->modelIdentifier, (int)fmuType);
        free_instance(inst);
        return NULL;
    }
    char guid[FMU_GUID_LEN];
    fmu_guid(mi, guid);
    if (!fmuGUID || strcmp(fmuGUID, guid) != 0) {
        ERR(inst, "fmi2Instantiate: GUID mismatch: the binary has %s, the caller passed %s "
            "(modelDescription.xml does not belong to this binary)", guid,
            fmuGUID ? fmuGUID : "(null)");
        free_instance(inst);
        return NULL;
    }
    inst->data = calloc(1, mi->dataSize ? mi->dataSize : 1);
    if (!inst->instanceName || !inst->data) {
        ERR(inst, "fmi2Instantiate: out of memory");
        free_instance(inst);
        return NULL;
    }
    inst->resourceDir = fmu_resource_dir(fmuResourceLocation);
    if (!inst->resourceDir && mi->usesResources)
        fmu_log(inst, LOG_WARNING, MS_WARNING,
                "fmi2Instantiate: resourceLocation \"%s\" is not a local directory; "
                "the model runs without resources",
                fmuResourceLocation ? fmuResourceLocation : "(null)");
    reset_glue(inst);
    fmu_log(inst, LOG_EVENTS, MS_OK, "fmi2Instantiate: %s GUID %s resources %s",
            mi->modelIdentifier, guid, inst->resourceDir ? inst->resourceDir : "(none)");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!inst) return;
    free_instance(inst);
}

/* ---- initialization, termination ------------------------------------- */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(C_SETUP, "fmi2SetupExperiment");
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        ERR(inst, "fmi2SetupExperiment: invalid time interval startTime = %g, stopTime = %g",
            startTime, stopTime);
        return fmi2Error;
    }
    inst->startTime = inst->time = inst->lastSuccessfulTime = startTime;
    inst->stopTimeDefined = stopTimeDefined ? 1 : 0;
    inst->stopTime = stopTimeDefined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER(C_ENTER_INIT, "fmi2EnterInitializationMode");
    inst->state = ST_INIT_MODE;
    return fmi2OK;
}

/* Map a failing model status onto the instance state. */
static fmi2Status model_failed(ModelInstance *inst, ModelStatus st)
{
    inst->state = st >= MS_FATAL ? ST_FATAL : ST_ERROR;
    return st >= MS_FATAL ? fmi2Fatal : fmi2Error;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ENTER(C_EXIT_INIT, "fmi2ExitInitializationMode");
    ModelStatus st = MS_OK;
    if (inst->info->initialize)
        st = inst->info->initialize(inst, inst->data, inst->resourceDir, inst->startTime);
    if (st >= MS_DISCARD) {
        ERR(inst, "fmi2ExitInitializationMode: the model failed to initialize");
        return model_failed(inst, st == MS_DISCARD ? MS_ERROR : st);
    }
    if (!fmu_outputs_finite(inst, "fmi2ExitInitializationMode")) return model_failed(inst, MS_ERROR);
    inst->state = ST_STEP_COMPLETE;
    inst->time = inst->lastSuccessfulTime = inst->startTime;
    return (fmi2Status)st;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER(C_TERMINATE, "fmi2Terminate");
    inst->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ENTER(C_RESET, "fmi2Reset");
    reset_glue(inst);
    return fmi2OK;
}

/* ---- variable access ------------------------------------------------- */

static const VarDesc *lookup(ModelInstance *inst, VarType t, fmi2ValueReference vr, int *idx)
{
    const ModelInfo *mi = inst->info;
    /* from the hint on, around (no two variables of a type share a value reference: gen_md
     * refuses the table otherwise): the same variable, or the next, is the usual case */
    size_t k = inst->lookupHint < mi->nVariables ? inst->lookupHint : 0;
    for (size_t n = 0; n < mi->nVariables; n++, k = k + 1 < mi->nVariables ? k + 1 : 0) {
        const VarDesc *v = &mi->variables[k];
        if (v->type == t && vr >= v->vr && vr - v->vr < (unsigned)v->count) {
            *idx = (int)(vr - v->vr);
            inst->lookupHint = k;
            return v;
        }
    }
    return NULL;
}

/* Writes "name" or "name[i]" (1-based) into buf. */
static const char *elem_name(const VarDesc *v, int i, char *buf, size_t n)
{
    if (v->count > 1) snprintf(buf, n, "%s[%d]", v->name, i + 1);
    else snprintf(buf, n, "%s", v->name);
    return buf;
}

static int check_args(ModelInstance *inst, const char *fname, const void *vr, size_t nvr,
                      const void *values)
{
    if (nvr > 0 && (!vr || !values)) {
        ERR(inst, "%s: NULL value-reference or value array with nvr = %zu", fname, nvr);
        return 0;
    }
    return 1;
}

static fmi2Status get_values(fmi2Component c, VarType t, const char *fname,
                             const fmi2ValueReference vr[], size_t nvr, void *values)
{
    ENTER(C_GET, fname);
    if (!check_args(inst, fname, vr, nvr, values)) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) {
        int i = 0;
        const VarDesc *v = lookup(inst, t, vr[j], &i);
        if (!v) {
            ERR(inst, "%s: no %s variable has value reference %u", fname, fmu_type_name(t),
                (unsigned)vr[j]);
            return fmi2Error;
        }
        if (v->causality == CAUS_OUTPUT) { /* outputs on demand: what is read */
            fmi2Status rs = fmu_refresh_outputs(inst, fname, v, i);
            if (rs != fmi2OK) return rs;
        }
        const void *p = fmu_addr(inst->data, v, i);
        switch (t) {
        case VT_REAL: ((fmi2Real *)values)[j] = *(const double *)p; break;
        case VT_INTEGER: ((fmi2Integer *)values)[j] = *(const int *)p; break;
        case VT_BOOLEAN: ((fmi2Boolean *)values)[j] = *(const int *)p ? fmi2True : fmi2False; break;
        case VT_STRING: ((fmi2String *)values)[j] = (const char *)p; break;
        }
    }
    return fmi2OK;
}

/* Is v settable now?  Logs the reason when not (naming element i). */
static int settable(ModelInstance *inst, const char *fname, const VarDesc *v, int i)
{
    const char *why = NULL;
    if (v->variability == VAR_CONSTANT) why = "it is a constant";
    else switch (v->causality) {
        case CAUS_PARAMETER:
            if (inst->state == ST_STEP_COMPLETE && v->variability != VAR_TUNABLE)
                why = "it is a fixed parameter and initialization is over";
            break;
        case CAUS_INPUT: break;
        case CAUS_CALCULATED_PARAMETER: why = "it is a calculatedParameter"; break;
        case CAUS_OUTPUT: why = "it is an output"; break;
        case CAUS_LOCAL: why = "it is a local variable"; break;
        case CAUS_INDEPENDENT: why = "it is the independent variable"; break;
        }
    if (!why) return 1;
    char name[300];
    ERR(inst, "%s: cannot set %s: %s", fname, elem_name(v, i, name, sizeof name), why);
    return 0;
}

/* The names and the range are formatted only for a message: a master that sets its inputs
 * at every step pays for the checks alone. */
static int check_number(ModelInstance *inst, const char *fname, const VarDesc *v, int i,
                        double x)
{
    const int finite = isfinite(x) != 0;
    const int inRange = finite && !((v->hasMin && x < v->min) || (v->hasMax && x > v->max));
    if (inRange && !(inst->info->checkValue && inst->info->checkValue(inst, v, i, x) != MS_OK))
        return 1;
    char name[300], lo[32] = "-inf", hi[32] = "inf";
    elem_name(v, i, name, sizeof name);
    if (!inRange) {
        if (v->hasMin) snprintf(lo, sizeof lo, "%.17g", v->min);
        if (v->hasMax) snprintf(hi, sizeof hi, "%.17g", v->max);
    }
    if (!finite) {
        ERR(inst, "%s: %s = %g is not a finite number (allowed range [%s, %s])", fname, name, x,
            lo, hi);
        return 0;
    }
    if (!inRange) {
        ERR(inst, "%s: %s = %.17g is out of the allowed range [%s, %s]", fname, name, x, lo, hi);
        return 0;
    }
    ERR(inst, "%s: the model rejected %s = %.17g", fname, name, x);
    return 0;
}

static fmi2Status set_values(fmi2Component c, VarType t, const char *fname,
                             const fmi2ValueReference vr[], size_t nvr, const void *values)
{
    ENTER(C_SET, fname);
    if (!check_args(inst, fname, vr, nvr, values)) return fmi2Error;
    /* validate everything first: a rejected call changes nothing */
    for (size_t j = 0; j < nvr; j++) {
        int i = 0;
        const VarDesc *v = lookup(inst, t, vr[j], &i);
        if (!v) {
            ERR(inst, "%s: no %s variable has value reference %u", fname, fmu_type_name(t),
                (unsigned)vr[j]);
            return fmi2Error;
        }
        if (!settable(inst, fname, v, i)) return fmi2Error;
        int ok = 1;
        switch (t) {
        case VT_REAL: ok = check_number(inst, fname, v, i, ((const fmi2Real *)values)[j]); break;
        case VT_INTEGER:
            ok = check_number(inst, fname, v, i, (double)((const fmi2Integer *)values)[j]);
            break;
        case VT_BOOLEAN:
            ok = check_number(inst, fname, v, i, ((const fmi2Boolean *)values)[j] ? 1.0 : 0.0);
            break;
        case VT_STRING: {
            const char *s = ((const fmi2String *)values)[j];
            char name[300];
            elem_name(v, i, name, sizeof name);
            if (!s) {
                ERR(inst, "%s: %s: NULL string", fname, name);
                ok = 0;
            } else if (strlen(s) >= FMU_STRING_MAX) {
                ERR(inst, "%s: %s: string of %zu characters is longer than the allowed %d",
                    fname, name, strlen(s), FMU_STRING_MAX - 1);
                ok = 0;
            }
            break;
        }
        }
        if (!ok) return fmi2Error;
    }
    /* the pending outputs of the last step belong to the inputs it was taken with */
    fmi2Status rs = fmu_refresh_outputs(inst, fname, NULL, -1);
    if (rs != fmi2OK) return rs;
    int refresh = 0;
    for (size_t j = 0; j < nvr; j++) {
        int i = 0;
        const VarDesc *v = lookup(inst, t, vr[j], &i);
        void *p = fmu_addr(inst->data, v, i);
        switch (t) {
        case VT_REAL: *(double *)p = ((const fmi2Real *)values)[j]; break;
        case VT_INTEGER: *(int *)p = ((const fmi2Integer *)values)[j]; break;
        case VT_BOOLEAN: *(int *)p = ((const fmi2Boolean *)values)[j] ? 1 : 0; break;
        case VT_STRING: {
            const char *s = ((const fmi2String *)values)[j];
            memcpy(p, s, strlen(s) + 1);
            break;
        }
        }
        refresh = 1;
    }
    if (refresh && inst->state == ST_STEP_COMPLETE && inst->info->inputsChanged) {
        ModelStatus st = inst->info->inputsChanged(inst, inst->data);
        if (st >= MS_ERROR) {
            ERR(inst, "%s: the model failed to update its outputs", fname);
            return model_failed(inst, st);
        }
        if (!fmu_outputs_finite(inst, fname)) return model_failed(inst, MS_ERROR);
        return (fmi2Status)st;
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{ return get_values(c, VT_REAL, "fmi2GetReal", vr, nvr, value); }
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{ return get_values(c, VT_INTEGER, "fmi2GetInteger", vr, nvr, value); }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{ return get_values(c, VT_BOOLEAN, "fmi2GetBoolean", vr, nvr, value); }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{ return get_values(c, VT_STRING, "fmi2GetString", vr, nvr, value); }

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{ return set_values(c, VT_REAL, "fmi2SetReal", vr, nvr, value); }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{ return set_values(c, VT_INTEGER, "fmi2SetInteger", vr, nvr, value); }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{ return set_values(c, VT_BOOLEAN, "fmi2SetBoolean", vr, nvr, value); }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{ return set_values(c, VT_STRING, "fmi2SetString", vr, nvr, value); }

/* ---- unsupported optional features ------------------------------------ */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    ENTER(C_DIR_DER, "fmi2GetDirectionalDerivative");
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    ERR(inst, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    ENTER(C_SET_IN_DER, "fmi2SetRealInputDerivatives");
    (void)vr; (void)nvr; (void)order; (void)value;
    ERR(inst, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    ENTER(C_GET_OUT_DER, "fmi2GetRealOutputDerivatives");
    (void)vr; (void)nvr; (void)order; (void)value;
    ERR(inst, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)");
    return fmi2Error;
}

/* ---- stepping -------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    ENTER(C_DO_STEP, "fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!isfinite(t) || !isfinite(h) || !(h > 0.0)) {
        ERR(inst, "fmi2DoStep: invalid step t = %g, h = %g (h must be > 0)", t, h);
        return fmi2Error;
    }
    if (t + h == t) {
        ERR(inst, "fmi2DoStep: step size h = %g s is below the time resolution at "
            "t = %.17g s (t + h == t in double precision; start time %.17g s): use a start "
            "time with |startTime| <= %g * h or a larger step", h, t, inst->startTime,
            1.0 / (4.0 * 2.220446049250313e-16));
        return fmi2Error;
    }
    double tol = 1e-9 * (1.0 + fabs(inst->time)) + 1e-6 * h;
    if (fabs(t - inst->time) > tol) {
        ERR(inst, "fmi2DoStep: currentCommunicationPoint %.17g differs from the FMU time %.17g",
            t, inst->time);
        return fmi2Error;
    }
    if (inst->stopTimeDefined && t + h > inst->stopTime + tol) {
        ERR(inst, "fmi2DoStep: step to %.17g goes beyond stopTime %.17g", t + h, inst->stopTime);
        return fmi2Error;
    }
    ModelStatus st = inst->info->doStep ? inst->info->doStep(inst, inst->data, t, h) : MS_OK;
    if (st >= MS_ERROR) {
        ERR(inst, "fmi2DoStep: the model failed in the step from t = %.17g to %.17g; "
            "last successful time %.17g", t, t + h, inst->lastSuccessfulTime);
        return model_failed(inst, st);
    }
    /* outputs on demand are checked when they are computed (fmu_refresh_outputs) */
    if (!inst->info->updateOutputs && !fmu_outputs_finite(inst, "fmi2DoStep")) {
        ERR(inst, "fmi2DoStep: the step from t = %.17g to %.17g gave a non-finite output; "
            "last successful time %.17g", t, t + h, inst->lastSuccessfulTime);
        return model_failed(inst, MS_ERROR);
    }
    if (st == MS_DISCARD) {
        inst->state = ST_STEP_FAILED;
        fmu_log(inst, LOG_DISCARD, MS_DISCARD, "fmi2DoStep: step from t = %.17g discarded", t);
        return fmi2Discard;
    }
    inst->time = inst->lastSuccessfulTime = t + h;
    if (inst->terminateRequested) {
        inst->state = ST_STEP_FAILED;
        fmu_log(inst, LOG_EVENTS, MS_DISCARD, "fmi2DoStep: the model requests termination at t = %.17g",
                inst->time);
        return fmi2Discard;
    }
    return (fmi2Status)st;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    ENTER(C_CANCEL, "fmi2CancelStep");
    return fmi2Error; /* unreachable: no state allows it */
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    ENTER(C_STATUS, "fmi2GetStatus");
    (void)s; (void)value;
    fmu_log(inst, LOG_DISCARD, MS_DISCARD, "fmi2GetStatus: no asynchronous step is pending");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER(C_STATUS, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || !value) {
        fmu_log(inst, LOG_DISCARD, MS_DISCARD, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
        return fmi2Discard;
    }
    *value = inst->lastSuccessfulTime;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    ENTER(C_STATUS, "fmi2GetIntegerStatus");
    (void)s; (void)value;
    fmu_log(inst, LOG_DISCARD, MS_DISCARD, "fmi2GetIntegerStatus: no integer status is defined");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ENTER(C_STATUS, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated || !value) {
        fmu_log(inst, LOG_DISCARD, MS_DISCARD, "fmi2GetBooleanStatus: only fmi2Terminated is available");
        return fmi2Discard;
    }
    *value = inst->terminateRequested ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    ENTER(C_STATUS, "fmi2GetStringStatus");
    (void)s; (void)value;
    fmu_log(inst, LOG_DISCARD, MS_DISCARD, "fmi2GetStringStatus: no pending step, no status string");
    return fmi2Discard;
}

/* ---- finite outputs -------------------------------------------------- */

/* Every element of the Real variable v finite; otherwise logs the first that is not */
static int var_finite(ModelInstance *inst, const char *fname, const VarDesc *v)
{
    const double *xs = (const double *)fmu_addr(inst->data, v, 0);
    if (fmu_all_finite(xs, v->count)) return 1; /* the usual case, in one pass */
    for (int i = 0; i < v->count; i++) {
        double x = xs[i];
        if (isfinite(x)) continue;
        char name[300];
        ERR(inst, "%s: output %s = %g is not finite (the model diverged or an input is "
            "out of its physical range); the instance is in the error state", fname,
            elem_name(v, i, name, sizeof name), x);
        return 0;
    }
    return 1;
}

/* Every Real output and calculatedParameter (they change only in initialization) finite */
static int outputs_finite(ModelInstance *inst, const char *fname)
{
    const ModelInfo *mi = inst->info;
    for (size_t k = 0; k < mi->nVariables; k++) {
        const VarDesc *v = &mi->variables[k];
        if (v->type != VT_REAL ||
            (v->causality != CAUS_OUTPUT && v->causality != CAUS_CALCULATED_PARAMETER))
            continue;
        if (!var_finite(inst, fname, v)) return 0;
    }
    return 1;
}

fmi2Status fmu_refresh_outputs(ModelInstance *inst, const char *fname, const VarDesc *v, int i)
{
    if (!inst->info->updateOutputs) return fmi2OK;
    /* pending outputs exist only after a successful step (the error state keeps the last
     * computed ones: the model clears its flag when a step fails) */
    if (inst->state != ST_STEP_COMPLETE && inst->state != ST_STEP_FAILED &&
        inst->state != ST_TERMINATED)
        return fmi2OK;
    int updated = 0;
    ModelStatus st = inst->info->updateOutputs(inst, inst->data, v, i, &updated);
    if (st >= MS_ERROR) {
        ERR(inst, "%s: the model failed to compute its outputs at t = %.17g", fname, inst->time);
        return model_failed(inst, st);
    }
    if (updated && v && v->type == VT_REAL && !var_finite(inst, fname, v))
        return model_failed(inst, MS_ERROR);
    return fmi2OK;
}

int fmu_outputs_finite(ModelInstance *inst, const char *fname)
{
    return outputs_finite(inst, fname);
}

/* ---- FMU state: see fmu_state.c; the entry points check the state here. */

int fmu_state_allowed(ModelInstance *inst, const char *fname);
int fmu_state_allowed(ModelInstance *inst, const char *fname)
{
    return allowed(inst, C_FMU_STATE, fname);
}
