// GDCM's side of the DICOM reader (io/dicom.c holds the rest): the header fields of one file
// and its decoded pixels, behind the C interface of io/io.h. C++ because GDCM is; nothing of
// C++ crosses the interface, every exception is caught here.
//
// Header values are parsed from the elements' bytes here rather than through gdcm::Attribute,
// whose inline code asserts on a value of the wrong length: this file is compiled without
// NDEBUG, and a hostile file must give a message, not an abort.
#include <cerrno>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <new>
#include <set>
#include <string>

#include <gdcmFile.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmTag.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>

extern "C" {
#include "io/io.h"
}

namespace {

// GDCM reports through gdcm::Trace, to std::cerr by default; the library never prints.
void quiet() {
  gdcm::Trace::SetDebug(false);
  gdcm::Trace::SetWarning(false);
  gdcm::Trace::SetError(false);
}

// The value of a string element, without DICOM's trailing padding; empty when absent.
std::string text(const gdcm::DataSet &ds, uint16_t g, uint16_t e) {
  gdcm::Tag t(g, e);
  if (!ds.FindDataElement(t)) return std::string();
  const gdcm::DataElement &de = ds.GetDataElement(t);
  const gdcm::ByteValue *bv = de.GetByteValue();
  if (!bv || !bv->GetPointer()) return std::string();
  std::string s(bv->GetPointer(), bv->GetLength());
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  size_t b = 0;
  while (b < s.size() && s[b] == ' ') b++;
  return s.substr(b);
}

void copy_text(char *dst, size_t cap, const std::string &s) {
  size_t n = s.size() < cap - 1 ? s.size() : cap - 1;
  for (size_t i = 0; i < n; i++) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    dst[i] = c >= 32 && c < 127 ? static_cast<char>(c) : '?'; // messages stay one clean line
  }
  dst[n] = '\0';
}

// A DS or IS value: up to cap numbers separated by backslashes. Returns how many were read,
// 0 when the element is absent or empty, -1 when it holds something else than numbers or
// more than cap of them.
int numbers(const gdcm::DataSet &ds, uint16_t g, uint16_t e, double *out, int cap) {
  std::string s = text(ds, g, e);
  if (s.empty()) return 0;
  int n = 0;
  size_t at = 0;
  while (true) {
    size_t end = s.find('\\', at);
    std::string part = s.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (n == cap) return -1;
    char *stop = nullptr;
    errno = 0;
    double v = std::strtod(part.c_str(), &stop);
    if (stop == part.c_str() || errno == ERANGE) return -1;
    while (*stop == ' ') stop++;
    if (*stop != '\0') return -1;
    out[n++] = v;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return n;
}

// A US value (2 bytes; GDCM holds the bytes little-endian whatever the transfer syntax);
// -1 when absent or not 2 bytes long.
int us_value(const gdcm::DataSet &ds, uint16_t g, uint16_t e) {
  gdcm::Tag t(g, e);
  if (!ds.FindDataElement(t)) return -1;
  const gdcm::ByteValue *bv = ds.GetDataElement(t).GetByteValue();
  if (!bv || !bv->GetPointer() || bv->GetLength() != 2) return -1;
  const unsigned char *p = reinterpret_cast<const unsigned char *>(bv->GetPointer());
  return p[0] | p[1] << 8;
}

// Where the pixel data's value starts and ends. GDCM's reader, stopped before the pixel
// data, stands at its value (after the element's header: its tag, then for explicit VR 2
// bytes of VR, 2 reserved and a 4-byte length, for implicit VR a 4-byte length); the header
// is read back here (and also looked for at `at` itself, should a GDCM stop before it).
void pixel_element(const char *path, size_t at, const gdcm::TransferSyntax &ts,
                   io_dcm_info *info) {
  info->has_pixels = 0;
  info->pixel_end = -1;
  info->pixel_len = -1;
  const int hdr = ts.IsExplicit() ? 12 : 8;
  if (at == static_cast<size_t>(-1) || at > static_cast<size_t>(INT64_MAX)) return;
  FILE *fp = std::fopen(path, "rb");
  if (!fp) return;
  bool big = ts == gdcm::TransferSyntax::ExplicitVRBigEndian;
  for (int back : {hdr, 0}) {
    if (static_cast<size_t>(back) > at) continue;
    unsigned char b[12];
    int64_t start = static_cast<int64_t>(at) - back;
    if (fseeko(fp, static_cast<off_t>(start), SEEK_SET) != 0) continue;
    if (std::fread(b, 1, static_cast<size_t>(hdr), fp) != static_cast<size_t>(hdr)) continue;
    auto u16 = [&](int o) { return big ? b[o] << 8 | b[o + 1] : b[o] | b[o + 1] << 8; };
    if (u16(0) != 0x7fe0 || u16(2) != 0x0010) continue;
    uint32_t vl = big ? static_cast<uint32_t>(u16(hdr - 4)) << 16 | u16(hdr - 2)
                      : static_cast<uint32_t>(u16(hdr - 2)) << 16 | u16(hdr - 4);
    info->has_pixels = 1;
    if (vl != 0xffffffffu) { // undefined: encapsulated fragments, checked by the decoder
      info->pixel_len = vl;
      info->pixel_end = start + hdr + vl;
    }
    break;
  }
  std::fclose(fp);
}

} // namespace

extern "C" hoct_status io_dcm_header(const char *path, const char *dir, const char *file,
                                     io_dcm_info *info, hoct_error *err) {
  std::memset(info, 0, sizeof *info);
  try {
    quiet();
    gdcm::Reader r;
    r.SetFileName(path);
    // Stop before the pixel data, leaving it unread: GDCM reads a pixel data element that
    // the file cuts short as complete (with a warning only), so its place and length are
    // taken from the element's own header below and checked against the file.
    std::set<gdcm::Tag> skip;
    skip.insert(gdcm::Tag(0x7fe0, 0x0010));
    if (!r.ReadUpToTag(gdcm::Tag(0x7fe0, 0x0010), skip))
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: not a readable DICOM file (GDCM cannot "
                       "parse its header: truncated or damaged?)", dir, file);
    const gdcm::File &f = r.GetFile();
    const gdcm::DataSet &ds = f.GetDataSet();
    const gdcm::TransferSyntax &ts = f.GetHeader().GetDataSetTransferSyntax();
    copy_text(info->syntax, sizeof info->syntax,
              ts.IsValid() ? ts.GetString() : text(f.GetHeader(), 0x0002, 0x0010));
    info->syntax_known = ts.IsValid();
    copy_text(info->sop_class, sizeof info->sop_class, text(f.GetHeader(), 0x0002, 0x0002));
    copy_text(info->series, sizeof info->series, text(ds, 0x0020, 0x000e));
    copy_text(info->modality, sizeof info->modality, text(ds, 0x0008, 0x0060));
    copy_text(info->description, sizeof info->description, text(ds, 0x0008, 0x103e));
    copy_text(info->photometric, sizeof info->photometric, text(ds, 0x0028, 0x0004));
    double v[8];
    info->series_number = numbers(ds, 0x0020, 0x0011, v, 1) == 1 ? v[0] : -1;
    int nf = numbers(ds, 0x0028, 0x0008, v, 1);
    info->frames = nf == 1 ? v[0] : nf == 0 ? 1 : -1;
    info->rows = us_value(ds, 0x0028, 0x0010);
    info->cols = us_value(ds, 0x0028, 0x0011);
    info->samples = us_value(ds, 0x0028, 0x0002);
    info->bits_alloc = us_value(ds, 0x0028, 0x0100);
    info->bits_stored = us_value(ds, 0x0028, 0x0101);
    info->high_bit = us_value(ds, 0x0028, 0x0102);
    info->pixel_rep = us_value(ds, 0x0028, 0x0103);
    info->npos = numbers(ds, 0x0020, 0x0032, info->pos, 3);
    info->norient = numbers(ds, 0x0020, 0x0037, info->orient, 6);
    info->nspacing = numbers(ds, 0x0028, 0x0030, info->spacing, 2);
    info->nslope = numbers(ds, 0x0028, 0x1053, &info->slope, 1);
    info->ninter = numbers(ds, 0x0028, 0x1052, &info->inter, 1);
    pixel_element(path, r.GetStreamCurrentPosition(), ts, info);
    return HOCT_OK;
  } catch (const std::bad_alloc &) {
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: %s: out of memory reading the DICOM header",
                     dir, file);
  } catch (...) {
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: not a readable DICOM file (GDCM failed "
                     "on its header)", dir, file);
  }
}

extern "C" hoct_status io_dcm_pixels(const char *path, const char *dir, const char *file,
                                     void *dst, size_t bytes, hoct_error *err) {
  try {
    quiet();
    gdcm::ImageReader r;
    r.SetFileName(path);
    if (!r.Read())
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: GDCM cannot read the image (truncated "
                       "or damaged pixel data?)", dir, file);
    const gdcm::Image &im = r.GetImage();
    const char *ts = im.GetTransferSyntax().GetString();
    if (im.GetBufferLength() != bytes)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: the image decodes to %lu bytes, its "
                       "header says %zu", dir, file, im.GetBufferLength(), bytes);
    if (!im.GetBuffer(static_cast<char *>(dst)))
      return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: %s: GDCM cannot decode the pixel data "
                       "(transfer syntax %s; truncated, damaged, or a codec this GDCM lacks)",
                       dir, file, ts ? ts : "unknown");
    return HOCT_OK;
  } catch (const std::bad_alloc &) {
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: %s: out of memory decoding the pixel data", dir,
                     file);
  } catch (...) {
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: %s: GDCM failed decoding the pixel data", dir,
                     file);
  }
}
