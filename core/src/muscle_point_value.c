/* muscle_point_value.c - one muscle's equations for plain values, with every
 * term for checks by hand. */
#define DN 0
#include "muscle_point.h"
#include "muscle_point_internal.h"

void muscle_point_value(const msk_muscle_point_params *p, const double *in, double *out,
                        msk_muscle_point_terms *terms)
{
    point_terms t;
    dn o[MSK_MUSCLE_POINT_NOUT];
    point_eval(p, in, &t, o);
    for (int i = 0; i < MSK_MUSCLE_POINT_NOUT; i++) out[i] = o[i].v;
    if (!terms) return;
    *terms = (msk_muscle_point_terms){
        t.lambda.v, t.l_opt.v, t.l_ts.v, t.v_max.v, t.f_iso.v,
        t.ltn.v, t.lt.v, t.lm.v, t.lmn.v, t.cos_a.v, t.vt.v, t.vm.v, t.vmn.v,
        t.fl.v, t.fv.v, t.fpas.v, t.fact.v, t.residual.v, t.ft_n.v,
        t.mass.v, t.us.v, t.uf.v, t.A.v, t.M.v, t.S.v, t.W.v, t.h.v, t.edot.v,
    };
}
