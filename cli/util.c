/* Shared pieces of the CLI: see cli.h. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include "cli.h"

/* ---- messages ------------------------------------------------------------------------ */

/* The bar on the terminal now, cleared before a message so that it does not end up on the
 * bar's line. */
static cli_progress_state *active_bar;

int cli_fail(const char *fmt, ...) {
  if (active_bar) cli_progress_end(active_bar);
  va_list ap;
  va_start(ap, fmt);
  fputs("hoct: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  return CLI_FAIL;
}

int cli_fail_err(const hoct_error *err) {
  /* keep it on one line even if a message ever carries a newline */
  char msg[HOCT_ERROR_MSG_MAX];
  snprintf(msg, sizeof msg, "%s", err->msg[0] ? err->msg : hoct_status_name(err->status));
  for (char *p = msg; *p; p++)
    if (*p == '\n' || *p == '\r') *p = ' ';
  return cli_fail("%s", msg);
}

int cli_usage(const char *cmd, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "hoct %s: ", cmd);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
  fprintf(stderr, "Try 'hoct %s --help' for more information.\n", cmd);
  return CLI_USAGE;
}

int cli_usage_getopt(const char *cmd) {
  fprintf(stderr, "Try 'hoct %s --help' for more information.\n", cmd);
  return CLI_USAGE;
}

/* ---- parsing ------------------------------------------------------------------------- */

int cli_parse_double(const char *s, double *out) {
  if (!s || !*s) return 0;
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (*end || end == s || errno == ERANGE || !isfinite(v)) return 0;
  *out = v;
  return 1;
}

int cli_parse_int64(const char *s, int64_t *out) {
  if (!s || !*s) return 0;
  char *end;
  errno = 0;
  long long v = strtoll(s, &end, 10);
  if (*end || end == s || errno == ERANGE) return 0;
  *out = (int64_t)v;
  return 1;
}

/* Splits "a,b,c" or "axbxc" into three parts. */
static int split3(const char *s, char parts[3][64]) {
  int n = 0;
  size_t len = 0;
  for (const char *p = s;; p++) {
    if (*p == ',' || *p == 'x' || *p == 'X' || *p == '\0') {
      if (n >= 3 || len == 0) return 0;
      parts[n][len] = '\0';
      n++;
      len = 0;
      if (!*p) break;
    } else {
      if (len >= 63) return 0;
      parts[n < 3 ? n : 2][len++] = *p;
    }
  }
  return n == 3;
}

int cli_parse_int64_3(const char *s, int64_t out[3]) {
  char parts[3][64];
  if (!s || !split3(s, parts)) return 0;
  for (int a = 0; a < 3; a++)
    if (!cli_parse_int64(parts[a], &out[a])) return 0;
  return 1;
}

int cli_parse_double_3(const char *s, double out[3]) {
  char parts[3][64];
  if (!s) return 0;
  /* spacings may contain 'x' only as separators; exponents use e */
  if (!split3(s, parts)) return 0;
  for (int a = 0; a < 3; a++)
    if (!cli_parse_double(parts[a], &out[a])) return 0;
  return 1;
}

/* ---- raw options and reading --------------------------------------------------------- */

int cli_read_option(cli_read *r, int opt, const char *arg, const char *cmd) {
  switch (opt) {
  case CLI_OPT_RAW_DIMS:
    r->raw_given = 1;
    if (!cli_parse_int64_3(arg, r->raw.dims) || r->raw.dims[0] < 2 || r->raw.dims[1] < 2 ||
        r->raw.dims[2] < 2) {
      cli_usage(cmd, "--raw-dims '%s': want three integers >= 2, e.g. 256,256,113", arg);
      return -1;
    }
    r->have_dims = 1;
    return 1;
  case CLI_OPT_RAW_TYPE:
    r->raw_given = 1;
    r->raw.type = hoct_type_from_name(arg);
    if (!r->raw.type) {
      cli_usage(cmd, "--raw-type '%s': not a type (uint8, int8, uint16, int16, int32, float32)",
                arg);
      return -1;
    }
    r->have_type = 1;
    return 1;
  case CLI_OPT_RAW_SPACING:
    r->raw_given = 1;
    if (!cli_parse_double_3(arg, r->raw.spacing) || !(r->raw.spacing[0] > 0) ||
        !(r->raw.spacing[1] > 0) || !(r->raw.spacing[2] > 0)) {
      cli_usage(cmd, "--raw-spacing '%s': want three positive numbers, e.g. 0.5,0.5,2", arg);
      return -1;
    }
    return 1;
  case CLI_OPT_RAW_BIG:
    r->raw_given = 1;
    r->raw.big_endian = 1;
    return 1;
  case CLI_OPT_RAW_OFFSET:
    r->raw_given = 1;
    if (!cli_parse_int64(arg, &r->raw.offset) || r->raw.offset < 0) {
      cli_usage(cmd, "--raw-offset '%s': want a byte count >= 0", arg);
      return -1;
    }
    return 1;
  case CLI_OPT_NAN_AS_MIN:
    r->nan_as_min = 1;
    return 1;
  case CLI_OPT_SERIES:
    r->series = arg;
    return 1;
  }
  return 0;
}

int cli_read_check(const cli_read *r, const char *cmd) {
  if (r->raw_given && (!r->have_dims || !r->have_type))
    return cli_usage(cmd, "raw input needs both --raw-dims and --raw-type");
  return CLI_OK;
}

void cli_read_opts(const cli_read *r, hoct_read_opts *opts, hoct_raw_desc *raw) {
  memset(opts, 0, sizeof *opts);
  *raw = r->raw;
  if (r->raw_given) {
    for (int a = 0; a < 3; a++)
      if (raw->spacing[a] == 0) raw->spacing[a] = 1;
    opts->raw = raw;
  }
  opts->nan_as_min = r->nan_as_min;
  opts->dicom_series = r->series;
}

int cli_read_volume(const cli_read *r, const char *path, hoct_volume **out) {
  hoct_error err = {0};
  hoct_read_opts opts;
  hoct_raw_desc raw;
  cli_read_opts(r, &opts, &raw);
  if (hoct_volume_read(path, &opts, out, &err) != HOCT_OK) {
    *out = NULL;
    /* a name in no format hoct reads is the command line's mistake, not the file's */
    if (!r->raw_given && strstr(err.msg, "unknown file type")) {
      fprintf(stderr, "hoct: %s\nTry 'hoct --help' for the inputs hoct reads.\n", err.msg);
      return CLI_USAGE;
    }
    /* the library names the file; make sure the user sees it even if it did not */
    if (!strstr(err.msg, path)) return cli_fail("%s: %s", path, err.msg);
    return cli_fail_err(&err);
  }
  return CLI_OK;
}

int cli_known_format(const char *path) {
  static const char *exts[] = {".nrrd", ".nhdr", ".nii", ".nii.gz", ".mha", ".mhd", ".vtk",
                               ".hoct"};
  size_t n = strlen(path);
  for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++) {
    size_t m = strlen(exts[i]);
    if (n >= m && strcmp(path + n - m, exts[i]) == 0) return 1;
  }
  return 0;
}

static int ends_with_ci(const char *s, const char *suf) {
  size_t n = strlen(s), m = strlen(suf);
  return n >= m && strcasecmp(s + n - m, suf) == 0;
}

int cli_volume_output_check(const char *cmd, const char *out, int gzip) {
  int nii = ends_with_ci(out, ".nii"), niigz = ends_with_ci(out, ".nii.gz");
  if (nii && gzip)
    return cli_usage(cmd, "-o '%s': --gzip with .nii: name it .nii.gz (always compressed)", out);
  if (nii || niigz || ends_with_ci(out, ".nrrd") || ends_with_ci(out, ".nhdr") ||
      !cli_is_plain_output(out) || cli_is_stdout(out))
    return CLI_OK;
  return cli_usage(cmd, "-o '%s': the output must end in " CLI_VOLUME_OUTPUTS, out);
}

hoct_status cli_write_volume(const hoct_volume *v, const char *out, int gzip, hoct_error *err) {
  if (ends_with_ci(out, ".nii") || ends_with_ci(out, ".nii.gz"))
    return hoct_volume_write_nifti(v, out, err);
  return hoct_volume_write_nrrd(v, out, gzip, err);
}

int cli_is_hoct(const char *path) {
  size_t n = strlen(path);
  if (n >= 5 && strcmp(path + n - 5, ".hoct") == 0) return 1;
  FILE *f = fopen(path, "rb");
  if (!f) return 0;
  unsigned char m[8];
  size_t got = fread(m, 1, 8, f);
  fclose(f);
  return got == 8 && memcmp(m, "HOCT\r\n\x1a\n", 8) == 0;
}

int cli_is_stdout(const char *out) {
  if (strcmp(out, "-") == 0) return 1;
  struct stat so, sb;
  return fstat(1, &so) == 0 && stat(out, &sb) == 0 && so.st_dev == sb.st_dev &&
         so.st_ino == sb.st_ino;
}

int cli_is_plain_output(const char *out) {
  struct stat sb;
  if (strcmp(out, "-") == 0 || strncmp(out, "/dev/", 5) == 0 || strncmp(out, "/proc/", 6) == 0)
    return 0;
  return stat(out, &sb) != 0 || S_ISREG(sb.st_mode);
}

int cli_same_file(const char *a, const char *b) {
  struct stat sa, sb;
  if (stat(a, &sa) != 0 || stat(b, &sb) != 0) return 0;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* ---- interruption ------------------------------------------------------------------- */

/* SIGINT, SIGTERM and SIGHUP end the command at once: the temporaries of the writes in
 * progress are removed (every output is then either complete or absent: an existing target
 * keeps its old content) and the process ends by the signal, as the shell expects. */
static volatile sig_atomic_t finishing = 0, deferred = 0;

void cli_finishing(void) { finishing = 1; }
int cli_deferred_signal(void) { return deferred; }

static void on_signal(int sig) {
  if (finishing || hoct_output_landing()) { /* an output is in place: run to the end */
    finishing = 1;
    deferred = sig;
    return;
  }
  hoct_remove_temporaries();
  static const char msg[] = "\nhoct: interrupted; files not yet complete were removed\n";
  ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)w;
  signal(sig, SIG_DFL);
  raise(sig);
}

void cli_catch_interrupts(void) {
  int sigs[3] = {SIGINT, SIGTERM, SIGHUP};
  for (int i = 0; i < 3; i++) {
    struct sigaction old, sa;
    if (sigaction(sigs[i], NULL, &old) != 0 || old.sa_handler == SIG_IGN) continue;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigfillset(&sa.sa_mask); /* the others wait: one cleanup, then the end */
    sigaction(sigs[i], &sa, NULL);
  }
}

/* ---- progress ------------------------------------------------------------------------ */

void cli_progress_init(cli_progress_state *p) {
  memset(p, 0, sizeof *p);
  p->enabled = isatty(STDERR_FILENO);
  p->last_permille = -1;
}

int cli_progress(void *ctx, const char *step, double done) {
  cli_progress_state *p = ctx;
  if (!p || !p->enabled) return 0;
  if (!step) step = "";
  if (!(done >= 0)) done = 0;
  if (done > 1) done = 1;
  int pm = (int)(done * 1000);
  int same_step = strncmp(p->step, step, sizeof p->step - 1) == 0;
  if (same_step && pm / 5 == p->last_permille / 5) return 0; /* redraw every half percent */
  if (!same_step) snprintf(p->step, sizeof p->step, "%s", step);
  p->last_permille = pm;
  enum { W = 30 };
  char bar[W + 1];
  int fill = (int)(done * W);
  for (int i = 0; i < W; i++) bar[i] = i < fill ? '#' : '.';
  bar[W] = '\0';
  fprintf(stderr, "\r%-20.20s [%s] %5.1f%%\033[K", p->step, bar, done * 100);
  fflush(stderr);
  active_bar = p;
  return 0;
}

void cli_progress_end(cli_progress_state *p) {
  if (active_bar == p) active_bar = NULL;
  if (p->enabled && p->last_permille >= 0) {
    fputs("\r\033[K", stderr);
    fflush(stderr);
  }
  p->last_permille = -1;
  p->step[0] = '\0';
}

/* ---- units and time ------------------------------------------------------------------ */

const char *cli_size(int64_t bytes, char *buf) {
  static const char *units[] = {"KiB", "MiB", "GiB", "TiB", "PiB"};
  if (bytes < 1024 && bytes > -1024) {
    snprintf(buf, 32, "%lld B", (long long)bytes);
    return buf;
  }
  double v = (double)bytes;
  int u = -1;
  while (fabs(v) >= 1024 && u < 4) {
    v /= 1024;
    u++;
  }
  snprintf(buf, 32, fabs(v) < 10 ? "%.2f %s" : fabs(v) < 100 ? "%.1f %s" : "%.0f %s", v,
           units[u]);
  return buf;
}

double cli_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- volume comparison and statistics ------------------------------------------------ */

int cli_diff(const hoct_volume *a, const hoct_volume *b, double *max_abs, double *rmse,
             int64_t *n_diff) {
  if (memcmp(a->dims, b->dims, sizeof a->dims) != 0) {
    cli_fail("volumes differ in size: %lld x %lld x %lld and %lld x %lld x %lld",
             (long long)a->dims[0], (long long)a->dims[1], (long long)a->dims[2],
             (long long)b->dims[0], (long long)b->dims[1], (long long)b->dims[2]);
    return 0;
  }
  double m = 0, ss = 0;
  int64_t nd = 0;
  int64_t nx = a->dims[0], ny = a->dims[1], nz = a->dims[2];
  for (int64_t k = 0; k < nz; k++)
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++) {
        double va = hoct_volume_get(a, i, j, k), vb = hoct_volume_get(b, i, j, k);
        double d = fabs(va - vb);
        if (d != d) d = INFINITY;
        if (d > 0) nd++;
        if (d > m) m = d;
        ss += d * d;
      }
  double n = (double)nx * (double)ny * (double)nz;
  *max_abs = m;
  *rmse = sqrt(ss / n);
  if (n_diff) *n_diff = nd;
  return 1;
}

int cli_volume_stats(const hoct_volume *v, cli_stats *s) {
  memset(s, 0, sizeof *s);
  int64_t n = hoct_volume_count(v);
  hoct_volume_range(v, &s->min, &s->max);
  /* mean and standard deviation, Welford's way so that float data stays accurate */
  double mean = 0, m2 = 0;
  int64_t idx = 0;
  int64_t nx = v->dims[0], ny = v->dims[1], nz = v->dims[2];
  double width = (s->max - s->min) / CLI_HIST_BINS;
  /* percentiles: an exact count per value for integer data with a modest range, else 65536
   * fine bins */
  int exact = v->type != HOCT_FLOAT32 && s->max - s->min < (double)(1 << 20);
  int64_t nbins = exact ? (int64_t)(s->max - s->min) + 1 : 65536;
  int64_t *fine = calloc((size_t)nbins, sizeof *fine);
  if (!fine) return 0;
  double fw = exact ? 1 : (s->max - s->min) / (double)nbins;
  for (int64_t k = 0; k < nz; k++)
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++) {
        double x = hoct_volume_get(v, i, j, k);
        idx++;
        double d = x - mean;
        mean += d / (double)idx;
        m2 += d * (x - mean);
        int b = width > 0 ? (int)((x - s->min) / width) : 0;
        if (b >= CLI_HIST_BINS) b = CLI_HIST_BINS - 1;
        if (b < 0) b = 0;
        s->hist[b]++;
        int64_t fb = exact ? (int64_t)(x - s->min) : fw > 0 ? (int64_t)((x - s->min) / fw) : 0;
        if (fb >= nbins) fb = nbins - 1;
        if (fb < 0) fb = 0;
        fine[fb]++;
      }
  s->mean = mean;
  s->stddev = n > 0 ? sqrt(m2 / (double)n) : 0;
  double qs[3] = {0.01, 0.50, 0.99}, *outs[3] = {&s->p1, &s->p50, &s->p99};
  for (int q = 0; q < 3; q++) {
    /* the smallest value with at least q * n samples at or below it */
    int64_t want = (int64_t)ceil(qs[q] * (double)n), acc = 0, b = 0;
    if (want < 1) want = 1;
    for (b = 0; b < nbins; b++) {
      acc += fine[b];
      if (acc >= want) break;
    }
    if (b >= nbins) b = nbins - 1;
    *outs[q] = exact ? s->min + (double)b : s->min + ((double)b + 0.5) * fw;
  }
  s->exact_percentiles = exact;
  free(fine);
  return 1;
}

/* ---- JSON ---------------------------------------------------------------------------- */

void cli_json_init(cli_json *j, FILE *fp) {
  memset(j, 0, sizeof *j);
  j->fp = fp;
}

static void json_indent(cli_json *j) {
  for (int i = 0; i < j->depth; i++) fputs("  ", j->fp);
}

/* Length of the valid UTF-8 sequence at p (2 to 4), or 0 when p[0] does not start one (a
 * stray continuation byte, an overlong form, a surrogate, past U+10FFFF, cut short). */
static int utf8_len(const unsigned char *p) {
  unsigned c = p[0];
  int n;
  unsigned min;
  if (c >= 0xc2 && c <= 0xdf) { n = 2; min = 0x80; }
  else if (c >= 0xe0 && c <= 0xef) { n = 3; min = 0x800; }
  else if (c >= 0xf0 && c <= 0xf4) { n = 4; min = 0x10000; }
  else return 0;
  unsigned cp = c & (0x7fu >> n);
  for (int i = 1; i < n; i++) {
    if ((p[i] & 0xc0) != 0x80) return 0; /* also stops at the terminating 0 */
    cp = cp << 6 | (p[i] & 0x3f);
  }
  if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;
  return n;
}

/* A JSON string. Bytes that are not valid UTF-8 (a file name in another encoding) come out
 * as \u00XX of the byte, so that the output is always valid JSON. */
static void json_write_string(FILE *fp, const char *s) {
  fputc('"', fp);
  for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
    if (*p >= 0x80) {
      int n = utf8_len(p);
      if (!n) fprintf(fp, "\\u%04x", *p);
      else {
        fwrite(p, 1, (size_t)n, fp);
        p += n - 1;
      }
      continue;
    }
    switch (*p) {
    case '"': fputs("\\\"", fp); break;
    case '\\': fputs("\\\\", fp); break;
    case '\n': fputs("\\n", fp); break;
    case '\r': fputs("\\r", fp); break;
    case '\t': fputs("\\t", fp); break;
    default:
      if (*p < 0x20) fprintf(fp, "\\u%04x", *p);
      else fputc(*p, fp);
    }
  }
  fputc('"', fp);
}

/* Separator, newline, indentation and key before a value. */
static void json_pre(cli_json *j, const char *key) {
  if (j->depth > 0) {
    int first = j->count[j->depth]++ == 0;
    if (j->inline_[j->depth]) {
      if (!first) fputs(", ", j->fp);
    } else {
      if (!first) fputc(',', j->fp);
      fputc('\n', j->fp);
      json_indent(j);
    }
  }
  if (key) {
    json_write_string(j->fp, key);
    fputs(": ", j->fp);
  }
}

static void json_open(cli_json *j, const char *key, char c, int one_line) {
  json_pre(j, key);
  fputc(c, j->fp);
  if (j->depth < 31) j->depth++;
  j->count[j->depth] = 0;
  /* inside a one-line container everything stays on that line */
  j->inline_[j->depth] = one_line || j->inline_[j->depth - 1];
}

static void json_close(cli_json *j, char c) {
  int had = j->count[j->depth], one_line = j->inline_[j->depth];
  if (j->depth > 0) j->depth--;
  if (had && !one_line) {
    fputc('\n', j->fp);
    json_indent(j);
  }
  fputc(c, j->fp);
}

void cli_json_object_begin(cli_json *j, const char *key) { json_open(j, key, '{', 0); }
void cli_json_object_end(cli_json *j) { json_close(j, '}'); }
void cli_json_array_begin(cli_json *j, const char *key) { json_open(j, key, '[', 0); }
void cli_json_row_begin(cli_json *j, const char *key) { json_open(j, key, '[', 1); }
void cli_json_object_row_begin(cli_json *j, const char *key) { json_open(j, key, '{', 1); }
void cli_json_array_end(cli_json *j) { json_close(j, ']'); }

void cli_json_string(cli_json *j, const char *key, const char *value) {
  json_pre(j, key);
  if (value) json_write_string(j->fp, value);
  else fputs("null", j->fp);
}

void cli_json_number(cli_json *j, const char *key, double value) {
  json_pre(j, key);
  if (!isfinite(value)) fputs("null", j->fp);
  else if (value == floor(value) && fabs(value) < 9e15) fprintf(j->fp, "%.0f", value);
  else {
    char buf[40];
    snprintf(buf, sizeof buf, "%.15g", value);
    if (strtod(buf, NULL) != value) snprintf(buf, sizeof buf, "%.17g", value);
    fputs(buf, j->fp);
  }
}

void cli_json_int(cli_json *j, const char *key, int64_t value) {
  json_pre(j, key);
  fprintf(j->fp, "%lld", (long long)value);
}

void cli_json_bool(cli_json *j, const char *key, int value) {
  json_pre(j, key);
  fputs(value ? "true" : "false", j->fp);
}

void cli_json_null(cli_json *j, const char *key) {
  json_pre(j, key);
  fputs("null", j->fp);
}

void cli_json_finish(cli_json *j) {
  fputc('\n', j->fp);
  fflush(j->fp);
}

void cli_json_io(cli_json *j, const char *in, const char *out, const hoct_volume *v) {
  cli_json_string(j, "input", in);
  cli_json_string(j, "output", out);
  cli_json_row_begin(j, "dims");
  for (int a = 0; a < 3; a++) cli_json_int(j, NULL, v->dims[a]);
  cli_json_array_end(j);
  cli_json_string(j, "type", hoct_type_name(v->type));
}

int cli_default_threads(void) {
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n < 1 ? 1 : n > 16 ? 16 : (int)n;
}

hoct_status cli_load_tree(const char *path, int threads, hoct_tree **out, hoct_error *err) {
  hoct_status st = hoct_tree_open(path, out, err);
  if (st) return st;
  hoct_tree_set_threads(*out, threads);
  st = hoct_tree_decode_all(*out, err);
  if (st) {
    hoct_tree_free(*out);
    *out = NULL;
  }
  return st;
}

/* Bytes, or a number and a unit, case-insensitively: B; KB, MB, GB, TB (powers of 1000);
 * KiB, MiB, GiB, TiB and K, M, G, T (powers of 1024). */
int cli_parse_size(const char *s, int64_t *out) {
  static const struct {
    const char *unit;
    double bytes;
  } units[] = {{"", 1},          {"b", 1},          {"kb", 1e3},      {"mb", 1e6},
               {"gb", 1e9},      {"tb", 1e12},      {"kib", 1024.0},  {"mib", 1048576.0},
               {"gib", 1073741824.0}, {"tib", 1099511627776.0}, {"k", 1024.0},
               {"m", 1048576.0}, {"g", 1073741824.0}, {"t", 1099511627776.0}};
  if (!isdigit((unsigned char)s[0]) && s[0] != '.') return 0; /* no sign, "inf" or "nan" */
  if (strchr(s, 'x') || strchr(s, 'X')) return 0;             /* no hexadecimal */
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || errno == ERANGE || !isfinite(v) || v < 0) return 0;
  while (*end == ' ') end++;
  double m = 0;
  for (size_t i = 0; i < sizeof units / sizeof units[0] && m == 0; i++)
    if (strcasecmp(end, units[i].unit) == 0) m = units[i].bytes;
  if (m == 0) return 0;
  double b = floor(v * m);
  if (b > 9.0e18) return 0;
  *out = (int64_t)b;
  return 1;
}
