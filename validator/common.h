/* common.h - small helpers the validator's audits share: the wall clock,
 * the shared-data folder, coordinate units, JSON pieces and the figure
 * list. */
#ifndef VALIDATOR_COMMON_H
#define VALIDATOR_COMMON_H

#include <stdio.h>

#include "dynamics.h"
#include "figures.h"
#include "msk/model.h"
#include "msk/ode.h"

#define VALIDATOR_RAD2DEG (180.0 / 3.14159265358979323846)

/* Monotonic wall clock (s). */
double validator_seconds(void);

/* $MSK_SHARED, else ../shared. */
const char *validator_shared_dir(void);

/* 1 when coordinate k turns a rotation axis of its joint (reported in deg),
 * 0 for a translation (mm). */
int validator_is_rotational(const msk_model *m, int k);

/* "k": */
void validator_json_key(FILE *f, const char *k);

/* [v[0], v[stride], ...] of n values, each times scale. */
void validator_json_series(FILE *f, const double *v, int n, int stride, double scale);

/* "name":null for a run not requested, else "name":{"complete", "t_reached",
 * "failure", "samples", "guarded_samples", "outside_domain_samples", the
 * solver's counters, "seconds"}. */
void validator_json_run(FILE *f, const char *name, int requested, int complete, double t_reached,
                        const char *failure, int samples, int guarded, int outside, const dynamics_solver_stats *st);

/* [{"muscle":NAME,"reason":WHY}, ...] of the muscles without network[i]. */
void validator_json_without_network(FILE *f, const msk_model *m, const unsigned char *network,
                                    const char (*reason)[256]);

/* ,"key":v */
void validator_json_field(FILE *f, const char *key, double v);

/* Advances ode through time[1 .. ns-1] (n states), calling record(user, k,
 * y) at each sample. A solver failure or a non-finite state stops it with
 * the reason in failure (size bytes; "" when it got through). Returns 1 when
 * it reached time[ns-1]. */
typedef void (*validator_record_fn)(void *user, int k, const double *y);
int validator_ode_samples(msk_ode *ode, int n, int ns, const double *time, validator_record_fn record, void *user,
                          char *failure, size_t size);

/* Appends a figure (file relative to the report) unless the list is full. */
void validator_add_figure(figure_list *list, const char *file, const char *caption);

#endif
