/*
** sema_int.h: the program table shared by sema.c and flatten.c.
** A Program is every top-level declaration of the main file and its imports.
*/
#ifndef SEMA_INT_H
#define SEMA_INT_H

#include "spoolc.h"

struct Program {
    Arena *arena;
    const char *main_path;
    Node **decls;                                 /* connectors, functions, components */
    int ndecls, capdecls;
    const char **loaded;                          /* real paths of files read */
    int nloaded, caploaded;
    Node *top;                                    /* the model to build */
    const char *const *include;                   /* -I directories */
    int ninclude;
};

Node *sema_lookup(const Program *p, const char *name);

#endif
