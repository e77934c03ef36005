// The SUMO bridge's options on the command line (sumo_args.hpp).
#include "sumo/sumo_args.hpp"

#include <cmath>
#include <sstream>

namespace aimppi::cli {

std::vector<std::string> sumo_option_names() {
  std::vector<std::string> names = {"work-dir", "netconvert", "sumo-args"};
  for (const auto& f : sim::sumo::kSumoFields) names.push_back(f.name);
  return names;
}

sim::sumo::SumoOptions sumo_options(const Args& args) {
  sim::sumo::SumoOptions o;
  for (const auto& f : sim::sumo::kSumoFields) {
    if (!args.has(f.name)) continue;
    // The bounds are checked by validate() below, with the field's message.
    o.*f.member = args.get_double(f.name, o.*f.member, -INFINITY, INFINITY);
  }
  o.work_dir = args.get_string("work-dir", o.work_dir);
  o.netconvert = args.get_string("netconvert", o.netconvert);
  o.extra_args = args.get_list("sumo-args", {});
  if (Status s = o.validate(); !s) throw UsageError{std::string(s.message())};
  return o;
}

std::string sumo_options_help() {
  std::ostringstream h;
  h << "SUMO options:\n";
  const sim::sumo::SumoOptions d;
  for (const auto& f : sim::sumo::kSumoFields) {
    std::string flag = std::string("  --") + f.name + " X";
    flag.resize(std::max<std::size_t>(flag.size() + 1, 26), ' ');
    h << flag << f.help << " (" << f.unit << ", " << (f.open_lo ? "(" : "[") << f.lo << ", " << f.hi
      << "], default " << d.*f.member << ")\n";
  }
  h << "  --work-dir DIR          networks, routes and SUMO's log (default: a new temp folder)\n"
    << "  --netconvert PROG       the program that builds networks (default netconvert)\n"
    << "  --sumo-args A,B,...     appended to SUMO's command line\n";
  return h.str();
}

nlohmann::json sumo_options_json(const sim::sumo::SumoOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& f : sim::sumo::kSumoFields) j[f.name] = o.*f.member;
  j["sumo_args"] = o.extra_args;
  return j;
}

}  // namespace aimppi::cli
