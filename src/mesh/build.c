/* hoct_mesh_build: exact polygons in, an indexed, T-junction-free, merged and triangulated
 * mesh out. Steps (include/hoct/mesh.h, docs/mesh.md): caps, edge splitting per line,
 * disk-preserving coplanar region growth, collinear vertex dropping, exact ear clipping,
 * geometric pairing of non-manifold edges and vertex duplication per fan. Every pass is
 * linear (hash tables keyed by exact integers) apart from sorts along lines and ear clipping
 * inside one polygon. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "mesh_internal.h"
#include "par.h"
#include "surface/surface_internal.h"

#define NOMEM(err) hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory")

void hoct_mesh_opts_init(hoct_mesh_opts *opts) {
  memset(opts, 0, sizeof *opts);
  opts->merge = 1;
}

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
  else mh_index(&m->verts[v], idx);
  for (int r = 0; r < 3; r++) {
    world[r] = m->origin[r];
    for (int c = 0; c < 3; c++) world[r] += m->direction[r][c] * idx[c] * m->spacing[c];
  }
}

/* DiscMC's accuracy step (Montani et al., CAGD 2000): a vertex at the midpoint of a cell edge
 * (doubled coordinates with exactly one odd component) moves to where the trilinear
 * field crosses iso on that edge; other vertices (crease and box points) stay. */
static hoct_status relocate(hoct_mesh *m, const hoct_volume *vol, double iso, hoct_error *err) {
  m->pos = malloc((m->nverts ? m->nverts : 1) * sizeof *m->pos);
  if (!m->pos) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  for (size_t v = 0; v < m->nverts; v++) {
    const hoct_xpoint *p = &m->verts[v];
    mh_index(p, m->pos[v]);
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

/* Counting sort of items 0 .. n-1 by key[i] < nkeys: start (nkeys + 2 entries, zeroed by the
 * caller) gets each key's first position, order the items grouped by key, in item order.
 * Returns 0 when out of memory. */
static int bucket_by_key(const uint32_t *key, size_t n, size_t nkeys, uint32_t *start,
                         uint32_t *order) {
  for (size_t i = 0; i < n; i++) start[key[i] + 1]++;
  for (size_t k = 0; k < nkeys; k++) start[k + 1] += start[k];
  uint32_t *fill = malloc((nkeys + 1) * sizeof *fill);
  if (!fill) return 0;
  memcpy(fill, start, (nkeys + 1) * sizeof *fill);
  for (size_t i = 0; i < n; i++) order[fill[key[i]]++] = (uint32_t)i;
  free(fill);
  return 1;
}


/* ---- growable arrays ------------------------------------------------------------------- */

typedef struct u32vec {
  uint32_t *a;
  size_t n, cap;
} u32vec;

static int u32_push(u32vec *v, uint32_t x) {
  if (v->n == v->cap) {
    size_t nc = v->cap ? v->cap * 2 : 1024;
    uint32_t *a = realloc(v->a, nc * sizeof *a);
    if (!a) return 0;
    v->a = a;
    v->cap = nc;
  }
  v->a[v->n++] = x;
  return 1;
}

/* appends all of src to v; 0 when out of memory */
static int u32_append(u32vec *v, const u32vec *src) {
  if (v->n + src->n > v->cap) {
    size_t nc = v->cap ? v->cap : 1024;
    while (nc < v->n + src->n) nc *= 2;
    uint32_t *a = realloc(v->a, nc * sizeof *a);
    if (!a) return 0;
    v->a = a;
    v->cap = nc;
  }
  if (src->n) memcpy(v->a + v->n, src->a, src->n * sizeof *src->a);
  v->n += src->n;
  return 1;
}

typedef struct xpvec {
  hoct_xpolygon *a;
  size_t n, cap;
} xpvec;

static int xp_push(xpvec *v, const hoct_xpolygon *p) {
  if (v->n == v->cap) {
    size_t nc = v->cap ? v->cap * 2 : 256;
    hoct_xpolygon *a = realloc(v->a, nc * sizeof *a);
    if (!a) return 0;
    v->a = a;
    v->cap = nc;
  }
  v->a[v->n++] = *p;
  return 1;
}

/* ---- caps ------------------------------------------------------------------------------ */

/* The convex marching-squares pieces (sep_in) of every border face of vol at iso. */
static int make_caps(const hoct_volume *vol, double iso, xpvec *out) {
  for (int a = 0; a < 3; a++) {
    int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int64_t fa = side ? vol->dims[a] - 1 : 0;
      for (int64_t jc = 0; jc + 1 < vol->dims[c]; jc++)
        for (int64_t jb = 0; jb + 1 < vol->dims[b]; jb++) {
          /* corners counter-clockwise in (b, c), i.e. seen from +a */
          int64_t q[4][3];
          int in[4], nin = 0;
          static const int ob[4] = {0, 1, 1, 0}, oc[4] = {0, 0, 1, 1};
          for (int i = 0; i < 4; i++) {
            int64_t idx[3];
            idx[a] = fa;
            idx[b] = jb + ob[i];
            idx[c] = jc + oc[i];
            in[i] = hoct_volume_get(vol, idx[0], idx[1], idx[2]) >= iso;
            nin += in[i];
            for (int k = 0; k < 3; k++) q[i][k] = 2 * idx[k];
          }
          if (nin == 0) continue;
          hoct_xpolygon p[2];
          int np = 0;
          for (int t = 0; t < 2; t++) {
            memset(&p[t], 0, sizeof p[t]);
            p[t].plane.dir = (uint8_t)a;
            p[t].plane.d = 2 * fa;
            p[t].plane.sign = side ? 1 : -1;
          }
#define MID(P, I, J)                                                              \
  do {                                                                            \
    hoct_xpoint *pt_ = &(P)->v[(P)->n++];                                         \
    for (int k_ = 0; k_ < 3; k_++) pt_->x[k_] = (q[I][k_] + q[J][k_]) / 2;        \
    pt_->w = 1;                                                                   \
  } while (0)
#define CORNER(P, I)                                                              \
  do {                                                                            \
    hoct_xpoint *pt_ = &(P)->v[(P)->n++];                                         \
    for (int k_ = 0; k_ < 3; k_++) pt_->x[k_] = q[I][k_];                         \
    pt_->w = 1;                                                                   \
  } while (0)
          if (nin == 2 && in[0] == in[2]) {
            /* ambiguous square, sep_in: each inside corner is cut off on its own */
            for (int i = 0; i < 4; i++) {
              if (!in[i]) continue;
              hoct_xpolygon *P = &p[np++];
              MID(P, (i + 3) % 4, i);
              CORNER(P, i);
              MID(P, i, (i + 1) % 4);
            }
          } else {
            hoct_xpolygon *P = &p[np++];
            for (int i = 0; i < 4; i++) {
              if (in[i]) CORNER(P, i);
              if (in[i] != in[(i + 1) % 4]) MID(P, i, (i + 1) % 4);
            }
          }
#undef MID
#undef CORNER
          for (int t = 0; t < np; t++) {
            if (!side) { /* outward -a: reverse to stay counter-clockwise */
              for (int i = 0, j = p[t].n - 1; i < j; i++, j--) {
                hoct_xpoint tmp = p[t].v[i];
                p[t].v[i] = p[t].v[j];
                p[t].v[j] = tmp;
              }
            }
            if (!xp_push(out, &p[t])) return 0;
          }
        }
    }
  }
  return 1;
}

/* ---- sorting points along a line ------------------------------------------------------- */

typedef struct line_pt {
  uint32_t v;
  mh_i128 num; /* x . dir */
  int64_t w;
} line_pt;

static int lp_cmp(const line_pt *a, const line_pt *b) {
  if (a->w == b->w) return a->num < b->num ? -1 : a->num > b->num; /* most points: w = 1 */
  mh_i128 l = a->num * b->w, r = b->num * a->w;
  return l < r ? -1 : l > r;
}

static void lp_sort(line_pt *a, line_pt *tmp, size_t n) {
  if (n < 16) {
    for (size_t i = 1; i < n; i++) {
      line_pt x = a[i];
      size_t j = i;
      while (j > 0 && lp_cmp(&a[j - 1], &x) > 0) {
        a[j] = a[j - 1];
        j--;
      }
      a[j] = x;
    }
    return;
  }
  size_t h = n / 2;
  lp_sort(a, tmp, h);
  lp_sort(a + h, tmp, n - h);
  size_t i = 0, j = h, k = 0;
  while (i < h && j < n) tmp[k++] = lp_cmp(&a[j], &a[i]) < 0 ? a[j++] : a[i++];
  while (i < h) tmp[k++] = a[i++];
  while (j < n) tmp[k++] = a[j++];
  memcpy(a, tmp, n * sizeof *a);
}

/* ---- the build ------------------------------------------------------------------------- */

typedef struct build {
  hoct_error *err;
  mh_table vt; /* vertices: x0 x1 x2 w */
  /* polygons */
  size_t np;
  size_t *off;     /* np + 1 */
  uint32_t *pv;    /* vertex ids */
  hoct_plane *plane;
  uint8_t *isfree;
  uint8_t *axis;   /* projection: dropped axis */
  int8_t *psign;   /* sign of the normal along that axis */
} build;

static const hoct_xpoint *VX(const build *B, uint32_t v) {
  return (const hoct_xpoint *)(const void *)(B->vt.keys + 4 * (size_t)v);
}

static int64_t add_vertex(build *B, const hoct_xpoint *p, uint64_t h) {
  int added;
  int64_t k[4] = {p->x[0], p->x[1], p->x[2], p->w};
  return mh_insert_h(&B->vt, k, h, &added);
}

/* Loops whose coordinates and weights are all below 2^19 in magnitude take the 64-bit
 * orientation test: each of its three products is below 2^58, so the sum is exact and the
 * sign the same as the 128-bit one's. */
#define ORIENT_SMALL ((int64_t)1 << 19)

static inline int orient2_small(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c,
                                int k, int s) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  int64_t ax = a->x[i], ay = a->x[j], aw = a->w;
  int64_t bx = b->x[i], by = b->x[j], bw = b->w;
  int64_t cx = c->x[i], cy = c->x[j], cw = c->w;
  int64_t d = ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx);
  int r = d > 0 ? 1 : d < 0 ? -1 : 0;
  return r * s;
}

static int orient2_wide(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c, int k,
                        int s) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  mh_i128 ax = a->x[i], ay = a->x[j], aw = a->w;
  mh_i128 bx = b->x[i], by = b->x[j], bw = b->w;
  mh_i128 cx = c->x[i], cy = c->x[j], cw = c->w;
  mh_i128 d = ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx);
  int r = d > 0 ? 1 : d < 0 ? -1 : 0;
  return r * s;
}

/* s carries the orientation sign; |s| = 2 marks a loop of small numbers (ORIENT_SMALL) */
static inline int orient2(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c,
                          int k, int s) {
  if (s == 2 || s == -2) return orient2_small(a, b, c, k, s / 2);
  return orient2_wide(a, b, c, k, s);
}

/* Is p inside or on the closed triangle a, b, c (counter-clockwise, non-degenerate)? */
static int in_tri(const hoct_xpoint *p, const hoct_xpoint *a, const hoct_xpoint *b,
                  const hoct_xpoint *c, int k, int s) {
  /* c-a (the diagonal) first: most vertices lie beyond it */
  return orient2(c, a, p, k, s) >= 0 && orient2(a, b, p, k, s) >= 0 &&
         orient2(b, c, p, k, s) >= 0;
}

/* Ear clipping of one simple loop (counter-clockwise around the normal). Appends n - 2
 * triangles to tris. Returns 1, 0 on nomem, -1 when no ear is found. */
static int ear_clip(const build *B, const uint32_t *v, size_t n, int k, int s, u32vec *tris,
                    int *prev, int *next, uint8_t *convex) {
  int small = 1;
  for (size_t i = 0; i < n && small; i++) {
    const hoct_xpoint *X = VX(B, v[i]);
    for (int c = 0; c < 3; c++)
      if (X->x[c] >= ORIENT_SMALL || X->x[c] <= -ORIENT_SMALL) small = 0;
    if (X->w >= ORIENT_SMALL) small = 0;
  }
  if (small) s *= 2;
  if (n == 3) {
    if (orient2(VX(B, v[0]), VX(B, v[1]), VX(B, v[2]), k, s) <= 0) return -1;
    return u32_push(tris, v[0]) && u32_push(tris, v[1]) && u32_push(tris, v[2]) ? 1 : 0;
  }
  for (size_t i = 0; i < n; i++) {
    prev[i] = (int)((i + n - 1) % n);
    next[i] = (int)((i + 1) % n);
  }
  for (size_t i = 0; i < n; i++)
    convex[i] = orient2(VX(B, v[prev[i]]), VX(B, v[i]), VX(B, v[next[i]]), k, s) > 0;
  size_t left = n;
  int i = 0;
  size_t fails = 0;
  while (left > 3) {
    int p = prev[i], q = next[i];
    int ear = convex[i];
    if (ear) {
      const hoct_xpoint *A = VX(B, v[p]), *Bp = VX(B, v[i]), *C = VX(B, v[q]);
      /* every other vertex: a non-convex one inside, or any vertex on the diagonal p-q (a
         convex vertex can touch it from the far side), would leave a pinched remainder */
      for (int j = next[q]; j != p; j = next[j]) {
        if (in_tri(VX(B, v[j]), A, Bp, C, k, s)) {
          ear = 0;
          break;
        }
      }
    }
    if (!ear) {
      i = next[i];
      if (++fails > left) return -1;
      continue;
    }
    if (!u32_push(tris, v[p]) || !u32_push(tris, v[i]) || !u32_push(tris, v[q])) return 0;
    next[p] = q;
    prev[q] = p;
    left--;
    fails = 0;
    convex[p] = orient2(VX(B, v[prev[p]]), VX(B, v[p]), VX(B, v[q]), k, s) > 0;
    convex[q] = orient2(VX(B, v[p]), VX(B, v[q]), VX(B, v[next[q]]), k, s) > 0;
    i = p;
  }
  int p = prev[i], q = next[i];
  if (orient2(VX(B, v[p]), VX(B, v[i]), VX(B, v[q]), k, s) <= 0) return -1;
  return u32_push(tris, v[p]) && u32_push(tris, v[i]) && u32_push(tris, v[q]) ? 1 : 0;
}

/* ---- step 1 per line, in runs of lines ---------------------------------------------- */

/* Each run of lines writes the split vertices of its half-edges into a vector of its own
 * (hins_o relative to it; every half-edge is on one line, so runs never share a slot); the
 * vectors are then joined in run order, which is the order one pass over the lines gives. */
typedef struct split_run {
  size_t l0, l1;
  u32vec ins;
  int fail;
} split_run;

typedef struct split_scratch {
  line_pt *lp, *lpt;
  size_t cap;
  uint32_t *vstamp, *vpos; /* per vertex: the line that last saw it (+1), its sorted place */
} split_scratch;

typedef struct split_job {
  const build *B;
  const int64_t *lkeys;
  const uint32_t *lstart, *lorder, *hpos;
  uint32_t *hins_n, *hins_o;
  size_t nl;
  split_run *runs;
  split_scratch *scr;
} split_job;

static void split_run_fn(void *ctx, size_t task, int worker) {
  split_job *J = ctx;
  const build *B = J->B;
  split_run *R = &J->runs[task];
  split_scratch *S = &J->scr[worker];
  const uint32_t *lorder = J->lorder, *hpos = J->hpos;
  for (size_t l = R->l0; l < R->l1; l++) {
    size_t s = J->lstart[l], e = J->lstart[l + 1], ne = e - s;
    if (ne <= 2) {
      /* two half-edges: the usual pair; nothing to split unless their ends differ */
      if (ne == 1) continue;
      uint32_t h0 = lorder[s], h1 = lorder[s + 1];
      size_t p0 = hpos[h0], p1 = hpos[h1];
      uint32_t a0 = B->pv[h0], b0 = B->pv[h0 + 1 == B->off[p0 + 1] ? B->off[p0] : h0 + 1];
      uint32_t a1 = B->pv[h1], b1 = B->pv[h1 + 1 == B->off[p1 + 1] ? B->off[p1] : h1 + 1];
      if ((a0 == b1 && b0 == a1) || (a0 == a1 && b0 == b1)) continue;
    }
    if (2 * ne > S->cap) {
      S->cap = 4 * ne;
      free(S->lp);
      free(S->lpt);
      S->lp = malloc(S->cap * sizeof *S->lp);
      S->lpt = malloc(S->cap * sizeof *S->lpt);
      if (!S->lp || !S->lpt) {
        S->cap = 0;
        R->fail = 1;
        return;
      }
    }
    line_pt *lp = S->lp;
    const int64_t *dir = J->lkeys + 7 * l;
    size_t n = 0;
    for (size_t q = s; q < e; q++) {
      uint32_t h = lorder[q];
      size_t p = hpos[h];
      uint32_t hv[2] = {B->pv[h], B->pv[h + 1 == B->off[p + 1] ? B->off[p] : h + 1]};
      for (int t = 0; t < 2; t++) {
        const hoct_xpoint *X = VX(B, hv[t]);
        lp[n].v = hv[t];
        lp[n].num = (mh_i128)X->x[0] * dir[0] + (mh_i128)X->x[1] * dir[1] +
                    (mh_i128)X->x[2] * dir[2];
        lp[n].w = X->w;
        n++;
      }
    }
    lp_sort(lp, S->lpt, n);
    size_t u = 0;
    for (size_t i = 0; i < n; i++)
      if (u == 0 || lp[u - 1].v != lp[i].v) lp[u++] = lp[i];
    /* a vertex's place in the sorted list: equal parameters are the same vertex, so this is
     * what a binary search for its parameter finds */
    uint32_t stamp = (uint32_t)l + 1;
    for (size_t i = 0; i < u; i++) S->vstamp[lp[i].v] = stamp, S->vpos[lp[i].v] = (uint32_t)i;
    for (size_t q = s; q < e; q++) {
      uint32_t h = lorder[q];
      size_t p = hpos[h];
      uint32_t va = B->pv[h], vb = B->pv[h + 1 == B->off[p + 1] ? B->off[p] : h + 1];
      size_t ia = S->vpos[va], ib = S->vpos[vb];
      if (ia + 1 == ib || ib + 1 == ia) continue;
      J->hins_o[h] = (uint32_t)R->ins.n;
      if (ia < ib) {
        for (size_t i = ia + 1; i < ib; i++)
          if (!u32_push(&R->ins, lp[i].v)) goto nomem;
      } else {
        for (size_t i = ia - 1; i > ib; i--)
          if (!u32_push(&R->ins, lp[i].v)) goto nomem;
      }
      J->hins_n[h] = (uint32_t)(R->ins.n - J->hins_o[h]);
    }
  }
  return;
nomem:
  R->fail = 1;
}

/* lines per run */
#define SPLIT_RUN 8192

/* Step 1's split pass over all lines into ins (hins_o absolute); 1 ok, 0 out of memory. */
static int split_lines(split_job *J, int threads, u32vec *ins) {
  threads = hoct_par_threads(threads);
  size_t nruns = (J->nl + SPLIT_RUN - 1) / SPLIT_RUN, nv = J->B->vt.count;
  int ok = 1;
  J->runs = calloc(nruns + 1, sizeof *J->runs);
  J->scr = calloc((size_t)threads, sizeof *J->scr);
  if (!J->runs || !J->scr) ok = 0;
  for (int w = 0; ok && w < threads; w++) {
    J->scr[w].vstamp = calloc(nv + 1, sizeof *J->scr[w].vstamp);
    J->scr[w].vpos = malloc((nv + 1) * sizeof *J->scr[w].vpos);
    if (!J->scr[w].vstamp || !J->scr[w].vpos) ok = 0;
  }
  if (ok) {
    for (size_t r = 0; r < nruns; r++) {
      J->runs[r].l0 = r * SPLIT_RUN;
      J->runs[r].l1 = (r + 1) * SPLIT_RUN < J->nl ? (r + 1) * SPLIT_RUN : J->nl;
    }
    hoct_par_run(threads, nruns, split_run_fn, J);
    for (size_t r = 0; r < nruns && ok; r++) {
      split_run *R = &J->runs[r];
      if (R->fail) {
        ok = 0;
        break;
      }
      uint32_t base = (uint32_t)ins->n;
      if (base)
        for (size_t l = R->l0; l < R->l1; l++)
          for (size_t q = J->lstart[l]; q < J->lstart[l + 1]; q++)
            if (J->hins_n[J->lorder[q]]) J->hins_o[J->lorder[q]] += base;
      ok = u32_append(ins, &R->ins);
    }
  }
  if (J->runs)
    for (size_t r = 0; r < nruns; r++) free(J->runs[r].ins.a);
  if (J->scr)
    for (int w = 0; w < threads; w++) {
      free(J->scr[w].lp);
      free(J->scr[w].lpt);
      free(J->scr[w].vstamp);
      free(J->scr[w].vpos);
    }
  free(J->runs);
  free(J->scr);
  return ok;
}

/* ---- step 5 in runs of regions ---------------------------------------------------------- */

/* Runs of regions clip into triangle vectors of their own, joined in run order (the order of
 * one pass); a run stops at its first failing region, and the first failing run in order
 * names the region one pass would have named. */
typedef struct ear_run {
  uint32_t r0, r1;
  u32vec tri, tpoly;
  int rc;           /* 1 ok, 0 out of memory, -1 no ear */
  size_t bad_n;
  uint32_t bad_p;
} ear_run;

typedef struct ear_job {
  const build *B;
  const uint32_t *lv;
  const size_t *loff;
  const uint32_t *lpoly;
  size_t maxn;
  ear_run *runs;
  struct ear_scratch {
    int *prev, *next;
    uint8_t *convex;
  } *scr;
} ear_job;

static void ear_run_fn(void *ctx, size_t task, int worker) {
  ear_job *J = ctx;
  ear_run *R = &J->runs[task];
  struct ear_scratch *S = &J->scr[worker];
  R->rc = 1;
  for (uint32_t r = R->r0; r < R->r1; r++) {
    size_t o = J->loff[r], n = J->loff[r + 1] - o;
    uint32_t p = J->lpoly[r];
    size_t before = R->tri.n;
    int rc = n < 3 ? -1 : ear_clip(J->B, J->lv + o, n, J->B->axis[p], J->B->psign[p], &R->tri,
                                   S->prev, S->next, S->convex);
    if (rc <= 0) {
      R->rc = rc;
      R->bad_n = n;
      R->bad_p = p;
      return;
    }
    for (size_t t = before / 3; t < R->tri.n / 3; t++)
      if (!u32_push(&R->tpoly, r)) {
        R->rc = 0;
        return;
      }
  }
}

#define EAR_RUN 4096

static int ear_all(ear_job *J, uint32_t nreg, int threads, u32vec *tri, u32vec *tpoly,
                   size_t *bad_n, uint32_t *bad_p) {
  size_t nruns = ((size_t)nreg + EAR_RUN - 1) / EAR_RUN;
  int rc = 1;
  J->runs = calloc(nruns + 1, sizeof *J->runs);
  J->scr = calloc((size_t)threads, sizeof *J->scr);
  if (!J->runs || !J->scr) rc = 0;
  for (int w = 0; rc && w < threads; w++) {
    J->scr[w].prev = malloc(J->maxn * sizeof(int));
    J->scr[w].next = malloc(J->maxn * sizeof(int));
    J->scr[w].convex = malloc(J->maxn);
    if (!J->scr[w].prev || !J->scr[w].next || !J->scr[w].convex) rc = 0;
  }
  if (rc) {
    for (size_t r = 0; r < nruns; r++) {
      J->runs[r].r0 = (uint32_t)(r * EAR_RUN);
      J->runs[r].r1 = (uint32_t)((r + 1) * EAR_RUN < nreg ? (r + 1) * EAR_RUN : nreg);
    }
    hoct_par_run(threads, nruns, ear_run_fn, J);
    for (size_t r = 0; r < nruns && rc == 1; r++) {
      ear_run *R = &J->runs[r];
      if (!u32_append(tri, &R->tri) || !u32_append(tpoly, &R->tpoly)) rc = 0;
      if (rc == 1 && R->rc != 1) {
        rc = R->rc;
        *bad_n = R->bad_n;
        *bad_p = R->bad_p;
      }
    }
  }
  if (J->runs)
    for (size_t r = 0; r < nruns; r++) free(J->runs[r].tri.a), free(J->runs[r].tpoly.a);
  if (J->scr)
    for (int w = 0; w < threads; w++) free(J->scr[w].prev), free(J->scr[w].next), free(J->scr[w].convex);
  free(J->runs);
  free(J->scr);
  return rc;
}

/* ---- keys and hashes ahead, on threads ---------------------------------------------------- */

/* Hash tables give ids in insertion order, so inserting stays on one thread; what can run
 * ahead is computing the keys and their hashes, written per item (no item is shared). */
typedef void (*range_fn)(void *ctx, size_t a, size_t b);
typedef struct range_job {
  range_fn fn;
  void *ctx;
  size_t a, b, chunk;
} range_job;

static void range_task(void *ctx, size_t task, int worker) {
  (void)worker;
  range_job *J = ctx;
  size_t a = J->a + task * J->chunk, b = a + J->chunk < J->b ? a + J->chunk : J->b;
  J->fn(J->ctx, a, b);
}

/* fn over [a, b) in chunks, on threads */
static void par_ranges(int threads, size_t a, size_t b, range_fn fn, void *ctx) {
  range_job J = {fn, ctx, a, b, 4096};
  hoct_par_run(threads, (b - a + J.chunk - 1) / J.chunk, range_task, &J);
}

/* Keys and hashes go through windows of WIN items into buffers used again and again: fresh
 * memory costs a page fault per 4 KiB (on the developers' VM about as much as the work), so
 * the working set stays small instead of one array over all items. */
#define WIN MH_VIEW_MAX

/* step 0: the hash of every input corner (polygons p in [a, b)) */
typedef struct vhash_job {
  const build *B;
  const hoct_xpolygon *win; /* the source's polygons from w0 on */
  size_t w0;
  const hoct_xpolygon *caps;
  size_t npolys, ncaps;
  const hoct_xpoint (*tris)[3];
  uint64_t *vh; /* indexed by corner - base */
  size_t base;
} vhash_job;

static void vhash_range(void *ctx, size_t a, size_t b) {
  vhash_job *J = ctx;
  for (size_t p = a; p < b; p++) {
    const hoct_xpoint *pts = p < J->npolys                ? J->win[p - J->w0].v
                             : p < J->npolys + J->ncaps ? J->caps[p - J->npolys].v
                                                         : J->tris[p - J->npolys - J->ncaps];
    for (size_t h = J->B->off[p]; h < J->B->off[p + 1]; h++) {
      const hoct_xpoint *X = &pts[h - J->B->off[p]];
      int64_t k[4] = {X->x[0], X->x[1], X->x[2], X->w};
      J->vh[h - J->base] = mh_hash(&J->B->vt, k);
    }
  }
}

/* step 1: the line key of every half-edge of polygons [a, b), its hash, and the polygons
 * that repeat a vertex (bad[p] = 1) */
typedef struct lkey_job {
  const build *B;
  const mh_table *lt;
  int64_t *keys; /* 7 per half-edge, indexed by half-edge - base */
  uint64_t *hash;
  uint8_t *bad;  /* by polygon - pbase */
  size_t base, pbase;
} lkey_job;

static void lkey_range(void *ctx, size_t a0, size_t b0) {
  lkey_job *J = ctx;
  const build *B = J->B;
  for (size_t p = a0; p < b0; p++) {
    size_t o = B->off[p], n = B->off[p + 1] - o;
    J->bad[p - J->pbase] = 0;
    for (size_t i = 0; i < n; i++) {
      const hoct_xpoint *a = VX(B, B->pv[o + i]), *b = VX(B, B->pv[o + (i + 1) % n]);
      int64_t *key = J->keys + 7 * (o + i - J->base), g = 0;
      for (int c = 0; c < 3; c++) {
        key[c] = b->x[c] * a->w - a->x[c] * b->w;
        g = hoct_gcd64_(g, key[c]);
      }
      if (g == 0) {
        J->bad[p - J->pbase] = 1;
        break;
      }
      if (g > 1)
        for (int c = 0; c < 3; c++) key[c] /= g;
      int c0 = key[0] ? 0 : key[1] ? 1 : 2;
      if (key[c0] < 0)
        for (int c = 0; c < 3; c++) key[c] = -key[c];
      key[3] = a->x[1] * key[2] - a->x[2] * key[1];
      key[4] = a->x[2] * key[0] - a->x[0] * key[2];
      key[5] = a->x[0] * key[1] - a->x[1] * key[0];
      key[6] = a->w;
      g = hoct_gcd64_(hoct_gcd64_(hoct_gcd64_(key[3], key[4]), key[5]), key[6]);
      if (g > 1)
        for (int c = 3; c < 7; c++) key[c] /= g;
      J->hash[o + i - J->base] = mh_hash(J->lt, key);
    }
  }
}

/* steps 2 and 6: the hash of the key (smaller, larger vertex id) of every half-edge h in
 * [a, b): of the polygon loops (B and hpoly given) or of the triangles v (3 per triangle) */
typedef struct ekey_job {
  const mh_table *et;
  const build *B;
  const uint32_t *hpoly;
  const uint32_t *v;
  uint64_t *hash; /* indexed by half-edge - base */
  size_t base;
} ekey_job;

static void ekey_range(void *ctx, size_t a0, size_t b0) {
  ekey_job *J = ctx;
  for (size_t h = a0; h < b0; h++) {
    uint32_t a, b;
    if (J->B) {
      const build *B = J->B;
      size_t p = J->hpoly[h];
      a = B->pv[h];
      b = B->pv[h + 1 == B->off[p + 1] ? B->off[p] : h + 1];
    } else {
      a = J->v[h];
      b = J->v[h - h % 3 + (h % 3 + 1) % 3];
    }
    int64_t key[2] = {a < b ? a : b, a < b ? b : a};
    J->hash[h - J->base] = mh_hash(J->et, key);
  }
}

static void free_build(build *B) {
  mh_free(&B->vt);
  free(B->off);
  free(B->pv);
  free(B->plane);
  free(B->isfree);
  free(B->axis);
  free(B->psign);
}

/* angle of the facet of half-edge (tri t, corner i) around its edge; used to pair
 * non-manifold edges */
typedef struct fan_item {
  double theta;
  uint32_t h;  /* half-edge = 3 t + i */
  int fwd;     /* runs from the smaller to the larger vertex id */
} fan_item;

static int fan_cmp(const void *a, const void *b) {
  double x = ((const fan_item *)a)->theta, y = ((const fan_item *)b)->theta;
  return x < y ? -1 : x > y;
}

/* The array source of hoct_mesh_build: views straight into the caller's array. */
static hoct_status array_view(void *ctx, size_t a, size_t b, int threads,
                              const hoct_xpolygon **out, hoct_error *err) {
  (void)b, (void)threads, (void)err;
  *out = (const hoct_xpolygon *)ctx + a;
  return HOCT_OK;
}

hoct_status hoct_mesh_build(const hoct_xpolygon *polys, size_t npolys,
                            const hoct_xpoint (*tris)[3], size_t ntris,
                            const hoct_mesh_opts *opts_in, hoct_mesh **out, hoct_error *err) {
  *out = NULL;
  uint8_t *nv = malloc(npolys + 1);
  if (!nv) return NOMEM(err);
  size_t nverts = 0;
  for (size_t p = 0; p < npolys; p++) {
    if (polys[p].n < 3 || polys[p].n > HOCT_XPOLYGON_MAX) {
      free(nv);
      return hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu has %d vertices", p, polys[p].n);
    }
    nv[p] = (uint8_t)polys[p].n;
    nverts += (size_t)polys[p].n;
  }
  mh_source src = {npolys, nverts, nv, array_view, (void *)polys};
  hoct_status st = hoct_mesh_build_source(&src, tris, ntris, opts_in, out, err);
  free(nv);
  return st;
}

hoct_status hoct_mesh_build_source(const mh_source *in, const hoct_xpoint (*tris)[3],
                                   size_t ntris, const hoct_mesh_opts *opts_in, hoct_mesh **out,
                                   hoct_error *err) {
  *out = NULL;
  const size_t npolys = in->npolys;
  hoct_mesh_opts opts;
  if (opts_in) opts = *opts_in;
  else hoct_mesh_opts_init(&opts);
  if ((opts.caps || opts.normals || opts.relocate) && !opts.vol)
    return hoct_fail(err, HOCT_ERR_ARG, "mesh: caps, normals and relocation need the volume");
  int maxv = opts.max_polygon_vertices > 0 ? opts.max_polygon_vertices : 1024;
  int threads = hoct_par_threads(opts.threads);
  if (maxv < 3) maxv = 3;

  build Bs, *B = &Bs;
  memset(B, 0, sizeof *B);
  B->err = err;
  hoct_status st = HOCT_OK;
  xpvec caps = {0};
  hoct_mesh *m = NULL;
  /* everything allocated below is freed at done */
  uint32_t *eline = NULL, *lstart = NULL, *lorder = NULL;
  u32vec ins = {0}, ntri = {0}, lv = {0}, tpoly = {0};
  size_t *noff = NULL, *loff = NULL;
  uint32_t *npv = NULL, *hpoly = NULL, *eid = NULL, *twin = NULL, *region = NULL,
           *queue = NULL, *bcount = NULL, *bstamp = NULL, *rorder = NULL, *rstart = NULL,
           *nextb = NULL, *lpoly = NULL, *uf = NULL, *newid = NULL, *src = NULL,
           *vstamp = NULL, *vmap = NULL, *hstart = NULL, *horder = NULL;
  uint8_t *corner = NULL, *shared = NULL;
  int32_t *ecnt = NULL;
  uint64_t *vh = NULL, *eh = NULL;
  mh_table lt = {0}, et = {0};
  fan_item *fan = NULL;

  if (opts.caps && !make_caps(opts.vol, opts.iso, &caps)) {
    st = NOMEM(err);
    goto done;
  }
  size_t np = npolys + caps.n + ntris;
  B->np = np;
  size_t nin = in->nverts;
  for (size_t p = 0; p < caps.n; p++) nin += (size_t)caps.a[p].n;
  nin += 3 * ntris;
  B->off = malloc((np + 1) * sizeof *B->off);
  B->pv = malloc((nin + 1) * sizeof *B->pv);
  B->plane = calloc(np + 1, sizeof *B->plane);
  B->isfree = calloc(np + 1, 1);
  B->axis = calloc(np + 1, 1);
  B->psign = calloc(np + 1, 1);
  if (!B->off || !B->pv || !B->plane || !B->isfree || !B->axis || !B->psign ||
      !mh_init(&B->vt, 4, nin / 4 + 16)) {
    st = NOMEM(err);
    goto done;
  }
  /* ---- 0. vertices and input polygons ---- */
  size_t pos = 0;
  for (size_t p = 0; p < np; p++) {
    B->off[p] = pos;
    pos += p < npolys ? (size_t)in->nv[p] : p < npolys + caps.n ? (size_t)caps.a[p - npolys].n : 3;
  }
  B->off[np] = pos;
  size_t wmax = 1; /* corners in the largest window of WIN polygons */
  for (size_t p0 = 0; p0 < np; p0 += WIN) {
    size_t p1 = p0 + WIN < np ? p0 + WIN : np;
    if (B->off[p1] - B->off[p0] > wmax) wmax = B->off[p1] - B->off[p0];
  }
  vh = malloc(7 * wmax * sizeof *vh); /* step 0 uses wmax of them, step 1 all 7 wmax */
  if (!vh) {
    st = NOMEM(err);
    goto done;
  }
  pos = 0;
  const hoct_xpolygon *win = NULL; /* the source's polygons from w0 on */
  size_t w0 = 0;
  for (size_t p = 0; p < np; p++) {
    if (p % WIN == 0) {
      size_t p1 = p + WIN < np ? p + WIN : np;
      if (p < npolys) {
        w0 = p;
        st = in->view(in->ctx, p, p1 < npolys ? p1 : npolys, threads, &win, err);
        if (st != HOCT_OK) goto done;
      }
      vhash_job J = {B, win, w0, caps.a, npolys, caps.n, tris, vh, B->off[p]};
      par_ranges(threads, p, p1, vhash_range, &J);
    }
    const hoct_xpoint *pts;
    int n;
    if (p < npolys + caps.n) {
      const hoct_xpolygon *P = p < npolys ? &win[p - w0] : &caps.a[p - npolys];
      if (P->plane.dir >= HOCT_DIR_COUNT || (P->plane.sign != 1 && P->plane.sign != -1)) {
        st = hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu has a bad plane", p);
        goto done;
      }
      B->plane[p] = P->plane;
      int u[3];
      hoct_dir_vector(P->plane.dir, u);
      int k = u[0] ? 0 : u[1] ? 1 : 2;
      B->axis[p] = (uint8_t)k;
      B->psign[p] = (int8_t)(u[k] * P->plane.sign > 0 ? 1 : -1);
      pts = P->v;
      n = P->n;
      for (int i = 0; i < n; i++) {
        mh_i128 dot = 0;
        for (int c = 0; c < 3; c++) dot += (mh_i128)u[c] * pts[i].x[c];
        if (pts[i].w <= 0 || dot != (mh_i128)P->plane.d * pts[i].w) {
          st = hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu: vertex %d is not on its plane",
                         p, i);
          goto done;
        }
      }
    } else {
      size_t t = p - npolys - caps.n;
      pts = tris[t];
      n = 3;
      B->isfree[p] = 1;
      for (int i = 0; i < 3; i++)
        if (pts[i].w <= 0) {
          st = hoct_fail(err, HOCT_ERR_ARG, "mesh: free triangle %zu: w <= 0", t);
          goto done;
        }
      mh_i128 nn[3];
      mh_cross(&pts[0], &pts[1], &pts[2], nn);
      int k = 0;
      double best = -1;
      for (int c = 0; c < 3; c++) {
        double a = fabs((double)nn[c]);
        if (nn[c] != 0 && a > best) best = a, k = c;
      }
      if (best < 0) {
        st = hoct_fail(err, HOCT_ERR_ARG, "mesh: free triangle %zu is degenerate", t);
        goto done;
      }
      B->axis[p] = (uint8_t)k;
      B->psign[p] = (int8_t)(nn[k] > 0 ? 1 : -1);
      B->plane[p].dir = 255;
    }
    for (int i = 0; i < n; i++) {
      int64_t id = add_vertex(B, &pts[i], vh[pos - B->off[p - p % WIN]]);
      if (id < 0) {
        st = NOMEM(err);
        goto done;
      }
      B->pv[pos++] = (uint32_t)id;
    }
  }
  B->off[np] = pos;
  size_t nh = pos; /* half-edges of the input */

  /* ---- 1. split every edge at the surface's vertices lying on it, line by line ---- */
  eline = malloc((nh + 1) * sizeof *eline);
  if (!eline || !mh_init(&lt, 7, nh / 2 + 16)) {
    st = NOMEM(err);
    goto done;
  }
  {
    /* the window's keys in vh (7 words per half-edge), their hashes and flags beside */
    int64_t *keys = (int64_t *)vh;
    uint64_t *hash = malloc(wmax * sizeof *hash);
    uint8_t *bad = malloc(WIN);
    if (!hash || !bad) {
      free(hash), free(bad);
      st = NOMEM(err);
      goto done;
    }
    for (size_t p0 = 0; p0 < np && st == HOCT_OK; p0 += WIN) {
      size_t p1 = p0 + WIN < np ? p0 + WIN : np, h0 = B->off[p0];
      lkey_job J = {B, &lt, keys, hash, bad, h0, p0};
      par_ranges(threads, p0, p1, lkey_range, &J);
      for (size_t p = p0; p < p1 && st == HOCT_OK; p++) {
        if (bad[p - p0]) {
          st = hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu repeats a vertex", p);
          break;
        }
        for (size_t h = B->off[p]; h < B->off[p + 1]; h++) {
          int added;
          int64_t id = mh_insert_h(&lt, keys + 7 * (h - h0), hash[h - h0], &added);
          if (id < 0) {
            st = NOMEM(err);
            break;
          }
          eline[h] = (uint32_t)id;
        }
      }
    }
    free(hash), free(bad);
    if (st != HOCT_OK) goto done;
  }
  size_t nl = lt.count;
  lstart = calloc(nl + 2, sizeof *lstart);
  lorder = malloc((nh + 1) * sizeof *lorder);
  if (!lstart || !lorder) {
    st = NOMEM(err);
    goto done;
  }
  if (!bucket_by_key(eline, nh, nl, lstart, lorder)) {
    st = NOMEM(err);
    goto done;
  }
  /* per half-edge: the inserted vertices, in order from its start to its end */
  uint32_t *hins_n = calloc(nh + 1, sizeof *hins_n);
  uint32_t *hins_o = calloc(nh + 1, sizeof *hins_o);
  uint32_t *hpos = malloc((nh + 1) * sizeof *hpos);
  if (!hins_n || !hins_o || !hpos) {
    free(hins_n), free(hins_o), free(hpos);
    st = NOMEM(err);
    goto done;
  }
  /* half-edge h's polygon, to find its end vertex */
  for (size_t p = 0; p < np; p++)
    for (size_t h = B->off[p]; h < B->off[p + 1]; h++) hpos[h] = (uint32_t)p;
  {
    split_job J;
    memset(&J, 0, sizeof J);
    J.B = B;
    J.lkeys = lt.keys;
    J.lstart = lstart;
    J.lorder = lorder;
    J.hpos = hpos;
    J.hins_n = hins_n;
    J.hins_o = hins_o;
    J.nl = nl;
    int ok = split_lines(&J, threads, &ins);
    if (!ok) {
      free(hins_n), free(hins_o), free(hpos);
      st = NOMEM(err);
      goto done;
    }
  }
  free(hpos);
  size_t nh2 = nh + ins.n;
  noff = malloc((np + 1) * sizeof *noff);
  npv = malloc((nh2 + 1) * sizeof *npv);
  if (!noff || !npv) {
    free(hins_n), free(hins_o);
    st = NOMEM(err);
    goto done;
  }
  pos = 0;
  for (size_t p = 0; p < np; p++) {
    noff[p] = pos;
    for (size_t h = B->off[p]; h < B->off[p + 1]; h++) {
      npv[pos++] = B->pv[h];
      for (uint32_t i = 0; i < hins_n[h]; i++) npv[pos++] = ins.a[hins_o[h] + i];
    }
  }
  noff[np] = pos;
  free(hins_n), free(hins_o);
  size_t split_vertices = ins.n;
  free(B->off);
  free(B->pv);
  B->off = noff;
  B->pv = npv;
  noff = NULL;
  npv = NULL;
  nh = pos;
  mh_free(&lt);
  free(eline), eline = NULL;
  free(lstart), lstart = NULL;
  free(lorder), lorder = NULL;

  /* ---- 2. half-edges and their twins ---- */
  size_t nv = B->vt.count;
  hpoly = malloc((nh + 1) * sizeof *hpoly);
  eid = malloc((nh + 1) * sizeof *eid);
  twin = malloc((nh + 1) * sizeof *twin);
  if (!hpoly || !eid || !twin || !mh_init(&et, 2, nh / 2 + 16)) {
    st = NOMEM(err);
    goto done;
  }
#define HNEXT(h) ((h) + 1 == B->off[hpoly[h] + 1] ? B->off[hpoly[h]] : (h) + 1)
#define HPREV(h) ((h) == B->off[hpoly[h]] ? B->off[hpoly[h] + 1] - 1 : (h) - 1)
  for (size_t p = 0; p < np; p++)
    for (size_t h = B->off[p]; h < B->off[p + 1]; h++) hpoly[h] = (uint32_t)p;
  /* ecnt per edge: [fwd count, bwd count, a fwd half-edge, a bwd half-edge] */
  size_t ecap = nh / 2 + 16;
  ecnt = malloc(ecap * 4 * sizeof *ecnt);
  if (!ecnt) {
    st = NOMEM(err);
    goto done;
  }
  eh = malloc(WIN * sizeof *eh);
  if (!eh) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t h = 0; h < nh; h++) {
    if (h % WIN == 0) {
      ekey_job J = {&et, B, hpoly, NULL, eh, h};
      par_ranges(threads, h, h + WIN < nh ? h + WIN : nh, ekey_range, &J);
    }
    uint32_t a = B->pv[h], b = B->pv[HNEXT(h)];
    int64_t key[2] = {a < b ? a : b, a < b ? b : a};
    int added;
    int64_t id = mh_insert_h(&et, key, eh[h % WIN], &added);
    if (id < 0) {
      st = NOMEM(err);
      goto done;
    }
    if ((size_t)id >= ecap) {
      ecap *= 2;
      int32_t *ne = realloc(ecnt, ecap * 4 * sizeof *ne);
      if (!ne) {
        st = NOMEM(err);
        goto done;
      }
      ecnt = ne;
    }
    if (added) ecnt[4 * id] = ecnt[4 * id + 1] = 0;
    int f = a < b ? 0 : 1;
    ecnt[4 * id + f]++;
    ecnt[4 * id + 2 + f] = (int32_t)h;
    eid[h] = (uint32_t)id;
  }
  size_t nonmanifold = 0;
  for (size_t e = 0; e < et.count; e++)
    if (ecnt[4 * e] + ecnt[4 * e + 1] > 2) nonmanifold++;
  for (size_t h = 0; h < nh; h++) {
    int32_t *c = ecnt + 4 * (size_t)eid[h];
    twin[h] = UINT32_MAX;
    if (c[0] == 1 && c[1] == 1) {
      uint32_t a = B->pv[h], b = B->pv[HNEXT(h)];
      uint32_t t = (uint32_t)c[2 + (a < b ? 1 : 0)];
      size_t p = hpoly[h], q = hpoly[t];
      if (opts.merge && !B->isfree[p] && !B->isfree[q] &&
          hoct_plane_cmp(&B->plane[p], &B->plane[q]) == 0)
        twin[h] = t;
    }
  }
  mh_free(&et);
  free(ecnt), ecnt = NULL;

  /* ---- 3. regions: grow disks ---- */
  region = malloc((np + 1) * sizeof *region);
  queue = malloc((nh + 1) * sizeof *queue);
  bcount = calloc(nv + 1, sizeof *bcount);
  bstamp = malloc((nv + 1) * sizeof *bstamp);
  if (!region || !queue || !bcount || !bstamp) {
    st = NOMEM(err);
    goto done;
  }
  size_t maxpn = 0;
  for (size_t p = 0; p < np; p++)
    if (B->off[p + 1] - B->off[p] > maxpn) maxpn = B->off[p + 1] - B->off[p];
  shared = malloc(maxpn + 1);
  if (!shared) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t p = 0; p < np; p++) region[p] = UINT32_MAX;
  for (size_t v = 0; v < nv; v++) bstamp[v] = UINT32_MAX;
#define BC(v) (bstamp[v] == r ? bcount[v] : 0u)
#define BUMP(v, d)                                                  \
  do {                                                              \
    if (bstamp[v] != r) bstamp[v] = r, bcount[v] = 0;               \
    bcount[v] += (uint32_t)(d);                                     \
  } while (0)
  uint32_t nreg = 0;
  for (size_t seed = 0; seed < np; seed++) {
    if (region[seed] != UINT32_MAX) continue;
    uint32_t r = nreg++;
    region[seed] = r;
    size_t qh = 0, qt = 0;
    size_t bsize = B->off[seed + 1] - B->off[seed];
    for (size_t h = B->off[seed]; h < B->off[seed + 1]; h++) {
      BUMP(B->pv[h], 1);
      if (twin[h] != UINT32_MAX && region[hpoly[twin[h]]] == UINT32_MAX) queue[qt++] = hpoly[twin[h]];
    }
    while (qh < qt) {
      uint32_t q = queue[qh++];
      if (region[q] != UINT32_MAX) continue;
      size_t o = B->off[q], n = B->off[q + 1] - o, ns = 0;
      for (size_t i = 0; i < n; i++) {
        uint32_t t = twin[o + i];
        shared[i] = t != UINT32_MAX && region[hpoly[t]] == r;
        ns += shared[i];
      }
      if (ns == 0 || ns == n) continue;
      size_t runs = 0, s0 = 0;
      for (size_t i = 0; i < n; i++)
        if (shared[i] && !shared[(i + n - 1) % n]) runs++, s0 = i;
      if (runs != 1) continue;
      if (bsize - ns + (n - ns) > (size_t)maxv || bsize - ns + (n - ns) < 3) continue;
      /* vertices after the run's end vertex, up to the vertex before its start */
      size_t e0 = (s0 + ns - 1) % n; /* last shared edge */
      int ok = 1;
      for (size_t i = (e0 + 2) % n; i != s0; i = (i + 1) % n)
        if (BC(B->pv[o + i])) {
          ok = 0;
          break;
        }
      if (!ok) continue;
      region[q] = r;
      bsize = bsize - ns + (n - ns);
      for (size_t i = 0; i < n; i++) {
        if (shared[i]) {
          BUMP(B->pv[o + (i + 1) % n], -1);
        } else {
          BUMP(B->pv[o + i], 1);
          uint32_t t = twin[o + i];
          if (t != UINT32_MAX && region[hpoly[t]] == UINT32_MAX) queue[qt++] = hpoly[t];
        }
      }
    }
  }
#undef BC
#undef BUMP
  free(queue), queue = NULL;
  free(bcount), bcount = NULL;

  /* ---- 4. region boundaries: one simple loop each ---- */
  rstart = calloc((size_t)nreg + 2, sizeof *rstart);
  rorder = malloc((np + 1) * sizeof *rorder);
  nextb = malloc((nv + 1) * sizeof *nextb);
  loff = malloc(((size_t)nreg + 1) * sizeof *loff);
  lpoly = malloc(((size_t)nreg + 1) * sizeof *lpoly);
  corner = calloc(nv + 1, 1);
  if (!rstart || !rorder || !nextb || !loff || !lpoly || !corner) {
    st = NOMEM(err);
    goto done;
  }
  if (!bucket_by_key(region, np, (size_t)nreg, rstart, rorder)) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t v = 0; v < nv; v++) bstamp[v] = UINT32_MAX;
  for (uint32_t r = 0; r < nreg; r++) {
    loff[r] = lv.n;
    size_t nb = 0;
    uint32_t first = UINT32_MAX;
    for (size_t q = rstart[r]; q < rstart[r + 1]; q++) {
      uint32_t p = rorder[q];
      lpoly[r] = p;
      for (size_t h = B->off[p]; h < B->off[p + 1]; h++) {
        if (twin[h] != UINT32_MAX && region[hpoly[twin[h]]] == r) continue;
        uint32_t v = B->pv[h];
        if (bstamp[v] == r) {
          st = hoct_fail(err, HOCT_ERR_ARG, "mesh: merged region of polygon %u is not simple",
                         p);
          goto done;
        }
        bstamp[v] = r;
        nextb[v] = (uint32_t)h;
        if (first == UINT32_MAX) first = (uint32_t)h;
        nb++;
      }
    }
    uint32_t h = first;
    size_t cnt = 0;
    do {
      if (!u32_push(&lv, B->pv[h])) {
        st = NOMEM(err);
        goto done;
      }
      cnt++;
      uint32_t v = B->pv[HNEXT(h)];
      if (bstamp[v] != r || cnt > nb) break;
      h = nextb[v];
    } while (h != first);
    if (cnt != nb || h != first) {
      st = hoct_fail(err, HOCT_ERR_ARG, "mesh: boundary of polygon %u's region is not one loop",
                     lpoly[r]);
      goto done;
    }
  }
  loff[nreg] = lv.n;
#undef HNEXT
#undef HPREV
  /* corners: vertices that are not collinear with their neighbours in some loop */
  for (uint32_t r = 0; r < nreg; r++) {
    size_t o = loff[r], n = loff[r + 1] - o;
    for (size_t i = 0; i < n; i++) {
      uint32_t a = lv.a[o + (i + n - 1) % n], b = lv.a[o + i], c = lv.a[o + (i + 1) % n];
      if (!corner[b] && !mh_collinear(VX(B, a), VX(B, b), VX(B, c))) corner[b] = 1;
    }
  }
  size_t dropped = 0;
  {
    size_t w = 0;
    for (uint32_t r = 0; r < nreg; r++) {
      size_t o = loff[r], n = loff[r + 1] - o;
      loff[r] = w;
      for (size_t i = 0; i < n; i++) {
        if (corner[lv.a[o + i]]) lv.a[w++] = lv.a[o + i];
        else dropped++;
      }
    }
    loff[nreg] = w;
    lv.n = w;
  }

  /* ---- 5. ear clipping ---- */
  size_t maxn = 3;
  for (uint32_t r = 0; r < nreg; r++)
    if (loff[r + 1] - loff[r] > maxn) maxn = loff[r + 1] - loff[r];
  {
    ear_job J = {B, lv.a, loff, lpoly, maxn, NULL, NULL};
    size_t bad_n = 0;
    uint32_t bad_p = 0;
    int rc = ear_all(&J, nreg, threads, &ntri, &tpoly, &bad_n, &bad_p);
    if (rc == 0) {
      st = NOMEM(err);
      goto done;
    }
    if (rc < 0) {
      st = hoct_fail(err, HOCT_ERR_ARG,
                     "mesh: no ear in the %zu-vertex polygon of input polygon %u "
                     "(not a simple planar loop)", bad_n, bad_p);
      goto done;
    }
  }
  size_t nt = ntri.n / 3;

  /* ---- 6. pair the half-edges of the triangles; split non-manifold fans ---- */
  size_t nth = 3 * nt;
  free(eid);
  eid = malloc((nth + 1) * sizeof *eid);
  if (!eid || !mh_init(&et, 2, nth / 2 + 16)) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t h = 0; h < nth; h++) {
    if (h % WIN == 0) {
      ekey_job J = {&et, NULL, NULL, ntri.a, eh, h};
      par_ranges(threads, h, h + WIN < nth ? h + WIN : nth, ekey_range, &J);
    }
    uint32_t a = ntri.a[h], b = ntri.a[h - h % 3 + (h % 3 + 1) % 3];
    int64_t key[2] = {a < b ? a : b, a < b ? b : a};
    int added;
    int64_t id = mh_insert_h(&et, key, eh[h % WIN], &added);
    if (id < 0) {
      st = NOMEM(err);
      goto done;
    }
    eid[h] = (uint32_t)id;
  }
  size_t ne = et.count;
  hstart = calloc(ne + 2, sizeof *hstart);
  horder = malloc((nth + 1) * sizeof *horder);
  uf = malloc((nth + 1) * sizeof *uf);
  if (!hstart || !horder || !uf) {
    st = NOMEM(err);
    goto done;
  }
  if (!bucket_by_key(eid, nth, ne, hstart, horder)) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t c = 0; c < nth; c++) uf[c] = (uint32_t)c;
  size_t fancap = 0;
#define HEND(h) ((h) - (h) % 3 + ((h) % 3 + 1) % 3)
  for (size_t e = 0; e < ne; e++) {
    size_t s = hstart[e], cnt = hstart[e + 1] - s;
    if (cnt < 2) continue;
    if (cnt == 2) {
      uint32_t h1 = horder[s], h2 = horder[s + 1];
      if (ntri.a[h1] != ntri.a[HEND(h2)]) continue; /* same direction: leave unpaired */
      mh_union(uf, h1, HEND(h2));
      mh_union(uf, HEND(h1), h2);
      continue;
    }
    /* non-manifold: sort the facets around the edge, pair across the inside wedges */
    if (cnt > fancap) {
      fancap = 2 * cnt;
      free(fan);
      fan = malloc(fancap * sizeof *fan);
      if (!fan) {
        st = NOMEM(err);
        goto done;
      }
    }
    uint32_t va = (uint32_t)et.keys[2 * e], vb = (uint32_t)et.keys[2 * e + 1];
    double A[3], Bv[3], E[3], a1[3], b1[3];
    mh_index(VX(B, va), A);
    mh_index(VX(B, vb), Bv);
    for (int k = 0; k < 3; k++) E[k] = Bv[k] - A[k];
    double el = sqrt(E[0] * E[0] + E[1] * E[1] + E[2] * E[2]);
    for (int k = 0; k < 3; k++) E[k] /= el;
    int mk = fabs(E[0]) < fabs(E[1]) ? (fabs(E[0]) < fabs(E[2]) ? 0 : 2)
                                      : (fabs(E[1]) < fabs(E[2]) ? 1 : 2);
    double t[3] = {0, 0, 0};
    t[mk] = 1;
    double dt = t[0] * E[0] + t[1] * E[1] + t[2] * E[2];
    for (int k = 0; k < 3; k++) a1[k] = t[k] - dt * E[k];
    double al = sqrt(a1[0] * a1[0] + a1[1] * a1[1] + a1[2] * a1[2]);
    for (int k = 0; k < 3; k++) a1[k] /= al;
    b1[0] = E[1] * a1[2] - E[2] * a1[1];
    b1[1] = E[2] * a1[0] - E[0] * a1[2];
    b1[2] = E[0] * a1[1] - E[1] * a1[0];
    size_t nf = 0, nfw = 0;
    for (size_t q = s; q < s + cnt; q++) {
      uint32_t h = horder[q];
      uint32_t third = ntri.a[h - h % 3 + (h % 3 + 2) % 3];
      double C[3], d[3];
      mh_index(VX(B, third), C);
      for (int k = 0; k < 3; k++) d[k] = C[k] - A[k];
      fan[nf].theta = atan2(d[0] * b1[0] + d[1] * b1[1] + d[2] * b1[2],
                            d[0] * a1[0] + d[1] * a1[1] + d[2] * a1[2]);
      fan[nf].h = h;
      fan[nf].fwd = ntri.a[h] == va;
      nfw += (size_t)fan[nf].fwd;
      nf++;
    }
    if (2 * nfw != nf) continue;
    qsort(fan, nf, sizeof *fan, fan_cmp);
    int alt = 1;
    for (size_t i = 0; i < nf; i++)
      if (fan[i].fwd == fan[(i + 1) % nf].fwd) alt = 0;
    if (!alt) continue;
    for (size_t i = 0; i < nf; i++) {
      if (!fan[i].fwd) continue;
      /* a forward facet and the next (backward) one bound an outside wedge: for T|T lines
         these are the two facets of one cell, and pairing them lets the fans separate */
      uint32_t hf = fan[i].h, hb = fan[(i + 1) % nf].h;
      mh_union(uf, hb, HEND(hf));
      mh_union(uf, HEND(hb), hf);
    }
  }
#undef HEND
  mh_free(&et);
  /* one output vertex per (vertex, umbrella) */
  newid = malloc((nth + 1) * sizeof *newid);
  src = malloc((nth + 1) * sizeof *src);
  if (!newid || !src) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t c = 0; c < nth; c++) newid[c] = UINT32_MAX;
  size_t nov = 0;
  for (size_t c = 0; c < nth; c++) {
    uint32_t rt = mh_root(uf, (uint32_t)c);
    if (newid[rt] == UINT32_MAX) {
      newid[rt] = (uint32_t)nov;
      src[nov++] = ntri.a[rt];
    }
  }
  size_t distinct = 0;
  {
    uint8_t *seen = calloc(nv + 1, 1);
    if (!seen) {
      st = NOMEM(err);
      goto done;
    }
    for (size_t i = 0; i < nov; i++)
      if (!seen[src[i]]) seen[src[i]] = 1, distinct++;
    free(seen);
  }

  /* ---- 7. the mesh ---- */
  m = calloc(1, sizeof *m);
  if (!m) {
    st = NOMEM(err);
    goto done;
  }
  m->nverts = nov;
  m->ntris = nt;
  m->npolys = nreg;
  m->verts = malloc((nov + 1) * sizeof *m->verts);
  m->tris = malloc((nt + 1) * sizeof *m->tris);
  m->tri_poly = malloc((nt + 1) * sizeof *m->tri_poly);
  m->poly_off = malloc(((size_t)nreg + 1) * sizeof *m->poly_off);
  m->poly_verts = malloc((lv.n + 1) * sizeof *m->poly_verts);
  m->poly_plane = malloc(((size_t)nreg + 1) * sizeof *m->poly_plane);
  m->poly_free = malloc((size_t)nreg + 1);
  vstamp = malloc((nv + 1) * sizeof *vstamp);
  vmap = malloc((nv + 1) * sizeof *vmap);
  if (!m->verts || !m->tris || !m->tri_poly || !m->poly_off || !m->poly_verts ||
      !m->poly_plane || !m->poly_free || !vstamp || !vmap) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t i = 0; i < nov; i++) {
    const hoct_xpoint *X = VX(B, src[i]);
    m->verts[i] = *X;
  }
  for (size_t t = 0; t < nt; t++) {
    for (int k = 0; k < 3; k++) m->tris[t][k] = newid[mh_root(uf, (uint32_t)(3 * t + (size_t)k))];
    m->tri_poly[t] = tpoly.a[t];
  }
  for (size_t v = 0; v < nv; v++) vstamp[v] = UINT32_MAX;
  {
    size_t t = 0;
    for (uint32_t r = 0; r < nreg; r++) {
      size_t t0 = t;
      while (t < nt && tpoly.a[t] == r) t++;
      for (size_t q = t0; q < t; q++)
        for (int k = 0; k < 3; k++) {
          uint32_t v = ntri.a[3 * q + (size_t)k];
          vstamp[v] = r;
          vmap[v] = m->tris[q][k];
        }
      m->poly_off[r] = loff[r];
      for (size_t i = loff[r]; i < loff[r + 1]; i++)
        m->poly_verts[i] = vstamp[lv.a[i]] == r ? vmap[lv.a[i]] : 0;
      m->poly_plane[r] = B->plane[lpoly[r]];
      m->poly_free[r] = B->isfree[lpoly[r]];
    }
    m->poly_off[nreg] = loff[nreg];
  }
  /* geometry */
  if (opts.vol) {
    const hoct_volume *vol = opts.vol;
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
  m->info.in_polygons = npolys;
  m->info.in_triangles = ntris;
  m->info.cap_polygons = caps.n;
  m->info.split_vertices = split_vertices;
  m->info.dropped_vertices = dropped;
  m->info.nonmanifold_edges = nonmanifold;
  m->info.duplicated_vertices = nov - distinct;
  if (opts.relocate) {
    st = relocate(m, opts.vol, opts.iso, err);
    if (st != HOCT_OK) goto done;
  }
  if (opts.normals) {
    st = hoct_mesh_gradient_normals(m, opts.vol, err);
    if (st != HOCT_OK) goto done;
  }

done:
  free(caps.a);
  free_build(B);
  mh_free(&lt);
  mh_free(&et);
  free(eline), free(lstart), free(lorder);
  free(ins.a), free(ntri.a), free(lv.a), free(tpoly.a);
  free(noff), free(loff), free(npv), free(hpoly), free(eid), free(twin), free(region);
  free(queue), free(bcount), free(bstamp), free(rorder), free(rstart), free(nextb), free(lpoly);
  free(uf), free(newid), free(src), free(vstamp), free(vmap), free(hstart), free(horder);
  free(corner), free(shared), free(ecnt), free(fan);
  free(vh), free(eh);
  if (st != HOCT_OK) {
    hoct_mesh_free(m);
    return st;
  }
  *out = m;
  return HOCT_OK;
}
