/* Cross-check of the readers against independent tools: tests/gen/make_refs.py writes NRRD
 * with teem-unu, NIfTI-1 with nibabel, VTK legacy and MetaImage with VTK, reads each back with
 * the same tool and dumps the samples; here hoct reads every file and must agree sample for
 * sample, and on dims, type, spacing, origin, direction (1e-9) and space. */
#include <math.h>
#include <string.h>
#include "testutil.h"

static int require(void) {
  const char *r = getenv("HOCT_REQUIRE_DATA");
  return r && strcmp(r, "1") == 0;
}

static int skip_or_fail(const char *why) {
  if (require()) {
    fprintf(stderr, "FAIL: %s and HOCT_REQUIRE_DATA=1\n", why);
    return 1;
  }
  fprintf(stderr, "skip: %s\n", why);
  return 77;
}

static int close_enough(double a, double b) { return fabs(a - b) <= 1e-9 * (1 + fabs(b)); }

int main(void) {
  const char *py = getenv("HOCT_PYTHON"), *src = getenv("HOCT_TEST_SRC");
  if (!py || !*py) return skip_or_fail("HOCT_PYTHON is not set (Debian's /usr/bin/python3)");
  if (!src) src = "../tests";
  const char *dir = hoct_test_tmpdir();
  char cmd[2048];
  snprintf(cmd, sizeof cmd, "'%s' '%s/gen/make_refs.py' '%s'", py, src, dir);
  if (hoct_test_system(cmd) != 0) {
    if (skip_or_fail("tests/gen/make_refs.py failed (see above)") == 1) {
      hoct_test_failures++;
      return hoct_test_done("test_io_cross");
    }
    hoct_test_done("test_io_cross"); /* removes the temporary folder */
    return 77;
  }
  FILE *mf = fopen(hoct_test_path("manifest.txt"), "r");
  if (!mf) {
    fprintf(stderr, "no manifest.txt\n");
    return 1;
  }
  char line[4096];
  int files = 0, skipped = 0;
  while (fgets(line, sizeof line, mf)) {
    line[strcspn(line, "\n")] = 0;
    if (!line[0]) continue;
    char *f[32];
    int nf = 0;
    for (char *s = strtok(line, "\t"); s && nf < 32; s = strtok(NULL, "\t")) f[nf++] = s;
    if (nf == 0) continue;
    if (strcmp(f[0], "skip") == 0) {
      fprintf(stderr, "%s: %s: %s\n", require() ? "FAIL" : "skip", nf > 1 ? f[1] : "?",
              nf > 2 ? f[2] : "");
      if (require()) hoct_test_failures++;
      skipped++;
      continue;
    }
    if (nf != 22) {
      fprintf(stderr, "bad manifest line (%d fields) for %s\n", nf, f[0]);
      hoct_test_failures++;
      continue;
    }
    const char *name = f[0];
    int64_t dims[3] = {atoll(f[1]), atoll(f[2]), atoll(f[3])};
    hoct_type type = hoct_type_from_name(f[4]);
    double sp[3], org[3], d[3][3];
    for (int a = 0; a < 3; a++) {
      sp[a] = atof(f[5 + a]);
      org[a] = atof(f[8 + a]);
    }
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) d[r][c] = atof(f[11 + 3 * r + c]);
    hoct_space space = strcmp(f[20], "LPS") == 0   ? HOCT_SPACE_LPS
                       : strcmp(f[20], "RAS") == 0 ? HOCT_SPACE_RAS
                                                   : HOCT_SPACE_UNKNOWN;
    hoct_error err;
    hoct_volume *v;
    files++;
    if (hoct_volume_read(hoct_test_path(name), NULL, &v, &err) != HOCT_OK) {
      fprintf(stderr, "%s: read failed: %s\n", name, err.msg);
      hoct_test_failures++;
      continue;
    }
    CHECKF(v->type == type, "%s: type %s, tool says %s", name, hoct_type_name(v->type), f[4]);
    int geom_ok = 1;
    for (int a = 0; a < 3; a++) {
      CHECKF(v->dims[a] == dims[a], "%s: dims[%d] %lld vs %lld", name, a,
             (long long)v->dims[a], (long long)dims[a]);
      if (!close_enough(v->spacing[a], sp[a]) || !close_enough(v->origin[a], org[a])) geom_ok = 0;
      for (int r = 0; r < 3; r++)
        if (!close_enough(v->direction[r][a], d[r][a])) geom_ok = 0;
    }
    CHECKF(geom_ok, "%s: geometry: spacing %.17g %.17g %.17g origin %.17g %.17g %.17g, tool "
           "says spacing %s %s %s origin %s %s %s", name, v->spacing[0], v->spacing[1],
           v->spacing[2], v->origin[0], v->origin[1], v->origin[2], f[5], f[6], f[7], f[8],
           f[9], f[10]);
    if (!geom_ok)
      for (int r = 0; r < 3; r++)
        fprintf(stderr, "  D row %d: %.17g %.17g %.17g vs %.17g %.17g %.17g\n", r,
                v->direction[r][0], v->direction[r][1], v->direction[r][2], d[r][0], d[r][1],
                d[r][2]);
    CHECKF(v->space == space, "%s: space %s, expected %s", name, hoct_space_name(v->space), f[20]);
    if (v->dims[0] != dims[0] || v->dims[1] != dims[1] || v->dims[2] != dims[2]) {
      hoct_volume_free(v);
      continue;
    }
    int64_t n = dims[0] * dims[1] * dims[2];
    double *ref = malloc((size_t)n * sizeof *ref);
    FILE *df = fopen(hoct_test_path(f[21]), "rb");
    size_t got = df ? fread(ref, sizeof *ref, (size_t)n, df) : 0;
    if (df) fclose(df);
    CHECKF(got == (size_t)n, "%s: dump %s holds %zu samples", name, f[21], got);
    int64_t bad = 0, first = -1;
    for (int64_t i = 0; i < (int64_t)got; i++) {
      double x = hoct_volume_get(v, i % dims[0], (i / dims[0]) % dims[1], i / dims[0] / dims[1]);
      /* float32 from scaled integers is rounded once from the tool's double result */
      int ok = v->type == HOCT_FLOAT32 && strstr(name, "scale")
                   ? fabs(x - ref[i]) <= 1.2e-7 * fabs(ref[i])
                   : x == ref[i];
      if (!ok) {
        if (first < 0) first = i;
        bad++;
      }
    }
    if (bad)
      CHECKF(0, "%s: %lld samples differ, first at index %lld: %.17g vs %.17g", name,
             (long long)bad, (long long)first,
             hoct_volume_get(v, first % dims[0], (first / dims[0]) % dims[1],
                             first / dims[0] / dims[1]), ref[first]);
    free(ref);
    hoct_volume_free(v);
  }
  fclose(mf);
  printf("test_io_cross: %d files compared, %d tools skipped\n", files, skipped);
  if (files == 0 && !hoct_test_failures) {
    hoct_test_done("test_io_cross");
    return 77;
  }
  return hoct_test_done("test_io_cross");
}
