/* table1_report.c - table1.html of `optimizer table1`: the ten cases beside
 * the authors' (predictive-simulation.md section 8), the optimal segment
 * and volume factors beside theirs, and the figures: the optimised bodies
 * drawn beside the generic one, the volume factors as bars, the gait of
 * each optimum against the generic one (table1_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "msk/io.h"
#include "msk/kinematics.h"
#include "msk/motion.h"
#include "msk/osim.h"
#include "msk/plot.h"
#include "msk/scale.h"
#include "table1_internal.h"

/* The authors' optimal factors per group (spec 8): case 12 = sim3 (sprint),
 * case 14 = sim4 (marathon), and their k_mass. */
static const double authors_factors[2][TABLE1_NGROUP][3] = {
    {{1.1440447, 0.9884030, 1.2}, {0.9744043, 0.9937535, 0.8}, {0.8, 1.0485783, 0.8}, {0.8363062, 0.8, 0.8}},
    {{1.0815052, 0.8, 0.8848231}, {0.8, 0.9791625, 0.8}, {0.8, 1.2, 0.8}, {0.8, 0.8, 0.8}}};
static const double authors_k_mass[2] = {1.1109116, 0.7208511};
static const char *const group_names[TABLE1_NGROUP] = {"pelvis = torso = arms", "femur", "tibia", "foot"};

/* The authors' optimal volume factors (spec 8; left = right, unlisted 1):
 * case 18 = sim7 (sprint), case 17 = sim8 (marathon), by muscle name
 * without the side suffix. */
typedef struct volume_entry {
    const char *base;
    double c_m;
} volume_entry;
static const volume_entry authors_sim7[] = {
    {"semimem", 1.2}, {"bifemlh", 1.2}, {"bifemsh", 1.2}, {"add_long", 1.2}, {"tfl", 1.2}, {"pect", 1.2},
    {"iliacus", 1.2}, {"psoas", 1.2}, {"quad_fem", 1.2}, {"gem", 1.2}, {"peri", 1.2}, {"med_gas", 1.2},
    {"lat_gas", 1.2}, {"soleus", 1.2}, {"grac", 1.025}, {"rect_fem", 1.110}, {"tib_post", 1.129},
    {"per_tert", 1.132}, {NULL, 0}};
static const volume_entry authors_sim8[] = {
    {"glut_med1", 1.2}, {"glut_med3", 1.2}, {"glut_min1", 1.2}, {"glut_min2", 1.2}, {"glut_min3", 1.2},
    {"tfl", 1.2}, {"pect", 1.2}, {"iliacus", 1.2}, {"psoas", 1.2}, {"quad_fem", 1.2}, {"gem", 1.2},
    {"peri", 1.2}, {"vas_int", 1.2}, {"lat_gas", 1.2}, {"tib_post", 1.2}, {"flex_dig", 1.2},
    {"flex_hal", 1.2}, {"per_tert", 1.2}, {"ext_hal", 1.2}, {"glut_med2", 1.119}, {"bifemsh", 1.122},
    {"add_long", 1.140}, {"vas_med", 1.183}, {"vas_lat", 1.103}, {"ext_dig", 1.076}, {NULL, 0}};

typedef struct report {
    const table1_args *a;
    const msk_model *g;
    const table1_case *cases;
    int ncase;
    FILE *o;
} report;

static const table1_case *find_case(const report *r, const char *name)
{
    for (int i = 0; i < r->ncase; i++)
        if (!strcmp(r->cases[i].name, name)) return &r->cases[i];
    return NULL;
}

void table1_finished_file(const table1_args *a, const char *name, const char *file, char *buf, size_t size)
{
    char dir[4200], status[64];
    table1_case_dir(a, name, 0, dir, sizeof dir);
    table1_summary_status(dir, status, sizeof status);
    buf[0] = 0;
    if (table1_finished(status)) snprintf(buf, size, "%s/%s", dir, file);
}

static void finished_file(const report *r, const char *name, const char *file, char *buf, size_t size)
{
    table1_finished_file(r->a, name, file, buf, size);
}

static double authors_volume(const volume_entry *e, const char *muscle)
{
    size_t n = strlen(muscle);
    for (; e->base; e++)
        if (strlen(e->base) + 2 == n && !strncmp(muscle, e->base, n - 2)) return e->c_m;
    return 1.0;
}

double table1_authors_volume(int marathon, const char *muscle)
{
    return authors_volume(marathon ? authors_sim8 : authors_sim7, muscle);
}

/* ---- the main table ------------------------------------------------------------ */
void table1_format(char *buf, size_t size, const char *f, double v)
{
    if (isfinite(v)) snprintf(buf, size, f, v);
    else snprintf(buf, size, "-");
}

/* ---- the paper's findings ------------------------------------------------------ */
static double finished_number(const table1_args *a, const char *name, const char *key)
{
    char dir[4200], status[64];
    table1_case_dir(a, name, 0, dir, sizeof dir);
    table1_summary_status(dir, status, sizeof status);
    return table1_finished(status) ? table1_summary_number(dir, key) : NAN;
}

static double authors_value(const table1_case *c, const char *quantity)
{
    return !strcmp(quantity, "speed") ? c->v : c->kcal;
}

void table1_findings(const table1_args *a, table1_finding f[TABLE1_NFINDING])
{
    static const table1_finding rows[TABLE1_NFINDING] = {
        {"sim3", "sim1", "speed", "sprint-optimised body segments, sprinting (paper: +17 %)", 0, 0, 0, 0, 0, 0},
        {"sim4", "sim2", "marathon_kcal", "marathon-optimised body segments, marathon (paper: -36 %)", 0, 0, 0, 0, 0, 0},
        {"sim5", "sim2", "marathon_kcal", "the sprint-optimised body in the marathon", 0, 0, 0, 0, 0, 0},
        {"sim6", "sim1", "speed", "the marathon-optimised body sprinting", 0, 0, 0, 0, 0, 0},
        {"sim7", "sim1", "speed", "sprint-optimised muscle volumes, sprinting (paper: +9.2 %)", 0, 0, 0, 0, 0, 0},
        {"sim8", "sim2", "marathon_kcal", "marathon-optimised muscle volumes, marathon (paper: -1.5 %)", 0, 0, 0, 0, 0, 0},
        {"sim9", "sim2", "marathon_kcal", "sprint-optimised volumes in the marathon (paper: 0.3 %)", 0, 0, 0, 0, 0, 0},
        {"sim10", "sim1", "speed", "marathon-optimised volumes sprinting (paper: +2.3 %)", 0, 0, 0, 0, 0, 0}};
    int n;
    const table1_case *cases = table1_cases(&n);
    for (int k = 0; k < TABLE1_NFINDING; k++) {
        f[k] = rows[k];
        f[k].ours = finished_number(a, f[k].name, f[k].quantity);
        f[k].ours_base = finished_number(a, f[k].base, f[k].quantity);
        for (int i = 0; i < n; i++) {
            if (!strcmp(cases[i].name, f[k].name)) f[k].authors = authors_value(&cases[i], f[k].quantity);
            if (!strcmp(cases[i].name, f[k].base)) f[k].authors_base = authors_value(&cases[i], f[k].quantity);
        }
        f[k].ours_change = 100 * (f[k].ours / f[k].ours_base - 1);
        f[k].authors_change = 100 * (f[k].authors / f[k].authors_base - 1);
    }
}

static void findings_section(const report *r)
{
    FILE *o = r->o;
    table1_finding f[TABLE1_NFINDING];
    table1_findings(r->a, f);
    fprintf(o, "<h2>The paper's findings</h2>\n<p>Each case against the generic body on its task (sim1 "
               "sprinting, sim2 marathon): speed in m/s or marathon energy in kcal, ours (both cases "
               "finished) beside the authors' (spec 8). The authors' sim5 and sim6 loaded other factor "
               "sets than their sim3 and sim4 found (spec 7).</p>\n<table>\n<tr><th>case</th><th>against</th>"
               "<th>what</th><th>ours</th><th>change</th><th>authors</th><th>change</th></tr>\n");
    for (int k = 0; k < TABLE1_NFINDING; k++) {
        const char *format = !strcmp(f[k].quantity, "speed") ? "%.3f" : "%.0f";
        char ours[2][32], theirs[2][32], change[2][32];
        table1_format(ours[0], sizeof ours[0], format, f[k].ours);
        table1_format(ours[1], sizeof ours[1], format, f[k].ours_base);
        table1_format(theirs[0], sizeof theirs[0], format, f[k].authors);
        table1_format(theirs[1], sizeof theirs[1], format, f[k].authors_base);
        table1_format(change[0], sizeof change[0], "%+.1f %%", f[k].ours_change);
        table1_format(change[1], sizeof change[1], "%+.1f %%", f[k].authors_change);
        fprintf(o, "<tr><td>%s</td><td>%s</td><td style=\"text-align:left\">%s</td><td>%s / %s</td><td>%s</td>"
                   "<td>%s / %s</td><td>%s</td></tr>\n",
                f[k].name, f[k].base, f[k].what, ours[0], ours[1], change[0], theirs[0], theirs[1], change[1]);
    }
    fprintf(o, "</table>\n");
}

static void cases_table(const report *r, int published)
{
    FILE *o = r->o;
    fprintf(o, "<h2>The ten simulations beside the authors'</h2>\n<table>\n<tr><th>case</th><th>authors' case</th>"
               "<th>task</th><th>status</th><th>iterations</th><th>wall h</th><th>v m/s</th><th>tf s</th>"
               "<th>step m</th><th>mass kg</th><th>height m</th><th>BMI</th><th>kcal</th></tr>\n");
    double ours = 0.0, ours_ten = 0.0, theirs = 0.0;
    int nours = 0, nten = 0;
    for (int i = 0; i < r->ncase + 2 * published; i++) {
        const table1_case *c = i < r->ncase ? &r->cases[i] : &r->cases[i == r->ncase ? 4 : 5];
        char dir[4200], status[64], cell[9][32];
        table1_case_dir(r->a, c->name, i >= r->ncase, dir, sizeof dir);
        table1_summary_status(dir, status, sizeof status);
        static const char *const keys[9] = {NULL, NULL, "speed", "final_time", "step_length",
                                            "body_mass", "height", "bmi", "marathon_kcal"};
        static const char *const f[9] = {"%.0f", "%.2f", "%.3f", "%.4f", "%.3f", "%.2f", "%.4f", "%.2f", "%.0f"};
        double v[9];
        int runs;
        for (int k = 2; k < 9; k++) v[k] = table1_summary_number(dir, keys[k]);
        table1_case_totals(dir, &v[0], &v[1], &runs); /* over every run, not the summary's last */
        v[1] /= 3600;
        for (int k = 0; k < 9; k++) table1_format(cell[k], sizeof cell[k], f[k], v[k]);
        if (runs > 1) snprintf(cell[1] + strlen(cell[1]), sizeof cell[1] - strlen(cell[1]), " (%d runs)", runs);
        if (isfinite(v[1])) {
            ours += v[1];
            nours++;
            if (i < r->ncase && !c->native) ours_ten += v[1], nten++;
        }
        if (i < r->ncase && !c->native) theirs += c->wall_h;
        const double authors[9] = {c->iterations, c->wall_h, c->v, c->tf, c->L, c->mass, c->h, c->bmi, c->kcal};
        fprintf(o, "<tr><td>%s%s</td><td>%s</td><td>%s</td><td>%s<br><small>%s</small></td>", c->name,
                i >= r->ncase ? " (published factors)" : "", c->authors_case,
                c->task == PREDICT_SPRINT ? "sprint" : "marathon", status, c->status);
        for (int k = 0; k < 9; k++) {
            char a[32];
            snprintf(a, sizeof a, f[k], authors[k]);
            fprintf(o, "<td>%s<br><small>%s</small></td>", cell[k], a);
        }
        fprintf(o, "</tr>\n");
    }
    fprintf(o, "</table>\n<p>Each cell: ours, the authors' below (spec 8; their kcal include the basal rate, "
               "as ours). Iterations and wall time of a resumed case are summed over its runs (Ipopt's time, from "
               "log.txt). Compute: %.2f h wall for %d of the ten cases here (this machine, one thread per solve) "
               "beside the authors' %.2f h for the ten (0.9-17.2 h each, 8 threads); %.2f h for all %d cases run "
               "here.</p>\n",
            ours_ten, nten, theirs, ours, nours);
    fprintf(o, "<p>Starting points: spec 6.7's guess, except");
    for (int i = 0, n = 0; i < r->ncase; i++) {
        const table1_case *c = &r->cases[i];
        const char *from = table1_guess_from(c);
        if (from) fprintf(o, "%s %s from %s's solution", n++ ? "," : "", c->name, from);
    }
    fprintf(o, " (each case's summary.json: <code>initial_guess</code>).</p>\n");
}

/* ---- optimal factors ------------------------------------------------------------- */
static void factors_table(const report *r, const char *name, int k, const double *factors)
{
    const msk_model *g = r->g;
    FILE *o = r->o;
    char dir[4200];
    table1_case_dir(r->a, name, 0, dir, sizeof dir);
    fprintf(o, "<h3>%s (authors' case %s)</h3>\n<table>\n<tr><th>group</th><th>x ours</th><th>x authors</th>"
               "<th>y ours</th><th>y authors</th><th>z ours</th><th>z authors</th></tr>\n",
            name, find_case(r, name)->authors_case);
    for (int grp = 0; grp < TABLE1_NGROUP; grp++) {
        int b = msk_model_body(g, table1_group_bodies(grp)[0]);
        fprintf(o, "<tr><td>%s</td>", group_names[grp]);
        for (int ax = 0; ax < 3; ax++) {
            if (factors && b >= 0) fprintf(o, "<td>%.4f</td>", factors[3 * b + ax]);
            else fprintf(o, "<td>-</td>");
            fprintf(o, "<td>%.4f</td>", authors_factors[k][grp][ax]);
        }
        fprintf(o, "</tr>\n");
    }
    double mass = table1_summary_number(dir, "body_mass"), h = table1_summary_number(dir, "height");
    double bmi = table1_summary_number(dir, "bmi");
    const table1_case *c = find_case(r, name);
    char cell[4][32];
    table1_format(cell[0], sizeof cell[0], "%.4f", mass / 75.2);
    table1_format(cell[1], sizeof cell[1], "%.2f", mass);
    table1_format(cell[2], sizeof cell[2], "%.4f", h);
    table1_format(cell[3], sizeof cell[3], "%.2f", bmi);
    fprintf(o, "</table>\n<p>k_mass %s (authors %.4f), mass %s kg (%.2f), height %s m (%.4f), BMI %s (%.2f).</p>\n",
            cell[0], authors_k_mass[k], cell[1], c->mass, cell[2], c->h, cell[3], c->bmi);
}

/* Factors (nbody x 3) of a finished shape case, or NULL. */
static double *case_factors(const report *r, const char *name)
{
    char path[4300];
    finished_file(r, name, "scales.tsv", path, sizeof path);
    if (!path[0]) return NULL;
    double *f = malloc(sizeof *f * 3 * (size_t)r->g->nbody);
    msk_error err;
    if (f && msk_scale_read_tsv(r->g, path, f, &err)) {
        free(f);
        f = NULL;
    }
    return f;
}

static void authors_body_factors(const msk_model *g, int k, double *f)
{
    for (int i = 0; i < 3 * g->nbody; i++) f[i] = 1.0;
    for (int grp = 0; grp < TABLE1_NGROUP; grp++)
        for (const char *const *b = table1_group_bodies(grp); *b; b++) {
            int i = msk_model_body(g, *b);
            if (i >= 0) memcpy(f + 3 * i, authors_factors[k][grp], sizeof(double) * 3);
        }
}

/* ---- the bodies drawn -------------------------------------------------------------- */
/* Segments parent origin -> child origin of the scaled model at the default
 * pose, feet on y = 0, as one polyline with NaN gaps: x[] along the view's
 * horizontal axis (ground x: sagittal, ground z: frontal), y[] vertical. */
static int body_lines(const msk_model *g, const double *factors, int axis, double *x, double *y, msk_error *err)
{
    msk_model *s = msk_scale(g, factors, -1.0, err);
    if (!s) return -1;
    msk_data *d = msk_data_create(s);
    if (!d) {
        msk_model_destroy(s);
        msk_error_set(err, "out of memory");
        return -1;
    }
    msk_data_default_pose(s, d);
    msk_kinematics(s, d);
    double ymin = INFINITY;
    for (int b = 1; b < s->nbody; b++) ymin = fmin(ymin, d->body_pos[3 * b + 1]);
    int n = 0;
    for (int b = 1; b < s->nbody; b++) {
        int p = s->bodies[b].parent;
        if (p < 1) continue;
        const double *pp = d->body_pos + 3 * p, *pb = d->body_pos + 3 * b;
        x[n] = pp[axis], y[n++] = pp[1] - ymin;
        x[n] = pb[axis], y[n++] = pb[1] - ymin;
        x[n] = NAN, y[n++] = NAN;
    }
    msk_data_destroy(d);
    msk_model_destroy(s);
    return n;
}

static int bodies_figure(const report *r, double *const f[4], const char *const labels[4], const char *png,
                         int axis, msk_error *err)
{
    const msk_model *g = r->g;
    size_t cap = 3 * (size_t)g->nbody;
    double *buf = malloc(sizeof(double) * 2 * cap * 4);
    if (!buf) return msk_error_set(err, "out of memory");
    msk_plot_series s[4];
    int ns = 0, st = MSK_OK;
    for (int k = 0; k < 4 && st == MSK_OK; k++) {
        if (!f[k]) continue;
        double *x = buf + 2 * cap * ns, *y = x + cap;
        int n = body_lines(g, f[k], axis, x, y, err);
        if (n < 0) st = MSK_FAIL;
        else s[ns++] = (msk_plot_series){labels[k], n, x, y, k == 3};
    }
    if (st == MSK_OK)
        st = msk_plot_lines(png, axis == 0 ? "bodies at the default pose, side view (joint centres)"
                                           : "bodies at the default pose, front view (joint centres)",
                            axis == 0 ? "forward (m)" : "lateral (m)", "height above the lowest joint (m)", ns, s,
                            err);
    free(buf);
    return st;
}

static int bodies_section(const report *r, msk_error *err)
{
    const msk_model *g = r->g;
    double *generic = malloc(sizeof(double) * 3 * g->nbody), *sprint = case_factors(r, "sim3");
    double *marathon = case_factors(r, "sim4"), *authors = malloc(sizeof(double) * 3 * g->nbody);
    int st = generic && authors ? MSK_OK : msk_error_set(err, "out of memory");
    for (int i = 0; generic && i < 3 * g->nbody; i++) generic[i] = 1.0;
    FILE *o = r->o;
    fprintf(o, "<h2>Optimal segment factors (sim3, sim4)</h2>\n");
    if (st == MSK_OK) {
        factors_table(r, "sim3", 0, sprint);
        factors_table(r, "sim4", 1, marathon);
    }
    for (int k = 0; k < 2 && st == MSK_OK; k++) {
        double *mine = k ? marathon : sprint;
        authors_body_factors(g, k, authors);
        double *f[4] = {generic, mine, NULL, authors};
        const char *labels[4] = {"generic", k ? "sim4, marathon-optimised (ours)" : "sim3, sprint-optimised (ours)",
                                 NULL, k ? "authors' case 14" : "authors' case 12"};
        for (int axis = 0; axis < 3 && st == MSK_OK; axis += 2) {
            char png[4300], file[64];
            snprintf(file, sizeof file, "bodies_%s_%s.png", k ? "marathon" : "sprint", axis ? "front" : "side");
            snprintf(png, sizeof png, "%s/%s", r->a->out_dir, file);
            st = bodies_figure(r, f, labels, png, axis, err);
            if (st == MSK_OK) fprintf(o, "<img src=\"%s\" width=\"480\">\n", file);
        }
        if (!mine) fprintf(o, "<p>%s has not finished: generic and the authors' body only.</p>\n", k ? "sim4" : "sim3");
    }
    free(generic);
    free(sprint);
    free(marathon);
    free(authors);
    return st;
}

/* ---- volume factors ---------------------------------------------------------------- */
static int volumes_section(const report *r, msk_error *err)
{
    const msk_model *g = r->g;
    int nright = 0;
    for (int i = 0; i < g->nmuscle; i++) {
        const char *n = MSK_NAME(g, g->muscles[i].name);
        nright += strlen(n) > 2 && !strcmp(n + strlen(n) - 2, "_r");
    }
    const char **names = malloc(sizeof *names * (size_t)(nright + 1));
    double *values = malloc(sizeof *values * 4 * (size_t)(nright + 1)), *c_m = malloc(sizeof *c_m * g->nmuscle);
    int st = names && values && c_m ? MSK_OK : msk_error_set(err, "out of memory");
    const char *cases[2] = {"sim7", "sim8"};
    const volume_entry *authors[2] = {authors_sim7, authors_sim8};
    int have[2] = {0, 0};
    for (int k = 0; k < 2 && st == MSK_OK; k++) {
        char path[4300];
        finished_file(r, cases[k], "volumes.tsv", path, sizeof path);
        msk_error e;
        have[k] = path[0] && !cap_read_volumes(g, path, c_m, &e);
        int j = 0;
        for (int i = 0; i < g->nmuscle; i++) {
            const char *n = MSK_NAME(g, g->muscles[i].name);
            if (!(strlen(n) > 2 && !strcmp(n + strlen(n) - 2, "_r"))) continue;
            names[j] = n;
            values[(2 * k) * nright + j] = have[k] ? c_m[i] : NAN;
            values[(2 * k + 1) * nright + j] = authors_volume(authors[k], n);
            j++;
        }
    }
    FILE *o = r->o;
    fprintf(o, "<h2>Optimal volume factors (sim7 sprint, sim8 marathon)</h2>\n");
    if (st == MSK_OK) {
        static const char *const groups[4] = {"sim7 (ours)", "authors' case 18", "sim8 (ours)", "authors' case 17"};
        char png[4300];
        snprintf(png, sizeof png, "%s/volume_factors.png", r->a->out_dir);
        st = msk_plot_bars(png, "volume factors c_m (left = right), sprint vs marathon", "c_m", nright, names, 4,
                           groups, values, 0, NULL, NULL, err);
        if (st == MSK_OK) fprintf(o, "<img src=\"volume_factors.png\" width=\"100%%\">\n");
        for (int k = 0; k < 2; k++)
            if (!have[k]) fprintf(o, "<p>%s has not finished: the authors' factors only.</p>\n", cases[k]);
    }
    free(names);
    free(values);
    free(c_m);
    return st;
}

/* ---- the surrogate check ------------------------------------------------------------ */
/* sim3/sim4 on the networks beside their re-solve on the native geometry:
 * how far speed, energy, body and factors move. */
static void surrogate_section(const report *r)
{
    static const char *const keys[7] = {"speed", "final_time", "step_length", "marathon_kcal", "body_mass", "bmi",
                                        "objective"};
    static const char *const labels[7] = {"speed (m/s)", "tf (s)", "step (m)", "marathon kcal", "mass (kg)", "BMI",
                                          "objective"};
    FILE *o = r->o;
    fprintf(o, "<h2>Surrogate effect: the networks against the native geometry</h2>\n<p>sim3 and sim4 re-solved "
               "with the scaled model's exact l_mt and moment arms (<code>--geometry native</code>), warm-started "
               "from their network solutions, same bounds.</p>\n<table>\n<tr><th></th><th>sim3</th>"
               "<th>sim3_native</th><th>sim4</th><th>sim4_native</th></tr>\n");
    static const char *const names[4] = {"sim3", "sim3_native", "sim4", "sim4_native"};
    double *f[4];
    for (int k = 0; k < 4; k++) f[k] = case_factors(r, names[k]);
    for (int q = 0; q < 7; q++) {
        fprintf(o, "<tr><td>%s</td>", labels[q]);
        for (int k = 0; k < 4; k++) {
            char dir[4200], cell[32];
            table1_case_dir(r->a, names[k], 0, dir, sizeof dir);
            table1_format(cell, sizeof cell, "%.4f", table1_summary_number(dir, keys[q]));
            fprintf(o, "<td>%s</td>", cell);
        }
        fprintf(o, "</tr>\n");
    }
    for (int grp = 0; grp < TABLE1_NGROUP; grp++) {
        int b = msk_model_body(r->g, table1_group_bodies(grp)[0]);
        fprintf(o, "<tr><td>%s x y z</td>", group_names[grp]);
        for (int k = 0; k < 4; k++) {
            if (f[k] && b >= 0)
                fprintf(o, "<td>%.3f %.3f %.3f</td>", f[k][3 * b], f[k][3 * b + 1], f[k][3 * b + 2]);
            else
                fprintf(o, "<td>-</td>");
        }
        fprintf(o, "</tr>\n");
    }
    fprintf(o, "</table>\n<p>A case that has not finished shows its summary so far or \"-\".</p>\n");
    for (int k = 0; k < 4; k++) free(f[k]);
}

/* ---- gaits ------------------------------------------------------------------------- */
/* One joint angle over the cycle (%) of each case's motion.mot (degrees as
 * in the file). */
static int gait_figure(const report *r, const char *const cases[3], const char *coord, const char *png,
                       msk_error *err)
{
    msk_plot_series s[3];
    msk_motion *mo[3] = {NULL, NULL, NULL};
    double *buf[3] = {NULL, NULL, NULL};
    int ns = 0, st = MSK_OK;
    for (int k = 0; k < 3 && st == MSK_OK; k++) {
        char path[4300];
        finished_file(r, cases[k], "motion.mot", path, sizeof path);
        msk_error e;
        if (!path[0] || !(mo[k] = msk_motion_read(path, NULL, &e))) continue;
        int c = msk_motion_column(mo[k], coord);
        if (c < 0) continue;
        int n = mo[k]->nrow;
        if (!(buf[k] = malloc(sizeof(double) * 2 * n))) {
            st = msk_error_set(err, "out of memory");
            break;
        }
        double t0 = mo[k]->time[0], T = msk_motion_duration(mo[k]);
        for (int i = 0; i < n; i++) {
            buf[k][i] = 100.0 * (mo[k]->time[i] - t0) / T;
            buf[k][n + i] = mo[k]->values[(size_t)i * mo[k]->ncol + c];
        }
        s[ns++] = (msk_plot_series){cases[k], n, buf[k], buf[k] + n, 0};
    }
    char title[128];
    snprintf(title, sizeof title, "%s over the full gait cycle", coord);
    if (st == MSK_OK) st = msk_plot_lines(png, title, "gait cycle (%)", "angle (deg)", ns, s, err);
    for (int k = 0; k < 3; k++) {
        msk_motion_destroy(mo[k]);
        free(buf[k]);
    }
    return st;
}

static int gaits_section(const report *r, msk_error *err)
{
    static const char *const sets[2][3] = {{"sim1", "sim3", "sim7"}, {"sim2", "sim4", "sim8"}};
    static const char *const coords[3] = {"hip_flexion_r", "knee_angle_r", "ankle_angle_r"};
    FILE *o = r->o;
    fprintf(o, "<h2>Gait of each optimum against the generic body</h2>\n<p>sim1/sim2 generic, sim3/sim4 "
               "optimised segments, sim7/sim8 optimised volumes; a case that has not finished is left out.</p>\n");
    int st = MSK_OK;
    for (int t = 0; t < 2 && st == MSK_OK; t++)
        for (int c = 0; c < 3 && st == MSK_OK; c++) {
            char file[96], png[4400];
            snprintf(file, sizeof file, "gait_%s_%s.png", t ? "marathon" : "sprint", coords[c]);
            snprintf(png, sizeof png, "%s/%s", r->a->out_dir, file);
            st = gait_figure(r, sets[t], coords[c], png, err);
            if (st == MSK_OK) fprintf(o, "<img src=\"%s\" width=\"480\">\n", file);
        }
    return st;
}

int table1_write_html(const table1_args *a, int published, msk_error *err)
{
    msk_model *g = msk_osim_read(a->model_path, err);
    if (!g) return MSK_FAIL;
    char path[4200];
    snprintf(path, sizeof path, "%s/table1.html", a->out_dir);
    FILE *o;
    msk_atomic_file *af = msk_atomic_open(path, &o, err);
    if (!af) {
        msk_model_destroy(g);
        return MSK_FAIL;
    }
    report r = {a, g, NULL, 0, o};
    r.cases = table1_cases(&r.ncase);
    fprintf(o, "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Table 1</title><style>"
               "body{font-family:sans-serif;max-width:1200px;margin:auto} table{border-collapse:collapse} "
               "td,th{border:1px solid #ccc;padding:3px 6px;text-align:right} small{color:#777}</style></head>"
               "<body>\n<h1>The paper's ten predictive simulations (Table 1)</h1>\n<p>Model %s, networks %s, "
               "mesh %d. Each case's own report: <code>CASE/report.html</code>.</p>\n",
            a->model_path, a->weights_dir, a->mesh);
    cases_table(&r, published);
    findings_section(&r);
    int st = bodies_section(&r, err);
    if (st == MSK_OK) st = volumes_section(&r, err);
    if (st == MSK_OK) st = gaits_section(&r, err);
    if (st == MSK_OK) table1_capacity_section(a, g, o);
    if (st == MSK_OK) surrogate_section(&r);
    fprintf(o, "</body></html>\n");
    if (st == MSK_OK) st = msk_atomic_commit(af, err);
    else msk_atomic_abort(af);
    msk_model_destroy(g);
    return st;
}
