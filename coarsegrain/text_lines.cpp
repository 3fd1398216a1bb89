#include "coarsegrain/text_lines.hpp"

#include <zlib.h>

#include <filesystem>
#include <fstream>

#include "coarsegrain/frame.hpp"

namespace granflow::cg {

namespace {
// zlib's stated bound on deflate's compression ratio (zlib technical details, "maximum
// compression factor"): 1032:1.
constexpr std::uint64_t kMaxDeflateExpansion = 1032;
constexpr unsigned kBufferBytes = 1u << 18;

gzFile as_gz(void* p) {
  return static_cast<gzFile>(p);
}
}  // namespace

TextLines::TextLines(const std::string& path) : path_(path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw TrajectoryError("cannot open '" + path + "'");
    unsigned char magic[2] = {};
    probe.read(reinterpret_cast<char*>(magic), 2);
    compressed_ = probe.gcount() == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
  }
  std::error_code ec;
  file_bytes_ = std::filesystem::file_size(path, ec);
  if (ec) throw TrajectoryError("cannot read the size of '" + path + "': " + ec.message());
  gz_ = gzopen(path.c_str(), "rb");
  if (!gz_) throw TrajectoryError("cannot open '" + path + "'");
  gzbuffer(as_gz(gz_), kBufferBytes);
}

TextLines::~TextLines() {
  if (gz_) gzclose(as_gz(gz_));
}

bool TextLines::getline(std::string& line, std::size_t max_chars) {
  line.clear();
  char buf[4096];
  for (;;) {
    if (!gzgets(as_gz(gz_), buf, sizeof buf)) {
      int err = Z_OK;
      const char* msg = gzerror(as_gz(gz_), &err);
      if (err == Z_BUF_ERROR)
        throw TrajectoryError(path_ + ":" + std::to_string(line_no_ + 1) +
                              ": the gzip stream ends before its end marker (a truncated file, "
                              "e.g. of a run killed while writing it)");
      if (err != Z_OK)
        throw TrajectoryError(path_ + ":" + std::to_string(line_no_ + 1) +
                              ": read failed (a damaged gzip stream): " + msg);
      if (line.empty()) return false;
      break;
    }
    line += buf;
    if (!line.empty() && line.back() == '\n') {
      line.pop_back();
      break;
    }
    if (line.size() >= max_chars) break;
  }
  ++line_no_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

void TextLines::rewind() {
  if (gzrewind(as_gz(gz_)) != 0) throw TrajectoryError("cannot rewind '" + path_ + "'");
  line_no_ = 0;
}

std::uint64_t TextLines::max_bytes_left() const {
  // gztell is the position in the text (zlib reads ahead, so the file offset is not).
  const z_off_t at = gztell(as_gz(gz_));
  const std::uint64_t read = at < 0 ? 0 : static_cast<std::uint64_t>(at);
  const std::uint64_t total = compressed_ ? file_bytes_ * kMaxDeflateExpansion : file_bytes_;
  return read < total ? total - read : 0;
}

}  // namespace granflow::cg
