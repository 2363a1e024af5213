/* predict_report.c - the report page of a predictive solution (report.html
 * with PNG plots against gait cycle %): joint angles beside the initial
 * guess, ground reaction forces, activations (heat map) and the metabolic
 * power of the half cycle (predict_run.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/io.h"
#include "msk/plot.h"
#include "predict_internal.h"
#include "predict_run.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)

static double phys(const predict_problem *p, const double *x, int i) { return x[i] * p->scale[i]; }

/* Gait cycle % of node n of the half cycle (the half cycle is 0-50 %). */
static double node_percent(const predict_problem *p, int n)
{
    int k = n / 3, j = n % 3;
    double t = n == p->L.nnode - 1 ? p->L.N : k + predict_tau[j];
    return 50.0 * t / p->L.N;
}

/* A coordinate over the full cycle (the second half: its mirror, negated if
 * antisymmetric), degrees. */
static void coordinate_cycle(const predict_problem *p, const double *x, int k, double *pct, double *deg)
{
    int nn = p->L.nnode;
    for (int r = 0; r < 2 * nn - 1; r++) {
        int mir = r >= nn, n = mir ? r - nn + 1 : r;
        int src = mir ? (p->antisym[k] ? k : p->mirror_coord[k]) : k;
        double v = phys(p, x, p->L.state0 + n * p->L.nstate + p->L.s_q + src);
        if (mir && p->antisym[k]) v = -v;
        pct[r] = node_percent(p, n) + (mir ? 50.0 : 0.0);
        deg[r] = v * RAD2DEG;
    }
}

static int angle_plot(predict_problem *p, const double *x, const double *guess, const char *dir, const char *coord,
                      char *html, size_t size, msk_error *err)
{
    int k = msk_model_coordinate(p->model, coord), n = 2 * p->L.nnode - 1;
    if (k < 0) return MSK_OK;
    double *px = malloc(sizeof(double) * n), *y = malloc(sizeof(double) * n), *yg = malloc(sizeof(double) * n);
    if (!px || !y || !yg) { free(px); free(y); free(yg); return msk_error_set(err, "out of memory"); }
    coordinate_cycle(p, x, k, px, y);
    coordinate_cycle(p, guess, k, px, yg);
    msk_plot_series s[2] = {{"solution", n, px, y, 0}, {"initial guess", n, px, yg, 1}};
    char png[4200], title[128], ylabel[128];
    snprintf(png, sizeof png, "%s/angle_%s.png", dir, coord);
    snprintf(title, sizeof title, "%s over the gait cycle", coord);
    snprintf(ylabel, sizeof ylabel, "%s (deg)", coord);
    int st = msk_plot_lines(png, title, "gait cycle (%)", ylabel, 2, s, err);
    size_t len = strlen(html);
    snprintf(html + len, size - len, "<img src=\"angle_%s.png\" alt=\"%s\">\n", coord, coord);
    free(px); free(y); free(yg);
    return st;
}

/* Vertical and fore-aft GRF of both feet over the half cycle (nodes 1..). */
static int grf_plot(predict_problem *p, const char *dir, msk_error *err)
{
    int n = p->L.nnode - 1;
    double *px = malloc(sizeof(double) * n), *y = malloc(sizeof(double) * 4 * n);
    if (!px || !y) { free(px); free(y); return msk_error_set(err, "out of memory"); }
    static const int comp[4] = {1, 0, 4, 3};
    for (int i = 0; i < n; i++) {
        px[i] = node_percent(p, i + 1);
        for (int c = 0; c < 4; c++) y[c * n + i] = p->nodes[i + 1].grf[comp[c]];
    }
    msk_plot_series s[4] = {{"right vertical", n, px, y, 0}, {"right fore-aft", n, px, y + n, 0},
                            {"left vertical", n, px, y + 2 * n, 1}, {"left fore-aft", n, px, y + 3 * n, 1}};
    char png[4200];
    snprintf(png, sizeof png, "%s/grf.png", dir);
    int st = msk_plot_lines(png, "ground reaction forces, half cycle", "gait cycle (%)", "force (N)", 4, s, err);
    free(px); free(y);
    return st;
}

static int activation_heatmap(predict_problem *p, const double *x, const char *dir, msk_error *err)
{
    int nn = p->L.nnode, nm = p->L.nm;
    double *v = malloc(sizeof(double) * nn * nm);
    if (!v) return msk_error_set(err, "out of memory");
    for (int i = 0; i < nm; i++)
        for (int n = 0; n < nn; n++) v[i * nn + n] = phys(p, x, p->L.state0 + n * p->L.nstate + p->L.s_a + i);
    char png[4200];
    snprintf(png, sizeof png, "%s/activations.png", dir);
    int st = msk_plot_heatmap(png, "activations (muscles in model order)", "gait cycle (%)", "muscle", nn, nm, 0.0,
                              50.0, 0.0, nm, v, "activation", err);
    free(v);
    return st;
}

static int metabolic_plot(predict_problem *p, const char *dir, msk_error *err)
{
    int n = p->L.nnode - 1;
    double *px = malloc(sizeof(double) * n), *y = malloc(sizeof(double) * n);
    if (!px || !y) { free(px); free(y); return msk_error_set(err, "out of memory"); }
    for (int i = 0; i < n; i++) {
        px[i] = node_percent(p, i + 1);
        y[i] = p->nodes[i + 1].edot_total;
    }
    msk_plot_series s[1] = {{"all muscles", n, px, y, 0}};
    char png[4200];
    snprintf(png, sizeof png, "%s/metabolic_power.png", dir);
    int st = msk_plot_lines(png, "metabolic power of the 92 muscles, half cycle", "gait cycle (%)", "power (W)", 1, s,
                            err);
    free(px); free(y);
    return st;
}

int predict_write_report(predict_problem *p, const double *x, const predict_summary *s, const char *status,
                         const char *forward, const char *out_dir, msk_error *err)
{
    double *guess = malloc(sizeof(double) * p->L.nx);
    char *imgs = calloc(8192, 1);
    if (!guess || !imgs) { free(guess); free(imgs); return msk_error_set(err, "out of memory"); }
    int st = predict_initial_guess(p, guess, err);
    predict_summary copy = *s;
    predict_summarise(p, x, &copy); /* the node results of x for the plots */
    static const char *const angles[] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r", "pelvis_tilt",
                                         "lumbar_extension", "arm_flex_r"};
    for (size_t i = 0; st == MSK_OK && i < sizeof angles / sizeof angles[0]; i++)
        st = angle_plot(p, x, guess, out_dir, angles[i], imgs, 8192, err);
    if (st == MSK_OK) st = grf_plot(p, out_dir, err);
    if (st == MSK_OK) st = activation_heatmap(p, x, out_dir, err);
    if (st == MSK_OK) st = metabolic_plot(p, out_dir, err);
    if (st == MSK_OK) {
        char path[4200];
        snprintf(path, sizeof path, "%s/report.html", out_dir);
        FILE *f;
        msk_atomic_file *a = msk_atomic_open(path, &f, err);
        if (!a) st = MSK_FAIL;
        else {
            fprintf(f, "<!doctype html><html><head><meta charset=\"utf-8\"><title>predictive %s</title></head><body>\n",
                    p->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon");
            fprintf(f, "<h1>Predictive %s, mesh %d</h1>\n<table>\n", p->cfg.task == PREDICT_SPRINT ? "sprint" : "marathon",
                    p->L.N);
            fprintf(f, "<tr><td>Ipopt status</td><td>%s</td></tr>\n", status);
            fprintf(f, "<tr><td>speed</td><td>%.4f m/s</td></tr>\n<tr><td>half-cycle time</td><td>%.5f s</td></tr>\n",
                    s->speed, s->tf);
            fprintf(f, "<tr><td>step length</td><td>%.4f m</td></tr>\n<tr><td>step frequency</td><td>%.3f Hz</td></tr>\n",
                    s->step_length, s->frequency);
            fprintf(f, "<tr><td>body mass, height, BMI</td><td>%.2f kg, %.4f m, %.2f</td></tr>\n", s->body_mass,
                    s->height, s->bmi);
            fprintf(f, "<tr><td>marathon energy</td><td>%.0f kcal (%.0f muscles)</td></tr>\n", s->kcal, s->kcal_muscle);
            fprintf(f, "<tr><td>objective</td><td>%.8g</td></tr>\n</table>\n", s->objective);
            fprintf(f, "%s<img src=\"grf.png\" alt=\"GRF\">\n<img src=\"activations.png\" alt=\"activations\">\n"
                       "<img src=\"metabolic_power.png\" alt=\"metabolic power\">\n", imgs);
            if (forward)
                fprintf(f, "<h2>Forward-simulation check</h2>\n<p>%s (per coordinate: forward.json).</p>\n"
                           "<img src=\"forward_angles.png\" alt=\"forward check\">\n", forward);
            fprintf(f, "</body></html>\n");
            st = msk_atomic_commit(a, err);
        }
    }
    free(guess);
    free(imgs);
    return st;
}
