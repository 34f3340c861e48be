/* NIfTI-1 out (.nii, .nii.gz): the 348-byte header of niftilib's nifti1.h, 4 bytes of empty
 * extension flag, then the samples in the host's byte order (NIfTI readers detect the order
 * from sizeof_hdr), gzip-compressed as one stream for .nii.gz. Written atomically.
 *
 * Geometry: NIfTI's world space is RAS. An LPS volume is written with its first two world
 * rows negated (the same points, named in RAS); a RAS one as it is. Both go into the sform
 * (NIFTI_XFORM_SCANNER_ANAT) and, as a rotation with qfac, into the qform, which ITK and 3D
 * Slicer prefer. A volume of unknown space with the identity direction and a zero origin (a
 * raw file, a phantom) is written with pixdim only, which reads back as unknown space; one of
 * unknown space with another geometry has no such NIfTI form and is written as RAS
 * (NIFTI_XFORM_ALIGNED_ANAT), so it reads back with that space named. Header fields are
 * float32: geometry keeps about 7 significant digits. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include <nifti1.h>
#include <nifti1_io.h>
#include "io/io.h"
#include "util/alloc.h"

static short to_nifti(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return DT_UINT8;
  case HOCT_INT8: return DT_INT8;
  case HOCT_UINT16: return DT_UINT16;
  case HOCT_INT16: return DT_INT16;
  case HOCT_INT32: return DT_INT32;
  case HOCT_FLOAT32: return DT_FLOAT32;
  }
  return 0;
}

static void fill_header(const hoct_volume *v, nifti_1_header *h) {
  memset(h, 0, sizeof *h);
  h->sizeof_hdr = 348;
  h->dim[0] = 3;
  for (int a = 0; a < 3; a++) h->dim[a + 1] = (short)v->dims[a];
  for (int a = 4; a < 8; a++) h->dim[a] = 1;
  h->datatype = to_nifti(v->type);
  h->bitpix = (short)(8 * hoct_type_size(v->type));
  h->pixdim[0] = 1;
  for (int a = 0; a < 3; a++) h->pixdim[a + 1] = (float)v->spacing[a];
  for (int a = 4; a < 8; a++) h->pixdim[a] = 1;
  h->vox_offset = 352;
  h->xyzt_units = NIFTI_UNITS_MM;
  memcpy(h->magic, "n+1", 4);
  snprintf(h->descrip, sizeof h->descrip, "hoct");
  int plain = v->space == HOCT_SPACE_UNKNOWN;
  for (int r = 0; r < 3 && plain; r++) {
    if (v->origin[r] != 0) plain = 0;
    for (int c = 0; c < 3; c++)
      if (v->direction[r][c] != (r == c ? 1.0 : 0.0)) plain = 0;
  }
  if (plain) return; /* method 1: pixdim only, no space */
  double sgn[3] = {1, 1, 1};
  if (v->space == HOCT_SPACE_LPS) sgn[0] = sgn[1] = -1;
  float *row[3] = {h->srow_x, h->srow_y, h->srow_z};
  mat44 R;
  memset(&R, 0, sizeof R);
  for (int r = 0; r < 3; r++) {
    for (int c = 0; c < 3; c++) {
      row[r][c] = (float)(sgn[r] * v->direction[r][c] * v->spacing[c]);
      R.m[r][c] = row[r][c];
    }
    row[r][3] = (float)(sgn[r] * v->origin[r]);
    R.m[r][3] = row[r][3];
  }
  R.m[3][3] = 1;
  h->sform_code = v->space == HOCT_SPACE_UNKNOWN ? NIFTI_XFORM_ALIGNED_ANAT : NIFTI_XFORM_SCANNER_ANAT;
  /* A qform is a rotation: it cannot hold a sheared grid, and readers that prefer it (ITK,
   * where the sform is not orthonormal) would place the samples elsewhere. Only the sform
   * then. */
  double shear = 0;
  for (int a = 0; a < 3; a++)
    for (int b = a + 1; b < 3; b++) {
      double dot = 0;
      for (int r = 0; r < 3; r++) dot += v->direction[r][a] * v->direction[r][b];
      if (fabs(dot) > shear) shear = fabs(dot);
    }
  h->qform_code = shear > 1e-6 ? NIFTI_XFORM_UNKNOWN : h->sform_code;
  float qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac;
  nifti_mat44_to_quatern(R, &qb, &qc, &qd, &qx, &qy, &qz, &dx, &dy, &dz, &qfac);
  h->quatern_b = qb, h->quatern_c = qc, h->quatern_d = qd;
  h->qoffset_x = qx, h->qoffset_y = qy, h->qoffset_z = qz;
  h->pixdim[0] = qfac;
}

/* Writes n bytes to a, through the gzip stream zs when it is non-NULL. */
static hoct_status put(util_atomic *a, z_stream *zs, unsigned char *zout, size_t zcap,
                       const void *p, size_t n, int finish, hoct_error *err) {
  if (!zs) return n ? util_atomic_write(a, p, n, err) : HOCT_OK;
  zs->next_in = (unsigned char *)p;
  zs->avail_in = (uInt)n;
  int r;
  do {
    zs->next_out = zout;
    zs->avail_out = (uInt)zcap;
    r = deflate(zs, finish ? Z_FINISH : Z_NO_FLUSH);
    if (r == Z_STREAM_ERROR) return hoct_fail(err, HOCT_ERR_IO, "%s: zlib failed", a->target);
    hoct_status st = util_atomic_write(a, zout, zcap - zs->avail_out, err);
    if (st) return st;
  } while (zs->avail_out == 0 || (finish && r != Z_STREAM_END));
  return HOCT_OK;
}

hoct_status hoct_volume_write_nifti(const hoct_volume *vol, const char *path, hoct_error *err) {
  if (!path) return hoct_fail(err, HOCT_ERR_ARG, "hoct_volume_write_nifti: NULL path");
  if (!vol || !vol->data || !to_nifti(vol->type))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: no volume or unknown sample type", path);
  int64_t bytes;
  hoct_status st = io_check_dims(path, vol->dims, vol->type, &bytes, err);
  if (st) return st;
  for (int a = 0; a < 3; a++) {
    if (vol->dims[a] > 32767)
      return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %lld samples along axis %d: NIfTI-1 "
                       "holds at most 32767", path, (long long)vol->dims[a], a);
    if (!(vol->spacing[a] > 0) || !isfinite(vol->spacing[a]) || !isfinite(vol->origin[a]))
      return hoct_fail(err, HOCT_ERR_ARG, "%s: spacing and origin must be finite and the "
                       "spacing positive", path);
  }
  nifti_1_header h;
  fill_header(vol, &h);
  int gzip = io_ends_with(path, ".gz");
  const size_t zcap = 1 << 20;
  unsigned char *zout = NULL;
  z_stream zs;
  memset(&zs, 0, sizeof zs);
  if (gzip) {
    if (!(zout = util_malloc(zcap))) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
    if (deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
      free(zout);
      return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory: cannot start zlib", path);
    }
  }
  util_atomic a;
  if ((st = util_atomic_open(&a, path, err))) goto done;
  static const unsigned char ext[4] = {0, 0, 0, 0};
  z_stream *z = gzip ? &zs : NULL;
  st = put(&a, z, zout, zcap, &h, sizeof h, 0, err);
  if (!st) st = put(&a, z, zout, zcap, ext, 4, 0, err);
  const unsigned char *src = vol->data;
  const int64_t chunk = 1 << 24;
  for (int64_t off = 0; !st && off < bytes; off += chunk) {
    int64_t len = bytes - off < chunk ? bytes - off : chunk;
    st = put(&a, z, zout, zcap, src + off, (size_t)len, 0, err);
  }
  if (!st && gzip) st = put(&a, z, zout, zcap, NULL, 0, 1, err);
  if (st) util_atomic_abort(&a);
  else st = util_atomic_commit(&a, err);
done:
  if (gzip) deflateEnd(&zs);
  free(zout);
  return st;
}
