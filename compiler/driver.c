/*
** driver.c: files and processes around the pipeline: output directories,
** temporary build directories, the C compiler and the simulator of spool run.
*/
#define _POSIX_C_SOURCE 200809L
#include "spoolc.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#if defined(__linux__)
#include <sys/prctl.h>
#endif
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

/* Set by compiler/CMakeLists.txt: how a simulator is built. */
#if !defined(SPOOL_CC) || !defined(SPOOL_RUNTIME_INCLUDE) || !defined(SPOOL_RUNTIME_LIB) || \
    !defined(SPOOL_SUNDIALS_LIBS)
#error "SPOOL_CC, SPOOL_RUNTIME_INCLUDE, SPOOL_RUNTIME_LIB and SPOOL_SUNDIALS_LIBS come from compiler/CMakeLists.txt"
#endif
#ifndef SPOOL_SIM_OPT
#define SPOOL_SIM_OPT ""                          /* -fno-math-errno -march=native where the compiler takes them */
#endif
#ifndef SPOOL_SIM_FLAGS
#define SPOOL_SIM_FLAGS ""                        /* e.g. the sanitizer flags of a sanitizer build */
#endif

/* ------------------------------------------------------------- durations */

int driver_parse_duration(const char *text, double *seconds)
{
    Dim time_dim;
    const char *bad;
    char *end;
    double v;
    Unit u;

    memset(&time_dim, 0, sizeof time_dim);
    time_dim.e[DIM_S] = 1;
    v = strtod(text, &end);
    if (end == text || !isfinite(v))
        return 0;
    if (*end) {                                   /* "1ms", "1 ms": a unit of time */
        if (!unit_parse(end, &u, &bad) || u.offset != 0 || !dim_eq(u.dim, time_dim))
            return 0;
        v *= u.scale;
    }
    *seconds = v;
    return 1;
}

/* ----------------------------------------------------------- directories */

char *driver_tempdir(Arena *a)
{
    const char *base = getenv("TMPDIR");
    char *path;

    if (!base || !*base)
        base = "/tmp";
    path = arena_printf(a, "%s/spool-XXXXXX", base);
    if (!mkdtemp(path)) {
        diag_plain_error("cannot create a temporary directory in '%s': %s", base, strerror(errno));
        return NULL;
    }
    return path;
}

/* Depth-first: a directory's entries, then the directory. Symbolic links
   are removed, never followed. Keeps going after a failure. */
int driver_remove_tree(const char *path)
{
    struct stat st;
    struct dirent *e;
    DIR *d;
    int rc = 0;

    if (lstat(path, &st) != 0)
        return errno == ENOENT ? 0 : -1;
    if (!S_ISDIR(st.st_mode))
        return unlink(path) == 0 ? 0 : -1;
    if (!(d = opendir(path)))
        return -1;
    while ((e = readdir(d)) != NULL) {
        size_t n = strlen(path) + strlen(e->d_name) + 2;
        char *sub;
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        sub = xmalloc(n);
        snprintf(sub, n, "%s/%s", path, e->d_name);
        if (driver_remove_tree(sub) != 0)
            rc = -1;
        free(sub);
    }
    closedir(d);
    return rmdir(path) == 0 ? rc : -1;
}

int driver_compile(const Schedule *s, const EmitOptions *o)
{
    struct stat st;
    int created = 0;

    if (stat(o->outdir, &st) == 0) {
        if (!S_ISDIR(st.st_mode)) {
            diag_plain_error("'%s' exists and is not a directory", o->outdir);
            return 1;
        }
    } else if (mkdir(o->outdir, 0777) == 0) {
        created = 1;
    } else {
        diag_plain_error("cannot create directory '%s': %s", o->outdir, strerror(errno));
        return 1;
    }
    if (emit_model(s, o) != 0 || diag_errors()) {
        if (!diag_errors())
            diag_plain_error("cannot write the generated code to '%s'", o->outdir);
        if (created)
            rmdir(o->outdir);                     /* only succeeds if nothing was left in it */
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------- processes */

/* Start argv[0], looked up in PATH, with SIGINT and SIGQUIT at their
   defaults and, if out_fd >= 0, standard output and error sent to out_fd.
   Returns its pid, or -1 with errno set when it could not be started; a
   failed exec is told apart from a program failing by sending exec's errno
   back through a close-on-exec pipe. */
/*
** The child being waited for and the stop signal spool received, for the
** signal handler: the one piece of process state of the compiler, since a
** handler has no other way to reach them.
*/
static volatile sig_atomic_t driver_child, driver_stop;

static void driver_on_signal(int sig)
{
    driver_stop = sig;
    if (driver_child > 0)
        kill((pid_t)driver_child, sig);
}

int driver_signalled(void)
{
    return driver_stop;
}

static pid_t driver_spawn(char *const argv[], int out_fd)
{
    sigset_t block, oldmask;
    struct sigaction dfl;
    int pfd[2], err = 0;
    ssize_t n;
    pid_t pid;

    if (pipe(pfd) != 0)
        return -1;
    if (fcntl(pfd[1], F_SETFD, FD_CLOEXEC) != 0) {
        err = errno;
        goto fail;
    }
    fflush(stdout);
    fflush(stderr);
    /* no stop signal between fork and driver_child knowing the pid */
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGHUP);
    sigprocmask(SIG_BLOCK, &block, &oldmask);
    pid = fork();
    if (pid < 0) {
        err = errno;
        sigprocmask(SIG_SETMASK, &oldmask, NULL);
        goto fail;
    }
    if (pid == 0) {
        memset(&dfl, 0, sizeof dfl);
        dfl.sa_handler = SIG_DFL;
        sigemptyset(&dfl.sa_mask);
        sigaction(SIGINT, &dfl, NULL);
        sigaction(SIGQUIT, &dfl, NULL);
        sigaction(SIGTERM, &dfl, NULL);
        sigaction(SIGHUP, &dfl, NULL);
#if defined(__linux__)
        /* spool killed outright (SIGKILL) takes the child with it */
        prctl(PR_SET_PDEATHSIG, SIGTERM);
#endif
        sigprocmask(SIG_SETMASK, &oldmask, NULL);
        close(pfd[0]);
        if (out_fd >= 0 && (dup2(out_fd, STDOUT_FILENO) < 0 || dup2(out_fd, STDERR_FILENO) < 0))
            err = errno;
        else {
            execvp(argv[0], argv);
            err = errno;
        }
        if (write(pfd[1], &err, sizeof err) < 0) {
            /* nothing left to tell it with */
        }
        _exit(127);
    }
    driver_child = pid;
    sigprocmask(SIG_SETMASK, &oldmask, NULL);
    close(pfd[1]);
    do
        n = read(pfd[0], &err, sizeof err);
    while (n < 0 && errno == EINTR);
    close(pfd[0]);
    if (n == (ssize_t)sizeof err) {
        while (waitpid(pid, NULL, 0) < 0 && errno == EINTR)
            ;
        errno = err;
        return -1;
    }
    return pid;

fail:
    close(pfd[0]);
    close(pfd[1]);
    errno = err;
    return -1;
}

/* Wait for pid; its wait status, or -1 if waitpid failed. */
static int driver_wait(pid_t pid)
{
    int status;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) {
            driver_child = 0;
            return -1;
        }
    driver_child = 0;
    return status;
}

/* Copy the file at path to stderr (the C compiler's messages). */
static void driver_show_file(const char *path)
{
    char buf[4096];
    size_t n;
    FILE *f = fopen(path, "r");

    if (!f)
        return;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        fwrite(buf, 1, n, stderr);
    fclose(f);
}

/* A growable argument vector in the arena, NULL-terminated by driver_argv_end. */
typedef struct ArgVec {
    char **v;
    int n, cap;
} ArgVec;

static void argv_push(Arena *a, ArgVec *av, const char *s)
{
    av->v = arena_grow(a, av->v, &av->cap, av->n + 1, sizeof *av->v);
    av->v[av->n++] = (char *)s;
}

/* Words of a blank-separated list such as SPOOL_SUNDIALS_LIBS. The library
   paths CMake gives it are system paths, which hold no blanks; the paths
   that may (the runtime, the build directory) are single arguments. */
static void argv_push_words(Arena *a, ArgVec *av, const char *list)
{
    const char *p = list;
    for (;;) {
        size_t n;
        p += strspn(p, " \t");
        if (!*p)
            break;
        n = strcspn(p, " \t");
        argv_push(a, av, arena_strndup(a, p, n));
        p += n;
    }
}

/* The model name NAME of the NAME_spool.c the emitter wrote into the fresh
   directory dir; NULL if there is not exactly one. */
static char *driver_model_name(Arena *a, const char *dir)
{
    static const char suffix[] = "_spool.c";
    size_t ls = sizeof suffix - 1;
    struct dirent *e;
    char *name = NULL;
    int count = 0;
    DIR *d = opendir(dir);

    if (!d)
        return NULL;
    while ((e = readdir(d)) != NULL) {
        size_t n = strlen(e->d_name);
        if (n > ls && strcmp(e->d_name + n - ls, suffix) == 0) {
            name = arena_strndup(a, e->d_name, n - ls);
            count++;
        }
    }
    closedir(d);
    return count == 1 ? name : NULL;
}

/* The simulator's main, beside the emitted files. It is not called main.c so
   that a model named "main" cannot collide with it. entry: spool_main, or
   spool_rt_main for the real-time runner. */
static int driver_write_main(const char *path, const char *name, const char *entry)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        diag_plain_error("cannot write '%s': %s", path, strerror(errno));
        return 1;
    }
    fprintf(f, "#include \"spool.h\"\n"
               "extern const SpoolModel %s_model;\n"
               "int main(int argc, char **argv) { return %s(&%s_model, argc, argv); }\n",
            name, entry, name);
    if (fclose(f) != 0) {
        diag_plain_error("cannot write '%s': %s", path, strerror(errno));
        return 1;
    }
    return 0;
}

/* SPOOL_CC -std=c99 -O2 SPOOL_SIM_OPT -I DIR -I RUNTIME DIR/NAME.c DIR/NAME_spool.c
   DIR/NAME_main.c RUNTIME_LIB SUNDIALS_LIBS -lm -o DIR/NAME, its messages
   kept in DIR/cc.log and shown only when it fails. 0 ok. */
static int driver_cc(Arena *a, const char *dir, const char *name, const char *exe)
{
    ArgVec av = {NULL, 0, 0};

    argv_push(a, &av, SPOOL_CC);
    argv_push(a, &av, "-std=c99");
    argv_push(a, &av, "-O2");
    argv_push_words(a, &av, SPOOL_SIM_OPT);
    argv_push_words(a, &av, SPOOL_SIM_FLAGS);
    argv_push(a, &av, "-I");
    argv_push(a, &av, dir);
    argv_push(a, &av, "-I");
    argv_push(a, &av, SPOOL_RUNTIME_INCLUDE);
    argv_push(a, &av, arena_printf(a, "%s/%s.c", dir, name));
    argv_push(a, &av, arena_printf(a, "%s/%s_spool.c", dir, name));
    argv_push(a, &av, arena_printf(a, "%s/%s_main.c", dir, name));
    argv_push(a, &av, SPOOL_RUNTIME_LIB);
    argv_push_words(a, &av, SPOOL_SUNDIALS_LIBS);
    argv_push(a, &av, "-lm");
    argv_push(a, &av, "-o");
    argv_push(a, &av, exe);
    argv_push(a, &av, NULL);
    return driver_cc_run(a, dir, av.v);
}

/* Run the simulator exe with args; its exit status. */
static int driver_simulate(Arena *a, const char *exe, char **args, int nargs)
{
    ArgVec av = {NULL, 0, 0};
    int i, status;
    pid_t pid;

    argv_push(a, &av, exe);
    for (i = 0; i < nargs; i++)
        argv_push(a, &av, args[i]);
    argv_push(a, &av, NULL);
    pid = driver_spawn(av.v, -1);
    if (pid < 0) {
        diag_plain_error("cannot run the simulator '%s': %s", exe, strerror(errno));
        return 1;
    }
    status = driver_wait(pid);
    if (status < 0) {
        diag_plain_error("cannot wait for the simulator: %s", strerror(errno));
        return 1;
    }
    if (WIFEXITED(status))
        return WEXITSTATUS(status);
    if (WTERMSIG(status) != SIGINT && WTERMSIG(status) != driver_stop)
        diag_plain_error("the simulator was killed by signal %d (%s)", WTERMSIG(status),
                         strsignal(WTERMSIG(status)));
    return 128 + WTERMSIG(status);
}

/* Emit s into the directory dir and build a simulator there (with rt, the
   real-time runner NAME_rt); its path in *exe. 0 ok, 1 after an error. */
static int driver_build(Arena *a, const Schedule *s, const EmitOptions *base, const char *dir, int rt, char **exe)
{
    EmitOptions eo = *base;
    char *name;

    eo.outdir = dir;
    if (emit_model(s, &eo) != 0 || diag_errors()) {
        if (!diag_errors())
            diag_plain_error("cannot write the generated code to '%s'", dir);
        return 1;
    }
    if (!(name = driver_model_name(a, dir))) {
        diag_plain_error("internal error: no single NAME_spool.c in '%s' after emitting", dir);
        return 1;
    }
    *exe = arena_printf(a, rt ? "%s/%s_rt" : "%s/%s", dir, name);
    if (driver_write_main(arena_printf(a, "%s/%s_main.c", dir, name), name, rt ? "spool_rt_main" : "spool_main") != 0 ||
        driver_cc(a, dir, name, *exe) != 0)
        return 1;
    return 0;
}

/* While children run, SIGINT, SIGTERM and SIGHUP are passed on to them
   (driver_on_signal) and spool outlives them to remove the temporary
   directory; it then exits with 128 + the signal (main.c). */
typedef struct Interrupts {
    struct sigaction old_int, old_quit, old_term, old_hup;
} Interrupts;

static void interrupts_to_children(Interrupts *saved)
{
    struct sigaction ign, fwd;
    memset(&ign, 0, sizeof ign);
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    memset(&fwd, 0, sizeof fwd);
    fwd.sa_handler = driver_on_signal;
    sigfillset(&fwd.sa_mask);
    sigaction(SIGQUIT, &ign, &saved->old_quit);
    sigaction(SIGINT, &fwd, &saved->old_int);
    sigaction(SIGTERM, &fwd, &saved->old_term);
    sigaction(SIGHUP, &fwd, &saved->old_hup);
    if (saved->old_hup.sa_handler == SIG_IGN)     /* under nohup */
        sigaction(SIGHUP, &ign, NULL);
}

static void interrupts_restore(const Interrupts *saved)
{
    sigaction(SIGINT, &saved->old_int, NULL);
    sigaction(SIGQUIT, &saved->old_quit, NULL);
    sigaction(SIGTERM, &saved->old_term, NULL);
    sigaction(SIGHUP, &saved->old_hup, NULL);
}

/* argv run as the C compiler (stop signals passed on to it), its messages in
   DIR/cc.log and shown only when it fails. 0 ok. */
int driver_cc_run(Arena *a, const char *dir, char **argv)
{
    const char *log = arena_printf(a, "%s/cc.log", dir);
    Interrupts saved;
    int fd, status;
    pid_t pid;

    fd = open(log, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) {
        diag_plain_error("cannot write '%s': %s", log, strerror(errno));
        return 1;
    }
    interrupts_to_children(&saved);
    pid = driver_spawn(argv, fd);
    close(fd);
    if (pid < 0) {
        interrupts_restore(&saved);
        diag_plain_error("cannot run the C compiler '%s': %s", SPOOL_CC, strerror(errno));
        return 1;
    }
    status = driver_wait(pid);
    interrupts_restore(&saved);
    if (status >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0)
        return 0;
    if (status >= 0 && WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) {
        diag_plain_error("interrupted");
        return 1;
    }
    diag_plain_error("the C compiler failed on generated code (this is a bug in spool): %s %s",
                     SPOOL_CC, status < 0 ? "could not be waited for"
                               : WIFSIGNALED(status) ? "was killed by a signal" : "exited with an error");
    driver_show_file(log);
    return 1;
}

/* Outputs of the run (--output, --jacobians) that are one of the files the
   compiler read (the model, its imports, table CSVs): refused before
   anything is built or written. Files compared by device and inode. */
static int driver_check_outputs(char **args, int nargs)
{
    int i, k;
    for (i = 0; i + 1 < nargs; i++) {
        struct stat so, sf;
        if (strcmp(args[i], "--output") != 0 && strcmp(args[i], "--jacobians") != 0)
            continue;
        if (stat(args[i + 1], &so) != 0)
            continue;                             /* a new file is none of them */
        for (k = 0; k < diag_nfiles(); k++) {
            const char *f = diag_file(k)->path;
            if (f && stat(f, &sf) == 0 && sf.st_dev == so.st_dev && sf.st_ino == so.st_ino) {
                diag_plain_error("%s %s is '%s', which the model was read from; nothing is written", args[i],
                                 args[i + 1], f);
                return 1;
            }
        }
    }
    return 0;
}

static void driver_clean(const char *dir)
{
    if (driver_remove_tree(dir) != 0)
        fprintf(stderr, "spool: warning: cannot remove temporary directory '%s'\n", dir);
}

int driver_build_and_run(const Schedule *s, const EmitOptions *eo, char **args, int nargs)
{
    Arena *a = arena_new();
    Interrupts saved;
    char *dir, *exe;
    int rc = 1;

    if (driver_check_outputs(args, nargs) != 0) {
        arena_free(a);
        return 1;
    }
    interrupts_to_children(&saved);
    if ((dir = driver_tempdir(a)) != NULL) {
        if (driver_build(a, s, eo, dir, 0, &exe) == 0 && !driver_stop)
            rc = driver_simulate(a, exe, args, nargs);
        driver_clean(dir);
    }
    interrupts_restore(&saved);
    arena_free(a);
    if (driver_stop) {
        fprintf(stderr, "spool: stopped by %s: the simulator was stopped with it, its temporary files and the "
                        "build directory are removed, the previous output (if any) is kept\n",
                strsignal(driver_stop));
        rc = 128 + driver_stop;
    }
    return rc;
}

/* spool rt: the runner built and run as run's simulator is, or built into outdir
   with its packet layout NAME_rt.h (the runner's --header writes it) */
int driver_rt(const Schedule *s, const EmitOptions *eo, const char *outdir, char **args, int nargs)
{
    Arena *a = arena_new();
    Interrupts saved;
    char *dir, *exe;
    int rc = 1;

    interrupts_to_children(&saved);
    if (outdir) {
        EmitOptions co = *eo;
        co.outdir = outdir;
        if (driver_compile(s, &co) == 0 && driver_build(a, s, eo, outdir, 1, &exe) == 0 && !driver_stop) {
            char *hargs[2];
            hargs[0] = (char *)"--header";
            hargs[1] = arena_printf(a, "%s.h", exe);   /* DIR/NAME_rt.h */
            rc = driver_simulate(a, exe, hargs, 2);
            if (rc == 0)
                printf("spool rt: built %s; the packet layout is in %s\n", exe, hargs[1]);
        }
    } else if ((dir = driver_tempdir(a)) != NULL) {
        if (driver_build(a, s, eo, dir, 1, &exe) == 0 && !driver_stop)
            rc = driver_simulate(a, exe, args, nargs);
        driver_clean(dir);
    }
    interrupts_restore(&saved);
    arena_free(a);
    if (driver_stop)
        rc = 128 + driver_stop;                   /* the runner printed its statistics */
    return rc;
}

/* ------------------------------------------------------------- stiffness */

enum { REFERENCE_SAMPLES = 50 };                  /* Jacobians at t = 0, horizon/50, ..., horizon */

const char *driver_seconds(Arena *a, double x)
{
    const char *z = NULL;
    int prec;
    for (prec = 15; prec <= 17; prec++) {
        z = arena_printf(a, "%.*g", prec, x);
        if (strtod(z, NULL) == x)
            break;
    }
    return z;
}

/*
** The reference run is the offline CVODE solution at tight tolerance
** (rtol 1e-8, the model's atol), so the operating points are those of the
** true trajectory; the output CSV is thrown away with the directory, the
** Jacobian file is analysed before that.
*/
static int has_reduced(const StiffResult *r)
{
    int i;
    for (i = 0; i < r->n; i++)
        if (r->st[i].group == GROUP_REDUCED)
            return 1;
    return 0;
}

int driver_stiffness(Arena *a, const Schedule *s, const char *model_path, double step, double horizon,
                     const char *input_csv, StiffResult *out)
{
    Interrupts saved;
    ArgVec av = {NULL, 0, 0};
    EmitOptions eo;
    char *dir, *exe, *jac;
    int rc = 1, status, jac_arg;

    memset(out, 0, sizeof *out);
    if (!(horizon > 0) || !isfinite(horizon)) {
        diag_plain_error("the reference run of '%s' needs a positive horizon, not %g s", model_path, horizon);
        return 1;
    }
    interrupts_to_children(&saved);
    if (!(dir = driver_tempdir(a)))
        goto done;
    jac = arena_printf(a, "%s/jacobians.txt", dir);
    memset(&eo, 0, sizeof eo);
    eo.step = step;
    if (driver_build(a, s, &eo, dir, 0, &exe) != 0)
        goto clean;
    argv_push(a, &av, "--solver");
    argv_push(a, &av, "cvode");
    argv_push(a, &av, "--rtol");
    argv_push(a, &av, "1e-8");
    argv_push(a, &av, "--t0");
    argv_push(a, &av, "0");
    argv_push(a, &av, "--stop");
    argv_push(a, &av, driver_seconds(a, horizon));
    argv_push(a, &av, "--sample");
    argv_push(a, &av, driver_seconds(a, horizon / REFERENCE_SAMPLES));
    argv_push(a, &av, "--output");
    argv_push(a, &av, arena_printf(a, "%s/reference.csv", dir));
    argv_push(a, &av, "--jacobians");
    jac_arg = av.n;
    argv_push(a, &av, jac);
    argv_push(a, &av, "--no-progress");
    argv_push(a, &av, "--no-partial");          /* the directory is removed: no rows to point to */
    if (input_csv) {
        argv_push(a, &av, "--input");
        argv_push(a, &av, input_csv);
    }
    status = driver_simulate(a, exe, av.v, av.n);
    if (status == 128 + SIGINT || driver_stop) {
        diag_plain_error("interrupted");
        goto clean;
    }
    if (status != 0) {
        diag_plain_error("the reference run of '%s' under CVODE failed (exit status %d)", model_path, status);
        goto clean;
    }
    rc = stiff_analyse(a, s, jac, step, out);
    if (rc == 0 && has_reduced(out)) {
        /* the reduced states over every CVODE step of the same run (a fold
           lies between two samples): again with --jacobians-steps */
        const char *steps = arena_printf(a, "%s/jacobians_steps.txt", dir);
        av.v[jac_arg] = (char *)steps;
        argv_push(a, &av, "--jacobians-steps");
        status = driver_simulate(a, exe, av.v, av.n);
        if (status == 128 + SIGINT || driver_stop) {
            diag_plain_error("interrupted");
            rc = 1;
            goto clean;
        }
        if (status != 0) {
            diag_plain_error("the reference run of '%s' under CVODE (every step, for the reduced states) failed "
                             "(exit status %d)", model_path, status);
            rc = 1;
            goto clean;
        }
        rc = stiff_fold_check(a, s, steps, out);
    }
clean:
    driver_clean(dir);
done:
    interrupts_restore(&saved);
    return rc;
}

/* ------------------------------------------------------------- verification */

enum { VERIFY_ROWS = 1000 };                      /* instants compared, at most (about) */

static void verify_args(Arena *a, ArgVec *av, const char *solver, const VerifyResult *r, const char *out,
                        const char *input_csv)
{
    const char *fixed[] = {"--solver", solver, "--t0", "0", "--all", "--no-progress", "--no-partial", "--output", out};
    size_t i;
    for (i = 0; i < sizeof fixed / sizeof fixed[0]; i++)
        argv_push(a, av, fixed[i]);
    argv_push(a, av, "--stop");
    argv_push(a, av, driver_seconds(a, r->stop));
    argv_push(a, av, "--sample");
    argv_push(a, av, driver_seconds(a, r->sample));
    if (strcmp(solver, "cvode") == 0) {
        argv_push(a, av, "--rtol");
        argv_push(a, av, "1e-8");
    }
    if (input_csv) {
        argv_push(a, av, "--input");
        argv_push(a, av, input_csv);
    }
}

/*
** The verification's two runs on the same grid, a multiple of the step:
** the model under CVODE at the reference run's tolerance into dir/reference.csv,
** then NAME_step into dir/step.csv (verify.c compares them). The step's run
** may fail (a NaN, a diverging state): that is a finding, not an error of
** spool's (out->failed).
*/
int driver_verify_runs(Arena *a, const Schedule *s, const EmitOptions *eo, const char *model_path, const char *dir,
                       double horizon, const char *input_csv, VerifyResult *out)
{
    Interrupts saved;
    ArgVec ref = {NULL, 0, 0}, run = {NULL, 0, 0};
    char *exe;
    double nsteps = floor(horizon / eo->step + 1e-9), every;
    int rc = 1, status;

    if (nsteps < 1) {
        diag_plain_error("the verification of '%s' needs a horizon of at least one step (%g s), not %g s", model_path,
                         eo->step, horizon);
        return 1;
    }
    every = ceil(nsteps / VERIFY_ROWS);
    out->stop = nsteps * eo->step;
    out->sample = every * eo->step;
    out->failed = 0;
    interrupts_to_children(&saved);
    if (driver_build(a, s, eo, dir, 0, &exe) != 0)
        goto done;
    verify_args(a, &ref, "cvode", out, arena_printf(a, "%s/reference.csv", dir), input_csv);
    status = driver_simulate(a, exe, ref.v, ref.n);
    if (status == 0) {
        verify_args(a, &run, "rt", out, arena_printf(a, "%s/step.csv", dir), input_csv);
        out->failed = driver_simulate(a, exe, run.v, run.n) != 0;
        rc = 0;
    } else if (status == 128 + SIGINT || driver_stop)
        diag_plain_error("interrupted");
    else
        diag_plain_error("the verification's CVODE run of '%s' failed (exit status %d)", model_path, status);
done:
    interrupts_restore(&saved);
    return rc;
}
