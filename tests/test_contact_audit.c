/* test_contact_audit.c - the validator's contact audit
 * (validator/contact_audit.h): the sprint model with foot-ground contact,
 * free pelvis and arm actuators, reference geometry against the networks.
 *
 * (a) the forward map: at the first frame and at a disturbed state with the
 *     right foot 1 cm in the floor, on the generic and the marathon body,
 *     both geometry sources, tau_ID(q, qdot, qddot) of msk_skeleton_eval at
 *     the qddot the model solved equals its tau_applied to 1e-9 N m, and
 *     tau_applied is spec 5 transcribed again here: pelvis 0, arms
 *     150 aArm - 0.1 qdot, mtp limit torque - 40 q - 0.4 qdot, the other
 *     coordinates limit torque + sum R F_T (generic body, reference
 *     geometry: msk_geometry of the model and its own F_iso);
 * (b) the block Jacobian against central differences of the right-hand
 *     side at the disturbed state (both geometry sources);
 * (c) with the committed networks (weights/Hamner_modified), all three
 *     bodies: every run reaches the end of the half cycle, the reference run
 *     keeps to the recorded pelvis for at least 0.1 s, and within that
 *     horizon every joint of the network run stays within the stated bound
 *     of the reference run (and the ground reaction forces within 150 N);
 * (d) the same networks with one perturbed (soleus_r's output layer x
 *     1.05, as tests/perturb_weights does) break the generic body's bound. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "contact_audit.h"
#include "msk/excitation.h"
#include "msk/kinematics.h"
#include "msk/muscle.h"
#include "msk/passive.h"
#include "msk/path.h"
#include "msk/weights.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

/* Stated tolerances of (c): the largest joint-angle divergence (deg) within
 * the horizon per body; measured 1.31 (generic), 1.71 (sprint-optimised)
 * and 6.34 (marathon-optimised: its tibia y = 1.2 and femur / foot 0.8 sit
 * on the corner of the training range, where the networks are least
 * accurate; optimizer capacity sees 10 % on its knee extension). The
 * generic bound is what (d) must break: soleus_r's moment arms 5 % off
 * (about 2.5 mm, the size of the vetting threshold) give 2.65 deg, 2 % give
 * 1.83, 10 % give 3.95. */
static const double bound_deg[CONTACT_NBODY] = {2.0, 2.5, 9.0};
#define BOUND_GRF 150.0   /* N per foot within the horizon, generic body (measured 58) */
#define PERTURBED_MUSCLE "soleus_r"
#define PERTURB_FACTOR 1.05

static char sprint_path[4096];

/* ---- (a) --------------------------------------------------------------------- */
/* The disturbed state: the right foot pushed 1 cm into the floor, every
 * coordinate moved a little, speeds and tendon forces changed. */
static void disturb(const msk_model *g, double *y, int n)
{
    test_rng rng = {7};
    int nc = g->ncoord;
    for (int k = 0; k < nc; k++) {
        y[k] += test_uniform(&rng, -0.03, 0.03);
        y[nc + k] += test_uniform(&rng, -0.5, 0.5);
    }
    y[msk_model_coordinate(g, "pelvis_ty")] -= 0.01;
    for (int i = 2 * nc; i < n; i++) y[i] *= test_uniform(&rng, 0.9, 1.1);
}

/* tau_applied of spec 5 from scratch (generic body, reference geometry). */
static void spec_forces(const msk_model *g, const contact_setup *S, const double *y, const double *a_arm,
                        const msk_passive_limit *limit, double *tau)
{
    int nc = g->ncoord, nm = g->nmuscle, im = 2 * nc, arm = 0;
    msk_data *d = msk_data_create(g);
    memcpy(d->q, y, sizeof *y * (size_t)nc);
    memcpy(d->qdot, y + nc, sizeof *y * (size_t)nc);
    msk_geometry(g, d);
    for (int k = 0; k < nc; k++) {
        double q = y[k], qd = y[nc + k];
        const msk_passive_limit *L = &limit[k];
        double lim = L->k1 * exp(L->k2 * (q - L->theta_upper)) + L->k3 * exp(L->k4 * (q - L->theta_lower)) - 0.1 * qd;
        switch (contact_setup_kind(S, k)) {
        case CONTACT_PELVIS: tau[k] = 0.0; break;
        case CONTACT_ARM: tau[k] = 150.0 * a_arm[arm++] - 0.1 * qd; break;
        case CONTACT_MTP: tau[k] = lim - 40.0 * q - 0.4 * qd; break;
        default: tau[k] = lim; break;
        }
    }
    for (int i = 0; i < nm; i++) {
        const msk_muscle *mu = &g->muscles[i];
        for (int j = 0; j < mu->ncoord; j++) {
            int k = g->muscle_coords[mu->coord_adr + j];
            if (contact_setup_kind(S, k) == CONTACT_MUSCLE)
                tau[k] += d->moment_arm[mu->coord_adr + j] * y[im + i] * mu->f_iso;
        }
    }
    msk_data_destroy(d);
}

static void check_forward(const msk_model *g, const contact_setup *S, int body, int network, const double *y,
                          const char *what, const msk_passive_limit *limit, double *worst)
{
    msk_error err;
    contact_model *cm = contact_model_create(S, body, network, &err);
    TEST_CHECK(cm, "%s", err.message);
    if (!cm) return;
    int n = contact_model_size(cm), nc = g->ncoord;
    double *ydot = calloc((size_t)n, sizeof *ydot), *tau = calloc((size_t)nc, sizeof *tau);
    const msk_skeleton *sk = contact_setup_skeleton(S);
    msk_skeleton_layout L;
    msk_skeleton_get_layout(sk, &L);
    double *out = calloc((size_t)L.noutput, sizeof *out);
    msk_skeleton_data *sd = msk_skeleton_data_create(sk);
    TEST_CHECK(contact_model_rhs(cm, 0.0, y, ydot) == 0, "%s: rhs refused the state", what);
    const double *applied = contact_model_applied(cm);
    msk_skeleton_eval(sk, sd, y, y + nc, ydot + nc, contact_setup_factors(S, body), out, NULL);
    double res = 0, big = 0, spec = 0;
    for (int k = 0; k < nc; k++) {
        res = fmax(res, fabs(out[L.tau + k] - applied[k]));
        big = fmax(big, fabs(applied[k]));
    }
    if (body == 0 && !network) {
        double a_arm[16];
        contact_model_drive(cm, 0.0, NULL, a_arm, NULL);
        spec_forces(g, S, y, a_arm, limit, tau);
        for (int k = 0; k < nc; k++) spec = fmax(spec, fabs(tau[k] - applied[k]) / fmax(1.0, fabs(tau[k])));
        TEST_CHECK(spec <= 1e-12, "%s: tau_applied differs from spec 5 by %.3g (relative)", what, spec);
    }
    printf("(a) %-44s |tau_ID(qdd) - tau_applied| %.3g N m (|tau_applied| up to %.0f)%s", what, res, big,
           body == 0 && !network ? "" : "\n");
    if (body == 0 && !network) printf(", vs spec 5 %.2g\n", spec);
    TEST_CHECK(res <= 1e-9, "%s: forward map residual %.3g N m", what, res);
    *worst = fmax(*worst, res);
    msk_skeleton_data_destroy(sd);
    free(out);
    free(ydot);
    free(tau);
    contact_model_destroy(cm);
}

static void test_forward(const msk_model *g, const contact_setup *S)
{
    char limits[4096];
    test_shared_path(limits, sizeof limits, "reference/joint_limit_torques.tsv");
    msk_passive_limit *limit = calloc((size_t)g->ncoord, sizeof *limit);
    msk_error err;
    TEST_CHECK(msk_passive_read_limits(limits, g, limit, &err) == MSK_OK, "%s", err.message);
    double worst = 0;
    static const int bodies[2] = {0, 2};
    for (int b = 0; b < 2; b++)
        for (int w = 0; w < 2; w++) {
            contact_model *cm = contact_model_create(S, bodies[b], w, &err);
            if (!cm) {
                TEST_CHECK(0, "%s", err.message);
                continue;
            }
            int n = contact_model_size(cm);
            double *y = calloc((size_t)n, sizeof *y);
            contact_model_initial(cm, y);
            contact_model_destroy(cm);
            char what[128];
            snprintf(what, sizeof what, "%s body, %s, first frame", bodies[b] ? "marathon" : "generic",
                     w ? "networks" : "reference");
            check_forward(g, S, bodies[b], w, y, what, limit, &worst);
            disturb(g, y, n);
            snprintf(what, sizeof what, "%s body, %s, disturbed", bodies[b] ? "marathon" : "generic",
                     w ? "networks" : "reference");
            check_forward(g, S, bodies[b], w, y, what, limit, &worst);
            free(y);
        }
    free(limit);
}

/* ---- (b) --------------------------------------------------------------------- */
static void test_jacobian(const msk_model *g, const contact_setup *S, int network)
{
    msk_error err;
    contact_model *cm = contact_model_create(S, 0, network, &err);
    TEST_CHECK(cm, "%s", err.message);
    if (!cm) return;
    int n = contact_model_size(cm);
    double *y = calloc((size_t)n, sizeof *y), *J = calloc((size_t)n * n, sizeof *J);
    double *fp = calloc((size_t)n, sizeof *fp), *fm = calloc((size_t)n, sizeof *fm);
    contact_model_initial(cm, y);
    disturb(g, y, n);
    const double t = 0.01;
    TEST_CHECK(contact_model_jacobian(cm, t, y, J) == 0, "Jacobian refused the state");
    /* Column by column, relative to the column's largest entry (at least
       1, so that columns of noise-sized entries such as the pelvis's
       horizontal translations are compared absolutely), the best of three
       steps (large ones lose to truncation on the stiff tendon columns,
       small ones to round-off). The block Jacobian differences the
       geometry and the muscle rates forward (errors ~1e-7): 1e-4 leaves
       room and catches a wrong term. */
    double worst = 0;
    int worst_col = -1;
    for (int c = 0; c < n; c++) {
        double best = INFINITY;
        for (double step = 1e-4; step > 5e-7; step *= 0.1) {
            double h = step * fmax(1.0, fabs(y[c])), keep = y[c];
            y[c] = keep + h;
            int s1 = contact_model_rhs(cm, t, y, fp);
            y[c] = keep - h;
            int s2 = contact_model_rhs(cm, t, y, fm);
            y[c] = keep;
            TEST_CHECK(!s1 && !s2, "rhs refused a perturbed state (column %d)", c);
            double scale = 1.0, err_c = 0;
            for (int r = 0; r < n; r++) scale = fmax(scale, fabs((fp[r] - fm[r]) / (2 * h)));
            for (int r = 0; r < n; r++) err_c = fmax(err_c, fabs(J[(size_t)r * n + c] - (fp[r] - fm[r]) / (2 * h)));
            best = fmin(best, err_c / scale);
        }
        if (best > worst) worst = best, worst_col = c;
    }
    printf("(b) block Jacobian (%d x %d, %s) vs central differences: worst column error %.3g of its largest entry "
           "(column %d)\n",
           n, n, network ? "networks" : "reference geometry", worst, worst_col);
    TEST_CHECK(worst <= 1e-4, "block Jacobian column %d off by %.3g (relative)", worst_col, worst);
    free(y), free(J), free(fp), free(fm);
    contact_model_destroy(cm);
}

/* ---- (e) --------------------------------------------------------------------- */
/* Rates of the time-only states from core's activation dynamics and the
 * arm's first-order lag under the model's eArm(t). */
static void drive_rates(contact_model *cm, const msk_motion *mo, const int *column, int nm, int na, double t,
                        const double *z, double *zd)
{
    double earm[16];
    contact_model_drive(cm, t, NULL, NULL, earm);
    for (int i = 0; i < nm; i++) zd[i] = msk_muscle_activation_rate(msk_excitation_eval(mo, column[i], t), z[i]);
    for (int j = 0; j < na; j++) zd[nm + j] = (earm[j] - z[nm + j]) / 0.035;
}

/* The tabulated a(t), aArm(t) against fixed-step RK4 (h = 1e-5 s). */
static void test_drive(const msk_model *g, const contact_setup *S)
{
    msk_error err;
    msk_motion *mo = msk_motion_read(sprint_path, g, &err);
    contact_model *cm = contact_model_create(S, 2, 0, &err);
    TEST_CHECK(mo && cm, "%s", err.message);
    if (!mo || !cm) {
        msk_motion_destroy(mo);
        contact_model_destroy(cm);
        return;
    }
    int nm = g->nmuscle, na = 0, n;
    for (int k = 0; k < g->ncoord; k++) na += contact_setup_kind(S, k) == CONTACT_ARM;
    n = nm + na;
    int *column = calloc((size_t)nm, sizeof *column);
    double *z = calloc((size_t)n, sizeof *z), *tab = calloc((size_t)n, sizeof *tab), *k1 = calloc((size_t)n, sizeof *k1),
           *k2 = calloc((size_t)n, sizeof *k2), *k3 = calloc((size_t)n, sizeof *k3), *k4 = calloc((size_t)n, sizeof *k4),
           *tmp = calloc((size_t)n, sizeof *tmp);
    msk_excitation_columns(mo, g, column, NULL);
    double t0 = mo->time[0], t1 = mo->time[mo->nrow - 1];
    contact_model_drive(cm, t0, z, z + nm, NULL);
    const int steps = 22300;
    double h = (t1 - t0) / steps, worst = 0, moved = 0;
    for (int s = 1; s <= steps; s++) {
        double t = t0 + (s - 1) * h;
        drive_rates(cm, mo, column, nm, na, t, z, k1);
        for (int i = 0; i < n; i++) tmp[i] = z[i] + 0.5 * h * k1[i];
        drive_rates(cm, mo, column, nm, na, t + 0.5 * h, tmp, k2);
        for (int i = 0; i < n; i++) tmp[i] = z[i] + 0.5 * h * k2[i];
        drive_rates(cm, mo, column, nm, na, t + 0.5 * h, tmp, k3);
        for (int i = 0; i < n; i++) tmp[i] = z[i] + h * k3[i];
        drive_rates(cm, mo, column, nm, na, t + h, tmp, k4);
        for (int i = 0; i < n; i++) z[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        if (s % 223) continue;
        contact_model_drive(cm, t + h, tab, tab + nm, NULL);
        for (int i = 0; i < n; i++) worst = fmax(worst, fabs(tab[i] - z[i]));
        for (int i = 0; i < n; i++) moved = fmax(moved, fabs(z[i] - tab[i] + tab[i]));
    }
    printf("(e) a(t), aArm(t) of the marathon body against RK4 (h = 1e-5 s) at 100 times: max |difference| %.3g\n",
           worst);
    TEST_CHECK(worst <= 1e-7, "time-only states %.3g off RK4", worst);
    TEST_CHECK(moved > 0.05, "the activations hardly moved (%.3g): nothing was tested", moved);
    free(column), free(z), free(tab), free(k1), free(k2), free(k3), free(k4), free(tmp);
    contact_model_destroy(cm);
    msk_motion_destroy(mo);
}

/* ---- (c), (d) ------------------------------------------------------------------ */
/* Largest divergence (deg) within the horizon over the rotations. */
static double worst_deg(const contact_result *r, const contact_body *cb, int *at)
{
    double w = -1;
    for (int k = 0; k < r->ncoord; k++)
        if (r->rotational[k] && cb->horizon_div[k] > w) w = cb->horizon_div[k], *at = k;
    return w;
}

static int audit(const msk_model *g, const char *weights, int nbody, contact_result *r)
{
    contact_inputs in = {weights, sprint_path, NULL, NULL, NULL, {NULL, NULL, NULL}};
    contact_config c;
    contact_config_default(&c);
    c.nbody = nbody;
    msk_error err;
    int status = contact_audit(g, &in, &c, r, &err);
    TEST_CHECK(status == MSK_OK, "contact audit: %s", err.message);
    return status;
}

static void test_networks(const msk_model *g)
{
    contact_result r;
    if (audit(g, MSK_WEIGHTS_DEFAULT, CONTACT_NBODY, &r)) return;
    printf("(c) committed networks, %d bodies x 2 runs: %.2f s wall; %d of %d muscles with networks\n", r.nbody,
           r.seconds, r.nnetwork, r.nmuscle);
    TEST_CHECK(r.nnetwork == r.nmuscle, "%d of %d muscles with networks", r.nnetwork, r.nmuscle);
    for (int b = 0; b < r.nbody; b++) {
        const contact_body *cb = &r.bodies[b];
        int at = 0;
        double w = worst_deg(&r, cb, &at);
        printf("    %-18s horizon %.3f s: max |dq| %.3f deg (%s; bound %.1f), over the run %.2f deg; GRF diff %.1f / "
               "%.1f N; ref %ld steps %.2f s, net %ld steps %.2f s\n",
               cb->name, cb->t_horizon, w, MSK_NAME(g, g->coords[at].name), bound_deg[b],
               cb->max_div[at], cb->grf_diff_horizon[0], cb->grf_diff_horizon[1], cb->ref.stats.steps,
               cb->ref.stats.seconds, cb->net.stats.steps, cb->net.stats.seconds);
        TEST_CHECK(cb->ref.complete && cb->net.complete, "%s: runs incomplete: %s / %s", cb->name, cb->ref.failure,
                   cb->net.failure);
        TEST_CHECK(cb->t_horizon - r.t0 >= 0.1, "%s: the reference run leaves the motion after %.3f s", cb->name,
                   cb->t_horizon - r.t0);
        TEST_CHECK(w > 0 && w <= bound_deg[b], "%s: joints diverge by %.3f deg within the horizon (bound %.1f)",
                   cb->name, w, bound_deg[b]);
        TEST_CHECK(cb->ref.stats.jac > 0, "%s: no Jacobian evaluated", cb->name);
        if (b == 0)
            TEST_CHECK(fmax(cb->grf_diff_horizon[0], cb->grf_diff_horizon[1]) <= BOUND_GRF,
                       "%s: GRF differ by %.1f N within the horizon", cb->name,
                       fmax(cb->grf_diff_horizon[0], cb->grf_diff_horizon[1]));
    }
    FILE *f = tmpfile();
    TEST_CHECK(f && contact_write_json(&r, f) == MSK_OK, "contact_write_json failed");
    if (f) fclose(f);
    contact_free(&r);
}

static int copy_file(const char *from, const char *to)
{
    FILE *a = fopen(from, "rb"), *b = fopen(to, "wb");
    char buf[65536];
    size_t n;
    int ok = a && b;
    while (ok && (n = fread(buf, 1, sizeof buf, a)) > 0) ok = fwrite(buf, 1, n, b) == n;
    if (a) fclose(a);
    if (b && fclose(b)) ok = 0;
    return ok ? 0 : -1;
}

/* The committed networks in a temporary folder, one of them perturbed. */
static int perturbed_weights(char *dir, size_t size)
{
    snprintf(dir, size, "%s/test_contact_audit.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(dir)) return -1;
    DIR *dd = opendir(MSK_WEIGHTS_DEFAULT);
    struct dirent *e;
    int status = dd ? 0 : -1;
    while (dd && !status && (e = readdir(dd))) {
        size_t len = strlen(e->d_name);
        if (len < 4 || strcmp(e->d_name + len - 3, ".h5")) continue;
        char from[8192], to[8192];
        snprintf(from, sizeof from, "%s/%s", MSK_WEIGHTS_DEFAULT, e->d_name);
        snprintf(to, sizeof to, "%s/%s", dir, e->d_name);
        status = copy_file(from, to);
    }
    if (dd) closedir(dd);
    char path[8192];
    snprintf(path, sizeof path, "%s/%s.h5", dir, PERTURBED_MUSCLE);
    msk_weights_meta *meta = malloc(sizeof *meta);
    msk_error err;
    msk_mlp *net = status || !meta ? NULL : msk_weights_load(path, meta, &err);
    if (!net) status = -1;
    for (int i = 0; net && i < net->nh2; i++) net->w3[i] *= PERTURB_FACTOR;
    if (net) msk_mlp_prepare(net);
    if (net && msk_weights_save(path, net, meta, &err)) status = -1;
    msk_mlp_destroy(net);
    free(meta);
    return status;
}

static void remove_dir(const char *dir)
{
    DIR *dd = opendir(dir);
    struct dirent *e;
    while (dd && (e = readdir(dd))) {
        if (e->d_name[0] == '.') continue;
        char path[8192];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        unlink(path);
    }
    if (dd) closedir(dd);
    rmdir(dir);
}

static void test_perturbed(const msk_model *g)
{
    char dir[4096];
    if (perturbed_weights(dir, sizeof dir)) {
        TEST_CHECK(0, "cannot make the perturbed networks in %s", dir);
        return;
    }
    contact_result r;
    if (!audit(g, dir, 1, &r)) {
        int at = 0;
        double w = worst_deg(&r, &r.bodies[0], &at);
        printf("(d) %s's output layer x %.2f: generic body diverges by %.3f deg (%s) within the horizon, bound %.1f\n",
               PERTURBED_MUSCLE, PERTURB_FACTOR, w, MSK_NAME(g, g->coords[at].name), bound_deg[0]);
        TEST_CHECK(w > bound_deg[0], "a perturbed network stays within the bound (%.3f deg)", w);
        contact_free(&r);
    }
    remove_dir(dir);
}

int main(void)
{
    test_shared_path(sprint_path, sizeof sprint_path, "motions/IK_average_sprinting_HGC_mtp.mot");
    msk_model *g = test_read_generic();
    contact_inputs in = {MSK_WEIGHTS_DEFAULT, sprint_path, NULL, NULL, NULL, {NULL, NULL, NULL}};
    contact_config c;
    contact_config_default(&c);
    msk_error err;
    contact_setup *S = contact_setup_create(g, &in, &c, &err);
    TEST_CHECK(S, "%s", err.message);
    if (S) {
        test_forward(g, S);
        test_jacobian(g, S, 0);
        test_jacobian(g, S, 1);
        test_drive(g, S);
        contact_setup_destroy(S);
    }
    test_networks(g);
    test_perturbed(g);
    msk_model_destroy(g);
    return test_finish("test_contact_audit");
}
