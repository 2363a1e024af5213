/* plan.c - reading sampling plans: one directive per line, '#' comments.
 *
 *   models N
 *   factors LO HI                 every factor U(LO, HI)
 *   group NAME BODY [BODY ...]    bodies sharing one factor triple
 *   range COORD LO HI UNIT        UNIT deg, rad or m; COORD may end in '*'
 *   samples NCOORD COUNT          NCOORD 1, 2 or 3 (= 3 or more)
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/io.h"
#include "msk/tsv.h"
#include "msk/plan.h"

const char msk_plan_default_text[] =
    "# morphosim sampling plan: the paper's (2000 models, factors U(0.8, 1.2),\n"
    "# 18 bodies x 3 axes, running ranges of the reference implementation)\n"
    "models 2000\n"
    "factors 0.8 1.2\n"
    "group pelvis pelvis\n"
    "group torso torso\n"
    "group femur_r femur_r\n"
    "group tibia_r tibia_r\n"
    "group talus_r talus_r\n"
    "group calcn_r calcn_r\n"
    "group toes_r toes_r\n"
    "group humerus_r humerus_r\n"
    "group radiusulnar_r ulna_r radius_r\n"
    "group hand_r hand_r\n"
    "group femur_l femur_l\n"
    "group tibia_l tibia_l\n"
    "group talus_l talus_l\n"
    "group calcn_l calcn_l\n"
    "group toes_l toes_l\n"
    "group humerus_l humerus_l\n"
    "group radiusulnar_l ulna_l radius_l\n"
    "group hand_l hand_l\n"
    "range hip_flexion_* -30 70 deg\n"
    "range hip_adduction_* -20 20 deg\n"
    "range hip_rotation_* -20 35 deg\n"
    "range knee_angle_* -120 10 deg\n"
    "range ankle_angle_* -50 50 deg\n"
    "range subtalar_angle_* -35 35 deg\n"
    "range mtp_angle_* -10 60 deg\n"
    "range lumbar_extension -45 45 deg\n"
    "range lumbar_bending -45 45 deg\n"
    "range lumbar_rotation -45 45 deg\n"
    "samples 1 20000\n"
    "samples 2 82000\n"
    "samples 3 200000\n";

#define MAX_WORDS 64

typedef struct plan_reader {
    const char *file;   /* for messages */
    int line;
    int groups_replaced;
    const msk_model *m;
} plan_reader;

static int split_words(char *s, char **words)
{
    int n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(s, " \t\r", &save); tok && n < MAX_WORDS; tok = strtok_r(NULL, " \t\r", &save))
        words[n++] = tok;
    return n;
}

static int number(const plan_reader *r, const char *word, double *v, msk_error *err)
{
    if (msk_parse_double(word, v))
        return msk_error_set(err, "%s:%d: '%s' is not a finite number", r->file, r->line, word);
    return MSK_OK;
}

static int count(const plan_reader *r, const char *word, long *v, msk_error *err)
{
    double d;
    if (number(r, word, &d, err)) return MSK_FAIL;
    if (d < 1 || d > 1e9 || d != floor(d))
        return msk_error_set(err, "%s:%d: '%s' is not a count between 1 and 1e9", r->file, r->line, word);
    *v = (long)d;
    return MSK_OK;
}

static void drop_groups(msk_plan *p, int nbody)
{
    for (int g = 0; g < p->ngroup; g++) free(p->group_names[g]);
    p->ngroup = 0;
    for (int b = 0; b < nbody; b++) p->body_group[b] = -1;
}

static int add_group(plan_reader *r, msk_plan *p, char **w, int n, msk_error *err)
{
    if (n < 3) return msk_error_set(err, "%s:%d: group needs a name and at least one body", r->file, r->line);
    if (!r->groups_replaced) {
        drop_groups(p, r->m->nbody);
        r->groups_replaced = 1;
    }
    for (int g = 0; g < p->ngroup; g++)
        if (strcmp(p->group_names[g], w[1]) == 0)
            return msk_error_set(err, "%s:%d: group '%s' defined twice", r->file, r->line, w[1]);
    for (int i = 2; i < n; i++) {
        int b = msk_model_body(r->m, w[i]);
        if (b <= 0) return msk_error_set(err, "%s:%d: group '%s': unknown body '%s'", r->file, r->line, w[1], w[i]);
        if (p->body_group[b] >= 0)
            return msk_error_set(err, "%s:%d: body '%s' is already in group '%s'", r->file, r->line, w[i],
                                 p->group_names[p->body_group[b]]);
        p->body_group[b] = p->ngroup;
    }
    char **names = realloc(p->group_names, sizeof *names * (size_t)(p->ngroup + 1));
    if (!names) return msk_error_set(err, "out of memory");
    p->group_names = names;
    if (!(names[p->ngroup] = strdup(w[1]))) return msk_error_set(err, "out of memory");
    p->ngroup++;
    return MSK_OK;
}

static int name_matches(const char *pattern, const char *name)
{
    size_t n = strlen(pattern);
    if (n > 0 && pattern[n - 1] == '*') return strncmp(pattern, name, n - 1) == 0;
    return strcmp(pattern, name) == 0;
}

static int add_range(const plan_reader *r, msk_plan *p, char **w, int n, msk_error *err)
{
    double lo, hi, unit;
    if (n != 5) return msk_error_set(err, "%s:%d: expected 'range COORDINATE LO HI deg|rad|m'", r->file, r->line);
    if (number(r, w[2], &lo, err) || number(r, w[3], &hi, err)) return MSK_FAIL;
    if (strcmp(w[4], "deg") == 0) unit = acos(-1.0) / 180.0;
    else if (strcmp(w[4], "rad") == 0 || strcmp(w[4], "m") == 0) unit = 1.0;
    else return msk_error_set(err, "%s:%d: unit '%s' is not deg, rad or m", r->file, r->line, w[4]);
    if (!(lo < hi)) return msk_error_set(err, "%s:%d: range needs LO < HI", r->file, r->line);
    int matched = 0;
    for (int k = 0; k < r->m->ncoord; k++)
        if (name_matches(w[1], MSK_NAME(r->m, r->m->coords[k].name))) {
            p->range_lo[k] = lo * unit;
            p->range_hi[k] = hi * unit;
            p->has_range[k] = 1;
            matched++;
        }
    if (!matched) return msk_error_set(err, "%s:%d: no coordinate matches '%s'", r->file, r->line, w[1]);
    return MSK_OK;
}

static int directive(plan_reader *r, msk_plan *p, char **w, int n, msk_error *err)
{
    if (strcmp(w[0], "coordinate_rule") == 0 && n == 2) {
        if (strcmp(w[1], "ranges") == 0) p->topology_rule = MSK_TOPOLOGY_RANGES;
        else if (strcmp(w[1], "default-pose") == 0) p->topology_rule = MSK_TOPOLOGY_DEFAULT_POSE;
        else return msk_error_set(err, "%s:%d: coordinate_rule '%s' is not 'ranges' or 'default-pose'", r->file,
                                  r->line, w[1]);
        return MSK_OK;
    }
    if (strcmp(w[0], "models") == 0 && n == 2) {
        long v;
        if (count(r, w[1], &v, err)) return MSK_FAIL;
        if (v > 1000000) return msk_error_set(err, "%s:%d: at most 1000000 models", r->file, r->line);
        p->nmodel = (int)v;
        return MSK_OK;
    }
    if (strcmp(w[0], "factors") == 0 && n == 3) {
        if (number(r, w[1], &p->factor_lo, err) || number(r, w[2], &p->factor_hi, err)) return MSK_FAIL;
        if (!(p->factor_lo > 0 && p->factor_lo <= p->factor_hi))
            return msk_error_set(err, "%s:%d: factors need 0 < LO <= HI", r->file, r->line);
        return MSK_OK;
    }
    if (strcmp(w[0], "samples") == 0 && n == 3) {
        long k;
        if (count(r, w[1], &k, err)) return MSK_FAIL;
        if (k > 3) return msk_error_set(err, "%s:%d: samples NCOORD must be 1, 2 or 3", r->file, r->line);
        return count(r, w[2], &p->samples[k - 1], err);
    }
    if (strcmp(w[0], "group") == 0) return add_group(r, p, w, n, err);
    if (strcmp(w[0], "range") == 0) return add_range(r, p, w, n, err);
    return msk_error_set(err, "%s:%d: unknown or malformed directive '%s'", r->file, r->line, w[0]);
}

static int parse_text(plan_reader *r, msk_plan *p, char *text, msk_error *err)
{
    char *save = NULL;
    r->line = 0;
    for (char *line = text; line; line = save) {
        save = strchr(line, '\n');
        if (save) *save++ = '\0';
        r->line++;
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        char *words[MAX_WORDS];
        int n = split_words(line, words);
        if (n == MAX_WORDS) return msk_error_set(err, "%s:%d: too many words", r->file, r->line);
        if (n > 0 && directive(r, p, words, n, err)) return MSK_FAIL;
    }
    return MSK_OK;
}

static char *read_text(const char *path, msk_error *err)
{
    size_t size;
    char *buf = msk_read_file(path, &size, err);
    if (buf && strlen(buf) != size) {
        free(buf);
        msk_error_set(err, "%s: NUL byte in text", path);
        return NULL;
    }
    return buf;
}

/* The effective plan as plan-file text, stored in the dataset. */
static int write_text(msk_plan *p, const msk_model *m, msk_error *err)
{
    char *buf = NULL;
    size_t size = 0;
    FILE *f = open_memstream(&buf, &size);
    if (!f) return msk_error_set(err, "out of memory");
    fprintf(f, "models %d\nfactors %.17g %.17g\n", p->nmodel, p->factor_lo, p->factor_hi);
    for (int g = 0; g < p->ngroup; g++) {
        fprintf(f, "group %s", p->group_names[g]);
        for (int b = 1; b < m->nbody; b++)
            if (p->body_group[b] == g) fprintf(f, " %s", MSK_NAME(m, m->bodies[b].name));
        fputc('\n', f);
    }
    for (int k = 0; k < m->ncoord; k++)
        if (p->has_range[k])
            fprintf(f, "range %s %.17g %.17g %s\n", MSK_NAME(m, m->coords[k].name), p->range_lo[k], p->range_hi[k],
                    strcmp(msk_coordinate_unit(m, k), "m") == 0 ? "m" : "rad");
    for (int k = 0; k < 3; k++) fprintf(f, "samples %d %ld\n", k + 1, p->samples[k]);
    if (p->topology_rule == MSK_TOPOLOGY_DEFAULT_POSE) fputs("coordinate_rule default-pose\n", f);
    fclose(f);
    p->text = buf;
    return buf ? MSK_OK : msk_error_set(err, "out of memory");
}

/* 1 when every body and coordinate the built-in (paper's) plan names is in
 * m: then it is the base plan, else one derived from m. */
static int default_plan_fits(const msk_model *m)
{
    char *text = strdup(msk_plan_default_text), *save = NULL;
    int fits = text != NULL;
    for (char *line = text ? strtok_r(text, "\n", &save) : NULL; line && fits; line = strtok_r(NULL, "\n", &save)) {
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        char *w[MAX_WORDS];
        int n = split_words(line, w);
        if (n >= 3 && strcmp(w[0], "group") == 0)
            for (int i = 2; i < n; i++) fits &= msk_model_body(m, w[i]) > 0;
        if (n == 5 && strcmp(w[0], "range") == 0) {
            int matched = 0;
            for (int k = 0; k < m->ncoord; k++) matched |= name_matches(w[1], MSK_NAME(m, m->coords[k].name));
            fits &= matched;
        }
    }
    free(text);
    return fits;
}

/* The plan of a model the paper's plan does not fit: its defaults for
 * models, factors and samples; one factor group per body, named after it;
 * every unlocked, uncoupled coordinate sampled over the paper's running
 * range where it has one of those names, else over the model's own range. */
static void derive_plan(msk_plan *p, const msk_model *m, msk_error *err, int *status)
{
    plan_reader r = {"built-in plan", 0, 1, m};
    char *text = strdup(msk_plan_default_text);
    /* models, factors, samples of the built-in plan; groups and ranges below */
    char *save = NULL;
    for (char *line = text ? strtok_r(text, "\n", &save) : NULL; line && !*status; line = strtok_r(NULL, "\n", &save)) {
        r.line++;
        char *w[MAX_WORDS];
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        int n = split_words(line, w);
        if (n > 0 && strcmp(w[0], "group") != 0 && strcmp(w[0], "range") != 0) *status = directive(&r, p, w, n, err);
    }
    free(text);
    if (!text && !*status) *status = msk_error_set(err, "out of memory");
    for (int b = 1; b < m->nbody && !*status; b++) {
        char *names = NULL, **grown = realloc(p->group_names, sizeof *grown * (size_t)(p->ngroup + 1));
        if (grown) {
            p->group_names = grown;
            names = strdup(MSK_NAME(m, m->bodies[b].name));
        }
        if (!names) {
            *status = msk_error_set(err, "out of memory");
            break;
        }
        p->group_names[p->ngroup] = names;
        p->body_group[b] = p->ngroup++;
    }
    msk_plan_default_ranges(m, p->range_lo, p->range_hi);
    /* A coupler's dependent coordinate follows its independent one. */
    for (int k = 0; k < m->ncoord; k++) p->has_range[k] = !m->coords[k].locked && msk_model_coupler_of(m, k) < 0;
}

int msk_plan_load(msk_plan *p, const char *path, const msk_model *m, msk_error *err)
{
    memset(p, 0, sizeof *p);
    p->body_group = malloc(sizeof *p->body_group * (size_t)m->nbody);
    p->range_lo = calloc((size_t)m->ncoord + 1, sizeof *p->range_lo);
    p->range_hi = calloc((size_t)m->ncoord + 1, sizeof *p->range_hi);
    p->has_range = calloc((size_t)m->ncoord + 1, 1);
    char *text = strdup(msk_plan_default_text);
    if (!p->body_group || !p->range_lo || !p->range_hi || !p->has_range || !text) {
        free(text);
        return msk_error_set(err, "out of memory");
    }
    for (int b = 0; b < m->nbody; b++) p->body_group[b] = -1;
    plan_reader r = {"built-in plan", 0, 1, m};
    int status = MSK_OK;
    if (default_plan_fits(m)) status = parse_text(&r, p, text, err);
    else derive_plan(p, m, err, &status);
    free(text);
    if (status == MSK_OK && path) {
        text = read_text(path, err);
        plan_reader user = {path, 0, 0, m};
        status = text ? parse_text(&user, p, text, err) : MSK_FAIL;
        free(text);
    }
    return status ? MSK_FAIL : write_text(p, m, err);
}

void msk_plan_free(msk_plan *p)
{
    for (int g = 0; g < p->ngroup; g++) free(p->group_names[g]);
    free(p->group_names);
    free(p->body_group);
    free(p->range_lo);
    free(p->range_hi);
    free(p->has_range);
    free(p->text);
    memset(p, 0, sizeof *p);
}

int msk_plan_set_models(msk_plan *p, const msk_model *m, int nmodel, msk_error *err)
{
    p->nmodel = nmodel;
    free(p->text);
    p->text = NULL;
    return write_text(p, m, err);
}

long msk_plan_samples(const msk_plan *p, int ncoord)
{
    return p->samples[ncoord >= 3 ? 2 : (ncoord < 1 ? 0 : ncoord - 1)];
}

/* Pose ranges of the topology rule: the plan's, else the model's own. */
void msk_plan_coordinate_ranges(const msk_plan *p, const msk_model *m, double *lo, double *hi)
{
    for (int k = 0; k < m->ncoord; k++) {
        lo[k] = p && p->has_range[k] ? p->range_lo[k] : m->coords[k].range[0];
        hi[k] = p && p->has_range[k] ? p->range_hi[k] : m->coords[k].range[1];
        if (m->coords[k].locked) lo[k] = hi[k] = m->coords[k].default_value;
    }
}

void msk_plan_default_ranges(const msk_model *m, double *lo, double *hi)
{
    msk_plan_coordinate_ranges(NULL, m, lo, hi);
    char *text = strdup(msk_plan_default_text), *save = NULL;
    for (char *line = text ? strtok_r(text, "\n", &save) : NULL; line; line = strtok_r(NULL, "\n", &save)) {
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        char *w[MAX_WORDS];
        if (split_words(line, w) != 5 || strcmp(w[0], "range") != 0) continue;
        double unit = strcmp(w[4], "deg") == 0 ? acos(-1.0) / 180.0 : 1.0, a, b;
        if (msk_parse_double(w[2], &a) || msk_parse_double(w[3], &b)) continue;
        for (int k = 0; k < m->ncoord; k++)
            if (name_matches(w[1], MSK_NAME(m, m->coords[k].name))) {
                lo[k] = a * unit;
                hi[k] = b * unit;
            }
    }
    free(text);
}

int msk_plan_topology(const msk_plan *p, msk_model *m, msk_error *err)
{
    double *lo = malloc(sizeof *lo * 2 * ((size_t)m->ncoord + 1));
    if (!lo) return msk_error_set(err, "out of memory");
    double *hi = lo + m->ncoord + 1;
    msk_plan_coordinate_ranges(p, m, lo, hi);
    int status = msk_path_topology_rule(m, p->topology_rule, lo, hi, err);
    free(lo);
    return status;
}
