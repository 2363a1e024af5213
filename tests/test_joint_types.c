/* test_joint_types.c - UniversalJoint, SliderJoint, PlanarJoint, BallJoint,
 * GimbalJoint and FreeJoint are Simbody's Universal, Slider, Planar, Ball,
 * Gimbal and Free mobilizers as OpenSim 4.x configures them (Euler angles, not quaternions, for Ball and
 * Free). For each, on a two-body model with a muscle crossing the joint:
 * the child body's pose against X_FM(q) written out here from elementary
 * rotations and a translation in F, the same model with the equivalent
 * CustomJoint, and the analytic moment arms against central differences of
 * the length for every coordinate of the model. */
#include "msk/kinematics.h"
#include "msk/path.h"
#include "test_util.h"

#define STEP 1e-6
#define MAX_COORD 7 /* the shoulder's one and the joint's up to six */

/* %s: the joint under test (with its closing tag) */
static const char DOCUMENT[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<OpenSimDocument Version=\"40000\"><Model name=\"joint_types\">\n"
    "<BodySet><objects>\n"
    "<Body name=\"arm\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>\n"
    "<Body name=\"hand\"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>\n"
    "</objects></BodySet>\n"
    "<JointSet><objects>\n"
    "<PinJoint name=\"shoulder\"><socket_parent_frame>ground</socket_parent_frame>"
    "<socket_child_frame>arm</socket_child_frame><coordinates><Coordinate name=\"elev\"/></coordinates></PinJoint>\n"
    "%s\n"
    "</objects></JointSet>\n"
    "<ForceSet><objects>\n"
    "<Thelen2003Muscle name=\"flexor\"><max_isometric_force>100</max_isometric_force>"
    "<optimal_fiber_length>0.1</optimal_fiber_length><tendon_slack_length>0.2</tendon_slack_length>"
    "<pennation_angle_at_optimal>0</pennation_angle_at_optimal><GeometryPath><PathPointSet><objects>"
    "<PathPoint><socket_parent_frame>/bodyset/arm</socket_parent_frame><location>0.02 -0.1 0.03</location></PathPoint>"
    "<PathPoint><socket_parent_frame>/bodyset/hand</socket_parent_frame><location>0.03 -0.05 -0.02</location></PathPoint>"
    "</objects></PathPointSet></GeometryPath></Thelen2003Muscle>\n"
    "</objects></ForceSet>\n"
    "</Model></OpenSimDocument>\n";

/* Offset frames with non-trivial rotations on both sides, so that an error
   in the frame the translation is expressed in shows. */
#define FRAMES                                                                             \
    "<socket_parent_frame>arm_offset</socket_parent_frame>"                               \
    "<socket_child_frame>hand_offset</socket_child_frame>"                                \
    "<frames><PhysicalOffsetFrame name=\"arm_offset\"><socket_parent>/bodyset/arm</socket_parent>" \
    "<translation>0.01 -0.24 0.014</translation><orientation>-1.5708 0.2 -1.5708</orientation></PhysicalOffsetFrame>" \
    "<PhysicalOffsetFrame name=\"hand_offset\"><socket_parent>/bodyset/hand</socket_parent>"   \
    "<translation>0.003 0.02 -0.01</translation><orientation>0.3 -0.1 0.25</orientation></PhysicalOffsetFrame></frames>"

#define COORDS(list) "<coordinates>" list "</coordinates>"
#define COORD(name) "<Coordinate name=\"" name "\"/>"
#define AXIS(which, coord, dir)                                                            \
    "<TransformAxis name=\"" which "\"><coordinates>" coord "</coordinates><axis>" dir "</axis>" \
    "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>"
#define STILL(which, dir) "<TransformAxis name=\"" which "\"><axis>" dir "</axis></TransformAxis>"
#define CUSTOM(coords, axes) \
    "<CustomJoint name=\"wrist\">" FRAMES coords "<SpatialTransform>" axes "</SpatialTransform></CustomJoint>"

#define UNIVERSAL_COORDS COORDS(COORD("flex") COORD("dev"))
#define SLIDER_COORDS COORDS(COORD("tx"))
#define PLANAR_COORDS COORDS(COORD("rz") COORD("tx") COORD("ty"))
#define EULER_COORDS COORDS(COORD("rx") COORD("ry") COORD("rz"))
#define FREE_COORDS COORDS(COORD("rx") COORD("ry") COORD("rz") COORD("tx") COORD("ty") COORD("tz"))

/* ---- X_FM written out from elementary rotations ------------------------- */
static void mat_mul(const double A[9], const double B[9], double C[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

static void rot_x(double a, double R[9])
{
    double c = cos(a), s = sin(a), r[9] = {1, 0, 0, 0, c, -s, 0, s, c};
    memcpy(R, r, sizeof r);
}

static void rot_y(double a, double R[9])
{
    double c = cos(a), s = sin(a), r[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
    memcpy(R, r, sizeof r);
}

static void rot_z(double a, double R[9])
{
    double c = cos(a), s = sin(a), r[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(R, r, sizeof r);
}

/* Body-fixed X-Y-Z: Rx(a) Ry(b) Rz(c). */
static void body_xyz(const double q[3], double R[9])
{
    double Rx[9], Ry[9], Rz[9], Rxy[9];
    rot_x(q[0], Rx);
    rot_y(q[1], Ry);
    rot_z(q[2], Rz);
    mat_mul(Rx, Ry, Rxy);
    mat_mul(Rxy, Rz, R);
}

/* q: the joint's own coordinates in file order; p in F. */
typedef void (*x_fm_fn)(const double *q, double R[9], double p[3]);

static void universal_x_fm(const double *q, double R[9], double p[3])
{
    double Rx[9], Ry[9];
    rot_x(q[0], Rx);
    rot_y(q[1], Ry);
    mat_mul(Rx, Ry, R);
    p[0] = p[1] = p[2] = 0;
}

static void slider_x_fm(const double *q, double R[9], double p[3])
{
    rot_x(0, R);
    p[0] = q[0], p[1] = 0, p[2] = 0;
}

static void planar_x_fm(const double *q, double R[9], double p[3])
{
    rot_z(q[0], R);
    p[0] = q[1], p[1] = q[2], p[2] = 0;
}

static void euler_x_fm(const double *q, double R[9], double p[3])
{
    body_xyz(q, R);
    p[0] = p[1] = p[2] = 0;
}

static void free_x_fm(const double *q, double R[9], double p[3])
{
    body_xyz(q, R);
    p[0] = q[3], p[1] = q[4], p[2] = q[5];
}

typedef struct joint_case {
    const char *type;
    msk_joint_type expected;
    int ncoord;
    const char *joint;   /* the joint element */
    const char *custom;  /* the equivalent CustomJoint */
    x_fm_fn x_fm;
} joint_case;

static const joint_case CASES[] = {
    {"UniversalJoint", MSK_JOINT_UNIVERSAL, 2, "<UniversalJoint name=\"wrist\">" FRAMES UNIVERSAL_COORDS "</UniversalJoint>",
     CUSTOM(UNIVERSAL_COORDS, AXIS("rotation1", "flex", "1 0 0") AXIS("rotation2", "dev", "0 1 0")
                                  STILL("rotation3", "0 0 1")),
     universal_x_fm},
    {"SliderJoint", MSK_JOINT_SLIDER, 1, "<SliderJoint name=\"wrist\">" FRAMES SLIDER_COORDS "</SliderJoint>",
     CUSTOM(SLIDER_COORDS, STILL("rotation1", "1 0 0") STILL("rotation2", "0 1 0") STILL("rotation3", "0 0 1")
                               AXIS("translation1", "tx", "1 0 0")),
     slider_x_fm},
    {"PlanarJoint", MSK_JOINT_PLANAR, 3, "<PlanarJoint name=\"wrist\">" FRAMES PLANAR_COORDS "</PlanarJoint>",
     CUSTOM(PLANAR_COORDS, AXIS("rotation1", "rz", "0 0 1") STILL("rotation2", "1 0 0") STILL("rotation3", "0 1 0")
                               AXIS("translation1", "tx", "1 0 0") AXIS("translation2", "ty", "0 1 0")),
     planar_x_fm},
    {"BallJoint", MSK_JOINT_BALL, 3, "<BallJoint name=\"wrist\">" FRAMES EULER_COORDS "</BallJoint>",
     CUSTOM(EULER_COORDS, AXIS("rotation1", "rx", "1 0 0") AXIS("rotation2", "ry", "0 1 0")
                              AXIS("rotation3", "rz", "0 0 1")),
     euler_x_fm},
    {"GimbalJoint", MSK_JOINT_GIMBAL, 3, "<GimbalJoint name=\"wrist\">" FRAMES EULER_COORDS "</GimbalJoint>",
     CUSTOM(EULER_COORDS, AXIS("rotation1", "rx", "1 0 0") AXIS("rotation2", "ry", "0 1 0")
                              AXIS("rotation3", "rz", "0 0 1")),
     euler_x_fm},
    {"FreeJoint", MSK_JOINT_FREE, 6, "<FreeJoint name=\"wrist\">" FRAMES FREE_COORDS "</FreeJoint>",
     CUSTOM(FREE_COORDS, AXIS("rotation1", "rx", "1 0 0") AXIS("rotation2", "ry", "0 1 0")
                             AXIS("rotation3", "rz", "0 0 1") AXIS("translation1", "tx", "1 0 0")
                                 AXIS("translation2", "ty", "0 1 0") AXIS("translation3", "tz", "0 0 1")),
     free_x_fm},
};

static msk_model *read_with(const char *joint)
{
    static char doc[16384];
    msk_error err;
    snprintf(doc, sizeof doc, DOCUMENT, joint);
    msk_model *m = msk_osim_read_memory(doc, strlen(doc), "joint_types.osim", &err);
    if (!m) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    return m;
}

/* Hand pose written out: X_G,arm * X_PF * X_FM(q) * inverse(X_BM). */
static void expected_hand(const msk_model *m, const msk_data *d, x_fm_fn x_fm, double R[9], double p[3])
{
    const msk_joint *jt = &m->joints[msk_model_joint(m, "wrist")];
    const double *Ra = d->body_rot + 9 * jt->parent_body, *pa = d->body_pos + 3 * jt->parent_body;
    double Rfm[9], pfm[3], Rgf[9], Rgm[9], pgm[3];
    x_fm(d->q + jt->coord_adr, Rfm, pfm);
    mat_mul(Ra, jt->parent_rot, Rgf);
    mat_mul(Rgf, Rfm, Rgm);
    for (int i = 0; i < 3; i++) {
        pgm[i] = pa[i];
        for (int k = 0; k < 3; k++) pgm[i] += Ra[3 * i + k] * jt->parent_pos[k] + Rgf[3 * i + k] * pfm[k];
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            R[3 * i + j] = Rgm[3 * i] * jt->child_rot[3 * j] + Rgm[3 * i + 1] * jt->child_rot[3 * j + 1] +
                           Rgm[3 * i + 2] * jt->child_rot[3 * j + 2];
    for (int i = 0; i < 3; i++) {
        p[i] = pgm[i];
        for (int k = 0; k < 3; k++) p[i] -= R[3 * i + k] * jt->child_pos[k];
    }
}

static double length_at(const msk_model *m, msk_data *d, int k, double q)
{
    double q0 = d->q[k], dummy;
    d->q[k] = q;
    msk_kinematics(m, d);
    double l = msk_path_length(m, d, 0, 0, NULL, &dummy);
    d->q[k] = q0;
    msk_kinematics(m, d);
    return l;
}

typedef struct errors { double pose, custom, fd; } errors;

/* One random pose: angles in +-1.5 rad, translations in +-0.1 m. */
static void random_pose(const msk_model *m, test_rng *rng, msk_data *a, msk_data *b)
{
    const msk_joint *jt = &m->joints[msk_model_joint(m, "wrist")];
    for (int k = 0; k < m->ncoord; k++) {
        int translational = 0;
        for (int i = 3; i < 6; i++) translational |= jt->axes[i].coord == k;
        a->q[k] = b->q[k] = translational ? test_uniform(rng, -0.1, 0.1) : test_uniform(rng, -1.5, 1.5);
    }
}

static errors check_case(const joint_case *jc)
{
    msk_model *m = read_with(jc->joint), *c = read_with(jc->custom);
    int hand = msk_model_body(m, "hand"), wrist = msk_model_joint(m, "wrist");
    TEST_CHECK(m->joints[wrist].type == jc->expected, "%s: wrist has type %d", jc->type, (int)m->joints[wrist].type);
    TEST_CHECK(m->ncoord == 1 + jc->ncoord && m->joints[wrist].ncoord == jc->ncoord, "%s: %d coordinates", jc->type,
               m->ncoord);
    /* elev turns both ends of the flexor together: no moment arm. */
    TEST_CHECK(m->muscles[0].ncoord >= 1 && m->muscles[0].ncoord <= jc->ncoord, "%s: flexor has %d coordinates",
               jc->type, m->muscles[0].ncoord);
    msk_data *dm = msk_data_create(m), *dc = msk_data_create(c);
    test_rng rng = {17};
    errors e = {0, 0, 0};
    int all[MAX_COORD];
    for (int k = 0; k < m->ncoord; k++) all[k] = k;
    for (int s = 0; s < 200; s++) {
        random_pose(m, &rng, dm, dc);
        msk_kinematics(m, dm);
        msk_kinematics(c, dc);
        double R[9], p[3], rm[MAX_COORD], rc[MAX_COORD];
        expected_hand(m, dm, jc->x_fm, R, p);
        for (int i = 0; i < 9; i++) e.pose = fmax(e.pose, fabs(dm->body_rot[9 * hand + i] - R[i]));
        for (int i = 0; i < 3; i++) e.pose = fmax(e.pose, fabs(dm->body_pos[3 * hand + i] - p[i]));
        for (int i = 0; i < 9; i++) e.custom = fmax(e.custom, fabs(dm->body_rot[9 * hand + i] - dc->body_rot[9 * hand + i]));
        for (int i = 0; i < 3; i++) e.custom = fmax(e.custom, fabs(dm->body_pos[3 * hand + i] - dc->body_pos[3 * hand + i]));
        double lm = msk_path_length(m, dm, 0, m->ncoord, all, rm), lc = msk_path_length(c, dc, 0, m->ncoord, all, rc);
        e.custom = fmax(e.custom, fabs(lm - lc));
        for (int k = 0; k < m->ncoord; k++) {
            e.custom = fmax(e.custom, fabs(rm[k] - rc[k]));
            double fd = -(length_at(m, dm, k, dm->q[k] + STEP) - length_at(m, dm, k, dm->q[k] - STEP)) / (2 * STEP);
            e.fd = fmax(e.fd, fabs(fd - rm[k]));
        }
    }
    msk_data_destroy(dm);
    msk_data_destroy(dc);
    msk_model_destroy(m);
    msk_model_destroy(c);
    return e;
}

/* ---- OpenSim's moment arms of Ball and Free rotations ---------------------- */
/* The X-Y-Z angles of R = Rx(a) Ry(b) Rz(c), |b| < pi/2. */
static void angles_of(const double R[9], double q[3])
{
    q[1] = asin(R[2]);
    q[0] = atan2(-R[5], R[8]);
    q[2] = atan2(-R[1], R[0]);
}

/* l_mt with the wrist's rotation turned by eps about F's axis i (M's angular
   velocity e_i in F: OpenSim's speed of coordinate i there). */
static double length_turned(const msk_model *m, msk_data *d, int adr, int i, double eps)
{
    double q0[3] = {d->q[adr], d->q[adr + 1], d->q[adr + 2]}, R[9], E[9], Rn[9], q[3], dummy;
    body_xyz(q0, R);
    double zero[3] = {0, 0, 0};
    zero[i] = eps;
    body_xyz(zero, E); /* one elementary rotation about F's axis i */
    mat_mul(E, R, Rn);
    angles_of(Rn, q);
    for (int k = 0; k < 3; k++) d->q[adr + k] = q[k];
    msk_kinematics(m, d);
    double l = msk_path_length(m, d, 0, 0, NULL, &dummy);
    for (int k = 0; k < 3; k++) d->q[adr + k] = q0[k];
    msk_kinematics(m, d);
    return l;
}

/* msk_path_opensim_moment_arms against central differences along rotations
   about F's axes; away from the Euler singularity (|ry| < 1.2). */
static double opensim_check(const joint_case *jc)
{
    msk_model *m = read_with(jc->joint);
    int adr = m->joints[msk_model_joint(m, "wrist")].coord_adr;
    msk_data *d = msk_data_create(m);
    test_rng rng = {23};
    double worst = 0, differs = 0;
    int coords[3] = {adr, adr + 1, adr + 2};
    for (int s = 0; s < 200; s++) {
        random_pose(m, &rng, d, d);
        if (fabs(d->q[adr + 1]) > 1.2) continue;
        msk_kinematics(m, d);
        double r_q[3], r_u[3];
        msk_path_length(m, d, 0, 3, coords, r_q);
        memcpy(r_u, r_q, sizeof r_u);
        msk_path_opensim_moment_arms(m, d, 0, 3, coords, r_u);
        for (int i = 0; i < 3; i++) {
            double fd = -(length_turned(m, d, adr, i, STEP) - length_turned(m, d, adr, i, -STEP)) / (2 * STEP);
            worst = fmax(worst, fabs(fd - r_u[i]));
            differs = fmax(differs, fabs(r_u[i] - r_q[i]));
        }
    }
    TEST_CHECK(differs > 1e-4, "%s: OpenSim's moment arms equal -dl/dq everywhere (%.3g)", jc->type, differs);
    msk_data_destroy(d);
    msk_model_destroy(m);
    return worst;
}

int main(void)
{
    for (size_t i = 0; i < sizeof CASES / sizeof CASES[0]; i++) {
        const joint_case *jc = &CASES[i];
        errors e = check_case(jc);
        printf("%-12s pose vs X_FM written out %.3g, vs CustomJoint %.3g, moment arms vs central differences %.3g\n",
               jc->type, e.pose, e.custom, e.fd);
        TEST_CHECK(e.pose <= 1e-12, "%s: hand pose differs from X_FM written out by %.3g", jc->type, e.pose);
        TEST_CHECK(e.custom <= 1e-12, "%s: differs from the equivalent CustomJoint by %.3g", jc->type, e.custom);
        TEST_CHECK(e.fd <= 1e-8, "%s: moment arms differ from central differences by %.3g", jc->type, e.fd);
        if (jc->expected == MSK_JOINT_BALL || jc->expected == MSK_JOINT_FREE) {
            double w = opensim_check(jc);
            printf("%-12s OpenSim's moment arms (torque about F's axes) vs central differences of rotations about F's axes %.3g\n",
                   jc->type, w);
            TEST_CHECK(w <= 1e-8, "%s: OpenSim's moment arms differ from rotations about F's axes by %.3g", jc->type, w);
        }
    }
    return test_finish("test_joint_types");
}
