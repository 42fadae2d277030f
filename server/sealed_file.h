// A kernel file read for sending as it is (Download): its bytes checked against the CRC-32 in
// its 512-byte header (kernel format 2, docs/kernel-format.md) before any of them leave the
// server, and again while they are read out, so a file damaged on disk after it was loaded
// (the kernel in memory is still the verified one) is refused rather than sent.
//
// solver/kernel_io checks the same header when it reads a kernel; this reads the bytes
// themselves, in chunks, with the check interleaved, which ReadKernel has no use for.
#ifndef VIAB_SERVER_SEALED_FILE_H_
#define VIAB_SERVER_SEALED_FILE_H_

#include <cstdint>
#include <functional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace viab::server {

class SealedFile {
 public:
  // Opens the file and reads its header: NOT_FOUND when it is gone, DATA_LOSS when the header
  // is missing or its length disagrees with the file's.
  static absl::StatusOr<SealedFile> Open(const std::string& path);
  SealedFile(SealedFile&& other) noexcept;
  SealedFile& operator=(SealedFile&&) = delete;
  ~SealedFile();

  uint64_t size() const { return size_; }

  // Reads the whole file once and compares its CRC-32 with the header's: DATA_LOSS naming the
  // file on a mismatch. `stop` is asked between reads (a cancelled call); true ends the check
  // with CANCELLED.
  absl::Status Verify(const std::function<bool()>& stop) const;

  // The bytes from offset 0 in pieces of at most `chunk` bytes, in order, to `send` (false:
  // the receiver is gone, CANCELLED). The CRC is computed again on the way and the last piece
  // is only sent once it matches, so a file changed during the read never arrives whole:
  // DATA_LOSS instead.
  absl::Status Send(uint32_t chunk,
                    const std::function<bool(uint64_t offset, const std::string& data)>& send,
                    const std::function<bool()>& stop) const;

 private:
  SealedFile(std::string path, int fd, uint64_t size, uint32_t crc)
      : path_(std::move(path)), fd_(fd), size_(size), crc_(crc) {}
  absl::Status Read(uint64_t offset, size_t n, std::string* out) const;

  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
  uint32_t crc_ = 0;  // of bytes 512 .. size, from the header
};

}  // namespace viab::server

#endif  // VIAB_SERVER_SEALED_FILE_H_
