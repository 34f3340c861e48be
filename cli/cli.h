/* Shared pieces of the hoct command-line tool: exit codes, messages, option parsing, raw
 * volume options, progress bar, binary size units, statistics and a small JSON writer.
 * The CLI uses only the library's public headers. */
#ifndef HOCT_CLI_H
#define HOCT_CLI_H

#include <getopt.h>
#include <stdio.h>
#include "hoct.h"


enum { CLI_OK = 0, CLI_FAIL = 1, CLI_USAGE = 2 };

/* One subcommand: argv[0] is the subcommand's name. */
typedef int (*cli_cmd_fn)(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_build(int argc, char **argv);
int cmd_decode(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_phantom(int argc, char **argv);
int cmd_cut(int argc, char **argv);
int cmd_surface(int argc, char **argv);
int cmd_render(int argc, char **argv);

/* "hoct: <msg>" on one line on stderr; returns CLI_FAIL. */
int cli_fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* A library error: "hoct: <err->msg>"; returns CLI_FAIL. */
int cli_fail_err(const hoct_error *err);
/* "hoct <cmd>: <msg>" and a hint to --help, on stderr; returns CLI_USAGE. */
int cli_usage(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The usage error getopt_long already reported (it printed the message). */
int cli_usage_getopt(const char *cmd);

/* Strict parsers: the whole string must be a number (finite for doubles). 1 when ok. */
int cli_parse_double(const char *s, double *out);
int cli_parse_int64(const char *s, int64_t *out);
/* "A,B,C" (also "AxBxC") into three values. 1 when ok. */
int cli_parse_int64_3(const char *s, int64_t out[3]);
int cli_parse_double_3(const char *s, double out[3]);
/* A size in bytes, case-insensitively: "1000" or "1000B"; "8MB" (decimal: KB, MB, GB, TB);
 * "8MiB", "1.5GiB" (binary: KiB, MiB, GiB, TiB, and K, M, G, T). 1 when ok. */
int cli_parse_size(const char *s, int64_t *out);
#define CLI_SIZE_UNITS                                                                   \
  "bytes, or a number with B, KB, MB, GB, TB (powers of 1000) or KiB, MiB, GiB, TiB, "    \
  "K, M, G, T (powers of 1024), in any case: 8MB, 8MiB, 512kib, 1.5GiB, 1000000"

/* Raw volume options, shared by info, build and compare:
 *   --raw-dims NX,NY,NZ --raw-type T --raw-spacing SX,SY,SZ --raw-big-endian --raw-offset N */
enum { CLI_OPT_RAW_DIMS = 1000, CLI_OPT_RAW_TYPE, CLI_OPT_RAW_SPACING, CLI_OPT_RAW_BIG,
       CLI_OPT_RAW_OFFSET, CLI_OPT_NAN_AS_MIN, CLI_OPT_SERIES, CLI_OPT_FIRST_FREE };
#define CLI_RAW_LONGOPTS                                                                 \
  {"raw-dims", required_argument, NULL, CLI_OPT_RAW_DIMS},                               \
      {"raw-type", required_argument, NULL, CLI_OPT_RAW_TYPE},                           \
      {"raw-spacing", required_argument, NULL, CLI_OPT_RAW_SPACING},                     \
      {"raw-big-endian", no_argument, NULL, CLI_OPT_RAW_BIG},                            \
      {"raw-offset", required_argument, NULL, CLI_OPT_RAW_OFFSET},                       \
      {"nan-as-min", no_argument, NULL, CLI_OPT_NAN_AS_MIN},                             \
      {"series", required_argument, NULL, CLI_OPT_SERIES}
#define CLI_RAW_HELP                                                                     \
  "Raw input (a file without a header; all of dims and type are required):\n"            \
  "      --raw-dims NX,NY,NZ    samples per axis\n"                                      \
  "      --raw-type T           uint8, int8, uint16, int16, int32 or float32\n"          \
  "      --raw-spacing SX,SY,SZ sample spacing (default 1,1,1)\n"                        \
  "      --raw-big-endian       samples are big-endian (default little)\n"              \
  "      --raw-offset N         bytes to skip at the start of the file (default 0)\n"    \
  "      --nan-as-min           float input: read NaN as the smallest finite value\n"    \
  "DICOM input (a folder of slices, or one .dcm file: its series in its folder):\n"     \
  "      --series UID           the series to read from a folder that holds several\n"

typedef struct cli_read {
  int raw_given;        /* any --raw-* option seen */
  int have_dims, have_type;
  hoct_raw_desc raw;
  int nan_as_min;
  const char *series;   /* --series */
} cli_read;

/* Handles one of the options above: 1 when opt was one (and ok), 0 when it is not a raw
 * option, -1 after a usage error (already printed). */
int cli_read_option(cli_read *r, int opt, const char *arg, const char *cmd);
/* Checks the combination; CLI_OK or CLI_USAGE (printed). */
int cli_read_check(const cli_read *r, const char *cmd);
/* The library's read options for these (raw points into *raw). */
void cli_read_opts(const cli_read *r, hoct_read_opts *opts, hoct_raw_desc *raw);
/* Reads a volume with these options; on failure prints "hoct: ..." and returns CLI_FAIL. */
int cli_read_volume(const cli_read *r, const char *path, hoct_volume **out);

/* Focus options, shared by cut and surface (cli/focus.c):
 *   --box x0,y0,z0,x1,y1,z1 --world --range lo,hi --focus FILE.json --falloff F --floor f */
enum { CLI_OPT_BOX = 1100, CLI_OPT_WORLD, CLI_OPT_RANGE, CLI_OPT_FOCUS, CLI_OPT_FALLOFF,
       CLI_OPT_FLOOR };
#define CLI_FOCUS_LONGOPTS                                                               \
  {"box", required_argument, NULL, CLI_OPT_BOX},                                         \
      {"world", no_argument, NULL, CLI_OPT_WORLD},                                       \
      {"range", required_argument, NULL, CLI_OPT_RANGE},                                 \
      {"focus", required_argument, NULL, CLI_OPT_FOCUS},                                 \
      {"falloff", required_argument, NULL, CLI_OPT_FALLOFF},                             \
      {"floor", required_argument, NULL, CLI_OPT_FLOOR}
#define CLI_FOCUS_HELP                                                                   \
  "      --box x0,y0,z0,x1,y1,z1  focus box, sample index units (inclusive)\n"            \
  "      --world                  the box is in world coordinates (the volume's space);\n" \
  "                               its index-space bounding box is used\n"               \
  "      --range lo,hi            focus value range\n"                                   \
  "      --focus FILE.json        focus file: {\"box\": [...], \"world\": true,\n"       \
  "                               \"range\": [lo, hi], \"falloff\": F, \"floor\": f,\n"  \
  "                               \"u_focus\": U, \"u_context\": U}; options given on\n"  \
  "                               the command line win\n"                                \
  "      --falloff F              distance at which Imp halves (default: the box's\n"    \
  "                               largest side)\n"                                      \
  "      --floor f                smallest importance, in (0, 1] (default 1/64)\n"

typedef struct cli_focus {
  const char *box, *range, *file;
  int world;
  double falloff, floor_; /* <= 0: not given */
} cli_focus;

/* Handles one of the options above: 1 when opt was one (and ok), 0 when not, -1 after a
 * usage error (printed). */
int cli_focus_option(cli_focus *f, int opt, const char *arg, const char *cmd);
/* 1 when any focus option was given. */
int cli_focus_given(const cli_focus *f);
/* The focus (file first, then the options); extra (may be NULL) gets the file's u_focus and
 * u_context. Returns CLI_OK, or CLI_USAGE / CLI_FAIL after printing why. */
int cli_focus_resolve(const cli_focus *f, hoct_focus *out, hoct_focus_extra *extra,
                      const char *cmd);

/* Threads to use by default: the online processors, 1 to 16. */
int cli_default_threads(void);
/* hoct_tree_load with the corner chunks decoded on `threads` threads. */
hoct_status cli_load_tree(const char *path, int threads, hoct_tree **out, hoct_error *err);

/* 1 when the name ends in an extension hoct reads by itself (.nrrd, .nhdr, .nii, .nii.gz,
 * .mha, .mhd, .vtk, .hoct). */
int cli_known_format(const char *path);
/* Volume outputs (decode, phantom): .nrrd, .nhdr, .nii, .nii.gz, or "-" and outputs that are
 * not plain files (NRRD). CLI_OK, or CLI_USAGE after printing the accepted names (gzip with
 * .nii asks for .nii.gz; .nii.gz is always compressed). */
int cli_volume_output_check(const char *cmd, const char *out, int gzip);
/* Writes the volume in the format cli_volume_output_check accepted. */
hoct_status cli_write_volume(const hoct_volume *v, const char *out, int gzip, hoct_error *err);
#define CLI_VOLUME_OUTPUTS ".nrrd, .nhdr, .nii or .nii.gz (or - for NRRD on standard output)"

/* 1 when the path names a .hoct file (by extension, or by its magic when it can be read). */
int cli_is_hoct(const char *path);

/* 1 when both paths exist and name the same file. */
int cli_same_file(const char *a, const char *b);
/* 1 when out is "-" or the file standard output already is (-o /dev/stdout), so that a
 * report goes to stderr instead. */
int cli_is_stdout(const char *out);
/* 1 when out is, or will be, a regular file that can be read back after writing: not "-", not
 * a device or a FIFO, nothing under /dev/ or /proc/ (written through, not replaced). */
int cli_is_plain_output(const char *out);

/* SIGINT, SIGTERM and SIGHUP (unless ignored) remove the temporaries of the writes in progress
 * (hoct_remove_temporaries) and then end the process by that signal: no new file appears, an
 * existing one keeps its old content, and the exit status is the signal's. */
void cli_catch_interrupts(void);
/* Called once the command's first output is in place: from then on it runs to its end, and
 * a signal is noted (cli_deferred_signal) rather than acted on, so that a finished command
 * is not reported as failed and its outputs are not left half done. */
void cli_finishing(void);
int cli_deferred_signal(void);

/* Progress bar on stderr, drawn only when stderr is a terminal. Pass cli_progress as the
 * hoct_progress_fn and a cli_progress_state as its context. */
typedef struct cli_progress_state {
  int enabled;
  int last_permille;
  char step[48];
} cli_progress_state;
void cli_progress_init(cli_progress_state *p);
int cli_progress(void *ctx, const char *step, double done); /* non-zero once interrupted */
/* Clears the bar (call before printing results or a note; cli_fail clears it itself). */
void cli_progress_end(cli_progress_state *p);

/* Binary units: "812 B", "3.0 KiB", "14.1 MiB", "1.25 GiB". buf >= 32 bytes. */
const char *cli_size(int64_t bytes, char *buf);

/* Monotonic seconds. */
double cli_now(void);

/* Largest |a - b| and RMSE over the samples of two volumes; 0 and a message (on stderr,
 * "hoct: ...") when dims differ. 1 when compared. */
int cli_diff(const hoct_volume *a, const hoct_volume *b, double *max_abs, double *rmse,
             int64_t *n_diff);

/* Value statistics of a volume. */
#define CLI_HIST_BINS 16
typedef struct cli_stats {
  double min, max, mean, stddev, p1, p50, p99;
  int64_t hist[CLI_HIST_BINS]; /* equal-width bins over [min, max] */
  int exact_percentiles;       /* 1 for integer data with a range below 2^20 (exact), 0 when
                                  binned into 65536 bins */
} cli_stats;
int cli_volume_stats(const hoct_volume *v, cli_stats *s); /* 0 when out of memory */

/* A small streaming JSON writer: objects, arrays, strings and numbers, indented. */
typedef struct cli_json {
  FILE *fp;
  int depth;
  int count[32];  /* members written at each depth */
  int inline_[32]; /* 1 where the container at that depth is written on one line */
} cli_json;
void cli_json_init(cli_json *j, FILE *fp);
/* key is NULL inside arrays (and for the top-level value). */
void cli_json_object_begin(cli_json *j, const char *key);
void cli_json_object_end(cli_json *j);
void cli_json_array_begin(cli_json *j, const char *key);
void cli_json_array_end(cli_json *j);
/* An array written on one line ("dims": [256, 256, 113]); for short lists of scalars. */
void cli_json_row_begin(cli_json *j, const char *key);
void cli_json_object_row_begin(cli_json *j, const char *key); /* an object on one line */
void cli_json_string(cli_json *j, const char *key, const char *value);
void cli_json_number(cli_json *j, const char *key, double value); /* non-finite: null */
void cli_json_int(cli_json *j, const char *key, int64_t value);
void cli_json_bool(cli_json *j, const char *key, int value);
void cli_json_null(cli_json *j, const char *key);
/* The members every report about one volume starts with: input, output, dims, type. */
void cli_json_io(cli_json *j, const char *in, const char *out, const hoct_volume *v);
/* Ends the document with a newline. */
void cli_json_finish(cli_json *j);

#endif
