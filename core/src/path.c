/* path.c - muscle path geometry: active points, length, analytic moment arms,
 * lengthening velocity, and the per-muscle topology of spec section 3b. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/function.h"
#include "msk/path.h"

/* OpenSim's tolerance on a conditional point's range. */
#define CONDITIONAL_TOLERANCE 1e-5
/* Spec 3b: a coordinate counts for a muscle above this moment arm (m). */
#define MOMENT_ARM_THRESHOLD 1e-4

static int point_is_active(const msk_path_point *pt, const double *q)
{
    if (pt->type != MSK_POINT_CONDITIONAL) return 1;
    double v = q[pt->coord];
    return v >= pt->range[0] - CONDITIONAL_TOLERANCE &&
           v <= pt->range[1] + CONDITIONAL_TOLERANCE;
}

/* Location in the body frame; for a moving point also d(location)/dq of each
 * axis (with respect to that axis' own coordinate). */
static void point_location(const msk_model *m, const msk_path_point *pt,
                           const double *q, double loc[3], double dloc[3])
{
    if (pt->type != MSK_POINT_MOVING) {
        memcpy(loc, pt->loc, 3 * sizeof *loc);
        dloc[0] = dloc[1] = dloc[2] = 0.0;
        return;
    }
    for (int a = 0; a < 3; a++) {
        int k = pt->move_coord[a];
        loc[a] = msk_function_eval(m, &m->functions[pt->move_fn[a]], k >= 0 ? q[k] : 0.0, &dloc[a]);
        if (k < 0) dloc[a] = 0.0;
    }
}

/* dp/dq_k in ground of a path point at ground position p. */
static void point_derivative(const msk_model *m, const msk_data *d,
                             const msk_path_point *pt, const double p[3],
                             const double dloc[3], int k, double out[3])
{
    out[0] = out[1] = out[2] = 0.0;
    if (m->body_coord[(size_t)pt->body * m->ncoord + k]) {
        const double *w = d->coord_w + 3 * k, *v = d->coord_v + 3 * k;
        out[0] = v[0] + w[1] * p[2] - w[2] * p[1];
        out[1] = v[1] + w[2] * p[0] - w[0] * p[2];
        out[2] = v[2] + w[0] * p[1] - w[1] * p[0];
    }
    if (pt->type == MSK_POINT_MOVING) {
        const double *R = d->body_rot + 9 * pt->body;
        for (int a = 0; a < 3; a++) {
            if (pt->move_coord[a] != k || dloc[a] == 0.0) continue;
            for (int e = 0; e < 3; e++) out[e] += R[3 * e + a] * dloc[a];
        }
    }
}

/* Contribution of one straight segment to dl/dq_k (u: unit vector a -> b). */
static double segment_derivative(const msk_model *m, const msk_data *d,
                                 const msk_path_point *pa, const double *xa, const double *dla,
                                 const msk_path_point *pb, const double *xb, const double *dlb,
                                 const double u[3], int k)
{
    double ja[3], jb[3];
    point_derivative(m, d, pa, xa, dla, k, ja);
    point_derivative(m, d, pb, xb, dlb, k, jb);
    return u[0] * (jb[0] - ja[0]) + u[1] * (jb[1] - ja[1]) + u[2] * (jb[2] - ja[2]);
}

double msk_path_length(const msk_model *m, msk_data *d, int muscle, int ncoord,
                       const int *coords, double *moment_arms)
{
    const msk_muscle *mu = &m->muscles[muscle];
    for (int c = 0; c < ncoord; c++) moment_arms[c] = 0.0;
    double length = 0.0, prev_dloc[3] = {0, 0, 0};
    const msk_path_point *prev = NULL;
    const double *prev_x = NULL;
    for (int i = 0; i < mu->npoint; i++) {
        int ip = mu->point_adr + i;
        const msk_path_point *pt = &m->points[ip];
        double *x = d->point_pos + 3 * ip, loc[3], dloc[3];
        d->point_active[ip] = (unsigned char)point_is_active(pt, d->q);
        if (!d->point_active[ip]) continue;
        point_location(m, pt, d->q, loc, dloc);
        msk_body_point(d, pt->body, loc, x);
        if (prev) {
            double u[3] = {x[0] - prev_x[0], x[1] - prev_x[1], x[2] - prev_x[2]};
            double len = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
            length += len;
            if (len > 0.0) {
                for (int e = 0; e < 3; e++) u[e] /= len;
                for (int c = 0; c < ncoord; c++)
                    moment_arms[c] -= segment_derivative(m, d, prev, prev_x, prev_dloc,
                                                         pt, x, dloc, u, coords[c]);
            }
        }
        prev = pt;
        prev_x = x;
        memcpy(prev_dloc, dloc, sizeof dloc);
    }
    return length;
}

void msk_path_all(const msk_model *m, msk_data *d)
{
    for (int i = 0; i < m->nmuscle; i++) {
        const msk_muscle *mu = &m->muscles[i];
        d->length[i] = msk_path_length(m, d, i, mu->ncoord, m->muscle_coords + mu->coord_adr,
                                       d->moment_arm + mu->coord_adr);
    }
}

void msk_geometry(const msk_model *m, msk_data *d)
{
    msk_kinematics(m, d);
    msk_path_all(m, d);
}

double msk_path_velocity(const msk_model *m, const msk_data *d, int muscle)
{
    const msk_muscle *mu = &m->muscles[muscle];
    double v = 0.0;
    for (int c = 0; c < mu->ncoord; c++)
        v -= d->moment_arm[mu->coord_adr + c] * d->qdot[m->muscle_coords[mu->coord_adr + c]];
    return v;
}

/* ---- topology ------------------------------------------------------------ */
static int depth_of(const msk_model *m, int b)
{
    int n = 0;
    for (; b > 0; b = m->bodies[b].parent) n++;
    return n;
}

/* Marks on_path[] with every body on the tree path joining the muscle's point
 * bodies (the lowest common ancestor included). */
static void mark_tree_path(const msk_model *m, const msk_muscle *mu, unsigned char *on_path)
{
    int lca = m->points[mu->point_adr].body;
    for (int i = 1; i < mu->npoint; i++) {
        int a = lca, b = m->points[mu->point_adr + i].body;
        int da = depth_of(m, a), db = depth_of(m, b);
        for (; da > db; da--) a = m->bodies[a].parent;
        for (; db > da; db--) b = m->bodies[b].parent;
        while (a != b) { a = m->bodies[a].parent; b = m->bodies[b].parent; }
        lca = a;
    }
    on_path[lca] = 1;
    for (int i = 0; i < mu->npoint; i++)
        for (int b = m->points[mu->point_adr + i].body; b != lca; b = m->bodies[b].parent)
            on_path[b] = 1;
    /* Keep lca marked but remember it: its own joint is not on the path. */
    on_path[lca] = 2;
}

/* Candidate coordinates: those of joints on the path, plus any a moving or
 * conditional point depends on. */
static int candidate_coordinates(const msk_model *m, const msk_muscle *mu,
                                 const unsigned char *on_path, unsigned char *cand)
{
    memset(cand, 0, (size_t)m->ncoord);
    for (int b = 1; b < m->nbody; b++) {
        if (on_path[b] != 1) continue;
        const msk_joint *jt = &m->joints[m->bodies[b].joint];
        for (int c = 0; c < jt->ncoord; c++) cand[jt->coord_adr + c] = 1;
    }
    for (int i = 0; i < mu->npoint; i++) {
        const msk_path_point *pt = &m->points[mu->point_adr + i];
        if (pt->type == MSK_POINT_CONDITIONAL) cand[pt->coord] = 1;
        for (int a = 0; pt->type == MSK_POINT_MOVING && a < 3; a++)
            if (pt->move_coord[a] >= 0) cand[pt->move_coord[a]] = 1;
    }
    int n = 0;
    for (int k = 0; k < m->ncoord; k++) n += cand[k];
    return n;
}

static int append_ints(int **array, int *count, const int *values, int n)
{
    int *p = realloc(*array, sizeof *p * (size_t)(*count + n + 1));
    if (!p) return MSK_FAIL;
    *array = p;
    memcpy(p + *count, values, sizeof *p * (size_t)n);
    *count += n;
    return MSK_OK;
}

/* Topology of one muscle; work arrays have ncoord / nbody entries. */
static int muscle_topology(msk_model *m, msk_data *d, int i, unsigned char *on_path,
                           unsigned char *cand, int *list, double *arms)
{
    msk_muscle *mu = &m->muscles[i];
    memset(on_path, 0, (size_t)m->nbody);
    mark_tree_path(m, mu, on_path);
    candidate_coordinates(m, mu, on_path, cand);
    int n = 0;
    for (int k = 0; k < m->ncoord; k++)
        if (cand[k]) list[n++] = k;
    msk_path_length(m, d, i, n, list, arms);
    int kept = 0;
    for (int c = 0; c < n; c++)
        if (fabs(arms[c]) > MOMENT_ARM_THRESHOLD) list[kept++] = list[c];
    mu->coord_adr = m->nmuscle_coord;
    mu->ncoord = kept;
    if (append_ints(&m->muscle_coords, &m->nmuscle_coord, list, kept)) return MSK_FAIL;
    int nb = 0;
    for (int b = 0; b < m->nbody; b++)
        if (on_path[b]) list[nb++] = b;
    mu->body_adr = m->nmuscle_body;
    mu->nbody = nb;
    return append_ints(&m->muscle_bodies, &m->nmuscle_body, list, nb);
}

int msk_path_topology(msk_model *m, msk_error *err)
{
    free(m->muscle_coords);
    free(m->muscle_bodies);
    m->muscle_coords = m->muscle_bodies = NULL;
    m->nmuscle_coord = m->nmuscle_body = 0;
    size_t wide = (size_t)(m->ncoord > m->nbody ? m->ncoord : m->nbody) + 1;
    msk_data *d = msk_data_create(m);
    unsigned char *on_path = malloc(wide), *cand = malloc(wide);
    int *list = malloc(sizeof *list * wide);
    double *arms = malloc(sizeof *arms * wide);
    int status = (d && on_path && cand && list && arms) ? MSK_OK : MSK_FAIL;
    if (status == MSK_OK) {
        msk_kinematics(m, d);
        for (int i = 0; i < m->nmuscle && status == MSK_OK; i++)
            status = muscle_topology(m, d, i, on_path, cand, list, arms);
    }
    msk_data_destroy(d);
    free(on_path);
    free(cand);
    free(list);
    free(arms);
    if (status) return msk_error_set(err, "out of memory");
    return MSK_OK;
}

/* Maps `n` indices of `from` (coordinates or bodies) to `to` by name. */
static int map_by_name(const msk_model *from, const int *src, int n, msk_model *to, int *dst,
                       int (*lookup)(const msk_model *, const char *), int name_of(const msk_model *, int),
                       const char *what, msk_error *err)
{
    for (int i = 0; i < n; i++) {
        const char *name = MSK_NAME(from, name_of(from, src[i]));
        dst[i] = lookup(to, name);
        if (dst[i] < 0) return msk_error_set(err, "%s '%s' of the generic model is not in the model", what, name);
    }
    return MSK_OK;
}

static int coord_name(const msk_model *m, int k) { return m->coords[k].name; }
static int body_name(const msk_model *m, int b) { return m->bodies[b].name; }

int msk_path_topology_copy(msk_model *m, const msk_model *generic, msk_error *err)
{
    int *coords = malloc(sizeof *coords * (size_t)(generic->nmuscle_coord + 1));
    int *bodies = malloc(sizeof *bodies * (size_t)(generic->nmuscle_body + 1));
    int *owner = malloc(sizeof *owner * (size_t)(generic->nmuscle + 1));
    if (!coords || !bodies || !owner) {
        free(coords); free(bodies); free(owner);
        return msk_error_set(err, "out of memory");
    }
    int status = map_by_name(generic, generic->muscle_coords, generic->nmuscle_coord, m, coords,
                             msk_model_coordinate, coord_name, "coordinate", err);
    if (!status)
        status = map_by_name(generic, generic->muscle_bodies, generic->nmuscle_body, m, bodies,
                             msk_model_body, body_name, "body", err);
    for (int i = 0; i < generic->nmuscle && !status; i++) {
        owner[i] = msk_model_muscle(m, MSK_NAME(generic, generic->muscles[i].name));
        if (owner[i] < 0)
            status = msk_error_set(err, "muscle '%s' of the generic model is not in the model",
                                   MSK_NAME(generic, generic->muscles[i].name));
    }
    if (!status && generic->nmuscle != m->nmuscle)
        status = msk_error_set(err, "the model has %d muscles, the generic model %d", m->nmuscle,
                               generic->nmuscle);
    if (status) { free(coords); free(bodies); free(owner); return MSK_FAIL; }
    for (int i = 0; i < generic->nmuscle; i++) {
        const msk_muscle *g = &generic->muscles[i];
        msk_muscle *mu = &m->muscles[owner[i]];
        mu->coord_adr = g->coord_adr;
        mu->ncoord = g->ncoord;
        mu->body_adr = g->body_adr;
        mu->nbody = g->nbody;
    }
    free(m->muscle_coords);
    free(m->muscle_bodies);
    m->muscle_coords = coords;
    m->muscle_bodies = bodies;
    m->nmuscle_coord = generic->nmuscle_coord;
    m->nmuscle_body = generic->nmuscle_body;
    free(owner);
    return MSK_OK;
}
