/* fuzz_hoct.c: the .hoct loader, every section kind. The first byte picks how the rest (a
 * .hoct file) is treated:
 *   mode & 3 == 0   loaded as it is (the container's own checks)
 *            == 1   its checksums recomputed first (fuzz_hoct_fix mode 1), so that mutations
 *                   inside META, STRU, ERRS, CORN and SURF reach their readers
 *            >= 2   its table laid out again as well (fuzz_hoct_fix mode 2)
 * Then the lazy path: hoct_tree_open, zero to two small boxes with hoct_tree_decode_box
 * (byte 0 bits 3..4: how many; where and how big from a hash of the input, inside the dims),
 * then hoct_tree_decode_all (bit 2: on 2 threads); a box that decodes must equal the same
 * samples of the whole decode, else abort(). When it decodes: the info, a decode and node
 * queries (the same as for hoct_tree_load, which is open + decode_all); every SURF
 * section is given to hoct_hsurface_decode (and, decoded, turned into polygons and a mesh)
 * and looked up with hoct_hsurface_load by its own key, against the loaded tree.
 * Files whose META declares more than 2^21 samples are not loaded (a valid file of that size
 * decodes to that many samples: a memory limit, not a bug). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "hoct/mesh.h"
#include "hoct/surface.h"
#include "hoct/tree.h"

#define TAG(a, b, c, d) \
  ((uint32_t)(a) | ((uint32_t)(b) << 8) | ((uint32_t)(c) << 16) | ((uint32_t)(d) << 24))
#define MAX_SAMPLES ((uint64_t)1 << 21)

static uint64_t le64(const uint8_t *p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; i--) v = v << 8 | p[i];
  return v;
}

static uint64_t dims_product(const uint8_t *p) {
  uint64_t n = 1;
  for (int a = 0; a < 3; a++) {
    uint64_t d = le64(p + 8 * a);
    if (d > MAX_SAMPLES) return MAX_SAMPLES + 1;
    n *= d ? d : 1;
    if (n > MAX_SAMPLES) return MAX_SAMPLES + 1;
  }
  return n;
}

typedef struct scan {
  int too_big;
  int nsurf;
  const uint8_t *surf[64];
  size_t surf_size[64];
} scan;

static void on_section(void *ctx, uint32_t tag, const uint8_t *data, size_t size) {
  scan *s = ctx;
  if (tag == TAG('M', 'E', 'T', 'A') && size >= 28 && dims_product(data + 4) > MAX_SAMPLES)
    s->too_big = 1;
  if (tag == TAG('S', 'U', 'R', 'F') && s->nsurf < 64) {
    /* u32 version, f64 iso, u8 mode, u8 merged, u16 0, u64 dims[3], ... */
    if (size >= 40 && dims_product(data + 16) > MAX_SAMPLES) s->too_big = 1;
    s->surf[s->nsurf] = data;
    s->surf_size[s->nsurf++] = size;
  }
}

static void use_tree(const hoct_tree *t) {
  hoct_tree_info info;
  hoct_tree_get_info(t, &info);
  hoct_volume *v = NULL;
  hoct_error err;
  if (hoct_tree_decode(t, &v, &err) == HOCT_OK) {
    const hoct_volume *tv = hoct_tree_volume(t);
    if (memcmp(v->dims, tv->dims, sizeof v->dims) != 0 || v->type != tv->type) abort();
    size_t bytes = (size_t)hoct_volume_count(v) * hoct_type_size(v->type);
    if (memcmp(v->data, tv->data, bytes) != 0) abort();
    hoct_volume_free(v);
  }
  for (int l = 0; l < info.depth && l < 64; l++) {
    int64_t n[3];
    hoct_tree_level_dims(t, l, n);
    int64_t i = n[0] - 1, j = n[1] - 1, k = n[2] - 1;
    double mn, mx;
    hoct_tree_node_range(t, l, i, j, k, &mn, &mx);
    if (mn > mx) abort();
    hoct_tree_node_error(t, l, i, j, k, 0);
    hoct_tree_node_terminal(t, l, i, j, k);
  }
}

/* Up to two boxes of 2..9 samples an axis inside the dims, placed by h. */
#define MAX_BOXES 2
typedef struct box {
  int64_t lo[3], hi[3];
  hoct_volume *v; /* decoded, or NULL */
} box;

static uint64_t fnv1a(const uint8_t *p, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

static int decode_boxes(hoct_tree *t, int nbox, uint64_t h, box *b) {
  int64_t dims[3];
  hoct_tree_shape(t, dims, NULL, NULL);
  for (int a = 0; a < 3; a++)
    if (dims[a] < 2) return 0;
  for (int i = 0; i < nbox; i++) {
    for (int a = 0; a < 3; a++) {
      int64_t room = dims[a] < 9 ? dims[a] : 9;
      int64_t len = 2 + (int64_t)(h % (uint64_t)(room - 1));
      h = h * 6364136223846793005ull + 1442695040888963407ull;
      b[i].lo[a] = (int64_t)((h >> 17) % (uint64_t)(dims[a] - len + 1));
      b[i].hi[a] = b[i].lo[a] + len - 1;
      h = h * 6364136223846793005ull + 1442695040888963407ull;
    }
    hoct_error err;
    b[i].v = NULL;
    if (hoct_tree_decode_box(t, b[i].lo, b[i].hi, &b[i].v, &err) != HOCT_OK) {
      if (b[i].v) abort();
      continue;
    }
    if (!b[i].v) abort();
    for (int a = 0; a < 3; a++)
      if (b[i].v->dims[a] != b[i].hi[a] - b[i].lo[a] + 1) abort();
  }
  return nbox;
}

/* A box that decoded holds the samples of the whole decode. */
static void check_box(const box *b, const hoct_volume *tv) {
  if (!b->v) return;
  if (b->v->type != tv->type) abort();
  size_t ts = hoct_type_size(tv->type);
  const uint8_t *src = tv->data, *got = b->v->data;
  size_t row = (size_t)b->v->dims[0] * ts;
  for (int64_t k = 0; k < b->v->dims[2]; k++)
    for (int64_t j = 0; j < b->v->dims[1]; j++) {
      size_t at = (((size_t)(b->lo[2] + k) * (size_t)tv->dims[1] + (size_t)(b->lo[1] + j)) *
                       (size_t)tv->dims[0] + (size_t)b->lo[0]) * ts;
      size_t bt = ((size_t)k * (size_t)b->v->dims[1] + (size_t)j) * row;
      if (memcmp(src + at, got + bt, row) != 0) abort();
    }
}

static void use_surface(const hoct_hsurface *s, const hoct_tree *t) {
  hoct_surface_stats st;
  hoct_hsurface_get_stats(s, &st);
  hoct_error err;
  hoct_xpolygon *polys = NULL;
  size_t n = 0;
  if (hoct_hsurface_polygons(s, NULL, &polys, &n, &err) == HOCT_OK) free(polys);
  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  if (t) mo.vol = hoct_tree_volume(t);
  hoct_mesh *m = NULL;
  if (hoct_mesh_build_hsurface(s, &mo, &m, &err) == HOCT_OK) {
    hoct_mesh_stats ms;
    hoct_mesh_check(m, &ms, &err);
    hoct_mesh_free(m);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1 || size > (1u << 20)) return 0;
  int mode = data[0] & 3;
  size_t n = size - 1;
  uint8_t *buf = malloc(n ? n : 1);
  if (!buf) return 0;
  memcpy(buf, data + 1, n);
  if (mode) fuzz_hoct_fix(buf, n, mode);
  scan sc;
  memset(&sc, 0, sizeof sc);
  fuzz_hoct_sections(buf, n, on_section, &sc);
  const char *p = fuzz_path("in.hoct");
  if (sc.too_big || !p || fuzz_write(p, buf, n)) {
    free(buf);
    return 0;
  }
  hoct_tree *t = NULL;
  hoct_error err;
  hoct_status st = hoct_tree_open(p, &t, &err);
  if (st == HOCT_OK) {
    if (!t) abort();
    box b[MAX_BOXES];
    int nbox = (data[0] >> 3) & 3;
    nbox = decode_boxes(t, nbox > MAX_BOXES ? MAX_BOXES : nbox, fnv1a(data, size), b);
    if (data[0] & 4) hoct_tree_set_threads(t, 2);
    if (hoct_tree_decode_all(t, &err) == HOCT_OK) {
      if (!hoct_tree_decoded(t) || !hoct_tree_volume(t)) abort();
      for (int i = 0; i < nbox; i++) check_box(&b[i], hoct_tree_volume(t));
      use_tree(t);
    } else {
      /* the surfaces below are looked up without the tree (it holds no volume) */
      hoct_tree_free(t);
      t = NULL;
    }
    for (int i = 0; i < nbox; i++) hoct_volume_free(b[i].v);
  } else if (t) {
    abort();
  }
  for (int i = 0; i < sc.nsurf; i++) {
    hoct_hsurface *s = NULL;
    if (hoct_hsurface_decode(sc.surf[i], sc.surf_size[i], "fuzz", &s, &err) == HOCT_OK) {
      use_surface(s, NULL);
      hoct_hsurface_free(s);
    }
    if (sc.surf_size[i] >= 13) {
      double iso;
      memcpy(&iso, sc.surf[i] + 4, sizeof iso); /* little-endian host */
      int smode = sc.surf[i][12];
      s = NULL;
      if (!isnan(iso) && hoct_hsurface_load(p, t, iso, (hoct_surface_mode)smode, &s, &err) ==
                             HOCT_OK && s) {
        if (t) use_surface(s, t);
        hoct_hsurface_free(s);
      }
    }
  }
  hoct_tree_free(t);
  free(buf);
  return 0;
}
