/* Focus operators from text: the command line's box and range strings and a small JSON file
 * (include/hoct/focus.h). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "hoct/focus.h"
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
