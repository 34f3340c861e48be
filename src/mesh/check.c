/* hoct_mesh_check: edge use, orientation, exact areas, Euler characteristic, components,
 * enclosed volume and area of a mesh's triangles. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "mesh/mesh_internal.h"
#include "util/alloc.h"

static int on_box_face(const hoct_mesh *m, const hoct_xpoint *a, const hoct_xpoint *b) {
  if (!m->has_box) return 0;
  for (int k = 0; k < 3; k++) {
    int64_t lo = m->box_lo[k], hi = m->box_hi[k];
    if (a->x[k] == lo * a->w && b->x[k] == lo * b->w) return 1;
    if (a->x[k] == hi * a->w && b->x[k] == hi * b->w) return 1;
  }
  return 0;
}

hoct_status hoct_mesh_check(const hoct_mesh *m, hoct_mesh_stats *st, hoct_error *err) {
  memset(st, 0, sizeof *st);
  st->triangles = m->ntris;
  st->polygons = m->npolys;
  st->orientation_ok = 1;
  st->min_area = m->ntris ? INFINITY : 0;
  mesh_table et;
  size_t nth = 3 * m->ntris;
  int32_t *cnt = NULL;
  uint32_t *uf = util_malloc((m->nverts + 1) * sizeof *uf);
  uint8_t *used = util_calloc(m->nverts + 1, 1);
  if (!uf || !used || !mesh_table_init(&et, 2, nth / 2 + 16)) {
    free(uf), free(used);
    return hoct_fail(err, HOCT_ERR_NOMEM, "mesh check: out of memory");
  }
  size_t ccap = nth / 2 + 16;
  cnt = util_malloc(ccap * 2 * sizeof *cnt);
  if (!cnt) goto nomem;
  for (size_t v = 0; v < m->nverts; v++) uf[v] = (uint32_t)v;
  double M[3][3];
  mesh_matrix(m, M);
  for (size_t t = 0; t < m->ntris; t++) {
    const uint32_t *T = m->tris[t];
    for (int k = 0; k < 3; k++) {
      uint32_t a = T[k], b = T[(k + 1) % 3];
      used[a] = 1;
      mesh_union(uf, a, b);
      int64_t key[2] = {a < b ? a : b, a < b ? b : a};
      int added;
      int64_t id = mesh_table_insert(&et, key, &added);
      if (id < 0) goto nomem;
      if ((size_t)id >= ccap) {
        ccap *= 2;
        int32_t *n = util_realloc(cnt, ccap * 2 * sizeof *n);
        if (!n) goto nomem;
        cnt = n;
      }
      if (added) cnt[2 * id] = cnt[2 * id + 1] = 0;
      cnt[2 * id + (a < b ? 0 : 1)]++;
    }
    const hoct_xpoint *A = &m->verts[T[0]], *B = &m->verts[T[1]], *C = &m->verts[T[2]];
    mesh_i128 n[3];
    mesh_cross(A, B, C, n);
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) st->zero_area_triangles++;
    double p[3][3], w[3][3];
    mesh_index(A, p[0]);
    mesh_index(B, p[1]);
    mesh_index(C, p[2]);
    for (int k = 0; k < 3; k++) hoct_mesh_vertex_world(m, T[k], w[k]);
    double e[3], f[3], c[3];
    for (int k = 0; k < 3; k++) e[k] = p[1][k] - p[0][k], f[k] = p[2][k] - p[0][k];
    c[0] = e[1] * f[2] - e[2] * f[1];
    c[1] = e[2] * f[0] - e[0] * f[2];
    c[2] = e[0] * f[1] - e[1] * f[0];
    double area = 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (area < st->min_area) st->min_area = area;
    /* area and volume of the positions written: the relocated ones when there are */
    if (m->pos) {
      for (int k = 0; k < 3; k++) memcpy(p[k], m->pos[T[k]], sizeof p[k]);
      for (int k = 0; k < 3; k++) e[k] = p[1][k] - p[0][k], f[k] = p[2][k] - p[0][k];
      c[0] = e[1] * f[2] - e[2] * f[1];
      c[1] = e[2] * f[0] - e[0] * f[2];
      c[2] = e[0] * f[1] - e[1] * f[0];
      area = 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    }
    st->area += area;
    st->volume += (p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
                   p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
                   p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0])) / 6.0;
    for (int k = 0; k < 3; k++) e[k] = w[1][k] - w[0][k], f[k] = w[2][k] - w[0][k];
    c[0] = e[1] * f[2] - e[2] * f[1];
    c[1] = e[2] * f[0] - e[0] * f[2];
    c[2] = e[0] * f[1] - e[1] * f[0];
    st->world_area += 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  }
  /* world volume: a linear map scales volumes by |det| */
  {
    double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                 M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                 M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
    st->world_volume = st->volume * fabs(det);
  }
  st->edges = et.count;
  for (size_t e = 0; e < et.count; e++) {
    int f = cnt[2 * e], b = cnt[2 * e + 1];
    if (f + b == 1) {
      st->boundary_edges++;
      const hoct_xpoint *A = &m->verts[et.keys[2 * e]], *B = &m->verts[et.keys[2 * e + 1]];
      if (!on_box_face(m, A, B)) st->boundary_off_box++;
    } else if (f + b > 2) {
      st->nonmanifold_edges++;
    }
    if (f + b == 2 && f != 1) {
      st->misoriented_edges++;
      st->orientation_ok = 0;
    }
    if (f + b > 2 && f != b) st->orientation_ok = 0;
  }
  size_t nv = 0, comps = 0;
  for (size_t v = 0; v < m->nverts; v++)
    if (used[v]) {
      nv++;
      if (mesh_root(uf, (uint32_t)v) == v) comps++;
    }
  st->vertices = nv;
  st->components = comps;
  st->euler = (int64_t)nv - (int64_t)et.count + (int64_t)m->ntris;
  mesh_table_free(&et);
  free(cnt), free(uf), free(used);
  return HOCT_OK;
nomem:
  mesh_table_free(&et);
  free(cnt), free(uf), free(used);
  return hoct_fail(err, HOCT_ERR_NOMEM, "mesh check: out of memory");
}
