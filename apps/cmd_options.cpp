// `aimppi options`: the planner's option table with the effective defaults.
#include <algorithm>
#include <iostream>
#include <string>

#include "aimppi/option_fields.hpp"
#include "commands.hpp"
#include "planner_args.hpp"

namespace aimppi::cli {

namespace {

const char* kOptionsHelp = R"(usage: aimppi options [--json]

The planner's options: name, default, bounds, unit, command-line flag and
meaning of every field (include/aimppi/option_fields.hpp). Every field is
also a flag of run, bench and eval as --GROUP.MEMBER VALUE.
  --json    {"fields": [...], "time_grid": {...}} instead of the text table
)";

}  // namespace

int options(const Args& args) {
  if (args.flag("help")) {
    std::cout << kOptionsHelp;
    return 0;
  }
  args.reject_unknown({"json", "help"});
  if (args.flag("json")) {
    std::cout << option_table_json() << "\n";
    return 0;
  }
  const PlannerOptions defaults;
  std::cout << "name                              default    bounds            unit       flag\n";
  for (const OptionField& f : option_fields()) {
    std::string flag = f.flag != nullptr ? "--" + std::string(f.flag) : "";
    for (const OptionSwitch& s : f.switches) {
      flag += (flag.empty() ? "--" : " --") + std::string(s.flag);
    }
    std::string line = f.name();
    const auto pad = [&line](std::size_t w) { line.resize(std::max(line.size() + 1, w), ' '); };
    pad(34);
    line += format_option(f.get(defaults));
    pad(45);
    line += option_bounds(f);
    pad(63);
    line += f.unit;
    pad(74);
    line += flag;
    std::cout << line << "\n      " << f.help << "\n";
  }
  std::cout << "\nThe predictor's time grid: " << kPredictorDt << " s steps, " << kStepsPerToken
            << " to a token.\n";
  return 0;
}

}  // namespace aimppi::cli
