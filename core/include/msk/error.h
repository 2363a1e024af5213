/* msk/error.h - error reporting shared by every module.
 *
 * Functions that can fail return MSK_OK (0) or MSK_FAIL (-1) and, when given a
 * non-NULL msk_error, fill it with one line that names the file, line and field.
 * Programs print that line once on stderr and exit non-zero. */
#ifndef MSK_ERROR_H
#define MSK_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

enum { MSK_OK = 0, MSK_FAIL = -1 };

typedef struct msk_error {
    char message[1024];
} msk_error;

/* Formats the message (printf style) into err when err is non-NULL; always
 * returns MSK_FAIL so callers can write `return msk_error_set(err, ...)`. */
int msk_error_set(msk_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* Prefixes an existing message, e.g. with the name of the caller's file. */
int msk_error_prefix(msk_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

#ifdef __cplusplus
}
#endif
#endif
