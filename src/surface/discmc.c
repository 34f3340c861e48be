/* discmc.c: access to the DiscMC case table (generated at build time by gen/discmc_gen.c).
 *
 * Based on: Montani, Scateni, Scopigno, "Discretized Marching Cubes", IEEE Vis 1994. The rule
 * (sep_in marching squares per face, plane-minimising triangulation, regions and creases) is
 * described in gen/discmc_gen.c and docs/surface.md. */
#include "hoct/surface.h"

#include "surface/surface_internal.h"

const hoct_discmc_case *hoct_discmc_case_get(unsigned case_index) {
  return &surf_discmc_table[case_index & 255u];
}

void hoct_discmc_edge_point(int e, int64_t p[3]) {
  int a = e / 4, lo = a == 0 ? 1 : 0, hi = a == 2 ? 1 : 2;
  p[a] = 1;
  p[lo] = 2 * (e & 1);
  p[hi] = 2 * ((e >> 1) & 1);
}

unsigned hoct_discmc_case_index(const double v[8], double iso) {
  unsigned c = 0;
  for (int k = 0; k < 8; k++)
    if (v[k] >= iso) c |= 1u << k;
  return c;
}

hoct_surface_node hoct_discmc_cell_node(unsigned case_index, const int64_t cell[3]) {
  hoct_surface_node n = surf_discmc_table[case_index & 255u].node;
  const int64_t t[3] = {2 * cell[0], 2 * cell[1], 2 * cell[2]};
  for (int i = 0; i < surf_nplanes(n.config); i++)
    n.planes[i] = surf_translate(n.planes[i], t);
  return n;
}
