/* msk/osim.h - read an OpenSim 4.x .osim document into an msk_model, and write
 * a scaled model back as .osim.
 *
 * Supported: Body, CustomJoint / PinJoint / UniversalJoint / WeldJoint / SliderJoint /
 * PlanarJoint / BallJoint / GimbalJoint / FreeJoint with
 * PhysicalOffsetFrames, Coordinate, Constant / LinearFunction /
 * PolynomialFunction / SimmSpline / MultiplierFunction, an enforced
 * CoordinateCouplerConstraint with one independent coordinate (not chained,
 * dependent coordinate not translational or locked; constraints that are not
 * enforced are ignored), Thelen2003Muscle / Millard2012EquilibriumMuscle /
 * DeGrooteFregly2016Muscle with GeometryPath of PathPoint /
 * ConditionalPathPoint / MovingPathPoint, ContactSphere, ContactHalfSpace,
 * SmoothSphereHalfSpaceForce, Marker. Any other force with a GeometryPath
 * (PathActuator, PathSpring, other muscle classes) becomes a path force
 * (model.h: geometry only); a PathActuator or PathSpring without one is
 * refused. Anything else that would change the geometry (wrap objects, other
 * constraints, other joints, functions or path points) is refused with
 * "file:line: message". */
#ifndef MSK_OSIM_H
#define MSK_OSIM_H

#include <stddef.h>
#include "msk/model.h"

#ifdef __cplusplus
extern "C" {
#endif

msk_model *msk_osim_read(const char *path, msk_error *err);

/* Same from memory; `name` stands for the file in messages (fuzzing, tests). */
msk_model *msk_osim_read_memory(const char *buffer, size_t size,
                                const char *name, msk_error *err);

/* Writes `scaled` as .osim: the document of scaled->source with only its
 * numbers changed (masses, mass centres, inertias, offset translations, path
 * point locations, l_opt, l_ts, marker locations, mesh scale factors) and
 * MultiplierFunctions added where the scaler added them. Written to a
 * temporary file and renamed. */
int msk_osim_write(const msk_model *scaled, const char *out_path,
                   msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
