/* skeleton_tangent.c - the skeleton's equations with MSK_SKELETON_CHUNK
 * tangent directions (forward-mode derivatives). */
#include "msk/skeleton.h"
#define DN MSK_SKELETON_CHUNK
#define SUFFIX tangent
#include "skeleton_pass.h"
