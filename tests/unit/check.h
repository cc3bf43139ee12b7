/*
** check.h: the tiny assertion kit of the unit tests.
** ASSERT(expected, actual) for integers, ASSERT_NEAR for doubles, ASSERT_STR for strings.
*/
#ifndef CHECK_H
#define CHECK_H
#include <math.h>
#include <stdio.h>
#include <string.h>

static int check_failures, check_count;

#define ASSERT(expected, actual) do { long long e_ = (expected), a_ = (actual); check_count++; \
    if (e_ != a_) { check_failures++; fprintf(stderr, "%s:%d: expected %lld, got %lld (%s)\n", \
        __FILE__, __LINE__, e_, a_, #actual); } } while (0)
#define ASSERT_NEAR(expected, actual, tol) do { double e_ = (expected), a_ = (actual); check_count++; \
    if (!(fabs(e_ - a_) <= (tol))) { check_failures++; fprintf(stderr, "%s:%d: expected %.17g, got %.17g, tol %g (%s)\n", \
        __FILE__, __LINE__, e_, a_, (double)(tol), #actual); } } while (0)
#define ASSERT_STR(expected, actual) do { const char *e_ = (expected), *a_ = (actual); check_count++; \
    if (!a_ || strcmp(e_, a_) != 0) { check_failures++; fprintf(stderr, "%s:%d: expected \"%s\", got \"%s\" (%s)\n", \
        __FILE__, __LINE__, e_, a_ ? a_ : "(null)", #actual); } } while (0)
#define CHECK_DONE() (printf("%d checks, %d failed\n", check_count, check_failures), check_failures ? 1 : 0)
/* s contains sub; cond holds */
#define ASSERT_HAS(s, sub) do { const char *s_ = (s), *b_ = (sub); check_count++; \
    if (!s_ || !strstr(s_, b_)) { check_failures++; fprintf(stderr, "%s:%d: expected text containing \"%s\", got \"%s\"\n", \
        __FILE__, __LINE__, b_, s_ ? s_ : "(null)"); } } while (0)
#define ASSERT_TRUE(cond) ASSERT(1, !!(cond))

#endif
