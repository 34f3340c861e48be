/* Test helpers: assertions that say where and why, shared-data lookup with the skip rule,
 * temporary folders. A test program exits 0 on success, 1 on failure, 77 when skipped. */
#ifndef HOCT_TESTUTIL_H
#define HOCT_TESTUTIL_H

#include <stdio.h>
#include <stdlib.h>
#include "hoct.h"

extern int hoct_test_failures;

#define CHECK(cond)                                                                      \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);           \
      hoct_test_failures++;                                                              \
    }                                                                                    \
  } while (0)

#define CHECKF(cond, ...)                                                                \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);           \
      fprintf(stderr, __VA_ARGS__);                                                      \
      fputc('\n', stderr);                                                               \
      hoct_test_failures++;                                                              \
    }                                                                                    \
  } while (0)

/* Fails and aborts the test at once when st is not HOCT_OK, printing the library's message. */
#define REQUIRE_OK(st, err)                                                              \
  do {                                                                                   \
    hoct_status st_ = (st);                                                              \
    if (st_ != HOCT_OK) {                                                                \
      fprintf(stderr, "%s:%d: %s failed: %s\n", __FILE__, __LINE__, #st, (err).msg);     \
      exit(1);                                                                           \
    }                                                                                    \
  } while (0)

/* Ends a test: prints a summary line and returns the exit status. */
int hoct_test_done(const char *name);

/* Path of a shared scan file (e.g. "cthead/cthead.nhdr") under HOCT_DATA_DIR, or NULL when
 * absent. When absent and HOCT_REQUIRE_DATA=1, counts a failure. */
const char *hoct_test_data(const char *rel);
/* The names of the shared scans, NULL-terminated: cthead, tooth, engine, stent. */
extern const char *const hoct_test_scans[];

/* A fresh temporary folder for this test (removed by hoct_test_done unless KEEP_TMP=1). */
const char *hoct_test_tmpdir(void);
/* tmpdir + "/" + name, in a static rotating buffer. */
const char *hoct_test_path(const char *name);

/* Largest |a - b| over all samples (volumes of equal dims). */
double hoct_test_max_diff(const hoct_volume *a, const hoct_volume *b);
/* 1 when both volumes hold the same bytes (bit-exact). */
int hoct_test_same_bits(const hoct_volume *a, const hoct_volume *b);

/* xorshift64: the next pseudo-random number of *state (non-zero); the same sequence on
 * every machine. */
uint64_t hoct_test_rand(uint64_t *state);

/* The shared interpolation's value at (x, y, z) in box b with corners c, written out from the
 * weights in 128-bit arithmetic: floor((2N + D) / (2D)). The reference the kernels are tested
 * against. */
struct tree_box;
int64_t hoct_test_exact_interp(const struct tree_box *b, const int64_t c[8], int64_t x,
                               int64_t y, int64_t z);

/* Runs a shell command, returns its exit status (-1 when it could not run). */
int hoct_test_system(const char *cmd);

#endif
