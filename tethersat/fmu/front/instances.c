/* instances.c: the registries of instances and FMU states (no pointer the front did not hand
 * out is ever dereferenced), the FMI 2.0 state machine of each instance, the variables' rules
 * and the messages to the host. The variable tables are defined here (front_model.h). */
#define TS_DEFINE_TABLES
#include "front.h"
/* ---------------------------------------------------------------------------------------- */
/* Instances and states: registries, so that no pointer we did not hand out is dereferenced */

pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
Instance *instances;
State *states;
const char *const MODE_NAME[] = {"instantiated", "initialization mode", "stepping", "terminated"};
const char *const TYPE_NAME[] = {"Real", "Integer", "Boolean", "String"};


Instance *find_instance(fmi2Component c) {
    pthread_mutex_lock(&lock);
    Instance *in = instances;
    while (in && (void *)in != c) in = in->next;
    pthread_mutex_unlock(&lock);
    return in;
}

State *find_state(fmi2FMUstate s) {
    pthread_mutex_lock(&lock);
    State *st = states;
    while (st && (void *)st != s) st = st->next;
    pthread_mutex_unlock(&lock);
    return st;
}



/* ---------------------------------------------------------------------------------------- */
/* Messages                                                                                  */

const char *category(fmi2Status st) {
    switch (st) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

void say(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name,
                int logging, fmi2Status st, const char *fmt, va_list ap) {
    if (!logger || (!logging && st < fmi2Discard)) return;
    char msg[4096];
    vsnprintf(msg, sizeof msg, fmt, ap);
    logger(env, name ? name : "", st, category(st), "%s", msg);
}

fmi2Status fail(Instance *in, fmi2Status st, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    say(in->logger, in->env, in->name, in->logging, st, fmt, ap);
    va_end(ap);
    return st;
}

/* A value as Python's repr writes it (the shortest text that reads back as the same double,
 * "-1.0" rather than "-1"), and a bound as tethersat.errors.number_text writes it (1e6, 80000,
 * 3.141593): the front's messages then read exactly like the model's own
 * (tethersat.errors.ParameterError.out_of_range). */
const char *real_text(double v, char buf[40]) {
    if (!isfinite(v)) {
        snprintf(buf, 40, "%s", isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
        return buf;
    }
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, 40, "%.*e", p - 1, v);
        if (strtod(buf, NULL) != v) continue;
        int x = atoi(strchr(buf, 'e') + 1);
        if (x >= -4 && x < 16) { /* else "%e" already writes as repr does: 1e-05, 1e+16 */
            snprintf(buf, 40, "%.*f", p - 1 - x > 0 ? p - 1 - x : 0, v);
            if (!strchr(buf, '.')) strcat(buf, ".0");
        }
        break;
    }
    return buf;
}

const char *bound_text(double v, char buf[40]) {
    if (!isfinite(v) || (v == floor(v) && fabs(v) < 1e6)) {
        if (isfinite(v)) snprintf(buf, 40, "%.0f", v == 0.0 ? 0.0 : v);
        else real_text(v, buf);
        return buf;
    }
    int p = 1;   /* the shortest digits that read back as v; more than 8: a computed value */
    while (p < 17) {
        snprintf(buf, 40, "%.*e", p - 1, v);
        if (strtod(buf, NULL) == v) break;
        p++;
    }
    if (p > 8) p = 7;   /* a computed value to 7 digits: within 5e-7 of itself */
    if (fabs(v) >= 1e-3 && fabs(v) < 1e6) {
        int decimals = p - 1 - (int)floor(log10(fabs(v)));
        snprintf(buf, 40, "%.*f", decimals > 0 ? decimals : 0, v);
        if (strchr(buf, '.')) {
            char *end = buf + strlen(buf) - 1;
            while (*end == '0') *end-- = 0;
            if (*end == '.') *end = 0;
        }
        return buf;
    }
    char mant[40];
    snprintf(mant, sizeof mant, "%.*e", p - 1, v);
    char *e = strchr(mant, 'e');
    int x = atoi(e + 1);
    *e = 0;
    if (strchr(mant, '.')) {
        char *end = mant + strlen(mant) - 1;
        while (*end == '0') *end-- = 0;
        if (*end == '.') *end = 0;
    }
    snprintf(buf, 40, "%se%d", mant, x);
    return buf;
}

/* ---------------------------------------------------------------------------------------- */
/* Checks                                                                                    */


Instance *enter(fmi2Component c, const char *fn, unsigned allowed, fmi2Status *st) {
    Instance *in = find_instance(c);
    if (!in) {
        *st = fmi2Error;      /* not ours, or freed: nothing to log through */
        return NULL;
    }
    if (in->broken) {
        *st = fail(in, fmi2Error, "%s: this instance failed fatally before; free it", fn);
        return NULL;
    }
    if (!(allowed & MASK(in->mode))) {
        *st = fail(in, fmi2Error, "%s: not allowed while the instance is %s (FMI 2.0, "
                   "section 4.2.4)", fn, MODE_NAME[in->mode]);
        return NULL;
    }
    *st = fmi2OK;
    return in;
}

const TsVar *var_of(fmi2ValueReference vr) {
    for (int k = 0; k < TS_NVARS; k++)
        if (TS_VARS[k].vr == vr) return &TS_VARS[k];
    return NULL;
}

/* The outputs asked for from the mirror, when it is current and holds them all. */
int from_mirror(const Instance *in, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    if (!in->mirror || in->mirror[0] == 0.0) return 0;
    for (size_t k = 0; k < nvr; k++) {
        const TsVar *v = var_of(vr[k]);
        if (v->causality != C_OUTPUT || (size_t)vr[k] + 1 >= in->nmirror) return 0;
    }
    for (size_t k = 0; k < nvr; k++) value[k] = in->mirror[vr[k] + 1];
    return 1;
}

/* Whether an fmi2SetReal gives this variable the value it was last given (bit for bit). */
int repeats(const Instance *in, fmi2ValueReference vr, const fmi2Real *value) {
    size_t j = (size_t)(var_of(vr) - TS_VARS);
    return in->known[j] && !memcmp(&in->last[j], value, sizeof(double));
}

/* After a forwarded fmi2SetReal: its values are known when it succeeded, unknown otherwise. */
void remember(Instance *in, const fmi2ValueReference vr[], size_t nvr,
                     const fmi2Real value[], fmi2Status st) {   /* in call order: the last wins */
    for (size_t k = 0; k < nvr; k++) {
        size_t j = (size_t)(var_of(vr[k]) - TS_VARS);
        in->known[j] = st <= fmi2Warning;
        in->last[j] = value[k];
    }
}

void forget(Instance *in) { memset(in->known, 0, sizeof in->known); }

/* every value reference known and of this type; 0 or the error already logged */
int check_refs(Instance *in, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                      const void *values, int type, fmi2Status *st) {
    if (nvr > 0 && (!vr || !values)) {
        *st = fail(in, fmi2Error, "%s: vr or value is NULL for %zu variables", fn, nvr);
        return 0;
    }
    for (size_t k = 0; k < nvr; k++) {
        const TsVar *v = var_of(vr[k]);
        if (!v) {
            *st = fail(in, fmi2Error, "%s: %s has no variable with value reference %u", fn,
                       TS_MODEL_IDENTIFIER, vr[k]);
            return 0;
        }
        if (v->type != type) {
            *st = fail(in, fmi2Error, "%s: %s (value reference %u) is a %s, not a %s", fn,
                       v->name, vr[k], TYPE_NAME[v->type], TYPE_NAME[type]);
            return 0;
        }
    }
    return 1;
}

/* A fixed parameter set after initialization to the value it has: nothing to do, and fmi2OK
 * (a host may re-send every start value at every step, as the Compliance Checker run from an
 * input file does). */
int unchanged_fixed(Instance *in, const TsVar *v, int type, const void *value) {
    fmi2ValueReference vr = v->vr;
    fmi2Status st = fmi2Error;
    switch (type) {
    case T_REAL: {
        fmi2Real x = 0.0;
        st = FORWARD(in, "fmi2GetReal", inner.GetReal(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && x == *(const fmi2Real *)value;
    }
    case T_INTEGER: {
        fmi2Integer x = 0;
        st = FORWARD(in, "fmi2GetInteger", inner.GetInteger(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && x == *(const fmi2Integer *)value;
    }
    case T_BOOLEAN: {
        fmi2Boolean x = 0;
        st = FORWARD(in, "fmi2GetBoolean", inner.GetBoolean(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && !x == !*(const fmi2Boolean *)value;
    }
    default: {
        fmi2String x = NULL;
        st = FORWARD(in, "fmi2GetString", inner.GetString(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && x && !strcmp(x, *(const fmi2String *)value);
    }
    }
}

/* 1 to set, 2 to leave (an unchanged fixed parameter), 0 refused with the error logged */
int check_settable(Instance *in, const char *fn, const TsVar *v, int type,
                          const void *value, fmi2Status *st) {
    if (v->causality == C_OUTPUT) {
        *st = fail(in, fmi2Error, "%s: %s is an output: outputs cannot be set", fn, v->name);
        return 0;
    }
    if (v->causality == C_PARAMETER && v->variability == V_FIXED && in->mode != S_INSTANTIATED
        && in->mode != S_INIT) {
        if (unchanged_fixed(in, v, type, value)) return 2;
        *st = fail(in, fmi2Error, "%s: %s is a fixed parameter: after "
                   "fmi2ExitInitializationMode it can only be set to the value it has (the "
                   "instance is %s); fmi2Reset the instance to change it", fn, v->name,
                   MODE_NAME[in->mode]);
        return 0;
    }
    return 1;
}

int check_range(Instance *in, const char *fn, const TsVar *v, double x, fmi2Status *st) {
    char a[40], b[40], c[40];
    int ok = isfinite(x);
    if (ok && v->has_min) ok = v->min_open ? x > v->min : x >= v->min;
    if (ok && v->has_max) ok = x <= v->max;
    if (ok) return 1;
    const char *unit = (v->unit && strcmp(v->unit, "1")) ? v->unit : "";
    if (v->has_min || v->has_max)
        *st = fail(in, fmi2Error, "%s: %s must be in %c%s, %s%c%s%s, got %s", fn, v->name,
                   v->min_open || !v->has_min ? '(' : '[',
                   v->has_min ? bound_text(v->min, a) : "-inf",
                   v->has_max ? bound_text(v->max, b) : "inf", v->has_max ? ']' : ')',
                   *unit ? " " : "", unit, real_text(x, c));
    else
        *st = fail(in, fmi2Error, "%s: %s must be a finite number, got %s", fn, v->name,
                   real_text(x, c));
    return 0;
}

