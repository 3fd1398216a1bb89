#include "io/output_file.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace granflow::io {

namespace {

std::string directory_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

bool same_file(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

void fsync_path(const std::string& path, int flags, const std::string& what) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) throw OutputError("cannot open '" + path + "' to flush it: " + errno_text(errno));
  // EINVAL: the file system does not sync this kind of file (some do not for directories).
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const int err = errno;
    ::close(fd);
    throw OutputError("flushing " + what + " '" + path + "' failed: " + errno_text(err));
  }
  ::close(fd);
}

}  // namespace

std::string errno_text(int err) {
  return std::strerror(err);
}

std::string room_shortfall(const std::string& path, std::uint64_t bytes) {
  auto mib = [](double b) {
    char t[32];
    std::snprintf(t, sizeof t, "%.2f MiB", b / (1024.0 * 1024.0));
    return std::string(t);
  };
  struct statvfs fs {};
  if (::statvfs(path.c_str(), &fs) == 0) {
    const double free_bytes = static_cast<double>(fs.f_bavail) * static_cast<double>(fs.f_frsize);
    if (free_bytes < static_cast<double>(bytes))
      return "No space left on device: " + mib(free_bytes) + " free on the file system of '" +
             path + "', the next frame needs up to " + mib(static_cast<double>(bytes));
  }
  struct rlimit lim {};
  struct stat st {};
  if (::getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY &&
      ::stat(path.c_str(), &st) == 0) {
    const double room = static_cast<double>(lim.rlim_cur) - static_cast<double>(st.st_size);
    if (room < static_cast<double>(bytes))
      return "File too large: the file-size limit (ulimit -f) leaves " + mib(room) + " for '" +
             path + "', the next frame needs up to " + mib(static_cast<double>(bytes));
  }
  return {};
}

std::string partial_path(const std::string& path) {
  return path + ".partial";
}

void check_output_path(const std::string& path, const std::vector<std::string>& inputs,
                       const std::string& what) {
  auto fail = [&](const std::string& why) {
    throw OutputPathError(what + " '" + path + "': " + why);
  };
  if (path.empty()) fail("empty path");
  if (path.back() == '/') fail("names a directory; give a file name");
  const std::string partial = partial_path(path);
  struct stat out {};
  const bool exists = ::stat(path.c_str(), &out) == 0;
  if (exists && S_ISDIR(out.st_mode)) fail("is a directory; give a file name");
  if (exists && !S_ISREG(out.st_mode)) fail("exists and is not a regular file");
  if (exists && (out.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%03o", static_cast<unsigned>(out.st_mode & 0777));
    fail(std::string("exists and is write-protected (mode ") + mode +
         "); remove it or choose another name");
  }
  struct stat part {};
  const bool partial_exists = ::stat(partial.c_str(), &part) == 0;
  for (const auto& in : inputs) {
    struct stat st {};
    if (in.empty() || ::stat(in.c_str(), &st) != 0) continue;
    if (exists && same_file(out, st)) fail("is the input '" + in + "'; it would be overwritten");
    if (partial_exists && same_file(part, st))
      fail("would be written through '" + partial + "', which is the input '" + in + "'");
  }
  const std::string dir = directory_of(path);
  struct stat d {};
  if (::stat(dir.c_str(), &d) != 0) fail("its directory '" + dir + "' does not exist");
  if (!S_ISDIR(d.st_mode)) fail("'" + dir + "' is not a directory");
  if (partial_exists && S_ISDIR(part.st_mode))
    fail("'" + partial + "' (where it is written first) is a directory");
  // The only reliable test of whether a file system takes a file (/proc, read-only mounts,
  // permissions) is to make one.
  const int fd = ::open(partial.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd < 0) fail("cannot create '" + partial + "': " + errno_text(errno));
  ::close(fd);
  if (!partial_exists) ::unlink(partial.c_str());
}

void commit_partial(const std::string& partial, const std::string& path) {
  fsync_path(partial, O_RDONLY, "file");
  if (std::rename(partial.c_str(), path.c_str()) != 0)
    throw OutputError("cannot rename '" + partial + "' to '" + path + "': " + errno_text(errno));
  fsync_path(directory_of(path), O_RDONLY | O_DIRECTORY, "directory");
}

void write_text_file(const std::string& path, const std::string& text) {
  const std::string partial = partial_path(path);
  {
    std::ofstream f(partial, std::ios::trunc | std::ios::binary);
    f << text;
    f.flush();
    if (!f) throw OutputError("writing '" + partial + "': " + errno_text(errno));
  }
  commit_partial(partial, path);
}

}  // namespace granflow::io
