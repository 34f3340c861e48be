/* Internal helpers shared by the stages: atomic file writes, whole-file reads, large arrays,
 * and (util/exact.h) checked arithmetic. */
#ifndef HOCT_UTIL_H
#define HOCT_UTIL_H

#include <stdio.h>
#include "hoct/common.h"
#include "util/exact.h"


/* Atomic writes: a temporary file beside the target (new, O_EXCL), then fsync, rename and
 * fsync of the folder. Until commit, the target is untouched; abort removes the temporary.
 * A symbolic link is followed: the file it points to is replaced, in its folder. A path of "-"
 * writes to standard output instead (commit flushes, abort does nothing); a character device
 * or a FIFO (/dev/null, /dev/stdout) is opened and written to directly. Other files that are
 * not regular (folders, block devices) are refused. */
typedef struct util_atomic {
  FILE *fp;
  char *target; /* the path as given, for messages */
  char *dest;   /* the file replaced: the target, or where a symbolic link there points */
  char *tmp;    /* NULL for stdout, a character device or a FIFO */
  int direct;   /* writing straight to a character device or a FIFO (no temporary) */
} util_atomic;

hoct_status util_atomic_open(util_atomic *a, const char *path, hoct_error *err);
hoct_status util_atomic_commit(util_atomic *a, hoct_error *err);
void util_atomic_abort(util_atomic *a);
/* Writes n bytes, failing with a message naming the target. */
hoct_status util_atomic_write(util_atomic *a, const void *buf, size_t n, hoct_error *err);

/* Reads a whole file into memory (at most max_bytes; larger is a format error). */
hoct_status util_read_file(const char *path, size_t max_bytes, unsigned char **buf, size_t *len,
                           hoct_error *err);

/* Large arrays: blocks of a megabyte or more are aligned to 2 MiB and asked for transparent
 * huge pages (where the kernel offers them on request), because each fresh 4 KiB page costs a
 * fault of about 10 us on virtual machines, so that writing tens of megabytes of fresh memory
 * took as long as the work done in it; smaller ones are plain malloc. All are released with
 * free. util_big_realloc needs the old size (the bytes kept) and never returns the block in
 * place for large sizes. */
void *util_big_alloc(size_t n);
void *util_big_calloc(size_t n, size_t size);
void *util_big_realloc(void *p, size_t old, size_t n);

#endif
