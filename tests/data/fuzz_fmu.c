/*
 * A small FMI 2.0 FMU (Co-Simulation and Model Exchange, no continuous states) that keeps to
 * the standard's state tables, for the fuzzer's tests: u (Real input, vr 0), y = p * u (Real
 * output, vr 1), p (Real parameter, fixed, vr 2, start 1), flag (Boolean output, vr 0). No FMU
 * states, no directional derivatives; fmi2GetXxxStatus answers fmi2Discard (it cannot give
 * the status). It accepts what the standard leaves open (fmi2EnterInitializationMode without
 * fmi2SetupExperiment, a stop time before the start, any communication step).
 *
 * Variants (-D):
 *   FIXED_STEPS      fmi2DoStep integrates in fixed internal steps of 1 ms (1e300 never ends)
 *   CRASH_GET_REAL   fmi2GetReal writes through NULL once the instance made two steps
 *   HANG_TERMINATE   fmi2Terminate never returns
 *   OVERFLOW         fmi2GetReal writes one value past the end
 *   NO_DERIVATIVES_IN_INIT  fmi2GetDerivatives refused in Initialization Mode
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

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
typedef struct {
    void *logger, *allocateMemory, *freeMemory, *stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;

#define EXPORT __attribute__((visibility("default")))
#define GUID "{fuzz-0000-0001}"

enum { INSTANTIATED = 1, INIT = 2, STEP = 4, EVENT = 8, CONT = 16, TERMINATED = 32, ERROR = 64 };
#define ANY (INSTANTIATED | INIT | STEP | EVENT | CONT | TERMINATED | ERROR)
#define GET (INIT | STEP | EVENT | CONT | TERMINATED | ERROR)

typedef struct {
    int me, state, steps;
    double time, stop, u, p;
    int stop_defined;
} Fmu;

static fmi2Status fail(Fmu *f) {
    f->state = ERROR;
    return fmi2Error;
}
#define CHECK(mask) \
    Fmu *f = (Fmu *)c; \
    if (f == NULL) return fmi2Error; \
    if (!(f->state & (mask))) return fail(f)

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (name == NULL || guid == NULL || cb == NULL || strcmp(guid, GUID) != 0) return NULL;
    if (type != fmi2ModelExchange && type != fmi2CoSimulation) return NULL;
    Fmu *f = calloc(1, sizeof(Fmu));
    if (f == NULL) return NULL;
    f->me = type == fmi2ModelExchange;
    f->state = INSTANTIATED;
    f->p = 1.0;
    return f;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)on; (void)n; (void)cats;
    CHECK(ANY);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    (void)tolDefined; (void)tol;
    CHECK(INSTANTIATED);
    f->time = start;
    f->stop_defined = stopDefined;
    f->stop = stop;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(INSTANTIATED);
    f->state = INIT;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(INIT);
    f->state = f->me ? EVENT : STEP;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(STEP | EVENT | CONT);
#ifdef HANG_TERMINATE
    for (;;) {
        volatile int spin = 0;
        (void)spin;
    }
#endif
    f->state = TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(ANY);
    int me = f->me;
    memset(f, 0, sizeof *f);
    f->me = me;
    f->state = INSTANTIATED;
    f->p = 1.0;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    CHECK(GET);
    if (n > 0 && (vr == NULL || v == NULL)) return fail(f);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] > 2) return fail(f);
    }
#ifdef CRASH_GET_REAL
    if (f->steps >= 2) *(volatile int *)0 = 1;
#endif
    for (size_t i = 0; i < n; i++) {
        v[i] = vr[i] == 0 ? f->u : vr[i] == 1 ? f->p * f->u : f->p;
    }
#ifdef OVERFLOW
    v[n] = 0.0;
#endif
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    (void)vr; (void)v;
    CHECK(GET);
    return n == 0 ? fmi2OK : fail(f);
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    CHECK(GET);
    if (n > 0 && (vr == NULL || v == NULL)) return fail(f);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return fail(f);
    }
    for (size_t i = 0; i < n; i++) v[i] = f->u > 0.0;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    CHECK(GET);
    return n == 0 ? fmi2OK : fail(f);
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    CHECK(INSTANTIATED | INIT | STEP | EVENT | CONT);
    if (n > 0 && (vr == NULL || v == NULL)) return fail(f);
    for (size_t i = 0; i < n; i++) {
        int ok = vr[i] == 0 || (vr[i] == 2 && (f->state & (INSTANTIATED | INIT)));
        if (!ok) return fail(f);
    }
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) f->u = v[i]; else f->p = v[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v;
    CHECK(INSTANTIATED | INIT | STEP | EVENT);
    return n == 0 ? fmi2OK : fail(f);
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    CHECK(INSTANTIATED | INIT | STEP | EVENT);
    return n == 0 ? fmi2OK : fail(f); /* flag is an output */
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    CHECK(INSTANTIATED | INIT | STEP | EVENT);
    return n == 0 ? fmi2OK : fail(f);
}

/* No FMU states, no directional derivatives, no input or output derivatives. */
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; CHECK(ANY); return fail(f); }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; CHECK(ANY); return fail(f); }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; CHECK(ANY); return fail(f); }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)s; (void)n; CHECK(ANY); return fail(f); }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)s; (void)b; (void)n; CHECK(ANY); return fail(f); }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)b; (void)n; (void)s; CHECK(ANY); return fail(f); }
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
    const fmi2ValueReference k[], size_t nk, const fmi2Real dv[], fmi2Real df[]) {
    (void)u; (void)nu; (void)k; (void)nk; (void)dv; (void)df;
    CHECK(ANY);
    return fail(f);
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v;
    CHECK(ANY);
    return fail(f);
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Integer o[], fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v;
    CHECK(ANY);
    return fail(f);
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    CHECK(STEP);
    if (f->me) return fail(f);
    if (f->stop_defined && t + h > f->stop + 1e-9 * fabs(f->stop)) return fail(f);
#ifdef FIXED_STEPS
    /* Fixed internal steps of 1 ms up to t + h: the standard lets the master ask any step. */
    double end = t + h;
    while (f->time + 1e-3 <= end) f->time += 1e-3;
    f->time = end;
#else
    f->time = t + h;
#endif
    f->steps++;
    return fmi2OK;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { CHECK(ANY); return fail(f); }

/* The status cannot be given (there are no asynchronous steps): fmi2Discard (§4.2.3). */
#define STATUS(name, type) \
    EXPORT fmi2Status name(fmi2Component c, const fmi2StatusKind s, type *v) { \
        (void)s; (void)v; \
        CHECK(STEP | TERMINATED); \
        return fmi2Discard; \
    }
STATUS(fmi2GetStatus, fmi2Status)
STATUS(fmi2GetRealStatus, fmi2Real)
STATUS(fmi2GetIntegerStatus, fmi2Integer)
STATUS(fmi2GetBooleanStatus, fmi2Boolean)
STATUS(fmi2GetStringStatus, fmi2String)

/* Model Exchange, without continuous states or event indicators. */
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK(EVENT | CONT);
    f->state = EVENT;
    return fmi2OK;
}
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    CHECK(EVENT);
    if (e == NULL) return fail(f);
    memset(e, 0, sizeof *e);
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK(EVENT);
    f->state = CONT;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior,
                                              fmi2Boolean *enter, fmi2Boolean *term) {
    (void)noSetPrior;
    CHECK(CONT);
    if (enter == NULL || term == NULL) return fail(f);
    *enter = 0;
    *term = 0;
    return fmi2OK;
}
/* Event Mode too: the FMU has no continuous states (the ME table's condition 8). */
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    CHECK(EVENT | CONT);
    f->time = t;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    (void)x;
    CHECK(CONT);
    return n == 0 ? fmi2OK : fail(f);
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    (void)dx;
#ifdef NO_DERIVATIVES_IN_INIT
    CHECK(EVENT | CONT | TERMINATED | ERROR);
#else
    CHECK(INIT | EVENT | CONT | TERMINATED | ERROR);
#endif
    return n == 0 ? fmi2OK : fail(f);
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    (void)z;
    CHECK(INIT | EVENT | CONT | TERMINATED | ERROR);
    return n == 0 ? fmi2OK : fail(f);
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)x;
    CHECK(INIT | EVENT | CONT | TERMINATED | ERROR);
    return n == 0 ? fmi2OK : fail(f);
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)x;
    CHECK(ANY);
    return n == 0 ? fmi2OK : fail(f);
}
