/* muscle_params.c - a scaled model's muscle parameters as in the paper
 * (reference-implementation.md, "Muscle parameters as a function of
 * scaling"; capacity.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "msk/kinematics.h"
#include "msk/muscle_scaling.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "msk/tsv.h"

double cap_height(const msk_model *m)
{
    int hum = msk_model_body(m, "humerus_r"), toes = msk_model_body(m, "toes_r");
    if (hum < 0 || toes < 0) return NAN;
    msk_data *d = msk_data_create(m);
    if (!d) return NAN;
    msk_data_default_pose(m, d);
    msk_kinematics(m, d);
    double h = 1.30 * (d->body_pos[3 * hum + 1] - d->body_pos[3 * toes + 1]);
    msk_data_destroy(d);
    return h;
}

/* l_mt of every muscle at q = 0 by the reference geometry. */
static int lengths_at_zero(const msk_model *m, double *l, msk_error *err)
{
    msk_data *d = msk_data_create(m);
    if (!d) return msk_error_set(err, "out of memory");
    memset(d->q, 0, sizeof *d->q * (size_t)m->ncoord);
    msk_geometry(m, d);
    memcpy(l, d->length, sizeof *l * (size_t)m->nmuscle);
    msk_data_destroy(d);
    return MSK_OK;
}

/* Spec 3.2's parameters of every muscle for one lambda (core computes them:
 * msk_muscle_point_scaled), in the explicit module's form the default
 * protocol's NLP uses. */
static void scaled_params(const msk_muscle_point_params *pp, double lambda, double k_mass, double c_m,
                          msk_muscle_params *p, double *volume, double *mass)
{
    msk_muscle_scaled s;
    msk_muscle_point_scaled(pp, lambda, k_mass, c_m, &s);
    *p = (msk_muscle_params){s.f_iso, s.l_opt, s.l_ts, pp->alpha0, s.v_max, MSK_MUSCLE_KT};
    *volume = s.volume;
    *mass = s.mass;
}

/* lambda of muscle i from its network (core's msk_muscle_lambda) at factors
 * f, q = 0; the generic inputs are checked against the domain too. */
static int network_lambda(const cap_networks *n, int i, const double *f, const double *ones, const double *qz,
                          const char *name, double *lambda, msk_error *err)
{
    double x[MSK_MLP_MAX_IN], x1[MSK_MLP_MAX_IN];
    if (cap_network_inputs(n, i, f, qz, x, name, err) || cap_network_inputs(n, i, ones, qz, x1, "generic", err))
        return MSK_FAIL;
    *lambda = msk_muscle_lambda(n->net[i], x, NULL);
    return MSK_OK;
}

static int alloc_model(cap_model *cm, int nm, size_t nf)
{
    cm->factors = malloc(sizeof *cm->factors * nf);
    cm->c_m = malloc(sizeof *cm->c_m * (size_t)nm);
    cm->lambda_net = malloc(sizeof(double) * (size_t)nm);
    cm->lambda_ref = malloc(sizeof(double) * (size_t)nm);
    cm->volume = malloc(sizeof(double) * (size_t)nm);
    cm->mass = malloc(sizeof(double) * (size_t)nm);
    cm->p_net = malloc(sizeof *cm->p_net * (size_t)nm);
    cm->p_ref = malloc(sizeof *cm->p_ref * (size_t)nm);
    cm->point = malloc(sizeof *cm->point * (size_t)nm);
    return cm->factors && cm->c_m && cm->lambda_net && cm->lambda_ref && cm->volume && cm->mass && cm->p_net &&
                   cm->p_ref && cm->point
               ? MSK_OK
               : MSK_FAIL;
}

int cap_model_build(cap_model *cm, const msk_model *g, const cap_networks *n, const char *name,
                    const double *factors, const double *c_m, const double *sigma, msk_error *err)
{
    memset(cm, 0, sizeof *cm);
    snprintf(cm->name, sizeof cm->name, "%s", name);
    int nm = g->nmuscle;
    size_t nf = (size_t)g->nbody * 3;
    double *l0 = malloc(sizeof *l0 * (size_t)nm * 2), *ones = malloc(sizeof *ones * nf);
    double *qz = calloc((size_t)g->ncoord + 1, sizeof *qz);
    int status = MSK_OK;
    if (alloc_model(cm, nm, nf) || !l0 || !ones || !qz) {
        status = msk_error_set(err, "out of memory");
        goto done;
    }
    memcpy(cm->factors, factors, sizeof *factors * nf);
    for (size_t i = 0; i < nf; i++) ones[i] = 1.0;
    for (int i = 0; i < nm; i++) cm->c_m[i] = c_m ? c_m[i] : 1.0;
    cm->scaled = msk_scale(g, factors, 0.0, err);
    if (!cm->scaled) {
        status = MSK_FAIL;
        goto done;
    }
    cm->body_mass = msk_model_total_mass(cm->scaled);
    cm->k_mass = msk_muscle_k_mass(g, factors, NULL);
    cm->height = cap_height(cm->scaled);
    cm->bmi = cm->body_mass / (cm->height * cm->height);
    if (lengths_at_zero(g, l0, err) || lengths_at_zero(cm->scaled, l0 + nm, err)) {
        status = MSK_FAIL;
        goto done;
    }
    for (int i = 0; i < nm; i++) {
        /* the slow-twitch ratio only enters the metabolic rate, which the capacity does not use */
        msk_muscle_point_params_of(g, i, sigma[i], MSK_MUSCLE_DEFAULT_SLOW_TWITCH, &cm->point[i]);
        cm->lambda_ref[i] = l0[nm + i] / l0[i];
        scaled_params(&cm->point[i], cm->lambda_ref[i], cm->k_mass, cm->c_m[i], &cm->p_ref[i], &cm->volume[i],
                      &cm->mass[i]);
        cm->lambda_net[i] = NAN;
        cm->p_net[i] = cm->p_ref[i];
        if (!n || !n->net[i]) continue;
        if ((status = network_lambda(n, i, factors, ones, qz, name, &cm->lambda_net[i], err))) goto done;
        scaled_params(&cm->point[i], cm->lambda_net[i], cm->k_mass, cm->c_m[i], &cm->p_net[i], &cm->volume[i],
                      &cm->mass[i]);
    }
done:
    free(l0);
    free(ones);
    free(qz);
    if (status) cap_model_free(cm);
    return status;
}

void cap_model_free(cap_model *cm)
{
    free(cm->factors);
    free(cm->c_m);
    free(cm->lambda_net);
    free(cm->lambda_ref);
    free(cm->volume);
    free(cm->mass);
    free(cm->p_net);
    free(cm->p_ref);
    free(cm->point);
    msk_model_destroy(cm->scaled);
    memset(cm, 0, sizeof *cm);
}

int cap_read_volumes(const msk_model *g, const char *path, double *c_m, msk_error *err)
{
    for (int i = 0; i < g->nmuscle; i++) c_m[i] = 1.0;
    FILE *f = fopen(path, "r");
    if (!f) return msk_error_set(err, "%s: cannot open", path);
    char line[1024];
    int lineno = 0, status = MSK_OK;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        line[strcspn(line, "\r\n")] = '\0';
        if (!line[0] || line[0] == '#') continue;
        char *tab = strchr(line, '\t');
        if (!tab) {
            status = msk_error_set(err, "%s:%d: expected `muscle<TAB>factor`", path, lineno);
            break;
        }
        *tab = '\0';
        if (lineno == 1 && strcmp(line, "muscle") == 0) continue;
        double v;
        if (msk_parse_double(tab + 1, &v) || !(v > 0) || !(v < 10)) {
            status = msk_error_set(err, "%s:%d: volume factor '%s' is not a number in (0, 10)", path, lineno, tab + 1);
            break;
        }
        int i = msk_model_muscle(g, line);
        if (i < 0) {
            status = msk_error_set(err, "%s:%d: no muscle '%s' in the model", path, lineno, line);
            break;
        }
        c_m[i] = v;
    }
    fclose(f);
    return status;
}
