/* Cut selection: the paper's top-down rule, and the budgeted cut (exact reference and the
 * shipped greedy). Based on: Boada 2004, section 5.2; docs/multiresolution.md.
 *
 * Per node n and representation p (0 <= p <= depth - level):
 *   w(n, p) = Imp(n) * E(n, p),  E = max(e_p(n), u_build)
 *   bytes(n, p) = product over axes of (lattice points + 2b) * sample size; it grows with p,
 *   so the cheapest representation meeting a threshold is the smallest p that meets it.
 *
 * The minimum-bytes programme for a threshold tau (ALGO DP):
 *   cost(n) = min(own(n), sum over children c of cost(c)),
 *   own(n)  = bytes(n, p) for the smallest fitting p with w(n, p) <= tau (else infinite).
 * It is exact over all cuts, and cost is non-increasing in tau. Pruning, which keeps it
 * exact: (1) every child costs at least its p = 0 brick, so when own(n) <= that lower bound
 * the children are not visited; (2) branch and bound: the children are only explored while
 * their running sum can still beat own(n) and the caller's limit.
 * Texel bytes are not monotone along a root-to-leaf path (eight children with borders can
 * cost more than their parent, or less when they may be coarser), hence the programme.
 *
 * Exact reference (ALGO EXACT): the smallest tau (searched over the bit patterns of
 * non-negative doubles, which order like the values; 63 steps) with cost(root) <= B; the
 * answer is a candidate value w(n, p) because cost only changes there.
 * Sweep (ALGO SWEEP, shipped): the same programme kept up to date while tau falls through
 * the candidate values in decreasing order. Each materialised node holds own, the sum of its
 * children's costs and cost = min(own, sum); its one event is w of its current option. At an
 * event the node moves to its next option (or to none), its children are materialised when
 * own first exceeds their lower bound (before that they cannot matter), and the change of
 * cost is propagated to the ancestors. After all events of a value V, cost(root) > B means
 * V is the optimum (feasible at V, not below): exact, like EXACT, in one pass over the
 * options that matter instead of 63 passes over the tree.
 */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cut/cut_internal.h"
#include "util/alloc.h"

#define INF INT64_MAX

typedef struct nd {
  int level;
  int64_t i, j, k;
} nd;

static double node_E(const cut_ctx *c, const nd *n, int p) {
  double e = hoct_tree_node_error(c->t, n->level, n->i, n->j, n->k, p);
  return e > c->u ? e : c->u;
}

/* Bytes of n's brick at p, or INF when it does not fit the capacity. */
static int64_t brick_bytes(const cut_ctx *c, const int64_t box[6], int level, int p,
                           int64_t tex[3]) {
  int64_t sp = (int64_t)1 << (c->L - level - p), bytes = (int64_t)c->ts;
  for (int a = 0; a < 3; a++) {
    int64_t t = cut_lattice(box[a], box[a + 3], sp) + 2 * c->b;
    if (t > c->N) return INF;
    if (tex) tex[a] = t;
    bytes *= t;
  }
  return bytes;
}

/* The cheapest own representation with w <= tau: its bytes (INF when none), p and w. */
static int64_t best_own(const cut_ctx *c, const nd *n, double tau, int *pp, double *ww) {
  int64_t box[6];
  cut_node_box(c, n->level, n->i, n->j, n->k, box);
  double imp = cut_ctx_imp(c, n->level, n->i, n->j, n->k);
  if (imp * c->u > tau) return INF; /* no representation beats the floor */
  for (int p = 0; p <= c->L - n->level; p++) {
    int64_t by = brick_bytes(c, box, n->level, p, NULL);
    if (by == INF) return INF; /* larger p are larger bricks */
    double w = imp * node_E(c, n, p);
    if (w <= tau) {
      if (pp) *pp = p;
      if (ww) *ww = w;
      return by;
    }
  }
  return INF;
}

static int children(const cut_ctx *c, const nd *n, nd out[8]) {
  int m = 0, l = n->level + 1;
  for (int q = 0; q < 8; q++) {
    int64_t i = 2 * n->i + (q & 1), j = 2 * n->j + (q >> 1 & 1), k = 2 * n->k + (q >> 2);
    if (i < c->ln[l][0] && j < c->ln[l][1] && k < c->ln[l][2]) out[m++] = (nd){l, i, j, k};
  }
  return m;
}

static int64_t min_child_bytes(const cut_ctx *c) {
  int64_t t = 2 + 2 * (int64_t)c->b;
  return t * t * t * (int64_t)c->ts;
}

/* ALGO DP: exact when the result is <= limit; otherwise some value > limit. */
static int64_t dp(const cut_ctx *c, const nd *n, double tau, int64_t limit) {
  int64_t own = best_own(c, n, tau, NULL, NULL);
  if (n->level >= c->Lc) return own;
  nd ch[8];
  int m = children(c, n, ch);
  int64_t lb1 = min_child_bytes(c), lb = m * lb1;
  if (own <= lb) return own;
  int64_t cap = own - 1 < limit ? own - 1 : limit;
  if (lb > cap) return own;
  int64_t sum = 0;
  for (int q = 0; q < m; q++) {
    int64_t rest = (int64_t)(m - q - 1) * lb1;
    int64_t r = dp(c, &ch[q], tau, cap - sum - rest);
    if (r == INF || r > cap - sum - rest) return own;
    sum += r;
  }
  return sum;
}

/* ---- the cut under construction ------------------------------------------------------- */

typedef struct ent {
  nd n;
  int p;
  int64_t bytes;
  double w;
  int alive;
  uint64_t key[2]; /* Morton order, for the output */
} ent;

typedef struct pool {
  ent *e;
  int64_t n, cap;
} pool;

static hoct_status pool_add(pool *P, const cut_ctx *c, const nd *n, int p,
                            int64_t *out, hoct_error *err) {
  if (P->n == P->cap) {
    int64_t nc = P->cap ? 2 * P->cap : 256;
    ent *e = util_realloc(P->e, (size_t)nc * sizeof *e);
    if (!e) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory (cut of %lld nodes)",
                             (long long)nc);
    P->e = e;
    P->cap = nc;
  }
  ent *x = &P->e[P->n];
  x->n = *n;
  x->p = p;
  int64_t box[6];
  cut_node_box(c, n->level, n->i, n->j, n->k, box);
  x->bytes = brick_bytes(c, box, n->level, p, NULL);
  x->w = cut_ctx_imp(c, n->level, n->i, n->j, n->k) * node_E(c, n, p);
  x->alive = 1;
  if (out) *out = P->n;
  P->n++;
  return HOCT_OK;
}

/* Materialises the programme's solution for n at tau (which must be finite). */
static hoct_status emit(const cut_ctx *c, const nd *n, double tau, pool *P,
                        hoct_error *err) {
  int p = 0;
  int64_t own = best_own(c, n, tau, &p, NULL), sum = INF;
  nd ch[8];
  int m = 0;
  if (n->level < c->Lc && own > (m = children(c, n, ch)) * min_child_bytes(c)) {
    sum = 0;
    for (int q = 0; q < m && sum != INF; q++) {
      int64_t r = dp(c, &ch[q], tau, own == INF ? INF - 1 : own - sum);
      sum = r == INF || (own != INF && sum + r >= own) ? INF : sum + r;
    }
  }
  if (own <= sum) {
    if (own == INF) return hoct_fail(err, HOCT_ERR_ARG, "internal: no cut at this threshold");
    return pool_add(P, c, n, p, NULL, err);
  }
  for (int q = 0; q < m; q++) {
    hoct_status st = emit(c, &ch[q], tau, P, err);
    if (st) return st;
  }
  return HOCT_OK;
}

/* The coarsest representation of n within the paper's e* (Imp-weighted tolerance). */
static int paper_p(const cut_ctx *c, const nd *n, double *imp_out) {
  double imp = cut_ctx_imp(c, n->level, n->i, n->j, n->k);
  double tol = imp * c->uf + (1 - imp) * c->uc;
  int p = 0;
  while (p < c->L - n->level && node_E(c, n, p) > tol) p++;
  if (imp_out) *imp_out = imp;
  return p;
}

/* The paper: top-down, join when the optimal representation fits, else descend. Imp is one
 * number per node, so a large node that meets the focus would carry the focus's resolution
 * over all of its extent (with the default 256 brick, a whole 128^3 octant): a node that fits
 * is also split when a child is less important than it and would be represented coarser
 * (child level + its p below node level + p). Without a focus every Imp is 1 and nothing
 * changes. */
static hoct_status paper(const cut_ctx *c, const nd *n, pool *P, hoct_error *err) {
  double imp;
  int p = paper_p(c, n, &imp);
  int64_t box[6];
  cut_node_box(c, n->level, n->i, n->j, n->k, box);
  nd ch[8];
  int m = 0;
  if (brick_bytes(c, box, n->level, p, NULL) != INF || n->level >= c->Lc) {
    int split = 0;
    if (c->foc.have_focus && n->level < c->Lc) {
      m = children(c, n, ch);
      for (int q = 0; q < m && !split; q++) {
        double ci;
        int cp = paper_p(c, &ch[q], &ci);
        split = ci < imp && cp + 1 < p;
      }
    }
    if (!split) return pool_add(P, c, n, p, NULL, err);
  } else {
    m = children(c, n, ch);
  }
  for (int q = 0; q < m; q++) {
    hoct_status st = paper(c, &ch[q], P, err);
    if (st) return st;
  }
  return HOCT_OK;
}

static uint64_t dbits(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return b;
}
static double bitsd(uint64_t b) {
  double x;
  memcpy(&x, &b, sizeof x);
  return x;
}

/* Octree (depth-first) order: the nodes of a cut are disjoint, so sorting them by the
 * Morton code of their first leaf cell (3 x depth bits, up to 120: two words) gives it. */
static void morton_key(ent *e, int L) {
  uint64_t c[3] = {(uint64_t)e->n.i << (L - e->n.level), (uint64_t)e->n.j << (L - e->n.level),
                   (uint64_t)e->n.k << (L - e->n.level)};
  uint64_t hi = 0, lo = 0;
  for (int bit = L - 1; bit >= 0; bit--)
    for (int a = 2; a >= 0; a--) {
      hi = hi << 1 | lo >> 63;
      lo = lo << 1 | (c[a] >> bit & 1);
    }
  e->key[0] = hi;
  e->key[1] = lo;
}

static int cmp_morton(const void *pa, const void *pb) {
  const ent *a = pa, *b = pb;
  for (int q = 0; q < 2; q++)
    if (a->key[q] != b->key[q]) return a->key[q] < b->key[q] ? -1 : 1;
  return 0;
}

static void sort_morton(ent *e, int64_t n, int L) {
  for (int64_t q = 0; q < n; q++) morton_key(&e[q], L);
  if (n > 1) qsort(e, (size_t)n, sizeof *e, cmp_morton);
}

static hoct_status finish(const cut_ctx *c, pool *P, hoct_cut *cut, hoct_error *err) {
  int64_t m = 0;
  for (int64_t q = 0; q < P->n; q++)
    if (P->e[q].alive) P->e[m++] = P->e[q];
  sort_morton(P->e, m, c->L);
  cut->nodes = util_calloc(m ? (size_t)m : 1, sizeof *cut->nodes);
  if (!cut->nodes) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  cut->count = m;
  for (int64_t q = 0; q < m; q++) {
    const ent *e = &P->e[q];
    hoct_cut_node *o = &cut->nodes[q];
    o->level = e->n.level;
    o->i = e->n.i;
    o->j = e->n.j;
    o->k = e->n.k;
    o->p = e->p;
    cut_node_box(c, o->level, o->i, o->j, o->k, o->box);
    o->stride = (int64_t)1 << (c->L - o->level - o->p);
    o->bytes = brick_bytes(c, o->box, o->level, o->p, o->texels);
    o->imp = cut_ctx_imp(c, o->level, o->i, o->j, o->k);
    o->error = node_E(c, &e->n, o->p);
    o->tolerated = o->imp * c->uf + (1 - o->imp) * c->uc;
    cut->bytes += o->bytes;
    cut->texels += o->texels[0] * o->texels[1] * o->texels[2];
    if (o->error > cut->max_error) cut->max_error = o->error;
    if (o->imp * o->error > cut->max_weighted) cut->max_weighted = o->imp * o->error;
    if (o->error > o->tolerated) cut->over_tolerance++;
  }
  return HOCT_OK;
}

/* ---- ALGO SWEEP ---------------------------------------------------------------------- */

typedef struct srec {
  nd n;
  int p;            /* current option; -1: none */
  int kids;         /* children materialised */
  int nkids;
  int64_t own;      /* bytes of the current option, INF when none */
  int64_t sum;      /* finite children's costs */
  int ninf;         /* children with infinite cost */
  int64_t cost;
  double imp, w;    /* w of the current option */
  int64_t parent;   /* record index, -1 for the root */
} srec;

typedef struct sweeper {
  const cut_ctx *c;
  srec *r;
  int64_t n, cap;
  int64_t *heap, hn, hcap; /* max-heap of record indices on w */
  hoct_error *err;
} sweeper;

static int sw_heap_push(sweeper *S, int64_t id) {
  if (S->hn == S->hcap) {
    int64_t nc = S->hcap ? 2 * S->hcap : 1024;
    int64_t *h = util_realloc(S->heap, (size_t)nc * sizeof *h);
    if (!h) return 0;
    S->heap = h;
    S->hcap = nc;
  }
  int64_t i = S->hn++;
  S->heap[i] = id;
  while (i > 0) {
    int64_t up = (i - 1) / 2;
    if (S->r[S->heap[up]].w >= S->r[S->heap[i]].w) break;
    int64_t t = S->heap[up]; S->heap[up] = S->heap[i]; S->heap[i] = t;
    i = up;
  }
  return 1;
}

static void sw_heap_pop(sweeper *S) {
  S->heap[0] = S->heap[--S->hn];
  int64_t i = 0;
  for (;;) {
    int64_t l = 2 * i + 1, rr = l + 1, m = i;
    if (l < S->hn && S->r[S->heap[l]].w > S->r[S->heap[m]].w) m = l;
    if (rr < S->hn && S->r[S->heap[rr]].w > S->r[S->heap[m]].w) m = rr;
    if (m == i) break;
    int64_t t = S->heap[m]; S->heap[m] = S->heap[i]; S->heap[i] = t;
    i = m;
  }
}

/* The smallest option p >= from with w <= tau: sets own, p, w. */
static void sw_option(const cut_ctx *c, srec *x, int from, double tau) {
  int64_t box[6];
  cut_node_box(c, x->n.level, x->n.i, x->n.j, x->n.k, box);
  x->own = INF;
  x->p = -1;
  if (x->imp * c->u <= tau)
    for (int p = from; p <= c->L - x->n.level; p++) {
      int64_t by = brick_bytes(c, box, x->n.level, p, NULL);
      if (by == INF) break;
      double w = x->imp * node_E(c, &x->n, p);
      if (w <= tau) {
        x->own = by;
        x->p = p;
        x->w = w;
        break;
      }
    }
}

static int64_t sw_cost(const srec *x) {
  int64_t ch = x->kids ? (x->ninf ? INF : x->sum) : INF;
  return x->own < ch ? x->own : ch;
}

static hoct_status sw_materialise(sweeper *S, int64_t id, double tau);

/* A new record for node n at tau; its cost is final (children materialised as needed). */
static hoct_status sw_add(sweeper *S, const nd *n, int64_t parent, double tau, int64_t *out) {
  if (S->n == S->cap) {
    int64_t nc = S->cap ? 2 * S->cap : 1024;
    srec *r = util_realloc(S->r, (size_t)nc * sizeof *r);
    if (!r) return hoct_fail(S->err, HOCT_ERR_NOMEM, "out of memory");
    S->r = r;
    S->cap = nc;
  }
  int64_t id = S->n++;
  srec *x = &S->r[id];
  memset(x, 0, sizeof *x);
  x->n = *n;
  x->parent = parent;
  x->imp = cut_ctx_imp(S->c, n->level, n->i, n->j, n->k);
  sw_option(S->c, x, 0, tau);
  if (x->p >= 0 && x->w > 0 && !sw_heap_push(S, id))
    return hoct_fail(S->err, HOCT_ERR_NOMEM, "out of memory");
  if (n->level < S->c->Lc) {
    nd ch[8];
    x->nkids = children(S->c, n, ch);
    if (x->own > x->nkids * min_child_bytes(S->c)) {
      hoct_status st = sw_materialise(S, id, tau);
      if (st) return st;
    }
  }
  x = &S->r[id];
  x->cost = sw_cost(x);
  *out = id;
  return HOCT_OK;
}

static hoct_status sw_materialise(sweeper *S, int64_t id, double tau) {
  nd ch[8];
  int m = children(S->c, &S->r[id].n, ch);
  S->r[id].kids = 1;
  for (int q = 0; q < m; q++) {
    int64_t cid = -1;
    hoct_status st = sw_add(S, &ch[q], id, tau, &cid);
    if (st) return st;
    srec *x = &S->r[id];
    if (S->r[cid].cost == INF) x->ninf++;
    else x->sum += S->r[cid].cost;
  }
  return HOCT_OK;
}

/* Recomputes cost(id) and carries the change to the ancestors. */
static void sw_propagate(sweeper *S, int64_t id) {
  for (;;) {
    srec *x = &S->r[id];
    int64_t old = x->cost, now = sw_cost(x);
    if (now == old) return;
    x->cost = now;
    if (x->parent < 0) return;
    srec *p = &S->r[x->parent];
    if (old == INF) p->ninf--;
    else p->sum -= old;
    if (now == INF) p->ninf++;
    else p->sum += now;
    id = x->parent;
  }
}

static hoct_status sweep(const cut_ctx *c, int64_t B, double *tau_out, hoct_error *err) {
  sweeper S;
  memset(&S, 0, sizeof S);
  S.c = c;
  S.err = err;
  nd root = {0, 0, 0, 0};
  int64_t rid = 0; /* set by the first sw_add; 0 quiets a maybe-uninitialized warning */
  hoct_status st = sw_add(&S, &root, -1, DBL_MAX, &rid);
  double answer = 0;
  while (!st && S.hn > 0) {
    double V = S.r[S.heap[0]].w;
    double tau = nextafter(V, -INFINITY);
    while (!st && S.hn > 0 && S.r[S.heap[0]].w == V) {
      int64_t id = S.heap[0];
      sw_heap_pop(&S);
      srec *x = &S.r[id];
      sw_option(c, x, x->p + 1, tau);
      if (x->p >= 0 && x->w > 0 && !sw_heap_push(&S, id)) {
        st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
        break;
      }
      x = &S.r[id];
      if (!x->kids && x->n.level < c->Lc && x->own > x->nkids * min_child_bytes(c)) {
        st = sw_materialise(&S, id, tau);
        if (st) break;
        /* the record's cost changed from own to min(own, children): */
      }
      sw_propagate(&S, id);
    }
    if (S.r[rid].cost > B) {
      answer = V;
      break;
    }
  }
  free(S.r);
  free(S.heap);
  *tau_out = answer;
  return st;
}

hoct_status hoct_cut_select(const hoct_tree *t, const hoct_cut_opts *opts, hoct_cut **out,
                            hoct_error *err) {
  *out = NULL;
  hoct_cut_opts o;
  if (opts) o = *opts;
  else hoct_cut_opts_init(&o);
  hoct_cut *cut = util_calloc(1, sizeof *cut);
  if (!cut) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  cut_ctx c;
  pool P;
  memset(&P, 0, sizeof P);
  hoct_status st = cut_ctx_init(&c, t, &o, cut, err);
  if (st) goto fail;
  const hoct_volume *vol = hoct_tree_volume(t);
  memcpy(cut->volume.dims, vol->dims, sizeof vol->dims);
  cut->volume.type = vol->type;
  memcpy(cut->volume.spacing, vol->spacing, sizeof vol->spacing);
  memcpy(cut->volume.origin, vol->origin, sizeof vol->origin);
  memcpy(cut->volume.direction, vol->direction, sizeof vol->direction);
  cut->volume.space = vol->space;
  nd root = {0, 0, 0, 0};
  if (!o.budget) {
    st = paper(&c, &root, &P, err);
  } else {
    int64_t B = o.budget, least = dp(&c, &root, DBL_MAX, INF);
    if (least > B) {
      st = hoct_fail(err, HOCT_ERR_ARG,
                     "budget of %lld bytes is below the coarsest cut at brick capacity %d "
                     "and border %d: at least %lld bytes (%.3f MiB)", (long long)B, c.N, c.b,
                     (long long)least, (double)least / 1048576.0);
      goto fail;
    }
    if (o.method == HOCT_CUT_EXACT) {
      double tau = 0;
      if (dp(&c, &root, 0, B) > B) {
        uint64_t lo = 0, hi = dbits(DBL_MAX); /* lo infeasible, hi feasible */
        while (hi - lo > 1) {
          uint64_t mid = lo + (hi - lo) / 2;
          if (dp(&c, &root, bitsd(mid), B) <= B) hi = mid;
          else lo = mid;
        }
        tau = bitsd(hi);
      }
      st = emit(&c, &root, tau, &P, err);
    } else {
      double tau = 0;
      if (dp(&c, &root, 0, B) > B) st = sweep(&c, B, &tau, err); /* else 0 is reachable */
      if (!st) st = emit(&c, &root, tau, &P, err);
    }
  }
  if (!st) st = finish(&c, &P, cut, err);
  if (st) goto fail;
  free(P.e);
  *out = cut;
  return HOCT_OK;
fail:
  free(P.e);
  hoct_cut_free(cut);
  return st;
}

void hoct_cut_free(hoct_cut *cut) {
  if (!cut) return;
  free(cut->nodes);
  free(cut);
}

double hoct_cut_importance(const hoct_tree *t, const hoct_cut *cut, int level, int64_t i,
                           int64_t j, int64_t k) {
  cut_ctx c;
  cut_ctx_from_cut(&c, t, cut);
  return cut_ctx_imp(&c, level, i, j, k);
}

int64_t hoct_cut_min_bytes(const hoct_tree *t, const hoct_cut *cut, double tau) {
  cut_ctx c;
  cut_ctx_from_cut(&c, t, cut);
  nd root = {0, 0, 0, 0};
  return dp(&c, &root, tau, INF);
}
