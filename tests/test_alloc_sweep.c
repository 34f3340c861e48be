/* test_alloc_sweep: every allocation of a small pipeline made to fail in turn.
 *
 * Each stage (phantom; build; decode; save + load; open + boxes; full surface build + merge + polygons;
 * adaptive surface; surface encode + decode; surface stored into a .hoct and found again;
 * multiresolution surface; NRRD write + read; MetaImage, VTK, NIfTI and raw read; mesh of a surface + check + PLY; mesh of
 * polygons, relocated, OBJ + STL; cut select + bricks + JSON; the bricks of a larger cut, on
 * worker threads; focus JSON + cut + bricks written) runs once to count its allocations N
 * (util_alloc_count), then once for every k in 1..N with the k-th allocation failing
 * (util_alloc_fail_at). Each run must either fail cleanly, with HOCT_ERR_NOMEM, a message
 * saying "out of memory" and no temporary file left, or succeed with the very output of the
 * run without failures (a cache that could not be made costs only time); and, on one thread,
 * the heap must hold what it held before the run (see heap_in_use). The stages with a thread
 * count are swept again on 4 threads over every 5th k, for crash-freedom and clean errors
 * (there the number and order of the allocations vary).
 *
 * HOCT_SWEEP_STAGE=name runs one stage, HOCT_SWEEP_K=k only its k-th failure (for a debugger:
 * a breakpoint on `failing` in src/util/alloc.c); HOCT_SWEEP_VERBOSE=1 names every absorbed
 * failure. */
#include <dirent.h>
#include <stdint.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hoct.h"
#include "testutil.h"
#include "tree/tree_internal.h"
#include "util/alloc.h"

#if defined(__SANITIZE_ADDRESS__)
#define SWEEP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SWEEP_ASAN 1
#endif
#endif

/* What must be back to its value after each run (on one thread). Under ASan: the bytes the
 * sanitizer's allocator holds (LeakSanitizer checks at exit too). Else: the blocks in use, as
 * counted by this program's own malloc family, which forwards to glibc's (glibc supports its
 * replacement, and its own calls and the other libraries' come here too). glibc's mallinfo2
 * is not exact enough: a chunk may keep up to 16 bytes of slack depending on the heap's
 * layout, and its thread cache counts as used. */
#ifdef SWEEP_ASAN
/* the sanitizer runtime's (sanitizer/allocator_interface.h, which not every compiler ships) */
size_t __sanitizer_get_current_allocated_bytes(void);
static size_t heap_in_use(void) { return __sanitizer_get_current_allocated_bytes(); }
#define HEAP_UNIT "bytes"
#else
#include <errno.h>
#include <stdatomic.h>
void *__libc_malloc(size_t n);
void *__libc_calloc(size_t n, size_t size);
void *__libc_realloc(void *p, size_t n);
void __libc_free(void *p);
void *__libc_memalign(size_t align, size_t n);
void *__libc_valloc(size_t n);
void *__libc_pvalloc(size_t n);
static _Atomic long live_blocks;
static void *counted(void *p) {
  if (p) atomic_fetch_add_explicit(&live_blocks, 1, memory_order_relaxed);
  return p;
}
void *malloc(size_t n) { return counted(__libc_malloc(n)); }
void *calloc(size_t n, size_t size) { return counted(__libc_calloc(n, size)); }
void free(void *p) {
  if (!p) return;
  atomic_fetch_sub_explicit(&live_blocks, 1, memory_order_relaxed);
  __libc_free(p);
}
void *realloc(void *p, size_t n) {
  if (!p) return malloc(n);
  if (n == 0) { /* glibc frees it */
    free(p);
    return NULL;
  }
  return __libc_realloc(p, n); /* one block either way (p is kept on failure) */
}
void *reallocarray(void *p, size_t n, size_t size) {
  if (size && n > SIZE_MAX / size) {
    errno = ENOMEM;
    return NULL;
  }
  return realloc(p, n * size);
}
void *memalign(size_t align, size_t n) { return counted(__libc_memalign(align, n)); }
void *aligned_alloc(size_t align, size_t n) { return memalign(align, n); }
void *valloc(size_t n) { return counted(__libc_valloc(n)); }
void *pvalloc(size_t n) { return counted(__libc_pvalloc(n)); }
int posix_memalign(void **out, size_t align, size_t n) {
  if (align < sizeof(void *) || (align & (align - 1))) return EINVAL;
  void *p = memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
static size_t heap_in_use(void) { return (size_t)atomic_load(&live_blocks); }
#define HEAP_UNIT "blocks"
#endif

/* ---- digests, made without allocating ------------------------------------------------- */

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
  const unsigned char *b = p;
  for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * 0x100000001b3ull;
  return h;
}
#define FNV0 0xcbf29ce484222325ull

static uint64_t volume_digest(uint64_t h, const hoct_volume *v) {
  if (!v) return fnv(h, "null", 4);
  h = fnv(h, v->dims, sizeof v->dims);
  h = fnv(h, &v->type, sizeof v->type);
  return fnv(h, v->data, (size_t)hoct_volume_count(v) * hoct_type_size(v->type));
}

static uint64_t tree_digest(const hoct_tree *t) {
  uint64_t h = FNV0;
  int64_t dims[3];
  int depth;
  double u;
  hoct_tree_shape(t, dims, &depth, &u);
  h = fnv(h, dims, sizeof dims);
  h = fnv(h, &depth, sizeof depth);
  h = fnv(h, &u, sizeof u);
  for (int l = 0; l <= depth; l++) {
    int64_t n[3];
    hoct_tree_level_dims(t, l, n);
    for (int64_t k = 0; k < n[2]; k++)
      for (int64_t j = 0; j < n[1]; j++)
        for (int64_t i = 0; i < n[0]; i++) {
          int term = hoct_tree_node_terminal(t, l, i, j, k);
          h = fnv(h, &term, sizeof term);
          if (l == depth) continue;
          double x[2] = {hoct_tree_node_min(t, l, i, j, k), hoct_tree_node_max(t, l, i, j, k)};
          h = fnv(h, x, sizeof x);
          for (int p = 0; p <= depth - l; p++) {
            double e = hoct_tree_node_error(t, l, i, j, k, p);
            h = fnv(h, &e, sizeof e);
          }
        }
  }
  return volume_digest(h, hoct_tree_volume(t));
}

/* the fields, not the padding */
static uint64_t plane_digest(uint64_t h, const hoct_plane *p) {
  h = fnv(h, &p->d, sizeof p->d);
  h = fnv(h, &p->dir, sizeof p->dir);
  return fnv(h, &p->sign, sizeof p->sign);
}

static uint64_t polys_digest(uint64_t h, const hoct_xpolygon *p, size_t n) {
  h = fnv(h, &n, sizeof n);
  for (size_t i = 0; i < n; i++) {
    h = plane_digest(h, &p[i].plane);
    h = fnv(h, &p[i].n, sizeof p[i].n);
    h = fnv(h, p[i].v, (size_t)p[i].n * sizeof p[i].v[0]);
  }
  return h;
}

static uint64_t hsurface_digest(const hoct_hsurface *s) {
  uint64_t h = FNV0;
  int depth = hoct_hsurface_depth(s);
  for (int l = 0; l <= depth; l++) {
    size_t n = hoct_hsurface_count(s, l);
    h = fnv(h, &n, sizeof n);
    for (size_t i = 0; i < n; i++) {
      int64_t c[3];
      hoct_surface_node node;
      hoct_hsurface_node(s, l, i, c, &node);
      h = fnv(h, c, sizeof c);
      h = fnv(h, &node.config, sizeof node.config);
      h = fnv(h, &node.unions, sizeof node.unions);
      for (int q = 0; q < hoct_config_planes(node.config); q++) h = plane_digest(h, &node.planes[q]);
    }
  }
  hoct_surface_stats st;
  hoct_hsurface_get_stats(s, &st);
  st.seconds_extract = st.seconds_merge = 0; /* all but the clock */
  h = fnv(h, &st, sizeof st);
  size_t ne;
  const hoct_xpolygon *e = hoct_hsurface_explicit(s, &ne);
  return polys_digest(h, e, ne);
}

static uint64_t mesh_digest(const hoct_mesh *m) {
  uint64_t h = FNV0;
  h = fnv(h, &m->nverts, sizeof m->nverts);
  h = fnv(h, m->verts, m->nverts * sizeof *m->verts);
  if (m->normals) h = fnv(h, m->normals, m->nverts * sizeof *m->normals);
  h = fnv(h, &m->ntris, sizeof m->ntris);
  h = fnv(h, m->tris, m->ntris * sizeof *m->tris);
  h = fnv(h, m->tri_poly, m->ntris * sizeof *m->tri_poly);
  h = fnv(h, &m->npolys, sizeof m->npolys);
  h = fnv(h, m->poly_off, (m->npolys + 1) * sizeof *m->poly_off);
  return fnv(h, m->poly_verts, m->poly_off[m->npolys] * sizeof *m->poly_verts);
}

static uint64_t file_digest(uint64_t h, const char *path) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return fnv(h, "missing", 7);
  unsigned char b[4096];
  size_t n;
  while ((n = fread(b, 1, sizeof b, fp)) > 0) h = fnv(h, b, n);
  fclose(fp);
  return h;
}

/* ---- the stages ------------------------------------------------------------------------ */

typedef struct fixture {
  const hoct_volume *vol;   /* the phantom */
  const hoct_tree *tree;    /* built from it */
  const hoct_hsurface *surf; /* its full, merged surface at iso */
  const hoct_cut *cut;
  const unsigned char *enc; /* surf encoded */
  size_t enc_len;
  const hoct_xpolygon *polys; /* surf's polygons */
  size_t npolys;
  const unsigned char *hoct; /* tree saved */
  size_t hoct_len;
  double iso;
  const char *dir;          /* a temporary folder, emptied after each run */
  const char *inputs;       /* a folder with the phantom as MetaImage, VTK, NIfTI and raw */
} fixture;

static const int64_t DIMS[3] = {13, 12, 11};

static hoct_status st_phantom(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)f, (void)threads;
  hoct_volume *v;
  hoct_status st = hoct_phantom_torus(DIMS, HOCT_INT16, 3.5, 2, &v, err);
  if (st) return st;
  *d = volume_digest(FNV0, v);
  hoct_volume_free(v);
  return HOCT_OK;
}

static hoct_status st_build(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 3;
  hoct_tree *t;
  hoct_status st = hoct_tree_build(f->vol, &o, &t, err);
  if (st) return st;
  uint64_t h = tree_digest(t);
  /* the sections it will save */
  const file_wbuf *sec[4] = {&t->sec_meta, &t->sec_struct, &t->sec_errors, &t->sec_corners};
  for (int i = 0; i < 4; i++) h = fnv(h, sec[i]->data, sec[i]->len);
  *d = h;
  hoct_tree_free(t);
  return HOCT_OK;
}

static hoct_status st_decode(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  hoct_volume *v;
  hoct_status st = hoct_tree_decode(f->tree, &v, err);
  if (st) return st;
  *d = volume_digest(FNV0, v);
  hoct_volume_free(v);
  return HOCT_OK;
}

static hoct_status st_save_load(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  char path[4096];
  snprintf(path, sizeof path, "%s/t.hoct", f->dir);
  hoct_status st = hoct_tree_save(f->tree, path, err);
  if (st) return st;
  hoct_tree *t;
  if ((st = hoct_tree_load(path, &t, err))) return st;
  *d = fnv(tree_digest(t), "", 0);
  hoct_tree_free(t);
  return HOCT_OK;
}

/* the lazy path: open, two boxes (the second partly decoded by the first), then the rest */
static hoct_status st_open_box(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  char path[4096];
  snprintf(path, sizeof path, "%s/o.hoct", f->dir);
  hoct_status st = hoct_tree_save(f->tree, path, err);
  if (st) return st;
  hoct_tree *t;
  if ((st = hoct_tree_open(path, &t, err))) return st;
  hoct_tree_set_threads(t, threads);
  int64_t dims[3];
  hoct_tree_shape(t, dims, NULL, NULL);
  const int64_t lo1[3] = {0, 0, 0}, hi1[3] = {dims[0] / 2, dims[1] / 2, dims[2] / 2};
  const int64_t lo2[3] = {dims[0] / 3, 1, dims[2] / 4}, hi2[3] = {dims[0] - 1, dims[1] - 2, dims[2] - 1};
  uint64_t h = FNV0;
  for (int k = 0; k < 2 && !st; k++) {
    hoct_volume *v = NULL;
    st = hoct_tree_decode_box(t, k ? lo2 : lo1, k ? hi2 : hi1, &v, err);
    if (!st) h = volume_digest(h, v);
    hoct_volume_free(v);
  }
  if (!st) st = hoct_tree_decode_all(t, err);
  if (!st) *d = fnv(tree_digest(t), &h, sizeof h);
  hoct_tree_free(t);
  return st;
}

static hoct_status st_surface(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  hoct_surface_opts o;
  hoct_surface_opts_init(&o);
  o.merge = 0;
  o.threads = threads;
  hoct_hsurface *s;
  hoct_status st = hoct_hsurface_build(f->tree, f->iso, &o, &s, err);
  if (st) return st;
  hoct_xpolygon *p = NULL;
  size_t n = 0;
  if (!(st = hoct_hsurface_merge(s, &o, err)) && !(st = hoct_hsurface_polygons(s, &o, &p, &n, err)))
    *d = polys_digest(hsurface_digest(s), p, n);
  free(p);
  hoct_hsurface_free(s);
  return st;
}

static hoct_status st_adaptive(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  hoct_surface_opts o;
  hoct_surface_opts_init(&o);
  o.mode = HOCT_SURFACE_ADAPTIVE;
  o.threads = threads;
  hoct_hsurface *s;
  hoct_status st = hoct_hsurface_build(f->tree, f->iso, &o, &s, err);
  if (st) return st;
  hoct_xpolygon *p = NULL;
  size_t n = 0;
  if (!(st = hoct_hsurface_polygons(s, &o, &p, &n, err))) *d = polys_digest(hsurface_digest(s), p, n);
  free(p);
  hoct_hsurface_free(s);
  return st;
}

static hoct_status st_surface_file(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  unsigned char *buf = NULL;
  size_t len = 0;
  hoct_status st = hoct_hsurface_encode(f->surf, &buf, &len, err);
  if (st) return st;
  uint64_t h = fnv(FNV0, buf, len);
  free(buf);
  hoct_hsurface *s;
  if ((st = hoct_hsurface_decode(f->enc, f->enc_len, "the encoding", &s, err))) return st;
  *d = fnv(h, &(uint64_t){hsurface_digest(s)}, 8);
  hoct_hsurface_free(s);
  return HOCT_OK;
}

static hoct_status st_mesh(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.caps = 1;
  o.normals = 1;
  o.vol = hoct_tree_volume(f->tree);
  o.iso = f->iso;
  o.threads = threads;
  hoct_mesh *m;
  hoct_status st = hoct_mesh_build_hsurface(f->surf, &o, &m, err);
  if (st) return st;
  hoct_mesh_stats ms;
  char path[4096];
  snprintf(path, sizeof path, "%s/m.ply", f->dir);
  if (!(st = hoct_mesh_check(m, &ms, err)) && !(st = hoct_mesh_write(m, path, NULL, err)))
    *d = file_digest(mesh_digest(m), path);
  hoct_mesh_free(m);
  return st;
}

static hoct_status st_cut(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  o.brick = 9; /* under 32 bricks: built on the calling thread alone */
  o.min_cells = 4; /* 2 splits the focused cut into over 32 */
  o.u_context = 40;
  hoct_focus_parse_box("2,2,2,8,8,8", &o.focus, err);
  hoct_cut *c;
  hoct_status st = hoct_cut_select(f->tree, &o, &c, err);
  if (st) return st;
  hoct_bricks *b = NULL;
  char path[4096];
  snprintf(path, sizeof path, "%s/cut.json", f->dir);
  if (c->count >= 32) /* the test's own check */
    st = hoct_fail(err, HOCT_ERR_ARG, "the cut has %lld bricks, want under 32", (long long)c->count);
  if (!st && !(st = hoct_cut_build_bricks(f->tree, c, &b, err)) &&
      !(st = hoct_cut_write_json(c, b, path, err))) {
    uint64_t h = fnv(FNV0, &c->count, sizeof c->count);
    h = fnv(h, c->nodes, (size_t)c->count * sizeof *c->nodes);
    for (int64_t i = 0; i < b->count; i++) h = volume_digest(h, b->brick[i]);
    h = fnv(h, b->seam, (size_t)b->count * sizeof *b->seam);
    *d = file_digest(h, path);
  }
  hoct_bricks_free(b);
  hoct_cut_free(c);
  return st;
}

static hoct_status st_bricks(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  hoct_bricks *b = NULL;
  hoct_status st = hoct_cut_build_bricks(f->tree, f->cut, &b, err);
  if (st) return st;
  uint64_t h = FNV0;
  for (int64_t i = 0; i < b->count; i++) h = volume_digest(h, b->brick[i]);
  *d = fnv(h, b->seam, (size_t)b->count * sizeof *b->seam);
  hoct_bricks_free(b);
  return HOCT_OK;
}

static hoct_status st_nrrd(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  char a[4096], b[4096];
  snprintf(a, sizeof a, "%s/v.nhdr", f->dir);
  snprintf(b, sizeof b, "%s/v.nrrd", f->dir);
  hoct_status st;
  if ((st = hoct_volume_write_nrrd(f->vol, a, 0, err)) ||
      (st = hoct_volume_write_nrrd(f->vol, b, 1, err)))
    return st;
  uint64_t h = FNV0;
  for (int i = 0; i < 2; i++) {
    hoct_volume *v;
    if ((st = hoct_volume_read(i ? b : a, NULL, &v, err))) return st;
    h = volume_digest(h, v);
    hoct_volume_free(v);
  }
  *d = h;
  return HOCT_OK;
}

static hoct_status st_multires(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  hoct_msurface_opts o;
  hoct_msurface_opts_init(&o);
  o.threads = threads;
  o.u_surface = 2;
  o.focus.has_box = 1;
  const double box[6] = {2, 2, 2, 8, 7, 6};
  memcpy(o.focus.box, box, sizeof box);
  hoct_hsurface *s;
  char note[256];
  hoct_status st = hoct_hsurface_build_focus(f->tree, f->iso, &o, &s, note, err);
  if (st) return st;
  hoct_surface_opts po;
  hoct_surface_opts_init(&po);
  po.threads = threads;
  hoct_xpolygon *p = NULL;
  size_t n = 0;
  if (!(st = hoct_hsurface_polygons(s, &po, &p, &n, err))) *d = polys_digest(hsurface_digest(s), p, n);
  free(p);
  hoct_hsurface_free(s);
  return st;
}

/* the surface stored into a copy of the tree's .hoct, and found there again */
static hoct_status st_surface_store(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  char path[4096];
  snprintf(path, sizeof path, "%s/s.hoct", f->dir);
  FILE *fp = fopen(path, "wb");
  if (!fp || fwrite(f->hoct, 1, f->hoct_len, fp) != f->hoct_len || fclose(fp))
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot write the copy", path);
  hoct_status st = hoct_hsurface_save(f->surf, path, err);
  if (st) return st;
  hoct_hsurface *s;
  if ((st = hoct_hsurface_load(path, f->tree, f->iso, HOCT_SURFACE_FULL, &s, err))) return st;
  if (!s) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: the stored surface is not there", path);
  *d = file_digest(hsurface_digest(s), path);
  hoct_hsurface_free(s);
  return HOCT_OK;
}

/* the public mesh build from polygons, relocated, written as OBJ (polygons) and STL */
static hoct_status st_mesh_polys(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.vol = hoct_tree_volume(f->tree);
  o.iso = f->iso;
  o.relocate = 1;
  o.threads = threads;
  hoct_mesh *m;
  hoct_status st = hoct_mesh_build(f->polys, f->npolys, NULL, 0, &o, &m, err);
  if (st) return st;
  char obj[4096], stl[4096];
  snprintf(obj, sizeof obj, "%s/m.obj", f->dir);
  snprintf(stl, sizeof stl, "%s/m.stl", f->dir);
  hoct_mesh_write_opts wo = {HOCT_MESH_OBJ, 1, 0};
  if (!(st = hoct_mesh_write(m, obj, &wo, err))) {
    wo.format = HOCT_MESH_STL;
    wo.polygons = 0;
    if (!(st = hoct_mesh_write(m, stl, &wo, err)))
      *d = file_digest(file_digest(mesh_digest(m), obj), stl);
  }
  hoct_mesh_free(m);
  return st;
}

/* the bricks of the cut written as files, and the focus read from JSON */
static hoct_status st_bricks_write(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  char path[4096];
  snprintf(path, sizeof path, "%s/focus.json", f->dir);
  FILE *fp = fopen(path, "w");
  if (!fp || fputs("{\"box\": [1, 2, 3, 9, 8, 7], \"floor\": 0.25, \"u_focus\": 3}\n", fp) < 0 ||
      fclose(fp))
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot write", path);
  char bdir[4096];
  snprintf(bdir, sizeof bdir, "%s/bricks", f->dir);
  hoct_focus fo = {0};
  hoct_focus_extra x;
  hoct_status st = hoct_focus_read_json(path, &fo, &x, err);
  if (st) return st;
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  o.focus = fo;
  o.u_focus = x.u_focus;
  o.brick = 11; /* a few bricks: each file is written with an fsync */
  o.min_cells = 8;
  hoct_cut *c;
  if ((st = hoct_cut_select(f->tree, &o, &c, err))) return st;
  hoct_bricks *b = NULL;
  if (c->count >= 32)
    st = hoct_fail(err, HOCT_ERR_ARG, "the cut has %lld bricks, want under 32", (long long)c->count);
  if (!st && !(st = hoct_cut_build_bricks(f->tree, c, &b, err)) &&
      !(st = hoct_bricks_write(b, bdir, err))) {
    uint64_t h = fnv(FNV0, &c->count, sizeof c->count);
    h = fnv(h, c->nodes, (size_t)c->count * sizeof *c->nodes);
    for (int64_t i = 0; i < c->count; i++) {
      char bp[4200];
      snprintf(bp, sizeof bp, "%s/brick_%06lld.nrrd", bdir, (long long)i);
      h = file_digest(h, bp);
    }
    *d = h;
  }
  hoct_bricks_free(b);
  hoct_cut_free(c);
  return st;
}

/* ---- the other readers' inputs, written here ---------------------------------------------- */

static int put_file(const char *path, const void *head, size_t hn, const void *data, size_t dn) {
  FILE *fp = fopen(path, "wb");
  if (!fp) return 0;
  int ok = fwrite(head, 1, hn, fp) == hn && fwrite(data, 1, dn, fp) == dn;
  return fclose(fp) == 0 && ok;
}

/* vol (int16) as MetaImage, VTK legacy binary, NIfTI-1 (plain and gzip) and raw, in dir */
static int write_inputs(const hoct_volume *vol, const char *dir) {
  const int64_t *d = vol->dims;
  size_t n = (size_t)hoct_volume_count(vol), bytes = 2 * n;
  const unsigned char *le = vol->data;
  unsigned char *be = malloc(bytes);
  unsigned char nii[352] = {0};
  char head[1024], path[4200];
  if (!be) return 0;
  for (size_t i = 0; i < n; i++) be[2 * i] = le[2 * i + 1], be[2 * i + 1] = le[2 * i];
  int ok = 1;
  int hn = snprintf(head, sizeof head, "ObjectType = Image\nNDims = 3\nDimSize = %lld %lld %lld\n"
                    "ElementType = MET_SHORT\nElementSpacing = 1 1 1\nElementByteOrderMSB = False\n"
                    "ElementDataFile = LOCAL\n", (long long)d[0], (long long)d[1], (long long)d[2]);
  snprintf(path, sizeof path, "%s/in.mha", dir);
  ok &= put_file(path, head, (size_t)hn, le, bytes);
  hn = snprintf(head, sizeof head, "# vtk DataFile Version 3.0\nhoct\nBINARY\n"
                "DATASET STRUCTURED_POINTS\nDIMENSIONS %lld %lld %lld\nORIGIN 0 0 0\n"
                "SPACING 1 1 1\nPOINT_DATA %zu\nSCALARS v short 1\nLOOKUP_TABLE default\n",
                (long long)d[0], (long long)d[1], (long long)d[2], n);
  snprintf(path, sizeof path, "%s/in.vtk", dir);
  ok &= put_file(path, head, (size_t)hn, be, bytes);
  /* NIfTI-1: the 348-byte header (little-endian host assumed, as the sweep's machines are),
   * 4 bytes of no extension, the samples at 352 */
  int32_t i32 = 348;
  memcpy(nii, &i32, 4);
  int16_t dim[8] = {3, (int16_t)d[0], (int16_t)d[1], (int16_t)d[2], 1, 1, 1, 1};
  memcpy(nii + 40, dim, sizeof dim);
  int16_t dt = 4, bitpix = 16; /* DT_INT16 */
  memcpy(nii + 70, &dt, 2);
  memcpy(nii + 72, &bitpix, 2);
  float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1}, vox = 352;
  memcpy(nii + 76, pixdim, sizeof pixdim);
  memcpy(nii + 108, &vox, 4);
  memcpy(nii + 344, "n+1", 4);
  snprintf(path, sizeof path, "%s/in.nii", dir);
  ok &= put_file(path, nii, sizeof nii, le, bytes);
  snprintf(path, sizeof path, "%s/in.raw", dir);
  ok &= put_file(path, "", 0, le, bytes);
  free(be);
  return ok;
}

/* the readers of MetaImage, VTK, NIfTI and raw files */
static hoct_status st_readers(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  static const char *const names[] = {"in.mha", "in.vtk", "in.nii", "in.raw"};
  hoct_raw_desc raw = {{f->vol->dims[0], f->vol->dims[1], f->vol->dims[2]}, HOCT_INT16, {0},
                       0, 0};
  uint64_t h = FNV0;
  for (int i = 0; i < 4; i++) {
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", f->inputs, names[i]);
    hoct_read_opts o = {.raw = i == 3 ? &raw : NULL};
    hoct_volume *v;
    hoct_status st = hoct_volume_read(path, &o, &v, err);
    if (st) return st;
    h = volume_digest(h, v);
    hoct_volume_free(v);
  }
  *d = h;
  return HOCT_OK;
}

/* the slab reader (hoct/slab.h) on the same files, in two slabs, the second first */
static hoct_status st_slabs(const fixture *f, int threads, uint64_t *d, hoct_error *err) {
  (void)threads;
  static const char *const names[] = {"in.mha", "in.nii", "in.raw"};
  hoct_raw_desc raw = {{f->vol->dims[0], f->vol->dims[1], f->vol->dims[2]}, HOCT_INT16, {0},
                       0, 0};
  uint64_t h = FNV0;
  for (int i = 0; i < 3; i++) {
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", f->inputs, names[i]);
    hoct_read_opts o = {.raw = i == 2 ? &raw : NULL};
    hoct_slab_reader *r;
    hoct_status st = hoct_slab_reader_open(path, &o, &r, err);
    if (st) return st;
    hoct_volume v = *hoct_slab_reader_info(r);
    size_t sb = hoct_slab_reader_slice_bytes(r);
    int64_t nz = v.dims[2], half = nz / 2;
    v.data = malloc(sb * (size_t)nz);
    if (!v.data) {
      hoct_slab_reader_close(r);
      return hoct_fail(err, HOCT_ERR_NOMEM, "test: out of memory");
    }
    st = hoct_slab_reader_read(r, half, nz, (char *)v.data + sb * (size_t)half,
                               sb * (size_t)(nz - half), err);
    if (!st) st = hoct_slab_reader_read(r, 0, half, v.data, sb * (size_t)half, err);
    hoct_slab_reader_close(r);
    if (!st) h = volume_digest(h, &v);
    free(v.data);
    if (st) return st;
  }
  *d = h;
  return HOCT_OK;
}

typedef struct stage {
  const char *name;
  hoct_status (*fn)(const fixture *, int, uint64_t *, hoct_error *);
  int threaded; /* swept again on threads */
  int workers;  /* runs on worker threads whatever the options say (the bricks: one per
                   processor), so that the number and order of allocations vary from run to run */
  int cold;     /* each run starts without the surface merge memo (which it then makes): the
                   memo's own allocations and the merge without it are swept too. Else the
                   memo is made by a run before the count and kept (its answers are pure, and
                   it then allocates nothing), which keeps the runs that merge fast */
} stage;

static const stage STAGES[] = {
    {"phantom", st_phantom, 0, 0, 0},
    {"build", st_build, 0, 0, 0},
    {"decode", st_decode, 0, 0, 0},
    {"save+load", st_save_load, 0, 0, 0},
    {"open+box", st_open_box, 1, 0, 0},
    {"surface", st_surface, 1, 0, 1},
    {"adaptive", st_adaptive, 1, 0, 0},
    {"surface-file", st_surface_file, 0, 0, 0},
    {"surface-store", st_surface_store, 0, 0, 0},
    {"multires", st_multires, 1, 0, 0},
    {"nrrd", st_nrrd, 0, 0, 0},
    {"readers", st_readers, 0, 0, 0},
    {"slabs", st_slabs, 0, 0, 0},
    {"mesh", st_mesh, 1, 0, 0},
    {"mesh-polys", st_mesh_polys, 1, 0, 0},
    {"cut", st_cut, 0, 0, 0},
    {"bricks", st_bricks, 0, 1, 0},
    {"bricks-write", st_bricks_write, 0, 0, 0},
};

/* ---- the sweep ------------------------------------------------------------------------- */

static int verbose;

/* Empties the temporary folder; returns the number of files there other than the stages'
 * outputs (temporaries that a failed write left). */
static int clean_dir(const char *dir) {
  static const char *const outputs[] = {"t.hoct", "o.hoct", "s.hoct", "m.ply", "m.obj", "m.stl",
                                        "cut.json", "focus.json", "v.nhdr", "v.raw", "v.nrrd",
                                        "bricks"};
  DIR *dp = opendir(dir);
  int n = 0;
  struct dirent *e;
  char path[4096];
  while (dp && (e = readdir(dp))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    if (unlink(path) != 0) { /* a folder (the bricks) */
      clean_dir(path);
      rmdir(path);
    }
    int known = 0;
    for (size_t i = 0; i < sizeof outputs / sizeof *outputs; i++)
      known |= !strcmp(e->d_name, outputs[i]);
    n += !known;
  }
  if (dp) closedir(dp);
  return n;
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Sweeps one stage on `threads` threads: k = 1, 1 + step, ... up to N. */
static void sweep(const stage *s, const fixture *f, int threads, int64_t step) {
  double t0 = now();
  hoct_error err = {0};
  uint64_t ref = 0;
  hoct_status st;
  hoct_hsurface_forget_merges();
  if (!s->cold) { /* the memo made, to be kept */
    st = s->fn(f, threads, &ref, &err);
    clean_dir(f->dir);
  }
  util_alloc_fail_at(-1);
  st = s->fn(f, threads, &ref, &err);
  int64_t n = util_alloc_count();
  util_alloc_fail_at(0);
  if (s->cold) hoct_hsurface_forget_merges();
  clean_dir(f->dir);
  CHECKF(st == HOCT_OK, "%s: the run without failures failed: %s", s->name, err.msg);
  if (st) return;
  CHECKF(n > 0, "%s: no allocation counted", s->name);
  int64_t failed = 0, absorbed = 0, unfired = 0;
  int64_t only = getenv("HOCT_SWEEP_K") ? atoll(getenv("HOCT_SWEEP_K")) : 0;
  for (int64_t k = only ? only : 1; k <= (only ? only : n); k += step) {
    size_t before = heap_in_use();
    memset(&err, 0, sizeof err);
    uint64_t d = 0;
    util_alloc_fail_at(k);
    st = s->fn(f, threads, &d, &err);
    int fired = util_alloc_failed();
    util_alloc_fail_at(0);
    if (s->cold) hoct_hsurface_forget_merges();
    int left = clean_dir(f->dir);
    size_t after = heap_in_use();
    if (!fired) {
      unfired++;
      CHECKF(threads > 1 || s->workers, "%s: allocation %lld of %lld was not made", s->name,
             (long long)k, (long long)n);
    }
    if (st == HOCT_OK) {
      CHECKF(d == ref, "%s, %d threads: allocation %lld of %lld failed, yet the stage succeeded "
             "with a different output", s->name, threads, (long long)k, (long long)n);
      if (fired) absorbed++;
      if (fired && verbose)
        fprintf(stderr, "%s %d: allocation %lld of %lld absorbed\n", s->name, threads, (long long)k,
                (long long)n);
    } else {
      failed++;
      CHECKF(st == HOCT_ERR_NOMEM && err.status == st && strstr(err.msg, "out of memory"),
             "%s, %d threads: allocation %lld of %lld: status %s, message \"%s\"", s->name,
             threads, (long long)k, (long long)n, hoct_status_name(st), err.msg);
      CHECKF(left == 0, "%s: allocation %lld of %lld: %d temporary files left after the "
             "failure", s->name, (long long)k, (long long)n, left);
    }
    if (threads <= 1)
      CHECKF(after == before, "%s: allocation %lld of %lld: %lld %s leaked (%s)", s->name,
             (long long)k, (long long)n, (long long)(after - before), HEAP_UNIT, err.msg);
  }
  printf("%-13s %d thread%s: N = %5lld, every %lld: %lld failed cleanly, %lld absorbed, "
         "%lld not reached, %.2f s\n", s->name, threads, threads > 1 ? "s" : " ", (long long)n,
         (long long)step, (long long)failed, (long long)absorbed, (long long)unfired,
         now() - t0);
}

int main(void) {
  setvbuf(stdout, NULL, _IOLBF, 0);
  verbose = getenv("HOCT_SWEEP_VERBOSE") && atoi(getenv("HOCT_SWEEP_VERBOSE"));
  const char *only = getenv("HOCT_SWEEP_STAGE");
  hoct_error err = {0};
  hoct_volume *vol;
  REQUIRE_OK(hoct_phantom_torus(DIMS, HOCT_INT16, 3.5, 2, &vol, &err), err);
  hoct_build_opts bo;
  hoct_build_opts_init(&bo);
  bo.u = 3;
  hoct_tree *tree;
  REQUIRE_OK(hoct_tree_build(vol, &bo, &tree, &err), err);
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  hoct_hsurface *surf;
  REQUIRE_OK(hoct_hsurface_build(tree, 1000, &so, &surf, &err), err);
  unsigned char *enc;
  size_t enc_len;
  REQUIRE_OK(hoct_hsurface_encode(surf, &enc, &enc_len, &err), err);
  /* a cut of many bricks, so that the bricks are built on worker threads */
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.brick = 5;
  co.min_cells = 2;
  hoct_cut *cut;
  REQUIRE_OK(hoct_cut_select(tree, &co, &cut, &err), err);
  CHECKF(cut->count >= 32, "the cut has %lld nodes, want 32 or more", (long long)cut->count);
  printf("fixture: %lld x %lld x %lld samples, a cut of %lld bricks\n", (long long)DIMS[0],
         (long long)DIMS[1], (long long)DIMS[2], (long long)cut->count);
  const char *hpath = hoct_test_path("fixture.hoct");
  REQUIRE_OK(hoct_tree_save(tree, hpath, &err), err);
  FILE *fp = fopen(hpath, "rb");
  static unsigned char hbytes[1 << 20];
  size_t hlen = fp ? fread(hbytes, 1, sizeof hbytes, fp) : 0;
  if (fp) fclose(fp);
  remove(hpath);
  CHECK(hlen > 0 && hlen < sizeof hbytes);
  char dir[4096];
  snprintf(dir, sizeof dir, "%s/run", hoct_test_tmpdir());
  CHECK(mkdir(dir, 0700) == 0);
  hoct_xpolygon *polys;
  size_t npolys;
  REQUIRE_OK(hoct_hsurface_polygons(surf, NULL, &polys, &npolys, &err), err);
  CHECK(write_inputs(vol, hoct_test_tmpdir()));
  fixture f = {vol, tree, surf, cut, enc, enc_len, polys, npolys, hbytes, hlen, 1000, dir,
               hoct_test_tmpdir()};

  for (size_t i = 0; i < sizeof STAGES / sizeof *STAGES; i++) {
    const stage *s = &STAGES[i];
    if (only && strcmp(only, s->name)) continue;
    sweep(s, &f, 1, 1);
    if (s->threaded) sweep(s, &f, 4, 5);
  }
  hoct_hsurface_forget_merges();
  clean_dir(dir);
  rmdir(dir);
  free(polys);
  free(enc);
  hoct_cut_free(cut);
  hoct_hsurface_free(surf);
  hoct_tree_free(tree);
  hoct_volume_free(vol);
  return hoct_test_done("test_alloc_sweep");
}
