#pragma once
#include <string>

namespace raygrasp {

/// Writes `content` to `path` atomically: a temporary file "<path>.tmp.XXXXXX" in the same
/// folder, flushed, then renamed over `path`. A reader never sees a partly written file, and an
/// old `path` stays as it was until the rename.
///
/// On any failure (unwritable folder, full disk: ENOSPC, file-size limit or quota: EFBIG /
/// EDQUOT, I/O error) the temporary file is removed and OutputError names `path`, the errno
/// and its meaning, e.g. "g.json: write failed (EFBIG: File too large)". The first call sets
/// SIGXFSZ to be ignored for the process, so that reaching RLIMIT_FSIZE (`ulimit -f`, which is
/// how a quota often shows) makes write() fail with EFBIG instead of killing the process before
/// it can clean up (issue 19).
void writeFileAtomic(const std::string& path, const std::string& content);

/// Ignores SIGXFSZ for the whole process (idempotent, thread-safe). writeFileAtomic calls it;
/// writers that bypass it (a worker process writing to a pipe, a report on stdout) may call it
/// early.
void ignoreFileSizeSignal();

/// "EFBIG: File too large" for errno EFBIG; "errno N: ..." for names not in the table.
std::string describeErrno(int err);

/// Reads a whole file; InputError if it cannot be opened or read.
std::string readFile(const std::string& path);

}  // namespace raygrasp
