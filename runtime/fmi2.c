/*
** fmi2.c: FMI 2.0 co-simulation over a generated model's SpoolModel and its real-time step:
** compiled into the shared library of a Spool FMU (spool fmu), with NAME.c, NAME_spool.c and NAME_fmi.c.
*/
#include "fmi2.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The FMI 2.0 states of an instance (the specification's state machine, co-simulation). */
typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } FmuState;

typedef struct Fmu {
    const SpoolFmiModel *fm;
    const SpoolModel *m;
    fmi2CallbackFunctions cb;
    char *name;                                   /* instanceName, copied */
    int logging;                                  /* fmi2SetDebugLogging / loggingOn: log the calls */
    FmuState state;
    double t0, t;                                 /* start time; time of x, d */
    long nstep;                                   /* steps since t0: t = t0 + nstep * h, as fixed.c counts */
    int ready;                                    /* x, d hold the initial values (init has run) */
    double *p, *x, *d, *u, *y;                    /* SpoolModel's arrays */
    double *u_set;                                /* an input's value set by fmi2SetReal */
    char *u_given;                                /* per input: set by the importer (else the model's default) */
    long ninvalid;                                /* steps whose status had bit 1: outside the valid region */
} Fmu;

/* ------------------------------------------------------------ messages */

static void fmu_log(Fmu *c, fmi2Status st, const char *category, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    if (!c->cb.logger)
        return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, st, category, "%s", msg);
}

/* An error: logged (whatever the debug logging), and the instance can only be freed or reset. */
static fmi2Status fmu_error(Fmu *c, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fmu_log(c, fmi2Error, "logStatusError", "%s", msg);
    c->state = ST_ERROR;
    return fmi2Error;
}

/* A call in a state that does not allow it: fmi2Error, the instance's state unchanged. */
static int fmu_refused(Fmu *c, const char *fn, unsigned allowed)
{
    if (allowed & (1u << c->state))
        return 0;
    fmu_log(c, fmi2Error, "logStatusError", "%s is not allowed in this state of the instance", fn);
    return 1;
}
#define IN(s) (1u << (s))

/* ---------------------------------------------------- the model's calls */
/*
** Every call of defaults, derive, init and step is in these functions, so a change of
** the generated contract (spool.h) changes only them. They follow runtime/run.c and fixed.c
** (spool run --solver rt) call for call, which is what makes the FMU's results the same.
*/

static void fmu_inputs(Fmu *c, double t)
{
    const SpoolModel *m = c->m;
    int i;
    if (m->input_defaults)
        m->input_defaults(t, c->p, c->u);
    else
        for (i = 0; i < m->n_u; i++)
            c->u[i] = 0;
    for (i = 0; i < m->n_u; i++)
        if (c->u_given[i])
            c->u[i] = c->u_set[i];
}

/* Every parameter inside its bounds (@min, @max, @positive); else the first outside, or -1. */
static int fmu_out_of_bounds(const Fmu *c)
{
    const SpoolModel *m = c->m;
    int j;
    for (j = 0; m->p_lo && j < m->n_p; j++)
        if (!(c->p[j] >= m->p_lo[j] && c->p[j] <= m->p_hi[j]))
            return j;
    return -1;
}

static void fmu_defaults(Fmu *c)
{
    if (c->m->defaults)
        c->m->defaults(c->p);
    if (c->m->derive)
        c->m->derive(c->p);
}

static void fmu_derive(Fmu *c)
{
    if (c->m->derive)
        c->m->derive(c->p);
}

/* The event iteration at t (spool_sim_event); 0, or fmi2Error when it does not settle or leaves a
   discrete variable not finite. */
static fmi2Status fmu_event(Fmu *c, double t)
{
    const int r = c->m->event ? c->m->event(t, c->x, c->d, c->u, c->p) : 0;
    if (r < 0)
        return fmu_error(c, "model '%s': the event iteration at t = %.10g s does not settle", c->m->name, t);
    if (r & 2)                                    /* bit 1: a discrete variable not finite after the instant */
        return fmu_error(c, "model '%s': a discrete variable is NaN or infinite after the event at t = %.10g s; "
                            "the instance stops", c->m->name, t);
    return fmi2OK;
}

/* init, the initial equations' check, the event at t0 (run.c's order). */
static fmi2Status fmu_initialize(Fmu *c)
{
    const SpoolModel *m = c->m;
    double *res = NULL;
    int k;

    c->t = c->t0;
    c->nstep = 0;
    fmu_inputs(c, c->t0);
    m->init(c->t0, c->u, c->p, c->x, c->d);
    if (m->init_check) {
        res = c->cb.allocateMemory((size_t)(2 * m->n_ieq + 1), sizeof *res);
        if (!res)
            return fmu_error(c, "out of memory");
        k = m->init_check(c->t0, c->u, c->p, c->x, c->d, res);
        c->cb.freeMemory(res);
        if (k != 0)
            return fmu_error(c, "the initial equations of model '%s' did not converge at t = %.10g s "
                                "(state '%s' moved most in the last iteration)",
                             m->name, c->t0, m->states[m->ieq_state[k - 1]].name);
    }
    if (fmu_event(c, c->t0) != fmi2OK)
        return fmi2Error;
    c->ready = 1;
    return fmi2OK;
}

/* One step of h from t to t1 with its events at t1 (fixed.c, SPOOL_RT). */
static fmi2Status fmu_one_step(Fmu *c, double t, double t1)
{
    const SpoolModel *m = c->m;
    int i, st;

    fmu_inputs(c, t);                             /* inputs sampled at the step's start */
    st = m->rt_step ? m->rt_step(t, c->x, c->d, c->u, c->p) : 0;
    if (st & 2) {
        /* bit 1: the step left the region where it is valid (numerics.md §8-9):
           logged once, with the time and the states; fmi2DoStep returns fmi2Warning */
        if (c->ninvalid++ == 0) {
            char list[512];
            size_t len = 0;
            list[0] = '\0';
            for (i = 0; i < m->n_x && len + 40 < sizeof list; i++) {
                snprintf(list + len, sizeof list - len, "%s%s = %.6g", i ? ", " : "", m->states[i].name, c->x[i]);
                len = strlen(list);
            }
            fmu_log(c, fmi2Warning, "logStatusWarning", "the step of model '%s' from t = %.10g s left the region where "
                    "it is valid (a reduced state near a fold, or a growing mode the step damps); states after it: %s",
                    m->name, t, list);
        }
    }
    if (st & 1) {
        /* the step's status: a state after it or an input not finite */
        for (i = 0; i < m->n_x; i++)
            if (!isfinite(c->x[i]))
                return fmu_error(c, "state '%s' of model '%s' became %g at t = %.10g s (the step from %.10g s); "
                                    "the instance stops", m->states[i].name, m->name, c->x[i], t1, t);
        for (i = 0; i < m->n_u; i++)
            if (!isfinite(c->u[i]))
                return fmu_error(c, "input '%s' of model '%s' is %g at t = %.10g s; the instance stops",
                                 m->inputs[i].name, m->name, c->u[i], t);
        return fmu_error(c, "the step of model '%s' from t = %.10g s reported a non-finite value; "
                            "the instance stops", m->name, t);
    }
    if (m->event) {
        fmu_inputs(c, t1);
        if (fmu_event(c, t1) != fmi2OK)
            return fmi2Error;
    }
    return fmi2OK;
}

/* -------------------------------------------------------------- lifecycle */

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Fmu *c = comp;
    size_t i;
    if (!c)
        return fmi2Error;
    for (i = 0; i < nCategories; i++)
        if (!categories || !categories[i] ||
            (strcmp(categories[i], "logStatusError") != 0 && strcmp(categories[i], "logCalls") != 0)) {
            fmu_log(c, fmi2Error, "logStatusError", "fmi2SetDebugLogging: unknown log category '%s'",
                    categories && categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
    c->logging = loggingOn != fmi2False;
    return fmi2OK;
}

static void *vec(Fmu *c, int n)
{
    return c->cb.allocateMemory((size_t)(n > 0 ? n : 1), sizeof(double));
}

/* The table of variables names what the C code holds at each index (fmi2.h). */
static const char *fmu_check_table(const SpoolFmiModel *fm)
{
    const SpoolModel *m = fm->m;
    int k;
    for (k = 0; k < fm->nvars; k++) {
        const SpoolFmiVar *v = &fm->vars[k];
        const SpoolSignal *sig = NULL;
        int n = 0;
        switch (v->kind) {
        case SPOOL_FMI_PARAM: case SPOOL_FMI_CALCULATED: sig = m->params; n = m->n_p; break;
        case SPOOL_FMI_STATE: sig = m->states; n = m->n_x; break;
        case SPOOL_FMI_INPUT: sig = m->inputs; n = m->n_u; break;
        case SPOOL_FMI_OUTPUT: sig = m->outputs; n = m->n_y; break;
        }
        if (!sig || v->index < 0 || v->index >= n || strcmp(sig[v->index].name, v->name) != 0)
            return v->name;
    }
    return NULL;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    const SpoolFmiModel *fm = &spool_fmi_model;
    const SpoolModel *m = fm->m;
    Fmu tmp, *c;
    const char *bad;

    (void)fmuResourceLocation;                    /* the FMU has no resources */
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory)
        return NULL;                              /* no memory functions: nothing to allocate with */
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.name = (char *)(instanceName ? instanceName : "?");
    if (!instanceName || !*instanceName) {
        fmu_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: an instance needs a non-empty name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fmu_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: model '%s' is a co-simulation FMU only",
                m->name);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, fm->guid) != 0) {
        fmu_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: GUID '%s' is not this FMU's '%s'",
                fmuGUID ? fmuGUID : "(null)", fm->guid);
        return NULL;
    }
    if ((bad = fmu_check_table(fm)) != NULL) {
        fmu_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: variable '%s' of the FMU's table is not "
                "where model '%s' has it (a bug in spool fmu)", bad, m->name);
        return NULL;
    }
    c = functions->allocateMemory(1, sizeof *c);
    if (!c)
        return NULL;
    *c = tmp;
    c->fm = fm;
    c->m = m;
    c->logging = loggingOn != fmi2False;
    c->name = functions->allocateMemory(strlen(instanceName) + 1, 1);
    c->p = vec(c, m->n_p);
    c->x = vec(c, m->n_x);
    c->d = vec(c, m->n_d);
    c->u = vec(c, m->n_u);
    c->y = vec(c, m->n_y);
    c->u_set = vec(c, m->n_u);
    c->u_given = functions->allocateMemory((size_t)(m->n_u > 0 ? m->n_u : 1), 1);
    if (!c->name || !c->p || !c->x || !c->d || !c->u || !c->y || !c->u_set || !c->u_given) {
        fmu_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        fmi2FreeInstance(c);
        return NULL;
    }
    memcpy(c->name, instanceName, strlen(instanceName) + 1);
    fmu_defaults(c);
    c->state = ST_INSTANTIATED;
    if (c->logging)
        fmu_log(c, fmi2OK, "logCalls", "fmi2Instantiate: model '%s', step %.10g s", m->name, m->step);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Fmu *c = comp;
    fmi2CallbackFreeMemory f;
    if (!c)
        return;
    f = c->cb.freeMemory;
    f(c->u_given);
    f(c->u_set);
    f(c->y);
    f(c->u);
    f(c->d);
    f(c->x);
    f(c->p);
    f(c->name);
    f(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Fmu *c = comp;
    (void)toleranceDefined;                       /* a fixed step: no tolerance to meet */
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!c || fmu_refused(c, "fmi2SetupExperiment", IN(ST_INSTANTIATED)))
        return fmi2Error;
    if (!isfinite(startTime))
        return fmu_error(c, "fmi2SetupExperiment: start time %g is not finite", startTime);
    c->t0 = c->t = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Fmu *c = comp;
    if (!c || fmu_refused(c, "fmi2EnterInitializationMode", IN(ST_INSTANTIATED)))
        return fmi2Error;
    c->state = ST_INIT;
    c->ready = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Fmu *c = comp;
    if (!c || fmu_refused(c, "fmi2ExitInitializationMode", IN(ST_INIT)))
        return fmi2Error;
    if (fmu_initialize(c) != fmi2OK)              /* again: parameters and inputs may have been set since */
        return fmi2Error;
    c->state = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Fmu *c = comp;
    if (!c || fmu_refused(c, "fmi2Terminate", IN(ST_STEP)))
        return fmi2Error;
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Fmu *c = comp;
    if (!c)
        return fmi2Error;
    memset(c->u_given, 0, (size_t)(c->m->n_u > 0 ? c->m->n_u : 1));
    fmu_defaults(c);
    c->t0 = c->t = 0;
    c->nstep = 0;
    c->ready = 0;
    c->state = ST_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------ get and set */

static const unsigned get_states = IN(ST_INIT) | IN(ST_STEP) | IN(ST_TERMINATED) | IN(ST_ERROR);

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Fmu *c = comp;
    const SpoolModel *m;
    size_t i;
    int outputs_done = 0;

    if (!c || fmu_refused(c, "fmi2GetReal", get_states | IN(ST_INSTANTIATED)))
        return fmi2Error;
    m = c->m;
    if (nvr > 0 && (!vr || !value))
        return fmu_error(c, "fmi2GetReal: NULL arrays");
    for (i = 0; i < nvr; i++) {
        const SpoolFmiVar *v;
        if (vr[i] >= (fmi2ValueReference)c->fm->nvars)
            return fmu_error(c, "fmi2GetReal: no variable has value reference %u", vr[i]);
        v = &c->fm->vars[vr[i]];
        if ((v->kind == SPOOL_FMI_STATE || v->kind == SPOOL_FMI_OUTPUT) && !c->ready) {
            if (c->state != ST_INIT)
                return fmu_error(c, "fmi2GetReal: '%s' has no value before initialization", v->name);
            if (fmu_initialize(c) != fmi2OK)      /* the values initialization would give */
                return fmi2Error;
        }
        switch (v->kind) {
        case SPOOL_FMI_PARAM:
        case SPOOL_FMI_CALCULATED:
            value[i] = c->p[v->index];
            break;
        case SPOOL_FMI_STATE:
            value[i] = c->x[v->index];
            break;
        case SPOOL_FMI_INPUT:
            fmu_inputs(c, c->t);
            value[i] = c->u[v->index];
            break;
        case SPOOL_FMI_OUTPUT:
            if (!outputs_done) {                  /* as spool_sim_row: the inputs at t, then the outputs */
                fmu_inputs(c, c->t);
                m->eval_outputs(c->t, c->x, c->d, c->u, c->p, c->y, NULL);
                outputs_done = 1;
            }
            value[i] = c->y[v->index];
            break;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Fmu *c = comp;
    size_t i;
    int params = 0, j;

    if (!c || fmu_refused(c, "fmi2SetReal", IN(ST_INSTANTIATED) | IN(ST_INIT) | IN(ST_STEP)))
        return fmi2Error;
    if (nvr > 0 && (!vr || !value))
        return fmu_error(c, "fmi2SetReal: NULL arrays");
    for (i = 0; i < nvr; i++) {                   /* all checked before anything is changed */
        const SpoolFmiVar *v;
        if (vr[i] >= (fmi2ValueReference)c->fm->nvars)
            return fmu_error(c, "fmi2SetReal: no variable has value reference %u", vr[i]);
        v = &c->fm->vars[vr[i]];
        if (v->kind != SPOOL_FMI_PARAM && v->kind != SPOOL_FMI_INPUT)
            return fmu_error(c, "fmi2SetReal: '%s' is not a parameter or an input", v->name);
        if (!isfinite(value[i]))
            return fmu_error(c, "fmi2SetReal: %g for '%s' is not finite", value[i], v->name);
    }
    for (i = 0; i < nvr; i++) {
        const SpoolFmiVar *v = &c->fm->vars[vr[i]];
        if (v->kind == SPOOL_FMI_INPUT) {
            c->u_set[v->index] = value[i];
            c->u_given[v->index] = 1;
        } else {
            c->p[v->index] = value[i];
            params = 1;
        }
    }
    if (params) {
        fmu_derive(c);                            /* derived parameters follow the tunable ones */
        if ((j = fmu_out_of_bounds(c)) >= 0)
            return fmu_error(c, "fmi2SetReal: parameter '%s' = %.10g is outside its bounds [%.10g, %.10g]",
                             c->m->params[j].name, c->p[j], c->m->p_lo[j], c->m->p_hi[j]);
        if (c->state == ST_INIT)
            c->ready = 0;                         /* the initial values depend on them */
    }
    return fmi2OK;
}

/* The FMU has Real variables only. */
static fmi2Status no_such(Fmu *c, const char *fn, size_t nvr)
{
    if (!c)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    return fmu_error(c, "%s: model '%s' has no variables of this type", fn, c->m->name);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)vr; (void)value;
    return no_such(c, "fmi2GetInteger", nvr);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)vr; (void)value;
    return no_such(c, "fmi2GetBoolean", nvr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr; (void)value;
    return no_such(c, "fmi2GetString", nvr);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)vr; (void)value;
    return no_such(c, "fmi2SetInteger", nvr);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)vr; (void)value;
    return no_such(c, "fmi2SetBoolean", nvr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr; (void)value;
    return no_such(c, "fmi2SetString", nvr);
}

/* ------------------------------------- what modelDescription.xml says it cannot */

static fmi2Status unsupported(fmi2Component comp, const char *fn)
{
    Fmu *c = comp;
    if (c)
        fmu_log(c, fmi2Error, "logStatusError", "%s: not supported by this FMU (modelDescription.xml says so)", fn);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    (void)state;
    return unsupported(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    (void)state;
    return unsupported(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    (void)state;
    return unsupported(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)state; (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serialized[], size_t size)
{
    (void)state; (void)serialized; (void)size;
    return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serialized[], size_t size, fmi2FMUstate *state)
{
    (void)state; (void)serialized; (void)size;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep");
}

/* ------------------------------------------------------------------ steps */

/* Whole number of steps of h in span, or -1 if span is not one to 1e-6 of a step (fixed.c's rule). */
static long whole_steps(double span, double h)
{
    double r = span / h;
    double k = floor(r + 0.5);
    return fabs(r - k) <= 1e-6 ? (long)k : -1;
}

/*
** fmi2DoStep: NAME_step for each fixed step of the communication interval. The step's
** times come from the count of steps since t0 (as in fixed.c), so they do not drift
** however the importer splits the run. An interval that is not a whole number of steps,
** or that does not start where the last one ended, is refused.
*/
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Fmu *c = comp;
    const double h = c ? c->m->step : 0;
    long n, k, invalid0;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c || fmu_refused(c, "fmi2DoStep", IN(ST_STEP)))
        return fmi2Error;
    if (!(h > 0))
        return fmu_error(c, "fmi2DoStep: model '%s' has no fixed step", c->m->name);
    if (!(communicationStepSize >= 0) || (n = whole_steps(communicationStepSize, h)) < 0)
        return fmu_error(c, "fmi2DoStep: the communication step %.17g s is not a whole number of the model's "
                            "fixed steps of %.17g s", communicationStepSize, h);
    if (fabs(currentCommunicationPoint - c->t) > 1e-6 * h)
        return fmu_error(c, "fmi2DoStep: the communication point %.17g s is not the instance's time %.17g s",
                         currentCommunicationPoint, c->t);
    invalid0 = c->ninvalid;
    for (k = 0; k < n; k++) {
        const double t = c->t0 + (double)c->nstep * h;
        const double t1 = c->t0 + (double)(c->nstep + 1) * h;
        if (fmu_one_step(c, t, t1) != fmi2OK)
            return fmi2Error;
        c->nstep++;
        c->t = t1;
    }
    if (c->logging)
        fmu_log(c, fmi2OK, "logCalls", "fmi2DoStep: %ld steps to t = %.10g s", n, c->t);
    return c->ninvalid > invalid0 ? fmi2Warning : fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;           /* fmi2DoStep never returns fmi2Pending */
}
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Fmu *c = comp;
    if (!c || !value)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return fmi2Discard;
    *value = c->t;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Fmu *c = comp;
    if (!c || !value)
        return fmi2Error;
    if (s != fmi2Terminated)
        return fmi2Discard;
    *value = fmi2False;                           /* the model never asks to stop */
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;
}
