/* .hoct files whose volume section claims other dimensions than the file holds, sealed again
 * with valid checksums: the loader must refuse each with a message that names the file and
 * the reason, before it allocates anything in proportion to the claimed dimensions. */
#include <string.h>
#include <sys/resource.h>
#include "file/container.h"
#include "testutil.h"

#define TAG_META FILE_TAG('M', 'E', 'T', 'A')
/* places in the volume section (tree_file.c): u32 version, 3 x u64 dims, ..., u32 depth */
#define META_DIMS 4
#define META_DEPTH (4 + 24 + 4 + 24 + 24 + 72 + 4)

static void put_u64(unsigned char *p, uint64_t v) {
  for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}
static void put_u32(unsigned char *p, uint32_t v) {
  for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}

/* the depth tree_init_geometry gives those dims */
static uint32_t depth_of(const uint64_t d[3]) {
  uint64_t m = 1;
  for (int a = 0; a < 3; a++)
    if (d[a] - 1 > m) m = d[a] - 1;
  uint32_t L = 0;
  while (((uint64_t)1 << L) < m) L++;
  return L;
}

/* good, with the dims (and the depth that fits them) patched, sealed again as bad */
static void patch_dims(const char *good, const char *bad, const uint64_t d[3]) {
  hoct_error err;
  file_container c;
  REQUIRE_OK(file_container_read(good, 1 << 24, &c, &err), err);
  file_section secs[FILE_CONTAINER_MAX_SECTIONS];
  memcpy(secs, c.sec, sizeof(file_section) * (size_t)c.count);
  int m = file_container_index(&c, TAG_META, 0);
  if (m < 0) { fprintf(stderr, "%s: no META section\n", good); exit(1); }
  unsigned char *meta = malloc((size_t)c.sec[m].size);
  memcpy(meta, c.sec[m].data, (size_t)c.sec[m].size);
  for (int a = 0; a < 3; a++) put_u64(meta + META_DIMS + 8 * a, d[a]);
  put_u32(meta + META_DEPTH, depth_of(d));
  secs[m].data = meta;
  REQUIRE_OK(file_container_write(bad, c.version, secs, c.count, &err), err);
  free(meta);
  file_container_free(&c);
}

/* loads path, which must fail with a message naming it and holding want */
static void expect_refused(const char *path, const char *want, const char *what) {
  hoct_tree *t = NULL;
  hoct_error err = {0};
  hoct_status st = hoct_tree_load(path, &t, &err);
  CHECKF(st != HOCT_OK, "%s: the file loaded", what);
  if (st == HOCT_OK) {
    hoct_tree_free(t);
    return;
  }
  CHECKF(t == NULL, "%s: a tree came back with the error", what);
  CHECKF(strstr(err.msg, path) != NULL, "%s: the message does not name the file: %s", what,
         err.msg);
  CHECKF(strstr(err.msg, want) != NULL, "%s: the message does not say '%s': %s", what, want,
         err.msg);
  printf("%s: %s\n", what, err.msg);
}

int main(void) {
  hoct_error err;
  int64_t d[3] = {9, 7, 5};
  hoct_volume *v;
  REQUIRE_OK(hoct_volume_create(d, HOCT_UINT16, &v, &err), err);
  uint64_t rng = 0x9e3779b97f4a7c15ull;
  for (int64_t i = 0; i < hoct_volume_count(v); i++)
    ((uint16_t *)v->data)[i] = (uint16_t)(500 + hoct_test_rand(&rng) % 300);
  hoct_tree *t;
  REQUIRE_OK(hoct_tree_build(v, NULL, &t, &err), err);
  const char *good = hoct_test_path("good.hoct");
  REQUIRE_OK(hoct_tree_save(t, good, &err), err);
  hoct_tree_free(t);
  hoct_volume_free(v);

  /* each dim is within the limit, their product is 2^65: formed first, it wraps to 0 */
  const char *wrap = hoct_test_path("wrap.hoct");
  const uint64_t dw[3] = {(uint64_t)1 << 40, (uint64_t)1 << 24, 2};
  patch_dims(good, wrap, dw);
  expect_refused(wrap, "too many samples", "dims 2^40 x 2^24 x 2");

  /* within the limit (1.2e11 samples), but the sections hold the cut of a 9 x 7 x 5 volume:
   * the file is inconsistent, and that must be found before the octree for those dims (GBs)
   * is allocated. Outside ASan (which reserves terabytes of address space) the address space
   * is capped at 1 GiB, so that a large allocation fails the test by itself. */
#if !defined(__SANITIZE_ADDRESS__)
  struct rlimit rl = {(rlim_t)1 << 30, (rlim_t)1 << 30};
  struct rlimit old;
  if (getrlimit(RLIMIT_AS, &old) == 0 && old.rlim_max >= rl.rlim_max) setrlimit(RLIMIT_AS, &rl);
#endif
  const char *big = hoct_test_path("big.hoct");
  const uint64_t db[3] = {17, 805306385, 9};
  patch_dims(good, big, db);
  expect_refused(big, "inconsistent", "dims 17 x 805306385 x 9");

  return hoct_test_done("hoct_dims");
}
