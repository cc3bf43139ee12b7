/*
** parse_exact.c: compare/table.c's number parser gives the double strtod gives, bit for bit,
** for the forms results are printed in (%.10g, %.17g, %e, integers, signs, nan, inf).
*/
#define _POSIX_C_SOURCE 200809L
#include "compare.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* xorshift64*: the same numbers on every run */
static uint64_t rnd(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ull;
}

int main(int argc, char **argv)
{
    enum { N = 200000, FORMS = 5 };
    static const char *const form[FORMS] = {"%.10g", "%.17g", "%.6e", "%.0f", "%.3f"};
    const char *path = argc > 1 ? argv[1] : "parse_exact.csv";
    FILE *f = fopen(path, "w");
    char (*text)[40] = malloc(sizeof *text * N);
    uint64_t s = 88172645463325252ull;
    Table t;
    long i, bad = 0;

    if (!f || !text)
        return 2;
    fputs("time,x\n", f);
    for (i = 0; i < N; i++) {
        double mant = (double)(rnd(&s) >> 11) / 9007199254740992.0;   /* [0, 1) */
        int e = (int)(rnd(&s) % 61) - 30;                            /* 1e-30 .. 1e30 */
        double x = (rnd(&s) & 1 ? -1 : 1) * mant * pow(10, e);
        snprintf(text[i], sizeof text[i], form[i % FORMS], x);
        if (i % 1000 == 7) strcpy(text[i], i % 3 ? "-0" : "1e-320");   /* signed zero, subnormal */
        if (i % 1000 == 8) strcpy(text[i], i % 3 ? "nan" : "-inf");
        fprintf(f, "%ld,%s\n", i, text[i]);
    }
    fclose(f);
    if (table_read(path, &t) != 0 || t.nrow != N) {
        printf("FAIL: %s not read back (%ld rows)\n", path, t.nrow);
        return 1;
    }
    for (i = 0; i < N; i++) {
        double want = strtod(text[i], NULL), got = t.col[1][i];
        if (memcmp(&want, &got, sizeof want) != 0 && !(isnan(want) && isnan(got))) {
            if (bad++ < 10)
                printf("FAIL: '%s' read as %.17g, strtod %.17g\n", text[i], got, want);
        }
    }
    printf("%s: %ld of %d numbers differ from strtod\n", bad ? "FAIL" : "PASS", bad, N);
    table_free(&t);
    free(text);
    remove(path);
    return bad != 0;
}
