/* capacity_paper.c - joint torque capacity with the paper's protocol on the
 * predictive simulations' muscle (capacity.h, "the paper's protocol"). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "msk/muscle_scaling.h"

#define PI 3.14159265358979323846

/* The authors' poses (utilities.get_max_iso_torques), in this model's
 * conventions: hip flexion and knee extension positive, so the knee's
 * "flexed 30 deg" is -30 deg. For the ankle the authors' code holds the knee
 * at +45 deg, 35 deg beyond the model's range [-120, 10] deg and the
 * networks' training domain, the one angle of the six with the other sign:
 * read as the 45 deg of flexion it evidently means, -45 deg. */
const cap_paper_dof cap_paper_dofs[] = {
    {"hip_flexion_l", "flexion", "extension", -45.0, 90.0, "knee_angle_l", -30.0},
    {"knee_angle_l", "extension", "flexion", -120.0, 0.0, "hip_flexion_l", 45.0},
    {"ankle_angle_l", "dorsiflexion", "plantarflexion", -30.0, 10.0, "knee_angle_l", -45.0},
};
const int cap_paper_ndof = (int)(sizeof cap_paper_dofs / sizeof cap_paper_dofs[0]);

int cap_paper_setup(cap_paper_problem *pp, const msk_model *g, const cap_networks *n, const cap_model *cm,
                    const cap_paper_dof *d, double angle, double sign, int use_net, msk_error *err)
{
    memset(pp, 0, sizeof *pp);
    int c = msk_model_coordinate(g, d->coord), h = msk_model_coordinate(g, d->held);
    if (c < 0 || h < 0) return msk_error_set(err, "no coordinate %s in the model", c < 0 ? d->coord : d->held);
    pp->n = cap_crossing(g, c, pp->muscle, CAP_MAX_MUSCLES);
    if (pp->n > CAP_MAX_MUSCLES) return msk_error_set(err, "more than %d muscles cross %s", CAP_MAX_MUSCLES, d->coord);
    pp->sign = sign;
    pp->k_mass = cm->k_mass;
    double *q = calloc((size_t)g->ncoord, sizeof *q);
    if (!q) return msk_error_set(err, "out of memory");
    q[c] = angle;
    q[h] = d->held_deg * PI / 180.0;
    long before = n && n->nextrapolated ? *n->nextrapolated : 0;
    int status = cap_pose_geometry(g, n, cm, q, c, pp->muscle, pp->n, use_net, pp->l_mt, pp->R, err);
    free(q);
    if (status) return status;
    if (use_net && n->nextrapolated) pp->outside = (int)(*n->nextrapolated - before);
    for (int j = 0; j < pp->n; j++) {
        int i = pp->muscle[j];
        msk_muscle_scaled s;
        pp->p[j] = cm->point[i];
        pp->lambda[j] = use_net ? cm->lambda_net[i] : cm->lambda_ref[i];
        pp->c_m[j] = cm->c_m[i];
        msk_muscle_point_scaled(&pp->p[j], pp->lambda[j], pp->k_mass, pp->c_m[j], &s);
        pp->f_iso[j] = s.f_iso;
    }
    return MSK_OK;
}

double cap_paper_residual(const cap_paper_problem *pp, int j, double a, double ft, double *dr_da, double *dr_dft)
{
    /* isometric: v_mt = 0 and dfT/dt = 0 */
    double in[MSK_MUSCLE_POINT_NIN] = {0}, out[MSK_MUSCLE_POINT_NOUT], jac[MSK_MUSCLE_POINT_NOUT * MSK_MUSCLE_POINT_NIN];
    in[MSK_MP_ACTIVATION] = a;
    in[MSK_MP_TENDON_FORCE] = ft;
    in[MSK_MP_VOLUME] = pp->c_m[j];
    in[MSK_MP_LENGTH] = pp->l_mt[j];
    in[MSK_MP_LAMBDA] = pp->lambda[j];
    in[MSK_MP_KMASS] = pp->k_mass;
    int deriv = dr_da || dr_dft;
    msk_muscle_point(&pp->p[j], in, out, deriv ? jac : NULL, NULL);
    const double *row = jac + MSK_MP_RESIDUAL * MSK_MUSCLE_POINT_NIN;
    if (dr_da) *dr_da = row[MSK_MP_ACTIVATION];
    if (dr_dft) *dr_dft = row[MSK_MP_TENDON_FORCE];
    return out[MSK_MP_RESIDUAL];
}

/* ---- the NLP ------------------------------------------------------------------ */
static void eq_eval(void *ctx, const double *x, double *g)
{
    const cap_paper_problem *pp = ctx;
    for (int j = 0; j < pp->n; j++) g[j] = cap_paper_residual(pp, j, x[pp->a_adr + j], x[pp->ft_adr + j], NULL, NULL);
}

static void eq_jac(void *ctx, const double *x, double *jac)
{
    const cap_paper_problem *pp = ctx;
    for (int j = 0; j < pp->n; j++)
        cap_paper_residual(pp, j, x[pp->a_adr + j], x[pp->ft_adr + j], &jac[2 * j], &jac[2 * j + 1]);
}

static double objective(void *ctx, const double *x, double *grad)
{
    const cap_paper_problem *pp = ctx;
    const double S = CAP_PAPER_OBJECTIVE_SCALE, W = CAP_PAPER_ACTIVATION_WEIGHT;
    double f = 0;
    for (int j = 0; j < pp->n; j++) {
        double a = x[pp->a_adr + j], w = -pp->sign * pp->R[j] * pp->f_iso[j];
        f += S * (w * x[pp->ft_adr + j] + W * a * a);
        if (!grad) continue;
        grad[pp->a_adr + j] = S * 2.0 * W * a;
        grad[pp->ft_adr + j] = S * w;
    }
    return f;
}

/* fT in [0, CAP_PAPER_MAX_FORCE] where the residual at activation a
 * vanishes, by bisection to the last bit; 0 when the residual is already
 * negative at fT = 0 (a slack muscle's passive force dips below zero there:
 * no equilibrium within the bounds at this a). */
static double equilibrium_ft(const cap_paper_problem *pp, int j, double a)
{
    double lo = 0.0, hi = CAP_PAPER_MAX_FORCE;
    if (cap_paper_residual(pp, j, a, lo, NULL, NULL) < 0.0) return 0.0;
    for (int it = 0; it < 400; it++) {
        double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;
        if (cap_paper_residual(pp, j, a, mid, NULL, NULL) > 0.0) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

int cap_paper_nlp(cap_paper_problem *pp, nlp *p, msk_error *err)
{
    int n = pp->n;
    double lo[CAP_MAX_MUSCLES], hi[CAP_MAX_MUSCLES], x0[CAP_MAX_MUSCLES];
    nlp_init(p);
    for (int j = 0; j < n; j++) lo[j] = 0.0, hi[j] = 1.0, x0[j] = 0.5;
    pp->a_adr = nlp_add_vars(p, "activation", n, lo, hi, x0, err);
    for (int j = 0; j < n; j++) hi[j] = CAP_PAPER_MAX_FORCE, x0[j] = equilibrium_ft(pp, j, 0.5);
    pp->ft_adr = nlp_add_vars(p, "tendon_force", n, lo, hi, x0, err);
    if (pp->a_adr < 0 || pp->ft_adr < 0) return MSK_FAIL;
    for (int j = 0; j < n; j++) {
        pp->rows[2 * j] = pp->rows[2 * j + 1] = j;
        pp->cols[2 * j] = pp->a_adr + j;
        pp->cols[2 * j + 1] = pp->ft_adr + j;
    }
    if (nlp_add_cons(p, "equilibrium", n, NULL, NULL, 2 * n, pp->rows, pp->cols, eq_eval, eq_jac, pp, err) < 0)
        return MSK_FAIL;
    nlp_set_objective(p, objective, pp);
    return MSK_OK;
}

double cap_paper_moment(const cap_paper_problem *pp, const double *x)
{
    double m = 0;
    for (int j = 0; j < pp->n; j++) m += pp->R[j] * pp->f_iso[j] * x[pp->ft_adr + j];
    return pp->sign * m;
}

/* ---- the optimum muscle by muscle ------------------------------------------- */
/* d/da of s R F_iso' fT(a) - 1e-4 a^2 along the equilibrium. */
static double gain_slope(const cap_paper_problem *pp, int j, double a)
{
    double ft = equilibrium_ft(pp, j, a), r_a, r_ft;
    cap_paper_residual(pp, j, a, ft, &r_a, &r_ft);
    return pp->sign * pp->R[j] * pp->f_iso[j] * (-r_a / r_ft) - 2.0 * CAP_PAPER_ACTIVATION_WEIGHT * a;
}

/* The smallest activation with an equilibrium fT >= 0: the residual at
 * fT = 0 is linear in a. */
static double lowest_activation(const cap_paper_problem *pp, int j)
{
    double r_a, r0 = cap_paper_residual(pp, j, 0.0, 0.0, &r_a, NULL);
    return r0 >= 0.0 ? 0.0 : fmin(1.0, -r0 / r_a);
}

static double best_activation(const cap_paper_problem *pp, int j)
{
    double lo = lowest_activation(pp, j), hi = 1.0;
    /* a muscle pulling the other way: as little force as it can */
    if (pp->sign * pp->R[j] <= 0.0 || gain_slope(pp, j, lo) <= 0.0) return lo;
    if (gain_slope(pp, j, hi) >= 0.0) return hi;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;
        if (gain_slope(pp, j, mid) > 0.0) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

double cap_paper_oracle(const cap_paper_problem *pp, double *a, double *ft)
{
    double m = 0;
    for (int j = 0; j < pp->n; j++) {
        double aj = best_activation(pp, j), f = equilibrium_ft(pp, j, aj);
        if (a) a[j] = aj;
        if (ft) ft[j] = f;
        m += pp->R[j] * pp->f_iso[j] * f;
    }
    return pp->sign * m;
}

int cap_paper_solve(cap_paper_problem *pp, const nlp_options *o, double *capacity, nlp_result *r, msk_error *err)
{
    nlp p;
    if (cap_paper_nlp(pp, &p, err)) {
        nlp_free(&p);
        return MSK_FAIL;
    }
    double *x = malloc(sizeof *x * (size_t)(p.nx + 1));
    int status = x ? nlp_solve(&p, o, x, r, err) : msk_error_set(err, "out of memory");
    if (!status) *capacity = cap_paper_moment(pp, x);
    free(x);
    nlp_free(&p);
    return status;
}
