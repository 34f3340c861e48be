/* The volume encoding in a .hoct file: sections META (geometry, thresholds), STRU (the cut:
 * one bit per active node, terminal or not, level by level), ERRS (e0 of active nodes) and
 * CORN (the compressed corner samples, codec.c). Everything else -- min/max, e0 below the
 * cut, the error lists, the decoded volume -- is recomputed on load, identically. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "tree/tree_internal.h"
#include "util/alloc.h"
#include "util/exact.h"

/* 2: the corners' context-modelled rANS coding (codec.c); 1 stored zigzag bytes through zstd */
#define TREE_FILE_VERSION 3
#define META_VERSION 1
#define TAG_META FILE_TAG('M', 'E', 'T', 'A')
#define TAG_STRU FILE_TAG('S', 'T', 'R', 'U')
#define TAG_ERRS FILE_TAG('E', 'R', 'R', 'S')
#define TAG_CORN FILE_TAG('C', 'O', 'R', 'N')
/* the container's fixed parts, for reporting the file size before it is written */
#define CONTAINER_HEADER 32
#define CONTAINER_ENTRY 32

static void put_err_value(file_wbuf *b, const hoct_tree *t, double v) {
  switch (t->geom.type) {
  case HOCT_INT32: file_wbuf_u32(b, (uint32_t)v); break;
  case HOCT_FLOAT32: {
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    file_wbuf_u32(b, u);
    break;
  }
  default: file_wbuf_u16(b, (uint16_t)v); break;
  }
}

/* ERRS holds e0 (without the + u_quant of memory) of every active node: on the q + 1 grid
 * above the cut (see build.c), exact at terminal nodes, and nothing at u = 0, where the
 * decoded volume is the original and e0 is recomputed from it. 16-bit values are stored as
 * two byte planes, which zstd compresses better than interleaved bytes. */
/* 16-bit little-endian values <-> low-byte plane then high-byte plane; 0 when out of memory
 * (p unchanged) */
static int planes(unsigned char *p, size_t n, int inverse) {
  if (n == 0) return 1;
  unsigned char *tmp = util_malloc(2 * n);
  if (!tmp) return 0;
  for (size_t i = 0; i < n; i++) {
    if (!inverse) { tmp[i] = p[2 * i]; tmp[n + i] = p[2 * i + 1]; }
    else { tmp[2 * i] = p[i]; tmp[2 * i + 1] = p[n + i]; }
  }
  memcpy(p, tmp, 2 * n);
  free(tmp);
  return 1;
}

static double err_code(const hoct_tree *t, const tree_level *lv, int64_t i) {
  double e = tree_err_get(t, lv->err[0], i) - t->u_quant;
  if (t->geom.type != HOCT_FLOAT32 && !tree_bit(lv->terminal, i)) e /= t->u_quant + 1;
  return e;
}

static double err_uncode(const hoct_tree *t, const tree_level *lv, int64_t i, double code) {
  if (t->geom.type != HOCT_FLOAT32 && !tree_bit(lv->terminal, i)) code *= t->u_quant + 1;
  return code + t->u_quant;
}

hoct_status tree_encode_sections(hoct_tree *t, int level, hoct_error *err) {
  file_wbuf *m = &t->sec_meta;
  const hoct_volume *g = &t->geom;
  file_wbuf_u32(m, META_VERSION);
  for (int a = 0; a < 3; a++) file_wbuf_u64(m, (uint64_t)g->dims[a]);
  file_wbuf_u32(m, (uint32_t)g->type);
  for (int a = 0; a < 3; a++) file_wbuf_f64(m, g->spacing[a]);
  for (int a = 0; a < 3; a++) file_wbuf_f64(m, g->origin[a]);
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) file_wbuf_f64(m, g->direction[r][c]);
  file_wbuf_u32(m, (uint32_t)g->space);
  file_wbuf_u32(m, (uint32_t)t->L);
  file_wbuf_f64(m, t->u);
  file_wbuf_f64(m, t->u_nodal);
  file_wbuf_f64(m, t->u_quant);
  file_wbuf_f64(m, t->vmin);
  file_wbuf_f64(m, t->vmax);

  file_wbuf bits = {0}, errs = {0};
  uint64_t nbits = 0;
  uint8_t acc = 0;
  for (int l = 0; l < t->L; l++) {
    const tree_level *lv = &t->lv[l];
    for (int64_t i = 0; i < lv->count; i++) {
      if (!tree_bit(lv->active, i)) continue;
      if (tree_bit(lv->terminal, i)) acc |= (uint8_t)(1u << (nbits & 7));
      if ((++nbits & 7) == 0) { file_wbuf_u8(&bits, acc); acc = 0; }
      if (tree_errs_stored(t)) put_err_value(&errs, t, err_code(t, lv, i));
    }
  }
  if (nbits & 7) file_wbuf_u8(&bits, acc);
  if (tree_err_size(t->geom.type) == 2 && !errs.failed && !planes(errs.data, errs.len / 2, 0))
    errs.failed = 1;
  file_wbuf_u64(&t->sec_struct, nbits);
  hoct_status st = file_zstd_compress(&t->sec_struct, bits.data, bits.len, level, err);
  if (!st) {
    file_wbuf_u64(&t->sec_errors, tree_errs_stored(t) ? nbits : 0);
    st = file_zstd_compress(&t->sec_errors, errs.data, errs.len, level, err);
  }
  int failed = bits.failed || errs.failed || m->failed || t->sec_struct.failed ||
               t->sec_errors.failed;
  file_wbuf_free(&bits);
  file_wbuf_free(&errs);
  if (st) return st;
  if (failed) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  t->section_bytes[0] = CONTAINER_HEADER + 4 * CONTAINER_ENTRY;
  t->section_bytes[1] = (int64_t)m->len;
  t->section_bytes[2] = (int64_t)t->sec_struct.len;
  t->section_bytes[3] = (int64_t)t->sec_errors.len;
  t->section_bytes[4] = (int64_t)t->sec_corners.len;
  t->file_bytes = 0;
  for (int i = 0; i < 5; i++) t->file_bytes += t->section_bytes[i];
  return HOCT_OK;
}

hoct_status hoct_tree_save(const hoct_tree *t, const char *path, hoct_error *err) {
  file_section s[4] = {
    {TAG_META, 0, t->sec_meta.data, t->sec_meta.len},
    {TAG_STRU, 0, t->sec_struct.data, t->sec_struct.len},
    {TAG_ERRS, 0, t->sec_errors.data, t->sec_errors.len},
    {TAG_CORN, 0, t->sec_corners.data, t->sec_corners.len},
  };
  return file_container_write(path, TREE_FILE_VERSION, s, 4, err);
}

hoct_status tree_save_tail(const hoct_tree *t, const char *path, const file_tail *tail,
                           hoct_error *err) {
  file_section s[4] = {
    {TAG_META, 0, t->sec_meta.data, t->sec_meta.len},
    {TAG_STRU, 0, t->sec_struct.data, t->sec_struct.len},
    {TAG_ERRS, 0, t->sec_errors.data, t->sec_errors.len},
    {TAG_CORN, 0, t->sec_corners.data, t->sec_corners.len},
  };
  return file_container_write_tail(path, TREE_FILE_VERSION, s, 4, tail, err);
}

/* Frees a built, loaded or opened tree (here, with the files: an opened tree holds its
 * corner chunks). */
void hoct_tree_free(hoct_tree *t) {
  if (!t) return;
  for (int k = 0; k < t->L && k < TREE_MAX_DEPTH; k++) {
    tree_level *lv = &t->lv[k];
    free(lv->min);
    free(lv->max);
    free(lv->terminal);
    free(lv->active);
    if (lv->err)
      for (int p = 0; p < t->L - k; p++) free(lv->err[p]);
    free(lv->err);
  }
  hoct_volume_free(t->decoded);
  tree_chunks_free(t->ck);
  tree_written_free(t); /* left by a build or load that failed before its corners were filled */
  file_wbuf_free(&t->sec_meta);
  file_wbuf_free(&t->sec_struct);
  file_wbuf_free(&t->sec_corners);
  file_wbuf_free(&t->sec_errors);
  free(t);
}

/* ---- loading ------------------------------------------------------------------------- */

static hoct_status parse_meta(hoct_tree *t, const file_section *s, const char *path,
                              hoct_error *err) {
  file_rbuf r;
  file_rbuf_init(&r, s->data, s->size);
  uint32_t ver = file_rbuf_u32(&r);
  if (!r.failed && ver != META_VERSION)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: volume section version %u is unknown", path,
                     ver);
  hoct_volume *g = &t->geom;
  memset(g, 0, sizeof *g);
  for (int a = 0; a < 3; a++) g->dims[a] = (int64_t)file_rbuf_u64(&r);
  g->type = (hoct_type)file_rbuf_u32(&r);
  for (int a = 0; a < 3; a++) g->spacing[a] = file_rbuf_f64(&r);
  for (int a = 0; a < 3; a++) g->origin[a] = file_rbuf_f64(&r);
  for (int rr = 0; rr < 3; rr++)
    for (int c = 0; c < 3; c++) g->direction[rr][c] = file_rbuf_f64(&r);
  g->space = (hoct_space)file_rbuf_u32(&r);
  uint32_t L = file_rbuf_u32(&r);
  t->u = file_rbuf_f64(&r);
  t->u_nodal = file_rbuf_f64(&r);
  t->u_quant = file_rbuf_f64(&r);
  t->vmin = file_rbuf_f64(&r);
  t->vmax = file_rbuf_f64(&r);
  if (r.failed || r.pos != r.len)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: volume section has the wrong size", path);
  int64_t n = 1;
  for (int a = 0; a < 3; a++) {
    if (g->dims[a] < 2 || g->dims[a] > HOCT_MAX_SAMPLES)
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: dimension %lld is out of range", path,
                       (long long)g->dims[a]);
    /* checked before it is formed: each dim is within the limit, their product may wrap */
    if (!util_mul_ok(n, g->dims[a], HOCT_MAX_SAMPLES, &n))
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: dimensions hold too many samples", path);
  }
  if (!hoct_type_size(g->type))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: unknown sample type %d", path, (int)g->type);
  if (g->space > HOCT_SPACE_RAS)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: unknown space %d", path, (int)g->space);
  for (int a = 0; a < 3; a++)
    if (!(g->spacing[a] > 0) || !isfinite(g->spacing[a]) || !isfinite(g->origin[a]))
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: spacing or origin is not finite", path);
  int isint = g->type != HOCT_FLOAT32;
  if (!(t->u >= 0) || !isfinite(t->u) || !(t->u_nodal >= 0) || !(t->u_quant >= 0) ||
      t->u_nodal + t->u_quant > t->u + 1e-9 * (1 + t->u) ||
      (isint && (t->u_quant != floor(t->u_quant) || t->u_quant > 1e9)) ||
      (!isint && t->u_quant != 0))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: thresholds u, u_nodal, u_quant disagree", path);
  tree_init_geometry(t, g);
  if (L != (uint32_t)t->L)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: depth %u does not fit the dimensions", path, L);
  return HOCT_OK;
}

static const file_section *need(const file_container *c, uint32_t tag, const char *name,
                                const char *path, hoct_error *err) {
  const file_section *s = file_container_find(c, tag);
  if (!s) hoct_fail(err, HOCT_ERR_CORRUPT, "%s: the %s section is missing", path, name);
  return s;
}

/* ---- what the sections must hold for the dimensions ---------------------------------
 * Checked from the sections alone, before anything in proportion to the dimensions is
 * allocated: the dims of a damaged or hostile file may ask for terabytes while its sections
 * hold a few bytes. Everything allocated here is bounded by what the sections can hold
 * (file_zstd_check bounds a frame's content by its size). */

typedef struct node3 {
  int64_t i, j, k;
} node3;

static hoct_status inconsistent(const hoct_tree *t, const char *path, const char *what,
                                hoct_error *err) {
  const int64_t *d = t->geom.dims;
  return hoct_fail(err, HOCT_ERR_CORRUPT,
                   "%s: inconsistent file: %s for dimensions %lld x %lld x %lld", path, what,
                   (long long)d[0], (long long)d[1], (long long)d[2]);
}

/* A zstd frame check whose message names the file. */
static hoct_status frame_ok(const hoct_tree *t, const unsigned char *src, size_t n,
                            uint64_t expected, const char *path, const char *section,
                            hoct_error *err) {
  hoct_error e = {0};
  if (!file_zstd_check(src, n, expected, section, &e)) return HOCT_OK;
  char what[HOCT_ERROR_MSG_MAX];
  snprintf(what, sizeof what, "%.400s", e.msg);
  return inconsistent(t, path, what, err);
}

/* The cut the structure bits describe, walked over its active nodes only (memory in
 * proportion to the bits): every bit must be used, and none may be missing. */
static hoct_status walk_cut(const hoct_tree *t, const unsigned char *bits, uint64_t nbits,
                            uint64_t *terminals, const char *path, hoct_error *err) {
  uint64_t used = 0, term = 0;
  *terminals = 0;
  if (t->L == 0) /* one cell: nothing to cut */
    return nbits ? inconsistent(t, path, "structure section is too long", err) : HOCT_OK;
  const tree_level *l0 = &t->lv[0];
  if ((uint64_t)l0->count > nbits)
    return inconsistent(t, path, "structure section is too short", err);
  /* the active nodes of a level as raster indices (8 bytes each: this list is the walk's
   * memory), their parents that are not terminal as (i, j, k) */
  size_t cap = (size_t)l0->count + 8, pcap = 0, n = 0, nn = 0;
  int64_t *cur = util_malloc(cap * sizeof *cur), *next = util_malloc(cap * sizeof *next);
  node3 *par = NULL;
  hoct_status st = HOCT_OK;
  if (!cur || !next) st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  for (int64_t x = 0; !st && x < l0->count; x++) cur[n++] = x;
  for (int l = 0; !st && l < t->L && n > 0; l++) {
    const tree_level *lv = &t->lv[l], *below = l + 1 < t->L ? &t->lv[l + 1] : NULL;
    size_t np = 0;
    for (size_t q = 0; q < n; q++) {
      if (used >= nbits) {
        st = inconsistent(t, path, "structure section is too short", err);
        break;
      }
      int terminal = (bits[used >> 3] >> (used & 7)) & 1;
      used++;
      term += (uint64_t)terminal;
      if (terminal || !below) continue;
      if (np == pcap) {
        size_t ncap = pcap ? 2 * pcap : 1024;
        node3 *p = util_realloc(par, ncap * sizeof *p);
        if (!p) {
          st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
          break;
        }
        par = p;
        pcap = ncap;
      }
      int64_t x = cur[q];
      par[np++] = (node3){x % lv->n[0], x / lv->n[0] % lv->n[1], x / (lv->n[0] * lv->n[1])};
    }
    if (st || !below) break;
    if (l + 2 == t->L) {
      /* the last level with bits: its nodes' bits are the next ones in order, and their
       * children are leaves, so they are counted, not listed (the list would be the walk's
       * largest, 8 bytes for every 8 samples) */
      uint64_t kids = 0;
      for (size_t q = 0; q < np; q++)
        kids += (uint64_t)(2 * par[q].i + 1 < below->n[0] ? 2 : 1) *
                (uint64_t)(2 * par[q].j + 1 < below->n[1] ? 2 : 1) *
                (uint64_t)(2 * par[q].k + 1 < below->n[2] ? 2 : 1);
      if (kids > nbits - used) {
        st = inconsistent(t, path, "structure section is too short", err);
        break;
      }
      for (uint64_t b = used; b < used + kids; b++) term += (uint64_t)((bits[b >> 3] >> (b & 7)) & 1);
      used += kids;
      break;
    }
    /* their children in raster order without a sort: slab by slab of parents (one k), the
     * two child slabs; in each, row by row of parents (one j), the two child rows */
    nn = 0;
    for (size_t s0 = 0, s1; !st && s0 < np; s0 = s1) {
      for (s1 = s0; s1 < np && par[s1].k == par[s0].k; s1++) {}
      for (int dz = 0; dz < 2 && !st; dz++) {
        int64_t kk = 2 * par[s0].k + dz;
        if (kk >= below->n[2]) continue;
        for (size_t r0 = s0, r1; !st && r0 < s1; r0 = r1) {
          for (r1 = r0; r1 < s1 && par[r1].j == par[r0].j; r1++) {}
          for (int dy = 0; dy < 2 && !st; dy++) {
            int64_t jj = 2 * par[r0].j + dy;
            if (jj >= below->n[1]) continue;
            const int64_t row = below->n[0] * (jj + below->n[1] * kk);
            for (size_t q = r0; q < r1 && !st; q++)
              for (int dx = 0; dx < 2; dx++) {
                int64_t ii = 2 * par[q].i + dx;
                if (ii >= below->n[0]) continue;
                /* each node below needs a bit of its own */
                if ((uint64_t)nn >= nbits - used) {
                  st = inconsistent(t, path, "structure section is too short", err);
                  break;
                }
                if (nn == cap) {
                  size_t ncap = 2 * cap;
                  int64_t *a = util_realloc(cur, ncap * sizeof *a);
                  if (a) cur = a;
                  int64_t *b = a ? util_realloc(next, ncap * sizeof *b) : NULL;
                  if (b) next = b;
                  if (!a || !b) {
                    st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
                    break;
                  }
                  cap = ncap;
                }
                next[nn++] = row + ii;
              }
          }
        }
      }
    }
    if (st) break;
    int64_t *tmp = cur;
    cur = next;
    next = tmp;
    n = nn;
  }
  free(par);
  free(cur);
  free(next);
  if (!st && used != nbits) {
    char what[160];
    snprintf(what, sizeof what, "structure section has %llu bits, the cut uses %llu",
             (unsigned long long)nbits, (unsigned long long)used);
    st = inconsistent(t, path, what, err);
  }
  *terminals = term;
  return st;
}

/* The structure bits, decompressed and checked against the dims, and the sizes the error
 * and corner sections declare checked against the cut. */
static hoct_status check_sections(const hoct_tree *t, const file_section *ss,
                                  const file_section *es, const file_section *cs,
                                  const char *path, unsigned char **bits_out,
                                  uint64_t *nbits_out, hoct_error *err) {
  *bits_out = NULL;
  *nbits_out = 0;
  file_rbuf r;
  file_rbuf_init(&r, ss->data, ss->size);
  uint64_t nbits = file_rbuf_u64(&r);
  uint64_t total = 0;
  for (int l = 0; l < t->L; l++) total += (uint64_t)t->lv[l].count;
  if (r.failed || nbits > total)
    return inconsistent(t, path, "structure section is malformed", err);
  size_t nbytes = (size_t)((nbits + 7) / 8);
  hoct_status st = frame_ok(t, ss->data + r.pos, ss->size - r.pos, nbytes, path,
                            "structure section", err);
  if (st) return st;
  /* error section: e0 of every active node (none at u = 0) */
  size_t es_size = tree_err_size(t->geom.type);
  file_rbuf e;
  file_rbuf_init(&e, es->data, es->size);
  uint64_t nerr = file_rbuf_u64(&e);
  if (e.failed || nerr != (tree_errs_stored(t) ? nbits : 0))
    return inconsistent(t, path, "error section does not match the structure", err);
  st = frame_ok(t, es->data + e.pos, es->size - e.pos, nerr * es_size, path, "error section",
                err);
  if (st) return st;
  unsigned char *bits = util_malloc(nbytes ? nbytes : 1);
  if (!bits) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  st = file_zstd_decompress(ss->data + r.pos, ss->size - r.pos, bits, nbytes,
                            "structure section", err);
  if (st && err) {
    char tmp[HOCT_ERROR_MSG_MAX];
    memcpy(tmp, err->msg, sizeof tmp);
    hoct_fail(err, st, "%s: %.400s", path, tmp);
  }
  uint64_t terminals = 0;
  if (!st) st = walk_cut(t, bits, nbits, &terminals, path, err);
  /* corner section: the root's 8 corners, then at most 19 new points for each active node
   * that is not terminal (its 27 samples less its 8 corners), each stored once */
  if (!st) {
    file_rbuf c;
    file_rbuf_init(&c, cs->data, cs->size);
    uint64_t count = file_rbuf_u64(&c); /* the rest is checked by the codec */
    if (c.failed || count > 8 + 19 * (nbits - terminals))
      st = inconsistent(t, path, "corner section does not match the structure", err);
  }
  if (st) {
    free(bits);
    return st;
  }
  *bits_out = bits;
  *nbits_out = nbits;
  return HOCT_OK;
}

/* The cut and the nodes' e0 from the checked structure bits and the error section. */
static hoct_status parse_cut(hoct_tree *t, const unsigned char *bits, uint64_t nbits,
                             const file_section *es, const char *path, hoct_error *err) {
  size_t es_size = tree_err_size(t->geom.type);
  unsigned char *errs = util_malloc(nbits ? (size_t)nbits * es_size : 1);
  hoct_status st = HOCT_OK;
  if (!errs) st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  file_rbuf e;
  file_rbuf_init(&e, es->data, es->size);
  uint64_t nerr = tree_errs_stored(t) ? nbits : 0;
  if (!st && file_rbuf_u64(&e) != nerr)
    st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: error section does not match the structure", path);
  if (!st) st = file_zstd_decompress(es->data + e.pos, es->size - e.pos, errs,
                                     (size_t)nerr * es_size, "error section", err);
  if (!st && es_size == 2 && !planes(errs, (size_t)nerr, 1))
    st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  if (st && err && strncmp(err->msg, path, strlen(path)) != 0) {
    char tmp[HOCT_ERROR_MSG_MAX];
    memcpy(tmp, err->msg, sizeof tmp);
    hoct_fail(err, st, "%s: %.400s", path, tmp);
  }
  uint64_t used = 0;
  for (int l = 0; l < t->L && !st; l++) {
    tree_level *lv = &t->lv[l];
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          if (l > 0) {
            const tree_level *p = &t->lv[l - 1];
            int64_t pi = tree_node_index(p, i >> 1, j >> 1, k >> 1);
            if (!tree_bit(p->active, pi) || tree_bit(p->terminal, pi)) continue;
          }
          if (used >= nbits) {
            st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: structure section is too short", path);
            goto done;
          }
          int64_t idx = tree_node_index(lv, i, j, k);
          tree_bit_set(lv->active, idx);
          if ((bits[used >> 3] >> (used & 7)) & 1) tree_bit_set(lv->terminal, idx);
          used++;
          if (!nerr) continue; /* u = 0: recomputed from the decoded volume */
          const unsigned char *p = errs + (used - 1) * es_size;
          double v;
          if (es_size == 2) v = p[0] | (p[1] << 8);
          else {
            uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
                         (uint32_t)p[3] << 24;
            if (t->geom.type == HOCT_FLOAT32) {
              float f;
              memcpy(&f, &u, 4);
              /* +Inf is the honest bound of a node whose samples span more than FLT_MAX
               * (tree_err_set rounds up); such a node can never be terminal */
              if (!(f >= 0) || (isinf(f) && tree_bit(lv->terminal, idx))) {
                st = hoct_fail(err, HOCT_ERR_CORRUPT,
                               "%s: a nodal error is %s", path,
                               f >= 0 ? "infinite at a terminal node" : "not a number >= 0");
                goto done;
              }
              v = f;
            } else v = u;
          }
          tree_err_set(t, lv->err[0], idx, err_uncode(t, lv, idx, v));
        }
  }
  if (!st && used != nbits)
    st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: structure section has %llu bits, the cut uses %llu",
                   path, (unsigned long long)nbits, (unsigned long long)used);
done:
  free(errs);
  return st;
}

/* The active nodes' e0, recomputed from the decoded volume (see tree_internal.h). */
void tree_exact_active_errors(hoct_tree *t) {
  const int exact = tree_decoded_exact(t);
  const double add = exact ? 0 : t->u, cut = t->u_nodal + t->u_quant;
  /* a terminal node is within u_nodal + u_quant of the original (its e0 was within u_nodal
   * when the cut was chosen); a non-terminal one was not, so its bound stays above that (the
   * cut is maximal for the errors the tree reports) */
  const double above = t->geom.type == HOCT_FLOAT32 ? (double)nextafterf((float)cut, INFINITY)
                                                   : floor(cut) + 1;
  for (int l = 0; l < t->L; l++) {
    tree_level *lv = &t->lv[l];
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          int64_t idx = tree_node_index(lv, i, j, k);
          if (!tree_bit(lv->active, idx)) continue;
          double e = 0;
          if (memcmp((const char *)lv->min + idx * hoct_type_size(t->geom.type),
                     (const char *)lv->max + idx * hoct_type_size(t->geom.type),
                     hoct_type_size(t->geom.type)) != 0) {
            tree_box b;
            tree_node_box(t, l, i, j, k, &b);
            e = tree_node_e0(t->decoded, &b);
          }
          e += add;
          if (tree_bit(lv->terminal, idx)) {
            if (!exact && e > cut) e = cut;
          } else if (e < above)
            e = above;
          tree_err_set(t, lv->err[0], idx, e);
        }
  }
}

/* The once-over after the corners are decoded: min/max and the error lists of the decoded
 * volume. */
static hoct_status finish_decoded(hoct_tree *t, hoct_error *err) {
  hoct_status st = tree_alloc_ranges(t, err);
  if (st) return st;
  tree_minmax(t, t->decoded);
  if (!tree_errs_stored(t)) tree_exact_active_errors(t);
  return tree_finish_errors(t, err);
}

/* Every message names the file ("out of memory for the octree" of tree.c does not). */
static hoct_status name_file(hoct_status st, const char *path, hoct_error *err) {
  if (st && err && path && strncmp(err->msg, path, strlen(path)) != 0) {
    char tmp[HOCT_ERROR_MSG_MAX];
    memcpy(tmp, err->msg, sizeof tmp);
    hoct_fail(err, st, "%s: %.400s", path, tmp);
  }
  return st;
}

hoct_status hoct_tree_open(const char *path, hoct_tree **out, hoct_error *err) {
  *out = NULL;
  file_container c;
  hoct_status st = file_container_read(path, (uint64_t)1 << 40, &c, err);
  if (st) return st;
  if (c.version != TREE_FILE_VERSION) {
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                   "%s: made by an older hoct, format version %u (this one reads version %d); "
                   "build it again from the volume",
                   path, (unsigned)c.version, TREE_FILE_VERSION);
    file_container_free(&c);
    return st;
  }
  hoct_tree *t = util_calloc(1, sizeof *t);
  if (!t) {
    file_container_free(&c);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  const file_section *sm = need(&c, TAG_META, "volume", path, err);
  const file_section *ss = sm ? need(&c, TAG_STRU, "structure", path, err) : NULL;
  const file_section *se = ss ? need(&c, TAG_ERRS, "error", path, err) : NULL;
  const file_section *sc = se ? need(&c, TAG_CORN, "corner", path, err) : NULL;
  st = sc ? parse_meta(t, sm, path, err) : HOCT_ERR_CORRUPT;
  unsigned char *bits = NULL;
  uint64_t nbits = 0;
  if (!st) st = check_sections(t, ss, se, sc, path, &bits, &nbits, err);
  if (!st) st = tree_alloc_bits(t, err); /* node ranges and errors once decoded */
  if (!st) st = parse_cut(t, bits, nbits, se, path, err);
  free(bits);
  if (!st) {
    /* keep the sections: the loaded tree saves to the same bytes, and the corner chunks
     * decode from its copy */
    file_wbuf_bytes(&t->sec_meta, sm->data, sm->size);
    file_wbuf_bytes(&t->sec_struct, ss->data, ss->size);
    file_wbuf_bytes(&t->sec_errors, se->data, se->size);
    file_wbuf_bytes(&t->sec_corners, sc->data, sc->size);
    if (t->sec_meta.failed || t->sec_struct.failed || t->sec_errors.failed ||
        t->sec_corners.failed)
      st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  if (!st) st = tree_codec_open(t, t->sec_corners.data, t->sec_corners.len, path, err);
  if (!st) {
    /* the surfaces and any other sections are counted apart from the header and table */
    t->section_bytes[0] = (int64_t)c.len;
    t->section_bytes[5] = t->section_bytes[6] = 0;
    for (int i = 0; i < c.count; i++) {
      uint32_t tag = c.sec[i].tag;
      t->section_bytes[0] -= (int64_t)c.sec[i].size;
      if (tag == FILE_TAG_SURF) t->section_bytes[5] += (int64_t)c.sec[i].size;
      else if (tag != TAG_META && tag != TAG_STRU && tag != TAG_ERRS && tag != TAG_CORN)
        t->section_bytes[6] += (int64_t)c.sec[i].size;
    }
    t->section_bytes[1] = (int64_t)sm->size;
    t->section_bytes[2] = (int64_t)ss->size;
    t->section_bytes[3] = (int64_t)se->size;
    t->section_bytes[4] = (int64_t)sc->size;
    t->file_bytes = (int64_t)c.len;
  }
  file_container_free(&c);
  if (name_file(st, path, err)) {
    hoct_tree_free(t);
    return st;
  }
  *out = t;
  return HOCT_OK;
}

void hoct_tree_set_threads(hoct_tree *t, int threads) { t->threads = threads; }

int hoct_tree_decoded(const hoct_tree *t) { return t->decoded != NULL; }

hoct_status hoct_tree_decode_all(hoct_tree *t, hoct_error *err) {
  if (t->decoded) return HOCT_OK;
  if (!t->ck) return hoct_fail(err, HOCT_ERR_ARG, "the tree has no corner chunks to decode");
  hoct_status st = tree_codec_decode_all(t, err);
  if (!st) st = finish_decoded(t, err);
  if (!st) {
    tree_chunks_free(t->ck);
    t->ck = NULL;
    return HOCT_OK;
  }
  /* a tree whose decode failed holds no volume, as before it, and no half-done chunks */
  hoct_volume_free(t->decoded);
  t->decoded = NULL;
  tree_codec_reset(t);
  return name_file(st, tree_codec_path(t), err);
}

hoct_status hoct_tree_load(const char *path, hoct_tree **out, hoct_error *err) {
  hoct_status st = hoct_tree_open(path, out, err);
  if (st) return st;
  st = hoct_tree_decode_all(*out, err); /* its messages name the file */
  if (st) {
    hoct_tree_free(*out);
    *out = NULL;
  }
  return st;
}

hoct_status hoct_tree_decode_box(hoct_tree *t, const int64_t lo[3], const int64_t hi[3],
                                 hoct_volume **out, hoct_error *err) {
  *out = NULL;
  for (int a = 0; a < 3; a++)
    if (lo[a] < 0 || hi[a] >= t->geom.dims[a] || hi[a] - lo[a] < 1)
      return hoct_fail(err, HOCT_ERR_ARG,
                       "box %lld..%lld along axis %d: must lie in 0..%lld and hold at least 2 "
                       "samples",
                       (long long)lo[a], (long long)hi[a], a, (long long)t->geom.dims[a] - 1);
  const hoct_volume *src = t->decoded;
  if (!src) {
    hoct_status st = tree_codec_box(t, lo, hi, err);
    if (st) return name_file(st, tree_codec_path(t), err);
    src = tree_codec_partial(t);
  }
  const int64_t dims[3] = {hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
  hoct_volume *v;
  hoct_status st = hoct_volume_create(dims, t->geom.type, &v, err);
  if (st) return st;
  hoct_volume_copy_geometry(v, &t->geom);
  for (int r = 0; r < 3; r++)
    for (int a = 0; a < 3; a++)
      v->origin[r] += t->geom.direction[r][a] * t->geom.spacing[a] * (double)lo[a];
  const size_t ts = hoct_type_size(t->geom.type);
  const int64_t nx = t->geom.dims[0], ny = t->geom.dims[1];
  for (int64_t z = 0; z < dims[2]; z++)
    for (int64_t y = 0; y < dims[1]; y++)
      memcpy((char *)v->data + (size_t)(dims[0] * (y + dims[1] * z)) * ts,
             (const char *)src->data + (size_t)(lo[0] + nx * (lo[1] + y + ny * (lo[2] + z))) * ts,
             (size_t)dims[0] * ts);
  *out = v;
  return HOCT_OK;
}

const hoct_volume *hoct_tree_volume(const hoct_tree *t) { return t->decoded; }

const char *hoct_tree_section_name(int i) {
  static const char *const names[] = {"header+table", "meta",     "structure", "errors",
                                       "corners",      "surfaces", "other"};
  return i >= 0 && i < (int)(sizeof names / sizeof names[0]) ? names[i] : NULL;
}
