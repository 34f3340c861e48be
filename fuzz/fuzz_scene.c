/* fuzz_scene.c: the scene reader (hoct_scene_parse, through cJSON) and the transfer-function
 * reader (hoct_tf_read: ParaView colour maps and hoct's points) on the same bytes. What is
 * accepted must keep the header's promises: a scene that passes hoct_scene_check, a transfer
 * function whose points increase and whose colours and opacities evaluate inside [0, 1]; a
 * broken promise abort()s. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "hoct/render.h"

static void check_tf(const hoct_tf *tf) {
  hoct_error err;
  if (hoct_tf_check(tf, &err) != HOCT_OK) abort();
  for (int i = 0; i <= 16; i++) {
    double c[4];
    hoct_tf_eval(tf, -3, 5, -4 + i * 0.6, c);
    for (int k = 0; k < 4; k++)
      if (!(c[k] >= 0 && c[k] <= 1)) abort();
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > (1u << 17)) return 0;
  hoct_error err;
  hoct_scene sc;
  hoct_scene_init(&sc);
  if (hoct_scene_parse((const char *)data, size, "fuzz.json", NULL, &sc, &err) == HOCT_OK) {
    if (hoct_scene_check(&sc, &err) != HOCT_OK) abort();
    check_tf(&sc.tf);
  }
  const char *p = fuzz_path("tf.json");
  if (!p || fuzz_write(p, data, size)) return 0;
  hoct_tf tf;
  if (hoct_tf_read(p, &tf, &err) == HOCT_OK) check_tf(&tf);
  return 0;
}
