/* hoct_mesh_build: exact polygons in, an indexed, T-junction-free, merged and triangulated
 * mesh out. This file runs the steps of include/hoct/mesh.h and docs/mesh.md in order; each
 * step is a file of its own (mesh/build_internal.h lists them, with the state they share).
 * Every pass is linear (hash tables keyed by exact integers, counting sorts) apart from
 * sorts along lines and ear clipping inside one polygon. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"

void hoct_mesh_opts_init(hoct_mesh_opts *opts) {
  memset(opts, 0, sizeof *opts);
  opts->merge = 1;
}

/* The array source of hoct_mesh_build: the caller's array as one chunk. */
typedef struct array_src {
  const hoct_xpolygon *polys;
  size_t n;
  int done;
  mesh_chunk c;
} array_src;

static hoct_status array_next(void *ctx, util_par_pool *pool, const mesh_chunk **chunks,
                              size_t *nchunks, void (*side)(void *), void *side_ctx,
                              hoct_error *err) {
  (void)pool, (void)err;
  array_src *A = ctx;
  if (side) side(side_ctx);
  *nchunks = 0;
  if (A->done || !A->n) return HOCT_OK;
  A->done = 1;
  memset(&A->c, 0, sizeof A->c);
  A->c.n = A->n;
  A->c.polys = A->polys;
  *chunks = &A->c;
  *nchunks = 1;
  return HOCT_OK;
}

hoct_status hoct_mesh_build(const hoct_xpolygon *polys, size_t npolys,
                            const hoct_xpoint (*tris)[3], size_t ntris,
                            const hoct_mesh_opts *opts_in, hoct_mesh **out, hoct_error *err) {
  *out = NULL;
  size_t nverts = 0;
  for (size_t p = 0; p < npolys; p++) {
    if (polys[p].n < 3 || polys[p].n > HOCT_XPOLYGON_MAX)
      return hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu has %d vertices", p, polys[p].n);
    nverts += (size_t)polys[p].n;
  }
  array_src A = {polys, npolys, 0, {0}};
  mesh_source src = {npolys, nverts, array_next, &A};
  return mesh_build_source(&src, tris, ntris, opts_in, out, err);
}

void mesh_state_free(mesh_state *B) {
  util_blocks *bk = &B->bk;
  free(B->X), free(B->vsmall);
  free(B->off), free(B->pv), free(B->plane), free(B->isfree), free(B->axis), free(B->psign);
  util_blk_put(bk, B->hend), util_blk_put(bk, B->twin), util_blk_put(bk, B->pkey);
  util_blk_put(bk, B->region);
  util_blk_put(bk, B->lv), util_blk_put(bk, B->loff), util_blk_put(bk, B->lpoly);
  util_blk_put(bk, B->toff), util_blk_put(bk, B->tri), util_blk_put(bk, B->tpoly);
  util_blk_put(bk, B->croot), util_blk_put(bk, B->newid), util_blk_put(bk, B->src);
  util_blk_done(bk);
  memset(B, 0, sizeof *B);
}

/* The steps 2 .. 6 in order, on the polygons and vertices of the input. */
static hoct_status run_steps(mesh_state *B) {
  hoct_status st;
  if ((st = mesh_split_lines(B)) != HOCT_OK) return st; /* 2. no T-junctions */
  if ((st = mesh_twins(B)) != HOCT_OK) return st;       /* 3. coplanar merge: twins, */
  if ((st = mesh_regions(B)) != HOCT_OK) return st;     /*    regions */
  if ((st = mesh_loops(B)) != HOCT_OK) return st;       /* 4. loops, collinear vertices */
  if ((st = mesh_ears(B)) != HOCT_OK) return st;        /* 5. ear clipping */
  return mesh_fans(B);                                  /* 6. non-manifold edges, fans */
}

hoct_status mesh_build_source(const mesh_source *in, const hoct_xpoint (*tris)[3],
                              size_t ntris, const hoct_mesh_opts *opts_in, hoct_mesh **out,
                              hoct_error *err) {
  *out = NULL;
  hoct_mesh_opts opts;
  if (opts_in) opts = *opts_in;
  else hoct_mesh_opts_init(&opts);
  if ((opts.caps || opts.normals || opts.relocate) && !opts.vol)
    return hoct_fail(err, HOCT_ERR_ARG, "mesh: caps, normals and relocation need the volume");
  int maxv = opts.max_polygon_vertices > 0 ? opts.max_polygon_vertices : 1024;
  if (maxv < 3) maxv = 3;

  mesh_state Bs, *B = &Bs;
  memset(B, 0, sizeof *B);
  B->err = err;
  B->pool = util_par_pool_new(opts.threads);
  B->nthr = util_par_pool_threads(B->pool);
  B->merge = opts.merge;
  B->maxv = (size_t)maxv;
  hoct_status st = HOCT_OK;
  hoct_xpolygon *caps = NULL;
  size_t ncaps = 0;
  hoct_mesh *m = NULL;

  /* 1. caps, and the input with its vertex ids */
  if (opts.caps && !mesh_caps(opts.vol, opts.iso, &caps, &ncaps)) st = MESH_NOMEM(err);
  if (st == HOCT_OK) st = mesh_input(B, in, caps, ncaps, tris, ntris);
  /* 2 .. 6 */
  if (st == HOCT_OK) st = run_steps(B);
  /* 7. the mesh */
  if (st == HOCT_OK) st = mesh_output(B, opts.vol, &m);
  if (st == HOCT_OK && opts.relocate) st = mesh_relocate(m, opts.vol, opts.iso, err);
  if (st == HOCT_OK && opts.normals) st = mesh_gradient_normals(m, opts.vol, err);

  util_par_pool_free(B->pool);
  free(caps);
  mesh_state_free(B);
  if (st != HOCT_OK) {
    hoct_mesh_free(m);
    return st;
  }
  *out = m;
  return HOCT_OK;
}
