/* Step 1 of hoct_mesh_build, after the caps (caps.c): the input. The source's family-plane
 * polygons, checked, then the caps, then the free triangles, each with its plane, its
 * projection and the ids of its vertices, given in order of first appearance (the order is
 * part of the output). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"

/* Vertices with integer coordinates (w = 1) in [0, 2^21), every sample point and edge
 * midpoint of a volume up to a million samples a side, are keyed by one packed word in a
 * table of their own; the others by their four words in a mesh_table. The key sets are
 * disjoint and the ids shared, in order of first appearance, as with one table. */
#define VK_EMPTY MESH_VK_NONE
#define VK_MUL 0x9e3779b97f4a7c15ULL

/* the input's own state: the vertex tables (freed when the input is read) */
typedef struct input {
  mesh_state *B;
  hoct_error *err; /* where this part reports (the side job has an error of its own) */
  uint64_t *vkey;  /* packed keys, VK_EMPTY in free slots */
  uint32_t *vid;
  size_t vmask, nfast;
  int vshift;
  mesh_table slow;
  uint32_t *slow_id;
  size_t slow_cap;
  uint8_t dir_axis[HOCT_DIR_COUNT]; /* per plane family: the dropped axis, and the sign of */
  int8_t dir_sign[HOCT_DIR_COUNT];  /* the direction's component along it */
} input;

static int vt_init(input *I, size_t expect) {
  mesh_state *B = I->B;
  size_t n = 1024;
  int bits = 10;
  while (n < 2 * expect) n *= 2, bits++;
  I->vkey = util_big_alloc(n * sizeof *I->vkey);
  I->vid = util_big_alloc(n * sizeof *I->vid);
  B->xcap = expect + 16;
  B->X = util_big_alloc(B->xcap * sizeof *B->X);
  if (!I->vkey || !I->vid || !B->X || !mesh_table_init(&I->slow, 4, 16)) return 0;
  memset(I->vkey, 0xff, n * sizeof *I->vkey);
  I->vmask = n - 1;
  I->vshift = 64 - bits;
  return 1;
}

static void vt_free(input *I) {
  free(I->vkey), I->vkey = NULL;
  free(I->vid), I->vid = NULL;
  mesh_table_free(&I->slow);
  free(I->slow_id), I->slow_id = NULL;
}

static int vt_grow(input *I) {
  size_t n = 2 * (I->vmask + 1);
  int shift = I->vshift - 1;
  uint64_t *k = util_big_alloc(n * sizeof *k);
  uint32_t *id = util_big_alloc(n * sizeof *id);
  if (!k || !id) {
    free(k), free(id);
    return 0;
  }
  memset(k, 0xff, n * sizeof *k);
  for (size_t j = 0; j <= I->vmask; j++) {
    uint64_t key = I->vkey[j];
    if (key == VK_EMPTY) continue;
    size_t i = (size_t)((key * VK_MUL) >> shift);
    while (k[i] != VK_EMPTY) i = (i + 1) & (n - 1);
    k[i] = key;
    id[i] = I->vid[j];
  }
  free(I->vkey), free(I->vid);
  I->vkey = k;
  I->vid = id;
  I->vmask = n - 1;
  I->vshift = shift;
  return 1;
}

static int push_x(mesh_state *B, const hoct_xpoint *p) {
  if (B->nv >= UINT32_MAX - 1) return 0;
  hoct_xpoint *x = util_grow(B->X, &B->xcap, B->nv + 1, sizeof *x, 4096);
  if (!x) return 0;
  B->X = x;
  B->X[B->nv++] = *p;
  return 1;
}

/* The id of point p, k its mesh_vkey (a new one is the next number); -1 when out of memory. */
static inline int64_t vertex_id_k(input *I, const hoct_xpoint *p, uint64_t k) {
  mesh_state *B = I->B;
  if (k != VK_EMPTY) {
    size_t i = (size_t)((k * VK_MUL) >> I->vshift);
    for (;;) {
      uint64_t s = I->vkey[i];
      if (s == k) return I->vid[i];
      if (s == VK_EMPTY) break;
      i = (i + 1) & I->vmask;
    }
    uint32_t id = (uint32_t)B->nv;
    if (!push_x(B, p)) return -1;
    I->vkey[i] = k;
    I->vid[i] = id;
    if (2 * ++I->nfast > I->vmask + 1 && !vt_grow(I)) return -1;
    return id;
  }
  int64_t k4[4] = {p->x[0], p->x[1], p->x[2], p->w};
  int added;
  int64_t l = mesh_table_insert(&I->slow, k4, &added);
  if (l < 0) return -1;
  if (added) {
    uint32_t *a = util_grow(I->slow_id, &I->slow_cap, (size_t)l + 1, sizeof *a, 256);
    if (!a) return -1;
    I->slow_id = a;
    I->slow_id[l] = (uint32_t)B->nv;
    if (!push_x(B, p)) return -1;
  }
  return I->slow_id[l];
}

static int64_t vertex_id(input *I, const hoct_xpoint *p) {
  return vertex_id_k(I, p, mesh_vkey(p));
}

/* room for polygons B->np .. B->np + m - 1 and their n vertex ids; 0 when out of memory */
static int reserve_polys(mesh_state *B, size_t m, size_t n) {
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

static int reserve_poly(mesh_state *B, size_t n) { return reserve_polys(B, 1, n); }

/* ids of a polygon's vertices, appended; the polygon is then B->np - 1. 0: out of memory */
static int add_ids(input *I, const hoct_xpoint *pts, int n) {
  mesh_state *B = I->B;
  uint32_t pos = B->off[B->np];
  for (int i = 0; i < n; i++) {
    int64_t id = vertex_id(I, &pts[i]);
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

/* A polygon that passed mesh_family_ok (room reserved): its plane and projection and its
 * vertex ids (vk: their keys, or NULL). 0: out of memory */
static int add_checked(input *I, const hoct_plane *pl, int n, const hoct_xpoint *pts,
                       const uint64_t *vk) {
  mesh_state *B = I->B;
  size_t p = B->np;
  B->plane[p] = *pl;
  B->isfree[p] = 0;
  B->axis[p] = I->dir_axis[pl->dir];
  B->psign[p] = (int8_t)(I->dir_sign[pl->dir] * pl->sign > 0 ? 1 : -1);
  uint32_t pos = B->off[p];
  for (int i = 0; i < n; i++) {
    int64_t id = vertex_id_k(I, &pts[i], vk ? vk[i] : mesh_vkey(&pts[i]));
    if (id < 0) return 0;
    B->pv[pos++] = (uint32_t)id;
  }
  B->off[++B->np] = pos;
  return 1;
}

/* Family-plane polygon B->np: the checks, its plane and projection, its vertices. */
static hoct_status add_family(input *I, const hoct_plane *pl, int n, const hoct_xpoint *pts) {
  mesh_state *B = I->B;
  size_t p = B->np;
  if (n < 3 || n > HOCT_XPOLYGON_MAX)
    return hoct_fail(I->err, HOCT_ERR_ARG, "mesh: polygon %zu has %d vertices", p, n);
  if (!reserve_poly(B, (size_t)n)) return MESH_NOMEM(I->err);
  if (pl->dir >= HOCT_DIR_COUNT || (pl->sign != 1 && pl->sign != -1))
    return hoct_fail(I->err, HOCT_ERR_ARG, "mesh: polygon %zu has a bad plane", p);
  B->plane[p] = *pl;
  B->isfree[p] = 0;
  int u[3];
  hoct_dir_vector(pl->dir, u);
  int k = u[0] ? 0 : u[1] ? 1 : 2;
  B->axis[p] = (uint8_t)k;
  B->psign[p] = (int8_t)(u[k] * pl->sign > 0 ? 1 : -1);
  for (int i = 0; i < n; i++)
    if (!on_family_plane(pl, u, &pts[i]))
      return hoct_fail(I->err, HOCT_ERR_ARG, "mesh: polygon %zu: vertex %d is not on its plane",
                       p, i);
  return add_ids(I, pts, n) ? HOCT_OK : MESH_NOMEM(I->err);
}

/* Free triangle t (polygon B->np). */
static hoct_status add_free(input *I, size_t t, const hoct_xpoint pts[3]) {
  mesh_state *B = I->B;
  size_t p = B->np;
  if (!reserve_poly(B, 3)) return MESH_NOMEM(I->err);
  B->isfree[p] = 1;
  for (int i = 0; i < 3; i++)
    if (pts[i].w <= 0)
      return hoct_fail(I->err, HOCT_ERR_ARG, "mesh: free triangle %zu: w <= 0", t);
  mesh_i128 nn[3];
  mesh_cross(&pts[0], &pts[1], &pts[2], nn);
  int k = 0;
  double best = -1;
  for (int c = 0; c < 3; c++) {
    double a = fabs((double)nn[c]);
    if (nn[c] != 0 && a > best) best = a, k = c;
  }
  if (best < 0) return hoct_fail(I->err, HOCT_ERR_ARG, "mesh: free triangle %zu is degenerate", t);
  B->axis[p] = (uint8_t)k;
  B->psign[p] = (int8_t)(nn[k] > 0 ? 1 : -1);
  memset(&B->plane[p], 0, sizeof B->plane[p]);
  B->plane[p].dir = 255;
  return add_ids(I, pts, 3) ? HOCT_OK : MESH_NOMEM(I->err);
}

/* A source's chunks, in order; a side job of the source's next call. */
typedef struct add_job {
  input *I;
  const mesh_chunk *ch;
  size_t nch;
  hoct_status st;
} add_job;

static void add_chunks(void *ctx) {
  add_job *J = ctx;
  input *I = J->I;
  mesh_state *B = I->B;
  for (size_t c = 0; c < J->nch; c++) {
    const mesh_chunk *C = &J->ch[c];
    const hoct_xpoint *pts = C->pts;
    size_t i = 0;
    if (!C->polys && C->nchecked) {
      /* checked where the chunk was made: room for all at once, ids from the keys given */
      size_t npts = 0;
      for (size_t q = 0; q < C->nchecked; q++) npts += C->nv[q];
      if (!reserve_polys(B, C->nchecked, npts)) {
        J->st = MESH_NOMEM(I->err);
        return;
      }
      const uint64_t *vk = C->vk;
      for (; i < C->nchecked; i++) {
        if (!add_checked(I, &C->plane[i], C->nv[i], pts, vk)) {
          J->st = MESH_NOMEM(I->err);
          return;
        }
        pts += C->nv[i];
        if (vk) vk += C->nv[i];
      }
    }
    for (; i < C->n; i++) {
      if (C->polys) {
        J->st = add_family(I, &C->polys[i].plane, C->polys[i].n, C->polys[i].v);
      } else {
        J->st = add_family(I, &C->plane[i], C->nv[i], pts);
        pts += C->nv[i];
      }
      if (J->st != HOCT_OK) return;
    }
  }
}

static hoct_status read_input(input *I, const mesh_source *in, const hoct_xpolygon *caps,
                              size_t ncaps, const hoct_xpoint (*tris)[3], size_t ntris) {
  mesh_state *B = I->B;
  hoct_error *err = B->err;
  hoct_status st;
  for (int d = 0; d < HOCT_DIR_COUNT; d++) {
    int u[3];
    hoct_dir_vector(d, u);
    int k = u[0] ? 0 : u[1] ? 1 : 2;
    I->dir_axis[d] = (uint8_t)k;
    I->dir_sign[d] = (int8_t)u[k];
  }
  B->pcap = in->est_polys + ncaps + ntris + 2;
  B->off = util_big_alloc(B->pcap * sizeof *B->off);
  B->plane = util_big_alloc(B->pcap * sizeof *B->plane);
  B->isfree = util_big_alloc(B->pcap);
  B->axis = util_big_alloc(B->pcap);
  B->psign = util_big_alloc(B->pcap);
  B->pvcap = in->est_verts + 5 * ncaps + 3 * ntris + 16;
  B->pv = util_big_alloc(B->pvcap * sizeof *B->pv);
  if (!B->off || !B->plane || !B->isfree || !B->axis || !B->psign || !B->pv ||
      !vt_init(I, B->pvcap / 4 + 16))
    return MESH_NOMEM(err);
  B->off[0] = 0;
  /* Each call's chunks get their vertex ids (in order: ids follow first appearance) in the
     side job of the next call, while the source makes the following chunks on the other
     threads. The side job reports into an error of its own: it comes first in input
     order, so its failure is the one to report. */
  add_job AJ = {I, NULL, 0, HOCT_OK};
  hoct_error aerr;
  memset(&aerr, 0, sizeof aerr);
  for (;;) {
    const mesh_chunk *ch = NULL;
    size_t nch = 0, had = AJ.nch;
    AJ.st = HOCT_OK;
    I->err = &aerr;
    st = in->next(in->ctx, B->pool, &ch, &nch, had ? add_chunks : NULL, &AJ, err);
    I->err = err;
    if (had && AJ.st != HOCT_OK) {
      if (err) *err = aerr;
      return AJ.st;
    }
    if (st != HOCT_OK) return st;
    AJ.ch = ch;
    AJ.nch = nch;
    if (!nch) break;
  }
  B->info.in_polygons = B->np;
  B->info.cap_polygons = ncaps;
  B->info.in_triangles = ntris;
  for (size_t i = 0; i < ncaps; i++)
    if ((st = add_family(I, &caps[i].plane, caps[i].n, caps[i].v)) != HOCT_OK) return st;
  for (size_t t = 0; t < ntris; t++)
    if ((st = add_free(I, t, tris[t])) != HOCT_OK) return st;
  return HOCT_OK;
}

hoct_status mesh_input(mesh_state *B, const mesh_source *in, const hoct_xpolygon *caps,
                       size_t ncaps, const hoct_xpoint (*tris)[3], size_t ntris) {
  input I;
  memset(&I, 0, sizeof I);
  I.B = B;
  I.err = B->err;
  hoct_status st = read_input(&I, in, caps, ncaps, tris, ntris);
  vt_free(&I);
  if (st != HOCT_OK) return st;
  const size_t nv = B->nv;
  if (!(B->vsmall = util_big_alloc(nv + 1))) return MESH_NOMEM(B->err);
  for (size_t v = 0; v < nv; v++) {
    const hoct_xpoint *X = &B->X[v];
    const uint64_t lim = (uint64_t)1 << MESH_VK_BITS;
    B->vsmall[v] = X->w == 1 && (uint64_t)X->x[0] < lim && (uint64_t)X->x[1] < lim &&
                   (uint64_t)X->x[2] < lim;
  }
  B->nh = B->off[B->np];
  return HOCT_OK;
}
