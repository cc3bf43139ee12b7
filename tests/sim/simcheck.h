/*
** simcheck.h: shared helpers of the simulation checks: run `spool run`, read its CSV, count checks.
** Each check is a small program: argv[1] is the spool binary, argv[2] the source tree.
*/
#ifndef SIMCHECK_H
#define SIMCHECK_H

/* A result CSV read whole: a header of ncol names, nrow rows of numbers. */
typedef struct Csv {
    int ncol, nrow;
    char **name;                      /* ncol column names, "time" first */
    double *v;                        /* nrow * ncol values, row-major */
} Csv;

/* Read path; 0, or 1 after a message on stdout (missing file, bad number, ragged row). */
int csv_read(const char *path, Csv *c);
/* The column called name, or -1 (and a FAIL line naming the file's columns). */
int csv_col(const Csv *c, const char *name);
double csv_at(const Csv *c, int row, int col);
void csv_free(Csv *c);

/* Start the checks of one program: remembers argv[1] (spool) and argv[2] (source dir),
   makes a fresh temporary directory. Exits 2 on bad arguments. */
void sc_init(int argc, char **argv, const char *name);
const char *sc_spool(void);
const char *sc_srcdir(void);
const char *sc_tmpdir(void);

/* A path inside the temporary directory or the source tree (static buffers, 8 in rotation). */
const char *sc_tmp(const char *name);
const char *sc_src(const char *rel);

/* Run `spool run ARGS...` (args NULL-terminated) with standard output and standard error
   written to files in the temporary directory (stdout_name may be NULL: /dev/null).
   Prints the command. Returns the exit status, or -1 if the process did not exit normally. */
int sc_run(const char *stdout_name, const char *stderr_name, const char *const *args);

/* Whole file as a string (caller frees), or NULL. */
char *sc_slurp(const char *path);
int sc_exists(const char *path);
/* Write text to path; 0 or 1. */
int sc_write(const char *path, const char *text);
/* Names in the temporary directory that begin with prefix (stray temporaries). */
int sc_count_prefix(const char *prefix);

/* One check: prints PASS or FAIL and the message, counts it. Returns ok. */
int sc_check(int ok, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Prints "N passed, N failed"; removes the temporary directory if all passed (else keeps it
   and says where). Returns the process exit code: 0 or 1. */
int sc_finish(void);

/* Closed forms and comparisons */
double sc_relerr(double a, double b);   /* |a - b| / |b| (|a - b| when b == 0) */

#endif
