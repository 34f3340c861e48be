/* The shared real scans read with the dims, type, spacing and value range of
 * shared/data/README.md, and every sample equal to the .raw bytes read independently (plain
 * fread + little-endian decode here, no hoct code). Also Debian's MRI template ch2.nii.gz. */
#include <math.h>
#include <string.h>
#include <zlib.h>
#include "testutil.h"

typedef struct {
  const char *name;
  hoct_type type;
  int64_t dims[3];
  double spacing[3];
  double lo, hi;
} scan;

static const scan scans[] = {
  {"cthead", HOCT_UINT16, {256, 256, 113}, {1, 1, 2}, 0, 3272},
  {"tooth", HOCT_UINT16, {103, 94, 161}, {1, 1, 1}, 0, 1300},
  {"engine", HOCT_UINT8, {256, 256, 128}, {1, 1, 1}, 0, 255},
  {"stent", HOCT_INT16, {128, 128, 256}, {1, 1, 1}, 0, 2000},
};

/* Decodes sample i of little-endian raw bytes. */
static double raw_sample(const unsigned char *b, hoct_type t, int64_t i) {
  switch (t) {
  case HOCT_UINT8: return b[i];
  case HOCT_INT8: return (int8_t)b[i];
  case HOCT_UINT16: return (uint16_t)(b[2 * i] | b[2 * i + 1] << 8);
  case HOCT_INT16: return (int16_t)(uint16_t)(b[2 * i] | b[2 * i + 1] << 8);
  default: return NAN;
  }
}

static int identity(const hoct_volume *v) {
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      if (v->direction[r][c] != (r == c)) return 0;
  return 1;
}

int main(void) {
  int any = 0;
  for (size_t s = 0; s < sizeof scans / sizeof scans[0]; s++) {
    const scan *sc = &scans[s];
    char rel[64];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", sc->name, sc->name);
    const char *hdr = hoct_test_data(rel);
    snprintf(rel, sizeof rel, "%s/%s.raw", sc->name, sc->name);
    const char *raw = hoct_test_data(rel);
    if (!hdr || !raw) continue;
    any = 1;
    hoct_error err;
    hoct_volume *v;
    REQUIRE_OK(hoct_volume_read(hdr, NULL, &v, &err), err);
    CHECKF(v->type == sc->type, "%s: type %s", sc->name, hoct_type_name(v->type));
    for (int a = 0; a < 3; a++) {
      CHECKF(v->dims[a] == sc->dims[a], "%s: dims[%d] = %lld", sc->name, a, (long long)v->dims[a]);
      CHECKF(v->spacing[a] == sc->spacing[a], "%s: spacing[%d] = %g", sc->name, a, v->spacing[a]);
      CHECKF(v->origin[a] == 0, "%s: origin[%d] = %g", sc->name, a, v->origin[a]);
    }
    CHECKF(identity(v), "%s: direction is not the identity", sc->name);
    CHECKF(v->space == HOCT_SPACE_UNKNOWN, "%s: space %s", sc->name, hoct_space_name(v->space));
    double lo, hi;
    hoct_volume_range(v, &lo, &hi);
    CHECKF(lo == sc->lo && hi == sc->hi, "%s: range %g..%g, README says %g..%g", sc->name, lo,
           hi, sc->lo, sc->hi);
    /* the .raw, read on its own */
    FILE *fp = fopen(raw, "rb");
    CHECK(fp != NULL);
    if (!fp) { hoct_volume_free(v); continue; }
    size_t n = (size_t)(sc->dims[0] * sc->dims[1] * sc->dims[2]), ts = hoct_type_size(sc->type);
    unsigned char *b = malloc(n * ts + 1);
    size_t got = fread(b, 1, n * ts + 1, fp);
    fclose(fp);
    CHECKF(got == n * ts, "%s: .raw holds %zu bytes, expected %zu", sc->name, got, n * ts);
    int64_t bad = 0, first = -1;
    for (int64_t k = 0, i = 0; k < v->dims[2]; k++)
      for (int64_t j = 0; j < v->dims[1]; j++)
        for (int64_t x = 0; x < v->dims[0]; x++, i++)
          if (hoct_volume_get(v, x, j, k) != raw_sample(b, sc->type, i)) {
            if (first < 0) first = i;
            bad++;
          }
    CHECKF(bad == 0, "%s: %lld samples differ from the .raw, first at index %lld", sc->name,
           (long long)bad, (long long)first);
    free(b);
    hoct_volume_free(v);
  }

  /* Debian's mricron-data MRI template: the skip rule of the shared scans */
  const char *ch2 = "/usr/share/mricron/templates/ch2.nii.gz";
  gzFile gz = gzopen(ch2, "rb");
  if (!gz) {
    const char *req = getenv("HOCT_REQUIRE_DATA");
    if (req && strcmp(req, "1") == 0) {
      fprintf(stderr, "FAIL: %s is missing and HOCT_REQUIRE_DATA=1\n", ch2);
      hoct_test_failures++;
    } else {
      fprintf(stderr, "skip: %s is absent (apt-get install mricron-data)\n", ch2);
    }
  } else {
    any = 1;
    hoct_error err;
    hoct_volume *v;
    REQUIRE_OK(hoct_volume_read(ch2, NULL, &v, &err), err);
    CHECK(v->type == HOCT_UINT8);
    CHECK(v->dims[0] == 181 && v->dims[1] == 217 && v->dims[2] == 181);
    CHECK(v->space == HOCT_SPACE_RAS);
    for (int a = 0; a < 3; a++) CHECKF(fabs(v->spacing[a] - 1) < 1e-6, "ch2 spacing %g", v->spacing[a]);
    double lo, hi;
    hoct_volume_range(v, &lo, &hi);
    CHECKF(lo == 0 && hi == 254, "ch2 range %g..%g", lo, hi);
    /* independent read: the header's vox_offset, then the bytes, through zlib */
    unsigned char h[348];
    CHECK(gzread(gz, h, 348) == 348);
    float off;
    memcpy(&off, h + 108, 4);
    int64_t n = 181 * 217 * 181, skip = (int64_t)off - 348;
    unsigned char *b = malloc((size_t)n), junk[1024];
    while (skip > 0) {
      int k = gzread(gz, junk, (unsigned)(skip > 1024 ? 1024 : skip));
      if (k <= 0) break;
      skip -= k;
    }
    CHECK(gzread(gz, b, (unsigned)n) == (int)n);
    CHECK(memcmp(b, v->data, (size_t)n) == 0);
    free(b);
    gzclose(gz);
    hoct_volume_free(v);
  }
  if (!any && !hoct_test_failures) {
    fprintf(stderr, "skip: no shared scan found\n");
    return 77;
  }
  return hoct_test_done("test_io_shared");
}
