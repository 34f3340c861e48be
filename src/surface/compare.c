/* compare.c: exact comparison of polygon sets as surfaces, and their open boundary.
 *
 * A set of oriented polygons is read as a 2-chain: its boundary is the sum of its directed
 * edges. Two sets on one plane cover the same points with the same multiplicity exactly when
 * their boundaries agree, once every edge is split at every vertex (of either set) lying on it
 * and opposite edges cancel. Steps:
 *   1. collect the directed edges, keyed by plane;
 *   2. split each edge at the vertices of its plane group lying strictly inside it;
 *   3. sort the elementary edges undirected, sum their directions (+1 / -1) per set;
 *   4. compare the nets (same) or count the nets that are not in a box face (open edges).
 * Quadratic in the size of a plane group: meant for the polygons of a node or a few cells (at
 * most 64 vertices may lie inside one edge; more fails with HOCT_ERR_UNSUPPORTED). */
#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"

#include "surface/surface_internal.h"
#include "util/alloc.h"

typedef struct xedge {
  hoct_plane pl;
  hoct_xpoint a, b; /* a < b in point order */
  int dir;          /* +1: a to b, -1: b to a */
  int set;          /* 0 or 1 */
} xedge;

static int pt_cmp(const hoct_xpoint *a, const hoct_xpoint *b) {
  for (int k = 0; k < 3; k++)
    if (a->x[k] != b->x[k]) return a->x[k] < b->x[k] ? -1 : 1;
  if (a->w != b->w) return a->w < b->w ? -1 : 1;
  return 0;
}

static int edge_cmp(const void *pa, const void *pb) {
  const xedge *a = pa, *b = pb;
  int c = hoct_plane_cmp(&a->pl, &b->pl);
  if (c) return c;
  if ((c = pt_cmp(&a->a, &b->a))) return c;
  if ((c = pt_cmp(&a->b, &b->b))) return c;
  return a->set - b->set;
}

/* coordinate k of p compared with that of q: sign of p_k - q_k */
static int coord_cmp(const hoct_xpoint *p, const hoct_xpoint *q, int k) {
  __int128 l = (__int128)p->x[k] * q->w, r = (__int128)q->x[k] * p->w;
  return l < r ? -1 : l > r;
}

/* 1 when v lies on the segment a-b strictly between its ends; *axis gets the axis along
 * which the segment is longest (to order points on it) */
static int strictly_inside(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *v,
                           int *axis) {
  __int128 d[3], q[3];
  for (int k = 0; k < 3; k++) {
    d[k] = (__int128)b->x[k] * a->w - (__int128)a->x[k] * b->w;
    q[k] = (__int128)v->x[k] * a->w - (__int128)a->x[k] * v->w;
  }
  if (d[1] * q[2] - d[2] * q[1] != 0 || d[2] * q[0] - d[0] * q[2] != 0 ||
      d[0] * q[1] - d[1] * q[0] != 0)
    return 0;
  int k = 0;
  for (int c = 1; c < 3; c++) {
    __int128 ac = d[c] < 0 ? -d[c] : d[c], ak = d[k] < 0 ? -d[k] : d[k];
    if (ac > ak) k = c;
  }
  *axis = k;
  int s1 = coord_cmp(v, a, k), s2 = coord_cmp(b, v, k);
  return s1 != 0 && s1 == s2;
}

typedef struct ebuf {
  xedge *e;
  size_t n, cap;
} ebuf;

static int push(ebuf *b, const xedge *e) {
  if (b->n == b->cap) {
    size_t nc = b->cap ? 2 * b->cap : 64;
    xedge *ne = util_realloc(b->e, nc * sizeof *ne);
    if (!ne) return 0;
    b->e = ne;
    b->cap = nc;
  }
  b->e[b->n++] = *e;
  return 1;
}

static int add_edge(ebuf *b, hoct_plane pl, const hoct_xpoint *p, const hoct_xpoint *q, int set) {
  xedge e;
  e.pl = pl;
  e.set = set;
  int c = pt_cmp(p, q);
  if (c == 0) return 1; /* zero length: nothing */
  e.a = c < 0 ? *p : *q;
  e.b = c < 0 ? *q : *p;
  e.dir = c < 0 ? 1 : -1;
  return push(b, &e);
}

static hoct_plane any_plane(void) {
  hoct_plane p;
  memset(&p, 0, sizeof p);
  return p;
}

typedef struct sortpt {
  hoct_xpoint p;
  int axis;
} sortpt;
static int sortpt_cmp(const void *pa, const void *pb) {
  const sortpt *a = pa, *b = pb;
  return coord_cmp(&a->p, &b->p, a->axis);
}

/* Steps 1-3: the net elementary edges of both sets. by_plane: group by plane (same) or all
 * together (open edges). */
static hoct_status nets(const hoct_xpolygon *s0, size_t n0, const hoct_xpolygon *s1, size_t n1,
                        int by_plane, ebuf *out, hoct_error *err) {
  ebuf raw = {0}, split = {0};
  hoct_status st = HOCT_OK;
  for (int set = 0; set < 2; set++) { /* step 1 */
    const hoct_xpolygon *s = set ? s1 : s0;
    size_t n = set ? n1 : n0;
    for (size_t i = 0; i < n; i++)
      for (int k = 0; k < s[i].n; k++)
        if (!add_edge(&raw, by_plane ? s[i].plane : any_plane(), &s[i].v[k],
                      &s[i].v[(k + 1) % s[i].n], set))
          goto nomem;
  }
  if (raw.n) qsort(raw.e, raw.n, sizeof *raw.e, edge_cmp);
  for (size_t g0 = 0; g0 < raw.n;) { /* step 2, one plane group at a time */
    size_t g1 = g0 + 1;
    while (g1 < raw.n && hoct_plane_cmp(&raw.e[g1].pl, &raw.e[g0].pl) == 0) g1++;
    for (size_t i = g0; i < g1; i++) {
      sortpt cut[64];
      int nc = 0;
      for (size_t j = g0; j < g1; j++) {
        for (int end = 0; end < 2; end++) {
          const hoct_xpoint *v = end ? &raw.e[j].b : &raw.e[j].a;
          int axis, dup = 0;
          if (!strictly_inside(&raw.e[i].a, &raw.e[i].b, v, &axis)) continue;
          for (int c = 0; c < nc && !dup; c++) dup = hoct_xpoint_eq(&cut[c].p, v);
          if (dup) continue;
          if (nc == 64) {
            st = hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                           "polygon comparison: more than 64 vertices on one edge");
            goto done;
          }
          cut[nc].p = *v, cut[nc].axis = axis, nc++;
        }
      }
      if (nc) qsort(cut, (size_t)nc, sizeof *cut, sortpt_cmp);
      hoct_xpoint prev = raw.e[i].a;
      for (int c = 0; c <= nc; c++) {
        const hoct_xpoint *nx = c < nc ? &cut[c].p : &raw.e[i].b;
        xedge e = raw.e[i];
        int o = pt_cmp(&prev, nx);
        e.a = o < 0 ? prev : *nx;
        e.b = o < 0 ? *nx : prev;
        e.dir = o < 0 ? raw.e[i].dir : -raw.e[i].dir;
        if (!push(&split, &e)) goto nomem;
        prev = *nx;
      }
    }
    g0 = g1;
  }
  if (split.n) qsort(split.e, split.n, sizeof *split.e, edge_cmp); /* step 3 */
  out->n = 0;
  for (size_t i = 0; i < split.n;) {
    size_t j = i;
    int sum = 0;
    while (j < split.n && edge_cmp(&split.e[j], &split.e[i]) == 0) sum += split.e[j++].dir;
    if (sum != 0) {
      xedge e = split.e[i];
      e.dir = sum;
      if (!push(out, &e)) goto nomem;
    }
    i = j;
  }
  goto done;
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "polygon comparison: out of memory");
done:
  free(raw.e);
  free(split.e);
  return st;
}

hoct_status hoct_xpolygons_same(const hoct_xpolygon *a, size_t na, const hoct_xpolygon *b,
                                size_t nb, int *same, hoct_error *err) {
  ebuf net = {0};
  *same = 0;
  hoct_status st = nets(a, na, b, nb, 1, &net, err);
  if (st != HOCT_OK) return st;
  /* step 4: net is sorted by (plane, a, b, set): each set-0 entry must be followed by the
   * equal set-1 entry with the same multiplicity, and nothing else may remain */
  int ok = 1;
  for (size_t i = 0; i < net.n && ok;) {
    if (i + 1 < net.n && net.e[i].set == 0 && net.e[i + 1].set == 1 &&
        hoct_plane_cmp(&net.e[i].pl, &net.e[i + 1].pl) == 0 &&
        hoct_xpoint_eq(&net.e[i].a, &net.e[i + 1].a) &&
        hoct_xpoint_eq(&net.e[i].b, &net.e[i + 1].b) && net.e[i].dir == net.e[i + 1].dir)
      i += 2;
    else
      ok = 0;
  }
  *same = ok;
  free(net.e);
  return HOCT_OK;
}

hoct_status hoct_xpolygons_open_edges(const hoct_xpolygon *p, size_t n, const int64_t lo[3],
                                      int64_t cells, size_t *open_edges, hoct_error *err) {
  ebuf net = {0};
  *open_edges = 0;
  hoct_status st = nets(p, n, NULL, 0, 0, &net, err);
  if (st != HOCT_OK) return st;
  for (size_t i = 0; i < net.n; i++) {
    int in_face = 0;
    for (int k = 0; k < 3 && !in_face; k++) {
      int64_t bound[2] = {lo[k], lo[k] + 2 * cells};
      for (int s = 0; s < 2; s++)
        if ((__int128)net.e[i].a.x[k] == (__int128)bound[s] * net.e[i].a.w &&
            (__int128)net.e[i].b.x[k] == (__int128)bound[s] * net.e[i].b.w)
          in_face = 1;
    }
    if (!in_face) (*open_edges)++;
  }
  free(net.e);
  return HOCT_OK;
}
