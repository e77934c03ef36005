#include "cli.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

namespace aimppi::cli {

Args Args::parse(int argc, char** argv, int first, const std::vector<std::string>& flags) {
  Args a;
  for (int i = first; i < argc; ++i) {
    std::string tok = argv[i];
    if (tok.rfind("--", 0) != 0 || tok.size() == 2) {
      throw UsageError{"unexpected argument '" + tok + "' (options start with --)"};
    }
    std::string name = tok.substr(2);
    std::string value;
    const auto eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (std::find(flags.begin(), flags.end(), name) == flags.end()) {
      if (i + 1 >= argc) throw UsageError{"option --" + name + " needs a value"};
      value = argv[++i];
    }
    a.values_[name] = value;
  }
  return a;
}

std::string Args::get_string(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

long long Args::get_int(const std::string& name, long long fallback, long long lo,
                        long long hi) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  long long v = 0;
  const auto& s = it->second;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size()) {
    throw UsageError{"--" + name + " = '" + s + "': not an integer"};
  }
  if (v < lo || v > hi) {
    throw UsageError{"--" + name + " = " + s + ": must be in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]"};
  }
  return v;
}

double Args::get_double(const std::string& name, double fallback, double lo, double hi) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const auto& s = it->second;
  std::istringstream in(s);
  double v = 0.0;
  in >> v;
  if (!in || !in.eof() || !std::isfinite(v)) {
    throw UsageError{"--" + name + " = '" + s + "': not a finite number"};
  }
  if (v < lo || v > hi) {
    std::ostringstream msg;
    msg << "--" << name << " = " << s << ": must be in [" << lo << ", " << hi << "]";
    throw UsageError{msg.str()};
  }
  return v;
}

std::vector<std::string> Args::get_list(const std::string& name,
                                        const std::vector<std::string>& fallback) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(it->second);
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  if (out.empty()) throw UsageError{"--" + name + ": empty list"};
  return out;
}

std::vector<double> Args::get_double_list(const std::string& name,
                                          const std::vector<double>& fallback, double lo,
                                          double hi) const {
  if (!has(name)) return fallback;
  std::vector<double> out;
  for (const auto& item : get_list(name, {})) {
    std::istringstream in(item);
    double v = 0.0;
    in >> v;
    if (!in || !in.eof() || !std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream msg;
      msg << "--" << name << ": '" << item << "' must be a number in [" << lo << ", " << hi << "]";
      throw UsageError{msg.str()};
    }
    out.push_back(v);
  }
  return out;
}

void Args::reject_unknown(const std::vector<std::string>& known) const {
  for (const auto& [name, value] : values_) {
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      throw UsageError{"unknown option --" + name};
    }
  }
}

std::string read_text_file(const std::string& path, const std::string& flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError{"--" + flag + " " + path + ": cannot be read"};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void emit(const Args& args, const nlohmann::json& j, const std::string& text) {
  if (args.flag("json")) {
    std::cout << j.dump() << "\n";
  } else {
    std::cout << text;
  }
}

}  // namespace aimppi::cli
