/* Internal helpers shared by the stages: checked arithmetic, atomic file writes, large
 * arrays. */
#ifndef HOCT_UTIL_H
#define HOCT_UTIL_H

#include <stdio.h>
#include "hoct/common.h"

/* a * b into *out unless it overflows int64 or exceeds limit; returns 1 when ok. */
int hoct_mul_ok(int64_t a, int64_t b, int64_t limit, int64_t *out);

/* Atomic writes: a temporary file beside the target (mkstemp), then fsync, rename and
 * fsync of the folder. Until commit, the target is untouched; abort removes the temporary.
 * A path of "-" writes to standard output instead (commit flushes, abort does nothing). */
typedef struct hoct_atomic {
  FILE *fp;
  char *target;
  char *tmp;   /* NULL for stdout */
} hoct_atomic;

hoct_status hoct_atomic_open(hoct_atomic *a, const char *path, hoct_error *err);
hoct_status hoct_atomic_commit(hoct_atomic *a, hoct_error *err);
void hoct_atomic_abort(hoct_atomic *a);
/* Writes n bytes, failing with a message naming the target. */
hoct_status hoct_atomic_write(hoct_atomic *a, const void *buf, size_t n, hoct_error *err);

/* Reads a whole file into memory (at most max_bytes; larger is a format error). */
hoct_status hoct_read_file(const char *path, size_t max_bytes, unsigned char **buf, size_t *len,
                           hoct_error *err);

/* Large arrays: blocks of a megabyte or more are aligned to 2 MiB and asked for transparent
 * huge pages (where the kernel offers them on request), because each fresh 4 KiB page costs a
 * fault of about 10 us on virtual machines, so that writing tens of megabytes of fresh memory
 * took as long as the work done in it; smaller ones are plain malloc. All are released with
 * free. hoct_big_realloc needs the old size (the bytes kept) and never returns the block in
 * place for large sizes. */
void *hoct_big_alloc(size_t n);
void *hoct_big_calloc(size_t n, size_t size);
void *hoct_big_realloc(void *p, size_t old, size_t n);

#endif
