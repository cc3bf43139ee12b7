/*
** test_units.c: unit words, unit expressions, dimension arithmetic and names.
** SI values are compared with a relative tolerance; names as exact text.
*/
#include "spoolc.h"
#include "check.h"

#define PI 3.14159265358979323846

/* SI value of v in unit text; NAN if it does not parse */
static double si(double v, const char *text)
{
    Unit u;
    if (!unit_parse(text, &u, NULL))
        return NAN;
    return v * u.scale + u.offset;
}

#define ASSERT_SI(expected, v, text) ASSERT_NEAR(expected, si(v, text), 1e-9 * fabs((double)(expected)))

static Dim dim(double m, double kg, double s, double a, double k)
{
    Dim d = {{0}};
    d.e[DIM_M] = m;
    d.e[DIM_KG] = kg;
    d.e[DIM_S] = s;
    d.e[DIM_A] = a;
    d.e[DIM_K] = k;
    return d;
}

/* dimension of a unit text, as a name */
static const char *name_of(const char *text)
{
    static char buf[64];
    Unit u;
    if (!unit_parse(text, &u, NULL))
        return "(parse error)";
    return dim_str(u.dim, buf, sizeof buf);
}

static const char *name_dim(Dim d)
{
    static char buf[64];
    return dim_str(d, buf, sizeof buf);
}

/* offset into text of the error, or -1 if it parsed */
static int bad_at(const char *text)
{
    Unit u;
    const char *bad = NULL;
    if (unit_parse(text, &u, &bad))
        return -1;
    return bad ? (int)(bad - text) : -2;
}

static void test_literals(void)
{
    /* the literals of the models and the issue */
    ASSERT_SI(1.7e9, 17000, "bar");
    ASSERT_SI(1.7e-3, 1.7, "L");
    ASSERT_SI(0.0067, 0.0067, "m");
    ASSERT_SI(157.07963267948966, 1500, "rpm");
    ASSERT_SI(1.3603e-3, 1.3603, "cP");
    ASSERT_SI(6.116666666666667e-5, 3.67, "L/min");
    ASSERT_SI(293.15, 20, "degC");
    ASSERT_SI(0.002, 2, "g");
    ASSERT_SI(0.001, 1, "ms");
    ASSERT_SI(101325, 1, "atm");
    ASSERT_SI(1.62e-5, 16.2, "cm3");
    ASSERT_SI(1087.6, 1087.6, "N/m");
    ASSERT_SI(0, 0, "bar");
    ASSERT_SI(273.15, 0, "degC");
}

static void test_words(void)
{
    Unit u;
    ASSERT(1, unit_lookup("1", &u));
    ASSERT(1, dim_is_one(u.dim));
    ASSERT_NEAR(1, u.scale, 0);
    ASSERT_SI(1e-3, 1, "mm");
    ASSERT_SI(1e-2, 1, "cm");
    ASSERT_SI(1e3, 1, "km");
    ASSERT_SI(1e-6, 1, "um");
    ASSERT_SI(1, 1, "kg");
    ASSERT_SI(1e-6, 1, "mg");
    ASSERT_SI(1e-6, 1, "us");
    ASSERT_SI(60, 1, "min");
    ASSERT_SI(3600, 1, "h");
    ASSERT_SI(1e-3, 1, "mA");
    ASSERT_SI(1, 1, "K");
    ASSERT_SI(1, 1, "mol");
    ASSERT_SI(1, 1, "cd");
    ASSERT_SI(1e3, 1, "kN");
    ASSERT_SI(1e3, 1, "kPa");
    ASSERT_SI(1e6, 1, "MPa");
    ASSERT_SI(2.1e11, 210, "GPa");
    ASSERT_SI(100, 1, "mbar");
    ASSERT_SI(6894.757293168361, 1, "psi");
    ASSERT_SI(1e3, 1, "kJ");
    ASSERT_SI(1e3, 1, "kW");
    ASSERT_SI(1e-3, 1, "mV");
    ASSERT_SI(50, 50, "Hz");
    ASSERT_SI(1, 1, "rad");
    ASSERT_SI(PI / 180, 1, "deg");
    ASSERT_SI(1e-6, 1, "mL");
    ASSERT_SI(1e-6, 1, "cc");
    ASSERT_SI(0.1, 1, "P");
    ASSERT_SI(1e-6, 1, "cSt");
    ASSERT_SI(1e-4, 1, "St");
    ASSERT_SI(1e-3, 1, "mPa*s");
    ASSERT_SI(1, 1, "ohm");
    ASSERT_SI(1, 1, "C");
    ASSERT_SI(373.15, 212, "degF");

    /* trailing digits are powers of the prefixed word */
    ASSERT_SI(1e-6, 1, "mm2");
    ASSERT_SI(1e-6, 1, "cm3");
    ASSERT_SI(1, 1, "m3");
    ASSERT(1, unit_lookup("s2", &u));
    ASSERT(1, dim_eq(dim(0, 0, 2, 0, 0), u.dim));
    ASSERT(1, unit_lookup("m3", &u));
    ASSERT(1, dim_eq(dim(3, 0, 0, 0, 0), u.dim));

    /* dimensions of the derived words */
    ASSERT(1, unit_lookup("rpm", &u));
    ASSERT(1, dim_eq(dim(0, 0, -1, 0, 0), u.dim));
    ASSERT(1, unit_lookup("rad", &u));
    ASSERT(1, dim_is_one(u.dim));
    ASSERT(1, unit_lookup("N", &u));
    ASSERT(1, dim_eq(dim(1, 1, -2, 0, 0), u.dim));
    ASSERT(1, unit_lookup("V", &u));
    ASSERT(1, dim_eq(dim(2, 1, -3, -1, 0), u.dim));
    ASSERT(1, unit_lookup("degC", &u));
    ASSERT(1, dim_eq(dim(0, 0, 0, 0, 1), u.dim));
    ASSERT_NEAR(273.15, u.offset, 1e-12);

    /* not units: unknown words, prefixes where they make no sense */
    ASSERT(0, unit_lookup("furlong", &u));
    ASSERT(0, unit_lookup("", &u));
    ASSERT(0, unit_lookup("2", &u));
    ASSERT(0, unit_lookup("Nm", &u));
    ASSERT(0, unit_lookup("kmin", &u));
    ASSERT(0, unit_lookup("mdegC", &u));
    ASSERT(0, unit_lookup("degC2", &u));
    ASSERT(0, unit_lookup("m0", &u));
    ASSERT(0, unit_lookup("m02", &u));
}

static void test_parse(void)
{
    Unit u;
    ASSERT(1, unit_parse("kg/m^3", &u, NULL));
    ASSERT(1, dim_eq(dim(-3, 1, 0, 0, 0), u.dim));
    ASSERT(1, unit_parse("N*m", &u, NULL));
    ASSERT(1, dim_eq(dim(2, 1, -2, 0, 0), u.dim));
    ASSERT(1, unit_parse("1/s", &u, NULL));
    ASSERT(1, dim_eq(dim(0, 0, -1, 0, 0), u.dim));
    ASSERT(1, unit_parse("W/(m2*K)", &u, NULL));
    ASSERT(1, dim_eq(dim(0, 1, -3, 0, -1), u.dim));
    ASSERT(1, unit_parse("J/(kg*K)", &u, NULL));
    ASSERT(1, dim_eq(dim(2, 0, -2, 0, -1), u.dim));
    ASSERT(1, unit_parse("N*s/m", &u, NULL));
    ASSERT(1, dim_eq(dim(0, 1, -1, 0, 0), u.dim));

    /* '/' binds left to right: J/kg/K = J/(kg*K); W/m2*K is (W/m2)*K */
    ASSERT(1, unit_parse("J/kg/K", &u, NULL));
    ASSERT(1, dim_eq(dim(2, 0, -2, 0, -1), u.dim));
    ASSERT(1, unit_parse("W/m2*K", &u, NULL));
    ASSERT(1, dim_eq(dim(0, 1, -3, 0, 1), u.dim));

    /* powers */
    ASSERT(1, unit_parse("m^-2", &u, NULL));
    ASSERT(1, dim_eq(dim(-2, 0, 0, 0, 0), u.dim));
    ASSERT(1, unit_parse("Pa^(1/2)", &u, NULL));
    ASSERT(1, dim_eq(dim(-0.5, 0.5, -1, 0, 0), u.dim));
    ASSERT(1, unit_parse("m^(-3/2)", &u, NULL));
    ASSERT(1, dim_eq(dim(-1.5, 0, 0, 0, 0), u.dim));
    ASSERT(1, unit_parse("m^0.5", &u, NULL));
    ASSERT(1, dim_eq(dim(0.5, 0, 0, 0, 0), u.dim));
    ASSERT(1, unit_parse("(m/s)^2", &u, NULL));
    ASSERT(1, dim_eq(dim(2, 0, -2, 0, 0), u.dim));
    ASSERT(1, unit_parse("cm^3", &u, NULL));
    ASSERT_NEAR(1e-6, u.scale, 1e-21);
    ASSERT(1, unit_parse(" N * s / m ", &u, NULL));   /* blanks between tokens */
    ASSERT(1, unit_parse("1", &u, NULL));
    ASSERT(1, dim_is_one(u.dim));
    ASSERT(1, unit_parse("(degC)", &u, NULL));
    ASSERT_NEAR(273.15, u.offset, 1e-12);
    ASSERT_SI(1e-3 / 60 / 1e5, 1, "L/min/bar");

    /* errors point at the offending word or character */
    ASSERT(-1, bad_at("m3/s"));
    ASSERT(0, bad_at("furlong"));
    ASSERT(2, bad_at("N/furlong*s"));
    ASSERT(5, bad_at("kg*m/xyz^2"));
    ASSERT(0, bad_at(""));
    ASSERT(2, bad_at("N/"));
    ASSERT(4, bad_at("(N*m"));
    ASSERT(3, bad_at("N*m)"));
    ASSERT(2, bad_at("m s"));                         /* juxtaposition is not a product */
    ASSERT(0, bad_at("2/s"));
    ASSERT(2, bad_at("m^"));
    ASSERT(5, bad_at("m^(1/0)"));
    ASSERT(2, bad_at("m^99"));

    /* an absolute temperature does not combine: the error is at degC */
    ASSERT(0, bad_at("degC/s"));
    ASSERT(2, bad_at("W/degC"));
    ASSERT(0, bad_at("degC^2"));
    ASSERT(3, bad_at("1/(degC)"));
    {
        const char *bad = NULL, *why = NULL, *t = "kg/quux";
        ASSERT(0, unit_parse_why(t, &u, &bad, &why));
        ASSERT(3, (int)(bad - t));
        ASSERT(1, why == NULL);                  /* a word that is no unit: the caller names it */
        t = "J/degC";
        ASSERT(0, unit_parse_why(t, &u, &bad, &why));
        ASSERT(2, (int)(bad - t));
        ASSERT_STR("an absolute temperature unit cannot be combined with others; use K", why);
    }

    /* deep nesting is refused, not recursed into */
    {
        char deep[200];
        int i;
        for (i = 0; i < 100; i++)
            deep[i] = '(';
        deep[100] = 'm';
        for (i = 101; i < 199; i++)
            deep[i] = ')';
        deep[199] = '\0';
        ASSERT(1, bad_at(deep) >= 0);
    }
}

static void test_arith(void)
{
    Unit a, b, c;
    Dim d;
    ASSERT(1, unit_parse("bar", &a, NULL));
    ASSERT(1, unit_parse("L/min", &b, NULL));
    c = unit_mul(a, b);                               /* hydraulic power */
    ASSERT(1, dim_eq(dim(2, 1, -3, 0, 0), c.dim));
    ASSERT_NEAR(1e5 * 1e-3 / 60, c.scale, 1e-12);
    c = unit_div(a, b);
    ASSERT(1, dim_eq(dim(-4, 1, -1, 0, 0), c.dim));

    /* sqrt: orifice flow coefficient m3/s per sqrt(Pa) */
    ASSERT(1, unit_parse("Pa", &a, NULL));
    c = unit_pow(a, 0.5);
    ASSERT(1, dim_eq(dim(-0.5, 0.5, -1, 0, 0), c.dim));
    ASSERT(1, dim_eq(a.dim, dim_mul(c.dim, c.dim)));
    ASSERT(1, unit_parse("mm2", &a, NULL));
    c = unit_pow(a, 0.5);
    ASSERT_NEAR(1e-3, c.scale, 1e-15);
    ASSERT(1, dim_eq(dim(1, 0, 0, 0, 0), c.dim));
    d = dim_pow(dim_pow(dim(1, 0, 0, 0, 0), 1.0 / 3), 3);
    ASSERT(1, dim_eq(dim(1, 0, 0, 0, 0), d));
    ASSERT_NEAR(1, d.e[DIM_M], 0);                    /* snapped, exactly */

    /* offsets are for literals alone; products drop them */
    ASSERT(1, unit_parse("degC", &a, NULL));
    c = unit_mul(a, unit_one());
    ASSERT_NEAR(0, c.offset, 0);

    ASSERT(1, dim_is_one(unit_one().dim));
    ASSERT(1, dim_is_one(dim_div(dim(1, 2, 3, 4, 5), dim(1, 2, 3, 4, 5))));
    ASSERT(0, dim_is_one(dim(0, 0, 0, 0, 1e-6)));
    ASSERT(0, dim_eq(dim(1, 0, 0, 0, 0), dim(1, 0, 0, 0, 1)));
    ASSERT(1, dim_eq(dim(0.5, 0, 0, 0, 0), dim(0.5 + 1e-12, 0, 0, 0, 0)));
}

static void test_names(void)
{
    char small[4];
    ASSERT_STR("1", name_of("1"));
    ASSERT_STR("1", name_of("rad"));
    ASSERT_STR("m", name_of("mm"));
    ASSERT_STR("kg", name_of("g"));
    ASSERT_STR("s", name_of("ms"));
    ASSERT_STR("A", name_of("mA"));
    ASSERT_STR("K", name_of("degC"));
    ASSERT_STR("Pa", name_of("bar"));
    ASSERT_STR("Pa", name_of("N/m2"));
    ASSERT_STR("N", name_of("kg*m/s^2"));
    ASSERT_STR("N*m", name_of("J"));                 /* torque wins over energy */
    ASSERT_STR("N*m", name_of("Pa*m3"));
    ASSERT_STR("W", name_of("N*m/s"));
    ASSERT_STR("V", name_of("W/A"));
    ASSERT_STR("ohm", name_of("V/A"));
    ASSERT_STR("m2", name_of("mm2"));
    ASSERT_STR("m3", name_of("L"));
    ASSERT_STR("m3", name_of("cm3/rad"));
    ASSERT_STR("m3/s", name_of("L/min"));
    ASSERT_STR("m/s", name_of("km/h"));
    ASSERT_STR("m/s^2", name_of("m/s2"));
    ASSERT_STR("1/s", name_of("rpm"));
    ASSERT_STR("1/s", name_of("rad/s"));
    ASSERT_STR("1/s", name_of("Hz"));
    ASSERT_STR("1/s^2", name_of("rad/s^2"));
    ASSERT_STR("Pa/s", name_of("bar/ms"));
    ASSERT_STR("Pa*s", name_of("cP"));
    ASSERT_STR("m2/s", name_of("cSt"));
    ASSERT_STR("kg/m3", name_of("g/cm3"));
    ASSERT_STR("kg*m2", name_of("kg*m^2"));
    ASSERT_STR("N/m", name_of("kg/s^2"));
    ASSERT_STR("N*s/m", name_of("kg/s"));
    ASSERT_STR("N*m*s", name_of("N*m*s/rad"));
    ASSERT_STR("N/A", name_of("N/A"));
    ASSERT_STR("m3/(s*Pa)", name_of("L/min/bar"));
    ASSERT_STR("m3/(s*Pa^0.5)", name_of("m3/s/Pa^0.5"));
    ASSERT_STR("W/K", name_of("W/K"));
    ASSERT_STR("J/K", name_of("J/K"));
    ASSERT_STR("J/(kg*K)", name_of("J/kg/K"));
    ASSERT_STR("W/(m2*K)", name_of("W/(m2*K)"));

    /* time derivatives of plain names */
    ASSERT_STR("N/s", name_of("N/s"));
    ASSERT_STR("W", name_of("N*m/s"));                /* d(torque)/dt shares W's dimension */
    ASSERT_STR("A/s", name_of("mA/ms"));
    ASSERT_STR("N/s^2", name_of("kg*m/s^4"));
    ASSERT_STR("K/s", name_of("K/s"));
    ASSERT_STR("V/s^2", name_of("V/s^2"));

    /* base-unit form for the rest */
    ASSERT_STR("kg*m^3/s", name_of("kg*m^3/s"));
    ASSERT_STR("m3/s^2", name_of("m^3/s^2"));
    ASSERT_STR("1/m", name_of("1/m"));
    ASSERT_STR("1/(m*s)", name_of("1/(m*s)"));
    ASSERT_STR("kg/(m*s^5)", name_of("Pa/s^2/s*s/s"));
    ASSERT_STR("m^0.5", name_of("m^0.5"));
    ASSERT_STR("m^1.5/s", name_of("m^1.5/s"));
    ASSERT_STR("1/m^0.5", name_of("m^-0.5"));
    ASSERT_STR("m^(1/3)", name_dim(dim(1.0 / 3, 0, 0, 0, 0)));
    ASSERT_STR("m^4", name_of("m4"));
    ASSERT_STR("A*K", name_dim(dim(0, 0, 0, 1, 1)));
    ASSERT_STR("mol/s", name_of("mol/s"));
    ASSERT_STR("m*cd", name_of("cd*m"));             /* base form orders kg m s A K mol cd */

    /* every name parses back to its own dimension */
    {
        static const char *const back[] = {"m3/(s*Pa^0.5)", "kg/(m*s^5)", "m^(1/3)", "1/m^0.5",
                                           "N*m*s", "J/(kg*K)", "N/s", "V/s^2", "m3/s^2"};
        int i;
        for (i = 0; i < (int)(sizeof back / sizeof back[0]); i++)
            ASSERT_STR(back[i], name_of(back[i]));
    }

    /* truncated into a small buffer, still terminated */
    ASSERT_STR("m3/", dim_str(dim(3, 0, -1, 0, 0), small, sizeof small));
    ASSERT_STR("kg*", dim_str(dim(3, 1, -1, 0, 0), small, sizeof small));
    ASSERT_STR("1/m", dim_str(dim(-0.5, 0, 0, 0, 0), small, sizeof small));
}

int main(void)
{
    test_literals();
    test_words();
    test_parse();
    test_arith();
    test_names();
    return CHECK_DONE();
}
