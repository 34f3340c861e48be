#include <float.h>
#include <string.h>
#include "hoct/common.h"

size_t hoct_type_size(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: case HOCT_INT8: return 1;
  case HOCT_UINT16: case HOCT_INT16: return 2;
  case HOCT_INT32: case HOCT_FLOAT32: return 4;
  }
  return 0;
}

const char *hoct_type_name(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return "uint8";
  case HOCT_INT8: return "int8";
  case HOCT_UINT16: return "uint16";
  case HOCT_INT16: return "int16";
  case HOCT_INT32: return "int32";
  case HOCT_FLOAT32: return "float32";
  }
  return "unknown";
}

hoct_type hoct_type_from_name(const char *s) {
  static const struct { const char *name; hoct_type t; } names[] = {
    {"uint8", HOCT_UINT8}, {"uchar", HOCT_UINT8}, {"unsigned char", HOCT_UINT8}, {"uint8_t", HOCT_UINT8},
    {"int8", HOCT_INT8}, {"signed char", HOCT_INT8}, {"int8_t", HOCT_INT8},
    {"uint16", HOCT_UINT16}, {"ushort", HOCT_UINT16}, {"unsigned short", HOCT_UINT16},
    {"unsigned short int", HOCT_UINT16}, {"uint16_t", HOCT_UINT16},
    {"int16", HOCT_INT16}, {"short", HOCT_INT16}, {"short int", HOCT_INT16},
    {"signed short", HOCT_INT16}, {"signed short int", HOCT_INT16}, {"int16_t", HOCT_INT16},
    {"int32", HOCT_INT32}, {"int", HOCT_INT32}, {"signed int", HOCT_INT32}, {"int32_t", HOCT_INT32},
    {"float32", HOCT_FLOAT32}, {"float", HOCT_FLOAT32},
  };
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
    if (strcmp(s, names[i].name) == 0) return names[i].t;
  return (hoct_type)0;
}

double hoct_type_min(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: case HOCT_UINT16: return 0;
  case HOCT_INT8: return -128;
  case HOCT_INT16: return -32768;
  case HOCT_INT32: return -2147483648.0;
  case HOCT_FLOAT32: return -FLT_MAX;
  }
  return 0;
}

double hoct_type_max(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return 255;
  case HOCT_INT8: return 127;
  case HOCT_UINT16: return 65535;
  case HOCT_INT16: return 32767;
  case HOCT_INT32: return 2147483647.0;
  case HOCT_FLOAT32: return FLT_MAX;
  }
  return 0;
}
