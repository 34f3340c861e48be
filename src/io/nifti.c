/* NIfTI-1 in (.nii, .nii.gz).
 *
 * The 348-byte header is parsed here with niftilib's nifti_1_header struct (nifti1.h), and
 * the data read with zlib's gz* functions (which read plain and gzip files alike); from
 * niftilib proper only nifti_datatype_string is used, to name a type we do not read. Why
 * not nifti_image_read:
 *  - it computes the qform and sform matrices in float (mat44 is float[4][4]), so the
 *    geometry would differ from the header's values by up to 1e-7 relative; we keep doubles;
 *  - it prints to stderr even at debug level 0 (nifti_set_debug_level(0), itself a
 *    process-wide setting): with niftilib 2.1 (Debian 12) a bad datatype or a negative dim
 *    gives "** ERROR: nifti_convert_nhdr2nim: bad datatype" on stderr, and the library must
 *    never print;
 *  - it allocates the data from the header's dims before it knows how much the file holds
 *    (tests/bad/nii_huge.nii makes it ask malloc for 70 TB).
 * Every field we use is validated before anything is allocated: dims, datatype, bitpix,
 * vox_offset against the file size (for .gz, against what the compressed size can hold).
 *
 * Geometry: sform when sform_code > 0, else qform when qform_code > 0 (both RAS, by the
 * standard), else pixdim alone, with zero origin and unknown space (the standard calls that
 * method "not for anything but Analyze compatibility": it has no orientation). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include <nifti1.h>
#include <nifti1_io.h>
#include "io/io.h"
#include "util/alloc.h"

static void swap2(void *p) { io_swap(p, 1, 2); }
static void swap4(void *p) { io_swap(p, 1, 4); }

static void swap_header(nifti_1_header *h) {
  swap4(&h->sizeof_hdr);
  for (int i = 0; i < 8; i++) swap2(&h->dim[i]);
  swap2(&h->datatype);
  swap2(&h->bitpix);
  for (int i = 0; i < 8; i++) swap4(&h->pixdim[i]);
  swap4(&h->vox_offset);
  swap4(&h->scl_slope);
  swap4(&h->scl_inter);
  swap2(&h->qform_code);
  swap2(&h->sform_code);
  swap4(&h->quatern_b); swap4(&h->quatern_c); swap4(&h->quatern_d);
  swap4(&h->qoffset_x); swap4(&h->qoffset_y); swap4(&h->qoffset_z);
  for (int i = 0; i < 4; i++) {
    swap4(&h->srow_x[i]); swap4(&h->srow_y[i]); swap4(&h->srow_z[i]);
  }
}

static hoct_type from_nifti(int dt) {
  switch (dt) {
  case DT_UINT8: return HOCT_UINT8;
  case DT_INT8: return HOCT_INT8;
  case DT_UINT16: return HOCT_UINT16;
  case DT_INT16: return HOCT_INT16;
  case DT_INT32: return HOCT_INT32;
  case DT_FLOAT32: return HOCT_FLOAT32;
  }
  return (hoct_type)0;
}

/* Reads exactly n bytes; returns 0 when the stream ends early or is corrupt. */
static int gz_read_all(gzFile gz, void *dst, int64_t n) {
  unsigned char *p = dst;
  while (n > 0) {
    unsigned want = (unsigned)(n > (1 << 30) ? (1 << 30) : n);
    int got = gzread(gz, p, want);
    if (got <= 0) return 0;
    p += got;
    n -= got;
  }
  return 1;
}

/* Rotation from the quaternion (b, c, d), a = sqrt(1 - b^2 - c^2 - d^2), as the NIfTI-1
 * standard defines it (method 2), in double. */
static void quatern_axes(const nifti_1_header *h, io_geom *g) {
  double b = h->quatern_b, c = h->quatern_c, d = h->quatern_d;
  double a = 1.0 - (b * b + c * c + d * d);
  if (a < 1e-7) { /* not a unit quaternion: take (b, c, d) as the axis of a 180° turn */
    double s = sqrt(b * b + c * c + d * d);
    if (s > 0) { b /= s; c /= s; d /= s; }
    a = 0;
  } else {
    a = sqrt(a);
  }
  double R[3][3] = {
    {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
    {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
    {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
  double qfac = h->pixdim[0] < 0 ? -1 : 1;
  double zoom[3] = {h->pixdim[1], h->pixdim[2], h->pixdim[3] * qfac};
  for (int ax = 0; ax < 3; ax++)
    for (int r = 0; r < 3; r++) g->axes[ax][r] = R[r][ax] * zoom[ax];
  g->origin[0] = h->qoffset_x;
  g->origin[1] = h->qoffset_y;
  g->origin[2] = h->qoffset_z;
  g->space = HOCT_SPACE_RAS;
}

#define IO_CAT2(a, b) a##_##b
#define IO_CAT(a, b) IO_CAT2(a, b)
#define NAME(f) IO_CAT(f, T)
#define T uint8_t
#include "io/scale_tmpl.h"
#define T int8_t
#include "io/scale_tmpl.h"
#define T uint16_t
#include "io/scale_tmpl.h"
#define T int16_t
#include "io/scale_tmpl.h"
#define T int32_t
#include "io/scale_tmpl.h"
#define T float
#define SCALE_FLOAT
#include "io/scale_tmpl.h"
#undef NAME

int io_scale_fits(hoct_type t, const void *src, int64_t n, double slope, double inter) {
  double lo = hoct_type_min(t), hi = hoct_type_max(t);
  switch (t) {
  case HOCT_UINT8: return fits_uint8_t(src, n, slope, inter, lo, hi);
  case HOCT_INT8: return fits_int8_t(src, n, slope, inter, lo, hi);
  case HOCT_UINT16: return fits_uint16_t(src, n, slope, inter, lo, hi);
  case HOCT_INT16: return fits_int16_t(src, n, slope, inter, lo, hi);
  case HOCT_INT32: return fits_int32_t(src, n, slope, inter, lo, hi);
  case HOCT_FLOAT32: return 0; /* float data stays float */
  }
  return 0;
}

void io_scale(hoct_type from, const void *src, hoct_type to, void *dst, int64_t n,
              double slope, double inter) {
  if (to == from) {
    switch (from) {
    case HOCT_UINT8: scale_same_uint8_t(src, dst, n, slope, inter); break;
    case HOCT_INT8: scale_same_int8_t(src, dst, n, slope, inter); break;
    case HOCT_UINT16: scale_same_uint16_t(src, dst, n, slope, inter); break;
    case HOCT_INT16: scale_same_int16_t(src, dst, n, slope, inter); break;
    case HOCT_INT32: scale_same_int32_t(src, dst, n, slope, inter); break;
    case HOCT_FLOAT32: scale_same_float(src, dst, n, slope, inter); break;
    }
    return;
  }
  switch (from) {
  case HOCT_UINT8: scale_float_uint8_t(src, dst, n, slope, inter); break;
  case HOCT_INT8: scale_float_int8_t(src, dst, n, slope, inter); break;
  case HOCT_UINT16: scale_float_uint16_t(src, dst, n, slope, inter); break;
  case HOCT_INT16: scale_float_int16_t(src, dst, n, slope, inter); break;
  case HOCT_INT32: scale_float_int32_t(src, dst, n, slope, inter); break;
  case HOCT_FLOAT32: scale_float_float(src, dst, n, slope, inter); break;
  }
}

/* Applies scl_slope / scl_inter: in place when every scaled value is an integer the stored
 * type holds, else into a new float32 volume that replaces *vp. */
static hoct_status apply_scaling(hoct_volume **vp, const char *path, double slope,
                                 double inter, hoct_error *err) {
  hoct_volume *v = *vp;
  int64_t n = hoct_volume_count(v);
  if (v->type == HOCT_FLOAT32 || io_scale_fits(v->type, v->data, n, slope, inter)) {
    io_scale(v->type, v->data, v->type, v->data, n, slope, inter);
    return HOCT_OK;
  }
  hoct_volume *w;
  hoct_status st = hoct_volume_create(v->dims, HOCT_FLOAT32, &w, err);
  if (st) {
    if (st == HOCT_ERR_NOMEM) return hoct_fail(err, st, "%s: out of memory for scaled data", path);
    return st;
  }
  io_scale(v->type, v->data, HOCT_FLOAT32, w->data, n, slope, inter);
  hoct_volume_free(v);
  *vp = w;
  return HOCT_OK;
}

hoct_status io_nifti_layout(const char *path, io_layout *l, hoct_error *err) {
  memset(l, 0, sizeof *l);
  int64_t fsize;
  hoct_status st = io_file_size(path, path, &fsize, err);
  if (st) return st;
  int gzipped = 0;
  {
    FILE *fp = fopen(path, "rb");
    unsigned char m[2] = {0, 0};
    if (!fp) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open", path);
    gzipped = fread(m, 1, 2, fp) == 2 && m[0] == 0x1f && m[1] == 0x8b;
    fclose(fp);
  }
  gzFile gz = gzopen(path, "rb");
  if (!gz) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open", path);
  nifti_1_header h;
  if (!gz_read_all(gz, &h, (int64_t)sizeof h)) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: shorter than the 348-byte NIfTI-1 "
                   "header", path);
    goto done;
  }
  int swapped = 0;
  if (h.sizeof_hdr != 348) {
    int32_t s = h.sizeof_hdr;
    swap4(&s);
    if (s == 348) {
      swapped = 1;
      swap_header(&h);
    } else if (h.sizeof_hdr == 540 || s == 540) {
      st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: NIfTI-2 files are not supported", path);
      goto done;
    } else {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a NIfTI-1 file (sizeof_hdr is %d, not 348)",
                     path, (int)h.sizeof_hdr);
      goto done;
    }
  }
  if (memcmp(h.magic, "n+1", 4) != 0) {
    if (memcmp(h.magic, "ni1", 4) == 0)
      st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: a .hdr/.img pair header: hoct reads "
                     "single-file NIfTI (.nii)", path);
    else
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a NIfTI-1 file (bad magic)", path);
    goto done;
  }
  if (h.dim[0] < 3 || h.dim[0] > 7) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: dimension %d: hoct reads 3-dimensional volumes",
                   path, h.dim[0]);
    goto done;
  }
  for (int i = 4; i <= h.dim[0]; i++)
    if (h.dim[i] != 1) {
      st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: dimension %d: axis %d has %d samples; "
                     "hoct reads 3-dimensional volumes", path, h.dim[0], i, h.dim[i]);
      goto done;
    }
  hoct_type type = from_nifti(h.datatype);
  if (!type) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: unsupported type %s (datatype %d; hoct "
                   "reads uint8, int8, uint16, int16, int32, float32)", path,
                   nifti_datatype_string(h.datatype), h.datatype);
    goto done;
  }
  if (h.bitpix != (short)(8 * hoct_type_size(type))) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: bitpix %d does not match the type %s", path,
                   h.bitpix, hoct_type_name(type));
    goto done;
  }
  int64_t dims[3] = {h.dim[1], h.dim[2], h.dim[3]}, bytes;
  if ((st = io_check_dims(path, dims, type, &bytes, err))) goto done;
  double off = h.vox_offset;
  if (!isfinite(off) || off < 352 || off != floor(off)) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: bad vox_offset %g (must be a whole number of "
                   "bytes, at least 352)", path, off);
    goto done;
  }
  /* the extensions before vox_offset are skipped, never allocated; bound them by the file */
  if (off > (double)(gzipped ? IO_MAX_INFLATE(fsize) : fsize)) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: vox_offset %.0f lies beyond the end of the "
                   "file (%lld bytes%s)", path, off, (long long)fsize,
                   gzipped ? " compressed" : "");
    goto done;
  }
  int64_t need = (int64_t)off + bytes;
  if (!gzipped && fsize != need) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: file holds %lld bytes, header needs %lld",
                   path, fsize < need ? "truncated" : "data size mismatch", (long long)fsize,
                   (long long)need);
    goto done;
  }
  if (gzipped && IO_MAX_INFLATE(fsize) < need) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %lld compressed bytes cannot hold "
                   "the %lld bytes the header needs", path, (long long)fsize, (long long)need);
    goto done;
  }
  if (!(l->datapath = util_strdup(path))) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
    goto done;
  }
  memcpy(l->dims, dims, sizeof l->dims);
  l->type = type;
  l->bytes = bytes;
  l->zlib = gzipped;
  l->offset = gzipped ? 0 : (int64_t)off;
  l->skip = gzipped ? (int64_t)off : 0;
  l->need = l->skip + bytes;
  l->big = swapped ? !io_host_big() : io_host_big();
  io_geom *g = &l->g;
  io_geom_default(g, NULL);
  if (h.sform_code > 0) {
    const float *row[3] = {h.srow_x, h.srow_y, h.srow_z};
    for (int r = 0; r < 3; r++) {
      for (int a = 0; a < 3; a++) g->axes[a][r] = row[r][a];
      g->origin[r] = row[r][3];
    }
    g->space = HOCT_SPACE_RAS;
  } else if (h.qform_code > 0) {
    quatern_axes(&h, g);
  } else {
    for (int a = 0; a < 3; a++) g->axes[a][a] = h.pixdim[a + 1];
  }
  double slope = h.scl_slope, inter = h.scl_inter;
  if (!isfinite(inter)) inter = 0;
  if (slope != 0 && isfinite(slope) && !(slope == 1 && inter == 0)) {
    l->slope = slope;
    l->inter = inter;
  }
done:
  gzclose(gz);
  if (st) io_layout_free(l);
  return st;
}

hoct_status io_read_nifti(const char *path, const hoct_read_opts *opts,
                          hoct_volume **out, hoct_error *err) {
  io_layout l;
  hoct_status st = io_nifti_layout(path, &l, err);
  if (st) return st;
  hoct_volume *v = NULL;
  gzFile gz = gzopen(path, "rb");
  if (!gz) {
    st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot open", path);
    goto done;
  }
  /* skip the header and the extensions up to vox_offset */
  {
    int64_t skip = l.zlib ? l.skip : l.offset;
    unsigned char junk[4096];
    while (skip > 0) {
      int64_t k = skip > (int64_t)sizeof junk ? (int64_t)sizeof junk : skip;
      if (!gz_read_all(gz, junk, k)) {
        st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: ends before vox_offset", path);
        goto done;
      }
      skip -= k;
    }
  }
  if ((st = hoct_volume_create(l.dims, l.type, &v, err))) goto done;
  if (!gz_read_all(gz, v->data, l.bytes)) {
    int zerr = 0;
    const char *zm = gzerror(gz, &zerr);
    if (zerr != Z_OK && zerr != Z_BUF_ERROR)
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated or corrupt compressed data: %s",
                     path, zm ? zm : "zlib error");
    else
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: the data ends before the %lld "
                     "bytes the header needs", path, (long long)l.bytes);
    goto done;
  }
  if (l.zlib) { /* the stream must end here, and its checksum hold */
    unsigned char extra;
    int got = gzread(gz, &extra, 1), zerr = Z_OK;
    if (got == 0) gzerror(gz, &zerr); /* Z_BUF_ERROR: the file ends inside the stream */
    if (got != 0 || zerr != Z_OK) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, got > 0 ? "%s: data size mismatch: more data than the "
                     "%lld bytes the header needs" : "%s: truncated or corrupt compressed data "
                     "after %lld bytes of samples", path, (long long)l.bytes);
      goto done;
    }
  }
  size_t ts = hoct_type_size(l.type);
  if (ts > 1 && l.big != io_host_big()) io_swap(v->data, hoct_volume_count(v), ts);
  if (l.slope != 0 && (st = apply_scaling(&v, path, l.slope, l.inter, err))) goto done;
  if ((st = io_finish(v, path, &l.g, opts, err))) goto done;
  *out = v;
  v = NULL;
done:
  hoct_volume_free(v);
  if (gz) gzclose(gz);
  io_layout_free(&l);
  return st;
}
