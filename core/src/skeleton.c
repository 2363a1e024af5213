/* skeleton.c - the compiled skeleton, its layout and names, and the
 * evaluation that runs the value pass and the tangent chunks (skeleton.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/scale.h"
#include "skeleton_internal.h"

static const char *const shape_names[] = {"scaletool", "paper"};

int msk_shape_rule_parse(const char *name, msk_shape_rule *rule, msk_error *err)
{
    for (int r = 0; r < 2; r++)
        if (!strcmp(name, shape_names[r])) {
            *rule = (msk_shape_rule)r;
            return MSK_OK;
        }
    return msk_error_set(err, "unknown shape rule '%s' (scaletool or paper)", name);
}

const char *msk_shape_rule_name(msk_shape_rule rule)
{
    return rule == MSK_SHAPE_PAPER ? shape_names[1] : shape_names[0];
}

void msk_shape_body(const msk_model *m, msk_shape_rule rule, int b, const double s[3],
                    double *mass, double com[3], double inertia[6])
{
    skeleton_shape_body_value(m, rule, b, s, mass, com, inertia);
}

static void make_layout(const msk_model *m, msk_skeleton_layout *L)
{
    L->ncoord = m->ncoord;
    L->nbody = m->nbody;
    L->tau = 0;
    L->grf = L->tau + m->ncoord;
    L->grm = L->grf + 6;
    L->origin = L->grm + 6;
    L->body_mass = L->origin + 3 * (m->nbody - 1);
    L->height = L->body_mass + 1;
    L->noutput = L->height + 1;
    L->q = 0;
    L->qdot = m->ncoord;
    L->qddot = 2 * m->ncoord;
    L->scale = 3 * m->ncoord;
    L->ninput = L->scale + 3 * (m->nbody - 1);
}

msk_skeleton *msk_skeleton_create(const msk_model *m, msk_shape_rule rule,
                                  const msk_contact_set *contact, msk_error *err)
{
    msk_skeleton *sk = calloc(1, sizeof *sk);
    if (!sk) { msk_error_set(err, "out of memory"); return NULL; }
    sk->m = m;
    sk->rule = rule;
    make_layout(m, &sk->L);
    sk->ndir = 2 * m->ncoord + 3 * (m->nbody - 1);
    sk->translation_scaled = calloc((size_t)m->njoint * 6 + 1, 1);
    int n = contact ? contact->nsphere : 0;
    sk->contact.spheres = calloc((size_t)n + 1, sizeof *sk->contact.spheres);
    if (!sk->translation_scaled || !sk->contact.spheres) {
        msk_skeleton_destroy(sk);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    for (int j = 0; j < m->njoint; j++)
        for (int i = 3; i < 6; i++)
            sk->translation_scaled[6 * j + i] = (unsigned char)msk_scale_translation_scales(m, &m->joints[j], i);
    if (contact) {
        sk->contact.nsphere = n;
        sk->contact.params = contact->params;
        memcpy(sk->contact.spheres, contact->spheres, (size_t)n * sizeof *contact->spheres);
        for (int i = 0; i < n; i++)
            if (contact->spheres[i].body <= 0 || contact->spheres[i].body >= m->nbody) {
                msk_error_set(err, "contact sphere '%s': body %d is not a body of the model",
                              contact->spheres[i].name, contact->spheres[i].body);
                msk_skeleton_destroy(sk);
                return NULL;
            }
    }
    sk->height_top = msk_model_body(m, "humerus_r");
    sk->height_bottom = msk_model_body(m, "toes_r");
    if (sk->height_top <= 0 || sk->height_bottom <= 0) sk->height_top = sk->height_bottom = -1;
    sk->work_value = skeleton_work_size_value(sk);
    sk->work_tangent = skeleton_work_size_tangent(sk);
    return sk;
}

void msk_skeleton_destroy(msk_skeleton *sk)
{
    if (!sk) return;
    free(sk->translation_scaled);
    free(sk->contact.spheres);
    free(sk);
}

void msk_skeleton_get_layout(const msk_skeleton *sk, msk_skeleton_layout *l) { *l = sk->L; }

static const char *body_name(const msk_model *m, int b) { return MSK_NAME(m, m->bodies[b].name); }

void msk_skeleton_output_name(const msk_skeleton *sk, int i, char *buf, size_t size)
{
    const msk_model *m = sk->m;
    const msk_skeleton_layout *L = &sk->L;
    if (i < L->grf) snprintf(buf, size, "%s.force", MSK_NAME(m, m->coords[i].name));
    else if (i < L->origin)
        snprintf(buf, size, "%s.%c.%c", i < L->grm ? "grf" : "gr" "m", "rl"[((i - L->grf) % 6) / 3],
                 "xyz"[(i - L->grf) % 3]);
    else if (i < L->body_mass)
        snprintf(buf, size, "%s.origin.%c", body_name(m, 1 + (i - L->origin) / 3), "xyz"[(i - L->origin) % 3]);
    else snprintf(buf, size, "%s", i == L->body_mass ? "body_mass" : "height");
}

void msk_skeleton_input_name(const msk_skeleton *sk, int i, char *buf, size_t size)
{
    const msk_model *m = sk->m;
    const msk_skeleton_layout *L = &sk->L;
    static const char *const kind[3] = {"", ".speed", ".acceleration"};
    if (i < L->scale)
        snprintf(buf, size, "%s%s", MSK_NAME(m, m->coords[i % L->ncoord].name), kind[i / L->ncoord]);
    else
        snprintf(buf, size, "scale.%s.%c", body_name(m, 1 + (i - L->scale) / 3), "xyz"[(i - L->scale) % 3]);
}

msk_skeleton_data *msk_skeleton_data_create(const msk_skeleton *sk)
{
    msk_skeleton_data *d = calloc(1, sizeof *d);
    if (!d) return NULL;
    d->work_value = malloc(sk->work_value);
    d->work_tangent = malloc(sk->work_tangent);
    d->zero = calloc((size_t)sk->L.ncoord + 1, sizeof *d->zero);
    if (!d->work_value || !d->work_tangent || !d->zero) {
        msk_skeleton_data_destroy(d);
        return NULL;
    }
    return d;
}

void msk_skeleton_data_destroy(msk_skeleton_data *d)
{
    if (!d) return;
    free(d->work_value);
    free(d->work_tangent);
    free(d->zero);
    free(d);
}

void msk_skeleton_eval(const msk_skeleton *sk, msk_skeleton_data *d, const double *q,
                       const double *qdot, const double *qddot, const double *factors,
                       double *out, double *jac)
{
    skeleton_eval_value(sk, d->work_value, q, qdot, qddot, factors, out);
    if (!jac) return;
    memset(jac, 0, (size_t)sk->L.noutput * (size_t)sk->L.ninput * sizeof *jac);
    skeleton_mass_columns(sk, d->work_value, jac, sk->L.ninput, sk->L.qddot);
    for (int dir0 = 0; dir0 < sk->ndir; dir0 += MSK_SKELETON_CHUNK)
        skeleton_eval_tangent(sk, d->work_tangent, q, qdot, qddot, factors, dir0, jac);
}

void msk_skeleton_mass_matrix(const msk_skeleton *sk, msk_skeleton_data *d, const double *q,
                              const double *factors, double *M)
{
    skeleton_eval_value(sk, d->work_value, q, d->zero, d->zero, factors, NULL);
    skeleton_mass_columns(sk, d->work_value, M, sk->L.ncoord, 0);
}
