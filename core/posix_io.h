// POSIX file I/O with EINTR and short transfers handled: the take's frame files and index are
// written with write/writev and read with pread, so the writer controls every byte and sync.
#pragma once

#include <sys/uio.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace mugen::posix {

std::string errnoText();  // strerror(errno)

// Full write at the current position; returns false with errno set on failure.
bool writeAll(int fd, const void* data, size_t n);
bool writevAll(int fd, iovec* iov, int cnt);
// Full read at `offset`; false on an error or end of file.
bool readAt(int fd, void* data, size_t n, uint64_t offset);
uint64_t fileSize(int fd);  // 0 when fstat fails

// Owns a file descriptor; closes it on destruction.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(Fd&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) {
      reset();
      fd_ = o.fd_;
      o.fd_ = -1;
    }
    return *this;
  }
  int get() const { return fd_; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

}  // namespace mugen::posix
