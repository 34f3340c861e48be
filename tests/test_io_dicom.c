/* DICOM in (src/io/dicom.c): series written by tests/gen/make_dicom.py (pydicom) from the
 * shared scans and from random data, read back and compared sample by sample and in geometry
 * with what the generator wrote; and bad series, each refused with its message.
 *
 *  - good series: dims, type (the rescaled values' type), spacing, origin and direction
 *    (1e-6), LPS, and every sample equal to the generator's expected value; the shared-scan
 *    ones also equal, sample by sample, to the source crop read from its .nhdr times slope
 *    plus intercept; reading one .dcm file of a series gives the same volume as its folder;
 *  - MONOCHROME1: grey levels (no rescale) inverted over the stored range, rescaled values
 *    kept; a series mixing it with MONOCHROME2, and PALETTE COLOR, refused;
 *  - bad series: the status and the words of each message, which starts with the folder. */
#include <dirent.h>
#include <inttypes.h>
#include <math.h>
#include <string.h>
#include <unistd.h>
#include "testutil.h"
#include "util/alloc.h"

static char gen[1024];
static char cmd_buf[2600];

/* NAME.expect: "key values..." lines. */
typedef struct expect {
  char source[256], type[16], series[80];
  int64_t crop[6], dims[3];
  double slope, inter, spacing[3], origin[3], direction[9];
} expect;

static int read_expect(const char *name, expect *e) {
  char p[1200], line[1024];
  snprintf(p, sizeof p, "%s/%s.expect", gen, name);
  FILE *fp = fopen(p, "r");
  if (!fp) return 0;
  memset(e, 0, sizeof *e);
  while (fgets(line, sizeof line, fp)) {
    char key[32];
    int at;
    if (sscanf(line, "%31s %n", key, &at) != 1) continue;
    const char *v = line + at;
    if (!strcmp(key, "source")) sscanf(v, "%255s", e->source);
    else if (!strcmp(key, "type")) sscanf(v, "%15s", e->type);
    else if (!strcmp(key, "series")) sscanf(v, "%79s", e->series);
    else if (!strcmp(key, "slope")) sscanf(v, "%lf", &e->slope);
    else if (!strcmp(key, "inter")) sscanf(v, "%lf", &e->inter);
    else if (!strcmp(key, "crop"))
      sscanf(v, "%" SCNd64 " %" SCNd64 " %" SCNd64 " %" SCNd64 " %" SCNd64 " %" SCNd64,
             &e->crop[0], &e->crop[1], &e->crop[2], &e->crop[3], &e->crop[4], &e->crop[5]);
    else if (!strcmp(key, "dims"))
      sscanf(v, "%" SCNd64 " %" SCNd64 " %" SCNd64, &e->dims[0], &e->dims[1], &e->dims[2]);
    else if (!strcmp(key, "spacing"))
      sscanf(v, "%lf %lf %lf", &e->spacing[0], &e->spacing[1], &e->spacing[2]);
    else if (!strcmp(key, "origin"))
      sscanf(v, "%lf %lf %lf", &e->origin[0], &e->origin[1], &e->origin[2]);
    else if (!strcmp(key, "direction"))
      sscanf(v, "%lf %lf %lf %lf %lf %lf %lf %lf %lf", &e->direction[0], &e->direction[1],
             &e->direction[2], &e->direction[3], &e->direction[4], &e->direction[5],
             &e->direction[6], &e->direction[7], &e->direction[8]);
  }
  fclose(fp);
  return 1;
}

/* The value the reader must give for the exact rescaled value x in its type. */
static double as_type(double x, hoct_type t) { return t == HOCT_FLOAT32 ? (double)(float)x : x; }

static void check_geometry(const char *name, const hoct_volume *v, const expect *e) {
  CHECKF(v->space == HOCT_SPACE_LPS, "%s: space %s", name, hoct_space_name(v->space));
  CHECKF(v->type == hoct_type_from_name(e->type), "%s: type %s, want %s", name,
         hoct_type_name(v->type), e->type);
  for (int a = 0; a < 3; a++) {
    CHECKF(v->dims[a] == e->dims[a], "%s: dims[%d] %lld, want %lld", name, a,
           (long long)v->dims[a], (long long)e->dims[a]);
    CHECKF(fabs(v->spacing[a] - e->spacing[a]) <= 1e-6 * e->spacing[a],
           "%s: spacing[%d] %.9g, want %.9g", name, a, v->spacing[a], e->spacing[a]);
    CHECKF(fabs(v->origin[a] - e->origin[a]) <= 1e-6, "%s: origin[%d] %.9g, want %.9g", name,
           a, v->origin[a], e->origin[a]);
    for (int c = 0; c < 3; c++)
      CHECKF(fabs(v->direction[a][c] - e->direction[3 * a + c]) <= 1e-6,
             "%s: direction[%d][%d] %.9g, want %.9g", name, a, c, v->direction[a][c],
             e->direction[3 * a + c]);
  }
}

/* Every sample against NAME.f64 (the generator's expected values). */
static void check_values(const char *name, const hoct_volume *v) {
  char p[1200];
  snprintf(p, sizeof p, "%s/%s.f64", gen, name);
  FILE *fp = fopen(p, "rb");
  CHECKF(fp != NULL, "%s: no %s", name, p);
  if (!fp) return;
  int64_t n = hoct_volume_count(v), bad = 0, first = -1;
  double *x = malloc((size_t)n * sizeof *x);
  size_t got = fread(x, sizeof *x, (size_t)n + 1, fp);
  fclose(fp);
  CHECKF(got == (size_t)n, "%s: %s holds %zu values, the volume %lld", name, p, got,
         (long long)n);
  for (int64_t k = 0, i = 0; got == (size_t)n && k < v->dims[2]; k++)
    for (int64_t j = 0; j < v->dims[1]; j++)
      for (int64_t q = 0; q < v->dims[0]; q++, i++)
        if (hoct_volume_get(v, q, j, k) != as_type(x[i], v->type)) {
          if (first < 0) first = i;
          bad++;
        }
  CHECKF(bad == 0, "%s: %lld samples differ from the generator's, the first at index %lld",
         name, (long long)bad, (long long)first);
  free(x);
}

/* Every sample against the source scan's crop, read from its .nhdr: src * slope + inter. */
static void check_source(const char *name, const hoct_volume *v, const expect *e) {
  const char *hdr = hoct_test_data(e->source);
  if (!hdr) return;
  hoct_error err;
  hoct_volume *s;
  REQUIRE_OK(hoct_volume_read(hdr, NULL, &s, &err), err);
  int64_t bad = 0;
  for (int64_t k = 0; k < v->dims[2]; k++)
    for (int64_t j = 0; j < v->dims[1]; j++)
      for (int64_t i = 0; i < v->dims[0]; i++) {
        double x = hoct_volume_get(s, e->crop[0] + i, e->crop[1] + j, e->crop[2] + k);
        if (hoct_volume_get(v, i, j, k) != as_type(x * e->slope + e->inter, v->type)) bad++;
      }
  CHECKF(bad == 0, "%s: %lld samples differ from %s's crop", name, (long long)bad, e->source);
  hoct_volume_free(s);
}

/* The first .dcm file of a folder, in name order. */
static int first_dcm(const char *dir, char *out, size_t cap) {
  DIR *d = opendir(dir);
  if (!d) return 0;
  struct dirent *en;
  char best[256] = "";
  while ((en = readdir(d)))
    if (strstr(en->d_name, ".dcm") && strcmp(en->d_name, "report.dcm") &&
        (!best[0] || strcmp(en->d_name, best) < 0))
      snprintf(best, sizeof best, "%s", en->d_name);
  closedir(d);
  snprintf(out, cap, "%s/%s", dir, best);
  return best[0] != 0;
}

static void good(const char *name, int shared) {
  expect e;
  if (!read_expect(name, &e)) {
    if (!shared) CHECKF(0, "%s: the generator wrote no %s.expect", name, name);
    return; /* a shared scan that is absent: hoct_test_data said so (or failed) */
  }
  char dir[1200];
  snprintf(dir, sizeof dir, "%s/%s", gen, name);
  hoct_read_opts o = {.dicom_series = e.series[0] ? e.series : NULL};
  hoct_error err;
  hoct_volume *v;
  REQUIRE_OK(hoct_volume_read(dir, &o, &v, &err), err);
  check_geometry(name, v, &e);
  check_values(name, v);
  if (e.source[0]) check_source(name, v, &e);
  /* one file of the series: the same volume */
  char file[1500];
  if (!e.series[0] && first_dcm(dir, file, sizeof file)) {
    hoct_volume *w;
    REQUIRE_OK(hoct_volume_read(file, NULL, &w, &err), err);
    CHECKF(hoct_test_same_bits(v, w), "%s: %s reads other samples than its folder", name, file);
    CHECK(memcmp(v->spacing, w->spacing, sizeof v->spacing) == 0);
    CHECK(memcmp(v->origin, w->origin, sizeof v->origin) == 0);
    CHECK(memcmp(v->direction, w->direction, sizeof v->direction) == 0);
    hoct_volume_free(w);
  }
  printf("%s: %lld x %lld x %lld %s, spacing %g %g %g: ok\n", name, (long long)v->dims[0],
         (long long)v->dims[1], (long long)v->dims[2], hoct_type_name(v->type), v->spacing[0],
         v->spacing[1], v->spacing[2]);
  hoct_volume_free(v);
}

static unsigned char *slurp(const char *path, size_t *n) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  fseek(fp, 0, SEEK_END);
  long size = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  unsigned char *b = malloc((size_t)size + 1);
  *n = fread(b, 1, (size_t)size, fp);
  fclose(fp);
  return b;
}

static void spill(const char *path, const unsigned char *b, size_t n) {
  FILE *fp = fopen(path, "wb");
  CHECK(fp && fwrite(b, 1, n, fp) == n);
  if (fp) fclose(fp);
}

/* Hostile files: a series of two slices of synth whose second file is cut at every length,
 * then has every byte of its header set to 0x00 and to 0xff in turn. Each read must end with
 * a status (GDCM is built with its assertions on: an abort would end this program), the cuts
 * all in a refusal that starts with the folder. */
static void sweep(void) {
  char dir[1200], a[1300], b[1300], src[1300];
  snprintf(dir, sizeof dir, "%s/sweep", gen);
  snprintf(cmd_buf, sizeof cmd_buf, "mkdir -p '%s'", dir);
  CHECK(hoct_test_system(cmd_buf) == 0);
  snprintf(src, sizeof src, "%s/synth", gen);
  char names[2][1600];
  CHECK(first_dcm(src, names[0], sizeof names[0]));
  size_t na, nb;
  unsigned char *ba = slurp(names[0], &na);
  /* another slice: the next name after the first */
  DIR *d = opendir(src);
  struct dirent *en;
  const char *fa = strrchr(names[0], '/') + 1;
  char best[256] = "";
  while (d && (en = readdir(d)))
    if (strstr(en->d_name, ".dcm") && strcmp(en->d_name, "report.dcm") &&
        strcmp(en->d_name, fa) > 0 && (!best[0] || strcmp(en->d_name, best) < 0))
      snprintf(best, sizeof best, "%s", en->d_name);
  if (d) closedir(d);
  snprintf(names[1], sizeof names[1], "%s/%s", src, best);
  unsigned char *bb = slurp(names[1], &nb);
  CHECK(ba && bb && best[0]);
  if (!ba || !bb) return;
  snprintf(a, sizeof a, "%s/a.dcm", dir);
  snprintf(b, sizeof b, "%s/b.dcm", dir);
  spill(a, ba, na);
  spill(b, bb, nb);
  hoct_error err;
  hoct_volume *v;
  REQUIRE_OK(hoct_volume_read(dir, NULL, &v, &err), err);
  CHECK(v->dims[2] == 2);
  hoct_volume_free(v);
  int cuts_read = 0, badmsg = 0, flips_ok = 0, flips = 0;
  for (size_t cut = 0; cut < nb; cut++) {
    spill(b, bb, cut);
    hoct_status st = hoct_volume_read(dir, NULL, &v, &err);
    if (st == HOCT_OK) {
      cuts_read++;
      hoct_volume_free(v);
    } else if (strncmp(err.msg, dir, strlen(dir)) != 0) {
      badmsg++;
    }
  }
  /* the header: every byte before the pixel data (the last rows x columns x 2 bytes) */
  size_t hdr = nb - 20 * 14 * 2;
  unsigned char *m = malloc(nb);
  for (size_t at = 0; at < hdr; at++)
    for (int val = 0; val < 2; val++) {
      memcpy(m, bb, nb);
      m[at] = val ? 0xff : 0x00;
      if (m[at] == bb[at]) continue;
      spill(b, m, nb);
      flips++;
      hoct_status st = hoct_volume_read(dir, NULL, &v, &err);
      if (st == HOCT_OK) {
        flips_ok++;
        hoct_volume_free(v);
      } else if (strncmp(err.msg, dir, strlen(dir)) != 0) {
        badmsg++;
      }
    }
  /* value representations: every two capital letters of the header (each VR among them)
   * replaced by a VR that does not exist and by known ones that the element may not have
   * (GDCM asserts on both: an unknown VR in the meta header, DA on ImagePositionPatient) */
  static const char *const vr_to[] = {"PI", "DA", "UL", "MS"};
  int vr_swaps = 0;
  for (size_t at = 0; at + 1 < hdr; at++) {
    if (bb[at] < 'A' || bb[at] > 'Z' || bb[at + 1] < 'A' || bb[at + 1] > 'Z') continue;
    for (size_t k = 0; k < sizeof vr_to / sizeof vr_to[0]; k++) {
      memcpy(m, bb, nb);
      memcpy(m + at, vr_to[k], 2);
      if (!memcmp(m + at, bb + at, 2)) continue;
      spill(b, m, nb);
      vr_swaps++;
      hoct_status st = hoct_volume_read(dir, NULL, &v, &err);
      if (st == HOCT_OK) hoct_volume_free(v);
      else if (strncmp(err.msg, dir, strlen(dir)) != 0) badmsg++;
    }
  }
  printf("sweep: %d value representations changed, no abort\n", vr_swaps);
  CHECKF(cuts_read == 0, "%d of %zu cuts of a slice were read", cuts_read, nb);
  CHECKF(badmsg == 0, "%d refusals did not start with the folder", badmsg);
  printf("sweep: %zu cuts all refused; %d header bytes changed: %d read, %d refused, no "
         "abort\n", nb, flips, flips_ok, flips - flips_ok);
  free(m);
  free(ba);
  free(bb);
}

/* A refusal: the status and every word of the message (which starts with the path). */
static void bad(const char *name, const char *series, hoct_status want, const char *w1,
                const char *w2, const char *w3) {
  char dir[1200];
  snprintf(dir, sizeof dir, "%s/%s", gen, name);
  hoct_read_opts o = {.dicom_series = series};
  hoct_error err = {0};
  hoct_volume *v = (hoct_volume *)1;
  hoct_status st = hoct_volume_read(dir, &o, &v, &err);
  CHECKF(st == want, "%s: status %s, want %s (%s)", name, hoct_status_name(st),
         hoct_status_name(want), err.msg);
  CHECKF(v == NULL, "%s: *out not NULL after a failure", name);
  hoct_volume_free(st == HOCT_OK ? v : NULL);
  CHECKF(strncmp(err.msg, dir, strlen(dir)) == 0, "%s: message does not start with the "
         "folder: %s", name, err.msg);
  const char *w[3] = {w1, w2, w3};
  for (int i = 0; i < 3; i++)
    CHECKF(!w[i] || strstr(err.msg, w[i]), "%s: message lacks '%s': %s", name, w[i], err.msg);
  printf("%s: refused: %s\n", name, err.msg + strlen(dir) + 2);
}

int main(void) {
  const char *py = getenv("HOCT_PYTHON"), *src = getenv("HOCT_TEST_SRC");
  const char *req = getenv("HOCT_REQUIRE_DATA");
  int required = req && strcmp(req, "1") == 0;
  if (!py || !py[0]) py = "/usr/bin/python3";
  if (!src) src = "../tests";
  /* built without DICOM (a choice at build time, -DHOCT_DICOM=OFF or no GDCM): the one
   * answer a folder gets, and a skip even under HOCT_REQUIRE_DATA=1 */
  hoct_error err;
  hoct_volume *v;
  if (hoct_volume_read(hoct_test_tmpdir(), NULL, &v, &err) != HOCT_OK &&
      strstr(err.msg, "built without DICOM")) {
    fprintf(stderr, "skip: %s\n", err.msg);
    rmdir(hoct_test_tmpdir());
    return 77;
  }
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "'%s' -c 'import pydicom, numpy' 2>/dev/null", py);
  if (hoct_test_system(cmd) != 0) {
    fprintf(stderr, "%s: %s has no pydicom or numpy (apt install python3-pydicom "
            "python3-numpy)\n", required ? "FAIL" : "skip", py);
    hoct_test_done("test_io_dicom");
    return required ? 1 : 77;
  }
  snprintf(gen, sizeof gen, "%s", hoct_test_path("dcm"));
  const char *data = getenv("HOCT_DATA_DIR");
  snprintf(cmd, sizeof cmd, "'%s' '%s/gen/make_dicom.py' '%s' '%s'", py, src,
           data ? data : "../shared/data", gen);
  int rc = hoct_test_system(cmd);
  CHECKF(rc == 0, "%s exited %d", cmd, rc);
  if (rc != 0) return hoct_test_done("test_io_dicom");

  /* the shared scans (skipped where absent, failed under HOCT_REQUIRE_DATA=1) */
  if (hoct_test_data("cthead/cthead.nhdr")) good("cthead", 1);
  if (hoct_test_data("stent/stent.nhdr")) good("stent", 1);
  good("synth", 0);   /* beside README.txt, DICOMDIR, a hidden file, a folder, a report */
  good("uint8x2", 0); /* slope 2 on uint8: int16; implicit VR */
  good("bigend", 0);  /* explicit VR big endian */
  good("rle", 0);     /* RLE Lossless, decoded by GDCM */
  good("twoser", 0);  /* one of two series, chosen */
  good("mono1", 0);   /* MONOCHROME1 grey levels: 4095 - v (junk above BitsStored 12) */
  good("mono1s", 0);  /* signed MONOCHROME1, identity rescale given: -1 - v */
  good("mono1r", 0);  /* MONOCHROME1 with intercept -1024: Hounsfield-like values kept */
  {
    /* a .dcm file picks its own series out of a folder of two */
    char file[4400];
    snprintf(cmd, sizeof cmd, "%s/twoser", gen);
    DIR *d = opendir(cmd);
    int found = 0;
    struct dirent *en;
    while (d && (en = readdir(d)) && !found) {
      if (!strstr(en->d_name, ".dcm")) continue;
      snprintf(file, sizeof file, "%s/%s", cmd, en->d_name);
      hoct_volume *w;
      REQUIRE_OK(hoct_volume_read(file, NULL, &w, &err), err);
      CHECKF(w->dims[2] == 8 || w->dims[2] == 5, "%s: %lld slices", file, (long long)w->dims[2]);
      CHECKF(w->spacing[2] == (w->dims[2] == 8 ? 1.0 : 2.0), "%s: spacing %g", file,
             w->spacing[2]);
      found = 1;
      hoct_volume_free(w);
    }
    if (d) closedir(d);
    CHECK(found);
  }

  /* every allocation of the reader failed in turn: a clean "out of memory" each time (and,
   * under ASan, no leak) */
  {
    char dir[1200];
    snprintf(dir, sizeof dir, "%s/synth", gen);
    util_alloc_fail_at(-1);
    hoct_status st = hoct_volume_read(dir, NULL, &v, &err);
    int64_t n = util_alloc_count();
    util_alloc_fail_at(0);
    CHECK(st == HOCT_OK);
    hoct_volume_free(v);
    CHECKF(n >= 20, "only %lld allocations counted", (long long)n);
    for (int64_t k = 1; k <= n; k++) {
      util_alloc_fail_at(k);
      st = hoct_volume_read(dir, NULL, &v, &err);
      int fired = util_alloc_failed();
      util_alloc_fail_at(0);
      CHECKF(fired && st == HOCT_ERR_NOMEM && strstr(err.msg, "out of memory") && !v,
             "allocation %lld of %lld: status %s, \"%s\"", (long long)k, (long long)n,
             hoct_status_name(st), st ? err.msg : "");
      if (st == HOCT_OK) hoct_volume_free(v);
    }
    printf("synth: each of %lld allocations failed in turn: out of memory\n", (long long)n);
  }

  sweep();

  bad("bad_tilt", NULL, HOCT_ERR_UNSUPPORTED, "gantry tilt", "s07.dcm", "14.04 degrees");
  bad("bad_missing", NULL, HOCT_ERR_UNSUPPORTED, "missing slices", "s03.dcm and s05.dcm",
      "about 1 slice missing");
  bad("bad_uneven", NULL, HOCT_ERR_UNSUPPORTED, "uneven slice spacing", "s03.dcm and s04.dcm",
      "tolerance 2%");
  bad("bad_twoser", NULL, HOCT_ERR_UNSUPPORTED, "holds 2 series",
      "1.2.826.0.1.3680043.8.498.201 (CT hoct test 201, 8 files)",
      "1.2.826.0.1.3680043.8.498.202 (CT hoct test 202, 4 files)");
  bad("bad_twoser", "1.2.3.4", HOCT_ERR_ARG, "no series 1.2.3.4", NULL, NULL);
  bad("bad_empty", NULL, HOCT_ERR_FORMAT, "an empty folder", NULL, NULL);
  bad("bad_truncated", NULL, HOCT_ERR_FORMAT, "s05.dcm: truncated", "ends at byte", NULL);
  bad("bad_mixed", NULL, HOCT_ERR_UNSUPPORTED, "mixed image sizes", "s06.dcm 12 x 9", NULL);
  bad("bad_nondicom", NULL, HOCT_ERR_FORMAT, "no DICOM images", "3 other files skipped", NULL);
  bad("bad_duplicate", NULL, HOCT_ERR_UNSUPPORTED, "s06.dcm and s07.dcm lie at the same position",
      NULL, NULL);
  bad("bad_codec", NULL, HOCT_ERR_UNSUPPORTED, "s03.dcm: GDCM cannot decode",
      "1.2.840.10008.1.2.4.100", NULL);
  bad("bad_rle", NULL, HOCT_ERR_UNSUPPORTED, "s03.dcm: GDCM cannot decode",
      "1.2.840.10008.1.2.5", NULL);
  bad("bad_multiframe", NULL, HOCT_ERR_UNSUPPORTED, "multi-frame", NULL, NULL);
  bad("bad_mono", NULL, HOCT_ERR_UNSUPPORTED, "mixed photometric interpretations",
      "s00.dcm is MONOCHROME1", "s05.dcm MONOCHROME2");
  bad("bad_palette", NULL, HOCT_ERR_UNSUPPORTED, "s00.dcm: a palette colour image",
      "grey-scale", NULL);
  /* a file that is not DICOM, named .dcm */
  snprintf(cmd, sizeof cmd, "%s/bad_nondicom/notes0.txt", gen);
  CHECK(hoct_volume_read(cmd, &(hoct_read_opts){0}, &v, &err) == HOCT_ERR_UNSUPPORTED);
  snprintf(cmd, sizeof cmd, "%s/x.dcm", gen);
  FILE *fp = fopen(cmd, "w");
  fputs("not DICOM", fp);
  fclose(fp);
  CHECK(hoct_volume_read(cmd, NULL, &v, &err) == HOCT_ERR_FORMAT);
  CHECKF(strstr(err.msg, "x.dcm: not a DICOM file"), "%s", err.msg);
  return hoct_test_done("test_io_dicom");
}
