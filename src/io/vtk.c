/* VTK legacy STRUCTURED_POINTS in (.vtk), BINARY (big-endian, as the format fixes it) or
 * ASCII, one scalar component.
 *
 * VTK's own reader is C++ and part of the whole toolkit, and Debian carries no small C
 * library for the legacy format, so this is a parser of our own. The header is: the
 * "# vtk DataFile Version" line, a title line, ASCII or BINARY, "DATASET STRUCTURED_POINTS",
 * then DIMENSIONS, SPACING (or ASPECT_RATIO) and ORIGIN in any order, POINT_DATA n,
 * "SCALARS name type [1]" and an optional "LOOKUP_TABLE name" (or "COLOR_SCALARS name 1",
 * which VTK writes for unsigned char); the samples follow. Anything
 * after them (more arrays, METADATA) is ignored. Geometry: spacing and origin, identity
 * direction, unknown space (the format has no anatomical frame). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "io/io.h"
#include "util/alloc.h"

typedef struct reader {
  FILE *fp;
  const char *path;
  int64_t header_bytes;
} reader;

/* Reads one line (without the newline) into buf; 0 at EOF, -1 when too long or not text. */
static int get_line(reader *r, char *buf, size_t cap) {
  size_t n = 0;
  int c;
  while ((c = getc(r->fp)) != EOF) {
    if (++r->header_bytes > IO_MAX_HEADER) return -1;
    if (c == '\n') break;
    if (c == 0) return -1;
    if (n + 1 >= cap) return -1;
    buf[n++] = (char)c;
  }
  if (c == EOF && n == 0) return 0;
  if (n && buf[n - 1] == '\r') n--;
  buf[n] = 0;
  return 1;
}

/* Next non-blank header line; fails with a message. */
static hoct_status next_line(reader *r, char *buf, size_t cap, const char *want,
                             hoct_error *err) {
  for (;;) {
    int k = get_line(r, buf, cap);
    if (k < 0)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: header line too long or not text", r->path);
    if (k == 0)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: header ends before %s", r->path,
                       want);
    char *s = buf;
    while (isspace((unsigned char)*s)) s++;
    if (*s) {
      memmove(buf, s, strlen(s) + 1);
      return HOCT_OK;
    }
  }
}

/* The n numbers after the keyword of a line, and nothing else; strtoll and strtod saturate
 * where sscanf's behaviour on out-of-range numbers is undefined. */
static int ints_after(const char *line, long long *out, int n) {
  const char *s = line + strcspn(line, " \t");
  for (int i = 0; i < n; i++) {
    char *end;
    out[i] = strtoll(s, &end, 10);
    if (end == s) return 0;
    s = end;
  }
  while (isspace((unsigned char)*s)) s++;
  return *s == 0;
}

static int doubles_after(const char *line, double *out, int n) {
  const char *s = line + strcspn(line, " \t");
  for (int i = 0; i < n; i++) {
    char *end;
    out[i] = strtod(s, &end);
    if (end == s) return 0;
    s = end;
  }
  while (isspace((unsigned char)*s)) s++;
  return *s == 0;
}

static hoct_type from_vtk(const char *s) {
  static const struct { const char *n; hoct_type t; } names[] = {
    {"unsigned_char", HOCT_UINT8}, {"char", HOCT_INT8}, {"signed_char", HOCT_INT8},
    {"unsigned_short", HOCT_UINT16}, {"short", HOCT_INT16}, {"int", HOCT_INT32},
    {"float", HOCT_FLOAT32}, {"vtktypeuint8", HOCT_UINT8}, {"vtktypeint8", HOCT_INT8},
    {"vtktypeuint16", HOCT_UINT16}, {"vtktypeint16", HOCT_INT16},
    {"vtktypeint32", HOCT_INT32}, {"vtktypefloat32", HOCT_FLOAT32}};
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
    if (strcmp(s, names[i].n) == 0) return names[i].t;
  return (hoct_type)0;
}

/* Reads n ASCII numbers into the volume, checking each against the type. */
static hoct_status read_ascii(reader *r, hoct_volume *v, int color, hoct_error *err) {
  int64_t n = hoct_volume_count(v);
  char tok[128];
  double lo = hoct_type_min(v->type), hi = hoct_type_max(v->type);
  for (int64_t i = 0; i < n; i++) {
    int c;
    while ((c = getc(r->fp)) != EOF && isspace(c)) {}
    size_t k = 0;
    while (c != EOF && !isspace(c)) {
      if (k + 1 >= sizeof tok)
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: sample %lld is not a number", r->path,
                         (long long)i);
      tok[k++] = (char)c;
      c = getc(r->fp);
    }
    tok[k] = 0;
    if (k == 0)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %lld of %lld samples", r->path,
                       (long long)i, (long long)n);
    char *end;
    if (color) {
      double f = strtod(tok, &end);
      if (*end || !(f >= 0 && f <= 1))
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: colour sample %lld \"%s\" is not in [0, 1]",
                         r->path, (long long)i, tok);
      ((uint8_t *)v->data)[i] = (uint8_t)lround(f * 255);
      continue;
    }
    if (v->type == HOCT_FLOAT32) {
      float f = strtof(tok, &end);
      if (*end) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: sample %lld \"%s\" is not a number",
                                 r->path, (long long)i, tok);
      ((float *)v->data)[i] = f;
      continue;
    }
    errno = 0;
    long long x = strtoll(tok, &end, 10);
    if (*end || errno || x < lo || x > hi)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: sample %lld \"%s\" is not a %s", r->path,
                       (long long)i, tok, hoct_type_name(v->type));
    switch (v->type) {
    case HOCT_UINT8: ((uint8_t *)v->data)[i] = (uint8_t)x; break;
    case HOCT_INT8: ((int8_t *)v->data)[i] = (int8_t)x; break;
    case HOCT_UINT16: ((uint16_t *)v->data)[i] = (uint16_t)x; break;
    case HOCT_INT16: ((int16_t *)v->data)[i] = (int16_t)x; break;
    case HOCT_INT32: ((int32_t *)v->data)[i] = (int32_t)x; break;
    case HOCT_FLOAT32: break;
    }
  }
  return HOCT_OK;
}

hoct_status io_vtk_layout(const char *path, io_layout *l, hoct_error *err) {
  memset(l, 0, sizeof *l);
  int64_t fsize;
  hoct_status st = io_file_size(path, path, &fsize, err);
  if (st) return st;
  reader r = {fopen(path, "rb"), path, 0};
  if (!r.fp) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  char line[1100], word[64], word2[64];
  int binary = 0;
  if ((st = next_line(&r, line, sizeof line, "the version line", err))) goto done;
  if (strncmp(line, "# vtk DataFile Version", 22) != 0) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a VTK legacy file (no \"# vtk DataFile "
                   "Version\" line)", path);
    goto done;
  }
  if (get_line(&r, line, sizeof line) <= 0) { /* the title, possibly empty */
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: no title line", path);
    goto done;
  }
  if ((st = next_line(&r, line, sizeof line, "ASCII or BINARY", err))) goto done;
  if (strncmp(line, "BINARY", 6) == 0) binary = 1;
  else if (strncmp(line, "ASCII", 5) != 0) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: unsupported encoding \"%.40s\" (expected "
                   "ASCII or BINARY)", path, line);
    goto done;
  }
  if ((st = next_line(&r, line, sizeof line, "DATASET", err))) goto done;
  if (sscanf(line, "DATASET %63s", word) != 1) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: expected DATASET, found \"%.40s\"", path, line);
    goto done;
  }
  if (strcmp(word, "STRUCTURED_POINTS") != 0) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: DATASET %s: hoct reads STRUCTURED_POINTS",
                   path, word);
    goto done;
  }
  long long d[3] = {0, 0, 0}, npoints = -1;
  double sp[3] = {1, 1, 1}, org[3] = {0, 0, 0};
  int have_dims = 0;
  hoct_type type = 0;
  int color = 0;
  for (;;) {
    if ((st = next_line(&r, line, sizeof line, "POINT_DATA and SCALARS", err))) goto done;
    char extra[8];
    if (strncmp(line, "DIMENSIONS", 10) == 0) {
      if (!ints_after(line, d, 3)) goto bad;
      have_dims = 1;
    } else if (strncmp(line, "SPACING", 7) == 0 || strncmp(line, "ASPECT_RATIO", 12) == 0) {
      if (!doubles_after(line, sp, 3)) goto bad;
    } else if (strncmp(line, "ORIGIN", 6) == 0) {
      if (!doubles_after(line, org, 3)) goto bad;
    } else if (strncmp(line, "POINT_DATA", 10) == 0) {
      if (!ints_after(line, &npoints, 1)) goto bad;
    } else if (strncmp(line, "SCALARS", 7) == 0) {
      int ncomp = 1;
      int k = sscanf(line, "SCALARS %63s %63s %d %7s", word, word2, &ncomp, extra);
      if (k < 2 || k > 3) goto bad;
      if (npoints < 0) {
        st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: SCALARS before POINT_DATA", path);
        goto done;
      }
      if (ncomp != 1) {
        st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %d components: hoct reads one scalar "
                       "per sample", path, ncomp);
        goto done;
      }
      if (!(type = from_vtk(word2))) {
        st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: unsupported type %s (hoct reads "
                       "unsigned_char, char, unsigned_short, short, int, float)", path, word2);
        goto done;
      }
      break;
    } else if (strncmp(line, "COLOR_SCALARS", 13) == 0) {
      /* what VTK's writer makes of unsigned char scalars: bytes when BINARY, and numbers
       * in [0, 1] (value / 255) when ASCII */
      int ncomp = 0;
      if (sscanf(line, "COLOR_SCALARS %63s %d %7s", word, &ncomp, extra) != 2) goto bad;
      if (npoints < 0) {
        st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: COLOR_SCALARS before POINT_DATA", path);
        goto done;
      }
      if (ncomp != 1) {
        st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %d components: hoct reads one scalar "
                       "per sample", path, ncomp);
        goto done;
      }
      type = HOCT_UINT8;
      color = 1;
      break;
    } else if (strncmp(line, "CELL_DATA", 9) == 0 || strncmp(line, "FIELD", 5) == 0 ||
               strncmp(line, "VECTORS", 7) == 0) {
      st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %.20s before the point scalars: hoct reads "
                     "files whose first array is SCALARS of POINT_DATA", path, line);
      goto done;
    } else {
      goto bad;
    }
  }
  if (!have_dims) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: header lacks DIMENSIONS", path);
    goto done;
  }
  int64_t dims[3] = {d[0], d[1], d[2]}, bytes;
  if ((st = io_check_dims(path, dims, type, &bytes, err))) goto done;
  if (npoints != dims[0] * dims[1] * dims[2]) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: POINT_DATA %lld disagrees with DIMENSIONS "
                   "(%lld samples)", path, npoints, (long long)(dims[0] * dims[1] * dims[2]));
    goto done;
  }
  /* optional LOOKUP_TABLE line; remember where the data starts if it is absent */
  off_t at = ftello(r.fp);
  int64_t hb = r.header_bytes;
  if ((st = next_line(&r, line, sizeof line, "the samples", err))) {
    /* a binary file's data may not look like a text line: decide below */
    if (!binary) goto done;
    st = HOCT_OK;
  }
  if (color || strncmp(line, "LOOKUP_TABLE", 12) != 0) {
    if (fseeko(r.fp, at, SEEK_SET) != 0) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot seek", path);
      goto done;
    }
    r.header_bytes = hb;
  }
  int64_t data_at = (int64_t)ftello(r.fp);
  if (binary) {
    if (fsize - data_at < bytes) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: file holds %lld bytes of data, "
                     "header needs %lld", path, (long long)(fsize - data_at), (long long)bytes);
      goto done;
    }
  } else if ((fsize - data_at + 1) / 2 < npoints) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: truncated: %lld bytes cannot hold %lld ASCII "
                   "samples", path, (long long)(fsize - data_at), (long long)npoints);
    goto done;
  }
  for (int a = 0; a < 3; a++)
    if (!(sp[a] > 0) || !isfinite(sp[a]) || !isfinite(org[a])) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: spacing must be positive and origin finite",
                     path);
      goto done;
    }
  io_geom_default(&l->g, sp);
  memcpy(l->g.origin, org, sizeof org);
  if (!(l->datapath = util_strdup(path))) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
    goto done;
  }
  memcpy(l->dims, dims, sizeof l->dims);
  l->type = type;
  l->bytes = l->need = bytes;
  l->offset = data_at;
  l->big = 1; /* the format fixes it */
  l->ascii = !binary;
  l->color = color;
  goto done;
bad:
  st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: bad header line \"%.60s\"", path, line);
done:
  if (r.fp) fclose(r.fp);
  return st;
}

hoct_status io_read_vtk(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                        hoct_error *err) {
  io_layout l;
  hoct_status st = io_vtk_layout(path, &l, err);
  if (st) return st;
  hoct_volume *v = NULL;
  reader r = {NULL, path, 0};
  if ((st = hoct_volume_create(l.dims, l.type, &v, err))) goto done;
  if (!l.ascii) {
    if ((st = io_read_block(path, path, l.offset, 0, v->data, l.bytes, err))) goto done;
    size_t ts = hoct_type_size(l.type);
    if (ts > 1 && !io_host_big()) io_swap(v->data, hoct_volume_count(v), ts);
  } else {
    if (!(r.fp = fopen(path, "rb")) || fseeko(r.fp, (off_t)l.offset, SEEK_SET) != 0) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
      goto done;
    }
    if ((st = read_ascii(&r, v, l.color, err))) goto done;
  }
  if ((st = io_finish(v, path, &l.g, opts, err))) goto done;
  *out = v;
  v = NULL;
done:
  hoct_volume_free(v);
  if (r.fp) fclose(r.fp);
  io_layout_free(&l);
  return st;
}
