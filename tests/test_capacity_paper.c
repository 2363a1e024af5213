/* test_capacity_paper.c - `optimizer capacity --protocol paper` (issue 16)
 * and the one implementation of the scaled muscle parameters (issue 14), on
 * the committed networks (weights/Hamner_modified):
 *   - msk_muscle_lambda / msk_muscle_k_mass (msk/muscle_scaling.h) equal
 *     msk_muscle_set_scaling on every muscle, with derivatives, and the
 *     optimizer's cap_model takes its lambda and k_mass from them;
 *     msk_muscle_point_scaled gives spec 3.2's parameters;
 *   - the paper NLP's Jacobian and gradient against central differences
 *     (nlp_check_jacobian) at its start and at random points;
 *   - Ipopt's capacity against an independent optimum: spec 3.3's static
 *     equilibrium transcribed here from the spec (not core's code), fT(a) by
 *     bisection, each muscle's a by golden section over its feasible
 *     activations (the problem separates per muscle); and against
 *     cap_paper_oracle;
 *   - network against reference geometry capacity within 3 % of the curve's
 *     peak, and the optimal activations (1 on s R > 0 muscles, < 1e-2
 *     elsewhere).
 * The hip poses beyond -30..70 deg are outside the hip networks' training
 * domain, as the paper's protocol has them: evaluated with
 * allow_extrapolation. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "check.h"
#include "msk/muscle_scaling.h"
#include "msk/muscles.h"
#include "msk/osim.h"
#include "msk/passive.h"
#include "msk/scale.h"
#include "nlp.h"
#include "test_util.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

/* ---- spec 3.3, static (v_mt = 0, dfT/dt = 0), transcribed from the text ---- */
typedef struct spec_muscle {
    double l_opt, l_ts, alpha0, f_iso;   /* scaled: lambda l_opt, lambda l_ts, F_iso k c / lambda */
    double l_mt;
} spec_muscle;

static double spec_residual(const spec_muscle *m, double a, double ft)
{
    static const double b[3][4] = {
        {0.814483478343008, 1.05503342897057, 0.162384573599574, 0.0633034484654646},
        {0.433004984392647, 0.716775413397760, -0.0299471169706956, 0.200356847296188},
        {0.1, 1.0, 0.5 * 0.70710678118654752, 0.0},
    };
    double ltn = log(5.0 * (ft + 0.25)) / 35.0 + 0.995, lt = m->l_ts * ltn;
    double w = m->l_opt * sin(m->alpha0), d = m->l_mt - lt;
    double lm = sqrt(d * d + w * w), lmn = lm / m->l_opt, cos_a = d / lm;
    double fl = 0;
    for (int i = 0; i < 3; i++) {
        double s = b[i][2] + b[i][3] * lmn;
        fl += b[i][0] * exp(-0.5 * (lmn - b[i][1]) * (lmn - b[i][1]) / (s * s));
    }
    double z = -0.374121508647863; /* vMn = 0 */
    double fv = -0.318323436899127 * log(z + sqrt(z * z + 1)) + 0.885644059915004;
    double fpas = (exp(4.0 * (lmn - 1.0) / 0.6) - 1.0 + 0.995172050006169) / 53.5981500331442;
    return (a * fl * fv + fpas) * cos_a - ft;
}

/* fT in [0, 1e4] (the authors' bounds) with zero residual; -1 when none. */
static double spec_ft(const spec_muscle *m, double a)
{
    double lo = 0, hi = 1e4;
    if (spec_residual(m, a, lo) < 0) return -1;
    for (int it = 0; it < 300; it++) {
        double mid = 0.5 * (lo + hi);
        if (spec_residual(m, a, mid) > 0) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* The smallest activation with a feasible fT, by bisection. */
static double spec_lowest_activation(const spec_muscle *m)
{
    if (spec_ft(m, 0) >= 0) return 0;
    double l = 0, h = 1;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (l + h);
        if (spec_ft(m, mid) < 0) l = mid;
        else h = mid;
    }
    return h;
}

static double spec_gain(const spec_muscle *m, double sR, double a)
{
    return sR * m->f_iso * spec_ft(m, a) - 1e-4 * a * a;
}

/* The muscle's share of the maximum: max over feasible a of
 * s R F_iso' fT(a) - 1e-4 a^2, by golden section, the ends compared. */
static double spec_share(const spec_muscle *m, double sR, double *a_best)
{
    const double gr = 0.61803398874989485;
    double lo = spec_lowest_activation(m), hi = 1, a_min = lo;
    double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo), f1 = spec_gain(m, sR, x1), f2 = spec_gain(m, sR, x2);
    for (int it = 0; it < 80; it++) {
        if (f1 > f2) hi = x2, x2 = x1, f2 = f1, x1 = hi - gr * (hi - lo), f1 = spec_gain(m, sR, x1);
        else lo = x1, x1 = x2, f1 = f2, x2 = lo + gr * (hi - lo), f2 = spec_gain(m, sR, x2);
    }
    double cand[3] = {0.5 * (lo + hi), a_min, 1.0}, a = cand[0], best = spec_gain(m, sR, a);
    for (int c = 1; c < 3; c++)
        if (spec_gain(m, sR, cand[c]) > best) best = spec_gain(m, sR, cand[c]), a = cand[c];
    *a_best = a;
    return sR * m->f_iso * spec_ft(m, a);
}

static double spec_capacity(const cap_paper_problem *pp, const msk_model *g, double *a)
{
    double sum = 0;
    for (int j = 0; j < pp->n; j++) {
        const msk_muscle *mu = &g->muscles[pp->muscle[j]];
        double lam = pp->lambda[j];
        spec_muscle m = {lam * mu->l_opt, lam * mu->l_ts, mu->pennation, mu->f_iso * pp->k_mass * pp->c_m[j] / lam,
                         pp->l_mt[j]};
        sum += spec_share(&m, pp->sign * pp->R[j], &a[j]);
    }
    return sum;
}

/* ---- scaling: one implementation ------------------------------------------------ */
static void test_scaling(const msk_model *g, cap_networks *nets, const double *sigma, const double *slow,
                         const char *limits_path)
{
    msk_error err;
    msk_passive_limit *limits = calloc((size_t)g->ncoord, sizeof *limits);
    CHECK(msk_passive_read_limits(limits_path, g, limits, &err) == MSK_OK);
    msk_muscle_set_config c = {g, (const msk_mlp *const *)nets->net, (const int *const *)nets->source, sigma, slow,
                               limits, MSK_GAIT_SPRINT, MSK_GEOMETRY_NETWORKS};
    msk_muscle_set *s = msk_muscle_set_create(&c, &err);
    CHECK(s != NULL);
    if (!s) {
        free(limits);
        return;
    }
    msk_muscle_set_data *d = msk_muscle_set_data_create(s);
    int nm = g->nmuscle, nf = 3 * (g->nbody - 1);
    double *f = malloc(sizeof *f * 3 * (size_t)g->nbody), *lam = malloc(sizeof *lam * (size_t)nm);
    double *dlam = malloc(sizeof *dlam * (size_t)nm * (size_t)nf), *dk = malloc(sizeof *dk * (size_t)nf);
    double *dk1 = malloc(sizeof *dk1 * (size_t)nf), *qz = calloc((size_t)g->ncoord, sizeof *qz);
    test_rng rng = {2024};
    double worst_l = 0, worst_dl = 0, worst_k = 0;
    for (int t = 0; t < 4; t++) {
        for (int i = 0; i < 3 * g->nbody; i++) f[i] = t == 0 ? 1.0 : test_uniform(&rng, 0.85, 1.15);
        double k;
        msk_muscle_set_scaling(s, d, f, lam, &k, dlam, dk);
        double k1 = msk_muscle_k_mass(g, f, dk1);
        worst_k = fmax(worst_k, fabs(k1 - k));
        for (int b = 0; b < nf; b++) worst_k = fmax(worst_k, fabs(dk1[b] - dk[b]));
        for (int i = 0; i < nm; i++) {
            double x[MSK_MLP_MAX_IN], dl[MSK_MLP_MAX_IN];
            msk_weights_gather(nets->source[i], nets->net[i]->nin, f, qz, x);
            double l1 = msk_muscle_lambda(nets->net[i], x, dl);
            worst_l = fmax(worst_l, fabs(l1 - lam[i]));
            for (int q = 0; q < nets->net[i]->nin - nets->net[i]->ncoord; q++) {
                int col = nets->source[i][q] - 3; /* factor of body b, axis: b * 3 + axis, bodies from 1 */
                worst_dl = fmax(worst_dl, fabs(dl[q] - dlam[(size_t)i * nf + col]));
            }
        }
        /* the optimizer's model takes them from there */
        if (t == 1) {
            cap_model cm;
            CHECK(cap_model_build(&cm, g, nets, "random", f, NULL, sigma, &err) == MSK_OK);
            CHECK(cm.k_mass == msk_muscle_k_mass(g, f, NULL));
            int same = 1;
            for (int i = 0; i < nm; i++) {
                double x[MSK_MLP_MAX_IN];
                msk_weights_gather(nets->source[i], nets->net[i]->nin, f, qz, x);
                same = same && cm.lambda_net[i] == msk_muscle_lambda(nets->net[i], x, NULL);
                msk_muscle_scaled sc;
                msk_muscle_point_scaled(&cm.point[i], cm.lambda_net[i], cm.k_mass, 1.0, &sc);
                same = same && cm.p_net[i].f_iso == sc.f_iso && cm.p_net[i].l_opt == sc.l_opt;
            }
            CHECK(same);
            cap_model_free(&cm);
        }
    }
    printf("scaling: |lambda - set's| %.2e, |dlambda - set's| %.2e, |k_mass, dk - set's| %.2e\n", worst_l, worst_dl,
           worst_k);
    CHECK(worst_l < 1e-14 && worst_dl < 1e-12 && worst_k < 1e-15);

    /* spec 3.2: l_opt' = lambda l_opt, l_ts' = lambda l_ts, v_max' = 10 l_opt', F_iso' = F_iso k c / lambda,
       mass = 1059.7 k c V0 */
    int sol = msk_model_muscle(g, "soleus_r");
    msk_muscle_point_params p;
    msk_muscle_point_params_of(g, sol, sigma[sol], slow[sol], &p);
    msk_muscle_scaled sc;
    msk_muscle_point_scaled(&p, 0.9, 0.8, 1.1, &sc);
    const msk_muscle *mu = &g->muscles[sol];
    double v0 = mu->f_iso * mu->l_opt / sigma[sol];
    CHECK(fabs(sc.l_opt - 0.9 * mu->l_opt) < 1e-15 && fabs(sc.l_ts - 0.9 * mu->l_ts) < 1e-15);
    CHECK(fabs(sc.v_max - 9.0 * mu->l_opt) < 1e-14);
    CHECK(fabs(sc.f_iso / (mu->f_iso * 0.8 * 1.1 / 0.9) - 1) < 1e-14);
    CHECK(fabs(sc.volume / (0.88 * v0) - 1) < 1e-14 && fabs(sc.mass / (1059.7 * 0.88 * v0) - 1) < 1e-14);
    free(f);
    free(lam);
    free(dlam);
    free(dk);
    free(dk1);
    free(qz);
    msk_muscle_set_data_destroy(d);
    msk_muscle_set_destroy(s);
    free(limits);
}

/* ---- the protocol -------------------------------------------------------------- */
static double check_derivatives(cap_paper_problem *pp, uint64_t seed)
{
    msk_error err;
    nlp P;
    double worst = 0;
    CHECK(cap_paper_nlp(pp, &P, &err) == MSK_OK);
    double *x = malloc(sizeof *x * (size_t)P.nx);
    test_rng rng = {seed};
    for (int t = 0; t < 3; t++) {
        for (int i = 0; i < P.nx; i++)
            x[i] = t == 0 ? P.x0[i] : i < pp->n ? test_uniform(&rng, 0.02, 0.98) : test_uniform(&rng, 0.05, 1.5);
        worst = fmax(worst, nlp_check_jacobian(&P, x, 1e-5, stderr));
    }
    free(x);
    nlp_free(&P);
    return worst;
}

static void test_protocol(const msk_model *g, const cap_networks *nets, const cap_model *gen)
{
    msk_error err;
    nlp_options o = {.tol = 1e-8};
    double worst_jac = 0, worst_spec = 0, worst_oracle = 0, worst_geom = 0, worst_a = 0;
    int nsolve = 0, nok = 0;
    const int npose = 5;
    for (int k = 0; k < cap_paper_ndof; k++)
        for (int dir = 0; dir < 2; dir++) {
            const cap_paper_dof *d = &cap_paper_dofs[k];
            double sign = dir ? -1.0 : 1.0, net[npose], ref[npose], peak = 0;
            for (int p = 0; p < npose; p++) {
                double q = (d->lo_deg + (d->hi_deg - d->lo_deg) * p / (npose - 1)) * TEST_PI / 180;
                for (int use_net = 1; use_net >= 0; use_net--) {
                    cap_paper_problem pp;
                    CHECK(cap_paper_setup(&pp, g, nets, gen, d, q, sign, use_net, &err) == MSK_OK);
                    CHECK(pp.n > 5);
                    if (use_net) worst_jac = fmax(worst_jac, check_derivatives(&pp, 77 + (uint64_t)(k * 10 + dir * 5 + p)));
                    double cap;
                    nlp_result r;
                    CHECK(cap_paper_solve(&pp, &o, &cap, &r, &err) == MSK_OK);
                    nsolve++;
                    nok += r.status == 0;
                    (use_net ? net : ref)[p] = cap;
                    if (!use_net) continue;
                    double a[CAP_MAX_MUSCLES], a_oracle[CAP_MAX_MUSCLES];
                    double spec = spec_capacity(&pp, g, a), oracle = cap_paper_oracle(&pp, a_oracle, NULL);
                    worst_spec = fmax(worst_spec, fabs(cap - spec) / fmax(1.0, fabs(spec)));
                    worst_oracle = fmax(worst_oracle, fabs(cap - oracle) / fmax(1.0, fabs(oracle)));
                    /* a = 1 on the muscles pulling in direction s (unless they barely pull); elsewhere
                       the least a with an equilibrium fT >= 0 (0, or a few 1e-3 where the slack
                       fibre's passive force is below zero: tfl_l at hip 90 deg) */
                    for (int j = 0; j < pp.n; j++) {
                        double sR = pp.sign * pp.R[j];
                        if (sR * pp.f_iso[j] > 1.0) worst_a = fmax(worst_a, 1 - a_oracle[j]);
                        if (sR < 0) worst_a = fmax(worst_a, a_oracle[j] > 1e-2 ? a_oracle[j] : 0);
                        worst_a = fmax(worst_a, fabs(a[j] - a_oracle[j]) > 1e-4 ? fabs(a[j] - a_oracle[j]) : 0);
                    }
                }
                peak = fmax(peak, fabs(ref[p]));
            }
            for (int p = 0; p < npose; p++) worst_geom = fmax(worst_geom, fabs(net[p] - ref[p]) / peak);
        }
    printf("paper protocol: Jacobian %.2e, %d/%d Solve_Succeeded, |Ipopt - spec optimum| / max(1, |.|) %.2e, "
           "|Ipopt - cap_paper_oracle| %.2e, activations off by %.2e, |network - reference| / peak %.4f\n",
           worst_jac, nok, nsolve, worst_spec, worst_oracle, worst_a, worst_geom);
    CHECK(worst_jac < 1e-5);
    CHECK(nok == nsolve);
    CHECK(worst_spec < 1e-6);
    CHECK(worst_oracle < 1e-6);
    CHECK(worst_a < 1e-3);
    CHECK(worst_geom < 0.03);
}

/* The poses of the protocol in the model's conventions: every held angle
 * within the model's coordinate range (the authors' knee +45 deg is not:
 * -45 deg here). */
static void test_poses(const msk_model *g)
{
    for (int k = 0; k < cap_paper_ndof; k++) {
        const cap_paper_dof *d = &cap_paper_dofs[k];
        int c = msk_model_coordinate(g, d->coord), h = msk_model_coordinate(g, d->held);
        CHECK(c >= 0 && h >= 0);
        double held = d->held_deg * TEST_PI / 180;
        CHECK(held >= g->coords[h].range[0] && held <= g->coords[h].range[1]);
        CHECK(d->lo_deg < d->hi_deg);
    }
}

int main(void)
{
    char model_path[4096], params[4096], limits[4096];
    test_shared_path(model_path, sizeof model_path, "models/Hamner_modified.osim");
    test_shared_path(params, sizeof params, "reference/muscle_parameters.tsv");
    test_shared_path(limits, sizeof limits, "reference/joint_limit_torques.tsv");
    const char *weights = getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT;
    msk_error err;
    msk_model *g = msk_osim_read(model_path, &err);
    CHECK(g != NULL);
    if (!g) return check_report("test_capacity_paper");
    double *sigma = malloc(sizeof *sigma * (size_t)g->nmuscle), *slow = malloc(sizeof *slow * (size_t)g->nmuscle);
    double *f = malloc(sizeof *f * (size_t)g->nbody * 3);
    CHECK(msk_muscle_read_parameters(params, g, sigma, slow, NULL, &err) == MSK_OK);
    cap_networks nets;
    if (cap_networks_load(&nets, g, model_path, weights, &err)) {
        fprintf(stderr, "%s\n", err.message);
        CHECK(0);
        return check_report("test_capacity_paper");
    }
    test_scaling(g, &nets, sigma, slow, limits);
    test_poses(g);
    nets.allow_extrapolation = 1; /* the paper's hip poses */
    for (int i = 0; i < 3 * g->nbody; i++) f[i] = 1;
    cap_model gen;
    CHECK(cap_model_build(&gen, g, &nets, "generic", f, NULL, sigma, &err) == MSK_OK);
    test_protocol(g, &nets, &gen);
    cap_model_free(&gen);
    cap_networks_free(&nets);
    free(sigma);
    free(slow);
    free(f);
    msk_model_destroy(g);
    return check_report("test_capacity_paper");
}
