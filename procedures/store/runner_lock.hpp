#pragma once

#include <filesystem>
#include <stdexcept>

#include "devices/atomic_file.hpp"

/// One runner at a time owns a store (docs/store.md, "One runner"): whoever runs a campaign
/// holds an exclusive lock beside the store for as long as it runs.
namespace procedures {

/// Another runner holds the store: the message names the lock file and its holder.
class StoreBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An exclusive flock(2) on STORE.lock, the store file's path (its symbolic links resolved) with
/// ".lock" appended, holding one line that names the holder: "pid 1234 (benchd) since
/// 2026-12-25T08:00:00.000Z". The kernel drops the lock when its holder ends, however it ends
/// (kill -9 included), so a lock is never stale; the file stays, empty once released.
class RunnerLock {
 public:
  /// Takes the lock without waiting. \throws StoreBusy naming the holder when another runner,
  /// of this process or another, holds it; std::runtime_error when the lock file cannot be
  /// opened (a lock file that is not a regular file is refused).
  explicit RunnerLock(const std::filesystem::path& store_file);
  /// Empties the lock file and releases the lock.
  ~RunnerLock();
  RunnerLock(const RunnerLock&) = delete;
  RunnerLock& operator=(const RunnerLock&) = delete;

  /// The lock file of a store: STORE.lock beside the file the store's path names.
  static std::filesystem::path file_of(const std::filesystem::path& store_file);

 private:
  devices::UniqueFd fd_;
};

}  // namespace procedures
