/* hoct/common.h: status codes, error reports, sample types and progress callbacks.
 *
 * Every hoct function that can fail returns a hoct_status and, when the caller passes a
 * non-NULL hoct_error, fills it with a one-line message that names the file (where there is
 * one) and the reason, e.g. "scan.nhdr: data file holds 1200 bytes, header needs 14811136".
 * The library never prints and never exits. It keeps no global state that changes results: the
 * one process-wide object is the surface merge memo (hoct/surface.h), a cache of answers that
 * depend only on their keys.
 */
#ifndef HOCT_COMMON_H
#define HOCT_COMMON_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Marks the public API: the library is built with hidden visibility (-fvisibility=hidden), so
 * that only what these headers declare is exported from libhoct.so. */
#if defined(__GNUC__)
#define HOCT_API __attribute__((visibility("default")))
#else
#define HOCT_API
#endif

/* The library's version. */
#define HOCT_VERSION_MAJOR 0
#define HOCT_VERSION_MINOR 1
#define HOCT_VERSION_PATCH 0
/* "0.1.0": the version of the library actually linked. */
HOCT_API const char *hoct_version(void);

typedef enum hoct_status {
  HOCT_OK = 0,
  HOCT_ERR_ARG,         /* a bad argument from the caller: negative threshold, dims < 2, ... */
  HOCT_ERR_IO,          /* the operating system refused: missing file, unwritable folder */
  HOCT_ERR_FORMAT,      /* the file is not what it claims: bad header, truncated, wrong size */
  HOCT_ERR_UNSUPPORTED, /* well-formed but outside what hoct handles: type, encoding */
  HOCT_ERR_CORRUPT,     /* a .hoct whose checksum or structure does not hold */
  HOCT_ERR_NOMEM,       /* an allocation failed */
  HOCT_ERR_DATA         /* the samples themselves are unusable: NaN or Inf in float data */
} hoct_status;

#define HOCT_ERROR_MSG_MAX 512

typedef struct hoct_error {
  hoct_status status;
  char msg[HOCT_ERROR_MSG_MAX];
} hoct_error;

/* Sets err (when not NULL) to status and a printf-style message; returns status, so that
 * failure paths read `return hoct_fail(err, HOCT_ERR_FORMAT, "%s: ...", path);`. */
HOCT_API hoct_status hoct_fail(hoct_error *err, hoct_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* A short English name for a status ("format error", ...). */
HOCT_API const char *hoct_status_name(hoct_status status);

/* Sample types. Values are stable: they are written into .hoct files. */
typedef enum hoct_type {
  HOCT_UINT8 = 1,
  HOCT_INT8 = 2,
  HOCT_UINT16 = 3,
  HOCT_INT16 = 4,
  HOCT_INT32 = 5,
  HOCT_FLOAT32 = 6
} hoct_type;

/* Bytes per sample of a type; 0 for an unknown one. */
HOCT_API size_t hoct_type_size(hoct_type type);
/* "uint8", "int16", ... ; "unknown" for an unknown one. */
HOCT_API const char *hoct_type_name(hoct_type type);
/* Parses a type name (also accepts the NRRD spellings "uchar", "short", "float", ...);
 * returns 0 when the name is not a type. */
HOCT_API hoct_type hoct_type_from_name(const char *name);
/* Smallest and largest value a type holds (float32: -FLT_MAX, FLT_MAX). */
HOCT_API double hoct_type_min(hoct_type type);
HOCT_API double hoct_type_max(hoct_type type);

/* Progress: called now and then during long steps with done in [0, 1] and the step's name.
 * Returning non-zero asks the library to stop; the call then fails with HOCT_ERR_ARG
 * ("cancelled"). */
typedef int (*hoct_progress_fn)(void *ctx, const char *step, double done);

/* ---- writing files (src/util/temp.c, atomic.c) ----------------------------------------
 * Every file the library writes goes first to a temporary beside its target, named
 * .NAME.hoct-tmp-XXXXXX and locked (flock) while it is written, and is renamed over NAME only
 * when complete and on disk: after any failure NAME is as it was. A process ended by a signal
 * would leave its temporaries; a handler that calls hoct_remove_temporaries before ending the
 * process removes them. One left by kill -9, which no handler sees, is known by its name and
 * its free lock, and the next write to the same target removes it. */

/* Removes the temporaries of every write in progress, in every thread. Async-signal-safe
 * (system calls only), for a signal handler that then ends the process: the writes in
 * progress can no longer complete. */
HOCT_API void hoct_remove_temporaries(void);
/* Nonzero while a write is renaming its temporary over its target and making that durable:
 * that output is complete, and a handler that sees this should let the program finish rather
 * than end it (async-signal-safe). */
HOCT_API int hoct_output_landing(void);

/* A folder written whole: begin makes a temporary sibling folder (hoct_folder_path) for the
 * caller to fill; commit puts it in place of target (an existing target folder is replaced
 * only then), abort removes it; both free w. Until commit, target is untouched, and an
 * interrupted or killed writer leaves only a temporary that the next write removes.
 * A target that exists and is not a folder is refused. */
typedef struct hoct_folder_write hoct_folder_write;
HOCT_API hoct_status hoct_folder_begin(const char *target, hoct_folder_write **out,
                                       hoct_error *err);
HOCT_API const char *hoct_folder_path(const hoct_folder_write *w);
HOCT_API hoct_status hoct_folder_commit(hoct_folder_write *w, hoct_error *err);
HOCT_API void hoct_folder_abort(hoct_folder_write *w);

#ifdef __cplusplus
}
#endif
#endif
