/* Vertex normals from the volume's gradient: central differences at the samples (one-sided
 * on the border), trilinearly interpolated at the vertex, mapped to world space by the
 * inverse transpose of D * diag(spacing), pointing towards smaller values. A vertex where
 * the gradient vanishes takes the area-weighted normal of its triangles. */
#include <math.h>
#include <stdlib.h>
#include "mesh/mesh_internal.h"
#include "util/alloc.h"

static void sample_grad(const hoct_volume *v, int64_t i, int64_t j, int64_t k, double g[3]) {
  int64_t p[3] = {i, j, k};
  for (int a = 0; a < 3; a++) {
    int64_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
    double h = 2;
    if (p[a] > 0) lo[a]--; else h = 1;
    if (p[a] < v->dims[a] - 1) hi[a]++; else h = h - 1;
    if (h <= 0) { g[a] = 0; continue; }
    g[a] = (hoct_volume_get(v, hi[0], hi[1], hi[2]) - hoct_volume_get(v, lo[0], lo[1], lo[2])) / h;
  }
}

hoct_status mesh_gradient_normals(hoct_mesh *m, const hoct_volume *vol, hoct_error *err) {
  m->normals = util_calloc(m->nverts + 1, sizeof *m->normals);
  double (*acc)[3] = util_calloc(m->nverts + 1, sizeof *acc);
  if (!m->normals || !acc) {
    free(acc);
    return hoct_fail(err, HOCT_ERR_NOMEM, "mesh normals: out of memory");
  }
  double M[3][3], Wt[3][3];
  double det = mesh_matrix(m, M);
  /* inverse transpose: cofactor matrix / det */
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      Wt[r][c] = (M[r1][c1] * M[r2][c2] - M[r1][c2] * M[r2][c1]) / det;
    }
  /* fallback face normals, world space */
  for (size_t t = 0; t < m->ntris; t++) {
    double P[3][3];
    for (int k = 0; k < 3; k++) hoct_mesh_vertex_world(m, m->tris[t][k], P[k]);
    double e[3], f[3], n[3];
    for (int k = 0; k < 3; k++) e[k] = P[1][k] - P[0][k], f[k] = P[2][k] - P[0][k];
    n[0] = e[1] * f[2] - e[2] * f[1];
    n[1] = e[2] * f[0] - e[0] * f[2];
    n[2] = e[0] * f[1] - e[1] * f[0];
    if (det < 0) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
    for (int k = 0; k < 3; k++)
      for (int c = 0; c < 3; c++) acc[m->tris[t][k]][c] += n[c];
  }
  for (size_t v = 0; v < m->nverts; v++) {
    double p[3], g[3] = {0, 0, 0};
    mesh_index(&m->verts[v], p);
    int64_t i0[3];
    double f[3];
    for (int a = 0; a < 3; a++) {
      double fl = floor(p[a]);
      if (fl < 0) fl = 0;
      if (fl > (double)(vol->dims[a] - 2)) fl = (double)(vol->dims[a] - 2);
      i0[a] = (int64_t)fl;
      f[a] = p[a] - fl;
    }
    for (int c = 0; c < 8; c++) {
      double w = 1, gc[3];
      int o[3] = {c & 1, (c >> 1) & 1, (c >> 2) & 1};
      for (int a = 0; a < 3; a++) w *= o[a] ? f[a] : 1 - f[a];
      if (w == 0) continue;
      sample_grad(vol, i0[0] + o[0], i0[1] + o[1], i0[2] + o[2], gc);
      for (int a = 0; a < 3; a++) g[a] += w * gc[a];
    }
    double n[3];
    for (int r = 0; r < 3; r++) n[r] = -(Wt[r][0] * g[0] + Wt[r][1] * g[1] + Wt[r][2] * g[2]);
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0)) {
      for (int r = 0; r < 3; r++) n[r] = acc[v][r];
      l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    }
    for (int r = 0; r < 3; r++) m->normals[v][r] = l > 0 ? (float)(n[r] / l) : 0.0f;
  }
  free(acc);
  return HOCT_OK;
}
