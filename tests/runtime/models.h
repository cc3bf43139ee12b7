/*
** models.h: the hand-written models of the runtime tests.
** Each file fills one SpoolModel the way the code generator is meant to.
*/
#ifndef RUNTIME_TEST_MODELS_H
#define RUNTIME_TEST_MODELS_H

#include "spool.h"

extern const SpoolModel spring_model;   /* model_spring.c: damped oscillator, when x < 0 counter */
extern const SpoolModel lag_model;      /* model_lag.c: first-order lag driven by one input */
extern const SpoolModel zoh_model;      /* model_zoh.c: lag under a sampled P controller (every 0.1 s) */
extern const SpoolModel roberts_model;  /* model_roberts.c: SUNDIALS cvRoberts_dns kinetics with two roots */
extern const SpoolModel clock_model;    /* model_clock.c: no states; a when on time and an every-block */

#endif
