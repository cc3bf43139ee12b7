/*
** rt.c: the real-time runner behind `spool rt` (spool_rt_main): the model's NAME_step on a periodic
** loop of the monotonic clock (clock_nanosleep, TIMER_ABSTIME), SCHED_FIFO and mlockall where the
** system permits them, inputs and outputs as UDP packets (the layout rt_write_header documents in
** NAME_rt.h), and at the end the task execution time (TET) statistics and the overruns.
** It needs only spool.h, POSIX and libm, so it builds on a bench target without the rest of libspoolrt.
*/
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "spool.h"

#if defined(__SANITIZE_ADDRESS__)
#define RT_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RT_SANITIZED 1
#endif
#endif
#ifndef RT_SANITIZED
#define RT_SANITIZED 0
#endif

/* The packet layout (NAME_rt.h says the same to a client): little-endian, no padding. */
enum {
    RT_IN_HEAD = 16,                  /* "SPI1", u32 seq, f64 time; then n_u doubles */
    RT_OUT_HEAD = 24,                 /* "SPO1", u32 period, f64 time, i32 status, u32 input seq; then n_y doubles */
    RT_MAX_REPORTS = 10,              /* failed steps reported in full; later ones only counted */
    RT_HIST_FINE = 1 << 20,           /* TET histogram: 1 ns bins below 1.048576 ms ... */
    RT_HIST_COARSE = 1 << 20          /* ... then 1 us bins up to about 1.05 s; beyond, the last bin */
};
#define RT_NO_INPUT 0xFFFFFFFFu       /* the input seq of an output packet before any input arrived */

/*
** The stop signal, for the handler: the runner's one piece of process state (a handler reaches
** nothing else). The loop reads it every period.
*/
static volatile sig_atomic_t rt_stop_signal;

static void rt_on_signal(int sig)
{
    rt_stop_signal = sig;
}

/* ---------------------------------------------------------------- options */

typedef struct RtOptions {
    double stop;                      /* seconds of model time; < 0: until SIGINT or SIGTERM */
    const char *port;                 /* [HOST:]PORT the inputs arrive on */
    const char *peer;                 /* HOST:PORT the outputs go to, or NULL: the last input's sender */
    int wait_input;                   /* start the clock on the first input packet, initialised from it */
    int realtime;                     /* try SCHED_FIFO and mlockall */
    int priority;                     /* SCHED_FIFO priority */
    int stop_on_fail;                 /* end the run at the first failed step */
    int invalid_fail;                 /* --on-invalid fail: a step outside its valid region (status 2) fails */
    const char *header;               /* --header FILE: write NAME_rt.h and exit */
    const char **set_names;
    double *set_values;
    int nset;
} RtOptions;

/* seconds, or a number with the unit s, ms, us (as the spool command prints them: plain seconds) */
static int rt_parse_time(const char *z, double *v)
{
    char *end;
    double x = strtod(z, &end), scale = 1;
    if (end == z)
        return 0;
    if (strcmp(end, "ms") == 0)
        scale = 1e-3;
    else if (strcmp(end, "us") == 0)
        scale = 1e-6;
    else if (*end && strcmp(end, "s") != 0)
        return 0;
    *v = x * scale;
    return isfinite(*v) && *v >= 0;
}

static const char rt_usage[] =
    "usage: NAME_rt [--stop T] [--port [HOST:]PORT] [--peer HOST:PORT] [--wait-input]\n"
    "               [--set NAME=VALUE]... [--no-realtime] [--priority N] [--stop-on-fail]\n"
    "               [--on-invalid fail|warn] [--header FILE]\n"
    "  --stop T          stop after T s of model time (default: run until SIGINT or SIGTERM)\n"
    "  --port [HOST:]P   receive input packets on UDP port P (default 127.0.0.1:0, any free port)\n"
    "  --peer HOST:P     send output packets there (default: to the sender of the last input packet)\n"
    "  --wait-input      initialise from the first input packet and start the clock then\n"
    "  --set NAME=VALUE  override a parameter (SI units; repeatable, also -p)\n"
    "  --no-realtime     do not try SCHED_FIFO and mlockall\n"
    "  --priority N      SCHED_FIFO priority (default 80)\n"
    "  --stop-on-fail    end the run at the first step that reports a failure\n"
    "  --on-invalid fail|warn  a step outside the region where it is valid (status 2): a failure\n"
    "                    (counted in failed_steps, exit 1, the end with --stop-on-fail) or, by\n"
    "                    default, a warning (counted in invalid_steps)\n"
    "  --header FILE     write the packet layout as NAME_rt.h to FILE and exit\n";

/* 0, 1 after an error message, 2 after --help */
static int rt_parse_args(RtOptions *o, int argc, char **argv)
{
    int i;
    memset(o, 0, sizeof *o);
    o->stop = -1;
    o->port = "127.0.0.1:0";
    o->realtime = 1;
    o->priority = 80;
    o->set_names = calloc((size_t)argc + 1, sizeof *o->set_names);
    o->set_values = calloc((size_t)argc + 1, sizeof *o->set_values);
    if (!o->set_names || !o->set_values) {
        fprintf(stderr, "spool rt: error: out of memory\n");
        return 1;
    }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = strcmp(a, "--stop") == 0 || strcmp(a, "--port") == 0 || strcmp(a, "--peer") == 0 ||
                    strcmp(a, "--set") == 0 || strcmp(a, "-p") == 0 || strcmp(a, "--priority") == 0 ||
                    strcmp(a, "--header") == 0 || strcmp(a, "--on-invalid") == 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            fputs(rt_usage, stdout);
            return 2;
        }
        if (takes && !v) {
            fprintf(stderr, "spool rt: error: option '%s' needs a value\n", a);
            return 1;
        }
        if (strcmp(a, "--stop") == 0) {
            if (!rt_parse_time(v, &o->stop)) {
                fprintf(stderr, "spool rt: error: --stop: '%s' is not a time\n", v);
                return 1;
            }
        } else if (strcmp(a, "--port") == 0) {
            o->port = v;
        } else if (strcmp(a, "--peer") == 0) {
            o->peer = v;
        } else if (strcmp(a, "--header") == 0) {
            o->header = v;
        } else if (strcmp(a, "--priority") == 0) {
            char *end;
            long n = strtol(v, &end, 10);
            if (*end || n < 1 || n > 99) {
                fprintf(stderr, "spool rt: error: --priority: '%s' is not a priority from 1 to 99\n", v);
                return 1;
            }
            o->priority = (int)n;
        } else if (strcmp(a, "--set") == 0 || strcmp(a, "-p") == 0) {
            const char *eq = strchr(v, '=');
            char *end;
            if (!eq || eq == v || (o->set_values[o->nset] = strtod(eq + 1, &end), end == eq + 1 || *end)) {
                fprintf(stderr, "spool rt: error: --set: '%s' is not NAME=VALUE with a number as value\n", v);
                return 1;
            }
            o->set_names[o->nset++] = v;
        } else if (strcmp(a, "--wait-input") == 0) {
            o->wait_input = 1;
        } else if (strcmp(a, "--no-realtime") == 0) {
            o->realtime = 0;
        } else if (strcmp(a, "--stop-on-fail") == 0) {
            o->stop_on_fail = 1;
        } else if (strcmp(a, "--on-invalid") == 0) {
            if (strcmp(v, "fail") != 0 && strcmp(v, "warn") != 0) {
                fprintf(stderr, "spool rt: error: --on-invalid: '%s' is not fail or warn\n", v);
                return 1;
            }
            o->invalid_fail = strcmp(v, "fail") == 0;
        } else {
            fprintf(stderr, "spool rt: error: unknown option '%s'\n%s", a, rt_usage);
            return 1;
        }
        if (takes)
            i++;
    }
    return 0;
}

/* ------------------------------------------------------------- the model */

/*
** The model's vectors, and the only functions that call into the model: rt_model_setup (defaults,
** --set, derive, bounds), rt_model_init and rt_model_period. When the generated contract changes
** (derived values, work area, a step status), these three are what changes.
*/
typedef struct RtModel {
    const SpoolModel *m;
    double *x, *d, *u, *p, *y;
} RtModel;

static double *rt_vec(int n)
{
    return calloc((size_t)(n > 0 ? n : 1), sizeof(double));
}

static int rt_model_setup(RtModel *r, const SpoolModel *m, const RtOptions *o)
{
    int i, j;
    r->m = m;
    r->x = rt_vec(m->n_x);
    r->d = rt_vec(m->n_d);
    r->u = rt_vec(m->n_u);
    r->p = rt_vec(m->n_p);
    r->y = rt_vec(m->n_y);
    if (!r->x || !r->d || !r->u || !r->p || !r->y) {
        fprintf(stderr, "spool rt: error: out of memory\n");
        return 1;
    }
    if (!m->rt_step || !m->init || !m->eval_outputs) {
        fprintf(stderr, "spool rt: error: model '%s' has no step function (compile it with --step)\n", m->name);
        return 1;
    }
    if (m->defaults)
        m->defaults(r->p);
    for (i = 0; i < o->nset; i++) {
        size_t n = (size_t)(strchr(o->set_names[i], '=') - o->set_names[i]);
        for (j = 0; j < m->n_p - m->n_derived; j++)   /* the tunable ones: derive() computes the rest */
            if (strncmp(m->params[j].name, o->set_names[i], n) == 0 && m->params[j].name[n] == '\0')
                break;
        if (j == m->n_p - m->n_derived) {
            fprintf(stderr, "spool rt: error: --set: model '%s' has no tunable parameter '%.*s'\n", m->name, (int)n,
                    o->set_names[i]);
            return 1;
        }
        r->p[j] = o->set_values[i];
    }
    if (m->derive)
        m->derive(r->p);
    for (j = 0; j < m->n_p; j++) {
        if (m->p_lo && m->p_hi && (r->p[j] < m->p_lo[j] || r->p[j] > m->p_hi[j])) {
            fprintf(stderr, "spool rt: error: parameter '%s' = %.10g %s is outside its bounds [%.10g, %.10g]\n",
                    m->params[j].name, r->p[j], m->params[j].unit, m->p_lo[j], m->p_hi[j]);
            return 1;
        }
        for (i = 0; i < o->nset; i++) {
            size_t n = (size_t)(strchr(o->set_names[i], '=') - o->set_names[i]);
            if (strncmp(m->params[j].name, o->set_names[i], n) == 0 && m->params[j].name[n] == '\0' &&
                r->p[j] != o->set_values[i]) {
                fprintf(stderr, "spool rt: error: --set: '%s' is derived from other parameters; set those\n",
                        m->params[j].name);
                return 1;
            }
        }
    }
    return 0;
}

/* start values at t0 from the inputs in r->u; 0, or 1 after an error message */
static int rt_model_init(RtModel *r, double t0)
{
    const SpoolModel *m = r->m;
    m->init(t0, r->u, r->p, r->x, r->d);
    if (m->init_check && m->n_ieq > 0) {
        double *res = rt_vec(2 * m->n_ieq);
        int k = res ? m->init_check(t0, r->u, r->p, r->x, r->d, res) : -1;
        free(res);
        if (k != 0) {
            fprintf(stderr, "spool rt: error: the initial equations did not converge (spool run says more)\n");
            return 1;
        }
    }
    return 0;
}

/* The outputs at t into r->y, after the event iteration at t. Returns 0, -1 when the event iteration
   did not settle, 1 when it left a discrete variable not finite or an output is not finite. */
static int rt_model_outputs(RtModel *r, double t)
{
    const SpoolModel *m = r->m;
    int i, status = 0;
    const int ev = m->event ? m->event(t, r->x, r->d, r->u, r->p) : 0;
    if (ev < 0)
        status = -1;
    else if (ev & 2)                              /* bit 1: a discrete variable not finite after the instant */
        status = 1;
    m->eval_outputs(t, r->x, r->d, r->u, r->p, r->y, NULL);
    for (i = 0; i < m->n_y && status == 0; i++)
        if (!isfinite(r->y[i]))
            status = 1;
    return status;
}

/* The step from t to t + h; its status, 0 ok: NAME_step's own (bit 0 when a state after the step
   or an input is not finite, the caller names which; bit 1 when the step left the region where
   it is valid, numerics.md §8-9). */
static int rt_model_step(RtModel *r, double t)
{
    return r->m->rt_step(t, r->x, r->d, r->u, r->p);
}

/* ---------------------------------------------------------------- packets */

static void put_u32(unsigned char *b, uint32_t v)
{
    b[0] = (unsigned char)v;
    b[1] = (unsigned char)(v >> 8);
    b[2] = (unsigned char)(v >> 16);
    b[3] = (unsigned char)(v >> 24);
}

static uint32_t get_u32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static void put_f64(unsigned char *b, double x)
{
    uint64_t v;
    memcpy(&v, &x, sizeof v);
    put_u32(b, (uint32_t)v);
    put_u32(b + 4, (uint32_t)(v >> 32));
}

static double get_f64(const unsigned char *b)
{
    uint64_t v = (uint64_t)get_u32(b) | (uint64_t)get_u32(b + 4) << 32;
    double x;
    memcpy(&x, &v, sizeof x);
    return x;
}

/* "HOST:PORT" or "PORT" into an IPv4 address; 0, or 1 after an error message */
static int rt_address(const char *text, const char *what, struct sockaddr_in *sa)
{
    const char *colon = strrchr(text, ':');
    char host[256];
    const char *port = colon ? colon + 1 : text;
    struct addrinfo hints, *res = NULL;
    int rc;
    if (colon && (size_t)(colon - text) >= sizeof host) {
        fprintf(stderr, "spool rt: error: %s '%s': host name too long\n", what, text);
        return 1;
    }
    if (colon) {
        memcpy(host, text, (size_t)(colon - text));
        host[colon - text] = '\0';
    } else {
        strcpy(host, "127.0.0.1");
    }
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    hints.ai_flags = AI_NUMERICSERV;
    if ((rc = getaddrinfo(host, port, &hints, &res)) != 0 || !res) {
        fprintf(stderr, "spool rt: error: %s '%s': %s\n", what, text, rc ? gai_strerror(rc) : "no address");
        return 1;
    }
    memcpy(sa, res->ai_addr, sizeof *sa);
    freeaddrinfo(res);
    return 0;
}

typedef struct RtIo {
    int fd;
    struct sockaddr_in peer;
    int have_peer, fixed_peer;
    unsigned char *in, *out;          /* one packet each; in has room for one byte more */
    size_t in_size, out_size;
    uint32_t seq;                     /* last applied input seq */
    int have_input;
    int pending;                      /* the first packet came before period 0 (--wait-input) */
    long applied, held, stale, malformed, send_failed;
} RtIo;

static int rt_io_open(RtIo *io, const SpoolModel *m, const RtOptions *o)
{
    struct sockaddr_in sa;
    socklen_t len = sizeof sa;
    memset(io, 0, sizeof *io);
    io->fd = -1;
    io->in_size = RT_IN_HEAD + 8 * (size_t)m->n_u;
    io->out_size = RT_OUT_HEAD + 8 * (size_t)m->n_y;
    io->in = calloc(io->in_size + 1, 1);
    io->out = calloc(io->out_size, 1);
    if (!io->in || !io->out) {
        fprintf(stderr, "spool rt: error: out of memory\n");
        return 1;
    }
    if (rt_address(o->port, "--port", &sa) != 0)
        return 1;
    if (o->peer) {
        if (rt_address(o->peer, "--peer", &io->peer) != 0)
            return 1;
        io->have_peer = io->fixed_peer = 1;
    }
    io->fd = socket(AF_INET, SOCK_DGRAM, 0);   /* closed by spool_rt_main */
    if (io->fd < 0 || bind(io->fd, (struct sockaddr *)&sa, sizeof sa) != 0 ||
        getsockname(io->fd, (struct sockaddr *)&sa, &len) != 0) {
        fprintf(stderr, "spool rt: error: cannot open UDP port %s: %s\n", o->port, strerror(errno));
        return 1;
    }
    fprintf(stderr, "spool rt: listening on udp port %u (inputs: %zu-byte packets; outputs: %zu-byte packets)\n",
            (unsigned)ntohs(sa.sin_port), io->in_size, io->out_size);
    return 0;
}

/* Take every queued packet; apply the newest valid one (serial-number order of seq) to u, so a
   period without one holds the last values. 1 if one was applied. */
static int rt_io_poll(RtIo *io, int n_u, double *u)
{
    int got = 0, i;
    for (;;) {
        struct sockaddr_in from;
        socklen_t flen = sizeof from;
        ssize_t n = recvfrom(io->fd, io->in, io->in_size + 1, MSG_DONTWAIT, (struct sockaddr *)&from, &flen);
        uint32_t seq;
        if (n < 0) {
            if (errno == EINTR)
                continue;
            break;                                 /* EAGAIN: the queue is empty */
        }
        if ((size_t)n != io->in_size || memcmp(io->in, "SPI1", 4) != 0) {
            io->malformed++;
            continue;
        }
        seq = get_u32(io->in + 4);
        if (io->have_input && (int32_t)(seq - io->seq) <= 0) {
            io->stale++;                           /* older than (or the same as) what is applied */
            continue;
        }
        for (i = 0; i < n_u; i++)
            u[i] = get_f64(io->in + RT_IN_HEAD + 8 * (size_t)i);
        io->seq = seq;
        io->have_input = 1;
        if (!io->fixed_peer) {
            io->peer = from;
            io->have_peer = 1;
        }
        got = 1;
    }
    if (got || io->pending)
        io->applied++;
    else if (io->have_input)
        io->held++;
    io->pending = 0;
    return got;
}

static void rt_io_send(RtIo *io, uint32_t period, double t, int status, const double *y, int n_y)
{
    int i;
    if (!io->have_peer)
        return;
    memcpy(io->out, "SPO1", 4);
    put_u32(io->out + 4, period);
    put_f64(io->out + 8, t);
    put_u32(io->out + 16, (uint32_t)status);
    put_u32(io->out + 20, io->have_input ? io->seq : RT_NO_INPUT);
    for (i = 0; i < n_y; i++)
        put_f64(io->out + RT_OUT_HEAD + 8 * (size_t)i, y[i]);
    if (sendto(io->fd, io->out, io->out_size, MSG_DONTWAIT, (struct sockaddr *)&io->peer, sizeof io->peer) < 0)
        io->send_failed++;
}

/* --------------------------------------------------------------- the header */

/* a C identifier from a signal name: characters other than letters, digits and _ become _ */
static void rt_ident(char *buf, size_t size, const char *name)
{
    size_t i;
    for (i = 0; name[i] && i + 1 < size; i++) {
        char c = name[i];
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
        buf[i] = ok ? c : '_';
    }
    buf[i] = '\0';
}

static void rt_header_fields(FILE *f, const char *M, const char *dir, const SpoolSignal *sig, int n, int head)
{
    int i, k;
    for (i = 0; i < n; i++) {
        char id[256], other[256];
        int clash = 0;
        rt_ident(id, sizeof id, sig[i].name);
        for (k = 0; k < i; k++) {                 /* a.b and a_b: the later one gets its index */
            rt_ident(other, sizeof other, sig[k].name);
            clash |= strcmp(id, other) == 0;
        }
        if (clash)
            fprintf(f, "#define %s_RT_%s_%s_%d %d  /* %s [%s], f64 */\n", M, dir, id, i, head + 8 * i, sig[i].name,
                    *sig[i].unit ? sig[i].unit : "-");
        else
            fprintf(f, "#define %s_RT_%s_%s %d  /* %s [%s], f64 */\n", M, dir, id, head + 8 * i, sig[i].name,
                    *sig[i].unit ? sig[i].unit : "-");
    }
}

/* NAME_rt.h: the packet layout of m's runner, for a client. 0, or 1 after an error message. */
static int rt_write_header(const SpoolModel *m, const char *path)
{
    const char *M = m->name;
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "spool rt: error: cannot write '%s': %s\n", path, strerror(errno));
        return 1;
    }
    fprintf(f, "/*\n** %s_rt.h: generated by spool rt; do not edit.\n"
               "** The UDP packets of model %s's real-time runner (spool rt, runtime/rt.c), one period of\n"
               "** %.17g s each way. Every field is little-endian, with no padding; doubles are IEEE 754 binary64;\n"
               "** values in SI units, in the order of the model's %s_inputs and %s_outputs structs.\n**\n"
               "** Input packet, client -> runner (exactly %s_RT_IN_SIZE bytes, else counted as malformed):\n"
               "**   0  4 bytes  \"SPI1\"\n"
               "**   4  u32      seq: the runner applies a packet only if seq is newer than the last applied\n"
               "**               (serial-number order: (int32_t)(seq - last) > 0), else counts it stale\n"
               "**   8  f64      sender's time, s (not used by the runner)\n"
               "**  16  f64[%d]  the inputs\n"
               "** At the start of each period the runner takes every queued packet and applies the newest;\n"
               "** a period without one holds the last values (a packet that arrives late is applied in the\n"
               "** next period). Until the first packet the inputs follow the model's defaults.\n**\n"
               "** Output packet, runner -> peer (--peer, else the sender of the last input), one per period k:\n"
               "**   0  4 bytes  \"SPO1\"\n"
               "**   4  u32      k, the period (low 32 bits)\n"
               "**   8  f64      model time t0 + k*h, s\n"
               "**  16  i32      status of the step that led to this state: 0 ok, -1 the event iteration\n"
               "**               did not settle, 1 a state, discrete variable or output not finite,\n"
               "**               2 the step left the region where it is valid (a warning, not a failure)\n"
               "**  20  u32      seq of the input packet applied in this period; 0xFFFFFFFF: none yet\n"
               "**  24  f64[%d]  the outputs at t, from the inputs applied in this period\n"
               "** In each period the runner applies the inputs, runs the event iteration, sends the outputs\n"
               "** at t, then steps the state to t + h.\n*/\n",
            M, M, m->step, M, M, M, m->n_u, m->n_y);
    fprintf(f, "#ifndef %s_RT_H\n#define %s_RT_H\n\n", M, M);
    fprintf(f, "#define %s_RT_STEP %.17g  /* the period, s */\n", M, m->step);
    fprintf(f, "#define %s_RT_NU %d\n#define %s_RT_NY %d\n", M, m->n_u, M, m->n_y);
    fprintf(f, "#define %s_RT_IN_MAGIC \"SPI1\"\n#define %s_RT_OUT_MAGIC \"SPO1\"\n", M, M);
    fprintf(f, "#define %s_RT_IN_SIZE %d\n#define %s_RT_OUT_SIZE %d\n", M, RT_IN_HEAD + 8 * m->n_u, M,
            RT_OUT_HEAD + 8 * m->n_y);
    fprintf(f, "#define %s_RT_IN_SEQ 4\n#define %s_RT_IN_TIME 8\n#define %s_RT_IN_VALUES %d\n", M, M, M, RT_IN_HEAD);
    fprintf(f, "#define %s_RT_OUT_PERIOD 4\n#define %s_RT_OUT_TIME 8\n#define %s_RT_OUT_STATUS 16\n"
               "#define %s_RT_OUT_SEQ 20\n#define %s_RT_OUT_VALUES %d\n\n", M, M, M, M, M, RT_OUT_HEAD);
    fprintf(f, "/* byte offsets of the inputs in the input packet */\n");
    rt_header_fields(f, M, "IN", m->inputs, m->n_u, RT_IN_HEAD);
    fprintf(f, "\n/* byte offsets of the outputs in the output packet */\n");
    rt_header_fields(f, M, "OUT", m->outputs, m->n_y, RT_OUT_HEAD);
    fprintf(f, "\n#endif\n");
    if (fclose(f) != 0) {
        fprintf(stderr, "spool rt: error: cannot write '%s': %s\n", path, strerror(errno));
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------- statistics */

/* TET histogram: fine[v] counts v ns below RT_HIST_FINE, coarse[v/1000] the rest, the max exact. */
typedef struct RtHist {
    uint32_t *fine, *coarse;
    long n;
    int64_t max;
} RtHist;

static void rt_hist_free(RtHist *h)
{
    free(h->fine);
    free(h->coarse);
}

static int rt_hist_new(RtHist *h)
{
    memset(h, 0, sizeof *h);
    h->fine = calloc(RT_HIST_FINE, sizeof *h->fine);
    h->coarse = calloc(RT_HIST_COARSE, sizeof *h->coarse);
    return h->fine && h->coarse ? 0 : 1;
}

static void rt_hist_add(RtHist *h, int64_t ns)
{
    if (ns < 0)
        ns = 0;
    if (ns < RT_HIST_FINE)
        h->fine[ns]++;
    else
        h->coarse[ns / 1000 < RT_HIST_COARSE ? ns / 1000 : RT_HIST_COARSE - 1]++;
    if (ns > h->max || h->n == 0)
        h->max = ns;
    h->n++;
}

/* the value of nearest rank ceil(q n) (1-based); q = 0: the least */
static int64_t rt_hist_quantile(const RtHist *h, double q)
{
    long rank = (long)ceil(q * (double)h->n), seen = 0;
    int64_t i;
    if (rank < 1)
        rank = 1;
    for (i = 0; i < RT_HIST_FINE; i++)
        if ((seen += h->fine[i]) >= rank)
            return i;
    for (i = 0; i < RT_HIST_COARSE; i++)
        if ((seen += h->coarse[i]) >= rank)
            return i * 1000 < h->max ? i * 1000 : h->max;
    return h->max;
}

static void rt_hist_print(FILE *f, const char *what, const RtHist *h, const char *note)
{
    if (h->n == 0) {
        fprintf(f, "  %s none\n", what);
        return;
    }
    fprintf(f, "  %s min=%lld median=%lld p99=%lld p99.9=%lld max=%lld  (%s)\n", what,
            (long long)rt_hist_quantile(h, 0), (long long)rt_hist_quantile(h, 0.5),
            (long long)rt_hist_quantile(h, 0.99), (long long)rt_hist_quantile(h, 0.999), (long long)h->max, note);
}

/* ------------------------------------------------------------------ loop */

static int64_t rt_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void rt_sleep_until(int64_t ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(ns / 1000000000);
    ts.tv_nsec = (long)(ns % 1000000000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !rt_stop_signal)
        ;
}

/* SCHED_FIFO and mlockall where permitted; what happened, for the closing lines */
static void rt_realtime(const RtOptions *o, char *note, size_t size)
{
    struct sched_param sp;
    const char *sched = "SCHED_OTHER", *lock = "memory not locked";
    int e1 = 0, e2 = 0;
    if (!o->realtime) {
        snprintf(note, size, "SCHED_OTHER, memory not locked (--no-realtime)");
        return;
    }
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = o->priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
        sched = "SCHED_FIFO";
    else
        e1 = errno;
#if RT_SANITIZED
    e2 = ENOTSUP;                     /* the sanitizers' shadow memory is terabytes of reserved pages */
#else
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
        lock = "memory locked";
    else
        e2 = errno;
#endif
    if (e1)
        fprintf(stderr, "spool rt: note: SCHED_FIFO not permitted (%s): running under SCHED_OTHER, expect jitter\n",
                strerror(e1));
    if (e2)
        fprintf(stderr, "spool rt: note: mlockall not permitted (%s): page faults may delay a period\n",
                strerror(e2));
    if (e1)
        snprintf(note, size, "%s, %s", sched, lock);
    else
        snprintf(note, size, "%s priority %d, %s", sched, o->priority, lock);
}

/* With --wait-input: block until the first input packet (or a stop signal); 0 when it came. */
static int rt_wait_first(RtIo *io, int n_u, double *u)
{
    fprintf(stderr, "spool rt: waiting for the first input packet\n");
    while (!rt_stop_signal) {
        struct pollfd pfd;
        pfd.fd = io->fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        if (poll(&pfd, 1, 100) > 0 && rt_io_poll(io, n_u, u)) {
            io->applied = 0;                      /* counted by period 0, which applies it */
            io->pending = 1;
            return 0;
        }
    }
    return 1;
}

/* The first step whose status was 2 (it left the region where it is valid): a warning with the
   period, the time and the states; later ones are counted (invalid_steps). */
static void rt_report_invalid(const SpoolModel *m, const RtModel *r, long k, double t)
{
    int i;
    fprintf(stderr, "spool rt: warning: period %ld, t = %.10g s: the step that led here left the region where it is "
                    "valid (status 2: a reduced state near a fold, or a growing mode the step damps); further ones "
                    "are only counted\n  state:", k, t);
    for (i = 0; i < m->n_x && i < 32; i++)
        fprintf(stderr, " %s = %.10g", m->states[i].name, r->x[i]);
    fputc('\n', stderr);
}

static void rt_report_failure(const SpoolModel *m, const RtModel *r, long k, double t, int status, long nfail)
{
    int i;
    if (nfail > RT_MAX_REPORTS)
        return;
    fprintf(stderr, "spool rt: error: period %ld, t = %.10g s: %s (status %d)%s\n", k, t,
            status == -1 ? "the event iteration did not settle"
            : status == 2 ? "the step that led here left the region where it is valid (a reduced state near a fold, "
                            "or a growing mode the step damps; --on-invalid fail)"
                          : "a state, discrete variable or output not finite",
            status, nfail == RT_MAX_REPORTS ? "; further failures are only counted" : "");
    fprintf(stderr, "  state:");
    for (i = 0; i < m->n_x && i < 32; i++)
        fprintf(stderr, " %s = %.10g", m->states[i].name, r->x[i]);
    fprintf(stderr, "%s\n  inputs:", m->n_x > 32 ? " ..." : "");
    for (i = 0; i < m->n_u && i < 32; i++)
        fprintf(stderr, " %s = %.10g", m->inputs[i].name, r->u[i]);
    fprintf(stderr, "%s\n", m->n_u > 32 ? " ..." : "");
}

int spool_rt_main(const SpoolModel *m, int argc, char **argv)
{
    RtOptions o;
    RtModel r;
    RtIo io;
    RtHist tet, work, late;
    struct sigaction sa;
    char note[160];
    const double h = m->step, t0 = 0;
    int64_t hns, release0;
    long k, nperiods, overruns = 0, nfail = 0, ninvalid = 0;
    int rc = rt_parse_args(&o, argc, argv), status = 0, ok;   /* status: of the last step */

    memset(&r, 0, sizeof r);
    memset(&io, 0, sizeof io);
    io.fd = -1;
    memset(&tet, 0, sizeof tet);
    memset(&work, 0, sizeof work);
    memset(&late, 0, sizeof late);
    if (rc) {
        rc = rc == 2 ? 0 : 1;
        goto done;
    }
    rc = 1;
    if (!(h > 0)) {
        fprintf(stderr, "spool rt: error: model '%s' has no step function (compile it with --step)\n", m->name);
        goto done;
    }
    if (o.header) {
        rc = rt_write_header(m, o.header);
        goto done;
    }
    hns = (int64_t)llround(h * 1e9);
    nperiods = o.stop < 0 ? -1 : lround(o.stop / h);
    if (o.stop >= 0 && fabs((double)nperiods * h - o.stop) > 1e-9 * h) {
        fprintf(stderr, "spool rt: error: --stop %.10g s is not a whole number of steps of %.10g s\n", o.stop, h);
        goto done;
    }
    if (rt_model_setup(&r, m, &o) != 0 || rt_io_open(&io, m, &o) != 0 || rt_hist_new(&tet) != 0 ||
        rt_hist_new(&work) != 0 || rt_hist_new(&late) != 0) {
        fprintf(stderr, "spool rt: error: cannot start the runner\n");
        goto done;
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = rt_on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* the histograms are touched by calloc's zeroing only lazily: touch them before locking */
    memset(tet.fine, 0, RT_HIST_FINE * sizeof *tet.fine);
    memset(work.fine, 0, RT_HIST_FINE * sizeof *work.fine);
    memset(late.fine, 0, RT_HIST_FINE * sizeof *late.fine);
    rt_realtime(&o, note, sizeof note);

    if (m->input_defaults)
        m->input_defaults(t0, r.p, r.u);
    if (o.wait_input && rt_wait_first(&io, m->n_u, r.u) != 0)
        goto stopped;
    if (rt_model_init(&r, t0) != 0)
        goto done;

    release0 = rt_now() + hns;
    for (k = 0; (nperiods < 0 || k <= nperiods) && !rt_stop_signal; k++) {
        const double t = t0 + (double)k * h;      /* from the count, as fixed.c: no drift */
        const int64_t release = release0 + k * hns;
        int64_t a, b, c, e, model;
        int s;

        rt_sleep_until(release);
        if (rt_stop_signal)
            break;
        a = rt_now();
        rt_hist_add(&late, a - release);
        if (!rt_io_poll(&io, m->n_u, r.u) && !io.have_input && m->input_defaults)
            m->input_defaults(t, r.p, r.u);       /* no packet yet: the model's defaults */
        b = rt_now();
        s = rt_model_outputs(&r, t);
        c = rt_now();
        model = c - b;
        if (s != 0)
            status = s;
        rt_io_send(&io, (uint32_t)k, t, status, r.y, m->n_y);
        if (status == 2 && !o.invalid_fail) {     /* bit 1 alone: outside the valid region, not a failure */
            if (ninvalid++ == 0)
                rt_report_invalid(m, &r, k, t);
        } else if (status != 0) {
            rt_report_failure(m, &r, k, t, status, ++nfail);
            if (o.stop_on_fail)
                break;
        }
        if (nperiods < 0 || k < nperiods) {       /* the last period only sends the outputs at stop */
            b = rt_now();
            status = rt_model_step(&r, t);
            if (status & 1)
                status = 1;                       /* not finite, whatever bit 1 says */
            c = rt_now();
            model += c - b;
        }
        e = rt_now();
        rt_hist_add(&tet, e - a);
        rt_hist_add(&work, model);
        if (e > release + hns)
            overruns++;
    }
stopped:
    ok = nfail == 0;
    printf("spool rt: %s, %ld periods of %.10g s (t = %.10g .. %.10g s), %s%s%s\n", m->name, tet.n, h, t0,
           t0 + (double)(tet.n > 0 ? tet.n - 1 : 0) * h, note, rt_stop_signal ? ", stopped by " : "",
           rt_stop_signal ? (rt_stop_signal == SIGINT ? "SIGINT" : "SIGTERM") : "");
    rt_hist_print(stdout, "tet_ns", &tet, "task: inputs, event, outputs, send, step");
    rt_hist_print(stdout, "model_ns", &work, "event, outputs, step");
    rt_hist_print(stdout, "wake_late_ns", &late, "start of the task after its release time");
    printf("  overruns=%ld  (periods whose task ended after the next release)\n", overruns);
    printf("  inputs applied=%ld held=%ld stale=%ld malformed=%ld  outputs send_failed=%ld\n", io.applied, io.held,
           io.stale, io.malformed, io.send_failed);
    printf("  failed_steps=%ld\n", nfail);
    printf("  invalid_steps=%ld  (steps outside the region where the step is valid: status 2)\n", ninvalid);
    fflush(stdout);
    rc = rt_stop_signal ? 128 + rt_stop_signal : ok ? 0 : 1;
done:
    if (io.fd >= 0)
        close(io.fd);
    free(io.in);
    free(io.out);
    rt_hist_free(&tet);
    rt_hist_free(&work);
    rt_hist_free(&late);
    free(r.x);
    free(r.d);
    free(r.u);
    free(r.p);
    free(r.y);
    free(o.set_names);
    free(o.set_values);
    return rc;
}
