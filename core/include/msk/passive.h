/* msk/passive.h - passive joint torques (predictive-simulation.md §5,
 * reference-implementation.md): the exponential joint-limit torques of
 * ../shared/reference/joint_limit_torques.tsv with their damping, the mtp
 * spring-damper of each gait, and plain joint damping.
 *
 *   limit          tau = k1 exp(k2 (q - theta_upper)) + k3 exp(k4 (q - theta_lower))
 *                        - MSK_PASSIVE_DAMPING qdot
 *   spring-damper  tau = -k q - d qdot            (mtp: sprint k 40, d 0.4;
 *                                                   marathon k 25, d 1.9)
 *   damping        tau = -MSK_PASSIVE_DAMPING qdot
 *
 * How a stage combines them is its own choice: the paper's OCP adds the
 * mtp spring-damper to the mtp limit torque (total damping 0.5 / 2.0); the
 * validator's skeleton audit uses the spring-damper instead of it.
 * Every torque function returns tau (N m) and, through the optional (NULL)
 * pointers, its exact derivatives dtau/dq (N m/rad) and dtau/dqdot
 * (N m s/rad). Angles in radians. */
#ifndef MSK_PASSIVE_H
#define MSK_PASSIVE_H

#include "msk/error.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MSK_PASSIVE_DAMPING 0.1           /* N m s/rad, with every limit torque */
#define MSK_PASSIVE_MTP_SPRINT_K 40.0     /* N m/rad                            */
#define MSK_PASSIVE_MTP_SPRINT_D 0.4      /* N m s/rad                          */
#define MSK_PASSIVE_MTP_MARATHON_K 25.0
#define MSK_PASSIVE_MTP_MARATHON_D 1.9

/* One row of the joint-limit table. */
typedef struct msk_passive_limit {
    double k1, k2;          /* upper limit: k1 exp(k2 (q - theta_upper)) (N m, 1/rad) */
    double k3, k4;          /* lower limit: k3 exp(k4 (q - theta_lower))              */
    double theta_lower, theta_upper;  /* rad                                          */
    int line;               /* its line in the table; 0: the coordinate has no row    */
} msk_passive_limit;

/* Reads the table (tab-separated, header `coordinate k1 k2 k3 k4 theta_lower
 * theta_upper`, in that or any order) into limit[k] for every model
 * coordinate k (m->ncoord entries); coordinates without a row get line 0,
 * rows for coordinates m lacks are ignored (another model's). Errors name
 * file and line: a missing column, a second row for a coordinate, a value
 * that is not a finite number (naming the column), theta_lower not below
 * theta_upper. */
int msk_passive_read_limits(const char *path, const msk_model *m, msk_passive_limit *limit,
                            msk_error *err);

/* The limit torque of one coordinate, damping MSK_PASSIVE_DAMPING included. */
double msk_passive_limit_torque(const msk_passive_limit *limit, double q, double qdot, double *dtau_dq,
                                double *dtau_dqdot);

typedef enum msk_gait { MSK_GAIT_SPRINT = 0, MSK_GAIT_MARATHON = 1 } msk_gait;

typedef struct msk_passive_spring {
    double stiffness;       /* k (N m/rad)                                            */
    double damping;         /* d (N m s/rad)                                          */
} msk_passive_spring;

/* The mtp spring-damper of a gait (sprint 40 / 0.4, marathon 25 / 1.9). */
msk_passive_spring msk_passive_mtp_spring(msk_gait gait);

/* 1 for the mtp coordinates (names starting with mtp_angle). */
int msk_passive_is_mtp(const char *coordinate);

/* tau = -k q - d qdot. */
double msk_passive_spring_torque(const msk_passive_spring *s, double q, double qdot, double *dtau_dq,
                                 double *dtau_dqdot);

/* tau = -MSK_PASSIVE_DAMPING qdot (q enters only through dtau_dq = 0). */
double msk_passive_damping_torque(double qdot, double *dtau_dq, double *dtau_dqdot);

#ifdef __cplusplus
}
#endif
#endif
