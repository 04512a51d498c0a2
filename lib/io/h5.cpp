#include "io/h5.hpp"
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <openssl/evp.h>
#include <signal.h>
#include <sstream>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <type_traits>
#include <unistd.h>

namespace erodem::h5 {
namespace {

// HDF5 prints its own error stack by default; we report our own messages.
struct Quiet {
  Quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};
const Quiet quiet_once;

std::string parent_of(const std::string& path) {
  auto p = path.find_last_of('/');
  return p == 0 ? "/" : path.substr(0, p);
}

template <class T> hid_t mem_type();
template <> hid_t mem_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <> hid_t mem_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <> hid_t mem_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <> hid_t mem_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <class T> hid_t file_type();
template <> hid_t file_type<double>() {
  return H5T_IEEE_F64LE;
}
template <> hid_t file_type<std::int64_t>() {
  return H5T_STD_I64LE;
}
template <> hid_t file_type<std::int32_t>() {
  return H5T_STD_I32LE;
}
template <> hid_t file_type<std::uint8_t>() {
  return H5T_STD_U8LE;
}

Id vlen_string_type() {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

template <class T>
void write_impl(File& f, const std::string& path, const std::vector<T>& v,
                std::vector<hsize_t> dims) {
  if (dims.empty())
    dims = {static_cast<hsize_t>(v.size())};
  hsize_t n = 1;
  for (auto d : dims)
    n *= d;
  if (n != v.size())
    throw Error(Exit::internal, "h5 write " + path + ": shape does not match data");
  f.group(parent_of(path));
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // Chunk + shuffle + deflate large integer datasets; keep floating-point and small ones
  // contiguous: shuffle + deflate gains only 1.1-1.3x on doubles (mantissas are noise: a 25k
  // pore network's 15 MB of doubles became 12 MB) at most of the write's cost, while indices and
  // counts shrink 4-30x (data-schema/README.md "Storage")
  if (n >= 4096 && !std::is_floating_point_v<T>) {
    std::vector<hsize_t> chunk = dims;
    hsize_t row = 1;
    for (std::size_t i = 1; i < dims.size(); ++i)
      row *= dims[i];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 65536 / std::max<hsize_t>(1, row)));
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), 1);
  }
  Id ds(H5Dcreate2(f.id(), path.c_str(), file_type<T>(), space.get(), H5P_DEFAULT, dcpl.get(),
                   H5P_DEFAULT),
        H5Dclose);
  if (!ds.valid())
    throw IoError(f.path() + ": cannot create dataset " + path);
  if (n > 0 && H5Dwrite(ds.get(), mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    throw IoError(f.path() + ": cannot write dataset " + path);
}

void put_attr(File& f, const std::string& obj, const std::string& name, hid_t ftype, hid_t mtype,
              const void* data, std::vector<hsize_t> dims) {
  Id o(H5Oopen(f.id(), obj.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o.valid())
    throw IoError(f.path() + ": cannot open " + obj + " for attribute " + name);
  if (H5Aexists(o.get(), name.c_str()) > 0)
    H5Adelete(o.get(), name.c_str());
  Id space(dims.empty() ? H5Screate(H5S_SCALAR)
                        : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
           H5Sclose);
  Id a(H5Acreate2(o.get(), name.c_str(), ftype, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid() || H5Awrite(a.get(), mtype, data) < 0)
    throw IoError(f.path() + ": cannot write attribute " + obj + "@" + name);
}

} // namespace

namespace {
// Content checksum (data-schema/README.md): every file erodem writes has a 512-byte HDF5 user
// block; when the output is committed, "erodem-sha256 v1 <64 hex>\n" is written there, the SHA-256
// of every byte after the user block. Readers check it before HDF5 parses anything, so a damaged
// file is refused (exit 3) instead of crashing libhdf5 (a flipped bit in an object header or in the
// global heap of a string killed every reader with SIGSEGV) or being read with changed values. h5py
// and h5dump skip the user block.
constexpr std::size_t user_block = 512;
constexpr char hdf5_signature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
const std::string stamp_magic = "erodem-sha256 v1 ";

std::string hex_of(const unsigned char* md, unsigned len) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < len; ++i) {
    s += hex[md[i] >> 4];
    s += hex[md[i] & 15];
  }
  return s;
}

// SHA-256 of the bytes of `path` from `offset` to the end
std::string sha256_from(const std::string& path, std::size_t offset) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError(path + ": cannot open for hashing");
  in.seekg(static_cast<std::streamoff>(offset));
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr);
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (in.gcount() > 0)
      EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &len);
  return hex_of(md, len);
}

enum class Block { none, empty, stamped, damaged };

// what the first bytes of a file say: no user block before the HDF5 signature, an empty
// (all-zero) one, our stamp (with its hash), or anything else (a damaged stamp)
Block read_block(const std::string& path, std::string& hash) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> b(user_block + sizeof hdf5_signature, 0);
  in.read(b.data(), static_cast<std::streamsize>(b.size()));
  if (in.gcount() < static_cast<std::streamsize>(b.size()) ||
      std::memcmp(b.data() + user_block, hdf5_signature, sizeof hdf5_signature) != 0)
    return Block::none;
  if (std::all_of(b.begin(), b.begin() + user_block, [](char c) { return c == 0; }))
    return Block::empty;
  const std::string head(b.data(), stamp_magic.size() + 65);
  if (head.compare(0, stamp_magic.size(), stamp_magic) != 0 || head.back() != '\n')
    return Block::damaged;
  hash = head.substr(stamp_magic.size(), 64);
  if (hash.find_first_not_of("0123456789abcdef") != std::string::npos)
    return Block::damaged;
  for (std::size_t i = stamp_magic.size() + 65; i < user_block; ++i)
    if (b[i] != 0)
      return Block::damaged;
  return Block::stamped;
}
} // namespace

void stamp_checksum(const std::string& path) {
  std::string unused;
  if (read_block(path, unused) != Block::empty)
    return; // not one of our HDF5 files (a JSON or CSV output), or stamped already
  const std::string line = stamp_magic + sha256_from(path, user_block) + "\n";
  std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
  f.seekp(0);
  f.write(line.data(), static_cast<std::streamsize>(line.size()));
  f.flush();
  if (!f)
    throw IoError(path + ": cannot write the content checksum");
}

namespace {
// reads every attribute and dataset of an open file (what h5dump would), converting each to
// its native type; the probe child's work
// every element of an attribute or dataset of type t and space sp, read as its native type
// (at most `cap` bytes; VL data are leaked: the child exits at once)
template <class Read> void read_native(hid_t t, hid_t sp, std::size_t cap, Read&& read) {
  const hid_t nt = t >= 0 ? H5Tget_native_type(t, H5T_DIR_ASCEND) : -1;
  const hssize_t n = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : -1;
  const std::size_t sz = nt >= 0 ? H5Tget_size(nt) : 0;
  if (n >= 0 && sz > 0 && std::size_t(n) < cap / sz) {
    std::vector<unsigned char> buf(std::size_t(n) * sz + 1);
    read(nt, buf.data());
  }
}

herr_t read_attr(hid_t loc, const char* name, const H5A_info_t*, void*) {
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  if (a < 0)
    return 0;
  read_native(H5Aget_type(a), H5Aget_space(a), std::size_t(1) << 30,
              [&](hid_t nt, void* buf) { H5Aread(a, nt, buf); });
  H5Aclose(a);
  return 0;
}

herr_t read_object(hid_t root, const char* name, const H5L_info_t*, void*) {
  const hid_t o = H5Oopen(root, name, H5P_DEFAULT);
  if (o < 0)
    return 0;
  hsize_t idx = 0;
  H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, &idx, read_attr, nullptr);
  if (H5Iget_type(o) == H5I_DATASET)
    read_native(H5Dget_type(o), H5Dget_space(o), std::size_t(1) << 33,
                [&](hid_t nt, void* buf) { H5Dread(o, nt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); });
  H5Oclose(o);
  return 0;
}

// A file without our checksum (another program's, or ours before 2026-12-16) is read once in
// a child process first: libhdf5 1.10 can crash (SIGSEGV in H5HG_read) or loop for ever on a
// corrupted one (tests/fuzz, make fuzz), and a crash must be a refusal, not our crash.
void probe_unstamped(const std::string& path) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  const unsigned limit = 20u + unsigned((ec ? 0 : bytes) >> 24); // + 1 s per 16 MB
  std::fflush(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0)
    return; // cannot probe: read it directly as before
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL); // a killed parent takes the probe with it
    if (::getppid() != parent)
      ::_exit(0); // it died before the prctl
    ::signal(SIGALRM, SIG_DFL);
    ::alarm(limit);
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f >= 0) {
      hsize_t idx = 0;
      H5Aiterate2(f, H5_INDEX_NAME, H5_ITER_INC, &idx, read_attr, nullptr); // the root's
      H5Lvisit(f, H5_INDEX_NAME, H5_ITER_INC, read_object, nullptr);
    }
    ::_exit(0); // no atexit: the parent's open files are not touched
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  // a sanitizer or fuzzer build catches the crash and exits 1 instead of dying by the signal
  if (WIFEXITED(st) && WEXITSTATUS(st) != 0)
    throw InputError(path + ": damaged file: the HDF5 library crashed reading it (exit " +
                     std::to_string(WEXITSTATUS(st)) + ")");
  if (WIFSIGNALED(st)) {
    const int sig = WTERMSIG(st);
    throw InputError(path + (sig == SIGALRM
                                 ? ": damaged file: reading it did not finish in " +
                                       std::to_string(limit) + " s (the HDF5 library loops on it)"
                                 : ": damaged file: the HDF5 library crashed reading it (signal " +
                                       std::to_string(sig) + ")"));
  }
}
} // namespace

void verify_checksum(const std::string& path) {
  std::string want;
  switch (read_block(path, want)) {
  case Block::none:
  case Block::empty:
    // written before 2026-12-16 or by another program: no checksum; read it in a child first
    if (H5Fis_hdf5(path.c_str()) > 0)
      probe_unstamped(path);
    return;
  case Block::damaged:
    throw InputError(path + ": damaged file: the user block before the HDF5 data holds no "
                            "valid erodem checksum");
  case Block::stamped:
    if (sha256_from(path, user_block) != want)
      throw InputError(path + ": damaged file: its content does not match the SHA-256 "
                              "written with it (a changed byte: corrupted in storage or "
                              "transfer, or edited outside erodem; `h5repack` makes an "
                              "unchecked copy)");
  }
}

File File::create(const std::string& path) {
  Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  if (!fcpl.valid() || H5Pset_userblock(fcpl.get(), user_block) < 0)
    throw IoError(path + ": cannot set up the file creation properties");
  Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
  if (!f.valid())
    throw IoError(path + ": cannot create file: " + std::strerror(errno));
  return File(std::move(f), path);
}

File File::open_read(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw IoError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    throw IoError(path + ": is a directory");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe)
      throw IoError(path + ": cannot open for reading");
  }
  verify_checksum(path); // before HDF5 parses a byte of it
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(path + ": not an HDF5 file (or truncated/corrupt)");
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid())
    throw InputError(path + ": cannot be opened as HDF5 (truncated or corrupt?)");
  return File(std::move(f), path);
}

void File::fail(const std::string& object, const std::string& what) const {
  throw InputError(path_ + ": " + object + ": " + what);
}

void File::group(const std::string& path) {
  if (path == "/" || path.empty())
    return;
  if (exists(path)) {
    if (!is_group(path))
      throw IoError(path_ + ": " + path + " exists and is not a group");
    return;
  }
  group(parent_of(path));
  Id g(H5Gcreate2(file_.get(), path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.valid())
    throw IoError(path_ + ": cannot create group " + path);
}

void File::write(const std::string& p, const std::vector<double>& v, std::vector<hsize_t> d) {
  write_impl(*this, p, v, d);
}
void File::write(const std::string& p, const std::vector<std::int64_t>& v, std::vector<hsize_t> d) {
  write_impl(*this, p, v, d);
}
void File::write(const std::string& p, const std::vector<std::int32_t>& v, std::vector<hsize_t> d) {
  write_impl(*this, p, v, d);
}
void File::write(const std::string& p, const std::vector<std::uint8_t>& v, std::vector<hsize_t> d) {
  write_impl(*this, p, v, d);
}

void File::write_strings(const std::string& path, const std::vector<std::string>& v) {
  group(parent_of(path));
  Id t = vlen_string_type();
  hsize_t n = v.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id ds(H5Dcreate2(file_.get(), path.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT,
                   H5P_DEFAULT),
        H5Dclose);
  std::vector<const char*> ptrs;
  for (auto& s : v)
    ptrs.push_back(s.c_str());
  if (!ds.valid() ||
      (n > 0 && H5Dwrite(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0))
    throw IoError(path_ + ": cannot write dataset " + path);
}

void File::attr(const std::string& obj, const std::string& name, double v) {
  put_attr(*this, obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, {});
}
void File::attr(const std::string& obj, const std::string& name, std::int64_t v) {
  put_attr(*this, obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, {});
}
void File::attr(const std::string& obj, const std::string& name, const std::string& v) {
  Id t = vlen_string_type();
  const char* p = v.c_str();
  put_attr(*this, obj, name, t.get(), t.get(), &p, {});
}
void File::attr(const std::string& obj, const std::string& name, const std::vector<double>& v) {
  put_attr(*this, obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), {v.size()});
}
void File::attr(const std::string& obj, const std::string& name,
                const std::vector<std::int64_t>& v) {
  put_attr(*this, obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, v.data(), {v.size()});
}
void File::attr(const std::string& obj, const std::string& name,
                const std::vector<std::string>& v) {
  Id t = vlen_string_type();
  std::vector<const char*> ptrs;
  for (auto& s : v)
    ptrs.push_back(s.c_str());
  put_attr(*this, obj, name, t.get(), t.get(), ptrs.data(), {v.size()});
}

bool File::exists(const std::string& path) const {
  if (path == "/")
    return true;
  // check every prefix: H5Lexists fails on a missing intermediate group
  std::size_t pos = 0;
  while ((pos = path.find('/', pos + 1)) != std::string::npos) {
    std::string pre = path.substr(0, pos);
    if (H5Lexists(file_.get(), pre.c_str(), H5P_DEFAULT) <= 0)
      return false;
  }
  return H5Lexists(file_.get(), path.c_str(), H5P_DEFAULT) > 0 &&
         H5Oexists_by_name(file_.get(), path.c_str(), H5P_DEFAULT) > 0;
}

bool File::is_group(const std::string& path) const {
  if (!exists(path))
    return false;
  H5O_info_t info;
  if (H5Oget_info_by_name2(file_.get(), path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
    return false;
  return info.type == H5O_TYPE_GROUP;
}

std::vector<std::string> File::children(const std::string& group) const {
  std::vector<std::string> out;
  if (!is_group(group))
    return out;
  Id g(H5Gopen2(file_.get(), group.c_str(), H5P_DEFAULT), H5Gclose);
  H5G_info_t info;
  H5Gget_info(g.get(), &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t len =
        H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0)
      continue;
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), len + 1,
                       H5P_DEFAULT);
    out.push_back(name);
  }
  return out;
}

Id File::open_obj(const std::string& path) const {
  if (!exists(path))
    fail(path, "missing");
  Id ds(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid())
    fail(path, "is not a dataset");
  return ds;
}

std::vector<hsize_t> File::dims(const std::string& path) const {
  Id ds = open_obj(path);
  Id space(H5Dget_space(ds.get()), H5Sclose);
  int nd = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(nd, 0)));
  if (nd > 0)
    H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
  return d;
}

namespace {
std::string shape_str(const std::vector<hsize_t>& d) {
  std::ostringstream s;
  s << "(";
  for (std::size_t i = 0; i < d.size(); ++i)
    s << (i ? "," : "") << d[i];
  s << ")";
  return s.str();
}
template <class T>
std::vector<T> read_impl(const File& f, const std::string& path, const std::vector<hsize_t>& shape,
                         H5T_class_t want_class) {
  auto d = f.dims(path);
  if (!shape.empty()) {
    bool ok = d.size() == shape.size();
    for (std::size_t i = 0; ok && i < d.size(); ++i)
      ok = shape[i] == 0 || shape[i] == d[i];
    if (!ok)
      f.fail(path, "has shape " + shape_str(d) + ", expected " + shape_str(shape));
  }
  Id ds(H5Dopen2(f.id(), path.c_str(), H5P_DEFAULT), H5Dclose);
  Id t(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(t.get()) != want_class)
    f.fail(path, "has the wrong data type");
  hsize_t n = 1;
  for (auto x : d)
    n *= x;
  std::vector<T> v(n);
  if (n > 0 && H5Dread(ds.get(), mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    f.fail(path, "cannot be read (truncated file?)");
  return v;
}
} // namespace

std::vector<double> File::read_double(const std::string& p, std::vector<hsize_t> s) const {
  return read_impl<double>(*this, p, s, H5T_FLOAT);
}
std::vector<std::int64_t> File::read_int64(const std::string& p, std::vector<hsize_t> s) const {
  return read_impl<std::int64_t>(*this, p, s, H5T_INTEGER);
}
std::vector<std::uint8_t> File::read_uint8(const std::string& p, std::vector<hsize_t> s) const {
  return read_impl<std::uint8_t>(*this, p, s, H5T_INTEGER);
}

std::vector<std::string> File::read_strings(const std::string& path) const {
  auto d = dims(path);
  if (d.size() != 1)
    fail(path, "expected a 1-d string dataset");
  Id ds(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
  Id t(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_STRING || !H5Tis_variable_str(t.get()))
    fail(path, "is not a variable-length string dataset");
  std::vector<char*> ptrs(d[0], nullptr);
  Id mt = vlen_string_type();
  if (d[0] > 0 && H5Dread(ds.get(), mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
    fail(path, "cannot be read");
  std::vector<std::string> out;
  for (auto p : ptrs)
    out.emplace_back(p ? p : "");
  Id space(H5Dget_space(ds.get()), H5Sclose);
  if (d[0] > 0)
    H5Dvlen_reclaim(mt.get(), space.get(), H5P_DEFAULT, ptrs.data());
  return out;
}

bool File::has_attr(const std::string& obj, const std::string& name) const {
  if (!exists(obj))
    return false;
  return H5Aexists_by_name(file_.get(), obj.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

namespace {
Id open_attr(const File& f, const std::string& obj, const std::string& name) {
  if (!f.has_attr(obj, name))
    f.fail(obj, "missing attribute '" + name + "'");
  return Id(H5Aopen_by_name(f.id(), obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
}
hssize_t attr_count(const Id& a) {
  Id s(H5Aget_space(a.get()), H5Sclose);
  return H5Sget_simple_extent_npoints(s.get());
}
} // namespace

double File::attr_double(const std::string& obj, const std::string& name) const {
  Id a = open_attr(*this, obj, name);
  Id t(H5Aget_type(a.get()), H5Tclose);
  auto cls = H5Tget_class(t.get());
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || attr_count(a) != 1)
    fail(obj, "attribute '" + name + "' is not a number");
  double v = 0;
  H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v);
  return v;
}
std::int64_t File::attr_int(const std::string& obj, const std::string& name) const {
  Id a = open_attr(*this, obj, name);
  Id t(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_INTEGER || attr_count(a) != 1)
    fail(obj, "attribute '" + name + "' is not an integer");
  std::int64_t v = 0;
  H5Aread(a.get(), H5T_NATIVE_INT64, &v);
  return v;
}
std::string File::attr_string(const std::string& obj, const std::string& name) const {
  Id a = open_attr(*this, obj, name);
  Id t(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_STRING || attr_count(a) != 1)
    fail(obj, "attribute '" + name + "' is not a string");
  if (H5Tis_variable_str(t.get())) {
    Id mt = vlen_string_type();
    char* p = nullptr;
    H5Aread(a.get(), mt.get(), &p);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  std::size_t n = H5Tget_size(t.get());
  std::string s(n, '\0');
  H5Aread(a.get(), t.get(), s.data());
  return std::string(s.c_str());
}
std::vector<double> File::attr_doubles(const std::string& obj, const std::string& name) const {
  Id a = open_attr(*this, obj, name);
  Id t(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_FLOAT && H5Tget_class(t.get()) != H5T_INTEGER)
    fail(obj, "attribute '" + name + "' is not numeric");
  std::vector<double> v(static_cast<std::size_t>(attr_count(a)));
  if (!v.empty())
    H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data());
  return v;
}
std::vector<std::string> File::attr_strings(const std::string& obj, const std::string& name) const {
  Id a = open_attr(*this, obj, name);
  Id t(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(t.get()) != H5T_STRING || !H5Tis_variable_str(t.get()))
    fail(obj, "attribute '" + name + "' is not a variable-length string array");
  const auto n = static_cast<std::size_t>(attr_count(a));
  std::vector<char*> ptrs(n, nullptr);
  Id mt = vlen_string_type();
  if (n > 0 && H5Aread(a.get(), mt.get(), ptrs.data()) < 0)
    fail(obj, "attribute '" + name + "' cannot be read");
  std::vector<std::string> out;
  for (char* p : ptrs) {
    out.emplace_back(p ? p : "");
    H5free_memory(p);
  }
  return out;
}

std::vector<std::string> File::attr_names(const std::string& obj) const {
  std::vector<std::string> out;
  Id o(H5Oopen(file_.get(), obj.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o.valid())
    return out;
  H5O_info_t info;
  H5Oget_info2(o.get(), &info, H5O_INFO_NUM_ATTRS);
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    ssize_t len =
        H5Aget_name_by_idx(o.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Aget_name_by_idx(o.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), len + 1,
                       H5P_DEFAULT);
    out.push_back(name);
  }
  return out;
}

namespace {
// Temporaries to unlink on a stop signal: fixed storage, written only outside the handler
// (a slot's path is complete before its flag is set), read by the handler with unlink(2)
// only, which is async-signal-safe.
constexpr int n_slots = 16;
constexpr std::size_t slot_len = 4096;
char slot_path[n_slots][slot_len];
volatile std::sig_atomic_t slot_used[n_slots];
constexpr int stop_signals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};
constexpr int n_stop = 4;
struct sigaction previous_action[n_stop]; // restored (and so chained to) by the handler

extern "C" void unlink_temporaries(int sig) {
  for (int i = 0; i < n_slots; ++i)
    if (slot_used[i])
      ::unlink(slot_path[i]);
  for (int k = 0; k < n_stop; ++k)
    if (stop_signals[k] == sig)
      ::sigaction(sig, &previous_action[k], nullptr);
  ::raise(sig); // pending until this handler returns, then the previous action takes it
}

// installs the handler where it is not the current one (once per process in a tool; again
// after someone else replaced it), keeping the previous action to chain to; a signal the
// caller ignores (nohup: SIGHUP) stays ignored
void install_stop_handler() {
  for (int k = 0; k < n_stop; ++k) {
    struct sigaction cur {};
    if (::sigaction(stop_signals[k], nullptr, &cur) != 0)
      continue;
    if (cur.sa_handler == SIG_IGN || cur.sa_handler == unlink_temporaries)
      continue;
    struct sigaction sa {};
    sa.sa_handler = unlink_temporaries;
    sigemptyset(&sa.sa_mask);
    for (int t : stop_signals)
      sigaddset(&sa.sa_mask, t);
    previous_action[k] = cur;
    ::sigaction(stop_signals[k], &sa, nullptr);
  }
}

int register_temporary(const std::string& path) {
  install_stop_handler();
  if (path.size() >= slot_len)
    return -1;
  for (int i = 0; i < n_slots; ++i)
    if (!slot_used[i]) {
      std::memcpy(slot_path[i], path.c_str(), path.size() + 1);
      slot_used[i] = 1;
      return i;
    }
  return -1; // more than n_slots live outputs: the destructor still cleans up
}

void release_temporary(int slot) {
  if (slot >= 0)
    slot_used[slot] = 0;
}

// "<final>.tmp-<pid>" files of processes that are gone (killed with SIGKILL). The pid is
// tested on this host: on a shared file system a writer of the same final name on another
// node would look gone, but two runs writing one output at once is already a clash (the
// campaign's make never does it).
void sweep_stale_temporaries(const std::string& final_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(final_path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string prefix = p.filename().string() + ".tmp-";
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0)
      continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9)
      continue;
    const long v = std::stol(pid);
    if (v > 0 && ::kill(pid_t(v), 0) != 0 && errno == ESRCH)
      fs::remove(it->path(), ec);
  }
}
} // namespace

AtomicOutput::AtomicOutput(std::string final_path) : final_(std::move(final_path)) {
  tmp_ = final_ + ".tmp-" + std::to_string(::getpid());
  sweep_stale_temporaries(final_);
  slot_ = register_temporary(tmp_);
}
AtomicOutput::~AtomicOutput() {
  if (!done_)
    std::remove(tmp_.c_str());
  release_temporary(slot_);
}
void AtomicOutput::commit() {
  stamp_checksum(tmp_); // HDF5 outputs: the content checksum in the user block
  if (std::rename(tmp_.c_str(), final_.c_str()) != 0)
    throw IoError(final_ + ": cannot rename temporary file into place: " + std::strerror(errno));
  done_ = true;
  release_temporary(slot_);
  slot_ = -1;
}

void commit_together(AtomicOutput& a, AtomicOutput& b) {
  commit_together(std::vector<AtomicOutput*>{&a, &b});
}

void commit_together(const std::vector<AtomicOutput*>& outs) {
  sigset_t block, old;
  sigemptyset(&block);
  for (int s : stop_signals)
    sigaddset(&block, s);
  ::sigprocmask(SIG_BLOCK, &block, &old);
  try {
    for (AtomicOutput* o : outs)
      o->commit();
  } catch (...) {
    ::sigprocmask(SIG_SETMASK, &old, nullptr);
    throw;
  }
  ::sigprocmask(SIG_SETMASK, &old, nullptr);
}

void check_writable(const std::string& path, const std::string& option) {
  namespace fs = std::filesystem;
  if (path.empty())
    throw UsageError(option + ": an output path is required");
  fs::path p(path);
  fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  // an output that cannot be written is an I/O failure (exit 4, README "Exit codes")
  if (!fs::is_directory(dir, ec))
    throw IoError(option + " " + path + ": directory " + dir.string() + " does not exist");
  if (fs::is_directory(p, ec))
    throw IoError(option + " " + path + ": is a directory");
  if (::access(dir.c_str(), W_OK) != 0)
    throw IoError(option + " " + path + ": directory " + dir.string() + " is not writable");
}

std::string sha256_file(const std::string& path) {
  return sha256_from(path, 0);
}

} // namespace erodem::h5
