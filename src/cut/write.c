/* Writing the bricks: one file per brick into a temporary sibling folder (hoct_folder_begin),
 * by several writers (the per-file fsyncs dominate and overlap), then one rename into place.
 * The NRRD bricks here; the VTK multiblock (vtk.c) through the same cut_write_folder. */
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include "cut/cut_internal.h"

typedef struct writer {
  int64_t count;
  cut_write_one one;
  const void *ctx;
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
  for (int64_t q = w->first; q < w->count && !w->st; q += w->step) {
    w->st = w->one(w->ctx, w->dir, q, &w->err);
    if (w->st) w->failed_at = q;
  }
  return NULL;
}

hoct_status cut_write_folder(const char *dir, int64_t count, cut_write_one one, const void *ctx,
                             cut_write_last last, hoct_error *err) {
  if (!dir || !*dir) return hoct_fail(err, HOCT_ERR_ARG, "no bricks folder given");
  if (strlen(dir) > 3000) return hoct_fail(err, HOCT_ERR_ARG, "bricks folder name too long");
  hoct_folder_write *fw;
  hoct_status st = hoct_folder_begin(dir, &fw, err);
  if (st) return st;
  const char *tmp = hoct_folder_path(fw);
  /* each file is written and fsynced by its own atomic write: the fsyncs dominate, so
   * several writers overlap them; the folder's commit below puts them in place at once */
  int nw = count < 8 ? (int)count : 8;
  writer ws[8];
  for (int k = 0; k < nw; k++) {
    ws[k] = (writer){.count = count, .one = one, .ctx = ctx, .dir = tmp, .first = k,
                     .step = nw, .st = HOCT_OK, .failed_at = -1};
    if (k > 0 && pthread_create(&ws[k].th, NULL, write_some, &ws[k]) == 0) ws[k].started = 1;
  }
  if (nw > 0) write_some(&ws[0]);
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
  if (!st && last) st = last(ctx, tmp, err);
  if (st) {
    hoct_folder_abort(fw);
    return st;
  }
  return hoct_folder_commit(fw, err);
}

static hoct_status write_nrrd(const void *ctx, const char *dir, int64_t q, hoct_error *err) {
  const hoct_bricks *b = ctx;
  char path[4200];
  snprintf(path, sizeof path, "%s/brick_%06lld.nrrd", dir, (long long)q);
  return hoct_volume_write_nrrd(b->brick[q], path, 0, err);
}

hoct_status hoct_bricks_write(const hoct_bricks *b, const char *dir, hoct_error *err) {
  return cut_write_folder(dir, b->count, write_nrrd, b, NULL, err);
}
