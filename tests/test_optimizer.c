/* test_optimizer.c - the optimizer's NLP layer and capacity problem (issue 6):
 * a toy NLP with a known optimum through the Ipopt driver; the capacity
 * NLP's Jacobian and gradient against central differences; Ipopt reaching its
 * tolerance and the closed-form optimum; network against reference geometry
 * capacity (generic model, all DOFs, 20 poses) within 3 % of the curve's
 * peak (measured: at most 0.9 %); the paper's muscle parameters of a scaled
 * model; vetted.json refusals. Networks from weights/Hamner_modified. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capacity.h"
#include "check.h"
#include "msk/osim.h"
#include "msk/plan.h"
#include "msk/scale.h"
#include "nlp.h"
#include "test_util.h"
#include "vetted.h"

#ifndef MSK_WEIGHTS_DEFAULT
#define MSK_WEIGHTS_DEFAULT "weights/Hamner_modified"
#endif

/* toy: min (x0 - 1)^2 + (x1 - 2)^2  s.t.  x0 + x1 = 1, x0 in [0, 10] -> (0, 1) */
static void toy_g(void *ctx, const double *x, double *g) { (void)ctx; g[0] = x[0] + x[1]; }
static void toy_j(void *ctx, const double *x, double *j) { (void)ctx, (void)x; j[0] = j[1] = 1; }
static double toy_f(void *ctx, const double *x, double *grad)
{
    (void)ctx;
    if (grad) grad[0] = 2 * (x[0] - 1), grad[1] = 2 * (x[1] - 2);
    return (x[0] - 1) * (x[0] - 1) + (x[1] - 2) * (x[1] - 2);
}

static void test_toy(void)
{
    nlp p;
    nlp_init(&p);
    msk_error err;
    double lo[1] = {0}, hi[1] = {10}, x0[1] = {5}, one[1] = {1};
    CHECK(nlp_add_vars(&p, "x0", 1, lo, hi, x0, &err) == 0);
    CHECK(nlp_add_vars(&p, "x1", 1, NULL, NULL, NULL, &err) == 1);
    int rows[2] = {0, 0}, cols[2] = {0, 1};
    CHECK(nlp_add_cons(&p, "sum", 1, one, one, 2, rows, cols, toy_g, toy_j, NULL, &err) == 0);
    int bad_rows[1] = {1}, bad_cols[1] = {0};
    CHECK(nlp_add_cons(&p, "bad", 1, NULL, NULL, 1, bad_rows, bad_cols, toy_g, toy_j, NULL, &err) < 0);
    nlp_set_objective(&p, toy_f, NULL);
    double x[2] = {0.3, 0.4};
    CHECK(nlp_check_jacobian(&p, x, 1e-6, stderr) < 1e-6);
    nlp_result r;
    CHECK(nlp_solve(&p, NULL, x, &r, &err) == MSK_OK);
    CHECK(r.status == 0);
    if (!(fabs(x[0]) < 1e-4 && fabs(x[1] - 1) < 1e-4 && fabs(x[0] + x[1] - 1) < 1e-9)) fprintf(stderr, "toy: x = %g %g, status %d\n", x[0], x[1], r.status);
    CHECK(fabs(x[0]) < 1e-4 && fabs(x[1] - 1) < 1e-4 && fabs(x[0] + x[1] - 1) < 1e-9);
    nlp_free(&p);
}

static void test_vetted(const char *weights)
{
    vetted v;
    msk_error err;
    char path[4096];
    snprintf(path, sizeof path, "%s/vetted.json", weights);
    CHECK(vetted_read(path, &v, &err) == MSK_OK);
    CHECK(v.n == 92 && v.nfailed == 0);
    const vetted_entry *e = vetted_find(&v, "soleus_r");
    CHECK(e && strcmp(e->file, "soleus_r.h5") == 0 && strlen(e->sha256) == 64);
    CHECK(vetted_find(&v, "nonexistent") == NULL);
    CHECK(strlen(v.model_sha256) == 64);
    vetted_free(&v);
    CHECK(vetted_read("/nonexistent/vetted.json", &v, &err) == MSK_FAIL);
    CHECK(strstr(err.message, "no vetted.json") != NULL);
}

int main(void)
{
    char model_path[4096], params[4096];
    test_shared_path(model_path, sizeof model_path, "models/Hamner_modified.osim");
    test_shared_path(params, sizeof params, "reference/muscle_parameters.tsv");
    const char *weights = getenv("MSK_WEIGHTS") ? getenv("MSK_WEIGHTS") : MSK_WEIGHTS_DEFAULT;
    msk_error err;
    test_toy();
    test_vetted(weights);

    msk_model *g = msk_osim_read(model_path, &err);
    CHECK(g != NULL);
    if (!g) return check_report("test_optimizer");
    double *sigma = malloc(sizeof *sigma * (size_t)g->nmuscle), *f = malloc(sizeof *f * (size_t)g->nbody * 3);
    CHECK(msk_muscle_read_parameters(params, g, sigma, NULL, NULL, &err) == MSK_OK);
    cap_networks nets;
    if (cap_networks_load(&nets, g, model_path, weights, &err)) {
        fprintf(stderr, "%s\n", err.message);
        CHECK(0);
        return check_report("test_optimizer");
    }
    for (int i = 0; i < 3 * g->nbody; i++) f[i] = 1;
    cap_model gen, mar;
    CHECK(cap_model_build(&gen, g, &nets, "generic", f, NULL, sigma, &err) == MSK_OK);
    /* generic: body mass 75.1646 kg, height 1.805 m (reference-implementation.md) */
    CHECK(fabs(gen.body_mass - 75.1646) < 1e-3);
    CHECK(fabs(gen.height - 1.805) < 1e-3);
    int soleus = msk_model_muscle(g, "soleus_r");
    CHECK(fabs(gen.lambda_net[soleus] - 1) < 1e-12 && fabs(gen.p_net[soleus].f_iso - g->muscles[soleus].f_iso) < 1e-9);
    /* marathon-optimised segments: 54.2 kg, 1.76 m (the paper's Table 1) */
    char mfile[4096];
    test_shared_path(mfile, sizeof mfile, "reference/paper-models/marathon_optimised_segments.tsv");
    CHECK(msk_scale_read_tsv(g, mfile, f, &err) == MSK_OK);
    CHECK(cap_model_build(&mar, g, &nets, "marathon", f, NULL, sigma, &err) == MSK_OK);
    CHECK(fabs(mar.body_mass - 54.2) < 0.05);
    CHECK(fabs(mar.height - 1.76) < 0.005);
    /* F_iso' = sigma k_mass V / l_opt' = F_iso k_mass / lambda; networks' lambda near the geometry's */
    CHECK(fabs(mar.p_ref[soleus].f_iso - g->muscles[soleus].f_iso * mar.k_mass / mar.lambda_ref[soleus]) < 1e-6);
    CHECK(fabs(mar.lambda_net[soleus] / mar.lambda_ref[soleus] - 1) < 5e-3);
    /* volume factors: c_m = 1.2 on one muscle scales its F_iso by 1.2 */
    double *cm = malloc(sizeof *cm * (size_t)g->nmuscle);
    for (int i = 0; i < g->nmuscle; i++) cm[i] = i == soleus ? 1.2 : 1.0;
    cap_model trained;
    CHECK(cap_model_build(&trained, g, &nets, "trained", f, cm, sigma, &err) == MSK_OK);
    CHECK(fabs(trained.p_net[soleus].f_iso / mar.p_net[soleus].f_iso - 1.2) < 1e-12);
    CHECK(fabs(trained.mass[soleus] / mar.mass[soleus] - 1.2) < 1e-12);
    cap_model_free(&trained);
    free(cm);

    msk_plan plan;
    CHECK(msk_plan_load(&plan, NULL, g, &err) == MSK_OK);
    nlp_options o = {.tol = 1e-8};
    double worst_jac = 0, worst_oracle = 0, worst_geom = 0;
    int nsolve = 0, nsucceeded = 0;
    for (int k = 0; k < cap_ndof; k++) {
        int c = msk_model_coordinate(g, cap_dofs[k].coord);
        CHECK(c >= 0);
        for (int dir = 0; dir < 2; dir++) {
            double sign = dir ? -1.0 : 1.0, net[20], ref[20], peak = 0;
            for (int p = 0; p < 20; p++) {
                double q = plan.range_lo[c] + (plan.range_hi[c] - plan.range_lo[c]) * p / 19.0;
                for (int use_net = 1; use_net >= 0; use_net--) {
                    cap_problem cp;
                    CHECK(cap_problem_setup(&cp, g, &nets, &gen, c, q, sign, use_net, &err) == MSK_OK);
                    CHECK(cp.n > 5);
                    /* derivatives at a few points: the start and random interior ones */
                    if (p % 5 == 0) {
                        nlp P;
                        CHECK(cap_problem_nlp(&cp, &P, &err) == MSK_OK);
                        double *x = malloc(sizeof *x * (size_t)P.nx);
                        uint64_t s = 12345 + (uint64_t)(p * 7 + k * 3 + dir);
                        for (int t = 0; t < 3; t++) {
                            for (int i = 0; i < P.nx; i++) {
                                s = s * 6364136223846793005ULL + 1442695040888963407ULL;
                                double u = (double)(s >> 11) / 9007199254740992.0;
                                x[i] = t == 0 ? P.x0[i] : (i < cp.n ? u : 0.05 + 1.5 * u);
                            }
                            double e = nlp_check_jacobian(&P, x, 1e-5, stderr);
                            if (e > worst_jac) worst_jac = e;
                        }
                        free(x);
                        nlp_free(&P);
                    }
                    double capv;
                    nlp_result r;
                    CHECK(cap_solve(&cp, &o, &capv, &r, &err) == MSK_OK);
                    nsolve++;
                    if (r.status == 0) nsucceeded++;
                    double oracle = cap_oracle(&cp, NULL, NULL);
                    double e = fabs(capv - oracle) / fmax(1.0, fabs(oracle));
                    if (e > worst_oracle) worst_oracle = e;
                    (use_net ? net : ref)[p] = capv;
                    cap_problem_free(&cp);
                }
                peak = fmax(peak, fabs(ref[p]));
            }
            for (int p = 0; p < 20; p++) {
                double e = fabs(net[p] - ref[p]) / peak;
                if (e > worst_geom) worst_geom = e;
            }
        }
    }
    printf("capacity NLP: largest Jacobian error %.2e, %d/%d Ipopt Solve_Succeeded, largest |Ipopt - closed form| "
           "/ max(1, |closed form|) %.2e, largest |network - reference| / peak %.4f\n",
           worst_jac, nsucceeded, nsolve, worst_oracle, worst_geom);
    CHECK(worst_jac < 1e-5);
    CHECK(nsucceeded == nsolve);
    CHECK(worst_oracle < 1e-5);
    CHECK(worst_geom < 0.03);

    msk_plan_free(&plan);
    cap_model_free(&gen);
    cap_model_free(&mar);
    cap_networks_free(&nets);
    free(sigma);
    free(f);
    msk_model_destroy(g);
    return check_report("test_optimizer");
}
