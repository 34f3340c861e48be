#include "testutil.h"
#include "tree/interp.h"
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

int hoct_test_failures = 0;
const char *const hoct_test_scans[] = {"cthead", "tooth", "engine", "stent", NULL};
static char tmpdir[512];

int hoct_test_done(const char *name) {
  if (tmpdir[0] && !getenv("KEEP_TMP")) {
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", tmpdir);
  }
  if (hoct_test_failures) {
    fprintf(stderr, "%s: %d check(s) failed\n", name, hoct_test_failures);
    return 1;
  }
  printf("%s: all checks passed\n", name);
  return 0;
}

const char *hoct_test_data(const char *rel) {
  static char buf[8][1024];
  static int slot;
  const char *dir = getenv("HOCT_DATA_DIR");
  char *p = buf[slot++ % 8];
  snprintf(p, 1024, "%s/%s", dir ? dir : "../shared/data", rel);
  if (access(p, R_OK) == 0) return p;
  const char *req = getenv("HOCT_REQUIRE_DATA");
  if (req && strcmp(req, "1") == 0) {
    fprintf(stderr, "FAIL: shared scan %s is missing and HOCT_REQUIRE_DATA=1\n", p);
    hoct_test_failures++;
  } else {
    fprintf(stderr, "skip: shared scan %s is absent\n", p);
  }
  return NULL;
}

const char *hoct_test_tmpdir(void) {
  if (!tmpdir[0]) {
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/hoct-test-XXXXXX", base ? base : "/tmp");
    if (!mkdtemp(tmpdir)) {
      perror("mkdtemp");
      exit(1);
    }
  }
  return tmpdir;
}

const char *hoct_test_path(const char *name) {
  static char buf[8][1024];
  static int slot;
  char *p = buf[slot++ % 8];
  snprintf(p, 1024, "%s/%s", hoct_test_tmpdir(), name);
  return p;
}

double hoct_test_max_diff(const hoct_volume *a, const hoct_volume *b) {
  double m = 0;
  for (int64_t k = 0; k < a->dims[2]; k++)
    for (int64_t j = 0; j < a->dims[1]; j++)
      for (int64_t i = 0; i < a->dims[0]; i++) {
        double d = fabs(hoct_volume_get(a, i, j, k) - hoct_volume_get(b, i, j, k));
        if (d > m || d != d) m = d != d ? INFINITY : d;
      }
  return m;
}

int hoct_test_same_bits(const hoct_volume *a, const hoct_volume *b) {
  if (a->type != b->type || memcmp(a->dims, b->dims, sizeof a->dims)) return 0;
  return memcmp(a->data, b->data, (size_t)hoct_volume_count(a) * hoct_type_size(a->type)) == 0;
}

int hoct_test_system(const char *cmd) {
  int r = system(cmd);
  if (r == -1) return -1;
  return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
}

uint64_t hoct_test_rand(uint64_t *state) {
  uint64_t r = *state;
  r ^= r << 13;
  r ^= r >> 7;
  r ^= r << 17;
  return *state = r;
}

__extension__ typedef __int128 i128;

int64_t hoct_test_exact_interp(const tree_box *b, const int64_t c[8], int64_t x, int64_t y,
                               int64_t z) {
  i128 sx = b->x1 - b->x0, sy = b->y1 - b->y0, sz = b->z1 - b->z0;
  i128 dx = x - b->x0, dy = y - b->y0, dz = z - b->z0, N = 0;
  for (int q = 0; q < 8; q++)
    N += (q & 1 ? dx : sx - dx) * (q & 2 ? dy : sy - dy) * (q & 4 ? dz : sz - dz) * c[q];
  i128 D = sx * sy * sz, P = 2 * N + D, M = 2 * D;
  i128 qv = P / M;
  if (P % M < 0) qv--;
  return (int64_t)qv;
}
