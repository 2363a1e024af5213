/* muscle_scaling.c - lambda, k_mass and the scaled parameters of one muscle
 * (msk/muscle_scaling.h). */
#include "msk/muscle_scaling.h"


double msk_muscle_k_mass(const msk_model *m, const double *factors, double *dk)
{
    /* as msk_muscle_set's scaling: each mass share first, then the sum */
    double mass0 = msk_model_total_mass(m), sum = 0.0;
    for (int b = 1; b < m->nbody; b++) {
        const double *f = factors + 3 * b;
        double m0 = m->bodies[b].mass / mass0;
        sum += m0 * f[0] * f[1] * f[2];
        if (!dk) continue;
        dk[3 * (b - 1)] = m0 * f[1] * f[2];
        dk[3 * (b - 1) + 1] = m0 * f[0] * f[2];
        dk[3 * (b - 1) + 2] = m0 * f[0] * f[1];
    }
    return sum;
}

double msk_muscle_lambda(const msk_mlp *net, const double *factors, double *dlambda)
{
    int nfactor = net->nin - net->ncoord;
    double x[MSK_MLP_MAX_IN], x1[MSK_MLP_MAX_IN], g[MSK_MLP_MAX_IN];
    for (int k = 0; k < net->nin; k++) {
        x[k] = k < nfactor ? factors[k] : 0.0;
        x1[k] = k < nfactor ? 1.0 : 0.0;
    }
    double l0 = msk_mlp_value(net, x1);
    double l = msk_mlp_gradient(net, x, dlambda ? g : NULL);
    for (int k = 0; dlambda && k < nfactor; k++) dlambda[k] = g[k] / l0;
    return l / l0;
}

void msk_muscle_point_params_of(const msk_model *m, int i, double sigma, double slow_twitch,
                                msk_muscle_point_params *p)
{
    const msk_muscle *mm = &m->muscles[i];
    *p = (msk_muscle_point_params){mm->f_iso, mm->l_opt, mm->l_ts, mm->pennation, sigma, slow_twitch,
                                   mm->f_iso * mm->l_opt / sigma};
}

void msk_muscle_point_scaled(const msk_muscle_point_params *p, double lambda, double k_mass, double c_m,
                             msk_muscle_scaled *s)
{
    /* a resting fibre at its optimal length along the tendon at slack */
    double in[MSK_MUSCLE_POINT_NIN] = {0};
    in[MSK_MP_VOLUME] = c_m;
    in[MSK_MP_LENGTH] = lambda * (p->l_ts + p->l_opt);
    in[MSK_MP_LAMBDA] = lambda;
    in[MSK_MP_KMASS] = k_mass;
    double out[MSK_MUSCLE_POINT_NOUT];
    msk_muscle_point_terms t;
    msk_muscle_point(p, in, out, NULL, &t);
    *s = (msk_muscle_scaled){t.lambda, t.l_opt, t.l_ts, t.v_max, t.f_iso, k_mass * c_m * p->volume, t.mass};
}
