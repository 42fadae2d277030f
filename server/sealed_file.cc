#include "server/sealed_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace viab::server {

namespace {

// The header's layout (docs/kernel-format.md, "Checksum header"): magic, the length of what
// follows it and that part's CRC-32, little-endian.
constexpr uint64_t kHeaderBytes = 512;
constexpr char kMagic[8] = {'V', 'I', 'A', 'B', 'C', 'R', 'C', '1'};

uint64_t GetLe(const unsigned char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
  return v;
}

// The running CRC-32 of the bytes of [offset, offset + data.size()) that lie past the header.
uLong UpdateCrc(uLong crc, uint64_t offset, const std::string& data) {
  const uint64_t end = offset + data.size();
  if (end <= kHeaderBytes) return crc;
  const uint64_t skip = offset < kHeaderBytes ? kHeaderBytes - offset : 0;
  return crc32(crc, reinterpret_cast<const Bytef*>(data.data() + skip),
               static_cast<uInt>(data.size() - skip));
}

}  // namespace

absl::StatusOr<SealedFile> SealedFile::Open(const std::string& path) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return errno == ENOENT ? absl::NotFoundError(absl::StrCat(path, ": file is gone"))
                           : absl::InternalError(absl::StrCat(path, ": ", std::strerror(errno)));
  }
  struct stat st;
  unsigned char header[kHeaderBytes];
  if (fstat(fd, &st) != 0 || pread(fd, header, kHeaderBytes, 0) != kHeaderBytes ||
      std::memcmp(header, kMagic, sizeof kMagic) != 0) {
    close(fd);
    return absl::DataLossError(absl::StrCat(path, ": no kernel checksum header"));
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (GetLe(header + 8, 8) != size - kHeaderBytes) {
    close(fd);
    return absl::DataLossError(absl::StrCat(path, ": truncated or extended: ", size - kHeaderBytes,
                                            " bytes after the header, it says ",
                                            GetLe(header + 8, 8)));
  }
  return SealedFile(path, fd, size, static_cast<uint32_t>(GetLe(header + 16, 4)));
}

SealedFile::SealedFile(SealedFile&& other) noexcept
    : path_(std::move(other.path_)), fd_(other.fd_), size_(other.size_), crc_(other.crc_) {
  other.fd_ = -1;
}

SealedFile::~SealedFile() {
  if (fd_ >= 0) close(fd_);
}

absl::Status SealedFile::Read(uint64_t offset, size_t n, std::string* out) const {
  out->resize(n);
  size_t done = 0;
  while (done < n) {
    const ssize_t got = pread(fd_, out->data() + done, n - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      return absl::DataLossError(absl::StrCat(path_, ": short read at ", offset + done));
    }
    done += static_cast<size_t>(got);
  }
  return absl::OkStatus();
}

absl::Status SealedFile::Verify(const std::function<bool()>& stop) const {
  std::string buffer;
  uLong crc = crc32(0L, Z_NULL, 0);
  for (uint64_t offset = kHeaderBytes; offset < size_;) {
    if (stop()) return absl::CancelledError("call cancelled");
    const size_t n = static_cast<size_t>(std::min<uint64_t>(1 << 20, size_ - offset));
    RETURN_IF_ERROR(Read(offset, n, &buffer));
    crc = UpdateCrc(crc, offset, buffer);
    offset += n;
  }
  if (static_cast<uint32_t>(crc) != crc_) {
    return absl::DataLossError(
        absl::StrCat(path_,
                     ": file checksum mismatch (the file on disk is damaged; the kernel "
                     "in memory still answers queries: restore the file or solve it again)"));
  }
  return absl::OkStatus();
}

absl::Status SealedFile::Send(
    uint32_t chunk, const std::function<bool(uint64_t offset, const std::string& data)>& send,
    const std::function<bool()>& stop) const {
  std::string buffer;
  uLong crc = crc32(0L, Z_NULL, 0);
  for (uint64_t offset = 0; offset < size_;) {
    if (stop()) return absl::CancelledError("call cancelled");
    const size_t n = static_cast<size_t>(std::min<uint64_t>(chunk, size_ - offset));
    RETURN_IF_ERROR(Read(offset, n, &buffer));
    crc = UpdateCrc(crc, offset, buffer);
    if (offset + n == size_ && static_cast<uint32_t>(crc) != crc_) {
      return absl::DataLossError(
          absl::StrCat(path_, ": file checksum mismatch: the file changed while it was sent"));
    }
    if (!send(offset, buffer)) return absl::CancelledError("the receiver went away");
    offset += n;
  }
  return absl::OkStatus();
}

}  // namespace viab::server
