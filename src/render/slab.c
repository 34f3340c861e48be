/* The plan of one view: bricks in back-to-front octree order, each with its slicing axis,
 * slices and their thicknesses, and its polygons split at the slice planes into pieces, one
 * slab each, projected on the screen (render_internal.h). */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "render/render_internal.h"
#include "util/alloc.h"
#include "util/par.h"

void render_plan_free(render_plan *p) {
  if (!p) return;
  if (p->b)
    for (int64_t i = 0; i < p->count; i++) {
      free(p->b[i].thick);
      free(p->b[i].slice_alpha);
      free(p->b[i].blk_clear);
      free(p->b[i].slab);
      free(p->b[i].blk_off);
    }
  free(p->b);
  free(p->pieces);
  free(p->screen);
  free(p->tf);
  memset(p, 0, sizeof *p);
}

typedef struct keyed {
  uint64_t key;
  int64_t brick;
} keyed;

static int cmp_keyed(const void *a, const void *b) {
  const keyed *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return x->brick < y->brick ? -1 : x->brick > y->brick;
}

/* Back-to-front rank of a cut node: at each ancestor, the child farther from the eye (across
 * that ancestor's split plane on each axis) first. */
static uint64_t order_key(const hoct_render_data *d, const render_view *v, const render_brick *b) {
  uint64_t key = 0;
  for (int l = 0; l < b->level; l++) {
    int rank = 0;
    for (int a = 0; a < 3; a++) {
      int64_t anc = b->ijk[a] >> (b->level - l);
      int c = (int)((b->ijk[a] >> (b->level - l - 1)) & 1);
      int far_high; /* 1 when the child with bit 1 is the farther */
      if (v->projection == HOCT_PERSPECTIVE) {
        double split = (double)((2 * anc + 1) << (d->depth - l - 1));
        far_high = v->eye_index[a] < split;
      } else {
        far_high = v->fwd_index[a] > 0;
      }
      rank |= (c ^ far_high) << a;
    }
    key |= (uint64_t)rank << (3 * (d->depth - 1 - l));
  }
  return key;
}

static int grow(void **p, size_t *cap, size_t need, size_t size) {
  if (need <= *cap) return 1;
  size_t n = *cap ? *cap : 1024;
  while (n < need) n *= 2;
  void *q = util_realloc(*p, n * size);
  if (!q) return 0;
  *p = q, *cap = n;
  return 1;
}

/* The point where edge p-q meets the plane x_a = c, computed from the edge's endpoints in a
 * fixed order so that both polygons sharing the edge get the same bits. */
static void crossing(const double *p, const double *q, int a, double c, double x[3]) {
  const double *lo = p, *hi = q;
  if (q[0] < p[0] || (q[0] == p[0] && (q[1] < p[1] || (q[1] == p[1] && q[2] < p[2])))) lo = q, hi = p;
  double t = (c - lo[a]) / (hi[a] - lo[a]);
  for (int i = 0; i < 3; i++) x[i] = lo[i] + t * (hi[i] - lo[i]);
  x[a] = c;
}

typedef struct piece_buf {
  render_piece *pieces;
  size_t n, cap;
  double (*screen)[2];
  size_t ns, caps;
} piece_buf;

static int emit(piece_buf *pb, const render_view *v, uint32_t poly, int slab, double (*pt)[3],
                int n) {
  if (n < 3) return 1;
  if (!grow((void **)&pb->pieces, &pb->cap, pb->n + 1, sizeof *pb->pieces)) return 0;
  if (!grow((void **)&pb->screen, &pb->caps, pb->ns + (size_t)n, sizeof *pb->screen)) return 0;
  render_piece *r = &pb->pieces[pb->n++];
  r->poly = poly;
  r->slab = slab;
  r->v0 = (uint32_t)pb->ns;
  r->n = (uint8_t)n;
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (int k = 0; k < n; k++) {
    double s[3];
    render_view_project(v, pt[k], s);
    pb->screen[pb->ns][0] = s[0];
    pb->screen[pb->ns][1] = s[1];
    pb->ns++;
    if (s[0] < x0) x0 = (float)s[0];
    if (s[0] > x1) x1 = (float)s[0];
    if (s[1] < y0) y0 = (float)s[1];
    if (s[1] > y1) y1 = (float)s[1];
  }
  r->bbox[0] = x0, r->bbox[1] = y0, r->bbox[2] = x1, r->bbox[3] = y1;
  return 1;
}

/* Splits polygon pi of the data at the layers along axis a into pieces, one a slab. */
static int split(piece_buf *pb, const hoct_render_data *d, const render_view *v, uint32_t pi,
                 int a, const double *L, int m) {
  const render_poly *p = &d->polys[pi];
  const double(*V)[3] = (const double(*)[3])d->verts + p->v0;
  int n = p->n;
  double amin = INFINITY, amax = -INFINITY;
  for (int k = 0; k < n; k++) {
    if (V[k][a] < amin) amin = V[k][a];
    if (V[k][a] > amax) amax = V[k][a];
  }
  if (m < 2) {
    double pt[RENDER_PIECE_MAX][3];
    memcpy(pt, V, sizeof(double) * 3 * (size_t)n);
    return emit(pb, v, pi, 0, pt, n);
  }
  int jlo = 0, jhi = m - 2;
  while (jlo < m - 2 && L[jlo + 1] <= amin) jlo++;
  while (jhi > 0 && L[jhi] >= amax) jhi--;
  if (jhi < jlo) jhi = jlo;
  if (jlo == jhi) {
    double pt[RENDER_PIECE_MAX][3];
    memcpy(pt, V, sizeof(double) * 3 * (size_t)n);
    return emit(pb, v, pi, jlo, pt, n);
  }
  for (int j = jlo; j <= jhi; j++) {
    double lo = L[j], hi = L[j + 1];
    double pt[RENDER_PIECE_MAX][3];
    int c = 0;
    for (int k = 0; k < n; k++) {
      const double *P = V[k], *Q = V[(k + 1) % n];
      if (P[a] >= lo && P[a] <= hi && c < RENDER_PIECE_MAX) memcpy(pt[c++], P, sizeof(double) * 3);
      double cs[2];
      int nc = 0;
      if ((P[a] - lo) * (Q[a] - lo) < 0) cs[nc++] = lo;
      if ((P[a] - hi) * (Q[a] - hi) < 0) cs[nc++] = hi;
      if (nc == 2 && fabs(cs[0] - P[a]) > fabs(cs[1] - P[a])) {
        double t = cs[0];
        cs[0] = cs[1], cs[1] = t;
      }
      for (int i = 0; i < nc && c < RENDER_PIECE_MAX; i++) crossing(P, Q, a, cs[i], pt[c++]);
    }
    if (!emit(pb, v, pi, j, pt, c)) return 0;
  }
  return 1;
}

typedef struct split_job {
  const hoct_render_data *d;
  const render_view *v;
  render_plan *p;
  piece_buf *bufs; /* one a brick (plan order) */
  atomic_int nomem;
} split_job;

static void split_brick(void *ctx, size_t i, int worker) {
  (void)worker;
  split_job *J = ctx;
  if (atomic_load(&J->nomem)) return;
  const render_brick_plan *bp = &J->p->b[i];
  const render_brick *b = &J->d->bricks[bp->brick];
  for (size_t q = 0; q < b->npoly; q++)
    if (!split(&J->bufs[i], J->d, J->v, (uint32_t)(b->poly0 + q), bp->axis, bp->layer,
               bp->nslices)) {
      atomic_store(&J->nomem, 1);
      return;
    }
}

/* the pixels whose centres can see index box box[6] (x0, y0, x1, y1 inclusive, one pixel
 * of margin; x1 < x0: none) */
static void screen_bbox(const render_view *v, const double box[6], int bb[4]) {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (int k = 0; k < 8; k++) {
    double q[3] = {box[(k & 1) ? 3 : 0], box[(k & 2) ? 4 : 1], box[(k & 4) ? 5 : 2]}, s[3];
    render_view_project(v, q, s);
    if (s[0] < x0) x0 = s[0];
    if (s[0] > x1) x1 = s[0];
    if (s[1] < y0) y0 = s[1];
    if (s[1] > y1) y1 = s[1];
  }
  /* pixel centres px + 0.5 inside [x0, x1] */
  double fx0 = ceil(x0 - 0.5) - 1, fx1 = floor(x1 - 0.5) + 1;
  double fy0 = ceil(y0 - 0.5) - 1, fy1 = floor(y1 - 0.5) + 1;
  if (fx0 < 0) fx0 = 0;
  if (fy0 < 0) fy0 = 0;
  if (fx1 > v->width - 1) fx1 = v->width - 1;
  if (fy1 > v->height - 1) fy1 = v->height - 1;
  bb[0] = (int)fx0, bb[1] = (int)fy0, bb[2] = (int)fx1, bb[3] = (int)fy1;
}

hoct_status render_plan_build(const hoct_render_data *d, const render_view *v,
                              const hoct_scene *sc, int volume, int surface, int threads,
                              render_plan *p, hoct_error *err) {
  memset(p, 0, sizeof *p);
  piece_buf *bufs = NULL;
  p->tf = util_malloc(sizeof *p->tf);
  p->b = util_calloc((size_t)(d->nbricks ? d->nbricks : 1), sizeof *p->b);
  keyed *ks = util_malloc(sizeof *ks * (size_t)(d->nbricks ? d->nbricks : 1));
  piece_buf pb;
  memset(&pb, 0, sizeof pb);
  if (!p->tf || !p->b || !ks) goto nomem;
  render_tf_table_build(&sc->tf, d->vmin, d->vmax, p->tf);
  p->count = d->nbricks;
  for (int64_t i = 0; i < d->nbricks; i++) {
    ks[i].key = order_key(d, v, &d->bricks[i]);
    ks[i].brick = i;
  }
  qsort(ks, (size_t)d->nbricks, sizeof *ks, cmp_keyed);
  /* world normals of the three slicing plane families */
  double nrm[3][3];
  for (int a = 0; a < 3; a++) {
    double l = 0;
    for (int r = 0; r < 3; r++) l += d->minv[a][r] * d->minv[a][r];
    l = sqrt(l);
    for (int r = 0; r < 3; r++) nrm[a][r] = d->minv[a][r] / l;
  }
  for (int64_t i = 0; i < d->nbricks; i++) {
    render_brick_plan *bp = &p->b[i];
    const render_brick *b = &d->bricks[ks[i].brick];
    bp->brick = ks[i].brick;
    double c[3] = {0.5 * (double)(b->box[0] + b->box[3]), 0.5 * (double)(b->box[1] + b->box[4]),
                   0.5 * (double)(b->box[2] + b->box[5])}, cw[3], dir[3];
    render_index_to_world(v, c, cw);
    for (int r = 0; r < 3; r++)
      dir[r] = v->projection == HOCT_PERSPECTIVE ? cw[r] - v->eye[r] : v->fwd[r];
    int axis = 0;
    double best = -1;
    for (int a = 0; a < 3; a++) {
      double dot = fabs(dir[0] * nrm[a][0] + dir[1] * nrm[a][1] + dir[2] * nrm[a][2]);
      if (dot > best + 1e-12) best = dot, axis = a;
    }
    bp->axis = axis;
    bp->nslices = b->n[axis] - 2 * b->border;
    bp->layer = b->pos[axis] + b->border;
    bp->thick = util_malloc(sizeof(double) * (size_t)bp->nslices);
    bp->slab = util_malloc(sizeof *bp->slab * (size_t)bp->nslices);
    bp->blk_off = util_malloc(sizeof *bp->blk_off * (size_t)bp->nslices);
    if (!bp->thick || !bp->slab || !bp->blk_off) goto nomem;
    int m = bp->nslices;
    const double *L = bp->layer;
    size_t bst[3] = {1, (size_t)b->nblk[0], (size_t)b->nblk[0] * (size_t)b->nblk[1]};
    for (int j = 0; j < m; j++) {
      double lo = j > 0 ? L[j - 1] : L[j];
      double hi = j < m - 1 ? L[j + 1] : L[j];
      bp->thick[j] = 0.5 * (hi - lo);
      bp->slab[j][0] = j > 0 ? 0.5 * (L[j - 1] + L[j]) : L[j];
      bp->slab[j][1] = j < m - 1 ? 0.5 * (L[j] + L[j + 1]) : L[j];
      int ti = j + b->border, la = ti < b->n[axis] - 1 ? ti : b->n[axis] - 2;
      bp->blk_off[j] = (uint32_t)((size_t)(la / RENDER_BLOCK) * bst[axis]);
    }
    bp->vis_alpha = volume ? render_tf_table_max_alpha(p->tf, b->vmin, b->vmax) : 0;
    bp->slice_alpha = util_calloc((size_t)m, sizeof(float));
    if (!bp->slice_alpha) goto nomem;
    if (bp->vis_alpha > 0) {
      const float *lmin = b->lmin[axis], *lmax = b->lmax[axis];
      int n = b->n[axis];
      for (int j = 0; j < m; j++) {
        int t0 = j + b->border - 1, t1 = j + b->border + 1;
        if (t0 < 0) t0 = 0;
        if (t1 > n - 1) t1 = n - 1;
        float lo = lmin[t0], hi = lmax[t0];
        for (int t = t0 + 1; t <= t1; t++) {
          if (lmin[t] < lo) lo = lmin[t];
          if (lmax[t] > hi) hi = lmax[t];
        }
        bp->slice_alpha[j] = render_tf_table_max_alpha(p->tf, lo, hi);
      }
    }
    if (bp->vis_alpha > 0) {
      p->slices += m;
      size_t nb = (size_t)b->nblk[0] * (size_t)b->nblk[1] * (size_t)b->nblk[2];
      bp->blk_clear = util_malloc(nb ? nb : 1);
      if (!bp->blk_clear) goto nomem;
      int lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {-1, -1, -1};
      size_t k = 0;
      for (int K = 0; K < b->nblk[2]; K++)
        for (int J = 0; J < b->nblk[1]; J++)
          for (int I = 0; I < b->nblk[0]; I++, k++) {
            bp->blk_clear[k] = render_tf_table_max_alpha(p->tf, b->bmin[k], b->bmax[k]) <= 0;
            if (bp->blk_clear[k]) continue;
            int c[3] = {I, J, K};
            for (int r = 0; r < 3; r++) {
              if (c[r] < lo[r]) lo[r] = c[r];
              if (c[r] > hi[r]) hi[r] = c[r];
            }
          }
      if (hi[0] < 0) { /* every block clear: nothing of the volume shows */
        bp->vis_alpha = 0;
        p->slices -= m;
      } else {
        for (int r = 0; r < 3; r++) {
          int t1 = RENDER_BLOCK * (hi[r] + 1) < b->n[r] - 1 ? RENDER_BLOCK * (hi[r] + 1) : b->n[r] - 1;
          /* within the brick's box: its rays sample nothing outside it */
          double x0 = b->pos[r][RENDER_BLOCK * lo[r]], x1 = b->pos[r][t1];
          bp->vbox[r] = x0 > (double)b->box[r] ? x0 : (double)b->box[r];
          bp->vbox[r + 3] = x1 < (double)b->box[r + 3] ? x1 : (double)b->box[r + 3];
        }
      }
    }
    double box[6];
    for (int r = 0; r < 6; r++) box[r] = (double)b->box[r];
    screen_bbox(v, box, bp->bbox);
    if (bp->vis_alpha > 0) screen_bbox(v, bp->vbox, bp->vbbox);
    else bp->vbbox[0] = 0, bp->vbbox[2] = -1, bp->vbbox[1] = 0, bp->vbbox[3] = -1;
  }
  /* the polygons split into slab pieces, a brick a task, joined in plan order */
  if (surface && d->nbricks) {
    bufs = util_calloc((size_t)d->nbricks, sizeof *bufs);
    if (!bufs) goto nomem;
    split_job J = {d, v, p, bufs, 0};
    atomic_init(&J.nomem, 0);
    util_par_run(threads, (size_t)d->nbricks, split_brick, &J);
    size_t np = 0, ns = 0;
    for (int64_t i = 0; i < d->nbricks; i++) np += bufs[i].n, ns += bufs[i].ns;
    if (atomic_load(&J.nomem)) goto nomem;
    pb.pieces = util_malloc(sizeof *pb.pieces * (np ? np : 1));
    pb.screen = util_malloc(sizeof *pb.screen * (ns ? ns : 1));
    if (!pb.pieces || !pb.screen) goto nomem;
    for (int64_t i = 0; i < d->nbricks; i++) {
      render_brick_plan *bp = &p->b[i];
      bp->piece0 = pb.n;
      bp->npieces = bufs[i].n;
      for (size_t k = 0; k < bufs[i].n; k++) {
        render_piece r = bufs[i].pieces[k];
        r.v0 += (uint32_t)pb.ns;
        pb.pieces[pb.n + k] = r;
      }
      if (bufs[i].ns) memcpy(pb.screen + pb.ns, bufs[i].screen, sizeof *pb.screen * bufs[i].ns);
      pb.n += bufs[i].n, pb.ns += bufs[i].ns;
      free(bufs[i].pieces);
      free(bufs[i].screen);
      bufs[i].pieces = NULL, bufs[i].screen = NULL;
    }
    free(bufs);
    bufs = NULL;
  }
  free(ks);
  p->pieces = pb.pieces, p->npieces = pb.n;
  p->screen = pb.screen, p->nscreen = pb.ns;
  return HOCT_OK;
nomem:
  free(ks);
  if (bufs)
    for (int64_t i = 0; i < d->nbricks; i++) {
      free(bufs[i].pieces);
      free(bufs[i].screen);
    }
  free(bufs);
  free(pb.pieces);
  free(pb.screen);
  render_plan_free(p);
  return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory planning %lld bricks",
                   (long long)d->nbricks);
}

void render_plan_stats(const hoct_render_data *d, const render_plan *p, hoct_render_stats *st) {
  memset(st, 0, sizeof *st);
  for (int64_t i = 0; i < p->count; i++)
    if (p->b[i].bbox[0] <= p->b[i].bbox[2] && p->b[i].bbox[1] <= p->b[i].bbox[3]) st->bricks++;
  st->texture_bytes = d->texture_bytes;
  st->slices = p->slices;
  st->polygons = d->surface_polygons;
  st->pieces = (int64_t)p->npieces;
}
