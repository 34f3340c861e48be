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
  int handle;   /* tmp's entry in the table of temporaries (util_temp_add) */
} util_atomic;

hoct_status util_atomic_open(util_atomic *a, const char *path, hoct_error *err);
hoct_status util_atomic_commit(util_atomic *a, hoct_error *err);
void util_atomic_abort(util_atomic *a);
/* Writes n bytes, failing with a message naming the target. */
hoct_status util_atomic_write(util_atomic *a, const void *buf, size_t n, hoct_error *err);

/* Temporaries (temp.c; the public side, hoct_remove_temporaries and hoct_folder_*, is in
 * hoct/common.h). A temporary is named .NAME.hoct-tmp-XXXXXX beside its target NAME (a folder
 * moved aside while its replacement moves in: .NAME.hoct-old-XXXXXX) and is flocked by its
 * writer. util_temp_name fills out with that name for dest and mark (".hoct-tmp-" or
 * ".hoct-old-"), XXXXXX still to be replaced; util_temp_add enters a path into the table that
 * hoct_remove_temporaries empties (a handle, or -1 when full), util_temp_drop takes it out;
 * util_temp_hold locks a new temporary's descriptor and fails when a cleaner removed it first
 * (make another); util_temp_clean removes the stale temporaries of dest (unlocked: their
 * writer is dead), or puts back an old folder whose target is missing. */
int util_temp_name(const char *dest, const char *mark, char *out, size_t n);
int util_temp_add(const char *path, int folder);
void util_temp_drop(int handle);
int util_temp_hold(int fd);
void util_temp_clean(const char *dest);
/* Around the rename of a temporary over dest and its fsync: delta +1 before, -1 after
 * (hoct_output_landing); a dest inside a temporary folder is not an output landing. */
void util_temp_landing(const char *dest, int delta);
/* Removes a file, or a folder and everything in it; 0 on success. */
int util_remove_tree(const char *path);
/* An exclusive flock on the file at path (which must exist), held until util_unlock_file, for
 * a read-modify-rename: when the file is replaced while the lock is awaited, the new one is
 * locked instead. */
hoct_status util_lock_file(const char *path, int *fd, hoct_error *err);
void util_unlock_file(int fd);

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

/* Address space without memory (a bounded build's full-size arrays, of which it touches a
 * window at a time): util_vm_reserve maps n zero bytes that take memory only where written;
 * util_vm_drop gives back the whole pages inside bytes [off, off + len) (they read as zero
 * again); util_vm_free unmaps. NULL / nonzero on failure. */
void *util_vm_reserve(size_t n);
void util_vm_drop(void *p, size_t off, size_t len);
void util_vm_free(void *p, size_t n);
/* An unnamed scratch file in the folder of `near` (gone when closed, or when the process
 * dies), for data that do not fit the memory bound: a descriptor, or -1 with errno set. */
int util_scratch_open(const char *near);

/* Memory measured from inside the process (util/rss.c), for tests and benchmarks of bounded
 * memory: the peak resident set (VmHWM of /proc/self/status, else getrusage's ru_maxrss) and
 * the current one (VmRSS, -1 where /proc is absent), in bytes. util_peak_rss_reset starts the
 * peak again from the current size (Linux: /proc/self/clear_refs); 0 on success, -1 where
 * the peak cannot be reset, and then it stays the peak of the process's whole life. */
int64_t util_peak_rss(void);
int64_t util_rss(void);
int util_peak_rss_reset(void);

#endif
