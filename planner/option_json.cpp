// The text and JSON forms of the planner's options, read and written through
// the option table (aimppi/option_fields.hpp).
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "aimppi/option_fields.hpp"

namespace aimppi {

namespace {

using nlohmann::json;

json to_json(const OptionValue& v) {
  switch (v.index()) {
    case 0:
      return std::get<bool>(v);
    case 1:
      return std::get<std::int64_t>(v);
    case 2:
      return std::get<std::uint64_t>(v);
    case 3:
      return std::get<double>(v);
    default:
      return std::get<std::string>(v);
  }
}

const char* type_name(FieldType t) {
  switch (t) {
    case FieldType::kBool:
      return "bool";
    case FieldType::kInt:
      return "int";
    case FieldType::kUint64:
      return "uint64";
    case FieldType::kDouble:
      return "double";
    case FieldType::kChoice:
      return "choice";
    case FieldType::kText:
      return "text";
  }
  return "unknown";
}

// A JSON value as a value of the field's type, or a Status naming it.
Status from_json(const OptionField& f, const json& j, OptionValue* out) {
  const auto wrong = [&](const char* what) {
    return Status::format(StatusCode::kInvalidOption, "options JSON: %s = %s: must be %s",
                          f.name().c_str(), j.dump().c_str(), what);
  };
  switch (f.type) {
    case FieldType::kBool:
      if (!j.is_boolean()) return wrong("true or false");
      *out = j.get<bool>();
      return Status::ok();
    case FieldType::kInt:
      if (!j.is_number_integer()) return wrong("an integer");
      // Beyond int64 it cannot be a count of anything the table bounds.
      if (j.is_number_unsigned() && j.get<std::uint64_t>() > (1ull << 62)) {
        return wrong("an integer within its bounds");
      }
      *out = j.get<std::int64_t>();
      return Status::ok();
    case FieldType::kUint64:
      if (!j.is_number_unsigned()) return wrong("an integer >= 0");
      *out = j.get<std::uint64_t>();
      return Status::ok();
    case FieldType::kDouble:
      if (!j.is_number()) return wrong("a number");
      *out = j.get<double>();
      return Status::ok();
    case FieldType::kChoice:
    case FieldType::kText:
      if (!j.is_string()) return wrong("a string");
      *out = j.get<std::string>();
      return Status::ok();
  }
  return wrong("of a known type");
}

}  // namespace

Status parse_option(const OptionField& f, std::string_view text, OptionValue* out) {
  const std::string s(text);
  const auto wrong = [&](const char* what) {
    return Status::format(StatusCode::kInvalidOption, "%s = '%s': must be %s", f.name().c_str(),
                          s.c_str(), what);
  };
  char* end = nullptr;
  errno = 0;
  switch (f.type) {
    case FieldType::kBool:
      if (s == "true" || s == "1") {
        *out = true;
      } else if (s == "false" || s == "0") {
        *out = false;
      } else {
        return wrong("true or false");
      }
      return Status::ok();
    case FieldType::kInt: {
      const long long v = std::strtoll(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0' || errno != 0) return wrong("an integer");
      *out = static_cast<std::int64_t>(v);
      return check_option(f, *out);
    }
    case FieldType::kUint64: {
      if (!s.empty() && s[0] == '-') return wrong("an integer >= 0");
      const unsigned long long v = std::strtoull(s.c_str(), &end, 0);
      if (s.empty() || *end != '\0' || errno != 0) return wrong("an integer >= 0");
      *out = static_cast<std::uint64_t>(v);
      return Status::ok();
    }
    case FieldType::kDouble: {
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0') return wrong("a number");
      *out = v;
      return check_option(f, *out);
    }
    case FieldType::kChoice: {
      Method m;
      // The method also by its long names (parse_method).
      if (std::string_view(f.member) == "method" && parse_method(s, &m)) {
        *out = std::string(to_string(m));
      } else {
        *out = s;
      }
      return check_option(f, *out);
    }
    case FieldType::kText:
      *out = s;
      return Status::ok();
  }
  return wrong("of a known type");
}

std::string options_to_json(const PlannerOptions& options) {
  json j = json::object();
  for (const OptionField& f : option_fields()) {
    if (*f.group == '\0') {
      j[f.member] = to_json(f.get(options));
    } else {
      j[f.group][f.member] = to_json(f.get(options));
    }
  }
  return j.dump();
}

Status options_from_json(std::string_view text, PlannerOptions* options) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    return Status(StatusCode::kInvalidOption, "options JSON: not a JSON object");
  }
  PlannerOptions out = *options;
  const auto apply = [&](const OptionField* f, const std::string& key, const json& v) {
    if (f == nullptr) {
      return Status::format(StatusCode::kInvalidOption, "options JSON: unknown field '%s'",
                            key.c_str());
    }
    OptionValue value;
    if (Status s = from_json(*f, v, &value); !s) return s;
    return set_option(*f, value, &out);
  };
  for (auto it = j.begin(); it != j.end(); ++it) {
    const OptionField* top = find_option(it.key());
    if (top != nullptr || !it.value().is_object()) {
      if (Status s = apply(top, it.key(), it.value()); !s) return s;
      continue;
    }
    for (auto m = it.value().begin(); m != it.value().end(); ++m) {
      const std::string name = it.key() + "." + m.key();
      if (Status s = apply(find_option(name), name, m.value()); !s) return s;
    }
  }
  *options = out;
  return Status::ok();
}

std::string option_table_json() {
  const PlannerOptions defaults;
  json fields = json::array();
  for (const OptionField& f : option_fields()) {
    json row = {{"name", f.name()},
                {"type", type_name(f.type)},
                {"default", to_json(f.get(defaults))},
                {"unit", f.unit},
                {"help", f.help},
                {"flag", f.flag != nullptr ? json(f.flag) : json(nullptr)}};
    if (f.type == FieldType::kInt || f.type == FieldType::kDouble) {
      row["min"] = std::isinf(f.min) ? json(nullptr) : json(f.min);
      row["max"] = std::isinf(f.max) ? json(nullptr) : json(f.max);
      row["min_open"] = f.min_open;
      row["max_open"] = f.max_open;
    }
    json switches = json::object();
    for (const OptionSwitch& s : f.switches) switches[s.flag] = s.value;
    row["switches"] = switches;
    if (f.type == FieldType::kChoice) {
      row["choices"] = json::array();
      for (const char* c : f.choices) row["choices"].push_back(c);
    }
    fields.push_back(row);
  }
  return json{{"fields", fields},
              {"time_grid", {{"dt", kPredictorDt}, {"steps_per_token", kStepsPerToken}}}}
      .dump(2);
}

}  // namespace aimppi
