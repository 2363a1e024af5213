/* common.c - helpers the validator's audits share (common.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <time.h>

#include "common.h"
#include "msk/json.h"

double validator_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

const char *validator_shared_dir(void)
{
    const char *shared = getenv("MSK_SHARED");
    return shared && *shared ? shared : "../shared";
}

int validator_is_rotational(const msk_model *m, int k)
{
    const msk_joint *jt = &m->joints[m->coords[k].joint];
    for (int i = 0; i < 3; i++)
        if (jt->axes[i].coord == k) return 1;
    return 0;
}

void validator_json_key(FILE *f, const char *k)
{
    msk_json_string(f, k);
    fputc(':', f);
}

void validator_json_series(FILE *f, const double *v, int n, int stride, double scale)
{
    fputc('[', f);
    for (int i = 0; i < n; i++) {
        if (i) fputc(',', f);
        msk_json_number(f, scale * v[(size_t)i * stride]);
    }
    fputc(']', f);
}

void validator_json_run(FILE *f, const char *name, int requested, int complete, double t_reached,
                        const char *failure, int samples, int guarded, int outside, const dynamics_solver_stats *st)
{
    validator_json_key(f, name);
    if (!requested) {
        fputs("null", f);
        return;
    }
    fprintf(f, "{\"complete\":%s,\"t_reached\":", complete ? "true" : "false");
    msk_json_number(f, t_reached);
    fputs(",\"failure\":", f);
    msk_json_string(f, failure);
    fprintf(f, ",\"samples\":%d,\"guarded_samples\":%d,\"outside_domain_samples\":%d,\"steps\":%ld,\"rhs\":%ld,"
               "\"jacobians\":%ld,\"linear_setups\":%ld,\"error_test_fails\":%ld,\"convergence_fails\":%ld,\"seconds\":",
            samples, guarded, outside, st->steps, st->rhs, st->jac, st->lin_setups, st->err_fails, st->conv_fails);
    msk_json_number(f, st->seconds);
    fputc('}', f);
}

void validator_json_without_network(FILE *f, const msk_model *m, const unsigned char *network,
                                    const char (*reason)[256])
{
    int first = 1;
    fputc('[', f);
    for (int i = 0; i < m->nmuscle; i++) {
        if (network[i]) continue;
        fputs(first ? "{" : ",{", f);
        first = 0;
        validator_json_key(f, "muscle");
        msk_json_string(f, MSK_NAME(m, m->muscles[i].name));
        fputc(',', f);
        validator_json_key(f, "reason");
        msk_json_string(f, reason[i]);
        fputc('}', f);
    }
    fputc(']', f);
}

void validator_json_field(FILE *f, const char *key, double v)
{
    fputc(',', f);
    validator_json_key(f, key);
    msk_json_number(f, v);
}

int validator_ode_samples(msk_ode *ode, int n, int ns, const double *time, validator_record_fn record, void *user,
                          char *failure, size_t size)
{
    failure[0] = '\0';
    for (int k = 1; k < ns; k++) {
        msk_error e;
        if (msk_ode_advance(ode, time[k], NULL, &e)) {
            snprintf(failure, size, "%s", e.message);
            return 0;
        }
        const double *y = msk_ode_state(ode);
        for (int i = 0; i < n; i++)
            if (!isfinite(y[i])) {
                snprintf(failure, size, "non-finite state at t = %.6g s", time[k]);
                return 0;
            }
        record(user, k, y);
    }
    return 1;
}

void validator_add_figure(figure_list *list, const char *file, const char *caption)
{
    if (list->n >= FIGURES_MAX) return;
    figure *f = &list->items[list->n++];
    snprintf(f->file, sizeof f->file, "%s", file);
    snprintf(f->caption, sizeof f->caption, "%s", caption);
}
