#include "raygrasp/geometry/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

void ignoreFileSizeSignal() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction sa {};
    sa.sa_handler = SIG_IGN;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGXFSZ, &sa, nullptr);
  });
}

std::string describeErrno(int err) {
  const char* name = nullptr;
  switch (err) {
    case EFBIG:
      name = "EFBIG";
      break;
    case ENOSPC:
      name = "ENOSPC";
      break;
#if defined(EDQUOT)
    case EDQUOT:
      name = "EDQUOT";
      break;
#endif
    case EIO:
      name = "EIO";
      break;
    case EROFS:
      name = "EROFS";
      break;
    case EACCES:
      name = "EACCES";
      break;
    case EPERM:
      name = "EPERM";
      break;
    case ENOENT:
      name = "ENOENT";
      break;
    case ENOTDIR:
      name = "ENOTDIR";
      break;
    case EISDIR:
      name = "EISDIR";
      break;
    case EMFILE:
      name = "EMFILE";
      break;
    case ENFILE:
      name = "ENFILE";
      break;
    case ENAMETOOLONG:
      name = "ENAMETOOLONG";
      break;
    case EXDEV:
      name = "EXDEV";
      break;
    default:
      break;
  }
  const std::string what = std::strerror(err);
  return (name ? std::string(name) : "errno " + std::to_string(err)) + ": " + what;
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  if (path.empty()) throw InputError("output path is empty");
  ignoreFileSizeSignal();
  std::string tmpl = path + ".tmp.XXXXXX";
  int fd = mkstemp(tmpl.data());
  if (fd < 0) throw OutputError(path + ": cannot write (" + describeErrno(errno) + ")");
  // Every failure below: the temp file goes, the old `path` is untouched, the errno is named.
  auto fail = [&](const char* what, int err) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmpl.c_str());
    throw OutputError(path + ": " + what + " (" + describeErrno(err) + ")");
  };
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    // A file-size limit gives a short write first (up to the limit), then EFBIG.
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed", errno);
    }
    if (n == 0) fail("write failed", EIO);
    p += n;
    left -= static_cast<size_t>(n);
  }
  // mkstemp creates 0600; results are ordinary files.
  ::fchmod(fd, 0644);
  // Network and some local file systems report a full disk only at fsync/close.
  if (::fsync(fd) != 0 && errno != EINVAL) fail("write failed", errno);
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0 && errno != EINTR) fail("write failed", errno);
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) fail("cannot write", errno);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file (" + std::strerror(errno) + ")");
  std::ostringstream os;
  os << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read failed");
  return os.str();
}

}  // namespace raygrasp
