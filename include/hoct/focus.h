/* hoct/focus.h: where the user looks (paper section 5.2): a focus box and/or value range,
 * read from the command line or a small JSON file, and the importance Imp(n, f) of a node
 * derived from it. Both the cut of the volume (hoct/cut.h) and the multiresolution surface
 * weigh their errors by Imp.
 *
 *   focus f      a box (index or world coordinates), a value range [lo, hi], or both.
 *   Imp(n, f)    1 when node n meets the focus: its box intersects the focus box and its
 *                decoded [min, max] meets [lo, hi] (each test only when that part is given).
 *                Outside, the box part falls off with the Euclidean distance d (index units)
 *                between the node's box and the focus box: 1 / (1 + d / falloff); a range
 *                that is missed gives the floor. The two parts multiply; the result is at
 *                least the floor (default 1/64). Without a focus, Imp = 1 everywhere.
 *                Imp(parent) >= Imp(child) always.
 *
 * The library never prints; everything is returned. Nothing here is thread-global.
 */
#ifndef HOCT_FOCUS_H
#define HOCT_FOCUS_H

#include "hoct/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hoct_focus {
  int has_box;       /* 1 when box is set */
  int world;         /* 1: box is in world coordinates (the volume's space), 0: sample index */
  double box[6];     /* x0, y0, z0, x1, y1, z1, inclusive, x0 <= x1 etc. */
  int has_range;     /* 1 when lo, hi are set */
  double lo, hi;     /* value range, lo <= hi, in the volume's units */
  double falloff;    /* distance (index units) at which the box part of Imp halves; <= 0:
                        the focus box's largest side (at least 1) */
  double floor;      /* smallest importance, in (0, 1]; <= 0: 1/64 */
} hoct_focus;

/* Parses "x0,y0,z0,x1,y1,z1" into f->box and sets has_box (world is left as it is). */
HOCT_API hoct_status hoct_focus_parse_box(const char *s, hoct_focus *f, hoct_error *err);
/* Parses "lo,hi" into f->lo, f->hi and sets has_range. Refuses lo > hi and NaN. */
HOCT_API hoct_status hoct_focus_parse_range(const char *s, hoct_focus *f, hoct_error *err);

/* Values a focus file may also carry; negative when absent. */
typedef struct hoct_focus_extra {
  double u_focus, u_context;
} hoct_focus_extra;

/* Reads a focus file: one JSON object (at most 64 KiB) with any of the members
 *   "box": [x0, y0, z0, x1, y1, z1]     "world": true | false
 *   "range": [lo, hi]                    "falloff": number    "floor": number
 *   "u_focus": number                    "u_context": number
 * Unknown members, other value types, duplicate members and trailing data are refused with
 * the file name and the byte offset. Members present overwrite those of f; extra (may be
 * NULL) receives u_focus and u_context. */
HOCT_API hoct_status hoct_focus_read_json(const char *path, hoct_focus *f, hoct_focus_extra *extra,
                                          hoct_error *err);

#ifdef __cplusplus
}
#endif
#endif
