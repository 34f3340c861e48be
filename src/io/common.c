/* The helpers every volume reader shares: file names, byte order, size bounds, bounded block
 * reads (plain or zlib/gzip), geometry and the NaN/Inf policy (declared in io/io.h). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>
#include "io/io.h"
#include "util/alloc.h"

int io_ends_with(const char *path, const char *ext) {
  size_t n = strlen(path), m = strlen(ext);
  if (m > n) return 0;
  for (size_t i = 0; i < m; i++)
    if (tolower((unsigned char)path[n - m + i]) != tolower((unsigned char)ext[i])) return 0;
  return 1;
}

char *io_sibling(const char *header, const char *rel) {
  const char *slash = strrchr(header, '/');
  size_t dirlen = (rel[0] == '/' || !slash) ? 0 : (size_t)(slash - header + 1);
  size_t n = strlen(rel);
  char *p = util_malloc(dirlen + n + 1);
  if (!p) return NULL;
  memcpy(p, header, dirlen);
  memcpy(p + dirlen, rel, n + 1);
  return p;
}

int io_host_big(void) {
  const uint16_t one = 1;
  unsigned char b;
  memcpy(&b, &one, 1);
  return b == 0;
}

void io_swap(void *data, int64_t n, size_t size) {
  unsigned char *p = data;
  if (size == 2) {
    for (int64_t i = 0; i < n; i++, p += 2) {
      unsigned char t = p[0]; p[0] = p[1]; p[1] = t;
    }
  } else if (size == 4) {
    for (int64_t i = 0; i < n; i++, p += 4) {
      unsigned char t = p[0]; p[0] = p[3]; p[3] = t;
      t = p[1]; p[1] = p[2]; p[2] = t;
    }
  }
}

void io_geom_default(io_geom *g, const double spacing[3]) {
  memset(g, 0, sizeof *g);
  for (int a = 0; a < 3; a++) g->axes[a][a] = spacing ? spacing[a] : 1;
  g->space = HOCT_SPACE_UNKNOWN;
}

hoct_status io_check_dims(const char *path, const int64_t dims[3], hoct_type type,
                               int64_t *bytes, hoct_error *err) {
  for (int a = 0; a < 3; a++)
    if (dims[a] < 2)
      return hoct_fail(err, HOCT_ERR_FORMAT,
                       "%s: dimensions %lld x %lld x %lld: every dimension must be at least 2",
                       path, (long long)dims[0], (long long)dims[1], (long long)dims[2]);
  int64_t n;
  if (!util_mul_ok(dims[0], dims[1], HOCT_MAX_SAMPLES, &n) ||
      !util_mul_ok(n, dims[2], HOCT_MAX_SAMPLES, &n))
    return hoct_fail(err, HOCT_ERR_FORMAT,
                     "%s: dimensions %lld x %lld x %lld: too many samples (more than 2^40)",
                     path, (long long)dims[0], (long long)dims[1], (long long)dims[2]);
  size_t ts = hoct_type_size(type);
  if (!util_mul_ok(n, (int64_t)ts, INT64_MAX, bytes) || (uint64_t)*bytes > SIZE_MAX)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: dimensions %lld x %lld x %lld: too large",
                     path, (long long)dims[0], (long long)dims[1], (long long)dims[2]);
  return HOCT_OK;
}

hoct_status io_file_size(const char *path, const char *what, int64_t *size,
                              hoct_error *err) {
  struct stat sb;
  if (stat(what, &sb) != 0) {
    if (strcmp(path, what) == 0)
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open data file %s: %s", path, what,
                     strerror(errno));
  }
  if (!S_ISREG(sb.st_mode)) {
    if (strcmp(path, what) == 0)
      return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open: not a regular file", path);
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open data file %s: not a regular file",
                     path, what);
  }
  *size = (int64_t)sb.st_size;
  return HOCT_OK;
}

hoct_status io_zin_start(io_zin *z, const char *path, FILE *fp, hoct_error *err) {
  memset(z, 0, sizeof *z);
  z->path = path;
  z->fp = fp;
  if (inflateInit2(&z->zs, 15 + 32) != Z_OK) /* +32: accept both zlib and gzip headers */
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: cannot start zlib", path);
  z->live = 1;
  return HOCT_OK;
}

void io_zin_end(io_zin *z) {
  if (z->live) inflateEnd(&z->zs);
  z->live = 0;
}

hoct_status io_zin_read(io_zin *z, void *dst_, int64_t n, int64_t need, hoct_error *err) {
  z_stream *zs = &z->zs;
  unsigned char *dst = dst_;
  int64_t done = 0;
  while (done < n) {
    if (zs->avail_in == 0) {
      size_t got = fread(z->in, 1, sizeof z->in, z->fp);
      if (got == 0)
        return hoct_fail(err, HOCT_ERR_FORMAT,
                         "%s: truncated: compressed data ends after %lld of %lld bytes",
                         z->path, (long long)z->out, (long long)need);
      zs->next_in = z->in;
      zs->avail_in = (uInt)got;
    }
    int64_t want = n - done;
    zs->next_out = dst + done;
    zs->avail_out = (uInt)(want > (1 << 30) ? (1 << 30) : want);
    uInt before = zs->avail_out;
    int r = inflate(zs, Z_NO_FLUSH);
    done += before - zs->avail_out;
    z->out += before - zs->avail_out;
    if (r == Z_STREAM_END) {
      if (done < n) {
        /* a gzip file may hold several members; go on with the next one */
        if (zs->avail_in == 0) {
          size_t got = fread(z->in, 1, sizeof z->in, z->fp);
          zs->next_in = z->in;
          zs->avail_in = (uInt)got;
        }
        if (zs->avail_in == 0 || inflateReset(zs) != Z_OK)
          return hoct_fail(err, HOCT_ERR_FORMAT,
                           "%s: truncated: compressed data holds %lld bytes, header needs %lld",
                           z->path, (long long)z->out, (long long)need);
      }
    } else if (r != Z_OK && r != Z_BUF_ERROR) {
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: corrupt compressed data: %s", z->path,
                       zs->msg ? zs->msg : "zlib error");
    } else if (r == Z_BUF_ERROR && zs->avail_in != 0 && before == zs->avail_out) {
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: corrupt compressed data", z->path);
    }
  }
  return HOCT_OK;
}

hoct_status io_zin_finish(io_zin *z, int64_t need, hoct_error *err) {
  z_stream *zs = &z->zs;
  for (;;) {
    unsigned char extra[64];
    zs->next_out = extra;
    zs->avail_out = sizeof extra;
    int r = inflate(zs, Z_NO_FLUSH);
    if (zs->avail_out != sizeof extra) {
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: data size mismatch: compressed data holds "
                       "more than the %lld bytes the header needs", z->path, (long long)need);
    } else if (r == Z_STREAM_END) {
      /* another gzip member may follow, which gzread would read as more data: it must hold
       * none. Other bytes after the stream are ignored, as gzread ignores them. */
      if (zs->avail_in < 2) {
        size_t keep = zs->avail_in;
        if (keep) z->in[0] = zs->next_in[0];
        size_t got = fread(z->in + keep, 1, sizeof z->in - keep, z->fp);
        zs->next_in = z->in;
        zs->avail_in = (uInt)(keep + got);
      }
      if (zs->avail_in < 2 || zs->next_in[0] != 0x1f || zs->next_in[1] != 0x8b) return HOCT_OK;
      if (inflateReset(zs) != Z_OK)
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: corrupt compressed data", z->path);
    } else if (r == Z_BUF_ERROR || (r == Z_OK && zs->avail_in == 0)) {
      size_t got = fread(z->in, 1, sizeof z->in, z->fp);
      if (got == 0)
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: compressed data ends before "
                         "its checksum", z->path);
      zs->next_in = z->in;
      zs->avail_in = (uInt)got;
    } else if (r != Z_OK) {
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: corrupt compressed data: %s", z->path,
                       zs->msg ? zs->msg : "zlib error");
    }
  }
}

/* Inflates a zlib or gzip stream from fp into dst: n bytes, then the stream's end. */
static hoct_status inflate_into(const char *path, FILE *fp, unsigned char *dst, int64_t n,
                                hoct_error *err) {
  io_zin *z = util_malloc(sizeof *z);
  if (!z) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  hoct_status st = io_zin_start(z, path, fp, err);
  if (!st) st = io_zin_read(z, dst, n, n, err);
  /* all samples are out: the stream must end here, with its checksum */
  if (!st) st = io_zin_finish(z, n, err);
  io_zin_end(z);
  free(z);
  return st;
}

hoct_status io_read_block(const char *path, const char *datapath, int64_t offset,
                               int zlib, void *dst, int64_t n, hoct_error *err) {
  int64_t fsize;
  hoct_status st = io_file_size(path, datapath, &fsize, err);
  if (st) return st;
  const char *dname = strcmp(path, datapath) == 0 ? "file" : "data file";
  if (offset < 0 || offset > fsize)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: data starts at byte %lld of a %s "
                     "of %lld bytes", path, (long long)offset, dname, (long long)fsize);
  if (!zlib && fsize - offset < n)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %s holds %lld bytes of data, "
                     "header needs %lld", path, dname, (long long)(fsize - offset),
                     (long long)n);
  if (zlib && IO_MAX_INFLATE(fsize - offset) < n)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %lld compressed bytes cannot hold "
                     "the %lld bytes the header needs", path, (long long)(fsize - offset),
                     (long long)n);
  FILE *fp = fopen(datapath, "rb");
  if (!fp)
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open %s: %s", path, datapath,
                     strerror(errno));
  if (fseeko(fp, (off_t)offset, SEEK_SET) != 0) {
    fclose(fp);
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot seek: %s", path, strerror(errno));
  }
  if (zlib) {
    st = inflate_into(path, fp, dst, n, err);
  } else {
    unsigned char *p = dst;
    int64_t done = 0;
    while (done < n) {
      size_t want = (size_t)((n - done) > (1 << 26) ? (1 << 26) : (n - done));
      size_t got = fread(p + done, 1, want, fp);
      done += (int64_t)got;
      if (got < want) {
        st = hoct_fail(err, ferror(fp) ? HOCT_ERR_IO : HOCT_ERR_FORMAT,
                       "%s: truncated: read %lld of %lld bytes of data", path,
                       (long long)done, (long long)n);
        break;
      }
    }
  }
  fclose(fp);
  return st;
}

hoct_status io_geom_apply(hoct_volume *v, const char *path, const io_geom *g,
                          hoct_error *err) {
  for (int a = 0; a < 3; a++) {
    for (int r = 0; r < 3; r++)
      if (!isfinite(g->axes[a][r]))
        return hoct_fail(err, HOCT_ERR_FORMAT,
                         "%s: spacing or direction of axis %d is not a finite number", path, a);
    /* the norm without squares that overflow (a spacing of 1e308 is not zero) */
    double s = hypot(hypot(g->axes[a][0], g->axes[a][1]), g->axes[a][2]);
    if (!(s > 0))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: spacing of axis %d is zero", path, a);
    if (!(s <= IO_MAX_SPACING))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: spacing of axis %d is %g, larger than %g",
                       path, a, s, IO_MAX_SPACING);
    v->spacing[a] = s;
    for (int r = 0; r < 3; r++) v->direction[r][a] = g->axes[a][r] / s;
    if (!isfinite(g->origin[a]))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: origin is not finite", path);
    v->origin[a] = g->origin[a];
  }
  const double(*d)[3] = (const double(*)[3])v->direction;
  double det = d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1]) -
               d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0]) +
               d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0]);
  if (fabs(det) < 1e-6)
    return hoct_fail(err, HOCT_ERR_FORMAT,
                     "%s: axis directions are degenerate (two axes are parallel)", path);
  v->space = g->space;
  return HOCT_OK;
}

void io_fscan_init(io_fscan *s) {
  memset(s, 0, sizeof *s);
  s->first = -1;
  s->lo = INFINITY;
}

void io_fscan_add(io_fscan *s, const float *p, int64_t n, int64_t base, int nan_as_min) {
  for (int64_t i = 0; i < n; i++) {
    if (isnan(p[i])) {
      s->nnan++;
      if (s->first < 0 && !nan_as_min) s->first = base + i, s->first_nan = 1;
    } else if (isinf(p[i])) {
      s->ninf++;
      if (s->first < 0) s->first = base + i, s->first_nan = 0;
    } else if (p[i] < s->lo) {
      s->lo = p[i];
    }
  }
}

hoct_status io_fscan_check(const io_fscan *s, const char *path, const int64_t dims[3],
                           int nan_as_min, hoct_error *err) {
  if (s->first >= 0) {
    int64_t nx = dims[0], ny = dims[1];
    long long fi = s->first % nx, fj = (s->first / nx) % ny, fk = s->first / nx / ny;
    if (nan_as_min)
      return hoct_fail(err, HOCT_ERR_DATA,
                       "%s: float data holds %lld Inf samples, the first at (%lld, %lld, %lld) "
                       "(Inf is rejected even with NaN read as the minimum)",
                       path, (long long)s->ninf, fi, fj, fk);
    return hoct_fail(err, HOCT_ERR_DATA,
                     "%s: float data holds %lld NaN and %lld Inf samples; the first, at "
                     "(%lld, %lld, %lld), is %s", path, (long long)s->nnan, (long long)s->ninf,
                     fi, fj, fk, s->first_nan ? "NaN" : "Inf");
  }
  if (s->nnan && s->lo == INFINITY)
    return hoct_fail(err, HOCT_ERR_DATA,
                     "%s: float data holds only NaN samples (%lld): no finite minimum", path,
                     (long long)s->nnan);
  return HOCT_OK;
}

void io_nan_fill(float *p, int64_t n, float lo) {
  for (int64_t i = 0; i < n; i++)
    if (isnan(p[i])) p[i] = lo;
}

hoct_status io_finish(hoct_volume *v, const char *path, const io_geom *g,
                      const hoct_read_opts *opts, hoct_error *err) {
  hoct_status st = io_geom_apply(v, path, g, err);
  if (st || v->type != HOCT_FLOAT32) return st;
  io_fscan s;
  io_fscan_init(&s);
  io_fscan_add(&s, v->data, hoct_volume_count(v), 0, opts->nan_as_min);
  if ((st = io_fscan_check(&s, path, v->dims, opts->nan_as_min, err))) return st;
  if (s.nnan) io_nan_fill(v->data, hoct_volume_count(v), s.lo);
  return HOCT_OK;
}

void io_layout_free(io_layout *l) {
  free(l->datapath);
  l->datapath = NULL;
}

hoct_status io_read_layout(const char *path, io_layout *l, const hoct_read_opts *opts,
                           hoct_volume **out, hoct_error *err) {
  hoct_volume *v = NULL;
  hoct_status st = hoct_volume_create(l->dims, l->type, &v, err);
  if (!st)
    st = io_read_block(path, l->datapath, l->offset, l->zlib, v->data,
                       l->bytes, err);
  size_t ts = hoct_type_size(l->type);
  if (!st && ts > 1 && l->big != io_host_big()) io_swap(v->data, hoct_volume_count(v), ts);
  if (!st) st = io_finish(v, path, &l->g, opts, err);
  io_layout_free(l);
  if (st) {
    hoct_volume_free(v);
    return st;
  }
  *out = v;
  return HOCT_OK;
}
