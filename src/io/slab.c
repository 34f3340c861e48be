/* The slab reader (hoct/slab.h): a volume file read a range of z-slices at a time.
 *
 * The header is each format's own header half (io_*_layout), so that what a slab read
 * accepts, and where it finds the samples, is what the whole-file reader does; the bytes go
 * through the same swap (io_swap), NIfTI scaling (io_scale) and float policy (io_fscan) as
 * there. Only the reading of the bytes differs: pread straight into the caller's buffer when
 * the samples are stored plain, or a zlib stream (io_zin) inflated forward and restarted
 * from its beginning for an earlier slab. */
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "hoct/slab.h"
#include "io/io.h"
#include "util/alloc.h"

/* The most read by one pread (Linux reads at most about 2 GiB per call). */
#define SLAB_CHUNK ((int64_t)64 << 20)
/* Bytes inflated at a time to skip to a slab's start. */
#define SLAB_SKIP ((int64_t)256 << 10)
/* The piece read at a time by the pass over every sample at open (in bytes of float32). */
#define SLAB_PASS ((int64_t)4 << 20)

struct hoct_slab_reader {
  char *path;
  io_layout l;
  hoct_volume info;     /* dims, the type of the slabs, geometry; no data */
  size_t ts_in;         /* size of a stored sample */
  int64_t slice_in;     /* bytes of a stored slice */
  int swap;             /* stored in the other byte order */
  int scale;            /* NIfTI scaling to apply (l.slope, l.inter) */
  int fill;             /* NaN read as lo (nan_as_min, and the file holds NaN) */
  float lo;
  int fd;               /* plain data: the data file, or -1 */
  FILE *fp;             /* compressed data */
  io_zin *z;
  int zok;              /* z is started and positioned (no error since) */
  unsigned char *skipbuf;
};

static void close_reader(hoct_slab_reader *r) {
  if (r->fd >= 0) close(r->fd);
  if (r->z) io_zin_end(r->z);
  if (r->fp) fclose(r->fp);
  free(r->z);
  free(r->skipbuf);
  io_layout_free(&r->l);
  free(r->path);
  free(r);
}

void hoct_slab_reader_close(hoct_slab_reader *r) {
  if (r) close_reader(r);
}

const hoct_volume *hoct_slab_reader_info(const hoct_slab_reader *r) { return &r->info; }

size_t hoct_slab_reader_slice_bytes(const hoct_slab_reader *r) {
  return (size_t)(r->info.dims[0] * r->info.dims[1]) * hoct_type_size(r->info.type);
}

/* Copies bytes [pos, pos + n) of the open data file into dst. pread, not mmap: the bytes
 * go to the caller's buffer either way, and a mapping adds a page fault per page and its
 * own resident pages (measured with bench_slabs: mmap + copy took 1.8 to 2.2 times the
 * whole-file read, pread 1.3 to 1.4 times, and 4 to 16 MiB less memory). */
static hoct_status read_plain(hoct_slab_reader *r, int64_t pos, int64_t n, unsigned char *dst,
                              hoct_error *err) {
  struct stat sb;
  if (fstat(r->fd, &sb) != 0)
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot read: %s", r->path, strerror(errno));
  if ((int64_t)sb.st_size < pos + n)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: the data file now holds %lld "
                     "bytes, the slab needs %lld (the file shrank since it was opened)",
                     r->path, (long long)sb.st_size, (long long)(pos + n));
  for (int64_t done = 0; done < n;) {
    int64_t at = pos + done, len = n - done < SLAB_CHUNK ? n - done : SLAB_CHUNK;
    ssize_t got = pread(r->fd, dst + done, (size_t)len, (off_t)at);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0)
      return hoct_fail(err, got < 0 ? HOCT_ERR_IO : HOCT_ERR_FORMAT,
                       "%s: %s at byte %lld of the data file", r->path,
                       got < 0 ? strerror(errno) : "truncated", (long long)at);
    done += got;
  }
  return HOCT_OK;
}

/* Positions the stream at byte `to` of the inflated data, restarting it when it is past. */
static hoct_status seek_stream(hoct_slab_reader *r, int64_t to, hoct_error *err) {
  hoct_status st;
  if (!r->zok || r->z->out > to) {
    io_zin_end(r->z);
    if (fseeko(r->fp, (off_t)r->l.offset, SEEK_SET) != 0)
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot seek: %s", r->path, strerror(errno));
    if ((st = io_zin_start(r->z, r->path, r->fp, err))) return st;
    r->zok = 1;
  }
  while (r->z->out < to) {
    int64_t k = to - r->z->out < SLAB_SKIP ? to - r->z->out : SLAB_SKIP;
    if ((st = io_zin_read(r->z, r->skipbuf, k, r->l.need, err))) return st;
  }
  return HOCT_OK;
}

/* Reads stored bytes [off, off + n) of the samples into dst, as they are in the file. */
static hoct_status read_stored(hoct_slab_reader *r, int64_t off, int64_t n, void *dst,
                               hoct_error *err) {
  if (!r->l.zlib) return read_plain(r, r->l.offset + off, n, dst, err);
  int64_t at = r->l.skip + off;
  hoct_status st = seek_stream(r, at, err);
  if (!st) st = io_zin_read(r->z, dst, n, r->l.need, err);
  /* the last byte is out: the stream must end here, and its checksum hold */
  if (!st && at + n == r->l.need) st = io_zin_finish(r->z, r->l.need, err);
  if (st) r->zok = 0;
  return st;
}

/* The m stored samples at dst become the result's: byte order, NIfTI scaling (widening in
 * place, from the end), NaN as the minimum. */
static void convert(const hoct_slab_reader *r, void *dst, int64_t m) {
  if (r->swap) io_swap(dst, m, r->ts_in);
  if (r->scale) io_scale(r->l.type, dst, r->info.type, dst, m, r->l.slope, r->l.inter);
  if (r->fill) io_nan_fill(dst, m, r->lo);
}

/* The pass over every sample that a float32 result needs (see hoct/slab.h): NIfTI's choice
 * of type, then the NaN/Inf policy on the values read. */
static hoct_status whole_pass(hoct_slab_reader *r, const hoct_read_opts *opts,
                              hoct_error *err) {
  int64_t total = r->l.bytes / (int64_t)r->ts_in, piece = SLAB_PASS / 4;
  float *buf = util_malloc((size_t)SLAB_PASS);
  if (!buf) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", r->path);
  int fits = r->l.type != HOCT_FLOAT32;
  io_fscan s;
  io_fscan_init(&s);
  hoct_status st = HOCT_OK;
  for (int64_t e = 0; e < total && !st; e += piece) {
    int64_t m = total - e < piece ? total - e : piece;
    if ((st = read_stored(r, e * (int64_t)r->ts_in, m * (int64_t)r->ts_in, buf, err))) break;
    if (r->swap) io_swap(buf, m, r->ts_in);
    if (fits) fits = io_scale_fits(r->l.type, buf, m, r->l.slope, r->l.inter);
    if (r->scale) io_scale(r->l.type, buf, HOCT_FLOAT32, buf, m, r->l.slope, r->l.inter);
    io_fscan_add(&s, buf, m, e, opts->nan_as_min);
  }
  free(buf);
  if (st) return st;
  if (r->scale && fits) return HOCT_OK; /* the stored type holds every scaled value */
  r->info.type = HOCT_FLOAT32;
  if ((st = io_fscan_check(&s, r->path, r->info.dims, opts->nan_as_min, err))) return st;
  r->fill = s.nnan > 0;
  r->lo = s.lo;
  return HOCT_OK;
}

hoct_status hoct_slab_reader_open(const char *path, const hoct_read_opts *opts,
                                  hoct_slab_reader **out, hoct_error *err) {
  static const hoct_read_opts defaults;
  if (out) *out = NULL;
  if (!path || !out) return hoct_fail(err, HOCT_ERR_ARG, "hoct_slab_reader_open: NULL argument");
  if (!opts) opts = &defaults;
  io_format f = io_format_of(path, opts);
  if (f == IO_FMT_UNKNOWN) return io_unknown_format(path, err);
  if (f == IO_FMT_DICOM_DIR || f == IO_FMT_DICOM_FILE)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: reading by slabs is not supported for "
                     "DICOM series yet (raw, NRRD, NIfTI, MetaImage and binary VTK are; read "
                     "it whole instead)", path);
  hoct_slab_reader *r = util_calloc(1, sizeof *r);
  if (!r) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  r->fd = -1;
  hoct_status st;
  if (!(r->path = util_strdup(path))) {
    free(r);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  }
  switch (f) {
  case IO_FMT_RAW: st = io_raw_layout(path, opts->raw, &r->l, err); break;
  case IO_FMT_NRRD: st = io_nrrd_layout(path, &r->l, err); break;
  case IO_FMT_NIFTI: st = io_nifti_layout(path, &r->l, err); break;
  case IO_FMT_VTK: st = io_vtk_layout(path, &r->l, err); break;
  default: st = io_meta_layout(path, &r->l, err); break;
  }
  if (st) goto fail;
  if (r->l.ascii) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: reading by slabs is not supported for "
                   "ASCII VTK files yet (binary VTK is; read it whole instead)", path);
    goto fail;
  }
  r->ts_in = hoct_type_size(r->l.type);
  r->slice_in = r->l.dims[0] * r->l.dims[1] * (int64_t)r->ts_in;
  r->swap = r->ts_in > 1 && r->l.big != io_host_big();
  r->scale = r->l.slope != 0;
  memcpy(r->info.dims, r->l.dims, sizeof r->info.dims);
  r->info.type = r->l.type;
  if ((st = io_geom_apply(&r->info, path, &r->l.g, err))) goto fail;

  if (r->l.zlib) {
    r->z = util_malloc(sizeof *r->z);
    r->skipbuf = util_malloc((size_t)SLAB_SKIP);
    if (!r->z || !r->skipbuf) {
      st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
      goto fail;
    }
    r->z->live = 0;
    if (!(r->fp = fopen(r->l.datapath, "rb"))) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot open %s: %s", path, r->l.datapath,
                     strerror(errno));
      goto fail;
    }
  } else {
    if ((r->fd = open(r->l.datapath, O_RDONLY | O_CLOEXEC)) < 0) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot open %s: %s", path, r->l.datapath,
                     strerror(errno));
      goto fail;
    }
    posix_fadvise(r->fd, 0, 0, POSIX_FADV_SEQUENTIAL); /* a hint: larger read-ahead */
  }
  if ((r->l.type == HOCT_FLOAT32 || r->scale) && (st = whole_pass(r, opts, err))) goto fail;
  *out = r;
  return HOCT_OK;
fail:
  close_reader(r);
  return st;
}

hoct_status hoct_slab_reader_read(hoct_slab_reader *r, int64_t z0, int64_t z1, void *dst,
                                  size_t cap, hoct_error *err) {
  if (!r || !dst) return hoct_fail(err, HOCT_ERR_ARG, "hoct_slab_reader_read: NULL argument");
  int64_t nz = r->info.dims[2];
  if (z0 < 0 || z1 > nz || z0 >= z1)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: slab [%lld, %lld) is not a range of the %lld "
                     "slices (0 <= z0 < z1 <= %lld)", r->path, (long long)z0, (long long)z1,
                     (long long)nz, (long long)nz);
  size_t need = (size_t)(z1 - z0) * hoct_slab_reader_slice_bytes(r);
  if (cap < need)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: slab [%lld, %lld) needs %zu bytes, the buffer "
                     "holds %zu", r->path, (long long)z0, (long long)z1, need, cap);
  hoct_status st = read_stored(r, z0 * r->slice_in, (z1 - z0) * r->slice_in, dst, err);
  if (st) return st;
  convert(r, dst, (z1 - z0) * r->l.dims[0] * r->l.dims[1]);
  return HOCT_OK;
}

hoct_status hoct_slab_reader_read_rows(hoct_slab_reader *r, int64_t z0, int64_t z1, int64_t y0,
                                       int64_t y1, void *dst, size_t stride, hoct_error *err) {
  if (!r || !dst) return hoct_fail(err, HOCT_ERR_ARG, "hoct_slab_reader_read_rows: NULL argument");
  const int64_t nx = r->info.dims[0], ny = r->info.dims[1], nz = r->info.dims[2];
  if (z0 < 0 || z1 > nz || z0 >= z1 || y0 < 0 || y1 > ny || y0 >= y1)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: rows [%lld, %lld) of slices [%lld, %lld) are not "
                     "in the %lld x %lld slices", r->path, (long long)y0, (long long)y1,
                     (long long)z0, (long long)z1, (long long)ny, (long long)nz);
  const int64_t rows_in = (int64_t)r->slice_in / ny; /* bytes of one stored row */
  if (stride < (size_t)((y1 - y0) * nx) * hoct_type_size(r->info.type))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: a stride of %zu bytes is less than the rows' bytes",
                     r->path, stride);
  for (int64_t z = z0; z < z1; z++) {
    unsigned char *d = (unsigned char *)dst + (size_t)(z - z0) * stride;
    hoct_status st = read_stored(r, z * r->slice_in + y0 * rows_in, (y1 - y0) * rows_in, d, err);
    if (st) return st;
    convert(r, d, (y1 - y0) * nx);
  }
  return HOCT_OK;
}

int hoct_slab_reader_compressed(const hoct_slab_reader *r) { return r && r->l.zlib; }
