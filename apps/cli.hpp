// Command-line plumbing shared by the aimppi subcommands: argument parsing
// with errors that name the bad argument, and the text/JSON output switch.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace aimppi::cli {

// Thrown by the accessors below; main() prints it to stderr and exits 2.
struct UsageError {
  std::string message;
};

// "--name value" and "--flag" options after the subcommand name.
class Args {
 public:
  // flags: option names that take no value (e.g. "json", "help").
  static Args parse(int argc, char** argv, int first, const std::vector<std::string>& flags);

  bool has(const std::string& name) const { return values_.count(name) != 0; }
  bool flag(const std::string& name) const { return has(name); }
  std::string get_string(const std::string& name, const std::string& fallback) const;
  long long get_int(const std::string& name, long long fallback, long long lo, long long hi) const;
  double get_double(const std::string& name, double fallback, double lo, double hi) const;
  // Comma-separated list, e.g. "--methods ours,b1".
  std::vector<std::string> get_list(const std::string& name,
                                    const std::vector<std::string>& fallback) const;
  // Comma-separated numbers, each in [lo, hi], e.g. "--coop 0,0.5,1".
  std::vector<double> get_double_list(const std::string& name, const std::vector<double>& fallback,
                                      double lo, double hi) const;
  // Fails with a UsageError naming the first option not in `known`.
  void reject_unknown(const std::vector<std::string>& known) const;

 private:
  std::map<std::string, std::string> values_;
};

// Parses `argv` (without the program and command names) as `aimppi` does:
// its value-less switches (--json, --no-logs, the planner's) are known.
Args parse_command_args(const std::vector<std::string>& argv);

// The contents of a text file; a UsageError naming --flag when it cannot be read.
std::string read_text_file(const std::string& path, const std::string& flag);

// Prints `j` as one JSON object on stdout when --json was given, otherwise the
// human-readable `text`.
void emit(const Args& args, const nlohmann::json& j, const std::string& text);

}  // namespace aimppi::cli

namespace aimppi::cli {

// The folder holding the Python package `aimppi`: $AIMPPI_PYTHON_DIR, else
// <executable>/../share/aimppi/python (installed), else the source tree.
std::string find_python_dir();

// Runs `python3 -m module args...` (Debian's interpreter, or $AIMPPI_PYTHON)
// with find_python_dir() first on PYTHONPATH; returns its exit status.
int run_python_module(const std::string& module, const std::vector<std::string>& args);

}  // namespace aimppi::cli
