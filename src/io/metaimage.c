/* MetaImage in (.mha with the data attached, .mhd with ElementDataFile beside it).
 *
 * Debian has no maintained C library for MetaImage (MetaIO lives inside ITK and VTK, in C++),
 * so this is a small parser of our own. The header is "Key = Value" lines, ending with
 * ElementDataFile; for LOCAL the data follows that line. Read: ObjectType, NDims (3),
 * DimSize, ElementType, ElementNumberOfChannels (1), ElementSpacing (else ElementSize),
 * Offset / Position / Origin, TransformMatrix / Rotation / Orientation, ElementByteOrderMSB /
 * BinaryDataByteOrderMSB, BinaryData, CompressedData (a zlib stream), CompressedDataSize,
 * HeaderSize (-1: the data is the last bytes of the file). Other keys are ignored.
 *
 * TransformMatrix lists 9 numbers; as ITK's MetaImageIO reads them, numbers 3a..3a+2 are the
 * direction of index axis a, i.e. column a of our D. World space is LPS (ITK's convention). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include "io/io.h"
#include "util/alloc.h"

typedef struct meta_hdr {
  int ndims;
  int64_t dims[3];
  int have_dims;
  char etype[64];
  int channels;
  double spacing[3], size[3], origin[3], tm[9];
  int have_spacing, have_size;
  int msb, compressed, binary;
  int64_t compressed_size, header_size;
  char datafile[1024];
} meta_hdr;

static int parse_doubles(const char *s, double *out, int n) {
  for (int i = 0; i < n; i++) {
    char *end;
    out[i] = strtod(s, &end);
    if (end == s || !isfinite(out[i])) return 0;
    s = end;
  }
  while (isspace((unsigned char)*s)) s++;
  return *s == 0;
}

static int parse_ints(const char *s, int64_t *out, int n) {
  for (int i = 0; i < n; i++) {
    char *end;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (end == s || errno == ERANGE) return 0;
    out[i] = v;
    s = end;
  }
  while (isspace((unsigned char)*s)) s++;
  return *s == 0;
}

static int parse_bool(const char *s, int *out) {
  if (strcasecmp(s, "true") == 0 || strcmp(s, "1") == 0) { *out = 1; return 1; }
  if (strcasecmp(s, "false") == 0 || strcmp(s, "0") == 0) { *out = 0; return 1; }
  return 0;
}

static hoct_type from_meta(const char *s) {
  if (strcmp(s, "MET_UCHAR") == 0) return HOCT_UINT8;
  if (strcmp(s, "MET_CHAR") == 0) return HOCT_INT8;
  if (strcmp(s, "MET_USHORT") == 0) return HOCT_UINT16;
  if (strcmp(s, "MET_SHORT") == 0) return HOCT_INT16;
  if (strcmp(s, "MET_INT") == 0) return HOCT_INT32;
  if (strcmp(s, "MET_FLOAT") == 0) return HOCT_FLOAT32;
  return (hoct_type)0;
}

/* Parses the header text in buf[0..n); *data_at is where attached data starts. */
static hoct_status parse_header(const char *path, char *buf, size_t n, int whole, meta_hdr *m,
                                int64_t *data_at, hoct_error *err) {
  memset(m, 0, sizeof *m);
  m->channels = 1;
  m->binary = 1;
  m->header_size = 0;
  m->compressed_size = -1;
  for (int a = 0; a < 3; a++) m->spacing[a] = 1;
  for (int a = 0; a < 9; a++) m->tm[a] = a % 4 == 0;
  size_t pos = 0;
  int line = 0;
  while (pos < n) {
    size_t end = pos;
    while (end < n && buf[end] != '\n') end++;
    if (end == n && !whole)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: header ends without "
                       "ElementDataFile", path);
    line++;
    size_t next = end < n ? end + 1 : n;
    buf[end] = 0;
    if (end > pos && buf[end - 1] == '\r') buf[end - 1] = 0;
    char *s = buf + pos;
    pos = next;
    for (size_t i = 0; s[i]; i++)
      if ((unsigned char)s[i] < 0x20 && s[i] != '\t')
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %d of the header is not text", path,
                         line);
    while (isspace((unsigned char)*s)) s++;
    if (!*s) continue;
    char *eq = strchr(s, '=');
    if (!eq) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %d: no '=' in \"%.40s\"", path, line, s);
    char *k = s, *ke = eq;
    while (ke > k && isspace((unsigned char)ke[-1])) ke--;
    *ke = 0;
    char *val = eq + 1;
    while (isspace((unsigned char)*val)) val++;
    char *ve = val + strlen(val);
    while (ve > val && isspace((unsigned char)ve[-1])) ve--;
    *ve = 0;
    int ok = 1;
    if (strcasecmp(k, "ObjectType") == 0) {
      if (strcasecmp(val, "Image") != 0)
        return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: ObjectType %s: hoct reads images",
                         path, val);
    } else if (strcasecmp(k, "NDims") == 0) {
      int64_t d;
      ok = parse_ints(val, &d, 1);
      if (ok && d != 3)
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: NDims %lld: hoct reads 3-dimensional "
                         "volumes", path, (long long)d);
      m->ndims = 3;
    } else if (strcasecmp(k, "DimSize") == 0) {
      ok = parse_ints(val, m->dims, 3);
      m->have_dims = 1;
    } else if (strcasecmp(k, "ElementType") == 0) {
      snprintf(m->etype, sizeof m->etype, "%s", val);
    } else if (strcasecmp(k, "ElementNumberOfChannels") == 0) {
      int64_t c;
      ok = parse_ints(val, &c, 1);
      if (ok && c != 1)
        return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %lld channels: hoct reads one scalar "
                         "per sample", path, (long long)c);
    } else if (strcasecmp(k, "ElementSpacing") == 0) {
      ok = parse_doubles(val, m->spacing, 3);
      m->have_spacing = 1;
    } else if (strcasecmp(k, "ElementSize") == 0) {
      ok = parse_doubles(val, m->size, 3);
      m->have_size = 1;
    } else if (strcasecmp(k, "Offset") == 0 || strcasecmp(k, "Position") == 0 ||
               strcasecmp(k, "Origin") == 0) {
      ok = parse_doubles(val, m->origin, 3);
    } else if (strcasecmp(k, "TransformMatrix") == 0 || strcasecmp(k, "Rotation") == 0 ||
               strcasecmp(k, "Orientation") == 0) {
      ok = parse_doubles(val, m->tm, 9);
    } else if (strcasecmp(k, "ElementByteOrderMSB") == 0 ||
               strcasecmp(k, "BinaryDataByteOrderMSB") == 0) {
      ok = parse_bool(val, &m->msb);
    } else if (strcasecmp(k, "BinaryData") == 0) {
      ok = parse_bool(val, &m->binary);
    } else if (strcasecmp(k, "CompressedData") == 0) {
      ok = parse_bool(val, &m->compressed);
    } else if (strcasecmp(k, "CompressedDataSize") == 0) {
      ok = parse_ints(val, &m->compressed_size, 1) && m->compressed_size >= 0;
    } else if (strcasecmp(k, "HeaderSize") == 0) {
      ok = parse_ints(val, &m->header_size, 1) && m->header_size >= -1;
    } else if (strcasecmp(k, "ElementDataFile") == 0) {
      if (!*val || strlen(val) >= sizeof m->datafile)
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: bad ElementDataFile", path);
      if (strcasecmp(val, "LIST") == 0 || strchr(val, '%') || strchr(val, ' '))
        return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: ElementDataFile %s: data split over "
                         "several files", path, val);
      snprintf(m->datafile, sizeof m->datafile, "%s", val);
      *data_at = (int64_t)pos;
      return HOCT_OK;
    }
    if (!ok)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %d: bad value for %s: \"%.40s\"", path,
                       line, k, val);
  }
  return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: header ends without ElementDataFile",
                   path);
}

hoct_status io_meta_layout(const char *path, io_layout *l, hoct_error *err) {
  memset(l, 0, sizeof *l);
  int64_t fsize;
  hoct_status st = io_file_size(path, path, &fsize, err);
  if (st) return st;
  size_t cap = (size_t)(fsize < IO_MAX_HEADER ? fsize : IO_MAX_HEADER);
  char *buf = util_malloc(cap + 1);
  if (!buf) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    free(buf);
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open", path);
  }
  size_t n = fread(buf, 1, cap, fp);
  fclose(fp);
  buf[n] = 0;
  meta_hdr m;
  int64_t data_at = 0;
  st = parse_header(path, buf, n, (int64_t)n == fsize, &m, &data_at, err);
  free(buf);
  if (st) return st;
  if (!m.have_dims || !m.ndims)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: header lacks %s", path,
                     m.have_dims ? "NDims" : "DimSize");
  if (!m.etype[0]) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: header lacks ElementType", path);
  hoct_type type = from_meta(m.etype);
  if (!type)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: unsupported type %s (hoct reads MET_UCHAR, "
                     "MET_CHAR, MET_USHORT, MET_SHORT, MET_INT, MET_FLOAT)", path, m.etype);
  if (!m.binary)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: unsupported encoding: ASCII data "
                     "(BinaryData = False)", path);
  int64_t bytes;
  if ((st = io_check_dims(path, m.dims, type, &bytes, err))) return st;

  int local = strcasecmp(m.datafile, "LOCAL") == 0;
  char *datapath = local ? NULL : io_sibling(path, m.datafile);
  if (!local && !datapath) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  const char *dp = local ? path : datapath;
  int64_t dsize, start;
  if ((st = io_file_size(path, dp, &dsize, err))) goto done;
  start = local ? data_at : 0;
  /* HeaderSize skips bytes after the header; compared before it is added (no overflow) */
  if (m.header_size > dsize - start) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: HeaderSize is %lld, the %s holds %lld "
                   "bytes after the header", path, (long long)m.header_size,
                   local ? "file" : "data file", (long long)(dsize - start));
    goto done;
  }
  if (m.header_size > 0) start += m.header_size;
  if (m.header_size == -1) {
    if (m.compressed) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: HeaderSize -1 with compressed data", path);
      goto done;
    }
    start = dsize - bytes;
  }
  const char *dname = local ? "file" : "data file";
  if (start < 0 || start > dsize) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %s holds %lld bytes, header needs %lld",
                   path, dname, (long long)dsize, (long long)(start < 0 ? bytes : start));
    goto done;
  }
  int64_t avail = dsize - start;
  if (!m.compressed && avail != bytes) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: %s holds %lld bytes of data, header needs "
                   "%lld", path, avail < bytes ? "truncated" : "data size mismatch", dname,
                   (long long)avail, (long long)bytes);
    goto done;
  }
  if (m.compressed && m.compressed_size > avail) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: CompressedDataSize is %lld, %s holds "
                   "%lld bytes of data", path, (long long)m.compressed_size, dname,
                   (long long)avail);
    goto done;
  }
  if (m.compressed && IO_MAX_INFLATE(avail) < bytes) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %lld compressed bytes cannot hold "
                   "the %lld bytes the header needs", path, (long long)avail, (long long)bytes);
    goto done;
  }
  io_geom *g = &l->g;
  io_geom_default(g, NULL);
  const double *sp = (!m.have_spacing && m.have_size) ? m.size : m.spacing;
  for (int a = 0; a < 3; a++) {
    double norm = sqrt(m.tm[3 * a] * m.tm[3 * a] + m.tm[3 * a + 1] * m.tm[3 * a + 1] +
                       m.tm[3 * a + 2] * m.tm[3 * a + 2]);
    if (!(norm > 0)) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: TransformMatrix axis %d is zero", path, a);
      goto done;
    }
    if (!(sp[a] > 0)) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: spacing of axis %d is %g, not positive", path,
                     a, sp[a]);
      goto done;
    }
    for (int r = 0; r < 3; r++) g->axes[a][r] = m.tm[3 * a + r] / norm * sp[a];
    g->origin[a] = m.origin[a];
  }
  g->space = HOCT_SPACE_LPS;
  memcpy(l->dims, m.dims, sizeof l->dims);
  l->type = type;
  l->bytes = l->need = bytes;
  l->datapath = datapath ? datapath : util_strdup(path);
  datapath = NULL;
  if (!l->datapath) st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  l->offset = start;
  l->zlib = m.compressed;
  l->big = m.msb != 0;
done:
  free(datapath);
  return st;
}

hoct_status io_read_meta(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                         hoct_error *err) {
  io_layout l;
  hoct_status st = io_meta_layout(path, &l, err);
  return st ? st : io_read_layout(path, &l, opts, out, err);
}
