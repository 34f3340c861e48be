/* Bad input and the NRRD writer.
 *
 * 1. Every file of tests/bad/README.md's table is refused: no volume, a one-line message
 *    that starts with the path and holds the table's reason word, and nothing printed on
 *    stderr by the library (fd 2 is redirected to a file while reading). Plus cases built
 *    here: missing files, a folder, a FIFO as a data file (must not hang), raw descriptions,
 *    the NaN policy (count, first position, nan_as_min).
 *    Good seeds (tests/bad/ok*) read with their hand-checked geometry (TransformMatrix order,
 *    sform columns), then every truncation must fail and every byte flip must end in a
 *    sane volume or a proper message (and, under the sanitizers, no crash).
 * 2. NRRD write round trip: every type x raw/gzip x .nrrd/.nhdr x four geometries reads back
 *    with the same bits and geometry, and teem-unu (when installed) decodes the same samples
 *    from every type x encoding x layout; "-" writes to stdout.
 * 3. Atomic writes: into a missing folder fails and leaves nothing; a write that fails
 *    part-way (file size limit) leaves the existing target(s) unchanged and no stray file. */
#include <dirent.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include "testutil.h"

static int host_big(void) {
  const uint16_t one = 1;
  return *(const unsigned char *)&one == 0;
}

static const char *src_dir(void) {
  const char *s = getenv("HOCT_TEST_SRC");
  return s ? s : "../tests";
}

/* ---- stderr capture ------------------------------------------------------------------- */
static int saved_fd = -1;
static char cap_path[1024];

static void capture_begin(void) {
  fflush(stderr);
  snprintf(cap_path, sizeof cap_path, "%s", hoct_test_path("stderr.txt"));
  int fd = open(cap_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  saved_fd = dup(2);
  dup2(fd, 2);
  close(fd);
}

static long capture_end(void) {
  fflush(stderr);
  dup2(saved_fd, 2);
  close(saved_fd);
  struct stat sb;
  return stat(cap_path, &sb) == 0 ? (long)sb.st_size : -1;
}

/* ---- expected failures ---------------------------------------------------------------- */
static void expect_fail(const char *path, const hoct_read_opts *opts, const char *word) {
  hoct_error err;
  memset(&err, 0, sizeof err);
  hoct_volume *v = (hoct_volume *)&err; /* must come back NULL */
  hoct_status st = hoct_volume_read(path, opts, &v, &err);
  CHECKF(st != HOCT_OK, "%s: read succeeded, expected a failure with \"%s\"", path, word);
  if (st == HOCT_OK) {
    hoct_volume_free(v);
    return;
  }
  CHECKF(v == NULL, "%s: *out is not NULL after a failure", path);
  CHECKF(err.status == st, "%s: err.status %d, returned %d", path, err.status, st);
  CHECKF(strncmp(err.msg, path, strlen(path)) == 0 && err.msg[strlen(path)] == ':',
         "%s: message does not start with the path: %s", path, err.msg);
  CHECKF(strstr(err.msg, word) != NULL, "%s: message lacks \"%s\": %s", path, word, err.msg);
  CHECKF(strchr(err.msg, '\n') == NULL, "%s: message is not one line: %s", path, err.msg);
}

static int bad_table(void) {
  char readme[1024], line[1024];
  snprintf(readme, sizeof readme, "%s/bad/README.md", src_dir());
  FILE *fp = fopen(readme, "r");
  if (!fp) {
    fprintf(stderr, "cannot open %s\n", readme);
    hoct_test_failures++;
    return 0;
  }
  int n = 0;
  hoct_raw_desc raw = {{4, 4, 4}, HOCT_UINT16, {0, 0, 0}, 0, 0};
  hoct_read_opts ropts = {.raw = &raw};
  while (fgets(line, sizeof line, fp)) {
    char file[256], word[128];
    if (strncmp(line, "| ", 2) != 0 || strncmp(line, "| file ", 7) == 0 ||
        strncmp(line, "| ---", 5) == 0)
      continue;
    if (sscanf(line, "| %255[^ |] | %127[^|]|", file, word) != 2) continue;
    size_t wl = strlen(word);
    while (wl && word[wl - 1] == ' ') word[--wl] = 0;
    char path[1400];
    snprintf(path, sizeof path, "%s/bad/%s", src_dir(), file);
    expect_fail(path, strstr(file, ".raw") ? &ropts : NULL, word);
    n++;
  }
  fclose(fp);
  CHECKF(n >= 60, "only %d bad files in the table", n);
  return n;
}

static void built_cases(void) {
  char p[1400];
  /* missing files, one per reader */
  const char *exts[] = {"nrrd", "nhdr", "nii", "nii.gz", "mha", "mhd", "vtk"};
  for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++) {
    snprintf(p, sizeof p, "%s/absent.%s", hoct_test_tmpdir(), exts[i]);
    expect_fail(p, NULL, "cannot open");
  }
  hoct_raw_desc raw = {{4, 4, 4}, HOCT_UINT16, {0, 0, 0}, 0, 0};
  hoct_read_opts ropts = {.raw = &raw};
  expect_fail(hoct_test_path("absent.raw"), &ropts, "cannot open");
  expect_fail(hoct_test_path("absent.dat"), NULL, "unknown file type");
  /* a folder under a reader's name */
  snprintf(p, sizeof p, "%s", hoct_test_path("folder.nii"));
  mkdir(p, 0755);
  expect_fail(p, NULL, "not a regular file");
  /* a FIFO as the data file: refused without opening it (opening would block) */
  snprintf(p, sizeof p, "%s", hoct_test_path("fifo.raw"));
  CHECK(mkfifo(p, 0644) == 0);
  FILE *h = fopen(hoct_test_path("fifo.nhdr"), "w");
  fprintf(h, "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
             "data file: fifo.raw\n");
  fclose(h);
  alarm(20); /* a hang fails the test instead of stalling it */
  expect_fail(hoct_test_path("fifo.nhdr"), NULL, "not a regular file");
  expect_fail(hoct_test_path("fifo.raw"), &ropts, "not a regular file");
  /* the same, with the field named as Teem also reads it: in capitals, and after a comment
   * that ends with a CR (Teem ends lines at CR too) */
  h = fopen(hoct_test_path("fifo_caps.nhdr"), "w");
  fprintf(h, "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
             "Data File: fifo.raw\n");
  fclose(h);
  expect_fail(hoct_test_path("fifo_caps.nhdr"), NULL, "not a regular file");
  h = fopen(hoct_test_path("fifo_cr.nhdr"), "w");
  fprintf(h, "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
             "# data\rdata file: fifo.raw\n");
  fclose(h);
  expect_fail(hoct_test_path("fifo_cr.nhdr"), NULL, "not a regular file");
  alarm(0);
  /* raw descriptions */
  unsigned char bytes[128] = {0};
  FILE *fp = fopen(hoct_test_path("ok.raw"), "wb");
  fwrite(bytes, 1, sizeof bytes, fp);
  fclose(fp);
  hoct_raw_desc d1 = {{4, 1, 32}, HOCT_UINT8, {0, 0, 0}, 0, 0};
  hoct_read_opts o1 = {.raw = &d1};
  expect_fail(hoct_test_path("ok.raw"), &o1, "at least 2");
  hoct_raw_desc d2 = {{4, 4, 4}, (hoct_type)42, {0, 0, 0}, 0, 0};
  hoct_read_opts o2 = {.raw = &d2};
  expect_fail(hoct_test_path("ok.raw"), &o2, "type");
  hoct_raw_desc d3 = {{4, 4, 4}, HOCT_UINT8, {0, 0, 0}, 0, 0};
  hoct_read_opts o3 = {.raw = &d3};
  expect_fail(hoct_test_path("ok.raw"), &o3, "mismatch");
  hoct_raw_desc d4 = {{4, 4, 4}, HOCT_UINT16, {0, 0, 0}, 0, 8};
  hoct_read_opts o4 = {.raw = &d4};
  expect_fail(hoct_test_path("ok.raw"), &o4, "truncated");
  hoct_raw_desc d5 = {{INT64_MAX / 2, 4, 4}, HOCT_UINT8, {0, 0, 0}, 0, 0};
  hoct_read_opts o5 = {.raw = &d5};
  expect_fail(hoct_test_path("ok.raw"), &o5, "too many samples");
  hoct_raw_desc d6 = {{4, 4, 4}, HOCT_UINT16, {1, -2, 1}, 0, 0};
  hoct_read_opts o6 = {.raw = &d6};
  expect_fail(hoct_test_path("ok.raw"), &o6, "spacing");
}

/* Teem quotes header lines and the path in messages formatted into a 1025-byte buffer:
 * hoct refuses lines it may quote above IO_NRRD_MAX_LINE (512) and paths above
 * IO_NRRD_MAX_PATH (768) before Teem runs; comments and key/value pairs may be long. */
static void nrrd_long(void) {
  /* good: a 5000-byte comment, a 5000-byte key/value pair, %.17g space directions and a
   * content line of exactly 512 bytes still read */
  char p[1400];
  snprintf(p, sizeof p, "%s", hoct_test_path("long_ok.nrrd"));
  FILE *fp = fopen(p, "wb");
  fprintf(fp, "NRRD0004\n# ");
  for (int i = 0; i < 5000; i++) fputc('c', fp);
  fprintf(fp, "\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n"
              "space directions: (-0.12345678901234567,-1.2345678901234567e-300,"
              "0.98765432109876543) (1.2345678901234567e-300,0.98765432109876543,"
              "0.12345678901234567) (-0.98765432109876543,1.2345678901234567e-300,"
              "-0.12345678901234567)\nspace origin: (-123.45678901234567,-0.12345678901234567,"
              "12345.678901234567)\ncontent: ");
  for (int i = 0; i < 512 - 9; i++) fputc('x', fp);
  fprintf(fp, "\nlong key ");
  for (int i = 0; i < 300; i++) fputc('k', fp);
  fprintf(fp, ":=");
  for (int i = 0; i < 5000; i++) fputc('v', fp);
  fprintf(fp, "\nkinds: domain domain domain\nencoding: raw\n\n");
  for (int i = 0; i < 8; i++) fputc(i, fp);
  fclose(fp);
  hoct_error err;
  hoct_volume *v = NULL;
  if (hoct_volume_read(p, NULL, &v, &err) == HOCT_OK) {
    CHECKF(v->dims[0] == 2 && ((uint8_t *)v->data)[7] == 7, "long_ok.nrrd: dims or samples");
    hoct_volume_free(v);
  } else {
    CHECKF(0, "long_ok.nrrd: %s", err.msg);
  }
  /* a path of 776 bytes and one of 1002 (Teem quotes the path): refused before Teem; one of
   * 700 with a bad header: Teem's own message, no overflow */
  static const size_t lens[] = {700, 776, 1002};
  for (size_t k = 0; k < sizeof lens / sizeof lens[0]; k++) {
    char dir[1100];
    size_t dl = (size_t)snprintf(dir, sizeof dir, "%s", hoct_test_tmpdir());
    while (dl + 1 + 200 + 7 <= lens[k]) {
      dir[dl++] = '/';
      memset(dir + dl, 'D', 200);
      dl += 200;
      dir[dl] = 0;
      mkdir(dir, 0755);
    }
    size_t pad = lens[k] - dl - 7; /* "/" + pad + ".nrrd" + "x" */
    char q[1200];
    memcpy(q, dir, dl);
    q[dl] = '/';
    q[dl + 1] = 'x';
    memset(q + dl + 2, 'P', pad);
    memcpy(q + dl + 2 + pad, ".nrrd", 6);
    CHECKF(strlen(q) == lens[k], "path of %zu bytes, wanted %zu", strlen(q), lens[k]);
    fp = fopen(q, "wb");
    CHECKF(fp != NULL, "cannot create the %zu-byte path", lens[k]);
    if (!fp) continue;
    fprintf(fp, "NRRD0004\ntype: uint8\nencoding: raw\n\n");
    fclose(fp);
    v = NULL;
    hoct_status st = hoct_volume_read(q, NULL, &v, &err);
    hoct_status want = lens[k] > 768 ? HOCT_ERR_UNSUPPORTED : HOCT_ERR_FORMAT;
    CHECKF(st == want && v == NULL, "%zu-byte path: status %d, wanted %d", lens[k], st, want);
    CHECKF(strncmp(err.msg, q, strlen(err.msg) < strlen(q) ? strlen(err.msg) : strlen(q)) == 0,
           "%zu-byte path: message does not start with the path", lens[k]);
  }
}

static void nan_policy(void) {
  char p[1400], q[1400];
  snprintf(p, sizeof p, "%s/bad/nrrd_nan.nrrd", src_dir());
  snprintf(q, sizeof q, "%s/bad/nrrd_inf.nrrd", src_dir());
  hoct_error err;
  hoct_volume *v;
  /* the count and the first position */
  expect_fail(p, NULL, "2 NaN and 0 Inf");
  expect_fail(p, NULL, "(1, 1, 0)");
  expect_fail(q, NULL, "(0, 1, 1)");
  hoct_read_opts o = {.nan_as_min = 1};
  /* nan_as_min: NaN becomes the smallest finite value (0 here) */
  if (hoct_volume_read(p, &o, &v, &err) == HOCT_OK) {
    const float *f = v->data;
    CHECKF(f[3] == 0 && f[5] == 0 && f[1] == 1 && f[7] == 7, "nan_as_min: %g %g", f[3], f[5]);
    hoct_volume_free(v);
  } else {
    CHECKF(0, "nan_as_min read failed: %s", err.msg);
  }
  /* Inf stays an error */
  expect_fail(q, &o, "Inf");
  /* a raw float file with NaN at a known place */
  float buf[27];
  for (int i = 0; i < 27; i++) buf[i] = (float)i - 5;
  buf[1 + 3 * (2 + 3 * 1)] = NAN; /* (1, 2, 1) */
  buf[26] = NAN;
  FILE *fp = fopen(hoct_test_path("nan.raw"), "wb");
  fwrite(buf, sizeof buf[0], 27, fp);
  fclose(fp);
  hoct_raw_desc d = {{3, 3, 3}, HOCT_FLOAT32, {0, 0, 0}, 0, 0};
  hoct_read_opts ro = {.raw = &d};
  d.big_endian = host_big();
  expect_fail(hoct_test_path("nan.raw"), &ro, "2 NaN and 0 Inf samples; the first, at (1, 2, 1)");
  ro.nan_as_min = 1;
  if (hoct_volume_read(hoct_test_path("nan.raw"), &ro, &v, &err) == HOCT_OK) {
    const float *f = v->data;
    CHECKF(f[16] == -5 && f[26] == -5 && f[0] == -5 && f[25] == 20, "nan_as_min raw: %g %g",
           f[16], f[26]);
    hoct_volume_free(v);
  } else {
    CHECKF(0, "nan_as_min raw read failed: %s", err.msg);
  }
}

/* ---- good seeds, truncated at every length and flipped byte by byte ---------------------- */
static unsigned char *slurp(const char *path, size_t *n) {
  *n = 0;
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  unsigned char *b = malloc(1 << 16);
  *n = fread(b, 1, 1 << 16, fp);
  fclose(fp);
  return b;
}

static void spit(const char *path, const unsigned char *b, size_t n) {
  FILE *fp = fopen(path, "wb");
  if (n) fwrite(b, 1, n, fp);
  fclose(fp);
}

/* A read that succeeded must give a sane volume; one that failed, a proper message. */
static void check_outcome(const char *path, hoct_status st, hoct_volume *v, const hoct_error *err) {
  if (st != HOCT_OK) {
    CHECKF(v == NULL && strncmp(err->msg, path, strlen(path)) == 0 &&
           !strchr(err->msg, '\n'), "%s: bad failure report: %s", path, err->msg);
    return;
  }
  int ok = v && v->data;
  for (int a = 0; ok && a < 3; a++) {
    double c = 0;
    for (int r = 0; r < 3; r++) c += v->direction[r][a] * v->direction[r][a];
    ok = v->dims[a] >= 2 && v->spacing[a] > 0 && isfinite(v->spacing[a]) &&
         isfinite(v->origin[a]) && fabs(c - 1) < 1e-9;
  }
  CHECKF(ok, "%s: read succeeded with an insane volume", path);
  hoct_volume_free(v);
}

static void seeds(void) {
  static const struct {
    const char *name;
    int oblique;       /* 1: D rotates x-y by (0.8, 0.6), spacing 1 1 2, origin 1 2 3 */
    hoct_space space;
    int tolerant;      /* a truncated copy may still read (ASCII) */
  } seed[] = {
    {"ok_attached.nrrd", 1, HOCT_SPACE_LPS, 0}, {"ok_gzip.nrrd", 0, HOCT_SPACE_UNKNOWN, 0},
    {"ok.nii", 1, HOCT_SPACE_RAS, 0}, {"ok.nii.gz", 1, HOCT_SPACE_RAS, 0},
    {"ok.mha", 1, HOCT_SPACE_LPS, 0}, {"ok_z.mha", 0, HOCT_SPACE_LPS, 0},
    {"ok.vtk", 0, HOCT_SPACE_UNKNOWN, 0}, {"ok_ascii.vtk", 0, HOCT_SPACE_UNKNOWN, 1},
    /* HeaderSize and MSB in a detached .mhd (its copies cannot find the data file: they
     * must fail, or read when only the last newline is cut); ASPECT_RATIO, an empty title,
     * no LOOKUP_TABLE */
    {"ok_hs.mhd", 0, HOCT_SPACE_LPS, 1}, {"ok_aspect.vtk", 0, HOCT_SPACE_UNKNOWN, 0}};
  int reads = 0;
  for (size_t s = 0; s < sizeof seed / sizeof seed[0]; s++) {
    char path[1400];
    snprintf(path, sizeof path, "%s/bad/%s", src_dir(), seed[s].name);
    hoct_error err;
    hoct_volume *v = NULL;
    if (hoct_volume_read(path, NULL, &v, &err) != HOCT_OK) {
      CHECKF(0, "%s: %s", seed[s].name, err.msg);
      continue;
    }
    CHECKF(v->type == HOCT_INT16 && v->dims[0] == 3 && v->dims[1] == 3 && v->dims[2] == 3,
           "%s: type or dims", seed[s].name);
    for (int i = 0; i < 27; i++)
      CHECKF(((int16_t *)v->data)[i] == i * 1000 - 13000, "%s: sample %d is %d", seed[s].name,
             i, ((int16_t *)v->data)[i]);
    CHECKF(v->space == seed[s].space, "%s: space %s", seed[s].name, hoct_space_name(v->space));
    if (seed[s].oblique) {
      /* column a of D is the direction of index axis a: for MetaImage, TransformMatrix
       * numbers 3a..3a+2 (ITK's order); for NIfTI, column a of the sform */
      const double D[3][3] = {{0.8, -0.6, 0}, {0.6, 0.8, 0}, {0, 0, 1}};
      int ok = 1;
      for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) ok &= fabs(v->direction[r][c] - D[r][c]) < 1e-7;
      ok &= fabs(v->spacing[0] - 1) < 1e-7 && fabs(v->spacing[1] - 1) < 1e-7 &&
            fabs(v->spacing[2] - 2) < 1e-7;
      ok &= v->origin[0] == 1 && v->origin[1] == 2 && v->origin[2] == 3;
      CHECKF(ok, "%s: geometry: D row 0 = %g %g %g, spacing %g %g %g", seed[s].name,
             v->direction[0][0], v->direction[0][1], v->direction[0][2], v->spacing[0],
             v->spacing[1], v->spacing[2]);
    }
    if (strcmp(seed[s].name, "ok_aspect.vtk") == 0)
      CHECKF(v->spacing[0] == 1 && v->spacing[1] == 1 && v->spacing[2] == 2,
             "ASPECT_RATIO: spacing %g %g %g", v->spacing[0], v->spacing[1], v->spacing[2]);
    hoct_volume_free(v);
    size_t n;
    unsigned char *b = slurp(path, &n), *c = malloc(n + 1);
    if (!b) continue;
    const char *dot = strchr(seed[s].name, '.');
    char mut[1400];
    snprintf(mut, sizeof mut, "%s/mut%s", hoct_test_tmpdir(), dot);
    for (size_t len = 0; len < n; len++) {
      spit(mut, b, len);
      v = NULL;
      hoct_status st = hoct_volume_read(mut, NULL, &v, &err);
      if (!seed[s].tolerant)
        CHECKF(st != HOCT_OK, "%s cut to %zu of %zu bytes still reads", seed[s].name, len, n);
      check_outcome(mut, st, v, &err);
      reads++;
    }
    for (size_t i = 0; i < n; i++)
      for (int f = 0; f < 2; f++) {
        memcpy(c, b, n);
        c[i] ^= f ? 0xFF : 0x01;
        spit(mut, c, n);
        v = NULL;
        hoct_status st = hoct_volume_read(mut, NULL, &v, &err);
        check_outcome(mut, st, v, &err);
        reads++;
      }
    free(b);
    free(c);
  }
  printf("test_io_bad: %d truncated or flipped copies read\n", reads);
}

/* ---- the writer ----------------------------------------------------------------------- */
static hoct_volume *pattern(hoct_type t, const int64_t dims[3]) {
  hoct_volume *v;
  hoct_error err;
  REQUIRE_OK(hoct_volume_create(dims, t, &v, &err), err);
  int64_t n = hoct_volume_count(v);
  double lo = hoct_type_min(t), hi = hoct_type_max(t);
  for (int64_t i = 0; i < n; i++) {
    uint64_t x = (uint64_t)i * 2654435761u + 12345;
    switch (t) {
    case HOCT_UINT8: ((uint8_t *)v->data)[i] = (uint8_t)x; break;
    case HOCT_INT8: ((int8_t *)v->data)[i] = (int8_t)(uint8_t)x; break;
    case HOCT_UINT16: ((uint16_t *)v->data)[i] = (uint16_t)x; break;
    case HOCT_INT16: ((int16_t *)v->data)[i] = (int16_t)(uint16_t)x; break;
    case HOCT_INT32: ((int32_t *)v->data)[i] = (int32_t)(uint32_t)x; break;
    case HOCT_FLOAT32: ((float *)v->data)[i] = (float)((double)(x % 100000) * 0.37 - 1.5e4); break;
    }
  }
  /* both extremes of the type */
  if (t == HOCT_FLOAT32) {
    ((float *)v->data)[0] = -3.4e38f;
    ((float *)v->data)[1] = 3.4e38f;
  } else {
    (void)lo; (void)hi;
    memset(v->data, 0, hoct_type_size(t)); /* 0 */
    switch (t) {
    case HOCT_INT8: ((int8_t *)v->data)[0] = -128; ((int8_t *)v->data)[1] = 127; break;
    case HOCT_INT16: ((int16_t *)v->data)[0] = -32768; ((int16_t *)v->data)[1] = 32767; break;
    case HOCT_INT32: ((int32_t *)v->data)[0] = INT32_MIN; ((int32_t *)v->data)[1] = INT32_MAX; break;
    case HOCT_UINT8: ((uint8_t *)v->data)[1] = 255; break;
    case HOCT_UINT16: ((uint16_t *)v->data)[1] = 65535; break;
    default: break;
    }
  }
  return v;
}

/* Geometry variants: 0 LPS oblique, 1 unknown space + identity (spacings), 2 unknown space
 * oblique, 3 RAS with a flipped axis. */
static void set_geometry(hoct_volume *v, int g) {
  const double c = 0.6, s = 0.8;
  double sp[3] = {0.49, 0.51, 2.0}, org[3] = {-120.5, 33.25, 1e-3};
  memcpy(v->spacing, sp, sizeof sp);
  memset(v->direction, 0, sizeof v->direction);
  memset(v->origin, 0, sizeof v->origin);
  v->space = HOCT_SPACE_UNKNOWN;
  if (g == 1) {
    for (int a = 0; a < 3; a++) v->direction[a][a] = 1;
    return;
  }
  memcpy(v->origin, org, sizeof org);
  v->direction[0][0] = c; v->direction[1][0] = s;
  v->direction[0][1] = -s; v->direction[1][1] = c;
  v->direction[2][2] = g == 3 ? -1 : 1;
  v->space = g == 0 ? HOCT_SPACE_LPS : g == 3 ? HOCT_SPACE_RAS : HOCT_SPACE_UNKNOWN;
}

static int same_geometry(const hoct_volume *a, const hoct_volume *b) {
  if (a->space != b->space) return 0;
  for (int i = 0; i < 3; i++) {
    if (fabs(a->spacing[i] - b->spacing[i]) > 1e-12 * b->spacing[i]) return 0;
    if (fabs(a->origin[i] - b->origin[i]) > 1e-12 * (1 + fabs(b->origin[i]))) return 0;
    for (int j = 0; j < 3; j++)
      if (fabs(a->direction[i][j] - b->direction[i][j]) > 1e-12) return 0;
  }
  return 1;
}

static int file_contains(const char *path, const char *s) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  char buf[4096];
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  fclose(fp);
  buf[n] = 0;
  return strstr(buf, s) != NULL;
}

static void round_trip(void) {
  const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16, HOCT_INT32,
                             HOCT_FLOAT32};
  const int64_t dims[3] = {7, 5, 3};
  int count = 0, unu_checked = 0;
  int unu = hoct_test_system("teem-unu about >/dev/null 2>&1") == 0;
  if (!unu) fprintf(stderr, "note: teem-unu absent; written files checked by hoct only\n");
  for (size_t t = 0; t < 6; t++)
    for (int gz = 0; gz < 2; gz++)
      for (int det = 0; det < 2; det++)
        for (int g = 0; g < 4; g++) {
          hoct_volume *v = pattern(types[t], dims), *w = NULL;
          set_geometry(v, g);
          char name[128];
          snprintf(name, sizeof name, "rt_%s_%d_%d.%s", hoct_type_name(types[t]), gz, g,
                   det ? "nhdr" : "nrrd");
          const char *path = hoct_test_path(name);
          hoct_error err;
          hoct_status st = hoct_volume_write_nrrd(v, path, gz, &err);
          CHECKF(st == HOCT_OK, "%s: write failed: %s", name, err.msg);
          if (st == HOCT_OK) {
            st = hoct_volume_read(path, NULL, &w, &err);
            CHECKF(st == HOCT_OK, "%s: read back failed: %s", name, err.msg);
          }
          if (w) {
            CHECKF(hoct_test_same_bits(v, w), "%s: samples differ", name);
            CHECKF(same_geometry(v, w), "%s: geometry differs", name);
            CHECKF(file_contains(path, g == 1 ? "spacings:" : "space directions:"),
                   "%s: header lacks the expected geometry field", name);
            CHECKF(file_contains(path, gz ? "encoding: gzip" : "encoding: raw"),
                   "%s: header lacks the encoding", name);
            if (det) {
              char dp[1100];
              snprintf(dp, sizeof dp, "%.*s%s", (int)(strlen(path) - 5), path,
                       gz ? ".raw.gz" : ".raw");
              CHECKF(access(dp, F_OK) == 0, "%s: no data file %s", name, dp);
            }
            count++;
            /* an independent reader: teem-unu decodes the file into a plain raw */
            if (g == 0 && unu) {
              char cmd[3000], back[1100];
              snprintf(back, sizeof back, "%s", hoct_test_path("unu_back.nhdr"));
              snprintf(cmd, sizeof cmd, "teem-unu save -f nrrd -e raw -en %s -i '%s' -o '%s'",
                       host_big() ? "big" : "little", path, back);
              CHECKF(hoct_test_system(cmd) == 0, "%s: teem-unu cannot read it", name);
              size_t nb = (size_t)hoct_volume_count(v) * hoct_type_size(v->type), got = 0;
              unsigned char *raw = malloc(nb + 1);
              back[strlen(back) - 5] = 0;
              strcat(back, ".raw");
              FILE *rf = fopen(back, "rb");
              if (rf) {
                got = fread(raw, 1, nb + 1, rf);
                fclose(rf);
              }
              CHECKF(got == nb && memcmp(raw, v->data, nb) == 0,
                     "%s: teem-unu reads other samples (%zu bytes)", name, got);
              free(raw);
              unu_checked++;
            }
          }
          hoct_volume_free(v);
          hoct_volume_free(w);
        }
  CHECKF(count == 96, "%d of 96 round trips", count);
  CHECKF(!unu || unu_checked == 24, "%d of 24 files checked with teem-unu", unu_checked);

  /* "-": an attached NRRD on standard output */
  hoct_volume *v = pattern(HOCT_INT16, dims), *w = NULL;
  set_geometry(v, 0);
  const char *out = hoct_test_path("stdout.nrrd");
  fflush(stdout);
  int saved = dup(1), fd = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(fd, 1);
  close(fd);
  hoct_error err;
  hoct_status st = hoct_volume_write_nrrd(v, "-", 1, &err);
  fflush(stdout);
  dup2(saved, 1);
  close(saved);
  CHECKF(st == HOCT_OK, "write to -: %s", err.msg);
  st = hoct_volume_read(out, NULL, &w, &err);
  CHECKF(st == HOCT_OK, "read of what went to stdout: %s", err.msg);
  if (w) CHECK(hoct_test_same_bits(v, w) && same_geometry(v, w));
  hoct_volume_free(w);
  hoct_volume_free(v);
}

/* Names in a folder other than . and .. */
static int folder_entries(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  int n = 0;
  struct dirent *e;
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
  closedir(d);
  return n;
}

static int file_is(const char *path, const char *content) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  char buf[256];
  size_t n = fread(buf, 1, sizeof buf, fp);
  fclose(fp);
  return n == strlen(content) && memcmp(buf, content, n) == 0;
}

static void atomic_writes(void) {
  const int64_t big[3] = {64, 64, 64};
  hoct_volume *v = pattern(HOCT_UINT16, big);
  hoct_error err;
  /* into a folder that does not exist */
  char p[1400];
  snprintf(p, sizeof p, "%s/no/such/folder/x.nrrd", hoct_test_tmpdir());
  CHECK(hoct_volume_write_nrrd(v, p, 0, &err) == HOCT_ERR_IO);
  CHECKF(strstr(err.msg, p) == err.msg, "message does not start with the path: %s", err.msg);
  snprintf(p, sizeof p, "%s/no/x.nhdr", hoct_test_tmpdir());
  CHECK(hoct_volume_write_nrrd(v, p, 1, &err) == HOCT_ERR_IO);
  snprintf(p, sizeof p, "%s/no", hoct_test_tmpdir());
  CHECK(access(p, F_OK) != 0);

  /* a write that fails part-way: the file size limit stops it after 4 KiB */
  char dir[1100];
  snprintf(dir, sizeof dir, "%s", hoct_test_path("atomic"));
  CHECK(mkdir(dir, 0755) == 0);
  char target[1200], hdr[1200], raw[1200];
  snprintf(target, sizeof target, "%s/old.nrrd", dir);
  snprintf(hdr, sizeof hdr, "%s/old.nhdr", dir);
  snprintf(raw, sizeof raw, "%s/old.raw", dir);
  FILE *fp = fopen(target, "w"); fputs("old nrrd", fp); fclose(fp);
  fp = fopen(hdr, "w"); fputs("old header", fp); fclose(fp);
  fp = fopen(raw, "w"); fputs("old data", fp); fclose(fp);
  struct rlimit old, lim;
  getrlimit(RLIMIT_FSIZE, &old);
  lim = old;
  lim.rlim_cur = 4096;
  signal(SIGXFSZ, SIG_IGN);
  CHECK(setrlimit(RLIMIT_FSIZE, &lim) == 0);
  hoct_status s1 = hoct_volume_write_nrrd(v, target, 0, &err);
  hoct_status s2 = hoct_volume_write_nrrd(v, hdr, 0, &err);
  setrlimit(RLIMIT_FSIZE, &old);
  signal(SIGXFSZ, SIG_DFL);
  CHECKF(s1 != HOCT_OK, "the write over old.nrrd did not fail");
  CHECKF(s2 != HOCT_OK, "the write over old.nhdr did not fail");
  CHECK(file_is(target, "old nrrd"));
  CHECK(file_is(hdr, "old header"));
  CHECK(file_is(raw, "old data"));
  CHECKF(folder_entries(dir) == 3, "%d files in the folder, expected the 3 old ones",
         folder_entries(dir));
  /* the same writes without the limit succeed and replace both files of the .nhdr */
  CHECK(hoct_volume_write_nrrd(v, hdr, 0, &err) == HOCT_OK);
  hoct_volume *w = NULL;
  CHECK(hoct_volume_read(hdr, NULL, &w, &err) == HOCT_OK);
  if (w) CHECK(hoct_test_same_bits(v, w));
  hoct_volume_free(w);
  CHECK(folder_entries(dir) == 3);
  /* the header's rename fails after the data file is already in place (the header's name
   * is taken by a folder): the old data file must come back */
  char dir2[1100], hdir[1200], raw2[1200];
  snprintf(dir2, sizeof dir2, "%s", hoct_test_path("atomic2"));
  CHECK(mkdir(dir2, 0755) == 0);
  snprintf(hdir, sizeof hdir, "%s/x.nhdr", dir2);
  snprintf(raw2, sizeof raw2, "%s/x.raw", dir2);
  CHECK(mkdir(hdir, 0755) == 0);
  fp = fopen(raw2, "w"); fputs("old data", fp); fclose(fp);
  CHECK(hoct_volume_write_nrrd(v, hdir, 0, &err) == HOCT_ERR_IO);
  CHECKF(file_is(raw2, "old data"), "the old data file was not put back");
  CHECKF(folder_entries(dir2) == 2, "%d entries in the folder, expected 2", folder_entries(dir2));
  /* the same with no old data file: the new one must not stay */
  unlink(raw2);
  CHECK(hoct_volume_write_nrrd(v, hdir, 1, &err) == HOCT_ERR_IO);
  CHECKF(folder_entries(dir2) == 1, "%d entries in the folder, expected 1", folder_entries(dir2));
  /* a volume the writer refuses creates nothing */
  v->spacing[1] = NAN;
  snprintf(p, sizeof p, "%s/nan.nrrd", dir);
  CHECK(hoct_volume_write_nrrd(v, p, 0, &err) == HOCT_ERR_ARG);
  CHECK(access(p, F_OK) != 0);
  hoct_volume_free(v);
}

int main(void) {
  hoct_test_tmpdir();
  int before = hoct_test_failures;
  capture_begin();
  int n = bad_table();
  built_cases();
  nrrd_long();
  nan_policy();
  seeds();
  long printed = capture_end();
  if (hoct_test_failures != before || printed != 0) {
    /* show what went to stderr meanwhile: our CHECK messages, or the library's output */
    FILE *fp = fopen(cap_path, "r");
    char line[1024];
    while (fp && fgets(line, sizeof line, fp)) fputs(line, stderr);
    if (fp) fclose(fp);
  }
  CHECKF(hoct_test_failures != before || printed == 0,
         "the library printed %ld bytes on stderr while reading bad files", printed);
  printf("test_io_bad: %d bad files refused\n", n);
  round_trip();
  atomic_writes();
  return hoct_test_done("test_io_bad");
}
