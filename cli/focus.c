/* The focus options of hoct cut and hoct surface: one parser, one set of messages. */
#include <string.h>
#include "cli.h"
#include "hoct/cut.h"

int cli_focus_option(cli_focus *f, int opt, const char *arg, const char *cmd) {
  switch (opt) {
  case CLI_OPT_BOX: f->box = arg; return 1;
  case CLI_OPT_WORLD: f->world = 1; return 1;
  case CLI_OPT_RANGE: f->range = arg; return 1;
  case CLI_OPT_FOCUS: f->file = arg; return 1;
  case CLI_OPT_FALLOFF:
    if (!cli_parse_double(arg, &f->falloff) || f->falloff <= 0) {
      cli_usage(cmd, "--falloff '%s': want a number > 0", arg);
      return -1;
    }
    return 1;
  case CLI_OPT_FLOOR:
    if (!cli_parse_double(arg, &f->floor_) || f->floor_ <= 0 || f->floor_ > 1) {
      cli_usage(cmd, "--floor '%s': want a number in (0, 1]", arg);
      return -1;
    }
    return 1;
  default: return 0;
  }
}

int cli_focus_given(const cli_focus *f) { return f->box || f->range || f->file; }

int cli_focus_resolve(const cli_focus *f, hoct_focus *out, hoct_focus_extra *extra,
                      const char *cmd) {
  hoct_error err = {0};
  hoct_focus_extra ex = {-1, -1};
  if (f->world && !f->box && !f->file) return cli_usage(cmd, "--world needs --box");
  if (f->file && hoct_focus_read_json(f->file, out, &ex, &err)) return cli_fail_err(&err);
  if (f->box) {
    if (hoct_focus_parse_box(f->box, out, &err)) return cli_usage(cmd, "--box: %s", err.msg);
    out->world = f->world;
  } else if (f->world) {
    out->world = 1;
  }
  if (f->range && hoct_focus_parse_range(f->range, out, &err))
    return cli_usage(cmd, "--range: %s", err.msg);
  if (f->falloff > 0) out->falloff = f->falloff;
  if (f->floor_ > 0) out->floor = f->floor_;
  if (extra) *extra = ex;
  return CLI_OK;
}
