/* The raw reader: samples with no header, described by the caller (hoct_raw_desc). */
#include <math.h>
#include "io/io.h"

hoct_status io_read_raw(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                             hoct_error *err) {
  const hoct_raw_desc *d = opts->raw;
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
  hoct_volume *v;
  if ((st = hoct_volume_create(d->dims, d->type, &v, err))) return st;
  if ((st = io_read_block(path, path, d->offset, 0, v->data, bytes, err))) goto fail;
  if (ts > 1 && (d->big_endian != 0) != io_host_big())
    io_swap(v->data, hoct_volume_count(v), ts);
  io_geom g;
  io_geom_default(&g, sp);
  if ((st = io_finish(v, path, &g, opts, err))) goto fail;
  *out = v;
  return HOCT_OK;
fail:
  hoct_volume_free(v);
  return st;
}
