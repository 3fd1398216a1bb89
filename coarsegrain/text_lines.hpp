// Lines of a text file that may be gzip-compressed (LAMMPS `dump custom/gz`, or a dump gzipped
// afterwards): zlib reads both kinds through one interface, so the dump readers never ask which.
#pragma once

#include <cstdint>
#include <string>

namespace granflow::cg {

class TextLines {
 public:
  // Throws TrajectoryError when the file cannot be opened.
  explicit TextLines(const std::string& path);
  ~TextLines();
  TextLines(const TextLines&) = delete;
  TextLines& operator=(const TextLines&) = delete;

  // The next line without its '\n' (and '\r'); false at the end. A read error (a damaged gzip
  // stream) throws, naming the file and the line it reached. A line longer than max_chars is
  // cut there (the rest is read as the next line).
  bool getline(std::string& line, std::size_t max_chars = std::string::npos);
  void rewind();
  std::size_t line_number() const { return line_no_; }
  bool compressed() const { return compressed_; }
  // An upper bound on the bytes of text left to read: the rest of the file, times deflate's
  // largest expansion (1032:1) when compressed. Lets a reader refuse a damaged count before
  // allocating for it.
  std::uint64_t max_bytes_left() const;

 private:
  std::string path_;
  void* gz_ = nullptr;  // gzFile, kept opaque so that zlib.h stays out of the readers
  std::uint64_t file_bytes_ = 0;
  std::size_t line_no_ = 0;
  bool compressed_ = false;
};

}  // namespace granflow::cg
