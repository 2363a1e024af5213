/* error.c - one-line error messages (see msk/error.h). */
#include "msk/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int msk_error_set(msk_error *err, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        /* vsnprintf truncates safely; a message cut at 1023 bytes still names
           the file and line, which come first. */
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return MSK_FAIL;
}

/* The prefix is written verbatim (the caller supplies any ": " separator), so
 * that callers decide whether they prepend "file: " or "file:line: ". */
int msk_error_prefix(msk_error *err, const char *fmt, ...)
{
    if (err) {
        char old[sizeof err->message];
        /* Copy first: the new message is assembled in place over the old. */
        memcpy(old, err->message, sizeof old);
        old[sizeof old - 1] = '\0';

        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
        if (n < 0)
            n = 0;
        size_t used = (size_t)n < sizeof err->message ? (size_t)n
                                                       : sizeof err->message - 1;
        snprintf(err->message + used, sizeof err->message - used, "%s", old);
    }
    return MSK_FAIL;
}
