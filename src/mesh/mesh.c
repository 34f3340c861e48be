/* The mesh object: freeing it, its vertices in world coordinates, its index-to-world
 * matrix (used by the build, the normals, the checks and the writers). */
#include <stdlib.h>
#include <string.h>

#include "mesh/mesh_internal.h"

void hoct_mesh_free(hoct_mesh *m) {
  if (!m) return;
  free(m->verts);
  free(m->normals);
  free(m->pos);
  free(m->tris);
  free(m->tri_poly);
  free(m->poly_off);
  free(m->poly_verts);
  free(m->poly_plane);
  free(m->poly_free);
  free(m);
}

void hoct_mesh_vertex_world(const hoct_mesh *m, size_t v, double world[3]) {
  double idx[3];
  if (m->pos) memcpy(idx, m->pos[v], sizeof idx);
  else mesh_index(&m->verts[v], idx);
  for (int r = 0; r < 3; r++) {
    world[r] = m->origin[r];
    for (int c = 0; c < 3; c++) world[r] += m->direction[r][c] * idx[c] * m->spacing[c];
  }
}

double mesh_matrix(const hoct_mesh *m, double M[3][3]) {
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) M[r][c] = m->direction[r][c] * m->spacing[c];
  return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
         M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
         M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
}
