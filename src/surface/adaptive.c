/* adaptive.c: the paper's extraction from the compressed volume, with its cracks closed.
 *
 * Based on: Boada, FGCS 2004, section 4 and Fig. 2 (one DiscMC cell per crossed terminal
 * volume node, cracks where levels differ); research.md 4.6 (the coarse side adapts);
 * Shu, Zhou, Kankanhalli 1995 (crack patches shaped like the crack). The closing rule, exact:
 *
 * Cells. Descend the min/max octree from the root, skipping uncrossed nodes; the first node
 * at or below the terminal cut whose box is a full cube (not clipped by the volume) is a cell.
 * Its DiscMC case comes from its 8 decoded corner samples, scaled to its cube, so its planes
 * stay in the 13 families. The cells partition the volume.
 *
 * Cracks. Let I_N be the inside solid of cell N (bounded by its DiscMC surface S_N and its
 * cube). Then dI_N = S_N + B_N, with B_N = I_N on the cube's boundary, which on a face is the
 * marching-squares region of that face's 4 corners (sep_in, the same rule as the table). The
 * sum of all dI_N is a boundary, hence closed; so the surface
 *     sum S_N + sum over shared face pieces P of (B_N + B_M) restricted to P
 * is closed except on the volume's border. On a piece shared by two cells of one level the two
 * regions are equal (same 4 corners) and cancel. Where a coarse cell M meets a finer cell N on
 * N's face P, the residual is the crack patch: the part of P inside for N only (A \ B, facing
 * from N to M) and the part inside for M only (B \ A, facing from M to N). Each face region is
 * a union of disjoint pieces (square cut by one half-plane per run of inside corners), so its
 * complement is one intersection of half-planes, and both differences are convex clips, done
 * in exact 128-bit homogeneous integers. Patches lie in axis planes (node faces), have exact
 * rational vertices, are kept as explicit polygons, take no part in merging and are counted.
 * An uncrossed coarse cell (min/max over its closed box on one side) has all samples of its
 * faces on one side, so it and its finer neighbours agree on the face: only crossed coarse
 * cells are examined, each face against the finer cells across it. */
#include <stdlib.h>
#include <string.h>

#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/par.h"

/* Where a descent writes: one piece of the output in DFS order. A threaded run cuts the
 * descent at a fixed level into subtree tasks; the pieces before, between and after them
 * (cells above that level) and the tasks' own are joined in DFS order, so every list comes
 * out as one thread would write it. */
typedef struct aout {
  surf_list lv[SURF_MAX_LEVELS];
  hoct_xpolygon *p;
  size_t np, cap;
  int64_t visited, stitched;
  int64_t fused[HOCT_CONFIG_COUNT]; /* leaf cells merged away on the way */
} aout;

typedef struct atask {
  int level, below;
  int64_t c[3];
  size_t seg; /* its output piece */
} atask;

typedef struct actx {
  hoct_hsurface *s;
  const hoct_tree *t;
  const hoct_volume *vol;
  double iso;
  surf_cell_pred pred; /* NULL: the tree's terminal cut */
  void *pctx;
  int failed;
  aout *out;
  /* cutting into tasks (the sequential top of a threaded run): at level split */
  int split;
  atask *tasks;
  size_t ntasks, captasks;
  aout *segs;
  size_t nsegs;
  /* merging groups of leaf cells on the way (surf_fuse_group) */
  int fuse;
  surf_pcache *m;     /* this worker's */
  surf_pcache **mall; /* per worker */
  surf_gmemo *g;      /* shared */
} actx;

static int inside_at(const actx *a, int64_t x, int64_t y, int64_t z) {
  return hoct_volume_get(a->vol, x, y, z) >= a->iso;
}

/* -1: all samples of the node outside, 1: all inside, 0: crossed */
static int node_side(const actx *a, int level, const int64_t c[3]) {
  if (level == a->s->L) {
    int in = 0;
    for (int q = 0; q < 8; q++)
      in += inside_at(a, c[0] + (q & 1), c[1] + ((q >> 1) & 1), c[2] + ((q >> 2) & 1));
    return in == 0 ? -1 : in == 8 ? 1 : 0;
  }
  a->out->visited++;
  double mn, mx;
  hoct_tree_node_range(a->t, level, c[0], c[1], c[2], &mn, &mx);
  if (mx < a->iso) return -1;
  if (mn >= a->iso) return 1;
  return 0;
}

static int is_terminal(const actx *a, int level, const int64_t c[3]) {
  if (level == a->s->L) return 1;
  if (a->pred) return a->pred(a->pctx, level, c);
  return hoct_tree_node_terminal(a->t, level, c[0], c[1], c[2]);
}

static int is_cube(const actx *a, int level, const int64_t c[3]) {
  int64_t lo[3], hi[3];
  return surf_box(a->s, level, c, lo, hi);
}

/* ---- 2D exact polygons on a face ---------------------------------------------------- */

typedef struct p2 {
  __int128 x, y, w;
} p2;
typedef struct poly2 {
  int n;
  p2 v[16];
} poly2;
/* half-plane al x + be y + de w <= 0 */
typedef struct hp2 {
  __int128 al, be, de;
} hp2;

static void p2_reduce(p2 *p) {
  if (p->w < 0) p->x = -p->x, p->y = -p->y, p->w = -p->w;
  __int128 g = util_gcd128(util_gcd128(p->x, p->y), p->w);
  if (g > 1) p->x /= g, p->y /= g, p->w /= g;
}

static __int128 hp_eval(const hp2 *h, const p2 *p) { return h->al * p->x + h->be * p->y + h->de * p->w; }

static void clip2(poly2 *poly, const hp2 *h) {
  poly2 out;
  out.n = 0;
  for (int i = 0; i < poly->n; i++) {
    const p2 *P = &poly->v[i], *Q = &poly->v[(i + 1) % poly->n];
    __int128 fp = hp_eval(h, P), fq = hp_eval(h, Q);
    if (fp <= 0 && out.n < 16) out.v[out.n++] = *P;
    if (((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) && out.n < 16) {
      p2 R = {fq * P->x - fp * Q->x, fq * P->y - fp * Q->y, fq * P->w - fp * Q->w};
      p2_reduce(&R);
      out.v[out.n++] = R;
    }
  }
  *poly = out;
}

static void clean2(poly2 *p) {
  int changed = 1;
  while (changed && p->n >= 3) {
    changed = 0;
    for (int i = 0; i < p->n && p->n >= 3; i++) {
      const p2 *A = &p->v[(i + p->n - 1) % p->n], *B = &p->v[i], *C = &p->v[(i + 1) % p->n];
      __int128 ux = B->x * A->w - A->x * B->w, uy = B->y * A->w - A->y * B->w;
      __int128 vx = C->x * A->w - A->x * C->w, vy = C->y * A->w - A->y * C->w;
      if (ux * vy - uy * vx == 0) {
        memmove(&p->v[i], &p->v[i + 1], (size_t)(p->n - i - 1) * sizeof p->v[0]);
        p->n--;
        changed = 1;
        i--;
      }
    }
  }
  if (p->n < 3) p->n = 0;
}

/* The marching-squares region of a face square [x0, x0 + L] x [y0, y0 + L] (doubled) with
 * corner signs in cyclic order (0,0) (1,0) (1,1) (0,1): *kind 0 empty, 1 full, 2 pieces, each
 * piece the square cut by the half-plane hp[i] (inside side kept by hp <= 0). */
static int face_region(int64_t x0, int64_t y0, int64_t L, const int in[4], hp2 hp[2], int *kind) {
  static const int cx[4] = {0, 1, 1, 0}, cy[4] = {0, 0, 1, 1};
  int cnt = in[0] + in[1] + in[2] + in[3];
  if (cnt == 0) return *kind = 0, 0;
  if (cnt == 4) return *kind = 1, 0;
  *kind = 2;
  int start = 0; /* a run starts at an inside corner whose predecessor is outside */
  int n = 0;
  for (start = 0; start < 4; start++) {
    if (!in[start] || in[(start + 3) % 4]) continue;
    int end = start;
    while (in[(end + 1) % 4]) end = (end + 1) % 4;
    int pb = (start + 3) % 4, na = (end + 1) % 4;
    /* midpoints of edges (pb, start) and (end, na) */
    __int128 px = x0 + (int64_t)(cx[pb] + cx[start]) * L / 2, py = y0 + (int64_t)(cy[pb] + cy[start]) * L / 2;
    __int128 qx = x0 + (int64_t)(cx[end] + cx[na]) * L / 2, qy = y0 + (int64_t)(cy[end] + cy[na]) * L / 2;
    __int128 rx = x0 + (int64_t)cx[start] * L, ry = y0 + (int64_t)cy[start] * L;
    /* Lf(x) = (q-p) x (x-p) = -(qy-py) x + (qx-px) y + (qy-py) px - (qx-px) py */
    __int128 al = -(qy - py), be = qx - px, de = (qy - py) * px - (qx - px) * py;
    __int128 lr = al * rx + be * ry + de;
    int sg = lr > 0 ? 1 : -1;
    hp[n].al = -sg * al, hp[n].be = -sg * be, hp[n].de = -sg * de; /* keep sg*Lf >= 0 */
    n++;
  }
  return n;
}

static void square2(poly2 *p, int64_t x0, int64_t y0, int64_t L) {
  p->n = 4;
  p2 v[4] = {{x0, y0, 1}, {x0 + L, y0, 1}, {x0 + L, y0 + L, 1}, {x0, y0 + L, 1}};
  memcpy(p->v, v, sizeof v);
}

static void emit(actx *a, const poly2 *p, int ax, int64_t X, int normal_sign, int *count) {
  if (p->n < 3) return;
  hoct_xpolygon o;
  memset(&o, 0, sizeof o);
  o.plane.dir = (uint8_t)ax;
  o.plane.d = X;
  o.plane.sign = (int8_t)normal_sign;
  o.n = p->n;
  int b = (ax + 1) % 3, e = (ax + 2) % 3;
  for (int i = 0; i < p->n; i++) {
    const p2 *q = normal_sign > 0 ? &p->v[i] : &p->v[p->n - 1 - i];
    surf_hpoint h;
    h.x[ax] = (__int128)X * q->w;
    h.x[b] = q->x;
    h.x[e] = q->y;
    h.w = q->w;
    if (!surf_hpoint_reduce(&h, &o.v[i])) {
      a->failed = 1;
      return;
    }
  }
  aout *w = a->out;
  if (w->np == w->cap) {
    size_t nc = w->cap ? 2 * w->cap : 64;
    hoct_xpolygon *np = util_realloc(w->p, nc * sizeof *np);
    if (!np) {
      a->failed = 1;
      return;
    }
    w->p = np, w->cap = nc;
  }
  w->p[w->np++] = o;
  (*count)++;
}

typedef struct mface {
  int level, ax, sd;
  int64_t c[3];
  int64_t X;         /* the face plane, doubled */
  int64_t x0, y0, L; /* the coarse square */
  int in[4];
  int uniform;       /* -1 / 1 when all four corners agree, else 0 */
} mface;

static void face_corners(const actx *a, int level, const int64_t c[3], int ax, int side, int in[4]) {
  int64_t sz = (int64_t)1 << (a->s->L - level);
  int b = (ax + 1) % 3, e = (ax + 2) % 3;
  static const int cx[4] = {0, 1, 1, 0}, cy[4] = {0, 0, 1, 1};
  for (int q = 0; q < 4; q++) {
    int64_t p[3];
    p[ax] = (c[ax] + side) * sz;
    p[b] = (c[b] + cx[q]) * sz;
    p[e] = (c[e] + cy[q]) * sz;
    in[q] = inside_at(a, p[0], p[1], p[2]);
  }
}

static void residual(actx *a, const mface *m, int nlevel, const int64_t nc[3]) {
  int64_t sz = (int64_t)1 << (a->s->L - nlevel);
  int b = (m->ax + 1) % 3, e = (m->ax + 2) % 3;
  int fin[4];
  face_corners(a, nlevel, nc, m->ax, 1 - m->sd, fin);
  int fu = fin[0] + fin[1] + fin[2] + fin[3];
  if (m->uniform && ((fu == 0 && m->uniform < 0) || (fu == 4 && m->uniform > 0))) return;
  int64_t x0 = 2 * nc[b] * sz, y0 = 2 * nc[e] * sz, L = 2 * sz;
  hp2 hf[2], hc[2];
  int kf, kc;
  int nf = face_region(x0, y0, L, fin, hf, &kf);
  int ncr = face_region(m->x0, m->y0, m->L, m->in, hc, &kc);
  int count = 0;
  /* normal from M to N: +e_ax when N is on M's high side */
  int m_to_n = m->sd ? 1 : -1;
  /* A \ B: inside for N only, facing N -> M */
  if (kf != 0 && kc != 1) {
    for (int i = 0; i < (kf == 1 ? 1 : nf); i++) {
      poly2 p;
      square2(&p, x0, y0, L);
      if (kf == 2) clip2(&p, &hf[i]);
      if (kc == 2)
        for (int q = 0; q < ncr; q++) {
          hp2 neg = {-hc[q].al, -hc[q].be, -hc[q].de};
          clip2(&p, &neg);
        }
      clean2(&p);
      emit(a, &p, m->ax, m->X, -m_to_n, &count);
    }
  }
  /* B \ A: inside for M only, facing M -> N */
  if (kc != 0 && kf != 1) {
    for (int q = 0; q < (kc == 1 ? 1 : ncr); q++) {
      poly2 p;
      square2(&p, x0, y0, L);
      if (kc == 2) clip2(&p, &hc[q]);
      if (kf == 2)
        for (int i = 0; i < nf; i++) {
          hp2 neg = {-hf[i].al, -hf[i].be, -hf[i].de};
          clip2(&p, &neg);
        }
      clean2(&p);
      emit(a, &p, m->ax, m->X, m_to_n, &count);
    }
  }
  if (count) a->out->stitched++;
}

/* the finer cells across m's face, below node (level, c) whose partition status is `below` */
static void across(actx *a, const mface *m, int level, const int64_t c[3], int below) {
  int64_t n[3];
  surf_level_dims(a->s, level + 1, n);
  int touch = m->sd ? 0 : 1; /* the children's bit along ax that touches the face */
  for (int q = 0; q < 8 && !a->failed; q++) {
    int bits[3] = {q & 1, (q >> 1) & 1, (q >> 2) & 1};
    if (bits[m->ax] != touch) continue;
    int64_t cc[3] = {2 * c[0] + bits[0], 2 * c[1] + bits[1], 2 * c[2] + bits[2]};
    if (cc[0] >= n[0] || cc[1] >= n[1] || cc[2] >= n[2]) continue;
    int lv = level + 1;
    if (m->uniform && lv < a->s->L) {
      int side = node_side(a, lv, cc);
      if (side == m->uniform) continue;
    }
    int b = below || is_terminal(a, lv, cc);
    if (b && is_cube(a, lv, cc)) residual(a, m, lv, cc);
    else across(a, m, lv, cc, b);
  }
}

static void patches(actx *a, int level, const int64_t c[3]) {
  int64_t n[3], sz = (int64_t)1 << (a->s->L - level);
  surf_level_dims(a->s, level, n);
  for (int f = 0; f < 6 && !a->failed; f++) {
    int ax = f / 2, sd = f % 2;
    int64_t nc[3] = {c[0], c[1], c[2]};
    nc[ax] += sd ? 1 : -1;
    if (nc[ax] < 0 || nc[ax] >= n[ax]) continue; /* volume border */
    /* is the neighbour region inside a cell at this level or coarser? */
    int below = 0, coarse = 0;
    for (int lv = 0; lv <= level && !coarse; lv++) {
      int64_t an[3] = {nc[0] >> (level - lv), nc[1] >> (level - lv), nc[2] >> (level - lv)};
      if (!below) below = is_terminal(a, lv, an);
      if (below && is_cube(a, lv, an)) coarse = 1;
    }
    if (coarse) continue;
    mface m;
    m.level = level, m.ax = ax, m.sd = sd;
    memcpy(m.c, c, sizeof m.c);
    int b = (ax + 1) % 3, e = (ax + 2) % 3;
    m.X = 2 * (c[ax] + sd) * sz;
    m.x0 = 2 * c[b] * sz, m.y0 = 2 * c[e] * sz, m.L = 2 * sz;
    face_corners(a, level, c, ax, sd, m.in);
    int cnt = m.in[0] + m.in[1] + m.in[2] + m.in[3];
    m.uniform = cnt == 0 ? -1 : cnt == 4 ? 1 : 0;
    across(a, &m, level, nc, below);
  }
}

static void adescend(actx *a, int level, const int64_t c[3], int below) {
  hoct_hsurface *s = a->s;
  if (a->failed) return;
  if (a->tasks && level == a->split) { /* a subtree task, and a new piece after it */
    if (a->ntasks == a->captasks) {
      size_t nc = 2 * a->captasks;
      atask *nt = util_realloc(a->tasks, nc * sizeof *nt);
      aout *ns = util_realloc(a->segs, (2 * nc + 1) * sizeof *ns);
      if (ns) a->segs = ns, a->out = &a->segs[a->nsegs - 1]; /* the piece being written moved */
      if (!nt || !ns) {
        if (nt) a->tasks = nt;
        a->failed = 1;
        return;
      }
      a->tasks = nt, a->captasks = nc;
    }
    atask *k = &a->tasks[a->ntasks++];
    k->level = level, k->below = below, k->seg = a->nsegs;
    memcpy(k->c, c, sizeof k->c);
    memset(&a->segs[a->nsegs], 0, 2 * sizeof *a->segs);
    a->nsegs += 2;
    a->out = &a->segs[a->nsegs - 1];
    return;
  }
  if (level < s->L && node_side(a, level, c) != 0) return;
  int b = below || is_terminal(a, level, c);
  if (b && is_cube(a, level, c)) { /* a cell */
    int64_t sz = (int64_t)1 << (s->L - level);
    unsigned cs = 0;
    for (int q = 0; q < 8; q++)
      if (inside_at(a, (c[0] + (q & 1)) * sz, (c[1] + ((q >> 1) & 1)) * sz, (c[2] + ((q >> 2) & 1)) * sz))
        cs |= 1u << q;
    if (cs != 0 && cs != 255) {
      surf_rec r;
      memset(&r, 0, sizeof r);
      memcpy(r.c, c, sizeof r.c);
      int64_t lo[3] = {c[0] * sz, c[1] * sz, c[2] * sz};
      r.node = surf_scaled_node(cs, lo, sz);
      r.cs = (uint8_t)cs;
      if (!surf_push(&a->out->lv[level], &r)) a->failed = 1;
    }
    if (level < s->L) patches(a, level, c);
    return;
  }
  int64_t n[3];
  surf_level_dims(s, level + 1, n);
  if (a->fuse && level + 1 == s->L) { /* 8 leaf cells, merged as they are found */
    uint32_t in = 0;
    int nb[3]; /* samples per axis in the group's block: 3, or 2 at the volume's far side */
    for (int d = 0; d < 3; d++) nb[d] = 2 * c[d] + 1 < n[d] ? 3 : 2;
    for (int z = 0; z < nb[2]; z++)
      for (int y = 0; y < nb[1]; y++)
        for (int x = 0; x < nb[0]; x++)
          in |= (uint32_t)inside_at(a, 2 * c[0] + x, 2 * c[1] + y, 2 * c[2] + z) << (x + 3 * y + 9 * z);
    a->failed |= surf_fuse_group(s, a->m, a->g, c, in, nb, &a->out->lv[s->L],
                                &a->out->lv[s->L - 1], a->out->fused);
    return;
  }
  for (int q = 0; q < 8; q++) {
    int64_t cc[3] = {2 * c[0] + (q & 1), 2 * c[1] + ((q >> 1) & 1), 2 * c[2] + ((q >> 2) & 1)};
    if (cc[0] < n[0] && cc[1] < n[1] && cc[2] < n[2]) adescend(a, level + 1, cc, b);
  }
}

typedef struct arun {
  const actx *proto;
  int *failed; /* per task */
} arun;

static void run_task(void *vp, size_t i, int worker) {
  (void)worker;
  const arun *r = vp;
  actx a = *r->proto;
  a.tasks = NULL; /* no further cutting */
  a.m = a.mall ? a.mall[worker] : NULL;
  const atask *k = &r->proto->tasks[i];
  a.out = &r->proto->segs[k->seg];
  adescend(&a, k->level, k->c, k->below);
  r->failed[i] = a.failed;
}

static void aout_free(aout *o) {
  for (int l = 0; l < SURF_MAX_LEVELS; l++) free(o->lv[l].r);
  free(o->p);
}

/* the pieces, joined in order into s */
static int join(hoct_hsurface *s, aout *segs, size_t nsegs) {
  for (int l = 0; l <= s->L; l++)
    for (size_t g = 0; g < nsegs; g++)
      if (!surf_append(&s->lv[l], &segs[g].lv[l])) return 0;
  for (size_t g = 0; g < nsegs; g++) {
    for (size_t i = 0; i < segs[g].np; i++)
      if (!surf_push_patch(s, &segs[g].p[i])) return 0;
    s->st.visited_nodes += segs[g].visited;
    s->st.stitched_faces += segs[g].stitched;
    for (int c = 0; c < HOCT_CONFIG_COUNT; c++) s->fused[c] += segs[g].fused[c];
  }
  return 1;
}

hoct_status surf_adaptive_extract(hoct_hsurface *s, const hoct_tree *t, surf_cell_pred pred,
                                 void *pctx, int threads, int fuse, hoct_error *err) {
  actx a;
  memset(&a, 0, sizeof a);
  a.s = s, a.t = t, a.vol = hoct_tree_volume(t), a.iso = s->iso, a.pred = pred, a.pctx = pctx;
  if (!a.vol) return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: the tree holds no decoded volume");
  /* a stateful predicate (the multiresolution memo) runs on the calling thread */
  threads = pred ? 1 : util_par_threads(threads);
  a.fuse = fuse && s->L >= 1;
  if (a.fuse) {
    a.mall = util_calloc((size_t)threads, sizeof *a.mall);
    a.g = surf_gmemo_shared();
    for (int w = 0; a.mall && w < threads; w++) a.mall[w] = surf_pcache_new();
    for (int w = 0; a.mall && w < threads; w++)
      if (!a.mall[w]) a.failed = 1;
    if (!a.mall) a.failed = 1;
    a.m = a.mall ? a.mall[0] : NULL; /* the sequential top runs as worker 0 */
  }
  /* 3 levels down: up to 512 subtrees, enough to share among threads */
  a.split = s->L < 3 ? s->L : 3;
  a.captasks = 64;
  a.tasks = util_malloc(a.captasks * sizeof *a.tasks);
  a.segs = util_calloc(2 * a.captasks + 1, sizeof *a.segs);
  int *failed = NULL;
  hoct_status st = HOCT_OK;
  if (!a.tasks || !a.segs) {
    a.failed = 1;
  } else if (!a.failed) {
    a.nsegs = 1;
    a.out = &a.segs[0];
    const int64_t root[3] = {0, 0, 0};
    adescend(&a, 0, root, 0);
  }
  if (!a.failed && a.ntasks) {
    failed = util_calloc(a.ntasks, sizeof *failed);
    if (!failed) {
      a.failed = 1;
    } else {
      arun r = {&a, failed};
      util_par_run(threads, a.ntasks, run_task, &r);
      for (size_t i = 0; i < a.ntasks; i++) a.failed |= failed[i];
    }
  }
  if (!a.failed && !join(s, a.segs, a.nsegs)) a.failed = 1;
  if (a.failed & 2) st = hoct_fail(err, HOCT_ERR_ARG, "adaptive surface: a cell's rebuild failed");
  else if (a.failed) st = hoct_fail(err, HOCT_ERR_NOMEM, "adaptive surface: out of memory");
  for (size_t g = 0; a.segs && g < a.nsegs; g++) aout_free(&a.segs[g]);
  free(a.segs);
  free(a.tasks);
  free(failed);
  for (int w = 0; a.mall && w < threads; w++) surf_pcache_free(a.mall[w]);
  free(a.mall);
  if (st == HOCT_OK && a.fuse) s->leaf_merged = 1;
  s->st.explicit_polygons = (int64_t)s->npatches;
  return st;
}
