/* fuzz_volume.c: the volume readers, one target per format, chosen at compile time by
 * FUZZ_FORMAT (fuzz/CMakeLists.txt builds this file once per format):
 *   1 nrrd   the input is an attached .nrrd
 *   2 nhdr   detached NRRD: u16 (little-endian) header length h, then h bytes of .nhdr, then
 *            the data file, written beside it as in.raw (seeds say "data file: in.raw")
 *   3 nii    the input is a .nii
 *   4 niigz  first byte bit 0 set: the rest is written as it is to a .nii.gz (the gzip layer
 *            is fuzzed); clear: the rest is a .nii that the target gzips (the header is)
 *   5 mha    the input is a .mha
 *   6 vtk    the input is a legacy .vtk
 *   7 raw    8 bytes of description (dims 2..17 each, type, big-endian, offset 0..15,
 *            nan_as_min), then the file
 * Whatever is read, every sample is touched and the geometry checked for what the API
 * promises (dims >= 2, finite positive spacing); the slab reader must agree with the whole
 * read (read_slabs); a broken promise abort()s. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "fuzz_util.h"
#include "hoct/slab.h"
#include "hoct/volume.h"

#ifndef FUZZ_FORMAT
#error "define FUZZ_FORMAT"
#endif

static void check(const hoct_volume *v) {
  int64_t n = 1;
  for (int a = 0; a < 3; a++) {
    if (v->dims[a] < 2) abort();
    n *= v->dims[a];
    if (!(v->spacing[a] > 0) || !isfinite(v->spacing[a])) abort();
  }
  if (n != hoct_volume_count(v) || hoct_type_size(v->type) == 0) abort();
  double lo, hi;
  hoct_volume_range(v, &lo, &hi);
  if (!(lo <= hi)) abort();
  if (v->type == HOCT_FLOAT32) {
    const float *f = v->data;
    for (int64_t i = 0; i < n; i++)
      if (!isfinite(f[i])) abort(); /* NaN and Inf are refused or, nan_as_min, replaced */
  }
}

/* The slab reader on the same file: it reads every slab, backwards then forwards in slabs
 * of 3 slices, exactly as the whole read did (v), or fails where the whole read failed
 * (v NULL); one that accepts what the whole read refused, or reads other bytes, abort()s.
 * ASCII VTK is not read by slabs. */
static void read_slabs(const char *path, const hoct_read_opts *opts, const hoct_volume *v) {
  hoct_slab_reader *r = NULL;
  hoct_error err;
  hoct_status st = hoct_slab_reader_open(path, opts, &r, &err);
  if (st == HOCT_ERR_UNSUPPORTED && strstr(err.msg, "ASCII VTK")) return;
  if (st) {
    if (v || r) abort();
    return;
  }
  const hoct_volume *inf = hoct_slab_reader_info(r);
  size_t sb = hoct_slab_reader_slice_bytes(r);
  int64_t nz = inf->dims[2];
  unsigned char *buf = malloc(sb * 3);
  for (int pass = 0; pass < 2 && !st && buf; pass++)
    for (int64_t i = 0; i < (nz + 2) / 3 && !st; i++) {
      int64_t z0 = 3 * (pass ? i : (nz + 2) / 3 - 1 - i), z1 = z0 + 3 > nz ? nz : z0 + 3;
      st = hoct_slab_reader_read(r, z0, z1, buf, sb * 3, &err);
      if (!st && v && (inf->type != v->type || memcmp(inf->dims, v->dims, sizeof v->dims) ||
                       memcmp(buf, (const unsigned char *)v->data + sb * (size_t)z0,
                              sb * (size_t)(z1 - z0))))
        abort();
    }
  if (!st && !v) abort(); /* accepted what the whole read refused */
  if (st && v) abort();
  free(buf);
  hoct_slab_reader_close(r);
}

static void read_one(const char *path, const hoct_read_opts *opts) {
  hoct_volume *v = NULL;
  hoct_error err;
  hoct_status st = hoct_volume_read(path, opts, &v, &err);
  if (st == HOCT_OK) {
    if (!v) abort();
    check(v);
  } else if (v) {
    abort(); /* on failure *out is NULL */
  }
  read_slabs(path, opts, v);
  hoct_volume_free(v);
}

#if FUZZ_FORMAT == 4
static int write_gz(const char *path, const uint8_t *d, size_t n) {
  gzFile g = gzopen(path, "wb1");
  if (!g) return -1;
  int bad = n && gzwrite(g, d, (unsigned)n) != (int)n;
  return (gzclose(g) != Z_OK || bad) ? -1 : 0;
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > (1u << 20)) return 0;
#if FUZZ_FORMAT == 1 || FUZZ_FORMAT == 3 || FUZZ_FORMAT == 5 || FUZZ_FORMAT == 6
  static const char *const name[] = {"", "in.nrrd", "", "in.nii", "", "in.mha", "in.vtk"};
  const char *p = fuzz_path(name[FUZZ_FORMAT]);
  if (!p || fuzz_write(p, data, size)) return 0;
  read_one(p, NULL);
#elif FUZZ_FORMAT == 2
  fuzz_in in = {data, size, 0};
  size_t h = fuzz_u16(&in);
  if (h > size - in.pos) h = size - in.pos;
  const char *hp = fuzz_path("in.nhdr"), *dp = fuzz_path("in.raw");
  if (!hp || !dp || fuzz_write(hp, data + in.pos, h) ||
      fuzz_write(dp, data + in.pos + h, size - in.pos - h))
    return 0;
  read_one(hp, NULL);
#elif FUZZ_FORMAT == 4
  if (size < 1) return 0;
  const char *p = fuzz_path("in.nii.gz");
  if (!p) return 0;
  int w = (data[0] & 1) ? fuzz_write(p, data + 1, size - 1) : write_gz(p, data + 1, size - 1);
  if (w) return 0;
  read_one(p, NULL);
#elif FUZZ_FORMAT == 7
  fuzz_in in = {data, size, 0};
  hoct_raw_desc d;
  memset(&d, 0, sizeof d);
  for (int a = 0; a < 3; a++) d.dims[a] = 2 + fuzz_u8(&in) % 16;
  static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16, HOCT_INT32,
                                    HOCT_FLOAT32, (hoct_type)0, (hoct_type)9};
  d.type = types[fuzz_u8(&in) % 8];
  uint8_t flags = fuzz_u8(&in);
  d.big_endian = flags & 1;
  d.offset = fuzz_u8(&in) % 16;
  uint8_t sp = fuzz_u8(&in);
  for (int a = 0; a < 3; a++) d.spacing[a] = (sp >> (2 * a) & 3) * 0.5; /* 0 means 1 */
  fuzz_u8(&in);
  hoct_read_opts o = {.raw = &d, .nan_as_min = (flags >> 1) & 1};
  const char *p = fuzz_path("in.raw");
  if (!p || fuzz_write(p, data + in.pos, size - in.pos)) return 0;
  read_one(p, &o);
#else
#error "unknown FUZZ_FORMAT"
#endif
  return 0;
}
