/*
** test_format10g.c: the result rows' number text (csv.c spool_format_10g) against
** snprintf("%.10g") byte for byte, on a few million doubles from a fixed-seed generator.
*/
#include "check.h"
#include "spoolrt.h"

#include <float.h>
#include <stdint.h>
#include <stdlib.h>

static long nchecked, nfallback, nwrong;

/* splitmix64: a fixed sequence, the same on every run */
static uint64_t seed = 0x5eed10f0a75ULL;
static uint64_t next_u64(void)
{
    uint64_t z = (seed += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double uniform01(void)
{
    return (double)(next_u64() >> 11) * 0x1p-53;
}

/* compare one value; returns 1 when the formatter left it to printf */
static int check(double v)
{
    char want[64], got[32];
    int len = spool_format_10g(got, v);
    nchecked++;
    if (len == 0) {
        nfallback++;
        return 1;
    }
    snprintf(want, sizeof want, "%.10g", v);
    if (len < 0 || len >= (int)sizeof got || (got[len] = '\0', strcmp(want, got) != 0)) {
        if (nwrong++ < 10)
            fprintf(stderr, "%a: printf \"%s\", spool_format_10g \"%s\"\n", v, want, len > 0 && len < 32 ? got : "?");
        return 0;
    }
    return 0;
}

/* v and -v, with k ulps either side of each */
static void check_around(double v, int k)
{
    double lo = v, hi = v;
    int i;
    check(v);
    check(-v);
    for (i = 0; i < k; i++) {
        lo = nextafter(lo, 0);
        hi = nextafter(hi, INFINITY);
        check(lo);
        check(-lo);
        check(hi);
        check(-hi);
    }
}

int main(void)
{
    static const double special[] = {
        0, -0.0, 1, -1, 0.5, -0.5, 9999999999.0, 9999999999.5, 9999999999.4, 9999999999.6, 1e10 - 1,
        1e10, 1e-5, 1e-4, 0.0001, 0.00001, 9.9999999995e-5, 9.999999999e-5, 0.00009999999999,
        DBL_MAX, -DBL_MAX, DBL_MIN, -DBL_MIN, DBL_EPSILON, 4.9406564584124654e-324, 2.2250738585072009e-308,
        1e-320, 1e308, 1e-308, 1e100, 1e-100, 123456789012.0, 0.1, 0.01, 0.07, 1.0000000005, 1.00000000049,
        2.5, 26.13, 3.14159265358979, 1234567890.5, 1234567891.5, 0.3, 1e22, 1e23, NAN, -NAN, INFINITY, -INFINITY,
    };
    enum { NBITS = 1000000, NLIN = 400000, NLOG = 600000, NTIE = 100000 };
    long i, ntie = 0, tie_fast = 0, bits_fallback, log_fallback;
    int k, j;

    for (i = 0; i < (long)(sizeof special / sizeof special[0]); i++) {
        check(special[i]);
        check(-special[i]);
    }
    /* NaN and infinity are printf's, like every value the formatter declines */
    ASSERT(0, spool_format_10g((char[32]){0}, NAN));
    ASSERT(0, spool_format_10g((char[32]){0}, INFINITY));

    /* random bit patterns: every exponent, subnormals, NaNs with payloads, both signs */
    bits_fallback = nfallback;
    for (i = 0; i < NBITS; i++) {
        uint64_t u = next_u64();
        double v;
        memcpy(&v, &u, sizeof v);
        bits_fallback += !isfinite(v);              /* printf's by design: not counted */
        check(v);
    }
    bits_fallback = nfallback - bits_fallback;
    /* uniform in [1e-6, 1e11], and log-uniform over the same span (every exponent of a result row) */
    for (i = 0; i < NLIN; i++)
        check(1e-6 + uniform01() * (1e11 - 1e-6));
    log_fallback = nfallback;
    for (i = 0; i < NLOG; i++)
        check((next_u64() & 1 ? -1 : 1) * pow(10, -6 + 17 * uniform01()));
    log_fallback = nfallback - log_fallback;

    /* powers of ten and the 10-digit values that round up to them (9.9999999995 10^k), with 20 ulps about each */
    for (k = -324; k <= 308; k++) {
        char z[40];
        snprintf(z, sizeof z, "1e%d", k);
        check_around(strtod(z, NULL), 20);
        snprintf(z, sizeof z, "9.9999999995e%d", k);
        check_around(strtod(z, NULL), 20);
        snprintf(z, sizeof z, "9.999999999e%d", k);
        check_around(strtod(z, NULL), 3);
    }

    /* exact ties in the tenth digit: v = r 2^-j = r 5^j / 10^j with r odd and r 5^(j-1) in
       [2e9, 2e10), so r 5^j has 11 digits and ends in 5 (1234567890.5, 0.12345678905, ...);
       printf rounds them half to even, the formatter must leave every one to it */
    for (i = 0; i < NTIE; i++) {
        double p5 = 1, lo, hi, r;
        j = 1 + (int)(next_u64() % 14);
        for (k = 1; k < j; k++)
            p5 *= 5;
        lo = ceil(2e9 / p5);
        hi = floor(2e10 / p5);
        r = lo + (double)(next_u64() % (uint64_t)(hi - lo));
        if (fmod(r, 2) == 0)
            r += 1;
        ntie++;
        if (!check(ldexp(r, -j)))
            tie_fast++;
        check_around(ldexp(r, -j), 2);
    }
    /* 11-digit decimal strings ending in 5, read back: the double nearest a tie */
    for (i = 0; i < NTIE; i++) {
        char z[40];
        snprintf(z, sizeof z, "%llu5e%d", (unsigned long long)(1000000000 + next_u64() % 9000000000ULL),
                 (int)(next_u64() % 600) - 310);
        check(strtod(z, NULL));
    }

    ASSERT(0, nwrong);
    ASSERT(0, tie_fast);                           /* an exact tie left to printf */
#if LDBL_MANT_DIG == 64 || LDBL_MANT_DIG == 113                /* csv.c's digits_10g: IEEE long doubles */
    /* the fast path is taken: only a 2e-6 band of fractions (|frac - 0.5| < 1e-6) falls back, expected
       about 1 in the 600 000 log-uniform values and 2 in the 1 000 000 finite bit patterns (all but
       the 1 in 2048 NaNs and infinities); 60 and 100 allow 50 times that */
    ASSERT_TRUE(log_fallback <= 60);
    ASSERT_TRUE(bits_fallback <= 100);
#endif
    printf("%ld values, %ld left to printf (%ld finite random bit patterns, %ld of the %d log-uniform values, "
           "%ld exact ties)\n", nchecked, nfallback, bits_fallback, log_fallback, NLOG, ntie);
    return CHECK_DONE();
}
