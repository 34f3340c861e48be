/* fuzz_roundtrip.c: the encoding's guarantee and the surface's closedness on tiny volumes.
 * Input layout (bytes past the end read as 0):
 *   [0]     type (6 types) | bit 3: float32 samples are raw bit patterns (NaN/Inf -> 0)
 *   [1..3]  dims, 2..12 each
 *   [4..5]  u: integer types u16 % 256; float32 u16 / 64
 *   [6]     q: 255 = the default (all of u), else q = u * b / 254
 *   [7]     iso: fraction b / 255 of the way from the decoded min to max (+ 0.5 at odd b)
 *   [8]     bit 0: adaptive surface, bit 1: unmerged, bit 2: mesh merge off
 *   [9..]   samples, little-endian in the type's size (float32 without bit 3: i16 / 16),
 *           cycled when short
 * Checks (abort() on failure): build at u, decode, every sample within u of the original
 * (u = 0: bit-exact); the loaded tree's volume equals the decode; the surface at iso of the
 * tree meshes to a surface with no boundary edge off the volume's border box, no
 * non-manifold or misoriented edge and no zero-area triangle; the tree saved to a .hoct and
 * loaded again decodes to the same samples. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "hoct/mesh.h"
#include "hoct/surface.h"
#include "hoct/tree.h"

static const hoct_type types[6] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16, HOCT_INT32,
                                   HOCT_FLOAT32};

static void fill(hoct_volume *v, const uint8_t *s, size_t ns, int rawbits) {
  int64_t n = hoct_volume_count(v);
  size_t w = v->type == HOCT_FLOAT32 && !rawbits ? 2 : hoct_type_size(v->type);
  for (int64_t i = 0; i < n; i++) {
    uint8_t b[4] = {0, 0, 0, 0};
    for (size_t k = 0; k < w && ns; k++) b[k] = s[((size_t)i * w + k) % ns];
    uint32_t u32 = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 |
                   (uint32_t)b[3] << 24;
    switch (v->type) {
    case HOCT_UINT8: ((uint8_t *)v->data)[i] = b[0]; break;
    case HOCT_INT8: ((int8_t *)v->data)[i] = (int8_t)b[0]; break;
    case HOCT_UINT16: ((uint16_t *)v->data)[i] = (uint16_t)u32; break;
    case HOCT_INT16: ((int16_t *)v->data)[i] = (int16_t)(uint16_t)u32; break;
    case HOCT_INT32: ((int32_t *)v->data)[i] = (int32_t)u32; break;
    case HOCT_FLOAT32: {
      float f;
      if (rawbits) {
        memcpy(&f, &u32, sizeof f);
        if (!isfinite(f)) f = 0;
      } else {
        f = (float)(int16_t)(uint16_t)u32 / 16.0f;
      }
      ((float *)v->data)[i] = f;
      break;
    }
    }
  }
}

/* 1 when the mesh of s is closed against the border box, 0 when not; abort()s on failure */
static int closed(const hoct_tree *t, const hoct_hsurface *s, uint8_t flags) {
  hoct_error err;
  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  mo.vol = hoct_tree_volume(t);
  mo.merge = !(flags & 4);
  hoct_mesh *m = NULL;
  if (hoct_mesh_build_hsurface(s, &mo, &m, &err) != HOCT_OK) abort();
  hoct_mesh_stats st;
  if (hoct_mesh_check(m, &st, &err) != HOCT_OK) abort();
  hoct_mesh_free(m);
  return !(st.boundary_off_box || st.nonmanifold_edges || st.misoriented_edges ||
           st.zero_area_triangles);
}

static void check_surface(const hoct_tree *t, double iso, uint8_t flags) {
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.mode = (flags & 1) ? HOCT_SURFACE_ADAPTIVE : HOCT_SURFACE_FULL;
  so.merge = !(flags & 2);
  hoct_hsurface *s = NULL;
  hoct_error err;
  if (hoct_hsurface_build(t, iso, &so, &s, &err) != HOCT_OK) abort();
  if (!closed(t, s, flags)) abort();
  hoct_hsurface_free(s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > 65536) return 0;
  fuzz_in in = {data, size, 0};
  uint8_t tb = fuzz_u8(&in);
  hoct_type type = types[(tb & 7) % 6];
  int rawbits = (tb >> 3) & 1;
  int64_t dims[3];
  for (int a = 0; a < 3; a++) dims[a] = 2 + fuzz_u8(&in) % 11;
  uint16_t ub = fuzz_u16(&in);
  double u = type == HOCT_FLOAT32 ? ub / 64.0 : (double)(ub % 256);
  uint8_t qb = fuzz_u8(&in), ib = fuzz_u8(&in), flags = fuzz_u8(&in);
  hoct_volume *v = NULL;
  hoct_error err;
  if (hoct_volume_create(dims, type, &v, &err) != HOCT_OK) abort();
  fill(v, data + in.pos, size - in.pos, rawbits);

  hoct_build_opts bo;
  hoct_build_opts_init(&bo);
  bo.u = u;
  bo.q = qb == 255 ? -1 : u * qb / 254.0;
  bo.level = 1;
  hoct_tree *t = NULL;
  if (hoct_tree_build(v, &bo, &t, &err) != HOCT_OK) abort();
  hoct_volume *d = NULL;
  if (hoct_tree_decode(t, &d, &err) != HOCT_OK) abort();
  int64_t n = hoct_volume_count(v);
  if (memcmp(d->dims, v->dims, sizeof d->dims) != 0 || d->type != v->type) abort();
  for (int64_t i = 0; i < n; i++) {
    double a, b;
    if (type == HOCT_FLOAT32) {
      a = ((const float *)v->data)[i], b = ((const float *)d->data)[i];
      if (u == 0 && memcmp((const float *)v->data + i, (const float *)d->data + i, 4)) abort();
    } else {
      int64_t x = i % dims[0], y = (i / dims[0]) % dims[1], z = i / (dims[0] * dims[1]);
      a = hoct_volume_get(v, x, y, z), b = hoct_volume_get(d, x, y, z);
    }
    if (!(fabs(a - b) <= u)) abort();
  }
  const hoct_volume *tv = hoct_tree_volume(t);
  if (memcmp(tv->data, d->data, (size_t)n * hoct_type_size(type)) != 0) abort();

  {
    const char *p = fuzz_path("rt.hoct");
    hoct_tree *t2 = NULL;
    hoct_volume *d2 = NULL;
    if (!p || hoct_tree_save(t, p, &err) != HOCT_OK) abort();
    if (hoct_tree_load(p, &t2, &err) != HOCT_OK) abort();
    if (hoct_tree_decode(t2, &d2, &err) != HOCT_OK) abort();
    if (memcmp(d2->data, d->data, (size_t)n * hoct_type_size(type)) != 0) abort();
    hoct_volume_free(d2);
    hoct_tree_free(t2);
  }
  double lo, hi;
  hoct_volume_range(d, &lo, &hi);
  double iso = lo + (hi - lo) * ib / 255.0 + ((ib & 1) ? 0.5 : 0.0);
  check_surface(t, iso, flags);

  hoct_volume_free(d);
  hoct_tree_free(t);
  hoct_volume_free(v);
  return 0;
}
