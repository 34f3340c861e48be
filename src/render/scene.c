/* Scenes: defaults, checks and the scene JSON file (hoct/render.h). Every member is checked
 * and named in the message. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "render/render_internal.h"
#include "util/util.h"

void hoct_scene_init(hoct_scene *s) {
  memset(s, 0, sizeof *s);
  s->camera.azimuth = 30;
  s->camera.elevation = 20;
  s->camera.distance = 3.5;
  s->camera.fov = 30;
  s->camera.zoom = 1;
  s->camera.up[2] = 1;
  s->camera.projection = HOCT_PERSPECTIVE;
  s->width = s->height = 512;
  s->mode = HOCT_RENDER_HYBRID;
  hoct_tf_preset("ct-bone", &s->tf, NULL);
  s->material.color[0] = 0.95, s->material.color[1] = 0.9, s->material.color[2] = 0.8;
  s->material.opacity = 1;
  s->material.ambient = 0.15;
  s->material.diffuse = 0.75;
  s->material.specular = 0.3;
  s->material.shininess = 24;
  s->lights = 1;
  s->light[0].direction[2] = 1;
  s->light[0].color[0] = s->light[0].color[1] = s->light[0].color[2] = 1;
  s->light[0].intensity = 1;
  s->background[3] = 1;
  s->normals = HOCT_NORMALS_GRADIENT;
  s->iso = NAN;
}

static int unit(double v) { return isfinite(v) && v >= 0 && v <= 1; }

hoct_status hoct_scene_check(const hoct_scene *s, hoct_error *err) {
  const hoct_camera *c = &s->camera;
  if (!isfinite(c->azimuth)) return hoct_fail(err, HOCT_ERR_ARG, "camera.azimuth: not finite");
  if (!isfinite(c->elevation) || c->elevation < -90 || c->elevation > 90)
    return hoct_fail(err, HOCT_ERR_ARG, "camera.elevation: want [-90, 90], got %g", c->elevation);
  if (!isfinite(c->distance) || c->distance <= 1 || c->distance > 1e6)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "camera.distance: want more than 1 (radii of the volume's bounding sphere), "
                     "got %g", c->distance);
  if (!isfinite(c->fov) || c->fov <= 0 || c->fov >= 170)
    return hoct_fail(err, HOCT_ERR_ARG, "camera.fov: want a number in (0, 170), got %g", c->fov);
  if (!isfinite(c->zoom) || c->zoom <= 0 || c->zoom > 1e6)
    return hoct_fail(err, HOCT_ERR_ARG, "camera.zoom: want a number > 0, got %g", c->zoom);
  double u2 = 0;
  for (int i = 0; i < 3; i++) {
    if (!isfinite(c->up[i])) return hoct_fail(err, HOCT_ERR_ARG, "camera.up: not finite");
    u2 += c->up[i] * c->up[i];
  }
  if (!(u2 > 0)) return hoct_fail(err, HOCT_ERR_ARG, "camera.up: zero");
  if (c->projection != HOCT_PERSPECTIVE && c->projection != HOCT_ORTHOGRAPHIC)
    return hoct_fail(err, HOCT_ERR_ARG, "camera.projection: unknown (%d)", (int)c->projection);
  if (s->width < 1 || s->height < 1 || s->width > HOCT_RENDER_MAX_SIDE ||
      s->height > HOCT_RENDER_MAX_SIDE ||
      (int64_t)s->width * s->height > HOCT_RENDER_MAX_PIXELS)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "image: %d x %d pixels (want 1 .. %d a side, at most %lld pixels)", s->width,
                     s->height, HOCT_RENDER_MAX_SIDE, (long long)HOCT_RENDER_MAX_PIXELS);
  if (s->mode != HOCT_RENDER_HYBRID && s->mode != HOCT_RENDER_VOLUME &&
      s->mode != HOCT_RENDER_SURFACE)
    return hoct_fail(err, HOCT_ERR_ARG, "mode: unknown (%d)", (int)s->mode);
  hoct_status st = hoct_tf_check(&s->tf, err);
  if (st) return st;
  const hoct_material *m = &s->material;
  for (int i = 0; i < 3; i++)
    if (!unit(m->color[i]))
      return hoct_fail(err, HOCT_ERR_ARG, "material.color: want [0, 1] each");
  if (!unit(m->opacity)) return hoct_fail(err, HOCT_ERR_ARG, "material.opacity: want [0, 1]");
  if (!isfinite(m->ambient) || m->ambient < 0 || !isfinite(m->diffuse) || m->diffuse < 0 ||
      !isfinite(m->specular) || m->specular < 0)
    return hoct_fail(err, HOCT_ERR_ARG, "material: ambient, diffuse and specular want >= 0");
  if (!isfinite(m->shininess) || m->shininess < 1 || m->shininess > 1e4)
    return hoct_fail(err, HOCT_ERR_ARG, "material.shininess: want 1 .. 10000, got %g",
                     m->shininess);
  if (s->lights < 1 || s->lights > 2)
    return hoct_fail(err, HOCT_ERR_ARG, "lights: want 1 or 2, got %d", s->lights);
  for (int l = 0; l < s->lights; l++) {
    const hoct_light *L = &s->light[l];
    double n2 = 0;
    for (int i = 0; i < 3; i++) {
      if (!isfinite(L->direction[i]))
        return hoct_fail(err, HOCT_ERR_ARG, "lights[%d].direction: not finite", l);
      n2 += L->direction[i] * L->direction[i];
      if (!unit(L->color[i])) return hoct_fail(err, HOCT_ERR_ARG, "lights[%d].color: want [0, 1]", l);
    }
    if (!(n2 > 0)) return hoct_fail(err, HOCT_ERR_ARG, "lights[%d].direction: zero", l);
    if (!isfinite(L->intensity) || L->intensity < 0 || L->intensity > 100)
      return hoct_fail(err, HOCT_ERR_ARG, "lights[%d].intensity: want 0 .. 100", l);
  }
  for (int i = 0; i < 4; i++)
    if (!unit(s->background[i]))
      return hoct_fail(err, HOCT_ERR_ARG, "background: want four numbers in [0, 1]");
  if (s->normals != HOCT_NORMALS_GRADIENT && s->normals != HOCT_NORMALS_FLAT)
    return hoct_fail(err, HOCT_ERR_ARG, "normals: unknown (%d)", (int)s->normals);
  if (isinf(s->iso)) return hoct_fail(err, HOCT_ERR_ARG, "iso: not finite");
  return HOCT_OK;
}

/* ---- JSON ------------------------------------------------------------------------------ */

typedef struct ctx {
  const char *name, *dir;
  hoct_error *err;
} ctx;

static hoct_status bad(ctx *c, const char *member, const char *fmt, const char *got) {
  return hoct_fail(c->err, HOCT_ERR_FORMAT, "%s: %s: %s%s%s", c->name, member, fmt,
                   got ? ", got " : "", got ? got : "");
}

/* A short rendering of a JSON value for messages. */
static const char *show(const cJSON *v, char *buf, size_t n) {
  if (cJSON_IsNumber(v)) snprintf(buf, n, "%g", v->valuedouble);
  else if (cJSON_IsString(v)) snprintf(buf, n, "\"%.60s\"", v->valuestring);
  else if (cJSON_IsBool(v)) snprintf(buf, n, "%s", cJSON_IsTrue(v) ? "true" : "false");
  else if (cJSON_IsNull(v)) snprintf(buf, n, "null");
  else if (cJSON_IsArray(v)) snprintf(buf, n, "an array of %d", cJSON_GetArraySize(v));
  else snprintf(buf, n, "an object");
  return buf;
}

static hoct_status num(ctx *c, const cJSON *v, const char *member, double lo, double hi,
                       int open_lo, double *out) {
  char b[96], want[128];
  if (open_lo) snprintf(want, sizeof want, "want a number in (%g, %g]", lo, hi);
  else snprintf(want, sizeof want, "want a number in [%g, %g]", lo, hi);
  if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble)) return bad(c, member, want, show(v, b, sizeof b));
  double x = v->valuedouble;
  if (x < lo || x > hi || (open_lo && x == lo)) return bad(c, member, want, show(v, b, sizeof b));
  *out = x;
  return HOCT_OK;
}

static hoct_status vec(ctx *c, const cJSON *v, const char *member, int n, double lo, double hi,
                       double *out) {
  char b[96], want[128];
  snprintf(want, sizeof want, "want an array of %d numbers in [%g, %g]", n, lo, hi);
  if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != n) return bad(c, member, want, show(v, b, sizeof b));
  int i = 0;
  double t[4];
  for (const cJSON *e = v->child; e; e = e->next, i++) {
    if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble) || e->valuedouble < lo ||
        e->valuedouble > hi)
      return bad(c, member, want, show(e, b, sizeof b));
    t[i] = e->valuedouble;
  }
  memcpy(out, t, sizeof(double) * (size_t)n);
  return HOCT_OK;
}

/* ---- the members, as tables ---------------------------------------------------------
 * Each object of the scene is read by read_object() from a table of its members: the key,
 * the kind of value and where it goes (an offset into the object being filled), the bounds
 * and the flags; a member of another kind has its own reader (M_READ). The members are read
 * in the file's order and the first problem is reported, then the missing required ones. */

typedef enum { M_NUM, M_VEC, M_WORD, M_READ } mkind;

enum {
  M_OPEN_LO = 1,  /* M_NUM: lo itself refused, (lo, hi] */
  M_OPEN_HI = 2,  /* M_NUM: hi itself refused too, said as (lo, hi) */
  M_WHOLE = 4,    /* M_NUM: a whole number */
  M_NONZERO = 8,  /* M_VEC: not all zero */
  M_REQUIRED = 16 /* missing is an error */
};

typedef struct member {
  const char *key;
  mkind kind;
  size_t off;                /* M_NUM, M_VEC: of the double(s); M_WORD: of the enum */
  int n;                     /* M_VEC: the numbers; M_WORD: the words */
  double lo, hi;             /* M_NUM, M_VEC: the accepted range */
  unsigned flags;
  const char *const *words;  /* M_WORD: the accepted strings and their values */
  const int *values;
  hoct_status (*read)(ctx *c, const cJSON *v, const char *member, void *obj); /* M_READ */
} member;

/* The enums written by M_WORD are int-sized (memcpy'd from an int). */
_Static_assert(sizeof(hoct_projection) == sizeof(int) && sizeof(hoct_render_mode) == sizeof(int)
                   && sizeof(hoct_normals) == sizeof(int), "enums are int-sized");

/* "a, b, c": the table's keys, for the unknown-member message. */
static void key_list(const member *t, int n, char *buf, size_t cap) {
  size_t at = 0;
  buf[0] = '\0';
  for (int i = 0; i < n && at < cap; i++) {
    int w = snprintf(buf + at, cap - at, "%s%s", i ? ", " : "", t[i].key);
    if (w < 0) break;
    at += (size_t)w;
  }
}

/* "\"a\", \"b\" or \"c\"": the accepted words, for the message. */
static void word_list(const member *m, char *buf, size_t cap) {
  size_t at = 0;
  at += (size_t)snprintf(buf, cap, "want ");
  for (int i = 0; i < m->n && at < cap; i++) {
    int w = snprintf(buf + at, cap - at, "%s\"%s\"", i == 0 ? "" : i == m->n - 1 ? " or " : ", ",
                     m->words[i]);
    if (w < 0) break;
    at += (size_t)w;
  }
}

static hoct_status read_member(ctx *c, const member *m, const cJSON *e, const char *name,
                               void *obj) {
  char b[96], want[160];
  char *at = (char *)obj + m->off;
  switch (m->kind) {
  case M_NUM: {
    double x = 0;
    hoct_status st = num(c, e, name, m->lo, m->hi, (m->flags & M_OPEN_LO) != 0, &x);
    if (st) return st;
    if ((m->flags & M_OPEN_HI) && x >= m->hi) {
      snprintf(want, sizeof want, "want a number in (%g, %g)", m->lo, m->hi);
      return bad(c, name, want, show(e, b, sizeof b));
    }
    if ((m->flags & M_WHOLE) && x != floor(x))
      return bad(c, name, "want a whole number", show(e, b, sizeof b));
    memcpy(at, &x, sizeof x);
    return HOCT_OK;
  }
  case M_VEC: {
    double v[4] = {0, 0, 0, 0};
    hoct_status st = vec(c, e, name, m->n, m->lo, m->hi, v);
    if (st) return st;
    int zero = 1;
    for (int i = 0; i < m->n; i++) zero &= v[i] == 0;
    if ((m->flags & M_NONZERO) && zero) return bad(c, name, "want a non-zero vector", NULL);
    memcpy(at, v, sizeof(double) * (size_t)m->n);
    return HOCT_OK;
  }
  case M_WORD:
    for (int i = 0; i < m->n && cJSON_IsString(e); i++)
      if (!strcmp(e->valuestring, m->words[i])) {
        memcpy(at, &m->values[i], sizeof(int));
        return HOCT_OK;
      }
    word_list(m, want, sizeof want);
    return bad(c, name, want, show(e, b, sizeof b));
  case M_READ:
    return m->read(c, e, name, obj);
  }
  return HOCT_OK;
}

/* The object o (named where; "" at the top) by the table t of n members into obj. */
static hoct_status read_object(ctx *c, const cJSON *o, const char *where, const member *t,
                               int n, void *obj) {
  char b[96], name[160];
  if (!cJSON_IsObject(o)) return bad(c, where, "want an object", show(o, b, sizeof b));
  unsigned seen = 0;
  for (const cJSON *e = o->child; e; e = e->next) {
    int i = 0;
    while (i < n && strcmp(e->string, t[i].key)) i++;
    snprintf(name, sizeof name, "%s%s%s", where, *where ? "." : "", e->string);
    if (i == n) {
      char keys[300];
      key_list(t, n, keys, sizeof keys);
      return hoct_fail(c->err, HOCT_ERR_FORMAT, "%s: %s: unknown member (want %s)", c->name,
                       name, keys);
    }
    hoct_status st = read_member(c, &t[i], e, name, obj);
    if (st) return st;
    seen |= 1u << i;
  }
  for (int i = 0; i < n; i++)
    if ((t[i].flags & M_REQUIRED) && !(seen & 1u << i)) {
      snprintf(name, sizeof name, "%s%s%s", where, *where ? "." : "", t[i].key);
      return bad(c, name, "missing", NULL);
    }
  return HOCT_OK;
}

#define NUM(key, type, field, lo, hi, flags) \
  {key, M_NUM, offsetof(type, field), 1, lo, hi, flags, NULL, NULL, NULL}
#define VEC(key, type, field, n, lo, hi, flags) \
  {key, M_VEC, offsetof(type, field), n, lo, hi, flags, NULL, NULL, NULL}
#define WORD(key, type, field, words, values) \
  {key, M_WORD, offsetof(type, field), (int)(sizeof words / sizeof words[0]), 0, 0, 0, words, \
   values, NULL}
#define READ(key, fn) {key, M_READ, 0, 0, 0, 0, 0, NULL, NULL, fn}
#define COUNT(t) ((int)(sizeof t / sizeof t[0]))

static const char *const projection_words[] = {"perspective", "orthographic"};
static const int projection_values[] = {HOCT_PERSPECTIVE, HOCT_ORTHOGRAPHIC};
static const member camera_members[] = {
    NUM("azimuth", hoct_camera, azimuth, -1e6, 1e6, 0),
    NUM("elevation", hoct_camera, elevation, -90, 90, 0),
    NUM("distance", hoct_camera, distance, 1, 1e6, M_OPEN_LO),
    NUM("fov", hoct_camera, fov, 0, 170, M_OPEN_LO | M_OPEN_HI),
    NUM("zoom", hoct_camera, zoom, 0, 1e6, M_OPEN_LO),
    VEC("up", hoct_camera, up, 3, -1e6, 1e6, M_NONZERO),
    WORD("projection", hoct_camera, projection, projection_words, projection_values)};

static const member material_members[] = {
    VEC("color", hoct_material, color, 3, 0, 1, 0),
    NUM("opacity", hoct_material, opacity, 0, 1, 0),
    NUM("ambient", hoct_material, ambient, 0, 100, 0),
    NUM("diffuse", hoct_material, diffuse, 0, 100, 0),
    NUM("specular", hoct_material, specular, 0, 100, 0),
    NUM("shininess", hoct_material, shininess, 1, 1e4, 0)};

static const member light_members[] = {
    VEC("direction", hoct_light, direction, 3, -1e6, 1e6, M_NONZERO | M_REQUIRED),
    VEC("color", hoct_light, color, 3, 0, 1, 0),
    NUM("intensity", hoct_light, intensity, 0, 100, 0)};

typedef struct image_size { double width, height; } image_size;
static const member image_members[] = {
    NUM("width", image_size, width, 1, HOCT_RENDER_MAX_SIDE, M_WHOLE | M_REQUIRED),
    NUM("height", image_size, height, 1, HOCT_RENDER_MAX_SIDE, M_WHOLE | M_REQUIRED)};

static hoct_status read_camera(ctx *c, const cJSON *v, const char *member, void *obj) {
  return read_object(c, v, member, camera_members, COUNT(camera_members),
                     &((hoct_scene *)obj)->camera);
}

static hoct_status read_material(ctx *c, const cJSON *v, const char *member, void *obj) {
  return read_object(c, v, member, material_members, COUNT(material_members),
                     &((hoct_scene *)obj)->material);
}

static hoct_status read_image(ctx *c, const cJSON *v, const char *member, void *obj) {
  hoct_scene *s = obj;
  image_size z = {0, 0};
  hoct_status st = read_object(c, v, member, image_members, COUNT(image_members), &z);
  if (st) return st;
  if (z.width * z.height > (double)HOCT_RENDER_MAX_PIXELS)
    return hoct_fail(c->err, HOCT_ERR_FORMAT, "%s: image: %g x %g pixels is more than %lld",
                     c->name, z.width, z.height, (long long)HOCT_RENDER_MAX_PIXELS);
  s->width = (int)z.width, s->height = (int)z.height;
  return HOCT_OK;
}

static hoct_status read_lights(ctx *c, const cJSON *a, const char *member, void *obj) {
  hoct_scene *s = obj;
  char b[96];
  if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) < 1 || cJSON_GetArraySize(a) > 2)
    return bad(c, member, "want an array of 1 or 2 lights", show(a, b, sizeof b));
  hoct_light L[2];
  int i = 0;
  for (const cJSON *o = a->child; o; o = o->next, i++) {
    char m[64];
    snprintf(m, sizeof m, "%s[%d]", member, i);
    memset(&L[i], 0, sizeof L[i]);
    L[i].color[0] = L[i].color[1] = L[i].color[2] = 1;
    L[i].intensity = 1;
    hoct_status st = read_object(c, o, m, light_members, COUNT(light_members), &L[i]);
    if (st) return st;
  }
  s->lights = i;
  memcpy(s->light, L, sizeof(hoct_light) * (size_t)i);
  return HOCT_OK;
}

static hoct_status read_tf(ctx *c, const cJSON *v, const char *member, void *obj) {
  char what[300];
  snprintf(what, sizeof what, "%s: %s", c->name, member);
  return render_tf_from_json(v, what, c->dir, &((hoct_scene *)obj)->tf, c->err);
}

static const char *const mode_words[] = {"hybrid", "volume", "surface"};
static const int mode_values[] = {HOCT_RENDER_HYBRID, HOCT_RENDER_VOLUME, HOCT_RENDER_SURFACE};
static const char *const normals_words[] = {"gradient", "flat"};
static const int normals_values[] = {HOCT_NORMALS_GRADIENT, HOCT_NORMALS_FLAT};
static const member scene_members[] = {
    READ("camera", read_camera),
    READ("image", read_image),
    WORD("mode", hoct_scene, mode, mode_words, mode_values),
    NUM("iso", hoct_scene, iso, -1e300, 1e300, 0),
    READ("transfer_function", read_tf),
    READ("material", read_material),
    READ("lights", read_lights),
    VEC("background", hoct_scene, background, 4, 0, 1, 0),
    WORD("normals", hoct_scene, normals, normals_words, normals_values)};

static hoct_status scene_object(ctx *c, const cJSON *root, hoct_scene *s) {
  char b[96];
  if (!cJSON_IsObject(root)) return bad(c, "(top)", "want a JSON object", show(root, b, sizeof b));
  return read_object(c, root, "", scene_members, COUNT(scene_members), s);
}

hoct_status hoct_scene_parse(const char *json, size_t len, const char *name, const char *dir,
                             hoct_scene *s, hoct_error *err) {
  if (!name) name = "scene";
  const char *at = NULL; /* where parsing stopped (cJSON's global error pointer is not used:
                            it is shared between threads) */
  cJSON *root = cJSON_ParseWithLengthOpts(json, len, &at, 0);
  if (!root) {
    long off = at && at >= json && at <= json + len ? (long)(at - json) : -1;
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: not valid JSON (near byte %ld)", name, off);
  }
  hoct_scene t = *s;
  ctx c = {name, dir, err};
  hoct_status st = scene_object(&c, root, &t);
  cJSON_Delete(root);
  if (st) return st;
  if ((st = hoct_scene_check(&t, err))) {
    char m[HOCT_ERROR_MSG_MAX];
    snprintf(m, sizeof m, "%s", err->msg);
    return hoct_fail(err, st, "%s: %s", name, m);
  }
  *s = t;
  return HOCT_OK;
}

hoct_status hoct_scene_read(const char *path, hoct_scene *s, hoct_error *err) {
  unsigned char *buf = NULL;
  size_t len = 0;
  hoct_status st = util_read_file(path, (size_t)16 << 20, &buf, &len, err);
  if (st) return st;
  char dir[4096];
  snprintf(dir, sizeof dir, "%s", path);
  char *slash = strrchr(dir, '/');
  if (slash) *slash = 0;
  else snprintf(dir, sizeof dir, ".");
  st = hoct_scene_parse((const char *)buf, len, path, dir, s, err);
  free(buf);
  return st;
}
