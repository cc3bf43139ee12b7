/*
** harness.h: what the runtime tests share: a scratch directory, running spool_main with
** stderr captured, and reading a result CSV back. Implemented in harness.c.
*/
#ifndef RUNTIME_TEST_HARNESS_H
#define RUNTIME_TEST_HARNESS_H

#include "models.h"

/* A result CSV read back whole. */
typedef struct Csv {
    int ncol, nrow;
    char **name;                      /* ncol header names; name[0] is "time" */
    double *v;                        /* nrow * ncol, row-major */
} Csv;

/* The scratch directory of this test process (created on first use). */
const char *scratch(void);
/* scratch()/name, in a static buffer of a ring of 64: copy a name held across many calls */
const char *spath(const char *name);
void write_file(const char *path, const char *text);
int file_exists(const char *path);
/* files in the scratch directory whose name starts with prefix */
int count_files(const char *prefix);
void remove_scratch(void);

/* Run spool_main(m, ...) with argv split from args at blanks ("%s" fills it
   like printf). stderr goes to err (a static buffer, valid to the next call). */
int run(const SpoolModel *m, const char *fmt, ...);
extern const char *err;

int csv_read(Csv *c, const char *path);      /* 0 on success */
void csv_free(Csv *c);
int csv_col(const Csv *c, const char *name); /* column index, -1 if none */
#define CSV(c, row, col) ((c)->v[(size_t)(row) * (size_t)(c)->ncol + (size_t)(col)])

#endif
