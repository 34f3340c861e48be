/* The raw reader: samples with no header, described by the caller (hoct_raw_desc). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "io/io.h"
#include "util/alloc.h"

hoct_status io_raw_layout(const char *path, const hoct_raw_desc *d, io_layout *l,
                          hoct_error *err) {
  memset(l, 0, sizeof *l);
  size_t ts = hoct_type_size(d->type);
  if (!ts)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: unsupported type %d in the raw "
                     "description", path, (int)d->type);
  int64_t bytes, fsize;
  hoct_status st = io_check_dims(path, d->dims, d->type, &bytes, err);
  if (st) return st;
  if (d->offset < 0)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: negative offset %lld in the raw description",
                     path, (long long)d->offset);
  double sp[3];
  for (int a = 0; a < 3; a++) {
    sp[a] = d->spacing[a] == 0 ? 1 : d->spacing[a];
    if (!(sp[a] > 0) || !isfinite(sp[a]))
      return hoct_fail(err, HOCT_ERR_ARG, "%s: spacing %g of axis %d must be positive", path,
                       d->spacing[a], a);
  }
  if ((st = io_file_size(path, path, &fsize, err))) return st;
  if (fsize < d->offset || fsize - d->offset != bytes)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: file holds %lld bytes after offset %lld, "
                     "the raw description needs %lld", path,
                     fsize - d->offset < bytes ? "truncated" : "data size mismatch",
                     (long long)(fsize - d->offset), (long long)d->offset, (long long)bytes);
  if (!(l->datapath = util_strdup(path)))
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  memcpy(l->dims, d->dims, sizeof l->dims);
  l->type = d->type;
  l->bytes = l->need = bytes;
  l->offset = d->offset;
  l->big = d->big_endian != 0;
  io_geom_default(&l->g, sp);
  return HOCT_OK;
}

hoct_status io_read_raw(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                        hoct_error *err) {
  io_layout l;
  hoct_status st = io_raw_layout(path, opts->raw, &l, err);
  return st ? st : io_read_layout(path, &l, opts, out, err);
}
