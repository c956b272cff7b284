// Running other programs from the tests: a third-party client (mbpoll) or a `bench` command to
// completion, and `bench devsim` or `bench run` as a child whose output is read while it runs.
#pragma once

#include <array>
#include <cerrno>
#include <chrono>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

namespace test_process {

/// What one finished run gave.
struct RunResult {
  int exit_code = -1;  ///< exit status, or 128 + signal
  std::string out;
  std::string err;
};

/// A child process with its stdout and stderr on pipes (and its stdin, when asked for).
class Child {
 public:
  /// Starts `args[0]` (a path) with `args` (no shell); with `input`, its stdin is a pipe that
  /// write_line() feeds. \throws std::system_error.
  explicit Child(std::vector<std::string> args, bool input = false) {
    std::vector<char*> argv;
    for (std::string& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    if (::pipe(out_.data()) != 0 || ::pipe(err_.data()) != 0 ||
        (input && ::pipe(in_.data()) != 0)) {
      throw std::system_error(errno, std::generic_category(), "pipe");
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out_[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, err_[1], STDERR_FILENO);
    if (input) posix_spawn_file_actions_adddup2(&actions, in_[0], STDIN_FILENO);
    for (const int fd : {out_[0], out_[1], err_[0], err_[1], in_[0], in_[1]}) {
      if (fd >= 0) posix_spawn_file_actions_addclose(&actions, fd);
    }
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    for (int* fd : {&out_[1], &err_[1], &in_[0]}) {
      if (*fd >= 0) ::close(*fd);
      *fd = -1;
    }
    if (rc != 0) throw std::system_error(rc, std::generic_category(), "posix_spawn " + args[0]);
  }

  /// Writes one line to the child's stdin (a Child started with `input`).
  void write_line(const std::string& line) {
    const std::string text = line + "\n";
    if (::write(in_[1], text.data(), text.size()) != static_cast<ssize_t>(text.size())) {
      throw std::system_error(errno, std::generic_category(), "write to the child");
    }
  }
  /// The child's process id.
  pid_t pid() const noexcept { return pid_; }

  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    for (const int fd : {out_[0], err_[0], in_[1]}) {
      if (fd >= 0) ::close(fd);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// The next line of stdout, waiting at most `timeout` (bounded polling of a real pipe).
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{out_[0], POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(out_[0], chunk, sizeof chunk);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  /// Sends `signal` and collects the rest of the output and the exit status.
  RunResult finish(int signal = 0) {
    if (signal != 0) ::kill(pid_, signal);
    RunResult r;
    r.out = buffer_;
    std::array<pollfd, 2> fds{pollfd{out_[0], POLLIN, 0}, pollfd{err_[0], POLLIN, 0}};
    std::array<std::string*, 2> sinks{&r.out, &r.err};
    while (fds[0].fd >= 0 || fds[1].fd >= 0) {
      // 10 min bounds a child that would hang (ctest's own limit is 5 min per test).
      if (::poll(fds.data(), fds.size(), 600000) <= 0) break;
      for (std::size_t i = 0; i < fds.size(); ++i) {
        if (fds[i].fd < 0 || fds[i].revents == 0) continue;
        char chunk[4096];
        const ssize_t n = ::read(fds[i].fd, chunk, sizeof chunk);
        if (n <= 0) {
          fds[i].fd = -1;
        } else {
          sinks[i]->append(chunk, static_cast<std::size_t>(n));
        }
      }
    }
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return r;
  }

 private:
  pid_t pid_ = -1;
  std::array<int, 2> out_{-1, -1};
  std::array<int, 2> err_{-1, -1};
  std::array<int, 2> in_{-1, -1};
  std::string buffer_;
};

/// Runs a program to completion.
inline RunResult run(std::vector<std::string> args) {
  return Child(std::move(args)).finish();
}

}  // namespace test_process
