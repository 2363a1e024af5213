/* report.c - vetted.json, summary.json, audit.tsv and index.html. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "msk/io.h"
#include "msk/json.h"
#include "report.h"

int report_write_file(const char *path, int (*writer)(const report_context *, FILE *),
                      const report_context *c, msk_error *err)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f) return msk_error_set(err, "%s: cannot write: %s", tmp, strerror(errno));
    int bad = writer(c, f);
    bad |= ferror(f);
    if (fclose(f) != 0) bad = 1;
    if (bad || rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        return msk_error_set(err, "%s: cannot write: %s", path, strerror(e));
    }
    return MSK_OK;
}

static const char *muscle_name(const report_context *c, const audit_muscle *a)
{
    return MSK_NAME(c->model, c->model->muscles[a->muscle].name);
}

static const char *coord_name(const report_context *c, const audit_muscle *a, int k)
{
    const msk_muscle *mu = &c->model->muscles[a->muscle];
    return MSK_NAME(c->model, c->model->coords[c->model->muscle_coords[mu->coord_adr + k]].name);
}

/* {"rmse_mm": .., "max_mm": .., ...} */
static void json_stats(FILE *f, const audit_stats *s)
{
    fputs("{\"n\": ", f);
    fprintf(f, "%lld", (long long)s->n);
    fputs(", \"rmse_mm\": ", f);
    msk_json_number(f, 1e3 * s->rmse);
    fputs(", \"max_mm\": ", f);
    msk_json_number(f, 1e3 * s->max);
    fputs(", \"p95_mm\": ", f);
    msk_json_number(f, 1e3 * s->p95);
    fputs(", \"p99_mm\": ", f);
    msk_json_number(f, 1e3 * s->p99);
    fputs(", \"share_under_1mm\": ", f);
    msk_json_number(f, s->share_under_1mm);
    fprintf(f, ", \"near_switch\": {\"n\": %lld, \"rmse_mm\": ", (long long)s->n_switch);
    msk_json_number(f, 1e3 * s->rmse_switch);
    fputs(", \"max_mm\": ", f);
    msk_json_number(f, 1e3 * s->max_switch);
    fputs("}}", f);
}

static void json_length_and_moments(const report_context *c, FILE *f, const audit_muscle *a,
                                    const audit_stats *length, const audit_stats *moment)
{
    fputs("\"length\": ", f);
    json_stats(f, length);
    fputs(", \"moment_arms\": {", f);
    for (int k = 0; k < a->meta.ncoord; k++) {
        fputs(k ? ", " : "", f);
        msk_json_string(f, coord_name(c, a, k));
        fputs(": ", f);
        json_stats(f, &moment[k]);
    }
    fputs("}", f);
}

/* The input most often the worst one outside the domain, or NULL. */
static const char *most_outside(const audit_muscle *a)
{
    int best = -1;
    for (int i = 0; i < a->meta.nin; i++)
        if (a->outside_by_input[i] > 0 && (best < 0 || a->outside_by_input[i] > a->outside_by_input[best])) best = i;
    return best >= 0 ? a->meta.in_names[best] : NULL;
}

/* All test samples, then the motion rows alone; samples outside the
 * training domain. */
static void json_muscle_metrics(const report_context *c, FILE *f, const audit_muscle *a)
{
    json_length_and_moments(c, f, a, &a->length, a->moment);
    fputs(", \"along_motions\": {", f);
    json_length_and_moments(c, f, a, &a->length_motion, a->moment_motion);
    fprintf(f, "}, \"outside_domain\": {\"samples\": %lld, \"along_motions\": %lld, \"mostly\": ",
            (long long)a->outside, (long long)a->outside_motion);
    const char *worst = most_outside(a);
    if (worst) msk_json_string(f, worst);
    else fputs("null", f);
    fputs("}", f);
}

/* "domain": {"inputs": [...], "lo": [...], "hi": [...]}: the training domain. */
static void json_domain(FILE *f, const msk_weights_meta *m)
{
    fputs("\"domain\": {\"inputs\": [", f);
    for (int i = 0; i < m->nin; i++) {
        fputs(i ? ", " : "", f);
        msk_json_string(f, m->in_names[i]);
    }
    const double *v[2] = {m->domain_lo, m->domain_hi};
    for (int k = 0; k < 2; k++) {
        fputs(k ? "], \"hi\": [" : "], \"lo\": [", f);
        for (int i = 0; i < m->nin; i++) {
            fputs(i ? ", " : "", f);
            fprintf(f, "%.17g", v[k][i]);
        }
    }
    fputs("]}", f);
}

static int write_vetted(const report_context *c, FILE *f)
{
    const audit_result *r = c->audit;
    fputs("{\n  \"format\": \"morphosim-vetted-networks\", \"format_version\": 1,\n  \"program_version\": ", f);
    msk_json_string(f, MSK_VERSION);
    fputs(",\n  \"model_file\": ", f);
    msk_json_string(f, msk_file_name(c->model_path));
    fputs(", \"model_sha256\": ", f);
    msk_json_string(f, c->model_sha256);
    fprintf(f, ",\n  \"thresholds_mm\": {\"length_rmse\": %.6g, \"moment_arm_rmse\": %.6g},\n",
            1e3 * c->config->length_threshold, 1e3 * c->config->moment_threshold);
    fprintf(f, "  \"test\": {\"seed\": %llu, \"models\": %d, \"poses_per_model\": %d},\n",
            (unsigned long long)c->config->seed, r->nmodel, c->config->poses_per_model);
    fputs("  \"muscles\": [", f);
    int first = 1;
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        if (!a->pass) continue;
        fputs(first ? "\n    {" : ",\n    {", f);
        first = 0;
        fputs("\"muscle\": ", f);
        msk_json_string(f, muscle_name(c, a));
        fputs(", \"file\": ", f);
        char file[512];
        snprintf(file, sizeof file, "%s.h5", muscle_name(c, a));
        msk_json_string(f, file);
        fputs(", \"sha256\": ", f);
        msk_json_string(f, a->weights_sha256);
        fputs(", \"dataset_file\": ", f);
        msk_json_string(f, a->meta.dataset_file);
        fputs(", \"dataset_sha256\": ", f);
        msk_json_string(f, a->meta.dataset_sha256);
        fputs(", \"samples_sha256\": ", f);
        msk_json_string(f, a->meta.samples_sha256);
        fputs(", ", f);
        json_domain(f, &a->meta);
        fputs(", ", f);
        json_muscle_metrics(c, f, a);
        fputs("}", f);
    }
    fputs("\n  ],\n  \"failed\": [", f);
    first = 1;
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        if (a->pass) continue;
        fputs(first ? "\n    {" : ",\n    {", f);
        first = 0;
        fputs("\"muscle\": ", f);
        msk_json_string(f, muscle_name(c, a));
        fputs(", \"reason\": ", f);
        msk_json_string(f, a->reason);
        fputs("}", f);
    }
    fputs("\n  ]\n}\n", f);
    return 0;
}

int report_vetted(const report_context *c, msk_error *err)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/vetted.json", c->weights_dir);
    return report_write_file(path, write_vetted, c, err);
}

static int write_summary(const report_context *c, FILE *f)
{
    const audit_result *r = c->audit;
    int passed = 0;
    for (int i = 0; i < r->nmuscle; i++) passed += r->muscles[i].pass;
    fputs("{\n  \"model_file\": ", f);
    msk_json_string(f, msk_file_name(c->model_path));
    fputs(", \"weights\": ", f);
    msk_json_string(f, msk_file_name(c->weights_dir));
    fprintf(f, ",\n  \"muscles\": %d, \"passed\": %d, \"test_models\": %d, \"samples_per_muscle\": %lld, "
               "\"motion_samples_per_muscle\": %lld,\n",
            r->nmuscle, passed, r->nmodel, (long long)r->samples, (long long)r->motion_samples);
    fputs("  \"static_audit\": [", f);
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        fputs(i ? ",\n    {" : "\n    {", f);
        fputs("\"muscle\": ", f);
        msk_json_string(f, muscle_name(c, a));
        fprintf(f, ", \"pass\": %s", a->pass ? "true" : "false");
        if (!a->pass) {
            fputs(", \"reason\": ", f);
            msk_json_string(f, a->reason);
        }
        if (a->have_network) {
            fputs(", ", f);
            json_muscle_metrics(c, f, a);
            fputs(", \"mirror_max_mm\": {\"length\": ", f);
            msk_json_number(f, a->twin >= 0 ? 1e3 * a->mirror_length : NAN);
            fputs(", \"moment_arm\": ", f);
            msk_json_number(f, a->twin >= 0 ? 1e3 * a->mirror_moment : NAN);
            fputs("}", f);
        }
        fputs("}", f);
    }
    fputs("\n  ]\n}\n", f);
    return 0;
}

static int write_tsv(const report_context *c, FILE *f)
{
    const audit_result *r = c->audit;
    fputs("muscle\tpass\tl_rmse_mm\tl_max_mm\tl_p99_mm\tl_share_under_1mm\tcoordinate\tr_rmse_mm\tr_max_mm\tr_p99_mm\t"
          "r_share_under_1mm\tnear_switch_samples\tl_rmse_near_switch_mm\tmirror_l_max_mm\toutside_domain\t"
          "outside_domain_motions\treason\n", f);
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        int nc = a->have_network ? a->meta.ncoord : 0;
        for (int k = 0; k < (nc ? nc : 1); k++) {
            const audit_stats *m = nc ? &a->moment[k] : NULL;
            fprintf(f, "%s\t%s\t%.4f\t%.4f\t%.4f\t%.4f\t%s\t%.4f\t%.4f\t%.4f\t%.4f\t%lld\t%.4f\t%.4f\t%lld\t%lld\t%s\n",
                    muscle_name(c, a), a->pass ? "yes" : "no", 1e3 * a->length.rmse, 1e3 * a->length.max,
                    1e3 * a->length.p99, a->length.share_under_1mm, nc ? coord_name(c, a, k) : "-",
                    m ? 1e3 * m->rmse : 0.0, m ? 1e3 * m->max : 0.0, m ? 1e3 * m->p99 : 0.0,
                    m ? m->share_under_1mm : 0.0, (long long)a->length.n_switch, 1e3 * a->length.rmse_switch,
                    a->twin >= 0 ? 1e3 * a->mirror_length : 0.0, (long long)a->outside, (long long)a->outside_motion,
                    a->reason);
        }
    }
    return 0;
}

int report_summary(const report_context *c, msk_error *err)
{
    char path[4200];
    mkdir(c->out_dir, 0777);
    snprintf(path, sizeof path, "%s/summary.json", c->out_dir);
    if (report_write_file(path, write_summary, c, err)) return MSK_FAIL;
    snprintf(path, sizeof path, "%s/audit.tsv", c->out_dir);
    return report_write_file(path, write_tsv, c, err);
}

static void html_escape(FILE *f, const char *s)
{
    for (; *s; s++) {
        if (*s == '<') fputs("&lt;", f);
        else if (*s == '>') fputs("&gt;", f);
        else if (*s == '&') fputs("&amp;", f);
        else fputc(*s, f);
    }
}

/* How many test samples lie outside the networks' training domains: the
 * corner models sit on its edge (inside), motion rows can leave the
 * sampled pose ranges. */
static void outside_paragraph(const report_context *c, FILE *f)
{
    int64_t all, motion;
    int muscles;
    audit_outside_totals(c->audit, &all, &motion, &muscles);
    fprintf(f, "<p>Outside the training domain (an input beyond the range it was sampled from, recorded in each "
               "network file): %lld samples of %d muscles, %lld of them along the motions. They are included in the "
               "statistics: a network used there extrapolates.</p>\n",
            (long long)all, muscles, (long long)motion);
}

static int write_html(const report_context *c, FILE *f)
{
    const audit_result *r = c->audit;
    int passed = 0;
    for (int i = 0; i < r->nmuscle; i++) passed += r->muscles[i].pass;
    fputs("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>morphosim validation</title>\n"
          "<style>body{font-family:sans-serif;margin:2em;max-width:80em}table{border-collapse:collapse;font-size:90%}"
          "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#eee}td.l{text-align:left}"
          ".fail{background:#fdd}.pass{background:#efe}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}</style>"
          "</head><body>\n<h1>Validation of the surrogate networks</h1>\n<p>Model: <code>", f);
    html_escape(f, msk_file_name(c->model_path));
    fputs("</code>, networks: <code>", f);
    html_escape(f, msk_file_name(c->weights_dir));
    fprintf(f, "</code>.</p>\n<p><b>%d of %d muscles pass</b> (l_mt RMSE &le; %.3g mm and every moment-arm RMSE &le; %.3g mm) "
               "on %d test models never used in training (the generic model, uniform 0.85 and 1.15, 8 corner models "
               "at 0.8/1.2, %d random models with seed %llu) x %d random poses in the sampling ranges: %lld samples per "
               "muscle. Samples within 1&deg; of a conditional path point's switch are counted apart: the path jumps "
               "there and a smooth network cannot follow.</p>\n",
            passed, r->nmuscle, 1e3 * c->config->length_threshold, 1e3 * c->config->moment_threshold, r->nmodel,
            c->config->test_models, (unsigned long long)c->config->seed, c->config->poses_per_model,
            (long long)r->samples);
    outside_paragraph(c, f);
    if (c->dynamics_html) fputs(c->dynamics_html, f);
    if (c->skeleton_html) fputs(c->skeleton_html, f);
    const figure_list *figs = c->figures;
    for (int i = 0; figs && i < figs->n; i++) {
        fputs(i ? "" : "<h2>Plots</h2>\n", f);
        fputs("<figure><img src=\"", f);
        html_escape(f, figs->items[i].file);
        fputs("\" alt=\"", f);
        html_escape(f, figs->items[i].file);
        fputs("\"><figcaption>", f);
        html_escape(f, figs->items[i].caption);
        fputs("</figcaption></figure>\n", f);
    }
    fputs("<h2>Static audit per muscle</h2>\n<table><tr><th>muscle</th><th>pass</th>"
          "<th>l_mt RMSE (mm)</th><th>l_mt max (mm)</th><th>l_mt p99 (mm)</th><th>coordinate</th><th>R RMSE (mm)</th>"
          "<th>R max (mm)</th><th>R p99 (mm)</th><th>R share &lt; 1 mm</th><th>near switch: n, l_mt RMSE (mm)</th>"
          "<th>mirror max (mm)</th><th>outside domain: all, motions</th><th>reason</th></tr>\n", f);
    for (int i = 0; i < r->nmuscle; i++) {
        const audit_muscle *a = &r->muscles[i];
        int nc = a->have_network ? a->meta.ncoord : 0;
        for (int k = 0; k < (nc ? nc : 1); k++) {
            const audit_stats *m = nc ? &a->moment[k] : NULL;
            fprintf(f, "<tr class=\"%s\"><td class=\"l\">", a->pass ? "pass" : "fail");
            html_escape(f, muscle_name(c, a));
            fprintf(f, "</td><td>%s</td><td>%.3f</td><td>%.3f</td><td>%.3f</td><td class=\"l\">%s</td>"
                       "<td>%.3f</td><td>%.3f</td><td>%.3f</td><td>%.1f%%</td><td>%lld, %.3f</td><td>%.3f</td><td>%lld, %lld</td>"
                       "<td class=\"l\">",
                    a->pass ? "yes" : "no", 1e3 * a->length.rmse, 1e3 * a->length.max, 1e3 * a->length.p99,
                    nc ? coord_name(c, a, k) : "-", m ? 1e3 * m->rmse : 0.0, m ? 1e3 * m->max : 0.0,
                    m ? 1e3 * m->p99 : 0.0, m ? 100 * m->share_under_1mm : 0.0, (long long)a->length.n_switch,
                    1e3 * a->length.rmse_switch, a->twin >= 0 ? 1e3 * a->mirror_length : 0.0,
                    (long long)a->outside, (long long)a->outside_motion);
            html_escape(f, a->reason);
            fputs("</td></tr>\n", f);
        }
    }
    fputs("</table>\n</body></html>\n", f);
    return 0;
}

int report_html(const report_context *c, msk_error *err)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/index.html", c->out_dir);
    return report_write_file(path, write_html, c, err);
}
