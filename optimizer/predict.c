/* predict.c - the predictive simulation's NLP (predict.h): layout, bounds and
 * scales, the per-node evaluation with its exact local Jacobian, and the
 * constraint blocks and objective on the NLP layer (nlp.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "msk/muscle.h"
#include "msk/osim.h"
#include "predict_internal.h"

#define DEG (3.14159265358979323846 / 180.0)

const double predict_tau[4] = {0.0, 0.155051025721682, 0.644948974278318, 1.0};
const double predict_C[3][4] = {
    {-4.139387691339813, 3.224744871391588, 1.167840084690406, -0.253197264742181},
    {1.739387691339811, -3.567840084690404, 0.775255128608413, 1.053197264742181},
    {-3.0, 5.531972647421812, -7.531972647421804, 5.0},
};
const double predict_B[4] = {0.0, 0.376403062700467, 0.512485826188421, 0.111111111111111};

/* ---- spec 6.2: bounds and scales per coordinate (degrees unless metres) ---- */
typedef struct coord_spec {
    const char *name;                /* without _r / _l                       */
    double lo, hi, q_scale, qd_bound, qd_scale, qdd_bound, qdd_scale;
    int metres;
} coord_spec;

static const coord_spec coord_specs[] = {
    {"pelvis_tilt", -45, 15, 20, 1000, 70.6, 1e5, 1133, 0},
    {"pelvis_list", -23.9, 20.7, 23.9, 1000, 355.7, 1e5, 5273, 0},
    {"pelvis_rotation", -45, 45, 14.9, 1000, 171.7, 1e5, 3526.5, 0},
    {"pelvis_tx", 0, 3, 2, 20, 4, 100, 61.36, 1},
    {"pelvis_ty", 0.6, 1.1, 1.1, 4, 1.375, 300, 16.9, 1},
    {"pelvis_tz", -0.3, 0.3, 0.1, 4, 0.48, 200, 5.91, 1},
    {"lumbar_extension", -20, 20, 16, 1000, 199, 1e5, 3027, 0},
    {"lumbar_bending", -25.5, 30.4, 30.4, 1000, 442.5, 1e5, 6288, 0},
    {"lumbar_rotation", -38.1, 37.7, 38.1, 1000, 206.3, 1e5, 2220, 0},
    {"hip_flexion", -109.9, 121.4, 121.4, 2000, 1252, 1.5e5, 11542, 0},
    {"hip_adduction", -36.6, 41.2, 41.2, 2000, 587, 1.5e5, 8339, 0},
    {"hip_rotation", -10, 10, 29, 2500, 399, 1e6, 7842, 0},
    {"knee_angle", -175, 10, 175, 2500, 2263, 1e6, 25312, 0},
    {"ankle_angle", -81.2, 77.6, 81.2, 5000, 1489, 4e6, 24657, 0},
    {"subtalar_angle", -47, 51.8, 51.8, 5000, 853.2, 2e6, 13344, 0},
    {"mtp_angle", -60, 60, 60, 5000, 744.9, 2e6, 28648, 0},
    {"arm_flex", -70, 50, 34.66, 5000, 309.6, 4e5, 3824, 0},
    {"arm_add", -42.6, 5, 42.6, 5000, 239, 4e5, 2259.6, 0},
    {"arm_rot", -13.2, 19.4, 19.4, 5000, 346, 4e5, 6582, 0},
    {"elbow_flex", 0, 115, 115, 5000, 739, 4e5, 5401, 0},
};

/* The spec row of a coordinate: its name without a trailing _r / _l. */
static const coord_spec *find_coord_spec(const char *name)
{
    size_t n = strlen(name);
    if (n > 2 && (!strcmp(name + n - 2, "_r") || !strcmp(name + n - 2, "_l"))) n -= 2;
    for (size_t i = 0; i < sizeof coord_specs / sizeof coord_specs[0]; i++)
        if (strlen(coord_specs[i].name) == n && !strncmp(coord_specs[i].name, name, n)) return &coord_specs[i];
    return NULL;
}

/* Index of the name with _r and _l swapped among names (self if unsided). */
static int mirror_of(const msk_model *m, int k, int muscles)
{
    const char *name = muscles ? MSK_NAME(m, m->muscles[k].name) : MSK_NAME(m, m->coords[k].name);
    size_t n = strlen(name);
    if (n < 2 || name[n - 2] != '_' || (name[n - 1] != 'r' && name[n - 1] != 'l')) return k;
    char buf[256];
    snprintf(buf, sizeof buf, "%.*s_%c", (int)(n - 2), name, name[n - 1] == 'r' ? 'l' : 'r');
    return muscles ? msk_model_muscle(m, buf) : msk_model_coordinate(m, buf);
}

static int is_antisymmetric(const char *name)
{
    static const char *const anti[] = {"pelvis_list", "pelvis_rotation", "pelvis_tz", "lumbar_bending",
                                       "lumbar_rotation"};
    for (size_t i = 0; i < sizeof anti / sizeof anti[0]; i++)
        if (!strcmp(name, anti[i])) return 1;
    return 0;
}

/* ---- layout -------------------------------------------------------------- */
static void make_layout(predict_problem *p)
{
    predict_layout *L = &p->L;
    L->N = p->cfg.mesh > 0 ? p->cfg.mesh : 50;
    L->nnode = 3 * L->N + 1;
    L->nq = p->model->ncoord;
    L->nm = p->model->nmuscle;
    L->narm = 8;
    L->nres = p->cfg.task == PREDICT_SPRINT ? 2 : 0;
    L->s_q = 0;
    L->s_qd = L->nq;
    L->s_a = 2 * L->nq;
    L->s_ft = L->s_a + L->nm;
    L->s_arm = L->s_ft + L->nm;
    L->nstate = L->s_arm + L->narm;
    L->c_qdd = 0;
    L->c_dft = L->nq;
    L->c_res = L->c_dft + L->nm;
    L->nfree = p->cfg.shape_free ? 12 : 0;
    L->c_s = L->c_res + L->nres;
    L->nvol = 0;
    if (p->cfg.volume_free)
        for (int i = 0; i < L->nm; i++) L->nvol += p->volume_group[i] == i;
    L->c_v = L->c_s + L->nfree;
    L->nslack = L->c_v + L->nvol;
    L->u_adot = 0;
    L->u_earm = L->nm;
    L->nctrl = L->nm + L->narm;
    L->tf = 0;
    L->state0 = 1;
    L->slack0 = L->state0 + L->nnode * L->nstate;
    L->ctrl0 = L->slack0 + 3 * L->N * L->nslack;
    L->nx = L->ctrl0 + L->N * L->nctrl;
    /* node-local variables */
    p->loc_q = 0;
    p->loc_qd = L->nq;
    p->loc_a = 2 * L->nq;
    p->loc_ft = p->loc_a + L->nm;
    p->loc_arm = p->loc_ft + L->nm;
    p->loc_qdd = p->loc_arm + L->narm;
    p->loc_dft = p->loc_qdd + L->nq;
    p->loc_res = p->loc_dft + L->nm;
    p->loc_s = p->loc_res + L->nres;
    p->loc_v = p->loc_s + L->nfree;
    p->loc_adot = p->loc_v + L->nvol;
    p->loc_earm = p->loc_adot + L->nm;
    p->nloc = p->loc_earm + L->narm;
}

int predict_local_global(const predict_problem *p, int n, int loc)
{
    const predict_layout *L = &p->L;
    int k = (n - 1) / 3;
    if (loc < p->loc_qdd) return L->state0 + n * L->nstate + loc;
    if (loc < p->loc_adot) return L->slack0 + (n - 1) * L->nslack + (loc - p->loc_qdd);
    return L->ctrl0 + k * L->nctrl + (loc - p->loc_adot);
}

/* ---- coordinates, muscles, task ------------------------------------------- */
static int classify_coordinates(predict_problem *p, msk_error *err)
{
    const msk_model *m = p->model;
    int narm = 0, nmtp = 0;
    if (m->ncoord > 64 || m->nmuscle > 256) return msk_error_set(err, "predict: model too large for the problem");
    for (int k = 0; k < m->ncoord; k++) {
        const char *name = MSK_NAME(m, m->coords[k].name);
        const coord_spec *cs = find_coord_spec(name);
        if (!cs) return msk_error_set(err, "predict: coordinate %s is not one of the predictive simulations' 31", name);
        p->arm_index[k] = p->mtp_index[k] = -1;
        if (!strncmp(name, "pelvis_", 7)) p->role[k] = ROLE_PELVIS;
        else if (!strncmp(name, "arm_", 4) || !strncmp(name, "elbow_", 6)) {
            p->role[k] = ROLE_ARM;
            if (narm == 8) return msk_error_set(err, "predict: more than 8 arm coordinates");
            p->arm_coord[narm] = k;
            p->arm_index[k] = narm++;
        } else if (msk_passive_is_mtp(name)) {
            p->role[k] = ROLE_MTP;
            if (nmtp == 2) return msk_error_set(err, "predict: more than 2 mtp coordinates");
            p->mtp_coord[nmtp] = k;
            p->mtp_index[k] = nmtp++;
        } else p->role[k] = ROLE_MUSCLE;
        p->limited[k] = p->limits[k].line > 0;
        double u = cs->metres ? 1.0 : DEG;
        p->q_scale[k] = cs->q_scale * u;
        p->qd_scale[k] = cs->qd_scale * u;
        p->qdd_scale[k] = cs->qdd_scale * u;
        p->mirror_coord[k] = mirror_of(m, k, 0);
        p->antisym[k] = is_antisymmetric(name);
        if (p->mirror_coord[k] < 0) return msk_error_set(err, "predict: coordinate %s has no mirror", name);
    }
    if (narm != 8 || nmtp != 2) return msk_error_set(err, "predict: expected 8 arm and 2 mtp coordinates, found %d and %d", narm, nmtp);
    for (int i = 0; i < 8; i++) {
        int mk = p->mirror_coord[p->arm_coord[i]];
        p->mirror_arm[i] = p->arm_index[mk];
    }
    for (int i = 0; i < m->nmuscle; i++) {
        p->mirror_muscle[i] = mirror_of(m, i, 1);
        if (p->mirror_muscle[i] < 0)
            return msk_error_set(err, "predict: muscle %s has no mirror", MSK_NAME(m, m->muscles[i].name));
    }
    /* spec 6.6's ties: pelvis = torso = humerus = ulna = radius = hand (group
       0), femur (1), tibia (2), the six foot bodies (3) */
    static const char *const group_of[4][10] = {
        {"pelvis", "torso", "humerus_r", "humerus_l", "ulna_r", "ulna_l", "radius_r", "radius_l", "hand_r", "hand_l"},
        {"femur_r", "femur_l"}, {"tibia_r", "tibia_l"},
        {"talus_r", "talus_l", "calcn_r", "calcn_l", "toes_r", "toes_l"}};
    if (m->nbody > 256) return msk_error_set(err, "predict: model too large for the problem");
    for (int b = 0; b < m->nbody; b++) p->body_group[b] = -1;
    for (int g = 0; g < 4; g++)
        for (int i = 0; i < 10 && group_of[g][i]; i++) {
            int b = msk_model_body(m, group_of[g][i]);
            if (b > 0) p->body_group[b] = g;
        }
    /* a pair's free volume factor: the first of the two in model order; its
       slot among the free ones counts the pairs before it */
    for (int i = 0, nslot = 0; i < m->nmuscle; i++) {
        int j = p->mirror_muscle[i];
        p->volume_group[i] = j < i ? p->volume_group[j] : i;
        p->volume_slot[i] = j < i ? p->volume_slot[p->volume_group[i]] : nslot++;
    }
    p->tx = msk_model_coordinate(m, "pelvis_tx");
    p->ty = msk_model_coordinate(m, "pelvis_ty");
    static const char *const pairs[PREDICT_NDIST][2] = {{"calcn_r", "calcn_l"}, {"femur_r", "hand_r"},
                                                        {"femur_l", "hand_l"}, {"tibia_r", "tibia_l"},
                                                        {"toes_r", "toes_l"}, {"toes_r", NULL}, {"toes_l", NULL}};
    for (int d = 0; d < PREDICT_NDIST; d++) {
        p->dist_body[d][0] = msk_model_body(m, pairs[d][0]);
        p->dist_body[d][1] = pairs[d][1] ? msk_model_body(m, pairs[d][1]) : -1;
        if (p->dist_body[d][0] <= 0 || (pairs[d][1] && p->dist_body[d][1] <= 0))
            return msk_error_set(err, "predict: the model lacks body %s or %s", pairs[d][0], pairs[d][1] ? pairs[d][1] : "");
    }
    return MSK_OK;
}

static void task_settings(predict_problem *p)
{
    double e = p->cfg.task == PREDICT_SPRINT ? 1e-4 : 1.0;
    p->w_met = 500 * e;
    p->w_act = 2000 * e;
    p->w_acc = 50000 * e;
    p->w_arm = 1e6 * e;
    p->w_pas = 1000 * e;
    p->speed = p->cfg.task == PREDICT_SPRINT ? 7.5 : 3.33;
    p->mtp = msk_passive_mtp_spring(p->cfg.task == PREDICT_SPRINT ? MSK_GAIT_SPRINT : MSK_GAIT_MARATHON);
}

/* ---- set-up of the models ------------------------------------------------- */
static int load_models(predict_problem *p, msk_error *err)
{
    const predict_config *c = &p->cfg;
    char path[4096];
    if (!(p->model = msk_osim_read(c->model_path, err))) return MSK_FAIL;
    msk_model *m = p->model;
    if (cap_networks_load(&p->nets, m, c->model_path, c->weights_dir, err)) return MSK_FAIL;
    p->have_nets = 1;
    for (int i = 0; i < m->nmuscle; i++)
        if (!p->nets.net[i])
            return msk_error_set(err, "predict: muscle %s has no vetted network (%s)", MSK_NAME(m, m->muscles[i].name),
                                 p->nets.reason[i]);
    p->sigma = calloc((size_t)m->nmuscle, sizeof *p->sigma);
    p->slow = calloc((size_t)m->nmuscle, sizeof *p->slow);
    p->limits = calloc((size_t)m->ncoord, sizeof *p->limits);
    p->factors = malloc(sizeof *p->factors * 3 * (size_t)m->nbody);
    p->c_m = malloc(sizeof *p->c_m * (size_t)m->nmuscle);
    if (!p->sigma || !p->slow || !p->limits || !p->factors || !p->c_m) return msk_error_set(err, "out of memory");
    for (int i = 0; i < 3 * m->nbody; i++) p->factors[i] = c->factors ? c->factors[i] : 1.0;
    p->factors[0] = p->factors[1] = p->factors[2] = 1.0;
    for (int i = 0; i < m->nmuscle; i++) p->c_m[i] = c->c_m ? c->c_m[i] : 1.0;
    snprintf(path, sizeof path, "%s/reference/muscle_parameters.tsv", c->shared_dir);
    if (msk_muscle_read_parameters(path, m, p->sigma, p->slow, NULL, err)) return MSK_FAIL;
    snprintf(path, sizeof path, "%s/reference/joint_limit_torques.tsv", c->shared_dir);
    if (msk_passive_read_limits(path, m, p->limits, err)) return MSK_FAIL;
    snprintf(path, sizeof path, "%s/reference/contact_spheres.tsv", c->shared_dir);
    msk_contact_gait gait = c->task == PREDICT_SPRINT ? MSK_CONTACT_SPRINT : MSK_CONTACT_RUNNING;
    if (!(p->contact = msk_contact_read(m, path, gait, err))) return MSK_FAIL;
    if (!(p->sk = msk_skeleton_create(m, MSK_SHAPE_PAPER, p->contact, err))) return MSK_FAIL;
    msk_muscle_set_config mc = {.model = m,
                                .nets = (const msk_mlp *const *)p->nets.net,
                                .sources = (const int *const *)p->nets.source,
                                .sigma = p->sigma,
                                .slow_twitch = p->slow,
                                .limits = p->limits,
                                .gait = c->task == PREDICT_SPRINT ? MSK_GAIT_SPRINT : MSK_GAIT_MARATHON,
                                .geometry = c->native_geometry ? MSK_GEOMETRY_NATIVE : MSK_GEOMETRY_NETWORKS};
    if (!(p->ms = msk_muscle_set_create(&mc, err))) return MSK_FAIL;
    msk_skeleton_get_layout(p->sk, &p->SL);
    msk_muscle_set_get_layout(p->ms, &p->ML);
    return MSK_OK;
}

/* ---- the node pattern ------------------------------------------------------ */
/* Node rows: 92 equilibrium, 31 joint equations, 2 x 92 activation bounds,
 * 7 distances. */
enum { ROWS_EQ = 0 };
static int row_dyn(const predict_problem *p, int k) { return p->L.nm + k; }
static int row_act(const predict_problem *p, int i, int upper) { return p->L.nm + p->L.nq + 2 * i + upper; }
static int row_dist(const predict_problem *p, int d) { return p->L.nm + p->L.nq + 2 * p->L.nm + d; }

/* Local column of body b's factor along axis a: its group's free factor, or
 * -1 (a fixed shape, or a body of no group). */
static int free_factor_local(const predict_problem *p, int b, int a)
{
    if (!p->L.nfree || p->body_group[b] < 0) return -1;
    return p->loc_s + 3 * p->body_group[b] + a;
}

int predict_volume_slot(const predict_problem *p, int i) { return p->volume_slot[i]; }

void predict_solution_body(const predict_problem *p, const double *x, double *factors, double *c_m)
{
    const predict_layout *L = &p->L;
    const msk_model *m = p->model;
    int base = L->slack0 + L->c_s; /* node 1 */
    memcpy(factors, p->factors, sizeof(double) * 3 * (size_t)m->nbody);
    memcpy(c_m, p->c_m, sizeof(double) * (size_t)m->nmuscle);
    for (int b = 1; L->nfree && b < m->nbody; b++)
        if (p->body_group[b] >= 0)
            for (int ax = 0; ax < 3; ax++) {
                int i = base + 3 * p->body_group[b] + ax;
                factors[3 * b + ax] = x[i] * p->scale[i];
            }
    for (int i = 0; L->nvol && i < m->nmuscle; i++) {
        int v = base + L->nfree + predict_volume_slot(p, i);
        c_m[i] = x[v] * p->scale[v];
    }
}

/* Local column of muscle i's free volume factor, or -1 (fixed volumes). */
static int free_volume_local(const predict_problem *p, int i)
{
    return p->L.nvol ? p->loc_v + predict_volume_slot(p, i) : -1;
}

/* Local column of a muscle-set input column, or -1 (fixed factors, volume
 * factors). */
static int muscle_input_local(const predict_problem *p, int col)
{
    const msk_muscle_set_layout *M = &p->ML;
    if (col < M->qdot) return p->loc_q + col;
    if (col < M->scale) return p->loc_qd + col - M->qdot;
    if (col < M->activation) return free_factor_local(p, 1 + (col - M->scale) / 3, (col - M->scale) % 3);
    if (col < M->tendon_force) return p->loc_a + col - M->activation;
    if (col < M->tendon_force_rate) return p->loc_ft + col - M->tendon_force;
    if (col < M->volume) return p->loc_dft + col - M->tendon_force_rate;
    return free_volume_local(p, col - M->volume);
}

/* Two coordinates related through a body both move: the skeleton's tau_k can
 * depend on q_l, qdot_l, qddot_l. */
static int coords_related(const msk_model *m, int k, int l)
{
    for (int b = 1; b < m->nbody; b++)
        if (m->body_coord[b * m->ncoord + k] && m->body_coord[b * m->ncoord + l]) return 1;
    return 0;
}

static int moves_body(const msk_model *m, int b, int l) { return b > 0 && m->body_coord[b * m->ncoord + l]; }

static int build_node_pattern(predict_problem *p, msk_error *err)
{
    const msk_model *m = p->model;
    const predict_layout *L = &p->L;
    p->nrow_node = L->nm + L->nq + 2 * L->nm + PREDICT_NDIST;
    unsigned char *mask = calloc((size_t)p->nrow_node * p->nloc, 1);
    p->row_entry = malloc(sizeof(int) * ((size_t)p->nrow_node + 1));
    if (!mask || !p->row_entry) { free(mask); return msk_error_set(err, "out of memory"); }
#define MARK(r, c) mask[(size_t)(r) * p->nloc + (c)] = 1
    const int *mrows = msk_muscle_set_pattern_rows(p->ms), *mcols = msk_muscle_set_pattern_cols(p->ms);
    for (int e = 0; e < p->ML.nnz; e++) {
        int r = mrows[e], lc = muscle_input_local(p, mcols[e]);
        if (lc < 0) continue;
        if (r < p->ML.muscle_torque && r % MSK_MUSCLE_POINT_NOUT == MSK_MP_RESIDUAL) MARK(ROWS_EQ + r / MSK_MUSCLE_POINT_NOUT, lc);
        if (r >= p->ML.total_torque && r < p->ML.metabolic_rate) {
            int k = r - p->ML.total_torque;
            if (p->role[k] == ROLE_MUSCLE || p->role[k] == ROLE_MTP) MARK(row_dyn(p, k), lc);
        }
    }
    for (int k = 0; k < L->nq; k++) {
        for (int l = 0; l < L->nq; l++)
            if (coords_related(m, k, l)) {
                MARK(row_dyn(p, k), p->loc_q + l);
                MARK(row_dyn(p, k), p->loc_qd + l);
                MARK(row_dyn(p, k), p->loc_qdd + l);
            }
        if (p->role[k] == ROLE_ARM) {
            MARK(row_dyn(p, k), p->loc_arm + p->arm_index[k]);
            MARK(row_dyn(p, k), p->loc_qd + k);
        }
        if (p->role[k] == ROLE_MTP && L->nres) MARK(row_dyn(p, k), p->loc_res + p->mtp_index[k]);
        for (int f = 0; f < L->nfree; f++) MARK(row_dyn(p, k), p->loc_s + f);
    }
    for (int i = 0; i < L->nm; i++)
        for (int u = 0; u < 2; u++) {
            MARK(row_act(p, i, u), p->loc_a + i);
            MARK(row_act(p, i, u), p->loc_adot + i);
        }
    for (int d = 0; d < PREDICT_NDIST; d++)
        for (int l = 0; l < L->nq; l++)
            if (moves_body(m, p->dist_body[d][0], l) || moves_body(m, p->dist_body[d][1], l)) MARK(row_dist(p, d), p->loc_q + l);
    for (int d = 0; d < PREDICT_NDIST; d++)
        for (int f = 0; f < L->nfree; f++) MARK(row_dist(p, d), p->loc_s + f);
#undef MARK
    int n = 0;
    for (size_t i = 0; i < (size_t)p->nrow_node * p->nloc; i++) n += mask[i];
    p->node_row = malloc(sizeof(int) * (size_t)n);
    p->node_col = malloc(sizeof(int) * (size_t)n);
    if (!p->node_row || !p->node_col) { free(mask); return msk_error_set(err, "out of memory"); }
    p->node_nnz = 0;
    for (int r = 0; r < p->nrow_node; r++) {
        p->row_entry[r] = p->node_nnz;
        for (int c = 0; c < p->nloc; c++)
            if (mask[(size_t)r * p->nloc + c]) {
                p->node_row[p->node_nnz] = r;
                p->node_col[p->node_nnz++] = c;
            }
    }
    p->row_entry[p->nrow_node] = p->node_nnz;
    free(mask);
    return MSK_OK;
}

/* ---- one collocation node ---------------------------------------------------- */
static void node_locals(const predict_problem *p, const double *x, int n, double *loc)
{
    for (int c = 0; c < p->nloc; c++) {
        int g = predict_local_global(p, n, c);
        loc[c] = x[g] * p->scale[g];
    }
}

/* The node's body factors: the free factors of each body's group, or the
 * problem's fixed ones. */
static void node_factors(const predict_problem *p, const double *loc, double *factors)
{
    const msk_model *m = p->model;
    if (!p->L.nfree) {
        memcpy(factors, p->factors, sizeof(double) * 3 * m->nbody);
        return;
    }
    for (int b = 0; b < m->nbody; b++)
        for (int a = 0; a < 3; a++) {
            int lc = b > 0 ? free_factor_local(p, b, a) : -1;
            factors[3 * b + a] = lc >= 0 ? loc[lc] : 1.0;
        }
}

/* Horizontal (x, z) squared distance of two body origins, or the toe bound. */
static double distance_row(const predict_problem *p, int d, const double *origin, double *grad_b1, double *grad_b2)
{
    const double *o1 = origin + 3 * (p->dist_body[d][0] - 1);
    if (p->dist_body[d][1] < 0) { /* 0.12 - z(toes_r), z(toes_l) + 0.12 */
        double sgn = d == PREDICT_NDIST - 2 ? -1.0 : 1.0;
        grad_b1[0] = grad_b1[1] = 0.0;
        grad_b1[2] = sgn;
        return 0.12 + sgn * o1[2];
    }
    const double *o2 = origin + 3 * (p->dist_body[d][1] - 1);
    double dx = o1[0] - o2[0], dz = o1[2] - o2[2];
    grad_b1[0] = 2 * dx, grad_b1[1] = 0, grad_b1[2] = 2 * dz;
    grad_b2[0] = -2 * dx, grad_b2[1] = 0, grad_b2[2] = -2 * dz;
    return dx * dx + dz * dz;
}

static double sq(double v) { return v * v; }

/* Values (and with jac the local Jacobian) of node n's path constraints and
 * objective integrand. */
static void eval_node(predict_problem *p, thread_work *w, const double *x, int n, int jac)
{
    const predict_layout *L = &p->L;
    const msk_skeleton_layout *S = &p->SL;
    const msk_muscle_set_layout *M = &p->ML;
    node_result *r = &p->nodes[n];
    double *loc = w->loc;
    node_locals(p, x, n, loc);
    const double *q = loc + p->loc_q, *qd = loc + p->loc_qd, *qdd = loc + p->loc_qdd;
    const double *a = loc + p->loc_a, *ft = loc + p->loc_ft, *dft = loc + p->loc_dft, *aarm = loc + p->loc_arm;
    const double *res = loc + p->loc_res, *adot = loc + p->loc_adot, *earm = loc + p->loc_earm;
    node_factors(p, loc, w->factors);
    msk_skeleton_eval(p->sk, w->sd, q, qd, qdd, w->factors, w->skel_out, jac ? w->skel_jac : NULL);
    double *mx = w->mus_x;
    memcpy(mx + M->q, q, sizeof(double) * L->nq);
    memcpy(mx + M->qdot, qd, sizeof(double) * L->nq);
    memcpy(mx + M->scale, w->factors + 3, sizeof(double) * 3 * (p->model->nbody - 1));
    memcpy(mx + M->activation, a, sizeof(double) * L->nm);
    memcpy(mx + M->tendon_force, ft, sizeof(double) * L->nm);
    memcpy(mx + M->tendon_force_rate, dft, sizeof(double) * L->nm);
    for (int i = 0; i < L->nm; i++) {
        int lc = free_volume_local(p, i);
        mx[M->volume + i] = lc >= 0 ? loc[lc] : p->c_m[i];
    }
    msk_muscle_set_eval(p->ms, w->md, mx, w->mus_out, jac ? w->mus_jac : NULL);
    const double *tau = w->skel_out + S->tau, *mo = w->mus_out;
    double *g = r->g, *dL = r->dL, *buf = w->rowbuf;
#define BUF(row, c) buf[(size_t)(row) * p->nloc + (c)]
    /* equilibrium */
    for (int i = 0; i < L->nm; i++) g[ROWS_EQ + i] = mo[M->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_RESIDUAL];
    /* joint equations */
    for (int k = 0; k < L->nq; k++) {
        double v = tau[k];
        switch (p->role[k]) {
        case ROLE_PELVIS: break;
        case ROLE_MUSCLE: v = tau[k] - mo[M->total_torque + k]; break;
        case ROLE_ARM: v = tau[k] / 150 - (aarm[p->arm_index[k]] - 0.1 * qd[k] / 150); break;
        case ROLE_MTP: v = (tau[k] - (L->nres ? res[p->mtp_index[k]] : 0.0) - mo[M->total_torque + k]) / 60; break;
        }
        g[row_dyn(p, k)] = v;
    }
    for (int i = 0; i < L->nm; i++) {
        g[row_act(p, i, 0)] = adot[i] + a[i] / 0.06;
        g[row_act(p, i, 1)] = adot[i] + a[i] / 0.015;
    }
    double gb1[PREDICT_NDIST][3], gb2[PREDICT_NDIST][3];
    for (int d = 0; d < PREDICT_NDIST; d++) g[row_dist(p, d)] = distance_row(p, d, w->skel_out + S->origin, gb1[d], gb2[d]);
    for (int e = 0; e < 12; e++) r->grf[e] = w->skel_out[S->grf + e];
    /* objective integrand (spec 6.5) */
    double met = 0, act = 0, arm = 0, acc = 0, accarm = 0, pas = 0, ctl = 0, edot_total = 0;
    double k_mass = p->k_mass;
    if (L->nfree) msk_muscle_set_scaling(p->ms, w->md, w->factors, NULL, &k_mass, NULL, w->dk);
    double bw = 75.2 * k_mass;
    for (int i = 0; i < L->nm; i++) {
        double ed = mo[M->muscle + i * MSK_MUSCLE_POINT_NOUT + MSK_MP_METABOLIC_RATE];
        met += ed * ed;
        edot_total += ed;
        act += a[i] * a[i];
        ctl += sq(dft[i] / 100) + sq(adot[i] / 100);
    }
    for (int i = 0; i < L->narm; i++) arm += earm[i] * earm[i];
    double tlim[64], dtq[64], dtqd[64];
    for (int k = 0; k < L->nq; k++) {
        if (p->role[k] == ROLE_ARM) accarm += sq(qdd[k] / p->qdd_scale[k]);
        else acc += sq(qdd[k] / p->qdd_scale[k]);
        tlim[k] = p->limited[k] ? msk_passive_limit_torque(&p->limits[k], q[k], qd[k], &dtq[k], &dtqd[k]) : 0.0;
        if (p->limited[k]) pas += tlim[k] * tlim[k];
    }
    double res2 = 0;
    for (int i = 0; i < L->nres; i++) res2 += res[i] * res[i];
    int nlim = 0, nacc = 0;
    for (int k = 0; k < L->nq; k++) { nlim += p->limited[k]; nacc += p->role[k] != ROLE_ARM; }
    r->terms[0] = p->w_met * met / L->nm / bw;
    r->terms[1] = p->w_act * act / L->nm;
    r->terms[2] = p->w_arm * arm / L->narm;
    r->terms[3] = p->w_acc * acc / nacc;
    r->terms[4] = p->w_pas * (pas / nlim + (L->nres ? res2 / L->nres : 0.0));
    r->terms[5] = 0.001 * (ctl / L->nm + accarm / L->narm);
    r->L = r->terms[0] + r->terms[1] + r->terms[2] + r->terms[3] + r->terms[4] + r->terms[5];
    r->edot_total = edot_total;
    if (!jac) return;

    /* ---- local Jacobian, through the row buffer ---- */
    const int *mrows = msk_muscle_set_pattern_rows(p->ms), *mcols = msk_muscle_set_pattern_cols(p->ms);
    for (int e = 0; e < M->nnz; e++) {
        int rr = mrows[e], lc = muscle_input_local(p, mcols[e]);
        if (lc < 0) continue;
        double v = w->mus_jac[e];
        if (rr < M->muscle_torque) {
            int i = rr / MSK_MUSCLE_POINT_NOUT, o = rr % MSK_MUSCLE_POINT_NOUT;
            if (o == MSK_MP_RESIDUAL) BUF(ROWS_EQ + i, lc) += v;
        } else if (rr >= M->total_torque && rr < M->metabolic_rate) {
            int k = rr - M->total_torque;
            if (p->role[k] == ROLE_MUSCLE) BUF(row_dyn(p, k), lc) -= v;
            else if (p->role[k] == ROLE_MTP) BUF(row_dyn(p, k), lc) -= v / 60;
        }
    }
    const double *sj = w->skel_jac;
    for (int k = 0; k < L->nq; k++) {
        double f = p->role[k] == ROLE_ARM ? 1.0 / 150 : p->role[k] == ROLE_MTP ? 1.0 / 60 : 1.0;
        const double *row = sj + (size_t)(S->tau + k) * S->ninput;
        for (int l = 0; l < L->nq; l++) {
            if (!coords_related(p->model, k, l)) continue;
            BUF(row_dyn(p, k), p->loc_q + l) += f * row[S->q + l];
            BUF(row_dyn(p, k), p->loc_qd + l) += f * row[S->qdot + l];
            BUF(row_dyn(p, k), p->loc_qdd + l) += f * row[S->qddot + l];
        }
        if (p->role[k] == ROLE_ARM) {
            BUF(row_dyn(p, k), p->loc_arm + p->arm_index[k]) -= 1.0;
            BUF(row_dyn(p, k), p->loc_qd + k) += 0.1 / 150;
        }
        if (p->role[k] == ROLE_MTP && L->nres) BUF(row_dyn(p, k), p->loc_res + p->mtp_index[k]) -= 1.0 / 60;
        for (int b = 1; L->nfree && b < p->model->nbody; b++)
            for (int ax = 0; ax < 3; ax++) {
                int lc = free_factor_local(p, b, ax);
                if (lc >= 0) BUF(row_dyn(p, k), lc) += f * row[S->scale + 3 * (b - 1) + ax];
            }
    }
    for (int i = 0; i < L->nm; i++) {
        BUF(row_act(p, i, 0), p->loc_a + i) += 1 / 0.06;
        BUF(row_act(p, i, 0), p->loc_adot + i) += 1;
        BUF(row_act(p, i, 1), p->loc_a + i) += 1 / 0.015;
        BUF(row_act(p, i, 1), p->loc_adot + i) += 1;
    }
    for (int d = 0; d < PREDICT_NDIST; d++)
        for (int side = 0; side < 2; side++) {
            int b = p->dist_body[d][side];
            if (b <= 0) continue;
            const double *gb = side ? gb2[d] : gb1[d];
            for (int e = 0; e < 3; e++) {
                if (gb[e] == 0.0) continue;
                const double *row = sj + (size_t)(S->origin + 3 * (b - 1) + e) * S->ninput;
                for (int l = 0; l < L->nq; l++)
                    if (moves_body(p->model, b, l)) BUF(row_dist(p, d), p->loc_q + l) += gb[e] * row[S->q + l];
                for (int bb = 1; L->nfree && bb < p->model->nbody; bb++)
                    for (int ax = 0; ax < 3; ax++) {
                        int lc = free_factor_local(p, bb, ax);
                        if (lc >= 0) BUF(row_dist(p, d), lc) += gb[e] * row[S->scale + 3 * (bb - 1) + ax];
                    }
            }
        }
    /* gather in pattern order, scaled to the NLP variables, and clear */
    for (int e = 0; e < p->node_nnz; e++) {
        double *v = &BUF(p->node_row[e], p->node_col[e]);
        r->jac[e] = *v * p->scale[predict_local_global(p, n, p->node_col[e])];
        *v = 0.0;
    }
#undef BUF
    /* objective integrand gradient w.r.t. the NLP variables */
    memset(dL, 0, sizeof(double) * p->nloc);
    double cm = 2 * p->w_met / L->nm / bw;
    for (int e = 0; e < M->nnz; e++) {
        int rr = mrows[e];
        if (rr >= M->muscle_torque || rr % MSK_MUSCLE_POINT_NOUT != MSK_MP_METABOLIC_RATE) continue;
        int lc = muscle_input_local(p, mcols[e]);
        if (lc < 0) continue;
        dL[lc] += cm * mo[rr] * w->mus_jac[e];
    }
    for (int i = 0; i < L->nm; i++) {
        dL[p->loc_a + i] += 2 * p->w_act * a[i] / L->nm;
        dL[p->loc_dft + i] += 0.001 * 2 * dft[i] / 1e4 / L->nm;
        dL[p->loc_adot + i] += 0.001 * 2 * adot[i] / 1e4 / L->nm;
    }
    for (int i = 0; i < L->narm; i++) dL[p->loc_earm + i] += 2 * p->w_arm * earm[i] / L->narm;
    for (int k = 0; k < L->nq; k++) {
        double s2 = p->qdd_scale[k] * p->qdd_scale[k];
        if (p->role[k] == ROLE_ARM) dL[p->loc_qdd + k] += 0.001 * 2 * qdd[k] / s2 / L->narm;
        else dL[p->loc_qdd + k] += p->w_acc * 2 * qdd[k] / s2 / nacc;
        if (!p->limited[k]) continue;
        dL[p->loc_q + k] += p->w_pas * 2 * tlim[k] * dtq[k] / nlim;
        dL[p->loc_qd + k] += p->w_pas * 2 * tlim[k] * dtqd[k] / nlim;
    }
    for (int i = 0; i < L->nres; i++) dL[p->loc_res + i] += p->w_pas * 2 * res[i] / L->nres;
    /* the metabolic term's 1 / (75.2 k_mass) */
    for (int b = 1; L->nfree && b < p->model->nbody; b++)
        for (int ax = 0; ax < 3; ax++) {
            int lc = free_factor_local(p, b, ax);
            if (lc >= 0) dL[lc] -= r->terms[0] / k_mass * w->dk[3 * (b - 1) + ax];
        }
    for (int c = 0; c < p->nloc; c++) dL[c] *= p->scale[predict_local_global(p, n, c)];
}

/* Every node at x (in parallel over nodes), once per x and kind. */
static void evaluate_nodes(predict_problem *p, const double *x, int jac)
{
    const predict_layout *L = &p->L;
    if (p->have_results && (!jac || p->have_jac) && !memcmp(x, p->x_seen, sizeof(double) * L->nx)) return;
#pragma omp parallel for schedule(dynamic, 1) num_threads(p->nthread)
    for (int n = 1; n < L->nnode; n++) {
        int t = 0;
#ifdef _OPENMP
        t = omp_get_thread_num();
#endif
        eval_node(p, &p->tw[t], x, n, jac);
    }
    memcpy(p->x_seen, x, sizeof(double) * L->nx);
    p->have_results = 1;
    p->have_jac = jac;
}

/* ---- constraint blocks ------------------------------------------------------ */
static void path_eval(void *ctx, const double *x, double *g)
{
    predict_problem *p = ctx;
    evaluate_nodes(p, x, 0);
    for (int n = 1; n < p->L.nnode; n++) memcpy(g + (size_t)(n - 1) * p->nrow_node, p->nodes[n].g, sizeof(double) * p->nrow_node);
}

static void path_jac(void *ctx, const double *x, double *jac)
{
    predict_problem *p = ctx;
    evaluate_nodes(p, x, 1);
    /* Ipopt asks for the Jacobian at accepted iterates only */
    memcpy(p->x_accepted, x, sizeof(double) * p->L.nx);
    for (int n = 1; n < p->L.nnode; n++) memcpy(jac + (size_t)(n - 1) * p->node_nnz, p->nodes[n].jac, sizeof(double) * p->node_nnz);
}

/* Collocation rows: for interval k, point j = 1..3 and state component c,
 * (h xdot_kj - sum_r C[j][r] x_kr) / div. xdot: qd for q, qdd for qd, adot
 * for a, dft for ft, (eArm - aArm)/0.035 for aArm. */
typedef struct colloc_row {
    int k, j, comp;
} colloc_row;

static double state_divisor(const predict_problem *p, int comp)
{
    const predict_layout *L = &p->L;
    if (comp < L->s_qd) return p->q_scale[comp - L->s_q];
    if (comp < L->s_a) return p->qd_scale[comp - L->s_qd];
    if (comp < L->s_ft) return 1.0;
    if (comp < L->s_arm) return 5.0;
    return 1.0;
}

static int state_var(const predict_problem *p, int node, int comp) { return p->L.state0 + node * p->L.nstate + comp; }

/* The variable holding xdot of component comp at collocation node n
 * (interval k), and for aArm the node's aArm. */
static int rate_var(const predict_problem *p, int n, int k, int comp)
{
    const predict_layout *L = &p->L;
    if (comp < L->s_qd) return state_var(p, n, L->s_qd + comp - L->s_q);
    if (comp < L->s_a) return L->slack0 + (n - 1) * L->nslack + L->c_qdd + comp - L->s_qd;
    if (comp < L->s_ft) return L->ctrl0 + k * L->nctrl + L->u_adot + comp - L->s_a;
    if (comp < L->s_arm) return L->slack0 + (n - 1) * L->nslack + L->c_dft + comp - L->s_ft;
    return L->ctrl0 + k * L->nctrl + L->u_earm + comp - L->s_arm;
}

static double X(const predict_problem *p, const double *x, int i) { return x[i] * p->scale[i]; }

static void colloc_eval(void *ctx, const double *x, double *g)
{
    predict_problem *p = ctx;
    const predict_layout *L = &p->L;
    double h = X(p, x, L->tf) / L->N;
    int row = 0;
    for (int k = 0; k < L->N; k++)
        for (int j = 1; j <= 3; j++) {
            int n = 3 * k + j;
            for (int c = 0; c < L->nstate; c++) {
                double cx = 0;
                for (int r = 0; r < 4; r++) cx += predict_C[j - 1][r] * X(p, x, state_var(p, 3 * k + r, c));
                double rate = X(p, x, rate_var(p, n, k, c));
                if (c >= L->s_arm) rate = (rate - X(p, x, state_var(p, n, c))) / 0.035;
                g[row++] = (h * rate - cx) / state_divisor(p, c);
            }
        }
}

/* Jacobian entries per row in this order: the 4 states (r = 0..3), the rate
 * variable, tf (for aArm the node's own state r = j carries -h/0.035 too). */
static void colloc_jac(void *ctx, const double *x, double *jac)
{
    predict_problem *p = ctx;
    const predict_layout *L = &p->L;
    double tf = X(p, x, L->tf), h = tf / L->N;
    size_t e = 0;
    for (int k = 0; k < L->N; k++)
        for (int j = 1; j <= 3; j++) {
            int n = 3 * k + j;
            for (int c = 0; c < L->nstate; c++) {
                double div = state_divisor(p, c), rate = X(p, x, rate_var(p, n, k, c));
                int arm = c >= L->s_arm;
                for (int r = 0; r < 4; r++) {
                    double v = -predict_C[j - 1][r];
                    if (arm && r == j) v -= h / 0.035;
                    jac[e++] = v / div * p->scale[state_var(p, 3 * k + r, c)];
                }
                jac[e++] = h * (arm ? 1 / 0.035 : 1.0) / div * p->scale[rate_var(p, n, k, c)];
                if (arm) rate = (rate - X(p, x, state_var(p, n, c))) / 0.035;
                jac[e++] = rate / L->N / div * p->scale[L->tf];
            }
        }
}

/* Periodicity (spec 6.4): end (mesh N) against start (mesh 0). */
static int periodic_rows(const predict_problem *p, periodic_row *rows)
{
    const predict_layout *L = &p->L;
    int n = 0, last = L->nnode - 1;
    for (int k = 0; k < L->nq; k++) {
        int anti = p->antisym[k], mk = anti ? k : p->mirror_coord[k];
        double sign = anti ? -1.0 : 1.0;
        if (k != p->tx)
            rows[n++] = (periodic_row){state_var(p, last, L->s_q + k), state_var(p, 0, L->s_q + mk), sign};
        rows[n++] = (periodic_row){state_var(p, last, L->s_qd + k), state_var(p, 0, L->s_qd + mk), sign};
    }
    for (int i = 0; i < L->nm; i++) {
        rows[n++] = (periodic_row){state_var(p, last, L->s_a + i), state_var(p, 0, L->s_a + p->mirror_muscle[i]), 1};
        rows[n++] = (periodic_row){state_var(p, last, L->s_ft + i), state_var(p, 0, L->s_ft + p->mirror_muscle[i]), 1};
    }
    for (int i = 0; i < L->narm; i++)
        rows[n++] = (periodic_row){state_var(p, last, L->s_arm + i), state_var(p, 0, L->s_arm + p->mirror_arm[i]), 1};
    return n;
}

static void periodic_eval(void *ctx, const double *x, double *g)
{
    const predict_problem *p = ctx;
    for (int i = 0; i < p->nperiodic; i++)
        g[i] = X(p, x, p->periodic[i].end) - p->periodic[i].sign * X(p, x, p->periodic[i].start);
}

static void periodic_jac(void *ctx, const double *x, double *jac)
{
    const predict_problem *p = ctx;
    (void)x;
    for (int i = 0; i < p->nperiodic; i++) {
        jac[2 * i] = p->scale[p->periodic[i].end];
        jac[2 * i + 1] = -p->periodic[i].sign * p->scale[p->periodic[i].start];
    }
}

/* speed D / tf */
static void speed_eval(void *ctx, const double *x, double *g)
{
    predict_problem *p = ctx;
    const predict_layout *L = &p->L;
    double D = X(p, x, state_var(p, L->nnode - 1, L->s_q + p->tx)) - X(p, x, state_var(p, 0, L->s_q + p->tx));
    g[0] = D / X(p, x, L->tf);
}

static void speed_jac(void *ctx, const double *x, double *jac)
{
    predict_problem *p = ctx;
    const predict_layout *L = &p->L;
    int e = state_var(p, L->nnode - 1, L->s_q + p->tx), s = state_var(p, 0, L->s_q + p->tx);
    double tf = X(p, x, L->tf), D = X(p, x, e) - X(p, x, s);
    jac[0] = p->scale[e] / tf;
    jac[1] = -p->scale[s] / tf;
    jac[2] = -D / (tf * tf) * p->scale[L->tf];
}

/* ---- objective ------------------------------------------------------------------ */
static double node_weight(const predict_problem *p, int n, double tf) { return tf / p->L.N * predict_B[(n - 1) % 3 + 1]; }

static double objective(void *ctx, const double *x, double *grad)
{
    predict_problem *p = ctx;
    const predict_layout *L = &p->L;
    evaluate_nodes(p, x, grad != NULL);
    double tf = X(p, x, L->tf), J = 0;
    for (int n = 1; n < L->nnode; n++) J += node_weight(p, n, tf) * p->nodes[n].L;
    int e = state_var(p, L->nnode - 1, L->s_q + p->tx), s = state_var(p, 0, L->s_q + p->tx);
    double D = X(p, x, e) - X(p, x, s), v = D / tf;
    int sprint = p->cfg.task == PREDICT_SPRINT;
    double f = sprint ? (J / D - 100 * v * v) / 1000 : J / D;
    if (!grad) return f;
    memset(grad, 0, sizeof(double) * L->nx);
    /* df/dJ, df/dD, df/dtf (explicit) */
    double fJ = sprint ? 1.0 / (1000 * D) : 1.0 / D;
    double fD = sprint ? (-J / (D * D) - 200 * v / tf) / 1000 : -J / (D * D);
    double ftf = sprint ? (200 * v * D / (tf * tf)) / 1000 : 0.0;
    for (int n = 1; n < L->nnode; n++) {
        double wn = node_weight(p, n, tf);
        const double *dL = p->nodes[n].dL;
        for (int c = 0; c < p->nloc; c++) grad[predict_local_global(p, n, c)] += fJ * wn * dL[c];
    }
    grad[L->tf] += (fJ * J / tf + ftf) * p->scale[L->tf]; /* J is linear in h = tf / N */
    grad[e] += fD * p->scale[e];
    grad[s] -= fD * p->scale[s];
    return f;
}

/* ---- bounds, scales --------------------------------------------------------------- */
/* q bounds: the spec's, inside every network's training domain. */
static void coordinate_bounds(const predict_problem *p, int k, double *lo, double *hi)
{
    const msk_model *m = p->model;
    const coord_spec *cs = find_coord_spec(MSK_NAME(m, m->coords[k].name));
    double u = cs->metres ? 1.0 : DEG;
    *lo = cs->lo * u;
    *hi = cs->hi * u;
    for (int i = 0; i < m->nmuscle; i++) {
        const msk_weights_meta *meta = p->nets.meta[i];
        for (int in = 0; meta && in < meta->nin; in++)
            if (p->nets.source[i][in] == -1 - k) {
                *lo = fmax(*lo, meta->domain_lo[in]);
                *hi = fmin(*hi, meta->domain_hi[in]);
            }
    }
}

static void set_var(predict_problem *p, double *lo, double *hi, int i, double l, double h, double scale)
{
    p->scale[i] = scale;
    lo[i] = l / scale;
    hi[i] = h / scale;
}

static void bounds_and_scales(predict_problem *p, double *lo, double *hi)
{
    const predict_layout *L = &p->L;
    set_var(p, lo, hi, L->tf, 0.1, 1.0, 1.0);
    for (int n = 0; n < L->nnode; n++) {
        int b = L->state0 + n * L->nstate;
        for (int k = 0; k < L->nq; k++) {
            double ql, qh;
            const coord_spec *cs = find_coord_spec(MSK_NAME(p->model, p->model->coords[k].name));
            double u = cs->metres ? 1.0 : DEG;
            coordinate_bounds(p, k, &ql, &qh);
            if (k == p->tx && n == 0) ql = qh = 0.0;
            set_var(p, lo, hi, b + L->s_q + k, ql, qh, p->q_scale[k]);
            double qdl = k == p->tx ? 0.0 : -cs->qd_bound * u;
            set_var(p, lo, hi, b + L->s_qd + k, qdl, cs->qd_bound * u, p->qd_scale[k]);
        }
        for (int i = 0; i < L->nm; i++) {
            set_var(p, lo, hi, b + L->s_a + i, 0.05, 1.0, 1.0);
            set_var(p, lo, hi, b + L->s_ft + i, 0.0, 5.0, 5.0);
        }
        for (int i = 0; i < L->narm; i++) set_var(p, lo, hi, b + L->s_arm + i, -1.0, 1.0, 1.0);
    }
    for (int n = 1; n < L->nnode; n++) {
        int b = L->slack0 + (n - 1) * L->nslack;
        for (int k = 0; k < L->nq; k++) {
            const coord_spec *cs = find_coord_spec(MSK_NAME(p->model, p->model->coords[k].name));
            double u = cs->metres ? 1.0 : DEG;
            set_var(p, lo, hi, b + L->c_qdd + k, -cs->qdd_bound * u, cs->qdd_bound * u, p->qdd_scale[k]);
        }
        for (int i = 0; i < L->nm; i++) set_var(p, lo, hi, b + L->c_dft + i, -100.0, 100.0, 100.0);
        for (int i = 0; i < L->nres; i++) set_var(p, lo, hi, b + L->c_res + i, -30.0, 5.0, 1.0);
        for (int f = 0; f < L->nfree; f++) set_var(p, lo, hi, b + L->c_s + f, 0.8, 1.2, 1.0);
        for (int f = 0; f < L->nvol; f++) set_var(p, lo, hi, b + L->c_v + f, 1.0, 1.2, 1.0);
    }
    for (int k = 0; k < L->N; k++) {
        int b = L->ctrl0 + k * L->nctrl;
        for (int i = 0; i < L->nm; i++) set_var(p, lo, hi, b + L->u_adot + i, -1 / 0.06, 1 / 0.015, 100.0);
        for (int i = 0; i < L->narm; i++) set_var(p, lo, hi, b + L->u_earm + i, -1.0, 1.0, 1.0);
    }
}

/* ---- NLP assembly -------------------------------------------------------------------- */
static int add_path_block(predict_problem *p, msk_error *err)
{
    const predict_layout *L = &p->L;
    int nn = 3 * L->N, nrow = nn * p->nrow_node;
    size_t nnz = (size_t)nn * p->node_nnz;
    int *rows = malloc(sizeof(int) * nnz), *cols = malloc(sizeof(int) * nnz);
    double *glo = malloc(sizeof(double) * nrow), *ghi = malloc(sizeof(double) * nrow);
    if (!rows || !cols || !glo || !ghi) { free(rows); free(cols); free(glo); free(ghi); return msk_error_set(err, "out of memory"); }
    static const double dlo[PREDICT_NDIST] = {0.0081, 0.0324, 0.0324, 0.0121, 0.01, 0.01, 0.01};
    for (int n = 1; n <= nn; n++) {
        int r0 = (n - 1) * p->nrow_node;
        for (int e = 0; e < p->node_nnz; e++) {
            rows[(size_t)(n - 1) * p->node_nnz + e] = r0 + p->node_row[e];
            cols[(size_t)(n - 1) * p->node_nnz + e] = predict_local_global(p, n, p->node_col[e]);
        }
        for (int r = 0; r < p->nrow_node; r++) glo[r0 + r] = ghi[r0 + r] = 0.0;
        for (int i = 0; i < L->nm; i++) {
            glo[r0 + row_act(p, i, 0)] = 0.0, ghi[r0 + row_act(p, i, 0)] = 1e20;
            glo[r0 + row_act(p, i, 1)] = -1e20, ghi[r0 + row_act(p, i, 1)] = 1 / 0.015;
        }
        for (int d = 0; d < PREDICT_NDIST; d++) glo[r0 + row_dist(p, d)] = dlo[d], ghi[r0 + row_dist(p, d)] = 4.0;
    }
    int s = nlp_add_cons(&p->nlp, "path", nrow, glo, ghi, (int)nnz, rows, cols, path_eval, path_jac, p, err);
    free(rows); free(cols); free(glo); free(ghi);
    return s < 0 ? MSK_FAIL : MSK_OK;
}

static int add_colloc_block(predict_problem *p, msk_error *err)
{
    const predict_layout *L = &p->L;
    int nrow = 3 * L->N * L->nstate;
    size_t nnz = (size_t)nrow * 6;
    int *rows = malloc(sizeof(int) * nnz), *cols = malloc(sizeof(int) * nnz);
    if (!rows || !cols) { free(rows); free(cols); return msk_error_set(err, "out of memory"); }
    size_t e = 0;
    int row = 0;
    for (int k = 0; k < L->N; k++)
        for (int j = 1; j <= 3; j++)
            for (int c = 0; c < L->nstate; c++, row++) {
                for (int r = 0; r < 4; r++) rows[e] = row, cols[e++] = state_var(p, 3 * k + r, c);
                rows[e] = row, cols[e++] = rate_var(p, 3 * k + j, k, c);
                rows[e] = row, cols[e++] = L->tf;
            }
    int s = nlp_add_cons(&p->nlp, "collocation", nrow, NULL, NULL, (int)e, rows, cols, colloc_eval, colloc_jac, p, err);
    free(rows); free(cols);
    return s < 0 ? MSK_FAIL : MSK_OK;
}

static int add_periodic_and_speed(predict_problem *p, msk_error *err)
{
    const predict_layout *L = &p->L;
    periodic_row *pr = p->periodic = malloc(sizeof *pr * (size_t)(2 * L->nq + 2 * L->nm + L->narm));
    if (!pr) return msk_error_set(err, "out of memory");
    int n = p->nperiodic = periodic_rows(p, pr);
    int *rows = malloc(sizeof(int) * 2 * n), *cols = malloc(sizeof(int) * 2 * n);
    if (!rows || !cols) { free(rows); free(cols); return msk_error_set(err, "out of memory"); }
    for (int i = 0; i < n; i++) {
        rows[2 * i] = rows[2 * i + 1] = i;
        cols[2 * i] = pr[i].end;
        cols[2 * i + 1] = pr[i].start;
    }
    int s = nlp_add_cons(&p->nlp, "periodicity", n, NULL, NULL, 2 * n, rows, cols, periodic_eval, periodic_jac, p,
                         err);
    free(rows); free(cols);
    if (s < 0) return MSK_FAIL;
    int e = state_var(p, L->nnode - 1, L->s_q + p->tx), st = state_var(p, 0, L->s_q + p->tx);
    int srows[3] = {0, 0, 0}, scols[3] = {e, st, L->tf};
    double lo = p->speed, hi = p->cfg.task == PREDICT_SPRINT ? 1e20 : p->speed;
    s = nlp_add_cons(&p->nlp, "speed", 1, &lo, &hi, 3, srows, scols, speed_eval, speed_jac, p, err);
    return s < 0 ? MSK_FAIL : MSK_OK;
}

/* ---- free shape: ties between the nodes, height and BMI (spec 6.6) ---------- */
static int free_var(const predict_problem *p, int n, int f) { return p->L.slack0 + (n - 1) * p->L.nslack + p->L.c_s + f; }

/* Free factors and free volume factors are contiguous in the slack: f
 * counts both (nfree + nvol per node). */
static int ntied(const predict_problem *p) { return p->L.nfree + p->L.nvol; }

static void ties_eval(void *ctx, const double *x, double *g)
{
    const predict_problem *p = ctx;
    int row = 0;
    for (int n = 1; n < 3 * p->L.N; n++)
        for (int f = 0; f < ntied(p); f++, row++) g[row] = X(p, x, free_var(p, n, f)) - X(p, x, free_var(p, n + 1, f));
}

static void ties_jac(void *ctx, const double *x, double *jac)
{
    const predict_problem *p = ctx;
    (void)x;
    size_t e = 0;
    for (int n = 1; n < 3 * p->L.N; n++)
        for (int f = 0; f < ntied(p); f++) {
            jac[e++] = p->scale[free_var(p, n, f)];
            jac[e++] = -p->scale[free_var(p, n + 1, f)];
        }
}

/* The skeleton at rest with node 1's factors: height and body mass. */
static void body_outputs(predict_problem *p, const double *x, int jac)
{
    thread_work *w = &p->tw[0];
    for (int c = 0; c < p->nloc; c++) w->loc[c] = 1.0;
    for (int f = 0; f < p->L.nfree; f++) w->loc[p->loc_s + f] = X(p, x, free_var(p, 1, f));
    node_factors(p, w->loc, w->factors);
    double *zero = w->mus_x; /* ninput >= 3 ncoord zeros of scratch */
    memset(zero, 0, sizeof(double) * 3 * p->L.nq);
    msk_skeleton_eval(p->sk, w->sd, zero, zero + p->L.nq, zero + 2 * p->L.nq, w->factors, w->skel_out,
                      jac ? w->skel_jac : NULL);
}

static void body_eval(void *ctx, const double *x, double *g)
{
    predict_problem *p = ctx;
    body_outputs(p, x, 0);
    const double *o = p->tw[0].skel_out;
    double h = o[p->SL.height], k = o[p->SL.body_mass] / p->generic_mass;
    g[0] = h;
    g[1] = 75.2 * k / (h * h);
}

/* Row 0: d h / d free factor; row 1: d BMI. Entries per row: the 12 free
 * factors of node 1. */
static void body_jac(void *ctx, const double *x, double *jac)
{
    predict_problem *p = ctx;
    body_outputs(p, x, 1);
    const thread_work *w = &p->tw[0];
    const double *o = w->skel_out;
    double h = o[p->SL.height], mass = o[p->SL.body_mass], k = mass / p->generic_mass;
    double dh[12] = {0}, dm[12] = {0};
    for (int b = 1; b < p->model->nbody; b++)
        for (int ax = 0; ax < 3; ax++) {
            int lc = free_factor_local(p, b, ax);
            if (lc < 0) continue;
            int col = p->SL.scale + 3 * (b - 1) + ax;
            dh[lc - p->loc_s] += w->skel_jac[(size_t)p->SL.height * p->SL.ninput + col];
            dm[lc - p->loc_s] += w->skel_jac[(size_t)p->SL.body_mass * p->SL.ninput + col];
        }
    for (int f = 0; f < p->L.nfree; f++) {
        double sc = p->scale[free_var(p, 1, f)];
        jac[f] = dh[f] * sc;
        jac[p->L.nfree + f] = (75.2 * dm[f] / p->generic_mass / (h * h) - 2 * 75.2 * k / (h * h * h) * dh[f]) * sc;
    }
}

/* Total volume (spec 6.6): sum k_mass c_m V0 / sum V0 with node 1's c_m. */
static double muscle_volume(const predict_problem *p, int i)
{
    const msk_muscle *mu = &p->model->muscles[i];
    return mu->f_iso * mu->l_opt / p->sigma[i];
}

/* That ratio at body mass factor k_mass; with fixed volume factors (p->c_m)
 * too, for reports. */
static double volume_ratio(const predict_problem *p, const double *x, double k_mass)
{
    double v = 0, v0 = 0;
    for (int i = 0; i < p->L.nm; i++) {
        double c = p->L.nvol ? X(p, x, free_var(p, 1, p->L.nfree + predict_volume_slot(p, i))) : p->c_m[i];
        v += k_mass * c * muscle_volume(p, i);
        v0 += muscle_volume(p, i);
    }
    return v / v0;
}

static void volume_eval(void *ctx, const double *x, double *g)
{
    const predict_problem *p = ctx;
    g[0] = volume_ratio(p, x, p->k_mass);
}

static void volume_jac(void *ctx, const double *x, double *jac)
{
    const predict_problem *p = ctx;
    (void)x;
    for (int f = 0; f < p->L.nvol; f++) jac[f] = 0.0;
    for (int i = 0; i < p->L.nm; i++) {
        int f = predict_volume_slot(p, i);
        jac[f] += p->k_mass * muscle_volume(p, i) / p->volume_total * p->scale[free_var(p, 1, p->L.nfree + f)];
    }
}

static int add_shape_blocks(predict_problem *p, msk_error *err)
{
    const predict_layout *L = &p->L;
    if (!ntied(p)) return MSK_OK;
    int nt = (3 * L->N - 1) * ntied(p), cap = 2 * nt + 2 * L->nfree + L->nvol;
    int *rows = malloc(sizeof(int) * cap), *cols = malloc(sizeof(int) * cap);
    if (!rows || !cols) { free(rows); free(cols); return msk_error_set(err, "out of memory"); }
    int e = 0, row = 0;
    for (int n = 1; n < 3 * L->N; n++)
        for (int f = 0; f < ntied(p); f++, row++) {
            rows[e] = row, cols[e++] = free_var(p, n, f);
            rows[e] = row, cols[e++] = free_var(p, n + 1, f);
        }
    int s = nlp_add_cons(&p->nlp, "ties", nt, NULL, NULL, e, rows, cols, ties_eval, ties_jac, p, err);
    if (s >= 0 && L->nfree) {
        e = 0;
        for (int r = 0; r < 2; r++)
            for (int f = 0; f < L->nfree; f++) rows[e] = r, cols[e++] = free_var(p, 1, f);
        double h = p->cfg.height > 0 ? p->cfg.height : p->cfg.task == PREDICT_SPRINT ? 1.81 : 1.76;
        double lo[2] = {h, 17.5}, hi[2] = {h, 25.5};
        s = nlp_add_cons(&p->nlp, "height and BMI", 2, lo, hi, e, rows, cols, body_eval, body_jac, p, err);
    }
    if (s >= 0 && L->nvol) {
        p->volume_total = 0;
        for (int i = 0; i < L->nm; i++) p->volume_total += muscle_volume(p, i);
        e = 0;
        for (int f = 0; f < L->nvol; f++) rows[e] = 0, cols[e++] = free_var(p, 1, L->nfree + f);
        double lo = 0.95, hi = 1.05;
        s = nlp_add_cons(&p->nlp, "total volume", 1, &lo, &hi, e, rows, cols, volume_eval, volume_jac, p, err);
    }
    free(rows); free(cols);
    return s < 0 ? MSK_FAIL : MSK_OK;
}

static int allocate_work(predict_problem *p, msk_error *err)
{
    const predict_layout *L = &p->L;
    p->nthread = p->cfg.threads > 0 ? p->cfg.threads : 1;
#ifdef _OPENMP
    if (p->cfg.threads <= 0) p->nthread = omp_get_max_threads();
#endif
    p->tw = calloc((size_t)p->nthread, sizeof *p->tw);
    p->nodes = calloc((size_t)L->nnode, sizeof *p->nodes);
    p->x_seen = calloc((size_t)L->nx, sizeof *p->x_seen);
    p->x_accepted = calloc((size_t)L->nx, sizeof *p->x_accepted);
    p->scale = calloc((size_t)L->nx, sizeof *p->scale);
    if (!p->tw || !p->nodes || !p->x_seen || !p->x_accepted || !p->scale) return msk_error_set(err, "out of memory");
    for (int t = 0; t < p->nthread; t++) {
        thread_work *w = &p->tw[t];
        w->sd = msk_skeleton_data_create(p->sk);
        w->md = msk_muscle_set_data_create(p->ms);
        w->skel_out = malloc(sizeof(double) * p->SL.noutput);
        w->skel_jac = malloc(sizeof(double) * (size_t)p->SL.noutput * p->SL.ninput);
        w->mus_x = malloc(sizeof(double) * p->ML.ninput);
        w->mus_out = malloc(sizeof(double) * p->ML.noutput);
        w->mus_jac = malloc(sizeof(double) * p->ML.nnz);
        w->loc = malloc(sizeof(double) * p->nloc);
        w->rowbuf = calloc((size_t)p->nrow_node * p->nloc, sizeof(double));
        w->factors = malloc(sizeof(double) * 3 * p->model->nbody);
        w->dk = calloc(3 * (size_t)p->model->nbody, sizeof(double));
        if (!w->sd || !w->md || !w->skel_out || !w->skel_jac || !w->mus_x || !w->mus_out || !w->mus_jac || !w->loc ||
            !w->rowbuf || !w->factors || !w->dk)
            return msk_error_set(err, "out of memory");
    }
    for (int n = 1; n < L->nnode; n++) {
        p->nodes[n].g = malloc(sizeof(double) * p->nrow_node);
        p->nodes[n].jac = malloc(sizeof(double) * p->node_nnz);
        p->nodes[n].dL = malloc(sizeof(double) * p->nloc);
        if (!p->nodes[n].g || !p->nodes[n].jac || !p->nodes[n].dL) return msk_error_set(err, "out of memory");
    }
    return MSK_OK;
}

predict_problem *predict_create(const predict_config *c, msk_error *err)
{
    predict_problem *p = calloc(1, sizeof *p);
    if (!p) { msk_error_set(err, "out of memory"); return NULL; }
    p->cfg = *c;
    nlp_init(&p->nlp);
    if (load_models(p, err) || classify_coordinates(p, err)) goto fail;
    task_settings(p);
    make_layout(p);
    p->generic_mass = msk_model_total_mass(p->model);
    if (build_node_pattern(p, err) || allocate_work(p, err)) goto fail;
    msk_muscle_set_scaling(p->ms, p->tw[0].md, p->factors, NULL, &p->k_mass, NULL, NULL);
    {
        thread_work *w = &p->tw[0];
        double *z = calloc((size_t)p->L.nq, sizeof *z);
        if (!z) { msk_error_set(err, "out of memory"); goto fail; }
        msk_skeleton_eval(p->sk, w->sd, z, z, z, p->factors, w->skel_out, NULL);
        p->height = w->skel_out[p->SL.height];
        free(z);
    }
    double *lo = malloc(sizeof(double) * p->L.nx), *hi = malloc(sizeof(double) * p->L.nx);
    double *x0 = malloc(sizeof(double) * p->L.nx);
    if (!lo || !hi || !x0) { free(lo); free(hi); free(x0); msk_error_set(err, "out of memory"); goto fail; }
    bounds_and_scales(p, lo, hi);
    int status = predict_initial_guess(p, x0, err);
    if (status == MSK_OK && nlp_add_vars(&p->nlp, "x", p->L.nx, lo, hi, x0, err) < 0) status = MSK_FAIL;
    free(lo); free(hi); free(x0);
    if (status || add_colloc_block(p, err) || add_path_block(p, err) || add_periodic_and_speed(p, err) ||
        add_shape_blocks(p, err))
        goto fail;
    nlp_set_objective(&p->nlp, objective, p);
    return p;
fail:
    predict_destroy(p);
    return NULL;
}

void predict_destroy(predict_problem *p)
{
    if (!p) return;
    nlp_free(&p->nlp);
    for (int t = 0; p->tw && t < p->nthread; t++) {
        thread_work *w = &p->tw[t];
        msk_skeleton_data_destroy(w->sd);
        msk_muscle_set_data_destroy(w->md);
        free(w->skel_out); free(w->skel_jac); free(w->mus_x); free(w->mus_out); free(w->mus_jac); free(w->loc);
        free(w->rowbuf); free(w->factors); free(w->dk);
    }
    free(p->tw);
    for (int n = 1; p->nodes && n < p->L.nnode; n++) {
        free(p->nodes[n].g);
        free(p->nodes[n].jac);
        free(p->nodes[n].dL);
    }
    free(p->nodes);
    free(p->x_seen);
    free(p->x_accepted);
    free(p->scale);
    free(p->node_row);
    free(p->node_col);
    free(p->row_entry);
    free(p->periodic);
    msk_muscle_set_destroy(p->ms);
    msk_skeleton_destroy(p->sk);
    msk_contact_destroy(p->contact);
    if (p->have_nets) cap_networks_free(&p->nets);
    free(p->sigma); free(p->slow); free(p->limits); free(p->factors); free(p->c_m);
    msk_model_destroy(p->model);
    free(p);
}

const nlp *predict_nlp(const predict_problem *p) { return &p->nlp; }
const predict_layout *predict_get_layout(const predict_problem *p) { return &p->L; }
double predict_physical(const predict_problem *p, const double *x, int i) { return x[i] * p->scale[i]; }
const double *predict_accepted(const predict_problem *p) { return p->x_accepted; }

void predict_summarise(predict_problem *p, const double *x, predict_summary *s)
{
    const predict_layout *L = &p->L;
    evaluate_nodes(p, x, 0);
    memset(s, 0, sizeof *s);
    double tf = X(p, x, L->tf);
    int e = state_var(p, L->nnode - 1, L->s_q + p->tx), st = state_var(p, 0, L->s_q + p->tx);
    s->tf = tf;
    s->step_length = X(p, x, e) - X(p, x, st);
    s->speed = s->step_length / tf;
    s->frequency = 1.0 / tf;
    s->body_mass = 75.2 * p->k_mass;
    s->height = p->height;
    if (L->nfree) { /* node 1's factors (all nodes equal at a solution) */
        body_outputs(p, x, 0);
        s->height = p->tw[0].skel_out[p->SL.height];
        s->body_mass = 75.2 * p->tw[0].skel_out[p->SL.body_mass] / p->generic_mass;
        evaluate_nodes(p, x, 0);
    }
    s->bmi = s->height > 0 ? s->body_mass / (s->height * s->height) : NAN;
    s->volume_ratio = volume_ratio(p, x, s->body_mass / 75.2);
    double *terms = &s->J_metabolic;
    for (int n = 1; n < L->nnode; n++) {
        double wn = node_weight(p, n, tf);
        s->J += wn * p->nodes[n].L;
        for (int t = 0; t < 6; t++) terms[t] += wn * p->nodes[n].terms[t];
    }
    s->objective = objective(p, x, NULL);
    /* spec 4: trapezoid over the 3N collocation times (the first, tau_1 h, on) */
    double h = tf / L->N, em = 0, prev_t = 0, prev_e = 0;
    for (int n = 1; n < L->nnode; n++) {
        int k = (n - 1) / 3, j = (n - 1) % 3 + 1;
        double t = h * (k + predict_tau[j]), ed = p->nodes[n].edot_total;
        if (n > 1) em += 0.5 * (ed + prev_e) * (t - prev_t);
        prev_t = t, prev_e = ed;
    }
    double t_first = h * predict_tau[1], t_last = tf;
    s->energy_muscle = em;
    s->energy_basal = 1.2 * s->body_mass * (t_last - t_first);
    s->kcal_muscle = em * 42196 / s->step_length / 4183;
    s->kcal = (em + s->energy_basal) * 42196 / s->step_length / 4183;
}
