/*
 * fmi3_wear.c - the FMI 3.0 plumbing shared by every tribosim wear FMU.
 *
 * One source gives both interfaces:
 *   Co-Simulation: fmi3DoStep integrates h over the step exactly for inputs
 *     held constant over the step (h += hdot(p, v, mu, T) dt; the rate does
 *     not depend on h).
 *   Model Exchange: h is the continuous state vector, hdot its derivative.
 *
 * Variables (value references; n is a structural parameter, set in
 * Configuration Mode):
 *   0 time (s)          1 n (-)
 *   2 p[n] (Pa)         3 v[n] (m/s)       4 mu[n] (-)      5 T[n] (K)
 *   6 h[n] (m)          7 hdot[n] (m/s)
 *   100 + i             the law's parameters (WEAR_LAW.parameters[i])
 *
 * Errors are returned as fmi3Error with a logged message; inputs are
 * rejected when not finite, mu < 0 or T <= 0 (the ranges of wear_law.h, which
 * modelDescription.xml states as min/max), and a failed rate leaves the
 * state untouched (so fmi3SetFMUState can roll back).
 *
 * Modes follow the FMI 3.0 state machine: this FMU has no Event Mode in
 * Co-Simulation (hasEventMode = false), so fmi3InstantiateCoSimulation refuses
 * eventModeUsed = true and fmi3EnterStepMode (which leaves Event Mode) is an
 * error; in Model Exchange fmi3EnterContinuousTimeMode is accepted in Event
 * Mode only and fmi3EnterEventMode in Continuous-Time Mode only.
 *
 * The instantiation token is compiled in as TRIBOSIM_TOKEN by the build step.
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "wear_law.h"

#ifndef TRIBOSIM_TOKEN
#error "TRIBOSIM_TOKEN must be defined by the build step"
#endif

enum { VR_TIME = 0, VR_N = 1, VR_P = 2, VR_V = 3, VR_MU = 4, VR_T = 5, VR_H = 6, VR_HDOT = 7,
       VR_PAR0 = 100 };
enum { F_P, F_V, F_MU, F_T, F_H, F_HDOT, N_FIELDS };

static const char *FIELD_NAME[N_FIELDS] = {"p", "v", "mu", "T", "h", "hdot"};
static const double FIELD_START[N_FIELDS] = {0.0, 0.0, 0.25, 293.15, 0.0, 0.0};

#define MSG_LEN 512
#define STATE_MAGIC 0x5452424f57454152ULL /* "TRBOWEAR" */

typedef enum {
    MODE_INSTANTIATED, MODE_CONFIGURATION, MODE_INITIALIZATION, MODE_STEP, MODE_EVENT,
    MODE_CONTINUOUS, MODE_TERMINATED
} Mode;

static const char *MODE_NAME[] = {"Instantiated", "Configuration Mode", "Initialization Mode",
                                  "Step Mode", "Event Mode", "Continuous-Time Mode", "Terminated"};

typedef struct {
    Mode mode;
    double time;
    uint64_t n;
    int rates_valid;
    double *par;    /* WEAR_LAW.n_parameters values */
    double *fields; /* N_FIELDS * n values, field k at fields + k n */
} State;

typedef struct {
    int is_cs;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging_on;
    int floor_logged;
    uint64_t n_pending; /* n as set in Configuration Mode */
    State s;
} Instance;

/* ---------------------------------------------------------------- helpers */

static void logf_(Instance *inst, fmi3Status status, const char *category, const char *fmt, ...)
{
    if (!inst->log || (status == fmi3OK && !inst->logging_on)) return;
    char buf[MSG_LEN];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    inst->log(inst->env, status, category, buf);
}

#define FAIL(inst, ...) \
    do { logf_((inst), fmi3Error, "logStatusError", __VA_ARGS__); return fmi3Error; } while (0)

static double *field(State *s, int k) { return s->fields + (size_t)k * s->n; }

static int state_alloc(State *s, uint64_t n)
{
    double *par = malloc(WEAR_LAW.n_parameters * sizeof(double));
    double *fields = malloc((size_t)N_FIELDS * n * sizeof(double));
    if (!par || !fields) { free(par); free(fields); return 1; }
    s->par = par;
    s->fields = fields;
    s->n = n;
    return 0;
}

static void state_free(State *s)
{
    free(s->par);
    free(s->fields);
    s->par = NULL;
    s->fields = NULL;
}

static void state_copy(State *dst, const State *src)
{
    memcpy(dst->par, src->par, WEAR_LAW.n_parameters * sizeof(double));
    memcpy(dst->fields, src->fields, (size_t)N_FIELDS * src->n * sizeof(double));
    dst->mode = src->mode;
    dst->time = src->time;
    dst->n = src->n;
    dst->rates_valid = src->rates_valid;
}

static void state_defaults(State *s)
{
    for (size_t i = 0; i < WEAR_LAW.n_parameters; i++) s->par[i] = WEAR_LAW.parameters[i].start;
    for (int k = 0; k < N_FIELDS; k++) {
        double *f = field(s, k);
        for (uint64_t j = 0; j < s->n; j++) f[j] = FIELD_START[k];
    }
    s->rates_valid = 0;
}

/* Evaluate hdot at every point into `out`; on failure log and return error. */
static fmi3Status eval_rates(Instance *inst, double *out)
{
    State *s = &inst->s;
    char msg[MSG_LEN];
    size_t bad = 0, floored = s->n;
    if (WEAR_LAW.rate(s->par, s->n, field(s, F_P), field(s, F_V), field(s, F_MU), field(s, F_T),
                      out, &bad, &floored, msg, sizeof msg))
        FAIL(inst, "%s: point %zu: %s", inst->name, bad, msg);
    if (floored < s->n && !inst->floor_logged) {
        inst->floor_logged = 1;
        logf_(inst, fmi3Warning, "logStatusWarning",
              "%s: point %zu: documented floor applied (T = %g K); further floors not logged",
              inst->name, floored, field(s, F_T)[floored]);
    }
    return fmi3OK;
}

static fmi3Status update_rates(Instance *inst)
{
    if (inst->s.rates_valid) return fmi3OK;
    fmi3Status st = eval_rates(inst, field(&inst->s, F_HDOT));
    inst->s.rates_valid = st == fmi3OK;
    return st;
}

static const char *input_problem(int k, double x)
{
    if (!isfinite(x)) return "is not finite";
    if (k == F_MU && x < WEAR_MU_MIN) return "is negative (friction coefficient)";
    if (k == F_T && x < WEAR_T_MIN) return "is not a positive absolute temperature (K)";
    return NULL;
}

/* Fast check of a whole input array (vectorisable; NaN fails every comparison). */
static int inputs_ok(int k, const double *x, uint64_t n)
{
    int ok = 1;
    if (k == F_MU)
        for (uint64_t j = 0; j < n; j++) ok &= (x[j] >= WEAR_MU_MIN) & (x[j] <= DBL_MAX);
    else if (k == F_T)
        for (uint64_t j = 0; j < n; j++) ok &= (x[j] >= WEAR_T_MIN) & (x[j] <= DBL_MAX);
    else
        for (uint64_t j = 0; j < n; j++) ok &= fabs(x[j]) <= DBL_MAX;
    return ok;
}

/* Length of the value of variable vr, or 0 if vr is not a Float64. */
static size_t float_len(const Instance *inst, fmi3ValueReference vr)
{
    if (vr == VR_TIME) return 1;
    if (vr >= VR_P && vr <= VR_HDOT) return inst->s.n;
    if (vr >= VR_PAR0 && vr < VR_PAR0 + WEAR_LAW.n_parameters) return 1;
    return 0;
}

static fmi3Status check_value_count(Instance *inst, const char *fn, const fmi3ValueReference vr[],
                                    size_t nvr, size_t nValues)
{
    size_t total = 0;
    for (size_t i = 0; i < nvr; i++) {
        size_t len = float_len(inst, vr[i]);
        if (len == 0) FAIL(inst, "%s: %s: unknown Float64 value reference %u", inst->name, fn, vr[i]);
        total += len;
    }
    if (total != nValues)
        FAIL(inst, "%s: %s: %zu values passed, the value references need %zu", inst->name, fn,
             nValues, total);
    return fmi3OK;
}

/* ------------------------------------------------------ common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    (void)nCategories;
    (void)categories;
    ((Instance *)instance)->logging_on = loggingOn;
    return fmi3OK;
}

static Instance *instantiate(int is_cs, fmi3String instanceName, fmi3String token,
                             fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                             fmi3LogMessageCallback logMessage)
{
    Instance tmp = {0};
    tmp.env = env;
    tmp.log = logMessage;
    tmp.name = (char *)(instanceName ? instanceName : WEAR_LAW.model_name);
    if (!token || strcmp(token, TRIBOSIM_TOKEN) != 0) {
        logf_(&tmp, fmi3Error, "logStatusError",
              "%s: instantiation token '%s' does not match this binary's '%s' "
              "(modelDescription.xml and binary are from different builds)",
              tmp.name, token ? token : "(null)", TRIBOSIM_TOKEN);
        return NULL;
    }
    Instance *inst = calloc(1, sizeof *inst);
    char *name = malloc(strlen(tmp.name) + 1);
    if (!inst || !name || state_alloc(&inst->s, 1)) {
        free(inst);
        free(name);
        logf_(&tmp, fmi3Error, "logStatusError", "%s: out of memory", tmp.name);
        return NULL;
    }
    strcpy(name, tmp.name);
    inst->is_cs = is_cs;
    inst->name = name;
    inst->env = env;
    inst->log = logMessage;
    inst->logging_on = loggingOn;
    inst->n_pending = 1;
    inst->s.mode = MODE_INSTANTIATED;
    state_defaults(&inst->s);
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath;
    (void)visible;
    return instantiate(0, instanceName, instantiationToken, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no "
                       "Event Mode in Co-Simulation (hasEventMode = false)");
        return NULL;
    }
    return instantiate(1, instanceName, instantiationToken, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "Scheduled Execution is not supported by this FMU");
    (void)instanceName;
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *inst = instance;
    if (!inst) return;
    state_free(&inst->s);
    free(inst->name);
    free(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *inst = instance;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (inst->s.mode != MODE_INSTANTIATED)
        FAIL(inst, "%s: fmi3EnterInitializationMode called outside Instantiated Mode", inst->name);
    inst->s.mode = MODE_INITIALIZATION;
    inst->s.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *inst = instance;
    if (inst->s.mode != MODE_INITIALIZATION)
        FAIL(inst, "%s: fmi3ExitInitializationMode called outside Initialization Mode", inst->name);
    inst->s.mode = inst->is_cs ? MODE_STEP : MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    Instance *inst = instance;
    if (inst->is_cs) FAIL(inst, "%s: Event Mode is not supported in Co-Simulation", inst->name);
    if (inst->s.mode != MODE_CONTINUOUS)
        FAIL(inst, "%s: fmi3EnterEventMode called in %s (allowed in Continuous-Time Mode)",
             inst->name, MODE_NAME[inst->s.mode]);
    inst->s.mode = MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    ((Instance *)instance)->s.mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *inst = instance;
    State fresh = {0};
    if (state_alloc(&fresh, 1)) FAIL(inst, "%s: out of memory", inst->name);
    state_free(&inst->s);
    inst->s = fresh;
    inst->s.mode = MODE_INSTANTIATED;
    inst->n_pending = 1;
    inst->floor_logged = 0;
    state_defaults(&inst->s);
    return fmi3OK;
}

/* ------------------------------------------------------ getters, setters */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    Instance *inst = instance;
    if (check_value_count(inst, "fmi3GetFloat64", valueReferences, nValueReferences, nValues))
        return fmi3Error;
    size_t pos = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        if (vr == VR_TIME) {
            values[pos++] = inst->s.time;
        } else if (vr >= VR_PAR0) {
            values[pos++] = inst->s.par[vr - VR_PAR0];
        } else {
            if (vr == VR_HDOT && update_rates(inst)) return fmi3Error;
            memcpy(values + pos, field(&inst->s, (int)(vr - VR_P)), inst->s.n * sizeof(double));
            pos += inst->s.n;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    Instance *inst = instance;
    State *s = &inst->s;
    if (check_value_count(inst, "fmi3SetFloat64", valueReferences, nValueReferences, nValues))
        return fmi3Error;
    /* Validate everything first: a rejected call changes nothing. */
    size_t pos = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        if (vr >= VR_P && vr <= VR_T) {
            if (s->mode == MODE_CONFIGURATION || s->mode == MODE_TERMINATED)
                FAIL(inst, "%s: inputs cannot be set in this mode", inst->name);
            int k = (int)(vr - VR_P);
            if (!inputs_ok(k, values + pos, s->n)) {
                uint64_t j = 0;
                while (!input_problem(k, values[pos + j])) j++; /* some j < n fails */
                FAIL(inst, "%s: input %s[%llu] = %g %s", inst->name, FIELD_NAME[k],
                     (unsigned long long)j, values[pos + j], input_problem(k, values[pos + j]));
            }
            pos += s->n;
        } else if (vr >= VR_PAR0) {
            const WearParameter *wp = &WEAR_LAW.parameters[vr - VR_PAR0];
            double x = values[pos++];
            if (s->mode != MODE_INSTANTIATED && s->mode != MODE_INITIALIZATION)
                FAIL(inst, "%s: parameter %s is fixed: set it before fmi3ExitInitializationMode",
                     inst->name, wp->name);
            if (!(x >= wp->min && x <= wp->max))
                FAIL(inst, "%s: parameter %s = %g %s is outside [%g, %g]", inst->name, wp->name, x,
                     wp->unit, wp->min, wp->max);
        } else {
            FAIL(inst, "%s: variable %s cannot be set (it is computed by the FMU)", inst->name,
                 vr == VR_TIME ? "time" : FIELD_NAME[vr - VR_P]);
        }
    }
    pos = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        if (vr >= VR_PAR0) {
            s->par[vr - VR_PAR0] = values[pos++];
        } else {
            memcpy(field(s, (int)(vr - VR_P)), values + pos, s->n * sizeof(double));
            pos += s->n;
        }
    }
    s->rates_valid = 0;
    return fmi3OK;
}

fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3UInt64 values[], size_t nValues)
{
    Instance *inst = instance;
    if (nValues != nValueReferences)
        FAIL(inst, "%s: fmi3GetUInt64: %zu values for %zu scalars", inst->name, nValues,
             nValueReferences);
    for (size_t i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] != VR_N)
            FAIL(inst, "%s: unknown UInt64 value reference %u", inst->name, valueReferences[i]);
        values[i] = inst->s.mode == MODE_CONFIGURATION ? inst->n_pending : inst->s.n;
    }
    return fmi3OK;
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3UInt64 values[], size_t nValues)
{
    Instance *inst = instance;
    if (nValues != nValueReferences)
        FAIL(inst, "%s: fmi3SetUInt64: %zu values for %zu scalars", inst->name, nValues,
             nValueReferences);
    for (size_t i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] != VR_N)
            FAIL(inst, "%s: unknown UInt64 value reference %u", inst->name, valueReferences[i]);
        if (inst->s.mode != MODE_CONFIGURATION)
            FAIL(inst, "%s: structural parameter n can only be set in Configuration Mode",
                 inst->name);
        if (values[i] < 1 || values[i] > WEAR_N_MAX)
            FAIL(inst, "%s: n = %llu is outside [1, %llu]", inst->name,
                 (unsigned long long)values[i], WEAR_N_MAX);
        inst->n_pending = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    Instance *inst = instance;
    if (inst->s.mode != MODE_INSTANTIATED)
        FAIL(inst, "%s: Configuration Mode can only be entered from Instantiated Mode", inst->name);
    inst->s.mode = MODE_CONFIGURATION;
    inst->n_pending = inst->s.n;
    return fmi3OK;
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    Instance *inst = instance;
    if (inst->s.mode != MODE_CONFIGURATION)
        FAIL(inst, "%s: fmi3ExitConfigurationMode called outside Configuration Mode", inst->name);
    if (inst->n_pending != inst->s.n) {
        State fresh = {0};
        if (state_alloc(&fresh, inst->n_pending))
            FAIL(inst, "%s: out of memory for n = %llu", inst->name,
                 (unsigned long long)inst->n_pending);
        memcpy(fresh.par, inst->s.par, WEAR_LAW.n_parameters * sizeof(double));
        state_free(&inst->s);
        inst->s.par = fresh.par;
        inst->s.fields = fresh.fields;
        inst->s.n = fresh.n;
        for (int k = 0; k < N_FIELDS; k++) {
            double *f = field(&inst->s, k);
            for (uint64_t j = 0; j < inst->s.n; j++) f[j] = FIELD_START[k];
        }
        inst->s.rates_valid = 0;
    }
    inst->s.mode = MODE_INSTANTIATED;
    return fmi3OK;
}

/* Variable types this FMU does not have: legal only with no value references. */
#define NO_VARIABLES_OF(Type, ValueType)                                                         \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,    \
                             ValueType values[], size_t nValues)                                 \
    {                                                                                            \
        (void)vr;                                                                                \
        (void)values;                                                                            \
        (void)nValues;                                                                           \
        if (nvr) FAIL((Instance *)instance, "this FMU has no " #Type " variables");              \
        return fmi3OK;                                                                           \
    }                                                                                            \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,    \
                             const ValueType values[], size_t nValues)                           \
    {                                                                                            \
        (void)vr;                                                                                \
        (void)values;                                                                            \
        (void)nValues;                                                                           \
        if (nvr) FAIL((Instance *)instance, "this FMU has no " #Type " variables");              \
        return fmi3OK;                                                                           \
    }

NO_VARIABLES_OF(Float32, fmi3Float32)
NO_VARIABLES_OF(Int8, fmi3Int8)
NO_VARIABLES_OF(UInt8, fmi3UInt8)
NO_VARIABLES_OF(Int16, fmi3Int16)
NO_VARIABLES_OF(UInt16, fmi3UInt16)
NO_VARIABLES_OF(Int32, fmi3Int32)
NO_VARIABLES_OF(UInt32, fmi3UInt32)
NO_VARIABLES_OF(Int64, fmi3Int64)
NO_VARIABLES_OF(Boolean, fmi3Boolean)
NO_VARIABLES_OF(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (nvr) FAIL((Instance *)instance, "this FMU has no Binary variables");
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (nvr) FAIL((Instance *)instance, "this FMU has no Binary variables");
    return fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)vr;
    (void)values;
    if (nvr) FAIL((Instance *)instance, "this FMU has no clocks");
    return fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)vr;
    (void)values;
    if (nvr) FAIL((Instance *)instance, "this FMU has no clocks");
    return fmi3OK;
}

/* ------------------------------------------- capabilities not provided */

#define NOT_PROVIDED(inst, what) FAIL((Instance *)(inst), "%s is not provided by this FMU", what)

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr,
                                               size_t *n)
{
    (void)vr;
    (void)n;
    NOT_PROVIDED(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    NOT_PROVIDED(instance, "fmi3GetVariableDependencies");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference u[],
                                        size_t nu, const fmi3ValueReference k[], size_t nk,
                                        const fmi3Float64 seed[], size_t nseed,
                                        fmi3Float64 sens[], size_t nsens)
{
    (void)u, (void)nu, (void)k, (void)nk, (void)seed, (void)nseed, (void)sens, (void)nsens;
    NOT_PROVIDED(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference u[],
                                    size_t nu, const fmi3ValueReference k[], size_t nk,
                                    const fmi3Float64 seed[], size_t nseed, fmi3Float64 sens[],
                                    size_t nsens)
{
    (void)u, (void)nu, (void)k, (void)nk, (void)seed, (void)nseed, (void)sens, (void)nsens;
    NOT_PROVIDED(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)nvr, (void)intervals, (void)qualifiers;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions, (void)qualifiers;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{
    (void)vr, (void)nvr, (void)shifts;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{
    (void)vr, (void)nvr, (void)intervals;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr, (void)nvr, (void)shifts;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    NOT_PROVIDED(instance, "clocks");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)vr, (void)nvr, (void)orders, (void)values, (void)nValues;
    NOT_PROVIDED(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    NOT_PROVIDED(instance, "Scheduled Execution");
}

/* ----------------------------------------------------------- FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *inst = instance;
    State *saved = *FMUState;
    if (saved && saved->n != inst->s.n) {
        state_free(saved);
        free(saved);
        saved = NULL;
    }
    if (!saved) {
        saved = calloc(1, sizeof *saved);
        if (!saved || state_alloc(saved, inst->s.n)) {
            free(saved);
            FAIL(inst, "%s: out of memory for the FMU state", inst->name);
        }
    }
    state_copy(saved, &inst->s);
    *FMUState = saved;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance *inst = instance;
    const State *saved = FMUState;
    if (!saved) FAIL(inst, "%s: fmi3SetFMUState: no state given", inst->name);
    if (saved->n != inst->s.n)
        FAIL(inst, "%s: fmi3SetFMUState: state has n = %llu, instance n = %llu", inst->name,
             (unsigned long long)saved->n, (unsigned long long)inst->s.n);
    state_copy(&inst->s, saved);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState && *FMUState) {
        state_free(*FMUState);
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

/* Serialized layout: magic, n, n_parameters (uint64), mode (uint64),
 * time, par[n_parameters], fields[N_FIELDS n] (float64, native order). */
static size_t serialized_size(uint64_t n)
{
    return 4 * sizeof(uint64_t) + (1 + WEAR_LAW.n_parameters + (size_t)N_FIELDS * n) * sizeof(double);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)instance;
    *size = serialized_size(((State *)FMUState)->n);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    Instance *inst = instance;
    const State *s = FMUState;
    if (size != serialized_size(s->n))
        FAIL(inst, "%s: fmi3SerializeFMUState: buffer of %zu bytes, need %zu", inst->name, size,
             serialized_size(s->n));
    uint64_t head[4] = {STATE_MAGIC, s->n, WEAR_LAW.n_parameters, (uint64_t)s->mode};
    fmi3Byte *b = serializedState;
    memcpy(b, head, sizeof head);
    b += sizeof head;
    memcpy(b, &s->time, sizeof(double));
    b += sizeof(double);
    memcpy(b, s->par, WEAR_LAW.n_parameters * sizeof(double));
    b += WEAR_LAW.n_parameters * sizeof(double);
    memcpy(b, s->fields, (size_t)N_FIELDS * s->n * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    Instance *inst = instance;
    uint64_t head[4];
    if (size < sizeof head) FAIL(inst, "%s: serialized state too short", inst->name);
    memcpy(head, serializedState, sizeof head);
    if (head[0] != STATE_MAGIC || head[2] != WEAR_LAW.n_parameters || head[3] > MODE_TERMINATED
        || size != serialized_size(head[1]))
        FAIL(inst, "%s: serialized state is not a %s state", inst->name, WEAR_LAW.model_name);
    State *s = calloc(1, sizeof *s);
    if (!s || state_alloc(s, head[1])) {
        free(s);
        FAIL(inst, "%s: out of memory for the FMU state", inst->name);
    }
    const fmi3Byte *b = serializedState + sizeof head;
    s->mode = (Mode)head[3];
    memcpy(&s->time, b, sizeof(double));
    b += sizeof(double);
    memcpy(s->par, b, WEAR_LAW.n_parameters * sizeof(double));
    b += WEAR_LAW.n_parameters * sizeof(double);
    memcpy(s->fields, b, (size_t)N_FIELDS * s->n * sizeof(double));
    s->rates_valid = 0;
    if (*FMUState) fmi3FreeFMUState(instance, FMUState);
    *FMUState = s;
    return fmi3OK;
}

/* ------------------------------------------------------ Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    Instance *inst = instance;
    if (!inst->is_cs) FAIL(inst, "%s: Step Mode exists only in Co-Simulation", inst->name);
    /* It leads from Event Mode into Step Mode; a Co-Simulation instance of this FMU is never in
     * Event Mode (eventModeUsed is refused, fmi3ExitInitializationMode enters Step Mode). */
    FAIL(inst, "%s: fmi3EnterStepMode called in %s (allowed in Event Mode, which this FMU does "
         "not have in Co-Simulation)", inst->name, MODE_NAME[inst->s.mode]);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *inst = instance;
    State *s = &inst->s;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = s->time;
    if (!inst->is_cs || s->mode != MODE_STEP)
        FAIL(inst, "%s: fmi3DoStep called outside Step Mode", inst->name);
    if (!(communicationStepSize >= 0.0) || !isfinite(communicationStepSize))
        FAIL(inst, "%s: communication step size %g is not a finite non-negative number",
             inst->name, communicationStepSize);
    if (update_rates(inst)) return fmi3Error;
    double *h = field(s, F_H);
    const double *hdot = field(s, F_HDOT);
    for (uint64_t j = 0; j < s->n; j++) h[j] += hdot[j] * communicationStepSize;
    s->time = currentCommunicationPoint + communicationStepSize;
    *lastSuccessfulTime = s->time;
    return fmi3OK;
}

/* ------------------------------------------------------ Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    Instance *inst = instance;
    if (inst->is_cs) FAIL(inst, "%s: Continuous-Time Mode exists only in Model Exchange", inst->name);
    if (inst->s.mode != MODE_EVENT)
        FAIL(inst, "%s: fmi3EnterContinuousTimeMode called in %s (allowed in Event Mode)",
             inst->name, MODE_NAME[inst->s.mode]);
    inst->s.mode = MODE_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)instance;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    ((Instance *)instance)->s.time = time;
    return fmi3OK;
}

static fmi3Status check_states(Instance *inst, const char *fn, size_t n)
{
    if (n != inst->s.n)
        FAIL(inst, "%s: %s: %zu states passed, the FMU has %llu", inst->name, fn, n,
             (unsigned long long)inst->s.n);
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    Instance *inst = instance;
    if (check_states(inst, "fmi3SetContinuousStates", nx)) return fmi3Error;
    for (size_t j = 0; j < nx; j++)
        if (!isfinite(x[j]))
            FAIL(inst, "%s: state h[%zu] = %g is not finite", inst->name, j, x[j]);
    memcpy(field(&inst->s, F_H), x, nx * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx)
{
    Instance *inst = instance;
    if (check_states(inst, "fmi3GetContinuousStateDerivatives", nx) || update_rates(inst))
        return fmi3Error;
    memcpy(dx, field(&inst->s, F_HDOT), nx * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 ind[], size_t n)
{
    (void)ind;
    if (n) FAIL((Instance *)instance, "this FMU has no event indicators");
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    Instance *inst = instance;
    if (check_states(inst, "fmi3GetContinuousStates", nx)) return fmi3Error;
    memcpy(x, field(&inst->s, F_H), nx * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nx)
{
    Instance *inst = instance;
    if (check_states(inst, "fmi3GetNominalsOfContinuousStates", nx)) return fmi3Error;
    for (size_t j = 0; j < nx; j++) nominals[j] = 1e-6; /* recession of order 1 um */
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n)
{
    (void)instance;
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n)
{
    *n = ((Instance *)instance)->s.n;
    return fmi3OK;
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    (void)instance;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)instance;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}
