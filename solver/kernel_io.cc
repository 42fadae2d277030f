#include "solver/kernel_io.h"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/statvfs.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "solver/composite.h"

namespace viab {
namespace {

// The HDF5 library is built without thread safety on Debian; serialise all use.
std::mutex& Hdf5Mutex() {
  static std::mutex m;
  return m;
}

void SilenceHdf5() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

// Closes an HDF5 handle when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

uint32_t Crc32(const std::vector<float>& values) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* bytes = reinterpret_cast<const Bytef*>(values.data());
  size_t left = values.size() * sizeof(float);
  while (left > 0) {
    const uInt chunk = static_cast<uInt>(std::min<size_t>(left, 1u << 30));
    crc = crc32(crc, bytes, chunk);
    bytes += chunk;
    left -= chunk;
  }
  return static_cast<uint32_t>(crc);
}

// The user block in front of the HDF5 part (HDF5 skips it: its superblock sits at 512):
// magic, the length of the HDF5 part and its CRC-32, little-endian. A file is only ever
// handed to libhdf5 after this matches, because libhdf5 1.10 crashes on some damaged files
// (tests/fuzz/known/) and a crash would take viabd down with it.
constexpr size_t kUserBlock = 512;
constexpr char kBlockMagic[8] = {'V', 'I', 'A', 'B', 'C', 'R', 'C', '1'};

absl::StatusOr<uint32_t> FileCrc32(std::FILE* f, uint64_t offset, uint64_t length) {
  if (std::fseek(f, static_cast<long>(offset), SEEK_SET) != 0) {
    return absl::DataLossError("cannot seek");
  }
  std::vector<unsigned char> buf(1 << 20);
  uLong crc = crc32(0L, Z_NULL, 0);
  uint64_t left = length;
  while (left > 0) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(left, buf.size()));
    const size_t got = std::fread(buf.data(), 1, want, f);
    if (got != want) return absl::DataLossError("shorter than its checksum header says");
    crc = crc32(crc, buf.data(), static_cast<uInt>(got));
    left -= got;
  }
  return static_cast<uint32_t>(crc);
}

void PutLe(unsigned char* p, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
uint64_t GetLe(const unsigned char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
  return v;
}

// Fills the user block of a closed HDF5 file with the checksum of everything after it.
absl::Status SealFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "r+b");
  if (f == nullptr)
    return absl::InternalError(absl::StrCat("open ", path, ": ", std::strerror(errno)));
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  absl::Status status;
  if (size < static_cast<long>(kUserBlock)) {
    status = absl::InternalError(absl::StrCat(path, ": HDF5 file shorter than its user block"));
  } else {
    const uint64_t length = static_cast<uint64_t>(size) - kUserBlock;
    absl::StatusOr<uint32_t> crc = FileCrc32(f, kUserBlock, length);
    unsigned char block[kUserBlock] = {};
    std::memcpy(block, kBlockMagic, sizeof kBlockMagic);
    PutLe(block + 8, length, 8);
    PutLe(block + 16, crc.ok() ? *crc : 0, 4);
    if (!crc.ok() || std::fseek(f, 0, SEEK_SET) != 0 ||
        std::fwrite(block, 1, kUserBlock, f) != kUserBlock || std::fflush(f) != 0) {
      status = absl::InternalError(absl::StrCat("sealing ", path, ": write failed"));
    }
  }
  std::fclose(f);
  return status;
}

// Checks the user block's checksum against the file; the message says what is wrong.
absl::Status CheckSeal(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  unsigned char block[kUserBlock];
  const size_t got = std::fread(block, 1, kUserBlock, f);
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  absl::Status status;
  static const unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (got != kUserBlock || std::memcmp(block, kBlockMagic, sizeof kBlockMagic) != 0) {
    status = absl::DataLossError(
        got >= sizeof kHdf5Signature && std::memcmp(block, kHdf5Signature, 8) == 0
            ? "an HDF5 file without Viab's checksum header (kernel format 1, or not a kernel): "
              "re-solve it, or re-write it with this version"
            : "not a Viab kernel file (no checksum header), or its header is damaged");
  } else {
    const uint64_t length = GetLe(block + 8, 8);
    const uint32_t expected = static_cast<uint32_t>(GetLe(block + 16, 4));
    if (static_cast<uint64_t>(size) != kUserBlock + length) {
      status = absl::DataLossError(
          absl::StrCat("truncated or extended: ", size - static_cast<long>(kUserBlock),
                       " bytes after the header, it says ", length));
    } else {
      absl::StatusOr<uint32_t> crc = FileCrc32(f, kUserBlock, length);
      if (!crc.ok()) {
        status = crc.status();
      } else if (*crc != expected) {
        status = absl::DataLossError("file checksum mismatch (the file is corrupted)");
      }
    }
  }
  std::fclose(f);
  return status;
}

// A spec longer than this is stored as a dataset (HDF5 attributes hold under 64 KiB).
constexpr size_t kMaxSpecAttributeBytes = 32 << 10;

// Every value finite; the error names the first node that is not.
absl::Status CheckValuesFinite(const Kernel& k) {
  for (size_t i = 0; i < k.values.size(); ++i) {
    if (!std::isfinite(k.values[i])) {
      return absl::InvalidArgumentError(absl::StrCat("value: node ", i, " holds ", k.values[i],
                                                     " (a kernel's values must be finite)"));
    }
  }
  return absl::OkStatus();
}

// --- writing ---------------------------------------------------------------------------

bool WriteStringAttr(hid_t obj, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<size_t>(1, value.size()));
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  return attr.ok() && H5Awrite(attr.get(), type.get(), padded.data()) >= 0;
}

template <typename T>
bool WriteScalarAttr(hid_t obj, const char* name, hid_t type, T value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return attr.ok() && H5Awrite(attr.get(), type, &value) >= 0;
}

bool WriteStrings(hid_t loc, const char* name, const std::vector<std::string>& values) {
  size_t width = 1;
  for (const std::string& s : values) width = std::max(width, s.size());
  std::vector<char> buf(width * std::max<size_t>(1, values.size()), '\0');
  for (size_t i = 0; i < values.size(); ++i)
    std::memcpy(&buf[i * width], values[i].data(), values[i].size());
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), width);
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const hsize_t dims[1] = {values.size()};
  Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle ds(H5Dcreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            H5Dclose);
  return ds.ok() && (values.empty() || H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                                buf.data()) >= 0);
}

template <typename T>
bool WriteArray(hid_t loc, const char* name, hid_t mem_type, hid_t file_type,
                const std::vector<T>& values, const std::vector<hsize_t>& dims) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle ds(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            H5Dclose);
  return ds.ok() && (values.empty() || H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                                values.data()) >= 0);
}

// /stats/verification (viabsolve verify): scalars as attributes, one row per case, one per
// stored leak.
bool WriteVerification(hid_t stats, const Verification& v) {
  Handle g(H5Gcreate2(stats, "verification", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.ok()) return false;
  const hid_t h = g.get();
  std::vector<std::string> policy, wind, face;
  std::vector<int64_t> viable, leaks, nonviable, driven;
  std::vector<double> upper, first, time, start;
  std::vector<int32_t> which;
  for (const VerifyCase& c : v.cases) {
    policy.push_back(c.policy);
    wind.push_back(c.wind);
    viable.push_back(c.viable_starts);
    leaks.push_back(c.leaks);
    upper.push_back(c.leak_upper95);
    nonviable.push_back(c.nonviable_starts);
    driven.push_back(c.driven_out);
    first.push_back(c.first_leak_s);
  }
  const hsize_t width = v.leaks.empty() ? 0 : v.leaks[0].start.size();
  for (const VerifyLeak& l : v.leaks) {
    which.push_back(l.verify_case);
    time.push_back(l.time);
    face.push_back(l.face);
    start.insert(start.end(), l.start.begin(), l.start.end());
  }
  const hsize_t rows = v.cases.size(), count = v.leaks.size();
  return WriteScalarAttr<int64_t>(h, "samples", H5T_NATIVE_INT64, v.samples) &&
         WriteScalarAttr<double>(h, "horizon_s", H5T_NATIVE_DOUBLE, v.horizon) &&
         WriteScalarAttr<uint64_t>(h, "seed", H5T_NATIVE_UINT64, v.seed) &&
         WriteScalarAttr<double>(h, "tau_s", H5T_NATIVE_DOUBLE, v.tau) &&
         WriteScalarAttr<double>(h, "max_step_s", H5T_NATIVE_DOUBLE, v.max_step) &&
         WriteScalarAttr<double>(h, "wall_seconds", H5T_NATIVE_DOUBLE, v.wall_seconds) &&
         WriteScalarAttr<int32_t>(h, "threads", H5T_NATIVE_INT32, v.threads) &&
         WriteStringAttr(h, "note", v.note) && WriteStrings(h, "case_policy", policy) &&
         WriteStrings(h, "case_wind", wind) &&
         WriteArray(h, "viable_starts", H5T_NATIVE_INT64, H5T_STD_I64LE, viable, {rows}) &&
         WriteArray(h, "leak_count", H5T_NATIVE_INT64, H5T_STD_I64LE, leaks, {rows}) &&
         WriteArray(h, "leak_upper95", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, upper, {rows}) &&
         WriteArray(h, "first_leak_s", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, first, {rows}) &&
         WriteArray(h, "nonviable_starts", H5T_NATIVE_INT64, H5T_STD_I64LE, nonviable, {rows}) &&
         WriteArray(h, "tightness_driven_out", H5T_NATIVE_INT64, H5T_STD_I64LE, driven, {rows}) &&
         WriteArray(h, "leak_case", H5T_NATIVE_INT32, H5T_STD_I32LE, which, {count}) &&
         WriteArray(h, "leak_time_s", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, time, {count}) &&
         WriteArray(h, "leak_start", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, start, {count, width}) &&
         WriteStrings(h, "leak_face", face);
}

// One kernel's items under `f` (the file's root, or a composite's part group): a composite's
// root has no value, and its parts follow (WriteFile). False if HDF5 refused one.
bool WriteContents(hid_t f, const Kernel& k) {
  const bool composite = k.composite != nullptr;
  bool ok =
      WriteStringAttr(f, "format", kKernelFormat) &&
      WriteScalarAttr<int32_t>(f, "format_version", H5T_NATIVE_INT32,
                               composite ? kCompositeKernelFormatVersion : kKernelFormatVersion) &&
      WriteStringAttr(f, "name", k.name) && WriteStringAttr(f, "model", k.model) &&
      WriteScalarAttr<int32_t>(f, "complete", H5T_NATIVE_INT32, k.complete ? 1 : 0) &&
      // An attribute holds under 64 KiB: a longer spec is a one-string dataset.
      (k.spec_json.size() <= kMaxSpecAttributeBytes ? WriteStringAttr(f, "spec_json", k.spec_json)
                                                    : WriteStrings(f, "spec_json", {k.spec_json}));
  const int n = k.grid.dims();
  // The value function.
  std::vector<hsize_t> dims;
  for (int i = 0; i < n; ++i) dims.push_back(k.grid.nodes(i));
  if (!composite) {
    ok = ok && WriteArray(f, "value", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, k.values, dims);
    Handle ds(H5Dopen2(f, "value", H5P_DEFAULT), H5Dclose);
    ok = ok && ds.ok() &&
         WriteScalarAttr<uint32_t>(ds.get(), "crc32", H5T_NATIVE_UINT32, Crc32(k.values));
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) names.push_back(k.grid.axis(i).name);
    std::string joined;
    for (int i = 0; i < n; ++i) joined += (i ? "," : "") + names[i];
    ok = ok && WriteStringAttr(ds.get(), "dimensions", joined);
  }
  // The axes.
  {
    Handle axes(H5Gcreate2(f, "axes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    std::vector<std::string> names, units, boundaries;
    std::vector<double> lower, upper;
    std::vector<int32_t> nodes;
    for (const GridAxis& a : k.grid.axes()) {
      names.push_back(a.name);
      units.push_back(a.unit);
      boundaries.push_back(BoundaryName(a.boundary));
      lower.push_back(a.lower);
      upper.push_back(a.upper);
      nodes.push_back(a.nodes);
    }
    const std::vector<hsize_t> d1 = {static_cast<hsize_t>(n)};
    ok = ok && axes.ok() && WriteStrings(axes.get(), "names", names) &&
         WriteStrings(axes.get(), "units", units) &&
         WriteStrings(axes.get(), "boundary", boundaries) &&
         WriteArray(axes.get(), "lower", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, lower, d1) &&
         WriteArray(axes.get(), "upper", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, upper, d1) &&
         WriteArray(axes.get(), "nodes", H5T_NATIVE_INT32, H5T_STD_I32LE, nodes, d1);
    for (int i = 0; ok && i < n; ++i) {
      std::vector<double> c(k.grid.nodes(i));
      for (int j = 0; j < k.grid.nodes(i); ++j) c[j] = k.grid.coordinate(i, j);
      const std::string nm = absl::StrCat("coordinates_", i);
      ok = WriteArray(axes.get(), nm.c_str(), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, c,
                      {static_cast<hsize_t>(c.size())});
    }
  }
  // The model: parameters and candidate sets.
  {
    Handle model(H5Gcreate2(f, "model", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    ok = ok && model.ok();
    std::vector<std::string> pnames;
    std::vector<double> pvalues;
    for (const auto& [name, value] : k.parameters) {
      pnames.push_back(name);
      pvalues.push_back(value);
    }
    ok = ok && WriteStrings(model.get(), "parameter_names", pnames) &&
         WriteArray(model.get(), "parameter_values", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, pvalues,
                    {static_cast<hsize_t>(pvalues.size())});
    for (auto [label, vars, set] :
         {std::tuple{"controls", &k.control_variables, &k.controls},
          std::tuple{"disturbances", &k.disturbance_variables, &k.disturbances}}) {
      Handle g(H5Gcreate2(model.get(), label, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      ok = ok && g.ok();
      std::vector<std::string> names, units;
      for (const Variable& v : *vars) {
        names.push_back(v.name);
        units.push_back(v.unit);
      }
      ok = ok && WriteStrings(g.get(), "names", names) && WriteStrings(g.get(), "units", units);
      for (int j = 0; ok && j < set->components(); ++j) {
        const std::string nm = absl::StrCat("values_", j);
        ok = WriteArray(g.get(), nm.c_str(), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, set->values(j),
                        {static_cast<hsize_t>(set->values(j).size())});
      }
    }
  }
  // The solver's statistics.
  {
    const SolveStats& s = k.stats;
    Handle st(H5Gcreate2(f, "stats", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    ok = ok && st.ok() && WriteStringAttr(st.get(), "algorithm", AlgorithmName(s.algorithm)) &&
         WriteStringAttr(st.get(), "soundness", SoundnessName(s.soundness)) &&
         WriteStringAttr(st.get(), "soundness_note", s.soundness_note) &&
         WriteStringAttr(st.get(), "bounds", s.bounds) &&
         WriteStringAttr(st.get(), "scheme", SchemeName(s.scheme)) &&
         WriteStringAttr(st.get(), "time_step", TimeStepName(s.time_step)) &&
         WriteStringAttr(st.get(), "description", s.description) &&
         WriteStringAttr(st.get(), "stop_reason", StopReasonName(s.stop_reason)) &&
         WriteStringAttr(st.get(), "acceleration", AccelerationName(s.acceleration)) &&
         WriteScalarAttr<uint64_t>(st.get(), "extrapolation_jumps", H5T_NATIVE_UINT64,
                                   s.extrapolation_jumps) &&
         WriteScalarAttr<uint64_t>(st.get(), "extrapolation_undone", H5T_NATIVE_UINT64,
                                   s.extrapolation_undone) &&
         WriteScalarAttr<int32_t>(st.get(), "threads", H5T_NATIVE_INT32, s.threads) &&
         WriteScalarAttr<uint64_t>(st.get(), "iterations", H5T_NATIVE_UINT64, s.iterations) &&
         WriteScalarAttr<double>(st.get(), "setup_seconds", H5T_NATIVE_DOUBLE, s.setup_seconds) &&
         WriteScalarAttr<double>(st.get(), "wall_seconds", H5T_NATIVE_DOUBLE, s.wall_seconds) &&
         WriteScalarAttr<double>(st.get(), "delta_min_s", H5T_NATIVE_DOUBLE, s.delta_min) &&
         WriteScalarAttr<double>(st.get(), "delta_max_s", H5T_NATIVE_DOUBLE, s.delta_max) &&
         WriteScalarAttr<double>(st.get(), "horizon_s", H5T_NATIVE_DOUBLE, s.horizon) &&
         WriteScalarAttr<double>(st.get(), "tolerance", H5T_NATIVE_DOUBLE, s.tolerance) &&
         WriteScalarAttr<double>(st.get(), "residual", H5T_NATIVE_DOUBLE, s.residual) &&
         WriteScalarAttr<int64_t>(st.get(), "kernel_nodes", H5T_NATIVE_INT64, s.kernel_nodes) &&
         WriteScalarAttr<double>(st.get(), "kernel_fraction", H5T_NATIVE_DOUBLE,
                                 s.kernel_fraction) &&
         WriteArray(st.get(), "residual_history", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE,
                    s.residual_history, {static_cast<hsize_t>(s.residual_history.size())}) &&
         WriteArray(st.get(), "kernel_history", H5T_NATIVE_INT64, H5T_STD_I64LE, s.kernel_history,
                    {static_cast<hsize_t>(s.kernel_history.size())}) &&
         (!s.verification.present || WriteVerification(st.get(), s.verification));
  }
  return ok;
}

// What failed, or nullptr.
const char* WriteFile(const Kernel& k, const std::string& path) {
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  if (!fcpl.ok() || H5Pset_userblock(fcpl.get(), kUserBlock) < 0) return "HDF5 file properties";
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
  if (!file.ok()) return "cannot create the file (directory not writable?)";
  const hid_t f = file.get();
  bool ok = WriteContents(f, k);
  if (ok && k.composite != nullptr) {
    // /parts/<i>: each part a whole single-game kernel of its own.
    Handle parts(H5Gcreate2(f, "parts", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    const std::vector<KernelPart>& list = k.composite->parts;
    ok = parts.ok() && WriteScalarAttr<int32_t>(parts.get(), "count", H5T_NATIVE_INT32,
                                                static_cast<int32_t>(list.size()));
    for (size_t i = 0; ok && i < list.size(); ++i) {
      const std::string nm = absl::StrCat(i);
      Handle g(H5Gcreate2(parts.get(), nm.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               H5Gclose);
      ok = g.ok() && WriteContents(g.get(), list[i].kernel);
    }
  }
  if (!ok) return "HDF5 refused to write an item of the file";
  // The space was checked before the write started: a flush that fails is the disk's.
  return H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0 ? nullptr
                                            : "flushing it failed (disk full or I/O error?)";
}

// --- reading ---------------------------------------------------------------------------

absl::StatusOr<std::string> ReadStringAttr(hid_t obj, const char* name) {
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok()) return absl::DataLossError(absl::StrCat("missing attribute '", name, "'"));
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0) {
    return absl::DataLossError(absl::StrCat("attribute '", name, "' is not a fixed string"));
  }
  const size_t size = H5Tget_size(type.get());
  std::string out(size, '\0');
  if (H5Aread(attr.get(), type.get(), out.data()) < 0) {
    return absl::DataLossError(absl::StrCat("cannot read attribute '", name, "'"));
  }
  out.resize(std::strlen(out.c_str()));
  return out;
}

template <typename T>
absl::StatusOr<T> ReadScalarAttr(hid_t obj, const char* name, hid_t type) {
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  T v{};
  if (!attr.ok() || H5Aread(attr.get(), type, &v) < 0) {
    return absl::DataLossError(absl::StrCat("missing attribute '", name, "'"));
  }
  return v;
}

absl::StatusOr<std::vector<hsize_t>> Dims(hid_t ds) {
  Handle space(H5Dget_space(ds), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 32) return absl::DataLossError("bad dataspace");
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

// A dataset's claimed size (its dimensions times its element size) comes from the file; it must
// not exceed the bytes the file actually stores for it, or a few corrupt bytes make the reader
// allocate gigabytes (found by tests/fuzz/kernel_fuzzer). Our writer never compresses, so the
// stored size is at least the data size.
absl::Status CheckStored(hid_t ds, hsize_t count, size_t width, const char* name) {
  hsize_t bytes = 0;
  if (__builtin_mul_overflow(count, static_cast<hsize_t>(width), &bytes)) {
    return absl::DataLossError(absl::StrCat("dataset '", name, "': size overflows"));
  }
  const hsize_t stored = H5Dget_storage_size(ds);
  if (bytes > stored) {
    return absl::DataLossError(absl::StrCat("dataset '", name, "' claims ", bytes,
                                            " bytes but the file stores ", stored,
                                            " (truncated or corrupted)"));
  }
  return absl::OkStatus();
}

template <typename T>
absl::StatusOr<std::vector<T>> ReadArray(hid_t loc, const char* name, hid_t mem_type) {
  Handle ds(H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) return absl::DataLossError(absl::StrCat("missing dataset '", name, "'"));
  ASSIGN_OR_RETURN(const std::vector<hsize_t> dims, Dims(ds.get()));
  hsize_t count = 1;
  for (hsize_t d : dims) {
    if (d != 0 && count > ~hsize_t{0} / d) {
      return absl::DataLossError(absl::StrCat("dataset '", name, "': size overflows"));
    }
    count *= d;
  }
  RETURN_IF_ERROR(CheckStored(ds.get(), count, sizeof(T), name));
  std::vector<T> out(count);
  if (count > 0 && H5Dread(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    return absl::DataLossError(absl::StrCat("cannot read dataset '", name, "'"));
  }
  return out;
}

absl::StatusOr<std::vector<std::string>> ReadStrings(hid_t loc, const char* name) {
  Handle ds(H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) return absl::DataLossError(absl::StrCat("missing dataset '", name, "'"));
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0) {
    return absl::DataLossError(absl::StrCat("dataset '", name, "' is not fixed strings"));
  }
  const size_t width = H5Tget_size(type.get());
  ASSIGN_OR_RETURN(const std::vector<hsize_t> dims, Dims(ds.get()));
  const hsize_t count = dims.empty() ? 1 : dims[0];
  RETURN_IF_ERROR(CheckStored(ds.get(), count, width, name));
  std::vector<char> buf(width * count + 1, '\0');
  if (count > 0 && H5Dread(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) {
    return absl::DataLossError(absl::StrCat("cannot read dataset '", name, "'"));
  }
  std::vector<std::string> out;
  for (hsize_t i = 0; i < count; ++i) {
    std::string s(&buf[i * width], width);
    s.resize(std::strlen(s.c_str()));
    out.push_back(s);
  }
  return out;
}

// The file's identity: format and version, name, model, whether complete, the spec.
// `version` gets the format version (kCompositeKernelFormatVersion: a composite's root).
absl::Status ReadHeader(hid_t f, Kernel& k, int32_t* version_out) {
  ASSIGN_OR_RETURN(auto format, ReadStringAttr(f, "format"));
  if (format != kKernelFormat) {
    return absl::DataLossError(absl::StrCat("not a Viab kernel (format '", format, "')"));
  }
  ASSIGN_OR_RETURN(auto version, ReadScalarAttr<int32_t>(f, "format_version", H5T_NATIVE_INT32));
  if (version != kKernelFormatVersion && version != kCompositeKernelFormatVersion) {
    return absl::DataLossError(absl::StrCat(
        "kernel format version ", version, " is not supported (this build reads ",
        kKernelFormatVersion, " and, for composites, ", kCompositeKernelFormatVersion, ")"));
  }
  *version_out = version;
  ASSIGN_OR_RETURN(auto name, ReadStringAttr(f, "name"));
  ASSIGN_OR_RETURN(auto model, ReadStringAttr(f, "model"));
  ASSIGN_OR_RETURN(auto complete, ReadScalarAttr<int32_t>(f, "complete", H5T_NATIVE_INT32));
  std::string spec_json;
  if (H5Aexists(f, "spec_json") > 0) {
    ASSIGN_OR_RETURN(spec_json, ReadStringAttr(f, "spec_json"));
  } else {
    ASSIGN_OR_RETURN(std::vector<std::string> dataset, ReadStrings(f, "spec_json"));
    if (dataset.size() != 1) return absl::DataLossError("spec_json: not one string");
    spec_json = std::move(dataset[0]);
  }
  k.name = name;
  k.model = model;
  k.complete = complete != 0;
  k.spec_json = spec_json;

  return absl::OkStatus();
}

// The grid: every axis' name, unit, bounds, nodes and boundary, checked for consistency.
absl::Status ReadGrid(hid_t f, Kernel& k) {
  Handle axes(H5Gopen2(f, "axes", H5P_DEFAULT), H5Gclose);
  if (!axes.ok()) return absl::DataLossError("missing group 'axes'");
  ASSIGN_OR_RETURN(auto names, ReadStrings(axes.get(), "names"));
  ASSIGN_OR_RETURN(auto units, ReadStrings(axes.get(), "units"));
  ASSIGN_OR_RETURN(auto boundary, ReadStrings(axes.get(), "boundary"));
  ASSIGN_OR_RETURN(auto lower, ReadArray<double>(axes.get(), "lower", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto upper, ReadArray<double>(axes.get(), "upper", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto nodes, ReadArray<int32_t>(axes.get(), "nodes", H5T_NATIVE_INT32));
  const size_t n = names.size();
  if (n == 0 || n > kMaxStates || units.size() != n || boundary.size() != n || lower.size() != n ||
      upper.size() != n || nodes.size() != n) {
    return absl::DataLossError("axes: inconsistent lengths");
  }
  std::vector<GridAxis> grid_axes;
  double total = 1;
  for (size_t i = 0; i < n; ++i) {
    GridAxis a;
    a.name = names[i];
    a.unit = units[i];
    a.lower = lower[i];
    a.upper = upper[i];
    a.nodes = nodes[i];
    absl::StatusOr<Boundary> b = ParseBoundaryName(boundary[i]);
    if (!b.ok()) return absl::DataLossError(absl::StrCat("axes: ", b.status().message()));
    a.boundary = *b;
    if (a.nodes < 2 || !(a.lower < a.upper) || !std::isfinite(a.lower) || !std::isfinite(a.upper)) {
      return absl::DataLossError(absl::StrCat("axes: axis ", i, " is malformed"));
    }
    total *= a.nodes;
    grid_axes.push_back(a);
  }
  if (total > static_cast<double>(int64_t{1} << 36)) return absl::DataLossError("axes: too large");
  k.grid = Grid(std::move(grid_axes));

  return absl::OkStatus();
}

// The values, in the grid's shape, checked against their CRC.
absl::Status ReadValues(hid_t f, Kernel& k) {
  {
    Handle ds(H5Dopen2(f, "value", H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) return absl::DataLossError("missing dataset 'value'");
    ASSIGN_OR_RETURN(auto dims, Dims(ds.get()));
    const size_t n = static_cast<size_t>(k.grid.dims());
    bool shape_ok = dims.size() == n;
    for (size_t i = 0; shape_ok && i < n; ++i) {
      shape_ok = dims[i] == static_cast<hsize_t>(k.grid.axis(static_cast<int>(i)).nodes);
    }
    if (!shape_ok) return absl::DataLossError("value: shape does not match the axes");
    ASSIGN_OR_RETURN(auto crc, ReadScalarAttr<uint32_t>(ds.get(), "crc32", H5T_NATIVE_UINT32));
    if (absl::Status s =
            CheckStored(ds.get(), static_cast<hsize_t>(k.grid.size()), sizeof(float), "value");
        !s.ok()) {
      return s;
    }
    k.values.resize(k.grid.size());
    if (H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, k.values.data()) < 0) {
      return absl::DataLossError("value: cannot read (truncated file?)");
    }
    if (Crc32(k.values) != crc) {
      return absl::DataLossError("value: checksum mismatch (the file is corrupted)");
    }
    // A sound file that holds NaN or infinity (written before the writer refused them) would
    // answer NaN to every query near it.
    if (absl::Status s = CheckValuesFinite(k); !s.ok()) return absl::DataLossError(s.message());
  }

  return absl::OkStatus();
}

// The model's parameters and the spec's candidate sets.
absl::Status ReadModel(hid_t f, Kernel& k) {
  Handle model_group(H5Gopen2(f, "model", H5P_DEFAULT), H5Gclose);
  if (!model_group.ok()) return absl::DataLossError("missing group 'model'");
  ASSIGN_OR_RETURN(auto pnames, ReadStrings(model_group.get(), "parameter_names"));
  ASSIGN_OR_RETURN(auto pvalues,
                   ReadArray<double>(model_group.get(), "parameter_values", H5T_NATIVE_DOUBLE));
  if (pnames.size() != pvalues.size() &&
      !(pvalues.empty() && pnames.size() == 1 && pnames[0].empty())) {
    return absl::DataLossError("model: parameter names and values differ in length");
  }
  for (size_t i = 0; i < pvalues.size(); ++i) k.parameters[pnames[i]] = pvalues[i];
  for (auto [label, vars, set] :
       {std::tuple{"controls", &k.control_variables, &k.controls},
        std::tuple{"disturbances", &k.disturbance_variables, &k.disturbances}}) {
    Handle g(H5Gopen2(model_group.get(), label, H5P_DEFAULT), H5Gclose);
    if (!g.ok()) return absl::DataLossError(absl::StrCat("missing group 'model/", label, "'"));
    ASSIGN_OR_RETURN(auto vnames, ReadStrings(g.get(), "names"));
    ASSIGN_OR_RETURN(auto vunits, ReadStrings(g.get(), "units"));
    if (vnames.size() == 1 && vnames[0].empty()) vnames.clear();
    if (vunits.size() == 1 && vunits[0].empty() && vnames.empty()) vunits.clear();
    if (vunits.size() != vnames.size()) return absl::DataLossError("model: names/units mismatch");
    std::vector<std::vector<double>> values;
    for (size_t j = 0; j < vnames.size(); ++j) {
      vars->push_back(Variable{vnames[j], vunits[j]});
      const std::string nm = absl::StrCat("values_", j);
      ASSIGN_OR_RETURN(auto vals, ReadArray<double>(g.get(), nm.c_str(), H5T_NATIVE_DOUBLE));
      if (vals.empty()) return absl::DataLossError(absl::StrCat("model/", label, ": empty set"));
      values.push_back(vals);
    }
    *set = CandidateSet(std::move(values));
  }

  return absl::OkStatus();
}

absl::Status ReadVerification(hid_t stats, Verification& v) {
  Handle g(H5Gopen2(stats, "verification", H5P_DEFAULT), H5Gclose);
  if (!g.ok()) return absl::DataLossError("cannot open");
  const hid_t h = g.get();
  ASSIGN_OR_RETURN(v.samples, ReadScalarAttr<int64_t>(h, "samples", H5T_NATIVE_INT64));
  ASSIGN_OR_RETURN(v.horizon, ReadScalarAttr<double>(h, "horizon_s", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(v.seed, ReadScalarAttr<uint64_t>(h, "seed", H5T_NATIVE_UINT64));
  ASSIGN_OR_RETURN(v.tau, ReadScalarAttr<double>(h, "tau_s", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(v.max_step, ReadScalarAttr<double>(h, "max_step_s", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(v.wall_seconds, ReadScalarAttr<double>(h, "wall_seconds", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(v.threads, ReadScalarAttr<int32_t>(h, "threads", H5T_NATIVE_INT32));
  ASSIGN_OR_RETURN(v.note, ReadStringAttr(h, "note"));
  ASSIGN_OR_RETURN(auto policy, ReadStrings(h, "case_policy"));
  ASSIGN_OR_RETURN(auto wind, ReadStrings(h, "case_wind"));
  ASSIGN_OR_RETURN(auto viable, ReadArray<int64_t>(h, "viable_starts", H5T_NATIVE_INT64));
  ASSIGN_OR_RETURN(auto leaks, ReadArray<int64_t>(h, "leak_count", H5T_NATIVE_INT64));
  ASSIGN_OR_RETURN(auto upper, ReadArray<double>(h, "leak_upper95", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto first, ReadArray<double>(h, "first_leak_s", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto nonviable, ReadArray<int64_t>(h, "nonviable_starts", H5T_NATIVE_INT64));
  ASSIGN_OR_RETURN(auto driven, ReadArray<int64_t>(h, "tightness_driven_out", H5T_NATIVE_INT64));
  const size_t rows = policy.size();
  for (size_t size : {wind.size(), viable.size(), leaks.size(), upper.size(), first.size(),
                      nonviable.size(), driven.size()}) {
    if (size != rows) return absl::DataLossError("the case columns differ in length");
  }
  v.cases.clear();
  for (size_t i = 0; i < rows; ++i) {
    v.cases.push_back(
        {policy[i], wind[i], viable[i], leaks[i], upper[i], nonviable[i], driven[i], first[i]});
  }
  ASSIGN_OR_RETURN(auto which, ReadArray<int32_t>(h, "leak_case", H5T_NATIVE_INT32));
  ASSIGN_OR_RETURN(auto time, ReadArray<double>(h, "leak_time_s", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto start, ReadArray<double>(h, "leak_start", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto face, ReadStrings(h, "leak_face"));
  if (which.size() != time.size() || (face.size() != which.size() && !which.empty()) ||
      (!which.empty() && start.size() % which.size() != 0)) {
    return absl::DataLossError("the leak columns differ in length");
  }
  v.leaks.clear();
  const size_t width = which.empty() ? 0 : start.size() / which.size();
  for (size_t i = 0; i < which.size(); ++i) {
    if (which[i] < 0 || static_cast<size_t>(which[i]) >= rows) {
      return absl::DataLossError("leak_case: out of range");
    }
    v.leaks.push_back(
        {which[i], std::vector<double>(start.begin() + i * width, start.begin() + (i + 1) * width),
         time[i], face[i]});
  }
  v.present = true;
  return absl::OkStatus();
}

// The solver's statistics; older files lack some, which keep their defaults.
absl::Status ReadStats(hid_t f, Kernel& k) {
  Handle st(H5Gopen2(f, "stats", H5P_DEFAULT), H5Gclose);
  if (!st.ok()) return absl::DataLossError("missing group 'stats'");
  SolveStats& s = k.stats;
  struct Text {
    const char* name;
    std::string* out;
    bool optional;  // absent in files written before the field existed: the default stays
  };
  // Files written before the kernel algorithms existed are eq. (9)'s, with no claim.
  std::string scheme, time_step, stop_reason, algorithm = "upwind", soundness = "none";
  for (Text t :
       {Text{"scheme", &scheme, false}, Text{"time_step", &time_step, false},
        Text{"description", &s.description, false}, Text{"stop_reason", &stop_reason, false},
        Text{"algorithm", &algorithm, true}, Text{"soundness", &soundness, true},
        Text{"bounds", &s.bounds, true}, Text{"soundness_note", &s.soundness_note, true}}) {
    if (t.optional && H5Aexists(st.get(), t.name) <= 0) continue;
    ASSIGN_OR_RETURN(auto text, ReadStringAttr(st.get(), t.name));
    *t.out = text;
  }
  // The names back to kinds: a name this build does not know is a damaged (or newer) file.
  auto data_loss = [](const absl::Status& s) {
    return absl::DataLossError(absl::StrCat("stats/", s.message()));
  };
  absl::StatusOr<SchemeKind> scheme_kind = ParseSchemeName(scheme);
  absl::StatusOr<TimeStepKind> time_step_kind = ParseTimeStepName(time_step);
  absl::StatusOr<StopReason> stop = ParseStopReasonName(stop_reason);
  absl::StatusOr<AlgorithmKind> algorithm_kind = ParseAlgorithmName(algorithm);
  absl::StatusOr<Soundness> soundness_kind = ParseSoundnessName(soundness);
  for (const absl::Status* status :
       {&scheme_kind.status(), &time_step_kind.status(), &stop.status(), &algorithm_kind.status(),
        &soundness_kind.status()}) {
    if (!status->ok()) return data_loss(*status);
  }
  s.scheme = *scheme_kind;
  s.time_step = *time_step_kind;
  s.stop_reason = *stop;
  s.algorithm = *algorithm_kind;
  s.soundness = *soundness_kind;
  ASSIGN_OR_RETURN(auto threads, ReadScalarAttr<int32_t>(st.get(), "threads", H5T_NATIVE_INT32));
  ASSIGN_OR_RETURN(auto iterations,
                   ReadScalarAttr<uint64_t>(st.get(), "iterations", H5T_NATIVE_UINT64));
  s.threads = threads;
  s.iterations = iterations;
  // Files written before the claim was withheld from unfinished solves (issue 25, D2).
  WithholdUnfinishedClaim(s);
  // Files written before tail extrapolation existed have no account of it.
  if (H5Aexists(st.get(), "acceleration") > 0) {
    ASSIGN_OR_RETURN(auto acceleration, ReadStringAttr(st.get(), "acceleration"));
    ASSIGN_OR_RETURN(auto jumps,
                     ReadScalarAttr<uint64_t>(st.get(), "extrapolation_jumps", H5T_NATIVE_UINT64));
    ASSIGN_OR_RETURN(auto undone,
                     ReadScalarAttr<uint64_t>(st.get(), "extrapolation_undone", H5T_NATIVE_UINT64));
    absl::StatusOr<AccelerationKind> acceleration_kind = ParseAccelerationName(acceleration);
    if (!acceleration_kind.ok()) return data_loss(acceleration_kind.status());
    s.acceleration = *acceleration_kind;
    s.extrapolation_jumps = jumps;
    s.extrapolation_undone = undone;
  }
  struct D {
    const char* name;
    double* out;
  };
  for (D d : {D{"setup_seconds", &s.setup_seconds}, D{"wall_seconds", &s.wall_seconds},
              D{"delta_min_s", &s.delta_min}, D{"delta_max_s", &s.delta_max},
              D{"horizon_s", &s.horizon}, D{"tolerance", &s.tolerance}, D{"residual", &s.residual},
              D{"kernel_fraction", &s.kernel_fraction}}) {
    ASSIGN_OR_RETURN(auto v, ReadScalarAttr<double>(st.get(), d.name, H5T_NATIVE_DOUBLE));
    *d.out = v;
  }
  ASSIGN_OR_RETURN(auto kn, ReadScalarAttr<int64_t>(st.get(), "kernel_nodes", H5T_NATIVE_INT64));
  s.kernel_nodes = kn;
  ASSIGN_OR_RETURN(auto rh, ReadArray<double>(st.get(), "residual_history", H5T_NATIVE_DOUBLE));
  ASSIGN_OR_RETURN(auto kh, ReadArray<int64_t>(st.get(), "kernel_history", H5T_NATIVE_INT64));
  s.residual_history = rh;
  s.kernel_history = kh;
  if (H5Lexists(st.get(), "verification", H5P_DEFAULT) > 0) {
    absl::Status v = ReadVerification(st.get(), s.verification);
    if (!v.ok()) return absl::DataLossError(absl::StrCat("stats/verification/", v.message()));
  }
  return absl::OkStatus();
}

// A composite's /parts: each a single-game kernel on whole-game axes, each axis owned once.
absl::Status ReadParts(hid_t f, Kernel& k);

absl::StatusOr<Kernel> ReadFile(hid_t f, bool part = false) {
  Kernel k;
  int32_t version = 0;
  RETURN_IF_ERROR(ReadHeader(f, k, &version));
  const bool composite = version == kCompositeKernelFormatVersion;
  if (part && composite) return absl::DataLossError("a composite's part is a composite itself");
  RETURN_IF_ERROR(ReadGrid(f, k));
  if (!composite) RETURN_IF_ERROR(ReadValues(f, k));
  RETURN_IF_ERROR(ReadModel(f, k));
  RETURN_IF_ERROR(ReadStats(f, k));
  if (composite) RETURN_IF_ERROR(ReadParts(f, k));
  return k;
}

absl::Status ReadParts(hid_t f, Kernel& k) {
  Handle parts(H5Gopen2(f, "parts", H5P_DEFAULT), H5Gclose);
  if (!parts.ok()) return absl::DataLossError("composite: missing group 'parts'");
  ASSIGN_OR_RETURN(auto count, ReadScalarAttr<int32_t>(parts.get(), "count", H5T_NATIVE_INT32));
  if (count < 1 || count > k.grid.dims()) {
    return absl::DataLossError(
        absl::StrCat("parts: count ", count, " for ", k.grid.dims(), " axes"));
  }
  auto composite = std::make_shared<CompositeParts>();
  std::vector<bool> owned(static_cast<size_t>(k.grid.dims()), false);
  for (int32_t i = 0; i < count; ++i) {
    const std::string nm = absl::StrCat(i);
    const std::string where = absl::StrCat("parts/", i, "/");
    Handle g(H5Gopen2(parts.get(), nm.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.ok()) return absl::DataLossError(absl::StrCat("missing group '", where, "'"));
    absl::StatusOr<Kernel> part = ReadFile(g.get(), true);
    if (!part.ok()) return absl::DataLossError(absl::StrCat(where, part.status().message()));
    absl::StatusOr<std::vector<int>> axes = PartAxes(k.grid, part->grid);
    if (!axes.ok()) return absl::DataLossError(absl::StrCat(where, axes.status().message()));
    for (int w : *axes) {
      if (owned[w]) {
        return absl::DataLossError(
            absl::StrCat(where, "axis ", k.grid.axis(w).name, " owned by an earlier part too"));
      }
      owned[w] = true;
    }
    composite->parts.push_back({*std::move(part), *std::move(axes), nullptr});
  }
  k.composite = std::move(composite);
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteKernel(const Kernel& kernel, const std::string& path) {
  std::vector<const Kernel*> singles = {&kernel};
  if (kernel.composite != nullptr) {
    if (!kernel.values.empty() || kernel.composite->parts.empty()) {
      return absl::InvalidArgumentError("kernel: a composite holds parts and no values of its own");
    }
    singles.clear();
    for (const KernelPart& p : kernel.composite->parts) singles.push_back(&p.kernel);
  }
  uint64_t value_bytes = 0;
  for (size_t i = 0; i < singles.size(); ++i) {
    const Kernel& k = *singles[i];
    const std::string which =
        kernel.composite != nullptr ? absl::StrCat("parts[", i, "]: ") : std::string();
    if (k.composite != nullptr || static_cast<int64_t>(k.values.size()) != k.grid.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("kernel: ", which, "values do not match the grid"));
    }
    if (absl::Status s = CheckValuesFinite(k); !s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("writing kernel ", path, ": ", which, s.message()));
    }
    value_bytes += k.values.size() * sizeof(float) +
                   k.stats.residual_history.size() * sizeof(double) +
                   k.stats.kernel_history.size() * sizeof(int64_t) + k.spec_json.size();
  }
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string tmp =
      (dir / absl::StrCat(".", target.filename().string(), ".tmp.", getpid())).string();
  // HDF5 does not survive running out of space mid-write: the file whose close failed stays
  // in its ID table and H5_term_library crashes on it at exit. So a file that cannot fit is
  // refused before HDF5 starts (the values dominate; the rest is histories and metadata).
  struct statvfs vfs;
  if (statvfs(dir.c_str(), &vfs) == 0) {
    const uint64_t free_bytes = static_cast<uint64_t>(vfs.f_bavail) * vfs.f_frsize;
    const uint64_t need = value_bytes + kernel.spec_json.size() + (uint64_t{256} << 10);
    if (need > free_bytes) {
      return absl::ResourceExhaustedError(
          absl::StrCat("writing kernel ", path, ": no space left on device (", free_bytes,
                       " bytes free in ", dir.string(), ", the file needs about ", need, ")"));
    }
  }
  {
    std::lock_guard<std::mutex> lock(Hdf5Mutex());
    SilenceHdf5();
    if (const char* failed = WriteFile(kernel, tmp)) {
      std::remove(tmp.c_str());
      return absl::InternalError(absl::StrCat("writing kernel ", path, ": ", failed));
    }
  }
  if (absl::Status s = SealFile(tmp); !s.ok()) {
    std::remove(tmp.c_str());
    return s;
  }
  // HDF5 wrote the temporary itself; committing it is the same durable step as every other
  // file's (fsync, rename, fsync of the directory).
  return base::CommitFileAtomically(tmp, path);
}

absl::StatusOr<Kernel> ReadKernel(const std::string& path) {
  std::lock_guard<std::mutex> lock(Hdf5Mutex());
  SilenceHdf5();
  if (!std::filesystem::exists(path)) {
    return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  }
  if (absl::Status seal = CheckSeal(path); !seal.ok()) {
    return absl::Status(seal.code(), absl::StrCat(path, ": ", seal.message()));
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    return absl::DataLossError(absl::StrCat(path, ": not an HDF5 file (or truncated)"));
  }
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) return absl::DataLossError(absl::StrCat(path, ": cannot open as HDF5"));
  absl::StatusOr<Kernel> k = ReadFile(file.get());
  if (!k.ok()) {
    return absl::Status(k.status().code(), absl::StrCat(path, ": ", k.status().message()));
  }
  return k;
}

}  // namespace viab
