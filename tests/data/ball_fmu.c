/*
 * A bouncing ball, FMI 2.0 Model Exchange only (it exports no Co-Simulation function), for the
 * master's Model Exchange tests; compiled by tests/master_support with the system C compiler.
 *
 *   h' = v, v' = -g; a state event when h crosses 0 falling: v := -e v, h := 0.
 *   Closed form from rest at h0: t_1 = sqrt(2 h0 / g), t_{k+1} = t_k + 2 e^k g t_1 / g.
 *
 * Variables (value references per type):
 *   Real    0 h (state, output)  1 v (state, output)  2 der(h)  3 der(v)
 *           4 g  5 e  6 h0 (parameters)  7 last_bounce_time (output, -1 before the first)
 *           8 tick_period (parameter: time events at k * tick_period, 0 = none)
 *           9 last_tick_time (output, -1 before the first)
 *   Integer 0 bounces (output)  1 max_bounces (parameter: terminateSimulation at this bounce,
 *           0 = never)  2 ticks (output)  3 step_event_every (parameter: every n-th
 *           fmi2CompletedIntegratorStep asks for Event Mode, 0 = never)  4 step_events (output:
 *           event iterations that a step event started)  5 completed_steps (output)
 *           6 level (discrete input)  7 level_out (output, = level as of the last event)
 *
 * The FMU checks the call sequence it sees: a Set of a discrete input or a parameter outside
 * Instantiated/Initialization/Event Mode, fmi2SetContinuousStates or
 * fmi2CompletedIntegratorStep outside Continuous-Time Mode, fmi2NewDiscreteStates outside Event
 * Mode, fmi2EnterEventMode outside Continuous-Time Mode, fmi2SetTime before the last completed
 * step: each logs the reason and returns fmi2Error.
 */
#include <math.h>
#include <stdio.h>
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
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded;
    fmi2Boolean terminateSimulation;
    fmi2Boolean nominalsOfContinuousStatesChanged;
    fmi2Boolean valuesOfContinuousStatesChanged;
    fmi2Boolean nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;

#define EXPORT __attribute__((visibility("default")))

enum Mode { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED };

typedef struct {
    char name[64];
    fmi2CallbackFunctions cb;
    enum Mode mode;
    double time, completed_time;
    double r[10];
    int i[8];
    int pending_step_event;
} Ball;

#define H r[0]
#define V r[1]
#define G r[4]
#define E r[5]
#define H0 r[6]
#define LAST_BOUNCE r[7]
#define TICK_PERIOD r[8]
#define LAST_TICK r[9]
#define BOUNCES i[0]
#define MAX_BOUNCES i[1]
#define TICKS i[2]
#define STEP_EVERY i[3]
#define STEP_EVENTS i[4]
#define COMPLETED i[5]
#define LEVEL i[6]
#define LEVEL_OUT i[7]

static fmi2Status refuse(Ball *b, const char *what) {
    b->cb.logger(b->cb.componentEnvironment, b->name, fmi2Error, "logError", "illegal call: %s (mode %d)", what, (int)b->mode);
    return fmi2Error;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Ball *b;
    (void)visible; (void)logging; (void)res;
    if (cb == NULL || name == NULL || guid == NULL || type != fmi2ModelExchange) return NULL;
    if (strcmp(guid, "{ba11-0000-0001}") != 0) return NULL;
    b = (Ball *)calloc(1, sizeof(Ball));
    if (b == NULL) return NULL;
    snprintf(b->name, sizeof b->name, "%s", name);
    b->cb = *cb;
    b->G = 9.81;
    b->E = 0.8;
    b->H0 = 1.0;
    b->LAST_BOUNCE = -1.0;
    b->LAST_TICK = -1.0;
    b->mode = INSTANTIATED;
    return b;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stop_defined, fmi2Real stop) {
    Ball *b = (Ball *)c;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    b->time = b->completed_time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Ball *b = (Ball *)c;
    if (b->mode != INSTANTIATED) return refuse(b, "fmi2EnterInitializationMode");
    b->mode = INITIALIZATION;
    return fmi2OK;
}
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Ball *b = (Ball *)c;
    if (b->mode != INITIALIZATION) return refuse(b, "fmi2ExitInitializationMode");
    b->H = b->H0;
    b->V = 0.0;
    b->LEVEL_OUT = b->LEVEL;
    b->mode = EVENT;
    return fmi2OK;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Ball *b = (Ball *)c;
    if (b->mode != EVENT && b->mode != CONTINUOUS) return refuse(b, "fmi2Terminate");
    b->mode = TERMINATED;
    return fmi2OK;
}
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Ball *b = (Ball *)c;
    b->mode = INSTANTIATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Ball *b = (Ball *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] == 2) v[k] = b->V;
        else if (vr[k] == 3) v[k] = -b->G;
        else if (vr[k] < 10) v[k] = b->r[vr[k]];
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Ball *b = (Ball *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] >= 8) return fmi2Error;
        v[k] = b->i[vr[k]];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Ball *b = (Ball *)c;
    size_t k;
    if (b->mode != INSTANTIATED && b->mode != INITIALIZATION) return refuse(b, "fmi2SetReal of a parameter");
    for (k = 0; k < n; k++) {
        if (vr[k] != 4 && vr[k] != 5 && vr[k] != 6 && vr[k] != 8) return fmi2Error;
        b->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Ball *b = (Ball *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] == 6) {
            if (b->mode == CONTINUOUS || b->mode == TERMINATED) return refuse(b, "fmi2SetInteger of a discrete input");
        } else if (vr[k] == 1 || vr[k] == 3) {
            if (b->mode != INSTANTIATED && b->mode != INITIALIZATION) return refuse(b, "fmi2SetInteger of a parameter");
        } else {
            return fmi2Error;
        }
        b->i[vr[k]] = v[k];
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

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)c; (void)s; (void)size;
    return fmi2Error;
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size) {
    (void)c; (void)s; (void)b; (void)size;
    return fmi2Error;
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s) {
    (void)c; (void)b; (void)size; (void)s;
    return fmi2Error;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fmi2Error;
}

/* Model Exchange */
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Ball *b = (Ball *)c;
    if (b->mode != CONTINUOUS) return refuse(b, "fmi2EnterEventMode");
    b->mode = EVENT;
    return fmi2OK;
}
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Ball *b = (Ball *)c;
    double next_tick;
    if (b->mode != EVENT) return refuse(b, "fmi2NewDiscreteStates");
    memset(info, 0, sizeof *info);
    if (b->H <= 0.0 && b->V < 0.0) {
        b->BOUNCES++;
        b->LAST_BOUNCE = b->time;
        b->V = -b->E * b->V;
        b->H = 0.0;
        info->valuesOfContinuousStatesChanged = 1;
        if (b->MAX_BOUNCES > 0 && b->BOUNCES >= b->MAX_BOUNCES) info->terminateSimulation = 1;
    }
    if (b->pending_step_event) {
        b->STEP_EVENTS++;
        b->pending_step_event = 0;
    }
    b->LEVEL_OUT = b->LEVEL;
    if (b->TICK_PERIOD > 0.0) {
        next_tick = (b->TICKS + 1) * b->TICK_PERIOD;
        if (b->time >= next_tick) {
            b->TICKS++;
            b->LAST_TICK = b->time;
            next_tick = (b->TICKS + 1) * b->TICK_PERIOD;
        }
        info->nextEventTimeDefined = 1;
        info->nextEventTime = next_tick;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Ball *b = (Ball *)c;
    if (b->mode != EVENT) return refuse(b, "fmi2EnterContinuousTimeMode");
    b->mode = CONTINUOUS;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_prior, fmi2Boolean *enter, fmi2Boolean *term) {
    Ball *b = (Ball *)c;
    (void)no_prior;
    if (b->mode != CONTINUOUS) return refuse(b, "fmi2CompletedIntegratorStep");
    b->COMPLETED++;
    b->completed_time = b->time;
    *term = 0;
    *enter = 0;
    if (b->STEP_EVERY > 0 && b->COMPLETED % b->STEP_EVERY == 0) {
        *enter = 1;
        b->pending_step_event = 1;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    Ball *b = (Ball *)c;
    if (b->mode != CONTINUOUS && b->mode != EVENT) return refuse(b, "fmi2SetTime");
    if (t < b->completed_time) return refuse(b, "fmi2SetTime before the last completed step");
    b->time = t;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Ball *b = (Ball *)c;
    if (b->mode != CONTINUOUS) return refuse(b, "fmi2SetContinuousStates");
    if (n != 2) return fmi2Error;
    b->H = x[0];
    b->V = x[1];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Ball *b = (Ball *)c;
    if (n != 2) return fmi2Error;
    dx[0] = b->V;
    dx[1] = -b->G;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    Ball *b = (Ball *)c;
    if (n != 1) return fmi2Error;
    z[0] = b->H;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Ball *b = (Ball *)c;
    if (n != 2) return fmi2Error;
    x[0] = b->H;
    x[1] = b->V;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)c;
    if (n != 2) return fmi2Error;
    x[0] = 1.0;
    x[1] = 1.0;
    return fmi2OK;
}
