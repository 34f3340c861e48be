/* PNG out through libpng, encoded in memory and written atomically (util/util.h), so that no
 * partial file is ever left. */
#include <math.h>
#include <png.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>
#include "render/render_internal.h"
#include "util/alloc.h"
#include "util/util.h"

typedef struct membuf {
  unsigned char *p;
  size_t n, cap;
  int nomem;
} membuf;

static void write_fn(png_structp png, png_bytep data, png_size_t len) {
  membuf *m = png_get_io_ptr(png);
  if (m->nomem) return;
  if (m->n + len > m->cap) {
    size_t c = m->cap ? m->cap : 65536;
    while (c < m->n + len) c *= 2;
    unsigned char *q = util_realloc(m->p, c);
    if (!q) {
      m->nomem = 1;
      return;
    }
    m->p = q, m->cap = c;
  }
  memcpy(m->p + m->n, data, len);
  m->n += len;
}

static void flush_fn(png_structp png) { (void)png; }

static void error_fn(png_structp png, png_const_charp msg) {
  (void)msg;
  png_longjmp(png, 1);
}

static void warn_fn(png_structp png, png_const_charp msg) { (void)png, (void)msg; }

/* encodes into m; 0 on a libpng error */
static int encode(membuf *m, int width, int height, int channels, int bits, const void *pixels) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, error_fn, warn_fn);
  if (!png) return 0;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, NULL);
    return 0;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return 0;
  }
  static const int types[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                               PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
  png_set_write_fn(png, m, write_fn, flush_fn);
  png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, bits, types[channels],
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  size_t row = (size_t)width * (size_t)channels * (size_t)(bits / 8);
  for (int y = 0; y < height; y++)
    png_write_row(png, (png_const_bytep)pixels + row * (size_t)y);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return 1;
}

hoct_status render_png_write(const char *path, int width, int height, int channels, int bits,
                             const void *pixels, hoct_error *err) {
  if (width < 1 || height < 1 || channels < 1 || channels > 4 || (bits != 8 && bits != 16))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: bad PNG shape", path);
  membuf m = {0};
  if (!encode(&m, width, height, channels, bits, pixels) || m.nomem) {
    free(m.p);
    return hoct_fail(err, m.nomem ? HOCT_ERR_NOMEM : HOCT_ERR_ARG, "%s: PNG encoding failed",
                     path);
  }
  util_atomic a;
  hoct_status st = util_atomic_open(&a, path, err);
  if (!st) st = util_atomic_write(&a, m.p, m.n, err);
  if (!st) st = util_atomic_commit(&a, err);
  else util_atomic_abort(&a);
  free(m.p);
  return st;
}

hoct_status hoct_image_write_png(const hoct_image *im, const char *path, hoct_error *err) {
  if (!im || !im->rgba) return hoct_fail(err, HOCT_ERR_ARG, "%s: no image", path);
  size_t n = (size_t)im->width * (size_t)im->height * 4;
  unsigned char *px = util_malloc(n);
  if (!px) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  for (size_t i = 0; i < n; i++) {
    double v = im->rgba[i];
    v = v < 0 ? 0 : v > 1 ? 1 : v;
    px[i] = (unsigned char)lrint(v * 255);
  }
  hoct_status st = render_png_write(path, im->width, im->height, 4, 8, px, err);
  free(px);
  return st;
}

hoct_status hoct_image_write_depth_png(const hoct_image *im, const char *path, hoct_error *err) {
  if (!im || !im->depth) return hoct_fail(err, HOCT_ERR_ARG, "%s: no depth image", path);
  size_t n = (size_t)im->width * (size_t)im->height;
  unsigned char *px = util_malloc(n * 2); /* big-endian, as PNG stores 16-bit samples */
  if (!px) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < n; i++)
    if (isfinite(im->depth[i])) {
      if (im->depth[i] < lo) lo = im->depth[i];
      if (im->depth[i] > hi) hi = im->depth[i];
    }
  for (size_t i = 0; i < n; i++) {
    unsigned v = 65535;
    if (isfinite(im->depth[i]))
      v = hi > lo ? (unsigned)lrint(65534.0 * (im->depth[i] - lo) / (hi - lo)) : 0;
    px[2 * i] = (unsigned char)(v >> 8), px[2 * i + 1] = (unsigned char)(v & 255);
  }
  hoct_status st = render_png_write(path, im->width, im->height, 1, 16, px, err);
  free(px);
  return st;
}
