/* The CPU reference renderer: per tile of pixels, the plan's bricks front to back, in each
 * the slices and the slab pieces in depth order, composited front to back (hoct/render.h). */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "render/render_internal.h"
#include "util/alloc.h"
#include "util/par.h"

#define TILE 32
#define OPAQUE 0.999

void hoct_image_free(hoct_image *im) {
  if (!im) return;
  free(im->rgba);
  free(im->depth);
  free(im);
}

double hoct_image_psnr(const hoct_image *a, const hoct_image *b) {
  double se = 0;
  long n = 0;
  for (long i = 0; i < (long)a->width * a->height; i++) {
    if (a->rgba[4 * i + 3] <= 0 && b->rgba[4 * i + 3] <= 0) continue;
    for (int c = 0; c < 3; c++) {
      double d = a->rgba[4 * i + c] * a->rgba[4 * i + 3] - b->rgba[4 * i + c] * b->rgba[4 * i + 3];
      se += d * d;
    }
    n += 3;
  }
  return n && se > 0 ? 10 * log10(n / se) : INFINITY;
}

typedef struct frag {
  uint32_t pix;  /* in the tile */
  int32_t key;   /* order among the brick's slices and slabs, front to back */
  double t;      /* along the ray */
  uint32_t piece;
} frag;

static int cmp_frag(const void *a, const void *b) {
  const frag *x = a, *y = b;
  if (x->pix != y->pix) return x->pix < y->pix ? -1 : 1;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  if (x->t != y->t) return x->t < y->t ? -1 : 1;
  return x->piece < y->piece ? -1 : x->piece > y->piece;
}

typedef struct scratch {
  frag *f;
  size_t cap;
} scratch;

typedef struct job {
  const hoct_render_data *d;
  const hoct_scene *sc;
  const render_view *v;
  const render_plan *p;
  hoct_image *im;
  int tiles_x, tiles_y;
  int volume, surface;
  double unit, inv_unit;
  double light[2][3];   /* world directions */
  scratch *sc_w;        /* per worker */
  const hoct_render_opts *o;
  atomic_int nomem, cancel;
  atomic_long done;
  long ntiles;
} job;

/* edge function of pixel centre (x, y) against edge p -> q, evaluated with the endpoints in
 * a fixed order so that the two polygons sharing an edge see exactly opposite values */
static inline double edge_fn(const double *p, const double *q, double x, double y, int *flip) {
  const double *a = p, *b = q;
  *flip = 0;
  if (q[0] < p[0] || (q[0] == p[0] && q[1] < p[1])) a = q, b = p, *flip = 1;
  double e = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
  return *flip ? -e : e;
}

/* 1 when pixel centre (x, y) is inside the convex screen polygon (orientation sign o):
 * the top-left rule on ties, decided on the oriented edge, so shared edges go to one side */
static inline int covers(double (*s)[2], int n, double o, double x, double y) {
  for (int k = 0; k < n; k++) {
    const double *p = s[k], *q = s[(k + 1) % n];
    int flip;
    double e = edge_fn(p, q, x, y, &flip) * o;
    if (e < 0) return 0;
    if (e == 0) {
      double dx = (q[0] - p[0]) * o, dy = (q[1] - p[1]) * o;
      if (!(dy > 0 || (dy == 0 && dx < 0))) return 0;
    }
  }
  return 1;
}

static void shade(const job *J, const render_brick *b, const render_poly *poly, const double p[3],
                  const double dw[3], double col[3]) {
  const render_view *v = J->v;
  const hoct_scene *sc = J->sc;
  double n[3];
  int have = 0;
  if (sc->normals == HOCT_NORMALS_GRADIENT) {
    double g[3];
    render_brick_gradient(b, p, g);
    if (g[0] * g[0] + g[1] * g[1] + g[2] * g[2] > 1e-20) {
      double mg[3] = {-g[0], -g[1], -g[2]};
      render_normal_to_world(v, mg, n);
      have = 1;
    }
  }
  if (!have) render_normal_to_world(v, poly->normal, n);
  if (n[0] * dw[0] + n[1] * dw[1] + n[2] * dw[2] > 0) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
  const hoct_material *m = &sc->material;
  double amb = m->ambient, dif[3] = {0, 0, 0}, spec[3] = {0, 0, 0};
  for (int l = 0; l < sc->lights; l++) {
    const double *L = J->light[l];
    double nl = n[0] * L[0] + n[1] * L[1] + n[2] * L[2];
    if (nl <= 0) continue;
    double h[3] = {L[0] - dw[0], L[1] - dw[1], L[2] - dw[2]};
    double hl = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    double nh = hl > 0 ? (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl : 0;
    double sp = nh > 0 ? pow(nh, m->shininess) : 0;
    for (int c = 0; c < 3; c++) {
      double lc = sc->light[l].color[c] * sc->light[l].intensity;
      dif[c] += m->diffuse * nl * lc;
      spec[c] += m->specular * sp * lc;
    }
  }
  for (int c = 0; c < 3; c++) {
    double x = m->color[c] * (amb + dif[c]) + spec[c];
    col[c] = x > 1 ? 1 : x;
  }
}

/* One slice sample, classified through the TF table, its opacity corrected for the length
 * len_units (in the TF's unit lengths) the ray spends in the slice's slab, composited front to
 * back under what lies in front of it; vd becomes the depth where the ray first reaches
 * opacity 0.5. Shared by march and the loop with polygon fragments, so that they agree. */
static inline void composite(const render_tf_table *tf, double val, double len_units, double t,
                             double *cr, double *cg, double *cb, double *acc, double *vd) {
  double u = (val - tf->vmin) * tf->scale;
  if (u < 0) u = 0;
  if (u > RENDER_TF_TABLE - 1) u = RENDER_TF_TABLE - 1;
  int i0 = (int)u;
  if (i0 > RENDER_TF_TABLE - 2) i0 = RENDER_TF_TABLE - 2;
  double fr = u - i0;
  const float *c0 = tf->rgba[i0], *c1 = tf->rgba[i0 + 1];
  double alpha = c0[3] + fr * (c1[3] - c0[3]);
  if (alpha <= 0) return;
  double l1m = tf->log1m[i0] + fr * (tf->log1m[i0 + 1] - tf->log1m[i0]);
  double ac = 1 - (double)expf((float)(len_units * l1m));
  double w = (1 - *acc) * ac;
  *cr += w * (c0[0] + fr * (c1[0] - c0[0]));
  *cg += w * (c0[1] + fr * (c1[1] - c0[1]));
  *cb += w * (c0[2] + fr * (c1[2] - c0[2]));
  *acc += w;
  if (*acc >= 0.5 && *vd == INFINITY) *vd = t;
}

/* What march needs of a brick and its plan, the same for every ray: set up once per brick
 * and tile rather than per ray (on a 2 MiB cut of one-cell bricks a ray takes three or four
 * samples in a brick, and the set-up was a tenth of the frame). */
typedef struct mbrick {
  const render_tf_table *tf;
  const render_brick *b;
  int a, au, av;
  const double *L;
  const double (*SL)[2];
  const float *sa, *tex;
  const uint8_t *clr;
  const uint32_t *boff;
  size_t ts_a, ts_u, ts_v, bs_u, bs_v;
  double inv_unit, box_u, box_v, ist;
  int bord, ulo_u, uhi_u, ulo_v, uhi_v;
  /* the lattice's first and last texel positions in the units of the uniform cells
   * (render_locate's clamps come first) */
  double x0_u, x1_u, x0_v, x1_v;
} mbrick;

static void mbrick_setup(const job *J, const render_brick *b, const render_brick_plan *bp,
                         mbrick *M) {
  M->tf = J->p->tf;
  M->b = b;
  const int a = bp->axis, au = a == 0 ? 1 : 0, av = a == 2 ? 1 : 2;
  M->a = a, M->au = au, M->av = av;
  M->L = bp->layer;
  M->SL = (const double(*)[2])bp->slab;
  M->sa = bp->slice_alpha, M->tex = b->tex;
  M->clr = bp->blk_clear;
  M->boff = bp->blk_off;
  const size_t tst[3] = {1, (size_t)b->n[0], (size_t)b->n[0] * (size_t)b->n[1]};
  M->ts_a = tst[a], M->ts_u = tst[au], M->ts_v = tst[av];
  M->bs_u = au == 0 ? 1 : au == 1 ? (size_t)b->nblk[0] : (size_t)b->nblk[0] * (size_t)b->nblk[1];
  M->bs_v = av == 1 ? (size_t)b->nblk[0] : (size_t)b->nblk[0] * (size_t)b->nblk[1];
  M->inv_unit = J->inv_unit;
  M->box_u = (double)b->box[au], M->box_v = (double)b->box[av], M->ist = b->inv_stride;
  M->bord = b->border, M->ulo_u = b->ulo[au], M->uhi_u = b->uhi[au], M->ulo_v = b->ulo[av],
  M->uhi_v = b->uhi[av];
  M->x0_u = (b->pos[au][0] - M->box_u) * M->ist;
  M->x1_u = (b->pos[au][b->n[au] - 1] - M->box_u) * M->ist;
  M->x0_v = (b->pos[av][0] - M->box_v) * M->ist;
  M->x1_v = (b->pos[av][b->n[av] - 1] - M->box_v) * M->ist;
}

/* The slices of brick M->b that the ray (ro, rd) meets inside it, [tin, tout], composited
 * front to back into sum (colour, opacity, volume depth): the slices-only case of
 * render_tile's loop (no polygon fragment of the pixel in this brick), with the same samples
 * and sums, and empty space skipped a block at a time. */
static void march(const mbrick *M, const double ro[3], const double rd[3], double tin,
                  double tout, int j0, int j1, double sum[5]) {
  const render_brick *b = M->b;
  const render_tf_table *tf = M->tf;
  const int a = M->a, au = M->au, av = M->av;
  const double roa = ro[a], rou = ro[au], rov = ro[av], rdu = rd[au], rdv = rd[av];
  const double inv_da = 1 / rd[a];
  const int step = rd[a] >= 0 ? 1 : -1, lo_i = inv_da > 0 ? 0 : 1;
  const double *L = M->L;
  const double(*SL)[2] = M->SL;
  const float *sa = M->sa, *tex = M->tex;
  const uint8_t *clr = M->clr;
  const uint32_t *boff = M->boff;
  const size_t ts_a = M->ts_a, ts_u = M->ts_u, ts_v = M->ts_v;
  const size_t bs_u = M->bs_u, bs_v = M->bs_v;
  /* slices per cell of travel across u and v (for the skip's estimate) */
  const double gu = fabs(rdu * inv_da), gv = fabs(rdv * inv_da);
  const int up = rdu * step * inv_da > 0, vp = rdv * step * inv_da > 0;
  const double inv_unit = M->inv_unit;
  const double box_u = M->box_u, box_v = M->box_v, ist = M->ist;
  const int bord = M->bord, ulo_u = M->ulo_u, uhi_u = M->uhi_u, ulo_v = M->ulo_v,
            uhi_v = M->uhi_v;
  const double x0_u = M->x0_u, x1_u = M->x1_u, x0_v = M->x0_v, x1_v = M->x1_v;
  double cr = sum[0], cg = sum[1], cb = sum[2], acc = sum[3], vd = sum[4];
  int nsl = j1 - j0 + 1;
  for (int s = 0; s < nsl && acc < OPAQUE; s++) {
    int j = step > 0 ? j0 + s : j1 - s;
    if (sa[j] <= 0) continue; /* nothing to see on this slice */
    double ta = (SL[j][lo_i] - roa) * inv_da, tb = (SL[j][1 - lo_i] - roa) * inv_da;
    if (ta < tin) ta = tin;
    if (tb > tout) tb = tout;
    double len = tb - ta;
    if (!(len > 0)) continue;
    double t = (L[j] - roa) * inv_da, val;
    if (t >= ta && t <= tb) {
      int ti = j + b->border, iu, iv;
      double fu, fv;
      /* render_locate, its uniform cells inline */
      double xu = (rou + t * rdu - box_u) * ist, xv = (rov + t * rdv - box_v) * ist;
      iu = (int)xu, iv = (int)xv;
      if (xu >= 0 && iu + bord >= ulo_u && iu + bord <= uhi_u && xu > x0_u && xu < x1_u)
        fu = xu - iu, iu += bord;
      else
        render_locate(b, au, rou + t * rdu, &iu, &fu);
      if (xv >= 0 && iv + bord >= ulo_v && iv + bord <= uhi_v && xv > x0_v && xv < x1_v)
        fv = xv - iv, iv += bord;
      else
        render_locate(b, av, rov + t * rdv, &iv, &fv);
      if (clr) {
        unsigned U = (unsigned)iu / RENDER_BLOCK, V = (unsigned)iv / RENDER_BLOCK;
        size_t k = boff[j] + U * bs_u + V * bs_v;
        if (clr[k]) {
          /* clear: skip ahead to the last slice whose sample lies in this block. The
           * samples move monotonically along the ray and a block is an interval of cells
           * on each axis, so if that slice's sample is on its slice and in this block,
           * every sample between is too, and each would have been skipped here. */
          double cu = (double)iu + fu, cv = (double)iv + fv;
          double du = up ? (double)(RENDER_BLOCK * (U + 1)) - cu : cu - (double)(RENDER_BLOCK * U);
          double dv = vp ? (double)(RENDER_BLOCK * (V + 1)) - cv : cv - (double)(RENDER_BLOCK * V);
          int kk = nsl - 1 - s;
          if (gu > 0 && du < kk * gu) kk = (int)(du / gu);
          if (gv > 0 && dv < kk * gv) kk = (int)(dv / gv);
          if (kk > RENDER_BLOCK) kk = RENDER_BLOCK; /* the block's layers along axis */
          while (kk >= 1 && boff[step > 0 ? j + kk : j - kk] != boff[j]) kk--;
          if (kk < 1) continue;
          int j2 = step > 0 ? j + kk : j - kk, iu2, iv2;
          double t2 = (L[j2] - roa) * inv_da, f2;
          if (!(t2 >= tin && t2 <= tout)) continue;
          render_locate(b, au, rou + t2 * rdu, &iu2, &f2);
          if ((unsigned)iu2 / RENDER_BLOCK != U) continue;
          render_locate(b, av, rov + t2 * rdv, &iv2, &f2);
          if ((unsigned)iv2 / RENDER_BLOCK != V) continue;
          s += kk;
          continue;
        }
      }
      const float *tp = tex + (size_t)ti * ts_a + (size_t)iu * ts_u + (size_t)iv * ts_v;
      double c0 = tp[0] + fu * (tp[ts_u] - tp[0]);
      double c1 = tp[ts_v] + fu * (tp[ts_v + ts_u] - tp[ts_v]);
      val = c0 + fv * (c1 - c0);
    } else { /* the ray leaves the brick short of the slice: sample where it leaves */
      if (t < ta) t = ta;
      if (t > tb) t = tb;
      double p3[3] = {ro[0] + t * rd[0], ro[1] + t * rd[1], ro[2] + t * rd[2]};
      val = render_brick_sample(b, p3);
    }
    composite(tf, val, len * inv_unit, t, &cr, &cg, &cb, &acc, &vd);
  }
  sum[0] = cr, sum[1] = cg, sum[2] = cb, sum[3] = acc, sum[4] = vd;
}

static void render_tile(void *ctx, size_t task, int worker) {
  job *J = ctx;
  if (atomic_load(&J->nomem) || atomic_load(&J->cancel)) return;
  const hoct_render_data *d = J->d;
  const render_view *v = J->v;
  const render_plan *P = J->p;
  const render_tf_table *tf = P->tf;
  int tx = (int)(task % (size_t)J->tiles_x), ty = (int)(task / (size_t)J->tiles_x);
  int X0 = tx * TILE, Y0 = ty * TILE;
  int X1 = X0 + TILE - 1 < v->width - 1 ? X0 + TILE - 1 : v->width - 1;
  int Y1 = Y0 + TILE - 1 < v->height - 1 ? Y0 + TILE - 1 : v->height - 1;
  int tw = X1 - X0 + 1;
  double o[TILE * TILE][3], dir[TILE * TILE][3], dw[TILE * TILE][3], idir[TILE * TILE][3];
  double C[TILE * TILE][3], A[TILE * TILE], sdepth[TILE * TILE], vdepth[TILE * TILE];
  for (int y = Y0; y <= Y1; y++)
    for (int x = X0; x <= X1; x++) {
      int q = (y - Y0) * tw + (x - X0);
      render_view_ray(v, x, y, o[q], dir[q], dw[q]);
      for (int c = 0; c < 3; c++) idir[q][c] = dir[q][c] != 0 ? 1 / dir[q][c] : 0;
      C[q][0] = C[q][1] = C[q][2] = A[q] = 0;
      sdepth[q] = vdepth[q] = INFINITY;
    }
  scratch *S = &J->sc_w[worker];
  int npix = tw * (Y1 - Y0 + 1), nopaque = 0; /* pixels at OPAQUE */
  for (int64_t bi = P->count - 1; bi >= 0; bi--) {
    if (nopaque == npix) break; /* nothing behind can show in this tile */
    const render_brick_plan *bp = &P->b[bi];
    /* the pixels that can see the brick's pieces, or without pieces its visible blocks */
    const int *bb = bp->npieces ? bp->bbox : bp->vbbox;
    int rx0 = bb[0] > X0 ? bb[0] : X0, rx1 = bb[2] < X1 ? bb[2] : X1;
    int ry0 = bb[1] > Y0 ? bb[1] : Y0, ry1 = bb[3] < Y1 ? bb[3] : Y1;
    if (rx0 > rx1 || ry0 > ry1) continue;
    if (bp->vis_alpha <= 0 && bp->npieces == 0) continue;
    const render_brick *b = &d->bricks[bp->brick];
    int a = bp->axis, m = bp->nslices;
    int ax_u = a == 0 ? 1 : 0, ax_v = a == 2 ? 1 : 2; /* the slice's two axes */
    size_t tst[3] = {1, (size_t)b->n[0], (size_t)b->n[0] * (size_t)b->n[1]};
    size_t bst[3] = {1, (size_t)b->nblk[0], (size_t)b->nblk[0] * (size_t)b->nblk[1]};
    size_t ts_a = tst[a], ts_u = tst[ax_u], ts_v = tst[ax_v];
    size_t bs_u = bst[ax_u], bs_v = bst[ax_v];
    /* fragments of the brick's pieces in this rectangle */
    size_t nf = 0;
    for (size_t k = 0; k < bp->npieces; k++) {
      const render_piece *pc = &P->pieces[bp->piece0 + k];
      int px0 = (int)ceil(pc->bbox[0] - 0.5), px1 = (int)floor(pc->bbox[2] - 0.5);
      int py0 = (int)ceil(pc->bbox[1] - 0.5), py1 = (int)floor(pc->bbox[3] - 0.5);
      if (px0 < rx0) px0 = rx0;
      if (py0 < ry0) py0 = ry0;
      if (px1 > rx1) px1 = rx1;
      if (py1 > ry1) py1 = ry1;
      if (px0 > px1 || py0 > py1) continue;
      double(*s)[2] = P->screen + pc->v0;
      double area = 0;
      for (int i = 0; i < pc->n; i++) {
        const double *p0 = s[i], *p1 = s[(i + 1) % pc->n];
        area += p0[0] * p1[1] - p1[0] * p0[1];
      }
      if (area == 0) continue;
      double ori = area > 0 ? 1 : -1; /* the inside positive */
      const render_poly *poly = &d->polys[pc->poly];
      for (int y = py0; y <= py1; y++)
        for (int x = px0; x <= px1; x++) {
          if (!covers(s, pc->n, ori, x + 0.5, y + 0.5)) continue;
          int q = (y - Y0) * tw + (x - X0);
          if (A[q] >= OPAQUE) continue;
          double nd = poly->normal[0] * dir[q][0] + poly->normal[1] * dir[q][1] +
                      poly->normal[2] * dir[q][2];
          if (fabs(nd) < 1e-12) continue;
          double t = (poly->offset - (poly->normal[0] * o[q][0] + poly->normal[1] * o[q][1] +
                                      poly->normal[2] * o[q][2])) / nd;
          if (!(t > 0)) continue;
          if (nf == S->cap) {
            size_t nc = S->cap ? 2 * S->cap : 4096;
            frag *f = util_realloc(S->f, nc * sizeof *f);
            if (!f) {
              atomic_store(&J->nomem, 1);
              return;
            }
            S->f = f, S->cap = nc;
          }
          int32_t key = dir[q][a] >= 0 ? 2 * pc->slab + 1 : 2 * (m - 1 - pc->slab) - 1;
          S->f[nf++] = (frag){(uint32_t)q, key, t, (uint32_t)k};
        }
    }
    if (nf > 1) qsort(S->f, nf, sizeof *S->f, cmp_frag);
    size_t fi = 0;
    int vol = J->volume && bp->vis_alpha > 0;
    mbrick M;
    mbrick_setup(J, b, bp, &M);
    for (int y = ry0; y <= ry1; y++)
      for (int x = rx0; x <= rx1; x++) {
        int q = (y - Y0) * tw + (x - X0);
        while (fi < nf && S->f[fi].pix < (uint32_t)q) fi++;
        if (A[q] >= OPAQUE) continue;
        const double *ro = o[q], *rd = dir[q], *ri = idir[q];
        int j0 = 0, j1 = -1;
        double tin = 0, tout = INFINITY;
        if (vol && rd[a] != 0) {
          /* ray and brick box: the slices it can meet */
          int hit = 1;
          for (int c = 0; c < 3 && hit; c++) {
            double lo = (double)b->box[c], hi = (double)b->box[c + 3];
            if (rd[c] == 0) {
              if (ro[c] < lo || ro[c] > hi) hit = 0;
              continue;
            }
            double t0 = (lo - ro[c]) * ri[c], t1 = (hi - ro[c]) * ri[c];
            if (t0 > t1) { double w = t0; t0 = t1; t1 = w; }
            if (t0 > tin) tin = t0;
            if (t1 < tout) tout = t1;
            if (tin > tout) hit = 0;
          }
          /* the slices that can show: those whose slabs meet the box of the blocks that
           * are not clear (a sample outside it has opacity 0) */
          double vin = tin, vout = tout;
          for (int c = 0; c < 3 && hit; c++) {
            double lo = bp->vbox[c], hi = bp->vbox[c + 3];
            if (rd[c] == 0) {
              if (ro[c] < lo || ro[c] > hi) hit = 0;
              continue;
            }
            double t0 = (lo - ro[c]) * ri[c], t1 = (hi - ro[c]) * ri[c];
            if (t0 > t1) { double w = t0; t0 = t1; t1 = w; }
            if (t0 > vin) vin = t0;
            if (t1 < vout) vout = t1;
            if (vin > vout) hit = 0;
          }
          if (hit) {
            double a0 = ro[a] + vin * rd[a], a1 = ro[a] + vout * rd[a];
            if (a0 > a1) { double w = a0; a0 = a1; a1 = w; }
            /* strides are powers of two: the product is the quotient, exactly */
            double ist = b->inv_stride;
            j0 = (int)floor((a0 - bp->layer[0]) * ist) - 1;
            j1 = (int)ceil((a1 - bp->layer[0]) * ist) + 1;
            if (j0 < 0) j0 = 0;
            if (j1 > m - 1) j1 = m - 1;
          }
        }
        int step = rd[a] >= 0 ? 1 : -1;
        double inv_da = ri[a];
        int nsl = j1 >= j0 ? j1 - j0 + 1 : 0;
        /* the pixel's sums in registers, written back after the brick */
        double cr = C[q][0], cg = C[q][1], cb = C[q][2], acc = A[q], vd = vdepth[q];
        if (!(fi < nf && S->f[fi].pix == (uint32_t)q)) { /* slices only */
          if (nsl) {
            double sum[5] = {cr, cg, cb, acc, vd};
            march(&M, ro, rd, tin, tout, j0, j1, sum);
            C[q][0] = sum[0], C[q][1] = sum[1], C[q][2] = sum[2], A[q] = sum[3];
            vdepth[q] = sum[4];
            if (A[q] >= OPAQUE) nopaque++;
          }
          continue;
        }
        for (int s = 0; s <= nsl && acc < OPAQUE; s++) {
          int j = step > 0 ? j0 + s : j1 - s;
          int32_t skey = s < nsl ? (step > 0 ? 2 * j : 2 * (m - 1 - j)) : INT32_MAX;
          /* the fragments in front of this slice */
          while (fi < nf && S->f[fi].pix == (uint32_t)q && S->f[fi].key < skey && acc < OPAQUE) {
            const frag *f = &S->f[fi++];
            const render_piece *pc = &P->pieces[bp->piece0 + f->piece];
            double p3[3] = {ro[0] + f->t * rd[0], ro[1] + f->t * rd[1], ro[2] + f->t * rd[2]};
            double col[3];
            shade(J, b, &d->polys[pc->poly], p3, dw[q], col);
            double w = (1 - acc) * J->sc->material.opacity;
            cr += w * col[0], cg += w * col[1], cb += w * col[2];
            acc += w;
            if (w > 0 && sdepth[q] == INFINITY) sdepth[q] = f->t;
          }
          if (s == nsl) break;
          if (bp->slice_alpha[j] <= 0) continue; /* nothing to see on this slice */
          /* the ray's length inside the slice's slab (half way to its neighbours) and the
           * brick: exact for any direction, and the bricks' pieces of a ray add up to it */
          const double *L = bp->layer;
          double ta = ((j > 0 ? 0.5 * (L[j - 1] + L[j]) : L[j]) - ro[a]) * inv_da;
          double tb = ((j < m - 1 ? 0.5 * (L[j] + L[j + 1]) : L[j]) - ro[a]) * inv_da;
          if (ta > tb) { double w = ta; ta = tb; tb = w; }
          if (ta < tin) ta = tin;
          if (tb > tout) tb = tout;
          double len = tb - ta;
          if (!(len > 0)) continue;
          /* the sample: on the slice, or where the ray leaves the brick short of it */
          double t = (L[j] - ro[a]) * inv_da;
          int on = t >= ta && t <= tb;
          if (t < ta) t = ta;
          if (t > tb) t = tb;
          double val;
          if (on) {
            /* bilinear in the slice's texel layer (render_brick_sample_layer, inlined), after
             * the block's range says whether anything there can show */
            int ti = j + b->border, iu, iv;
            double fu, fv;
            render_locate(b, ax_u, ro[ax_u] + t * rd[ax_u], &iu, &fu);
            render_locate(b, ax_v, ro[ax_v] + t * rd[ax_v], &iv, &fv);
            if (bp->blk_clear &&
                bp->blk_clear[bp->blk_off[j] + (unsigned)iu / RENDER_BLOCK * bs_u +
                              (unsigned)iv / RENDER_BLOCK * bs_v])
              continue; /* nothing can show in this block */
            const float *tp = b->tex + (size_t)ti * ts_a + (size_t)iu * ts_u + (size_t)iv * ts_v;
            double c0 = tp[0] + fu * (tp[ts_u] - tp[0]);
            double c1 = tp[ts_v] + fu * (tp[ts_v + ts_u] - tp[ts_v]);
            val = c0 + fv * (c1 - c0);
          } else {
            double p3[3] = {ro[0] + t * rd[0], ro[1] + t * rd[1], ro[2] + t * rd[2]};
            val = render_brick_sample(b, p3);
          }
          composite(tf, val, len * J->inv_unit, t, &cr, &cg, &cb, &acc, &vd);
        }
        C[q][0] = cr, C[q][1] = cg, C[q][2] = cb, A[q] = acc, vdepth[q] = vd;
        if (acc >= OPAQUE) nopaque++;
        while (fi < nf && S->f[fi].pix == (uint32_t)q) fi++;
      }
  }
  const double *bg = J->sc->background;
  for (int y = Y0; y <= Y1; y++)
    for (int x = X0; x <= X1; x++) {
      int q = (y - Y0) * tw + (x - X0);
      double a = A[q] > 1 ? 1 : A[q];
      double ao = a + (1 - a) * bg[3];
      float *px = J->im->rgba + 4 * ((size_t)y * (size_t)v->width + (size_t)x);
      for (int c = 0; c < 3; c++) {
        double co = C[q][c] + (1 - a) * bg[c] * bg[3];
        double s = ao > 0 ? co / ao : 0;
        px[c] = (float)(s > 1 ? 1 : s < 0 ? 0 : s);
      }
      px[3] = (float)ao;
      J->im->depth[(size_t)y * (size_t)v->width + (size_t)x] =
          (float)(sdepth[q] < INFINITY ? sdepth[q] : vdepth[q]);
    }
  long done = atomic_fetch_add(&J->done, 1) + 1;
  if (worker == 0 && J->o && J->o->progress &&
      J->o->progress(J->o->progress_ctx, "render", (double)done / (double)J->ntiles))
    atomic_store(&J->cancel, 1);
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

hoct_status hoct_render_cpu(const hoct_render_data *d, const hoct_scene *sc,
                            const hoct_render_opts *o, hoct_image **out, hoct_render_stats *stats,
                            hoct_error *err) {
  *out = NULL;
  hoct_status st = hoct_scene_check(sc, err);
  if (st) return st;
  if (!d) return hoct_fail(err, HOCT_ERR_ARG, "render: no data");
  double t0 = now();
  render_view v;
  render_view_setup(d, sc, &v);
  int volume = sc->mode != HOCT_RENDER_SURFACE, surface = sc->mode != HOCT_RENDER_VOLUME;
  int threads = util_par_threads(o ? o->threads : 1);
  render_plan plan;
  if ((st = render_plan_build(d, &v, sc, volume, surface, threads, &plan, err))) return st;
  hoct_image *im = util_calloc(1, sizeof *im);
  size_t npx = (size_t)sc->width * (size_t)sc->height;
  if (im) {
    im->width = sc->width, im->height = sc->height;
    im->rgba = util_malloc(npx * 4 * sizeof(float));
    im->depth = util_malloc(npx * sizeof(float));
  }
  scratch *sw = util_calloc((size_t)threads, sizeof *sw);
  if (!im || !im->rgba || !im->depth || !sw) {
    hoct_image_free(im);
    free(sw);
    render_plan_free(&plan);
    return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for a %d x %d image",
                     sc->width, sc->height);
  }
  job J;
  memset(&J, 0, sizeof J);
  J.d = d, J.sc = sc, J.v = &v, J.p = &plan, J.im = im, J.o = o;
  J.tiles_x = (sc->width + TILE - 1) / TILE;
  J.tiles_y = (sc->height + TILE - 1) / TILE;
  J.ntiles = (long)J.tiles_x * J.tiles_y;
  J.volume = volume, J.surface = surface;
  J.unit = sc->tf.unit_distance > 0 ? sc->tf.unit_distance : d->min_spacing;
  J.inv_unit = 1 / J.unit;
  J.sc_w = sw;
  atomic_init(&J.nomem, 0);
  atomic_init(&J.cancel, 0);
  atomic_init(&J.done, 0);
  for (int l = 0; l < sc->lights; l++) render_view_light(&v, sc->light[l].direction, J.light[l]);
  util_par_run(threads, (size_t)J.ntiles, render_tile, &J);
  for (int w = 0; w < threads; w++) free(sw[w].f);
  free(sw);
  if (stats) {
    render_plan_stats(d, &plan, stats);
  }
  render_plan_free(&plan);
  if (atomic_load(&J.nomem)) {
    hoct_image_free(im);
    return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for fragments");
  }
  if (atomic_load(&J.cancel)) {
    hoct_image_free(im);
    return hoct_fail(err, HOCT_ERR_ARG, "render: cancelled");
  }
  if (stats) stats->seconds = now() - t0;
  *out = im;
  return HOCT_OK;
}
