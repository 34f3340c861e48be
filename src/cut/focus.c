/* Focus operators: parsing (command-line strings, a small JSON file), resolution against the
 * tree's geometry (world to index, clamping, checks) and the importance Imp(n, f).
 *
 * Imp (see include/hoct/cut.h): box part 1 inside, 1 / (1 + d / falloff) outside, d the
 * Euclidean gap in index units between the node's box and the focus box; range part 1 when
 * the node's decoded [min, max] meets [lo, hi], else the floor; Imp = max(floor, product).
 * Because a parent's box contains its children's and its [min, max] theirs, d(parent) <=
 * d(child) and a child that meets the range has a parent that does: Imp never grows down
 * the tree, which the selection relies on for nothing but is nice to know.
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cut/cut_internal.h"
#include "util/util.h"

static int parse_list(const char *s, double *v, int n) {
  const char *p = s;
  for (int i = 0; i < n; i++) {
    char *end;
    errno = 0;
    v[i] = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(v[i])) return 0;
    p = end;
    while (*p == ' ') p++;
    if (i < n - 1) {
      if (*p != ',') return 0;
      p++;
    }
  }
  return *p == 0;
}

hoct_status hoct_focus_parse_box(const char *s, hoct_focus *f, hoct_error *err) {
  double v[6];
  if (!s || !parse_list(s, v, 6))
    return hoct_fail(err, HOCT_ERR_ARG, "box '%s': want six numbers x0,y0,z0,x1,y1,z1",
                     s ? s : "");
  for (int a = 0; a < 3; a++)
    if (v[a] > v[a + 3])
      return hoct_fail(err, HOCT_ERR_ARG, "box '%s': inverted on axis %c (%g > %g)", s,
                       "xyz"[a], v[a], v[a + 3]);
  memcpy(f->box, v, sizeof v);
  f->has_box = 1;
  return HOCT_OK;
}

hoct_status hoct_focus_parse_range(const char *s, hoct_focus *f, hoct_error *err) {
  double v[2];
  if (!s || !parse_list(s, v, 2))
    return hoct_fail(err, HOCT_ERR_ARG, "range '%s': want two numbers lo,hi", s ? s : "");
  if (v[0] > v[1])
    return hoct_fail(err, HOCT_ERR_ARG, "range '%s': empty (lo %g > hi %g)", s, v[0], v[1]);
  f->lo = v[0];
  f->hi = v[1];
  f->has_range = 1;
  return HOCT_OK;
}

/* ---- a bounded JSON subset reader ---------------------------------------------------- */
/* One object whose members are numbers, booleans or flat arrays of numbers. */

typedef struct jr {
  const char *s, *path;
  size_t n, i;
  hoct_error *err;
} jr;

static void ws(jr *r) {
  while (r->i < r->n && (r->s[r->i] == ' ' || r->s[r->i] == '\t' || r->s[r->i] == '\n' ||
                         r->s[r->i] == '\r'))
    r->i++;
}

static hoct_status jfail(jr *r, const char *what) {
  return hoct_fail(r->err, HOCT_ERR_FORMAT, "%s: byte %zu: %s", r->path, r->i, what);
}

static hoct_status jnumber(jr *r, double *v) {
  ws(r);
  char buf[64];
  size_t k = 0;
  while (r->i < r->n && k < sizeof buf - 1 &&
         (isdigit((unsigned char)r->s[r->i]) || strchr("+-.eE", r->s[r->i])))
    buf[k++] = r->s[r->i++];
  buf[k] = 0;
  char *end;
  errno = 0;
  *v = strtod(buf, &end);
  if (k == 0 || *end || errno == ERANGE || !isfinite(*v)) return jfail(r, "want a number");
  return HOCT_OK;
}

static hoct_status jarray(jr *r, double *v, int want, const char *key) {
  ws(r);
  if (r->i >= r->n || r->s[r->i] != '[') return jfail(r, "want an array of numbers");
  r->i++;
  for (int i = 0; i < want; i++) {
    hoct_status st = jnumber(r, &v[i]);
    if (st) return st;
    ws(r);
    char c = r->i < r->n ? r->s[r->i] : 0;
    if (c != (i + 1 < want ? ',' : ']'))
      return hoct_fail(r->err, HOCT_ERR_FORMAT, "%s: byte %zu: \"%s\" wants %d numbers",
                       r->path, r->i, key, want);
    r->i++;
  }
  return HOCT_OK;
}

static hoct_status jbool(jr *r, int *v) {
  ws(r);
  if (r->n - r->i >= 4 && !memcmp(r->s + r->i, "true", 4)) { *v = 1; r->i += 4; return HOCT_OK; }
  if (r->n - r->i >= 5 && !memcmp(r->s + r->i, "false", 5)) { *v = 0; r->i += 5; return HOCT_OK; }
  return jfail(r, "want true or false");
}

hoct_status hoct_focus_read_json(const char *path, hoct_focus *f, hoct_focus_extra *extra,
                                 hoct_error *err) {
  unsigned char *buf = NULL;
  size_t len = 0;
  hoct_status st = util_read_file(path, 64 * 1024, &buf, &len, err);
  if (st) return st;
  jr r = {(const char *)buf, path, len, 0, err};
  hoct_focus g = *f;
  hoct_focus_extra x = {-1, -1};
  if (extra) x = *extra;
  static const char *const keys[] = {"box", "world", "range", "falloff", "floor", "u_focus",
                                     "u_context"};
  int seen[7] = {0};
  ws(&r);
  if (r.i >= r.n || r.s[r.i] != '{') { st = jfail(&r, "want a JSON object"); goto done; }
  r.i++;
  ws(&r);
  if (r.i < r.n && r.s[r.i] == '}') { r.i++; goto end; }
  for (;;) {
    ws(&r);
    if (r.i >= r.n || r.s[r.i] != '"') { st = jfail(&r, "want a member name"); goto done; }
    size_t k0 = ++r.i;
    while (r.i < r.n && r.s[r.i] != '"' && r.s[r.i] != '\\' && r.i - k0 < 32) r.i++;
    if (r.i >= r.n || r.s[r.i] != '"') { st = jfail(&r, "bad member name"); goto done; }
    size_t kl = r.i - k0;
    r.i++;
    int key = -1;
    for (int q = 0; q < 7; q++)
      if (strlen(keys[q]) == kl && !memcmp(r.s + k0, keys[q], kl)) key = q;
    if (key < 0) {
      st = hoct_fail(err, HOCT_ERR_FORMAT,
                     "%s: byte %zu: unknown member \"%.*s\" (known: box, world, range, "
                     "falloff, floor, u_focus, u_context)", path, k0, (int)kl, r.s + k0);
      goto done;
    }
    if (seen[key]++) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: byte %zu: \"%s\" given twice", path, k0,
                     keys[key]);
      goto done;
    }
    ws(&r);
    if (r.i >= r.n || r.s[r.i] != ':') { st = jfail(&r, "want ':'"); goto done; }
    r.i++;
    double v[6];
    switch (key) {
    case 0:
      if ((st = jarray(&r, v, 6, "box"))) goto done;
      for (int a = 0; a < 3; a++)
        if (v[a] > v[a + 3]) {
          st = hoct_fail(err, HOCT_ERR_ARG, "%s: box inverted on axis %c (%g > %g)", path,
                         "xyz"[a], v[a], v[a + 3]);
          goto done;
        }
      memcpy(g.box, v, sizeof g.box);
      g.has_box = 1;
      break;
    case 1: if ((st = jbool(&r, &g.world))) goto done; break;
    case 2:
      if ((st = jarray(&r, v, 2, "range"))) goto done;
      if (v[0] > v[1]) {
        st = hoct_fail(err, HOCT_ERR_ARG, "%s: range empty (lo %g > hi %g)", path, v[0], v[1]);
        goto done;
      }
      g.lo = v[0];
      g.hi = v[1];
      g.has_range = 1;
      break;
    case 3: if ((st = jnumber(&r, &g.falloff))) goto done; break;
    case 4: if ((st = jnumber(&r, &g.floor))) goto done; break;
    case 5: if ((st = jnumber(&r, &x.u_focus))) goto done; break;
    case 6: if ((st = jnumber(&r, &x.u_context))) goto done; break;
    }
    ws(&r);
    if (r.i < r.n && r.s[r.i] == ',') { r.i++; continue; }
    if (r.i < r.n && r.s[r.i] == '}') { r.i++; break; }
    st = jfail(&r, "want ',' or '}'");
    goto done;
  }
end:
  ws(&r);
  if (r.i != r.n) { st = jfail(&r, "data after the object"); goto done; }
  *f = g;
  if (extra) *extra = x;
done:
  free(buf);
  return st;
}

/* ---- resolution and importance ------------------------------------------------------- */

/* The index-space bounding box of a world box: index = D^-1 (w - origin) / spacing at the
 * 8 corners (D orthonormal in practice; a general inverse is used). */
static int world_to_index(const hoct_tree_info *in, const double wb[6], double ib[6]) {
  const double (*D)[3] = in->direction;
  double det = D[0][0] * (D[1][1] * D[2][2] - D[1][2] * D[2][1]) -
               D[0][1] * (D[1][0] * D[2][2] - D[1][2] * D[2][0]) +
               D[0][2] * (D[1][0] * D[2][1] - D[1][1] * D[2][0]);
  if (!(fabs(det) > 1e-12)) return 0;
  double I[3][3];
  I[0][0] = (D[1][1] * D[2][2] - D[1][2] * D[2][1]) / det;
  I[0][1] = (D[0][2] * D[2][1] - D[0][1] * D[2][2]) / det;
  I[0][2] = (D[0][1] * D[1][2] - D[0][2] * D[1][1]) / det;
  I[1][0] = (D[1][2] * D[2][0] - D[1][0] * D[2][2]) / det;
  I[1][1] = (D[0][0] * D[2][2] - D[0][2] * D[2][0]) / det;
  I[1][2] = (D[0][2] * D[1][0] - D[0][0] * D[1][2]) / det;
  I[2][0] = (D[1][0] * D[2][1] - D[1][1] * D[2][0]) / det;
  I[2][1] = (D[0][1] * D[2][0] - D[0][0] * D[2][1]) / det;
  I[2][2] = (D[0][0] * D[1][1] - D[0][1] * D[1][0]) / det;
  for (int a = 0; a < 3; a++) {
    ib[a] = INFINITY;
    ib[a + 3] = -INFINITY;
  }
  for (int q = 0; q < 8; q++) {
    double w[3] = {wb[q & 1 ? 3 : 0] - in->origin[0], wb[q & 2 ? 4 : 1] - in->origin[1],
                   wb[q & 4 ? 5 : 2] - in->origin[2]};
    for (int a = 0; a < 3; a++) {
      double x = (I[a][0] * w[0] + I[a][1] * w[1] + I[a][2] * w[2]) / in->spacing[a];
      if (x < ib[a]) ib[a] = x;
      if (x > ib[a + 3]) ib[a + 3] = x;
    }
  }
  return 1;
}

hoct_cut_opts hoct_cut_defaults(void) {
  hoct_cut_opts o;
  memset(&o, 0, sizeof o);
  o.u_focus = -1;
  o.u_context = -1;
  o.border = -1;
  return o;
}

static void fill_ctx(cut_ctx *c, const hoct_tree *t, int depth, double u) {
  memset(c, 0, sizeof *c);
  const hoct_volume *v = hoct_tree_volume(t);
  c->t = t;
  c->L = depth;
  memcpy(c->dims, v->dims, sizeof c->dims);
  for (int l = 0; l <= c->L && l < 64; l++) hoct_tree_level_dims(t, l, c->ln[l]);
  c->ts = hoct_type_size(v->type);
  c->u = u;
}

hoct_status cut_ctx_init(cut_ctx *c, const hoct_tree *t, const hoct_cut_opts *o,
                              hoct_cut *cut, hoct_error *err) {
  hoct_tree_info own;
  const hoct_tree_info *ip = o->info;
  if (!ip) {
    hoct_tree_get_info(t, &own);
    ip = &own;
  }
  const hoct_tree_info in = *ip;
  fill_ctx(c, t, in.depth, in.u);
  double uf = o->u_focus < 0 ? in.u : o->u_focus;
  if (!isfinite(uf))
    return hoct_fail(err, HOCT_ERR_ARG, "u_focus %g: want a finite number", o->u_focus);
  if (uf < in.u)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "u_focus %g is below the u the tree was built with (%g): the decoded "
                     "samples are only known within %g", uf, in.u, in.u);
  double uc = o->u_context < 0 ? uf + (in.value_max - in.value_min) / 16 : o->u_context;
  if (!isfinite(uc))
    return hoct_fail(err, HOCT_ERR_ARG, "u_context %g: want a finite number", o->u_context);
  if (uc < uf)
    return hoct_fail(err, HOCT_ERR_ARG, "u_context %g is below u_focus %g", uc, uf);
  int b = o->border < 0 ? 1 : o->border;
  if (b > 64) return hoct_fail(err, HOCT_ERR_ARG, "border %d: at most 64 texels", b);
  int N = o->brick == 0 ? 256 : o->brick;
  if (N < 2 + 2 * b)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "brick capacity %d texels per side is too small: one cell (2 texels) "
                     "plus %d border texels per side needs %d", N, b, 2 + 2 * b);
  if (N > 65536) return hoct_fail(err, HOCT_ERR_ARG, "brick capacity %d: at most 65536", N);
  int mc = o->min_cells;
  if (mc < 0 || (mc & (mc - 1)))
    return hoct_fail(err, HOCT_ERR_ARG, "min_cells %d: want a power of two >= 1", mc);
  if (mc == 0) {
    mc = 8;
    while (mc > 1 && mc + 1 + 2 * b > N) mc /= 2;
  } else if (mc + 1 + 2 * b > N) {
    return hoct_fail(err, HOCT_ERR_ARG,
                     "min_cells %d needs a brick capacity of at least %d (%d + 1 texels plus "
                     "%d border texels per side); the capacity is %d", mc, mc + 1 + 2 * b, mc,
                     b, N);
  }
  int lm = 0;
  while ((1 << lm) < mc) lm++;
  c->Lc = in.depth - lm < 0 ? 0 : in.depth - lm;
  if (o->budget < 0)
    return hoct_fail(err, HOCT_ERR_ARG, "budget %lld bytes: must be >= 0", (long long)o->budget);
  if (o->method != HOCT_CUT_SWEEP && o->method != HOCT_CUT_EXACT)
    return hoct_fail(err, HOCT_ERR_ARG, "unknown cut method %d", (int)o->method);
  c->uf = uf;
  c->uc = uc;
  c->N = N;
  c->b = b;
  const hoct_focus *f = &o->focus;
  c->floor = f->floor > 0 ? f->floor : 1.0 / 64;
  if (!(c->floor <= 1))
    return hoct_fail(err, HOCT_ERR_ARG, "importance floor %g: want (0, 1]", f->floor);
  char note[256] = "";
  if (f->has_box) {
    double ib[6];
    for (int a = 0; a < 6; a++)
      if (!isfinite(f->box[a])) return hoct_fail(err, HOCT_ERR_ARG, "focus box: not finite");
    for (int a = 0; a < 3; a++)
      if (f->box[a] > f->box[a + 3])
        return hoct_fail(err, HOCT_ERR_ARG, "focus box inverted on axis %c (%g > %g)",
                         "xyz"[a], f->box[a], f->box[a + 3]);
    if (f->world) {
      if (!world_to_index(&in, f->box, ib))
        return hoct_fail(err, HOCT_ERR_ARG, "the volume's direction matrix is singular");
    } else {
      memcpy(ib, f->box, sizeof ib);
    }
    for (int a = 0; a < 6; a++)
      if (isnan(ib[a]))
        return hoct_fail(err, HOCT_ERR_ARG, "focus box: not representable in index units");
    int clamped = 0;
    for (int a = 0; a < 3; a++) {
      double hi = (double)(in.dims[a] - 1);
      if (ib[a + 3] < 0 || ib[a] > hi)
        return hoct_fail(err, HOCT_ERR_ARG,
                         "focus box [%g, %g] on axis %c (index units%s) lies outside the "
                         "volume's samples [0, %g]", ib[a], ib[a + 3], "xyz"[a],
                         f->world ? ", from world coordinates" : "", hi);
      if (ib[a] < 0) { ib[a] = 0; clamped = 1; }
      if (ib[a + 3] > hi) { ib[a + 3] = hi; clamped = 1; }
    }
    if (clamped)
      snprintf(note, sizeof note, "focus box clamped to the volume: index %g,%g,%g,%g,%g,%g",
               ib[0], ib[1], ib[2], ib[3], ib[4], ib[5]);
    memcpy(c->fb, ib, sizeof ib);
    c->has_box = 1;
    double side = 1;
    for (int a = 0; a < 3; a++)
      if (ib[a + 3] - ib[a] > side) side = ib[a + 3] - ib[a];
    c->falloff = f->falloff > 0 ? f->falloff : side;
    if (!isfinite(c->falloff)) return hoct_fail(err, HOCT_ERR_ARG, "falloff: not finite");
  }
  if (f->has_range) {
    if (!(f->lo <= f->hi) || !isfinite(f->lo) || !isfinite(f->hi))
      return hoct_fail(err, HOCT_ERR_ARG, "value range [%g, %g] is empty", f->lo, f->hi);
    c->has_range = 1;
    c->lo = f->lo;
    c->hi = f->hi;
  }
  c->have_focus = c->has_box || c->has_range;
  if (cut) {
    cut->u_build = in.u;
    cut->u_focus = uf;
    cut->u_context = uc;
    cut->brick = N;
    cut->border = b;
    cut->depth = c->L;
    cut->min_cells = mc;
    cut->budget = o->budget;
    cut->method = o->method;
    cut->have_focus = c->have_focus;
    cut->focus = *f;
    cut->focus.world = 0;
    if (c->has_box) memcpy(cut->focus.box, c->fb, sizeof c->fb);
    cut->focus.falloff = c->falloff;
    cut->focus.floor = c->floor;
    memcpy(cut->note, note, sizeof note);
  }
  return HOCT_OK;
}

void cut_ctx_from_cut(cut_ctx *c, const hoct_tree *t, const hoct_cut *cut) {
  fill_ctx(c, t, cut->depth, cut->u_build);
  c->uf = cut->u_focus;
  c->uc = cut->u_context;
  c->N = cut->brick;
  c->b = cut->border;
  int lm = 0;
  while ((1 << lm) < cut->min_cells) lm++;
  c->Lc = c->L - lm < 0 ? 0 : c->L - lm;
  c->floor = cut->focus.floor > 0 ? cut->focus.floor : 1.0 / 64;
  c->has_box = cut->focus.has_box;
  c->has_range = cut->focus.has_range;
  c->have_focus = cut->have_focus;
  memcpy(c->fb, cut->focus.box, sizeof c->fb);
  c->falloff = cut->focus.falloff;
  c->lo = cut->focus.lo;
  c->hi = cut->focus.hi;
}

double cut_ctx_imp(const cut_ctx *c, int level, int64_t i, int64_t j, int64_t k) {
  if (!c->have_focus) return 1;
  double imp = 1;
  if (c->has_box) {
    int64_t nb[6];
    cut_node_box(c, level, i, j, k, nb);
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
      double g = 0;
      if (c->fb[a] > (double)nb[a + 3]) g = c->fb[a] - (double)nb[a + 3];
      else if ((double)nb[a] > c->fb[a + 3]) g = (double)nb[a] - c->fb[a + 3];
      d2 += g * g;
    }
    if (d2 > 0) imp = 1 / (1 + sqrt(d2) / c->falloff);
  }
  if (c->has_range) {
    double mn = hoct_tree_node_min(c->t, level, i, j, k);
    double mx = hoct_tree_node_max(c->t, level, i, j, k);
    if (mx < c->lo || mn > c->hi) imp *= c->floor;
  }
  return imp < c->floor ? c->floor : imp;
}
