/* Writing the bricks: one NRRD file per brick into a temporary sibling folder
 * (hoct_folder_begin), by several writers (the per-file fsyncs dominate and overlap), then one
 * rename into place. */
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include "hoct/cut.h"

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
  if (strlen(dir) > 3000) return hoct_fail(err, HOCT_ERR_ARG, "bricks folder name too long");
  hoct_folder_write *fw;
  hoct_status st = hoct_folder_begin(dir, &fw, err);
  if (st) return st;
  const char *tmp = hoct_folder_path(fw);
  /* each file is written (and fsynced) by hoct_volume_write_nrrd: the fsyncs dominate, so
   * several writers overlap them; the folder's commit below puts them in place at once */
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
    hoct_folder_abort(fw);
    return st;
  }
  return hoct_folder_commit(fw, err);
}
