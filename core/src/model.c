/* model.c - copy/destroy/lookup of msk_model and the compile step that derives
 * the tree structure from what a reader filled in. */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/function.h"
#include "msk/model.h"
#include "msk/path.h"
#include "model_build.h"

/* Duplicates n elements of size sz; NULL in, NULL out (n == 0 is legal). */
static void *dup_array(const void *src, size_t n, size_t sz, int *fail)
{
    if (!src || n == 0) return NULL;
    void *p = malloc(n * sz);
    if (!p) { *fail = 1; return NULL; }
    memcpy(p, src, n * sz);
    return p;
}

msk_model *msk_model_copy(const msk_model *m)
{
    msk_model *c = malloc(sizeof *c);
    if (!c) return NULL;
    *c = *m;
    int fail = 0;
    c->source = m->source ? strdup(m->source) : NULL;
    if (m->source && !c->source) fail = 1;
#define DUP(field, count) c->field = dup_array(m->field, (size_t)(count), sizeof *m->field, &fail)
    DUP(bodies, m->nbody);
    DUP(joints, m->njoint);
    DUP(joint_order, m->njoint);
    DUP(coords, m->ncoord);
    DUP(couplers, m->ncoupler);
    DUP(functions, m->nfunction);
    DUP(fdata, m->nfdata);
    DUP(points, m->npoint);
    DUP(muscles, m->nmuscle);
    DUP(muscle_coords, m->nmuscle_coord);
    DUP(muscle_bodies, m->nmuscle_body);
    DUP(path_forces, m->npath_force);
    DUP(path_force_coords, m->npath_force_coord);
    DUP(path_force_bodies, m->npath_force_body);
    DUP(body_coord, m->nbody * m->ncoord);
    DUP(geometry, m->ngeometry);
    DUP(contacts, m->ncontact);
    DUP(markers, m->nmarker);
    DUP(names, m->nnames);
#undef DUP
    if (fail) { msk_model_destroy(c); return NULL; }
    return c;
}

void msk_model_destroy(msk_model *m)
{
    if (!m) return;
    free(m->source);
    free(m->bodies);
    free(m->joints);
    free(m->joint_order);
    free(m->coords);
    free(m->couplers);
    free(m->functions);
    free(m->fdata);
    free(m->points);
    free(m->muscles);
    free(m->muscle_coords);
    free(m->muscle_bodies);
    free(m->path_forces);
    free(m->path_force_coords);
    free(m->path_force_bodies);
    free(m->body_coord);
    free(m->geometry);
    free(m->contacts);
    free(m->markers);
    free(m->names);
    free(m);
}

#define FIND_BY_NAME(array, count)                                      \
    for (int i = 0; i < m->count; i++)                                  \
        if (strcmp(MSK_NAME(m, m->array[i].name), name) == 0) return i; \
    return -1

int msk_model_body(const msk_model *m, const char *name) { FIND_BY_NAME(bodies, nbody); }
int msk_model_coordinate(const msk_model *m, const char *name) { FIND_BY_NAME(coords, ncoord); }

const char *msk_coordinate_unit(const msk_model *m, int k)
{
    int j = m->coords[k].joint;
    if (j < 0 || j >= m->njoint) return "-";
    for (int a = 0; a < 3; a++)
        if (m->joints[j].axes[a].coord == k) return "rad";
    for (int a = 3; a < 6; a++)
        if (m->joints[j].axes[a].coord == k) return "m";
    return "-";
}
int msk_model_muscle(const msk_model *m, const char *name) { FIND_BY_NAME(muscles, nmuscle); }
int msk_model_joint(const msk_model *m, const char *name) { FIND_BY_NAME(joints, njoint); }
int msk_model_path_force(const msk_model *m, const char *name) { FIND_BY_NAME(path_forces, npath_force); }

int msk_model_coupler_of(const msk_model *m, int k)
{
    for (int c = 0; c < m->ncoupler; c++)
        if (m->couplers[c].dependent == k) return c;
    return -1;
}

double msk_model_total_mass(const msk_model *m)
{
    double total = 0;
    for (int b = 1; b < m->nbody; b++) total += m->bodies[b].mass;
    return total;
}

int msk_model_add_name(msk_model *m, const char *s)
{
    size_t len = strlen(s) + 1;
    char *p = realloc(m->names, (size_t)m->nnames + len);
    if (!p) return -1;
    m->names = p;
    memcpy(p + m->nnames, s, len);
    int off = m->nnames;
    m->nnames += (int)len;
    return off;
}

static int function_data_count(msk_function_type type, int n)
{
    return type == MSK_FN_SIMMSPLINE ? 5 * n : n;
}

static int check_function_shape(msk_function_type type, int n, const double *y,
                                msk_error *err)
{
    switch (type) {
    case MSK_FN_CONSTANT:
        if (n != 1) return msk_error_set(err, "Constant needs 1 value, got %d", n);
        break;
    case MSK_FN_LINEAR:
        if (n != 2) return msk_error_set(err, "LinearFunction needs 2 coefficients, got %d", n);
        break;
    case MSK_FN_POLYNOMIAL:
        if (n < 1) return msk_error_set(err, "PolynomialFunction needs coefficients");
        break;
    case MSK_FN_SIMMSPLINE:
        if (n < 2 || !y) return msk_error_set(err, "SimmSpline needs at least 2 knots, got %d", n);
        break;
    default:
        return msk_error_set(err, "unknown function type %d", (int)type);
    }
    return MSK_OK;
}

int msk_model_add_function(msk_model *m, msk_function_type type, int n,
                           const double *data, const double *y, double scale,
                           int has_multiplier, msk_error *err)
{
    if (check_function_shape(type, n, y, err)) return -1;
    int count = function_data_count(type, n);
    double *fd = realloc(m->fdata, sizeof *fd * (size_t)(m->nfdata + count));
    if (!fd) return msk_error_set(err, "out of memory");
    m->fdata = fd;
    msk_function *fn = realloc(m->functions, sizeof *fn * (size_t)(m->nfunction + 1));
    if (!fn) return msk_error_set(err, "out of memory");
    m->functions = fn;

    double *dst = m->fdata + m->nfdata;
    memcpy(dst, data, sizeof *dst * (size_t)n);
    if (type == MSK_FN_SIMMSPLINE) {
        memcpy(dst + n, y, sizeof *dst * (size_t)n);
        if (msk_simmspline_coefficients(n, dst, dst + n, dst + 2 * n, dst + 3 * n,
                                        dst + 4 * n, err))
            return -1;
    }
    msk_function *f = &m->functions[m->nfunction];
    f->type = type;
    f->n = n;
    f->adr = m->nfdata;
    f->scale = scale;
    f->has_multiplier = has_multiplier;
    m->nfdata += count;
    return m->nfunction++;
}

void msk_rotation_xyz(const double o[3], double R[9])
{
    double c0 = cos(o[0]), s0 = sin(o[0]);
    double c1 = cos(o[1]), s1 = sin(o[1]);
    double c2 = cos(o[2]), s2 = sin(o[2]);
    /* Rx(o0) * Ry(o1) * Rz(o2) */
    R[0] = c1 * c2;                 R[1] = -c1 * s2;                R[2] = s1;
    R[3] = s0 * s1 * c2 + c0 * s2;  R[4] = -s0 * s1 * s2 + c0 * c2; R[5] = -s0 * c1;
    R[6] = -c0 * s1 * c2 + s0 * s2; R[7] = c0 * s1 * s2 + s0 * c2;  R[8] = c0 * c1;
}

/* Each non-ground body must be the child of exactly one joint. */
static int link_bodies(msk_model *m, msk_error *err)
{
    for (int b = 0; b < m->nbody; b++) {
        m->bodies[b].parent = -1;
        m->bodies[b].joint = -1;
    }
    for (int j = 0; j < m->njoint; j++) {
        const msk_joint *jt = &m->joints[j];
        int c = jt->child_body, p = jt->parent_body;
        if (c <= 0 || c >= m->nbody || p < 0 || p >= m->nbody || c == p)
            return msk_error_set(err, "joint '%s': bad parent/child body",
                                 MSK_NAME(m, jt->name));
        if (m->bodies[c].joint >= 0)
            return msk_error_set(err,
                "body '%s' is the child of joints '%s' and '%s' (closed loops need constraints, not supported)",
                MSK_NAME(m, m->bodies[c].name),
                MSK_NAME(m, m->joints[m->bodies[c].joint].name), MSK_NAME(m, jt->name));
        m->bodies[c].joint = j;
        m->bodies[c].parent = p;
    }
    for (int b = 1; b < m->nbody; b++)
        if (m->bodies[b].joint < 0)
            return msk_error_set(err, "body '%s' has no joint to its parent",
                                 MSK_NAME(m, m->bodies[b].name));
    return MSK_OK;
}

/* Depth of every body below ground, failing on loops. */
static int body_depth(const msk_model *m, int b)
{
    int depth = 0;
    while (b > 0) {
        b = m->bodies[b].parent;
        if (++depth > m->nbody) return -1;
    }
    return depth;
}

/* Joints sorted by depth of their child: parents are placed before children. */
static int order_joints(msk_model *m, msk_error *err)
{
    free(m->joint_order);
    m->joint_order = malloc(sizeof *m->joint_order * (size_t)(m->njoint ? m->njoint : 1));
    int *depth = malloc(sizeof *depth * (size_t)(m->nbody));
    if (!m->joint_order || !depth) { free(depth); return msk_error_set(err, "out of memory"); }
    for (int b = 0; b < m->nbody; b++) {
        depth[b] = body_depth(m, b);
        if (depth[b] < 0) {
            free(depth);
            return msk_error_set(err, "body '%s' is not connected to ground (loop in the joint tree)",
                                 MSK_NAME(m, m->bodies[b].name));
        }
    }
    int n = 0;
    for (int level = 1; level < m->nbody && n < m->njoint; level++)
        for (int j = 0; j < m->njoint; j++)
            if (depth[m->joints[j].child_body] == level) m->joint_order[n++] = j;
    free(depth);
    return MSK_OK;
}

/* body_coord[b][k]: coordinate k belongs to a joint on b's path to ground. */
static int mark_body_coordinates(msk_model *m, msk_error *err)
{
    free(m->body_coord);
    size_t n = (size_t)m->nbody * (size_t)m->ncoord;
    m->body_coord = calloc(n ? n : 1, 1);
    if (!m->body_coord) return msk_error_set(err, "out of memory");
    for (int b = 1; b < m->nbody; b++)
        for (int a = b; a > 0; a = m->bodies[a].parent) {
            const msk_joint *jt = &m->joints[m->bodies[a].joint];
            for (int k = 0; k < jt->ncoord; k++)
                m->body_coord[(size_t)b * m->ncoord + jt->coord_adr + k] = 1;
        }
    return MSK_OK;
}

int msk_model_compile(msk_model *m, msk_error *err)
{
    if (m->nbody < 1) return msk_error_set(err, "model has no ground");
    if (link_bodies(m, err) || order_joints(m, err) || mark_body_coordinates(m, err))
        return MSK_FAIL;
    for (int b = 0; b < m->nbody; b++)
        for (int i = 0; i < 3; i++) m->bodies[b].scale[i] = 1.0;
    return msk_path_topology(m, err);
}
