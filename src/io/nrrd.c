/* NRRD in (through Teem's nrrd library) and out (written here).
 *
 * Teem parses the header (nrrdLoad with skipData: it allocates nothing for the samples):
 * every field's syntax and meaning (sizes, type, encoding, endian, space, space directions,
 * space origin, spacings, data file, line and byte skip) is Teem's. Its errors come through
 * biff; the innermost line goes into our message and the text is freed. The sizes are then
 * checked against HOCT_MAX_SAMPLES and the size of the data file, and the samples read here
 * (raw, or gzip through zlib, both endians), because Teem's gzip reader leaks its stream
 * state on corrupt data and would need a second copy of the samples. A pre-scan of our own
 * bounds the header (Teem would otherwise grow its line buffer over a binary file) and
 * checks the magic, so that Teem's other formats (PNG, VTK, plain text) are not read under a
 * .nrrd name.
 *
 * Writing is done here rather than with nrrdSave so that it goes through util_atomic (temp
 * file + fsync + rename): header, then raw or gzip (zlib) data. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>
#include <teem/nrrd.h>
#include "io/io.h"
#include "util/alloc.h"

/* Teem reports through biff: one line per level of its call stack, innermost last. The
 * innermost says what is wrong ("couldn't parse type \"quaternion\""), so that one goes into
 * our message, without the "[nrrd] function: " prefix; the text is freed. */
static void biff_line(char *buf, size_t cap) {
  char *e = biffGetDone(NRRD);
  buf[0] = 0;
  if (!e) return;
  char *last = NULL;
  char *save = NULL;
  for (char *line = strtok_r(e, "\n", &save); line; line = strtok_r(NULL, "\n", &save))
    if (strspn(line, " \t\r") < strlen(line)) last = line;
  if (last) {
    while (*last == ' ' || *last == '\t') last++;
    if (*last == '[' && strchr(last, ']')) last = strchr(last, ']') + 1;
    while (*last == ' ') last++;
    char *colon = strstr(last, ": ");
    if (colon && !memchr(last, ' ', (size_t)(colon - last))) last = colon + 2;
    size_t n = strcspn(last, "\r");
    if (n >= cap) n = cap - 1;
    memcpy(buf, last, n);
    buf[n] = 0;
  }
  free(e);
}

static hoct_type from_teem(int t) {
  switch (t) {
  case nrrdTypeUChar: return HOCT_UINT8;
  case nrrdTypeChar: return HOCT_INT8;
  case nrrdTypeUShort: return HOCT_UINT16;
  case nrrdTypeShort: return HOCT_INT16;
  case nrrdTypeInt: return HOCT_INT32;
  case nrrdTypeFloat: return HOCT_FLOAT32;
  }
  return (hoct_type)0;
}

/* Reads the start of the file: checks the magic and finds where an attached header ends
 * (*data_at, or -1 when no blank line ends it within IO_MAX_HEADER bytes). */
static hoct_status prescan(const char *path, int64_t fsize, int64_t *data_at,
                           hoct_error *err) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open", path);
  size_t cap = (size_t)(fsize < IO_MAX_HEADER ? fsize : IO_MAX_HEADER);
  char *b = util_malloc(cap + 1);
  if (!b) {
    fclose(fp);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  }
  size_t n = fread(b, 1, cap, fp);
  fclose(fp);
  b[n] = 0;
  /* the first line is the magic alone (Teem leaks memory on some malformed magic lines) */
  if (n < 9 || memcmp(b, "NRRD000", 7) != 0 || b[7] < '1' || b[7] > '9' ||
      !(b[8] == '\n' || (b[8] == '\r' && n > 9 && b[9] == '\n'))) {
    free(b);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a NRRD file (no NRRD000x magic)", path);
  }
  hoct_status st = io_nrrd_check_header(path, b, n, err);
  if (st) {
    free(b);
    return st;
  }
  *data_at = -1;
  for (size_t i = 0; i + 1 < n; i++) {
    if (b[i] != '\n') continue;
    if (b[i + 1] == '\n') { *data_at = (int64_t)(i + 2); break; }
    if (b[i + 1] == '\r' && i + 2 < n && b[i + 2] == '\n') { *data_at = (int64_t)(i + 3); break; }
  }
  free(b);
  return st;
}

hoct_status io_nrrd_layout(const char *path, io_layout *l, hoct_error *err) {
  memset(l, 0, sizeof *l);
  char bmsg[400];
  int64_t fsize, attached_at = -1;
  hoct_status st = io_file_size(path, path, &fsize, err);
  if (st) return st;
  if ((st = prescan(path, fsize, &attached_at, err))) return st;
  if (attached_at < 0 && fsize > IO_MAX_HEADER)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: header longer than %lld bytes", path,
                     (long long)IO_MAX_HEADER);

  /* pass 1: the header only */
  Nrrd *nrrd = nrrdNew();
  NrrdIoState *nio = nrrdIoStateNew();
  char *datapath = NULL;
  if (!nrrd || !nio) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
    goto done;
  }
  nio->skipData = 1;
  if (nrrdLoad(nrrd, path, nio)) {
    biff_line(bmsg, sizeof bmsg);
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: bad NRRD header: %s", path, bmsg);
    goto done;
  }
  if (nio->format != nrrdFormatNRRD) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a NRRD file", path);
    goto done;
  }
  if (nio->encoding != nrrdEncodingRaw && nio->encoding != nrrdEncodingGzip) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                   "%s: unsupported encoding '%s' (hoct reads raw and gzip)", path,
                   nio->encoding ? nio->encoding->name : "unknown");
    goto done;
  }
  hoct_type type = from_teem(nrrd->type);
  if (!type) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                   "%s: unsupported type '%s' (hoct reads uint8, int8, uint16, int16, int32, "
                   "float32)", path, airEnumStr(nrrdType, nrrd->type));
    goto done;
  }
  if (nrrd->dim != 3) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: dimension %u: hoct reads 3-dimensional volumes",
                   path, nrrd->dim);
    goto done;
  }
  int64_t dims[3], bytes;
  for (int a = 0; a < 3; a++)
    dims[a] = nrrd->axis[a].size > (size_t)INT64_MAX ? INT64_MAX : (int64_t)nrrd->axis[a].size;
  if ((st = io_check_dims(path, dims, type, &bytes, err))) goto done;

  /* where the data lies, bounded by the file that holds it */
  unsigned nfiles = nio->dataFNArr ? nio->dataFNArr->len : 0;
  if (nio->dataFNFormat || nfiles > 1) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: data split over several files", path);
    goto done;
  }
  int64_t dsize, base;
  if (nfiles == 1) {
    datapath = io_sibling(path, nio->dataFN[0]);
    if (datapath && (st = io_file_size(path, datapath, &dsize, err))) goto done;
    base = 0;
  } else {
    if (attached_at < 0) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: no data after the header", path);
      goto done;
    }
    if ((datapath = util_malloc(strlen(path) + 1))) strcpy(datapath, path);
    dsize = fsize;
    base = attached_at;
  }
  if (!datapath) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
    goto done;
  }
  const char *dname = nfiles ? "data file" : "file";
  if (nio->lineSkip > 0) { /* "line skip": lines of text before the data */
    FILE *fp = fopen(datapath, "rb");
    unsigned left = nio->lineSkip;
    if (fp && fseeko(fp, (off_t)base, SEEK_SET) == 0) {
      int c;
      while (left && (c = getc(fp)) != EOF)
        if (c == '\n') left--;
      base = (int64_t)ftello(fp);
    }
    if (fp) fclose(fp);
    if (!fp || left) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %s ends within the %u lines to skip",
                     path, dname, nio->lineSkip);
      goto done;
    }
  }
  int gz = nio->encoding == nrrdEncodingGzip;
  int file_big = nio->endian == airEndianBig;
  int64_t start = base;
  if (gz) {
    if (nio->byteSkip != 0) {
      st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: byte skip with gzip encoding", path);
      goto done;
    }
    if (IO_MAX_INFLATE(dsize - base) < bytes) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %lld compressed bytes cannot hold "
                     "the %lld bytes the header needs", path, (long long)(dsize - base),
                     (long long)bytes);
      goto done;
    }
  } else {
    if (nio->byteSkip < -1) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: byte skip %ld", path, nio->byteSkip);
      goto done;
    }
    /* "byte skip: -1": the data is the last bytes of the file */
    start = nio->byteSkip == -1 ? dsize - bytes : base + nio->byteSkip;
    if (start < base || dsize - start < bytes) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %s holds %lld bytes of data, "
                     "header needs %lld", path, dname,
                     (long long)(dsize - base - (nio->byteSkip > 0 ? nio->byteSkip : 0)),
                     (long long)bytes);
      goto done;
    }
    if (nio->byteSkip != -1 && dsize - start != bytes) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: data size mismatch: %s holds %lld bytes of "
                     "data, header needs %lld", path, dname, (long long)(dsize - start),
                     (long long)bytes);
      goto done;
    }
  }

  /* geometry, from the header */
  io_geom g;
  io_geom_default(&g, NULL);
  if (nrrd->spaceDim > 0) {
    if (nrrd->spaceDim != 3) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: space dimension %u: hoct needs 3", path,
                     nrrd->spaceDim);
      goto done;
    }
    for (int a = 0; a < 3; a++) {
      for (int r = 0; r < 3; r++) g.axes[a][r] = nrrd->axis[a].spaceDirection[r];
      if (isnan(g.axes[a][0])) {
        st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: axis %d has no space direction", path, a);
        goto done;
      }
      g.origin[a] = isnan(nrrd->spaceOrigin[a]) ? 0 : nrrd->spaceOrigin[a];
    }
    if (nrrd->space == nrrdSpaceLeftPosteriorSuperior) g.space = HOCT_SPACE_LPS;
    else if (nrrd->space == nrrdSpaceRightAnteriorSuperior) g.space = HOCT_SPACE_RAS;
  } else {
    for (int a = 0; a < 3; a++) {
      double s = nrrd->axis[a].spacing;
      /* Teem gives NaN for a spacing not given and for one written "nan": only a header
       * without the field means "unknown" (1); a written NaN or Inf is refused */
      if (nio->seen[nrrdField_spacings] && !isfinite(s)) {
        st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: field 'spacings': spacing of axis %d is %g, "
                       "not a finite number", path, a, s);
        goto done;
      }
      g.axes[a][a] = isnan(s) ? 1 : s; /* a negative spacing becomes a flipped direction */
    }
  }

  memcpy(l->dims, dims, sizeof l->dims);
  l->type = type;
  l->bytes = l->need = bytes;
  l->datapath = datapath;
  datapath = NULL;
  l->offset = start;
  l->zlib = gz;
  l->big = file_big;
  l->g = g;
done:
  free(datapath);
  if (nrrd) nrrdNuke(nrrd);
  if (nio) nrrdIoStateNix(nio);
  return st;
}

/* The data are read here, not by Teem: its gzip reader leaks its stream state when the data
 * is bad, and reading ourselves spares a second copy of the samples. */
hoct_status io_read_nrrd(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                         hoct_error *err) {
  io_layout l;
  hoct_status st = io_nrrd_layout(path, &l, err);
  return st ? st : io_read_layout(path, &l, opts, out, err);
}

/* ---- writing ------------------------------------------------------------------------- */

static const char *nrrd_type_name(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return "uint8";
  case HOCT_INT8: return "int8";
  case HOCT_UINT16: return "uint16";
  case HOCT_INT16: return "int16";
  case HOCT_INT32: return "int32";
  case HOCT_FLOAT32: return "float";
  }
  return NULL;
}

/* Writes the samples, little-endian, raw or through deflate with a gzip wrapper. */
static hoct_status write_data(util_atomic *a, const hoct_volume *v, int gzip, hoct_error *err) {
  size_t ts = hoct_type_size(v->type);
  int64_t n = hoct_volume_count(v);
  int swap = io_host_big() && ts > 1;
  const unsigned char *src = v->data;
  int64_t total = n * (int64_t)ts;
  const int64_t chunk = 1 << 20;
  unsigned char *buf = NULL, *zout = NULL;
  hoct_status st = HOCT_OK;
  z_stream zs;
  memset(&zs, 0, sizeof zs);
  if (swap && !(buf = util_malloc((size_t)chunk))) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", a->target);
  if (gzip) {
    if (!(zout = util_malloc((size_t)chunk))) {
      free(buf);
      return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", a->target);
    }
    if (deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
      free(buf);
      free(zout);
      return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory: cannot start zlib", a->target);
    }
  }
  for (int64_t off = 0; off < total || (gzip && off == total); ) {
    int64_t len = total - off < chunk ? total - off : chunk;
    const unsigned char *p = src + off;
    if (swap && len) {
      memcpy(buf, p, (size_t)len);
      io_swap(buf, len / (int64_t)ts, ts);
      p = buf;
    }
    off += len;
    if (!gzip) {
      if ((st = util_atomic_write(a, p, (size_t)len, err))) break;
      continue;
    }
    int flush = off == total ? Z_FINISH : Z_NO_FLUSH;
    zs.next_in = (unsigned char *)p;
    zs.avail_in = (uInt)len;
    int r;
    do {
      zs.next_out = zout;
      zs.avail_out = (uInt)chunk;
      r = deflate(&zs, flush);
      if (r == Z_STREAM_ERROR) {
        st = hoct_fail(err, HOCT_ERR_IO, "%s: zlib failed", a->target);
        break;
      }
      if ((st = util_atomic_write(a, zout, (size_t)chunk - zs.avail_out, err))) break;
    } while (zs.avail_out == 0 || (flush == Z_FINISH && r != Z_STREAM_END));
    if (st || flush == Z_FINISH) break;
  }
  if (gzip) deflateEnd(&zs);
  free(buf);
  free(zout);
  return st;
}

static hoct_status write_header(util_atomic *a, const hoct_volume *v, int gzip,
                                const char *datafile, hoct_error *err) {
  char h[2048];
  int o = 0;
  const double (*d)[3] = (const double (*)[3])v->direction;
  int identity = 1, zero_origin = 1;
  for (int r = 0; r < 3; r++) {
    if (v->origin[r] != 0) zero_origin = 0;
    for (int c = 0; c < 3; c++)
      if (d[r][c] != (r == c ? 1.0 : 0.0)) identity = 0;
  }
#define PUT(...) o += snprintf(h + o, sizeof h - (size_t)o, __VA_ARGS__)
  PUT("NRRD0004\n# written by hoct %s\n", "0.1");
  PUT("type: %s\ndimension: 3\n", nrrd_type_name(v->type));
  if (v->space == HOCT_SPACE_LPS) PUT("space: left-posterior-superior\n");
  else if (v->space == HOCT_SPACE_RAS) PUT("space: right-anterior-superior\n");
  else if (!identity || !zero_origin) PUT("space dimension: 3\n");
  PUT("sizes: %lld %lld %lld\n", (long long)v->dims[0], (long long)v->dims[1],
      (long long)v->dims[2]);
  if (v->space == HOCT_SPACE_UNKNOWN && identity && zero_origin) {
    PUT("spacings: %.17g %.17g %.17g\n", v->spacing[0], v->spacing[1], v->spacing[2]);
  } else {
    PUT("space directions:");
    for (int c = 0; c < 3; c++)
      PUT(" (%.17g,%.17g,%.17g)", d[0][c] * v->spacing[c], d[1][c] * v->spacing[c],
          d[2][c] * v->spacing[c]);
    PUT("\nspace origin: (%.17g,%.17g,%.17g)\n", v->origin[0], v->origin[1], v->origin[2]);
  }
  PUT("kinds: domain domain domain\n");
  if (hoct_type_size(v->type) > 1) PUT("endian: little\n");
  PUT("encoding: %s\n", gzip ? "gzip" : "raw");
  if (datafile) PUT("data file: %s\n", datafile);
  PUT("\n");
#undef PUT
  if (o >= (int)sizeof h) return hoct_fail(err, HOCT_ERR_ARG, "%s: header too long", a->target);
  return util_atomic_write(a, h, (size_t)o, err);
}

hoct_status hoct_volume_write_nrrd(const hoct_volume *vol, const char *path, int gzip,
                                   hoct_error *err) {
  if (!path) return hoct_fail(err, HOCT_ERR_ARG, "hoct_volume_write_nrrd: NULL path");
  if (!vol || !vol->data || !nrrd_type_name(vol->type))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: no volume or unknown sample type", path);
  int64_t bytes;
  hoct_status st = io_check_dims(path, vol->dims, vol->type, &bytes, err);
  if (st) return st;
  for (int a = 0; a < 3; a++) {
    if (!(vol->spacing[a] > 0) || !isfinite(vol->spacing[a]) || !isfinite(vol->origin[a]))
      return hoct_fail(err, HOCT_ERR_ARG, "%s: spacing and origin must be finite and the "
                       "spacing positive", path);
    for (int r = 0; r < 3; r++)
      if (!isfinite(vol->direction[r][a]))
        return hoct_fail(err, HOCT_ERR_ARG, "%s: direction is not finite", path);
  }
  gzip = gzip != 0;
  int detached = strcmp(path, "-") != 0 && io_ends_with(path, ".nhdr");
  if (!detached) {
    util_atomic a;
    if ((st = util_atomic_open(&a, path, err))) return st;
    if ((st = write_header(&a, vol, gzip, NULL, err)) || (st = write_data(&a, vol, gzip, err))) {
      util_atomic_abort(&a);
      return st;
    }
    return util_atomic_commit(&a, err);
  }

  /* .nhdr: data beside it as NAME.raw (or NAME.raw.gz). Both go to temporaries first; the
   * data file is renamed into place first, and when the header cannot follow, the data file
   * that was there before is put back (it was kept under a hard link). */
  size_t n = strlen(path) - 5;
  char *dpath = util_malloc(n + 8), *backup = NULL;
  if (!dpath) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  memcpy(dpath, path, n);
  strcpy(dpath + n, gzip ? ".raw.gz" : ".raw");
  const char *slash = strrchr(dpath, '/');
  const char *dname = slash ? slash + 1 : dpath;
  util_atomic ad, ah;
  if ((st = util_atomic_open(&ad, dpath, err))) { free(dpath); return st; }
  if ((st = util_atomic_open(&ah, path, err))) { util_atomic_abort(&ad); free(dpath); return st; }
  if ((st = write_data(&ad, vol, gzip, err)) || (st = write_header(&ah, vol, gzip, dname, err))) {
    util_atomic_abort(&ad);
    util_atomic_abort(&ah);
    free(dpath);
    return st;
  }
  /* keep the old data file reachable until the header is in place: the file the data
   * replaces (through a symbolic link, where it points); none for a device or a FIFO, which
   * is written to directly */
  char *dreal = NULL;
  if (ad.tmp) {
    size_t dn = strlen(ad.dest) + 1;
    if ((dreal = util_malloc(dn))) memcpy(dreal, ad.dest, dn);
  }
  int had_old = dreal && access(dreal, F_OK) == 0;
  if (had_old) {
    size_t bn = strlen(ad.tmp) + 8;
    backup = util_malloc(bn);
    if (backup) snprintf(backup, bn, "%s.old", ad.tmp);
    if (backup && link(dreal, backup) != 0) {
      free(backup);
      backup = NULL;
    } else if (!backup) {
      had_old = -1; /* out of memory: not written without its way back */
    }
  }
  if ((ad.tmp && !dreal) || had_old < 0) {
    util_atomic_abort(&ad);
    util_atomic_abort(&ah);
    free(dreal);
    free(dpath);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  }
  if ((st = util_atomic_commit(&ad, err))) {
    util_atomic_abort(&ah);
  } else if ((st = util_atomic_commit(&ah, err))) {
    if (backup) rename(backup, dreal);
    else if (!had_old && dreal) unlink(dreal);
  }
  free(dreal);
  if (backup) {
    unlink(backup);
    free(backup);
  }
  free(dpath);
  return st;
}
