/* Writing the bricks: one NRRD file per brick into a temporary sibling folder, by several
 * writers (the per-file fsyncs dominate and overlap), then one rename into place. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "hoct/cut.h"

/* Removes the plain files of a folder we made, then the folder. */
static void remove_flat(const char *dir) {
  DIR *d = opendir(dir);
  if (d) {
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d))) {
      if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
      snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
      unlink(path);
    }
    closedir(d);
  }
  rmdir(dir);
}

static void sync_parent(const char *dir) {
  char parent[4096];
  snprintf(parent, sizeof parent, "%s", dir);
  char *s = strrchr(parent, '/');
  if (s == parent) s[1] = 0;
  else if (s) *s = 0;
  else snprintf(parent, sizeof parent, ".");
  int fd = open(parent, O_RDONLY);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

typedef struct writer {
  const hoct_bricks *b;
  const char *dir;
  int first, step;
  hoct_status st;
  int64_t failed_at;
  hoct_error err;
  int started;
  pthread_t th;
} writer;

static void *write_some(void *arg) {
  writer *w = arg;
  char path[4200];
  for (int64_t q = w->first; q < w->b->count && !w->st; q += w->step) {
    snprintf(path, sizeof path, "%s/brick_%06lld.nrrd", w->dir, (long long)q);
    w->st = hoct_volume_write_nrrd(w->b->brick[q], path, 0, &w->err);
    if (w->st) w->failed_at = q;
  }
  return NULL;
}

hoct_status hoct_bricks_write(const hoct_bricks *b, const char *dir, hoct_error *err) {
  if (!dir || !*dir) return hoct_fail(err, HOCT_ERR_ARG, "no bricks folder given");
  size_t len = strlen(dir);
  while (len > 1 && dir[len - 1] == '/') len--;
  if (len > 3000) return hoct_fail(err, HOCT_ERR_ARG, "bricks folder name too long");
  char target[3072], tmp[4096], old[4096];
  snprintf(target, sizeof target, "%.*s", (int)len, dir);
  struct stat sb;
  int exists = stat(target, &sb) == 0;
  if (exists && !S_ISDIR(sb.st_mode))
    return hoct_fail(err, HOCT_ERR_IO, "%s: exists and is not a folder", target);
  snprintf(tmp, sizeof tmp, "%s.tmp-XXXXXX", target);
  if (!mkdtemp(tmp))
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot create a temporary folder beside it: %s",
                     target, strerror(errno));
  /* each file is written (and fsynced) by hoct_volume_write_nrrd: the fsyncs dominate, so
   * several writers overlap them; the folder's rename below is the commit */
  hoct_status st = HOCT_OK;
  int nw = b->count < 8 ? (int)b->count : 8;
  writer ws[8];
  for (int k = 0; k < nw; k++) {
    ws[k] = (writer){.b = b, .dir = tmp, .first = k, .step = nw, .st = HOCT_OK, .failed_at = -1};
    if (k > 0 && pthread_create(&ws[k].th, NULL, write_some, &ws[k]) == 0) ws[k].started = 1;
  }
  write_some(&ws[0]);
  for (int k = 1; k < nw; k++) {
    if (ws[k].started) pthread_join(ws[k].th, NULL);
    else write_some(&ws[k]);
  }
  int64_t first = -1;
  for (int k = 0; k < nw; k++)
    if (ws[k].st && (first < 0 || ws[k].failed_at < first)) {
      first = ws[k].failed_at;
      st = ws[k].st;
      if (err) *err = ws[k].err;
    }
  if (st) {
    remove_flat(tmp);
    return st;
  }
  if (exists) {
    snprintf(old, sizeof old, "%s.old-XXXXXX", target);
    if (!mkdtemp(old) || rename(target, old) != 0) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot move the existing folder aside: %s",
                     target, strerror(errno));
      rmdir(old);
      remove_flat(tmp);
      return st;
    }
  }
  if (rename(tmp, target) != 0) {
    st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot rename the new folder into place: %s", target,
                   strerror(errno));
    if (exists) rename(old, target);
    remove_flat(tmp);
    return st;
  }
  sync_parent(target);
  if (exists) remove_flat(old);
  return HOCT_OK;
}
