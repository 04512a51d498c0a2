#pragma once
// Thin RAII over the HDF5 C API, used by every file kind (state, analysis,
// pore network). Paths inside the file are absolute ("/particles/all/radius").
// Read errors throw erodem::InputError naming the file and the object.
#include "core/error.hpp"
#include <cstdint>
#include <hdf5.h>
#include <string>
#include <vector>

namespace erodem::h5 {

/// Owning HDF5 identifier (closed with the matching H5*close).
class Id {
public:
  Id() = default;
  Id(hid_t id, herr_t (*closer)(hid_t)) : id_(id), close_(closer) {}
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_)
      close_(id_);
    id_ = H5I_INVALID_HID;
  }

private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

/// An open HDF5 file, for writing (create) or reading (open_read).
class File {
public:
  static File create(const std::string& path);    ///< truncates; IoError if impossible
  static File open_read(const std::string& path); ///< IoError if missing, InputError if not HDF5
  const std::string& path() const { return path_; }
  hid_t id() const { return file_.get(); }
  void close() { file_.reset(); }

  // ---- writing ----
  void group(const std::string& path); ///< creates the group and its parents if missing
  void write(const std::string& path, const std::vector<double>& v, std::vector<hsize_t> dims = {});
  void write(const std::string& path, const std::vector<std::int64_t>& v,
             std::vector<hsize_t> dims = {});
  void write(const std::string& path, const std::vector<std::int32_t>& v,
             std::vector<hsize_t> dims = {});
  void write(const std::string& path, const std::vector<std::uint8_t>& v,
             std::vector<hsize_t> dims = {});
  void write_strings(const std::string& path, const std::vector<std::string>& v);
  void attr(const std::string& obj, const std::string& name, double v);
  void attr(const std::string& obj, const std::string& name, std::int64_t v);
  void attr(const std::string& obj, const std::string& name, int v) {
    attr(obj, name, std::int64_t(v));
  }
  void attr(const std::string& obj, const std::string& name, const std::string& v);
  void attr(const std::string& obj, const std::string& name, const char* v) {
    attr(obj, name, std::string(v));
  }
  void attr(const std::string& obj, const std::string& name, const std::vector<double>& v);
  void attr(const std::string& obj, const std::string& name, const std::vector<std::int64_t>& v);
  void attr(const std::string& obj, const std::string& name, const std::vector<std::string>& v);

  // ---- reading ----
  bool exists(const std::string& path) const; ///< link exists (parents checked)
  bool is_group(const std::string& path) const;
  std::vector<std::string> children(const std::string& group) const; ///< names, alphabetical
  std::vector<hsize_t> dims(const std::string& path) const;          ///< InputError if missing
  /// read a dataset; `shape` (if given) must match exactly, a 0 entry means "any"
  std::vector<double> read_double(const std::string& path, std::vector<hsize_t> shape = {}) const;
  std::vector<std::int64_t> read_int64(const std::string& path,
                                       std::vector<hsize_t> shape = {}) const;
  std::vector<std::uint8_t> read_uint8(const std::string& path,
                                       std::vector<hsize_t> shape = {}) const;
  std::vector<std::string> read_strings(const std::string& path) const;
  bool has_attr(const std::string& obj, const std::string& name) const;
  double attr_double(const std::string& obj, const std::string& name) const;
  std::int64_t attr_int(const std::string& obj, const std::string& name) const;
  std::string attr_string(const std::string& obj, const std::string& name) const;
  std::vector<double> attr_doubles(const std::string& obj, const std::string& name) const;
  std::vector<std::string> attr_strings(const std::string& obj, const std::string& name) const;
  std::vector<std::string> attr_names(const std::string& obj) const;

  /// InputError "<file>: <object>: <what>"
  [[noreturn]] void fail(const std::string& object, const std::string& what) const;

private:
  File(Id f, std::string path) : file_(std::move(f)), path_(std::move(path)) {}
  Id open_obj(const std::string& path) const;
  Id file_;
  std::string path_;
};

/// Writes to "<final>.tmp-<pid>" and renames onto the final name in commit();
/// destroyed without commit (error, exception) it deletes the temporary file,
/// so a crash never leaves a half file under the final name. The temporary name is
/// also removed when the process is stopped by SIGINT, SIGTERM, SIGHUP or SIGQUIT (a
/// handler unlinks every live temporary, then the signal takes its default action), and
/// the temporaries "<final>.tmp-<pid>" of processes that no longer exist (SIGKILL, power
/// loss) are swept when a new AtomicOutput for the same final name is made.
class AtomicOutput {
public:
  explicit AtomicOutput(std::string final_path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  const std::string& temp_path() const { return tmp_; }
  const std::string& final_path() const { return final_; }
  void commit(); ///< rename temp -> final (IoError on failure)

private:
  std::string final_, tmp_;
  int slot_ = -1; ///< in the signal-cleanup registry
  bool done_ = false;
};

/// Commits two outputs of one run with SIGINT, SIGTERM, SIGHUP and SIGQUIT blocked between
/// the two renames, so that a stop never leaves one of the pair without the other (a
/// SIGKILL between the two renames still can).
void commit_together(AtomicOutput& a, AtomicOutput& b);
/// The same for any number of outputs (in the order given).
void commit_together(const std::vector<AtomicOutput*>& outs);

/// Fails early (IoError naming the option: exit 4, README "Exit codes") if `path` cannot be
/// created: missing directory, a directory, or no write permission. Call before any long work.
void check_writable(const std::string& path, const std::string& option = "--output");

/// Writes the content checksum into the (empty, 512-byte) user block of a closed HDF5 file
/// made by File::create; does nothing to other files. AtomicOutput::commit calls it.
void stamp_checksum(const std::string& path);
/// InputError when a file's content does not match the checksum in its user block. A file
/// without one is read whole once in a child process, and is refused when that child crashes
/// or hangs (libhdf5 can on a corrupted file). File::open_read calls it before HDF5 opens the
/// file.
void verify_checksum(const std::string& path);

/// SHA-256 of a file's bytes, lower-case hex (IoError if unreadable).
std::string sha256_file(const std::string& path);

} // namespace erodem::h5
