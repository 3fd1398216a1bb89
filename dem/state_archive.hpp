// The complete state of a run as named arrays of bytes, for checkpoints. Each part of a run
// (Simulation, Inflow, the run driver) lists its state once, in a visit_state(StateArchive&)
// that both saves and restores it, so the two cannot drift apart. A checkpoint is read by the
// binary that wrote it (the bytes are the machine's own representation), which the checkpoint
// file records and checks.
#pragma once

#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StateArchive {
 public:
  enum class Mode { save, restore };
  explicit StateArchive(Mode mode) : mode_(mode) {}
  bool restoring() const { return mode_ == Mode::restore; }

  // A vector of plain values (numbers, small fixed-size vectors and structs of them).
  template <class T>
  void items(const std::string& name, std::vector<T>& v) {
    if (mode_ == Mode::save) {
      std::vector<char>& b = bytes_[name];
      b.resize(v.size() * sizeof(T));
      if (!v.empty()) std::memcpy(b.data(), v.data(), b.size());
      sizes_[name] = sizeof(T);
      return;
    }
    const std::vector<char>& b = find(name, sizeof(T));
    v.resize(b.size() / sizeof(T));
    if (!v.empty()) std::memcpy(static_cast<void*>(v.data()), b.data(), b.size());
  }
  void value(const std::string& name, bool& x) {
    char c = x ? 1 : 0;
    value(name, c);
    x = c != 0;
  }
  template <class T>
  void value(const std::string& name, T& x) {
    std::vector<T> one{x};
    items(name, one);
    if (mode_ == Mode::restore) {
      if (one.size() != 1) throw CheckpointError("checkpoint item '" + name + "' is not one value");
      x = one[0];
    }
  }

  bool has(const std::string& name) const { return bytes_.count(name) != 0; }

  // What is stored: name -> (bytes, size of one element).
  const std::map<std::string, std::vector<char>>& bytes() const { return bytes_; }
  const std::map<std::string, std::size_t>& element_sizes() const { return sizes_; }
  void put_raw(const std::string& name, std::vector<char> b, std::size_t element_size) {
    bytes_[name] = std::move(b);
    sizes_[name] = element_size;
  }

 private:
  const std::vector<char>& find(const std::string& name, std::size_t element_size) const {
    const auto it = bytes_.find(name);
    if (it == bytes_.end()) throw CheckpointError("checkpoint has no item '" + name + "'");
    const auto sz = sizes_.find(name);
    if (sz == sizes_.end() || sz->second != element_size || it->second.size() % element_size)
      throw CheckpointError("checkpoint item '" + name +
                            "' has another element size than this "
                            "build's (written by another build or machine)");
    return it->second;
  }
  Mode mode_;
  std::map<std::string, std::vector<char>> bytes_;
  std::map<std::string, std::size_t> sizes_;
};

}  // namespace granflow
