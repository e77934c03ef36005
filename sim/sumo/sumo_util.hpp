// Helpers shared by the bridge's translation units (not installed).
// Thread-safety: as the bridge (one simulation per process).
#pragma once

#include <string>
#include <vector>

#include "aimppi/sim/sumo.hpp"

namespace aimppi::sim::sumo {

// The edge parameter that carries a lane type into the network.
inline constexpr const char* kLaneTypeParam = "aimppi.lane_type";

// A number as SUMO's XML takes it (shortest round-trip form).
std::string fmt(double v);
// The last line of a log file that starts with "Error" (else its last line,
// or "" when errors_only).
std::string last_error_line(const std::string& path, bool errors_only = false);
// options.work_dir (created) or a new folder in the temp dir.
Status make_work_dir(const SumoOptions& options, std::string* dir);
// Runs a program (PATH searched) with stdout and stderr appended to log_path.
Status run_program(const std::vector<std::string>& argv, const std::string& log_path);

// While alive, the process's stdout and stderr go to a file: SUMO writes its
// messages there, and library code must not print.
class OutputToFile {
 public:
  explicit OutputToFile(const std::string& path);
  ~OutputToFile();
  OutputToFile(const OutputToFile&) = delete;
  OutputToFile& operator=(const OutputToFile&) = delete;

 private:
  int saved_out_ = -1, saved_err_ = -1;
};

}  // namespace aimppi::sim::sumo
