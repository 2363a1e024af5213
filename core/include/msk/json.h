/* msk/json.h - the few JSON writing primitives the reports and summaries
 * share (they are written with fprintf otherwise). */
#ifndef MSK_JSON_H
#define MSK_JSON_H

#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A JSON string literal with the necessary escapes. */
void msk_json_string(FILE *f, const char *s);

/* A number with 6 significant digits (summaries), or null if not finite. */
void msk_json_number(FILE *f, double v);

#ifdef __cplusplus
}
#endif
#endif
