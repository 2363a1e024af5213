/* excitation.c - muscle excitations from a motion's `<muscle>/activation`
 * columns (msk/excitation.h). */
#include <stdio.h>

#include "msk/excitation.h"

int msk_excitation_columns(const msk_motion *mo, const msk_model *m, int *column, const char *who)
{
    char list[2048];
    size_t used = 0;
    int missing = 0;
    list[0] = '\0';
    for (int i = 0; i < m->nmuscle; i++) {
        const char *name = MSK_NAME(m, m->muscles[i].name);
        char col[256];
        snprintf(col, sizeof col, "%s/activation", name);
        if ((column[i] = msk_motion_column(mo, col)) >= 0) continue;
        if (used < sizeof list)
            used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", missing ? ", " : "", name);
        missing++;
    }
    if (missing && who)
        fprintf(stderr, "%s: warning: %d muscles have no excitation in %s and take %g: %s\n", who, missing, mo->name,
                MSK_EXCITATION_DEFAULT, list);
    return missing;
}

double msk_excitation_eval(const msk_motion *mo, int column, double t)
{
    if (column < 0) return MSK_EXCITATION_DEFAULT;
    double e = msk_motion_eval(mo, column, t, NULL, NULL);
    return e < 0 ? 0 : (e > 1 ? 1 : e);
}
