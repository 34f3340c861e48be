/* Transfer functions: presets, checks, ParaView colour-map files and hoct's own JSON form,
 * evaluation and the lookup table the renderers classify with (hoct/render.h). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "render/render_internal.h"
#include "util/alloc.h"
#include "util/util.h"

/* Presets over [0, 1] of the volume's range (HOCT_TF_RANGE). On the shared CT head (0 ..
 * 3272) 0.18 is skin (600) and 0.46 bone (1500). */
static const struct {
  const char *name;
  int n;
  hoct_tf_point p[8];
} presets[] = {
    {"ct-skin", 6,
     {{0.00, 0.0, 0.0, 0.0, 0.0},
      {0.12, 0.55, 0.25, 0.15, 0.0},
      {0.20, 0.88, 0.60, 0.45, 0.06},
      {0.35, 0.90, 0.65, 0.50, 0.03},
      {0.46, 1.0, 0.95, 0.85, 0.25},
      {1.00, 1.0, 1.0, 1.0, 0.6}}},
    {"ct-bone", 5,
     {{0.00, 0.0, 0.0, 0.0, 0.0},
      {0.38, 0.6, 0.45, 0.3, 0.0},
      {0.46, 0.95, 0.88, 0.72, 0.2},
      {0.65, 1.0, 0.97, 0.90, 0.5},
      {1.00, 1.0, 1.0, 1.0, 0.8}}},
    {"mri", 4,
     {{0.00, 0.0, 0.0, 0.0, 0.0},
      {0.10, 0.2, 0.2, 0.25, 0.0},
      {0.50, 0.7, 0.7, 0.72, 0.08},
      {1.00, 1.0, 1.0, 1.0, 0.3}}},
};

hoct_status hoct_tf_preset(const char *name, hoct_tf *tf, hoct_error *err) {
  for (size_t i = 0; i < sizeof presets / sizeof presets[0]; i++)
    if (name && !strcmp(name, presets[i].name)) {
      memset(tf, 0, sizeof *tf);
      tf->count = presets[i].n;
      memcpy(tf->p, presets[i].p, sizeof(hoct_tf_point) * (size_t)presets[i].n);
      tf->scale = HOCT_TF_RANGE;
      tf->unit_distance = 0;
      return HOCT_OK;
    }
  return hoct_fail(err, HOCT_ERR_ARG,
                   "transfer function '%s': unknown preset (want ct-skin, ct-bone or mri)",
                   name ? name : "");
}

static int unit(double v) { return isfinite(v) && v >= 0 && v <= 1; }

hoct_status hoct_tf_check(const hoct_tf *tf, hoct_error *err) {
  if (tf->count < 1)
    return hoct_fail(err, HOCT_ERR_ARG, "transfer function: no points");
  if (tf->count > HOCT_TF_MAX_POINTS)
    return hoct_fail(err, HOCT_ERR_ARG, "transfer function: %d points (at most %d)", tf->count,
                     HOCT_TF_MAX_POINTS);
  if (tf->scale != HOCT_TF_DATA && tf->scale != HOCT_TF_RANGE)
    return hoct_fail(err, HOCT_ERR_ARG, "transfer function: unknown scale %d", (int)tf->scale);
  if (!isfinite(tf->unit_distance))
    return hoct_fail(err, HOCT_ERR_ARG, "transfer function: unit distance is not finite");
  for (int i = 0; i < tf->count; i++) {
    const hoct_tf_point *p = &tf->p[i];
    if (!isfinite(p->x))
      return hoct_fail(err, HOCT_ERR_ARG, "transfer function: point %d: x is not finite", i);
    if (!unit(p->r) || !unit(p->g) || !unit(p->b) || !unit(p->a))
      return hoct_fail(err, HOCT_ERR_ARG,
                       "transfer function: point %d: colour and opacity must lie in [0, 1]", i);
    if (i > 0 && !(p->x > tf->p[i - 1].x))
      return hoct_fail(err, HOCT_ERR_ARG,
                       "transfer function: points out of order: point %d (x = %g) does not come "
                       "after point %d (x = %g)", i, p->x, i - 1, tf->p[i - 1].x);
  }
  return HOCT_OK;
}

void hoct_tf_eval(const hoct_tf *tf, double vmin, double vmax, double v, double rgba[4]) {
  double x = v;
  int n = tf->count;
  if (n < 1) {
    rgba[0] = rgba[1] = rgba[2] = rgba[3] = 0;
    return;
  }
  if (tf->scale == HOCT_TF_RANGE) {
    double a = tf->p[0].x, b = tf->p[n - 1].x;
    double t = vmax > vmin ? (v - vmin) / (vmax - vmin) : 0;
    x = a + t * (b - a);
  }
  const hoct_tf_point *p = tf->p;
  if (n == 1 || x <= p[0].x) {
    rgba[0] = p[0].r, rgba[1] = p[0].g, rgba[2] = p[0].b, rgba[3] = p[0].a;
    return;
  }
  if (x >= p[n - 1].x) {
    rgba[0] = p[n - 1].r, rgba[1] = p[n - 1].g, rgba[2] = p[n - 1].b, rgba[3] = p[n - 1].a;
    return;
  }
  int lo = 0, hi = n - 1; /* p[lo].x <= x < p[hi].x */
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (p[mid].x <= x) lo = mid;
    else hi = mid;
  }
  double t = (x - p[lo].x) / (p[hi].x - p[lo].x);
  rgba[0] = p[lo].r + t * (p[hi].r - p[lo].r);
  rgba[1] = p[lo].g + t * (p[hi].g - p[lo].g);
  rgba[2] = p[lo].b + t * (p[hi].b - p[lo].b);
  rgba[3] = p[lo].a + t * (p[hi].a - p[lo].a);
}

void render_tf_table_build(const hoct_tf *tf, double vmin, double vmax, render_tf_table *t) {
  t->vmin = vmin;
  t->scale = vmax > vmin ? (RENDER_TF_TABLE - 1) / (vmax - vmin) : 0;
  for (int i = 0; i < RENDER_TF_TABLE; i++) {
    double v = vmax > vmin ? vmin + (vmax - vmin) * i / (RENDER_TF_TABLE - 1) : vmin, c[4];
    hoct_tf_eval(tf, vmin, vmax, v, c);
    for (int k = 0; k < 4; k++) t->rgba[i][k] = (float)c[k];
    double a = c[3] > 1 - 1e-6 ? 1 - 1e-6 : c[3];
    t->log1m[i] = (float)log1p(-a);
    t->amax[0][i] = t->rgba[i][3];
  }
  for (int k = 1; k < RENDER_TF_LEVELS; k++) {
    int h = 1 << (k - 1);
    for (int i = 0; i < RENDER_TF_TABLE; i++) {
      float x = t->amax[k - 1][i], y = i + h < RENDER_TF_TABLE ? t->amax[k - 1][i + h] : 0;
      t->amax[k][i] = x > y ? x : y;
    }
  }
}

float render_tf_table_max_alpha(const render_tf_table *t, double lo, double hi) {
  if (!(lo <= hi)) return 0; /* an empty range */
  double a = (lo - t->vmin) * t->scale, b = (hi - t->vmin) * t->scale;
  int i0 = (int)floor(a), i1 = (int)ceil(b);
  if (i0 < 0) i0 = 0;
  if (i1 > RENDER_TF_TABLE - 1) i1 = RENDER_TF_TABLE - 1;
  if (i0 > RENDER_TF_TABLE - 1) i0 = RENDER_TF_TABLE - 1;
  if (i1 < 0) i1 = 0;
  if (i1 < i0) return 0;
  int k = 0;
  while ((2 << k) <= i1 - i0 + 1) k++; /* 2^k <= length < 2^(k + 1) */
  float x = t->amax[k][i0], y = t->amax[k][i1 - (1 << k) + 1];
  return x > y ? x : y;
}

/* ---- JSON ----------------------------------------------------------------------------- */

static hoct_status number_array(const cJSON *a, int want, const char *what, double *out,
                                hoct_error *err) {
  if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != want)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: want an array of %d numbers", what, want);
  int i = 0;
  for (const cJSON *e = a->child; e; e = e->next, i++) {
    if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s[%d]: want a number", what, i);
    out[i] = e->valuedouble;
  }
  return HOCT_OK;
}

/* ParaView: {"RGBPoints": [x, r, g, b, ...], "Points": [x, a, mid, sharp, ...]}. */
static hoct_status from_paraview(const cJSON *o, const char *what, hoct_tf *tf, hoct_error *err) {
  const cJSON *rgb = cJSON_GetObjectItemCaseSensitive(o, "RGBPoints");
  const cJSON *op = cJSON_GetObjectItemCaseSensitive(o, "Points");
  if (!cJSON_IsArray(rgb))
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: RGBPoints: missing (want [x, r, g, b, ...])",
                     what);
  int n = cJSON_GetArraySize(rgb);
  if (n == 0) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: RGBPoints: no points", what);
  if (n % 4) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: RGBPoints: %d numbers, not a multiple of 4",
                              what, n);
  if (n / 4 > HOCT_TF_MAX_POINTS)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: RGBPoints: %d points (at most %d)", what, n / 4,
                     HOCT_TF_MAX_POINTS);
  double *v = util_malloc(sizeof(double) * (size_t)n);
  if (!v) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", what);
  int i = 0;
  for (const cJSON *e = rgb->child; e; e = e->next, i++) {
    if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble)) {
      free(v);
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: RGBPoints[%d]: want a number", what, i);
    }
    v[i] = e->valuedouble;
  }
  hoct_tf t;
  memset(&t, 0, sizeof t);
  t.count = n / 4;
  t.scale = HOCT_TF_RANGE;
  for (int k = 0; k < t.count; k++) {
    t.p[k].x = v[4 * k];
    t.p[k].r = v[4 * k + 1], t.p[k].g = v[4 * k + 2], t.p[k].b = v[4 * k + 3];
  }
  free(v);
  if (hoct_tf_check(&t, err)) { /* opacity 0 so far: checks x order and colours */
    char m[HOCT_ERROR_MSG_MAX];
    snprintf(m, sizeof m, "%s", err->msg);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: RGBPoints: %s", what, m);
  }
  double x0 = t.p[0].x, x1 = t.p[t.count - 1].x;
  if (cJSON_IsArray(op)) {
    int m = cJSON_GetArraySize(op);
    if (m == 0 || m % 4)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: Points: %d numbers (want x, a, mid, sharpness per "
                       "point)", what, m);
    double px[HOCT_TF_MAX_POINTS], pa[HOCT_TF_MAX_POINTS];
    if (m / 4 > HOCT_TF_MAX_POINTS)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: Points: too many", what);
    int q = 0;
    for (const cJSON *e = op->child; e; e = e->next, q++) {
      if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble))
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: Points[%d]: want a number", what, q);
      if (q % 4 == 0) px[q / 4] = e->valuedouble;
      if (q % 4 == 1) pa[q / 4] = e->valuedouble;
    }
    int np = m / 4;
    for (int k = 0; k < np; k++) {
      if (k > 0 && !(px[k] > px[k - 1]))
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: Points: points out of order at point %d", what, k);
      if (!unit(pa[k]))
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: Points: opacity of point %d outside [0, 1]", what, k);
    }
    /* opacity at each colour point, linear between the opacity points */
    for (int k = 0; k < t.count; k++) {
      double x = t.p[k].x, a;
      if (x <= px[0]) a = pa[0];
      else if (x >= px[np - 1]) a = pa[np - 1];
      else {
        int j = 0;
        while (px[j + 1] < x) j++;
        a = pa[j] + (pa[j + 1] - pa[j]) * (x - px[j]) / (px[j + 1] - px[j]);
      }
      t.p[k].a = a;
    }
  } else if (op) {
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: Points: want an array", what);
  } else {
    for (int k = 0; k < t.count; k++) t.p[k].a = x1 > x0 ? (t.p[k].x - x0) / (x1 - x0) : 1;
  }
  *tf = t;
  return HOCT_OK;
}

/* hoct's own: {"points": [[x, r, g, b, a], ...], "scale": ..., "unit_distance": d}, or
 * {"preset": NAME} or {"file": PATH}. */
static hoct_status from_object(const cJSON *o, const char *what, const char *dir, hoct_tf *tf,
                               hoct_error *err) {
  if (cJSON_GetObjectItemCaseSensitive(o, "RGBPoints")) return from_paraview(o, what, tf, err);
  hoct_tf t;
  memset(&t, 0, sizeof t);
  const cJSON *pts = NULL, *preset = NULL, *file = NULL, *scale = NULL, *ud = NULL;
  for (const cJSON *e = o->child; e; e = e->next) {
    if (!strcmp(e->string, "points")) pts = e;
    else if (!strcmp(e->string, "preset")) preset = e;
    else if (!strcmp(e->string, "file")) file = e;
    else if (!strcmp(e->string, "scale")) scale = e;
    else if (!strcmp(e->string, "unit_distance")) ud = e;
    else if (!strcmp(e->string, "name") || !strcmp(e->string, "Name")) continue;
    else
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s.%s: unknown member (want points, preset, file, "
                       "scale, unit_distance)", what, e->string);
  }
  int given = !!pts + !!preset + !!file;
  if (given == 0)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s.points: missing (or give preset or file)", what);
  if (given > 1)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: give one of points, preset and file", what);
  char sub[300];
  hoct_status st;
  if (preset) {
    snprintf(sub, sizeof sub, "%s.preset", what);
    if (!cJSON_IsString(preset))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: want a string", sub);
    if ((st = hoct_tf_preset(preset->valuestring, &t, err))) return st;
  } else if (file) {
    snprintf(sub, sizeof sub, "%s.file", what);
    if (!cJSON_IsString(file) || !file->valuestring[0])
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: want a file name", sub);
    if ((st = render_tf_from_json(file, sub, dir, &t, err))) return st;
  } else {
    snprintf(sub, sizeof sub, "%s.points", what);
    if (!cJSON_IsArray(pts))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: want an array of [x, r, g, b, a]", sub);
    int n = cJSON_GetArraySize(pts);
    if (n == 0) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: no points", sub);
    if (n > HOCT_TF_MAX_POINTS)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %d points (at most %d)", sub, n, HOCT_TF_MAX_POINTS);
    int i = 0;
    for (const cJSON *e = pts->child; e; e = e->next, i++) {
      char w[340];
      double v[5];
      snprintf(w, sizeof w, "%s[%d]", sub, i);
      if ((st = number_array(e, 5, w, v, err))) return st;
      t.p[i].x = v[0], t.p[i].r = v[1], t.p[i].g = v[2], t.p[i].b = v[3], t.p[i].a = v[4];
    }
    t.count = n;
    t.scale = HOCT_TF_DATA;
  }
  if (scale) {
    if (!cJSON_IsString(scale) ||
        (strcmp(scale->valuestring, "data") && strcmp(scale->valuestring, "range")))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s.scale: want \"data\" or \"range\"", what);
    t.scale = !strcmp(scale->valuestring, "data") ? HOCT_TF_DATA : HOCT_TF_RANGE;
  }
  if (ud) {
    if (!cJSON_IsNumber(ud) || !isfinite(ud->valuedouble) || ud->valuedouble <= 0)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s.unit_distance: want a number > 0", what);
    t.unit_distance = ud->valuedouble;
  }
  if ((st = hoct_tf_check(&t, err))) {
    char m[HOCT_ERROR_MSG_MAX];
    snprintf(m, sizeof m, "%s", err->msg);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s", what, m);
  }
  *tf = t;
  return HOCT_OK;
}

static hoct_status parse_file(const char *path, hoct_tf *tf, hoct_error *err) {
  unsigned char *buf = NULL;
  size_t len = 0;
  hoct_status st = util_read_file(path, (size_t)16 << 20, &buf, &len, err);
  if (st) return st;
  cJSON *root = cJSON_ParseWithLength((const char *)buf, len);
  free(buf);
  if (!root) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: not valid JSON", path);
  const cJSON *o = root;
  if (cJSON_IsArray(root)) { /* a ParaView preset list: the first */
    o = root->child;
    if (!o) {
      cJSON_Delete(root);
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: an empty list of colour maps", path);
    }
  }
  if (!cJSON_IsObject(o)) {
    cJSON_Delete(root);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: want a JSON object or a list of them", path);
  }
  char dir[4096];
  snprintf(dir, sizeof dir, "%s", path);
  char *slash = strrchr(dir, '/');
  if (slash) *slash = 0;
  else snprintf(dir, sizeof dir, ".");
  st = from_object(o, path, dir, tf, err);
  cJSON_Delete(root);
  return st;
}

hoct_status hoct_tf_read(const char *path, hoct_tf *tf, hoct_error *err) {
  return parse_file(path, tf, err);
}

hoct_status render_tf_from_json(const cJSON *v, const char *what, const char *dir, hoct_tf *tf,
                                hoct_error *err) {
  if (cJSON_IsObject(v)) return from_object(v, what, dir, tf, err);
  if (!cJSON_IsString(v))
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: want a preset name, a file name or an object",
                     what);
  const char *s = v->valuestring;
  if (!strcmp(s, "ct-skin") || !strcmp(s, "ct-bone") || !strcmp(s, "mri"))
    return hoct_tf_preset(s, tf, err);
  if (!*s) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: empty name", what);
  char path[4096];
  if (s[0] != '/' && dir && *dir) snprintf(path, sizeof path, "%s/%s", dir, s);
  else snprintf(path, sizeof path, "%s", s);
  hoct_status st = parse_file(path, tf, err);
  if (st) {
    char m[HOCT_ERROR_MSG_MAX];
    snprintf(m, sizeof m, "%s", err->msg);
    return hoct_fail(err, st, "%s: %s", what, m);
  }
  return HOCT_OK;
}
