#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "cli.hpp"

namespace aimppi::cli {

namespace fs = std::filesystem;

std::string find_python_script(const std::string& relative) {
  if (const char* env = std::getenv("AIMPPI_PYTHON_DIR"); env != nullptr && *env != '\0') {
    return (fs::path(env) / relative).string();
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path() / ".." / "share" / "aimppi" / "python" / relative;
    if (fs::exists(installed)) return installed.lexically_normal().string();
  }
  return (fs::path(AIMPPI_SOURCE_PYTHON_DIR) / relative).string();
}

int run_python(const std::string& script, const std::vector<std::string>& args) {
  // Debian's interpreter explicitly: the python3 first on PATH may lack
  // Debian's numpy and matplotlib.
  const char* python = std::getenv("AIMPPI_PYTHON");
  if (python == nullptr || *python == '\0') python = "/usr/bin/python3";
  std::vector<std::string> argv_s{python, script};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    execv(python, argv.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace aimppi::cli
