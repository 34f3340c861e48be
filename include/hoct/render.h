/* hoct/render.h: rendering (paper section 5, Fig. 4 and 6). The cut's texture bricks and the
 * terminal surface nodes' polygons composited in true depth order, after Kreeger and Kaufman,
 * "Mixing translucent polygons with volumes" (Vis '99), as the paper does.
 *
 * The algorithm (one renderer here, the CPU reference; an OpenGL one reuses everything but
 * the last step):
 *   1. The cut's bricks are visited in octree order for the view: at every octree node, its
 *      children in the order the eye's side of the node's three split planes gives (for a
 *      perspective view; the view direction's signs for an orthographic one). Any two cut
 *      nodes are separated by one of those planes, so the order is a true visibility order.
 *   2. In each brick, slices perpendicular to the brick axis most aligned with the direction
 *      from the eye to the brick's centre, one slice per texel layer (at the texels' own
 *      positions, the last layer of a brick clipped by the volume's edge included). A slice
 *      stands for its slab: half way to its neighbours, half a layer at the brick's faces.
 *      Samples are trilinear in the brick's texels, classified by the transfer function,
 *      and their opacity is corrected for the length L of the ray inside the slice's slab
 *      and the brick:
 *          alpha' = 1 - (1 - alpha)^(L / unit_distance),
 *      so that a constant medium gives Beer-Lambert's law exactly from any direction and
 *      two bricks sharing a face together give it one layer (no seam). A ray that leaves
 *      the brick through a side face short of a slice samples where it leaves.
 *   3. The surface polygons of the brick's region (every polygon of the encoding that meets
 *      the brick, clipped exactly to it: surface nodes coarser than a brick are clipped into
 *      every brick they overlap, Fig. 4 c-e) are split at the slice planes, and each piece is
 *      drawn in its slab: after the slice behind it and before the slice in front of it.
 *   4. The CPU renderer composites, per pixel, exactly that sequence (front to back, which
 *      is the same sum as back to front; a pixel stops once its opacity passes 0.999).
 *
 * Coordinates. Index space is the volume's continuous sample positions (sample (i, j, k) at
 * (i, j, k)); world space is origin + direction * (spacing * index), as hoct_volume_world.
 * The camera lives in world space and orbits the volume's centre.
 *
 * Determinism. The image is a function of the inputs only: tiles of pixels are independent
 * and each is computed the same way on any thread, so every thread count gives the same
 * bytes.
 *
 * The library never prints; errors name the file (a scene or transfer function file) and the
 * field.
 */
#ifndef HOCT_RENDER_H
#define HOCT_RENDER_H

#include "hoct/common.h"
#include "hoct/cut.h"
#include "hoct/surface.h"
#include "hoct/tree.h"
#include "hoct/volume.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- transfer functions (src/render/tf.c) -------------------------------------------- */

#define HOCT_TF_MAX_POINTS 256

/* How the points' x are read. */
typedef enum hoct_tf_scale {
  HOCT_TF_DATA = 0,  /* x in data units */
  HOCT_TF_RANGE = 1  /* x from [first x, last x] stretched onto the volume's [min, max] (the
                        presets, in [0, 1]; ParaView's files, as ParaView applies a preset) */
} hoct_tf_scale;

/* One point: value x, colour r, g, b in [0, 1] and opacity a in [0, 1] per unit_distance. */
typedef struct hoct_tf_point {
  double x, r, g, b, a;
} hoct_tf_point;

/* Piecewise linear in x between the points, constant beyond the first and the last. Points
 * are strictly increasing in x. */
typedef struct hoct_tf {
  int count;                          /* 1 .. HOCT_TF_MAX_POINTS */
  hoct_tf_point p[HOCT_TF_MAX_POINTS];
  hoct_tf_scale scale;
  double unit_distance;               /* world length that opacity a is for; <= 0: the
                                         volume's smallest spacing */
} hoct_tf;

/* The presets by name: "ct-skin" (translucent skin, bone behind), "ct-bone" (bone only), "mri"
 * (a grey ramp); all in HOCT_TF_RANGE. Unknown names are refused (the message lists them). */
HOCT_API hoct_status hoct_tf_preset(const char *name, hoct_tf *tf, hoct_error *err);
/* Checks a transfer function: 1 .. HOCT_TF_MAX_POINTS points, finite, x strictly increasing,
 * colours and opacities in [0, 1]. The message names the first bad point. */
HOCT_API hoct_status hoct_tf_check(const hoct_tf *tf, hoct_error *err);
/* Reads a transfer function file: ParaView's colour-map JSON (a list of presets, the first
 * used, or one object: "RGBPoints": [x, r, g, b, ...] and optionally "Points": [x, a, mid,
 * sharpness, ...] for opacity, else an opacity ramp from 0 to 1 over the colour points;
 * HOCT_TF_RANGE), or hoct's own {"points": [[x, r, g, b, a], ...], "scale": "data"|"range",
 * "unit_distance": d}. */
HOCT_API hoct_status hoct_tf_read(const char *path, hoct_tf *tf, hoct_error *err);
/* Colour and opacity at value v for a volume whose values span [vmin, vmax]. */
HOCT_API void hoct_tf_eval(const hoct_tf *tf, double vmin, double vmax, double v, double rgba[4]);

/* ---- scenes (src/render/scene.c) ------------------------------------------------------ */

typedef enum hoct_render_mode {
  HOCT_RENDER_HYBRID = 0,  /* volume and surface, in depth order */
  HOCT_RENDER_VOLUME = 1,  /* the bricks only */
  HOCT_RENDER_SURFACE = 2  /* the polygons only (shaded from the bricks' gradient) */
} hoct_render_mode;

typedef enum hoct_projection {
  HOCT_PERSPECTIVE = 0,
  HOCT_ORTHOGRAPHIC = 1
} hoct_projection;

typedef enum hoct_normals {
  HOCT_NORMALS_GRADIENT = 0, /* from the volume's gradient at the fragment (the default:
                                DiscMC's few planes look smooth) */
  HOCT_NORMALS_FLAT = 1      /* the polygon's plane (terraces show) */
} hoct_normals;

/* Orbit camera around the centre of the volume's world bounding box. Azimuth turns about the
 * up axis (world z by default) from +x towards +y, elevation lifts towards up; at (0, 0)
 * the eye is on +x looking at the centre with +z up. With another up vector u the same
 * angles are taken in the frame (x', y', u) where x' is world x made perpendicular to u (or
 * world y when x is along u) and y' = u x x'. */
typedef struct hoct_camera {
  double azimuth, elevation;  /* degrees; elevation in [-90, 90] */
  double distance;            /* eye to centre, in radii of the bounding sphere; > 1 */
  double fov;                 /* vertical field of view, degrees, (0, 170); orthographic: the
                                 view height is 2 * distance * tan(fov / 2) radii */
  double zoom;                /* > 0: the image shows 1/zoom of that (default 1) */
  double up[3];               /* world direction shown upwards (default +z; a scan whose z
                                 runs from the top of the head down wants (0, 0, -1)); when
                                 it is along the view, +y (or +x) instead */
  hoct_projection projection;
} hoct_camera;

/* Surface material (Phong). */
typedef struct hoct_material {
  double color[3];           /* [0, 1] */
  double opacity;            /* [0, 1] */
  double ambient, diffuse, specular, shininess; /* >= 0; shininess >= 1 */
} hoct_material;

/* A directional light, its direction given in camera space (x right, y up, z towards the
 * viewer), pointing from the surface to the light: (0, 0, 1) is a head light. */
typedef struct hoct_light {
  double direction[3];
  double color[3];
  double intensity;
} hoct_light;

/* Largest image side and pixel count (checked before anything is allocated). */
#define HOCT_RENDER_MAX_SIDE 16384
#define HOCT_RENDER_MAX_PIXELS ((int64_t)1 << 26)

typedef struct hoct_scene {
  hoct_camera camera;
  int width, height;          /* pixels, 1 .. HOCT_RENDER_MAX_SIDE, product <=
                                 HOCT_RENDER_MAX_PIXELS */
  hoct_render_mode mode;
  hoct_tf tf;
  hoct_material material;
  int lights;                 /* 1 or 2 */
  hoct_light light[2];
  double background[4];       /* straight RGBA in [0, 1] */
  hoct_normals normals;
  double iso;                 /* the surface's isovalue (NaN: not given) */
} hoct_scene;

/* Defaults: azimuth 30, elevation 20, distance 3.5, fov 30, perspective, 512 x 512, hybrid,
 * the ct-bone transfer function, an ivory opaque material (ambient 0.15, diffuse 0.75,
 * specular 0.3, shininess 24), one head light, black opaque background, gradient normals, no
 * iso. */
HOCT_API void hoct_scene_init(hoct_scene *s);
/* Checks every field (ranges as above); the message names the field. */
HOCT_API hoct_status hoct_scene_check(const hoct_scene *s, hoct_error *err);
/* Reads a scene file (JSON) over s: the fields it gives replace those in s, the others stay.
 *   {"camera": {"azimuth": 30, "elevation": 20, "distance": 3.5, "fov": 30, "zoom": 1,
 *               "up": [0, 0, 1], "projection": "perspective" | "orthographic"},
 *    "image": {"width": 512, "height": 512},
 *    "mode": "hybrid" | "volume" | "surface",
 *    "iso": 1500,
 *    "transfer_function": "ct-bone" | "FILE.json" | {"preset": "ct-skin"} |
 *                         {"file": "FILE.json"} |
 *                         {"points": [[x, r, g, b, a], ...], "scale": "data" | "range",
 *                          "unit_distance": 1},
 *    "material": {"color": [r, g, b], "opacity": 1, "ambient": .15, "diffuse": .75,
 *                 "specular": .3, "shininess": 24},
 *    "lights": [{"direction": [x, y, z], "color": [r, g, b], "intensity": 1}, ...],
 *    "background": [r, g, b, a],
 *    "normals": "gradient" | "flat"}
 * An unknown member, a member of the wrong type or out of range, a light without
 * "direction", an image without "width" or "height" and a transfer function without points
 * or with points out of order are refused, the message naming the file and the member
 * ("scene.json: camera.fov: want a number in (0, 170), got 200"). A relative transfer
 * function file is found beside the scene file. On failure s is unchanged. */
HOCT_API hoct_status hoct_scene_read(const char *path, hoct_scene *s, hoct_error *err);
/* The same for a JSON text in memory; name is used in messages and dir (may be NULL) is where
 * relative files are looked for. */
HOCT_API hoct_status hoct_scene_parse(const char *json, size_t len, const char *name,
                                      const char *dir, hoct_scene *s, hoct_error *err);

/* ---- the prepared data (src/render/data.c) --------------------------------------------- */

/* What a renderer draws, independent of the view: the cut's bricks as float texels with
 * their lattice positions, and the surface's polygons clipped into the bricks they overlap.
 * Built once, rendered from any number of views (an orbit). */
typedef struct hoct_render_data hoct_render_data; /* opaque */

typedef struct hoct_render_opts {
  int threads;               /* <= 1: the calling thread only */
  hoct_progress_fn progress; /* called with "render" and the fraction done; non-zero stops
                                (HOCT_ERR_ARG, "cancelled") */
  void *progress_ctx;
} hoct_render_opts;

HOCT_API void hoct_render_opts_init(hoct_render_opts *o);

/* Prepares the bricks (cut and bricks, both required: hoct_cut_select and
 * hoct_cut_build_bricks of the same tree) and the surface (may be NULL: no polygons) of tree
 * t. The data keeps copies of what it needs; t, cut, bricks and s may be freed after. Memory:
 * 4 bytes per texel (floats, whatever the sample type) and about 60 bytes per polygon and
 * brick it meets. The surface's polygons come out on o->threads threads. */
HOCT_API hoct_status hoct_render_prepare(const hoct_tree *t, const hoct_cut *cut,
                                         const hoct_bricks *bricks, const hoct_hsurface *s,
                                         const hoct_render_opts *o, hoct_render_data **out,
                                         hoct_error *err);
/* The same from a polygon list (doubled index coordinates, surface.h), for tools and tests. */
HOCT_API hoct_status hoct_render_prepare_polygons(const hoct_tree *t, const hoct_cut *cut,
                                                  const hoct_bricks *bricks,
                                                  const hoct_xpolygon *polys, size_t npolys,
                                                  const hoct_render_opts *o,
                                                  hoct_render_data **out, hoct_error *err);
HOCT_API void hoct_render_data_free(hoct_render_data *d);

/* ---- images (src/render/cpu.c, png.c) --------------------------------------------------- */

typedef struct hoct_image {
  int width, height;
  float *rgba;   /* width * height * 4, straight (not premultiplied) colour, row 0 at the top,
                    the background composited under */
  float *depth;  /* width * height: distance (world units) from the eye to the first surface
                    fragment, or where the volume's opacity first passed 0.5; INFINITY where
                    neither */
} hoct_image;

HOCT_API void hoct_image_free(hoct_image *im);
/* PSNR (dB, peak 1) of b against a over the colour, premultiplied by alpha, of the pixels that
 * either covers (alpha > 0); INFINITY when they are equal or neither covers any. Same sizes. */
HOCT_API double hoct_image_psnr(const hoct_image *a, const hoct_image *b);

typedef struct hoct_render_stats {
  int64_t bricks;            /* bricks drawn (on screen) */
  int64_t texture_bytes;     /* texel bytes of the cut (native type, as a GPU would hold) */
  int64_t slices;            /* slices of the bricks that the transfer function does not clear */
  int64_t polygons;          /* polygons of the surface */
  int64_t pieces;            /* polygon pieces after clipping into bricks and slabs */
  double seconds;            /* wall clock of the frame */
} hoct_render_stats;

/* Renders one image of the data under the scene with the CPU reference renderer; the
 * scene is checked first. stats may be NULL. */
HOCT_API hoct_status hoct_render_cpu(const hoct_render_data *d, const hoct_scene *sc,
                                     const hoct_render_opts *o, hoct_image **out,
                                     hoct_render_stats *stats, hoct_error *err);

/* ---- the OpenGL renderer (src/render/gl.c, gl_egl.c) ---------------------------------- */

/* The same algorithm through OpenGL 3.3 core in a headless EGL context (a GPU through EGL's
 * device platform, else Mesa's surfaceless platform: llvmpipe), into a framebuffer object;
 * its image agrees with hoct_render_cpu's to within rounding (tests: PSNR > 30 dB over the
 * covered pixels). The depth holds the nearest surface fragment's distance (INFINITY where
 * no polygon is drawn: the volume's 0.5 opacity depth is the CPU renderer's alone). With no
 * EGL driver or device, or when built without OpenGL, every call fails with
 * HOCT_ERR_UNSUPPORTED and a one-line reason. */
typedef struct hoct_render_gl_context hoct_render_gl_context; /* opaque */

/* 1 when the library was built with OpenGL (it may still find no device at run time). */
HOCT_API int hoct_render_gl_built(void);
/* Whether OpenGL can be used here: opens and closes a context; on success info (may be NULL)
 * gets "RENDERER, OpenGL VERSION, EGL PLATFORM". */
HOCT_API hoct_status hoct_render_gl_probe(char *info, size_t cap, hoct_error *err);
/* A context holding d's bricks as textures (d must outlive it): render many views of the same
 * data without uploading again. Bricks beyond GL_MAX_3D_TEXTURE_SIZE or texture memory that
 * runs out are refused with a message that says so. */
HOCT_API hoct_status hoct_render_gl_open(const hoct_render_data *d, const hoct_render_opts *o,
                                         hoct_render_gl_context **out, hoct_error *err);
/* "RENDERER, OpenGL VERSION, EGL PLATFORM" of an open context. */
HOCT_API const char *hoct_render_gl_name(const hoct_render_gl_context *g);
/* One image of g's data under the scene, as hoct_render_cpu; stats may be NULL
 * (stats->seconds: the frame, uploads excluded). The context is made current on the calling
 * thread. */
HOCT_API hoct_status hoct_render_gl_draw(hoct_render_gl_context *g, const hoct_scene *sc,
                                         const hoct_render_opts *o, hoct_image **out,
                                         hoct_render_stats *stats, hoct_error *err);
HOCT_API void hoct_render_gl_close(hoct_render_gl_context *g);
/* Open, draw, close: one image, the same shape as hoct_render_cpu. */
HOCT_API hoct_status hoct_render_gl(const hoct_render_data *d, const hoct_scene *sc,
                                    const hoct_render_opts *o, hoct_image **out,
                                    hoct_render_stats *stats, hoct_error *err);

/* Writes the image as an 8-bit RGBA PNG, atomically (no partial file on any failure). */
HOCT_API hoct_status hoct_image_write_png(const hoct_image *im, const char *path,
                                          hoct_error *err);
/* Writes the depth as a 16-bit grey PNG: the nearest finite depth 0, the farthest 65534,
 * none 65535 (atomically). */
HOCT_API hoct_status hoct_image_write_depth_png(const hoct_image *im, const char *path,
                                                hoct_error *err);

#ifdef __cplusplus
}
#endif
#endif
