/* The OpenGL renderer (hoct/render.h): the CPU reference's algorithm drawn by OpenGL 3.3 core
 * in a headless EGL context (gl_egl.c) into a framebuffer object.
 *
 *   - one 3D texture per brick (R32F, the prepared float texels), linear filtering; a
 *     fragment maps its index position to texel coordinates through the brick's lattice,
 *     piecewise linear between knots (the lattice is uniform but for its clamped borders and
 *     a last layer closer at the volume's edge), as the CPU's locate does;
 *   - the transfer function as two 1D textures (render_tf_table: colour and opacity,
 *     log(1 - opacity)), linear between the table's entries as on the CPU;
 *   - per brick in plan order (back to front), the slice quads back to front, each a quad
 *     at the slice's layer over the brick's cross-section (widened by the distance a ray can
 *     travel sideways in its slab); a fragment takes the length of its ray inside the
 *     slice's slab and the brick, corrects the opacity for it and samples on the slice or
 *     where the ray leaves the brick short of it, exactly the CPU's rule;
 *   - between two slices, the polygon pieces of that slab: the whole polygon drawn with two
 *     clip planes (gl_ClipDistance) at the slab's bounds, shaded (Phong) with the texels'
 *     central differences (the CPU's gradient normals) or the polygon's plane;
 *   - premultiplied colour blended back to front (ONE, ONE_MINUS_SRC_ALPHA) into RGBA32F,
 *     and a second target with the eye distance of the nearest surface fragment; the
 *     background is composited under on the CPU after the read back, as cpu.c does.
 * Slices, pieces and their attributes of one brick are one draw call (the order inside a
 * draw is the blending order), so that a frame is as many draws as bricks. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "render/render_internal.h"
#include "util/alloc.h"

#ifdef HOCT_HAVE_GL
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>
#include "render/gl_egl.h"
#include "util/par.h"

#define KNOTS 16      /* lattice knots per axis of a brick */
#define VFLOATS 10    /* per vertex: position 3, info 4, normal 3 */
#define TILES 4       /* a slice's cross-section in TILES x TILES tiles, each drawn where its
                         texels can be seen */
#define TILE_PAD 3    /* texels beyond a tile that its samples may reach */

struct hoct_render_gl_context {
  render_egl egl;
  const hoct_render_data *d;
  GLuint prog, vao, vbo, tf_tex, fbo, fb_col, fb_dep;
  GLuint mprog, mfbo, fb_z; /* the opacity mask: its program, its framebuffer (fb_z only) and
                               the depth buffer that both framebuffers share */
  GLint m_col;
  int fb_w, fb_h;
  GLuint *tex;            /* per brick, 0: not uploaded (no texels) */
  float (*knot)[3][KNOTS][2];
  int (*nknot)[3];
  float **tiles;          /* per brick, per axis a, per texel layer, per tile of the cross-
                             section (TILES x TILES): min and max of the texels within TILE_PAD
                             of the tile (empty tiles of a slice are not drawn) */
  float (*reg)[12];       /* per axis: the longest uniform run of the lattice: lo, hi, texel
                             index at lo, texels per index unit (the shader's fast path) */
  GLint max_tex, max_3d, max_rb, max_vp[2];
  char name[256];
  /* uniforms */
  GLint u_mvp, u_axis, u_vol, u_tf, u_box_lo, u_reg_lo, u_reg_hi, u_reg_u, u_reg_scale, u_box_hi, u_knot, u_nknot, u_n, u_persp,
      u_eye, u_fwd, u_m, u_ninv, u_origin, u_eye_w, u_fwd_w, u_tf_vmin, u_tf_scale,
      u_inv_unit, u_light, u_lcol, u_lights, u_color, u_mat, u_opacity, u_gradient,
      u_l0, u_lstride, u_lhi, u_nsl, u_border, u_smask, u_fast, u_vbox_lo, u_vbox_hi;
  float *vbuf;            /* per-frame vertices */
  size_t vcap;
  size_t gl_cap;          /* bytes of the GL vertex buffer */
  int nz[RENDER_TF_TABLE + 1];         /* per frame: opaque table entries up to each */
  float tfv[RENDER_TF_TABLE][4];       /* per frame: the transfer-function texture */
};

static const char *VS =
    "#version 330 core\n"
    "layout(location = 0) in vec3 a_pos;\n"
    "layout(location = 1) in vec4 a_info;\n"
    "layout(location = 2) in vec3 a_nrm;\n"
    "uniform mat4 u_mvp;\n"
    "uniform int u_axis;\n"
    "out vec3 v_pos;\n"
    "flat out vec4 v_info;\n"
    "flat out vec3 v_nrm;\n"
    "void main() {\n"
    "  v_pos = a_pos; v_info = a_info; v_nrm = a_nrm;\n"
    "  gl_Position = u_mvp * vec4(a_pos, 1.0);\n"
    "  float c = a_pos[u_axis];\n"
    "  if (a_info.x > 0.5 && a_info.w > 0.5) {\n"
    "    gl_ClipDistance[0] = c - a_info.y; gl_ClipDistance[1] = a_info.z - c;\n"
    "  } else { gl_ClipDistance[0] = 1.0; gl_ClipDistance[1] = 1.0; }\n"
    "}\n";

/* The opacity mask (early ray termination): a screen-filling triangle that sets the depth
 * buffer to the near plane where the colour drawn so far is opaque (alpha >= 0.999, the CPU
 * renderer's threshold). The bricks are drawn front to back with the depth test on and depth
 * writes off, so every later fragment there fails the test before its shader runs. */
static const char *MVS =
    "#version 330 core\n"
    "void main() {\n"
    "  gl_Position = vec4(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0, -1.0, 1.0);\n"
    "}\n";

static const char *MFS =
    "#version 330 core\n"
    "uniform sampler2D m_col;\n"
    "void main() {\n"
    "  if (texelFetch(m_col, ivec2(gl_FragCoord.xy), 0).a < 0.999) discard;\n"
    "}\n";

static const char *FS =
    "#version 330 core\n"
    "#define KNOTS 16\n"
    "in vec3 v_pos;\n"
    "flat in vec4 v_info;\n"
    "flat in vec3 v_nrm;\n"
    "uniform sampler3D u_vol;\n"
    "uniform sampler1D u_tf;\n"

    "uniform int u_axis, u_persp, u_lights, u_gradient;\n"
    "uniform vec3 u_box_lo, u_box_hi, u_n, u_eye, u_fwd, u_origin, u_eye_w, u_fwd_w, u_color;\n"
    "uniform vec2 u_knot[3 * KNOTS];\n"
    "uniform ivec3 u_nknot;\n"
    "uniform vec3 u_reg_lo, u_reg_hi, u_reg_u, u_reg_scale;\n"
    "uniform mat3 u_m, u_ninv;\n"
    "uniform float u_tf_vmin, u_tf_scale, u_inv_unit, u_opacity;\n"
    "uniform float u_l0, u_lstride, u_lhi;\n"
    "uniform int u_nsl, u_border, u_fast;\n"
    "uniform vec3 u_vbox_lo, u_vbox_hi;\n"
    "uniform uvec2 u_smask;\n"
    "uniform vec3 u_light[2], u_lcol[2];\n"
    "uniform vec4 u_mat;\n"
    "layout(location = 0) out vec4 o_col;\n"
    "layout(location = 1) out vec4 o_dep;\n"
    "float tmap(int a, float p) {\n"
    "  int base = a * KNOTS, n = u_nknot[a];\n"
    "  vec2 k0 = u_knot[base];\n"
    "  if (p <= k0.x) return k0.y;\n"
    "  for (int i = 1; i < n; i++) {\n"
    "    vec2 k1 = u_knot[base + i];\n"
    "    if (p < k1.x) return k0.y + (p - k0.x) / (k1.x - k0.x) * (k1.y - k0.y);\n"
    "    k0 = k1;\n"
    "  }\n"
    "  return k0.y;\n"
    "}\n"
    "vec3 tc(vec3 p) {\n"
    "  if (all(greaterThanEqual(p, u_reg_lo)) && all(lessThanEqual(p, u_reg_hi)))\n"
    "    return (u_reg_u + (p - u_reg_lo) * u_reg_scale + 0.5) / u_n;\n"
    "  return (vec3(tmap(0, p.x), tmap(1, p.y), tmap(2, p.z)) + 0.5) / u_n;\n"
    "}\n"
    "vec3 tk(vec3 p) {\n" /* texel coordinates (texel centres at integers) */
    "  if (all(greaterThanEqual(p, u_reg_lo)) && all(lessThanEqual(p, u_reg_hi)))\n"
    "    return u_reg_u + (p - u_reg_lo) * u_reg_scale;\n"
    "  return vec3(tmap(0, p.x), tmap(1, p.y), tmap(2, p.z));\n"
    "}\n"
    "float layer(int j) { return j == u_nsl - 1 ? u_lhi : u_l0 + float(j) * u_lstride; }\n"
    /* slice j's slab along the ray, within [tin, tout]: false when empty or the slice clear */
    "bool slab_len(int j, float L, float pa, float inv_da, float tin, float tout,\n"
    "              out float ta, out float tb) {\n"
    "  ta = 0.0; tb = 0.0;\n"
    "  if (((j < 32 ? u_smask.x >> j : u_smask.y >> (j - 32)) & 1u) == 0u) return false;\n"
    "  float lo = ((j > 0 ? 0.5 * (layer(j - 1) + L) : L) - pa) * inv_da;\n"
    "  float hi = ((j < u_nsl - 1 ? 0.5 * (L + layer(j + 1)) : L) - pa) * inv_da;\n"
    "  ta = max(min(lo, hi), tin); tb = min(max(lo, hi), tout);\n"
    "  return tb - ta > 0.0;\n"
    "}\n"
    /* [ta, tb] narrowed to where the ray p + t dir is inside the brick's box; false where a
     * ray parallel to a face passes outside it */
    "bool in_box(vec3 p, vec3 dir, inout float ta, inout float tb) {\n"
    "  for (int c = 0; c < 3; c++) {\n"
    "    if (dir[c] == 0.0) {\n"
    "      if (p[c] < u_box_lo[c] || p[c] > u_box_hi[c]) return false;\n"
    "      continue;\n"
    "    }\n"
    "    float t0 = (u_box_lo[c] - p[c]) / dir[c], t1 = (u_box_hi[c] - p[c]) / dir[c];\n"
    "    ta = max(ta, min(t0, t1)); tb = min(tb, max(t0, t1));\n"
    "  }\n"
    "  return true;\n"
    "}\n"
    /* a sample of value val over length len, composited under acc */
    "void comp(inout vec4 acc, float val, float len) {\n"
    "  float u = clamp((val - u_tf_vmin) * u_tf_scale, 0.0, 4095.0);\n"
    "  vec4 c = texture(u_tf, (u + 0.5) / 4096.0);\n"
    "  if (c.a >= 0.0) return;\n"
    "  float ac = 1.0 - exp(len * u_inv_unit * c.a);\n"
    "  acc += (1.0 - acc.a) * vec4(c.rgb * ac, ac);\n"
    "}\n"
    "void main() {\n"
    "  vec3 dir;\n"
    "  if (u_persp == 1) { vec3 d = v_pos - u_eye; dir = d / length(u_m * d); }\n"
    "  else dir = u_fwd;\n"
    "  vec3 dw = normalize(u_m * dir);\n"
    "  if (v_info.x > 1.5) {\n" /* a brick without polygons: its slices, front to back */
    "    int a = u_axis, m = u_nsl;\n"
    "    vec3 p = v_pos;\n"
    "    float da = dir[a];\n"
    "    if (abs(da) < 1e-20) discard;\n"
    "    float tin = -1e30, tout = 1e30;\n"
    "    if (!in_box(p, dir, tin, tout) || !(tout > tin)) discard;\n"
    "    float vin = tin, vout = tout;\n" /* the slices: those whose slabs meet vbox */
    "    for (int c = 0; c < 3; c++) {\n"
    "      if (dir[c] == 0.0) continue;\n"
    "      float t0 = (u_vbox_lo[c] - p[c]) / dir[c], t1 = (u_vbox_hi[c] - p[c]) / dir[c];\n"
    "      vin = max(vin, min(t0, t1)); vout = min(vout, max(t0, t1));\n"
    "    }\n"
    "    if (vin > vout) discard;\n"
    "    float a0 = p[a] + vin * da, a1 = p[a] + vout * da;\n"
    "    int j0 = max(int(floor((min(a0, a1) - u_l0) / u_lstride)) - 1, 0);\n"
    "    int j1 = min(int(ceil((max(a0, a1) - u_l0) / u_lstride)) + 1, m - 1);\n"
    "    int step = da > 0.0 ? 1 : -1, js = da > 0.0 ? j0 : j1;\n"
    "    float inv_da = 1.0 / da;\n"
    "    int au = a == 0 ? 1 : 0, av = a == 2 ? 1 : 2;\n"
    "    ivec3 eu = ivec3(0), ev = ivec3(0);\n"
    "    eu[au] = 1; ev[av] = 1;\n"
    "    vec4 acc = vec4(0.0);\n"
    "    int s = 0, cnt = j1 - j0 + 1;\n" /* the ray enters through a side: trilinear */
    "    for (; s < cnt && acc.a < 0.999; s++) {\n"
    "      int j = js + step * s;\n"
    "      float L = layer(j), t = (L - p[a]) * inv_da, ta, tb;\n"
    "      if (t >= tin) break;\n"
    "      if (!slab_len(j, L, p[a], inv_da, tin, tout, ta, tb)) continue;\n"
    "      comp(acc, texture(u_vol, tc(p + clamp(t, ta, tb) * dir)).r, tb - ta);\n"
    "    }\n"
    "    for (; s < cnt && acc.a < 0.999; s++) {\n" /* on the slices: bilinear in the layer */
    "      int j = js + step * s;\n"
    "      float L = layer(j), t = (L - p[a]) * inv_da, ta, tb;\n"
    "      if (t > tout) break;\n"
    "      if (!slab_len(j, L, p[a], inv_da, tin, tout, ta, tb)) continue;\n"
    "      vec3 q = p + t * dir;\n"
    "      vec3 k = u_fast == 1 ? u_reg_u + (q - u_reg_lo) * u_reg_scale : tk(q);\n"
    "      ivec3 i = clamp(ivec3(floor(k)), ivec3(0), ivec3(u_n) - 2);\n"
    "      vec3 f = clamp(k - vec3(i), 0.0, 1.0);\n"
    "      i[a] = j + u_border;\n"
    "      float t00 = texelFetch(u_vol, i, 0).r, t10 = texelFetch(u_vol, i + eu, 0).r;\n"
    "      float t01 = texelFetch(u_vol, i + ev, 0).r, t11 = texelFetch(u_vol, i + eu + ev, 0).r;\n"
    "      comp(acc, mix(mix(t00, t10, f[au]), mix(t01, t11, f[au]), f[av]), tb - ta);\n"
    "    }\n"
    "    for (; s < cnt && acc.a < 0.999; s++) {\n" /* it leaves through a side */
    "      int j = js + step * s;\n"
    "      float L = layer(j), t = (L - p[a]) * inv_da, ta, tb;\n"
    "      if (!slab_len(j, L, p[a], inv_da, tin, tout, ta, tb)) continue;\n"
    "      comp(acc, texture(u_vol, tc(p + clamp(t, ta, tb) * dir)).r, tb - ta);\n"
    "    }\n"
    "    if (acc.a <= 0.0) discard;\n"
    "    o_col = acc;\n"
    "    o_dep = vec4(0.0);\n"
    "    return;\n"
    "  }\n"
    "  if (v_info.x < 0.5) {\n"
    "    vec3 p = v_pos; p[u_axis] = v_info.y;\n"
    "    float da = dir[u_axis];\n"
    "    if (abs(da) < 1e-20) discard;\n"
    "    float ta = (v_info.z - v_info.y) / da, tb = (v_info.w - v_info.y) / da;\n"
    "    if (ta > tb) { float w = ta; ta = tb; tb = w; }\n"
    "    if (!in_box(p, dir, ta, tb)) discard;\n"
    "    float len = tb - ta;\n"
    "    if (!(len > 0.0)) discard;\n"
    "    bool on = ta <= 0.0 && tb >= 0.0;\n"
    "    vec3 q = p + clamp(0.0, ta, tb) * dir;\n"
    "    if (on) q[u_axis] = v_info.y;\n"
    "    float val = texture(u_vol, tc(q)).r;\n"
    "    float u = clamp((val - u_tf_vmin) * u_tf_scale, 0.0, 4095.0);\n"
    "    vec4 c = texture(u_tf, (u + 0.5) / 4096.0);\n"
    "    if (c.a >= 0.0) discard; /* log(1 - a) = 0: clear */\n"
    "    float ac = 1.0 - exp(len * u_inv_unit * c.a);\n"
    "    o_col = vec4(c.rgb * ac, ac);\n"
    "    o_dep = vec4(0.0);\n"
    "    return;\n"
    "  }\n"
    "  vec3 n = vec3(0.0);\n"
    "  bool have = false;\n"
    "  if (u_gradient == 1) {\n"
    "    vec3 t = tc(v_pos), s = 1.0 / u_n;\n"
    "    vec3 g = vec3(texture(u_vol, t + vec3(s.x, 0, 0)).r - texture(u_vol, t - vec3(s.x, 0, 0)).r,\n"
    "                  texture(u_vol, t + vec3(0, s.y, 0)).r - texture(u_vol, t - vec3(0, s.y, 0)).r,\n"
    "                  texture(u_vol, t + vec3(0, 0, s.z)).r - texture(u_vol, t - vec3(0, 0, s.z)).r);\n"
    "    if (dot(g, g) > 1e-20) { n = normalize(u_ninv * (-g)); have = true; }\n"
    "  }\n"
    "  if (!have) n = normalize(u_ninv * v_nrm);\n"
    "  if (dot(n, dw) > 0.0) n = -n;\n"
    "  vec3 dif = vec3(0.0), spec = vec3(0.0);\n"
    "  for (int l = 0; l < u_lights; l++) {\n"
    "    vec3 L = u_light[l];\n"
    "    float nl = dot(n, L);\n"
    "    if (nl <= 0.0) continue;\n"
    "    vec3 h = L - dw;\n"
    "    float hl = length(h);\n"
    "    float nh = hl > 0.0 ? dot(n, h) / hl : 0.0;\n"
    "    float sp = nh > 0.0 ? pow(nh, u_mat.w) : 0.0;\n"
    "    dif += u_mat.y * nl * u_lcol[l];\n"
    "    spec += u_mat.z * sp * u_lcol[l];\n"
    "  }\n"
    "  vec3 col = min(u_color * (u_mat.x + dif) + spec, vec3(1.0));\n"
    "  o_col = vec4(col * u_opacity, u_opacity);\n"
    "  vec3 r = u_m * v_pos + u_origin - u_eye_w;\n"
    "  float depth = u_persp == 1 ? length(r) : dot(r, u_fwd_w);\n"
    "  o_dep = u_opacity > 0.0 ? vec4(depth, 0.0, 0.0, 1.0) : vec4(0.0);\n"
    "}\n";

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const char *gl_error_name(GLenum e) {
  switch (e) {
  case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
  case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
  case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
  case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
  case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
  default: return "a GL error";
  }
}

static hoct_status gl_check(const char *what, hoct_error *err) {
  GLenum e = glGetError(), first = e;
  while (e != GL_NO_ERROR) e = glGetError();
  if (first == GL_NO_ERROR) return HOCT_OK;
  if (first == GL_OUT_OF_MEMORY)
    return hoct_fail(err, HOCT_ERR_NOMEM, "render: OpenGL out of memory %s", what);
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: OpenGL %s %s", gl_error_name(first), what);
}

static GLuint compile(GLenum kind, const char *src, hoct_error *err, hoct_status *st) {
  GLuint s = glCreateShader(kind);
  glShaderSource(s, 1, &src, NULL);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[512] = "";
    glGetShaderInfoLog(s, sizeof log, NULL, log);
    char *nl = strchr(log, '\n');
    if (nl) *nl = 0;
    *st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: the GL driver refused the %s shader: %s",
                    kind == GL_VERTEX_SHADER ? "vertex" : "fragment", log);
    glDeleteShader(s);
    return 0;
  }
  return s;
}

/* The knots of axis a of brick b: (position, texel index) where the lattice's spacing changes;
 * between two knots texel coordinates are linear in the position. */
static int lattice_knots(const render_brick *b, int a, float k[KNOTS][2]) {
  const double *pos = b->pos[a];
  int n = b->n[a], c = 0;
  for (int t = 0; t < n; t++) {
    int keep = t == 0 || t == n - 1;
    if (!keep) {
      double w0 = pos[t] - pos[t - 1], w1 = pos[t + 1] - pos[t];
      keep = w0 != w1;
    }
    if (!keep) continue;
    if (c == KNOTS) return -1;
    k[c][0] = (float)pos[t], k[c][1] = (float)t;
    c++;
  }
  return c;
}

void hoct_render_gl_close(hoct_render_gl_context *g) {
  if (!g) return;
  if (g->egl.display && render_egl_current(&g->egl, NULL) == HOCT_OK) {
    if (g->tex && g->d) {
      for (int64_t i = 0; i < g->d->nbricks; i++)
        if (g->tex[i]) glDeleteTextures(1, &g->tex[i]);
    }
    if (g->tf_tex) glDeleteTextures(1, &g->tf_tex);
    if (g->fb_col) glDeleteTextures(1, &g->fb_col);
    if (g->fb_dep) glDeleteTextures(1, &g->fb_dep);
    if (g->fbo) glDeleteFramebuffers(1, &g->fbo);
    if (g->mfbo) glDeleteFramebuffers(1, &g->mfbo);
    if (g->fb_z) glDeleteRenderbuffers(1, &g->fb_z);
    if (g->mprog) glDeleteProgram(g->mprog);
    if (g->vbo) glDeleteBuffers(1, &g->vbo);
    if (g->vao) glDeleteVertexArrays(1, &g->vao);
    if (g->prog) glDeleteProgram(g->prog);
  }
  render_egl_close(&g->egl);
  free(g->tex);
  free(g->knot);
  free(g->nknot);
  free(g->reg);
  if (g->tiles && g->d)
    for (int64_t i = 0; i < g->d->nbricks; i++) free(g->tiles[i]);
  free(g->tiles);
  free(g->vbuf);
  free(g);
}

const char *hoct_render_gl_name(const hoct_render_gl_context *g) {
  return g ? g->name : "";
}

/* A program from a vertex and a fragment shader. */
static hoct_status link(const char *vsrc, const char *fsrc, GLuint *out, hoct_error *err) {
  hoct_status st = HOCT_OK;
  GLuint vs = compile(GL_VERTEX_SHADER, vsrc, err, &st);
  GLuint fs = vs ? compile(GL_FRAGMENT_SHADER, fsrc, err, &st) : 0;
  if (!vs || !fs) {
    if (vs) glDeleteShader(vs);
    return st;
  }
  GLuint prog = glCreateProgram();
  *out = prog;
  glAttachShader(prog, vs);
  glAttachShader(prog, fs);
  glLinkProgram(prog);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(prog, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[512] = "";
    glGetProgramInfoLog(prog, sizeof log, NULL, log);
    char *nl = strchr(log, '\n');
    if (nl) *nl = 0;
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: the GL driver could not link: %s", log);
  }
  return HOCT_OK;
}

/* The context, the program and the fixed objects (no data). */
static hoct_status open_context(hoct_render_gl_context **out, hoct_error *err) {
  *out = NULL;
  hoct_render_gl_context *g = util_calloc(1, sizeof *g);
  if (!g) return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for a GL context");
  hoct_status st = render_egl_open(&g->egl, err);
  if (st) {
    free(g);
    return st;
  }
  const char *ren = (const char *)glGetString(GL_RENDERER);
  const char *ver = (const char *)glGetString(GL_VERSION);
  snprintf(g->name, sizeof g->name, "%s, OpenGL %s, EGL %s", ren ? ren : "?", ver ? ver : "?",
           g->egl.platform);
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: OpenGL %d.%d, want 3.3 core (%s)", major,
                   minor, g->name);
    hoct_render_gl_close(g);
    return st;
  }
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &g->max_tex);
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &g->max_3d);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &g->max_rb);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, g->max_vp);
  if ((st = link(VS, FS, &g->prog, err)) || (st = link(MVS, MFS, &g->mprog, err))) {
    hoct_render_gl_close(g);
    return st;
  }
  g->m_col = glGetUniformLocation(g->mprog, "m_col");
#define U(x) g->x = glGetUniformLocation(g->prog, #x)
  U(u_mvp); U(u_axis); U(u_vol); U(u_tf); U(u_box_lo); U(u_reg_lo); U(u_reg_hi); U(u_reg_u); U(u_reg_scale); U(u_box_hi); U(u_knot);
  U(u_nknot); U(u_n); U(u_persp); U(u_eye); U(u_fwd); U(u_m); U(u_ninv); U(u_origin);
  U(u_eye_w); U(u_fwd_w); U(u_tf_vmin); U(u_tf_scale); U(u_inv_unit); U(u_light); U(u_lcol);
  U(u_lights); U(u_color); U(u_mat); U(u_opacity); U(u_gradient);
  U(u_l0); U(u_lstride); U(u_lhi); U(u_nsl); U(u_border); U(u_smask); U(u_fast); U(u_vbox_lo); U(u_vbox_hi);
#undef U
  glGenVertexArrays(1, &g->vao);
  glBindVertexArray(g->vao);
  glGenBuffers(1, &g->vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
  GLsizei stride = VFLOATS * sizeof(float);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, (void *)0);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, stride, (void *)(3 * sizeof(float)));
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, stride, (void *)(7 * sizeof(float)));
  for (GLuint i = 0; i < 3; i++) glEnableVertexAttribArray(i);
  glGenTextures(1, &g->tf_tex);
  glBindTexture(GL_TEXTURE_1D, g->tf_tex);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexImage1D(GL_TEXTURE_1D, 0, GL_RGBA32F, RENDER_TF_TABLE, 0, GL_RGBA, GL_FLOAT, NULL);
  glGenFramebuffers(1, &g->fbo);
  glGenFramebuffers(1, &g->mfbo);
  if ((st = gl_check("setting up", err))) {
    hoct_render_gl_close(g);
    return st;
  }
  *out = g;
  return HOCT_OK;
}

hoct_status hoct_render_gl_probe(char *info, size_t cap, hoct_error *err) {
  if (info && cap) info[0] = 0;
  hoct_render_gl_context *g;
  hoct_status st = open_context(&g, err);
  if (st) return st;
  if (info && cap) snprintf(info, cap, "%s", g->name);
  hoct_render_gl_close(g);
  return HOCT_OK;
}

/* first texel of tile k of n texels */
static int tile_start(int n, int k) {
  return (int)((int64_t)k * n / TILES);
}

/* The tiles' value ranges of brick b: axis a's at offset tile_offset(b, a). */
static size_t tile_offset(const render_brick *b, int a) {
  size_t off = 0;
  for (int c = 0; c < a; c++) off += (size_t)b->n[c] * TILES * TILES * 2;
  return off;
}

static float *brick_tiles(const render_brick *b) {
  float *t = util_malloc(sizeof(float) * tile_offset(b, 3));
  if (!t) return NULL;
  size_t sy = (size_t)b->n[0], sz = sy * (size_t)b->n[1];
  for (int a = 0; a < 3; a++) {
    int u = a == 0 ? 1 : 0, w = a == 2 ? 1 : 2;
    size_t st[3] = {1, sy, sz};
    float *o = t + tile_offset(b, a);
    for (int layer = 0; layer < b->n[a]; layer++)
      for (int kw = 0; kw < TILES; kw++)
        for (int ku = 0; ku < TILES; ku++) {
          int u0 = tile_start(b->n[u], ku) - TILE_PAD, u1 = tile_start(b->n[u], ku + 1) + TILE_PAD;
          int w0 = tile_start(b->n[w], kw) - TILE_PAD, w1 = tile_start(b->n[w], kw + 1) + TILE_PAD;
          if (u0 < 0) u0 = 0;
          if (w0 < 0) w0 = 0;
          if (u1 > b->n[u] - 1) u1 = b->n[u] - 1;
          if (w1 > b->n[w] - 1) w1 = b->n[w] - 1;
          float lo = INFINITY, hi = -INFINITY;
          for (int y = w0; y <= w1; y++)
            for (int x = u0; x <= u1; x++) {
              float v = b->tex[(size_t)layer * st[a] + (size_t)x * st[u] + (size_t)y * st[w]];
              if (v < lo) lo = v;
              if (v > hi) hi = v;
            }
          float *r = o + 2 * (((size_t)layer * TILES + (size_t)kw) * TILES + (size_t)ku);
          r[0] = lo, r[1] = hi;
        }
  }
  return t;
}

hoct_status hoct_render_gl_open(const hoct_render_data *d, const hoct_render_opts *o,
                                hoct_render_gl_context **out, hoct_error *err) {
  (void)o;
  *out = NULL;
  if (!d) return hoct_fail(err, HOCT_ERR_ARG, "render: no data");
  hoct_render_gl_context *g;
  hoct_status st = open_context(&g, err);
  if (st) return st;
  g->d = d;
  size_t nb = (size_t)(d->nbricks ? d->nbricks : 1);
  g->tex = util_calloc(nb, sizeof *g->tex);
  g->knot = util_calloc(nb, sizeof *g->knot);
  g->nknot = util_calloc(nb, sizeof *g->nknot);
  g->reg = util_calloc(nb, sizeof *g->reg);
  g->tiles = util_calloc(nb, sizeof *g->tiles);
  if (!g->tex || !g->knot || !g->nknot || !g->reg || !g->tiles) {
    hoct_render_gl_close(g);
    return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for %lld bricks",
                     (long long)d->nbricks);
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  for (int64_t i = 0; i < d->nbricks; i++) {
    const render_brick *b = &d->bricks[i];
    for (int a = 0; a < 3; a++) {
      if (b->n[a] > g->max_3d) {
        st = hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                       "render: brick %lld has %d x %d x %d texels, beyond this GL's "
                       "GL_MAX_3D_TEXTURE_SIZE %d (a smaller --brick)",
                       (long long)i, b->n[0], b->n[1], b->n[2], g->max_3d);
        hoct_render_gl_close(g);
        return st;
      }
      int c = lattice_knots(b, a, g->knot[i][a]);
      if (c < 1) {
        st = hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                       "render: brick %lld's lattice has more than %d knots on axis %d",
                       (long long)i, KNOTS, a);
        hoct_render_gl_close(g);
        return st;
      }
      g->nknot[i][a] = c;
      float *rg = g->reg[i] + 4 * a, best = -1;
      rg[0] = 1, rg[1] = 0, rg[2] = 0, rg[3] = 0; /* empty: lo > hi */
      for (int k = 0; k + 1 < c; k++) {
        float w = g->knot[i][a][k + 1][0] - g->knot[i][a][k][0];
        if (w > best && w > 0) {
          best = w;
          rg[0] = g->knot[i][a][k][0], rg[1] = g->knot[i][a][k + 1][0];
          rg[2] = g->knot[i][a][k][1];
          rg[3] = (g->knot[i][a][k + 1][1] - g->knot[i][a][k][1]) / w;
        }
      }
    }
    glGenTextures(1, &g->tex[i]);
    glBindTexture(GL_TEXTURE_3D, g->tex[i]);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, b->n[0], b->n[1], b->n[2], 0, GL_RED, GL_FLOAT,
                 b->tex);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
      while (glGetError() != GL_NO_ERROR) {}
      st = hoct_fail(err, e == GL_OUT_OF_MEMORY ? HOCT_ERR_NOMEM : HOCT_ERR_UNSUPPORTED,
                     "render: OpenGL %s uploading brick %lld of %lld (%lld texel bytes in all: "
                     "the GL's texture memory is too small, try a smaller --budget)",
                     gl_error_name(e), (long long)i, (long long)d->nbricks,
                     (long long)d->texture_bytes);
      hoct_render_gl_close(g);
      return st;
    }
  }
  for (int64_t i = 0; i < d->nbricks; i++)
    if (!(g->tiles[i] = brick_tiles(&d->bricks[i]))) {
      hoct_render_gl_close(g);
      return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for the bricks' tiles");
    }
  *out = g;
  return HOCT_OK;
}

/* ---- one frame ------------------------------------------------------------------------ */

typedef struct vbuilder {
  float *v;
  size_t n, cap; /* vertices */
  int nomem;
} vbuilder;

static void put(vbuilder *B, const double p[3], const float info[4], const double nrm[3]) {
  if (B->nomem) return;
  if (B->n == B->cap) {
    size_t nc = B->cap ? 2 * B->cap : 4096;
    float *q = util_realloc(B->v, nc * VFLOATS * sizeof(float));
    if (!q) {
      B->nomem = 1;
      return;
    }
    B->v = q, B->cap = nc;
  }
  float *o = B->v + B->n++ * VFLOATS;
  o[0] = (float)p[0], o[1] = (float)p[1], o[2] = (float)p[2];
  memcpy(o + 3, info, 4 * sizeof(float));
  o[7] = (float)nrm[0], o[8] = (float)nrm[1], o[9] = (float)nrm[2];
}

typedef struct pkey {
  double depth;
  size_t piece;
} pkey;

static int cmp_pkey(const void *a, const void *b) {
  const pkey *x = a, *y = b;
  if (x->depth != y->depth) return x->depth > y->depth ? -1 : 1; /* far first */
  return x->piece < y->piece ? -1 : x->piece > y->piece;
}

/* The pieces of slab s of brick plan bp, back to front (by their centroids' distance). */
static void emit_slab(vbuilder *B, const hoct_render_data *d, const render_view *v,
                      const render_plan *P, const render_brick_plan *bp, int s, pkey *keys,
                      const size_t *byslab, const size_t *start) {
  size_t nk = 0;
  for (size_t q = start[s]; q < start[s + 1]; q++) {
    size_t k = byslab[q];
    const render_piece *pc = &P->pieces[bp->piece0 + k];
    const render_poly *poly = &d->polys[pc->poly];
    double c[3] = {0, 0, 0}, w[3];
    for (int i = 0; i < poly->n; i++)
      for (int r = 0; r < 3; r++) c[r] += d->verts[poly->v0 + (uint32_t)i][r] / poly->n;
    render_index_to_world(v, c, w);
    double dd = 0;
    for (int r = 0; r < 3; r++)
      dd += v->projection == HOCT_PERSPECTIVE ? (w[r] - v->eye[r]) * (w[r] - v->eye[r])
                                              : (w[r] - v->eye[r]) * v->fwd[r];
    keys[nk++] = (pkey){dd, k};
  }
  if (nk > 1) qsort(keys, nk, sizeof *keys, cmp_pkey);
  int m = bp->nslices;
  for (size_t i = 0; i < nk; i++) {
    size_t k = keys[i].piece;
    const render_piece *pc = &P->pieces[bp->piece0 + k];
    const render_poly *poly = &d->polys[pc->poly];
    /* one piece of its polygon in this brick: drawn whole; else clipped to its slab */
    int alone = (k == 0 || P->pieces[bp->piece0 + k - 1].poly != pc->poly) &&
                (k + 1 == bp->npieces || P->pieces[bp->piece0 + k + 1].poly != pc->poly);
    float info[4] = {1, 0, 0, 0};
    if (!alone && m >= 2) {
      info[1] = (float)bp->layer[pc->slab];
      info[2] = (float)bp->layer[pc->slab + 1];
      info[3] = 1;
    }
    const double(*V)[3] = (const double(*)[3])d->verts + poly->v0;
    for (int t = 1; t + 1 < poly->n; t++) {
      put(B, V[0], info, poly->normal);
      put(B, V[t], info, poly->normal);
      put(B, V[t + 1], info, poly->normal);
    }
  }
}

/* What decides which tiles of a slice are drawn: the brick's tile ranges on the slicing axis
 * (NULL: the whole quad) and, per transfer-function entry, how many entries up to it have
 * opacity (a range is clear when none has). */
typedef struct tile_ctx {
  const float *ranges;
  const int *nz;               /* RENDER_TF_TABLE + 1 */
  const render_tf_table *tf;
} tile_ctx;

static int range_visible(const tile_ctx *T, double lo, double hi) {
  double a = (lo - T->tf->vmin) * T->tf->scale, b = (hi - T->tf->vmin) * T->tf->scale;
  int i0 = (int)floor(a), i1 = (int)ceil(b);
  if (i0 < 0) i0 = 0;
  if (i1 > RENDER_TF_TABLE - 1) i1 = RENDER_TF_TABLE - 1;
  if (i0 > RENDER_TF_TABLE - 1) i0 = RENDER_TF_TABLE - 1;
  if (i1 < 0) i1 = 0;
  return T->nz[i1 + 1] - T->nz[i0] > 0;
}

static void emit_quad(vbuilder *B, int a, int u, int w, double L, double u0, double u1, double w0,
                      double w1, const float info[4]) {
  double q[4][3];
  for (int c = 0; c < 4; c++) {
    q[c][a] = L;
    q[c][u] = (c & 1) ? u1 : u0;
    q[c][w] = (c & 2) ? w1 : w0;
  }
  static const double zero[3] = {0, 0, 0};
  static const int tri[6] = {0, 1, 3, 0, 3, 2};
  for (int i = 0; i < 6; i++) put(B, q[tri[i]], info, zero);
}

static void emit_slice(vbuilder *B, const render_brick *b, const render_brick_plan *bp, int j,
                       const double margin[3], const tile_ctx *T) {
  int a = bp->axis, u = a == 0 ? 1 : 0, w = a == 2 ? 1 : 2, m = bp->nslices;
  const double *L = bp->layer;
  float info[4] = {0, (float)L[j], (float)(j > 0 ? 0.5 * (L[j - 1] + L[j]) : L[j]),
                   (float)(j < m - 1 ? 0.5 * (L[j] + L[j + 1]) : L[j])};
  double U0 = (double)b->box[u] - margin[u], U1 = (double)b->box[u + 3] + margin[u];
  double W0 = (double)b->box[w] - margin[w], W1 = (double)b->box[w + 3] + margin[w];
  /* tiles only where a ray's samples stay within TILE_PAD texels of the tile it crosses */
  double st = (double)b->stride;
  if (!T || !T->ranges || margin[u] > 2 * st || margin[w] > 2 * st) {
    emit_quad(B, a, u, w, L[j], U0, U1, W0, W1, info);
    return;
  }
  int t = j + b->border, t0 = t > 0 ? t - 1 : 0, t1 = t < b->n[a] - 1 ? t + 1 : b->n[a] - 1;
  int vis[TILES][TILES], all = 1;
  for (int kw = 0; kw < TILES; kw++)
    for (int ku = 0; ku < TILES; ku++) {
      float lo = INFINITY, hi = -INFINITY;
      for (int l = t0; l <= t1; l++) {
        const float *r = T->ranges + 2 * (((size_t)l * TILES + (size_t)kw) * TILES + (size_t)ku);
        if (r[0] < lo) lo = r[0];
        if (r[1] > hi) hi = r[1];
      }
      vis[kw][ku] = range_visible(T, lo, hi);
      all &= vis[kw][ku];
    }
  if (all) {
    emit_quad(B, a, u, w, L[j], U0, U1, W0, W1, info);
    return;
  }
  /* the tiles' bounds: texel positions inside, the quad's widened edges outside */
  double bu[TILES + 1], bw[TILES + 1];
  for (int k = 0; k <= TILES; k++) {
    bu[k] = k == 0 ? U0 : k == TILES ? U1 : b->pos[u][tile_start(b->n[u], k)];
    bw[k] = k == 0 ? W0 : k == TILES ? W1 : b->pos[w][tile_start(b->n[w], k)];
  }
  for (int kw = 0; kw < TILES; kw++)
    for (int ku = 0; ku < TILES; ku++)
      if (vis[kw][ku] && bu[ku + 1] > bu[ku] && bw[kw + 1] > bw[kw])
        emit_quad(B, a, u, w, L[j], bu[ku], bu[ku + 1], bw[kw], bw[kw + 1], info);
}

/* How far a ray can go sideways (index units, per axis) while crossing half a slab of brick
 * b's slices: the half slab times the largest ratio of a sideways to the axial component of
 * a ray through the brick. */
static void slice_margin(const render_view *v, const render_brick *b, const render_brick_plan *bp,
                         double margin[3]) {
  int a = bp->axis;
  double ratio[3] = {0, 0, 0};
  for (int k = 0; k < 8; k++) {
    double p[3] = {(double)b->box[(k & 1) ? 3 : 0], (double)b->box[(k & 2) ? 4 : 1],
                   (double)b->box[(k & 4) ? 5 : 2]}, dir[3];
    for (int r = 0; r < 3; r++)
      dir[r] = v->projection == HOCT_PERSPECTIVE ? p[r] - v->eye_index[r] : v->fwd_index[r];
    double da = fabs(dir[a]);
    for (int r = 0; r < 3; r++) {
      double q = da > 0 ? fabs(dir[r]) / da : 64;
      if (q > 64) q = 64;
      if (q > ratio[r]) ratio[r] = q;
    }
  }
  double half = 0;
  for (int j = 0; j < bp->nslices; j++)
    if (bp->thick[j] > half) half = bp->thick[j];
  for (int r = 0; r < 3; r++) margin[r] = r == a ? 0 : 1.01 * ratio[r] * half + 1e-3;
}

/* 1 when brick plan bp's layers are u_l0 + j * stride but for the last (the shader's
 * layer()) */
static int layers_uniform(const render_brick *b, const render_brick_plan *bp) {
  const double *L = bp->layer;
  for (int j = 1; j + 1 < bp->nslices; j++)
    if (L[j] != L[0] + (double)j * (double)b->stride) return 0;
  return bp->nslices >= 1 && bp->nslices <= 64; /* u_smask: a bit a slice */
}

/* A brick without polygon pieces: the faces of its visible box (render_brick_plan.vbox)
 * that face the eye, each pixel's fragment marching the brick's slices front to back (the
 * same samples and sums as its slice quads, one blended fragment instead of one a slice). */
static void emit_march(vbuilder *B, const render_view *v, const render_brick_plan *bp) {
  static const float info[4] = {2, 0, 0, 0};
  static const double zero[3] = {0, 0, 0};
  static const int tri[6] = {0, 1, 3, 0, 3, 2};
  const double *x = bp->vbox;
  for (int a = 0; a < 3; a++)
    for (int side = 0; side < 2; side++) {
      double c = x[a + 3 * side];
      int faces = v->projection == HOCT_PERSPECTIVE
                      ? (side ? v->eye_index[a] > c : v->eye_index[a] < c)
                      : (side ? v->fwd_index[a] < 0 : v->fwd_index[a] > 0);
      if (!faces) continue;
      int u = a == 0 ? 1 : 0, w = a == 2 ? 1 : 2;
      double q[4][3];
      for (int k = 0; k < 4; k++) {
        q[k][a] = c;
        q[k][u] = (k & 1) ? x[u + 3] : x[u];
        q[k][w] = (k & 2) ? x[w + 3] : x[w];
      }
      for (int i = 0; i < 6; i++) put(B, q[tri[i]], info, zero);
    }
}

/* Brick plan bp's slices and pieces back to front into B. */
static void emit_brick(vbuilder *B, const hoct_render_data *d, const render_view *v,
                       const render_plan *P, const render_brick_plan *bp, int volume,
                       const tile_ctx *T,
                       pkey *keys, int *order, unsigned char *done, size_t *byslab,
                       size_t *start) {
  const render_brick *b = &d->bricks[bp->brick];
  int a = bp->axis, m = bp->nslices;
  const double *L = bp->layer;
  /* slices back to front: the farther from the eye's plane along a first */
  int no = 0;
  if (v->projection == HOCT_ORTHOGRAPHIC) {
    for (int j = 0; j < m; j++) order[no++] = v->fwd_index[a] >= 0 ? m - 1 - j : j;
  } else {
    double e = v->eye_index[a];
    int lo = 0, hi = m - 1;
    while (lo <= hi) {
      if (fabs(L[hi] - e) >= fabs(L[lo] - e)) order[no++] = hi--;
      else order[no++] = lo++;
    }
  }
  double margin[3];
  int vol = volume && bp->vis_alpha > 0;
  if (vol && bp->npieces == 0 && layers_uniform(b, bp)) {
    emit_march(B, v, bp);
    return;
  }
  if (vol) slice_margin(v, b, bp, margin);
  memset(done, 0, (size_t)(m > 1 ? m - 1 : 1));
  int has_pieces = bp->npieces > 0;
  if (has_pieces) { /* the pieces by slab (counting sort, in plan order within a slab) */
    int ns = m > 1 ? m - 1 : 1;
    memset(start, 0, sizeof(size_t) * (size_t)(ns + 1));
    for (size_t k = 0; k < bp->npieces; k++) start[P->pieces[bp->piece0 + k].slab + 1]++;
    for (int q = 0; q < ns; q++) start[q + 1] += start[q];
    for (size_t k = 0; k < bp->npieces; k++) byslab[start[P->pieces[bp->piece0 + k].slab]++] = k;
    for (int q = ns; q > 0; q--) start[q] = start[q - 1];
    start[0] = 0;
  }
  if (has_pieces && m < 2) {
    /* one slice: its pieces (slab 0) lie behind it for rays going up the axis (the CPU's
     * keys), in front of it otherwise */
    double e = v->projection == HOCT_PERSPECTIVE ? L[0] - v->eye_index[a] : v->fwd_index[a];
    if (e >= 0) emit_slab(B, d, v, P, bp, 0, keys, byslab, start);
    if (vol && m == 1 && bp->slice_alpha[0] > 0) emit_slice(B, b, bp, 0, margin, T);
    if (e < 0) emit_slab(B, d, v, P, bp, 0, keys, byslab, start);
    return;
  }
  for (int i = 0; i < no; i++) {
    int j = order[i];
    if (vol && bp->slice_alpha[j] > 0) emit_slice(B, b, bp, j, margin, T);
    if (has_pieces && i + 1 < no) {
      int jn = order[i + 1];
      if (abs(jn - j) == 1) {
        int s = j < jn ? j : jn;
        if (!done[s]) emit_slab(B, d, v, P, bp, s, keys, byslab, start);
        done[s] = 1;
      }
    }
  }
  if (has_pieces)
    for (int s = 0; s < m - 1; s++)
      if (!done[s]) emit_slab(B, d, v, P, bp, s, keys, byslab, start);
}

/* Vertices [v0, v1) of buf (whole triangles) in the reverse order of their triangles: a brick's
 * primitives emitted back to front become front to back, the order of the "under" blending.
 * The triangles of one face or quad do not overlap, so each pixel sees the same sequence
 * reversed. */
static void reverse_triangles(float *buf, size_t v0, size_t v1) {
  size_t nt = (v1 - v0) / 3;
  float tmp[3 * VFLOATS];
  for (size_t a = 0, b = nt ? nt - 1 : 0; a < b; a++, b--) {
    float *x = buf + (v0 + 3 * a) * VFLOATS, *y = buf + (v0 + 3 * b) * VFLOATS;
    memcpy(tmp, x, sizeof tmp);
    memcpy(x, y, sizeof tmp);
    memcpy(y, tmp, sizeof tmp);
  }
}

static hoct_status ensure_fb(hoct_render_gl_context *g, int w, int h, hoct_error *err) {
  if (g->fb_w == w && g->fb_h == h && g->fb_col) return HOCT_OK;
  int lim = g->max_tex;
  if (g->max_rb < lim) lim = g->max_rb;
  if (g->max_vp[0] < lim) lim = g->max_vp[0];
  if (g->max_vp[1] < lim) lim = g->max_vp[1];
  if (w > lim || h > lim)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                     "render: a %d x %d image is beyond this GL's largest framebuffer side %d",
                     w, h, lim);
  if (g->fb_col) glDeleteTextures(1, &g->fb_col);
  if (g->fb_dep) glDeleteTextures(1, &g->fb_dep);
  if (g->fb_z) glDeleteRenderbuffers(1, &g->fb_z);
  g->fb_col = g->fb_dep = g->fb_z = 0;
  g->fb_w = g->fb_h = 0;
  GLuint t[2];
  glGenTextures(2, t);
  for (int i = 0; i < 2; i++) {
    glBindTexture(GL_TEXTURE_2D, t[i]);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, NULL);
  }
  g->fb_col = t[0], g->fb_dep = t[1];
  glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t[0], 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, t[1], 0);
  glGenRenderbuffers(1, &g->fb_z);
  glBindRenderbuffer(GL_RENDERBUFFER, g->fb_z);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, g->fb_z);
  hoct_status st = gl_check("making the framebuffer", err);
  if (st) return st;
  GLenum fs = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (fs != GL_FRAMEBUFFER_COMPLETE)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                     "render: this GL cannot draw into a %d x %d RGBA32F framebuffer (status "
                     "0x%x)", w, h, (unsigned)fs);
  glBindFramebuffer(GL_FRAMEBUFFER, g->mfbo); /* the mask's: the depth buffer alone */
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, g->fb_z);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  fs = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if ((st = gl_check("making the mask's framebuffer", err))) return st;
  if (fs != GL_FRAMEBUFFER_COMPLETE)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                     "render: this GL cannot draw into a %d x %d depth framebuffer (status "
                     "0x%x)", w, h, (unsigned)fs);
  g->fb_w = w, g->fb_h = h;
  return HOCT_OK;
}

/* The opacity mask: the depth buffer set to the near plane wherever the colour drawn so far
 * is opaque (MFS); then back to the frame's framebuffer, program and state. */
static void mask_pass(hoct_render_gl_context *g, int W, int H) {
  glBindFramebuffer(GL_FRAMEBUFFER, g->mfbo);
  glViewport(0, 0, W, H);
  glDisable(GL_BLEND);
  glDisable(GL_CLIP_DISTANCE0);
  glDisable(GL_CLIP_DISTANCE1);
  glDepthFunc(GL_ALWAYS);
  glDepthMask(GL_TRUE);
  glUseProgram(g->mprog);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, g->fb_col);
  glUniform1i(g->m_col, 2);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindTexture(GL_TEXTURE_2D, 0); /* fb_col is drawn into again: no longer bound to a unit */
  glActiveTexture(GL_TEXTURE0);
  glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glEnable(GL_CLIP_DISTANCE0);
  glEnable(GL_CLIP_DISTANCE1);
  glUseProgram(g->prog);
}

hoct_status hoct_render_gl_draw(hoct_render_gl_context *g, const hoct_scene *sc,
                                const hoct_render_opts *o, hoct_image **out,
                                hoct_render_stats *stats, hoct_error *err) {
  *out = NULL;
  if (!g) return hoct_fail(err, HOCT_ERR_ARG, "render: no GL context");
  hoct_status st = hoct_scene_check(sc, err);
  if (st) return st;
  const hoct_render_data *d = g->d;
  double t0 = now();
  if ((st = render_egl_current(&g->egl, err))) return st;
  if ((st = ensure_fb(g, sc->width, sc->height, err))) return st;
  render_view v;
  render_view_setup(d, sc, &v);
  int volume = sc->mode != HOCT_RENDER_SURFACE, surface = sc->mode != HOCT_RENDER_VOLUME;
  int threads = util_par_threads(o ? o->threads : 1);
  render_plan plan;
  if ((st = render_plan_build(d, &v, sc, volume, surface, threads, &plan, err))) return st;
  /* the frame's vertices, and where each brick's start */
  int maxm = 1;
  size_t maxp = 1;
  for (int64_t i = 0; i < plan.count; i++) {
    if (plan.b[i].nslices > maxm) maxm = plan.b[i].nslices;
    if (plan.b[i].npieces > maxp) maxp = plan.b[i].npieces;
  }
  vbuilder B = {g->vbuf, 0, g->vcap, 0};
  int *nz = g->nz;
  nz[0] = 0;
  for (int i = 0; i < RENDER_TF_TABLE; i++) nz[i + 1] = nz[i] + (plan.tf->rgba[i][3] > 0);
  size_t *first = util_malloc(sizeof(size_t) * (size_t)(plan.count + 1));
  pkey *keys = util_malloc(sizeof *keys * maxp);
  int *order = util_malloc(sizeof(int) * (size_t)maxm);
  unsigned char *done = util_malloc((size_t)maxm);
  size_t *byslab = util_malloc(sizeof(size_t) * maxp), *start = util_malloc(sizeof(size_t) * (size_t)(maxm + 1));
  if (!first || !keys || !order || !done || !byslab || !start) B.nomem = 1;
  for (int64_t i = 0; i < plan.count && !B.nomem; i++) {
    first[i] = B.n;
    const render_brick_plan *bp = &plan.b[i];
    if (bp->bbox[0] > bp->bbox[2] || bp->bbox[1] > bp->bbox[3]) continue; /* off screen */
    tile_ctx T = {g->tiles[bp->brick] + tile_offset(&d->bricks[bp->brick], bp->axis), nz,
                  plan.tf};
    emit_brick(&B, d, &v, &plan, bp, volume, &T, keys, order, done, byslab, start);
    if (!B.nomem) reverse_triangles(B.v, first[i], B.n); /* drawn front to back */
  }
  free(byslab);
  free(start);
  if (!B.nomem) first[plan.count] = B.n;
  free(keys);
  free(order);
  free(done);
  g->vbuf = B.v, g->vcap = B.cap;
  if (B.nomem) {
    free(first);
    render_plan_free(&plan);
    return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for the frame's vertices");
  }
  /* the state of the frame */
  int W = sc->width, H = sc->height;
  glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
  const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, bufs);
  glViewport(0, 0, W, H);
  glDisable(GL_CULL_FACE);
  glEnable(GL_CLIP_DISTANCE0);
  glEnable(GL_CLIP_DISTANCE1);
  const float zero4[4] = {0, 0, 0, 0}, one = 1;
  glClearBufferfv(GL_COLOR, 0, zero4);
  glClearBufferfv(GL_COLOR, 1, zero4);
  glDepthMask(GL_TRUE);
  glClearBufferfv(GL_DEPTH, 0, &one);
  /* front to back, "under": dst += (1 - dst.alpha) src, premultiplied; the depth test
   * passes everywhere (the geometry lies within the near and far planes) until the mask
   * marks a pixel opaque */
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE);
  glUseProgram(g->prog);
  glBindVertexArray(g->vao);
  glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
  /* the buffer grows and is then rewritten in place: a new store every frame costs the
   * driver an allocation and its page faults */
  size_t bytes = B.n * VFLOATS * sizeof(float);
  if (bytes > g->gl_cap) {
    size_t cap = bytes + bytes / 4;
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)cap, NULL, GL_DYNAMIC_DRAW);
    g->gl_cap = cap;
  }
  if (bytes) glBufferSubData(GL_ARRAY_BUFFER, 0, (GLsizeiptr)bytes, B.v);
  /* transfer function: colour and log(1 - opacity) (0: clear), linear between entries */
  {
    float (*tfv)[4] = g->tfv;
    for (int i = 0; i < RENDER_TF_TABLE; i++) {
      memcpy(tfv[i], plan.tf->rgba[i], 3 * sizeof(float));
      tfv[i][3] = plan.tf->rgba[i][3] > 0 ? plan.tf->log1m[i] : 0;
    }
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_1D, g->tf_tex);
    glTexSubImage1D(GL_TEXTURE_1D, 0, 0, RENDER_TF_TABLE, GL_RGBA, GL_FLOAT, tfv);
  }
  glUniform1i(g->u_vol, 0);
  glUniform1i(g->u_tf, 1);
  float mvp[16];
  render_view_matrix(&v, mvp);
  glUniformMatrix4fv(g->u_mvp, 1, GL_FALSE, mvp);
  float m3[9], n3[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      m3[c * 3 + r] = (float)v.m[r][c];    /* column-major: world = m * index */
      n3[c * 3 + r] = (float)v.minv[c][r]; /* minv transposed, for normals */
    }
  glUniformMatrix3fv(g->u_m, 1, GL_FALSE, m3);
  glUniformMatrix3fv(g->u_ninv, 1, GL_FALSE, n3);
  glUniform1i(g->u_persp, v.projection == HOCT_PERSPECTIVE);
  glUniform3f(g->u_eye, (float)v.eye_index[0], (float)v.eye_index[1], (float)v.eye_index[2]);
  glUniform3f(g->u_fwd, (float)v.fwd_index[0], (float)v.fwd_index[1], (float)v.fwd_index[2]);
  glUniform3f(g->u_origin, (float)v.origin[0], (float)v.origin[1], (float)v.origin[2]);
  glUniform3f(g->u_eye_w, (float)v.eye[0], (float)v.eye[1], (float)v.eye[2]);
  glUniform3f(g->u_fwd_w, (float)v.fwd[0], (float)v.fwd[1], (float)v.fwd[2]);
  glUniform1f(g->u_tf_vmin, (float)plan.tf->vmin);
  glUniform1f(g->u_tf_scale, (float)plan.tf->scale);
  double unit = sc->tf.unit_distance > 0 ? sc->tf.unit_distance : d->min_spacing;
  glUniform1f(g->u_inv_unit, (float)(1 / unit));
  float light[2][3] = {{0}}, lcol[2][3] = {{0}};
  for (int l = 0; l < sc->lights; l++) {
    double w[3];
    render_view_light(&v, sc->light[l].direction, w);
    for (int c = 0; c < 3; c++) {
      light[l][c] = (float)w[c];
      lcol[l][c] = (float)(sc->light[l].color[c] * sc->light[l].intensity);
    }
  }
  glUniform3fv(g->u_light, 2, &light[0][0]);
  glUniform3fv(g->u_lcol, 2, &lcol[0][0]);
  glUniform1i(g->u_lights, sc->lights);
  const hoct_material *mat = &sc->material;
  glUniform3f(g->u_color, (float)mat->color[0], (float)mat->color[1], (float)mat->color[2]);
  glUniform4f(g->u_mat, (float)mat->ambient, (float)mat->diffuse, (float)mat->specular,
              (float)mat->shininess);
  glUniform1f(g->u_opacity, (float)mat->opacity);
  glUniform1i(g->u_gradient, sc->normals == HOCT_NORMALS_GRADIENT);
  glActiveTexture(GL_TEXTURE0);
  int cancelled = 0;
  /* the opacity mask after every sixteenth of the bricks drawn (each mask pass waits for the
   * drawing before it, so not after every brick) */
  int64_t ndraw = 0, since = 0, every;
  for (int64_t i = 0; i < plan.count; i++) ndraw += first[i + 1] > first[i];
  every = ndraw / 16 > 8 ? ndraw / 16 : 8;
  for (int64_t k = 0; k < plan.count; k++) {
    int64_t i = plan.count - 1 - k; /* front to back */
    size_t n = first[i + 1] - first[i];
    if (!n) continue;
    if (since == every) {
      since = 0;
      mask_pass(g, W, H);
    }
    since++;
    const render_plan *P = &plan;
    int64_t bi = P->b[i].brick;
    const render_brick *b = &d->bricks[bi];
    glBindTexture(GL_TEXTURE_3D, g->tex[bi]);
    glUniform1i(g->u_axis, P->b[i].axis);
    glUniform3f(g->u_box_lo, (float)b->box[0], (float)b->box[1], (float)b->box[2]);
    glUniform3f(g->u_box_hi, (float)b->box[3], (float)b->box[4], (float)b->box[5]);
    glUniform3f(g->u_n, (float)b->n[0], (float)b->n[1], (float)b->n[2]);
    glUniform3i(g->u_nknot, g->nknot[bi][0], g->nknot[bi][1], g->nknot[bi][2]);
    glUniform2fv(g->u_knot, 3 * KNOTS, &g->knot[bi][0][0][0]);
    const float *rg = g->reg[bi];
    glUniform3f(g->u_reg_lo, rg[0], rg[4], rg[8]);
    glUniform3f(g->u_reg_hi, rg[1], rg[5], rg[9]);
    glUniform3f(g->u_reg_u, rg[2], rg[6], rg[10]);
    glUniform3f(g->u_reg_scale, rg[3], rg[7], rg[11]);
    const render_brick_plan *bp = &P->b[i];
    glUniform1f(g->u_l0, (float)bp->layer[0]);
    glUniform1f(g->u_lstride, (float)b->stride);
    glUniform1f(g->u_lhi, (float)bp->layer[bp->nslices - 1]);
    glUniform1i(g->u_nsl, bp->nslices);
    glUniform1i(g->u_border, b->border);
    GLuint mask[2] = {0, 0}; /* the slices that can show */
    for (int j = 0; j < bp->nslices && j < 64; j++)
      if (bp->slice_alpha[j] > 0) mask[j >> 5] |= 1u << (j & 31);
    glUniform2ui(g->u_smask, mask[0], mask[1]);
    /* the slice's two axes on one uniform run of the lattice over the brick's box: the
     * texel coordinates of a sample without the knots */
    int a = bp->axis, fast = 1;
    for (int c = 0; c < 3; c++)
      if (c != a && !(rg[4 * c] <= (float)b->box[c] && rg[4 * c + 1] >= (float)b->box[c + 3]))
        fast = 0;
    glUniform1i(g->u_fast, fast);
    glUniform3f(g->u_vbox_lo, (float)bp->vbox[0], (float)bp->vbox[1], (float)bp->vbox[2]);
    glUniform3f(g->u_vbox_hi, (float)bp->vbox[3], (float)bp->vbox[4], (float)bp->vbox[5]);
    glDrawArrays(GL_TRIANGLES, (GLint)first[i], (GLsizei)n);
    if (o && o->progress && (k & 255) == 255 &&
        o->progress(o->progress_ctx, "render", 0.9 * (double)(k + 1) / (double)plan.count)) {
      cancelled = 1;
      break;
    }
  }
  free(first);
  glDisable(GL_DEPTH_TEST);
  size_t npx = (size_t)W * (size_t)H;
  hoct_image *im = util_calloc(1, sizeof *im);
  float *col = util_malloc(npx * 4 * sizeof(float)), *dep = util_malloc(npx * 4 * sizeof(float));
  if (im) {
    im->width = W, im->height = H;
    im->rgba = util_malloc(npx * 4 * sizeof(float));
    im->depth = util_malloc(npx * sizeof(float));
  }
  if (!im || !im->rgba || !im->depth || !col || !dep) {
    hoct_image_free(im);
    free(col);
    free(dep);
    render_plan_free(&plan);
    return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory for a %d x %d image", W, H);
  }
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, col);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, dep);
  st = gl_check("drawing the frame", err);
  if (!st && cancelled) st = hoct_fail(err, HOCT_ERR_ARG, "render: cancelled");
  if (st) {
    hoct_image_free(im);
    free(col);
    free(dep);
    render_plan_free(&plan);
    return st;
  }
  const double *bg = sc->background;
  for (int y = 0; y < H; y++) {
    const float *src = col + 4 * (size_t)(H - 1 - y) * (size_t)W;
    const float *ds = dep + 4 * (size_t)(H - 1 - y) * (size_t)W;
    for (int x = 0; x < W; x++) {
      double a = src[4 * x + 3];
      a = a > 1 ? 1 : a < 0 ? 0 : a;
      double ao = a + (1 - a) * bg[3];
      float *px = im->rgba + 4 * ((size_t)y * (size_t)W + (size_t)x);
      for (int c = 0; c < 3; c++) {
        double co = src[4 * x + c] + (1 - a) * bg[c] * bg[3];
        double s = ao > 0 ? co / ao : 0;
        px[c] = (float)(s > 1 ? 1 : s < 0 ? 0 : s);
      }
      px[3] = (float)ao;
      float dz = ds[4 * x]; /* alpha 1 where a surface fragment was drawn, else 0 */
      im->depth[(size_t)y * (size_t)W + (size_t)x] = ds[4 * x + 3] > 0 ? dz : INFINITY;
    }
  }
  free(col);
  free(dep);
  if (stats) {
    render_plan_stats(d, &plan, stats);
    stats->seconds = now() - t0;
  }
  render_plan_free(&plan);
  if (o && o->progress && o->progress(o->progress_ctx, "render", 1.0)) {
    hoct_image_free(im);
    return hoct_fail(err, HOCT_ERR_ARG, "render: cancelled");
  }
  *out = im;
  return HOCT_OK;
}

int hoct_render_gl_built(void) {
  return 1;
}

#else /* no OpenGL at build time */

struct hoct_render_gl_context {
  int unused;
};

static hoct_status no_gl(hoct_error *err) {
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                   "render: built without OpenGL (install libegl-dev and libgl-dev, "
                   "scripts/setup.sh, and build again)");
}

hoct_status hoct_render_gl_probe(char *info, size_t cap, hoct_error *err) {
  if (info && cap) info[0] = 0;
  return no_gl(err);
}

hoct_status hoct_render_gl_open(const hoct_render_data *d, const hoct_render_opts *o,
                                hoct_render_gl_context **out, hoct_error *err) {
  (void)d, (void)o;
  *out = NULL;
  return no_gl(err);
}

hoct_status hoct_render_gl_draw(hoct_render_gl_context *g, const hoct_scene *sc,
                                const hoct_render_opts *o, hoct_image **out,
                                hoct_render_stats *stats, hoct_error *err) {
  (void)g, (void)sc, (void)o, (void)stats;
  *out = NULL;
  return no_gl(err);
}

void hoct_render_gl_close(hoct_render_gl_context *g) {
  (void)g;
}

const char *hoct_render_gl_name(const hoct_render_gl_context *g) {
  (void)g;
  return "";
}

int hoct_render_gl_built(void) {
  return 0;
}
#endif

hoct_status hoct_render_gl(const hoct_render_data *d, const hoct_scene *sc,
                           const hoct_render_opts *o, hoct_image **out, hoct_render_stats *stats,
                           hoct_error *err) {
  *out = NULL;
  hoct_status st = hoct_scene_check(sc, err);
  if (st) return st;
  hoct_render_gl_context *g;
  if ((st = hoct_render_gl_open(d, o, &g, err))) return st;
  st = hoct_render_gl_draw(g, sc, o, out, stats, err);
  hoct_render_gl_close(g);
  return st;
}
