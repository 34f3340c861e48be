/* extract.c: full-resolution DiscMC over a whole volume, brute force (every cell visited).
 *
 * The reference the octree-accelerated extraction is compared with: each cell's case index
 * from its 8 corners (inside: v >= iso), the table's facets moved to the cell (vertices
 * 2 * (i, j, k) + edge point, planes translated likewise). */
#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"
#include "hoct/volume.h"

#include "surface/surface_internal.h"
#include "util/alloc.h"

void hoct_facets_free(hoct_facets *fl) {
  if (!fl) return;
  free(fl->f);
  fl->f = NULL;
  fl->count = fl->cap = 0;
}

static int reserve(hoct_facets *fl, size_t more) {
  if (fl->count + more <= fl->cap) return 1;
  size_t nc = fl->cap ? fl->cap : 1024;
  while (nc < fl->count + more) {
    if (nc > SIZE_MAX / 2 / sizeof *fl->f) return 0;
    nc *= 2;
  }
  hoct_facet *nf = util_realloc(fl->f, nc * sizeof *nf);
  if (!nf) return 0;
  fl->f = nf;
  fl->cap = nc;
  return 1;
}

static hoct_status check_args(const hoct_volume *vol, double iso, const void *out,
                              const char *what, hoct_error *err) {
  if (!vol || !out || !vol->data)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: no volume or no output", what);
  for (int a = 0; a < 3; a++)
    if (vol->dims[a] < 2)
      return hoct_fail(err, HOCT_ERR_ARG, "%s: dimension %d is %lld (< 2)", what, a,
                       (long long)vol->dims[a]);
  if (iso != iso) return hoct_fail(err, HOCT_ERR_ARG, "%s: isovalue is NaN", what);
  return HOCT_OK;
}

static unsigned cell_case(const hoct_volume *vol, int64_t i, int64_t j, int64_t k, double iso) {
  unsigned cs = 0;
  for (int c = 0; c < 8; c++)
    if (hoct_volume_get(vol, i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)) >= iso)
      cs |= 1u << c;
  return cs;
}

hoct_status hoct_discmc_count_configs(const hoct_volume *vol, double iso,
                                      int64_t counts[HOCT_CONFIG_COUNT], hoct_error *err) {
  hoct_status st = check_args(vol, iso, counts, "discmc count", err);
  if (st != HOCT_OK) return st;
  for (int c = 0; c < HOCT_CONFIG_COUNT; c++) counts[c] = 0;
  for (int64_t k = 0; k + 1 < vol->dims[2]; k++)
    for (int64_t j = 0; j + 1 < vol->dims[1]; j++)
      for (int64_t i = 0; i + 1 < vol->dims[0]; i++)
        counts[hoct_discmc_case_get(cell_case(vol, i, j, k, iso))->node.config]++;
  return HOCT_OK;
}

hoct_status hoct_discmc_extract(const hoct_volume *vol, double iso, hoct_facets *out,
                                hoct_error *err) {
  hoct_status st = check_args(vol, iso, out, "discmc extract", err);
  if (st != HOCT_OK) return st;
  int64_t ept[12][3];
  for (int e = 0; e < 12; e++) hoct_discmc_edge_point(e, ept[e]);
  const int64_t nx = vol->dims[0], ny = vol->dims[1], nz = vol->dims[2];
  for (int64_t k = 0; k + 1 < nz; k++) {
    for (int64_t j = 0; j + 1 < ny; j++) {
      for (int64_t i = 0; i + 1 < nx; i++) {
        unsigned cs = cell_case(vol, i, j, k, iso);
        if (cs == 0 || cs == 255) continue;
        const hoct_discmc_case *C = hoct_discmc_case_get(cs);
        if (!reserve(out, C->nfacets))
          return hoct_fail(err, HOCT_ERR_NOMEM, "discmc extract: out of memory at %zu facets",
                           out->count);
        const int64_t o[3] = {2 * i, 2 * j, 2 * k};
        for (int t = 0; t < C->nfacets; t++) {
          hoct_facet *f = &out->f[out->count++];
          for (int v = 0; v < 3; v++)
            for (int a = 0; a < 3; a++) f->v[v][a] = o[a] + ept[C->facets[t].e[v]][a];
          f->plane = hoct_plane_translate(C->node.planes[C->facets[t].region], o);
        }
      }
    }
  }
  return HOCT_OK;
}
