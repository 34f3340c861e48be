/* Temporaries: every write goes to a temporary beside its target (atomic.c, and whole folders
 * here), named .NAME.hoct-tmp-XXXXXX, and held under an flock while it is being written.
 *  - A signal handler removes those of the writes in progress (hoct_remove_temporaries): the
 *    table below holds their paths where a handler can read them without locks or allocation.
 *  - kill -9 reaches no handler; what it leaves is recognised by its name and by its lock
 *    being free (the kernel drops a dead process's locks), and the next write to the same
 *    target removes it (util_temp_clean).
 *  - A read-modify-rename of one file (adding a surface to a .hoct) holds an flock on the file
 *    itself (util_lock_file), so that two of them cannot both read the old file. */
#define _GNU_SOURCE /* getdents64 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include "util/alloc.h"
#include "util/util.h"

/* ---- names -------------------------------------------------------------------------- */

#define TMP_MARK ".hoct-tmp-"
#define OLD_MARK ".hoct-old-"

/* ---- the table of temporaries in progress -------------------------------------------- */

enum { SLOTS = 64, PATH_BYTES = 4096 };
enum { FREE = 0, SETTING = 1, FILE_SLOT = 2, FOLDER_SLOT = 3 };
static struct {
  int state;
  char path[PATH_BYTES];
} slots[SLOTS];

int util_temp_add(const char *path, int folder) {
  size_t n = strlen(path);
  if (n >= PATH_BYTES) return -1;
  for (int i = 0; i < SLOTS; i++) {
    int expect = FREE;
    if (__atomic_compare_exchange_n(&slots[i].state, &expect, SETTING, 0, __ATOMIC_ACQ_REL,
                                    __ATOMIC_RELAXED)) {
      memcpy(slots[i].path, path, n + 1);
      __atomic_store_n(&slots[i].state, folder ? FOLDER_SLOT : FILE_SLOT, __ATOMIC_RELEASE);
      return i;
    }
  }
  return -1; /* a full table only means that a signal would leave this one to util_temp_clean */
}

void util_temp_drop(int handle) {
  if (handle >= 0 && handle < SLOTS) __atomic_store_n(&slots[handle].state, FREE, __ATOMIC_RELEASE);
}

/* Removes the folder at dirfd/name and everything in it, with system calls only (no
 * allocation, no stdio: async-signal-safe), to a bounded depth. */
static int remove_at(int dirfd, const char *name, int depth) {
  if (unlinkat(dirfd, name, 0) == 0) return 0;
  if (errno != EISDIR && errno != EPERM) return errno == ENOENT ? 0 : -1;
  if (depth > 8) return -1;
  int fd = openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return -1;
  char buf[2048];
  for (;;) {
    long n = getdents64(fd, buf, sizeof buf);
    if (n <= 0) break;
    int removed = 0;
    for (long off = 0; off < n;) {
      struct dirent64 *e = (struct dirent64 *)(buf + off);
      off += e->d_reclen;
      if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
      if (remove_at(fd, e->d_name, depth + 1) == 0) removed++;
    }
    if (removed) lseek(fd, 0, SEEK_SET); /* entries moved under us: read the rest afresh */
    else break;
  }
  close(fd);
  return unlinkat(dirfd, name, AT_REMOVEDIR);
}

int util_remove_tree(const char *path) { return remove_at(AT_FDCWD, path, 0); }

/* writes renaming their temporary over a real target now (util_temp_landing) */
static int landing;

void util_temp_landing(const char *dest, int delta) {
  if (!strstr(dest, TMP_MARK)) __atomic_add_fetch(&landing, delta, __ATOMIC_SEQ_CST);
}

int hoct_output_landing(void) { return __atomic_load_n(&landing, __ATOMIC_SEQ_CST) > 0; }

void hoct_remove_temporaries(void) {
  static char moved[PATH_BYTES];
  for (int i = 0; i < SLOTS; i++) {
    int s = __atomic_load_n(&slots[i].state, __ATOMIC_ACQUIRE);
    if (s == FILE_SLOT) unlink(slots[i].path);
    if (s != FOLDER_SLOT) continue;
    /* other threads may still be creating files in the folder: renamed first, it takes no
     * new ones by its path (the new name is still one that util_temp_clean recognises) */
    const char *p = slots[i].path;
    size_t n = strlen(p);
    if (n > 6 && n < sizeof moved) {
      memcpy(moved, p, n - 6);
      memcpy(moved + n - 6, "killed", 7);
      if (rename(p, moved) == 0) p = moved;
    }
    for (int k = 0; k < 3 && remove_at(AT_FDCWD, p, 0) != 0; k++) {}
  }
}

/* parent folder ("." when none) and last component of path, without trailing slashes */
static int split(const char *path, char *dir, size_t dn, char *base, size_t bn) {
  size_t len = strlen(path);
  while (len > 1 && path[len - 1] == '/') len--;
  size_t b = len;
  while (b > 0 && path[b - 1] != '/') b--;
  if (len - b + 1 > bn) return -1;
  memcpy(base, path + b, len - b);
  base[len - b] = 0;
  if (b == 0) return snprintf(dir, dn, ".") < (int)dn ? 0 : -1;
  size_t d = b > 1 ? b - 1 : 1; /* "/x" -> "/" */
  if (d + 1 > dn) return -1;
  memcpy(dir, path, d);
  dir[d] = 0;
  return 0;
}

int util_temp_name(const char *dest, const char *mark, char *out, size_t n) {
  char dir[PATH_BYTES], base[PATH_BYTES];
  if (split(dest, dir, sizeof dir, base, sizeof base)) return -1;
  int k = snprintf(out, n, "%s/.%s%sXXXXXX", dir, base, mark);
  return k > 0 && (size_t)k < n ? 0 : -1;
}

/* ---- stale temporaries --------------------------------------------------------------- */

/* flock that waits, through signals */
static int lock_wait(int fd) {
  int r;
  while ((r = flock(fd, LOCK_EX)) != 0 && errno == EINTR) {}
  return r;
}

void util_temp_clean(const char *dest) {
  char dir[PATH_BYTES], base[PATH_BYTES];
  if (split(dest, dir, sizeof dir, base, sizeof base)) return;
  /* inside a temporary folder of ours (the files of a brick folder) nothing is stale */
  if (strstr(dir, TMP_MARK)) return;
  size_t bl = strlen(base), ml = strlen(TMP_MARK);
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  while ((e = readdir(d))) {
    const char *nm = e->d_name;
    if (nm[0] != '.' || strncmp(nm + 1, base, bl) != 0 || strlen(nm) != 1 + bl + ml + 6) continue;
    int old = strncmp(nm + 1 + bl, OLD_MARK, ml) == 0;
    if (!old && strncmp(nm + 1 + bl, TMP_MARK, ml) != 0) continue;
    int fd = openat(dirfd(d), nm, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat sb;
    /* a live writer holds the lock; a dead one's lock is gone */
    if (fstat(fd, &sb) == 0 && (S_ISREG(sb.st_mode) || S_ISDIR(sb.st_mode)) &&
        flock(fd, LOCK_EX | LOCK_NB) == 0) {
      struct stat tb;
      if (old && S_ISDIR(sb.st_mode) && stat(dest, &tb) != 0 && errno == ENOENT) {
        /* killed between moving the old folder aside and the new one in: put it back */
        char path[2 * PATH_BYTES];
        snprintf(path, sizeof path, "%s/%s", dir, nm);
        if (rename(path, dest) != 0) {} /* left for the next try */
      } else {
        remove_at(dirfd(d), nm, 0);
      }
    }
    close(fd);
  }
  closedir(d);
}

/* ---- held temporaries ---------------------------------------------------------------- */

int util_temp_hold(int fd) {
  if (lock_wait(fd) != 0) return -1;
  struct stat sb;
  /* a cleaner that took the lock first has removed it: the caller makes another */
  return fstat(fd, &sb) == 0 && sb.st_nlink > 0 ? 0 : -1;
}

/* ---- whole folders --------------------------------------------------------------------- */

struct hoct_folder_write {
  char target[PATH_BYTES];
  char tmp[PATH_BYTES];
  int fd;     /* the temporary folder, locked */
  int handle; /* in the table */
};

hoct_status hoct_folder_begin(const char *target, hoct_folder_write **out, hoct_error *err) {
  *out = NULL;
  if (!target || !*target) return hoct_fail(err, HOCT_ERR_ARG, "no folder given");
  size_t len = strlen(target);
  while (len > 1 && target[len - 1] == '/') len--;
  if (len + 32 >= PATH_BYTES) return hoct_fail(err, HOCT_ERR_ARG, "%s: folder name too long", target);
  hoct_folder_write *w = util_calloc(1, sizeof *w);
  if (!w) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", target);
  memcpy(w->target, target, len);
  w->target[len] = 0;
  struct stat sb;
  if (stat(w->target, &sb) == 0 && !S_ISDIR(sb.st_mode)) {
    free(w);
    return hoct_fail(err, HOCT_ERR_IO, "%s: exists and is not a folder", target);
  }
  util_temp_clean(w->target);
  for (int attempt = 0;; attempt++) {
    if (util_temp_name(w->target, TMP_MARK, w->tmp, sizeof w->tmp) != 0 || !mkdtemp(w->tmp)) {
      int e = errno;
      free(w);
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot create a temporary folder beside it: %s",
                       target, strerror(e));
    }
    w->handle = util_temp_add(w->tmp, 1);
    w->fd = open(w->tmp, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (w->fd >= 0 && util_temp_hold(w->fd) == 0) break;
    if (w->fd >= 0) close(w->fd);
    util_temp_drop(w->handle);
    rmdir(w->tmp);
    if (attempt == 10) {
      free(w);
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot hold a temporary folder beside it", target);
    }
  }
  *out = w;
  return HOCT_OK;
}

const char *hoct_folder_path(const hoct_folder_write *w) { return w->tmp; }

static void release_folder(hoct_folder_write *w) {
  close(w->fd);
  util_temp_drop(w->handle);
  free(w);
}

void hoct_folder_abort(hoct_folder_write *w) {
  if (!w) return;
  remove_at(AT_FDCWD, w->tmp, 0);
  release_folder(w);
}

static void sync_parent(const char *path) {
  char dir[PATH_BYTES], base[PATH_BYTES];
  if (split(path, dir, sizeof dir, base, sizeof base)) return;
  int fd = open(dir, O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

hoct_status hoct_folder_commit(hoct_folder_write *w, hoct_error *err) {
  hoct_status st = HOCT_OK;
  struct stat sb;
  int exists = stat(w->target, &sb) == 0;
  char old[PATH_BYTES] = "";
  int ofd = -1;
  if (exists) {
    /* the old folder goes aside under a name of its own, locked so that no cleaner takes it
     * for the leftover of a killed writer and puts it back while the new one moves in */
    ofd = open(w->target, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (ofd < 0 || lock_wait(ofd) != 0 ||
        util_temp_name(w->target, OLD_MARK, old, sizeof old) != 0 || !mkdtemp(old) ||
        rename(w->target, old) != 0) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot move the existing folder aside: %s",
                     w->target, strerror(errno));
      if (ofd >= 0) close(ofd);
      if (strstr(old, OLD_MARK)) rmdir(old);
      hoct_folder_abort(w);
      return st;
    }
  }
  util_temp_landing(w->target, 1);
  if (rename(w->tmp, w->target) != 0) {
    util_temp_landing(w->target, -1);
    st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot rename the new folder into place: %s",
                   w->target, strerror(errno));
    if (exists && rename(old, w->target) != 0) {} /* util_temp_clean puts it back later */
    if (ofd >= 0) close(ofd);
    hoct_folder_abort(w);
    return st;
  }
  util_temp_drop(w->handle);
  w->handle = -1;
  sync_parent(w->target);
  util_temp_landing(w->target, -1);
  if (exists) {
    remove_at(AT_FDCWD, old, 0);
    close(ofd);
  }
  release_folder(w);
  return HOCT_OK;
}

/* ---- the lock of a read-modify-rename -------------------------------------------------- */

hoct_status util_lock_file(const char *path, int *fd, hoct_error *err) {
  *fd = -1;
  for (;;) {
    int f = open(path, O_RDONLY | O_CLOEXEC);
    if (f < 0) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (lock_wait(f) != 0) {
      int e = errno;
      close(f);
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot lock: %s", path, strerror(e));
    }
    /* the file may have been replaced while we waited: then lock the new one */
    struct stat a, b;
    if (fstat(f, &a) == 0 && stat(path, &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino) {
      *fd = f;
      return HOCT_OK;
    }
    close(f);
  }
}

void util_unlock_file(int fd) {
  if (fd >= 0) close(fd);
}
