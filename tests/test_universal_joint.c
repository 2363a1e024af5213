/* test_universal_joint.c - UniversalJoint (Rajagopal2016's wrists) is
 * Simbody's Universal mobilizer: X_FM = (Rx(q0) Ry(q1), 0), a body-fixed X-Y
 * sequence, with u = qdot. Checked on a two-body model: the body pose against
 * that transform written out here, the same model with an equivalent
 * CustomJoint, and the analytic moment arms against central differences. */
#include "msk/kinematics.h"
#include "msk/path.h"
#include "test_util.h"

#define STEP 1e-6

/* %s: the joint element (with its closing tag's name) */
static const char DOCUMENT[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<OpenSimDocument Version=\"40000\"><Model name=\"universal\">\n"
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

#define FRAMES                                                                             \
    "<socket_parent_frame>arm_offset</socket_parent_frame>"                               \
    "<socket_child_frame>hand_offset</socket_child_frame>"                                \
    "<coordinates><Coordinate name=\"flex\"/><Coordinate name=\"dev\"/></coordinates>"   \
    "<frames><PhysicalOffsetFrame name=\"arm_offset\"><socket_parent>/bodyset/arm</socket_parent>" \
    "<translation>0.01 -0.24 0.014</translation><orientation>-1.5708 0.2 -1.5708</orientation></PhysicalOffsetFrame>" \
    "<PhysicalOffsetFrame name=\"hand_offset\"><socket_parent>/bodyset/hand</socket_parent>"   \
    "<translation>0.003 0.02 -0.01</translation><orientation>0.3 -0.1 0.25</orientation></PhysicalOffsetFrame></frames>"

static const char UNIVERSAL[] = "<UniversalJoint name=\"wrist\">" FRAMES "</UniversalJoint>";

static const char CUSTOM[] =
    "<CustomJoint name=\"wrist\">" FRAMES
    "<SpatialTransform>"
    "<TransformAxis name=\"rotation1\"><coordinates>flex</coordinates><axis>1 0 0</axis>"
    "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>"
    "<TransformAxis name=\"rotation2\"><coordinates>dev</coordinates><axis>0 1 0</axis>"
    "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>"
    "<TransformAxis name=\"rotation3\"><axis>0 0 1</axis></TransformAxis>"
    "</SpatialTransform></CustomJoint>";

static msk_model *read_with(const char *joint)
{
    char doc[8192];
    msk_error err;
    snprintf(doc, sizeof doc, DOCUMENT, joint);
    msk_model *m = msk_osim_read_memory(doc, strlen(doc), "universal.osim", &err);
    if (!m) {
        fprintf(stderr, "FAIL: %s\n", err.message);
        exit(1);
    }
    return m;
}

static void mat_mul(const double A[9], const double B[9], double C[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

static void rot_x(double a, double R[9])
{
    double c = cos(a), s = sin(a);
    double r[9] = {1, 0, 0, 0, c, -s, 0, s, c};
    memcpy(R, r, sizeof r);
}

static void rot_y(double a, double R[9])
{
    double c = cos(a), s = sin(a);
    double r[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
    memcpy(R, r, sizeof r);
}

/* Hand pose written out: X_G,arm * X_PF * (Rx(q0) Ry(q1), 0) * inverse(X_BM). */
static void expected_hand(const msk_model *m, const msk_data *d, int flex, int dev, double R[9], double p[3])
{
    const msk_joint *jt = &m->joints[msk_model_joint(m, "wrist")];
    const double *Ra = d->body_rot + 9 * jt->parent_body, *pa = d->body_pos + 3 * jt->parent_body;
    double Rx[9], Ry[9], Rfm[9], Rgf[9], Rgm[9];
    rot_x(d->q[flex], Rx);
    rot_y(d->q[dev], Ry);
    mat_mul(Rx, Ry, Rfm);
    mat_mul(Ra, jt->parent_rot, Rgf);
    mat_mul(Rgf, Rfm, Rgm);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            R[3 * i + j] = Rgm[3 * i] * jt->child_rot[3 * j] + Rgm[3 * i + 1] * jt->child_rot[3 * j + 1] +
                           Rgm[3 * i + 2] * jt->child_rot[3 * j + 2];
    for (int i = 0; i < 3; i++) {
        double origin_f = pa[i];
        for (int k = 0; k < 3; k++) origin_f += Ra[3 * i + k] * jt->parent_pos[k];
        p[i] = origin_f;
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

int main(void)
{
    msk_model *u = read_with(UNIVERSAL), *c = read_with(CUSTOM);
    int hand = msk_model_body(u, "hand"), flex = msk_model_coordinate(u, "flex"), dev = msk_model_coordinate(u, "dev");
    TEST_CHECK(u->joints[msk_model_joint(u, "wrist")].type == MSK_JOINT_UNIVERSAL, "wrist is not a UniversalJoint");
    /* elev turns both ends of the flexor together: no moment arm. */
    TEST_CHECK(u->muscles[0].ncoord == 2, "flexor has %d coordinates, expected flex, dev", u->muscles[0].ncoord);
    msk_data *du = msk_data_create(u), *dc = msk_data_create(c);
    test_rng rng = {11};
    double worst_pose = 0, worst_custom = 0, worst_fd = 0;
    int all[3] = {0, 1, 2};
    for (int s = 0; s < 200; s++) {
        for (int k = 0; k < 3; k++) du->q[k] = dc->q[k] = test_uniform(&rng, -1.5, 1.5);
        msk_kinematics(u, du);
        msk_kinematics(c, dc);
        double R[9], p[3], ru[3], rc[3];
        expected_hand(u, du, flex, dev, R, p);
        for (int i = 0; i < 9; i++) worst_pose = fmax(worst_pose, fabs(du->body_rot[9 * hand + i] - R[i]));
        for (int i = 0; i < 3; i++) worst_pose = fmax(worst_pose, fabs(du->body_pos[3 * hand + i] - p[i]));
        double lu = msk_path_length(u, du, 0, 3, all, ru), lc = msk_path_length(c, dc, 0, 3, all, rc);
        worst_custom = fmax(worst_custom, fabs(lu - lc));
        for (int k = 0; k < 3; k++) {
            worst_custom = fmax(worst_custom, fabs(ru[k] - rc[k]));
            double fd = -(length_at(u, du, k, du->q[k] + STEP) - length_at(u, du, k, du->q[k] - STEP)) / (2 * STEP);
            worst_fd = fmax(worst_fd, fabs(fd - ru[k]));
        }
    }
    printf("UniversalJoint: pose vs Rx(q0) Ry(q1) %.3g, vs CustomJoint %.3g m, moment arms vs central differences %.3g m\n",
           worst_pose, worst_custom, worst_fd);
    TEST_CHECK(worst_pose <= 1e-15, "hand pose differs from Rx(q0) Ry(q1) by %.3g", worst_pose);
    TEST_CHECK(worst_custom <= 1e-15, "UniversalJoint and CustomJoint differ by %.3g", worst_custom);
    TEST_CHECK(worst_fd <= 1e-8, "moment arms differ from central differences by %.3g", worst_fd);
    msk_data_destroy(du);
    msk_data_destroy(dc);
    msk_model_destroy(u);
    msk_model_destroy(c);
    return test_finish("test_universal_joint");
}
