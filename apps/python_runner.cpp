#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "cli.hpp"

namespace aimppi::cli {

namespace fs = std::filesystem;

std::string find_python_dir() {
  if (const char* env = std::getenv("AIMPPI_PYTHON_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path() / ".." / "share" / "aimppi" / "python";
    if (fs::exists(installed / "aimppi" / "__init__.py"))
      return installed.lexically_normal().string();
  }
  return AIMPPI_SOURCE_PYTHON_DIR;
}

int run_python_module(const std::string& module, const std::vector<std::string>& args) {
  // Debian's interpreter explicitly: the python3 first on PATH may lack
  // Debian's numpy and matplotlib.
  const char* python = std::getenv("AIMPPI_PYTHON");
  if (python == nullptr || *python == '\0') python = "/usr/bin/python3";
  // The package's folder goes first on PYTHONPATH, so that the module of
  // this installation or source tree is the one run.
  const std::string dir = find_python_dir();
  const char* old_path = std::getenv("PYTHONPATH");
  const std::string path = old_path != nullptr && *old_path != '\0' ? dir + ":" + old_path : dir;
  std::vector<std::string> argv_s{python, "-m", module};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    setenv("PYTHONPATH", path.c_str(), 1);
    execv(python, argv.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace aimppi::cli
