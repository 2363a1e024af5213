/* msk/progress.h - progress of long runs on stderr with rate and ETA: a bar
 * redrawn in place on a terminal, plain lines every few seconds otherwise. */
#ifndef MSK_PROGRESS_H
#define MSK_PROGRESS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msk_progress {
    char label[64];
    char unit[32];
    double total;
    double start, last;  /* seconds (monotonic clock) */
    int tty;
} msk_progress;

/* Seconds on a monotonic clock. */
double msk_seconds(void);

void msk_progress_start(msk_progress *p, const char *label, double total, const char *unit);
/* Prints at most every 0.2 s on a terminal, every 5 s otherwise. */
void msk_progress_update(msk_progress *p, double done);
/* Final line with the total time and rate. */
void msk_progress_finish(msk_progress *p, double done);

#ifdef __cplusplus
}
#endif
#endif
