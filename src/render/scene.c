/* Scenes: defaults, checks and the scene JSON file (hoct/render.h). Every member is checked
 * and named in the message. */
#include <cjson/cJSON.h>
#include <math.h>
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

static hoct_status unknown(ctx *c, const char *where, const char *key, const char *allowed) {
  char m[300];
  snprintf(m, sizeof m, "%s%s%s", where, *where ? "." : "", key);
  return hoct_fail(c->err, HOCT_ERR_FORMAT, "%s: %s: unknown member (want %s)", c->name, m,
                   allowed);
}

static hoct_status camera(ctx *c, const cJSON *o, hoct_camera *cam) {
  char b[96];
  if (!cJSON_IsObject(o)) return bad(c, "camera", "want an object", show(o, b, sizeof b));
  hoct_status st;
  for (const cJSON *e = o->child; e; e = e->next) {
    const char *k = e->string;
    if (!strcmp(k, "azimuth")) st = num(c, e, "camera.azimuth", -1e6, 1e6, 0, &cam->azimuth);
    else if (!strcmp(k, "elevation")) st = num(c, e, "camera.elevation", -90, 90, 0, &cam->elevation);
    else if (!strcmp(k, "distance")) st = num(c, e, "camera.distance", 1, 1e6, 1, &cam->distance);
    else if (!strcmp(k, "fov")) {
      st = num(c, e, "camera.fov", 0, 170, 1, &cam->fov);
      if (!st && cam->fov >= 170) st = bad(c, "camera.fov", "want a number in (0, 170)", show(e, b, sizeof b));
    } else if (!strcmp(k, "zoom")) st = num(c, e, "camera.zoom", 0, 1e6, 1, &cam->zoom);
    else if (!strcmp(k, "up")) {
      double u[3];
      st = vec(c, e, "camera.up", 3, -1e6, 1e6, u);
      if (!st && u[0] == 0 && u[1] == 0 && u[2] == 0)
        st = bad(c, "camera.up", "want a non-zero vector", NULL);
      if (!st) memcpy(cam->up, u, sizeof u);
    }
    else if (!strcmp(k, "projection")) {
      if (cJSON_IsString(e) && !strcmp(e->valuestring, "perspective")) cam->projection = HOCT_PERSPECTIVE;
      else if (cJSON_IsString(e) && !strcmp(e->valuestring, "orthographic"))
        cam->projection = HOCT_ORTHOGRAPHIC;
      else return bad(c, "camera.projection", "want \"perspective\" or \"orthographic\"", show(e, b, sizeof b));
      st = HOCT_OK;
    } else
      return unknown(c, "camera", k, "azimuth, elevation, distance, fov, zoom, up, projection");
    if (st) return st;
  }
  return HOCT_OK;
}

static hoct_status image(ctx *c, const cJSON *o, hoct_scene *s) {
  char b[96];
  if (!cJSON_IsObject(o)) return bad(c, "image", "want an object", show(o, b, sizeof b));
  const cJSON *w = NULL, *h = NULL;
  for (const cJSON *e = o->child; e; e = e->next) {
    if (!strcmp(e->string, "width")) w = e;
    else if (!strcmp(e->string, "height")) h = e;
    else return unknown(c, "image", e->string, "width, height");
  }
  if (!w) return bad(c, "image.width", "missing", NULL);
  if (!h) return bad(c, "image.height", "missing", NULL);
  double x, y;
  hoct_status st;
  if ((st = num(c, w, "image.width", 1, HOCT_RENDER_MAX_SIDE, 0, &x))) return st;
  if ((st = num(c, h, "image.height", 1, HOCT_RENDER_MAX_SIDE, 0, &y))) return st;
  if (x != floor(x)) return bad(c, "image.width", "want a whole number", show(w, b, sizeof b));
  if (y != floor(y)) return bad(c, "image.height", "want a whole number", show(h, b, sizeof b));
  if (x * y > (double)HOCT_RENDER_MAX_PIXELS)
    return hoct_fail(c->err, HOCT_ERR_FORMAT, "%s: image: %g x %g pixels is more than %lld",
                     c->name, x, y, (long long)HOCT_RENDER_MAX_PIXELS);
  s->width = (int)x, s->height = (int)y;
  return HOCT_OK;
}

static hoct_status material(ctx *c, const cJSON *o, hoct_material *m) {
  char b[96];
  if (!cJSON_IsObject(o)) return bad(c, "material", "want an object", show(o, b, sizeof b));
  hoct_status st;
  for (const cJSON *e = o->child; e; e = e->next) {
    const char *k = e->string;
    if (!strcmp(k, "color")) st = vec(c, e, "material.color", 3, 0, 1, m->color);
    else if (!strcmp(k, "opacity")) st = num(c, e, "material.opacity", 0, 1, 0, &m->opacity);
    else if (!strcmp(k, "ambient")) st = num(c, e, "material.ambient", 0, 100, 0, &m->ambient);
    else if (!strcmp(k, "diffuse")) st = num(c, e, "material.diffuse", 0, 100, 0, &m->diffuse);
    else if (!strcmp(k, "specular")) st = num(c, e, "material.specular", 0, 100, 0, &m->specular);
    else if (!strcmp(k, "shininess")) st = num(c, e, "material.shininess", 1, 1e4, 0, &m->shininess);
    else return unknown(c, "material", k, "color, opacity, ambient, diffuse, specular, shininess");
    if (st) return st;
  }
  return HOCT_OK;
}

static hoct_status lights(ctx *c, const cJSON *a, hoct_scene *s) {
  char b[96];
  if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) < 1 || cJSON_GetArraySize(a) > 2)
    return bad(c, "lights", "want an array of 1 or 2 lights", show(a, b, sizeof b));
  hoct_light L[2];
  int i = 0;
  hoct_status st;
  for (const cJSON *o = a->child; o; o = o->next, i++) {
    char m[64];
    snprintf(m, sizeof m, "lights[%d]", i);
    if (!cJSON_IsObject(o)) return bad(c, m, "want an object", show(o, b, sizeof b));
    memset(&L[i], 0, sizeof L[i]);
    L[i].color[0] = L[i].color[1] = L[i].color[2] = 1;
    L[i].intensity = 1;
    int have_dir = 0;
    for (const cJSON *e = o->child; e; e = e->next) {
      char mm[96];
      snprintf(mm, sizeof mm, "%s.%s", m, e->string);
      if (!strcmp(e->string, "direction")) {
        if ((st = vec(c, e, mm, 3, -1e6, 1e6, L[i].direction))) return st;
        if (L[i].direction[0] == 0 && L[i].direction[1] == 0 && L[i].direction[2] == 0)
          return bad(c, mm, "want a non-zero vector", NULL);
        have_dir = 1;
        st = HOCT_OK;
      } else if (!strcmp(e->string, "color")) st = vec(c, e, mm, 3, 0, 1, L[i].color);
      else if (!strcmp(e->string, "intensity")) st = num(c, e, mm, 0, 100, 0, &L[i].intensity);
      else return unknown(c, m, e->string, "direction, color, intensity");
      if (st) return st;
    }
    if (!have_dir) {
      char mm[96];
      snprintf(mm, sizeof mm, "%s.direction", m);
      return bad(c, mm, "missing", NULL);
    }
  }
  s->lights = i;
  memcpy(s->light, L, sizeof(hoct_light) * (size_t)i);
  return HOCT_OK;
}

static hoct_status scene_object(ctx *c, const cJSON *root, hoct_scene *s) {
  char b[96];
  if (!cJSON_IsObject(root)) return bad(c, "(top)", "want a JSON object", show(root, b, sizeof b));
  hoct_status st;
  for (const cJSON *e = root->child; e; e = e->next) {
    const char *k = e->string;
    if (!strcmp(k, "camera")) st = camera(c, e, &s->camera);
    else if (!strcmp(k, "image")) st = image(c, e, s);
    else if (!strcmp(k, "mode")) {
      st = HOCT_OK;
      if (cJSON_IsString(e) && !strcmp(e->valuestring, "hybrid")) s->mode = HOCT_RENDER_HYBRID;
      else if (cJSON_IsString(e) && !strcmp(e->valuestring, "volume")) s->mode = HOCT_RENDER_VOLUME;
      else if (cJSON_IsString(e) && !strcmp(e->valuestring, "surface")) s->mode = HOCT_RENDER_SURFACE;
      else st = bad(c, "mode", "want \"hybrid\", \"volume\" or \"surface\"", show(e, b, sizeof b));
    } else if (!strcmp(k, "iso")) st = num(c, e, "iso", -1e300, 1e300, 0, &s->iso);
    else if (!strcmp(k, "transfer_function")) {
      char what[300];
      snprintf(what, sizeof what, "%s: transfer_function", c->name);
      st = render_tf_from_json(e, what, c->dir, &s->tf, c->err);
    } else if (!strcmp(k, "material")) st = material(c, e, &s->material);
    else if (!strcmp(k, "lights")) st = lights(c, e, s);
    else if (!strcmp(k, "background")) st = vec(c, e, "background", 4, 0, 1, s->background);
    else if (!strcmp(k, "normals")) {
      st = HOCT_OK;
      if (cJSON_IsString(e) && !strcmp(e->valuestring, "gradient")) s->normals = HOCT_NORMALS_GRADIENT;
      else if (cJSON_IsString(e) && !strcmp(e->valuestring, "flat")) s->normals = HOCT_NORMALS_FLAT;
      else st = bad(c, "normals", "want \"gradient\" or \"flat\"", show(e, b, sizeof b));
    } else
      return unknown(c, "", k,
                     "camera, image, mode, iso, transfer_function, material, lights, background, "
                     "normals");
    if (st) return st;
  }
  return HOCT_OK;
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
