/* The NRRD header as Teem will read it, checked before Teem sees it.
 *
 * Teem's biff formats every error message with vsprintf into a stack buffer of
 * AIR_STRLEN_HUGE (1025) bytes (biffMsgAddVL, teem 1.12), and several messages quote the
 * header line, the key of a line, or the file name: a line of 955 characters or a path of
 * about 1000 overwrites the stack. So, before Teem runs:
 *
 * - the header is split into lines exactly as Teem's airOneLine does ("\n", "\r" or "\r\n"
 *   end a line; the first empty line ends the header), so that what is checked here is what
 *   Teem parses;
 * - no line holds a NUL byte (Teem would read up to the NUL, this scan past it);
 * - every line that Teem can quote in a message is at most IO_NRRD_MAX_LINE bytes: field
 *   lines and lines Teem cannot classify. Comments ("#...") and key/value pairs
 *   ("key:=value") are never quoted, so they may be as long as the header allows;
 * - the header's path is at most IO_NRRD_MAX_PATH bytes;
 * - the per-axis fields come after "dimension", the space fields after "space" or "space
 *   dimension", as the NRRD format requires (see per_axis below);
 * - a detached data file is a regular file (see data_file below).
 *
 * A line is classified as Teem's _nrrdReadNrrdParseField does: '#' first is a comment;
 * else the text before the first ": ", if it is a field name (airEnumVal of nrrdField, the
 * same call Teem makes), is a field; else a ":=" in that text (or in the whole line when it
 * has no ": ") makes a key/value pair; else Teem refuses the line. */
#include <stdlib.h>
#include <string.h>
#include <teem/nrrd.h>
#include "io/io.h"

/* The length of the line at b[i] (without its end) and where the next one starts, as
 * Teem's airOneLine reads them. */
static size_t line_end(const char *b, size_t n, size_t i, size_t *next) {
  size_t e = i;
  while (e < n && b[e] != '\n' && b[e] != '\r') e++;
  *next = e;
  if (e < n) *next = e + (b[e] == '\r' && e + 1 < n && b[e + 1] == '\n' ? 2 : 1);
  return e - i;
}

/* What Teem makes of one header line: QUIET for a comment or a key/value pair (never
 * quoted), else the nrrdField value, or nrrdField_unknown (Teem refuses the line and quotes
 * it). */
#define QUIET (-1)
static int classify(const char *line, size_t len, char *key, size_t cap) {
  if (len && line[0] == '#') return QUIET;
  size_t kl = len; /* the text before the first ": " */
  for (size_t i = 0; i + 1 < len; i++)
    if (line[i] == ':' && line[i + 1] == ' ') {
      kl = i;
      break;
    }
  int kv = 0;
  for (size_t i = 0; i + 1 < kl && !kv; i++) kv = line[i] == ':' && line[i + 1] == '=';
  if (kl < len && !kv && kl < cap) {
    memcpy(key, line, kl);
    key[kl] = 0;
    return airEnumVal(nrrdField, key);
  }
  return kv ? QUIET : nrrdField_unknown;
}

/* The fields that Teem parses only after "dimension" (its _CHECK_HAVE_DIM), and those only
 * after "space" or "space dimension" (_CHECK_HAVE_SPACE_DIM). Before them, Teem refuses the
 * header, but its kinds and centers parsers return without freeing their airMop (a copy
 * of the line: the leak grows with the line), so hoct refuses such headers first. */
static int per_axis(int f) {
  switch (f) {
  case nrrdField_sizes: case nrrdField_spacings: case nrrdField_thicknesses:
  case nrrdField_axis_mins: case nrrdField_axis_maxs: case nrrdField_space_directions:
  case nrrdField_centers: case nrrdField_kinds: case nrrdField_labels: case nrrdField_units:
    return 1;
  }
  return 0;
}

static int per_space(int f) {
  return f == nrrdField_space_directions || f == nrrdField_space_units ||
         f == nrrdField_space_origin || f == nrrdField_measurement_frame;
}

/* Teem opens a detached data file while it reads the header, and opening a FIFO or a device
 * can block or never end: the file a "data file" line names (found as Teem finds it, in any
 * case and after a CR) must be a regular file, and lists and patterns are refused. */
static hoct_status data_file(const char *path, const char *line, size_t len, hoct_error *err) {
  char val[IO_NRRD_MAX_LINE + 1];
  const char *v = strstr(line, ": ") + 2; /* classify found it within the line */
  size_t vl = len - (size_t)(v - line);
  while (vl && (*v == ' ' || *v == '\t')) v++, vl--;
  memcpy(val, v, vl);
  while (vl && (val[vl - 1] == ' ' || val[vl - 1] == '\t')) vl--;
  val[vl] = 0;
  if (strncmp(val, "LIST", 4) == 0 || strpbrk(val, " \t%"))
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: data split over several files", path);
  char *dp = io_sibling(path, val);
  if (!dp) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  int64_t ds;
  hoct_status st = strlen(dp) > IO_NRRD_MAX_PATH
                       ? hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: data file path longer than "
                                   "%d bytes (the most hoct passes to Teem)", path,
                                   IO_NRRD_MAX_PATH)
                       : io_file_size(path, dp, &ds, err);
  free(dp);
  return st;
}

hoct_status io_nrrd_check_header(const char *path, const char *b, size_t n,
                                 hoct_error *err) {
  if (strlen(path) > IO_NRRD_MAX_PATH)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: path longer than %d bytes (the most hoct passes "
                     "to Teem)", path, IO_NRRD_MAX_PATH);
  char key[64];
  unsigned lineno = 0;
  int have_dim = 0, have_space = 0;
  hoct_status st;
  for (size_t i = 0, next; i < n; i = next) {
    size_t len = line_end(b, n, i, &next);
    lineno++;
    if (len == 0) break; /* Teem's end of the header */
    const char *line = b + i;
    if (memchr(line, 0, len))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %u of the header holds a NUL byte",
                       path, lineno);
    int f = classify(line, len, key, sizeof key);
    if (f != QUIET && len > IO_NRRD_MAX_LINE)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %u of the header is %zu bytes, longer "
                       "than %d (the most hoct passes to Teem)", path, lineno, len,
                       IO_NRRD_MAX_LINE);
    if (f == nrrdField_data_file && (st = data_file(path, line, len, err))) return st;
    if (f == nrrdField_dimension) have_dim = 1;
    if (f == nrrdField_space || f == nrrdField_space_dimension) have_space = 1;
    if (!have_dim && per_axis(f))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %u: '%s' comes before 'dimension' "
                       "(NRRD needs the dimension first)", path, lineno,
                       airEnumStr(nrrdField, f));
    if (!have_space && per_space(f))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: line %u: '%s' comes before 'space' or "
                       "'space dimension'", path, lineno, airEnumStr(nrrdField, f));
  }
  return HOCT_OK;
}
