/* The corner coder of one integer sample type (codec.c), included by codec.c once per type.
 * Placeholders (#defined by the includer; #undef'd at the end): T, the sample type; ACC, which
 * holds sums of 8 corners (int32_t for up to 16 bits, else int64_t); NAME(f), f suffixed with
 * the type. */

#define MODE 0
#define ENAME NAME(enc_exact)
#include "tree/codec_enc_tmpl.h"
#define MODE 1
#define ENAME NAME(enc_quant)
#include "tree/codec_enc_tmpl.h"
#define MODE 2
#define ENAME NAME(enc_wide)
#include "tree/codec_enc_tmpl.h"

/* the fastest of the three that is exact for q */
static size_t NAME(enc_levels)(hoct_tree *t, const void *orig, const iquant *q,
                               uint8_t *bytes, file_wbuf *esc) {
  if (q->step == 1) return NAME(enc_exact)(t, orig, q, bytes, esc);
  if (q->fast && sizeof(T) <= 2) return NAME(enc_quant)(t, orig, q, bytes, esc);
  return NAME(enc_wide)(t, orig, q, bytes, esc);
}
#undef ACC
#undef T
