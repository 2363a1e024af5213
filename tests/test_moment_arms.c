/* test_moment_arms.c - analytic moment arms equal central differences of
 * l_mt, for all 92 muscles and every model coordinate, at random poses and
 * random scale factors (spec 3: r = -dl/dq). Samples whose conditional points
 * switch within the difference step are skipped. */
#include "msk/kinematics.h"
#include "msk/path.h"
#include "msk/scale.h"
#include "test_util.h"

#define STEP 1e-6
#define TOLERANCE 1e-8  /* m; rounding of the difference is ~1e-10 */

static double length_at(const msk_model *m, msk_data *d, int mu, int k, double dq,
                        unsigned char *active)
{
    double q0 = d->q[k], dummy;
    d->q[k] = q0 + dq;
    msk_kinematics(m, d);
    double l = msk_path_length(m, d, mu, 0, NULL, &dummy);
    const msk_muscle *muscle = &m->muscles[mu];
    memcpy(active, d->point_active + muscle->point_adr, (size_t)muscle->npoint);
    d->q[k] = q0;
    return l;
}

static void random_state(const msk_model *m, test_rng *rng, double *factors, double *q)
{
    for (int b = 0; b < 3 * m->nbody; b++) factors[b] = test_uniform(rng, 0.8, 1.2);
    for (int k = 0; k < m->ncoord; k++) {
        double lo, hi;
        const char *name = MSK_NAME(m, m->coords[k].name);
        if (test_running_range(name, &lo, &hi)) q[k] = test_uniform(rng, lo, hi);
        else q[k] = test_uniform(rng, -0.5, 0.5); /* pelvis and arms */
    }
}

static int check_state(const msk_model *scaled, msk_data *d, double *worst)
{
    int *all = malloc(sizeof *all * (size_t)scaled->ncoord);
    double *arms = malloc(sizeof *arms * (size_t)scaled->ncoord);
    unsigned char plus[64], minus[64], here[64];
    int compared = 0;
    for (int k = 0; k < scaled->ncoord; k++) all[k] = k;
    msk_kinematics(scaled, d);
    for (int mu = 0; mu < scaled->nmuscle; mu++) {
        const msk_muscle *muscle = &scaled->muscles[mu];
        TEST_CHECK(muscle->npoint <= 64, "muscle with more than 64 points");
        if (muscle->npoint > 64) continue;
        msk_kinematics(scaled, d);
        msk_path_length(scaled, d, mu, scaled->ncoord, all, arms);
        memcpy(here, d->point_active + muscle->point_adr, (size_t)muscle->npoint);
        for (int k = 0; k < scaled->ncoord; k++) {
            double lp = length_at(scaled, d, mu, k, STEP, plus);
            double lm = length_at(scaled, d, mu, k, -STEP, minus);
            if (memcmp(plus, here, (size_t)muscle->npoint) || memcmp(minus, here, (size_t)muscle->npoint))
                continue;
            double fd = -(lp - lm) / (2 * STEP);
            double err = fabs(fd - arms[k]);
            if (err > *worst) *worst = err;
            TEST_CHECK(err <= TOLERANCE, "%s w.r.t. %s: analytic %.12g, central difference %.12g",
                       MSK_NAME(scaled, muscle->name), MSK_NAME(scaled, scaled->coords[k].name),
                       arms[k], fd);
            compared++;
        }
    }
    free(all);
    free(arms);
    return compared;
}

int main(void)
{
    msk_model *generic = test_read_generic();
    test_rng rng = {42};
    double *factors = malloc(sizeof *factors * 3 * (size_t)generic->nbody);
    double *q = malloc(sizeof *q * (size_t)generic->ncoord);
    double worst = 0.0;
    long compared = 0;
    for (int sample = 0; sample < 20; sample++) {
        msk_error err;
        random_state(generic, &rng, factors, q);
        msk_model *scaled = msk_scale(generic, factors, 0.0, &err);
        TEST_CHECK(scaled != NULL, "scale: %s", err.message);
        if (!scaled) continue;
        msk_data *d = msk_data_create(scaled);
        memcpy(d->q, q, sizeof *q * (size_t)scaled->ncoord);
        compared += check_state(scaled, d, &worst);
        msk_data_destroy(d);
        msk_model_destroy(scaled);
    }
    printf("compared %ld moment arms (92 muscles x 31 coordinates x 20 states), max |analytic - central difference| = %.3g m\n",
           compared, worst);
    TEST_CHECK(compared > 20 * 92 * 31 * 9 / 10, "too many samples skipped: %ld compared", compared);
    free(factors);
    free(q);
    msk_model_destroy(generic);
    return test_finish("test_moment_arms");
}
