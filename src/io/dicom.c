/* DICOM in: one series of single-frame slices, from a folder (or from one of its files).
 *
 * GDCM (io/dicom.cc) reads each file's header and decodes its pixels; the rest is here: which
 * files belong, their order, the geometry and its checks, rescaling and the sample type.
 *
 *  - Files: the folder's regular files, in name order (only for messages: the order of the
 *    volume comes from the positions). Skipped: hidden files, DICOMDIR, files without the
 *    DICOM Part 10 preamble ("DICM" at byte 128) and, outside the series read, DICOM files
 *    without an image. A file with the preamble whose structure does not hold (see
 *    check_structure) or that GDCM cannot read is an error, never skipped.
 *  - Series: SeriesInstanceUID. A folder of several series is refused, naming them, unless
 *    opts->dicom_series picks one (a .dcm path picks its own).
 *  - Order: by ImagePositionPatient projected on the slice normal n = row x column direction
 *    of ImageOrientationPatient (not by file name or InstanceNumber).
 *  - Geometry (LPS, DICOM's patient frame): axis 0 (columns) = row direction x PixelSpacing[1],
 *    axis 1 (rows) = column direction x PixelSpacing[0], axis 2 = n x the mean distance
 *    between consecutive positions; origin = the first slice's position.
 *  - Refused: slices whose positions leave the line along n (gantry tilt), two slices at one
 *    position, a gap that differs from the median gap by more than IO_DCM_GAP_TOL (named a
 *    missing slice when it is a whole multiple of it), mixed sizes, types, orientations or
 *    pixel spacings, multi-frame and colour files.
 *  - Values: stored value x RescaleSlope + RescaleIntercept (each slice its own). When every
 *    slope and intercept is an integer the result keeps an integer type: the stored one if it
 *    holds the range, else int16, uint16 or int32 (CT stored as uint16 with intercept -1024
 *    becomes int16 Hounsfield units); otherwise float32, rounded once from the double.
 *  - MONOCHROME1 (the smallest value displayed white) becomes MONOCHROME2 where the values
 *    are grey levels, no slice having a rescale: see monochrome1(). */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "io/io.h"
#include "util/alloc.h"

/* Largest relative difference between one gap and the median gap. */
#define IO_DCM_GAP_TOL 0.02
/* Largest distance of a slice position from the line through the first along the normal,
 * as a fraction of the smaller pixel spacing. */
#define IO_DCM_TILT_TOL 0.05

int io_dcm_preamble(const char *path) {
  struct stat sb; /* never open a FIFO or a device: that could block */
  if (stat(path, &sb) != 0 || !S_ISREG(sb.st_mode)) return 0;
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  unsigned char b[132];
  size_t got = fread(b, 1, sizeof b, fp);
  fclose(fp);
  return got == sizeof b && memcmp(b + 128, "DICM", 4) == 0;
}

#ifndef HOCT_HAVE_DICOM

hoct_status io_read_dicom(const char *path, int is_dir, const hoct_read_opts *opts,
                          hoct_volume **out, hoct_error *err) {
  (void)is_dir; (void)opts; (void)out;
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: a DICOM series, but hoct was built without "
                   "DICOM (apt install libgdcm-dev, then configure and build again)", path);
}

#else

typedef struct slice {
  char *name;      /* in the folder */
  char *path;      /* folder/name */
  io_dcm_info h;
  double d;        /* position along the normal */
  int image;       /* has Rows or pixel data */
} slice;

typedef struct list {
  slice *s;
  int n, cap;
  int skipped;     /* files that are not DICOM images */
} list;

static void list_free(list *l) {
  for (int i = 0; i < l->n; i++) {
    util_free(l->s[i].name);
    util_free(l->s[i].path);
  }
  util_free(l->s);
}

static int by_name(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

static int by_d(const void *a, const void *b) {
  double x = ((const slice *)a)->d, y = ((const slice *)b)->d;
  return x < y ? -1 : x > y;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}


/* ---- the structure check ------------------------------------------------------------
 * Debian's GDCM is built with its assertions on: a file cut inside its header, or a length
 * that runs past the end, aborts the process inside gdcm::Reader. So before GDCM sees a file,
 * its element structure is walked here: every element header complete, every defined length
 * inside its file, item or sequence, sequences and items of undefined length closed by their
 * delimiters, encapsulated pixel data a list of fragments closed by a sequence delimiter,
 * elements in ascending tag order, VRs two capital letters. Values are not read, except the
 * transfer syntax UID, which says how the data set is encoded. (Inside a sequence of defined
 * length in an implicit VR data set the VR is unknown, so its content is only bounded.) */

#define WALK_MAX_DEPTH 16

typedef struct walker {
  FILE *fp;
  int64_t size;
  int big, implicit;
  const char *who, *name;
  char syntax[68];
  hoct_error *err;
} walker;

static hoct_status walk_fail(walker *w, int64_t at, const char *what) {
  return hoct_fail(w->err, HOCT_ERR_FORMAT, "%s: %s: %s at byte %lld (the file ends at byte "
                   "%lld)", w->who, w->name, what, (long long)at, (long long)w->size);
}

static int walk_read(walker *w, int64_t at, unsigned char *b, size_t n) {
  return fseeko(w->fp, (off_t)at, SEEK_SET) == 0 && fread(b, 1, n, w->fp) == n;
}

static uint32_t walk_u16(const walker *w, const unsigned char *p) {
  return w->big ? (uint32_t)p[0] << 8 | p[1] : (uint32_t)p[1] << 8 | p[0];
}

static uint32_t walk_u32(const walker *w, const unsigned char *p) {
  return w->big ? walk_u16(w, p) << 16 | walk_u16(w, p + 2)
                : walk_u16(w, p + 2) << 16 | walk_u16(w, p);
}

static int long_vr(const unsigned char *v) {
  static const char *const vrs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC",
                                    "UN", "UR", "UT", "UV"};
  for (size_t i = 0; i < sizeof vrs / sizeof vrs[0]; i++)
    if (v[0] == vrs[i][0] && v[1] == vrs[i][1]) return 1;
  return 0;
}

/* The standard's value representations: GDCM aborts on any other (an assertion, not an
 * exception), so they are refused before it sees the file. */
static int known_vr(const unsigned char *v) {
  static const char vrs[] = "AEASATCSDADSDTFDFLISLOLTOBODOFOLOVOWPNSHSLSQSSSTSVTMUCUIULUNURUSUTUV";
  for (size_t i = 0; i + 1 < sizeof vrs; i += 2)
    if (v[0] == vrs[i] && v[1] == vrs[i + 1]) return 1;
  return 0;
}

/* The VR of each element that GDCM's ImageReader reads through gdcm::Attribute, which
 * aborts where the file gives the element another VR. */
static int vr_mismatch(uint32_t tag, const unsigned char *v) {
  static const struct { uint32_t tag; char vr[3]; } want[] = {
      {0x00180050u, "DS"}, {0x00180088u, "DS"}, {0x00200032u, "DS"}, {0x00200037u, "DS"},
      {0x00280002u, "US"}, {0x00280004u, "CS"}, {0x00280006u, "US"}, {0x00280008u, "IS"},
      {0x00280010u, "US"}, {0x00280011u, "US"}, {0x00280030u, "DS"}, {0x00280100u, "US"},
      {0x00280101u, "US"}, {0x00280102u, "US"}, {0x00280103u, "US"}, {0x00281052u, "DS"},
      {0x00281053u, "DS"}, {0x00181164u, "DS"}, {0x00280034u, "IS"}, {0x00281050u, "DS"},
      {0x00281051u, "DS"}};
  for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
    if (want[i].tag == tag) return v[0] != want[i].vr[0] || v[1] != want[i].vr[1];
  return 0;
}

static hoct_status walk_items(walker *w, int64_t at, int64_t end, int depth, int fragments,
                              int64_t *out);

/* The elements in [at, end); end < 0: until an item delimiter (an item of undefined length).
 * meta: only group 0002 (stops before the first other group). */
static hoct_status walk_elements(walker *w, int64_t at, int64_t end, int depth, int meta,
                                 int64_t *out) {
  int64_t limit = end >= 0 ? end : w->size;
  uint32_t last = 0;
  int first = 1;
  if (depth > WALK_MAX_DEPTH) return walk_fail(w, at, "sequences nested too deep");
  for (;;) {
    if (at == limit) {
      if (end < 0) return walk_fail(w, at, "truncated: an item of undefined length is not closed");
      *out = at;
      return HOCT_OK;
    }
    unsigned char b[12];
    if (limit - at < 8 || !walk_read(w, at, b, 8))
      return walk_fail(w, at, "truncated: an element header runs past the end");
    uint32_t group = walk_u16(w, b), elem = walk_u16(w, b + 2);
    if (meta && group != 0x0002) {
      *out = at;
      return HOCT_OK;
    }
    if (group == 0xfffe) {
      if (elem == 0xe00d && end < 0) { /* the end of this item */
        *out = at + 8;
        return HOCT_OK;
      }
      return walk_fail(w, at, "a stray item or delimiter");
    }
    uint32_t tag = group << 16 | elem;
    if (!first && tag <= last) return walk_fail(w, at, "elements out of order");
    first = 0;
    last = tag;
    uint32_t len;
    int hdr = 8, sq = 0, implicit = w->implicit && !meta;
    if (implicit) {
      len = walk_u32(w, b + 4);
    } else {
      if (!known_vr(b + 4)) return walk_fail(w, at, "not a VR");
      if (vr_mismatch(tag, b + 4))
        return walk_fail(w, at, "an image element with the wrong VR");
      if (long_vr(b + 4)) {
        if (limit - at < 12 || !walk_read(w, at, b, 12))
          return walk_fail(w, at, "truncated: an element header runs past the end");
        len = walk_u32(w, b + 8);
        hdr = 12;
        sq = b[4] == 'S' && b[5] == 'Q';
      } else {
        len = walk_u16(w, b + 6);
      }
    }
    at += hdr;
    if (len == 0xffffffffu) {
      int un = !implicit && b[4] == 'U' && b[5] == 'N';
      if (meta || (!implicit && !sq && !un && tag != 0x7fe00010u))
        return walk_fail(w, at - hdr, "an undefined length where none may be");
      hoct_status st;
      int was = w->implicit;
      if (un) w->implicit = 1; /* UN of undefined length: a sequence in implicit VR */
      st = walk_items(w, at, -1, depth + 1, tag == 0x7fe00010u, &at);
      w->implicit = was;
      if (st) return st;
      continue;
    }
    if ((int64_t)len > limit - at)
      return walk_fail(w, at - hdr, "truncated: an element's value runs past the end");
    if (sq) {
      int64_t after;
      hoct_status st = walk_items(w, at, at + len, depth + 1, 0, &after);
      if (st) return st;
    }
    if (meta && tag == 0x00020010u) { /* TransferSyntaxUID */
      size_t n = len < sizeof w->syntax - 1 ? len : sizeof w->syntax - 1;
      if (!walk_read(w, at, (unsigned char *)w->syntax, n))
        return walk_fail(w, at, "truncated");
      w->syntax[n] = '\0';
      while (n > 0 && (w->syntax[n - 1] == ' ' || w->syntax[n - 1] == '\0')) w->syntax[--n] = 0;
    }
    at += len;
  }
}

/* The items of a sequence in [at, end) (end < 0: until the sequence delimiter); fragments:
 * encapsulated pixel data, whose items are bytes, not elements. */
static hoct_status walk_items(walker *w, int64_t at, int64_t end, int depth, int fragments,
                              int64_t *out) {
  int64_t limit = end >= 0 ? end : w->size;
  if (depth > WALK_MAX_DEPTH) return walk_fail(w, at, "sequences nested too deep");
  for (;;) {
    if (end >= 0 && at == end) {
      *out = at;
      return HOCT_OK;
    }
    unsigned char b[8];
    if (limit - at < 8 || !walk_read(w, at, b, 8))
      return walk_fail(w, at, end < 0 ? "truncated: a sequence or pixel data is not closed"
                                      : "truncated: an item header runs past the end");
    uint32_t group = walk_u16(w, b), elem = walk_u16(w, b + 2), len = walk_u32(w, b + 4);
    if (group == 0xfffe && elem == 0xe0dd && end < 0) {
      *out = at + 8;
      return HOCT_OK;
    }
    if (group != 0xfffe || elem != 0xe000) return walk_fail(w, at, "not an item");
    at += 8;
    if (len == 0xffffffffu) {
      if (fragments) return walk_fail(w, at - 8, "a pixel data fragment of undefined length");
      hoct_status st = walk_elements(w, at, -1, depth + 1, 0, &at);
      if (st) return st;
      continue;
    }
    if ((int64_t)len > limit - at)
      return walk_fail(w, at - 8, "truncated: an item runs past the end");
    if (!fragments && !w->implicit) {
      int64_t after;
      hoct_status st = walk_elements(w, at, at + len, depth + 1, 0, &after);
      if (st) return st;
    }
    at += len;
  }
}

/* Walks the file at path (which has the DICM preamble) from byte 132. */
static hoct_status check_structure(const char *path, const char *who, const char *name,
                                   hoct_error *err) {
  walker w;
  memset(&w, 0, sizeof w);
  w.who = who;
  w.name = name;
  w.err = err;
  struct stat sb;
  if (stat(path, &sb) != 0) return hoct_fail(err, HOCT_ERR_IO, "%s: %s: cannot open: %s", who,
                                             name, strerror(errno));
  w.size = (int64_t)sb.st_size;
  if (!(w.fp = fopen(path, "rb")))
    return hoct_fail(err, HOCT_ERR_IO, "%s: %s: cannot open: %s", who, name, strerror(errno));
  int64_t at;
  hoct_status st = walk_elements(&w, 132, w.size, 0, 1, &at);
  if (!st && !w.syntax[0])
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: no TransferSyntaxUID in the file meta "
                   "information", who, name);
  if (!st && strcmp(w.syntax, "1.2.840.10008.1.2.1.99") == 0)
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: a deflated data set (transfer syntax "
                   "%s) is not read", who, name, w.syntax);
  if (!st) {
    if (at == w.size)
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: truncated: no data set after the file meta "
                     "information (the file ends at byte %lld)", who, name, (long long)at);
  }
  if (!st) {
    w.implicit = strcmp(w.syntax, "1.2.840.10008.1.2") == 0;
    w.big = strcmp(w.syntax, "1.2.840.10008.1.2.2") == 0;
    st = walk_elements(&w, at, w.size, 0, 0, &at);
  }
  fclose(w.fp);
  return st;
}

static int is_dicomdir_name(const char *name) {
  const char *w = "DICOMDIR";
  for (; *name && *w; name++, w++)
    if ((*name & ~32) != *w) return 0;
  return !*name && !*w;
}

/* Reads the header of every DICOM image file in dir. */
static hoct_status scan_folder(const char *who, const char *dir, list *l, hoct_error *err) {
  DIR *d = opendir(dir);
  if (!d) return hoct_fail(err, HOCT_ERR_IO, "%s: cannot open the folder: %s", who,
                           strerror(errno));
  char **names = NULL;
  int n = 0, cap = 0;
  hoct_status st = HOCT_OK;
  struct dirent *e;
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.') continue; /* ., .. and hidden files */
    if (n == cap) {
      int nc = cap ? 2 * cap : 64;
      char **nn = util_realloc(names, (size_t)nc * sizeof *nn);
      if (!nn) { st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", who); break; }
      names = nn;
      cap = nc;
    }
    if (!(names[n] = util_strdup(e->d_name))) {
      st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", who);
      break;
    }
    n++;
  }
  closedir(d);
  if (!st && n > 1) qsort(names, (size_t)n, sizeof *names, by_name);
  for (int i = 0; i < n && !st; i++) {
    size_t dl = strlen(dir), nl = strlen(names[i]);
    char *p = util_malloc(dl + nl + 2);
    if (!p) { st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", who); break; }
    memcpy(p, dir, dl);
    p[dl] = '/';
    memcpy(p + dl + 1, names[i], nl + 1);
    struct stat sb;
    if (stat(p, &sb) != 0 || !S_ISREG(sb.st_mode) || is_dicomdir_name(names[i]) ||
        !io_dcm_preamble(p)) {
      util_free(p);
      l->skipped++;
      continue;
    }
    if (l->n == l->cap) {
      int nc = l->cap ? 2 * l->cap : 64;
      slice *ns = util_realloc(l->s, (size_t)nc * sizeof *ns);
      if (!ns) {
        util_free(p);
        st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", who);
        break;
      }
      l->s = ns;
      l->cap = nc;
    }
    slice *s = &l->s[l->n];
    memset(s, 0, sizeof *s);
    s->path = p;
    if ((st = check_structure(p, who, names[i], err)) ||
        (st = io_dcm_header(p, who, names[i], &s->h, err))) {
      util_free(p);
      break;
    }
    if (strcmp(s->h.sop_class, "1.2.840.10008.1.3.10") == 0) { /* DICOMDIR, renamed */
      util_free(p);
      l->skipped++;
      continue;
    }
    /* reports, presentation states: no image; kept, for a file of the chosen series must
     * be an image (one cut short before its Rows is not silently left out) */
    s->image = s->h.rows >= 0 || s->h.has_pixels;
    s->name = names[i];
    names[i] = NULL;
    l->n++;
  }
  for (int i = 0; i < n; i++) util_free(names[i]);
  util_free(names);
  return st;
}

/* The refusal for several series, naming each (as many as fit). */
static hoct_status several_series(const char *who, const list *l, hoct_error *err) {
  char buf[400];
  size_t at = 0;
  int count = 0;
  for (int i = 0; i < l->n; i++) {
    int seen = !l->s[i].image, files = 0;
    for (int j = 0; j < i && !seen; j++)
      seen = l->s[j].image && strcmp(l->s[j].h.series, l->s[i].h.series) == 0;
    if (seen) continue;
    count++;
    for (int j = i; j < l->n; j++)
      files += l->s[j].image && strcmp(l->s[j].h.series, l->s[i].h.series) == 0;
    if (at < sizeof buf - 1) {
      int w = snprintf(buf + at, sizeof buf - at, "%s%s (%s%s%s, %d files)", count > 1 ? "; " : "",
                       l->s[i].h.series[0] ? l->s[i].h.series : "no UID", l->s[i].h.modality,
                       l->s[i].h.description[0] ? " " : "", l->s[i].h.description, files);
      at = w < 0 ? sizeof buf : at + (size_t)w;
    }
  }
  if (at >= sizeof buf) at = sizeof buf - 1;
  buf[at] = '\0';
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: the folder holds %d series; choose one "
                   "(hoct --series UID, hoct_read_opts.dicom_series): %s", who, count, buf);
}

static double dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The per-file checks: one image of one sample per pixel, the fields geometry needs. */
static hoct_status check_file(const char *who, const slice *s, hoct_error *err) {
  const io_dcm_info *h = &s->h;
  const char *f = s->name;
  if (h->frames != 1)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: a multi-frame file (NumberOfFrames "
                     "%g): not read yet, hoct reads series of one slice per file", who, f,
                     h->frames);
  if (h->samples != 1 && h->samples != -1)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: %d samples per pixel (colour): hoct "
                     "reads grey-scale images", who, f, h->samples);
  if (strcmp(h->photometric, "PALETTE COLOR") == 0)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: a palette colour image "
                     "(PhotometricInterpretation PALETTE COLOR): hoct reads grey-scale images",
                     who, f);
  if (h->rows < 1 || h->cols < 1)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: no Rows or Columns", who, f);
  if (!h->has_pixels)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: no pixel data (truncated?)", who, f);
  struct stat sb;
  if (h->pixel_end >= 0 && stat(s->path, &sb) == 0 && (int64_t)sb.st_size < h->pixel_end)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: truncated: the pixel data ends at byte "
                     "%lld, the file at byte %lld", who, f, (long long)h->pixel_end,
                     (long long)sb.st_size);
  if (h->bits_alloc != 8 && h->bits_alloc != 16 && h->bits_alloc != 32)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: BitsAllocated %d (hoct reads 8, 16 "
                     "and 32)", who, f, h->bits_alloc);
  if (h->pixel_rep != 0 && h->pixel_rep != 1)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: bad PixelRepresentation %d", who, f,
                     h->pixel_rep);
  if (h->bits_alloc == 32 && h->pixel_rep == 0)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: unsigned 32-bit samples (hoct has no "
                     "uint32)", who, f);
  if (h->bits_stored < 1 || h->bits_stored > h->bits_alloc || h->high_bit != h->bits_stored - 1)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: BitsStored %d, HighBit %d of "
                     "BitsAllocated %d (hoct reads HighBit = BitsStored - 1)", who, f,
                     h->bits_stored, h->high_bit, h->bits_alloc);
  if (h->pixel_len >= 0 &&
      h->pixel_len < (int64_t)h->rows * h->cols * (h->bits_alloc / 8))
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: the pixel data holds %lld bytes, %d x %d "
                     "samples of %d bits need %lld", who, f, (long long)h->pixel_len, h->cols,
                     h->rows, h->bits_alloc, (long long)h->rows * h->cols * (h->bits_alloc / 8));
  if (h->npos != 3)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: %s ImagePositionPatient (0020,0032)", who,
                     f, h->npos == 0 ? "no" : "a bad");
  if (h->norient != 6)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: %s ImageOrientationPatient (0020,0037)",
                     who, f, h->norient == 0 ? "no" : "a bad");
  if (h->nspacing != 2 || !(h->spacing[0] > 0) || !(h->spacing[1] > 0) ||
      !(h->spacing[0] <= IO_MAX_SPACING) || !(h->spacing[1] <= IO_MAX_SPACING))
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: %s PixelSpacing (0028,0030)", who, f,
                     h->nspacing == 0 ? "no" : "a bad");
  for (int a = 0; a < 3; a++)
    if (!isfinite(h->pos[a]) || fabs(h->pos[a]) > IO_MAX_SPACING)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: a bad ImagePositionPatient", who, f);
  const double *r = h->orient, *c = h->orient + 3;
  for (int a = 0; a < 6; a++)
    if (!isfinite(h->orient[a]))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: a bad ImageOrientationPatient", who, f);
  if (fabs(sqrt(dot(r, r)) - 1) > 1e-3 || fabs(sqrt(dot(c, c)) - 1) > 1e-3 ||
      fabs(dot(r, c)) > 1e-3)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: ImageOrientationPatient is not two "
                     "orthogonal unit vectors", who, f);
  if (h->nslope < 0 || h->ninter < 0 || (h->nslope && (h->slope == 0 || !isfinite(h->slope) ||
                                                      fabs(h->slope) > 1e30)) ||
      (h->ninter && (!isfinite(h->inter) || fabs(h->inter) > 1e30)))
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: a bad RescaleSlope or RescaleIntercept",
                     who, f);
  return HOCT_OK;
}

static int is_mono1(const io_dcm_info *h) { return strcmp(h->photometric, "MONOCHROME1") == 0; }

/* The checks between files: the same image size, sample type, photometric interpretation,
 * orientation and pixel spacing. */
static hoct_status check_same(const char *who, const slice *a, const slice *b,
                              hoct_error *err) {
  const io_dcm_info *x = &a->h, *y = &b->h;
  if (x->rows != y->rows || x->cols != y->cols)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: mixed image sizes: %s is %d x %d, %s "
                     "%d x %d (columns x rows)", who, a->name, x->cols, x->rows, b->name,
                     y->cols, y->rows);
  if (x->bits_alloc != y->bits_alloc || x->bits_stored != y->bits_stored ||
      x->pixel_rep != y->pixel_rep)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: mixed sample types: %s stores %d of %d "
                     "bits %s, %s %d of %d bits %s", who, a->name, x->bits_stored,
                     x->bits_alloc, x->pixel_rep ? "signed" : "unsigned", b->name,
                     y->bits_stored, y->bits_alloc, y->pixel_rep ? "signed" : "unsigned");
  if (is_mono1(x) != is_mono1(y))
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: mixed photometric interpretations: %s is "
                     "%s, %s %s", who, a->name, x->photometric[0] ? x->photometric : "untagged",
                     b->name, y->photometric[0] ? y->photometric : "untagged");
  for (int i = 0; i < 6; i++)
    if (fabs(x->orient[i] - y->orient[i]) > 1e-4)
      return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: mixed orientations: "
                       "ImageOrientationPatient of %s and %s differ", who, a->name, b->name);
  for (int i = 0; i < 2; i++)
    if (fabs(x->spacing[i] - y->spacing[i]) > 1e-4 * x->spacing[i])
      return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: mixed pixel spacings: %s has %g\\%g, "
                       "%s %g\\%g", who, a->name, x->spacing[0], x->spacing[1], b->name,
                       y->spacing[0], y->spacing[1]);
  return HOCT_OK;
}

/* Sorts the slices along the normal n and checks that they are one straight, evenly spaced
 * stack; returns the spacing between slices. */
static hoct_status order_slices(const char *who, slice *s, int n, const double nrm[3],
                                double *dz, hoct_error *err) {
  for (int k = 0; k < n; k++) s[k].d = dot(nrm, s[k].h.pos);
  qsort(s, (size_t)n, sizeof *s, by_d);
  double ps = fmin(s[0].h.spacing[0], s[0].h.spacing[1]);
  double *gaps = util_malloc((size_t)(n - 1) * sizeof *gaps);
  if (!gaps) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", who);
  for (int k = 0; k + 1 < n; k++) gaps[k] = s[k + 1].d - s[k].d;
  hoct_status st = HOCT_OK;
  for (int k = 0; k + 1 < n && !st; k++)
    if (gaps[k] <= 1e-3 * ps)
      st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s and %s lie at the same position "
                     "(%.6g mm along the slice normal): several acquisitions, echoes or phases "
                     "in one series are not read", who, s[k].name, s[k + 1].name, s[k].d);
  /* tilt: the positions must stay on the line through the first along the normal */
  double worst = 0;
  int wk = 0;
  for (int k = 1; k < n && !st; k++) {
    double v[3], off[3];
    for (int a = 0; a < 3; a++) v[a] = s[k].h.pos[a] - s[0].h.pos[a];
    double along = dot(v, nrm);
    for (int a = 0; a < 3; a++) off[a] = v[a] - along * nrm[a];
    double o = sqrt(dot(off, off));
    if (o > worst) { worst = o; wk = k; }
  }
  if (!st && worst > IO_DCM_TILT_TOL * ps) {
    double along = s[wk].d - s[0].d;
    st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: gantry tilt or sheared stack: %s lies %.3g "
                   "mm off the slice normal through %s (about %.2f degrees; tolerance %g of a "
                   "pixel, %.3g mm); hoct does not resample tilted series", who, s[wk].name,
                   worst, s[0].name, atan2(worst, along) * (180 / 3.14159265358979323846),
                   IO_DCM_TILT_TOL, IO_DCM_TILT_TOL * ps);
  }
  if (!st) {
    double *sorted = util_malloc((size_t)(n - 1) * sizeof *sorted);
    if (!sorted) {
      st = hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", who);
    } else {
      memcpy(sorted, gaps, (size_t)(n - 1) * sizeof *sorted);
      qsort(sorted, (size_t)(n - 1), sizeof *sorted, cmp_double);
      double med = sorted[(n - 2) / 2];
      util_free(sorted);
      for (int k = 0; k + 1 < n && !st; k++) {
        if (fabs(gaps[k] - med) <= IO_DCM_GAP_TOL * med) continue;
        double ratio = gaps[k] / med, m = floor(ratio + 0.5);
        if (m >= 2 && fabs(ratio - m) <= IO_DCM_GAP_TOL * m)
          st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: missing slices: %s and %s are %.6g mm "
                         "apart, the other slices %.6g mm (about %.0f slice%s missing)", who,
                         s[k].name, s[k + 1].name, gaps[k], med, m - 1, m > 2 ? "s" : "");
        else
          st = hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: uneven slice spacing: %s and %s are "
                         "%.6g mm apart, the median gap is %.6g mm (tolerance %g%%)", who,
                         s[k].name, s[k + 1].name, gaps[k], med, IO_DCM_GAP_TOL * 100);
      }
    }
  }
  util_free(gaps);
  *dz = (s[n - 1].d - s[0].d) / (n - 1);
  return st;
}

static double get(const void *p, hoct_type t, int64_t i) {
  switch (t) {
  case HOCT_UINT8: return ((const uint8_t *)p)[i];
  case HOCT_INT8: return ((const int8_t *)p)[i];
  case HOCT_UINT16: return ((const uint16_t *)p)[i];
  case HOCT_INT16: return ((const int16_t *)p)[i];
  case HOCT_INT32: return ((const int32_t *)p)[i];
  case HOCT_FLOAT32: return ((const float *)p)[i];
  }
  return 0;
}

/* v fits t (the caller checked the range for integer types). */
static void put(void *p, hoct_type t, int64_t i, double v) {
  switch (t) {
  case HOCT_UINT8: ((uint8_t *)p)[i] = (uint8_t)v; break;
  case HOCT_INT8: ((int8_t *)p)[i] = (int8_t)v; break;
  case HOCT_UINT16: ((uint16_t *)p)[i] = (uint16_t)v; break;
  case HOCT_INT16: ((int16_t *)p)[i] = (int16_t)v; break;
  case HOCT_INT32: ((int32_t *)p)[i] = (int32_t)v; break;
  case HOCT_FLOAT32: ((float *)p)[i] = (float)v; break;
  }
}

static int fits(hoct_type t, double lo, double hi) {
  return lo >= hoct_type_min(t) && hi <= hoct_type_max(t);
}

static double slope_of(const io_dcm_info *h) { return h->nslope ? h->slope : 1; }
static double inter_of(const io_dcm_info *h) { return h->ninter ? h->inter : 0; }

/* A MONOCHROME1 series (the smallest value displayed white) as MONOCHROME2, so that higher
 * samples are brighter, as renderers and "inside is v >= iso" assume: each stored value v
 * becomes max + min - v over the range that BitsStored and PixelRepresentation allow
 * (unsigned b bits: 2^b - 1 - v; signed: -1 - v): the header's range, not the data's, so one
 * stored value gives one sample in every slice and series, inside the same type. Only where
 * the values are grey levels, no slice having a rescale: DICOM applies RescaleSlope and
 * RescaleIntercept to the stored values and the inversion only when displaying (after the
 * window), so rescaled values are quantities (Hounsfield units) and stay as they are. */
static void monochrome1(hoct_volume *v, const slice *s, int n) {
  if (!is_mono1(&s[0].h)) return;
  for (int k = 0; k < n; k++)
    if (slope_of(&s[k].h) != 1 || inter_of(&s[k].h) != 0) return;
  int b = s[0].h.bits_stored;
  double lo = s[0].h.pixel_rep ? -ldexp(1, b - 1) : 0, hi = lo + ldexp(1, b) - 1;
  int64_t count = hoct_volume_count(v);
  for (int64_t i = 0; i < count; i++) /* the clamp only guards the type (GDCM masks) */
    put(v->data, v->type, i, lo + hi - fmin(fmax(get(v->data, v->type, i), lo), hi));
}

/* Applies each slice's slope and intercept, choosing the type (see the top of the file). */
static hoct_status rescale(const char *who, hoct_volume **vp, const slice *s,
                           hoct_error *err) {
  hoct_volume *v = *vp;
  int64_t per = v->dims[0] * v->dims[1], nz = v->dims[2];
  int identity = 1, integral = 1;
  double lo = INFINITY, hi = -INFINITY;
  for (int64_t k = 0; k < nz; k++) {
    double m = slope_of(&s[k].h), b = inter_of(&s[k].h);
    identity &= m == 1 && b == 0;
    integral &= m == floor(m) && b == floor(b);
    double slo = INFINITY, shi = -INFINITY;
    for (int64_t i = k * per; i < (k + 1) * per; i++) {
      double x = get(v->data, v->type, i);
      if (x < slo) slo = x;
      if (x > shi) shi = x;
    }
    double a0 = slo * m + b, a1 = shi * m + b;
    lo = fmin(lo, fmin(a0, a1));
    hi = fmax(hi, fmax(a0, a1));
  }
  if (identity) return HOCT_OK;
  hoct_type t = HOCT_FLOAT32;
  if (integral) {
    static const hoct_type order[] = {HOCT_INT16, HOCT_UINT16, HOCT_INT32};
    if (fits(v->type, lo, hi)) {
      t = v->type;
    } else {
      for (size_t i = 0; i < sizeof order / sizeof order[0]; i++)
        if (fits(order[i], lo, hi)) { t = order[i]; break; }
    }
  }
  hoct_volume *w = v;
  if (t != v->type) {
    hoct_status st = hoct_volume_create(v->dims, t, &w, err);
    if (st)
      return st == HOCT_ERR_NOMEM ? hoct_fail(err, st, "%s: out of memory for rescaled data",
                                              who) : st;
  }
  for (int64_t k = 0; k < nz; k++) {
    double m = slope_of(&s[k].h), b = inter_of(&s[k].h);
    for (int64_t i = k * per; i < (k + 1) * per; i++)
      put(w->data, t, i, get(v->data, v->type, i) * m + b);
  }
  if (w != v) {
    hoct_volume_free(v);
    *vp = w;
  }
  return HOCT_OK;
}

hoct_status io_read_dicom(const char *path, int is_dir, const hoct_read_opts *opts,
                          hoct_volume **out, hoct_error *err) {
  list l = {0};
  hoct_volume *v = NULL;
  char *dir = NULL;
  hoct_status st = HOCT_OK;
  char want[68] = "";
  if (is_dir) {
    dir = util_strdup(path);
  } else {
    const char *slash = strrchr(path, '/');
    dir = slash ? util_malloc((size_t)(slash - path) + 2) : util_strdup(".");
    if (dir && slash) {
      size_t dl = slash == path ? 1 : (size_t)(slash - path);
      memcpy(dir, path, dl);
      dir[dl] = '\0';
    }
  }
  if (!dir) return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  if (opts->dicom_series) {
    snprintf(want, sizeof want, "%s", opts->dicom_series);
  } else if (!is_dir) {
    io_dcm_info h;
    const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    int64_t size;
    if ((st = io_file_size(path, path, &size, err))) goto done;
    if (!io_dcm_preamble(path)) {
      st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a DICOM file (no DICM preamble at byte "
                     "128)", path);
      goto done;
    }
    if ((st = check_structure(path, path, base, err)) ||
        (st = io_dcm_header(path, path, base, &h, err)))
      goto done;
    memcpy(want, h.series, sizeof want);
  }
  if ((st = scan_folder(path, dir, &l, err))) goto done;
  int images = 0, first = -1;
  for (int i = 0; i < l.n; i++)
    if (l.s[i].image && images++ == 0) first = i;
  if (images == 0) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, l.skipped + l.n ? "%s: no DICOM images in the folder "
                   "(%d other files skipped: DICOMDIR, hidden, without the DICM preamble, or "
                   "not an image)" : "%s: an empty folder: no DICOM files%.0d", path,
                   l.skipped + l.n);
    goto done;
  }
  /* the series: the chosen one, else the one of every image */
  if (!want[0] && !opts->dicom_series) {
    for (int i = 0; i < l.n; i++)
      if (l.s[i].image && strcmp(l.s[i].h.series, l.s[first].h.series) != 0) {
        st = several_series(path, &l, err);
        goto done;
      }
    memcpy(want, l.s[first].h.series, sizeof want);
  }
  /* keep the files of that series (all of which must be images) */
  {
    int kept = 0;
    for (int i = 0; i < l.n; i++) {
      if (strcmp(l.s[i].h.series, want) == 0) {
        slice t = l.s[kept];
        l.s[kept++] = l.s[i];
        l.s[i] = t;
      }
    }
    if (kept == 0) {
      st = hoct_fail(err, HOCT_ERR_ARG, "%s: no series %s in the folder", path, want);
      goto done;
    }
    for (int i = kept; i < l.n; i++) {
      util_free(l.s[i].name);
      util_free(l.s[i].path);
    }
    l.n = kept;
  }
  for (int i = 0; i < l.n; i++)
    if ((st = check_file(path, &l.s[i], err))) goto done;
  for (int i = 1; i < l.n; i++)
    if ((st = check_same(path, &l.s[0], &l.s[i], err))) goto done;
  if (l.n < 2) {
    st = hoct_fail(err, HOCT_ERR_FORMAT, "%s: the series has one slice (%s); hoct needs at "
                   "least 2", path, l.s[0].name);
    goto done;
  }
  const io_dcm_info *h0 = &l.s[0].h;
  double r[3], c[3], nrm[3];
  for (int a = 0; a < 3; a++) {
    r[a] = h0->orient[a];
    c[a] = h0->orient[3 + a];
  }
  nrm[0] = r[1] * c[2] - r[2] * c[1];
  nrm[1] = r[2] * c[0] - r[0] * c[2];
  nrm[2] = r[0] * c[1] - r[1] * c[0];
  double nn = sqrt(dot(nrm, nrm));
  for (int a = 0; a < 3; a++) nrm[a] /= nn;
  double dz = 0;
  if ((st = order_slices(path, l.s, l.n, nrm, &dz, err))) goto done;

  hoct_type stored = h0->bits_alloc == 8 ? (h0->pixel_rep ? HOCT_INT8 : HOCT_UINT8)
                     : h0->bits_alloc == 16 ? (h0->pixel_rep ? HOCT_INT16 : HOCT_UINT16)
                                            : HOCT_INT32;
  int64_t dims[3] = {h0->cols, h0->rows, l.n}, bytes;
  if ((st = io_check_dims(path, dims, stored, &bytes, err))) goto done;
  if ((st = hoct_volume_create(dims, stored, &v, err))) goto done;
  size_t per = (size_t)(dims[0] * dims[1]) * hoct_type_size(stored);
  for (int k = 0; k < l.n; k++)
    if ((st = io_dcm_pixels(l.s[k].path, path, l.s[k].name, (char *)v->data + per * (size_t)k,
                            per, err)))
      goto done;
  /* GDCM's GetBuffer keeps BitsStored bits (sign-extended when signed): the cthead test
   * writes junk above them */
  monochrome1(v, l.s, l.n);
  if ((st = rescale(path, &v, l.s, err))) goto done;

  io_geom g;
  io_geom_default(&g, NULL);
  for (int a = 0; a < 3; a++) {
    g.axes[0][a] = r[a] * h0->spacing[1];
    g.axes[1][a] = c[a] * h0->spacing[0];
    g.axes[2][a] = nrm[a] * dz;
    g.origin[a] = l.s[0].h.pos[a];
  }
  g.space = HOCT_SPACE_LPS;
  if ((st = io_finish(v, path, &g, opts, err))) goto done;
  *out = v;
  v = NULL;
done:
  hoct_volume_free(v);
  list_free(&l);
  util_free(dir);
  return st;
}

#endif
