/* fuzz_focus.c: the focus JSON reader (hoct_focus_read_json) and the command line's box and
 * range parsers on the same bytes. What is accepted must keep the header's promises: a box
 * with x0 <= x1 ..., a range with lo <= hi and no NaN; a broken promise abort()s. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "hoct/focus.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > (1u << 17)) return 0;
  const char *p = fuzz_path("in.json");
  if (!p || fuzz_write(p, data, size)) return 0;
  hoct_focus f;
  memset(&f, 0, sizeof f);
  hoct_focus_extra x = {-1, -1};
  hoct_error err;
  if (hoct_focus_read_json(p, &f, &x, &err) == HOCT_OK) {
    if (f.has_box)
      for (int a = 0; a < 3; a++)
        if (!(f.box[a] <= f.box[a + 3])) abort();
    if (f.has_range && !(f.lo <= f.hi)) abort();
  }
  /* the same bytes as a --box and a --range argument */
  char s[256];
  size_t n = size < sizeof s - 1 ? size : sizeof s - 1;
  memcpy(s, data, n);
  s[n] = 0;
  hoct_focus g;
  memset(&g, 0, sizeof g);
  if (hoct_focus_parse_box(s, &g, &err) == HOCT_OK)
    for (int a = 0; a < 3; a++)
      if (!(g.box[a] <= g.box[a + 3])) abort();
  if (hoct_focus_parse_range(s, &g, &err) == HOCT_OK && !(g.lo <= g.hi)) abort();
  return 0;
}
