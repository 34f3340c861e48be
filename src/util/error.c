#include <stdarg.h>
#include <stdio.h>
#include "hoct/common.h"

hoct_status hoct_fail(hoct_error *err, hoct_status status, const char *fmt, ...) {
  if (err) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    err->status = status;
  }
  return status;
}

const char *hoct_status_name(hoct_status status) {
  switch (status) {
  case HOCT_OK: return "ok";
  case HOCT_ERR_ARG: return "bad argument";
  case HOCT_ERR_IO: return "input/output error";
  case HOCT_ERR_FORMAT: return "format error";
  case HOCT_ERR_UNSUPPORTED: return "unsupported";
  case HOCT_ERR_CORRUPT: return "damaged file";
  case HOCT_ERR_NOMEM: return "out of memory";
  case HOCT_ERR_DATA: return "unusable data";
  }
  return "unknown status";
}

const char *hoct_version(void) { return "0.1.0"; }
