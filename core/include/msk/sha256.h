/* msk/sha256.h - SHA-256 (FIPS 180-4) of files, to fingerprint the model a
 * dataset or network was made from. */
#ifndef MSK_SHA256_H
#define MSK_SHA256_H

#include <stddef.h>
#include <stdint.h>
#include "msk/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Incremental digest: init, update any number of times, final. */
typedef struct msk_sha256 {
    uint32_t h[8];
    uint8_t block[64];
    size_t fill;
    uint64_t total;
} msk_sha256;
void msk_sha256_init(msk_sha256 *s);
void msk_sha256_update(msk_sha256 *s, const void *data, size_t size);
void msk_sha256_final(msk_sha256 *s, char hex[65]);

/* Digest of `size` bytes as 64 lowercase hex digits plus NUL. */
void msk_sha256_hex(const void *data, size_t size, char hex[65]);

/* Digest of a file's bytes. */
int msk_sha256_file(const char *path, char hex[65], msk_error *err);

#ifdef __cplusplus
}
#endif
#endif
