// PlannerOptions <-> Python dicts, through the option table
// (aimppi/option_fields.hpp): no field is named here.
#include <algorithm>
#include <string>
#include <vector>

#include "aimppi/option_fields.hpp"
#include "core.hpp"
#include "planner_args.hpp"

namespace aimppi::py_core {

namespace {

const char* type_name(FieldType t) {
  switch (t) {
    case FieldType::kBool:
      return "bool";
    case FieldType::kInt:
      return "int";
    case FieldType::kUint64:
      return "int >= 0";
    case FieldType::kDouble:
      return "float";
    case FieldType::kChoice:
      return "str";
    case FieldType::kText:
      return "str";
  }
  return "?";
}

[[noreturn]] void wrong_type(const OptionField& f, const py::handle& v) {
  throw py::type_error("option " + f.name() + " must be " + type_name(f.type) + ", got " +
                       std::string(py::str(py::type::of(v).attr("__name__"))));
}

bool is_integer(const py::handle& v) {
  return !py::isinstance<py::bool_>(v) && PyIndex_Check(v.ptr());
}

OptionValue to_value(const OptionField& f, const py::handle& v) {
  switch (f.type) {
    case FieldType::kBool:
      if (!py::isinstance<py::bool_>(v)) wrong_type(f, v);
      return v.cast<bool>();
    case FieldType::kInt:
      if (!is_integer(v)) wrong_type(f, v);
      return static_cast<std::int64_t>(v.cast<long long>());
    case FieldType::kUint64:
      if (!is_integer(v) || v.cast<py::int_>() < py::int_(0)) wrong_type(f, v);
      return static_cast<std::uint64_t>(v.cast<unsigned long long>());
    case FieldType::kDouble:
      if (!is_integer(v) && !py::isinstance<py::float_>(v)) wrong_type(f, v);
      return v.cast<double>();
    case FieldType::kChoice: {
      if (!py::isinstance<py::str>(v)) wrong_type(f, v);
      OptionValue out;
      if (Status s = parse_option(f, v.cast<std::string>(), &out); !s) {
        throw py::value_error(std::string(s.message()));
      }
      return out;
    }
    case FieldType::kText:
      if (!py::isinstance<py::str>(v)) wrong_type(f, v);
      return v.cast<std::string>();
  }
  wrong_type(f, v);
}

py::object to_python(const OptionValue& v) {
  return std::visit([](const auto& x) -> py::object { return py::cast(x); }, v);
}

bool is_group(const std::string& name) {
  for (const auto& f : option_fields()) {
    if (name == f.group) return true;
  }
  return false;
}

// "method, mppi, sampler, ...": the top level's names, in table order.
std::string top_level_names() {
  std::vector<std::string> names;
  for (const auto& f : option_fields()) {
    const std::string n = *f.group != '\0' ? std::string(f.group) : f.name();
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  std::string list;
  for (const auto& n : names) {
    if (!list.empty()) list += ", ";
    list += n;
  }
  return list;
}

void apply(const py::dict& d, const std::string& prefix, PlannerOptions* o) {
  for (const auto& item : d) {
    if (!py::isinstance<py::str>(item.first)) {
      throw py::type_error("option names must be str");
    }
    const std::string key = item.first.cast<std::string>();
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (prefix.empty() && is_group(key) && py::isinstance<py::dict>(item.second)) {
      apply(item.second.cast<py::dict>(), key, o);
      continue;
    }
    const OptionField* f = find_option(name);
    if (f == nullptr) {
      throw py::value_error("unknown option '" + name + "'" +
                            (prefix.empty() ? " (the top level has: " + top_level_names() + ")"
                                            : " (aimppi.option_table() lists the fields)"));
    }
    if (Status s = set_option(*f, to_value(*f, item.second), o); !s) {
      throw py::value_error(std::string(s.message()));
    }
  }
}

}  // namespace

PlannerOptions options_from_dict(const py::dict& d) {
  PlannerOptions o;
  // The shipped model, as for the aimppi program ($AIMPPI_MODEL first).
  o.prediction.model_path = cli::default_model_path();
  apply(d, "", &o);
  if (Status s = o.validate(); !s) throw py::value_error(std::string(s.message()));
  return o;
}

py::dict options_to_dict(const PlannerOptions& o) {
  py::dict out;
  for (const auto& f : option_fields()) {
    const py::object v = to_python(f.get(o));
    if (*f.group == '\0') {
      out[py::str(f.member)] = v;
      continue;
    }
    const py::str group(f.group);
    if (!out.contains(group)) out[group] = py::dict();
    out[group].cast<py::dict>()[py::str(f.member)] = v;
  }
  return out;
}

void bind_options(py::module_& m) {
  m.def(
      "options_from_dict", [](const py::dict& d) { return options_to_dict(options_from_dict(d)); },
      py::arg("options"),
      "The complete, checked options: `options` (nested {'mppi': {'samples': 512}} or dotted "
      "{'mppi.samples': 512}) on top of the defaults. ValueError names a field out of its "
      "range or unknown; TypeError a value of the wrong type.");
  m.def(
      "options_to_dict", []() { return options_to_dict(PlannerOptions()); },
      "The default options as a nested dict.");
  m.def(
      "option_table",
      []() {
        py::list rows;
        const PlannerOptions defaults;
        for (const auto& f : option_fields()) {
          py::dict r;
          r["name"] = f.name();
          r["type"] = type_name(f.type);
          r["default"] = to_python(f.get(defaults));
          r["bounds"] = option_bounds(f);
          r["unit"] = f.unit;
          r["help"] = f.help;
          py::list choices;
          for (const char* c : f.choices) choices.append(c);
          r["choices"] = choices;
          rows.append(r);
        }
        return rows;
      },
      "Every planner option: name, type, default, bounds (text), unit, help, choices.");
}

}  // namespace aimppi::py_core
