// Helpers of the bridge: number formatting, log scanning, output redirection.
#include "sim/sumo/sumo_util.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <charconv>
#include <cstdio>
#include <fstream>

namespace aimppi::sim::sumo {

std::string fmt(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string last_error_line(const std::string& path, bool errors_only) {
  std::ifstream in(path);
  std::string line, last, error;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    last = line;
    if (line.rfind("Error", 0) == 0) error = line;
  }
  if (!error.empty() || errors_only) return error;
  return last.empty() ? std::string("no message") : last;
}

OutputToFile::OutputToFile(const std::string& path) {
  std::fflush(stdout);
  std::fflush(stderr);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) return;  // nowhere to send it: leave the streams as they are
  saved_out_ = ::dup(1);
  saved_err_ = ::dup(2);
  // Redirect only what can be restored.
  if (saved_out_ >= 0) ::dup2(fd, 1);
  if (saved_err_ >= 0) ::dup2(fd, 2);
  ::close(fd);
}

OutputToFile::~OutputToFile() {
  std::fflush(stdout);
  std::fflush(stderr);
  if (saved_out_ >= 0) ::dup2(saved_out_, 1), ::close(saved_out_);
  if (saved_err_ >= 0) ::dup2(saved_err_, 2), ::close(saved_err_);
}

}  // namespace aimppi::sim::sumo
