/* figures.c - plots of the static audit. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figures.h"
#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/plan.h"
#include "msk/plot.h"
#include "msk/scale.h"

#define SWEEP_POINTS 181
#define HEAT_POINTS 41
#define NSCALE 3
#define NWORST 4

static const double uniform_scales[NSCALE] = {0.85, 1.0, 1.15};

static const char *muscle_name(const msk_model *m, const audit_muscle *a)
{
    return MSK_NAME(m, m->muscles[a->muscle].name);
}

static int add_figure(figure_list *list, const char *file, const char *caption)
{
    if (list->n >= FIGURES_MAX) return MSK_OK;
    figure *f = &list->items[list->n++];
    snprintf(f->file, sizeof f->file, "%s", file);
    snprintf(f->caption, sizeof f->caption, "%s", caption);
    return MSK_OK;
}

/* Worst ratio of an RMSE to its threshold. */
static double badness(const msk_model *m, const audit_muscle *a, const audit_config *c)
{
    double b = a->length.rmse / c->length_threshold;
    for (int k = 0; k < m->muscles[a->muscle].ncoord; k++) b = fmax(b, a->moment[k].rmse / c->moment_threshold);
    return b;
}

static int worst_coordinate(const msk_model *m, const audit_muscle *a, int skip)
{
    int best = -1;
    for (int k = 0; k < m->muscles[a->muscle].ncoord; k++)
        if (k != skip && (best < 0 || a->moment[k].rmse > a->moment[best].rmse)) best = k;
    return best;
}

static int error_bars(const msk_model *m, const audit_result *r, const audit_config *c, const char *dir,
                      figure_list *list, msk_error *err)
{
    int n = 0;
    const char **names = malloc(sizeof *names * (size_t)(r->nmuscle + 1));
    double *values = malloc(sizeof *values * 2 * (size_t)(r->nmuscle + 1));
    if (!names || !values) { free(names); free(values); return msk_error_set(err, "out of memory"); }
    for (int i = 0; i < r->nmuscle; i++) if (r->muscles[i].have_network) n++;
    int j = 0;
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        if (!a->have_network) continue;
        names[j] = muscle_name(m, a);
        values[j] = 1e3 * a->length.rmse;
        double worst = 0;
        for (int k = 0; k < m->muscles[a->muscle].ncoord; k++) worst = fmax(worst, a->moment[k].rmse);
        values[n + j] = 1e3 * worst;
        j++;
    }
    const char *groups[2] = {"l_mt RMSE", "largest moment-arm RMSE"};
    double thresholds[2] = {1e3 * c->length_threshold, 1e3 * c->moment_threshold};
    const char *tlabels[2] = {"l_mt threshold", "moment-arm threshold"};
    char path[4200];
    snprintf(path, sizeof path, "%s/errors.png", dir);
    int status = n ? msk_plot_bars(path, "Static audit: RMSE per muscle on unseen models and poses", "RMSE (mm)", n,
                                   names, 2, groups, values, 2, thresholds, tlabels, err)
                   : MSK_OK;
    free(names);
    free(values);
    if (!status && n)
        add_figure(list, "errors.png",
                   "RMSE of l_mt and the largest moment-arm RMSE of every network on the test set (samples near a "
                   "conditional switch excluded), with the pass thresholds.");
    return status;
}

/* Reference and network l_mt and moment arm along coordinate k of muscle a,
 * other coordinates at their defaults, at uniform scales 0.85 / 1.0 / 1.15. */
static int sweep(const msk_model *g, const msk_plan *plan, const audit_muscle *a, int k, const char *dir,
                 figure_list *list, msk_error *err)
{
    const msk_muscle *mu = &g->muscles[a->muscle];
    int coord = g->muscle_coords[mu->coord_adr + k], nin = a->net->nin;
    double lo = plan->has_range[coord] ? plan->range_lo[coord] : g->coords[coord].range[0];
    double hi = plan->has_range[coord] ? plan->range_hi[coord] : g->coords[coord].range[1];
    static double x[SWEEP_POINTS], yl[2 * NSCALE][SWEEP_POINTS], yr[2 * NSCALE][SWEEP_POINTS];
    double *f = malloc(sizeof *f * 3 * (size_t)g->nbody);
    msk_data *d = msk_data_create(g);
    int status = f && d ? MSK_OK : msk_error_set(err, "out of memory");
    for (int s = 0; s < NSCALE && !status; s++) {
        for (int i = 0; i < 3 * g->nbody; i++) f[i] = uniform_scales[s];
        msk_model *scaled = msk_scale(g, f, 0.0, err);
        if (!scaled) { status = MSK_FAIL; break; }
        for (int p = 0; p < SWEEP_POINTS; p++) {
            msk_data_default_pose(g, d);
            x[p] = lo + (hi - lo) * p / (SWEEP_POINTS - 1);
            d->q[coord] = x[p];
            msk_geometry(scaled, d);
            double in[MSK_MLP_MAX_IN], R[MSK_MLP_MAX_IN];
            msk_weights_gather(a->source, nin, f, d->q, in);
            double l = msk_mlp_geometry(a->net, in, R, NULL, NULL, NULL);
            yl[2 * s][p] = 1e3 * d->length[a->muscle];
            yl[2 * s + 1][p] = 1e3 * l;
            yr[2 * s][p] = 1e3 * d->moment_arm[mu->coord_adr + k];
            yr[2 * s + 1][p] = 1e3 * R[k];
        }
        msk_model_destroy(scaled);
    }
    double deg[SWEEP_POINTS];
    for (int p = 0; p < SWEEP_POINTS; p++) deg[p] = x[p] * 180.0 / acos(-1.0);
    char labels[2 * NSCALE][64], file[256], path[4600], title[256], xlabel[128];
    msk_plot_series series[2 * NSCALE];
    for (int s = 0; s < NSCALE; s++)
        for (int w = 0; w < 2; w++) {
            snprintf(labels[2 * s + w], sizeof labels[0], "%s, scale %.2f", w ? "network" : "reference", uniform_scales[s]);
            series[2 * s + w] = (msk_plot_series){labels[2 * s + w], SWEEP_POINTS, deg, NULL, w};
        }
    const char *name = muscle_name(g, a), *cname = MSK_NAME(g, g->coords[coord].name);
    snprintf(xlabel, sizeof xlabel, "%s (deg)", cname);
    for (int kind = 0; kind < 2 && !status; kind++) {
        for (int i = 0; i < 2 * NSCALE; i++) series[i].y = kind ? yr[i] : yl[i];
        snprintf(file, sizeof file, "sweep_%s_%s_%s.png", name, cname, kind ? "moment_arm" : "length");
        snprintf(path, sizeof path, "%s/%s", dir, file);
        snprintf(title, sizeof title, "%s: %s against %s (other coordinates 0)", name, kind ? "moment arm" : "l_mt", cname);
        status = msk_plot_lines(path, title, xlabel, kind ? "moment arm (mm)" : "l_mt (mm)", 2 * NSCALE, series, err);
        char caption[512];
        snprintf(caption, sizeof caption, "%s of %s along %s at uniform scales 0.85, 1.0, 1.15: core geometry (solid) and "
                 "network (dashed).", kind ? "Moment arm" : "Muscle-tendon length", name, cname);
        if (!status) add_figure(list, file, caption);
    }
    free(f);
    msk_data_destroy(d);
    return status;
}

/* |network - reference| l_mt over two coordinates of the generic model. */
static int heatmap(const msk_model *g, const msk_plan *plan, const audit_muscle *a, int k1, int k2, const char *dir,
                   figure_list *list, msk_error *err)
{
    const msk_muscle *mu = &g->muscles[a->muscle];
    int c1 = g->muscle_coords[mu->coord_adr + k1], c2 = g->muscle_coords[mu->coord_adr + k2];
    double lo1 = plan->range_lo[c1], hi1 = plan->range_hi[c1], lo2 = plan->range_lo[c2], hi2 = plan->range_hi[c2];
    static double v[HEAT_POINTS * HEAT_POINTS];
    msk_data *d = msk_data_create(g);
    if (!d) return msk_error_set(err, "out of memory");
    double f[3 * 64];
    for (int i = 0; i < 3 * g->nbody && i < 3 * 64; i++) f[i] = 1.0;
    for (int iy = 0; iy < HEAT_POINTS; iy++)
        for (int ix = 0; ix < HEAT_POINTS; ix++) {
            msk_data_default_pose(g, d);
            d->q[c1] = lo1 + (hi1 - lo1) * (ix + 0.5) / HEAT_POINTS;
            d->q[c2] = lo2 + (hi2 - lo2) * (iy + 0.5) / HEAT_POINTS;
            msk_geometry(g, d);
            double in[MSK_MLP_MAX_IN], R[MSK_MLP_MAX_IN];
            msk_weights_gather(a->source, a->net->nin, f, d->q, in);
            v[iy * HEAT_POINTS + ix] = 1e3 * fabs(msk_mlp_geometry(a->net, in, R, NULL, NULL, NULL) - d->length[a->muscle]);
        }
    msk_data_destroy(d);
    const char *name = muscle_name(g, a), *n1 = MSK_NAME(g, g->coords[c1].name), *n2 = MSK_NAME(g, g->coords[c2].name);
    char file[256], path[4600], title[256], xl[128], yl[128], caption[512];
    snprintf(file, sizeof file, "heat_%s.png", name);
    snprintf(path, sizeof path, "%s/%s", dir, file);
    snprintf(title, sizeof title, "%s: |l_mt error| over %s and %s (generic model)", name, n1, n2);
    snprintf(xl, sizeof xl, "%s (deg)", n1);
    snprintf(yl, sizeof yl, "%s (deg)", n2);
    double r2d = 180.0 / acos(-1.0);
    int status = msk_plot_heatmap(path, title, xl, yl, HEAT_POINTS, HEAT_POINTS, lo1 * r2d, hi1 * r2d, lo2 * r2d,
                                  hi2 * r2d, v, "|error| (mm)", err);
    snprintf(caption, sizeof caption, "Absolute l_mt error of %s over %s and %s, other coordinates 0, generic model "
             "(one of the worst muscles).", name, n1, n2);
    if (!status) add_figure(list, file, caption);
    return status;
}

/* Networks to show: the worst by threshold ratio, then a few familiar ones. */
static int choose(const msk_model *g, const audit_result *r, const audit_config *c, int *pick)
{
    int n = 0;
    unsigned char *used = calloc((size_t)r->nmuscle + 1, 1);
    if (!used) return 0;
    for (int round = 0; round < NWORST; round++) {
        int best = -1;
        for (int i = 0; i < r->nmuscle; i++)
            if (r->muscles[i].have_network && !used[i] &&
                (best < 0 || badness(g, &r->muscles[i], c) > badness(g, &r->muscles[best], c)))
                best = i;
        if (best < 0) break;
        used[best] = 1;
        pick[n++] = best;
    }
    static const char *familiar[] = {"vas_lat_r", "soleus_r", "glut_max1_r"};
    for (size_t k = 0; k < sizeof familiar / sizeof familiar[0]; k++)
        for (int i = 0; i < r->nmuscle; i++)
            if (r->muscles[i].have_network && !used[i] && strcmp(muscle_name(g, &r->muscles[i]), familiar[k]) == 0) {
                used[i] = 1;
                pick[n++] = i;
            }
    free(used);
    return n;
}

int figures_write(const msk_model *g, const audit_result *r, const audit_config *c, const char *dir, figure_list *list,
                  msk_error *err)
{
    list->n = 0;
    if (error_bars(g, r, c, dir, list, err)) return MSK_FAIL;
    msk_plan plan;
    if (msk_plan_load(&plan, NULL, g, err)) return MSK_FAIL;
    int pick[NWORST + 8], n = choose(g, r, c, pick), status = MSK_OK;
    for (int i = 0; i < n && !status; i++) {
        const audit_muscle *a = &r->muscles[pick[i]];
        int k = worst_coordinate(g, a, -1);
        if (k >= 0) status = sweep(g, &plan, a, k, dir, list, err);
        int k2 = worst_coordinate(g, a, k);
        if (!status && i < NWORST && k2 >= 0) status = heatmap(g, &plan, a, k, k2, dir, list, err);
    }
    msk_plan_free(&plan);
    return status;
}
