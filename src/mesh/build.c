/* hoct_mesh_build: exact polygons in, an indexed, T-junction-free, merged and triangulated
 * mesh out. Steps (include/hoct/mesh.h, docs/mesh.md): caps, edge splitting per line,
 * disk-preserving coplanar region growth, collinear vertex dropping, exact ear clipping,
 * geometric pairing of non-manifold edges and vertex duplication per fan. Every pass is
 * linear (hash tables keyed by exact integers) apart from sorts along lines and ear clipping
 * inside one polygon. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "mesh/mesh_internal.h"
#include "util/array.h"
#include "util/par.h"
#include "util/sort.h"

#define NOMEM(err) hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory")

void hoct_mesh_opts_init(hoct_mesh_opts *opts) {
  memset(opts, 0, sizeof *opts);
  opts->merge = 1;
}

/* DiscMC's accuracy step (Montani et al., CAGD 2000): a vertex at the midpoint of a cell edge
 * (doubled coordinates with exactly one odd component) moves to where the trilinear
 * field crosses iso on that edge; other vertices (crease and box points) stay. */
static hoct_status relocate(hoct_mesh *m, const hoct_volume *vol, double iso, hoct_error *err) {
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

typedef struct xpvec {
  hoct_xpolygon *a;
  size_t n, cap;
} xpvec;

static int xp_push(xpvec *v, const hoct_xpolygon *p) {
  hoct_xpolygon *a = util_grow(v->a, &v->cap, v->n + 1, sizeof *a, 256);
  if (!a) return 0;
  v->a = a;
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
  mesh_i128 num; /* x . dir */
  int64_t w;
} line_pt;

static int lp_cmp(const line_pt *a, const line_pt *b) {
  if (a->w == b->w) return a->num < b->num ? -1 : a->num > b->num; /* most points: w = 1 */
  mesh_i128 l = a->num * b->w, r = b->num * a->w;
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

/* Vertices with integer coordinates (w = 1) in [0, 2^21), every sample point and edge
 * midpoint of a volume up to a million samples a side, are keyed by one packed word in a
 * table of their own; the others by their four words in an mesh_table. The key sets are
 * disjoint and the ids shared, in order of first appearance, as with one table. */
#define VK_BITS MESH_VK_BITS
#define VK_EMPTY MESH_VK_NONE
#define VK_MUL 0x9e3779b97f4a7c15ULL

typedef struct build {
  hoct_error *err;
  /* vertices: X[id], exact */
  hoct_xpoint *X;
  size_t nv, xcap;
  uint64_t *vkey; /* packed keys, VK_EMPTY in free slots */
  uint32_t *vid;
  size_t vmask, nfast;
  int vshift;
  mesh_table slow;
  uint32_t *slow_id;
  size_t slow_cap;
  uint8_t *vsmall; /* 1: a packed-key vertex, so 64-bit arithmetic on it is exact */
  /* polygons */
  size_t np, pcap;
  uint32_t *off;   /* np + 1 */
  uint32_t *pv;    /* vertex ids */
  size_t pvcap;
  hoct_plane *plane;
  uint8_t *isfree;
  uint8_t *axis;   /* projection: dropped axis */
  int8_t *psign;   /* sign of the normal along that axis */
  uint8_t dir_axis[HOCT_DIR_COUNT]; /* per plane family: the dropped axis, and the sign of */
  int8_t dir_sign[HOCT_DIR_COUNT];  /* the direction's component along it */
} build;

static inline const hoct_xpoint *VX(const build *B, uint32_t v) { return &B->X[v]; }

static int vt_init(build *B, size_t expect) {
  size_t n = 1024;
  int bits = 10;
  while (n < 2 * expect) n *= 2, bits++;
  B->vkey = util_big_alloc(n * sizeof *B->vkey);
  B->vid = util_big_alloc(n * sizeof *B->vid);
  B->xcap = expect + 16;
  B->X = util_big_alloc(B->xcap * sizeof *B->X);
  if (!B->vkey || !B->vid || !B->X || !mesh_table_init(&B->slow, 4, 16)) return 0;
  memset(B->vkey, 0xff, n * sizeof *B->vkey);
  B->vmask = n - 1;
  B->vshift = 64 - bits;
  return 1;
}

static int vt_grow(build *B) {
  size_t n = 2 * (B->vmask + 1);
  int shift = B->vshift - 1;
  uint64_t *k = util_big_alloc(n * sizeof *k);
  uint32_t *id = util_big_alloc(n * sizeof *id);
  if (!k || !id) {
    free(k), free(id);
    return 0;
  }
  memset(k, 0xff, n * sizeof *k);
  for (size_t j = 0; j <= B->vmask; j++) {
    uint64_t key = B->vkey[j];
    if (key == VK_EMPTY) continue;
    size_t i = (size_t)((key * VK_MUL) >> shift);
    while (k[i] != VK_EMPTY) i = (i + 1) & (n - 1);
    k[i] = key;
    id[i] = B->vid[j];
  }
  free(B->vkey), free(B->vid);
  B->vkey = k;
  B->vid = id;
  B->vmask = n - 1;
  B->vshift = shift;
  return 1;
}

static int push_x(build *B, const hoct_xpoint *p) {
  if (B->nv >= UINT32_MAX - 1) return 0;
  hoct_xpoint *x = util_grow(B->X, &B->xcap, B->nv + 1, sizeof *x, 4096);
  if (!x) return 0;
  B->X = x;
  B->X[B->nv++] = *p;
  return 1;
}

/* The id of point p, k its mesh_vkey (a new one is the next number); -1 when out of memory. */
static inline int64_t vertex_id_k(build *B, const hoct_xpoint *p, uint64_t k) {
  if (k != VK_EMPTY) {
    size_t i = (size_t)((k * VK_MUL) >> B->vshift);
    for (;;) {
      uint64_t s = B->vkey[i];
      if (s == k) return B->vid[i];
      if (s == VK_EMPTY) break;
      i = (i + 1) & B->vmask;
    }
    uint32_t id = (uint32_t)B->nv;
    if (!push_x(B, p)) return -1;
    B->vkey[i] = k;
    B->vid[i] = id;
    if (2 * ++B->nfast > B->vmask + 1 && !vt_grow(B)) return -1;
    return id;
  }
  int64_t k4[4] = {p->x[0], p->x[1], p->x[2], p->w};
  int added;
  int64_t l = mesh_table_insert(&B->slow, k4, &added);
  if (l < 0) return -1;
  if (added) {
    uint32_t *a = util_grow(B->slow_id, &B->slow_cap, (size_t)l + 1, sizeof *a, 256);
    if (!a) return -1;
    B->slow_id = a;
    B->slow_id[l] = (uint32_t)B->nv;
    if (!push_x(B, p)) return -1;
  }
  return B->slow_id[l];
}

static int64_t vertex_id(build *B, const hoct_xpoint *p) { return vertex_id_k(B, p, mesh_vkey(p)); }

/* room for polygons B->np .. B->np + m - 1 and their n vertex ids; 0 when out of memory */
static int reserve_polys(build *B, size_t m, size_t n) {
  if (B->np + m + 1 > B->pcap) {
    size_t nc = B->pcap ? 2 * B->pcap : 1024;
    while (nc < B->np + m + 1) nc *= 2;
    uint32_t *off = util_big_realloc(B->off, B->pcap * sizeof *off, nc * sizeof *off);
    if (off) B->off = off;
    hoct_plane *pl = util_big_realloc(B->plane, B->pcap * sizeof *pl, nc * sizeof *pl);
    if (pl) B->plane = pl;
    uint8_t *fr = util_big_realloc(B->isfree, B->pcap, nc);
    if (fr) B->isfree = fr;
    uint8_t *ax = util_big_realloc(B->axis, B->pcap, nc);
    if (ax) B->axis = ax;
    int8_t *ps = util_big_realloc(B->psign, B->pcap, nc);
    if (ps) B->psign = ps;
    if (!off || !pl || !fr || !ax || !ps) return 0;
    B->pcap = nc;
  }
  size_t pos = B->off[B->np];
  if (pos + n >= UINT32_MAX) return 0;
  uint32_t *pv = util_grow(B->pv, &B->pvcap, pos + n, sizeof *pv, 4096);
  if (!pv) return 0;
  B->pv = pv;
  return 1;
}

static int reserve_poly(build *B, size_t n) { return reserve_polys(B, 1, n); }

/* ids of a polygon's vertices, appended; the polygon is then B->np - 1. 0: out of memory */
static int add_ids(build *B, const hoct_xpoint *pts, int n) {
  uint32_t pos = B->off[B->np];
  for (int i = 0; i < n; i++) {
    int64_t id = vertex_id(B, &pts[i]);
    if (id < 0) return 0;
    B->pv[pos++] = (uint32_t)id;
  }
  B->off[++B->np] = pos;
  return 1;
}

/* 1 when point x lies on the family plane pl (direction vector u), exactly */
static int on_family_plane(const hoct_plane *pl, const int u[3], const hoct_xpoint *x) {
  const int64_t lim = (int64_t)1 << 60, *c = x->x;
  if (x->w == 1 && c[0] > -lim && c[0] < lim && c[1] > -lim && c[1] < lim && c[2] > -lim &&
      c[2] < lim) /* |u| <= 1: the sum is exact in 64 bits */
    if (u[0] * c[0] + u[1] * c[1] + u[2] * c[2] == pl->d) return 1;
  mesh_i128 dot = 0;
  for (int a = 0; a < 3; a++) dot += (mesh_i128)u[a] * c[a];
  return x->w > 0 && dot == (mesh_i128)pl->d * x->w;
}

int mesh_family_ok(const hoct_plane *pl, int n, const hoct_xpoint *pts) {
  if (n < 3 || n > HOCT_XPOLYGON_MAX) return 0;
  if (pl->dir >= HOCT_DIR_COUNT || (pl->sign != 1 && pl->sign != -1)) return 0;
  int u[3];
  hoct_dir_vector(pl->dir, u);
  for (int i = 0; i < n; i++)
    if (!on_family_plane(pl, u, &pts[i])) return 0;
  return 1;
}

/* Step 0 for polygons that passed mesh_family_ok (room reserved): the plane and projection
 * and the vertex ids (vk: their keys, or NULL). 0: out of memory */
static int add_checked(build *B, const hoct_plane *pl, int n, const hoct_xpoint *pts,
                       const uint64_t *vk) {
  size_t p = B->np;
  B->plane[p] = *pl;
  B->isfree[p] = 0;
  B->axis[p] = B->dir_axis[pl->dir];
  B->psign[p] = (int8_t)(B->dir_sign[pl->dir] * pl->sign > 0 ? 1 : -1);
  uint32_t pos = B->off[p];
  for (int i = 0; i < n; i++) {
    int64_t id = vertex_id_k(B, &pts[i], vk ? vk[i] : mesh_vkey(&pts[i]));
    if (id < 0) return 0;
    B->pv[pos++] = (uint32_t)id;
  }
  B->off[++B->np] = pos;
  return 1;
}

/* Step 0 for family-plane polygon p: the checks, its plane and projection, its vertices. */
static hoct_status add_family(build *B, const hoct_plane *pl, int n, const hoct_xpoint *pts) {
  size_t p = B->np;
  if (n < 3 || n > HOCT_XPOLYGON_MAX)
    return hoct_fail(B->err, HOCT_ERR_ARG, "mesh: polygon %zu has %d vertices", p, n);
  if (!reserve_poly(B, (size_t)n)) return NOMEM(B->err);
  if (pl->dir >= HOCT_DIR_COUNT || (pl->sign != 1 && pl->sign != -1))
    return hoct_fail(B->err, HOCT_ERR_ARG, "mesh: polygon %zu has a bad plane", p);
  B->plane[p] = *pl;
  B->isfree[p] = 0;
  int u[3];
  hoct_dir_vector(pl->dir, u);
  int k = u[0] ? 0 : u[1] ? 1 : 2;
  B->axis[p] = (uint8_t)k;
  B->psign[p] = (int8_t)(u[k] * pl->sign > 0 ? 1 : -1);
  for (int i = 0; i < n; i++)
    if (!on_family_plane(pl, u, &pts[i]))
      return hoct_fail(B->err, HOCT_ERR_ARG, "mesh: polygon %zu: vertex %d is not on its plane",
                       p, i);
  return add_ids(B, pts, n) ? HOCT_OK : NOMEM(B->err);
}

/* Step 0 for free triangle t (polygon B->np). */
static hoct_status add_free(build *B, size_t t, const hoct_xpoint pts[3]) {
  size_t p = B->np;
  if (!reserve_poly(B, 3)) return NOMEM(B->err);
  B->isfree[p] = 1;
  for (int i = 0; i < 3; i++)
    if (pts[i].w <= 0) return hoct_fail(B->err, HOCT_ERR_ARG, "mesh: free triangle %zu: w <= 0", t);
  mesh_i128 nn[3];
  mesh_cross(&pts[0], &pts[1], &pts[2], nn);
  int k = 0;
  double best = -1;
  for (int c = 0; c < 3; c++) {
    double a = fabs((double)nn[c]);
    if (nn[c] != 0 && a > best) best = a, k = c;
  }
  if (best < 0) return hoct_fail(B->err, HOCT_ERR_ARG, "mesh: free triangle %zu is degenerate", t);
  B->axis[p] = (uint8_t)k;
  B->psign[p] = (int8_t)(nn[k] > 0 ? 1 : -1);
  memset(&B->plane[p], 0, sizeof B->plane[p]);
  B->plane[p].dir = 255;
  return add_ids(B, pts, 3) ? HOCT_OK : NOMEM(B->err);
}

static void free_build(build *B) {
  free(B->X);
  free(B->vsmall);
  free(B->vkey);
  free(B->vid);
  mesh_table_free(&B->slow);
  free(B->slow_id);
  free(B->off);
  free(B->pv);
  free(B->plane);
  free(B->isfree);
  free(B->axis);
  free(B->psign);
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
  mesh_i128 ax = a->x[i], ay = a->x[j], aw = a->w;
  mesh_i128 bx = b->x[i], by = b->x[j], bw = b->w;
  mesh_i128 cx = c->x[i], cy = c->x[j], cw = c->w;
  mesh_i128 d = ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx);
  int r = d > 0 ? 1 : d < 0 ? -1 : 0;
  return r * s;
}

/* s carries the orientation sign; |s| = 2 marks a loop of small numbers (ORIENT_SMALL) */
static inline int orient2(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c,
                          int k, int s) {
  if (s == 2 || s == -2) return orient2_small(a, b, c, k, s / 2);
  return orient2_wide(a, b, c, k, s);
}

/* The loop being clipped: its vertex ids, and the projection. Loops of integer points
 * (w = 1) below ORIENT_SMALL, nearly all, are clipped on a copy of their projected
 * coordinates (xy, the second axis negated when s < 0 so that every test is a plain 2D cross
 * product of the same sign as orient2's); the others through orient2 on the exact points. */
typedef struct ear_loop {
  const build *B;
  const uint32_t *v;
  int k, s;
  const int32_t *xy; /* 2 per vertex */
} ear_loop;

__attribute__((always_inline)) static inline int ear_orient(const ear_loop *E, int a, int b,
                                                             int c, int flat) {
  if (flat) {
    const int32_t *A = E->xy + 2 * a, *P = E->xy + 2 * b, *C = E->xy + 2 * c;
    int64_t d = (int64_t)(P[0] - A[0]) * (C[1] - A[1]) - (int64_t)(P[1] - A[1]) * (C[0] - A[0]);
    return d > 0 ? 1 : d < 0 ? -1 : 0;
  }
  return orient2(VX(E->B, E->v[a]), VX(E->B, E->v[b]), VX(E->B, E->v[c]), E->k, E->s);
}

/* Ear clipping on loop places 0 .. n-1 (n >= 4); see ear_clip. */
__attribute__((always_inline)) static inline int ear_core(const ear_loop *E, size_t n,
                                                           uint32_t *out, int *prev, int *next,
                                                           uint8_t *convex, int flat) {
  const uint32_t *v = E->v;
  for (size_t i = 0; i < n; i++) {
    prev[i] = (int)(i ? i - 1 : n - 1);
    next[i] = (int)(i + 1 < n ? i + 1 : 0);
  }
  int allconvex = 1;
  for (size_t i = 0; i < n; i++) {
    convex[i] = ear_orient(E, prev[i], (int)i, next[i], flat) > 0;
    allconvex &= convex[i];
  }
  if (allconvex) {
    /* Every turn left and v[1 .. n-1] strictly increasing in angle around v[0] inside the
       half-plane left of v[0] -> v[1]: a simple, strictly convex loop (no three vertices
       collinear). No vertex then lies in the closed triangle of three others, so the clipping
       below takes the first ear it tries every time: (n-1, 0, 1), then (i-1, i, 1) for
       i = n-1 down to 3, the fan written here at O(n) tests instead of O(n^2). */
    int fan = 1;
    for (size_t i = 2; i < n && fan; i++)
      fan = ear_orient(E, 0, (int)i - 1, (int)i, flat) > 0 &&
            (i == 2 || ear_orient(E, 0, 1, (int)i, flat) > 0);
    if (fan) {
      out[0] = v[n - 1], out[1] = v[0], out[2] = v[1];
      out += 3;
      for (size_t i = n - 1; i >= 3; i--) {
        out[0] = v[i - 1], out[1] = v[i], out[2] = v[1];
        out += 3;
      }
      return 1;
    }
  }
  size_t left = n;
  int i = 0;
  size_t fails = 0;
  while (left > 3) {
    int p = prev[i], q = next[i];
    int ear = convex[i];
    if (ear) {
      /* every other vertex: a non-convex one inside, or any vertex on the diagonal p-q (a
         convex vertex can touch it from the far side), would leave a pinched remainder.
         The closed triangle p, i, q; the diagonal q-p first: most vertices lie beyond it */
      for (int j = next[q]; j != p; j = next[j]) {
        if (ear_orient(E, q, p, j, flat) >= 0 && ear_orient(E, p, i, j, flat) >= 0 &&
            ear_orient(E, i, q, j, flat) >= 0) {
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
    out[0] = v[p], out[1] = v[i], out[2] = v[q];
    out += 3;
    next[p] = q;
    prev[q] = p;
    left--;
    fails = 0;
    convex[p] = ear_orient(E, prev[p], p, q, flat) > 0;
    convex[q] = ear_orient(E, p, q, next[q], flat) > 0;
    i = p;
  }
  int p = prev[i], q = next[i];
  if (ear_orient(E, p, i, q, flat) <= 0) return -1;
  out[0] = v[p], out[1] = v[i], out[2] = v[q];
  return 1;
}

/* Ear clipping of one simple loop (counter-clockwise around the normal). Writes its n - 2
 * triangles to out. Returns 1, -1 when no ear is found. xy: room for 2 n coordinates. */
static int ear_clip(const build *B, const uint32_t *v, size_t n, int k, int s, uint32_t *out,
                    int *prev, int *next, uint8_t *convex, int32_t *xy) {
  int small = 1, unit = 1;
  for (size_t i = 0; i < n && small; i++) {
    const hoct_xpoint *X = VX(B, v[i]);
    for (int c = 0; c < 3; c++)
      if (X->x[c] >= ORIENT_SMALL || X->x[c] <= -ORIENT_SMALL) small = 0;
    if (X->w >= ORIENT_SMALL) small = 0;
    unit &= X->w == 1;
  }
  if (small) s *= 2;
  if (n == 3) {
    if (orient2(VX(B, v[0]), VX(B, v[1]), VX(B, v[2]), k, s) <= 0) return -1;
    out[0] = v[0], out[1] = v[1], out[2] = v[2];
    return 1;
  }
  ear_loop E = {B, v, k, s, xy};
  if (small && unit) {
    int a = (k + 1) % 3, b = (k + 2) % 3;
    for (size_t i = 0; i < n; i++) {
      const hoct_xpoint *X = VX(B, v[i]);
      xy[2 * i] = (int32_t)X->x[a];
      xy[2 * i + 1] = (int32_t)(s > 0 ? X->x[b] : -X->x[b]);
    }
    return ear_core(&E, n, out, prev, next, convex, 1);
  }
  return ear_core(&E, n, out, prev, next, convex, 0);
}

/* ---- step 1: the lines of the half-edges --------------------------------------------------- */

static inline uint64_t uabs64(int64_t a) { return a < 0 ? 0 - (uint64_t)a : (uint64_t)a; }

/* The key of the straight line through half-edge a -> b: its primitive direction (first
 * non-zero component positive), the moment a x dir and a's weight, reduced by their gcd.
 * Returns 0 when a and b are the same point. */
__attribute__((always_inline)) static inline int line_key(const build *B, uint32_t ia,
                                                            uint32_t ib, int64_t key[7]) {
  const hoct_xpoint *a = VX(B, ia), *b = VX(B, ib);
  if (B->vsmall[ia] & B->vsmall[ib]) {
    /* integer points below 2^21 (nearly all): no overflow, no reduction of the moment (its
       weight is 1), and the direction's gcd is mostly a power of two (doubled coordinates) */
    int64_t d[3] = {b->x[0] - a->x[0], b->x[1] - a->x[1], b->x[2] - a->x[2]};
    uint64_t u0 = uabs64(d[0]), u1 = uabs64(d[1]), u2 = uabs64(d[2]), any = u0 | u1 | u2;
    if (!any) return 0;
    /* the gcd's power of two is the lowest bit set in any component */
    int sh = __builtin_ctzll(any);
    for (int c = 0; c < 3; c++) d[c] >>= sh; /* exact: gcc shifts negatives arithmetically */
    u0 >>= sh, u1 >>= sh, u2 >>= sh;
    if (u0 != 1 && u1 != 1 && u2 != 1) { /* else the odd part is 1: nearly every edge */
      uint64_t g = util_gcd_u64(util_gcd_u64(u0, u1), u2);
      if (g > 1)
        for (int c = 0; c < 3; c++) d[c] /= (int64_t)g;
    }
    int c0 = d[0] ? 0 : d[1] ? 1 : 2;
    if (d[c0] < 0)
      for (int c = 0; c < 3; c++) d[c] = -d[c];
    key[0] = d[0], key[1] = d[1], key[2] = d[2];
    key[3] = a->x[1] * d[2] - a->x[2] * d[1];
    key[4] = a->x[2] * d[0] - a->x[0] * d[2];
    key[5] = a->x[0] * d[1] - a->x[1] * d[0];
    key[6] = 1;
    return 1;
  }
  int64_t g = 0;
  for (int c = 0; c < 3; c++) {
    key[c] = b->x[c] * a->w - a->x[c] * b->w;
    g = util_gcd64(g, key[c]);
  }
  if (g == 0) return 0;
  if (g > 1)
    for (int c = 0; c < 3; c++) key[c] /= g;
  int c0 = key[0] ? 0 : key[1] ? 1 : 2;
  if (key[c0] < 0)
    for (int c = 0; c < 3; c++) key[c] = -key[c];
  key[3] = a->x[1] * key[2] - a->x[2] * key[1];
  key[4] = a->x[2] * key[0] - a->x[0] * key[2];
  key[5] = a->x[0] * key[1] - a->x[1] * key[0];
  key[6] = a->w;
  g = util_gcd64(util_gcd64(util_gcd64(key[3], key[4]), key[5]), key[6]);
  if (g > 1)
    for (int c = 3; c < 7; c++) key[c] /= g;
  return 1;
}

static inline uint64_t line_hash(const int64_t k[7]) {
  uint64_t h = (uint64_t)k[0] * 0x9e3779b97f4a7c15ULL + (uint64_t)k[1] * 0xc2b2ae3d27d4eb4fULL +
               (uint64_t)k[2] * 0x165667b19e3779f9ULL + (uint64_t)k[3] * 0xd6e8feb86659fd93ULL +
               (uint64_t)k[4] * 0xff51afd7ed558ccdULL + (uint64_t)k[5] * 0xc4ceb9fe1a85ec53ULL +
               (uint64_t)k[6] * 0x85ebca77c2b2ae63ULL;
  return mesh_mix(h);
}

/* Half-edges are grouped by line without a table of all lines: they are scattered by the
 * top bits of their line's hash into partitions of a few hundred (stably, so each partition
 * lists its half-edges in index order), and each partition groups its own by the low 32
 * bits, then by the exact key where a group is not simply a half-edge and its twin. The
 * groups are exactly the lines of a table keyed by the exact line, so every half-edge gets
 * the same split vertices as from one pass over such a table. */
typedef struct lent {
  uint32_t h, fp; /* half-edge, low hash bits */
} lent;

/* a split: half-edge h gets ins[o .. o + n) of its task */
typedef struct lsplit {
  uint32_t h, o, n;
} lsplit;

typedef struct line_out {
  util_u32vec ins;
  lsplit *rec;
  size_t nrec, caprec;
  int fail;
} line_out;

typedef struct line_scr {
  uint32_t *slot;  /* grouping table: item + 1, 0 = free */
  uint32_t *nxt, *tail, *grp;
  int64_t *keys;
  size_t cap, scap;
  line_pt *lp, *lpt;
  size_t lcap;
  uint32_t *vpos; /* per vertex: its place on the line being split */
  uint32_t *vstamp, stamp; /* split_small: the line that last saw a vertex */
  uint64_t *kk;   /* split_small: packed ends, their ranks, the ranked vertices */
  uint32_t *pos, *uv;
  size_t kcap;
} line_scr;

#define LINE_TASKS 64

typedef struct line_job {
  const build *B;
  size_t np, ptask;    /* polygons, polygons per task (passes A and B) */
  int pbits;
  size_t nparts, qtask; /* partitions, partitions per task (pass C) */
  uint32_t *hist;      /* LINE_TASKS x nparts */
  uint32_t *pstart;    /* nparts + 1 */
  uint32_t *hend;      /* end vertex of each half-edge */
  uint64_t *hash;      /* its line's hash */
  lent *ent;
  size_t bad[LINE_TASKS]; /* first polygon repeating a vertex; SIZE_MAX: none */
  line_out *out;       /* per pass-C task */
  line_scr *scr;       /* per worker */
} line_job;

static void line_count(void *ctx, size_t t, int worker) {
  (void)worker;
  line_job *J = ctx;
  const build *B = J->B;
  uint32_t *hist = J->hist + t * J->nparts;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  J->bad[t] = SIZE_MAX;
  for (size_t p = p0; p < p1; p++) {
    uint32_t o = B->off[p], e = B->off[p + 1];
    for (uint32_t h = o; h < e; h++) {
      uint32_t b = B->pv[h + 1 == e ? o : h + 1];
      int64_t key[7];
      if (!line_key(B, B->pv[h], b, key)) {
        J->bad[t] = p;
        return;
      }
      uint64_t hs = line_hash(key);
      J->hend[h] = b;
      J->hash[h] = hs;
      hist[hs >> (64 - J->pbits)]++;
    }
  }
}

static void line_scatter(void *ctx, size_t t, int worker) {
  (void)worker;
  line_job *J = ctx;
  const build *B = J->B;
  uint32_t *pos = J->hist + t * J->nparts;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  for (size_t p = p0; p < p1; p++)
    for (uint32_t h = B->off[p]; h < B->off[p + 1]; h++) {
      uint64_t hs = J->hash[h];
      lent *e = &J->ent[pos[hs >> (64 - J->pbits)]++];
      e->h = h;
      e->fp = (uint32_t)hs;
    }
}

static int out_split(line_out *O, uint32_t h, uint32_t o, uint32_t n) {
  lsplit *r = util_grow(O->rec, &O->caprec, O->nrec + 1, sizeof *r, 256);
  if (!r) return 0;
  O->rec = r;
  O->rec[O->nrec++] = (lsplit){h, o, n};
  return 1;
}

/* split_line for integer points (below 2^21) whose parameters x . dir are below 2^31: each
 * end as one word (parameter, its place in the list) sorted, and the places ranked. Equal
 * parameters are one vertex, so the ranks are the places in split_line's list without
 * duplicates, whatever the order of ties. Returns 1, 0 on nomem, -1 when a parameter is too
 * large. */
static int split_small(const line_job *J, line_scr *S, line_out *O, const uint32_t *hs,
                       size_t ne, const int64_t *dir) {
  const build *B = J->B;
  const int64_t lim = (int64_t)1 << 31;
  size_t n = 2 * ne;
  if (n > S->kcap) {
    free(S->kk), free(S->pos), free(S->uv);
    S->kcap = 2 * n;
    S->kk = malloc(S->kcap * sizeof *S->kk);
    S->pos = malloc(S->kcap * sizeof *S->pos);
    S->uv = malloc(S->kcap * sizeof *S->uv);
    if (!S->kk || !S->pos || !S->uv) {
      S->kcap = 0;
      return 0;
    }
  }
  uint64_t *kk = S->kk;
  /* the distinct vertices (most appear twice: a half-edge and its twin), each with its place
     in order of first appearance (uv), sorted by parameter */
  uint32_t stamp = ++S->stamp, nd = 0;
  for (size_t i = 0; i < n; i++) {
    uint32_t v = i & 1 ? J->hend[hs[i / 2]] : B->pv[hs[i / 2]];
    if (S->vstamp[v] == stamp) continue;
    S->vstamp[v] = stamp;
    S->uv[nd] = v;
    const hoct_xpoint *X = VX(B, v);
    int64_t t = X->x[0] * dir[0] + X->x[1] * dir[1] + X->x[2] * dir[2];
    if (t <= -lim || t >= lim) return -1;
    uint64_t x = (uint64_t)(t + lim) << 32 | nd;
    size_t j = nd++;
    if (n <= 64)
      while (j > 0 && kk[j - 1] > x) kk[j] = kk[j - 1], j--;
    kk[j] = x;
  }
  if (n > 64) qsort(kk, nd, sizeof *kk, util_u64_cmp);
  /* distinct points of one line have distinct parameters: the rank is split_line's place;
     vpos now holds each vertex's rank, pos the vertices by rank */
  for (uint32_t i = 0; i < nd; i++) {
    uint32_t v = S->uv[(uint32_t)kk[i]];
    S->vpos[v] = i;
    S->pos[i] = v;
  }
  for (size_t q = 0; q < ne; q++) {
    uint32_t ia = S->vpos[B->pv[hs[q]]], ib = S->vpos[J->hend[hs[q]]];
    if (ia + 1 == ib || ib + 1 == ia) continue;
    uint32_t o = (uint32_t)O->ins.n;
    if (ia < ib) {
      for (uint32_t i = ia + 1; i < ib; i++)
        if (!util_u32_push(&O->ins, S->pos[i])) return 0;
    } else {
      for (uint32_t i = ia - 1; i > ib; i--)
        if (!util_u32_push(&O->ins, S->pos[i])) return 0;
    }
    if (!out_split(O, hs[q], o, (uint32_t)(O->ins.n - o))) return 0;
  }
  return 1;
}

/* One line's half-edges hs (increasing), dir its direction: the split of each. 0: nomem */
static int split_line(const line_job *J, line_scr *S, line_out *O, const uint32_t *hs,
                      size_t ne, const int64_t *dir) {
  const build *B = J->B;
  if (ne <= 2) {
    /* two half-edges: the usual pair; nothing to split unless their ends differ */
    if (ne == 1) return 1;
    uint32_t a0 = B->pv[hs[0]], b0 = J->hend[hs[0]], a1 = B->pv[hs[1]], b1 = J->hend[hs[1]];
    if ((a0 == b1 && b0 == a1) || (a0 == a1 && b0 == b1)) return 1;
  }
  if (2 * ne > S->lcap) {
    S->lcap = 4 * ne;
    free(S->lp);
    free(S->lpt);
    S->lp = util_big_alloc(S->lcap * sizeof *S->lp);
    S->lpt = util_big_alloc(S->lcap * sizeof *S->lpt);
    if (!S->lp || !S->lpt) {
      S->lcap = 0;
      return 0;
    }
  }
  int small = 1;
  for (size_t q = 0; q < ne && small; q++)
    small = B->vsmall[B->pv[hs[q]]] & B->vsmall[J->hend[hs[q]]] & B->vsmall[B->pv[hs[0]]];
  if (small) {
    int rc = split_small(J, S, O, hs, ne, dir);
    if (rc >= 0) return rc;
  }
  line_pt *lp = S->lp;
  size_t n = 0;
  for (size_t q = 0; q < ne; q++) {
    uint32_t hv[2] = {B->pv[hs[q]], J->hend[hs[q]]};
    for (int t = 0; t < 2; t++) {
      const hoct_xpoint *X = VX(B, hv[t]);
      lp[n].v = hv[t];
      lp[n].num = (mesh_i128)X->x[0] * dir[0] + (mesh_i128)X->x[1] * dir[1] +
                  (mesh_i128)X->x[2] * dir[2];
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
  for (size_t i = 0; i < u; i++) S->vpos[lp[i].v] = (uint32_t)i;
  for (size_t q = 0; q < ne; q++) {
    uint32_t h = hs[q];
    size_t ia = S->vpos[B->pv[h]], ib = S->vpos[J->hend[h]];
    if (ia + 1 == ib || ib + 1 == ia) continue;
    uint32_t o = (uint32_t)O->ins.n;
    if (ia < ib) {
      for (size_t i = ia + 1; i < ib; i++)
        if (!util_u32_push(&O->ins, lp[i].v)) return 0;
    } else {
      for (size_t i = ia - 1; i > ib; i--)
        if (!util_u32_push(&O->ins, lp[i].v)) return 0;
    }
    if (!out_split(O, h, o, (uint32_t)(O->ins.n - o))) return 0;
  }
  return 1;
}

/* Exact: is vertex v on the line through a and b (direction dir, from its key)? */
__attribute__((always_inline)) static inline int on_line(const build *B, uint32_t a, uint32_t b,
                                                          const int64_t *dir, uint32_t v) {
  if (v == a || v == b) return 1;
  if (B->vsmall[a] & B->vsmall[b] & B->vsmall[v]) {
    const hoct_xpoint *A = VX(B, a), *P = VX(B, v);
    int64_t e0 = P->x[0] - A->x[0], e1 = P->x[1] - A->x[1], e2 = P->x[2] - A->x[2];
    return e1 * dir[2] == e2 * dir[1] && e2 * dir[0] == e0 * dir[2] &&
           e0 * dir[1] == e1 * dir[0];
  }
  return mesh_collinear(VX(B, a), VX(B, b), VX(B, v));
}

/* Exact: are vertices a, b, c collinear? Packed-key vertices in 64 bits (differences below
 * 2^22, products below 2^44), the others through mesh_collinear's 128-bit cross product. */
static int collinear_v(const build *B, uint32_t a, uint32_t b, uint32_t c) {
  const hoct_xpoint *A = VX(B, a), *P = VX(B, b), *C = VX(B, c);
  if (!(B->vsmall[a] & B->vsmall[b] & B->vsmall[c])) return mesh_collinear(A, P, C);
  int64_t u0 = P->x[0] - A->x[0], u1 = P->x[1] - A->x[1], u2 = P->x[2] - A->x[2];
  int64_t e0 = C->x[0] - A->x[0], e1 = C->x[1] - A->x[1], e2 = C->x[2] - A->x[2];
  return u1 * e2 == u2 * e1 && u2 * e0 == u0 * e2 && u0 * e1 == u1 * e0;
}

/* One hash group (members g[0 .. k), increasing): its exact lines. 0: nomem */
static int split_group(const line_job *J, line_scr *S, line_out *O, uint32_t *g, size_t k) {
  const build *B = J->B;
  if (k == 1) return 1;
  if (k == 2) {
    uint32_t a0 = B->pv[g[0]], b0 = J->hend[g[0]], a1 = B->pv[g[1]], b1 = J->hend[g[1]];
    if ((a0 == b1 && b0 == a1) || (a0 == a1 && b0 == b1)) return 1; /* one line, no split */
  }
  if (k > S->scap) {
    S->scap = 2 * k;
    free(S->keys);
    S->keys = util_big_alloc(S->scap * 7 * sizeof *S->keys);
    if (!S->keys) {
      S->scap = 0;
      return 0;
    }
  }
  int64_t *K = S->keys;
  /* nearly always one line: every member's ends on the first member's line */
  uint32_t a0 = B->pv[g[0]], b0 = J->hend[g[0]];
  line_key(B, a0, b0, K);
  int same = 1;
  for (size_t i = 1; i < k && same; i++)
    same = on_line(B, a0, b0, K, B->pv[g[i]]) && on_line(B, a0, b0, K, J->hend[g[i]]);
  if (same) return split_line(J, S, O, g, k, K);
  for (size_t i = 1; i < k; i++) line_key(B, B->pv[g[i]], J->hend[g[i]], K + 7 * i);
  /* a collision of 42 hash bits: the exact lines, each in increasing order */
  size_t done = 0;
  while (done < k) {
    size_t m = done + 1;
    for (size_t i = done + 1; i < k; i++)
      if (!memcmp(K + 7 * i, K + 7 * done, 7 * sizeof *K)) {
        /* move member i to position m, keeping both parts in order */
        uint32_t gi = g[i];
        int64_t ki[7];
        memcpy(ki, K + 7 * i, sizeof ki);
        memmove(g + m + 1, g + m, (i - m) * sizeof *g);
        memmove(K + 7 * (m + 1), K + 7 * m, (i - m) * 7 * sizeof *K);
        g[m] = gi;
        memcpy(K + 7 * m, ki, sizeof ki);
        m++;
      }
    if (!split_line(J, S, O, g + done, m - done, K + 7 * done)) return 0;
    done = m;
  }
  return 1;
}

static void line_split(void *ctx, size_t t, int worker) {
  line_job *J = ctx;
  line_scr *S = &J->scr[worker];
  line_out *O = &J->out[t];
  size_t q0 = t * J->qtask, q1 = q0 + J->qtask < J->nparts ? q0 + J->qtask : J->nparts;
  for (size_t q = q0; q < q1; q++) {
    const lent *e = J->ent + J->pstart[q];
    size_t k = J->pstart[q + 1] - J->pstart[q];
    if (k == 0) continue;
    if (2 * k > S->cap) {
      size_t nc = 1024;
      while (nc < 2 * k) nc *= 2;
      free(S->slot), free(S->nxt), free(S->tail), free(S->grp);
      S->slot = util_big_calloc(nc, sizeof *S->slot);
      S->nxt = util_big_alloc(nc * sizeof *S->nxt);
      S->tail = util_big_alloc(nc * sizeof *S->tail);
      S->grp = util_big_alloc(nc * sizeof *S->grp);
      S->cap = nc;
      if (!S->slot || !S->nxt || !S->tail || !S->grp) {
        S->cap = 0;
        O->fail = 1;
        return;
      }
    }
    size_t mask = 1;
    while (mask < 2 * k) mask *= 2;
    mask--;
    /* groups by fp, members chained in order; heads marked by tail != UINT32_MAX */
    for (size_t i = 0; i < k; i++) {
      size_t j = e[i].fp & mask;
      while (S->slot[j] && e[S->slot[j] - 1].fp != e[i].fp) j = (j + 1) & mask;
      S->nxt[i] = UINT32_MAX;
      if (!S->slot[j]) {
        S->slot[j] = (uint32_t)i + 1;
        S->tail[i] = (uint32_t)i;
      } else {
        uint32_t hd = S->slot[j] - 1;
        S->nxt[S->tail[hd]] = (uint32_t)i;
        S->tail[hd] = (uint32_t)i;
        S->tail[i] = UINT32_MAX;
      }
    }
    for (size_t i = 0; i < k && !O->fail; i++) {
      if (S->tail[i] == UINT32_MAX) continue;
      size_t n = 0;
      for (uint32_t j = (uint32_t)i; j != UINT32_MAX; j = S->nxt[j]) S->grp[n++] = e[j].h;
      if (!split_group(J, S, O, S->grp, n)) O->fail = 1;
    }
    for (size_t i = 0; i < k; i++) { /* clear the slots used */
      size_t j = e[i].fp & mask;
      while (S->slot[j]) S->slot[j] = 0, j = (j + 1) & mask;
    }
  }
}

/* The splits in half-edge order: an LSD radix sort on h (< nh, 11 bits a pass), linear where
 * a qsort on the one thread was 2 % of the build. Half-edges are distinct, so any sort gives
 * this order. Returns the sorted array (a or tmp). */
static lsplit *lsplit_sort(lsplit *a, lsplit *tmp, size_t n, size_t nh) {
  uint32_t cnt[1 << 11];
  for (int sh = 0; sh < 32 && (nh - 1) >> sh; sh += 11) {
    memset(cnt, 0, sizeof cnt);
    for (size_t i = 0; i < n; i++) cnt[(a[i].h >> sh) & 2047]++;
    uint32_t s = 0;
    for (int d = 0; d < 2048; d++) {
      uint32_t c = cnt[d];
      cnt[d] = s;
      s += c;
    }
    for (size_t i = 0; i < n; i++) tmp[cnt[(a[i].h >> sh) & 2047]++] = a[i];
    lsplit *t = a;
    a = tmp;
    tmp = t;
  }
  return a;
}

/* The polygons with their split edges, by runs of polygons: each run counts its vertices
 * (its half-edges and their splits, found by binary search in the sorted splits), then
 * writes them from its prefix. */
typedef struct respl_job {
  const build *B;
  const lsplit *rec;
  const uint32_t *ins;
  size_t nrec, np, ptask;
  uint32_t *noff, *npv;
  size_t base[LINE_TASKS];
} respl_job;

/* the first split at half-edge h or after it */
static size_t rec_lower(const lsplit *rec, size_t n, uint32_t h) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (rec[mid].h < h) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

static void respl_count(void *ctx, size_t t, int worker) {
  (void)worker;
  respl_job *J = ctx;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  uint32_t h0 = J->B->off[p0], h1 = J->B->off[p1];
  size_t n = h1 - h0;
  for (size_t ri = rec_lower(J->rec, J->nrec, h0); ri < J->nrec && J->rec[ri].h < h1; ri++)
    n += J->rec[ri].n;
  J->base[t] = n;
}

static void respl_write(void *ctx, size_t t, int worker) {
  (void)worker;
  respl_job *J = ctx;
  const build *B = J->B;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  uint32_t pos = (uint32_t)J->base[t];
  size_t ri = rec_lower(J->rec, J->nrec, B->off[p0]);
  for (size_t p = p0; p < p1; p++) {
    J->noff[p] = pos;
    for (uint32_t h = B->off[p]; h < B->off[p + 1]; h++) {
      J->npv[pos++] = B->pv[h];
      if (ri < J->nrec && J->rec[ri].h == h) {
        const uint32_t *a = J->ins + J->rec[ri].o;
        for (uint32_t i = 0; i < J->rec[ri].n; i++) J->npv[pos++] = a[i];
        ri++;
      }
    }
  }
}

/* ---- steps 2 and 6: half-edges grouped by vertex pair --------------------------------------- */

/* the bucket's half-edges as (larger vertex << 32 | half-edge), sorted: groups of one edge,
 * each in increasing half-edge order */

static void pair_group(const uint32_t *ord, size_t k, const uint32_t *start,
                       const uint32_t *end, uint64_t *g) {
  for (size_t i = 0; i < k; i++) {
    uint32_t h = ord[i], m = start[h] > end[h] ? start[h] : end[h];
    uint64_t x = (uint64_t)m << 32 | h;
    size_t j = i;
    if (k > 32) { /* a vertex of high degree */
      g[i] = x;
      continue;
    }
    while (j > 0 && g[j - 1] > x) g[j] = g[j - 1], j--;
    g[j] = x;
  }
  if (k > 32) qsort(g, k, sizeof *g, util_u64_cmp);
}

typedef struct twin_job {
  const build *B;
  const uint32_t *hpoly, *hend, *vend, *ord;
  uint32_t *twin;  /* per half-edge: its twin's polygon (UINT32_MAX: none) */
  size_t nv, vtask;
  int merge;
  size_t nonmanifold[LINE_TASKS];
  uint64_t **g;   /* per worker */
  size_t *gcap;
  int fail;
} twin_job;

static void twin_task(void *ctx, size_t t, int worker) {
  twin_job *J = ctx;
  const build *B = J->B;
  size_t v0 = t * J->vtask, v1 = v0 + J->vtask < J->nv ? v0 + J->vtask : J->nv, nm = 0;
  for (size_t v = v0; v < v1; v++) {
    size_t s = v ? J->vend[v - 1] : 0, k = J->vend[v] - s;
    if (k > J->gcap[worker]) {
      free(J->g[worker]);
      J->gcap[worker] = 2 * k;
      J->g[worker] = util_big_alloc(J->gcap[worker] * sizeof **J->g);
      if (!J->g[worker]) {
        J->gcap[worker] = 0;
        J->fail = 1;
        return;
      }
    }
    uint64_t *g = J->g[worker];
    pair_group(J->ord + s, k, B->pv, J->hend, g);
    for (size_t i = 0; i < k;) {
      size_t j = i + 1;
      while (j < k && g[j] >> 32 == g[i] >> 32) j++;
      /* one edge: [fwd count, bwd count] and one half-edge of each direction */
      uint32_t c[2] = {0, 0}, hh[2] = {0, 0};
      for (size_t q = i; q < j; q++) {
        uint32_t h = (uint32_t)g[q];
        int f = B->pv[h] < J->hend[h] ? 0 : 1;
        c[f]++;
        hh[f] = h;
      }
      if (c[0] + c[1] > 2) nm++;
      for (size_t q = i; q < j; q++) J->twin[(uint32_t)g[q]] = UINT32_MAX;
      if (c[0] == 1 && c[1] == 1) {
        uint32_t p = J->hpoly[hh[0]], q = J->hpoly[hh[1]];
        if (J->merge && !B->isfree[p] && !B->isfree[q] &&
            hoct_plane_cmp(&B->plane[p], &B->plane[q]) == 0)
          J->twin[hh[0]] = q, J->twin[hh[1]] = p; /* each one's twin's polygon */
      }
      i = j;
    }
  }
  J->nonmanifold[t] = nm;
}

/* ---- step 5 in runs of regions ---------------------------------------------------------- */

/* Runs of regions clip straight into the triangle array (each region's first triangle is
 * known from the loop sizes); a run stops at its first failing region, and the first failing
 * run in order names the region one pass would have named. */
typedef struct ear_run {
  uint32_t r0, r1;
  int rc;           /* 1 ok, -1 no ear */
  size_t bad_n;
  uint32_t bad_p;
} ear_run;

typedef struct ear_job {
  const build *B;
  const uint32_t *lv;
  const size_t *loff;
  const uint32_t *lpoly;
  const size_t *toff; /* first triangle of each region */
  uint32_t *tri, *tpoly;
  size_t maxn;
  ear_run *runs;
  struct ear_scratch {
    int *prev, *next;
    uint8_t *convex;
    int32_t *xy;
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
    int rc = n < 3 ? -1 : ear_clip(J->B, J->lv + o, n, J->B->axis[p], J->B->psign[p],
                                   J->tri + 3 * J->toff[r], S->prev, S->next, S->convex, S->xy);
    if (rc <= 0) {
      R->rc = rc;
      R->bad_n = n;
      R->bad_p = p;
      return;
    }
    for (size_t t = J->toff[r]; t < J->toff[r + 1]; t++) J->tpoly[t] = r;
  }
}

#define EAR_RUN 4096

static int ear_all(ear_job *J, uint32_t nreg, util_par_pool *pool, size_t *bad_n,
                   uint32_t *bad_p) {
  int threads = util_par_pool_threads(pool);
  size_t nruns = ((size_t)nreg + EAR_RUN - 1) / EAR_RUN;
  int rc = 1;
  J->runs = util_big_calloc(nruns + 1, sizeof *J->runs);
  J->scr = util_big_calloc((size_t)threads, sizeof *J->scr);
  if (!J->runs || !J->scr) rc = 0;
  for (int w = 0; rc && w < threads; w++) {
    J->scr[w].prev = util_big_alloc(J->maxn * sizeof(int));
    J->scr[w].next = util_big_alloc(J->maxn * sizeof(int));
    J->scr[w].convex = util_big_alloc(J->maxn);
    J->scr[w].xy = util_big_alloc(2 * J->maxn * sizeof(int32_t));
    if (!J->scr[w].prev || !J->scr[w].next || !J->scr[w].convex || !J->scr[w].xy) rc = 0;
  }
  if (rc) {
    for (size_t r = 0; r < nruns; r++) {
      J->runs[r].r0 = (uint32_t)(r * EAR_RUN);
      J->runs[r].r1 = (uint32_t)((r + 1) * EAR_RUN < nreg ? (r + 1) * EAR_RUN : nreg);
    }
    util_par_pool_run(pool, nruns, ear_run_fn, J);
    for (size_t r = 0; r < nruns; r++) {
      ear_run *R = &J->runs[r];
      if (R->rc != 1) {
        rc = R->rc;
        *bad_n = R->bad_n;
        *bad_p = R->bad_p;
        break;
      }
    }
  }
  if (J->scr)
    for (int w = 0; w < threads; w++) free(J->scr[w].prev), free(J->scr[w].next), free(J->scr[w].convex), free(J->scr[w].xy);
  free(J->runs);
  free(J->scr);
  return rc;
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

/* Step 0 for a source's chunks, in order; a side job of the source's next call. */
typedef struct add_job {
  build *B;
  const mesh_chunk *ch;
  size_t nch;
  hoct_status st;
} add_job;

static void add_chunks(void *ctx) {
  add_job *J = ctx;
  build *B = J->B;
  for (size_t c = 0; c < J->nch; c++) {
    const mesh_chunk *C = &J->ch[c];
    const hoct_xpoint *pts = C->pts;
    size_t i = 0;
    if (!C->polys && C->nchecked) {
      /* checked where the chunk was made: room for all at once, ids from the keys given */
      size_t npts = 0;
      for (size_t q = 0; q < C->nchecked; q++) npts += C->nv[q];
      if (!reserve_polys(B, C->nchecked, npts)) {
        J->st = NOMEM(B->err);
        return;
      }
      const uint64_t *vk = C->vk;
      for (; i < C->nchecked; i++) {
        if (!add_checked(B, &C->plane[i], C->nv[i], pts, vk)) {
          J->st = NOMEM(B->err);
          return;
        }
        pts += C->nv[i];
        if (vk) vk += C->nv[i];
      }
    }
    for (; i < C->n; i++) {
      if (C->polys) {
        J->st = add_family(B, &C->polys[i].plane, C->polys[i].n, C->polys[i].v);
      } else {
        J->st = add_family(B, &C->plane[i], C->nv[i], pts);
        pts += C->nv[i];
      }
      if (J->st != HOCT_OK) return;
    }
  }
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

/* ---- step 6 per vertex ---------------------------------------------------------------------- */

/* Every union of step 6 joins two corners of one vertex (the corners at v of the two
 * triangles paired along an edge at v), and every triangle using an edge {v, w} has a corner
 * at v. So each vertex's classes follow from its own corners alone: its edge ends grouped by
 * the other vertex give each edge's use count and directions, and the facets of an edge used
 * 2k times are sorted around it from its smaller vertex, the same computation from either
 * end. The classes, and so their smallest corners (croot), are those of a union-find over
 * all corners; vertices are shared out among tasks. */
typedef struct fan_job {
  const build *B;
  const uint32_t *tri, *cstart, *cord;
  uint32_t *croot;
  size_t nv, vtask;
  struct fan_scr {
    uint64_t *g;
    uint32_t *par;
    size_t cap;
    fan_item *fan;
    size_t fancap;
  } *scr;
  size_t used[LINE_TASKS]; /* vertices with a corner */
  int fail;
} fan_job;

#define HEND3(h) ((h) - (h) % 3 + ((h) % 3 + 1) % 3)

/* the corner at vertex v of the triangle of half-edge h (which starts or ends at v) */
static inline uint32_t corner_at(const uint32_t *tri, uint32_t h, uint32_t v) {
  return tri[h] == v ? h : HEND3(h);
}

/* local index of corner c in the bucket cs[0 .. k) (increasing) */
static inline uint32_t local_of(const uint32_t *cs, size_t k, uint32_t c) {
  size_t lo = 0, hi = k;
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (cs[mid] <= c) lo = mid;
    else hi = mid;
  }
  return (uint32_t)lo;
}

static inline uint32_t lroot(uint32_t *p, uint32_t a) {
  while (p[a] != a) a = p[a] = p[p[a]];
  return a;
}

static inline void lunion(uint32_t *p, uint32_t a, uint32_t b) {
  a = lroot(p, a), b = lroot(p, b);
  if (a < b) p[b] = a;
  else if (b < a) p[a] = b;
}

/* Pairs the facets of non-manifold edge {va, vb} (half-edges hs, increasing) around it;
 * calls back with each pair (forward half-edge, the next backward one). Returns the number
 * of pairs written to pairs (0: left unpaired). */
static size_t fan_pairs(const build *B, const uint32_t *tri, uint32_t va, uint32_t vb,
                        const uint64_t *hs, size_t nf, fan_item *fan, uint32_t *pairs) {
  double A[3], Bv[3], E[3], a1[3], b1[3];
  mesh_index(VX(B, va), A);
  mesh_index(VX(B, vb), Bv);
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
  size_t nfw = 0;
  for (size_t q = 0; q < nf; q++) {
    uint32_t h = (uint32_t)hs[q];
    uint32_t third = tri[h - h % 3 + (h % 3 + 2) % 3];
    double C[3], d[3];
    mesh_index(VX(B, third), C);
    for (int k = 0; k < 3; k++) d[k] = C[k] - A[k];
    fan[q].theta = atan2(d[0] * b1[0] + d[1] * b1[1] + d[2] * b1[2],
                         d[0] * a1[0] + d[1] * a1[1] + d[2] * a1[2]);
    fan[q].h = h;
    fan[q].fwd = tri[h] == va;
    nfw += (size_t)fan[q].fwd;
  }
  if (2 * nfw != nf) return 0;
  qsort(fan, nf, sizeof *fan, fan_cmp);
  for (size_t i = 0; i < nf; i++)
    if (fan[i].fwd == fan[(i + 1) % nf].fwd) return 0;
  size_t np = 0;
  for (size_t i = 0; i < nf; i++) {
    if (!fan[i].fwd) continue;
    /* a forward facet and the next (backward) one bound an outside wedge: for T|T lines
       these are the two facets of one cell, and pairing them lets the fans separate */
    pairs[2 * np] = fan[i].h, pairs[2 * np + 1] = fan[(i + 1) % nf].h;
    np++;
  }
  return np;
}

#define FAN_SMALL 32 /* a bit mask of corners */

/* The unions at v for non-manifold edge {v, w}, its half-edges hs (increasing): the facets
 * sorted around the edge from its smaller vertex. 0: out of memory. */
static int fan_union(fan_job *J, struct fan_scr *S, uint32_t v, uint32_t w, const uint64_t *hs,
                     size_t cnt, const uint32_t *cs, size_t k, uint32_t *par) {
  if (cnt > S->fancap) {
    free(S->fan);
    S->fancap = 2 * cnt;
    S->fan = malloc(S->fancap * (sizeof *S->fan + 2 * sizeof(uint32_t)));
    if (!S->fan) {
      S->fancap = 0;
      J->fail = 1;
      return 0;
    }
  }
  uint32_t *pairs = (uint32_t *)(S->fan + S->fancap);
  size_t np = fan_pairs(J->B, J->tri, v < w ? v : w, v < w ? w : v, hs, cnt, S->fan, pairs);
  for (size_t q = 0; q < np; q++)
    lunion(par, local_of(cs, k, corner_at(J->tri, pairs[2 * q], v)),
           local_of(cs, k, corner_at(J->tri, pairs[2 * q + 1], v)));
  return 1;
}

static void fan_task(void *ctx, size_t t, int worker) {
  fan_job *J = ctx;
  const uint32_t *tri = J->tri;
  struct fan_scr *S = &J->scr[worker];
  size_t v0 = t * J->vtask, v1 = v0 + J->vtask < J->nv ? v0 + J->vtask : J->nv, used = 0;
  for (size_t v = v0; v < v1; v++) {
    const uint32_t *cs = J->cord + J->cstart[v];
    size_t k = J->cstart[v + 1] - J->cstart[v];
    if (!k) continue;
    used++;
    if (2 * k > S->cap) {
      free(S->g), free(S->par);
      S->cap = 4 * k;
      S->g = malloc(S->cap * sizeof *S->g);
      S->par = malloc(S->cap * sizeof *S->par);
      if (!S->g || !S->par) {
        S->cap = 0;
        J->fail = 1;
        return;
      }
    }
    uint64_t *g = S->g;
    uint32_t *par = S->par;
    if (k <= FAN_SMALL) {
      /* a vertex of usual degree: each out-edge v -> w matched against every corner's
         in-edge and out-edge to w directly, cheaper than sorting its 2k ends */
      uint32_t ow[FAN_SMALL], iw[FAN_SMALL], match[FAN_SMALL], taken = 0;
      for (size_t i = 0; i < k; i++) {
        uint32_t c = cs[i], b = c - c % 3;
        ow[i] = tri[b + (c % 3 + 1) % 3];
        iw[i] = tri[b + (c % 3 + 2) % 3];
      }
      /* Nearly always every edge at v is used twice, once each way: then the first in-edge
         matching each out-edge is a different corner for each (the in-edges are the
         out-edges' ends, without repeats), and conversely a repeat on either side makes two
         out-edges find one in-edge, or one find none. */
      size_t i = 0;
      for (; i < k; i++) {
        size_t j = 0;
        while (j < k && iw[j] != ow[i]) j++;
        if (j == k || (taken >> j & 1)) break;
        taken |= 1u << j;
        match[i] = (uint32_t)j;
      }
      if (i == k) {
        /* the classes are the cycles of the matching, each found first at its smallest */
        uint32_t seen = 0;
        for (i = 0; i < k; i++) {
          if (seen >> i & 1) continue;
          uint32_t j = (uint32_t)i;
          do {
            seen |= 1u << j;
            J->croot[cs[j]] = cs[i];
            j = match[j];
          } while (j != i);
        }
        continue;
      }
      for (size_t i = 0; i < k; i++) par[i] = (uint32_t)i;
      for (size_t i = 0; i < k; i++) {
        uint32_t w = ow[i], co = 0, ci = 0, jin = 0, first = 1;
        for (size_t j = 0; j < k; j++) {
          co += ow[j] == w;
          if (ow[j] == w && j < i) first = 0;
          if (iw[j] == w) ci++, jin = (uint32_t)j;
        }
        if (co == 1 && ci == 1) {
          lunion(par, (uint32_t)i, jin); /* used twice, once each way */
          continue;
        }
        if (co + ci <= 2 || !first) continue; /* twice the same way; or done */
        /* non-manifold: its half-edges in increasing order, as the sorted path has them */
        size_t cnt = 0;
        for (size_t j = 0; j < k; j++) {
          uint32_t c = cs[j];
          if (ow[j] == w) g[cnt++] = (uint64_t)w << 32 | c;
          if (iw[j] == w) g[cnt++] = (uint64_t)w << 32 | (c - c % 3 + (c % 3 + 2) % 3);
        }
        for (size_t a = 1; a < cnt; a++) {
          uint64_t x = g[a];
          size_t j = a;
          while (j > 0 && g[j - 1] > x) g[j] = g[j - 1], j--;
          g[j] = x;
        }
        if (!fan_union(J, S, (uint32_t)v, w, g, cnt, cs, k, par)) return;
      }
      for (size_t i = 0; i < k; i++) J->croot[cs[i]] = cs[lroot(par, (uint32_t)i)];
      continue;
    }
    /* the edge ends at v: (other vertex << 32 | half-edge), sorted */
    size_t n = 2 * k;
    for (size_t i = 0; i < k; i++) {
      uint32_t c = cs[i], b = c - c % 3, nx = b + (c % 3 + 1) % 3, pv = b + (c % 3 + 2) % 3;
      g[2 * i] = (uint64_t)tri[nx] << 32 | c;
      g[2 * i + 1] = (uint64_t)tri[pv] << 32 | pv;
      par[i] = (uint32_t)i;
    }
    if (n <= 64) {
      for (size_t i = 1; i < n; i++) {
        uint64_t x = g[i];
        size_t j = i;
        while (j > 0 && g[j - 1] > x) g[j] = g[j - 1], j--;
        g[j] = x;
      }
    } else {
      qsort(g, n, sizeof *g, util_u64_cmp);
    }
    for (size_t i = 0, j; i < n; i = j) {
      j = i + 1;
      while (j < n && g[j] >> 32 == g[i] >> 32) j++;
      size_t cnt = j - i;
      if (cnt < 2) continue;
      if (cnt == 2) {
        uint32_t h1 = (uint32_t)g[i], h2 = (uint32_t)g[i + 1];
        if (tri[h1] != tri[HEND3(h2)]) continue; /* same direction: leave unpaired */
        lunion(par, local_of(cs, k, corner_at(tri, h1, (uint32_t)v)),
               local_of(cs, k, corner_at(tri, h2, (uint32_t)v)));
        continue;
      }
      if (!fan_union(J, S, (uint32_t)v, (uint32_t)(g[i] >> 32), g + i, cnt, cs, k, par)) return;
    }
    for (size_t i = 0; i < k; i++) J->croot[cs[i]] = cs[lroot(par, (uint32_t)i)];
  }
  J->used[t] = used;
}

/* ---- steps 6 and 7: output vertices and the mesh, on the pool ---------------------------- */

/* Output vertices are the classes in order of their smallest corner: each task counts the
 * class roots in its range of corners, then numbers them from its prefix. */
typedef struct root_job {
  const uint32_t *croot, *tri;
  uint32_t *newid, *src;
  size_t nc, ctask;
  size_t cnt[LINE_TASKS];
} root_job;

static void root_count(void *ctx, size_t t, int worker) {
  (void)worker;
  root_job *J = ctx;
  size_t c0 = t * J->ctask, c1 = c0 + J->ctask < J->nc ? c0 + J->ctask : J->nc, n = 0;
  for (size_t c = c0; c < c1; c++) n += J->croot[c] == c;
  J->cnt[t] = n;
}

static void root_number(void *ctx, size_t t, int worker) {
  (void)worker;
  root_job *J = ctx;
  size_t c0 = t * J->ctask, c1 = c0 + J->ctask < J->nc ? c0 + J->ctask : J->nc;
  uint32_t id = (uint32_t)J->cnt[t];
  for (size_t c = c0; c < c1; c++)
    if (J->croot[c] == c) {
      J->newid[c] = id;
      J->src[id++] = J->tri[c];
    }
}

/* The mesh's arrays by runs of regions (with their triangles) and runs of vertices. A loop
 * vertex takes the id of the last corner at it among its region's triangles, through a
 * per-worker stamp (regions share vertices). */
typedef struct out_job {
  const build *B;
  hoct_mesh *m;
  const uint32_t *newid, *croot, *tri, *tpoly, *src, *lv, *lpoly;
  const size_t *loff, *toff;
  size_t nreg, rtask, nov, vtask;
  uint32_t **vstamp, **vmap; /* per worker */
} out_job;

static void out_task(void *ctx, size_t task, int worker) {
  out_job *J = ctx;
  hoct_mesh *m = J->m;
  const build *B = J->B;
  size_t v0 = task * J->vtask, v1 = v0 + J->vtask < J->nov ? v0 + J->vtask : J->nov;
  for (size_t i = v0; i < v1; i++) m->verts[i] = *VX(B, J->src[i]);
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

/* ---- steps 2 and 4 on the pool ----------------------------------------------------------- */

/* Step 2's half-edge arrays, by runs of polygons: polygon, end vertex, and the smaller
 * vertex (the key of the sort by vertex). */
typedef struct hedge_job {
  const build *B;
  uint32_t *hpoly, *hend, *hkey;
  size_t np, ptask;
  uint32_t *pkey; /* per polygon: its step 3 bucket (grow_key) */
} hedge_job;

/* Regions never leave their oriented plane, so polygons on different planes grow
 * independently: step 3 runs buckets of planes (family, side, d mod GROW_MOD; free
 * triangles, never merged, apart) on the pool. */
#define GROW_MOD 64
#define GROW_KEYS ((2 * HOCT_DIR_COUNT + 1) * GROW_MOD)
static inline uint32_t grow_key(const build *B, size_t p) {
  if (B->isfree[p]) return 2 * HOCT_DIR_COUNT * GROW_MOD;
  const hoct_plane *pl = &B->plane[p];
  return (uint32_t)(2 * pl->dir + (pl->sign > 0)) * GROW_MOD + (uint32_t)((uint64_t)pl->d % GROW_MOD);
}

static void hedge_task(void *ctx, size_t t, int worker) {
  (void)worker;
  hedge_job *J = ctx;
  const build *B = J->B;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  for (size_t p = p0; p < p1; p++) {
    uint32_t o = B->off[p], e = B->off[p + 1];
    J->pkey[p] = grow_key(B, p);
    for (uint32_t h = o; h < e; h++) {
      uint32_t a = B->pv[h], b = B->pv[h + 1 == e ? o : h + 1];
      J->hpoly[h] = (uint32_t)p;
      J->hend[h] = b;
      J->hkey[h] = a < b ? a : b;
    }
  }
}

/* Step 3 by runs of plane buckets: in each, seeds in polygon order, regions labelled by
 * their seed polygon (renumbered after, in seed order, so as one pass over all polygons). */
typedef struct grow_job {
  const build *B;
  const uint32_t *twin, *kstart, *korder;
  uint32_t *region;
  size_t maxv, ktask;
  struct grow_scr {
    uint32_t *queue, *bcount, *bstamp;
    size_t qcap; /* worker 0's holds every half-edge (a region pushes each at most once,
                    so it never grows); the others grow theirs */
    uint8_t *shared;
  } *scr; /* per worker */
  int fail;
} grow_job;

/* room for m more entries in a worker's queue; 0 when out of memory */
static int grow_room(struct grow_scr *S, size_t qt, size_t m) {
  uint32_t *q = util_grow(S->queue, &S->qcap, qt + m, sizeof *q, 4096);
  if (!q) return 0;
  S->queue = q;
  return 1;
}

static void grow_task(void *ctx, size_t task, int worker) {
  grow_job *J = ctx;
  const build *B = J->B;
  const uint32_t *twin = J->twin;
  struct grow_scr *S = &J->scr[worker];
  uint32_t *region = J->region, *queue = S->queue;
  uint32_t *bcount = S->bcount, *bstamp = S->bstamp;
  uint8_t *shared = J->scr[worker].shared;
  size_t k0 = task * J->ktask, k1 = k0 + J->ktask < GROW_KEYS ? k0 + J->ktask : GROW_KEYS;
  const size_t maxv = J->maxv;
#define BC(v) (bstamp[v] == r ? bcount[v] : 0u)
#define BUMP(v, d)                                                  \
  do {                                                              \
    if (bstamp[v] != r) bstamp[v] = r, bcount[v] = 0;               \
    bcount[v] += (uint32_t)(d);                                     \
  } while (0)
#define ROOM(m)                                                     \
  do {                                                              \
    if (!grow_room(S, qt, m)) {                                     \
      J->fail = 1;                                                  \
      return;                                                       \
    }                                                               \
    queue = S->queue;                                               \
  } while (0)
#define PUSH(x) (queue[qt++] = (x))
  for (size_t ix = J->kstart[k0]; ix < J->kstart[k1]; ix++) {
    uint32_t seed = J->korder[ix];
    if (region[seed] != UINT32_MAX) continue;
    uint32_t r = seed;
    region[seed] = r;
    size_t qh = 0, qt = 0;
    size_t bsize = B->off[seed + 1] - B->off[seed];
    ROOM(bsize);
    for (size_t h = B->off[seed]; h < B->off[seed + 1]; h++) {
      BUMP(B->pv[h], 1);
      if (twin[h] != UINT32_MAX && region[twin[h]] == UINT32_MAX) PUSH(twin[h]);
    }
    while (qh < qt) {
      uint32_t q = queue[qh++];
      if (region[q] != UINT32_MAX) continue;
      size_t o = B->off[q], n = B->off[q + 1] - o, ns = 0;
      for (size_t i = 0; i < n; i++) {
        uint32_t t = twin[o + i];
        shared[i] = t != UINT32_MAX && region[t] == r;
        ns += shared[i];
      }
      if (ns == 0 || ns == n) continue;
      size_t runs = 0, s0 = 0;
      for (size_t i = 0; i < n; i++)
        if (shared[i] && !shared[i ? i - 1 : n - 1]) runs++, s0 = i;
      if (runs != 1) continue;
      if (bsize - ns + (n - ns) > maxv || bsize - ns + (n - ns) < 3) continue;
      /* vertices after the run's end vertex, up to the vertex before its start (no
         divisions: these indices stay below 2 n) */
      size_t e0 = s0 + ns - 1 < n ? s0 + ns - 1 : s0 + ns - 1 - n; /* last shared edge */
      int ok = 1;
      for (size_t i = e0 + 2 < n ? e0 + 2 : e0 + 2 - n; i != s0; i = i + 1 < n ? i + 1 : 0)
        if (BC(B->pv[o + i])) {
          ok = 0;
          break;
        }
      if (!ok) continue;
      region[q] = r;
      bsize = bsize - ns + (n - ns);
      ROOM(n);
      for (size_t i = 0; i < n; i++) {
        if (shared[i]) {
          BUMP(B->pv[o + (i + 1 < n ? i + 1 : 0)], -1);
        } else {
          BUMP(B->pv[o + i], 1);
          uint32_t t = twin[o + i];
          if (t != UINT32_MAX && region[t] == UINT32_MAX) PUSH(t);
        }
      }
    }
  }
#undef BC
#undef BUMP
#undef ROOM
#undef PUSH
}

/* Step 4 by runs of regions: each task chains its regions' boundaries into a buffer of its
 * own (per-worker vertex stamps: regions share vertices) and marks each loop place whose
 * vertex is not collinear with its neighbours; the buffers are then joined in order. A task
 * stops at its first failing region; the first one in order is the one reported. */
typedef struct loop_out {
  util_u32vec lv;
  uint8_t *fl;  /* per place: a corner of this loop */
  size_t kept;  /* places whose vertex is kept */
  uint32_t bad_r, bad_p;
  int bad;      /* 0 ok, 1 not simple, 2 not one loop, 3 out of memory */
} loop_out;

typedef struct loop_job {
  const build *B;
  const uint32_t *region, *twin, *hpoly, *hend, *rstart, *rorder;
  const uint8_t *corner;
  uint32_t nreg;
  size_t rtask;
  uint32_t *lpoly, *lvout;
  size_t *loff;
  loop_out *out;
  uint32_t **bstamp, **nextb; /* per worker */
} loop_job;

static void loop_task(void *ctx, size_t t, int worker) {
  loop_job *J = ctx;
  const build *B = J->B;
  loop_out *O = &J->out[t];
  uint32_t *bstamp = J->bstamp[worker], *nextb = J->nextb[worker];
  size_t r0 = t * J->rtask, r1 = r0 + J->rtask < J->nreg ? r0 + J->rtask : J->nreg;
  O->bad = 0;
  for (size_t rr = r0; rr < r1; rr++) {
    uint32_t r = (uint32_t)rr;
    J->loff[r] = O->lv.n;
    size_t nb = 0;
    uint32_t first = UINT32_MAX;
    for (size_t q = J->rstart[r]; q < J->rstart[r + 1]; q++) {
      uint32_t p = J->rorder[q];
      J->lpoly[r] = p;
      for (size_t h = B->off[p]; h < B->off[p + 1]; h++) {
        if (J->twin[h] != UINT32_MAX && J->region[J->twin[h]] == r) continue;
        uint32_t v = B->pv[h];
        if (bstamp[v] == r) {
          O->bad = 1, O->bad_r = r, O->bad_p = p;
          return;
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
      if (!util_u32_push(&O->lv, B->pv[h])) {
        O->bad = 3, O->bad_r = r;
        return;
      }
      cnt++;
      uint32_t v = J->hend[h];
      if (bstamp[v] != r || cnt > nb) break;
      h = nextb[v];
    } while (h != first);
    if (cnt != nb || h != first) {
      O->bad = 2, O->bad_r = r, O->bad_p = J->lpoly[r];
      return;
    }
  }
  /* corners: vertices that are not collinear with their neighbours in some loop */
  O->fl = malloc(O->lv.n + 1);
  if (!O->fl) {
    O->bad = 3, O->bad_r = (uint32_t)r0;
    return;
  }
  for (size_t rr = r0; rr < r1; rr++) {
    size_t o = J->loff[rr], n = (rr + 1 < r1 ? J->loff[rr + 1] : O->lv.n) - o;
    const uint32_t *L = O->lv.a + o;
    for (size_t i = 0; i < n; i++) {
      uint32_t a = L[i ? i - 1 : n - 1], b = L[i], c = L[i + 1 < n ? i + 1 : 0];
      O->fl[o + i] = !collinear_v(B, a, b, c);
    }
  }
}

/* the kept places of a task's regions, counted, then written from the task's prefix (loff
 * is still per task when counting, global when writing) */
static void keep_count(void *ctx, size_t t, int worker) {
  (void)worker;
  loop_job *J = ctx;
  loop_out *O = &J->out[t];
  size_t k = 0;
  for (size_t i = 0; i < O->lv.n; i++) k += J->corner[O->lv.a[i]];
  O->kept = k;
}

static void keep_write(void *ctx, size_t t, int worker) {
  (void)worker;
  loop_job *J = ctx;
  loop_out *O = &J->out[t];
  size_t r0 = t * J->rtask, r1 = r0 + J->rtask < J->nreg ? r0 + J->rtask : J->nreg;
  size_t w = O->kept;
  for (size_t r = r0; r < r1; r++) {
    size_t o = J->loff[r], e = r + 1 < r1 ? J->loff[r + 1] : O->lv.n;
    J->loff[r] = w;
    for (size_t i = o; i < e; i++)
      if (J->corner[O->lv.a[i]]) J->lvout[w++] = O->lv.a[i];
  }
}

static void free_line_job(line_job *J, util_blocks *bk, int nthr) {
  if (J->out) {
    size_t nct = (J->nparts + J->qtask - 1) / (J->qtask ? J->qtask : 1);
    for (size_t t = 0; t < nct; t++) free(J->out[t].ins.a), free(J->out[t].rec);
  }
  if (J->scr)
    for (int w = 0; w < nthr; w++) {
      line_scr *S = &J->scr[w];
      free(S->slot), free(S->nxt), free(S->tail), free(S->grp), free(S->keys);
      free(S->lp), free(S->lpt), util_blk_put(bk, S->vpos), util_blk_put(bk, S->vstamp), free(S->kk), free(S->pos), free(S->uv);
    }
  util_blk_put(bk, J->out), util_blk_put(bk, J->scr), util_blk_put(bk, J->hist), util_blk_put(bk, J->pstart);
  util_blk_put(bk, J->hend), util_blk_put(bk, J->ent), util_blk_put(bk, J->hash);
  J->out = NULL, J->scr = NULL, J->hist = J->pstart = J->hend = NULL, J->ent = NULL;
  J->hash = NULL;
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
  /* one set of threads for every pass (and the source's) */
  util_par_pool *pool = util_par_pool_new(opts.threads);
  int nthr = util_par_pool_threads(pool);

  util_blocks bk;
  memset(&bk, 0, sizeof bk);
  build Bs, *B = &Bs;
  memset(B, 0, sizeof *B);
  B->err = err;
  for (int d = 0; d < HOCT_DIR_COUNT; d++) {
    int u[3];
    hoct_dir_vector(d, u);
    int k = u[0] ? 0 : u[1] ? 1 : 2;
    B->dir_axis[d] = (uint8_t)k;
    B->dir_sign[d] = (int8_t)u[k];
  }
  hoct_status st = HOCT_OK;
  xpvec caps = {0};
  hoct_mesh *m = NULL;
  /* everything allocated below is freed at done */
  line_job LJ;
  memset(&LJ, 0, sizeof LJ);
  size_t nltasks = 0;
  twin_job TJ;
  memset(&TJ, 0, sizeof TJ);
  lsplit *rec = NULL;
  util_u32vec lv = {0};
  size_t *loff = NULL, *toff = NULL;
  uint32_t *ins = NULL, *noff = NULL, *npv = NULL, *hpoly = NULL, *hend = NULL, *twin = NULL,
           *ord = NULL, *vend = NULL, *region = NULL, *queue = NULL, *bcount = NULL,
           *bstamp = NULL, *rorder = NULL, *rstart = NULL, *lpoly = NULL,
           *uf = NULL, *newid = NULL, *src = NULL, *tri = NULL, *pkey = NULL,
           *tpoly = NULL;
  uint8_t *corner = NULL, *shared = NULL;

  if (opts.caps && !make_caps(opts.vol, opts.iso, &caps)) {
    st = NOMEM(err);
    goto done;
  }
  /* ---- 0. vertices and input polygons ---- */
  B->pcap = in->est_polys + caps.n + ntris + 2;
  B->off = util_big_alloc(B->pcap * sizeof *B->off);
  B->plane = util_big_alloc(B->pcap * sizeof *B->plane);
  B->isfree = util_big_alloc(B->pcap);
  B->axis = util_big_alloc(B->pcap);
  B->psign = util_big_alloc(B->pcap);
  B->pvcap = in->est_verts + 5 * caps.n + 3 * ntris + 16;
  B->pv = util_big_alloc(B->pvcap * sizeof *B->pv);
  if (!B->off || !B->plane || !B->isfree || !B->axis || !B->psign || !B->pv ||
      !vt_init(B, B->pvcap / 4 + 16)) {
    st = NOMEM(err);
    goto done;
  }
  B->off[0] = 0;
  {
    /* Each call's chunks get their vertex ids (in order: ids follow first appearance) in the
       side job of the next call, while the source makes the following chunks on the other
       threads. The side job reports into an error of its own: it comes first in input
       order, so its failure is the one to report. */
    add_job AJ = {B, NULL, 0, HOCT_OK};
    hoct_error aerr;
    memset(&aerr, 0, sizeof aerr);
    for (;;) {
      const mesh_chunk *ch = NULL;
      size_t nch = 0, had = AJ.nch;
      AJ.st = HOCT_OK;
      B->err = &aerr;
      st = in->next(in->ctx, pool, &ch, &nch, had ? add_chunks : NULL, &AJ, err);
      B->err = err;
      if (had && AJ.st != HOCT_OK) {
        if (err) *err = aerr;
        st = AJ.st;
        goto done;
      }
      if (st != HOCT_OK) goto done;
      AJ.ch = ch;
      AJ.nch = nch;
      if (!nch) break;
    }
  }
  const size_t npolys = B->np;
  for (size_t i = 0; i < caps.n; i++)
    if ((st = add_family(B, &caps.a[i].plane, caps.a[i].n, caps.a[i].v)) != HOCT_OK) goto done;
  for (size_t t = 0; t < ntris; t++)
    if ((st = add_free(B, t, tris[t])) != HOCT_OK) goto done;
  free(B->vkey), B->vkey = NULL;
  free(B->vid), B->vid = NULL;
  mesh_table_free(&B->slow);
  const size_t np = B->np, nv = B->nv;
  if (!(B->vsmall = util_big_alloc(nv + 1))) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t v = 0; v < nv; v++) {
    const hoct_xpoint *X = &B->X[v];
    const uint64_t lim = (uint64_t)1 << VK_BITS;
    B->vsmall[v] = X->w == 1 && (uint64_t)X->x[0] < lim && (uint64_t)X->x[1] < lim &&
                   (uint64_t)X->x[2] < lim;
  }
  size_t nh = B->off[np]; /* half-edges of the input */

  /* ---- 1. split every edge at the surface's vertices lying on it, line by line ---- */
  size_t split_vertices = 0;
  {
    LJ.B = B;
    LJ.np = np;
    LJ.ptask = np / LINE_TASKS + 1;
    nltasks = (np + LJ.ptask - 1) / LJ.ptask;
    LJ.pbits = 1;
    while (LJ.pbits < 16 && ((size_t)1 << LJ.pbits) * 256 < nh) LJ.pbits++;
    LJ.nparts = (size_t)1 << LJ.pbits;
    LJ.hist = util_blk_calloc(&bk, LINE_TASKS * LJ.nparts, sizeof *LJ.hist);
    LJ.pstart = util_blk_get(&bk, (LJ.nparts + 1) * sizeof *LJ.pstart);
    LJ.hend = util_blk_get(&bk, (nh + 1) * sizeof *LJ.hend);
    LJ.hash = util_blk_get(&bk, (nh + 1) * sizeof *LJ.hash);
    LJ.ent = util_blk_get(&bk, (nh + 1) * sizeof *LJ.ent);
    size_t nct = LJ.nparts < 256 ? LJ.nparts : 256;
    LJ.qtask = (LJ.nparts + nct - 1) / nct;
    nct = (LJ.nparts + LJ.qtask - 1) / LJ.qtask;
    LJ.out = util_blk_calloc(&bk, nct, sizeof *LJ.out);
    LJ.scr = util_blk_calloc(&bk, (size_t)nthr, sizeof *LJ.scr);
    if (!LJ.hist || !LJ.pstart || !LJ.hend || !LJ.hash || !LJ.ent || !LJ.out || !LJ.scr) {
      st = NOMEM(err);
      goto done;
    }
    for (int w = 0; w < nthr; w++)
      if (!(LJ.scr[w].vpos = util_blk_get(&bk, (nv + 1) * sizeof *LJ.scr[w].vpos)) ||
          !(LJ.scr[w].vstamp = util_blk_calloc(&bk, nv + 1, sizeof *LJ.scr[w].vstamp))) {
        st = NOMEM(err);
        goto done;
      }
    util_par_pool_run(pool, nltasks, line_count, &LJ);
    for (size_t t = 0; t < nltasks; t++)
      if (LJ.bad[t] != SIZE_MAX) {
        st = hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu repeats a vertex", LJ.bad[t]);
        goto done;
      }
    uint32_t run = 0;
    for (size_t q = 0; q < LJ.nparts; q++) {
      LJ.pstart[q] = run;
      for (size_t t = 0; t < nltasks; t++) {
        uint32_t c = LJ.hist[t * LJ.nparts + q];
        LJ.hist[t * LJ.nparts + q] = run;
        run += c;
      }
    }
    LJ.pstart[LJ.nparts] = run;
    util_par_pool_run(pool, nltasks, line_scatter, &LJ);
    util_par_pool_run(pool, nct, line_split, &LJ);
    size_t nrec = 0, nins = 0;
    for (size_t t = 0; t < nct; t++) {
      if (LJ.out[t].fail) {
        st = NOMEM(err);
        goto done;
      }
      nrec += LJ.out[t].nrec;
      nins += LJ.out[t].ins.n;
    }
    split_vertices = nins;
    rec = util_blk_get(&bk, (nrec + 1) * sizeof *rec);
    ins = util_blk_get(&bk, (nins + 1) * sizeof *ins);
    if (!rec || !ins || nh + nins >= UINT32_MAX) {
      st = NOMEM(err);
      goto done;
    }
    for (size_t t = 0, r = 0, base = 0; t < nct; t++) {
      line_out *O = &LJ.out[t];
      for (size_t i = 0; i < O->nrec; i++, r++) {
        rec[r] = O->rec[i];
        rec[r].o += (uint32_t)base;
      }
      if (O->ins.n) memcpy(ins + base, O->ins.a, O->ins.n * sizeof *ins);
      base += O->ins.n;
    }
    lsplit *rtmp = util_blk_get(&bk, (nrec + 1) * sizeof *rtmp);
    if (!rtmp) {
      st = NOMEM(err);
      goto done;
    }
    lsplit *rs = lsplit_sort(rec, rtmp, nrec, nh);
    if (rs != rec) rtmp = rec, rec = rs;
    util_blk_put(&bk, rtmp);
    /* the polygons with their split edges */
    size_t nh2 = nh + nins;
    noff = util_big_alloc((np + 1) * sizeof *noff);
    npv = util_big_alloc((nh2 + 1) * sizeof *npv);
    if (!noff || !npv) {
      st = NOMEM(err);
      goto done;
    }
    respl_job RJ = {B, rec, ins, nrec, np, np / LINE_TASKS + 1, noff, npv, {0}};
    size_t nrt = (np + RJ.ptask - 1) / RJ.ptask;
    util_par_pool_run(pool, nrt, respl_count, &RJ);
    uint32_t pos = 0;
    for (size_t t = 0; t < nrt; t++) {
      size_t c = RJ.base[t];
      RJ.base[t] = pos;
      pos += (uint32_t)c;
    }
    util_par_pool_run(pool, nrt, respl_write, &RJ);
    noff[np] = pos;
    free(B->off);
    free(B->pv);
    B->off = noff;
    B->pv = npv;
    noff = npv = NULL;
    nh = pos;
  }
  free_line_job(&LJ, &bk, nthr);

  util_blk_put(&bk, rec), rec = NULL;
  util_blk_put(&bk, ins), ins = NULL;

  /* ---- 2. half-edges and their twins ---- */
  hpoly = util_blk_get(&bk, (nh + 1) * sizeof *hpoly);
  hend = util_blk_get(&bk, (nh + 1) * sizeof *hend);
  twin = util_blk_get(&bk, (nh + 1) * sizeof *twin);
  ord = util_blk_get(&bk, (nh + 1) * sizeof *ord);
  vend = util_blk_get(&bk, (nv + 1) * sizeof *vend);
  TJ.g = util_blk_calloc(&bk, (size_t)nthr, sizeof *TJ.g);
  TJ.gcap = util_blk_calloc(&bk, (size_t)nthr, sizeof *TJ.gcap);
  if (!hpoly || !hend || !twin || !ord || !vend || !TJ.g || !TJ.gcap) {
    st = NOMEM(err);
    goto done;
  }
  {
    /* twin holds the sort keys until the twins are found */
    pkey = util_blk_get(&bk, (np + 1) * sizeof *pkey);
    if (!pkey) {
      st = NOMEM(err);
      goto done;
    }
    hedge_job HJ = {B, hpoly, hend, twin, np, np / LINE_TASKS + 1, pkey};
    util_par_pool_run(pool, (np + HJ.ptask - 1) / HJ.ptask, hedge_task, &HJ);
    if (!util_psort(pool, &bk, twin, nh, nv, vend, ord)) {
      st = NOMEM(err);
      goto done;
    }
  }
  TJ.B = B;
  TJ.hpoly = hpoly;
  TJ.hend = hend;
  TJ.vend = vend + 1; /* the end of each vertex's bucket */
  TJ.ord = ord;
  TJ.twin = twin;
  TJ.nv = nv;
  TJ.vtask = nv / LINE_TASKS + 1;
  TJ.merge = opts.merge;
  size_t ntt = (nv + TJ.vtask - 1) / TJ.vtask;
  util_par_pool_run(pool, ntt, twin_task, &TJ);
  if (TJ.fail) {
    st = NOMEM(err);
    goto done;
  }
  size_t nonmanifold = 0;
  for (size_t t = 0; t < ntt; t++) nonmanifold += TJ.nonmanifold[t];

  /* ---- 3. regions: grow disks ---- */
  region = util_blk_get(&bk, (np + 1) * sizeof *region);
  queue = util_blk_get(&bk, (nh + 1) * sizeof *queue);
  bcount = util_blk_calloc(&bk, nv + 1, sizeof *bcount);
  bstamp = util_blk_get(&bk, (nv + 1) * sizeof *bstamp);
  if (!region || !queue || !bcount || !bstamp) {
    st = NOMEM(err);
    goto done;
  }
  size_t maxpn = 0;
  for (size_t p = 0; p < np; p++)
    if (B->off[p + 1] - B->off[p] > maxpn) maxpn = B->off[p + 1] - B->off[p];
  shared = util_blk_get(&bk, maxpn + 1);
  if (!shared) {
    st = NOMEM(err);
    goto done;
  }
  for (size_t p = 0; p < np; p++) region[p] = UINT32_MAX;
  uint32_t nreg = 0;
  {
    grow_job GJ;
    memset(&GJ, 0, sizeof GJ);
    GJ.B = B, GJ.twin = twin, GJ.region = region, GJ.maxv = (size_t)maxv;
    GJ.ktask = GROW_KEYS / LINE_TASKS + 1;
    uint32_t *kstart = util_blk_get(&bk, (GROW_KEYS + 1) * sizeof *kstart);
    uint32_t *korder = util_blk_get(&bk, (np + 1) * sizeof *korder);
    GJ.scr = util_blk_calloc(&bk, (size_t)nthr, sizeof *GJ.scr);
    int ok = kstart && korder && GJ.scr && util_psort(pool, &bk, pkey, np, GROW_KEYS, kstart, korder);
    for (int w = 0; ok && w < nthr; w++) {
      struct grow_scr *S = &GJ.scr[w];
      S->queue = w ? NULL : queue;
      S->qcap = w ? 0 : nh + 1;
      S->bcount = w ? util_blk_get(&bk, (nv + 1) * sizeof *S->bcount) : bcount;
      S->bstamp = w ? util_blk_get(&bk, (nv + 1) * sizeof *S->bstamp) : bstamp;
      S->shared = w ? util_blk_get(&bk, maxpn + 1) : shared;
      ok = (S->queue || w) && S->bcount && S->bstamp && S->shared;
      if (ok) memset(S->bstamp, 0xff, (nv + 1) * sizeof *S->bstamp);
    }
    GJ.kstart = kstart, GJ.korder = korder;
    if (ok) util_par_pool_run(pool, (GROW_KEYS + GJ.ktask - 1) / GJ.ktask, grow_task, &GJ);
    for (int w = 1; w < nthr && GJ.scr; w++) {
      struct grow_scr *S = &GJ.scr[w];
      free(S->queue), util_blk_put(&bk, S->bcount), util_blk_put(&bk, S->bstamp), util_blk_put(&bk, S->shared);
    }
    util_blk_put(&bk, GJ.scr), util_blk_put(&bk, kstart), util_blk_put(&bk, korder);
    if (!ok || GJ.fail) {
      st = NOMEM(err);
      goto done;
    }
    /* regions numbered in seed order; a member's seed comes before it */
    for (size_t p = 0; p < np; p++)
      region[p] = region[p] == p ? nreg++ : region[region[p]];
  }
  util_blk_put(&bk, queue), queue = NULL;
  util_blk_put(&bk, bcount), bcount = NULL;
  util_blk_put(&bk, pkey), pkey = NULL;

  /* ---- 4. region boundaries: one simple loop each ---- */
  rstart = util_blk_calloc(&bk, (size_t)nreg + 2, sizeof *rstart);
  rorder = util_blk_get(&bk, (np + 1) * sizeof *rorder);
  loff = util_blk_get(&bk, ((size_t)nreg + 1) * sizeof *loff);
  lpoly = util_blk_get(&bk, ((size_t)nreg + 1) * sizeof *lpoly);
  corner = util_blk_calloc(&bk, nv + 1, 1);
  if (!rstart || !rorder || !loff || !lpoly || !corner ||
      !util_psort(pool, &bk, region, np, (size_t)nreg, rstart, rorder)) {
    st = NOMEM(err);
    goto done;
  }
  size_t dropped = 0;
  {
    loop_job LP;
    memset(&LP, 0, sizeof LP);
    LP.B = B, LP.region = region, LP.twin = twin, LP.hpoly = hpoly, LP.hend = hend;
    LP.rstart = rstart, LP.rorder = rorder, LP.corner = corner, LP.nreg = nreg;
    LP.rtask = nreg / LINE_TASKS + 1, LP.lpoly = lpoly, LP.loff = loff;
    size_t nlt = ((size_t)nreg + LP.rtask - 1) / LP.rtask;
    LP.out = util_blk_calloc(&bk, nlt + 1, sizeof *LP.out);
    LP.bstamp = util_blk_calloc(&bk, (size_t)nthr, sizeof *LP.bstamp);
    LP.nextb = util_blk_calloc(&bk, (size_t)nthr, sizeof *LP.nextb);
    int ok = LP.out && LP.bstamp && LP.nextb;
    for (int w = 0; ok && w < nthr; w++) {
      /* worker 0 reuses step 3's stamps */
      LP.bstamp[w] = w ? util_blk_get(&bk, (nv + 1) * sizeof **LP.bstamp) : bstamp;
      LP.nextb[w] = util_blk_get(&bk, (nv + 1) * sizeof **LP.nextb);
      ok = LP.bstamp[w] && LP.nextb[w];
      if (ok) memset(LP.bstamp[w], 0xff, (nv + 1) * sizeof **LP.bstamp);
    }
    if (ok) util_par_pool_run(pool, nlt, loop_task, &LP);
    size_t total = 0;
    for (size_t t = 0; ok && t < nlt; t++) {
      loop_out *O = &LP.out[t];
      if (O->bad == 3) ok = 0;
      else if (O->bad == 1)
        st = hoct_fail(err, HOCT_ERR_ARG, "mesh: merged region of polygon %u is not simple",
                       O->bad_p);
      else if (O->bad == 2)
        st = hoct_fail(err, HOCT_ERR_ARG,
                       "mesh: boundary of polygon %u's region is not one loop", O->bad_p);
      if (O->bad) break;
      for (size_t i = 0; i < O->lv.n; i++) corner[O->lv.a[i]] |= O->fl[i];
      total += O->lv.n;
    }
    if (ok && st == HOCT_OK) {
      util_par_pool_run(pool, nlt, keep_count, &LP);
      size_t kept = 0;
      for (size_t t = 0; t < nlt; t++) {
        size_t k = LP.out[t].kept;
        LP.out[t].kept = kept;
        kept += k;
      }
      lv.a = LP.lvout = util_blk_get(&bk, (kept + 1) * sizeof *lv.a);
      if (lv.a) {
        lv.n = kept, lv.cap = kept + 1;
        util_par_pool_run(pool, nlt, keep_write, &LP);
        loff[nreg] = kept;
        dropped = total - kept;
      } else {
        ok = 0;
      }
    }
    for (size_t t = 0; LP.out && t < nlt; t++) free(LP.out[t].lv.a), free(LP.out[t].fl);
    for (int w = 0; w < nthr && LP.bstamp; w++) {
      if (w) util_blk_put(&bk, LP.bstamp[w]);
      util_blk_put(&bk, LP.nextb[w]);
    }
    util_blk_put(&bk, LP.out), util_blk_put(&bk, LP.bstamp), util_blk_put(&bk, LP.nextb);
    if (!ok) st = NOMEM(err);
    if (st != HOCT_OK) goto done;
  }

  /* what the later steps do not need goes back for them to reuse */
  util_blk_put(&bk, twin), twin = NULL;
  util_blk_put(&bk, hpoly), hpoly = NULL;
  util_blk_put(&bk, region), region = NULL;
  util_blk_put(&bk, bstamp), bstamp = NULL;
  util_blk_put(&bk, rorder), rorder = NULL;
  util_blk_put(&bk, rstart), rstart = NULL;
  util_blk_put(&bk, corner), corner = NULL;

  /* ---- 5. ear clipping ---- */
  size_t maxn = 3;
  toff = util_blk_get(&bk, ((size_t)nreg + 1) * sizeof *toff);
  if (!toff) {
    st = NOMEM(err);
    goto done;
  }
  size_t nt = 0;
  for (uint32_t r = 0; r < nreg; r++) {
    size_t n = loff[r + 1] - loff[r];
    if (n > maxn) maxn = n;
    toff[r] = nt;
    if (n >= 3) nt += n - 2;
  }
  toff[nreg] = nt;
  tri = util_blk_get(&bk, (3 * nt + 1) * sizeof *tri);
  tpoly = util_blk_get(&bk, (nt + 1) * sizeof *tpoly);
  if (!tri || !tpoly) {
    st = NOMEM(err);
    goto done;
  }
  {
    ear_job J = {B, lv.a, loff, lpoly, toff, tri, tpoly, maxn, NULL, NULL};
    size_t bad_n = 0;
    uint32_t bad_p = 0;
    int rc = ear_all(&J, nreg, pool, &bad_n, &bad_p);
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

  /* ---- 6. pair the half-edges of the triangles; split non-manifold fans ---- */
  size_t nth = 3 * nt, nov = 0, distinct = 0;
  if (nth > nh) {
    util_blk_put(&bk, ord);
    ord = util_blk_get(&bk, (nth + 1) * sizeof *ord);
  }
  uf = util_blk_get(&bk, (nth + 1) * sizeof *uf);
  newid = util_blk_get(&bk, (nth + 1) * sizeof *newid);
  src = util_blk_get(&bk, (nth + 1) * sizeof *src);
  if (!ord || !uf || !newid || !src || !util_psort(pool, &bk, tri, nth, nv, vend, ord)) {
    st = NOMEM(err);
    goto done;
  }
  {
    /* the corners by vertex (vend: each vertex's first), their classes (uf: the smallest
       corner of each) */
    fan_job FJ;
    memset(&FJ, 0, sizeof FJ);
    FJ.B = B, FJ.tri = tri, FJ.cstart = vend, FJ.cord = ord, FJ.croot = uf, FJ.nv = nv;
    FJ.vtask = nv / LINE_TASKS + 1;
    FJ.scr = util_blk_calloc(&bk, (size_t)nthr, sizeof *FJ.scr);
    if (FJ.scr) util_par_pool_run(pool, (nv + FJ.vtask - 1) / FJ.vtask, fan_task, &FJ);
    if (FJ.scr)
      for (int w = 0; w < nthr; w++) free(FJ.scr[w].g), free(FJ.scr[w].par), free(FJ.scr[w].fan);
    util_blk_put(&bk, FJ.scr);
    if (!FJ.scr || FJ.fail) {
      st = NOMEM(err);
      goto done;
    }
    for (size_t t = 0; t < LINE_TASKS; t++) distinct += FJ.used[t];
    /* one output vertex per (vertex, umbrella) */
    root_job RJ;
    memset(&RJ, 0, sizeof RJ);
    RJ.croot = uf, RJ.tri = tri, RJ.newid = newid, RJ.src = src, RJ.nc = nth;
    RJ.ctask = nth / LINE_TASKS + 1;
    size_t nrt = (nth + RJ.ctask - 1) / RJ.ctask;
    util_par_pool_run(pool, nrt, root_count, &RJ);
    for (size_t t = 0; t < nrt; t++) {
      size_t c = RJ.cnt[t];
      RJ.cnt[t] = nov;
      nov += c;
    }
    util_par_pool_run(pool, nrt, root_number, &RJ);
  }

  /* ---- 7. the mesh ---- */
  m = util_big_calloc(1, sizeof *m);
  if (!m) {
    st = NOMEM(err);
    goto done;
  }
  m->nverts = nov;
  m->ntris = nt;
  m->npolys = nreg;
  m->verts = util_big_alloc((nov + 1) * sizeof *m->verts);
  m->tris = util_big_alloc((nt + 1) * sizeof *m->tris);
  m->tri_poly = util_big_alloc((nt + 1) * sizeof *m->tri_poly);
  m->poly_off = util_big_alloc(((size_t)nreg + 1) * sizeof *m->poly_off);
  m->poly_verts = util_big_alloc((lv.n + 1) * sizeof *m->poly_verts);
  m->poly_plane = util_big_alloc(((size_t)nreg + 1) * sizeof *m->poly_plane);
  m->poly_free = util_big_alloc((size_t)nreg + 1);
  if (!m->verts || !m->tris || !m->tri_poly || !m->poly_off || !m->poly_verts ||
      !m->poly_plane || !m->poly_free) {
    st = NOMEM(err);
    goto done;
  }
  {
    out_job OJ;
    memset(&OJ, 0, sizeof OJ);
    OJ.B = B, OJ.m = m, OJ.newid = newid, OJ.croot = uf, OJ.tri = tri, OJ.tpoly = tpoly;
    OJ.src = src, OJ.lv = lv.a, OJ.lpoly = lpoly, OJ.loff = loff, OJ.toff = toff;
    OJ.nreg = nreg, OJ.rtask = nreg / LINE_TASKS + 1, OJ.nov = nov;
    OJ.vtask = nov / LINE_TASKS + 1;
    size_t nout = (nreg + OJ.rtask - 1) / OJ.rtask, nvt = (nov + OJ.vtask - 1) / OJ.vtask;
    if (nvt > nout) nout = nvt;
    OJ.vstamp = util_blk_calloc(&bk, (size_t)nthr, sizeof *OJ.vstamp);
    OJ.vmap = util_blk_calloc(&bk, (size_t)nthr, sizeof *OJ.vmap);
    int ok = OJ.vstamp && OJ.vmap;
    for (int w = 0; ok && w < nthr; w++) {
      OJ.vstamp[w] = util_blk_get(&bk, (nv + 1) * sizeof **OJ.vstamp);
      OJ.vmap[w] = util_blk_get(&bk, (nv + 1) * sizeof **OJ.vmap);
      ok = OJ.vstamp[w] && OJ.vmap[w];
      if (ok) memset(OJ.vstamp[w], 0xff, (nv + 1) * sizeof **OJ.vstamp);
    }
    if (ok) util_par_pool_run(pool, nout, out_task, &OJ);
    for (int w = 0; w < nthr && OJ.vstamp; w++) util_blk_put(&bk, OJ.vstamp[w]), util_blk_put(&bk, OJ.vmap[w]);
    util_blk_put(&bk, OJ.vstamp), util_blk_put(&bk, OJ.vmap);
    if (!ok) {
      st = NOMEM(err);
      goto done;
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
    st = mesh_gradient_normals(m, opts.vol, err);
    if (st != HOCT_OK) goto done;
  }

done:
  util_par_pool_free(pool);
  free(caps.a);
  free_build(B);
  free_line_job(&LJ, &bk, nthr);
  if (TJ.g)
    for (int w = 0; w < nthr; w++) util_blk_put(&bk, TJ.g[w]);
  util_blk_put(&bk, TJ.g), util_blk_put(&bk, TJ.gcap);
  util_blk_put(&bk, rec), util_blk_put(&bk, ins), util_blk_put(&bk, lv.a), util_blk_put(&bk, loff), util_blk_put(&bk, toff);
  util_blk_put(&bk, noff), util_blk_put(&bk, npv), util_blk_put(&bk, hpoly), util_blk_put(&bk, hend), util_blk_put(&bk, twin), util_blk_put(&bk, ord), util_blk_put(&bk, vend);
  util_blk_put(&bk, region), util_blk_put(&bk, queue), util_blk_put(&bk, bcount), util_blk_put(&bk, bstamp), util_blk_put(&bk, rorder), util_blk_put(&bk, rstart);
  util_blk_put(&bk, lpoly), util_blk_put(&bk, uf), util_blk_put(&bk, newid), util_blk_put(&bk, src);
  util_blk_put(&bk, pkey), util_blk_put(&bk, tri), util_blk_put(&bk, tpoly), util_blk_put(&bk, corner), util_blk_put(&bk, shared);
  util_blk_done(&bk);
  if (st != HOCT_OK) {
    hoct_mesh_free(m);
    return st;
  }
  *out = m;
  return HOCT_OK;
}
