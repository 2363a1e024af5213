/* msk/contact.h - smooth foot-ground contact of the predictive simulations.
 *
 * Spheres fixed on bodies against the ground half-space y <= 0 (outward
 * normal +y), each with Simbody's SmoothSphereHalfSpaceForce (Simbody 3.7
 * SmoothSphereHalfSpaceForce.cpp, OpenSim 4.5.2's force of that name): with
 * the sphere centre c in ground, radius r and indentation d = r - c_y,
 *   p   = c - r e_y + (d/2) e_y          contact point, midway into the dent
 *   v   = velocity of the sphere's body station at p;  vn = -v_y
 *   k   = stiffness^(2/3) / 2
 *   fH  = (4/3) k sqrt(r k) (sqrt(d^2 + cf))^(3/2) (1/2 + tanh(bd d)/2)
 *   fn  = fH (1 + 3/2 c vn) (1/2 + tanh(bv (vn + 2/(3c)))/2)
 *   vslip = sqrt(|v - v_y e_y|^2 + cf),  vr = vslip / vt
 *   ff  = fn (min(vr, 1) (ud + 2 (us - ud)/(1 + vr^2)) + uv vslip)
 *   F   = fn e_y - ff (v - v_y e_y) / vslip   force of the ground on the body,
 * applied at p (predictive-simulation.md section 2). The locations are not
 * scaled with the body: the authors kept them fixed.
 *
 * The skeleton (skeleton.h) evaluates these forces with their derivatives;
 * msk_contact_sphere_force is the same law for plain values (tests, tools). */
#ifndef MSK_CONTACT_H
#define MSK_CONTACT_H

#include "msk/error.h"
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msk_contact_params {
    double stiffness;                /* N/m^2 (Simbody's units for this law) */
    double dissipation;              /* c, s/m                               */
    double static_friction;          /* us                                   */
    double dynamic_friction;         /* ud                                   */
    double viscous_friction;         /* uv, s/m                              */
    double transition_velocity;      /* vt, m/s                              */
    double constant_contact_force;   /* cf (OpenSim default 1e-5)            */
    double hertz_smoothing;          /* bd (default 300)                     */
    double hunt_crossley_smoothing;  /* bv (default 50)                      */
} msk_contact_params;

/* The gaits of the predictive simulations: the sprint's stiffer floor
 * (1.6e6) and the running (marathon) floor (1.0e6); the rest is shared. */
typedef enum msk_contact_gait {
    MSK_CONTACT_NONE = 0,
    MSK_CONTACT_SPRINT,
    MSK_CONTACT_RUNNING
} msk_contact_gait;

/* "none", "sprint", "running" (what the command line takes). */
int msk_contact_gait_parse(const char *name, msk_contact_gait *gait, msk_error *err);
const char *msk_contact_gait_name(msk_contact_gait gait);

/* The parameters of a gait (NONE gives the running ones; it has no spheres). */
void msk_contact_gait_params(msk_contact_gait gait, msk_contact_params *p);

typedef struct msk_contact_sphere {
    char name[32];
    int body;                        /* model body index                     */
    double loc[3];                   /* centre in the body frame (m)         */
    double radius;                   /* m                                    */
    int foot;                        /* 0 right, 1 left (the body's _r / _l) */
} msk_contact_sphere;

typedef struct msk_contact_set {
    int nsphere;
    msk_contact_sphere *spheres;
    msk_contact_params params;       /* the same for every sphere            */
} msk_contact_set;

/* Spheres of a `name body x y z radius` table (contact_spheres.tsv; `#`
 * comment lines first) on model m, with the gait's parameters. Errors name
 * the file, line and field: unknown body, body without an _r / _l side,
 * non-finite or non-positive radius. */
msk_contact_set *msk_contact_read(const msk_model *m, const char *path, msk_contact_gait gait,
                                  msk_error *err);
void msk_contact_destroy(msk_contact_set *c);

/* The force law above for plain values: the sphere centre c in ground and the
 * motion of its body as a twist at the ground origin (w angular velocity,
 * v0 velocity of the body point at the origin, so a station at x moves with
 * v0 + w x x). point: p; force: F on the body. */
void msk_contact_sphere_force(const msk_contact_params *p, double radius, const double c[3],
                              const double w[3], const double v0[3], double point[3],
                              double force[3]);

#ifdef __cplusplus
}
#endif
#endif
