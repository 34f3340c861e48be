/* Atomic writes and whole-file reads. A crash or an error part-way leaves the target as it
 * was: the data goes to a temporary sibling that is renamed over the target only once it is
 * complete and on disk. */
#define _DEFAULT_SOURCE /* realpath with a NULL buffer */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <stdint.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include "util/alloc.h"
#include "util/util.h"

/* Creates tmp, whose name ends in XXXXXX, as a new file (O_EXCL) with the given mode, which
 * the umask and the folder's default ACL then restrict as they do for any new file; mkstemp
 * would give 0600 whatever the umask. Returns the descriptor, or -1 with errno set. */
static int create_tmp(char *tmp, mode_t mode) {
  static unsigned long counter;
  size_t n = strlen(tmp);
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  uint64_t x = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 30) ^ ((uint64_t)getpid() << 12) ^
               (uint64_t)(uintptr_t)tmp;
  static const char chars[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  for (int attempt = 0; attempt < 1000; attempt++) {
    x += 0x9e3779b97f4a7c15ull * (uint64_t)(++counter + (unsigned long)attempt);
    uint64_t r = x;
    r ^= r >> 30; r *= 0xbf58476d1ce4e5b9ull; r ^= r >> 27; r *= 0x94d049bb133111ebull; r ^= r >> 31;
    for (int i = 0; i < 6; i++, r /= 62) tmp[n - 6 + i] = chars[r % 62];
    int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

/* Gives fd the owner and group of a file it replaces, where permitted (as root; a member of
 * the group may set the group alone). Otherwise the replacement is ours, as any new file. */
static void keep_owner(int fd, const struct stat *old) {
  if (old->st_uid == geteuid() && old->st_gid == getegid()) return;
  if (fchown(fd, old->st_uid, old->st_gid) == 0) return;
  if (fchown(fd, (uid_t)-1, old->st_gid) == 0) return;
}

static void release(util_atomic *a) {
  util_temp_drop(a->handle);
  free(a->target);
  free(a->dest);
  free(a->tmp);
  memset(a, 0, sizeof *a);
}

hoct_status util_atomic_open(util_atomic *a, const char *path, hoct_error *err) {
  memset(a, 0, sizeof *a);
  a->handle = -1;
  if (strcmp(path, "-") == 0) {
    a->fp = stdout;
    a->target = util_strdup("-");
    return a->target ? HOCT_OK : hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  a->target = util_strdup(path);
  if (!a->target) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  /* A device (/dev/null, /dev/stdout) or a FIFO is written to, not replaced: nothing can be
   * atomic there, and a regular file in its place is not what anyone asked for. So is what a
   * path under /dev/ or /proc/, or a link into /proc/, reaches (/dev/stdout redirected to a
   * file: the file is the caller's open one, which a rename would not reach). */
  struct stat old, ls;
  int exists = stat(path, &old) == 0;
  int special = strncmp(path, "/dev/", 5) == 0 || strncmp(path, "/proc/", 6) == 0;
  char link[8];
  ssize_t ln = readlink(path, link, sizeof link); /* a link of one's own to /proc/self/fd/1 */
  if (ln >= 6 && memcmp(link, "/proc/", 6) == 0) special = 1;
  if (exists && (S_ISCHR(old.st_mode) || S_ISFIFO(old.st_mode) || special)) {
    int fd = open(path, O_WRONLY | O_CLOEXEC | (S_ISREG(old.st_mode) ? O_TRUNC : 0));
    if (fd < 0) {
      int e = errno;
      release(a);
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open for writing: %s", path, strerror(e));
    }
    a->fp = fdopen(fd, "wb");
    if (!a->fp) {
      close(fd);
      release(a);
      return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
    }
    a->direct = 1;
    return HOCT_OK;
  }
  /* Through a symbolic link, the file it points to is replaced (in its own folder), and the
   * link stays. */
  if (lstat(path, &ls) == 0 && S_ISLNK(ls.st_mode)) {
    a->dest = realpath(path, NULL);
    if (!a->dest) {
      int e = errno;
      release(a);
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot follow the symbolic link: %s", path,
                       e == ENOENT ? "it points to a missing file" : strerror(e));
    }
  } else a->dest = util_strdup(path);
  if (!a->dest) {
    release(a);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  }
  const char *dest = a->dest;
  if (exists && !S_ISREG(old.st_mode))
    return release(a), hoct_fail(err, HOCT_ERR_IO, "%s: is not a regular file (%s), not replaced",
                                 path, S_ISDIR(old.st_mode) ? "a folder" : S_ISBLK(old.st_mode)
                                 ? "a block device" : "a socket or other special file");
  size_t n = strlen(dest) + 32;
  a->tmp = util_malloc(n);
  if (!a->tmp) {
    release(a);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  }
  /* the temporary sits beside the file it replaces so that rename stays within one file
   * system; what a killed writer left there goes first */
  util_temp_name(dest, ".hoct-tmp-", a->tmp, n);
  util_temp_clean(dest);
  /* A new file gets the mode open(O_CREAT) gives: 0666 less the umask. A file that is
   * replaced keeps its mode, and its owner and group where that is permitted (as root); its
   * replacement starts as 0600 so that nothing is readable before it has that mode. */
  int fd = -1;
  for (int attempt = 0; attempt < 10 && fd < 0; attempt++) {
    fd = create_tmp(a->tmp, exists ? 0600 : 0666);
    if (fd < 0) break;
    a->handle = util_temp_add(a->tmp, 0);
    if (util_temp_hold(fd) != 0) { /* a cleaner took it first */
      close(fd);
      fd = -1;
      util_temp_drop(a->handle);
      a->handle = -1;
      errno = EAGAIN;
    }
  }
  if (fd < 0) {
    int e = errno;
    release(a);
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot create file: %s", path, strerror(e));
  }
  if (exists) {
    keep_owner(fd, &old); /* first: chown may clear the set-id bits that chmod restores */
    if (fchmod(fd, old.st_mode & 07777) != 0) {
      int e = errno;
      close(fd);
      unlink(a->tmp);
      release(a);
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot set the mode of the new file: %s", path,
                       strerror(e));
    }
  }
  a->fp = fdopen(fd, "wb");
  if (!a->fp) {
    close(fd);
    unlink(a->tmp);
    release(a);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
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
  } else if (a->direct && a->fp) fclose(a->fp); /* what was written stays written */
  release(a);
}

hoct_status util_atomic_commit(util_atomic *a, hoct_error *err) {
  hoct_status st = HOCT_OK;
  if (!a->tmp) { /* stdout, a device or a FIFO */
    int ok = fflush(a->fp) == 0;
    int e = errno;
    if (a->direct) ok = (fclose(a->fp) == 0) && ok;
    a->fp = NULL;
    if (!ok)
      st = a->direct ? hoct_fail(err, HOCT_ERR_IO, "%s: write failed: %s", a->target, strerror(e))
                     : hoct_fail(err, HOCT_ERR_IO, "standard output: write failed: %s",
                                 strerror(e));
    release(a);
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
  util_temp_landing(a->dest, 1);
  if (rename(a->tmp, a->dest) != 0) {
    st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot replace file: %s", a->target, strerror(errno));
    util_temp_landing(a->dest, -1);
    util_atomic_abort(a);
    return st;
  }
  /* make the rename itself durable: the folder, a->dest cut at its last slash in place (no
   * allocation, which could fail after the rename) */
  char *slash = strrchr(a->dest, '/');
  int dfd;
  if (!slash) dfd = open(".", O_RDONLY);
  else if (slash == a->dest) dfd = open("/", O_RDONLY);
  else { *slash = 0; dfd = open(a->dest, O_RDONLY); *slash = '/'; }
  if (dfd >= 0) { fsync(dfd); close(dfd); }
  util_temp_landing(a->dest, -1);
  release(a);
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
  unsigned char *b = util_malloc(n ? n : 1);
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
