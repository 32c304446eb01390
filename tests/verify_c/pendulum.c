/* A damped, torque-driven pendulum as an FMI 2.0 Co-Simulation FMU, written in C against
 * the standard's headers, so that `twr verify` is shown on an FMU not written in Rust.
 *
 *     theta'' = -(g/L) sin(theta) - d omega + tau / (m L^2)
 *
 * One file, built twice (tests/test_verify_c.py):
 *   -DINTEGRATOR=RK4    classical Runge-Kutta 4: the correct FMU;
 *   -DINTEGRATOR=EULER  explicit forward Euler: it gains energy, the laws must catch it;
 * and -DMODEL_GUID='"{...}"', the guid of its modelDescription.xml
 * (tests/verify_c/modelDescription.xml.in).
 *
 * fmi2DoStep takes n_sub equal substeps with tau held. A rejected call (out of sequence,
 * bad value reference, non-finite or out-of-range value) returns fmi2Error with a message
 * and leaves the instance as it was; only a step whose state becomes non-finite moves the
 * instance to the Error state. */

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define RK4 1
#define EULER 2
#ifndef INTEGRATOR
#error "compile with -DINTEGRATOR=RK4 or -DINTEGRATOR=EULER"
#endif
#if INTEGRATOR == RK4
#define INTEGRATOR_NAME "classical Runge-Kutta 4"
#elif INTEGRATOR == EULER
#define INTEGRATOR_NAME "explicit Euler"
#else
#error "INTEGRATOR must be RK4 or EULER"
#endif
#ifndef MODEL_GUID
#error "compile with -DMODEL_GUID='\"{...}\"' (the guid of the modelDescription.xml)"
#endif

#ifdef __GNUC__
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

/* Value references, equal to the ModelVariables index - 1. n_sub is the only Integer. */
enum {
    VR_TAU, VR_THETA, VR_OMEGA, VR_E, VR_P,
    VR_M, VR_L, VR_G, VR_D, VR_THETA0, VR_OMEGA0,
    VR_N_SUB
};
#define N_SUB_MIN 1
#define N_SUB_MAX 1000

typedef enum { INPUT, OUTPUT, PARAMETER } Causality;

typedef struct {
    const char *name;
    Causality causality;
    double min, max; /* as declared in modelDescription.xml */
} RealVariable;

static const RealVariable REALS[VR_N_SUB] = {
    [VR_TAU] = {"tau", INPUT, -INFINITY, INFINITY},
    [VR_THETA] = {"theta", OUTPUT, -INFINITY, INFINITY},
    [VR_OMEGA] = {"omega", OUTPUT, -INFINITY, INFINITY},
    [VR_E] = {"E", OUTPUT, 0.0, INFINITY},
    [VR_P] = {"P", OUTPUT, -INFINITY, INFINITY},
    [VR_M] = {"m", PARAMETER, 0.01, 100.0},
    [VR_L] = {"L", PARAMETER, 0.1, 10.0},
    [VR_G] = {"g", PARAMETER, 0.0, 100.0},
    [VR_D] = {"d", PARAMETER, 0.0, 10.0},
    [VR_THETA0] = {"theta0", PARAMETER, -3.0, 3.0},
    [VR_OMEGA0] = {"omega0", PARAMETER, -10.0, 10.0},
};

/* FMI 2.0 Co-Simulation states (§4.2.4); StepFailed and StepCanceled are never entered
 * (no step is discarded, none is asynchronous). */
typedef enum { INSTANTIATED, INITIALIZATION_MODE, STEP_COMPLETE, TERMINATED, ERROR, N_STATES } Machine;
static const char *const STATE_NAMES[N_STATES] = {
    "Instantiated", "InitializationMode", "StepComplete", "Terminated", "Error"};
#define BIT(s) (1u << (s))
#define ANY_LIVE (BIT(INSTANTIATED) | BIT(INITIALIZATION_MODE) | BIT(STEP_COMPLETE) | BIT(TERMINATED) | BIT(ERROR))
#define READABLE (BIT(INITIALIZATION_MODE) | BIT(STEP_COMPLETE) | BIT(TERMINATED) | BIT(ERROR))
#define SETTABLE (BIT(INSTANTIATED) | BIT(INITIALIZATION_MODE) | BIT(STEP_COMPLETE))
#define STATUS (BIT(STEP_COMPLETE) | BIT(TERMINATED))

/* Everything an FMU state holds: the machine state, time, the pendulum's state, the
 * input and the parameters (so that a deserialized state is complete in any instance). */
typedef struct {
    int machine;
    int n_sub;
    double time;   /* [s] */
    double theta;  /* [rad] */
    double omega;  /* [rad/s] */
    double tau;    /* [N.m] */
    double m;      /* [kg] */
    double L;      /* [m] */
    double g;      /* [m/s2] */
    double d;      /* [1/s] */
    double theta0; /* [rad] */
    double omega0; /* [rad/s] */
} Values;

/* An FMU state: a copy of Values, in the list of the instance that handed it out (so a
 * pointer is recognised without being dereferenced, and fmi2FreeInstance frees them all). */
typedef struct Saved {
    Values v;
    struct Saved *next;
} Saved;

typedef struct {
    Values v;
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    int log_events;
    int log_errors;
    int stop_defined;
    double stop_time; /* [s] */
    Saved *saved;     /* the FMU states handed out and not freed */
} Instance;

/* ------------------------------------------------------------------ logging */

static const char *const CATEGORIES[] = {"logEvents", "logStatusError"};

/* The logger takes a printf format: the formatted text is passed with its '%' doubled. */
static void vlog(fmi2CallbackLogger logger, fmi2ComponentEnvironment environment, const char *name,
                 fmi2Status status, const char *category, const char *function, const char *format,
                 va_list args) {
    char text[768], escaped[1536];
    size_t i, j = 0;
    int n;
    if (!logger) return;
    n = snprintf(text, sizeof text, "%s: ", function);
    if (n < 0 || (size_t)n >= sizeof text) n = 0;
    vsnprintf(text + n, sizeof text - (size_t)n, format, args);
    for (i = 0; text[i] && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    logger(environment, name, status, category, escaped);
}

static void log_event(const Instance *inst, const char *function, const char *format, ...) PRINTF_LIKE(3, 4);
static void log_event(const Instance *inst, const char *function, const char *format, ...) {
    va_list args;
    if (!inst->log_events) return;
    va_start(args, format);
    vlog(inst->logger, inst->environment, inst->name, fmi2OK, "logEvents", function, format, args);
    va_end(args);
}

/* Logs under logStatusError and returns fmi2Error. */
static fmi2Status error(const Instance *inst, const char *function, const char *format, ...) PRINTF_LIKE(3, 4);
static fmi2Status error(const Instance *inst, const char *function, const char *format, ...) {
    va_list args;
    if (!inst->log_errors) return fmi2Error;
    va_start(args, format);
    vlog(inst->logger, inst->environment, inst->name, fmi2Error, "logStatusError", function, format, args);
    va_end(args);
    return fmi2Error;
}

/* Before an instance exists (fmi2Instantiate's refusals). */
static void instantiate_error(const fmi2CallbackFunctions *functions, const char *name, const char *format, ...)
    PRINTF_LIKE(3, 4);
static void instantiate_error(const fmi2CallbackFunctions *functions, const char *name, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(functions->logger, functions->componentEnvironment, name, fmi2Error, "logStatusError", "fmi2Instantiate",
         format, args);
    va_end(args);
}

/* Whether `function` may be called in the instance's state; logs the refusal. */
static int allowed(const Instance *inst, const char *function, unsigned states) {
    if (states & BIT(inst->v.machine)) return 1;
    error(inst, function, "not allowed in state %s", STATE_NAMES[inst->v.machine]);
    return 0;
}

#define INSTANCE(c, function, states)                                  \
    Instance *inst = (Instance *)(c);                                  \
    if (!inst) return fmi2Error;                                       \
    if (!allowed(inst, function, states)) return fmi2Error

/* ------------------------------------------------------------------ the model */

static void start_values(Values *v) {
    v->machine = INSTANTIATED;
    v->n_sub = 10;
    v->time = 0.0;
    v->tau = 0.0;
    v->m = 1.0;
    v->L = 1.0;
    v->g = 9.81;
    v->d = 0.0;
    v->theta0 = 0.5;
    v->omega0 = 0.0;
    v->theta = v->theta0;
    v->omega = v->omega0;
}

/* The angular acceleration [rad/s2]. Every operation commutes with negating theta, omega
 * and tau, so the mirrored run is the exact negative (the "mirror" law holds bit for bit). */
static double alpha(const Values *v, double theta, double omega) {
    return -(v->g / v->L) * sin(theta) - v->d * omega + v->tau / (v->m * v->L * v->L);
}

/* One substep of hs [s] with tau held. */
static void substep(Values *v, double hs) {
#if INTEGRATOR == RK4
    const double k1t = v->omega, k1w = alpha(v, v->theta, v->omega);
    const double k2t = v->omega + 0.5 * hs * k1w, k2w = alpha(v, v->theta + 0.5 * hs * k1t, k2t);
    const double k3t = v->omega + 0.5 * hs * k2w, k3w = alpha(v, v->theta + 0.5 * hs * k2t, k3t);
    const double k4t = v->omega + hs * k3w, k4w = alpha(v, v->theta + hs * k3t, k4t);
    v->theta += hs / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
    v->omega += hs / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
#else
    /* Both increments from the old state: forward Euler multiplies the energy of the
     * linearized swing by 1 + (g/L) hs^2 per substep. */
    const double w = alpha(v, v->theta, v->omega);
    v->theta += hs * v->omega;
    v->omega += hs * w;
#endif
}

/* E = 0.5 m L^2 omega^2 + m g L (1 - cos theta) [J]: >= 0, since cos <= 1 and g >= 0. */
static double energy(const Values *v) {
    return 0.5 * v->m * v->L * v->L * v->omega * v->omega + v->m * v->g * v->L * (1.0 - cos(v->theta));
}

static double real_value(const Values *v, fmi2ValueReference vr) {
    switch (vr) {
    case VR_TAU: return v->tau;
    case VR_THETA: return v->theta;
    case VR_OMEGA: return v->omega;
    case VR_E: return energy(v);
    case VR_P: return v->tau * v->omega;
    case VR_M: return v->m;
    case VR_L: return v->L;
    case VR_G: return v->g;
    case VR_D: return v->d;
    case VR_THETA0: return v->theta0;
    default: return v->omega0;
    }
}

/* The field behind a settable Real (the input and the parameters). */
static double *real_field(Values *v, fmi2ValueReference vr) {
    switch (vr) {
    case VR_TAU: return &v->tau;
    case VR_M: return &v->m;
    case VR_L: return &v->L;
    case VR_G: return &v->g;
    case VR_D: return &v->d;
    case VR_THETA0: return &v->theta0;
    case VR_OMEGA0: return &v->omega0;
    default: return NULL;
    }
}

/* ------------------------------------------------------------------ common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

static char *copy_string(const char *s) {
    size_t n = strlen(s) + 1;
    char *copy = (char *)malloc(n);
    if (copy) memcpy(copy, s, n);
    return copy;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    (void)fmuResourceLocation; /* no resources */
    (void)visible;             /* no user interface */
    if (!functions) return NULL;
    if (!instanceName || !*instanceName) {
        instantiate_error(functions, "?", "the instance name is NULL or empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        instantiate_error(functions, instanceName, "this FMU implements Co-Simulation only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        instantiate_error(functions, instanceName, "guid %s is not this FMU's %s", fmuGUID ? fmuGUID : "NULL",
                          MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof *inst);
    if (inst) inst->name = copy_string(instanceName);
    if (!inst || !inst->name) {
        free(inst);
        instantiate_error(functions, instanceName, "out of memory");
        return NULL;
    }
    inst->logger = functions->logger;
    inst->environment = functions->componentEnvironment;
    inst->log_events = loggingOn != fmi2False;
    inst->log_errors = 1; /* an importer needs to learn why a call failed */
    start_values(&inst->v);
    log_event(inst, "fmi2Instantiate", "pendulum integrated by " INTEGRATOR_NAME);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    while (inst->saved) {
        Saved *next = inst->saved->next;
        free(inst->saved);
        inst->saved = next;
    }
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    size_t i, k;
    int events = 0, errors = 0;
    INSTANCE(c, "fmi2SetDebugLogging", ANY_LIVE);
    if (nCategories > 0 && !categories) return error(inst, "fmi2SetDebugLogging", "categories is NULL");
    for (i = 0; i < nCategories; i++) {
        const char *name = categories[i];
        for (k = 0; k < sizeof CATEGORIES / sizeof *CATEGORIES; k++)
            if (name && strcmp(name, CATEGORIES[k]) == 0) break;
        if (k == sizeof CATEGORIES / sizeof *CATEGORIES)
            return error(inst, "fmi2SetDebugLogging", "unknown log category %s (logEvents, logStatusError)",
                         name ? name : "NULL");
        if (k == 0) events = 1; else errors = 1;
    }
    if (nCategories == 0) events = errors = 1;
    if (events) inst->log_events = loggingOn != fmi2False;
    if (errors) inst->log_errors = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INSTANCE(c, "fmi2SetupExperiment", BIT(INSTANTIATED));
    (void)toleranceDefined; /* fixed substeps: no tolerance to honour */
    (void)tolerance;
    if (!isfinite(startTime)) return error(inst, "fmi2SetupExperiment", "start time %g is not finite", startTime);
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return error(inst, "fmi2SetupExperiment", "stop time %g is not finite or before the start time %g", stopTime,
                     startTime);
    inst->v.time = startTime;
    inst->stop_defined = stopTimeDefined != fmi2False;
    inst->stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INSTANCE(c, "fmi2EnterInitializationMode", BIT(INSTANTIATED));
    inst->v.machine = INITIALIZATION_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    INSTANCE(c, "fmi2ExitInitializationMode", BIT(INITIALIZATION_MODE));
    inst->v.theta = inst->v.theta0;
    inst->v.omega = inst->v.omega0;
    inst->v.machine = STEP_COMPLETE;
    log_event(inst, "fmi2ExitInitializationMode", "m = %g kg, L = %g m, g = %g m/s2, d = %g 1/s, theta0 = %g rad, "
              "omega0 = %g rad/s, n_sub = %d", inst->v.m, inst->v.L, inst->v.g, inst->v.d, inst->v.theta0,
              inst->v.omega0, inst->v.n_sub);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    INSTANCE(c, "fmi2Terminate", BIT(STEP_COMPLETE));
    inst->v.machine = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    INSTANCE(c, "fmi2Reset", ANY_LIVE);
    start_values(&inst->v);
    inst->stop_defined = 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ getting and setting */

#define CHECK_ARRAYS(function, nvr, vr, value)                                               \
    if ((nvr) > 0 && (!(vr) || !(value)))                                                    \
    return error(inst, function, "the value reference or value array is NULL")

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    size_t i;
    INSTANCE(c, "fmi2GetReal", READABLE);
    CHECK_ARRAYS("fmi2GetReal", nvr, vr, value);
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= VR_N_SUB) return error(inst, "fmi2GetReal", "value reference %u is not a Real", vr[i]);
        value[i] = real_value(&inst->v, vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    size_t i;
    INSTANCE(c, "fmi2GetInteger", READABLE);
    CHECK_ARRAYS("fmi2GetInteger", nvr, vr, value);
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_N_SUB) return error(inst, "fmi2GetInteger", "value reference %u is not an Integer", vr[i]);
        value[i] = inst->v.n_sub;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    INSTANCE(c, "fmi2GetBoolean", READABLE);
    (void)vr;
    (void)value;
    if (nvr > 0) return error(inst, "fmi2GetBoolean", "this FMU has no Boolean variables");
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    INSTANCE(c, "fmi2GetString", READABLE);
    (void)vr;
    (void)value;
    if (nvr > 0) return error(inst, "fmi2GetString", "this FMU has no String variables");
    return fmi2OK;
}

/* Fixed parameters (and theta0, omega0 with them) may change until initialization ends. */
static int fixed_settable(const Instance *inst) { return inst->v.machine != STEP_COMPLETE; }

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    size_t i;
    INSTANCE(c, "fmi2SetReal", SETTABLE);
    CHECK_ARRAYS("fmi2SetReal", nvr, vr, value);
    /* All checked before any is set: a refused call changes nothing. */
    for (i = 0; i < nvr; i++) {
        const RealVariable *var;
        if (vr[i] >= VR_N_SUB) return error(inst, "fmi2SetReal", "value reference %u is not a Real", vr[i]);
        var = &REALS[vr[i]];
        if (var->causality == OUTPUT)
            return error(inst, "fmi2SetReal", "%s is an output: it cannot be set", var->name);
        if (var->causality == PARAMETER && !fixed_settable(inst))
            return error(inst, "fmi2SetReal", "%s is a fixed parameter: it cannot be set after initialization",
                         var->name);
        if (!isfinite(value[i])) return error(inst, "fmi2SetReal", "%s = %g is not finite", var->name, value[i]);
        if (value[i] < var->min || value[i] > var->max)
            return error(inst, "fmi2SetReal", "%s = %g is outside [%g, %g]", var->name, value[i], var->min,
                         var->max);
    }
    for (i = 0; i < nvr; i++) *real_field(&inst->v, vr[i]) = value[i];
    if (fixed_settable(inst)) {
        /* theta and omega read back in initialization mode are the start values. */
        inst->v.theta = inst->v.theta0;
        inst->v.omega = inst->v.omega0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    size_t i;
    INSTANCE(c, "fmi2SetInteger", SETTABLE);
    CHECK_ARRAYS("fmi2SetInteger", nvr, vr, value);
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_N_SUB) return error(inst, "fmi2SetInteger", "value reference %u is not an Integer", vr[i]);
        if (!fixed_settable(inst))
            return error(inst, "fmi2SetInteger", "n_sub is a fixed parameter: it cannot be set after initialization");
        if (value[i] < N_SUB_MIN || value[i] > N_SUB_MAX)
            return error(inst, "fmi2SetInteger", "n_sub = %d is outside [%d, %d]", value[i], N_SUB_MIN, N_SUB_MAX);
    }
    for (i = 0; i < nvr; i++) inst->v.n_sub = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    INSTANCE(c, "fmi2SetBoolean", SETTABLE);
    (void)vr;
    (void)value;
    if (nvr > 0) return error(inst, "fmi2SetBoolean", "this FMU has no Boolean variables");
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    INSTANCE(c, "fmi2SetString", SETTABLE);
    (void)vr;
    (void)value;
    if (nvr > 0) return error(inst, "fmi2SetString", "this FMU has no String variables");
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU state */

/* The saved state behind `state`, if this instance handed it out and has not freed it. */
static Saved *find(const Instance *inst, fmi2FMUstate state) {
    Saved *saved;
    for (saved = inst->saved; saved; saved = saved->next)
        if ((void *)saved == state) return saved;
    return NULL;
}

static Saved *ours(const Instance *inst, const char *function, fmi2FMUstate state) {
    Saved *saved = find(inst, state);
    if (!saved) error(inst, function, "the FMU state was not handed out by this instance, or was freed");
    return saved;
}

/* Stores `v` in *state: the same FMU state if *state is one of ours (FMI 2.0 §2.1.8: an
 * existing state is overwritten), else a new one. */
static fmi2Status hand_out(Instance *inst, const char *function, fmi2FMUstate *state, const Values *v) {
    Saved *saved;
    if (!state) return error(inst, function, "the FMU state pointer is NULL");
    saved = find(inst, *state);
    if (!saved) {
        if (!(saved = (Saved *)malloc(sizeof *saved))) return error(inst, function, "out of memory");
        saved->next = inst->saved;
        inst->saved = saved;
        *state = saved;
    }
    saved->v = *v;
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    INSTANCE(c, "fmi2GetFMUstate", ANY_LIVE);
    return hand_out(inst, "fmi2GetFMUstate", state, &inst->v);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Saved *saved;
    INSTANCE(c, "fmi2SetFMUstate", ANY_LIVE);
    if (!(saved = ours(inst, "fmi2SetFMUstate", state))) return fmi2Error;
    inst->v = saved->v;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Saved **link;
    INSTANCE(c, "fmi2FreeFMUstate", ANY_LIVE);
    if (!state) return error(inst, "fmi2FreeFMUstate", "the FMU state pointer is NULL");
    if (!*state) return fmi2OK;
    for (link = &inst->saved; *link; link = &(*link)->next) {
        if ((void *)*link == *state) {
            Saved *saved = *link;
            *link = saved->next;
            free(saved);
            *state = NULL;
            return fmi2OK;
        }
    }
    return error(inst, "fmi2FreeFMUstate", "the FMU state was not handed out by this instance, or was freed");
}

/* Serialized: an 8-byte magic with the format version, the guid (40 bytes, NUL padded),
 * the payload's size (uint32), the payload: machine and n_sub (int32), the ten doubles of
 * Values in declaration order; then the FNV-1a hash (uint64) of all the bytes before it.
 * Native byte order: the FMU is linux64 only. */
#define SERIAL_MAGIC "TWRPEND1"
#define GUID_BYTES 40
#define N_DOUBLES 10
#define PAYLOAD_SIZE (2 * 4 + N_DOUBLES * 8)
#define HASHED_SIZE (8 + GUID_BYTES + 4 + PAYLOAD_SIZE)
#define SERIAL_SIZE (HASHED_SIZE + 8)
typedef char guid_fits[sizeof(MODEL_GUID) <= GUID_BYTES ? 1 : -1];

static uint64_t fnv1a(const char *bytes, size_t n) {
    uint64_t hash = 14695981039346656037u;
    size_t i;
    for (i = 0; i < n; i++) hash = (hash ^ (unsigned char)bytes[i]) * 1099511628211u;
    return hash;
}

static double *doubles(Values *v, int i) {
    double *fields[N_DOUBLES] = {&v->time, &v->theta, &v->omega, &v->tau, &v->m,
                                 &v->L,    &v->g,     &v->d,     &v->theta0, &v->omega0};
    return fields[i];
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    INSTANCE(c, "fmi2SerializedFMUstateSize", ANY_LIVE);
    if (!ours(inst, "fmi2SerializedFMUstateSize", state)) return fmi2Error;
    if (!size) return error(inst, "fmi2SerializedFMUstateSize", "size is NULL");
    *size = SERIAL_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serializedState[], size_t size) {
    Saved *saved;
    char guid[GUID_BYTES] = {0};
    uint32_t payload = PAYLOAD_SIZE;
    uint64_t hash;
    int32_t ints[2];
    char *p = serializedState;
    int i;
    INSTANCE(c, "fmi2SerializeFMUstate", ANY_LIVE);
    if (!(saved = ours(inst, "fmi2SerializeFMUstate", state))) return fmi2Error;
    if (!serializedState) return error(inst, "fmi2SerializeFMUstate", "the buffer is NULL");
    if (size < SERIAL_SIZE)
        return error(inst, "fmi2SerializeFMUstate", "the buffer has %lu bytes, the state needs %d",
                     (unsigned long)size, SERIAL_SIZE);
    memcpy(guid, MODEL_GUID, sizeof(MODEL_GUID) - 1);
    ints[0] = saved->v.machine;
    ints[1] = saved->v.n_sub;
    memcpy(p, SERIAL_MAGIC, 8), p += 8;
    memcpy(p, guid, GUID_BYTES), p += GUID_BYTES;
    memcpy(p, &payload, 4), p += 4;
    memcpy(p, ints, sizeof ints), p += sizeof ints;
    for (i = 0; i < N_DOUBLES; i++) memcpy(p, doubles(&saved->v, i), 8), p += 8;
    hash = fnv1a(serializedState, HASHED_SIZE);
    memcpy(p, &hash, 8);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *state) {
    static const char *const F = "fmi2DeSerializeFMUstate";
    char guid[GUID_BYTES] = {0};
    uint32_t payload;
    uint64_t hash;
    int32_t ints[2];
    const char *p = serializedState;
    Values v;
    int i;
    INSTANCE(c, F, ANY_LIVE);
    if (!serializedState || !state) return error(inst, F, "the bytes or the FMU state pointer is NULL");
    if (size != SERIAL_SIZE)
        return error(inst, F, "%lu bytes: a serialized state of this FMU has %d", (unsigned long)size, SERIAL_SIZE);
    memcpy(guid, MODEL_GUID, sizeof(MODEL_GUID) - 1);
    memcpy(&hash, p + HASHED_SIZE, 8);
    if (memcmp(p, SERIAL_MAGIC, 8) != 0) return error(inst, F, "not a serialized pendulum state (magic)");
    p += 8;
    if (memcmp(p, guid, GUID_BYTES) != 0) return error(inst, F, "a state of another FMU (guid)");
    p += GUID_BYTES;
    memcpy(&payload, p, 4), p += 4;
    if (payload != PAYLOAD_SIZE) return error(inst, F, "payload of %u bytes, expected %d", payload, PAYLOAD_SIZE);
    if (hash != fnv1a(serializedState, HASHED_SIZE)) return error(inst, F, "corrupt state (checksum)");
    memcpy(ints, p, sizeof ints), p += sizeof ints;
    v.machine = ints[0];
    v.n_sub = ints[1];
    for (i = 0; i < N_DOUBLES; i++) memcpy(doubles(&v, i), p, 8), p += 8;
    if (v.machine < 0 || v.machine >= N_STATES || v.n_sub < N_SUB_MIN || v.n_sub > N_SUB_MAX)
        return error(inst, F, "corrupt state: machine state %d, n_sub %d", v.machine, v.n_sub);
    for (i = 0; i < N_DOUBLES; i++)
        if (!isfinite(*doubles(&v, i))) return error(inst, F, "corrupt state: a non-finite value");
    for (i = VR_M; i < VR_N_SUB; i++)
        if (real_value(&v, (fmi2ValueReference)i) < REALS[i].min || real_value(&v, (fmi2ValueReference)i) > REALS[i].max)
            return error(inst, F, "corrupt state: %s outside its range", REALS[i].name);
    return hand_out(inst, F, state, &v);
}

/* ------------------------------------------------------------------ not provided */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    INSTANCE(c, "fmi2GetDirectionalDerivative", ANY_LIVE);
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return error(inst, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative=\"false\")");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    INSTANCE(c, "fmi2SetRealInputDerivatives", ANY_LIVE);
    (void)vr, (void)nvr, (void)order, (void)value;
    return error(inst, "fmi2SetRealInputDerivatives", "not provided (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    INSTANCE(c, "fmi2GetRealOutputDerivatives", ANY_LIVE);
    (void)vr, (void)nvr, (void)order, (void)value;
    return error(inst, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder=\"0\")");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    INSTANCE(c, "fmi2CancelStep", ANY_LIVE);
    return error(inst, "fmi2CancelStep", "no asynchronous step to cancel (fmi2DoStep is synchronous)");
}

/* ------------------------------------------------------------------ stepping */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    static const char *const F = "fmi2DoStep";
    const double t = currentCommunicationPoint, h = communicationStepSize;
    Values next;
    double hs;
    int i;
    INSTANCE(c, F, BIT(STEP_COMPLETE));
    (void)noSetFMUStatePriorToCurrentPoint; /* states are cheap: nothing to drop */
    if (!isfinite(t) || fabs(t - inst->v.time) > 1e-9 * fmax(1.0, fabs(inst->v.time)))
        return error(inst, F, "communication point %.17g s does not continue the last one, %.17g s", t, inst->v.time);
    if (!(isfinite(h) && h > 0.0)) return error(inst, F, "step size %g s is not positive and finite", h);
    if (inst->stop_defined && t + h > inst->stop_time + 1e-9 * fmax(1.0, fabs(inst->stop_time)))
        return error(inst, F, "a step to %.17g s passes the stop time %.17g s", t + h, inst->stop_time);
    next = inst->v;
    hs = h / next.n_sub;
    for (i = 0; i < next.n_sub; i++) substep(&next, hs);
    if (!(isfinite(next.theta) && isfinite(next.omega))) {
        inst->v.machine = ERROR;
        return error(inst, F, "the state became non-finite in the step from %g s (h = %g s)", t, h);
    }
    /* The master's time, so that its communication points and ours never drift apart. */
    next.time = t + h;
    inst->v = next;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    INSTANCE(c, "fmi2GetStatus", STATUS);
    (void)s, (void)value;
    return error(inst, "fmi2GetStatus", "no asynchronous step: fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    INSTANCE(c, "fmi2GetRealStatus", STATUS);
    if (s != fmi2LastSuccessfulTime || !value)
        return error(inst, "fmi2GetRealStatus", "answers fmi2LastSuccessfulTime only, into a non-NULL value");
    *value = inst->v.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    INSTANCE(c, "fmi2GetIntegerStatus", STATUS);
    (void)s, (void)value;
    return error(inst, "fmi2GetIntegerStatus", "no Integer status kind exists in FMI 2.0");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    INSTANCE(c, "fmi2GetBooleanStatus", STATUS);
    if (s != fmi2Terminated || !value)
        return error(inst, "fmi2GetBooleanStatus", "answers fmi2Terminated only, into a non-NULL value");
    *value = fmi2False; /* the pendulum never asks to end the run */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    INSTANCE(c, "fmi2GetStringStatus", STATUS);
    (void)s, (void)value;
    return error(inst, "fmi2GetStringStatus", "no asynchronous step: no pending status");
}
