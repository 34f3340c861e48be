/* Step 7 of hoct_mesh_build: the mesh. Output vertices (step 6's classes) with their exact
 * coordinates, the triangles and the polygons indexing them, each polygon's plane, the
 * volume's geometry and the build's counts; then, as asked, relocated positions and normals. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"

/* The mesh's arrays by runs of regions (with their triangles) and runs of vertices. A loop
 * vertex takes the id of the last corner at it among its region's triangles, through a
 * per-worker stamp (regions share vertices). */
typedef struct out_job {
  const mesh_state *B;
  hoct_mesh *m;
  const uint32_t *newid, *croot, *tri, *tpoly, *src, *lv, *lpoly;
  const size_t *loff, *toff;
  size_t nreg, rtask, nov, vtask;
  uint32_t **vstamp, **vmap; /* per worker */
} out_job;

static void out_task(void *ctx, size_t task, int worker) {
  out_job *J = ctx;
  hoct_mesh *m = J->m;
  const mesh_state *B = J->B;
  size_t v0 = task * J->vtask, v1 = v0 + J->vtask < J->nov ? v0 + J->vtask : J->nov;
  for (size_t i = v0; i < v1; i++) m->verts[i] = *mesh_vx(B, J->src[i]);
  size_t r0 = task * J->rtask, r1 = r0 + J->rtask < J->nreg ? r0 + J->rtask : J->nreg;
  uint32_t *vstamp = J->vstamp[worker], *vmap = J->vmap[worker];
  for (size_t r = r0; r < r1; r++) {
    for (size_t q = J->toff[r]; q < J->toff[r + 1]; q++) {
      for (int k = 0; k < 3; k++) {
        uint32_t id = J->newid[J->croot[3 * q + (size_t)k]], v = J->tri[3 * q + (size_t)k];
        m->tris[q][k] = id;
        vstamp[v] = (uint32_t)r;
        vmap[v] = id;
      }
      m->tri_poly[q] = J->tpoly[q];
    }
    m->poly_off[r] = J->loff[r];
    for (size_t i = J->loff[r]; i < J->loff[r + 1]; i++)
      m->poly_verts[i] = vstamp[J->lv[i]] == r ? vmap[J->lv[i]] : 0;
    m->poly_plane[r] = B->plane[J->lpoly[r]];
    m->poly_free[r] = B->isfree[J->lpoly[r]];
  }
}

/* The arrays of mesh m, on the pool. 1, 0 when out of memory. */
static int fill(mesh_state *B, hoct_mesh *m) {
  util_blocks *bk = &B->bk;
  const size_t nv = B->nv, nov = B->nov, nreg = B->nreg;
  const int nthr = B->nthr;
  out_job OJ;
  memset(&OJ, 0, sizeof OJ);
  OJ.B = B, OJ.m = m, OJ.newid = B->newid, OJ.croot = B->croot, OJ.tri = B->tri;
  OJ.tpoly = B->tpoly, OJ.src = B->src, OJ.lv = B->lv, OJ.lpoly = B->lpoly;
  OJ.loff = B->loff, OJ.toff = B->toff;
  OJ.nreg = nreg, OJ.rtask = nreg / MESH_TASKS + 1, OJ.nov = nov;
  OJ.vtask = nov / MESH_TASKS + 1;
  size_t nout = (nreg + OJ.rtask - 1) / OJ.rtask, nvt = (nov + OJ.vtask - 1) / OJ.vtask;
  if (nvt > nout) nout = nvt;
  OJ.vstamp = util_blk_calloc(bk, (size_t)nthr, sizeof *OJ.vstamp);
  OJ.vmap = util_blk_calloc(bk, (size_t)nthr, sizeof *OJ.vmap);
  int ok = OJ.vstamp && OJ.vmap;
  for (int w = 0; ok && w < nthr; w++) {
    OJ.vstamp[w] = util_blk_get(bk, (nv + 1) * sizeof **OJ.vstamp);
    OJ.vmap[w] = util_blk_get(bk, (nv + 1) * sizeof **OJ.vmap);
    ok = OJ.vstamp[w] && OJ.vmap[w];
    if (ok) memset(OJ.vstamp[w], 0xff, (nv + 1) * sizeof **OJ.vstamp);
  }
  if (ok) util_par_pool_run(B->pool, nout, out_task, &OJ);
  for (int w = 0; w < nthr && OJ.vstamp && OJ.vmap; w++)
    util_blk_put(bk, OJ.vstamp[w]), util_blk_put(bk, OJ.vmap[w]);
  util_blk_put(bk, OJ.vstamp), util_blk_put(bk, OJ.vmap);
  if (ok) m->poly_off[nreg] = B->loff[nreg];
  return ok;
}

hoct_status mesh_output(mesh_state *B, const hoct_volume *vol, hoct_mesh **out) {
  const size_t nov = B->nov, nt = B->nt, nreg = B->nreg;
  *out = NULL;
  hoct_mesh *m = util_big_calloc(1, sizeof *m);
  if (!m) return MESH_NOMEM(B->err);
  m->nverts = nov;
  m->ntris = nt;
  m->npolys = nreg;
  m->verts = util_big_alloc((nov + 1) * sizeof *m->verts);
  m->tris = util_big_alloc((nt + 1) * sizeof *m->tris);
  m->tri_poly = util_big_alloc((nt + 1) * sizeof *m->tri_poly);
  m->poly_off = util_big_alloc((nreg + 1) * sizeof *m->poly_off);
  m->poly_verts = util_big_alloc((B->nlv + 1) * sizeof *m->poly_verts);
  m->poly_plane = util_big_alloc((nreg + 1) * sizeof *m->poly_plane);
  m->poly_free = util_big_alloc(nreg + 1);
  if (!m->verts || !m->tris || !m->tri_poly || !m->poly_off || !m->poly_verts ||
      !m->poly_plane || !m->poly_free || !fill(B, m)) {
    hoct_mesh_free(m);
    return MESH_NOMEM(B->err);
  }
  /* geometry */
  if (vol) {
    memcpy(m->origin, vol->origin, sizeof m->origin);
    memcpy(m->spacing, vol->spacing, sizeof m->spacing);
    memcpy(m->direction, vol->direction, sizeof m->direction);
    m->space = vol->space;
    m->has_box = 1;
    for (int k = 0; k < 3; k++) m->box_lo[k] = 0, m->box_hi[k] = 2 * (vol->dims[k] - 1);
  } else {
    for (int k = 0; k < 3; k++) m->spacing[k] = 1, m->direction[k][k] = 1;
    m->space = HOCT_SPACE_UNKNOWN;
  }
  m->info = B->info;
  *out = m;
  return HOCT_OK;
}

/* DiscMC's accuracy step (Montani et al., CAGD 2000): a vertex at the midpoint of a cell edge
 * (doubled coordinates with exactly one odd component) moves to where the trilinear
 * field crosses iso on that edge; other vertices (crease and box points) stay. */
hoct_status mesh_relocate(hoct_mesh *m, const hoct_volume *vol, double iso, hoct_error *err) {
  m->pos = util_big_alloc((m->nverts ? m->nverts : 1) * sizeof *m->pos);
  if (!m->pos) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  for (size_t v = 0; v < m->nverts; v++) {
    const hoct_xpoint *p = &m->verts[v];
    mesh_index(p, m->pos[v]);
    if (p->w != 1) continue;
    int odd = -1, nodd = 0;
    for (int a = 0; a < 3; a++)
      if (p->x[a] & 1) odd = a, nodd++;
    if (nodd != 1) continue;
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; a++) lo[a] = hi[a] = p->x[a] / 2;
    lo[odd] = (p->x[odd] - 1) / 2;
    hi[odd] = lo[odd] + 1;
    if (lo[odd] < 0 || hi[odd] >= vol->dims[odd]) continue;
    double va = hoct_volume_get(vol, lo[0], lo[1], lo[2]);
    double vb = hoct_volume_get(vol, hi[0], hi[1], hi[2]);
    if (va == vb) continue;
    double t = (iso - va) / (vb - va);
    if (!(t >= 0 && t <= 1)) continue; /* not a crossed edge: keep the midpoint */
    m->pos[v][odd] = (double)lo[odd] + t;
  }
  return HOCT_OK;
}
