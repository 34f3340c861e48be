/* Atomic writes and whole-file reads. A crash or an error part-way leaves the target as it
 * was: the data goes to a temporary sibling that is renamed over the target only once it is
 * complete and on disk. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "util/util.h"

static char *dup_str(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

hoct_status util_atomic_open(util_atomic *a, const char *path, hoct_error *err) {
  memset(a, 0, sizeof *a);
  if (strcmp(path, "-") == 0) {
    a->fp = stdout;
    a->target = dup_str("-");
    return a->target ? HOCT_OK : hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  size_t n = strlen(path);
  a->target = dup_str(path);
  a->tmp = malloc(n + 16);
  if (!a->target || !a->tmp) {
    free(a->target); free(a->tmp);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  /* the temporary sits beside the target so that rename stays within one file system */
  const char *slash = strrchr(path, '/');
  size_t dirlen = slash ? (size_t)(slash - path + 1) : 0;
  memcpy(a->tmp, path, dirlen);
  snprintf(a->tmp + dirlen, n + 16 - dirlen, ".%s.XXXXXX", path + dirlen);
  int fd = mkstemp(a->tmp);
  if (fd < 0) {
    int e = errno;
    free(a->target); free(a->tmp);
    memset(a, 0, sizeof *a);
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot create file: %s", path, strerror(e));
  }
  fchmod(fd, 0644);
  a->fp = fdopen(fd, "wb");
  if (!a->fp) {
    close(fd);
    unlink(a->tmp);
    free(a->target); free(a->tmp);
    memset(a, 0, sizeof *a);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  return HOCT_OK;
}

hoct_status util_atomic_write(util_atomic *a, const void *buf, size_t n, hoct_error *err) {
  if (n && fwrite(buf, 1, n, a->fp) != n)
    return hoct_fail(err, HOCT_ERR_IO, "%s: write failed: %s", a->target, strerror(errno));
  return HOCT_OK;
}

void util_atomic_abort(util_atomic *a) {
  if (a->tmp) {
    if (a->fp) fclose(a->fp);
    unlink(a->tmp);
  }
  free(a->target);
  free(a->tmp);
  memset(a, 0, sizeof *a);
}

hoct_status util_atomic_commit(util_atomic *a, hoct_error *err) {
  hoct_status st = HOCT_OK;
  if (!a->tmp) { /* stdout */
    if (fflush(a->fp) != 0)
      st = hoct_fail(err, HOCT_ERR_IO, "standard output: write failed: %s", strerror(errno));
    free(a->target);
    memset(a, 0, sizeof *a);
    return st;
  }
  int ok = fflush(a->fp) == 0 && fsync(fileno(a->fp)) == 0;
  int e = errno;
  ok = (fclose(a->fp) == 0) && ok;
  a->fp = NULL;
  if (!ok) {
    st = hoct_fail(err, HOCT_ERR_IO, "%s: write failed: %s", a->target, strerror(e));
    util_atomic_abort(a);
    return st;
  }
  if (rename(a->tmp, a->target) != 0) {
    st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot replace file: %s", a->target, strerror(errno));
    util_atomic_abort(a);
    return st;
  }
  /* make the rename itself durable */
  char *dir = dup_str(a->target);
  if (dir) {
    char *slash = strrchr(dir, '/');
    if (slash) { if (slash == dir) slash[1] = 0; else *slash = 0; } else strcpy(dir, ".");
    int dfd = open(dir, O_RDONLY);
    if (dfd >= 0) { fsync(dfd); close(dfd); }
    free(dir);
  }
  free(a->target);
  free(a->tmp);
  memset(a, 0, sizeof *a);
  return HOCT_OK;
}

hoct_status util_read_file(const char *path, size_t max_bytes, unsigned char **buf, size_t *len,
                           hoct_error *err) {
  *buf = NULL;
  *len = 0;
  FILE *fp = fopen(path, "rb");
  if (!fp) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  struct stat sb;
  if (fstat(fileno(fp), &sb) != 0 || !S_ISREG(sb.st_mode)) {
    fclose(fp);
    return hoct_fail(err, HOCT_ERR_IO, "%s: not a regular file", path);
  }
  if ((uint64_t)sb.st_size > max_bytes) {
    fclose(fp);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: file of %lld bytes is larger than %zu", path,
                     (long long)sb.st_size, max_bytes);
  }
  size_t n = (size_t)sb.st_size;
  unsigned char *b = malloc(n ? n : 1);
  if (!b) { fclose(fp); return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path); }
  if (fread(b, 1, n, fp) != n) {
    free(b);
    fclose(fp);
    return hoct_fail(err, HOCT_ERR_IO, "%s: read failed", path);
  }
  fclose(fp);
  *buf = b;
  *len = n;
  return HOCT_OK;
}
