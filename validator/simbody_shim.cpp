/* simbody_shim.cpp - the model as a Simbody 3.7 multibody system (see
 * simbody_shim.h for the mapping).
 *
 * A thin extern "C" layer: the joint functions are evaluated by the core
 * (msk_function_eval2), everything else is Simbody. Every entry point catches
 * all exceptions and turns them into an msk_error; none escapes to C.
 *
 * Build notes: Debian's Simbody 3.7 was built without NDEBUG, so this file is
 * compiled with -UNDEBUG (the inline header code must agree with the library);
 * the headers need C++14/17 (not C++20). */
#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "msk/function.h"
#include "simbody_shim.h"

using SimTK::Array_;
using SimTK::Force;
using SimTK::MobilizedBody;
using SimTK::MobilizedBodyIndex;
using SimTK::Real;
using SimTK::Rotation;
using SimTK::Stage;
using SimTK::State;
using SimTK::Transform;
using SimTK::UnitVec3;
using SimTK::Vec3;
using SimTK::Vector;

struct msk_simbody {
    msk_model *m = nullptr;             /* own copy: the functions refer to it */
    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter;
    SimTK::GeneralForceSubsystem forces;
    std::vector<MobilizedBodyIndex> mobod; /* per model body (0: Ground)      */
    std::vector<int> qindex, uindex;    /* per model coordinate, -1: welded   */
    std::vector<double> tau;            /* per model coordinate, applied      */
    std::vector<double> inertia;        /* per body: central inertia used     */
    std::vector<int> adjusted;          /* per body: inertia made physical    */
    Force::Gravity gravity;             /* the system's gravity element       */
    int nmobility = 0;
    State state;

    msk_simbody() : matter(system), forces(system) {}
    ~msk_simbody() { msk_model_destroy(m); }
};

namespace {

/* ---- errors -------------------------------------------------------------- */
/* One line: Simbody's messages span several. */
int fail(msk_error *err, const char *where, const char *what)
{
    std::string msg(what ? what : "unknown error");
    for (char &c : msg)
        if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    std::string one;
    for (char c : msg)
        if (!(c == ' ' && !one.empty() && one.back() == ' ')) one += c;
    while (!one.empty() && one.back() == ' ') one.pop_back();
    return msk_error_set(err, "simbody %s: %s", where, one.c_str());
}

/* ---- joint functions ----------------------------------------------------- */
/* One transform axis function of one mobilizer argument. A transform axis
 * without a coordinate is the constant f(0) (as in the core); it still takes
 * one argument (mobility 0 of its mobilizer, ignored) so that Simbody's
 * FunctionBased H matrix, which evaluates only functions with arguments,
 * sees its value. */
class AxisFunction : public SimTK::Function {
public:
    AxisFunction(const msk_model *m, int fn, bool has_coord)
        : m_(m), f_(&m->functions[fn]), has_coord_(has_coord),
          constant_(msk_function_eval2(m, &m->functions[fn], 0.0, nullptr, nullptr)) {}

    Real calcValue(const Vector &x) const override
    {
        if (!has_coord_) return constant_;
        return msk_function_eval2(m_, f_, x[0], nullptr, nullptr);
    }

    using SimTK::Function::calcDerivative;
    Real calcDerivative(const Array_<int> &components, const Vector &x) const override
    {
        int order = (int)components.size();
        if (order == 0) return calcValue(x);
        if (!has_coord_ || order > 2) return 0.0; /* order > 2: never asked */
        double d1, d2;
        msk_function_eval2(m_, f_, x[0], &d1, &d2);
        return order == 1 ? d1 : d2;
    }

    int getArgumentSize() const override { return 1; }
    int getMaxDerivativeOrder() const override { return 2; }
    SimTK::Function *clone() const override { return new AxisFunction(*this); }

private:
    const msk_model *m_;
    const msk_function *f_;
    bool has_coord_;
    double constant_;
};

/* ---- generalised forces ---------------------------------------------------- */
class CoordinateForces : public Force::Custom::Implementation {
public:
    explicit CoordinateForces(const msk_simbody *s) : s_(s) {}
    void calcForce(const State &, SimTK::Vector_<SimTK::SpatialVec> &,
                   SimTK::Vector_<Vec3> &, Vector &mobility_forces) const override
    {
        for (size_t k = 0; k < s_->uindex.size(); k++)
            if (s_->uindex[k] >= 0) mobility_forces[s_->uindex[k]] += s_->tau[k];
    }
    Real calcPotentialEnergy(const State &) const override { return 0.0; }

private:
    const msk_simbody *s_;
};

/* ---- frames -------------------------------------------------------------- */
Transform frame(const double R[9], const double p[3])
{
    SimTK::Mat33 M(R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8]);
    return Transform(Rotation(M, true), Vec3(p[0], p[1], p[2]));
}

Vec3 vec(const double a[3]) { return Vec3(a[0], a[1], a[2]); }

/* X_FM of a joint at q (q == NULL: all coordinates 0), composed as Simbody's
 * FunctionBased mobilizer composes it. */
Transform joint_transform(const msk_model *m, const msk_joint *jt, const double *q)
{
    double v[6];
    for (int i = 0; i < 6; i++) {
        const msk_transform_axis *ax = &jt->axes[i];
        double x = ax->coord >= 0 && q ? q[ax->coord] : 0.0;
        v[i] = msk_function_eval2(m, &m->functions[ax->fn], x, nullptr, nullptr);
    }
    Rotation R = Rotation(v[0], UnitVec3(vec(jt->axes[0].axis))) *
                 Rotation(v[1], UnitVec3(vec(jt->axes[1].axis))) *
                 Rotation(v[2], UnitVec3(vec(jt->axes[2].axis)));
    Vec3 p = v[3] * vec(jt->axes[3].axis) + v[4] * vec(jt->axes[4].axis) +
             v[5] * vec(jt->axes[5].axis);
    return Transform(R, p);
}

/* Eigen-decomposition of a symmetric 3x3 matrix, A = V diag(w) V^T (cyclic
 * Jacobi; row-major, V's columns are the eigenvectors). */
void symmetric_eigen3(const double A[9], double w[3], double V[9])
{
    double a[3][3], v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[i][j] = A[3 * i + j];
    static const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (int sweep = 0; sweep < 50; sweep++) {
        double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off <= 1e-36 * diag || off == 0.0) break;
        for (const auto &pq : pairs) {
            int p = pq[0], q = pq[1];
            if (a[p][q] == 0.0) continue;
            double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            double t = (theta >= 0.0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
            double c = 1.0 / std::sqrt(t * t + 1.0), sn = t * c;
            for (int k = 0; k < 3; k++) {
                double akp = a[k][p], akq = a[k][q];
                a[k][p] = c * akp - sn * akq;
                a[k][q] = sn * akp + c * akq;
            }
            for (int k = 0; k < 3; k++) {
                double apk = a[p][k], aqk = a[q][k];
                a[p][k] = c * apk - sn * aqk;
                a[q][k] = sn * apk + c * aqk;
            }
            for (int k = 0; k < 3; k++) {
                double vkp = v[k][p], vkq = v[k][q];
                v[k][p] = c * vkp - sn * vkq;
                v[k][q] = sn * vkp + c * vkq;
            }
        }
    }
    for (int i = 0; i < 3; i++) {
        w[i] = a[i][i];
        for (int j = 0; j < 3; j++) V[3 * i + j] = v[i][j];
    }
}

/* The central inertia Simbody gets (Ixx Iyy Izz Ixy Ixz Iyz). Debian's
 * Simbody keeps its checks, in the library as well, and refuses an inertia
 * whose principal moments violate the triangle inequality, which OpenSim's
 * Release builds (checks compiled out) accept: Hamner's toes have 0.0001
 * 0.0002 0.001. Such an inertia is replaced by the nearest physical one in the
 * Frobenius norm: same principal axes, the largest moment lowered and the two
 * others raised by a third of the excess each, so that largest = sum of the
 * others (the projection onto that plane of the principal moments). Returns 1
 * when adjusted. Negative moments are left to Simbody's check. */
int physical_inertia(const double in[6], double out[6])
{
    for (int e = 0; e < 6; e++) out[e] = in[e];
    double A[9] = {in[0], in[3], in[4], in[3], in[1], in[5], in[4], in[5], in[2]};
    double w[3], V[9];
    symmetric_eigen3(A, w, V);
    int big = 0;
    for (int i = 1; i < 3; i++)
        if (w[i] > w[big]) big = i;
    double excess = w[big] - (w[0] + w[1] + w[2] - w[big]);
    double tol = 1e-12 * (std::fabs(w[0]) + std::fabs(w[1]) + std::fabs(w[2]));
    if (!(excess > tol) || w[0] < 0.0 || w[1] < 0.0 || w[2] < 0.0) return 0;
    for (int i = 0; i < 3; i++) w[i] += i == big ? -excess / 3.0 : excess / 3.0;
    double B[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            B[3 * i + j] = V[3 * i] * w[0] * V[3 * j] + V[3 * i + 1] * w[1] * V[3 * j + 1] +
                           V[3 * i + 2] * w[2] * V[3 * j + 2];
    out[0] = B[0];
    out[1] = B[4];
    out[2] = B[8];
    out[3] = 0.5 * (B[1] + B[3]);
    out[4] = 0.5 * (B[2] + B[6]);
    out[5] = 0.5 * (B[5] + B[7]);
    return 1;
}

/* A body with the given central inertia (Ixx Iyy Izz Ixy Ixz Iyz). */
SimTK::Body::Rigid rigid_body(const msk_body *b, const double *I)
{
    Vec3 com = vec(b->com);
    SimTK::Inertia central(Vec3(I[0], I[1], I[2]), Vec3(I[3], I[4], I[5]));
    /* Simbody wants the inertia about the body origin, which lies at -com from
       the mass centre (parallel axes; the shift is even in its argument). */
    SimTK::Inertia about_origin = central.shiftFromMassCenter(-com, b->mass);
    return SimTK::Body::Rigid(SimTK::MassProperties(b->mass, com, about_origin));
}

/* ---- joint analysis -------------------------------------------------------- */
/* An axis whose function is identically 0 and has no coordinate: its direction
 * does not matter. */
bool axis_is_free(const msk_model *m, const msk_transform_axis *ax)
{
    if (ax->coord >= 0) return false;
    return msk_function_eval2(m, &m->functions[ax->fn], 0.0, nullptr, nullptr) == 0.0;
}

double cross_norm(const Vec3 &a, const Vec3 &b) { return (a % b).norm(); }

/* Simbody's FunctionBased mobilizer asserts that the three rotation axes and
 * the three translation axes are pairwise non-collinear (|a x b| > 1e-5).
 * Free axes collinear with another are replaced by an independent one
 * (as OpenSim's SpatialTransform does); a collinear pair that matters is an
 * error. */
int independent_axes(const msk_model *m, const msk_joint *jt, Vec3 axes[6], msk_error *err)
{
    static const Vec3 candidates[3] = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
    for (int i = 0; i < 6; i++) axes[i] = vec(jt->axes[i].axis).normalize();
    for (int g = 0; g < 6; g += 3) {
        for (int i = g; i < g + 3; i++) {
            if (!axis_is_free(m, &jt->axes[i])) continue;
            bool clash = false;
            for (int j = g; j < g + 3; j++)
                if (j != i && cross_norm(axes[i], axes[j]) <= 1e-3) clash = true;
            if (!clash) continue;
            for (const Vec3 &c : candidates) {
                bool ok = true;
                for (int j = g; j < g + 3; j++)
                    if (j != i && cross_norm(c, axes[j]) <= 0.5) ok = false;
                if (ok) { axes[i] = c; break; }
            }
        }
        for (int i = g; i < g + 3; i++)
            for (int j = i + 1; j < g + 3; j++)
                if (!(cross_norm(axes[i], axes[j]) > 1e-5))
                    return msk_error_set(err, "joint %s: transform axes %d and %d are parallel; "
                                         "Simbody's FunctionBased mobilizer needs independent axes",
                                         MSK_NAME(m, jt->name), i + 1, j + 1);
    }
    return MSK_OK;
}

/* Simbody 3.7's FunctionBased mobilizer builds the time derivative of its
 * angular-velocity matrix W = [a1, R1 a2, R12 a3] from the angular velocity of
 * mobility 0 alone (for column 2) and of all mobilities but 2 (for column 3).
 * That is exact only for some orders of the mobilities: rotation 1 driven by
 * mobility 0 (or none) and rotation 3 not by mobility 0, when rotation 2
 * moves; rotations 1 and 2 not driven by mobility 2 (n > 2), when rotation 3
 * moves. mob[c] is the mobility of the joint's coordinate c. */
bool hdot_exact(const msk_joint *jt, const int *mob)
{
    int r[3];
    for (int i = 0; i < 3; i++) {
        int c = jt->axes[i].coord;
        r[i] = c < 0 ? -1 : mob[c - jt->coord_adr];
    }
    if (r[1] >= 0 && ((r[0] >= 0 && r[0] != 0) || r[2] == 0)) return false;
    if (r[2] >= 0 && jt->ncoord > 2 && (r[0] == 2 || r[1] == 2)) return false;
    return true;
}

/* PinJoint-like: rotation about z of F by exactly the coordinate. */
bool is_exact_pin(const msk_model *m, const msk_joint *jt)
{
    if (jt->ncoord != 1) return false;
    const msk_transform_axis *a = &jt->axes[0];
    if (a->coord != jt->coord_adr || a->axis[0] != 0.0 || a->axis[1] != 0.0 || a->axis[2] != 1.0)
        return false;
    const msk_function *f = &m->functions[a->fn];
    const double *p = m->fdata + f->adr;
    if (f->type != MSK_FN_LINEAR || p[0] != 1.0 || p[1] != 0.0 || f->scale != 1.0) return false;
    for (int i = 1; i < 6; i++)
        if (!axis_is_free(m, &jt->axes[i])) return false;
    return true;
}

int check_model(const msk_model *m, msk_error *err)
{
    if (m->nbody < 1) return msk_error_set(err, "model has no ground body");
    for (int j = 0; j < m->njoint; j++) {
        const msk_joint *jt = &m->joints[j];
        if (jt->child_body <= 0 || jt->child_body >= m->nbody || jt->parent_body < 0 ||
            jt->parent_body >= m->nbody)
            return msk_error_set(err, "joint %s: bad bodies", MSK_NAME(m, jt->name));
        if (jt->ncoord < 0 || jt->ncoord > 6 || jt->coord_adr < 0 ||
            jt->coord_adr + jt->ncoord > m->ncoord)
            return msk_error_set(err, "joint %s: bad coordinates", MSK_NAME(m, jt->name));
        for (int i = 0; i < 6; i++) {
            const msk_transform_axis *ax = &jt->axes[i];
            if (ax->fn < 0 || ax->fn >= m->nfunction)
                return msk_error_set(err, "joint %s: axis %d has no function", MSK_NAME(m, jt->name), i + 1);
            if (ax->coord >= 0 && (ax->coord < jt->coord_adr || ax->coord >= jt->coord_adr + jt->ncoord))
                return msk_error_set(err, "joint %s: axis %d uses coordinate %s of another joint",
                                     MSK_NAME(m, jt->name), i + 1, MSK_NAME(m, m->coords[ax->coord].name));
        }
    }
    for (int b = 1; b < m->nbody; b++) {
        const msk_body *bd = &m->bodies[b];
        bool zero_inertia = true;
        for (int e = 0; e < 6; e++)
            if (bd->inertia[e] != 0.0) zero_inertia = false;
        if (!(bd->mass >= 0.0) || (bd->mass == 0.0 && !zero_inertia))
            return msk_error_set(err, "body %s: mass %g with inertia %g %g %g", MSK_NAME(m, bd->name),
                                 bd->mass, bd->inertia[0], bd->inertia[1], bd->inertia[2]);
    }
    return MSK_OK;
}

/* Adds the mobilized body of one joint; mob_of_coord receives the mobility
 * (within its mobilizer) of each of the joint's coordinates, -1 if welded. */
int add_joint(msk_simbody *s, const msk_joint *jt, bool weld, const double *q_weld,
              std::vector<int> &mob_of_coord, msk_error *err)
{
    const msk_model *m = s->m;
    if (!s->mobod[jt->parent_body].isValid())
        return msk_error_set(err, "joint %s: parent body %s has no pose yet (joint order)",
                             MSK_NAME(m, jt->name), MSK_NAME(m, m->bodies[jt->parent_body].name));
    if (s->mobod[jt->child_body].isValid())
        return msk_error_set(err, "joint %s: body %s is the child of two joints", MSK_NAME(m, jt->name),
                             MSK_NAME(m, m->bodies[jt->child_body].name));
    MobilizedBody &parent = s->matter.updMobilizedBody(s->mobod[jt->parent_body]);
    Transform X_PF = frame(jt->parent_rot, jt->parent_pos);
    Transform X_BM = frame(jt->child_rot, jt->child_pos);
    SimTK::Body::Rigid body = rigid_body(&m->bodies[jt->child_body], &s->inertia[6 * jt->child_body]);

    if (weld || jt->ncoord == 0) {
        for (int c = 0; c < jt->ncoord; c++) mob_of_coord[jt->coord_adr + c] = -1;
        MobilizedBody::Weld mb(parent, X_PF * joint_transform(m, jt, q_weld), body, X_BM);
        s->mobod[jt->child_body] = mb.getMobilizedBodyIndex();
        return MSK_OK;
    }
    if (is_exact_pin(m, jt)) {
        mob_of_coord[jt->coord_adr] = 0;
        MobilizedBody::Pin mb(parent, X_PF, body, X_BM);
        s->mobod[jt->child_body] = mb.getMobilizedBodyIndex();
        return MSK_OK;
    }

    Vec3 axes[6];
    if (independent_axes(m, jt, axes, err)) return MSK_FAIL;
    /* The joint's coordinate order, unless Simbody's Hdot needs another. */
    int n = jt->ncoord, mob[6];
    for (int c = 0; c < n; c++) mob[c] = c;
    bool found = false;
    do {
        if (hdot_exact(jt, mob)) { found = true; break; }
    } while (std::next_permutation(mob, mob + n));
    if (!found)
        return msk_error_set(err, "joint %s: no order of its coordinates suits Simbody's "
                             "FunctionBased mobilizer (a coordinate drives rotations 1 and 3)",
                             MSK_NAME(m, jt->name));
    for (int c = 0; c < n; c++) mob_of_coord[jt->coord_adr + c] = mob[c];

    Array_<const SimTK::Function *> functions(6);
    Array_<Array_<int>> args(6);
    Array_<Vec3> axis_list(6);
    for (int i = 0; i < 6; i++) {
        const msk_transform_axis *ax = &jt->axes[i];
        bool has = ax->coord >= 0;
        functions[i] = new AxisFunction(m, ax->fn, has);
        args[i] = Array_<int>(1, has ? mob[ax->coord - jt->coord_adr] : 0);
        axis_list[i] = axes[i];
    }
    MobilizedBody::FunctionBased mb(parent, X_PF, body, X_BM, n, functions, args, axis_list);
    s->mobod[jt->child_body] = mb.getMobilizedBodyIndex();
    return MSK_OK;
}

int build(msk_simbody *s, int fix_pelvis, const double *q_fixed, msk_error *err)
{
    const msk_model *m = s->m;
    if (check_model(m, err)) return MSK_FAIL;
    std::vector<double> q0((size_t)m->ncoord + 1);
    for (int k = 0; k < m->ncoord; k++) q0[k] = q_fixed ? q_fixed[k] : m->coords[k].default_value;

    s->inertia.assign(6 * (size_t)m->nbody, 0.0);
    s->adjusted.assign((size_t)m->nbody, 0);
    for (int b = 1; b < m->nbody; b++)
        s->adjusted[b] = physical_inertia(m->bodies[b].inertia, &s->inertia[6 * b]);
    s->mobod.assign((size_t)m->nbody, MobilizedBodyIndex());
    s->mobod[0] = SimTK::GroundIndex;
    std::vector<int> mob_of_coord((size_t)m->ncoord, -1);
    for (int o = 0; o < m->njoint; o++) {
        const msk_joint *jt = &m->joints[m->joint_order[o]];
        bool weld = fix_pelvis && jt->parent_body == 0;
        if (add_joint(s, jt, weld, q0.data(), mob_of_coord, err)) return MSK_FAIL;
    }
    for (int b = 1; b < m->nbody; b++)
        if (!s->mobod[b].isValid())
            return msk_error_set(err, "body %s is the child of no joint", MSK_NAME(m, m->bodies[b].name));

    s->gravity = SimTK::Force::Gravity(s->forces, s->matter, vec(m->gravity));
    SimTK::Force::Custom(s->forces, new CoordinateForces(s));

    s->state = s->system.realizeTopology();
    s->system.realizeModel(s->state);
    s->qindex.assign((size_t)m->ncoord, -1);
    s->uindex.assign((size_t)m->ncoord, -1);
    s->tau.assign((size_t)m->ncoord, 0.0);
    s->nmobility = 0;
    for (int k = 0; k < m->ncoord; k++) {
        if (mob_of_coord[k] < 0) continue;
        const MobilizedBody &mb = s->matter.getMobilizedBody(s->mobod[m->joints[m->coords[k].joint].child_body]);
        s->qindex[k] = (int)mb.getFirstQIndex(s->state) + mob_of_coord[k];
        s->uindex[k] = (int)mb.getFirstUIndex(s->state) + mob_of_coord[k];
        s->nmobility++;
    }
    if (s->nmobility != s->state.getNU() || s->state.getNQ() != s->state.getNU())
        return msk_error_set(err, "internal: %d model mobilities, Simbody has nq = %d, nu = %d",
                             s->nmobility, s->state.getNQ(), s->state.getNU());
    Vector &Q = s->state.updQ();
    for (int k = 0; k < m->ncoord; k++)
        if (s->qindex[k] >= 0) Q[s->qindex[k]] = q0[k];
    return MSK_OK;
}

int check_finite(const msk_model *m, const double *v, const char *what, msk_error *err)
{
    for (int k = 0; k < m->ncoord; k++)
        if (!std::isfinite(v[k]))
            return msk_error_set(err, "%s of %s is not finite (%g)", what, MSK_NAME(m, m->coords[k].name), v[k]);
    return MSK_OK;
}

void set_q(msk_simbody *s, const double *q)
{
    Vector &Q = s->state.updQ();
    for (size_t k = 0; k < s->qindex.size(); k++)
        if (s->qindex[k] >= 0) Q[s->qindex[k]] = q[k];
}

void set_u(msk_simbody *s, const double *qdot)
{
    Vector &U = s->state.updU();
    for (size_t k = 0; k < s->uindex.size(); k++)
        if (s->uindex[k] >= 0) U[s->uindex[k]] = qdot[k];
}

} /* namespace */

/* ---- C API ------------------------------------------------------------------ */
extern "C" msk_simbody *msk_simbody_create(const msk_model *m, int fix_pelvis,
                                           const double *q_fixed, msk_error *err)
{
    msk_simbody *s = nullptr;
    try {
        if (!m) {
            msk_error_set(err, "simbody: no model");
            return nullptr;
        }
        s = new msk_simbody();
        s->m = msk_model_copy(m);
        if (!s->m) {
            msk_error_set(err, "simbody: out of memory copying the model");
            delete s;
            return nullptr;
        }
        if (build(s, fix_pelvis, q_fixed, err)) {
            msk_error_prefix(err, "simbody: ");
            delete s;
            return nullptr;
        }
        return s;
    } catch (const std::exception &e) {
        fail(err, "create", e.what());
    } catch (...) {
        fail(err, "create", "unknown exception");
    }
    try {
        delete s;
    } catch (...) {
    }
    return nullptr;
}

extern "C" void msk_simbody_destroy(msk_simbody *s)
{
    try {
        delete s;
    } catch (...) {
    }
}

extern "C" int msk_simbody_num_mobilities(const msk_simbody *s)
{
    return s ? s->nmobility : 0;
}

extern "C" int msk_simbody_body_inertia(const msk_simbody *s, int body, double inertia[6])
{
    if (!s || body < 0 || body >= s->m->nbody) return -1;
    for (int e = 0; e < 6; e++) inertia[e] = s->inertia[6 * body + e];
    return s->adjusted[body];
}

extern "C" int msk_simbody_body_poses(msk_simbody *s, const double *q, double *body_pos,
                                      double *body_rot, msk_error *err)
{
    try {
        const msk_model *m = s->m;
        if (check_finite(m, q, "q", err)) return MSK_FAIL;
        set_q(s, q);
        s->system.realize(s->state, Stage::Position);
        for (int b = 0; b < m->nbody; b++) {
            const Transform &X = s->matter.getMobilizedBody(s->mobod[b]).getBodyTransform(s->state);
            const SimTK::Mat33 &R = X.R().asMat33();
            for (int i = 0; i < 3; i++) {
                body_pos[3 * b + i] = X.p()[i];
                for (int j = 0; j < 3; j++) body_rot[9 * b + 3 * i + j] = R(i, j);
            }
        }
        return MSK_OK;
    } catch (const std::exception &e) {
        return fail(err, "body poses", e.what());
    } catch (...) {
        return fail(err, "body poses", "unknown exception");
    }
}

extern "C" int msk_simbody_accelerations(msk_simbody *s, const double *q, const double *qdot,
                                         const double *tau, double *qddot, msk_error *err)
{
    try {
        const msk_model *m = s->m;
        if (check_finite(m, q, "q", err) || check_finite(m, qdot, "qdot", err) ||
            (tau && check_finite(m, tau, "tau", err)))
            return MSK_FAIL;
        set_q(s, q);
        set_u(s, qdot);
        for (int k = 0; k < m->ncoord; k++) s->tau[k] = tau ? tau[k] : 0.0;
        s->state.invalidateAllCacheAtOrAbove(Stage::Dynamics); /* tau changed */
        s->system.realize(s->state, Stage::Acceleration);
        const Vector &udot = s->state.getUDot();
        for (int k = 0; k < m->ncoord; k++) qddot[k] = s->uindex[k] >= 0 ? udot[s->uindex[k]] : 0.0;
        return MSK_OK;
    } catch (const std::exception &e) {
        return fail(err, "accelerations", e.what());
    } catch (...) {
        return fail(err, "accelerations", "unknown exception");
    }
}

extern "C" int msk_simbody_inverse_dynamics(msk_simbody *s, const double *q, const double *qdot,
                                            const double *qddot, double *tau, msk_error *err)
{
    try {
        const msk_model *m = s->m;
        if (check_finite(m, q, "q", err) || check_finite(m, qdot, "qdot", err) ||
            check_finite(m, qddot, "qddot", err))
            return MSK_FAIL;
        set_q(s, q);
        set_u(s, qdot);
        s->system.realize(s->state, Stage::Velocity);
        /* Gravity as Simbody applies it (m_b g at each mass centre, as spatial
           forces at the body origins); no other force, no constraints. */
        const SimTK::Vector_<SimTK::SpatialVec> &gravity = s->gravity.getBodyForces(s->state);
        Vector udot(s->state.getNU(), 0.0), residual;
        for (int k = 0; k < m->ncoord; k++)
            if (s->uindex[k] >= 0) udot[s->uindex[k]] = qddot[k];
        s->matter.calcResidualForceIgnoringConstraints(s->state, Vector(), gravity, udot, residual);
        for (int k = 0; k < m->ncoord; k++) tau[k] = s->uindex[k] >= 0 ? residual[s->uindex[k]] : 0.0;
        return MSK_OK;
    } catch (const std::exception &e) {
        return fail(err, "inverse dynamics", e.what());
    } catch (...) {
        return fail(err, "inverse dynamics", "unknown exception");
    }
}

extern "C" int msk_simbody_mass_matrix(msk_simbody *s, const double *q, double *M, msk_error *err)
{
    try {
        const msk_model *m = s->m;
        if (check_finite(m, q, "q", err)) return MSK_FAIL;
        set_q(s, q);
        s->system.realize(s->state, Stage::Position);
        SimTK::Matrix Mu;
        s->matter.calcM(s->state, Mu);
        int n = m->ncoord;
        for (int k = 0; k < n; k++)
            for (int l = 0; l < n; l++) {
                int i = s->uindex[k], j = s->uindex[l];
                M[(size_t)k * n + l] = i >= 0 && j >= 0 ? Mu(i, j) : 0.0;
            }
        return MSK_OK;
    } catch (const std::exception &e) {
        return fail(err, "mass matrix", e.what());
    } catch (...) {
        return fail(err, "mass matrix", "unknown exception");
    }
}
