/* render_internal.h: the render stage's own door. What a renderer shares, so that a second
 * renderer (OpenGL, src/render/gl.c, to come) reuses everything but the compositing:
 *
 *   scene.c, tf.c   the scene and the transfer function (hoct/render.h), parsed once; a
 *                   renderer classifies with render_tf_table (the same table on the CPU and,
 *                   as a 1D texture, on the GPU).
 *   camera.c        render_view: eye, frame and projection of one image, with the ray of a
 *                   pixel and the projection of a point, in index space (a GL renderer takes
 *                   render_view_matrix as its model-view-projection).
 *   data.c          hoct_render_data: per brick, its float texels and the texel lattice
 *                   (render_brick), and the surface polygons clipped exactly into the bricks
 *                   they overlap (render_poly, grouped by brick). View independent.
 *   slab.c          render_plan: for one view, the bricks in back-to-front octree order, each
 *                   with its slicing axis, its slice positions and thicknesses, and its
 *                   polygon pieces split at the slice planes, each piece with its slab index
 *                   and its screen coordinates (render_piece). A GL renderer draws, per brick
 *                   in plan order, slice quads from layer[nslices-1] down (or up) and, between
 *                   two slices, the pieces of that slab (or the whole polygons with two clip
 *                   planes at the slab's bounds).
 *   cpu.c           the CPU reference: tiles of pixels, each composited front to back from the
 *                   plan (slices and pieces in that order), on threads.
 *   png.c           PNG out through libpng, atomically.
 *
 * Order inside the stage (no circles): cpu -> slab -> camera, data; scene -> tf.
 */
#ifndef HOCT_RENDER_INTERNAL_H
#define HOCT_RENDER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include "hoct/render.h"

/* ---- transfer function table (tf.c) ----------------------------------------------------- */

#define RENDER_TF_TABLE 4096
#define RENDER_TF_LEVELS 13 /* 2^12 = RENDER_TF_TABLE */

/* The transfer function sampled at RENDER_TF_TABLE values evenly over [vmin, vmax] (linear
 * between entries when looked up): colour, opacity, and log(1 - opacity) for the opacity
 * correction. */
typedef struct render_tf_table {
  double vmin, scale;            /* entry = (v - vmin) * scale */
  float rgba[RENDER_TF_TABLE][4];
  float log1m[RENDER_TF_TABLE];  /* log(1 - a), a clamped below 1 - 1e-6 */
  float amax[RENDER_TF_LEVELS][RENDER_TF_TABLE]; /* amax[k][i]: largest a over entries
                                                    i .. i + 2^k - 1 (range maxima in O(1)) */
} render_tf_table;

void render_tf_table_build(const hoct_tf *tf, double vmin, double vmax, render_tf_table *t);
/* Largest opacity over the value range [lo, hi] (for skipping bricks that are all clear);
 * 0 for an empty range (lo > hi). */
float render_tf_table_max_alpha(const render_tf_table *t, double lo, double hi);

struct cJSON;
/* A transfer function from a JSON value (a preset name or file name string, or an object as
 * in hoct_scene_read); what names the member in messages ("scene.json: transfer_function"),
 * dir is where relative file names are looked for (may be NULL). */
hoct_status render_tf_from_json(const struct cJSON *v, const char *what, const char *dir,
                                hoct_tf *tf, hoct_error *err);

/* ---- prepared data (data.c) ------------------------------------------------------------- */

typedef struct render_brick {
  int level;
  int64_t ijk[3];
  int64_t box[6];        /* the node's samples: x0, y0, z0, x1, y1, z1 (the brick's region) */
  int64_t stride;
  double inv_stride;
  int n[3];              /* texels per axis, borders included */
  int border;
  double *pos[3];        /* texel positions per axis, n[a] each, non-decreasing */
  float *tex;            /* n0 * n1 * n2 values, x fastest */
  float vmin, vmax;      /* of its texels in the box (the only ones a volume sample reads;
                            the borders beyond it serve the gradient) */
  float *lmin[3], *lmax[3]; /* per axis, the range of each texel layer (n[a] each), over
                            the texels in the box (a layer outside it: empty, lo > hi) */
  int ulo[3], uhi[3];    /* per axis, the cells t in [ulo, uhi] lie on the uniform lattice:
                            pos[t] = box + (t - border) * stride, pos[t + 1] = pos[t] + stride */
  int nblk[3];           /* blocks of RENDER_BLOCK cells per axis (empty-space skipping) */
  float *bmin, *bmax;    /* per block, x fastest: the range of its texels in the box, the
                            faces shared with its neighbours included, so a cell's eight
                            corners (and a layer's four) lie in the block of its low corner */
  size_t poly0, npoly;   /* its polygons: data->polys[poly0 .. poly0 + npoly) */
} render_brick;

typedef struct render_poly {
  uint32_t v0;           /* first vertex in data->verts */
  uint8_t n;             /* vertices */
  double normal[3];      /* unit outward normal, index space */
  double offset;         /* normal . x = offset on the plane */
} render_poly;

struct hoct_render_data {
  int64_t dims[3];
  int depth;
  double m[3][3];        /* world = origin + m * index */
  double minv[3][3];
  double origin[3];
  double vmin, vmax;     /* value range of the volume */
  double min_spacing;
  render_brick *bricks;  /* in cut (octree) order */
  int64_t nbricks;
  render_poly *polys;
  size_t npolys;
  double (*verts)[3];    /* index coordinates */
  size_t nverts;
  int64_t surface_polygons; /* polygons given, before clipping into bricks */
  int64_t texture_bytes;
};

#define RENDER_BLOCK 4

/* The cell of b's texels along axis a that holds index position p, and the fraction in it:
 * the lattice is uniform (stride) from the region's start, but the borders may repeat a
 * position (clamped at the volume) and the last layer may be closer. */
static inline __attribute__((always_inline)) void render_locate(const render_brick *b, int a, double p, int *i, double *f) {
  const double *pos = b->pos[a];
  int n = b->n[a];
  if (p <= pos[0]) { *i = 0, *f = 0; return; }
  if (p >= pos[n - 1]) { *i = n - 2, *f = 1; return; }
  double u = (p - (double)b->box[a]) * b->inv_stride;
  int t = b->border + (u < 0 ? (int)u - 1 : (int)u);
  if (t >= b->ulo[a] && t <= b->uhi[a]) { /* the cell of the uniform lattice */
    double fr = u - (double)(t - b->border);
    *i = t, *f = fr < 0 ? 0 : fr > 1 ? 1 : fr;
    return;
  }
  if (t < 0) t = 0;
  if (t > n - 2) t = n - 2;
  while (t > 0 && pos[t] > p) t--;
  while (t < n - 2 && pos[t + 1] <= p) t++;
  double w = pos[t + 1] - pos[t];
  double fr = w > 0 ? (p - pos[t]) / w : 0;
  *i = t, *f = fr < 0 ? 0 : fr > 1 ? 1 : fr;
}

/* Trilinear value of brick b at index position p (clamped to the brick's texels). */
double render_brick_sample(const render_brick *b, const double p[3]);
/* The same on texel layer ti of axis a (p[a] is that layer's position): bilinear. */
double render_brick_sample_layer(const render_brick *b, int a, int ti, const double p[3]);
/* Gradient (index units) of b at p: the texels' central differences, interpolated
 * trilinearly. */
void render_brick_gradient(const render_brick *b, const double p[3], double g[3]);

/* ---- one view (camera.c) ---------------------------------------------------------------- */

typedef struct render_view {
  int width, height;
  hoct_projection projection;
  double eye[3], fwd[3], right[3], up[3]; /* world */
  double tan_half;       /* perspective: tan(fov / 2) / zoom */
  double half_w, half_h; /* orthographic: half the view's width and height, world units */
  double aspect;         /* width / height */
  double centre[3], radius; /* the volume's bounding sphere, world */
  double eye_index[3];   /* the eye in index space */
  double fwd_index[3];   /* the forward direction in index space (per world unit) */
  double m[3][3], minv[3][3], origin[3];
} render_view;

void render_view_setup(const hoct_render_data *d, const hoct_scene *sc, render_view *v);
/* The ray of pixel centre (px + 0.5, py + 0.5): origin o and direction dir in index space,
 * dir being one world unit long, and the same direction in world space. */
void render_view_ray(const render_view *v, int px, int py, double o[3], double dir[3],
                     double dir_world[3]);
/* Screen position (pixels, x right, y down; pixel centres at +0.5) and view depth of an index
 * point. Every point of a volume is in front of the eye (distance > 1 radius). */
void render_view_project(const render_view *v, const double p[3], double s[3]);
/* World point of an index point, and a world direction of an index-space normal (the
 * inverse transpose). */
void render_index_to_world(const render_view *v, const double p[3], double w[3]);
void render_normal_to_world(const render_view *v, const double n[3], double w[3]);
/* Column-major 4x4 model-view-projection of index space for a GL renderer (near and far
 * planes around the bounding sphere). */
void render_view_matrix(const render_view *v, float mvp[16]);
/* A light's direction given in camera space (x right, y up, z towards the viewer), as a unit
 * world vector. */
void render_view_light(const render_view *v, const double cam[3], double w[3]);

/* ---- per-view plan (slab.c) ------------------------------------------------------------- */

#define RENDER_PIECE_MAX (HOCT_XPOLYGON_MAX + 4)

typedef struct render_piece {
  uint32_t poly;         /* its polygon (data->polys) */
  int32_t slab;          /* between slice slab and slab + 1 */
  uint32_t v0;           /* first screen vertex in plan->screen */
  uint8_t n;
  float bbox[4];         /* screen x0, y0, x1, y1 */
} render_piece;

typedef struct render_brick_plan {
  int64_t brick;         /* index into data->bricks */
  int axis;              /* slices perpendicular to this index axis */
  int nslices;           /* texel layers inside the brick's region */
  const double *layer;   /* their positions along axis (into the brick's pos[axis]) */
  double *thick;         /* the index-space thickness each slice stands for (half way to
                            its neighbours). A GL renderer corrects opacity with thick /
                            |cos| of the view ray and the slice normal; the CPU renderer
                            takes the ray's real segment in the slab and the brick, which is
                            the same away from the brick's side faces and exact at them */
  double (*slab)[2];     /* per slice, its slab's bounds along axis (half way to the
                            neighbouring layers, the layer itself at the brick's faces) */
  uint32_t *blk_off;     /* per slice, the offset of its blocks along axis in blk_clear */
  float vis_alpha;       /* largest transfer-function opacity over the brick's values */
  float *slice_alpha;    /* per slice, the largest opacity its samples can have (its layer
                            and the two beside: 0 lets a renderer skip the slice) */
  double vbox[6];        /* index-space box of the blocks that are not clear: a sample
                            outside it has opacity 0 */
  uint8_t *blk_clear;    /* per block of the brick (render_brick.bmin), 1 where every value
                            it holds maps to opacity 0: a sample there is skipped (NULL when
                            no slice is drawn) */
  int bbox[4];           /* screen pixels covered: x0, y0, x1, y1 inclusive (x1 < x0: none) */
  int vbbox[4];          /* the same for vbox (none when no slice shows) */
  size_t piece0, npieces; /* into plan->pieces */
} render_brick_plan;

typedef struct render_plan {
  render_brick_plan *b;  /* back to front */
  int64_t count;
  render_piece *pieces;
  size_t npieces;
  double (*screen)[2];   /* piece vertices on screen */
  size_t nscreen;
  render_tf_table *tf;
  int64_t slices;
} render_plan;

/* Builds the plan of a view; volume = 0 leaves out slices (surface mode), surface = 0 the
 * pieces (volume mode). */
hoct_status render_plan_build(const hoct_render_data *d, const render_view *v,
                              const hoct_scene *sc, int volume, int surface, int threads,
                              render_plan *p, hoct_error *err);
void render_plan_free(render_plan *p);
/* The stats of a frame drawn from p (all but seconds, which is set to 0): bricks on screen,
 * texture bytes, slices, polygons, pieces. Shared by both renderers. */
void render_plan_stats(const hoct_render_data *d, const render_plan *p, hoct_render_stats *st);

/* ---- PNG (png.c) ------------------------------------------------------------------------ */

/* 8 bits per channel (channels 1..4) or 16 (grey), rows top first, written atomically. */
hoct_status render_png_write(const char *path, int width, int height, int channels, int bits,
                             const void *pixels, hoct_error *err);

#endif
