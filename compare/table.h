/*
** table.h: result CSVs read fast (table.c), for spool diff, plot and golden (compare.h) and for
** the compiler's verification of the real-time step against CVODE (compiler/verify.c).
*/
#ifndef TABLE_H
#define TABLE_H

#include <stddef.h>

/* A result CSV: a header of names, one of them "time", then rows of numbers.
   Time never decreases; two (or more) rows at one instant are the values
   before and after an event, in that order. Columns are stored apart. */
typedef struct Table {
    const char *path;
    int ncol;
    char **name;                                  /* ncol names, as in the header */
    int tcol;                                     /* the index of "time" */
    long nrow;
    double **col;                                 /* col[j][i]: column j, row i (line i + 2) */
    char *err;                                    /* the message of a failed read, until printed */
} Table;

/* Read path into t. 0, or CMP_BAD_INPUT (2) after a "path:line:col: error:"
   message on stderr (unreadable, empty, no time column, a cell that is not
   a number, a ragged row, time decreasing). */
int table_read(const char *path, Table *t);
/* Both at once (a thread each); the messages in the order a, b. */
int table_read_two(const char *path_a, Table *a, const char *path_b, Table *b);
void table_free(Table *t);
int table_col(const Table *t, const char *name);  /* -1 if absent */
/* bytes of memory for a large array, in huge pages where the kernel offers
   them (fewer page faults); free() releases it. Aborts when out of memory. */
void *table_big(size_t bytes);

#endif
