/*
** units.c: dimensional analysis over the seven SI base units.
** Unit words and expressions ("bar", "L/min", "W/(m2*K)"), their SI scale, and readable names.
*/
#include "spoolc.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DIM_TOL 1e-9                              /* exponents closer than this are equal */
#define PI 3.14159265358979323846

/* ---------------------------------------------------------------- dimensions */

Dim dim_mul(Dim a, Dim b)
{
    int i;
    for (i = 0; i < NDIM; i++)
        a.e[i] += b.e[i];
    return a;
}

Dim dim_div(Dim a, Dim b)
{
    int i;
    for (i = 0; i < NDIM; i++)
        a.e[i] -= b.e[i];
    return a;
}

/* Exponents that land within DIM_TOL of an integer are snapped to it, so
   (m^(1/3))^3 is m again and not m^1.0000000000000002. */
Dim dim_pow(Dim a, double p)
{
    int i;
    for (i = 0; i < NDIM; i++) {
        double e = a.e[i] * p, r = floor(e + 0.5);
        a.e[i] = fabs(e - r) < DIM_TOL ? r : e;
    }
    return a;
}

int dim_eq(Dim a, Dim b)
{
    int i;
    for (i = 0; i < NDIM; i++)
        if (fabs(a.e[i] - b.e[i]) > DIM_TOL)
            return 0;
    return 1;
}

int dim_is_one(Dim a)
{
    int i;
    for (i = 0; i < NDIM; i++)
        if (fabs(a.e[i]) > DIM_TOL)
            return 0;
    return 1;
}

/* --------------------------------------------------------------------- units */

Unit unit_one(void)
{
    Unit u;
    memset(&u, 0, sizeof u);
    u.scale = 1;
    return u;
}

/* Products, quotients and powers are differences and rates, so any offset
   (degC) is dropped: only a unit standing alone converts an absolute value. */
Unit unit_mul(Unit a, Unit b)
{
    a.dim = dim_mul(a.dim, b.dim);
    a.scale *= b.scale;
    a.offset = 0;
    return a;
}

Unit unit_div(Unit a, Unit b)
{
    a.dim = dim_div(a.dim, b.dim);
    a.scale /= b.scale;
    a.offset = 0;
    return a;
}

Unit unit_pow(Unit a, double p)
{
    a.dim = dim_pow(a.dim, p);
    a.scale = pow(a.scale, p);
    a.offset = 0;
    return a;
}

/* ---------------------------------------------------------------- unit words */

/* SI prefixes a word may take; each table entry lists the ones it allows.
   Small prefixes divide by an exact power of ten, which rounds better than
   multiplying by an inexact 1e-3. */
static const struct {
    char c;
    double mul;                                   /* > 1: multiply */
    double div;                                   /* > 1: divide */
} unit_prefixes[] = {
    {'n', 1, 1e9}, {'u', 1, 1e6}, {'m', 1, 1e3}, {'c', 1, 1e2}, {'d', 1, 1e1},
    {'h', 1e2, 1}, {'k', 1e3, 1}, {'M', 1e6, 1}, {'G', 1e9, 1},
};

/* The unit words ("1" is handled apart). Exponents in ORDER DIM: m kg s A K mol cd.
   A word is looked up as written first, then as prefix + word, so "min" is
   minutes and "mm" is milli-metre. */
static const struct {
    const char *name;
    const char *prefixes;                         /* allowed SI prefixes */
    double scale;                                 /* SI value of one unit */
    double offset;                                /* absolute temperatures only */
    signed char e[NDIM];
} unit_words[] = {
    /* base units; the gram carries the prefixes, the kilogram is exact */
    {"m",    "numcdk", 1, 0,              { 1, 0, 0, 0, 0, 0, 0}},
    {"kg",   "",       1, 0,              { 0, 1, 0, 0, 0, 0, 0}},
    {"g",    "num",    1e-3, 0,           { 0, 1, 0, 0, 0, 0, 0}},
    {"s",    "num",    1, 0,              { 0, 0, 1, 0, 0, 0, 0}},
    {"A",    "umk",    1, 0,              { 0, 0, 0, 1, 0, 0, 0}},
    {"K",    "m",      1, 0,              { 0, 0, 0, 0, 1, 0, 0}},
    {"mol",  "umk",    1, 0,              { 0, 0, 0, 0, 0, 1, 0}},
    {"cd",   "",       1, 0,              { 0, 0, 0, 0, 0, 0, 1}},
    /* time, angle, rotation speed; radians are dimensionless */
    {"min",  "",       60, 0,             { 0, 0, 1, 0, 0, 0, 0}},
    {"h",    "",       3600, 0,           { 0, 0, 1, 0, 0, 0, 0}},
    {"rad",  "m",      1, 0,              { 0, 0, 0, 0, 0, 0, 0}},
    {"deg",  "",       PI / 180, 0,       { 0, 0, 0, 0, 0, 0, 0}},
    {"rev",  "",       2 * PI, 0,         { 0, 0, 0, 0, 0, 0, 0}},
    {"rpm",  "",       2 * PI / 60, 0,    { 0, 0,-1, 0, 0, 0, 0}},
    {"Hz",   "kM",     1, 0,              { 0, 0,-1, 0, 0, 0, 0}},
    /* absolute temperatures: value_K = value*scale + offset */
    {"degC", "",       1, 273.15,         { 0, 0, 0, 0, 1, 0, 0}},
    {"degF", "",       5.0 / 9, 273.15 - 32 * 5.0 / 9, { 0, 0, 0, 0, 1, 0, 0}},
    /* mechanics */
    {"N",    "mkM",    1, 0,              { 1, 1,-2, 0, 0, 0, 0}},
    {"Pa",   "mkhMG",  1, 0,              {-1, 1,-2, 0, 0, 0, 0}},
    {"bar",  "m",      1e5, 0,            {-1, 1,-2, 0, 0, 0, 0}},
    {"psi",  "",       6894.757293168361, 0, {-1, 1,-2, 0, 0, 0, 0}},  /* lbf/in^2 */
    {"atm",  "",       101325, 0,         {-1, 1,-2, 0, 0, 0, 0}},
    {"J",    "mkM",    1, 0,              { 2, 1,-2, 0, 0, 0, 0}},
    {"W",    "mkM",    1, 0,              { 2, 1,-3, 0, 0, 0, 0}},
    /* volume and viscosity */
    {"L",    "mcdu",   1e-3, 0,           { 3, 0, 0, 0, 0, 0, 0}},
    {"cc",   "",       1e-6, 0,           { 3, 0, 0, 0, 0, 0, 0}},
    {"P",    "c",      0.1, 0,            {-1, 1,-1, 0, 0, 0, 0}},  /* poise, dynamic */
    {"St",   "c",      1e-4, 0,           { 2, 0,-1, 0, 0, 0, 0}},  /* stokes, kinematic */
    /* electrical */
    {"V",    "umk",    1, 0,              { 2, 1,-3,-1, 0, 0, 0}},
    {"ohm",  "mkM",    1, 0,              { 2, 1,-3,-2, 0, 0, 0}},
    {"C",    "num",    1, 0,              { 0, 0, 1, 1, 0, 0, 0}},
    {"H",    "mu",     1, 0,              { 2, 1,-2,-2, 0, 0, 0}},  /* henry: solenoid inductance */
};

static int unit_word_find(const char *name, size_t len)
{
    int i;
    for (i = 0; i < (int)(sizeof unit_words / sizeof unit_words[0]); i++)
        if (strlen(unit_words[i].name) == len && memcmp(unit_words[i].name, name, len) == 0)
            return i;
    return -1;
}

static Unit unit_from_word(int w)
{
    Unit u = unit_one();
    int i;
    for (i = 0; i < NDIM; i++)
        u.dim.e[i] = unit_words[w].e[i];
    u.scale = unit_words[w].scale;
    u.offset = unit_words[w].offset;
    return u;
}

/* word -> [prefix] name [power], power a positive integer without leading
   zero: "cm3" is (cm)^3. An offset unit takes neither prefix nor power. */
static int unit_lookup_n(const char *name, size_t len, Unit *out)
{
    size_t k = len;
    int w, i, power = 1;
    Unit u;

    while (k > 0 && name[k - 1] >= '0' && name[k - 1] <= '9')
        k--;
    if (k == 0) {                                 /* only "1" is a number that is a unit */
        if (len != 1 || name[0] != '1')
            return 0;
        *out = unit_one();
        return 1;
    }
    if (k < len) {
        if (name[k] == '0' || len - k > 2)
            return 0;
        power = 0;
        for (i = (int)k; i < (int)len; i++)
            power = power * 10 + (name[i] - '0');
    }

    w = unit_word_find(name, k);
    if (w >= 0) {
        u = unit_from_word(w);
    } else {
        const char *p;
        if (k < 2 || (w = unit_word_find(name + 1, k - 1)) < 0)
            return 0;
        if (!(p = strchr(unit_words[w].prefixes, name[0])) || !*p)
            return 0;
        u = unit_from_word(w);
        for (i = 0; unit_prefixes[i].c != name[0]; i++)
            ;
        u.scale = u.scale * unit_prefixes[i].mul / unit_prefixes[i].div;
    }
    if (u.offset != 0 && (power != 1 || k < len))
        return 0;
    if (power != 1)
        u = unit_pow(u, power);
    *out = u;
    return 1;
}

int unit_lookup(const char *name, Unit *out)
{
    return unit_lookup_n(name, strlen(name), out);
}

/* ---------------------------------------------------------- unit expressions */

/* unit   -> factor {('*' | '/') factor}        left to right: J/kg/K = J/(kg*K)
   factor -> atom ['^' exp]
   atom   -> word | '1' | '(' unit ')'
   exp    -> ['-'] num | '(' ['-'] num ['/' num] ')'
   Blanks between tokens are skipped. The first error wins. */
typedef struct UnitParser {
    const char *p;                                /* next character */
    const char *bad;                              /* where the first error is */
    const char *why;                              /* its message */
    int depth;                                    /* parentheses open */
} UnitParser;

enum { UNIT_MAX_DEPTH = 32 };

static int up_fail(UnitParser *up, const char *at, const char *why)
{
    if (!up->bad) {
        up->bad = at;
        up->why = why;
    }
    return 0;
}

static void up_blank(UnitParser *up)
{
    while (*up->p == ' ' || *up->p == '\t')
        up->p++;
}

static int up_is_alnum(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

/* A non-negative number: digits with an optional fraction. */
static int up_number(UnitParser *up, double *v)
{
    const char *s = up->p;
    double x = 0, f = 0.1;
    if (*s < '0' || *s > '9')
        return up_fail(up, s, "expected a number in the exponent");
    for (; *s >= '0' && *s <= '9'; s++)
        x = x * 10 + (*s - '0');
    if (*s == '.') {
        if (s[1] < '0' || s[1] > '9')
            return up_fail(up, s, "expected digits after '.' in the exponent");
        for (s++; *s >= '0' && *s <= '9'; s++, f /= 10)
            x += (*s - '0') * f;
    }
    up->p = s;
    *v = x;
    return 1;
}

static int up_exponent(UnitParser *up, double *v)
{
    const char *start;
    double num, den = 1;
    int neg = 0, paren = 0;
    up_blank(up);
    start = up->p;
    if (*up->p == '(') {
        paren = 1;
        up->p++;
        up_blank(up);
    }
    if (*up->p == '-') {
        neg = 1;
        up->p++;
        up_blank(up);
    }
    if (!up_number(up, &num))
        return 0;
    if (paren) {
        up_blank(up);
        if (*up->p == '/') {
            const char *at;
            up->p++;
            up_blank(up);
            at = up->p;
            if (!up_number(up, &den))
                return 0;
            if (den == 0)
                return up_fail(up, at, "zero denominator in the exponent");
            up_blank(up);
        }
        if (*up->p != ')')
            return up_fail(up, up->p, "expected ')' after the exponent");
        up->p++;
    }
    *v = (neg ? -num : num) / den;
    if (fabs(*v) > 64)
        return up_fail(up, start, "exponent too large");
    return 1;
}

/* Each rule also reports, through *off, where the offset word is when its
   result is an absolute temperature (degC alone or in parentheses), so that
   an error about combining it points at the word. */
static int up_unit(UnitParser *up, Unit *out, const char **off);

static int up_atom(UnitParser *up, Unit *out, const char **off)
{
    const char *s;
    up_blank(up);
    s = up->p;
    *off = NULL;
    if (*s == '(') {
        if (++up->depth > UNIT_MAX_DEPTH)
            return up_fail(up, s, "unit nested too deeply");
        up->p++;
        if (!up_unit(up, out, off))
            return 0;
        up_blank(up);
        if (*up->p != ')')
            return up_fail(up, up->p, "expected ')' in unit");
        up->p++;
        up->depth--;
        return 1;
    }
    if (!up_is_alnum(*s))
        return up_fail(up, s, "expected a unit");
    while (up_is_alnum(*up->p))
        up->p++;
    if (!unit_lookup_n(s, (size_t)(up->p - s), out))
        return up_fail(up, s, NULL);  /* the caller names the word */
    if (out->offset != 0)
        *off = s;
    return 1;
}

static int up_factor(UnitParser *up, Unit *out, const char **off)
{
    double e;
    if (!up_atom(up, out, off))
        return 0;
    up_blank(up);
    if (*up->p != '^')
        return 1;
    up->p++;
    if (!up_exponent(up, &e))
        return 0;
    if (unit_pow_error(*out))
        return up_fail(up, *off, unit_pow_error(*out));
    *out = unit_pow(*out, e);
    return 1;
}

static int up_unit(UnitParser *up, Unit *out, const char **off)
{
    if (!up_factor(up, out, off))
        return 0;
    for (;;) {
        const char *roff;
        Unit rhs;
        char op;
        up_blank(up);
        op = *up->p;
        if (op != '*' && op != '/')
            return 1;
        up->p++;
        if (!up_factor(up, &rhs, &roff))
            return 0;
        if (unit_combine_error(*out, rhs))
            return up_fail(up, *off ? *off : roff, unit_combine_error(*out, rhs));
        *out = op == '*' ? unit_mul(*out, rhs) : unit_div(*out, rhs);
    }
}

const char *unit_pow_error(Unit a)
{
    return a.offset != 0 ? "an absolute temperature unit cannot be raised to a power; use K" : NULL;
}

const char *unit_combine_error(Unit a, Unit b)
{
    /* degC/s would silently become K/s; make the author write K */
    if (a.offset != 0 || b.offset != 0)
        return "an absolute temperature unit cannot be combined with others; use K";
    return NULL;
}

int unit_parse_why(const char *text, Unit *out, const char **bad, const char **why)
{
    UnitParser up;
    const char *off;
    Unit u;
    int ok;

    up.p = text;
    up.bad = NULL;
    up.why = NULL;
    up.depth = 0;
    ok = up_unit(&up, &u, &off);
    if (ok) {
        up_blank(&up);
        if (*up.p)
            ok = up_fail(&up, up.p, *up.p == ')' ? "unbalanced ')' in unit" : "unexpected character in unit");
    }
    if (!ok) {
        if (bad)
            *bad = up.bad;
        if (why)
            *why = up.why;
        return 0;
    }
    *out = u;
    return 1;
}

int unit_parse(const char *text, Unit *out, const char **bad)
{
    return unit_parse_why(text, out, bad, NULL);
}

/* ------------------------------------------------------------ readable names */

/* Names for dimensions that come up in transmission models, ORDER of
   preference where two share a dimension:
   - N*m, not J: torque is everywhere in a driveline, energy is rare;
     J survives in the compound names J/K and J/(kg*K).
   - N*s/m, not kg/s: linear damping is more common here than mass flow.
   - 1/s for rad/s, rpm and Hz alike (radians are dimensionless). */
static const char *const dim_names[] = {
    "1", "m", "kg", "s", "A", "K", "mol", "cd",
    "Pa", "N", "N*m", "W", "V", "ohm",
    "m2", "m3", "m3/s", "m/s", "m/s^2", "1/s", "1/s^2", "Pa/s",
    "Pa*s", "m2/s", "kg/m3", "kg*m2", "N/m", "N*s/m", "N*m*s", "N/A",
    "m3/(s*Pa)", "m3/(s*Pa^0.5)", "Pa*s/m3", "Pa*s^2/m3", "1/Pa", "1/K",
    "W/K", "J/K", "J/(kg*K)", "W/(m*K)", "W/(m2*K)",
};

/* Dimension of a name from the table; they all parse, or the table is wrong. */
static Dim dim_of_name(const char *name)
{
    Unit u;
    if (!unit_parse(name, &u, NULL))
        INTERNAL("unit name '%s' does not parse", name);
    return u.dim;
}

static const char *dim_named(Dim d)
{
    int i;
    for (i = 0; i < (int)(sizeof dim_names / sizeof dim_names[0]); i++)
        if (dim_eq(d, dim_of_name(dim_names[i])))
            return dim_names[i];
    return NULL;
}

/* Append s to buf (size n, used *len), truncating but always terminated. */
static void dim_cat(char *buf, size_t n, size_t *len, const char *s)
{
    size_t k = strlen(s);
    if (*len + 1 < n) {
        size_t room = n - 1 - *len;
        mem_copy(buf + *len, s, k < room ? k : room);
        *len += k < room ? k : room;
        buf[*len] = '\0';
    }
}

/* "^e" for |e| != 1: integers plainly, halves as decimals ("0.5", "1.5"),
   other small fractions as "(p/q)", anything else with %g. All of these
   parse back with unit_parse. */
static void dim_put_power(char *buf, size_t n, size_t *len, double e)
{
    char tmp[48];
    double r = floor(e + 0.5);
    int q;
    if (fabs(e - 1) < DIM_TOL)
        return;
    if (fabs(e - r) < DIM_TOL) {
        snprintf(tmp, sizeof tmp, "^%d", (int)r);
    } else if (fabs(2 * e - floor(2 * e + 0.5)) < DIM_TOL) {
        snprintf(tmp, sizeof tmp, "^%g", e);
    } else {
        snprintf(tmp, sizeof tmp, "^%.6g", e);
        for (q = 3; q <= 12; q++) {
            double p = floor(e * q + 0.5);
            if (fabs(e * q - p) < DIM_TOL * q) {
                snprintf(tmp, sizeof tmp, "^(%d/%d)", (int)p, q);
                break;
            }
        }
    }
    dim_cat(buf, n, len, tmp);
}

/* Base-unit form: "kg*m^3/s", "1/(m*s)", "m^0.5/kg^0.5": base units in
   the order kg, m, s, A, K, mol, cd, positive powers over negative ones. */
static void dim_base_form(Dim d, char *buf, size_t n)
{
    static const int order[NDIM] = {DIM_KG, DIM_M, DIM_S, DIM_A, DIM_K, DIM_MOL, DIM_CD};
    static const char *const base[NDIM] = {"m", "kg", "s", "A", "K", "mol", "cd"};  /* ORDER DIM */
    size_t len = 0;
    int i, nnum = 0, nden = 0, side;

    buf[0] = '\0';
    for (i = 0; i < NDIM; i++) {
        if (d.e[i] > DIM_TOL)
            nnum++;
        else if (d.e[i] < -DIM_TOL)
            nden++;
    }
    if (nnum == 0)
        dim_cat(buf, n, &len, "1");
    for (side = 0; side < 2; side++) {
        int k = 0;
        double sign = side == 0 ? 1 : -1;
        if (side == 1 && nden > 0)
            dim_cat(buf, n, &len, nden > 1 ? "/(" : "/");
        for (i = 0; i < NDIM; i++) {
            double e = sign * d.e[order[i]];
            if (e <= DIM_TOL)
                continue;
            if (k++)
                dim_cat(buf, n, &len, "*");
            dim_cat(buf, n, &len, base[order[i]]);
            dim_put_power(buf, n, &len, e);
        }
        if (side == 1 && nden > 1)
            dim_cat(buf, n, &len, ")");
    }
}

/* A named dimension if there is one; else the time derivative of a plain
   name ("Pa/s", "N*m/s", "W/s^2"), which is what der() mismatches show;
   else the base-unit form. */
const char *dim_str(Dim d, char *buf, size_t n)
{
    static const double spow[] = {1, 2};
    const char *name;
    Dim s = {{0}};
    int k;

    if (n == 0)
        return buf;
    if ((name = dim_named(d)) != NULL) {
        snprintf(buf, n, "%s", name);
        return buf;
    }
    s.e[DIM_S] = 1;
    for (k = 0; k < 2; k++) {
        name = dim_named(dim_mul(d, dim_pow(s, spow[k])));
        if (name && !strchr(name, '/') && strcmp(name, "1") != 0) {
            snprintf(buf, n, k == 0 ? "%s/s" : "%s/s^2", name);
            return buf;
        }
    }
    dim_base_form(d, buf, n);
    return buf;
}
