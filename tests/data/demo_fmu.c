/*
 * A tiny FMI 2.0 Co-Simulation FMU for the master's tests, compiled by the tests with the system C
 * compiler. Variables (value references per type):
 *   Real    0 u (input)  1 y (output, = time)  2 z (output, = u + offset, u as set before the step)
 *           3 offset (parameter)  4 fail_time (parameter: doStep fails once t + h > fail_time)
 *   Integer 0 count (output, steps done)  1 seed (parameter)  2 seed_out (output, = seed)
 *           3 fail_status (parameter: status returned by the failing doStep, default fmi2Error)
 *           4 terminate_after (parameter: after this many steps (0 = never) doStep returns
 *             fmi2Discard and fmi2GetBooleanStatus(fmi2Terminated) is true: the FMU ends the run)
 *   Boolean 0 odd (output, count is odd)
 * With seed = 4242, exitInitializationMode logs a warning longer than 3000 characters; with
 * seed = 666 it logs a message with a bad component environment pointer (the master must not
 * use it) and then one with the right one.
 * fail_status 100..103 misbehave instead of returning, in episodes whose seed is a multiple of
 * 3 only: 100 writes through a NULL pointer (SIGSEGV), 101 calls abort(), 102 calls exit(0),
 * 103 never returns. fail_status 104 writes through a NULL pointer in fmi2FreeInstance (every
 * episode; the steps before are all fine). With terminate_after, fail_status 105 ends the
 * simulation in the middle of the discarded step (fmi2LastSuccessfulTime t + h/2, the count
 * one further). An instance named "exit_now" calls exit(0) in
 * fmi2Instantiate.
 * Build with -DOMIT_DO_STEP to leave fmi2DoStep out (the "missing symbol" test), with
 * -DBAD_VERSION to have fmi2GetVersion say "1.0" and fmi2GetTypesPlatform "bogus".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

#define EXPORT __attribute__((visibility("default")))

typedef struct {
    char name[64];
    fmi2CallbackFunctions cb;
    double r[5];
    int i[5];
    int terminated;
    int odd;
    double time;
} Demo;

#define U r[0]
#define Y r[1]
#define Z r[2]
#define OFFSET r[3]
#define FAIL_TIME r[4]
#define COUNT i[0]
#define SEED i[1]
#define SEED_OUT i[2]
#define FAIL_STATUS i[3]
#define TERMINATE_AFTER i[4]

#ifdef BAD_VERSION
EXPORT const char *fmi2GetTypesPlatform(void) { return "bogus"; }
EXPORT const char *fmi2GetVersion(void) { return "1.0"; }
#else
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
#endif
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Demo *d;
    (void)visible; (void)logging;
    if (cb == NULL || name == NULL || guid == NULL || type != fmi2CoSimulation) return NULL;
    if (strcmp(name, "exit_now") == 0) exit(0);
    if (strcmp(guid, "{d3m0-0000-0001}") != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logError", "wrong GUID %s", guid);
        return NULL;
    }
    d = (Demo *)calloc(1, sizeof(Demo));
    if (d == NULL) return NULL;
    strncpy(d->name, name, sizeof d->name - 1);
    d->cb = *cb;
    d->FAIL_TIME = 1e300;
    d->FAIL_STATUS = fmi2Error;
    cb->logger(cb->componentEnvironment, name, fmi2OK, "logAll", "instantiated with resources at %s", res ? res : "(null)");
    return d;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    if (c != NULL && ((Demo *)c)->FAIL_STATUS == 104) *(volatile int *)0 = 1;
    free(c);
}
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Demo *)c)->time = start;
    ((Demo *)c)->Y = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Demo *d = (Demo *)c;
    if (d->SEED == 4242) {
        /* a message longer than the logger shim's stack buffer */
        char long_text[3001];
        memset(long_text, 'x', 3000);
        long_text[3000] = '\0';
        d->cb.logger(d->cb.componentEnvironment, d->name, fmi2Warning, "logAll", "long <%s> end %d", long_text, 42);
    }
    if (d->SEED == 666) {
        d->cb.logger((fmi2ComponentEnvironment)16, d->name, fmi2Warning, "logAll", "with a bad environment");
        d->cb.logger(d->cb.componentEnvironment, d->name, fmi2Warning, "logAll", "with the right environment");
    }
    d->SEED_OUT = d->SEED;
    d->Z = d->U + d->OFFSET;
    return fmi2OK;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] > 4) return fmi2Error;
        v[k] = ((Demo *)c)->r[vr[k]];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] > 4) return fmi2Error;
        v[k] = ((Demo *)c)->i[vr[k]];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != 0) return fmi2Error;
        v[k] = ((Demo *)c)->odd;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != 0 && vr[k] != 3 && vr[k] != 4) return fmi2Error;
        ((Demo *)c)->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] != 1 && vr[k] != 3 && vr[k] != 4) return fmi2Error;
        ((Demo *)c)->i[vr[k]] = v[k];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    Demo *copy = (Demo *)malloc(sizeof(Demo));
    if (copy == NULL) return fmi2Error;
    memcpy(copy, c, sizeof(Demo));
    *s = copy;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    memcpy(c, s, sizeof(Demo));
    return fmi2OK;
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)c;
    free(*s);
    *s = NULL;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)c; (void)s;
    *size = sizeof(Demo);
    return fmi2OK;
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size) {
    (void)c;
    if (size != sizeof(Demo)) return fmi2Error;
    memcpy(b, s, sizeof(Demo));
    return fmi2OK;
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s) {
    Demo *copy;
    (void)c;
    if (size != sizeof(Demo)) return fmi2Error;
    copy = (Demo *)malloc(sizeof(Demo));
    if (copy == NULL) return fmi2Error;
    memcpy(copy, b, sizeof(Demo));
    *s = copy;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[]) {
    (void)c; (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return fmi2Error;
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer order[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}

#ifndef OMIT_DO_STEP
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Demo *d = (Demo *)c;
    (void)no_prior;
    if (d->TERMINATE_AFTER > 0 && d->COUNT >= d->TERMINATE_AFTER) {
        d->terminated = 1;
        if (d->FAIL_STATUS == 105) {
            /* ends in the middle of the step, the count one further */
            d->time = t + h / 2;
            d->Y = d->time;
            d->COUNT += 1;
            d->odd = d->COUNT % 2;
        }
        d->cb.logger(d->cb.componentEnvironment, d->name, fmi2Discard, "logAll",
                     "done after %d steps: the simulation ends here", d->COUNT);
        return fmi2Discard;
    }
    if (t + h > d->FAIL_TIME && d->FAIL_STATUS >= 100 && d->SEED % 3 == 0) {
        switch (d->FAIL_STATUS) {
        case 100: *(volatile int *)0 = 1; break;
        case 101: abort();
        case 102: exit(0);
        default: for (;;) sleep(1);
        }
    }
    if (t + h > d->FAIL_TIME && d->FAIL_STATUS < 100) {
        d->cb.logger(d->cb.componentEnvironment, d->name, (fmi2Status)d->FAIL_STATUS, "logError",
                     "deliberate failure in the step from t = %g (step %d)", t, d->COUNT + 1);
        return (fmi2Status)d->FAIL_STATUS;
    }
    d->time = t + h;
    d->Y = d->time;
    d->Z = d->U + d->OFFSET;
    d->COUNT += 1;
    d->odd = d->COUNT % 2;
    return fmi2OK;
}
#endif

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Demo *)c)->time;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Demo *)c)->terminated;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}
