/* test_cut_cli: `hoct cut` end to end (exit codes 0/1/2, JSON output, bricks folder, focus
 * file, refusals with their messages). Skips while the subcommand is not registered. */
#include <string.h>
#include <sys/stat.h>
#include "hoct/cut.h"
#include "testutil.h"

static const char *cli;

static int run(const char *args, const char *outfile) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "'%s' cut %s >'%s' 2>&1", cli, args, outfile);
  return hoct_test_system(cmd);
}

static int file_has(const char *path, const char *what) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  static char buf[1 << 20];
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  fclose(fp);
  buf[n] = 0;
  return strstr(buf, what) != NULL;
}

int main(void) {
  cli = getenv("HOCT_CLI");
  if (!cli) {
    fprintf(stderr, "test_cut_cli: HOCT_CLI not set; skipped\n");
    return 77;
  }
  const char *log = hoct_test_path("log.txt");
  if (run("--help", log) != 0 || !file_has(log, "Usage: hoct cut")) {
    fprintf(stderr, "test_cut_cli: 'hoct cut' is not registered in this build; skipped\n");
    return 77;
  }
  hoct_error err = {0};
  hoct_volume *v;
  int64_t d[3] = {40, 36, 33};
  REQUIRE_OK(hoct_phantom_shepp_logan(d, HOCT_UINT16, &v, &err), err);
  v->spacing[0] = 2;
  v->origin[0] = 10;
  hoct_tree *t;
  hoct_build_opts bo;
  hoct_build_opts_init(&bo);
  bo.u = 4;
  REQUIRE_OK(hoct_tree_build(v, &bo, &t, &err), err);
  char hoct[1024], args[4096];
  snprintf(hoct, sizeof hoct, "%s", hoct_test_path("p.hoct"));
  REQUIRE_OK(hoct_tree_save(t, hoct, &err), err);

  /* paper rule with a box, JSON and bricks */
  const char *json = hoct_test_path("cut.json"), *dir = hoct_test_path("bricks");
  snprintf(args, sizeof args, "'%s' --box 5,5,5,20,20,15 --u-context 300 --brick 20 -o '%s' "
           "--bricks '%s'", hoct, json, dir);
  CHECK(run(args, log) == 0);
  CHECK(file_has(json, "\"cut\": [") && file_has(json, "\"method\": \"paper\""));
  CHECK(file_has(json, "brick_000000.nrrd"));
  char b0[1200];
  snprintf(b0, sizeof b0, "%s/brick_000000.nrrd", dir);
  struct stat sb;
  CHECK(stat(b0, &sb) == 0);
  CHECK(file_has(log, "cut ") && file_has(log, "bricks "));
  /* a budget, JSON summary on stdout; world box; focus file */
  snprintf(args, sizeof args, "'%s' --box 20,5,5,50,20,15 --world --budget 64KiB --json", hoct);
  CHECK(run(args, log) == 0);
  CHECK(file_has(log, "\"max_weighted_error\"") && file_has(log, "\"method\": \"sweep\""));
  const char *ff = hoct_test_path("focus.json");
  FILE *fp = fopen(ff, "w");
  fputs("{\"range\": [1500, 3000], \"u_context\": 250, \"floor\": 0.25}", fp);
  fclose(fp);
  snprintf(args, sizeof args, "'%s' --focus '%s' --budget 48KiB --method exact -o -", hoct, ff);
  CHECK(run(args, log) == 0);
  CHECK(file_has(log, "\"method\": \"exact\"") && file_has(log, "\"u_context\": 250"));

  /* usage errors: 2 */
  CHECK(run("", log) == 2);
  snprintf(args, sizeof args, "'%s' --box 1,2,3", hoct);
  CHECK(run(args, log) == 2);
  snprintf(args, sizeof args, "'%s' --range 5,1", hoct);
  CHECK(run(args, log) == 2 && file_has(log, "empty"));
  snprintf(args, sizeof args, "'%s' --budget lots", hoct);
  CHECK(run(args, log) == 2);
  snprintf(args, sizeof args, "'%s' --brick 1", hoct);
  CHECK(run(args, log) == 2);
  snprintf(args, sizeof args, "'%s' --bogus", hoct);
  CHECK(run(args, log) == 2);
  /* failures: 1, with the reason */
  snprintf(args, sizeof args, "'%s' --u-focus 1", hoct);
  CHECK(run(args, log) == 1 && file_has(log, "(4)"));
  snprintf(args, sizeof args, "'%s' --budget 10", hoct);
  CHECK(run(args, log) == 1 && file_has(log, "at least"));
  snprintf(args, sizeof args, "'%s' --box 100,100,100,200,200,200", hoct);
  CHECK(run(args, log) == 1 && file_has(log, "outside"));
  snprintf(args, sizeof args, "'%s' --brick 3", hoct);
  CHECK(run(args, log) == 1 && file_has(log, "too small"));
  fp = fopen(ff, "w");
  fputs("{\"range\": [1500, 3000], \"bogus\": 1}", fp);
  fclose(fp);
  snprintf(args, sizeof args, "'%s' --focus '%s'", hoct, ff);
  CHECK(run(args, log) == 1 && file_has(log, "bogus"));
  /* a bricks path that is a file stays as it was */
  const char *plain = hoct_test_path("plain");
  fp = fopen(plain, "w");
  fputs("keep", fp);
  fclose(fp);
  snprintf(args, sizeof args, "'%s' --bricks '%s'", hoct, plain);
  CHECK(run(args, log) == 1);
  CHECK(file_has(plain, "keep"));
  hoct_tree_free(t);
  hoct_volume_free(v);
  return hoct_test_done("test_cut_cli");
}
