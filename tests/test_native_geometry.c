/* test_native_geometry.c - msk_native_geometry (issue 16) against the
 * ScaleTool path it replaces and against central differences:
 *   values   l_mt and R equal msk_scale(m, f) + msk_kinematics +
 *            msk_path_length (analytic moment arms) at random factors in
 *            [0.8, 1.2] and random poses in the coordinates' ranges, every
 *            muscle of Hamner_modified and of the three opensim-models
 *            without wrapping (gait10dof18musc, gait2392, leg6dof9musc with
 *            its patella couplers);
 *   first    dl/df against central differences of msk_scale's l_mt (dl/dq
 *            is -R, checked with the values);
 *   second   dR/dq and dR/df against central differences of msk_scale's
 *            analytic R;
 *   lambda   against msk_scale's lengths at lambda's pose, dlambda against
 *            central differences; v_mt and its derivatives from R;
 *   orders   the value computed without derivatives, with first only and
 *            with second derivatives is the same bits (R too); dR/dq
 *            without the factor directions is the same.
 * Samples whose conditional points switch within the difference step are
 * skipped. Prints the worst errors (tests/README.md quotes them). */
#include "msk/kinematics.h"
#include "msk/native_geometry.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "test_util.h"

#define SAMPLES 4
#define STEP 1e-5       /* the balance of truncation (h^2) and round-off (eps/h) */
#define VALUE_TOL 1e-12      /* m, and m per rad for moment arms          */
#define DERIV_ABS_TOL 1e-8   /* absolute floor of the difference checks  */
#define DERIV_REL_TOL 1e-6   /* relative to the magnitude of the entry   */

typedef struct worst {
    double value, arm;       /* |native - msk_scale path| for l and R        */
    double dl_df, dR_dq, dR_df; /* largest |exact - fd| / max(|fd|, 1e-3)   */
    double dl_df_abs, dR_dq_abs, dR_df_abs;
    long compared;
} worst;

static void random_state(const msk_model *m, test_rng *rng, double *factors, double *q)
{
    for (int i = 0; i < 3 * m->nbody; i++) factors[i] = i < 3 ? 1.0 : test_uniform(rng, 0.8, 1.2);
    for (int k = 0; k < m->ncoord; k++) {
        const msk_coordinate *c = &m->coords[k];
        q[k] = c->locked || !(c->range[1] > c->range[0]) ? c->default_value
                                                          : test_uniform(rng, c->range[0], c->range[1]);
    }
}

/* Geometry of muscle i on a scaled model at q: length, R, active flags. */
static double reference(const msk_model *scaled, msk_data *d, const double *q, int i, double *R,
                        unsigned char *active)
{
    memcpy(d->q, q, sizeof *q * (size_t)scaled->ncoord);
    msk_kinematics(scaled, d);
    const msk_muscle *mu = &scaled->muscles[i];
    double l = msk_path_length(scaled, d, i, mu->ncoord, scaled->muscle_coords + mu->coord_adr, R);
    memcpy(active, d->point_active + mu->point_adr, (size_t)mu->npoint);
    return l;
}

static void track(double *w, double *wabs, double exact, double fd, const char *what, const char *muscle, int a,
                  int b)
{
    double err = fabs(exact - fd), rel = err / fmax(fabs(fd), 1e-3);
    if (rel > *w) *w = rel;
    if (err > *wabs) *wabs = err;
    TEST_CHECK(err <= DERIV_ABS_TOL + DERIV_REL_TOL * fabs(fd), "%s %s [%d][%d]: exact %.12g, central %.12g",
               muscle, what, a, b, exact, fd);
}

/* Per muscle buffers, sized by the limits of native_geometry.h. */
typedef struct bufs {
    double R[MSK_NATIVE_MAX_COORD], dl_df[MSK_NATIVE_MAX_DIR];
    double dR_dq[MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_COORD], dR_df[MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_DIR];
    double Rref[MSK_NATIVE_MAX_COORD], Rp[MSK_NATIVE_MAX_COORD], Rm[MSK_NATIVE_MAX_COORD];
    unsigned char here[256], plus[256], minus[256];
} bufs;

/* Values, the value in every order, dR/dq by differences along q. */
static void check_pose(const msk_model *m, msk_native_geometry *g, const msk_model *scaled, msk_data *d,
                       const double *f, double *q, int i, bufs *B, worst *w)
{
    const msk_muscle *mu = &m->muscles[i];
    const char *name = MSK_NAME(m, mu->name);
    int nc = mu->ncoord, np = mu->npoint;
    const int *coords = m->muscle_coords + mu->coord_adr;
    double l = msk_native_geometry_eval(g, i, f, q, B->R, B->dl_df, B->dR_dq, B->dR_df);
    double l0 = msk_native_geometry_eval(g, i, f, q, NULL, NULL, NULL, NULL);
    double l1 = msk_native_geometry_eval(g, i, f, q, B->Rp, NULL, NULL, NULL);
    TEST_CHECK(l0 == l && l1 == l, "%s: value differs by order (%.17g %.17g %.17g)", name, l0, l1, l);
    /* second order along q only (no factor directions): the same dR/dq */
    double dRq_only[MSK_NATIVE_MAX_COORD * MSK_NATIVE_MAX_COORD];
    double l2 = msk_native_geometry_eval(g, i, f, q, B->Rm, NULL, dRq_only, NULL);
    TEST_CHECK(l2 == l, "%s: value differs without factor directions", name);
    for (int j = 0; j < nc * nc; j++)
        TEST_CHECK(fabs(dRq_only[j] - B->dR_dq[j]) <= 1e-15 * (1 + fabs(B->dR_dq[j])),
                   "%s: dR/dq differs without factor directions", name);
    double lref = reference(scaled, d, q, i, B->Rref, B->here);
    double e = fabs(l - lref);
    if (e > w->value) w->value = e;
    TEST_CHECK(e <= VALUE_TOL, "%s: l_mt native %.17g, scaled model %.17g", name, l, lref);
    for (int c = 0; c < nc; c++) {
        double ea = fabs(B->R[c] - B->Rref[c]);
        if (ea > w->arm) w->arm = ea;
        TEST_CHECK(ea <= VALUE_TOL, "%s: R[%d] native %.17g, scaled model %.17g", name, c, B->R[c], B->Rref[c]);
        TEST_CHECK(B->Rp[c] == B->R[c], "%s: R[%d] differs by order", name, c);
    }
    for (int k = 0; k < nc; k++) {
        double qk = q[coords[k]];
        q[coords[k]] = qk + STEP;
        reference(scaled, d, q, i, B->Rp, B->plus);
        q[coords[k]] = qk - STEP;
        reference(scaled, d, q, i, B->Rm, B->minus);
        q[coords[k]] = qk;
        if (memcmp(B->plus, B->here, (size_t)np) || memcmp(B->minus, B->here, (size_t)np)) continue;
        for (int c = 0; c < nc; c++)
            track(&w->dR_dq, &w->dR_dq_abs, B->dR_dq[c * nc + k], (B->Rp[c] - B->Rm[c]) / (2 * STEP), "dR/dq", name,
                  c, k);
        w->compared++;
    }
}

/* Index of body b in muscle i's body list, or -1. */
static int body_index(const msk_model *m, int i, int b)
{
    const msk_muscle *mu = &m->muscles[i];
    for (int k = 0; k < mu->nbody; k++)
        if (m->muscle_bodies[mu->body_adr + k] == b) return k;
    return -1;
}

/* dl/df and dR/df by differences of msk_scale along every factor. */
static void check_factors(const msk_model *m, msk_native_geometry *g, msk_data *d, double *f, const double *q,
                          bufs *B, worst *w)
{
    msk_error err;
    for (int b = 1; b < m->nbody; b++)
        for (int e = 0; e < 3; e++) {
            double fk = f[3 * b + e];
            f[3 * b + e] = fk + STEP;
            msk_model *sp = msk_scale(m, f, 0, &err);
            f[3 * b + e] = fk - STEP;
            msk_model *sm = msk_scale(m, f, 0, &err);
            f[3 * b + e] = fk;
            TEST_CHECK(sp && sm, "msk_scale failed");
            for (int i = 0; sp && sm && i < m->nmuscle; i++) {
                int k = body_index(m, i, b);
                if (k < 0) {
                    /* a body off the muscle's tree path must not move it */
                    double lp = reference(sp, d, q, i, B->Rp, B->plus), lm = reference(sm, d, q, i, B->Rm, B->minus);
                    TEST_CHECK(fabs(lp - lm) <= 1e-15, "%s moves with body %d, not one of its bodies",
                               MSK_NAME(m, m->muscles[i].name), b);
                    continue;
                }
                const msk_muscle *mu = &m->muscles[i];
                const char *name = MSK_NAME(m, mu->name);
                int nc = mu->ncoord, nf = 3 * mu->nbody, j = 3 * k + e, np = mu->npoint;
                msk_native_geometry_eval(g, i, f, q, B->R, B->dl_df, B->dR_dq, B->dR_df);
                reference(m, d, q, i, B->Rref, B->here); /* active set at the generic pose: same q */
                double lp = reference(sp, d, q, i, B->Rp, B->plus);
                double lm = reference(sm, d, q, i, B->Rm, B->minus);
                if (memcmp(B->plus, B->here, (size_t)np) || memcmp(B->minus, B->here, (size_t)np)) continue;
                track(&w->dl_df, &w->dl_df_abs, B->dl_df[j], (lp - lm) / (2 * STEP), "dl/df", name, 0, j);
                for (int c = 0; c < nc; c++)
                    track(&w->dR_df, &w->dR_df_abs, B->dR_df[c * nf + j], (B->Rp[c] - B->Rm[c]) / (2 * STEP),
                          "dR/df", name, c, j);
                w->compared++;
            }
            msk_model_destroy(sp);
            msk_model_destroy(sm);
        }
}

/* lambda against msk_scale at lambda's pose, dlambda by differences; v_mt. */
static void check_lambda(const msk_model *m, msk_native_geometry *g, double *f, const double *q, bufs *B)
{
    msk_error err;
    msk_model *scaled = msk_scale(m, f, 0, &err);
    msk_data *dg = msk_data_create(m), *ds = msk_data_create(m);
    double *q0 = malloc(sizeof *q0 * (size_t)m->ncoord), *qdot = malloc(sizeof *qdot * (size_t)m->ncoord);
    double worst_lambda = 0, worst_dlambda = 0, worst_v = 0;
    test_rng rng = {7};
    for (int k = 0; k < m->ncoord; k++) qdot[k] = test_uniform(&rng, -3, 3);
    for (int i = 0; i < m->nmuscle && scaled; i++) {
        const msk_muscle *mu = &m->muscles[i];
        int nc = mu->ncoord, nf = 3 * mu->nbody;
        for (int k = 0; k < m->ncoord; k++) q0[k] = m->coords[k].default_value;
        for (int c = 0; c < nc; c++) q0[m->muscle_coords[mu->coord_adr + c]] = 0.0;
        double dl[MSK_NATIVE_MAX_DIR];
        double lambda = msk_native_geometry_lambda(g, i, f, dl);
        double ref = reference(scaled, ds, q0, i, B->Rp, B->here) / reference(m, dg, q0, i, B->Rm, B->here);
        if (fabs(lambda - ref) > worst_lambda) worst_lambda = fabs(lambda - ref);
        TEST_CHECK(fabs(lambda - ref) <= 1e-12, "lambda %s: native %.17g, scaled %.17g", MSK_NAME(m, mu->name),
                   lambda, ref);
        for (int j = 0; j < nf; j++) {
            int b = m->muscle_bodies[mu->body_adr + j / 3], a = 3 * b + j % 3;
            if (b == 0) continue;
            double fk = f[a];
            f[a] = fk + STEP;
            double lp = msk_native_geometry_lambda(g, i, f, NULL);
            f[a] = fk - STEP;
            double lm = msk_native_geometry_lambda(g, i, f, NULL);
            f[a] = fk;
            double e = fabs(dl[j] - (lp - lm) / (2 * STEP));
            if (e > worst_dlambda) worst_dlambda = e;
            TEST_CHECK(e <= 1e-7, "dlambda %s [%d]: %.12g vs %.12g", MSK_NAME(m, mu->name), j, dl[j],
                       (lp - lm) / (2 * STEP));
        }
        /* v_mt = -R^T qdot and its derivatives, from the evaluation's R */
        double dv_dq[MSK_NATIVE_MAX_COORD], dv_df[MSK_NATIVE_MAX_DIR];
        msk_native_geometry_eval(g, i, f, q, B->R, B->dl_df, B->dR_dq, B->dR_df);
        double v = msk_native_geometry_velocity(g, i, qdot, B->R, B->dR_dq, B->dR_df, dv_dq, dv_df);
        double vr = 0;
        for (int c = 0; c < nc; c++) vr -= B->R[c] * qdot[m->muscle_coords[mu->coord_adr + c]];
        if (fabs(v - vr) > worst_v) worst_v = fabs(v - vr);
        for (int k = 0; k < nc; k++) {
            double s = 0;
            for (int c = 0; c < nc; c++) s -= B->dR_dq[c * nc + k] * qdot[m->muscle_coords[mu->coord_adr + c]];
            TEST_CHECK(fabs(s - dv_dq[k]) <= 1e-15 * (1 + fabs(s)), "dv/dq");
        }
    }
    TEST_CHECK(worst_v <= 1e-15, "v_mt %.3g", worst_v);
    printf("  lambda: worst |native - scaled| %.3g, dlambda/df worst |exact - central| %.3g\n", worst_lambda,
           worst_dlambda);
    free(q0);
    free(qdot);
    msk_data_destroy(dg);
    msk_data_destroy(ds);
    msk_model_destroy(scaled);
}

static void check_model(const char *rel, int with_lambda)
{
    char path[4096];
    msk_error err;
    test_shared_path(path, sizeof path, rel);
    msk_model *m = msk_osim_read(path, &err);
    TEST_CHECK(m, "%s", err.message);
    if (!m) return;
    msk_native_geometry *g = msk_native_geometry_create(m, &err);
    TEST_CHECK(g, "%s", err.message);
    double *f = malloc(sizeof *f * 3 * (size_t)m->nbody), *q = malloc(sizeof *q * (size_t)m->ncoord);
    bufs *B = malloc(sizeof *B);
    msk_data *d = msk_data_create(m);
    worst w = {0};
    test_rng rng = {0x16};
    for (int s = 0; g && s < SAMPLES; s++) {
        random_state(m, &rng, f, q);
        msk_model *scaled = msk_scale(m, f, 0, &err);
        TEST_CHECK(scaled, "%s", err.message);
        for (int i = 0; scaled && i < m->nmuscle; i++) {
            TEST_CHECK(m->muscles[i].npoint <= 256, "too many points");
            check_pose(m, g, scaled, d, f, q, i, B, &w);
        }
        msk_model_destroy(scaled);
        check_factors(m, g, d, f, q, B, &w);
        if (with_lambda && s == 0) check_lambda(m, g, f, q, B);
    }
    printf("%s: %d muscles x %d samples: |l - scaled| %.3g m, |R - scaled| %.3g m; worst relative (floor 1e-3) "
           "dl/df %.3g, dR/dq %.3g, dR/df %.3g; absolute %.3g, %.3g, %.3g; %ld difference sets\n",
           rel, m->nmuscle, SAMPLES, w.value, w.arm, w.dl_df, w.dR_dq, w.dR_df, w.dl_df_abs, w.dR_dq_abs,
           w.dR_df_abs, w.compared);
    msk_data_destroy(d);
    free(B);
    free(f);
    free(q);
    msk_native_geometry_destroy(g);
    msk_model_destroy(m);
}

/* Bad input: a muscle that lists a coupler's dependent coordinate. */
static void check_refusal(void)
{
    char path[4096];
    msk_error err;
    test_shared_path(path, sizeof path, "models/opensim-models/leg6dof9musc.osim");
    msk_model *m = msk_osim_read(path, &err);
    if (!m || m->ncoupler == 0 || m->nmuscle == 0 || m->muscles[0].ncoord == 0) {
        TEST_CHECK(0, "leg6dof9musc: expected couplers and muscles");
        msk_model_destroy(m);
        return;
    }
    int saved = m->muscle_coords[m->muscles[0].coord_adr];
    m->muscle_coords[m->muscles[0].coord_adr] = m->couplers[0].dependent;
    msk_native_geometry *g = msk_native_geometry_create(m, &err);
    TEST_CHECK(!g && strstr(err.message, "coupler"), "a dependent coordinate must be refused");
    if (!g) printf("  refused: %s\n", err.message);
    msk_native_geometry_destroy(g);
    m->muscle_coords[m->muscles[0].coord_adr] = saved;
    msk_model_destroy(m);
}

int main(void)
{
    check_model("models/Hamner_modified.osim", 1);
    check_model("models/opensim-models/gait10dof18musc.osim", 0);
    check_model("models/opensim-models/gait2392_millard2012muscle.osim", 0);
    check_model("models/opensim-models/leg6dof9musc.osim", 1);
    check_refusal();
    return test_finish("test_native_geometry");
}
