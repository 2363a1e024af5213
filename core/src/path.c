/* path.c - path geometry of muscles and path forces: active points, length,
 * analytic moment arms, lengthening velocity, and the per-path topology of
 * spec section 3b. Muscles and path forces share every function here through
 * msk_path; only the lists they index differ. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "msk/function.h"
#include "msk/path.h"
#include "msk/plan.h"
#include "msk/rng.h"

/* OpenSim's tolerance on a conditional point's range. */
#define CONDITIONAL_TOLERANCE 1e-5
/* Spec 3b: a coordinate counts for a muscle above this moment arm (m). */
#define MOMENT_ARM_THRESHOLD 1e-4
/* The "anywhere in the ranges" rule looks at the default pose and this many
 * random poses: a moment arm above the threshold over a sizeable part of
 * the ranges is found with near certainty (add_mag2's hip_rotation arm
 * exceeds 1e-4 m over almost all of them). */
#define TOPOLOGY_POSES 512
#define TOPOLOGY_SEED 0x746f706f6c6f6779ull /* "topology" */

int msk_path_point_active(const msk_path_point *pt, const double *q)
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

/* Rigid part of dp/dq_k for a point at ground position p on a body that k
 * moves: the coordinate's twist evaluated at p. */
static double twist_along(const msk_data *d, int k, const double p[3], const double u[3])
{
    const double *w = d->coord_w + 3 * k, *v = d->coord_v + 3 * k;
    double jx = v[0] + w[1] * p[2] - w[2] * p[1];
    double jy = v[1] + w[2] * p[0] - w[0] * p[2];
    double jz = v[2] + w[0] * p[1] - w[1] * p[0];
    return u[0] * jx + u[1] * jy + u[2] * jz;
}

/* u . (R_body * dloc/dq_k) for a moving point whose axes follow k. */
static double moving_along(const msk_data *d, const msk_path_point *pt, const double dloc[3],
                           int k, const double u[3])
{
    double s = 0.0;
    const double *R = d->body_rot + 9 * pt->body;
    for (int a = 0; a < 3; a++)
        if (pt->move_coord[a] == k && dloc[a] != 0.0)
            s += (u[0] * R[a] + u[1] * R[3 + a] + u[2] * R[6 + a]) * dloc[a];
    return s;
}

/* An active path point during evaluation. */
typedef struct path_node {
    const msk_path_point *pt;
    const unsigned char *moves; /* body_coord row of its body */
    const double *x;            /* ground position */
    double dloc[3];             /* moving point: d(location)/dq per axis */
} path_node;

/* d(segment length)/dq_k for the segment a -> b with unit vector u. When k
 * moves both ends rigidly the segment turns as a whole (x_b - x_a is along
 * u), so only ends that k moves alone, and moving points, contribute. */
static double segment_derivative(const msk_data *d, const path_node *a, const path_node *b,
                                 const double u[3], int k)
{
    double s = 0.0;
    if (a->moves[k] != b->moves[k])
        s = b->moves[k] ? twist_along(d, k, b->x, u) : -twist_along(d, k, a->x, u);
    if (b->pt->type == MSK_POINT_MOVING) s += moving_along(d, b->pt, b->dloc, k, u);
    if (a->pt->type == MSK_POINT_MOVING) s -= moving_along(d, a->pt, a->dloc, k, u);
    return s;
}

/* d(segment length)/dq_k along the constraints, as OpenSim's MomentArmSolver
 * reports it: the generalized forces of the path (unit tension) dotted with
 * the coupling vector C, the speeds that satisfy every coupler with k at unit
 * speed (projectU, divided by k's projected speed). For an independent
 * coordinate C = e_k + sum of slope * e_dependent over its couplers; for a
 * dependent one k's independent coordinate moves at 1/slope, so C is that
 * vector divided by the slope (infinite where the slope is 0, as in OpenSim).
 * A free coordinate has C = e_k. */
static double constrained_derivative(const msk_model *m, const msk_data *d, const path_node *a,
                                     const path_node *b, const double u[3], int k)
{
    int own = msk_model_coupler_of(m, k);
    int base = own >= 0 ? m->couplers[own].independent : k;
    double s = segment_derivative(d, a, b, u, base);
    for (int c = 0; c < m->ncoupler; c++)
        if (m->couplers[c].independent == base)
            s += d->coupler_slope[c] * segment_derivative(d, a, b, u, m->couplers[c].dependent);
    return own >= 0 ? s / d->coupler_slope[own] : s;
}

/* Moment arm contributions of segment a -> b (unit vector u). The test for
 * couplers stays outside the loop: most models have none, and this loop is
 * the hot path of sampling. */
static void segment_arms(const msk_model *m, const msk_data *d, const path_node *a, const path_node *b,
                         const double u[3], int ncoord, const int *coords, double *moment_arms)
{
    if (m->ncoupler == 0)
        for (int c = 0; c < ncoord; c++) moment_arms[c] -= segment_derivative(d, a, b, u, coords[c]);
    else
        for (int c = 0; c < ncoord; c++) moment_arms[c] -= constrained_derivative(m, d, a, b, u, coords[c]);
}

static void body_point(const msk_data *d, int b, const double p[3], double out[3])
{
    const double *R = d->body_rot + 9 * b, *o = d->body_pos + 3 * b;
    out[0] = R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + o[0];
    out[1] = R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + o[1];
    out[2] = R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + o[2];
}

static double path_length(const msk_model *m, msk_data *d, const msk_path *mu, int ncoord,
                          const int *coords, double *moment_arms)
{
    for (int c = 0; c < ncoord; c++) moment_arms[c] = 0.0;
    double length = 0.0;
    path_node nodes[2];
    int have_prev = 0;
    for (int i = 0; i < mu->npoint; i++) {
        int ip = mu->point_adr + i;
        const msk_path_point *pt = &m->points[ip];
        d->point_active[ip] = (unsigned char)msk_path_point_active(pt, d->q);
        if (!d->point_active[ip]) continue;
        path_node *cur = &nodes[have_prev ? 1 : 0];
        double loc[3], *x = d->point_pos + 3 * ip;
        point_location(m, pt, d->q, loc, cur->dloc);
        body_point(d, pt->body, loc, x);
        cur->pt = pt;
        cur->moves = m->body_coord + (size_t)pt->body * m->ncoord;
        cur->x = x;
        if (have_prev) {
            const path_node *prev = &nodes[0];
            double u[3] = {x[0] - prev->x[0], x[1] - prev->x[1], x[2] - prev->x[2]};
            double len = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
            length += len;
            if (len > 0.0) {
                for (int e = 0; e < 3; e++) u[e] /= len;
                segment_arms(m, d, prev, cur, u, ncoord, coords, moment_arms);
            }
            nodes[0] = nodes[1];
        }
        have_prev = 1;
    }
    return length;
}

double msk_path_length(const msk_model *m, msk_data *d, int muscle, int ncoord,
                       const int *coords, double *moment_arms)
{
    return path_length(m, d, &m->muscles[muscle].path, ncoord, coords, moment_arms);
}

double msk_path_force_length(const msk_model *m, msk_data *d, int path_force, int ncoord,
                             const int *coords, double *moment_arms)
{
    return path_length(m, d, &m->path_forces[path_force].path, ncoord, coords, moment_arms);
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

/* Marks on_path[] with every body on the tree path joining the path's point
 * bodies (the lowest common ancestor included). */
static void mark_tree_path(const msk_model *m, const msk_path *mu, unsigned char *on_path)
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
static int candidate_coordinates(const msk_model *m, const msk_path *mu,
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
    /* A coupler's dependent coordinate follows its independent one: the
       path moves with the independent coordinate, whose moment arm carries
       the dependent's share. */
    for (int c = 0; c < m->ncoupler; c++)
        if (cand[m->couplers[c].dependent]) {
            cand[m->couplers[c].dependent] = 0;
            cand[m->couplers[c].independent] = 1;
        }
    /* A locked coordinate holds its value (OpenSim's Coordinate locked):
       never one of a muscle's coordinates, never sampled. */
    int n = 0;
    for (int k = 0; k < m->ncoord; k++) {
        if (m->coords[k].locked) cand[k] = 0;
        n += cand[k];
    }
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

/* The two lists of paths in a model: each has its own coordinate and body
 * lists, which its msk_path's coord_adr and body_adr index. */
typedef enum path_kind { MUSCLES, PATH_FORCES } path_kind;
#define NKIND 2

static const char *const KIND_NAME[NKIND] = {"muscle", "path force"};

static int path_count(const msk_model *m, path_kind kind)
{
    return kind == MUSCLES ? m->nmuscle : m->npath_force;
}

static msk_path *path_at(const msk_model *m, path_kind kind, int i)
{
    return kind == MUSCLES ? &m->muscles[i].path : &m->path_forces[i].path;
}

static int path_name(const msk_model *m, path_kind kind, int i)
{
    return kind == MUSCLES ? m->muscles[i].name : m->path_forces[i].name;
}

static int find_path(const msk_model *m, path_kind kind, const char *name)
{
    return kind == MUSCLES ? msk_model_muscle(m, name) : msk_model_path_force(m, name);
}

/* The coordinate and body lists of one kind, to fill or replace. */
typedef struct path_lists {
    int *ncoord, **coords;
    int *nbody, **bodies;
} path_lists;

static path_lists lists_of(msk_model *m, path_kind kind)
{
    if (kind == MUSCLES)
        return (path_lists){&m->nmuscle_coord, &m->muscle_coords, &m->nmuscle_body, &m->muscle_bodies};
    return (path_lists){&m->npath_force_coord, &m->path_force_coords, &m->npath_force_body,
                        &m->path_force_bodies};
}

static void lists_clear(path_lists l)
{
    free(*l.coords);
    free(*l.bodies);
    *l.coords = *l.bodies = NULL;
    *l.ncoord = *l.nbody = 0;
}

/* Per path of one kind during topology: its candidate coordinates (tree
 * path) and the largest |moment arm| seen about each. */
typedef struct topo_work {
    path_kind kind;
    int npath;
    int *cand_adr, *ncand, *cand;  /* npath, npath, sum of ncand     */
    double *max_arm;               /* like cand                      */
    unsigned char *on_path;        /* npath x nbody                  */
} topo_work;

static void topo_work_free(topo_work *w)
{
    free(w->cand_adr);
    free(w->ncand);
    free(w->cand);
    free(w->max_arm);
    free(w->on_path);
}

static int topo_candidates(const msk_model *m, topo_work *w)
{
    size_t np = (size_t)w->npath + 1;
    w->cand_adr = malloc(sizeof *w->cand_adr * np);
    w->ncand = malloc(sizeof *w->ncand * np);
    w->on_path = calloc(np * (size_t)m->nbody, 1);
    unsigned char *flags = malloc((size_t)m->ncoord + 1);
    if (!w->cand_adr || !w->ncand || !w->on_path || !flags) {
        free(flags);
        return MSK_FAIL;
    }
    int total = 0;
    for (int i = 0; i < w->npath; i++) {
        unsigned char *on_path = w->on_path + (size_t)i * m->nbody;
        mark_tree_path(m, path_at(m, w->kind, i), on_path);
        w->cand_adr[i] = total;
        w->ncand[i] = candidate_coordinates(m, path_at(m, w->kind, i), on_path, flags);
        total += w->ncand[i];
    }
    w->cand = malloc(sizeof *w->cand * ((size_t)total + 1));
    w->max_arm = calloc((size_t)total + 1, sizeof *w->max_arm);
    for (int i = 0; i < w->npath && w->cand && w->max_arm; i++) {
        candidate_coordinates(m, path_at(m, w->kind, i), w->on_path + (size_t)i * m->nbody, flags);
        int n = 0;
        for (int k = 0; k < m->ncoord; k++)
            if (flags[k]) w->cand[w->cand_adr[i] + n++] = k;
    }
    free(flags);
    return w->cand && w->max_arm ? MSK_OK : MSK_FAIL;
}

/* Pose `p` of the topology scan: 0 is the default pose; the others draw
 * every coordinate with a range uniformly in it (fixed Philox stream, so
 * the topology is a pure function of the model and the ranges). */
static void topo_pose(const msk_model *m, const double *lo, const double *hi, int p, double *q, double *u)
{
    for (int k = 0; k < m->ncoord; k++) q[k] = m->coords[k].default_value;
    if (p == 0 || !lo) return;
    msk_rng_uniform(TOPOLOGY_SEED, 0, (uint32_t)p, 0, 0, m->ncoord, u);
    for (int k = 0; k < m->ncoord; k++)
        if (lo[k] < hi[k]) q[k] = lo[k] + (hi[k] - lo[k]) * u[k];
}

/* Moment arms of every path of w at the pose of d (after msk_kinematics)
 * into the largest |moment arm| seen. */
static void topo_measure(const msk_model *m, msk_data *d, topo_work *w, double *arms)
{
    for (int i = 0; i < w->npath; i++) {
        double *max = w->max_arm + w->cand_adr[i];
        path_length(m, d, path_at(m, w->kind, i), w->ncand[i], w->cand + w->cand_adr[i], arms);
        for (int c = 0; c < w->ncand[i]; c++)
            if (fabs(arms[c]) > max[c]) max[c] = fabs(arms[c]);
    }
}

/* The kept coordinates and the bodies of path i into its kind's lists. */
static int topo_commit(msk_model *m, const topo_work *w, int i, int *list)
{
    msk_path *path = path_at(m, w->kind, i);
    path_lists l = lists_of(m, w->kind);
    int kept = 0;
    for (int c = 0; c < w->ncand[i]; c++)
        if (w->max_arm[w->cand_adr[i] + c] > MOMENT_ARM_THRESHOLD) list[kept++] = w->cand[w->cand_adr[i] + c];
    path->coord_adr = *l.ncoord;
    path->ncoord = kept;
    if (append_ints(l.coords, l.ncoord, list, kept)) return MSK_FAIL;
    const unsigned char *on_path = w->on_path + (size_t)i * m->nbody;
    int nb = 0;
    for (int b = 0; b < m->nbody; b++)
        if (on_path[b]) list[nb++] = b;
    path->body_adr = *l.nbody;
    path->nbody = nb;
    return append_ints(l.bodies, l.nbody, list, nb);
}

int msk_path_topology_rule(msk_model *m, msk_topology_rule rule, const double *lo, const double *hi,
                           msk_error *err)
{
    size_t wide = (size_t)(m->ncoord > m->nbody ? m->ncoord : m->nbody) + 1;
    topo_work w[NKIND] = {{0}};
    msk_data *d = msk_data_create(m);
    int *list = malloc(sizeof *list * wide);
    double *arms = malloc(sizeof *arms * wide), *u = malloc(sizeof *u * wide);
    int status = d && list && arms && u ? MSK_OK : MSK_FAIL;
    for (int kind = 0; kind < NKIND; kind++) {
        lists_clear(lists_of(m, kind));
        w[kind].kind = kind;
        w[kind].npath = path_count(m, kind);
        if (status == MSK_OK) status = topo_candidates(m, &w[kind]);
    }
    int npose = rule == MSK_TOPOLOGY_DEFAULT_POSE || !lo ? 1 : 1 + TOPOLOGY_POSES;
    for (int p = 0; p < npose && status == MSK_OK; p++) {
        topo_pose(m, lo, hi, p, d->q, u);
        msk_kinematics(m, d);
        for (int kind = 0; kind < NKIND; kind++) topo_measure(m, d, &w[kind], arms);
    }
    for (int kind = 0; kind < NKIND; kind++) {
        for (int i = 0; i < w[kind].npath && status == MSK_OK; i++) status = topo_commit(m, &w[kind], i, list);
        topo_work_free(&w[kind]);
    }
    msk_data_destroy(d);
    free(list);
    free(arms);
    free(u);
    if (status) return msk_error_set(err, "out of memory");
    return MSK_OK;
}

int msk_path_topology(msk_model *m, msk_error *err)
{
    double *lo = malloc(sizeof *lo * 2 * ((size_t)m->ncoord + 1));
    if (!lo) return msk_error_set(err, "out of memory");
    double *hi = lo + m->ncoord + 1;
    msk_plan_default_ranges(m, lo, hi);
    int status = msk_path_topology_rule(m, MSK_TOPOLOGY_RANGES, lo, hi, err);
    free(lo);
    return status;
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

/* Replaces the topology of m's paths of one kind by that of generic's. The
 * generic model is only read: its lists are taken from a shallow copy, whose
 * fields lists_of may point at. */
static int topology_copy_kind(msk_model *m, const msk_model *generic, path_kind kind, msk_error *err)
{
    msk_model view = *generic;
    path_lists g = lists_of(&view, kind), own = lists_of(m, kind);
    int npath = path_count(generic, kind);
    const char *what = KIND_NAME[kind];
    int *coords = malloc(sizeof *coords * (size_t)(*g.ncoord + 1));
    int *bodies = malloc(sizeof *bodies * (size_t)(*g.nbody + 1));
    int *owner = malloc(sizeof *owner * (size_t)(npath + 1));
    if (!coords || !bodies || !owner) {
        free(coords); free(bodies); free(owner);
        return msk_error_set(err, "out of memory");
    }
    int status = map_by_name(generic, *g.coords, *g.ncoord, m, coords, msk_model_coordinate, coord_name,
                             "coordinate", err);
    if (!status)
        status = map_by_name(generic, *g.bodies, *g.nbody, m, bodies, msk_model_body, body_name, "body", err);
    for (int i = 0; i < npath && !status; i++) {
        const char *name = MSK_NAME(generic, path_name(generic, kind, i));
        owner[i] = find_path(m, kind, name);
        if (owner[i] < 0)
            status = msk_error_set(err, "%s '%s' of the generic model is not in the model", what, name);
    }
    if (!status && npath != path_count(m, kind))
        status = msk_error_set(err, "the model has %d %ss, the generic model %d", path_count(m, kind), what,
                               npath);
    if (status) { free(coords); free(bodies); free(owner); return MSK_FAIL; }
    for (int i = 0; i < npath; i++) {
        const msk_path *gp = path_at(generic, kind, i);
        msk_path *p = path_at(m, kind, owner[i]);
        p->coord_adr = gp->coord_adr;
        p->ncoord = gp->ncoord;
        p->body_adr = gp->body_adr;
        p->nbody = gp->nbody;
    }
    lists_clear(own);
    *own.coords = coords;
    *own.bodies = bodies;
    *own.ncoord = *g.ncoord;
    *own.nbody = *g.nbody;
    free(owner);
    return MSK_OK;
}

int msk_path_topology_copy(msk_model *m, const msk_model *generic, msk_error *err)
{
    for (int kind = 0; kind < NKIND; kind++)
        if (topology_copy_kind(m, generic, kind, err)) return MSK_FAIL;
    return MSK_OK;
}

/* ---- moment arms as OpenSim reports them --------------------------------- */
/* B(q): omega_FM (in F) = B qdot for body-fixed X-Y-Z angles q, columns
 * e_x, Rx(q0) e_y, Rx(q0) Ry(q1) e_z (row-major). */
static void euler_rate_map(const double q[3], double B[9])
{
    double c0 = cos(q[0]), s0 = sin(q[0]), c1 = cos(q[1]), s1 = sin(q[1]);
    const double cols[3][3] = {{1, 0, 0}, {0, c0, s0}, {s1, -s0 * c1, c0 * c1}};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) B[3 * r + c] = cols[c][r];
}

/* x = A^-T b for a 3x3 A (Cramer's rule: A is well conditioned away from
   the Euler singularity cos q1 = 0, where OpenSim's value is infinite too). */
static void solve_transposed(const double A[9], const double b[3], double x[3])
{
    double T[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) T[3 * r + c] = A[3 * c + r];
    double det = T[0] * (T[4] * T[8] - T[5] * T[7]) - T[1] * (T[3] * T[8] - T[5] * T[6]) +
                 T[2] * (T[3] * T[7] - T[4] * T[6]);
    for (int k = 0; k < 3; k++) {
        double M[9];
        memcpy(M, T, sizeof M);
        for (int r = 0; r < 3; r++) M[3 * r + k] = b[r];
        x[k] = (M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) +
                M[2] * (M[3] * M[7] - M[4] * M[6])) / det;
    }
}

void msk_path_opensim_moment_arms(const msk_model *m, msk_data *d, int muscle, int ncoord, const int *coords,
                                  double *moment_arms)
{
    for (int j = 0; j < m->njoint; j++) {
        const msk_joint *jt = &m->joints[j];
        if (jt->type != MSK_JOINT_BALL && jt->type != MSK_JOINT_FREE) continue;
        /* the joint's rotation coordinates are its first three (rx, ry, rz) */
        int rot[3] = {jt->coord_adr, jt->coord_adr + 1, jt->coord_adr + 2}, listed = 0;
        for (int c = 0; c < ncoord; c++) listed |= coords[c] >= rot[0] && coords[c] <= rot[2];
        if (!listed) continue;
        double r_q[3], r_u[3], B[9], q[3] = {d->q[rot[0]], d->q[rot[1]], d->q[rot[2]]};
        msk_path_length(m, d, muscle, 3, rot, r_q);
        euler_rate_map(q, B);
        solve_transposed(B, r_q, r_u); /* r_u = N^T r_q, N = B^-1 */
        for (int c = 0; c < ncoord; c++)
            if (coords[c] >= rot[0] && coords[c] <= rot[2]) moment_arms[c] = r_u[coords[c] - rot[0]];
    }
}
