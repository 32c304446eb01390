/* A hostile FMI 2.0 FMU (Co-Simulation, and Model Exchange with one state x), compiled
 * by tests/test_hostile.py at test time. It behaves like a real FMU except where
 * HOSTILE_MODE says:
 *   1: logs format strings with no arguments ("%s %n", "%s%s%s%s %p %x %n") and with a
 *      pointer to unmapped memory as the %s argument;
 *   2: ends the first step with fmi2Discard and reports fmi2LastSuccessfulTime = NaN;
 *   3: the same with +1e300;   4: the same with a time before the step;
 *   5: Model Exchange: der(x) = NaN;
 *   6: Model Exchange: x starts at 1e20 and der(x) = 1e7 whatever x is (no equilibrium);
 *   7: fmi2DoStep never returns;
 *   8: Model Exchange: der(x) = -x, but the directional derivative says -10.
 * Otherwise one Real output y = 0 and, for Model Exchange, der(x) = -x from x = 1. */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef HOSTILE_MODE
#define HOSTILE_MODE 1
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    fmi2CallbackFunctions cb;
    double time;
    int discarded;
    double x;
} Instance;

static double derivative(const Instance *i) {
    switch (HOSTILE_MODE) {
    case 5: return NAN;
    case 6: return 1e7;
    default: return -i->x;
    }
}

#define EXPORT __attribute__((visibility("default")))

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    (void)type; (void)guid; (void)resources; (void)visible; (void)logging;
    Instance *i = calloc(1, sizeof *i);
    if (!i || !cb) return NULL;
    i->cb = *cb;
    i->x = HOSTILE_MODE == 6 ? 1e20 : 1.0;
    if (HOSTILE_MODE == 1 && cb->logger) {
        /* Format strings with nothing (or garbage) to format. */
        cb->logger(cb->componentEnvironment, name, fmi2OK, "logAll", "%s %n");
        cb->logger(cb->componentEnvironment, name, fmi2OK, "logAll", "%s%s%s%s %p %x %n %ls %999999999s");
        cb->logger(cb->componentEnvironment, name, fmi2OK, "logAll", "unmapped: %s", (const char *)16);
        cb->logger(cb->componentEnvironment, name, fmi2Warning, "logAll", "%");
    }
    return i;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String *cat) { (void)c; (void)on; (void)n; (void)cat; return fmi2OK; }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Instance *)c)->time = t0;
    return fmi2OK;
}
#define PLAIN(name) EXPORT fmi2Status name(fmi2Component c) { (void)c; return fmi2OK; }
PLAIN(fmi2EnterInitializationMode)
PLAIN(fmi2ExitInitializationMode)
PLAIN(fmi2Terminate)
PLAIN(fmi2Reset)
PLAIN(fmi2CancelStep)

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *v) {
    const Instance *i = c;
    for (size_t k = 0; k < n; k++) v[k] = vr[k] == 1 ? i->x : vr[k] == 2 ? derivative(i) : 0.0;
    return fmi2OK;
}
#define GET(name, T) EXPORT fmi2Status name(fmi2Component c, const fmi2ValueReference *vr, size_t n, T *v) { (void)c; (void)vr; for (size_t k = 0; k < n; k++) v[k] = 0; return fmi2OK; }
GET(fmi2GetInteger, fmi2Integer)
GET(fmi2GetBoolean, fmi2Boolean)
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2String *v) {
    (void)c; (void)vr;
    for (size_t k = 0; k < n; k++) v[k] = "";
    return fmi2OK;
}
#define SET(name, T) EXPORT fmi2Status name(fmi2Component c, const fmi2ValueReference *vr, size_t n, const T *v) { (void)c; (void)vr; (void)n; (void)v; return fmi2OK; }
SET(fmi2SetReal, fmi2Real)
SET(fmi2SetInteger, fmi2Integer)
SET(fmi2SetBoolean, fmi2Boolean)
SET(fmi2SetString, fmi2String)

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)c; (void)s; (void)n; return fmi2Error; }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte *b, size_t n) { (void)c; (void)s; (void)b; (void)n; return fmi2Error; }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte *b, size_t n, fmi2FMUstate *s) { (void)c; (void)b; (void)n; (void)s; return fmi2Error; }
/* d der(x) / d x along dv (value reference 1 is x, 2 is der(x)); mode 8 lies by 10x. */
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference *z, size_t nz, const fmi2ValueReference *u, size_t nu, const fmi2Real *dv, fmi2Real *dz) {
    (void)c;
    for (size_t k = 0; k < nz; k++) {
        dz[k] = 0.0;
        for (size_t j = 0; j < nu; j++)
            if (z[k] == 2 && u[j] == 1) dz[k] += (HOSTILE_MODE == 8 ? -10.0 : -1.0) * dv[j];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *o, const fmi2Real *v) { (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Integer *o, fmi2Real *v) { (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    Instance *i = c;
    if (HOSTILE_MODE == 7) {
        for (;;) pause(); /* never returns */
    }
    if (HOSTILE_MODE >= 2) {
        i->discarded = 1;
        return fmi2Discard;
    }
    i->time = t + h;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Error; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Instance *i = c;
    if (k != fmi2LastSuccessfulTime) return fmi2Error;
    switch (HOSTILE_MODE) {
    case 2: *v = NAN; break;
    case 3: *v = 1e300; break;
    case 4: *v = i->time - 5.0; break;
    default: *v = i->time;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Error; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    if (k != fmi2Terminated) return fmi2Error;
    *v = ((Instance *)c)->discarded;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Error; }

/* Model Exchange: one state x (value reference 1), its derivative (2). */
PLAIN(fmi2EnterEventMode)
PLAIN(fmi2EnterContinuousTimeMode)
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    (void)c;
    memset(e, 0, sizeof *e);
    return fmi2OK;
}
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set_prior, fmi2Boolean *enter_event_mode, fmi2Boolean *terminate) {
    (void)c; (void)no_set_prior;
    *enter_event_mode = 0;
    *terminate = 0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Instance *)c)->time = t; return fmi2OK; }
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real *x, size_t n) {
    if (n == 1) ((Instance *)c)->x = x[0];
    return n == 1 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real *d, size_t n) {
    if (n != 1) return fmi2Error;
    d[0] = derivative(c);
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real *z, size_t n) { (void)c; (void)z; return n == 0 ? fmi2OK : fmi2Error; }
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
    if (n != 1) return fmi2Error;
    x[0] = ((Instance *)c)->x;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
    (void)c;
    for (size_t k = 0; k < n; k++) x[k] = 1.0;
    return fmi2OK;
}
