/* skeleton.c - the compiled skeleton, its layout and names, and the
 * evaluation that runs the value pass and the tangent chunks (skeleton.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msk/kinematics.h"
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

/* Joints in depth-first order from ground (children after their parent, a
 * branch before the next). */
static int depth_first(const msk_model *m, int body, int *order, int n)
{
    for (int o = 0; o < m->njoint; o++) {
        const msk_joint *jt = &m->joints[m->joint_order[o]];
        if (jt->parent_body != body) continue;
        order[n++] = m->joint_order[o];
        n = depth_first(m, jt->child_body, order, n);
    }
    return n;
}

/* 1 when joint j is on body b's path to ground. */
static int joint_above(const msk_model *m, int j, int b)
{
    for (; b > 0; b = m->bodies[b].parent)
        if (m->bodies[b].joint == j) return 1;
    return 0;
}

/* Chunks of the derivative pass: each joint's directions (q, qdot of its
 * coordinates, its child's three factors) kept together, joints in
 * depth-first order, a new chunk when the next group does not fit. */
static int plan_chunks(msk_skeleton *sk)
{
    const msk_model *m = sk->m;
    int nc = m->ncoord, nb = m->nbody, C = MSK_SKELETON_CHUNK;
    int *order = malloc(sizeof(int) * ((size_t)m->njoint + 1));
    int *chunk_of = malloc(sizeof(int) * ((size_t)m->njoint + 1));
    sk->chunk_dir = malloc(sizeof(int) * (size_t)C * ((size_t)sk->ndir + 1));
    if (!order || !chunk_of || !sk->chunk_dir) { free(order); free(chunk_of); return MSK_FAIL; }
    int n = depth_first(m, 0, order, 0), used = C;
    sk->nchunk = 0;
    for (int i = 0; i < n; i++) {
        const msk_joint *jt = &m->joints[order[i]];
        int size = 2 * jt->ncoord + 3;
        if (used + size > C) {
            for (int l = 0; l < C; l++) sk->chunk_dir[(size_t)sk->nchunk * C + l] = -1;
            sk->nchunk++;
            used = 0;
        }
        int *lane = sk->chunk_dir + (size_t)(sk->nchunk - 1) * C + used;
        for (int c = 0; c < jt->ncoord; c++) {
            *lane++ = jt->coord_adr + c;
            *lane++ = nc + jt->coord_adr + c;
        }
        for (int e = 0; e < 3; e++) *lane++ = 2 * nc + 3 * (jt->child_body - 1) + e;
        used += size;
        chunk_of[order[i]] = sk->nchunk - 1;
    }
    sk->chunk_flags = calloc((size_t)sk->nchunk * nb + 1, 1);
    sk->chunk_height = calloc((size_t)sk->nchunk + 1, 1);
    if (!sk->chunk_flags || !sk->chunk_height) { free(order); free(chunk_of); return MSK_FAIL; }
    for (int k = 0; k < sk->nchunk; k++) {
        unsigned char *f = sk->chunk_flags + (size_t)k * nb;
        for (int b = 1; b < nb; b++)
            for (int j = 0; j < m->njoint; j++)
                if (chunk_of[j] == k && joint_above(m, j, b)) f[b] |= SKELETON_FORWARD | SKELETON_TOUCHED;
        for (int o = m->njoint - 1; o >= 0; o--) {
            const msk_joint *jt = &m->joints[m->joint_order[o]];
            if (!(f[jt->child_body] & SKELETON_TOUCHED) || jt->parent_body == 0) continue;
            f[jt->parent_body] |= SKELETON_TOUCHED;
            if ((f[jt->child_body] & SKELETON_FORWARD) && !(f[jt->parent_body] & SKELETON_FORWARD))
                f[jt->parent_body] |= SKELETON_BOUNDARY;
        }
        for (int i = 0; i < sk->nheight_joint; i++)
            if (chunk_of[sk->height_joints[i]] == k) sk->chunk_height[k] = 1;
    }
    if (m->ncoupler) { /* a coupler can tie branches: every body in every chunk */
        free(sk->chunk_flags);
        sk->chunk_flags = NULL;
        for (int k = 0; k < sk->nchunk; k++) sk->chunk_height[k] = 1;
    }
    free(order);
    free(chunk_of);
    return MSK_OK;
}

static int moves_body(const msk_model *m, int b, int k)
{
    if (m->body_coord[b * m->ncoord + k]) return 1;
    for (int c = 0; c < m->ncoupler; c++)
        if (m->couplers[c].independent == k && m->body_coord[b * m->ncoord + m->couplers[c].dependent]) return 1;
    return 0;
}

static int plan_body_coords(msk_skeleton *sk)
{
    const msk_model *m = sk->m;
    sk->body_coord_adr = calloc((size_t)m->nbody + 1, sizeof(int));
    sk->body_coords = malloc(sizeof(int) * ((size_t)m->nbody * m->ncoord + 1));
    if (!sk->body_coord_adr || !sk->body_coords) return MSK_FAIL;
    int n = 0;
    for (int b = 0; b < m->nbody; b++) {
        sk->body_coord_adr[b] = n;
        for (int k = 0; b > 0 && k < m->ncoord; k++)
            if (moves_body(m, b, k)) sk->body_coords[n++] = k;
    }
    sk->body_coord_adr[m->nbody] = n;
    return MSK_OK;
}

/* The joints above humerus_r and toes_r (parents first). */
static int plan_height(msk_skeleton *sk)
{
    const msk_model *m = sk->m;
    sk->height_top = msk_model_body(m, "humerus_r");
    sk->height_bottom = msk_model_body(m, "toes_r");
    if (sk->height_top <= 0 || sk->height_bottom <= 0) sk->height_top = sk->height_bottom = -1;
    sk->height_joints = malloc(sizeof(int) * ((size_t)m->njoint + 1));
    if (!sk->height_joints) return MSK_FAIL;
    int bodies[2] = {sk->height_top, sk->height_bottom};
    sk->nheight_joint = sk->height_top < 0 ? 0 : msk_kinematics_chain(m, 2, bodies, sk->height_joints);
    return sk->nheight_joint < 0 ? MSK_FAIL : MSK_OK;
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
    if (plan_height(sk) || plan_chunks(sk) || plan_body_coords(sk)) {
        msk_skeleton_destroy(sk);
        msk_error_set(err, "out of memory");
        return NULL;
    }
    sk->work_value = skeleton_work_size_value(sk);
    sk->work_tangent = skeleton_work_size_tangent(sk);
    return sk;
}

void msk_skeleton_destroy(msk_skeleton *sk)
{
    if (!sk) return;
    free(sk->translation_scaled);
    free(sk->contact.spheres);
    free(sk->chunk_dir);
    free(sk->chunk_flags);
    free(sk->chunk_height);
    free(sk->height_joints);
    free(sk->body_coord_adr);
    free(sk->body_coords);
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
    d->mass_scratch = malloc(skeleton_mass_scratch_size(sk));
    d->height.factors = malloc(sizeof(double) * 3 * (size_t)sk->L.nbody);
    if (!d->work_value || !d->work_tangent || !d->zero || !d->mass_scratch || !d->height.factors) {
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
    free(d->mass_scratch);
    free(d->height.factors);
    free(d);
}

void msk_skeleton_eval(const msk_skeleton *sk, msk_skeleton_data *d, const double *q,
                       const double *qdot, const double *qddot, const double *factors,
                       double *out, double *jac)
{
    skeleton_eval_value(sk, d->work_value, &d->height, q, qdot, qddot, factors, out);
    if (!jac) return;
    memset(jac, 0, (size_t)sk->L.noutput * (size_t)sk->L.ninput * sizeof *jac);
    skeleton_mass_columns(sk, d->work_value, d->mass_scratch, jac, sk->L.ninput, sk->L.qddot);
    for (int k = 0; k < sk->nchunk; k++)
        skeleton_eval_tangent(sk, d->work_tangent, d->work_value, q, qdot, qddot, factors, k, jac);
}

void msk_skeleton_mass_matrix(const msk_skeleton *sk, msk_skeleton_data *d, const double *q,
                              const double *factors, double *M)
{
    skeleton_eval_value(sk, d->work_value, &d->height, q, d->zero, d->zero, factors, NULL);
    skeleton_mass_columns(sk, d->work_value, d->mass_scratch, M, sk->L.ncoord, 0);
}
