/* muscle_point.h - one muscle of the predictive simulations at one
 * collocation point, written once (private; predictive-simulation.md 3.2-3.3
 * and 4, the authors' muscleModels.py and metabolicEnergyModels.py).
 *
 * Included by muscle_point_value.c (DN = 0), muscle_point_tangent.c
 * (DN = MSK_MUSCLE_POINT_NIN: the derivatives along the eight local inputs
 * a, fT, dfT/dt, c_m, l_mt, v_mt, lambda, k_mass at once) and
 * muscle_point_vector.c (DN = 0 with dual.h's DN_VECTOR_MATH: many muscles'
 * values in one vectorised loop). Straight-line code (no data-dependent
 * branches, no calls but dual.h's), so that loop vectorises. */
#include <math.h>

#include "dual.h"
#include "msk/muscle.h"
#include "msk/muscles.h"

#define PI 3.14159265358979323846

/* Active force-length: three Gaussians b1 exp(-(l - b2)^2 / (2 (b3 + b4 l)^2)). */
static void active_force_length(const dn *lmn, dn *fl)
{
    static const double b[3][4] = {
        {0.814483478343008, 1.05503342897057, 0.162384573599574, 0.0633034484654646},
        {0.433004984392647, 0.716775413397760, -0.0299471169706956, 0.200356847296188},
        {0.1, 1.0, 0.35355339059327373, 0.0}, /* 0.5 sqrt(0.5) */
    };
    dn_const(fl, 0.0);
    for (int i = 0; i < 3; i++) {
        dn num, den, t;
        dn_add_const(&num, lmn, -b[i][1]);
        dn_mul(&num, &num, &num);
        dn_scale(&den, lmn, b[i][3]);
        dn_add_const(&den, &den, b[i][2]);
        dn_mul(&den, &den, &den);
        dn_div(&t, &num, &den);
        dn_scale(&t, &t, -0.5);
        dn_exp(&t, &t);
        dn_axpy(fl, b[i][0], &t);
    }
}

/* Force-velocity as the authors write it (De Groote 2016's constants). */
static void force_velocity(const dn *vmn, dn *fv)
{
    dn z;
    dn_scale(&z, vmn, -8.14915604347525);
    dn_add_const(&z, &z, -0.374121508647863);
    dn_asinh(fv, &z);
    dn_scale(fv, fv, -0.318323436899127);
    dn_add_const(fv, fv, 0.885644059915004);
}

/* Passive force-length (e0 = 0.6, kPE = 4; the authors' normalisation). */
static void passive_force_length(const dn *lmn, dn *fp)
{
    dn t;
    dn_add_const(&t, lmn, -1.0);
    dn_scale(&t, &t, 4.0 / 0.6);
    dn_exp(&t, &t);
    dn_add_const(&t, &t, -1.0 + 0.995172050006169);
    dn_scale(fp, &t, 1.0 / 53.5981500331442);
}

/* 0.5 + 0.5 tanh(k x) */
static void smooth_step(const dn *x, double k, dn *o)
{
    dn t;
    dn_scale(&t, x, k);
    dn_tanh(&t, &t);
    dn_scale(&t, &t, 0.5);
    dn_add_const(o, &t, 0.5);
}

typedef struct point_terms {
    dn lambda, l_opt, l_ts, v_max, f_iso;     /* scaled parameters          */
    dn ltn, lt, lm, lmn, cos_a, vt, vm, vmn;  /* tendon and fibre           */
    dn fl, fv, fpas, fact, residual;          /* curves, equilibrium        */
    dn ft_n;                                  /* tendon force (N)           */
    dn mass, us, uf, A, M, S, W, h, edot;     /* metabolic terms            */
} point_terms;

/* Spec 3.2-3.3: the scaled parameters, the tendon and fibre, the
 * equilibrium residual (fact + fpas) cos_a - fT. */
static void muscle_dynamics(const msk_muscle_point_params *p, const dn in[MSK_MUSCLE_POINT_NIN], point_terms *t)
{
    const dn *ft = &in[MSK_MP_TENDON_FORCE], *dft = &in[MSK_MP_TENDON_FORCE_RATE];
    const dn *lmt = &in[MSK_MP_LENGTH], *vmt = &in[MSK_MP_VELOCITY];
    dn u, w;
    t->lambda = in[MSK_MP_LAMBDA];
    dn_scale(&t->l_opt, &t->lambda, p->l_opt);
    dn_scale(&t->l_ts, &t->lambda, p->l_ts);
    dn_scale(&t->v_max, &t->l_opt, 10.0);
    /* F_iso' = F_iso k_mass c_m / lambda */
    dn_mul(&u, &in[MSK_MP_KMASS], &in[MSK_MP_VOLUME]);
    dn_div(&u, &u, &t->lambda);
    dn_scale(&t->f_iso, &u, p->f_iso);

    dn_add_const(&u, ft, 0.25);
    dn_scale(&u, &u, 5.0);
    dn_log(&u, &u);
    dn_scale(&u, &u, 1.0 / 35.0);
    dn_add_const(&t->ltn, &u, 0.995);
    dn_mul(&t->lt, &t->l_ts, &t->ltn);
    dn_scale(&w, &t->l_opt, DN_SIN(p->alpha0));
    dn_sub(&u, lmt, &t->lt);
    dn lm2;
    dn_mul(&lm2, &u, &u);
    dn_fma(&lm2, &w, &w);
    dn_sqrt(&t->lm, &lm2);
    dn_div(&t->lmn, &t->lm, &t->l_opt);
    dn_div(&t->cos_a, &u, &t->lm);
    /* vT = l_ts' dfT / (0.2 * 35 exp(35 (lTn - 0.995))) */
    dn_add_const(&u, &t->ltn, -0.995);
    dn_scale(&u, &u, 35.0);
    dn_exp(&u, &u);
    dn_scale(&u, &u, 0.2 * 35.0);
    dn_mul(&w, &t->l_ts, dft);
    dn_div(&t->vt, &w, &u);
    dn_sub(&u, vmt, &t->vt);
    dn_mul(&t->vm, &u, &t->cos_a);
    dn_div(&t->vmn, &t->vm, &t->v_max);

    active_force_length(&t->lmn, &t->fl);
    force_velocity(&t->vmn, &t->fv);
    passive_force_length(&t->lmn, &t->fpas);
    dn_mul(&u, &in[MSK_MP_ACTIVATION], &t->fl);
    dn_mul(&t->fact, &u, &t->fv);
    dn_axpy(&t->fact, 0.01, &t->vmn);               /* fibre damping         */
    dn_add(&u, &t->fact, &t->fpas);
    dn_mul(&u, &u, &t->cos_a);
    dn_sub(&t->residual, &u, ft);
    dn_mul(&t->ft_n, ft, &t->f_iso);
}

/* Spec 4: the smoothed Bhargava 2004 rate (W), activation as excitation,
 * smoothing k = 10: activation, maintenance, shortening heat, positive work,
 * no net negative heat, a smooth 1 W/kg floor. */
static void metabolic_rate(const msk_muscle_point_params *p, const dn in[MSK_MUSCLE_POINT_NIN], point_terms *t)
{
    const double k = 10.0, r = p->slow_twitch;
    const dn *a = &in[MSK_MP_ACTIVATION];
    dn u, v, f_act, f_pas, f_tot, f_i, pos, neg, al, e0;
    /* m = 1059.7 V', V' = k_mass c_m V0 */
    dn_mul(&u, &in[MSK_MP_KMASS], &in[MSK_MP_VOLUME]);
    dn_scale(&t->mass, &u, MSK_MUSCLE_DENSITY * p->volume);
    dn_scale(&u, a, PI / 2);
    dn_sin(&v, &u);
    dn_scale(&t->us, &v, r);
    dn_cos(&v, &u);
    dn_neg(&v, &v);
    dn_add_const(&v, &v, 1.0);
    dn_scale(&t->uf, &v, 1.0 - r);
    dn_scale(&u, &t->us, 40.0);
    dn_axpy(&u, 133.0, &t->uf);
    dn_mul(&t->A, &t->mass, &u);
    dn_scale(&u, &t->us, 74.0);
    dn_axpy(&u, 111.0, &t->uf);
    dn_mul(&u, &u, &t->lmn);
    dn_mul(&t->M, &t->mass, &u);
    dn_mul(&f_act, &t->fact, &t->f_iso);
    dn_mul(&f_pas, &t->fpas, &t->f_iso);
    dn_add(&f_tot, &f_act, &f_pas);
    smooth_step(&t->vm, k, &pos);                  /* lengthening            */
    dn_neg(&neg, &pos);
    dn_add_const(&neg, &neg, 1.0);                 /* 1 - p: shortening      */
    dn_mul(&f_i, a, &t->f_iso);
    dn_mul(&f_i, &f_i, &t->fl);
    dn_scale(&u, &f_i, 0.16);
    dn_axpy(&u, 0.18, &f_tot);
    dn_mul(&al, &u, &neg);
    dn_mul(&u, &f_tot, &pos);
    dn_axpy(&al, 0.157, &u);
    dn_mul(&t->S, &al, &t->vm);
    dn_neg(&t->S, &t->S);
    dn_mul(&u, &f_act, &t->vm);
    dn_mul(&u, &u, &neg);
    dn_neg(&t->W, &u);
    dn_add(&e0, &t->A, &t->M);
    dn_add(&e0, &e0, &t->S);
    dn_add(&e0, &e0, &t->W);
    dn_neg(&u, &e0);
    smooth_step(&u, k, &v);
    dn_mul(&u, &e0, &v);
    dn_sub(&t->S, &t->S, &u);                      /* no net negative heat   */
    dn_add(&u, &t->A, &t->M);
    dn_add(&u, &u, &t->S);
    dn_div(&t->h, &u, &t->mass);
    dn_neg(&u, &t->h);
    dn_add_const(&u, &u, 1.0);                     /* 1 - h                  */
    smooth_step(&u, k, &v);
    dn_fma(&t->h, &u, &v);                         /* smooth 1 W/kg floor    */
    dn_mul(&t->edot, &t->h, &t->mass);
    dn_add(&t->edot, &t->edot, &t->W);
}

static void point_outputs(const point_terms *t, dn out[MSK_MUSCLE_POINT_NOUT])
{
    out[MSK_MP_FIBER_LENGTH] = t->lm;
    out[MSK_MP_FIBER_VELOCITY] = t->vm;
    out[MSK_MP_FORCE] = t->ft_n;
    out[MSK_MP_RESIDUAL] = t->residual;
    out[MSK_MP_METABOLIC_RATE] = t->edot;
}

/* Seeds the inputs: lane i of a tangent pass is input i. */
static void point_inputs(const double *in, dn x[MSK_MUSCLE_POINT_NIN])
{
    for (int i = 0; i < MSK_MUSCLE_POINT_NIN; i++) {
        dn_const(&x[i], in[i]);
#if DN > 0
        x[i].t[i] = 1.0;
#endif
    }
}

static void point_eval(const msk_muscle_point_params *p, const double *in, point_terms *t,
                       dn out[MSK_MUSCLE_POINT_NOUT])
{
    dn x[MSK_MUSCLE_POINT_NIN];
    point_inputs(in, x);
    muscle_dynamics(p, x, t);
    metabolic_rate(p, x, t);
    point_outputs(t, out);
}
