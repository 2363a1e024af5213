/* msk/model.h - the immutable musculoskeletal model (compiled from .osim).
 *
 * Like MuJoCo's mjModel: flat arrays of small structs that refer to each other
 * by index, names as offsets into one character pool, function data in one
 * double pool. Nothing in here changes during evaluation; per-evaluation work
 * lives in msk_data (kinematics.h). A scaled model is again an msk_model.
 *
 * Units are SI and radians throughout. Body 0 is ground. */
#ifndef MSK_MODEL_H
#define MSK_MODEL_H

#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- functions (function.h evaluates them) ------------------------------ */
typedef enum msk_function_type {
    MSK_FN_CONSTANT = 0,   /* fdata: [value]                                */
    MSK_FN_LINEAR,         /* fdata: [slope, intercept]                     */
    MSK_FN_POLYNOMIAL,     /* fdata: n coefficients, highest power first    */
    MSK_FN_SIMMSPLINE      /* fdata: x[n] y[n] b[n] c[n] d[n] (FMM spline) */
} msk_function_type;

typedef struct msk_function {
    msk_function_type type;
    int n;               /* number of coefficients or knots                */
    int adr;             /* offset of the data in msk_model.fdata          */
    double scale;        /* product of MultiplierFunction scales (1: none) */
    int has_multiplier;  /* wrapped in a MultiplierFunction in the file, or
                            by the scaler (the writer then wraps it too)   */
} msk_function;

/* ---- bodies, joints, coordinates --------------------------------------- */
typedef struct msk_body {
    int name;            /* offset in msk_model.names                      */
    double mass;
    double com[3];       /* mass centre in the body frame                  */
    double inertia[6];   /* about the mass centre: Ixx Iyy Izz Ixy Ixz Iyz */
    int parent;          /* parent body, -1 for ground                     */
    int joint;           /* joint whose child this body is, -1 for ground  */
    double scale[3];     /* factors applied since the file was read (1 1 1
                            for a model as read); the writer scales meshes */
} msk_body;

typedef enum msk_joint_type {
    /* Every type is stored as the six axes of a CustomJoint (rotation1..3,
       successive body-fixed rotations, then translation1..3 along F's axes,
       not rotated); the fixed types drive their axes by Linear(1,0) of their
       coordinates in file order and leave the others Constant(0), so that
       X_FM(q) is exactly the transform of their Simbody mobilizer. */
    MSK_JOINT_CUSTOM = 0,
    MSK_JOINT_PIN,       /* stored as axes[0] = z, Linear(1,0) of its coordinate */
    MSK_JOINT_WELD,      /* all axes constant 0 */
    MSK_JOINT_UNIVERSAL, /* Simbody's Universal: axes[0] = x, axes[1] = y (body-
                            fixed X-Y sequence), Linear(1,0) of its first and
                            second coordinate; no translation */
    MSK_JOINT_SLIDER,    /* Simbody's Slider: translation1 = x by its coordinate;
                            no rotation */
    MSK_JOINT_PLANAR,    /* Simbody's Planar, coordinates (rz, tx, ty): rotation1
                            = z by rz, translation1 = x by tx, translation2 = y
                            by ty (p_FM = (tx, ty, 0) in F, not rotated) */
    MSK_JOINT_BALL,      /* Simbody's Ball with OpenSim's Euler angles: body-fixed
                            X-Y-Z, Rx(q0) Ry(q1) Rz(q2); no translation */
    MSK_JOINT_GIMBAL,    /* Simbody's Gimbal: the same transform as Ball */
    MSK_JOINT_FREE       /* Simbody's Free with Euler angles, coordinates (rx, ry,
                            rz, tx, ty, tz): Rx Ry Rz body-fixed, p_FM = (tx, ty,
                            tz) in F, not rotated */
} msk_joint_type;

typedef struct msk_transform_axis {
    double axis[3];      /* normalised                                     */
    int coord;           /* model coordinate index, -1 if none             */
    int fn;              /* index in msk_model.functions                   */
} msk_transform_axis;

typedef struct msk_joint {
    int name;
    msk_joint_type type;
    int parent_body, child_body;
    /* X_PF: parent offset frame in the parent body; X_BM: child offset frame
       in the child body. Rotations row-major, from body-fixed XYZ angles. */
    double parent_pos[3], parent_rot[9], parent_ori[3];
    double child_pos[3], child_rot[9], child_ori[3];
    int coord_adr, ncoord;     /* its coordinates: coords[coord_adr ..]     */
    msk_transform_axis axes[6]; /* rotation1..3 then translation1..3        */
} msk_joint;

typedef struct msk_coordinate {
    int name;
    int joint;
    double range[2];
    double default_value;
    int clamped, locked;
} msk_coordinate;

/* ---- constraints -------------------------------------------------------- */
/* An enforced CoordinateCouplerConstraint with one independent coordinate:
 * q[dependent] = scale * f(q[independent]) (OpenSim's CompoundFunction
 * scale_factor * f(q_i) - q_d = 0). Kinematics sets the dependent value from
 * the independent one; moment arms include the dependent's share (path.h). */
typedef struct msk_coupler {
    int name;
    int dependent;        /* coordinate whose value follows                 */
    int independent;      /* coordinate it follows                          */
    int fn;               /* coupled_coordinates_function                   */
    double scale;         /* scale_factor                                   */
} msk_coupler;

/* ---- muscle paths ------------------------------------------------------- */
typedef enum msk_point_type {
    MSK_POINT_FIXED = 0,  /* PathPoint                                      */
    MSK_POINT_CONDITIONAL,/* ConditionalPathPoint: active in range +- 1e-5  */
    MSK_POINT_MOVING      /* MovingPathPoint: location = f_i(q_i) per axis  */
} msk_point_type;

typedef struct msk_path_point {
    int name;
    msk_point_type type;
    int body;
    double loc[3];        /* fixed and conditional points                   */
    int coord;            /* conditional: its coordinate                    */
    double range[2];      /* conditional: active range (without tolerance)  */
    int move_coord[3];    /* moving: coordinate per axis, -1 = none (f(0))  */
    int move_fn[3];       /* moving: function per axis                      */
} msk_path_point;

typedef enum msk_muscle_type {
    MSK_MUSCLE_THELEN2003 = 0,
    MSK_MUSCLE_MILLARD2012,
    MSK_MUSCLE_DEGROOTE2016
} msk_muscle_type;

/* The geometry of a force with a GeometryPath, muscle or path force. */
typedef struct msk_path {
    int point_adr, npoint;    /* points[point_adr ..], path order            */
    /* Its coordinates (spec 3b): coordinates of the joints on the tree path
       between its points' bodies whose |r| exceeds 1e-4 m (path.h); model
       order. Index into muscle_coords (muscles) or path_force_coords. */
    int coord_adr, ncoord;
    /* Its bodies (spec 3b): every body on that tree path; model order. Index
       into muscle_bodies or path_force_bodies. */
    int body_adr, nbody;
} msk_path;

typedef struct msk_muscle {
    int name;
    msk_muscle_type type;
    double f_iso, l_opt, l_ts, pennation, v_max;
    /* The path as one msk_path (mu->path, for the code shared with path
       forces) and as the muscle's own fields (mu->point_adr, as every stage
       reads them): the same ints, by the union's common initial sequence. */
    union {
        msk_path path;
        struct { int point_adr, npoint, coord_adr, ncoord, body_adr, nbody; };
    };
} msk_muscle;

/* Forces with a GeometryPath that are not muscles the stages model: only
 * their geometry (length, moment arms) is computed; the muscle stages never
 * see them. */
typedef enum msk_path_force_type {
    MSK_PATH_ACTUATOR = 0,   /* PathActuator: force = control * optimal_force */
    MSK_PATH_SPRING,         /* PathSpring: stiffness * (l - resting_length)  */
    MSK_PATH_OTHER           /* any other class (other muscle models, ...):
                                its class name only                         */
} msk_path_force_type;

typedef struct msk_path_force {
    int name;
    int class_name;           /* the element's name in the file (names pool) */
    msk_path_force_type type;
    double optimal_force;     /* PathActuator (OpenSim's default 1)          */
    double resting_length, stiffness, dissipation; /* PathSpring; NaN unset  */
    msk_path path;
} msk_path_force;

/* ---- contact (kept for the dynamics stages) ---------------------------- */
typedef struct msk_contact_geometry {
    int name;
    int body;
    double loc[3], ori[3];
    double radius;        /* spheres; 0 for half-spaces                     */
    int is_half_space;
} msk_contact_geometry;

typedef struct msk_contact_force {
    int name;
    int sphere, half_space;   /* indices in contact_geometry                */
    double stiffness, dissipation;
    double static_friction, dynamic_friction, viscous_friction;
    double transition_velocity;
    double constant_contact_force, hertz_smoothing, hunt_crossley_smoothing;
} msk_contact_force;

typedef struct msk_marker {
    int name;
    int body;
    double loc[3];
} msk_marker;

/* ---- the model ---------------------------------------------------------- */
typedef struct msk_model {
    char *source;          /* path of the .osim it was read from           */
    int model_name;        /* offset in names                              */
    double gravity[3];

    int nbody;             /* including ground (index 0)                   */
    msk_body *bodies;
    int njoint;
    msk_joint *joints;
    int *joint_order;      /* njoint: parents before children              */
    int ncoord;
    msk_coordinate *coords;
    int ncoupler;          /* enforced coordinate couplers                 */
    msk_coupler *couplers;
    int nfunction;
    msk_function *functions;
    int nfdata;
    double *fdata;
    int npoint;
    msk_path_point *points;
    int nmuscle;
    msk_muscle *muscles;
    int nmuscle_coord;     /* 260 for Hamner_modified (see README)         */
    int *muscle_coords;
    int nmuscle_body;
    int *muscle_bodies;
    int npath_force;       /* not muscles: no muscle stage iterates these  */
    msk_path_force *path_forces;
    int npath_force_coord;
    int *path_force_coords;
    int npath_force_body;
    int *path_force_bodies;
    /* body_coord[b * ncoord + k] != 0 when coordinate k moves body b
       relative to ground (its joint is on b's path to ground). */
    unsigned char *body_coord;
    int ngeometry;
    msk_contact_geometry *geometry;
    int ncontact;
    msk_contact_force *contacts;
    int nmarker;
    msk_marker *markers;
    int nnames;            /* bytes in names                               */
    char *names;
} msk_model;

#define MSK_NAME(m, off) ((m)->names + (off))

/* Deep copy; NULL on allocation failure. */
msk_model *msk_model_copy(const msk_model *m);
void msk_model_destroy(msk_model *m);

/* Index by name, or -1. */
int msk_model_body(const msk_model *m, const char *name);
int msk_model_coordinate(const msk_model *m, const char *name);

/* "rad" for a coordinate that drives one of its joint's rotation axes (the
 * knee angle also drives the knee's translations through splines and is
 * still an angle), "m" for one that drives only translation axes, "-" for
 * one that drives no axis of its joint. */
const char *msk_coordinate_unit(const msk_model *m, int k);
int msk_model_muscle(const msk_model *m, const char *name);
int msk_model_joint(const msk_model *m, const char *name);
int msk_model_path_force(const msk_model *m, const char *name);

/* The coupler whose dependent coordinate is k, or -1 (k is free). */
int msk_model_coupler_of(const msk_model *m, int k);

/* Total mass of all bodies (ground has none). */
double msk_model_total_mass(const msk_model *m);

#ifdef __cplusplus
}
#endif
#endif
