/* passive.c - passive joint torques: the joint-limit table, limit torques,
 * spring-dampers and damping with their derivatives (msk/passive.h). */
#include <math.h>
#include <string.h>

#include "msk/passive.h"
#include "msk/tsv.h"

enum { COL_NAME, COL_K1, COL_K2, COL_K3, COL_K4, COL_LOWER, COL_UPPER, NCOL };
static const char *const column_names[NCOL] = {"coordinate", "k1", "k2", "k3", "k4", "theta_lower",
                                                "theta_upper"};

/* The numbers of table row r into *L. */
static int read_row(const msk_tsv *t, int r, const int *col, msk_passive_limit *L, msk_error *err)
{
    double *field[NCOL] = {NULL, &L->k1, &L->k2, &L->k3, &L->k4, &L->theta_lower, &L->theta_upper};
    for (int c = COL_K1; c < NCOL; c++)
        if (msk_tsv_number(t, r, col[c], field[c], err)) return MSK_FAIL;
    if (!(L->theta_lower < L->theta_upper))
        return msk_error_set(err, "%s:%d: theta_lower %g is not below theta_upper %g", t->name, t->line[r],
                             L->theta_lower, L->theta_upper);
    L->line = t->line[r];
    return MSK_OK;
}

int msk_passive_read_limits(const char *path, const msk_model *m, msk_passive_limit *limit, msk_error *err)
{
    msk_tsv *t = msk_tsv_read(path, err);
    if (!t) return MSK_FAIL;
    memset(limit, 0, sizeof *limit * (size_t)m->ncoord);
    int col[NCOL];
    int status = MSK_OK;
    for (int c = 0; c < NCOL && !status; c++)
        if ((col[c] = msk_tsv_column(t, column_names[c])) < 0)
            status = msk_error_set(err, "%s: header: no column '%s'", path, column_names[c]);
    for (int r = 0; r < t->nrow && !status; r++) {
        const char *name = t->cells[(size_t)r * t->ncol + col[COL_NAME]];
        int k = msk_model_coordinate(m, name);
        if (k < 0) continue; /* another model's coordinate: no limit torque here */
        if (limit[k].line)
            status = msk_error_set(err, "%s:%d: second row for '%s' (first on line %d)", path, t->line[r], name,
                                   limit[k].line);
        else
            status = read_row(t, r, col, &limit[k], err);
    }
    msk_tsv_destroy(t);
    return status;
}

double msk_passive_limit_torque(const msk_passive_limit *L, double q, double qdot, double *dtau_dq,
                                double *dtau_dqdot)
{
    double upper = L->k1 * exp(L->k2 * (q - L->theta_upper));
    double lower = L->k3 * exp(L->k4 * (q - L->theta_lower));
    if (dtau_dq) *dtau_dq = L->k2 * upper + L->k4 * lower;
    if (dtau_dqdot) *dtau_dqdot = -MSK_PASSIVE_DAMPING;
    return upper + lower - MSK_PASSIVE_DAMPING * qdot;
}

msk_passive_spring msk_passive_mtp_spring(msk_gait gait)
{
    if (gait == MSK_GAIT_MARATHON) return (msk_passive_spring){MSK_PASSIVE_MTP_MARATHON_K, MSK_PASSIVE_MTP_MARATHON_D};
    return (msk_passive_spring){MSK_PASSIVE_MTP_SPRINT_K, MSK_PASSIVE_MTP_SPRINT_D};
}

int msk_passive_is_mtp(const char *coordinate)
{
    return strncmp(coordinate, "mtp_angle", 9) == 0;
}

double msk_passive_spring_torque(const msk_passive_spring *s, double q, double qdot, double *dtau_dq,
                                 double *dtau_dqdot)
{
    if (dtau_dq) *dtau_dq = -s->stiffness;
    if (dtau_dqdot) *dtau_dqdot = -s->damping;
    return -s->stiffness * q - s->damping * qdot;
}

double msk_passive_damping_torque(double qdot, double *dtau_dq, double *dtau_dqdot)
{
    if (dtau_dq) *dtau_dq = 0.0;
    if (dtau_dqdot) *dtau_dqdot = -MSK_PASSIVE_DAMPING;
    return -MSK_PASSIVE_DAMPING * qdot;
}
