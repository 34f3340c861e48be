/* surface_file.c: surface encodings stored in the .hoct file, one 'SURF' section per
 * (isovalue, mode, merged), added to an existing file atomically (file/container.h).
 *
 * Section bytes (little-endian):
 *   u32 version (1), f64 iso, u8 mode, u8 merged, u16 0, i64 dims[3], u32 depth L,
 *   f64 build u, u64 body size, then the body as one zstd frame (content size and checksum).
 * Body (varints are LEB128, signed ones zigzag):
 *   per level 0..L: varint node count; then per level, per node in Morton order:
 *     3 signed varints, the node's coordinates minus the previous node's, u8 config,
 *     u8 crease bits, per plane u8 (dir | 16 when the outward normal is -u) and signed varint
 *     d - u . (2 s c): the plane relative to the node's low corner, small numbers;
 *   varint patch count; per patch u8 vertex count n, u8 (dir | 16 * negative), signed varint
 *     d, and n vertices of 3 signed varints x and a varint w;
 *   the "before merging" statistics: 9 + 1 + 1 varints (nodes per configuration, total,
 *     polygons), stitched faces, visited nodes, cells per level (L + 1 varints).
 * Decoding allocates only sizes bounded by the dimensions and checks every field: counts
 * against the level's node count, indices strictly increasing and in range, configurations,
 * directions, signs, crease bits, offsets within the node's reach, patch vertices inside the
 * volume box; a damaged or hostile section is refused naming the file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "file/container.h"
#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/util.h"

#define TAG_SURF FILE_TAG_SURF
#define SURF_VERSION 1
#define HEADER_BYTES (4 + 8 + 4 + 24 + 4 + 8 + 8)

static void put_uv(file_wbuf *b, uint64_t v) {
  while (v >= 0x80) {
    file_wbuf_u8(b, (uint8_t)(v | 0x80));
    v >>= 7;
  }
  file_wbuf_u8(b, (uint8_t)v);
}
static void put_sv(file_wbuf *b, int64_t v) {
  put_uv(b, ((uint64_t)v << 1) ^ (uint64_t)(v >> 63));
}
static uint64_t get_uv(file_rbuf *r) {
  uint64_t v = 0;
  for (int sh = 0; sh < 64; sh += 7) {
    uint8_t c = file_rbuf_u8(r);
    if (r->failed) return 0;
    v |= (uint64_t)(c & 0x7f) << sh;
    if (!(c & 0x80)) return v;
  }
  r->failed = 1;
  return 0;
}
static int64_t get_sv(file_rbuf *r) {
  uint64_t u = get_uv(r);
  return (int64_t)(u >> 1) ^ -(int64_t)(u & 1);
}

static int64_t plane_base(const hoct_plane *p, const int64_t c[3], int64_t sz) {
  int u[3];
  hoct_dir_vector(p->dir, u);
  return 2 * sz * (u[0] * c[0] + u[1] * c[1] + u[2] * c[2]);
}

hoct_status hoct_hsurface_encode(const hoct_hsurface *s, unsigned char **buf, size_t *len,
                                 hoct_error *err) {
  *buf = NULL;
  *len = 0;
  file_wbuf body = {0}, out = {0};
  for (int l = 0; l <= s->L; l++) put_uv(&body, s->lv[l].n);
  for (int l = 0; l <= s->L; l++) {
    int64_t n[3], sz = (int64_t)1 << (s->L - l);
    surf_level_dims(s, l, n);
    int64_t prev[3] = {0, 0, 0};
    (void)n;
    for (size_t i = 0; i < s->lv[l].n; i++) {
      const surf_rec *r = &s->lv[l].r[i];
      for (int a = 0; a < 3; a++) put_sv(&body, r->c[a] - prev[a]), prev[a] = r->c[a];
      file_wbuf_u8(&body, r->node.config);
      file_wbuf_u8(&body, r->node.unions);
      for (int p = 0; p < hoct_config_planes(r->node.config); p++) {
        const hoct_plane *pl = &r->node.planes[p];
        file_wbuf_u8(&body, (uint8_t)(pl->dir | (pl->sign < 0 ? 16 : 0)));
        put_sv(&body, pl->d - plane_base(pl, r->c, sz));
      }
    }
  }
  put_uv(&body, s->npatches);
  for (size_t i = 0; i < s->npatches; i++) {
    const hoct_xpolygon *p = &s->patches[i];
    file_wbuf_u8(&body, (uint8_t)p->n);
    file_wbuf_u8(&body, (uint8_t)(p->plane.dir | (p->plane.sign < 0 ? 16 : 0)));
    put_sv(&body, p->plane.d);
    for (int v = 0; v < p->n; v++) {
      for (int a = 0; a < 3; a++) put_sv(&body, p->v[v].x[a]);
      put_uv(&body, (uint64_t)p->v[v].w);
    }
  }
  for (int c = 0; c < HOCT_CONFIG_COUNT; c++) put_uv(&body, (uint64_t)s->st.nodes_before[c]);
  put_uv(&body, (uint64_t)s->st.total_before);
  put_uv(&body, (uint64_t)s->st.polygons_before);
  put_uv(&body, (uint64_t)s->st.stitched_faces);
  put_uv(&body, (uint64_t)s->st.visited_nodes);
  for (int l = 0; l <= s->L; l++) put_uv(&body, (uint64_t)s->st.cells_per_level[l]);
  file_wbuf_u32(&out, SURF_VERSION);
  file_wbuf_f64(&out, s->iso);
  file_wbuf_u8(&out, (uint8_t)s->mode);
  file_wbuf_u8(&out, (uint8_t)s->merged);
  file_wbuf_u16(&out, 0);
  for (int a = 0; a < 3; a++) file_wbuf_u64(&out, (uint64_t)s->dims[a]);
  file_wbuf_u32(&out, (uint32_t)s->L);
  file_wbuf_f64(&out, s->u);
  file_wbuf_u64(&out, body.len);
  hoct_status st = HOCT_OK;
  if (body.failed || out.failed) st = hoct_fail(err, HOCT_ERR_NOMEM, "surface section: out of memory");
  else st = file_zstd_compress(&out, body.data, body.len, 3, err);
  file_wbuf_free(&body);
  if (st == HOCT_OK && out.failed) st = hoct_fail(err, HOCT_ERR_NOMEM, "surface section: out of memory");
  if (st != HOCT_OK) {
    file_wbuf_free(&out);
    return st;
  }
  *buf = out.data;
  *len = out.len;
  return HOCT_OK;
}

typedef struct shead {
  uint32_t version;
  double iso, u;
  int mode, merged, L;
  int64_t dims[3];
  uint64_t body;
} shead;

static int depth_of(const int64_t dims[3]) {
  int64_t m = 1;
  for (int a = 0; a < 3; a++)
    if (dims[a] - 1 > m) m = dims[a] - 1;
  int L = 0;
  while (((int64_t)1 << L) < m) L++;
  return L;
}

static hoct_status parse_head(file_rbuf *r, const char *what, shead *h, hoct_error *err) {
  h->version = file_rbuf_u32(r);
  h->iso = file_rbuf_f64(r);
  h->mode = file_rbuf_u8(r);
  h->merged = file_rbuf_u8(r);
  uint16_t z = file_rbuf_u16(r);
  for (int a = 0; a < 3; a++) h->dims[a] = (int64_t)file_rbuf_u64(r);
  h->L = (int)file_rbuf_u32(r);
  h->u = file_rbuf_f64(r);
  h->body = file_rbuf_u64(r);
  if (r->failed) return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: cut short in its header", what);
  if (h->version != SURF_VERSION)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: version %u is unknown", what, h->version);
  if (isnan(h->iso) || (h->mode != 0 && h->mode != 1) || (h->merged != 0 && h->merged != 1) || z)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: bad header (isovalue, mode or flags)", what);
  int64_t total = 1;
  for (int a = 0; a < 3; a++) {
    if (h->dims[a] < 2 || h->dims[a] > HOCT_MAX_SAMPLES)
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: dimension %lld", what, (long long)h->dims[a]);
    if (total > HOCT_MAX_SAMPLES / h->dims[a])
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: dimensions too large", what);
    total *= h->dims[a];
  }
  if (h->L != depth_of(h->dims))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: depth %d does not fit the dimensions", what, h->L);
  if (!(h->u >= 0) || !isfinite(h->u)) return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: bad u", what);
  /* nodes <= 8/7 cells, each at most 3 + 4 * 11 bytes; patches <= 12 per cell face pair,
   * each at most 13 + 16 * 40 bytes: a generous bound, checked before allocating */
  uint64_t bound = (uint64_t)total * 1024u + 65536u;
  if (h->body > bound || h->body > ((uint64_t)1 << 40))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: body of %llu bytes exceeds its bound", what,
                     (unsigned long long)h->body);
  return HOCT_OK;
}

hoct_status hoct_hsurface_decode(const unsigned char *buf, size_t len, const char *what,
                                 hoct_hsurface **out, hoct_error *err) {
  *out = NULL;
  file_rbuf r;
  file_rbuf_init(&r, buf, len);
  shead h;
  hoct_status st = parse_head(&r, what, &h, err);
  if (st != HOCT_OK) return st;
  unsigned char *body = util_malloc(h.body ? h.body : 1);
  if (!body) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", what);
  st = file_zstd_decompress(buf + r.pos, len - r.pos, body, h.body, what, err);
  if (st != HOCT_OK) {
    free(body);
    return st;
  }
  hoct_hsurface *s = surf_new();
  if (!s) {
    free(body);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", what);
  }
  memcpy(s->dims, h.dims, sizeof s->dims);
  s->L = h.L, s->iso = h.iso, s->u = h.u, s->mode = h.mode, s->merged = h.merged;
  s->st.iso = h.iso, s->st.mode = h.mode, s->st.merged = h.merged;
  file_rbuf b;
  file_rbuf_init(&b, body, (size_t)h.body);
  const char *why = NULL;
  uint64_t counts[SURF_MAX_LEVELS];
  for (int l = 0; l <= s->L && !why; l++) {
    int64_t n[3];
    surf_level_dims(s, l, n);
    counts[l] = get_uv(&b);
    if (b.failed) why = "cut short";
    else if (counts[l] > (uint64_t)(n[0] * n[1] * n[2]) || counts[l] > file_rbuf_left(&b))
      why = "a level holds more nodes than it has";
  }
  for (int l = 0; l <= s->L && !why; l++) {
    int64_t n[3], sz = (int64_t)1 << (s->L - l);
    surf_level_dims(s, l, n);
    int64_t prev[3] = {0, 0, 0};
    s->lv[l].r = util_malloc((counts[l] ? counts[l] : 1) * sizeof(surf_rec));
    if (!s->lv[l].r) {
      why = "out of memory";
      break;
    }
    s->lv[l].cap = counts[l];
    for (uint64_t i = 0; i < counts[l] && !why; i++) {
      surf_rec rec;
      memset(&rec, 0, sizeof rec);
      for (int a = 0; a < 3; a++) {
        int64_t dlt = get_sv(&b);
        if (dlt > n[a] || dlt < -n[a]) why = "node coordinates out of range";
        rec.c[a] = prev[a] + (why ? 0 : dlt);
        if (rec.c[a] < 0 || rec.c[a] >= n[a]) why = "node coordinates out of range";
      }
      if (!why && i > 0 && surf_rec_cmp(&s->lv[l].r[i - 1], &rec) >= 0) why = "nodes out of order";
      if (b.failed) why = "cut short";
      if (why) break;
      memcpy(prev, rec.c, sizeof prev);
      rec.node.config = file_rbuf_u8(&b);
      rec.node.unions = file_rbuf_u8(&b);
      if (rec.node.config == 0 || rec.node.config >= HOCT_CONFIG_COUNT ||
          rec.node.unions >> hoct_config_creases(rec.node.config, NULL)) {
        why = b.failed ? "cut short" : "bad configuration or crease bits";
        break;
      }
      for (int p = 0; p < hoct_config_planes(rec.node.config); p++) {
        uint8_t ds = file_rbuf_u8(&b);
        int64_t dr = get_sv(&b);
        hoct_plane *pl = &rec.node.planes[p];
        pl->dir = ds & 15;
        pl->sign = (ds & 16) ? -1 : 1;
        if (b.failed || (ds & ~31) || pl->dir >= HOCT_DIR_COUNT || dr > 8 * sz || dr < -8 * sz) {
          why = b.failed ? "cut short" : "bad plane";
          break;
        }
        pl->d = dr + plane_base(pl, rec.c, sz);
      }
      s->lv[l].r[s->lv[l].n++] = rec;
    }
  }
  if (!why) {
    uint64_t np = get_uv(&b);
    if (b.failed || np > file_rbuf_left(&b) / 8) why = "bad patch count";
    else if (np) {
      s->patches = util_malloc(np * sizeof *s->patches);
      if (!s->patches) why = "out of memory";
      s->cappatches = np;
    }
    for (uint64_t i = 0; i < np && !why; i++) {
      hoct_xpolygon p;
      memset(&p, 0, sizeof p);
      p.n = file_rbuf_u8(&b);
      uint8_t ds = file_rbuf_u8(&b);
      p.plane.dir = ds & 15;
      p.plane.sign = (ds & 16) ? -1 : 1;
      p.plane.d = get_sv(&b);
      if (b.failed || p.n < 3 || p.n > HOCT_XPOLYGON_MAX || (ds & ~31) || p.plane.dir >= 3) {
        why = b.failed ? "cut short" : "bad patch";
        break;
      }
      for (int v = 0; v < p.n && !why; v++) {
        for (int a = 0; a < 3; a++) p.v[v].x[a] = get_sv(&b);
        uint64_t w = get_uv(&b);
        p.v[v].w = (int64_t)w;
        if (b.failed || w < 1 || w > 1024) why = "bad patch vertex";
        for (int a = 0; a < 3 && !why; a++)
          if (p.v[v].x[a] < 0 || p.v[v].x[a] > 2 * (s->dims[a] - 1) * p.v[v].w) why = "patch vertex outside the volume";
      }
      if (!why) s->patches[s->npatches++] = p;
    }
  }
  if (!why) {
    for (int c = 0; c < HOCT_CONFIG_COUNT; c++) s->st.nodes_before[c] = (int64_t)get_uv(&b);
    s->st.total_before = (int64_t)get_uv(&b);
    s->st.polygons_before = (int64_t)get_uv(&b);
    s->st.stitched_faces = (int64_t)get_uv(&b);
    s->st.visited_nodes = (int64_t)get_uv(&b);
    for (int l = 0; l <= s->L; l++) s->st.cells_per_level[l] = (int64_t)get_uv(&b);
    if (b.failed) why = "cut short in its statistics";
    else if (file_rbuf_left(&b)) why = "trailing bytes";
    for (int c = 0; c < HOCT_CONFIG_COUNT && !why; c++)
      if (s->st.nodes_before[c] < 0) why = "bad statistics";
    if (!why && (s->st.total_before < 0 || s->st.polygons_before < 0)) why = "bad statistics";
  }
  free(body);
  if (why) {
    hoct_hsurface_free(s);
    return hoct_fail(err, strcmp(why, "out of memory") ? HOCT_ERR_CORRUPT : HOCT_ERR_NOMEM,
                     "%s: %s", what, why);
  }
  s->st.explicit_polygons = (int64_t)s->npatches;
  surf_count_stats(s, 1, 1);
  *out = s;
  return HOCT_OK;
}

/* index of the stored section with this key, or -1; fails on a damaged header */
static hoct_status find_key(const file_container *c, const char *path, double iso, int mode,
                            int merged, int *index, hoct_error *err) {
  *index = -1;
  for (int i = -1; (i = file_container_index(c, TAG_SURF, i + 1)) >= 0;) {
    file_rbuf r;
    file_rbuf_init(&r, c->sec[i].data, (size_t)c->sec[i].size);
    shead h;
    char what[600];
    snprintf(what, sizeof what, "%s: surface section %d", path, i);
    hoct_status st = parse_head(&r, what, &h, err);
    if (st != HOCT_OK) return st;
    if (memcmp(&h.iso, &iso, sizeof iso) == 0 && h.mode == mode && (merged < 0 || h.merged == merged)) {
      if (*index < 0 || h.merged) *index = i; /* prefer a merged one */
    }
  }
  return HOCT_OK;
}

#define MAX_FILE ((uint64_t)1 << 40)

hoct_status hoct_hsurface_list(const char *path, hoct_hsurface_stored **out, int *count,
                               hoct_error *err) {
  *out = NULL;
  *count = 0;
  file_container c;
  memset(&c, 0, sizeof c);
  hoct_status st = file_container_read(path, MAX_FILE, &c, err);
  if (st != HOCT_OK) return st;
  hoct_hsurface_stored *list = util_malloc(sizeof *list * (size_t)(c.count > 0 ? c.count : 1));
  int n = 0;
  if (!list) st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  for (int i = -1; !st && (i = file_container_index(&c, TAG_SURF, i + 1)) >= 0;) {
    file_rbuf r;
    file_rbuf_init(&r, c.sec[i].data, (size_t)c.sec[i].size);
    shead h;
    char what[600];
    snprintf(what, sizeof what, "%s: surface section %d", path, i);
    st = parse_head(&r, what, &h, err);
    if (st) break;
    list[n++] = (hoct_hsurface_stored){.iso = h.iso, .mode = (hoct_surface_mode)h.mode,
                                       .merged = h.merged, .bytes = (int64_t)c.sec[i].size,
                                       .body_bytes = (int64_t)h.body};
  }
  file_container_free(&c);
  if (st || n == 0) {
    free(list);
    return st;
  }
  *out = list;
  *count = n;
  return HOCT_OK;
}

void hoct_hsurface_list_free(hoct_hsurface_stored *list) { free(list); }

hoct_status hoct_hsurface_save(const hoct_hsurface *s, const char *path, hoct_error *err) {
  if (s->mode == HOCT_SURFACE_MULTIRES)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: a multiresolution surface depends on its focus and "
                     "is not stored", path);
  /* read, add, rename under a lock on the file: two writers adding surfaces at once would
   * otherwise both read the old file, and the later rename would drop the other's section */
  int lock;
  hoct_status st = util_lock_file(path, &lock, err);
  if (st != HOCT_OK) return st;
  file_container c;
  memset(&c, 0, sizeof c);
  st = file_container_read(path, MAX_FILE, &c, err);
  if (st != HOCT_OK) {
    util_unlock_file(lock);
    return st;
  }
  if (!file_container_find(&c, FILE_TAG('M', 'E', 'T', 'A'))) {
    file_container_free(&c);
    util_unlock_file(lock);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: holds no volume encoding to add a surface to", path);
  }
  int idx = -1;
  st = find_key(&c, path, s->iso, s->mode, s->merged, &idx, err);
  unsigned char *buf = NULL;
  size_t len = 0;
  if (st == HOCT_OK) st = hoct_hsurface_encode(s, &buf, &len, err);
  if (st == HOCT_OK) {
    file_section sec = {TAG_SURF, 0, buf, len};
    st = file_container_replace(path, &c, idx, &sec, err);
  }
  free(buf);
  file_container_free(&c);
  util_unlock_file(lock);
  return st;
}

hoct_status hoct_hsurface_load(const char *path, const hoct_tree *t, double iso,
                               hoct_surface_mode mode, hoct_hsurface **out, hoct_error *err) {
  *out = NULL;
  if (isnan(iso)) return hoct_fail(err, HOCT_ERR_ARG, "%s: isovalue is NaN", path);
  file_container c;
  memset(&c, 0, sizeof c);
  hoct_status st = file_container_read(path, MAX_FILE, &c, err);
  if (st != HOCT_OK) return st;
  int idx = -1;
  st = find_key(&c, path, iso, (int)mode, -1, &idx, err);
  if (st == HOCT_OK && idx >= 0) {
    char what[600];
    snprintf(what, sizeof what, "%s: surface section %d (isovalue %g)", path, idx, iso);
    st = hoct_hsurface_decode(c.sec[idx].data, (size_t)c.sec[idx].size, what, out, err);
    if (st == HOCT_OK && t) {
      hoct_tree_info info;
      hoct_tree_get_info(t, &info);
      if (memcmp(info.dims, (*out)->dims, sizeof info.dims) != 0 || info.depth != (*out)->L ||
          info.u != (*out)->u) {
        hoct_hsurface_free(*out);
        *out = NULL;
        st = hoct_fail(err, HOCT_ERR_CORRUPT,
                       "%s: the stored surface was made from another volume encoding", what);
      }
    }
  }
  file_container_free(&c);
  return st;
}

hoct_status hoct_hsurface_get(const hoct_tree *t, const char *path, double iso,
                              const hoct_surface_opts *opts, hoct_hsurface **out, int *reused,
                              hoct_error *err) {
  *reused = 0;
  hoct_surface_opts o;
  if (opts) o = *opts;
  else hoct_surface_opts_init(&o);
  o.merge = 1; /* what is stored is merged */
  hoct_status st = hoct_hsurface_load(path, t, iso, o.mode, out, err);
  if (st != HOCT_OK || *out) {
    *reused = st == HOCT_OK;
    return st;
  }
  st = hoct_hsurface_build(t, iso, &o, out, err);
  if (st != HOCT_OK) return st;
  st = hoct_hsurface_save(*out, path, err);
  if (st != HOCT_OK) {
    hoct_hsurface_free(*out);
    *out = NULL;
  }
  return st;
}
