#include "planner_args.hpp"

#include <cstdlib>
#include <filesystem>

#include "aimppi/option_fields.hpp"

namespace aimppi::cli {

namespace fs = std::filesystem;

const std::vector<std::string>& planner_option_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const OptionField& f : option_fields()) {
      n.push_back(f.name());
      if (f.flag != nullptr && f.name() != f.flag) n.push_back(f.flag);
      for (const OptionSwitch& s : f.switches) n.push_back(s.flag);
    }
    return n;
  }();
  return names;
}

const std::vector<std::string>& planner_switch_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const OptionField& f : option_fields()) {
      for (const OptionSwitch& s : f.switches) n.push_back(s.flag);
    }
    return n;
  }();
  return names;
}

std::string default_model_path() {
  if (const char* env = std::getenv("AIMPPI_MODEL"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        exe.parent_path() / ".." / "share" / "aimppi" / "models" / "garpm.safetensors";
    if (fs::exists(installed)) return installed.lexically_normal().string();
  }
  return (fs::path(AIMPPI_SOURCE_DIR) / "models" / "garpm.safetensors").string();
}

namespace {

void set_from_text(const OptionField& f, const std::string& flag, const std::string& text,
                   PlannerOptions* options) {
  OptionValue v;
  Status s = parse_option(f, text, &v);
  if (s) s = set_option(f, v, options);
  if (!s) throw UsageError{"--" + flag + ": " + std::string(s.message())};
}

}  // namespace

void apply_planner_args(const Args& args, PlannerOptions* options) {
  for (const OptionField& f : option_fields()) {
    // At most one way of saying a field.
    std::vector<std::string> given;
    const std::string name = f.name();
    if (args.has(name)) given.push_back(name);
    if (f.flag != nullptr && name != f.flag && args.has(f.flag)) given.push_back(f.flag);
    for (const OptionSwitch& s : f.switches) {
      if (args.flag(s.flag)) given.push_back(s.flag);
    }
    if (given.size() > 1) {
      throw UsageError{"--" + given[0] + " and --" + given[1] + " set " + name + ": choose one"};
    }
    if (given.empty()) continue;
    const std::string& flag = given[0];
    std::string text;
    for (const OptionSwitch& s : f.switches) {
      if (flag == s.flag) text = s.value;
    }
    if (text.empty()) text = args.get_string(flag, "");
    set_from_text(f, flag, text, options);
  }
}

Args parse_command_args(const std::vector<std::string>& argv) {
  std::vector<std::string> switches = {"json",    "help",      "quiet",
                                       "no-logs", "no-shadow", "keep-files"};
  switches.insert(switches.end(), planner_switch_names().begin(), planner_switch_names().end());
  std::vector<char*> ptrs;
  for (const auto& a : argv) ptrs.push_back(const_cast<char*>(a.c_str()));
  return Args::parse(static_cast<int>(ptrs.size()), ptrs.data(), 0, switches);
}

PlannerOptions planner_options(const Args& args, const std::string& default_method) {
  PlannerOptions opt;
  opt.prediction.model_path = default_model_path();
  set_from_text(*find_option("method"), "method", default_method, &opt);
  apply_planner_args(args, &opt);
  return opt;
}

std::string planner_options_help() {
  std::string out = "planner options (defaults and bounds: aimppi options):\n";
  for (const OptionField& f : option_fields()) {
    std::string left;
    if (f.flag != nullptr) left = "--" + std::string(f.flag) + " X";
    for (const OptionSwitch& s : f.switches) {
      left += (left.empty() ? "--" : ", --") + std::string(s.flag);
    }
    if (left.empty()) continue;
    left.resize(std::max<std::size_t>(left.size() + 1, 24), ' ');
    out += "  " + left + f.name() + ": " + f.help + "\n";
  }
  out += "  --GROUP.MEMBER X        any other field of the table (--mppi.steps 40)\n";
  return out;
}

}  // namespace aimppi::cli
