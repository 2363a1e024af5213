/* test_error.c - msk_error_set / msk_error_prefix. */
#include <string.h>

#include "check.h"
#include "msk/error.h"

int main(void)
{
    msk_error err = {{0}};
    CHECK(msk_error_set(&err, "%s:%d: bad %s", "f.osim", 12, "mass") == MSK_FAIL);
    CHECK_STR(err.message, "f.osim:12: bad mass");

    CHECK(msk_error_prefix(&err, "%s: ", "sampler") == MSK_FAIL);
    CHECK_STR(err.message, "sampler: f.osim:12: bad mass");

    /* NULL err: nothing written, still a failure status. */
    CHECK(msk_error_set(NULL, "x") == MSK_FAIL);
    CHECK(msk_error_prefix(NULL, "x") == MSK_FAIL);

    /* Overlong messages are cut, always NUL-terminated. */
    char big[3000];
    memset(big, 'a', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    msk_error_set(&err, "%s", big);
    CHECK(strlen(err.message) == sizeof err.message - 1);
    msk_error_prefix(&err, "%s", big);
    CHECK(strlen(err.message) == sizeof err.message - 1);
    msk_error_set(&err, "tail");
    msk_error_prefix(&err, "%s", big);
    CHECK(strlen(err.message) == sizeof err.message - 1);

    /* A prefix that almost fills the buffer keeps the start of the old text. */
    msk_error_set(&err, "XYZ");
    char pre[1022];
    memset(pre, 'p', sizeof pre - 1);
    pre[sizeof pre - 1] = '\0';
    msk_error_prefix(&err, "%s", pre);
    CHECK(strlen(err.message) == 1023);
    CHECK(err.message[1021] == 'X' && err.message[1022] == 'Y');

    return check_report("test_error");
}
