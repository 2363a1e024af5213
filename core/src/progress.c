/* progress.c - progress lines for long runs. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "msk/progress.h"

double msk_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void msk_progress_start(msk_progress *p, const char *label, double total, const char *unit)
{
    snprintf(p->label, sizeof p->label, "%s", label);
    snprintf(p->unit, sizeof p->unit, "%s", unit);
    p->total = total;
    p->start = p->last = msk_seconds();
    p->tty = isatty(STDERR_FILENO);
}

static void print_line(const msk_progress *p, double done, double now, int final)
{
    double elapsed = now - p->start, rate = elapsed > 0 ? done / elapsed : 0.0;
    double frac = p->total > 0 ? done / p->total : 1.0;
    double eta = rate > 0 ? (p->total - done) / rate : 0.0;
    if (p->tty) {
        enum { WIDTH = 30 };
        char bar[WIDTH + 1];
        int fill = (int)(frac * WIDTH + 0.5);
        for (int i = 0; i < WIDTH; i++) bar[i] = i < fill ? '#' : '.';
        bar[WIDTH] = '\0';
        fprintf(stderr, "\r%s [%s] %5.1f%% %.3g %s/s %s %.0f s  ", p->label, bar, 100 * frac, rate,
                p->unit, final ? "took" : "ETA", final ? elapsed : eta);
        if (final) fputc('\n', stderr);
    } else {
        fprintf(stderr, "%s: %.0f/%.0f %s (%.1f%%), %.3g %s/s, %s %.0f s\n", p->label, done, p->total,
                p->unit, 100 * frac, rate, p->unit, final ? "took" : "ETA", final ? elapsed : eta);
    }
    fflush(stderr);
}

void msk_progress_update(msk_progress *p, double done)
{
    double now = msk_seconds();
    if (now - p->last < (p->tty ? 0.2 : 5.0)) return;
    p->last = now;
    print_line(p, done, now, 0);
}

void msk_progress_finish(msk_progress *p, double done)
{
    print_line(p, done, msk_seconds(), 1);
}
