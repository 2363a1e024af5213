/* skeleton_value.c - the skeleton's equations for plain values (DN = 0),
 * the mass matrix from their twists, and the value-only shape and contact
 * functions of the public API. */
#define DN 0
#define SUFFIX value
#include "skeleton_pass.h"
