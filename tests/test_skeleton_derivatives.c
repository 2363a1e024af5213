/* test_skeleton_derivatives - the skeleton's Jacobian (msk/skeleton.h)
 * against central differences of its own values, on random states and
 * shapes: without contact, in contact (sprint floor, indentation up to 2 cm)
 * and near lift-off (running floor, indentation within +-3 mm, where the
 * smoothing acts), under both shape rules; every entry of the 105 x 153
 * Jacobian (central differences with Richardson extrapolation). Also: body origins equal the core kinematics of the ScaleTool-
 * scaled model (msk_scale + msk_kinematics), the body mass is the scaled
 * model's, the height is spec 1.1's at q = 0, and the paper rule on a
 * uniform factor s gives m0 s^3 and I0 s^5. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "msk/contact.h"
#include "msk/kinematics.h"
#include "msk/scale.h"
#include "msk/skeleton.h"
#include "test_util.h"

typedef struct state {
    double *x;        /* q, qdot, qddot (layout.scale entries) */
    double *factors;  /* nbody x 3 */
} state;

static void random_state(const msk_model *m, test_rng *rng, state *s)
{
    int nc = m->ncoord;
    for (int k = 0; k < nc; k++) {
        double lo, hi;
        const char *name = MSK_NAME(m, m->coords[k].name);
        int rot = strcmp(msk_coordinate_unit(m, k), "rad") == 0;
        if (!test_running_range(name, &lo, &hi)) {
            lo = rot ? -0.3 : -0.1;
            hi = rot ? 0.3 : 0.1;
        }
        s->x[k] = test_uniform(rng, lo, hi);
        s->x[nc + k] = rot ? test_uniform(rng, -3, 3) : test_uniform(rng, -1, 1);
        s->x[2 * nc + k] = rot ? test_uniform(rng, -50, 50) : test_uniform(rng, -10, 10);
    }
    int tx = msk_model_coordinate(m, "pelvis_tx");
    if (tx >= 0) s->x[nc + tx] = test_uniform(rng, 0, 8);
    for (int i = 0; i < 3; i++) s->factors[i] = 1.0;
    for (int i = 3; i < 3 * m->nbody; i++) s->factors[i] = test_uniform(rng, 0.8, 1.2);
}

/* pelvis_ty so that the lowest sphere bottom is at y = -pen (spheres do not
 * scale; joint frames are the same under both shape rules). */
static void place_feet(const msk_model *m, const msk_contact_set *c, state *s, double pen)
{
    msk_error err;
    msk_model *scaled = msk_scale(m, s->factors, 0.0, &err);
    msk_data *d = msk_data_create(scaled);
    memcpy(d->q, s->x, sizeof(double) * (size_t)m->ncoord);
    msk_kinematics(scaled, d);
    double low = INFINITY;
    for (int i = 0; i < c->nsphere; i++) {
        double p[3];
        msk_body_point(d, c->spheres[i].body, c->spheres[i].loc, p);
        low = fmin(low, p[1] - c->spheres[i].radius);
    }
    s->x[msk_model_coordinate(m, "pelvis_ty")] += -pen - low;
    msk_data_destroy(d);
    msk_model_destroy(scaled);
}


/* Input i of the flat input vector (q, qdot, qddot, factors of bodies 1..). */
static double *input_slot(const msk_skeleton_layout *L, state *s, int i)
{
    return i < L->scale ? &s->x[i] : &s->factors[3 + i - L->scale];
}

static void eval(const msk_skeleton *sk, msk_skeleton_data *d, const msk_skeleton_layout *L, const state *s,
                 double *out, double *jac)
{
    msk_skeleton_eval(sk, d, s->x + L->q, s->x + L->qdot, s->x + L->qddot, s->factors, out, jac);
}

typedef struct worst {
    double rel;
    int out, in;
    double jac, fd;
    double significant;  /* worst over entries above 1e-3 of their row */
} worst;

/* Central difference of every output along input i: Richardson's
 * (4 D(h/2) - D(h)) / 3, accurate to O(h^4) even through the contact
 * smoothing (tanh(300 d)). */
static void central_difference(const msk_skeleton *sk, msk_skeleton_data *d, const msk_skeleton_layout *L,
                               state *s, int i, double h, double *fp, double *fm, double *col)
{
    double *slot = input_slot(L, s, i), x0 = *slot;
    h *= fmax(1.0, fabs(x0));
    for (int half = 0; half < 2; half++) {
        double step = half ? h / 2 : h;
        *slot = x0 + step;
        eval(sk, d, L, s, fp, NULL);
        *slot = x0 - step;
        eval(sk, d, L, s, fm, NULL);
        for (int o = 0; o < L->noutput; o++) {
            double D = (fp[o] - fm[o]) / (2 * step);
            col[o] = half ? (4 * D - col[o]) / 3 : D;
        }
    }
    *slot = x0;
}

/* Every Jacobian entry against central differences at relative steps 1e-2
 * to 1e-5 (the closest of the four: truncation error wins at large steps,
 * round-off at small ones; a force of 1e-5 N in the air is the difference
 * of much larger terms). Error |J - FD| / max(|J|, |FD|, 1e-6 of
 * the row's largest entry, 1e-6 SI units); also the worst over the
 * significant entries alone (above 1e-3 of their row's largest and 1e-4). */
static void check_state(const msk_skeleton *sk, msk_skeleton_data *d, state *s, worst *w)
{
    static const double steps[4] = {1e-2, 1e-3, 1e-4, 1e-5};
    msk_skeleton_layout L;
    msk_skeleton_get_layout(sk, &L);
    size_t no = (size_t)L.noutput, ni = (size_t)L.ninput;
    double *out = malloc(no * sizeof *out), *jac = malloc(no * ni * sizeof *jac);
    double *fp = malloc(no * sizeof *fp), *fm = malloc(no * sizeof *fm), *col = malloc(no * sizeof *col);
    double *fd = malloc(no * ni * sizeof *fd), *diff = malloc(no * ni * sizeof *diff);
    eval(sk, d, &L, s, out, jac);
    for (size_t k = 0; k < no * ni; k++) diff[k] = INFINITY;
    for (size_t i = 0; i < ni; i++)
        for (int h = 0; h < 4; h++) {
            central_difference(sk, d, &L, s, (int)i, steps[h], fp, fm, col);
            for (size_t o = 0; o < no; o++) {
                double e = fabs(jac[o * ni + i] - col[o]);
                if (e < diff[o * ni + i]) {
                    diff[o * ni + i] = e;
                    fd[o * ni + i] = col[o];
                }
            }
        }
    for (size_t o = 0; o < no; o++) {
        if (!isfinite(out[o])) continue; /* height of a model without it */
        double rowmax = 0;
        for (size_t i = 0; i < ni; i++) rowmax = fmax(rowmax, fabs(fd[o * ni + i]));
        double floor = fmax(1e-6 * rowmax, 1e-6);
        for (size_t i = 0; i < ni; i++) {
            double J = jac[o * ni + i], F = fd[o * ni + i], big = fmax(fabs(J), fabs(F));
            double rel = diff[o * ni + i] / fmax(big, floor);
            if (rel > w->rel) *w = (worst){rel, (int)o, (int)i, J, F, w->significant};
            if (big > 1e-3 * rowmax && big > 1e-4) w->significant = fmax(w->significant, diff[o * ni + i] / big);
        }
    }
    free(out); free(jac); free(fp); free(fm); free(col); free(fd); free(diff);
}

static void report(const msk_skeleton *sk, const char *what, const worst *w, double tolerance)
{
    char on[128], in[128];
    msk_skeleton_output_name(sk, w->out, on, sizeof on);
    msk_skeleton_input_name(sk, w->in, in, sizeof in);
    printf("%s: worst relative error %.2e (d %s / d %s: %.10g vs central difference %.10g); over the "
           "significant entries %.2e\n", what, w->rel, on, in, w->jac, w->fd, w->significant);
    CHECK(w->rel <= tolerance);
    CHECK(w->significant <= 1e-6);
}

static void derivative_case(const msk_model *m, const msk_contact_set *c, msk_shape_rule rule, double pen_lo,
                            double pen_hi, int nstate, uint64_t seed, const char *what)
{
    msk_error err;
    msk_skeleton *sk = msk_skeleton_create(m, rule, c, &err);
    msk_skeleton_data *d = msk_skeleton_data_create(sk);
    msk_skeleton_layout L;
    msk_skeleton_get_layout(sk, &L);
    state s = {malloc(sizeof(double) * (size_t)L.scale), malloc(sizeof(double) * 3 * (size_t)m->nbody)};
    test_rng rng = {seed};
    worst w = {0};
    for (int n = 0; n < nstate; n++) {
        random_state(m, &rng, &s);
        if (c) place_feet(m, c, &s, test_uniform(&rng, pen_lo, pen_hi));
        check_state(sk, d, &s, &w);
    }
    report(sk, what, &w, 1e-4);
    free(s.x);
    free(s.factors);
    msk_skeleton_data_destroy(d);
    msk_skeleton_destroy(sk);
}

/* Origins and body mass against the ScaleTool-scaled model's kinematics;
 * height against spec 1.1 at q = 0. */
static void kinematics_case(const msk_model *m)
{
    msk_error err;
    msk_skeleton *sk = msk_skeleton_create(m, MSK_SHAPE_SCALETOOL, NULL, &err);
    msk_skeleton_data *d = msk_skeleton_data_create(sk);
    msk_skeleton_layout L;
    msk_skeleton_get_layout(sk, &L);
    state s = {malloc(sizeof(double) * (size_t)L.scale), malloc(sizeof(double) * 3 * (size_t)m->nbody)};
    double *out = malloc(sizeof(double) * (size_t)L.noutput);
    test_rng rng = {7};
    double worst_origin = 0, worst_mass = 0, worst_height = 0;
    for (int n = 0; n < 20; n++) {
        random_state(m, &rng, &s);
        eval(sk, d, &L, &s, out, NULL);
        msk_model *scaled = msk_scale(m, s.factors, 0.0, &err);
        msk_data *kd = msk_data_create(scaled);
        memcpy(kd->q, s.x, sizeof(double) * (size_t)m->ncoord);
        msk_kinematics(scaled, kd);
        for (int b = 1; b < m->nbody; b++)
            for (int e = 0; e < 3; e++)
                worst_origin = fmax(worst_origin, fabs(out[L.origin + 3 * (b - 1) + e] - kd->body_pos[3 * b + e]));
        worst_mass = fmax(worst_mass, fabs(out[L.body_mass] - msk_model_total_mass(scaled)));
        for (int k = 0; k < m->ncoord; k++) kd->q[k] = 0.0;
        msk_kinematics(scaled, kd);
        int top = msk_model_body(m, "humerus_r"), bottom = msk_model_body(m, "toes_r");
        double h = 1.30 * (kd->body_pos[3 * top + 1] - kd->body_pos[3 * bottom + 1]);
        worst_height = fmax(worst_height, fabs(out[L.height] - h));
        msk_data_destroy(kd);
        msk_model_destroy(scaled);
    }
    printf("against msk_scale + msk_kinematics (20 states): origins %.2e m, body mass %.2e kg, height %.2e m\n",
           worst_origin, worst_mass, worst_height);
    CHECK(worst_origin <= 1e-12);
    CHECK(worst_mass <= 1e-12);
    CHECK(worst_height <= 1e-12);
    /* generic height (spec 1.1: 1.8053106 m) */
    for (int i = 3; i < 3 * m->nbody; i++) s.factors[i] = 1.0;
    eval(sk, d, &L, &s, out, NULL);
    printf("generic height %.7f m, body mass %.4f kg\n", out[L.height], out[L.body_mass]);
    CHECK(fabs(out[L.height] - 1.8053106) < 5e-8);
    CHECK(fabs(out[L.body_mass] - 75.1646) < 1e-9);
    free(out);
    free(s.x);
    free(s.factors);
    msk_skeleton_data_destroy(d);
    msk_skeleton_destroy(sk);
}

static void uniform_paper_case(const msk_model *m)
{
    double s[3] = {1.1, 1.1, 1.1}, mass, com[3], I[6];
    double worst = 0;
    for (int b = 1; b < m->nbody; b++) {
        const msk_body *b0 = &m->bodies[b];
        msk_shape_body(m, MSK_SHAPE_PAPER, b, s, &mass, com, I);
        worst = fmax(worst, fabs(mass - b0->mass * pow(1.1, 3)) / b0->mass);
        for (int i = 0; i < 3; i++)
            if (b0->inertia[i] > 0) worst = fmax(worst, fabs(I[i] - b0->inertia[i] * pow(1.1, 5)) / b0->inertia[i]);
    }
    printf("paper rule at uniform 1.1: worst relative deviation from m0 s^3, I0 s^5: %.2e\n", worst);
    CHECK(worst < 1e-14);
}

int main(void)
{
    msk_model *m = test_read_generic();
    char path[4096];
    msk_error err;
    test_shared_path(path, sizeof path, "reference/contact_spheres.tsv");
    msk_contact_set *sprint = msk_contact_read(m, path, MSK_CONTACT_SPRINT, &err);
    msk_contact_set *running = msk_contact_read(m, path, MSK_CONTACT_RUNNING, &err);
    if (!sprint || !running) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        return 1;
    }
    kinematics_case(m);
    uniform_paper_case(m);
    derivative_case(m, NULL, MSK_SHAPE_SCALETOOL, 0, 0, 3, 11, "no contact, ScaleTool");
    derivative_case(m, NULL, MSK_SHAPE_PAPER, 0, 0, 3, 12, "no contact, paper");
    derivative_case(m, sprint, MSK_SHAPE_PAPER, 0.0, 0.02, 4, 13, "sprint contact (0-2 cm), paper");
    derivative_case(m, sprint, MSK_SHAPE_SCALETOOL, 0.0, 0.02, 3, 14, "sprint contact (0-2 cm), ScaleTool");
    derivative_case(m, running, MSK_SHAPE_PAPER, -0.003, 0.003, 4, 15, "near lift-off (+-3 mm), running, paper");
    msk_contact_destroy(sprint);
    msk_contact_destroy(running);
    msk_model_destroy(m);
    return check_report("test_skeleton_derivatives");
}
